"""Synchronous A2C: the B environments stepped together, one batched forward pass per step.

Each update collects ``rollout_steps`` steps of all environments (forward passes without
gradient), then re-evaluates the ``T x B`` segment in one batched pass and applies Algorithm 1's
losses to it. With a fixed
seed and thread count the run is deterministic.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import torch

from oi.agents.deep.actor import Actor
from oi.agents.deep.config import DeepActorCriticConfig, RunConfig
from oi.agents.deep.learner import Learner, make_optimizer
from oi.agents.deep.network import build_network, example_features
from oi.runners.envs import EnvBatch, env_seeds
from oi.runners.loop import RunLoop
from oi.runners.rollout import SegmentCollector
from oi.runners.run_folder import RunFolder, init_weights, load_weights
from oi.utils.atomic import write_json
from oi.utils.cores import default_jobs


def calibrate_threads(model: torch.nn.Module, batch: int, cores: int,
                      observation_shape: tuple[int, ...] = (80, 80)) -> dict[int, float]:
    """Frames per second of the update's forward-backward pass with 1 and with ``cores`` threads.

    Uses its own random input (the global torch RNG is untouched) and leaves the weights as they
    were (gradients are cleared, no optimiser step).
    """
    generator = torch.Generator().manual_seed(0)
    device = next(model.parameters()).device
    x = torch.randint(0, 256, (batch, *observation_shape), dtype=torch.uint8,
                      generator=generator).to(device)
    speeds: dict[int, float] = {}
    for n in sorted({1, cores}):
        torch.set_num_threads(n)
        for rep in range(4):
            if rep == 1:
                start = time.perf_counter()
            out = model(x, example_features(model, batch))
            out.value.sum().add(out.logits.sum()).backward()
        speeds[n] = 3 * batch / (time.perf_counter() - start)
    model.zero_grad(set_to_none=True)
    return speeds


def configure_threads(threads: int, model: torch.nn.Module, batch: int,
                      observation_shape: tuple[int, ...] = (80, 80)) -> tuple[int, dict[int, float]]:
    """Set torch's intra-op threads; returns the count and the calibration (if any).

    ``0`` times the update's forward-backward pass with one thread and with every core and keeps
    the faster. On a shared machine a second OpenMP thread that has to wait for a busy core makes
    every operation wait for it (measured here with one other busy process: 712 frames/s with 2
    threads against 1,430 with 1; on an idle machine 1,850 against 1,430).
    """
    if threads:
        torch.set_num_threads(threads)
        return threads, {}
    speeds = calibrate_threads(model, batch, default_jobs(), observation_shape)
    best = max(speeds, key=lambda n: speeds[n])
    torch.set_num_threads(best)
    return best, speeds


def train_sync(
    agent: DeepActorCriticConfig,
    run: RunConfig,
    folder: RunFolder,
    *,
    resume: dict[str, Any] | None = None,
    show_progress: bool = True,
    tensorboard: bool = True,
) -> dict[str, Any]:
    """Train with synchronous A2C until the run's stop rule holds.

    Each step collects one segment of every environment and applies one
    :meth:`oi.agents.deep.learner.Learner.update` to it; :class:`oi.runners.loop.RunLoop`
    does the rest.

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
    device = torch.device(run.device)
    loop = RunLoop(agent, run, folder, resume, show_progress=show_progress, tensorboard=tensorboard)
    envs = EnvBatch(run, env_seeds(run.seed, run.workers, generation=loop.start_frames),
                    options=agent.uses_options, features=agent.uses_features,
                    episodes_done=loop.start_episodes)
    torch.manual_seed(run.seed)
    model = build_network(agent, envs.n_choices, envs.observation_shape, envs.n_features)
    if resume is None and run.init:
        init_weights(model, agent, run)
    model = model.to(device)
    threads, calibration = configure_threads(run.threads, model, run.workers * agent.rollout_steps,
                                             envs.observation_shape)
    write_json(folder.path / "runtime.json",
               {"threads": threads, "calibration_fps": {str(k): round(v) for k, v in calibration.items()}})
    optimizer = make_optimizer(list(model.parameters()), agent, run)
    generator = torch.Generator().manual_seed(run.seed + 1)
    if resume is not None:
        load_weights(model, resume, folder)
        optimizer.load_state_dict(resume["optimizer"])
        if "generator" in resume:
            generator.set_state(resume["generator"])
    actor = Actor(agent, run.workers, generator, episodes_done=loop.start_episodes)
    collector = SegmentCollector(agent, envs, actor, device)
    learner = Learner(agent, model, optimizer)
    loop.open(lambda: {"model": model.state_dict(), "optimizer": optimizer.state_dict(),
                       "generator": generator.get_state()})

    def step() -> None:
        batch, finished = collector.collect(model)
        loop.collected(len(envs) * agent.rollout_steps, finished)
        parts = learner.update(batch)
        if agent.uses_options:
            parts["charts/interruptions"] = float(np.sum(actor.interruptions))
        loop.updated(parts)

    return loop.run_until_done(step)
