"""Trajectories the option tests compare: a classic explorer's, and option 0's run uninterrupted."""

from __future__ import annotations

from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.utility import UtilityExplorer
from oi.options import OptionsWrapper
from oi.planning.targets import SelectionRule


def explorer_cells(
    env: ExplorationEnv, seed: int, rule: SelectionRule | None = None
) -> list[tuple[int, int]]:
    """The robot's cells while the classic explorer of `rule` (None: the default) runs an episode."""
    explorer = UtilityExplorer(env, rule)
    obs, info = env.reset(seed=seed)
    cells = [env.robot_cell]
    while True:
        action = explorer(obs, info)
        if explorer.done:
            return cells
        obs, _, terminated, truncated, info = env.step(action)
        cells.append(env.robot_cell)
        if terminated or truncated:
            return cells


def first_option_cells(env: OptionsWrapper, seed: int) -> list[tuple[int, int]]:
    """The robot's cells while option 0 runs, never interrupted, until it is no longer available."""
    _, info = env.reset(seed=seed)
    cells = [env.unwrapped.robot_cell]
    while info["option_available"][0]:
        _, _, terminated, truncated, info = env.step(0)
        cells.append(env.unwrapped.robot_cell)
        if terminated or truncated:
            break
    return cells
