"""The public option API.

An option (Sutton, Precup and Singh 1999) is a triple ``(I_ω, π_ω, β_ω)``. In Option-Interruption
(Li et al. 2018, Sec. III-A) the user brings the first two and the option's *natural end*; the agent
owns what is learned: the meta-policy ``π_Ω``, one termination function ``β_ω`` per option (which
may fire before the natural end: an *interruption*) and the critic ``V_Ω``.

An :class:`Option` is a plain object a user writes for their own environment::

    go_right = Option(
        name="right",
        initiation=lambda s: s % 12 < 11,     # I_ω: where it may start
        policy=lambda s: 1,                   # π_ω: the existing, deterministic method
        is_finished=lambda s: s % 12 == 11,   # its natural end
    )

For tabular learning on a ``Discrete`` observation space the options are *tabulated* once
(:meth:`OptionSet.tabulate`) into plain arrays that the agents, and the compiled fast path, read.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from oi.errors import ConfigError


@dataclass(frozen=True)
class Option:
    """A hand-designed option.

    Attributes:
        name: A short, unique name (used in logs, plots and saved agents).
        initiation: ``I_ω`` as a predicate on observations: may the option start here?
        policy: ``π_ω``, a deterministic map from observation to primitive action. It is only
            called where the option is running, i.e. not finished.
        is_finished: The option's natural end: true where the method itself is done (its target
            is reached, or it cannot act from here). Learned terminations come on top of this.
    """

    name: str
    initiation: Callable[[Any], bool]
    policy: Callable[[Any], int]
    is_finished: Callable[[Any], bool]

    def available(self, observation: Any) -> bool:
        """Whether the option can be chosen in ``observation``: in ``I_ω`` and not already finished."""
        return bool(self.initiation(observation)) and not bool(self.is_finished(observation))


@dataclass(frozen=True)
class OptionTables:
    """Options tabulated over a discrete state space; what the tabular agents read.

    Attributes:
        names: Option names, in order ``ω = 0..n-1``.
        available: ``bool[n_options, n_states]``: ``I_ω`` minus the states where ω is finished.
        action: ``int64[n_options, n_states]``: ``π_ω(s)``, or ``-1`` where ω is finished.
        finished: ``bool[n_options, n_states]``: the natural end of each option.
    """

    names: tuple[str, ...]
    available: np.ndarray
    action: np.ndarray
    finished: np.ndarray

    @property
    def n_options(self) -> int:
        """Number of options ``|Ω|``."""
        return len(self.names)

    @property
    def n_states(self) -> int:
        """Number of states the tables cover."""
        return int(self.available.shape[1])


class OptionSet(Sequence[Option]):
    """An ordered collection of options with unique names."""

    def __init__(self, options: Sequence[Option]) -> None:
        if len(options) == 0:
            raise ConfigError("an OptionSet needs at least one option, got none")
        names = [o.name for o in options]
        duplicated = sorted({n for n in names if names.count(n) > 1})
        if duplicated:
            raise ConfigError(f"option names must be unique, got duplicates {duplicated}")
        self._options = tuple(options)

    def __getitem__(self, index: int) -> Option:  # type: ignore[override]
        return self._options[index]

    def __len__(self) -> int:
        return len(self._options)

    @property
    def names(self) -> tuple[str, ...]:
        """The option names in order."""
        return tuple(o.name for o in self._options)

    def available_mask(self, observation: Any) -> np.ndarray:
        """``bool[n_options]``: which options may be chosen in ``observation``."""
        return np.array([o.available(observation) for o in self._options], dtype=bool)

    def tabulate(
        self,
        n_states: int,
        n_actions: int,
        *,
        decode: Callable[[int], Any] | None = None,
        terminal_states: Sequence[int] = (),
    ) -> OptionTables:
        """Evaluate every option on every state of a ``Discrete(n_states)`` space.

        Args:
            n_states: Size of the discrete observation space.
            n_actions: Size of the discrete action space; every ``π_ω(s)`` must lie in it.
            decode: Maps a state index to the observation the options expect (identity if None).
            terminal_states: States where episodes end; they need no available option.

        Raises:
            ConfigError: an option returns an action outside ``[0, n_actions)``, or a
                non-terminal state has no available option (the agent could not continue there).
        """
        if n_states <= 0 or n_actions <= 0:
            raise ConfigError(f"n_states and n_actions must be positive, got {n_states}, {n_actions}")
        k = len(self._options)
        available = np.zeros((k, n_states), dtype=bool)
        finished = np.zeros((k, n_states), dtype=bool)
        action = np.full((k, n_states), -1, dtype=np.int64)
        for s in range(n_states):
            obs = decode(s) if decode is not None else s
            for w, opt in enumerate(self._options):
                finished[w, s] = bool(opt.is_finished(obs))
                if finished[w, s]:
                    continue
                available[w, s] = bool(opt.initiation(obs))
                a = int(opt.policy(obs))
                if not 0 <= a < n_actions:
                    raise ConfigError(
                        f"option {opt.name!r} returned action {a} in state {s}; "
                        f"expected an action in [0, {n_actions})"
                    )
                action[w, s] = a
        terminal = np.zeros(n_states, dtype=bool)
        outside = [int(t) for t in terminal_states if not 0 <= int(t) < n_states]
        if outside:
            raise ConfigError(f"terminal_states {outside} lie outside [0, {n_states})")
        terminal[list(terminal_states)] = True
        stuck = np.flatnonzero(~available.any(axis=0) & ~terminal)
        if stuck.size:
            raise ConfigError(
                f"no option is available in state(s) {stuck[:10].tolist()}"
                f"{' ...' if stuck.size > 10 else ''}; every non-terminal state needs at least one "
                "(pass unreachable states as terminal_states, or widen an initiation set)"
            )
        return OptionTables(self.names, available, action, finished)
