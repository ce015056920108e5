"""Compiled training runs on the Four-Rooms worlds: one run of any registered tabular method.

:func:`train_fast` looks the method up in the registry (:mod:`oi.agents.registry`) and calls its
compiled loop (:mod:`oi.agents.tabular.loops`), from zero weights, with the run's two generators;
then checks that what it learned is finite.
"""

from __future__ import annotations

import numpy as np

from oi.agents import registry
from oi.agents.config import AgentConfig, method_of
from oi.agents.tabular import divergence as D
from oi.agents.tabular.world import FourRoomsArrays, generators
from oi.errors import ConfigError
from oi.options.option import OptionTables

__all__ = ["FourRoomsArrays", "generators", "train_fast"]


def train_fast(config: AgentConfig, world: FourRoomsArrays, n_states: int, tables: OptionTables | None,
               n_episodes: int, max_steps: int, seed: int,
               rngs: tuple[np.random.Generator, np.random.Generator] | None = None,
               method: str | None = None) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Train one run from zero weights in the method's compiled loop.

    Args:
        config: The method's config.
        world: The world's arrays.
        n_states: Size of the observation space.
        tables: The options, tabulated (methods over given options only).
        n_episodes: Episodes to train.
        max_steps: Episode cap.
        seed: The run's seed; the world and the agent draw from :func:`generators` of it.
        rngs: ``(world_rng, agent_rng)`` to draw from instead (they advance).
        method: The registered method's name (None: the one ``config`` belongs to,
            :func:`oi.agents.config.method_of`).

    Returns:
        ``stats`` (``int64[n_episodes, 3]``: length, options started, options interrupted) and
        the learned arrays, named as in the agent classes' ``arrays()``.
    """
    name = method if method is not None else method_of(config)
    entry = registry.get(name, "tabular")
    if entry.compiled_loop is None:
        raise ConfigError(f"method {name!r} has no compiled loop")
    if not isinstance(config, entry.config_class):
        raise ConfigError(f"method {name!r} needs a {entry.config_class.__name__}, got "
                          f"{type(config).__name__}")
    stats = np.zeros((n_episodes, 3), dtype=np.int64)
    world_rng, agent_rng = rngs if rngs is not None else generators(seed)
    diverged, arrays = entry.compiled_loop(config, world, n_states, tables, n_episodes, max_steps,
                                           world_rng, agent_rng, stats)
    if diverged >= 0:
        raise D.divergence_error(name, config, arrays,
                                 f"in episode {diverged} of a run of {n_episodes} ({name})")
    D.check_finite(name, config, arrays, f"by the end of a run of {n_episodes} episodes ({name})")
    return stats, arrays
