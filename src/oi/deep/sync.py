"""Synchronous A2C: the B environments stepped together, one batched forward pass per step.

Each update collects ``rollout_steps`` steps of all environments (forward passes without
gradient), then re-evaluates the ``T x B`` segment in one batched pass and applies Algorithm 1's
losses to it. With a fixed
seed and thread count the run is deterministic.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from oi.deep.agent import Actor
from oi.deep.checkpoint import save_checkpoint
from oi.deep.config import ActorCriticConfig, OptionInterruptionConfig, RunConfig
from oi.deep.envs import EnvBatch, env_seeds
from oi.deep.learner import clip_gradients, make_optimizer, segment_loss
from oi.deep.metrics import RunLogger
from oi.deep.network import build_network
from oi.deep.progress import Progress
from oi.deep.rollout import Rollout
from oi.deep.run import RunFolder, config_document


def configure_threads(threads: int) -> int:
    """Set torch's intra-op threads; returns the count.

    ``0`` picks the cores left free by other processes: ``cores - round(1-minute load)``, at
    least 1. On a shared machine a second OpenMP thread that has to wait for a busy core makes
    every operation wait for it (measured here: 60 instead of 1,400 frames/s), so by default
    torch only takes the cores nobody else uses.
    """
    import os

    from oi.cli.common import default_jobs

    cores = default_jobs()
    if threads:
        n = threads
    else:
        try:
            busy = int(os.getloadavg()[0] + 0.5)
        except OSError:  # pragma: no cover - no load average on this system
            busy = 0
        n = max(1, min(cores, cores - busy))
    torch.set_num_threads(n)
    return n


def train_sync(
    agent: ActorCriticConfig,
    run: RunConfig,
    folder: RunFolder,
    *,
    resume: dict[str, Any] | None = None,
    show_progress: bool = True,
    tensorboard: bool = True,
) -> dict[str, Any]:
    """Train with synchronous A2C until the run's stop rule holds.

    Args:
        agent: The agent's config.
        run: The run's config (``mode`` is not read: this is the sync runner).
        folder: The run folder (checkpoints, logs).
        resume: A loaded checkpoint to continue from.
        show_progress: Draw the progress bar.
        tensorboard: Write TensorBoard event files.

    Returns:
        Final counters: ``frames``, ``updates``, ``episodes`` (per worker), ``fps``.
    """
    configure_threads(run.threads)
    device = torch.device(run.device)
    torch.manual_seed(run.seed)
    model = build_network(agent.agent).to(device)
    optimizer = make_optimizer(list(model.parameters()), agent)
    generator = torch.Generator().manual_seed(run.seed + 1)
    frames, updates, episodes = 0, 0, [0] * run.workers
    if resume is not None:
        model.load_state_dict(resume["model"])
        optimizer.load_state_dict(resume["optimizer"])
        counters = resume["counters"]
        frames, updates, episodes = counters["frames"], counters["updates"], counters["episodes"]
        if "generator" in resume:
            generator.set_state(resume["generator"])
    envs = EnvBatch(
        run.map_name,
        run.max_episode_steps,
        env_seeds(run.seed, run.workers, generation=frames),
        episodes_done=episodes,
    )
    actor = Actor(agent, run.workers, generator)
    logger = RunLogger(
        folder.path, resume_frames=frames if resume is not None else None, tensorboard=tensorboard
    )
    progress = Progress(run, frames, episodes, show=show_progress)
    document = config_document(agent, run)

    def checkpoint() -> None:
        save_checkpoint(
            folder.checkpoint,
            agent=agent.agent,
            config=document,
            model=model.state_dict(),
            optimizer=optimizer.state_dict(),
            counters={"frames": progress.frames, "updates": updates, "episodes": progress.episodes},
            generator=generator.get_state(),
        )

    is_options = isinstance(agent, OptionInterruptionConfig)
    observation, action_mask = envs.reset()
    try:
        while not progress.done():
            rollout = Rollout(agent.gamma, options=is_options)
            for _ in range(agent.rollout_steps):
                with torch.no_grad():
                    out = model(torch.from_numpy(observation).to(device))
                actions, choice = actor.act(out, action_mask)
                step = envs.step(actions)
                final_value = None
                if step.truncated.any():
                    with torch.no_grad():
                        final = torch.from_numpy(step.final_observation).to(device)
                        final_value = model(final).value.cpu().numpy()
                rollout.add(
                    observation,
                    action_mask,
                    choice,
                    step.reward,
                    step.terminal,
                    step.truncated,
                    final_value,
                )
                progress.add_frames(len(envs))
                for episode in step.finished:
                    actor.episode_reset(episode.worker)
                    logger.episode(progress.frames, episode)
                    progress.add_episode(episode)
                observation, action_mask = step.observation, step.action_mask
            with torch.no_grad():
                bootstrap = model(torch.from_numpy(observation).to(device)).value.cpu().numpy()
            loss, parts = segment_loss(agent, model, rollout.finish(bootstrap, device))
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            grad_norm = clip_gradients(model, agent.max_grad_norm)
            optimizer.step()
            updates += 1
            if updates % run.log_every == 0:
                parts["charts/fps"] = progress.fps
                parts["losses/grad_norm"] = grad_norm
                if is_options:
                    parts["charts/interruptions"] = float(np.sum(actor.interruptions))
                logger.scalars(progress.frames, updates, parts)
                progress.refresh()
            if updates % run.checkpoint_every == 0:
                checkpoint()
        checkpoint()
    finally:
        progress.close()
        logger.close()
    return {
        "frames": progress.frames,
        "updates": updates,
        "episodes": progress.episodes,
        "fps": progress.fps,
    }
