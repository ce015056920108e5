"""A user's own image-observation environment, with options they wrote (stateful A* planners and
a one-step option), trained with the deep Option-Interruption agent through the public API."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from oi.agents.deep.config import RunConfig, agent_config
from oi.agents.deep.network import build_network
from oi.errors import UntrustedCodeError
from oi.experiments.evaluate import load_policy, policy_episode
from oi.runners.train import train
from user_image_env import register


@pytest.fixture(scope="module")
def run() -> RunConfig:
    return RunConfig(env_id=register(), options="user_image_env:two_rooms_options",
                     max_episode_steps=100, workers=8, mode="sync", total_frames=6000, seed=0,
                     checkpoint_every=50, log_every=5, threads=1)


def test_the_deep_agent_learns_over_a_users_options_on_a_users_image_env(run, tmp_path: Path) -> None:
    import torch

    agent = agent_config("oi", learning_rate=1e-3)
    torch.manual_seed(0)
    untrained = build_network("oi", 4, (3, 36, 36))
    before = [policy_episode(untrained, agent, run, 100 + k, greedy=False)["steps"] for k in range(10)]
    folder, counters = train(agent, run, tmp_path, show_progress=False, tensorboard=False)
    assert counters["frames"] >= 6000
    with pytest.raises(UntrustedCodeError, match="would import module 'user_image_env'"):
        load_policy(folder.path)  # the folder names the user's module: imported only when allowed
    model, _, _ = load_policy(folder.path, trust_code=True)
    sampled = [policy_episode(model, agent, run, 100 + k, greedy=False) for k in range(10)]
    greedy = [policy_episode(model, agent, run, 100 + k, greedy=True) for k in range(10)]
    # Untrained it detours to the corner and waits; trained it walks door -> goal (measured
    # here: 18 -> 8 steps over seeds 0-2; the shortest routes average 6.9 on these starts).
    assert np.mean([r["steps"] for r in sampled]) < np.mean(before) - 4
    assert np.mean([r["steps"] for r in sampled]) < 10
    assert all(r["success"] for r in greedy)  # deployed greedily it never loops
    assert np.mean([r["steps"] for r in greedy]) <= np.mean([r["steps"] for r in sampled])
