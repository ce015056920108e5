"""The common interface of the tabular agents, and their save format (plain arrays, no pickle).

An agent is an actor (``begin_episode``, ``act``, ``observe``) whose learning happens in
``observe``; every random draw of an agent comes from its own ``numpy`` generator.
"""

from __future__ import annotations

import json
import os
from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np

from oi.agents.config import AgentConfig, config_to_dict, method_of
from oi.agents.tabular import kernels as K
from oi.errors import CheckpointError, ConfigError
from oi.options.option import MAX_ACTIONS, MAX_TABULATED_STATES, OptionTables
from oi.utils.atomic import write_npz
from oi.utils.numbers import MAX_SEED, check_integer

FORMAT = "oi-tabular-agent/1"
#: Most float64 entries the learned tables of one agent may hold (2 GiB).
MAX_TABLE_ENTRIES = 2**28


class TabularAgent(ABC):
    """Common interface of the tabular agents.

    Attributes:
        config: The agent's frozen config.
        n_states: Size of the discrete observation space.
        n_actions: Size of the discrete action space.
        registered_as: The registered method the agent was built for (:func:`make_agent` sets it);
            None: the one its config belongs to (:func:`oi.agents.config.method_of`).
    """

    config: AgentConfig
    #: Whether the agent runs over given options and needs their tables to be built.
    needs_option_tables: ClassVar[bool] = False
    #: Whether the agent acts through options (its episodes count options started, not steps).
    chooses_options: ClassVar[bool] = False
    registered_as: str | None = None

    @classmethod
    def build(cls, config: Any, n_states: int, n_actions: int, tables: OptionTables | None,
              seed: int | None) -> TabularAgent:
        """The agent of ``config`` (what :func:`oi.agents.tabular.make_agent` calls)."""
        return cls(n_states, n_actions, config, seed)  # type: ignore[call-arg]

    @classmethod
    @abstractmethod
    def array_shapes(cls, config: Any, n_states: int, n_actions: int,
                     n_options: int) -> dict[str, tuple[int, ...]]:
        """The learned arrays of an agent of ``config``, by name, with their shapes
        (``n_options``: the option tables' options, where it runs over given options)."""

    def __init__(self, n_states: int, n_actions: int, seed: int | None) -> None:
        self.n_states = check_integer("n_states", n_states, 1, MAX_TABULATED_STATES)
        self.n_actions = check_integer("n_actions", n_actions, 1, MAX_ACTIONS)
        if seed is not None:
            seed = check_integer("seed", seed, 0, MAX_SEED)
        self.rng = np.random.default_rng(seed)
        self.options_started = 0
        self.options_interrupted = 0
        self.options_natural = 0

    @staticmethod
    def _check_config(config: object, kind: type) -> None:
        if config is not None and not isinstance(config, kind):
            raise ConfigError(f"config must be a {kind.__name__}, got {config!r}")

    def _check_size(self, entries: int, what: str) -> None:
        """Refuse, before allocating them, tables of more than :data:`MAX_TABLE_ENTRIES`."""
        if entries > MAX_TABLE_ENTRIES:
            raise ConfigError(f"{type(self).__name__}: {what} is {entries:,} table entries "
                              f"({entries * 8 / 2**30:,.1f} GiB); at most {MAX_TABLE_ENTRIES:,}")

    @property
    def method(self) -> str:
        """The registered method's name (``oi``, ``noint``, ``oc``, ``ac`` or one added)."""
        return self.registered_as if self.registered_as is not None else method_of(self.config)

    @abstractmethod
    def begin_episode(self, observation: int) -> None:
        """Prepare to act from the first observation of an episode."""

    @abstractmethod
    def act(self, observation: int) -> int:
        """The primitive action to take in ``observation``."""

    @abstractmethod
    def observe(self, observation: int, action: int, reward: float, next_observation: int,
                terminated: bool, truncated: bool) -> int:
        """Learn from a transition; returns how the running option ended (a kernels constant)."""

    @abstractmethod
    def greedy_action(self, observation: int, new_episode: bool) -> int:
        """Act greedily without learning (``new_episode`` resets any running option)."""

    def sample_action(self, observation: int, rng: np.random.Generator) -> int:
        """A draw from the agent's own policy without learning (sampled deployment)."""
        raise ConfigError(f"{type(self).__name__} has no sampled deployment of primitive actions")

    @abstractmethod
    def arrays(self) -> dict[str, np.ndarray]:
        """The learned tables, by name."""

    def _count(self, end: int) -> None:
        if end == K.INTERRUPTED:
            self.options_interrupted += 1
        elif end in (K.NATURAL, K.EPISODE_END):
            self.options_natural += 1

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the learned arrays and the config to an ``.npz`` file atomically."""
        meta = {
            "format": FORMAT,
            "method": self.method,
            "config": config_to_dict(self.config),
            "n_states": self.n_states,
            "n_actions": self.n_actions,
        }
        extra = {f"table_{k}": v for k, v in self._tables().items()}
        write_npz(path, meta=np.array(json.dumps(meta)), **self.arrays(), **extra)

    def _tables(self) -> dict[str, np.ndarray]:
        return {}

    def load_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        """Copy saved arrays into the agent's tables, checking names and shapes."""
        for name, target in self.arrays().items():
            if name not in arrays or arrays[name].shape != target.shape:
                raise CheckpointError(f"saved agent lacks array {name!r} of shape {target.shape}")
            target[...] = arrays[name]
