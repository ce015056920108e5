"""The public option API: the one way to write an option, for every agent.

An option (Sutton, Precup and Singh 1999) is a triple ``(I_ω, π_ω, β_ω)``. In Option-Interruption
(Li et al. 2018, Sec. III-A) the user brings the first two and the option's *natural end*; the agent
owns what is learned: the meta-policy ``π_Ω``, one termination function ``β_ω`` per option (which
may fire before the natural end: an *interruption*) and the critic ``V_Ω``.

An :class:`Option` is a plain object a user writes for their own environment. Its callables read
the *option state*: what an existing method needs (a cell index, a pose, a map), which need not be
what the network sees. For a tabulated option it is the ``Discrete`` observation (or what
``decode`` makes of it); behind :class:`oi.options.wrapper.OptionsWrapper` it is whatever the
environment exposes (``env.unwrapped.option_state()``, a user function, or the observation)::

    go_right = Option(
        name="right",
        initiation=lambda s: s % 12 < 11,     # I_ω: where it may start
        policy=lambda s: 1,                   # π_ω: the existing, deterministic method
        is_finished=lambda s: s % 12 == 11,   # its natural end
    )
    once = Option.one_step("jump", initiation=lambda s: True, action=4)   # "do this once"

An option may also *describe itself*: ``features(state)`` returns a vector of a fixed length
``d`` (the same for every option of a set, named by ``OptionSet(..., feature_names=...)``): what
the method knows about its own next move (a planner option: its route's length, the gain at its
target, how far it has got). Agents that score options by what they describe
(``DeepOptionInterruptionConfig(heads="scored")``) read them; the others never ask::

    to_door = Option("to_door", route.can_start, route.next_action, route.done, begin=route.plan,
                     features=lambda s: [route.length(s), float(route.running)])
    options = OptionSet([to_door, ...], feature_names=("route_length", "running"))

Three kinds of option can be written:

* **Stateless** (the example above): the natural end is a test on the state.
* **One-step** or **bounded**: ``max_steps`` ends the option after that many primitive steps,
  whatever the state (an action that leaves the state unchanged still ends a one-step option).
* **Stateful**: ``begin(state)`` is called when the option starts (an A* route planned once,
  then followed by ``policy``); ``is_finished`` then says when the plan is done or no longer
  valid. Keep the plan in an object of your own whose bound methods you pass in, and build the
  options per environment instance (``make_options(env) -> OptionSet``), so that batched
  environments do not share plans.

The policy is only called where the option runs: from a state where it was started (in
``I_ω``) and at every later state until it ends. It may be undefined elsewhere.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from oi.errors import ConfigError
from oi.utils.numbers import as_python, check_integer, is_integer

#: Most states :meth:`OptionSet.tabulate` evaluates (each option is called on each state, in
#: Python; the tables hold three arrays of ``options x states``).
MAX_TABULATED_STATES = 10**7
#: Most primitive actions an option's action may be checked against.
MAX_ACTIONS = 2**31 - 1


class OptionError(ConfigError):
    """An option misbehaved where it runs: an action outside the action space, no action, or a
    planner option without a path. The message names the option and the state."""


def never(state: Any) -> bool:
    """The natural end of an option that only ends by ``max_steps``, a learned termination, or
    the episode's end."""
    return False


def _describe(state: Any) -> str:
    text = repr(state)
    return text if len(text) <= 80 else text[:77] + "..."


