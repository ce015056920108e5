"""Options over a batch of B environments: the general path and the vectorised fast path.

:class:`OptionBatch` runs one :class:`oi.options.wrapper.OptionsWrapper` per environment (any
options, stateful ones included, correct by construction). Options that can be written as array
operations over the batch (the four move options of the exploration task) may also provide a
:class:`VectorisedOptions` (``OptionSet(..., vectorised=...)``): the batch then steps the raw
environments and computes every option decision with NumPy, with no per-step Python loop over
options. ``tests/options/test_batched.py`` shows both paths give the same trajectories.

Both paths have one interface: ``reset_one(i)`` and ``step(option, start) -> (observations,
rewards, terminated, truncated, infos, finished)`` over the batch, with the new masks in
:attr:`OptionBatch.available` and, where the options describe themselves, their descriptions in
:attr:`OptionBatch.features` (``float32[B, n, d]``, as the wrapper's ``info["option_features"]``).
An environment whose episode ended is *not* reset here: the runner
that owns the batch decides (:mod:`oi.runners.envs`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from oi.errors import ConfigError
from oi.options.option import OptionError, OptionSet
from oi.options.wrapper import OptionsWrapper, build_options


class VectorisedOptions(ABC):
    """The same options as an :class:`OptionSet`, as array operations over B environments.

    The option state of each environment is read from its step ``info[state_key]`` (stacked into
    an array over the batch); everything else is NumPy.
    """

    #: The ``info`` entry the vectorised options read (stacked over the batch).
    state_key: str = ""
    #: ``d`` of :meth:`features` (0: not implemented; a batch of options that describe
    #: themselves then runs the general path).
    n_features: int = 0

    @abstractmethod
    def available(self, state: np.ndarray) -> np.ndarray:
        """``bool[B, n]``: ``I_ω`` minus finished, in each environment's state."""

    @abstractmethod
    def actions(self, state: np.ndarray, option: np.ndarray) -> np.ndarray:
        """``int64[B]``: ``π_ω(s)`` of each environment's option."""

    @abstractmethod
    def finished(self, state: np.ndarray, option: np.ndarray, steps: np.ndarray) -> np.ndarray:
        """``bool[B]``: each option's natural end in the new state, after ``steps`` steps."""

    def features(self, state: np.ndarray, running: np.ndarray) -> np.ndarray:
        """``float32[B, n, d]``: every option's description of itself (the same values as the
        options' ``features``), given the running option of each environment (-1: none).
        Rows of options that are neither available nor running are zeroed by the batch."""
        raise NotImplementedError(f"{type(self).__name__} does not describe its options")


