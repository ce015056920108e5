"""Options run inside the environment: a Gymnasium wrapper that executes them call-and-return.

The agent chooses an option ω and samples its learned termination ``β_ω``; the wrapper runs the
option's existing method. Each ``step`` is *one primitive step* of the chosen option, so the agent
sees every reward and every state (it must: ``β_ω`` is sampled at every state the option reaches,
Sec. II)::

    env = OptionsWrapper(gym.make("oi/Exploration-v0"), move_options)   # options or a factory
    obs, info = env.reset(seed=0)
    info["option_available"]          # bool[n]: I_ω minus finished, the meta-policy's mask
    obs, r, term, trunc, info = env.step(w)          # continue ω if it runs, else start it
    obs, r, term, trunc, info = env.step((w, True))  # start ω afresh (after an interruption)
    info["option_finished"]           # ω reached its natural end in the new state
    info["option_features"]           # float32[n, d]: each option's description of itself
                                      # (where the options describe themselves)

What the options read, the *option state*, is by default ``env.unwrapped.option_state()`` where
the environment defines it (the exploration task exposes its known map and pose there), else the
observation; ``option_state=fn`` overrides both with ``fn(env, observation, info)``.

Because the options live with the environment, the same wrapped environment works in a plain
loop, in Gymnasium's vector environments, in A3C worker processes and in Ray actors.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from oi.errors import ConfigError
from oi.options.option import OptionError, OptionSet
from oi.utils.numbers import is_integer

#: What ``option_state=`` may be: a function of the environment, its observation and info.
OptionStateFn = Callable[[gym.Env, Any, dict[str, Any]], Any]

#: ``info["option"]`` when no option runs (before the first step of an episode).
NO_OPTION = -1


def build_options(options: OptionSet | Callable[[gym.Env], OptionSet], env: gym.Env) -> OptionSet:
    """An :class:`OptionSet`, or what a factory ``options(env)`` builds for this environment."""
    built = options if isinstance(options, OptionSet) else options(env)
    if not isinstance(built, OptionSet):
        raise ConfigError(f"options must be an OptionSet or a function env -> OptionSet, got {built!r}")
    return built


class OptionsWrapper(gym.Wrapper):
    """Executes options inside ``env``; see the module docstring.

    Args:
        env: Any Gymnasium environment with a ``Discrete`` action space (or any action space, if
            the options' actions are checked elsewhere).
        options: The options, or a function building them for this environment (stateful options
            keep their plans per environment, so each environment needs its own).
        option_state: ``fn(env, observation, info)`` giving what the options read; default
            ``env.unwrapped.option_state()`` if it exists, else the observation.
        features: Ask the options to describe themselves after every reset and step, where
            they do (:meth:`OptionSet.features`); False saves the cost for agents that do not
            read them.

    The ``info`` of ``reset`` and ``step`` gains: ``option_available`` (``bool[n]``), and after a
    step ``option`` (the option that acted), ``option_start`` (it started on this step),
    ``option_steps`` (its primitive steps so far), ``option_finished`` (its natural end in the
    new state) and ``primitive_action``. Where the options describe themselves (and
    ``features``), ``option_features``: ``float32[n, d]``, the available options' and the
    running option's descriptions of themselves in the new state (other rows, and every row
    once the episode has ended, zeros); the names are ``wrapper.options.feature_names``.
    """

    def __init__(
        self,
        env: gym.Env,
        options: OptionSet | Callable[[gym.Env], OptionSet],
        *,
        option_state: OptionStateFn | None = None,
        features: bool = True,
    ) -> None:
        super().__init__(env)
        self.options = build_options(options, env)
        self.describes = bool(features) and self.options.n_features > 0
        self._features = np.zeros((len(self.options), self.options.n_features), dtype=np.float32)
        self.action_space = spaces.Discrete(len(self.options))
        base = env.action_space
        self._n_actions = int(base.n) if isinstance(base, spaces.Discrete) else None
        self._state_fn = option_state
        self._state: Any = None
        self._available = np.zeros(len(self.options), dtype=bool)
        self._running = NO_OPTION
        self._steps = 0
        self._done = True

    # ------------------------------------------------------------------ what options read
    def read_option_state(self, observation: Any, info: dict[str, Any]) -> Any:
        """The option state after ``observation`` (see the class docstring)."""
        if self._state_fn is not None:
            return self._state_fn(self.env, observation, info)
        reader = getattr(self.env.unwrapped, "option_state", None)
        return reader() if callable(reader) else observation

    @property
    def option_state(self) -> Any:
        """What the options read now."""
        return self._state

    @property
    def running_option(self) -> int:
        """The option that will continue on ``step(ω)`` with the same ω, or ``NO_OPTION``."""
        return self._running

    @property
    def option_available(self) -> np.ndarray:
        """``bool[n]``: the options that may be chosen in the current state (a copy)."""
        return self._available.copy()

    @property
    def option_features(self) -> np.ndarray:
        """``float32[n, d]``: the options' descriptions of themselves now (a copy; zeros where
        the wrapper does not ask them, see the class docstring)."""
        return self._features.copy()

    def _describe_options(self) -> None:
        if not self.describes:
            return
        if self._done:
            self._features[:] = 0.0
            return
        which = self._available.copy()
        if self._running != NO_OPTION:
            which[self._running] = True
        self._features = self.options.features(self._state, which)

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[Any, dict[str, Any]]:
        """Reset the environment; no option runs yet."""
        obs, info = self.env.reset(seed=seed, options=options)
        self._running, self._steps, self._done = NO_OPTION, 0, False
        self._state = self.read_option_state(obs, info)
        self._available = self.options.available_mask(self._state)
        self._check_some_available(terminated=False)
        self._describe_options()
        info = dict(info)
        info["option_available"] = self._available.copy()
        if self.describes:
            info["option_features"] = self._features.copy()
        return obs, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """One primitive step of option ω: ``step(ω)`` or ``step((ω, start))``.

        ``step(ω)`` continues ω if it is running and starts it otherwise; ``step((ω, True))``
        starts it afresh even if it runs (the agent interrupted it and chose it again), and
        ``step((ω, False))`` insists that ω is running.

        Raises:
            OptionError: ω is out of range or not available where it starts, it is told to
                continue but does not run, or its policy has no valid action (named, with the
                state).
        """
        if self._done:
            raise gym.error.ResetNeeded("call reset() before step(): the episode has ended")
        omega, start = self._parse(action)
        option = self.options[omega]
        if start:
            if not self._available[omega]:
                raise OptionError(f"option {option.name!r} is not available in state "
                                  f"{_short(self._state)}; choose among info['option_available']")
            if option.begin is not None:
                option.begin(self._state)
            self._running, self._steps = omega, 0
        primitive = option.checked_action(self._state, self._n_actions)
        obs, reward, terminated, truncated, info = self.env.step(primitive)
        self._steps += 1
        self._state = self.read_option_state(obs, info)
        bound = option.max_steps is not None and self._steps >= option.max_steps
        finished = bool(bound or option.is_finished(self._state))
        self._done = bool(terminated or truncated)
        if self._done:
            self._available = np.zeros(len(self.options), dtype=bool)
        else:
            self._available = self.options.available_mask(self._state)
            self._check_some_available(terminated=False)
        if finished:
            self._running = NO_OPTION
        self._describe_options()
        info = dict(info)
        info.update(
            option=omega,
            option_start=start,
            option_steps=self._steps,
            option_finished=finished,
            option_available=self._available.copy(),
            primitive_action=primitive,
        )
        if self.describes:
            info["option_features"] = self._features.copy()
        return obs, reward, terminated, truncated, info

    # ------------------------------------------------------------------ internals
    def _parse(self, action: Any) -> tuple[int, bool]:
        n = len(self.options)
        if isinstance(action, (tuple, list, np.ndarray)) and len(action) == 2:
            omega, start = action
            start = bool(start)
        else:
            omega, start = action, None
        if (type(omega) is not int and not is_integer(omega)) or not 0 <= int(omega) < n:
            raise OptionError(f"expected an option index in [0, {n}) (or (index, start)), got {action!r}")
        omega = int(omega)
        if start is None:
            start = self._running != omega
        elif not start and self._running != omega:
            name = self.options[omega].name
            raise OptionError(f"option {name!r} was told to continue but does not run "
                              f"(running: {self._running})")
        return omega, start

    def _check_some_available(self, terminated: bool) -> None:
        if not terminated and not self._available.any():
            raise OptionError(f"no option is available in state {_short(self._state)}; every "
                              "non-terminal state needs at least one (widen an initiation set)")


def _short(state: Any) -> str:
    text = repr(state)
    return text if len(text) <= 80 else text[:77] + "..."


class OptionFeaturesObservation(gym.Wrapper):
    """An :class:`OptionsWrapper`'s observations joined with what its options describe, as one
    ``Dict`` observation, for agents of other libraries that read only observations::

        env = OptionFeaturesObservation(OptionsWrapper(gym.make("oi/Exploration-v0"),
                                                        target_options))
        obs, info = env.reset(seed=0)
        obs["observation"], obs["option_features"], obs["option_available"]

    Keys: ``observation`` (the wrapped observation), ``option_features`` (``float32[n, d]``,
    ``info["option_features"]``) and ``option_available`` (``int8[n]``, the meta-policy's mask).
    ``info`` is passed on unchanged.

    Args:
        env: An :class:`OptionsWrapper` whose options describe themselves.

    Raises:
        ConfigError: ``env`` is not an OptionsWrapper, or its options have no features.
    """

    def __init__(self, env: OptionsWrapper) -> None:
        if not isinstance(env, OptionsWrapper):
            raise ConfigError(f"OptionFeaturesObservation wraps an OptionsWrapper, got {type(env).__name__}")
        if not env.describes:
            raise ConfigError(f"the options {list(env.options.names)} do not describe themselves "
                              "(no feature_names), so there are no option features to observe")
        super().__init__(env)
        n, d = len(env.options), env.options.n_features
        self.observation_space = spaces.Dict({
            "observation": env.observation_space,
            "option_features": spaces.Box(-np.inf, np.inf, (n, d), np.float32),
            "option_available": spaces.MultiBinary(n),
        })

    def _join(self, observation: Any, info: dict[str, Any]) -> dict[str, Any]:
        return {"observation": observation, "option_features": info["option_features"],
                "option_available": np.asarray(info["option_available"], dtype=np.int8)}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[Any, dict[str, Any]]:
        """Reset; the observation as a dict (see the class docstring)."""
        obs, info = self.env.reset(seed=seed, options=options)
        return self._join(obs, info), info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """One primitive step of option ``action`` (:meth:`OptionsWrapper.step`)."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._join(obs, info), reward, terminated, truncated, info