@dataclass(frozen=True)
class Option:
    """A hand-designed option.

    Attributes:
        name: A short, unique name (used in logs, plots and saved agents).
        initiation: ``I_ω`` as a predicate on option states: may the option start here?
        policy: ``π_ω``, a deterministic map from option state to primitive action. It is only
            called where the option runs (see the module docstring); it may return ``None`` or
            raise outside ``I_ω`` where the option can never run.
        is_finished: The option's natural end, a test on the state it has just reached: true
            where the method itself is done (its target is reached, its plan is spent or no
            longer valid, or it cannot act from here). Learned terminations come on top.
        begin: Called with the state where the option starts, before its first action (plan
            there). None for stateless options.
        max_steps: The option ends naturally after this many primitive steps (1: a one-step
            option). None: no bound.
        features: What the option knows about its own next move in an option state: a vector
            of the length its :class:`OptionSet` names (``feature_names``), finite floats. It is
            asked where the option may start and, while it runs, at every state it reaches
            (there it describes its own plan). None: the option does not describe itself.
    """

    name: str
    initiation: Callable[[Any], bool]
    policy: Callable[[Any], int | None]
    is_finished: Callable[[Any], bool] = never
    begin: Callable[[Any], None] | None = None
    max_steps: int | None = None
    features: Callable[[Any], Any] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError(f"an option needs a non-empty name, got {self.name!r}")
        for field in ("initiation", "policy", "is_finished"):
            if not callable(getattr(self, field)):
                raise ConfigError(f"option {self.name!r}: {field} must be callable, got "
                                  f"{getattr(self, field)!r}")
        if self.begin is not None and not callable(self.begin):
            raise ConfigError(f"option {self.name!r}: begin must be callable or None, got {self.begin!r}")
        if self.features is not None and not callable(self.features):
            raise ConfigError(f"option {self.name!r}: features must be callable or None, got "
                              f"{self.features!r}")
        if self.max_steps is not None:
            if not is_integer(self.max_steps) or self.max_steps < 1:
                raise ConfigError(f"option {self.name!r}: max_steps must be an integer >= 1 or "
                                  f"None, got {self.max_steps!r}")
            object.__setattr__(self, "max_steps", int(self.max_steps))

    @classmethod
    def one_step(cls, name: str, initiation: Callable[[Any], bool],
                 action: int | Callable[[Any], int | None], *,
                 features: Callable[[Any], Any] | None = None) -> Option:
        """An option that takes one primitive action and ends ("do this once")."""
        policy = action if callable(action) else (lambda state, a=int(action): a)
        return cls(name, initiation, policy, never, None, 1, features)

    @property
    def is_stateful(self) -> bool:
        """Whether the option plans when it starts (has ``begin``); such options cannot be
        tabulated, only run through :class:`oi.options.wrapper.OptionsWrapper`."""
        return self.begin is not None

    def available(self, state: Any) -> bool:
        """Whether the option can be chosen in ``state``: in ``I_ω`` and, for a stateless option,
        not already at its natural end there (a stateful option's end refers to a plan it makes
        only when it starts)."""
        if not bool(self.initiation(state)):
            return False
        return self.is_stateful or not bool(self.is_finished(state))

    def checked_action(self, state: Any, n_actions: int | None) -> int:
        """``π_ω(state)``, checked: an integer action in ``[0, n_actions)``.

        Raises:
            OptionError: the policy raised, returned nothing, or returned an action outside the
                action space; the message names the option and the state.
        """
        try:
            action = self.policy(state)
        except OptionError:
            raise
        except Exception as err:
            raise OptionError(f"option {self.name!r} failed to act in state {_describe(state)}: "
                              f"{type(err).__name__}: {err}") from err
        if action is None:
            raise OptionError(f"option {self.name!r} has no action in state {_describe(state)} "
                              "(a planner with no path?); its initiation set or natural end should "
                              "exclude such states")
        if type(action) is not int and not is_integer(action):
            raise OptionError(f"option {self.name!r} returned {action!r} in state {_describe(state)}; "
                              "expected an integer action")
        if n_actions is not None and not 0 <= int(action) < n_actions:
            raise OptionError(f"option {self.name!r} returned action {int(action)} in state "
                              f"{_describe(state)}; expected an action in [0, {n_actions})")
        return int(action)

    def checked_features(self, state: Any, names: Sequence[str]) -> np.ndarray:
        """``features(state)`` as ``float32[len(names)]``, checked: the right length, finite.

        Raises:
            OptionError: the option has no features, they raised, have another length than
                ``names``, or a value is NaN or infinite; the message names the option, the
                state and the bad value.
        """
        if self.features is None:
            raise OptionError(f"option {self.name!r} does not describe itself (features=None)")
        try:
            raw = self.features(state)
            values = np.asarray(raw, dtype=np.float64)
        except OptionError:
            raise
        except Exception as err:
            raise OptionError(f"option {self.name!r} failed to describe itself in state "
                              f"{_describe(state)}: {type(err).__name__}: {err}") from err
        if values.shape != (len(names),):
            raise OptionError(f"option {self.name!r} described itself with {_describe(raw)} in state "
                              f"{_describe(state)}: shape {values.shape}; expected {len(names)} "
                              f"values ({', '.join(names)})")
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            k = int(bad[0])
            raise OptionError(f"option {self.name!r}: feature {names[k]!r} is {float(values[k])!r} in state "
                              f"{_describe(state)}; features must be finite")
        return values.astype(np.float32)


def _check_feature_names(options: tuple[Option, ...], names: Sequence[str] | None) -> tuple[str, ...]:
    if names is None:  # the set does not describe its options (whether they could or not)
        return ()
    if isinstance(names, str) or not all(isinstance(n, str) and n for n in names):
        raise ConfigError(f"feature_names must be a list of non-empty strings, got {names!r}")
    names = tuple(names)
    if not names:
        raise ConfigError("feature_names is empty; give the names of the features (or None)")
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ConfigError(f"feature_names must be unique, got duplicates {repeated}")
    silent = [o.name for o in options if o.features is None]
    if silent:
        raise ConfigError(
            f"option(s) {silent} have no features in a set whose options describe themselves "
            f"({list(names)}); give each one a description of its own (weights shared across "
            "options cannot tell apart options all described by zeros)")
    return names