class OptionBatch:
    """B environments driven by options (see the module docstring).

    Args:
        envs: The environments (unwrapped by options).
        options: An :class:`OptionSet` or a factory ``env -> OptionSet``, built once per
            environment.
        vectorised: Use the option set's vectorised implementation where it has one (True), or
            always the general per-environment path (False).
        features: Ask the options to describe themselves (:attr:`features`), where they do.

    Attributes:
        available: ``bool[B, n]``: the options available in each environment now.
        features: ``float32[B, n, d]``: the options' descriptions of themselves now (``d`` =
            :attr:`n_features`, 0 where the options do not describe themselves or ``features``
            is False).
    """

    def __init__(self, envs: Sequence[gym.Env], options: OptionSet | Callable[[gym.Env], OptionSet],
                 *, vectorised: bool = True, features: bool = True) -> None:
        if not envs:
            raise ConfigError("an OptionBatch needs at least one environment")
        sets = [build_options(options, env) for env in envs]
        self.names = sets[0].names
        self.n_options = len(self.names)
        self.feature_names = sets[0].feature_names if features else ()
        self.n_features = len(self.feature_names)
        self.vector: VectorisedOptions | None = sets[0].vectorised if vectorised else None
        if self.vector is not None and self.n_features and self.vector.n_features != self.n_features:
            self.vector = None  # its twin does not describe the options: the general path does
        if self.vector is not None:
            self.envs: list[gym.Env] = list(envs)
            self._state = np.zeros(0)
        else:
            self.envs = [OptionsWrapper(env, s, features=features)
                         for env, s in zip(envs, sets, strict=True)]
        B = len(self.envs)
        self.running = np.full(B, -1, dtype=np.int64)
        self.steps = np.zeros(B, dtype=np.int64)
        self.available = np.zeros((B, self.n_options), dtype=bool)
        self.features = np.zeros((B, self.n_options, self.n_features), dtype=np.float32)

    def __len__(self) -> int:
        return len(self.envs)

    @property
    def is_vectorised(self) -> bool:
        """Whether the options run as array operations."""
        return self.vector is not None

    def reset_one(self, index: int, *, seed: int | None = None,
                  options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Reset environment ``index``; returns its observation and info."""
        obs, info = self.envs[index].reset(seed=seed, options=options)
        self.running[index], self.steps[index] = -1, 0
        if self.vector is not None:
            row = np.asarray(info[self.vector.state_key])
            if self._state.shape[:1] != (len(self.envs),):
                self._state = np.zeros((len(self.envs), *row.shape), dtype=row.dtype)
            self._state[index] = row
            self.available[index] = self.vector.available(self._state[index : index + 1])[0]
            if self.n_features:
                rows = self.vector.features(self._state[index : index + 1], self.running[index : index + 1])
                self.features[index] = rows[0] * self.available[index, :, None]
        else:
            self.available[index] = info["option_available"]
            if self.n_features:
                self.features[index] = info["option_features"]
        if not self.available[index].any():
            raise OptionError(f"no option is available at the start of environment {index}")
        return obs, info

    def step(self, option: np.ndarray, start: np.ndarray) -> tuple[
            list[Any], np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]], np.ndarray]:
        """One primitive step of each environment's option.

        Args:
            option: ``int64[B]`` the option of each environment.
            start: ``bool[B]`` it starts on this step (chosen anew).

        Returns:
            ``(observations, rewards, terminated, truncated, infos, finished)``; ``finished`` is
            ``bool[B]``, each option's natural end in the new state. :attr:`available` holds
            the new masks.
        """
        option = np.asarray(option, dtype=np.int64)
        start = np.asarray(start, dtype=bool)
        B = len(self.envs)
        rewards = np.zeros(B)
        terminated = np.zeros(B, dtype=bool)
        truncated = np.zeros(B, dtype=bool)
        observations: list[Any] = [None] * B
        infos: list[dict[str, Any]] = [{}] * B
        if self.vector is not None:
            bad = start & ~self.available[np.arange(B), option]
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                raise OptionError(f"option {self.names[option[i]]!r} is not available in "
                                  f"environment {i}")
            self.steps = np.where(start, 0, self.steps)
            actions = self.vector.actions(self._state, option)
            for i, env in enumerate(self.envs):
                obs, r, term, trunc, info = env.step(int(actions[i]))
                observations[i], rewards[i], infos[i] = obs, float(r), info
                terminated[i], truncated[i] = term, trunc
                self._state[i] = info[self.vector.state_key]
            self.steps += 1
            finished = self.vector.finished(self._state, option, self.steps)
            self.available = self.vector.available(self._state)
            self.available[terminated | truncated] = False  # as the wrapper: nothing after the end
            if self.n_features:
                running = np.where(finished | terminated | truncated, -1, option)
                asked = self.available | (running[:, None] == np.arange(self.n_options))
                self.features = self.vector.features(self._state, running) * asked[:, :, None]
        else:
            finished = np.zeros(B, dtype=bool)
            for i, env in enumerate(self.envs):
                obs, r, term, trunc, info = env.step((int(option[i]), bool(start[i])))
                observations[i], rewards[i], infos[i] = obs, float(r), info
                terminated[i], truncated[i] = term, trunc
                finished[i] = info["option_finished"]
                self.available[i] = info["option_available"]
                if self.n_features:
                    self.features[i] = info["option_features"]
            self.steps = np.where(start, 1, self.steps + 1)
        self.running = np.where(finished, -1, option)
        return observations, rewards, terminated, truncated, infos, finished
