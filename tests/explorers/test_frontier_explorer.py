"""The frontier explorer reaches the coverage threshold on every built-in map, without colliding."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import oi.envs  # noqa: F401
from oi.envs.exploration import BUILTIN_MAPS, SMALL_MAP
from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.frontier import FrontierExplorer, run_episode, run_frontier_episode


@pytest.mark.parametrize("map_name", BUILTIN_MAPS)
def test_frontier_explorer_reaches_the_threshold(map_name: str) -> None:
    env = ExplorationEnv(map_name=map_name)
    result = run_episode(env, FrontierExplorer(env), seed=0)
    assert result.success and result.coverage >= 0.95
    assert result.collisions == 0
    assert result.steps < env.config.max_steps
    assert result.path_length == pytest.approx(result.steps * 0.5)


def test_same_seed_same_result_and_same_start() -> None:
    env = gym.make("oi/Exploration-v0", map_name=SMALL_MAP)
    a = run_frontier_episode(env, seed=7)
    b = run_frontier_episode(env, seed=7)
    assert a == b
    env.reset(seed=7)
    start = env.unwrapped.robot_cell
    explorer = FrontierExplorer(env)
    obs, info = env.reset(seed=7)
    assert env.unwrapped.robot_cell == start
    action = explorer.act(obs, info)
    assert info["action_mask"][action]


def test_explorer_is_done_when_nothing_is_left(tmp_path: Path) -> None:
    # Two rooms joined by a one-pixel slit: free space the robot cannot pass to see all of.
    grid = np.zeros((30, 60), dtype=bool)
    grid[1:29, 1:59] = True
    grid[1:29, 40] = False
    grid[15, 40] = True
    text = "\n".join("".join("." if v else "#" for v in row) for row in grid)
    (tmp_path / "slit.txt").write_text(text + "\n")
    env = ExplorationEnv(map_name=str(tmp_path / "slit.txt"), max_steps=500)
    explorer = FrontierExplorer(env)
    result = run_episode(env, explorer, seed=0)
    assert explorer.done and not result.success
    assert result.steps < 500 and result.collisions == 0
    assert 0.5 < result.coverage < 0.95
