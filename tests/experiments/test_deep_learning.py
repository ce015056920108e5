"""A short A2C run on the small map measurably improves on the untrained policy."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from deep_helpers import small_run
from oi.agents.deep.config import DeepActorCriticConfig, RunConfig, agent_config
from oi.agents.deep.network import build_network
from oi.experiments.evaluate import load_policy, policy_episode
from oi.runners.envs import network_shape
from oi.runners.train import train

CAP = 300


def score(model: torch.nn.Module, agent: DeepActorCriticConfig, run: RunConfig,
          episodes: int = 16) -> np.ndarray:
    """Mean (steps, return) of the sampled policy from fixed starts and fixed draws."""
    rows = [policy_episode(model, agent, run, 500 + k, greedy=False) for k in range(episodes)]
    return np.mean([(r["steps"], r["return"]) for r in rows], axis=0)


def _untrained_and_trained(tmp_path: Path, seeds: tuple[int, ...],
                           frames: int) -> tuple[np.ndarray, np.ndarray]:
    """Mean (steps, return) over ``seeds`` before and after ``frames`` frames of sync A2C."""
    agent = agent_config("oi")
    untrained, trained = [], []
    for seed in seeds:
        run = small_run(workers=16, total_frames=frames, max_episode_steps=CAP, seed=seed)
        torch.manual_seed(run.seed)  # the runner builds its initial network from this seed
        n_options, shape = network_shape(run, options=True)
        untrained.append(score(build_network("oi", n_options, shape), agent, run))
        folder, _ = train(agent, run, tmp_path / str(seed), show_progress=False, tensorboard=False)
        model, _, _ = load_policy(folder.path)
        trained.append(score(model, agent, run))
    return np.mean(untrained, axis=0), np.mean(trained, axis=0)


def test_short_training_beats_the_untrained_policy(tmp_path: Path) -> None:
    """One seed at 40,000 frames (the three-seed version below is the slow check). At 20,000
    frames a seed can fail to learn: seed 2 got 12.3 against the untrained 17.3 here."""
    (untrained_steps, untrained_return), (trained_steps, trained_return) = _untrained_and_trained(
        tmp_path, (0,), 40_000)
    # measured here (AMD EPYC, AVX2): 168 -> 101 steps, return 17.3 -> 24.4
    assert trained_return > untrained_return + 2.0
    assert trained_steps < untrained_steps - 20


@pytest.mark.slow
def test_short_training_beats_the_untrained_policy_on_average_over_seeds(tmp_path: Path) -> None:
    """Averaged over three seeds: one short run can fail to learn (a seed's outcome also depends
    on the CPU's floating-point paths: seed 1 got worse here at 40,000 and 80,000 frames), the
    average over seeds must not."""
    (untrained_steps, untrained_return), (trained_steps, trained_return) = _untrained_and_trained(
        tmp_path, (0, 1, 2), 40_000)
    # measured here (AMD EPYC, AVX2): 168 -> 112 steps, return 17.3 -> 21.4 (seeds: 24.4, 15.8, 24.0)
    assert trained_return > untrained_return + 2.0
    assert trained_steps < untrained_steps - 20