@dataclass(frozen=True)
class OptionTables:
    """Options tabulated over a discrete state space; what the tabular agents read.

    Attributes:
        names: Option names, in order ``ω = 0..n-1``.
        available: ``bool[n_options, n_states]``: ``I_ω`` minus the states where ω is finished.
        action: ``int64[n_options, n_states]``: ``π_ω(s)``, or ``-1`` where ω cannot act.
        finished: ``bool[n_options, n_states]``: the natural end of each option (including the
            states outside ``I_ω`` where its policy is undefined: it cannot act there).
        max_steps: ``int64[n_options]``: the option ends after this many steps (0: no bound).
    """

    names: tuple[str, ...]
    available: np.ndarray
    action: np.ndarray
    finished: np.ndarray
    max_steps: np.ndarray | None = None

    def __post_init__(self) -> None:
        k = len(self.names)
        if self.max_steps is None:
            object.__setattr__(self, "max_steps", np.zeros(k, dtype=np.int64))
        shapes = {a.shape for a in (self.available, self.action, self.finished)}
        if len(shapes) != 1 or next(iter(shapes))[0] != k or self.max_steps.shape != (k,):  # type: ignore[union-attr]
            raise ConfigError(f"option tables of {k} options have inconsistent shapes "
                              f"{sorted(shapes)} and max_steps {self.max_steps.shape}")  # type: ignore[union-attr]

    @property
    def n_options(self) -> int:
        """Number of options ``|Ω|``."""
        return len(self.names)

    @property
    def n_states(self) -> int:
        """Number of states the tables cover."""
        return int(self.available.shape[1])

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Plain arrays (for ``.npz`` files), keyed without prefix."""
        return {"names": np.array(self.names), "available": self.available, "action": self.action,
                "finished": self.finished, "max_steps": np.asarray(self.max_steps, dtype=np.int64)}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> OptionTables:
        """Inverse of :meth:`to_arrays` (``max_steps`` optional, for files written before it)."""
        max_steps = arrays.get("max_steps")
        return cls(
            tuple(str(n) for n in arrays["names"]),
            np.asarray(arrays["available"], dtype=bool),
            np.asarray(arrays["action"], dtype=np.int64),
            np.asarray(arrays["finished"], dtype=bool),
            None if max_steps is None else np.asarray(max_steps, dtype=np.int64),
        )


class OptionSet(Sequence[Option]):
    """An ordered collection of options with unique names.

    Args:
        options: The options, in the order ``ω = 0..n-1``.
        vectorised: Optionally, an implementation of these same options over a batch of
            environments without a per-step Python loop (see :mod:`oi.options.batched`); runners
            use it where they can, and a test must show it gives the same trajectories.
        feature_names: The names of the ``d`` values each option's ``features`` returns, where
            the options describe themselves (then every option must: an option without
            features would be described by zeros, the same vector for every such option, and
            weights shared across options could not tell them apart; give it a constant
            description of its own instead, e.g. ``features=lambda s: [1.0, 0.0]``). None: the
            set does not describe its options, even those that have ``features``.

    Raises:
        ConfigError: no options, a non-option, duplicate names; ``feature_names`` empty or
            not unique; options of a described set without features (named).
    """

    def __init__(self, options: Sequence[Option], *, vectorised: Any = None,
                 feature_names: Sequence[str] | None = None) -> None:
        if len(options) == 0:
            raise ConfigError("an OptionSet needs at least one option, got none")
        bad = [o for o in options if not isinstance(o, Option)]
        if bad:
            raise ConfigError(f"an OptionSet holds oi.options.Option objects, got {bad[0]!r}")
        names = [o.name for o in options]
        duplicated = sorted({n for n in names if names.count(n) > 1})
        if duplicated:
            raise ConfigError(f"option names must be unique, got duplicates {duplicated}")
        self._options = tuple(options)
        self.vectorised = vectorised
        self.feature_names = _check_feature_names(self._options, feature_names)

    def __getitem__(self, index: int) -> Option:  # type: ignore[override]
        return self._options[index]

    def __len__(self) -> int:
        return len(self._options)

    @property
    def names(self) -> tuple[str, ...]:
        """The option names in order."""
        return tuple(o.name for o in self._options)

    @property
    def n_features(self) -> int:
        """``d``: values per option of :meth:`features` (0: the options do not describe
        themselves)."""
        return len(self.feature_names)

    def available_mask(self, state: Any) -> np.ndarray:
        """``bool[n_options]``: which options may be chosen in ``state``."""
        return np.array([o.available(state) for o in self._options], dtype=bool)

    def features(self, state: Any, which: np.ndarray | None = None) -> np.ndarray:
        """``float32[n_options, d]``: each option's description of itself in ``state``.

        Args:
            state: The option state.
            which: ``bool[n_options]``: the options to ask (the available ones and the running
                one: an option is only asked where it may start or runs); the other rows are
                zeros. None: every option.

        Raises:
            OptionError: an option's features have the wrong length, are not finite, or raised
                (:meth:`Option.checked_features`).
        """
        out = np.zeros((len(self._options), self.n_features), dtype=np.float32)
        if not self.n_features:
            return out
        d = self.n_features
        for w, option in enumerate(self._options):
            if which is not None and not which[w]:
                continue
            try:
                row = np.asarray(option.features(state), dtype=np.float32)  # type: ignore[misc]
            except Exception:
                row = None  # checked_features names what went wrong
            if row is None or row.shape != (d,):
                out[w] = option.checked_features(state, self.feature_names)
            else:
                out[w] = row
        if not np.isfinite(out).all():  # the checks of checked_features, once for the stack
            w = int(np.flatnonzero(~np.isfinite(out).all(axis=1))[0])
            self._options[w].checked_features(state, self.feature_names)
            raise OptionError(f"option {self._options[w].name!r} has a feature too large for float32 "
                              f"in state {_describe(state)}: {out[w].tolist()}")
        return out

    def tabulate(
        self,
        n_states: int,
        n_actions: int,
        *,
        decode: Callable[[int], Any] | None = None,
        terminal_states: Sequence[int] = (),
    ) -> OptionTables:
        """Evaluate every option on every state of a ``Discrete(n_states)`` space.

        The policy is called at every state where the option is not finished. Inside ``I_ω`` it
        must return a valid action; outside ``I_ω`` an option may still be running (it moved
        there), so a valid action is recorded, and where the policy has none (returns ``None``,
        an action out of range, or raises) the option cannot act: it is marked finished there.

        Args:
            n_states: Size of the discrete observation space.
            n_actions: Size of the discrete action space; every ``π_ω(s)`` must lie in it.
            decode: Maps a state index to the option state the options expect (identity if None).
            terminal_states: States where episodes end; they need no available option.

        Raises:
            ConfigError: a stateful option (it must run through the wrapper); or
                :class:`OptionError`: an option has no valid action at a state of its initiation
                set, or a non-terminal state has no available option (the agent could not
                continue there).
        """
        n_states = check_integer("n_states", n_states, 1, MAX_TABULATED_STATES)
        n_actions = check_integer("n_actions", n_actions, 1, MAX_ACTIONS)
        if decode is not None and not callable(decode):
            raise ConfigError(f"decode must be a function of a state index, got {decode!r}")
        try:
            listed = [as_python(t) for t in terminal_states]
        except TypeError:
            raise ConfigError(f"terminal_states must be a sequence of state indices, got "
                              f"{terminal_states!r}") from None
        outside = [t for t in listed if not is_integer(t) or not 0 <= t < n_states]
        if outside:
            raise ConfigError(f"terminal_states {outside[:10]} are not states of [0, {n_states})")
        stateful = [o.name for o in self._options if o.is_stateful]
        if stateful:
            raise ConfigError(f"option(s) {stateful} plan when they start (begin) and cannot be "
                              "tabulated; run them through oi.options.OptionsWrapper")
        k = len(self._options)
        available = np.zeros((k, n_states), dtype=bool)
        finished = np.zeros((k, n_states), dtype=bool)
        action = np.full((k, n_states), -1, dtype=np.int64)
        for s in range(n_states):
            state = decode(s) if decode is not None else s
            for w, opt in enumerate(self._options):
                finished[w, s] = bool(opt.is_finished(state))
                if finished[w, s]:
                    continue
                available[w, s] = bool(opt.initiation(state))
                if available[w, s]:
                    action[w, s] = opt.checked_action(state, n_actions)
                    continue
                try:
                    action[w, s] = opt.checked_action(state, n_actions)
                except OptionError:
                    finished[w, s] = True  # undefined where the option never starts: it ends
        terminal = np.zeros(n_states, dtype=bool)
        terminal[listed] = True
        stuck = np.flatnonzero(~available.any(axis=0) & ~terminal)
        if stuck.size:
            raise OptionError(
                f"no option is available in state(s) {stuck[:10].tolist()}"
                f"{' ...' if stuck.size > 10 else ''}; every non-terminal state needs at least one "
                "(pass unreachable states as terminal_states, or widen an initiation set)"
            )
        max_steps = np.array([o.max_steps or 0 for o in self._options], dtype=np.int64)
        return OptionTables(self.names, available, action, finished, max_steps)

