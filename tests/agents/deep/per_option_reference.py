"""The per_option agent's trajectories and losses on a few A2C updates, recorded once on main before
the scored heads existed (``python tests/agents/deep/per_option_reference.py`` prints them), so
that a test can show the per_option agent is unchanged by them (not a test module)."""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path
from typing import Any

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # deep_helpers, when run as a script

from deep_helpers import small_run
from oi.agents.deep.actor import Actor
from oi.agents.deep.config import agent_config
from oi.agents.deep.learner import clip_gradients, make_optimizer, segment_loss
from oi.agents.deep.network import build_network
from oi.runners.envs import EnvBatch, env_seeds
from oi.runners.rollout import SegmentCollector


def trajectory(options: str, updates: int = 6) -> dict[str, Any]:
    """``updates`` A2C updates of the default Option-Interruption agent over ``options`` (4
    environments of the small map, seed 0, one thread): a digest of every choice and option
    start, the loss parts of each update and the sum of the final weights."""
    torch.set_num_threads(1)
    agent = agent_config("oi")
    run = small_run(options=options)
    envs = EnvBatch(run, env_seeds(run.seed, run.workers), options=True)
    torch.manual_seed(run.seed)
    model = build_network(agent, envs.n_choices, envs.observation_shape)
    optimizer = make_optimizer(list(model.parameters()), agent, run)
    actor = Actor(agent, run.workers, torch.Generator().manual_seed(run.seed + 1))
    collector = SegmentCollector(agent, envs, actor)
    digest = hashlib.sha256()
    losses = []
    for _ in range(updates):
        batch, _ = collector.collect(model)
        digest.update(batch.choice.numpy().astype(np.int64).tobytes())
        digest.update(batch.option_start.numpy().tobytes())
        loss, parts = segment_loss(agent, model, batch)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        clip_gradients(model, agent.max_grad_norm)
        optimizer.step()
        losses.append([parts[k] for k in sorted(parts)])
    weights = float(sum(p.detach().double().sum() for p in model.parameters()))
    return {"choices": digest.hexdigest(), "losses": losses, "weights": weights}


if __name__ == "__main__":
    for name in ("moves", "planners-ranked"):
        print(name, repr(trajectory(name)))
