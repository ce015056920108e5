"""The Four-Rooms problems of the paper, as the experiment runners build them."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym

import oi.envs  # noqa: F401  (registers the environments)
from oi.envs.fourrooms import FourRoomsBlockedEnv, FourRoomsEnv
from oi.errors import ConfigError
from oi.options.library.hallways import hallway_options
from oi.options.option import OptionTables
from oi.runners.compiled import FourRoomsArrays
from oi.utils.numbers import check_integer

ENV_IDS = ("oi/FourRooms-v0", "oi/FourRoomsBlocked-v0")


@dataclass(frozen=True)
class Problem:
    """An environment and its hallway options, ready for the agents.

    Attributes:
        env_id: Registered Gymnasium id.
        env_kwargs: Keyword arguments of the environment.
        max_steps: Episode cap.
        n_states: Size of the observation space.
        tables: The hallway options tabulated over the observations.
        world: The arrays the compiled loops need.
    """

    env_id: str
    env_kwargs: dict[str, Any]
    max_steps: int
    n_states: int
    tables: OptionTables
    world: FourRoomsArrays

    def make_env(self) -> gym.Env:
        """A fresh Gymnasium environment of this problem (with its ``TimeLimit``)."""
        return gym.make(self.env_id, max_episode_steps=self.max_steps, **self.env_kwargs)


def make_problem(env_id: str = "oi/FourRooms-v0", max_steps: int = 1000,
                 **env_kwargs: Any) -> Problem:
    """Build a Four-Rooms problem; ``env_kwargs`` go to the environment (``slip=...``)."""
    if not isinstance(env_id, str) or env_id not in ENV_IDS:
        raise ConfigError(f"unknown environment {env_id!r}; expected one of {list(ENV_IDS)}")
    max_steps = check_integer("max_steps", max_steps, 1)
    env = gym.make(env_id, **env_kwargs).unwrapped
    assert isinstance(env, FourRoomsEnv)
    layout = env.layout
    n_cells = layout.n_cells
    if isinstance(env, FourRoomsBlockedEnv):
        options = hallway_options(layout, observation_to_cell=lambda obs: int(obs) % n_cells)
        terminal = [layout.goal + n_cells * k for k in range(1 + len(env.blockable))]
    else:
        options = hallway_options(layout)
        terminal = [layout.goal]
    tables = options.tabulate(env.n_states, 4, terminal_states=terminal)
    return Problem(env_id, dict(env_kwargs), max_steps, env.n_states, tables, FourRoomsArrays.of(env))
