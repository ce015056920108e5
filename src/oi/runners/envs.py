"""The environments a deep runner steps: creation from a run's config, seeding, options, auto-reset
and episode records.

Any registered Gymnasium environment with image observations works (``RunConfig.env_id``); the
exploration environment is the default. For Option-Interruption the options named by
``RunConfig.options`` run with the environments (:class:`oi.options.OptionBatch`: vectorised
where the options allow, else one :class:`oi.options.OptionsWrapper` per environment); for AC the
agent's primitive actions go to the environments directly.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np

from oi.agents.deep.actor import Choice
from oi.agents.deep.config import RunConfig
from oi.errors import ConfigError, MapError, OIError
from oi.options import OptionBatch
from oi.options.library import resolve_options


class EpisodeRecord(NamedTuple):
    """One finished episode of one worker (the rows of ``episodes.csv``).

    Attributes:
        worker: Worker (A3C) or environment (A2C) index.
        episode: The worker's episode count, from 1 (the x axis of Fig. 6).
        length: Steps in the episode.
        episode_return: Undiscounted sum of rewards.
        coverage: Fraction of the map covered at the end (``info["coverage"]``; NaN elsewhere).
        path_length: Distance travelled (``info["path_length"]``; NaN elsewhere).
        collisions: Collisions with obstacles (``info["collisions"]``; 0 elsewhere).
        success: The episode terminated (for exploration: the coverage threshold was reached).
    """

    worker: int
    episode: int
    length: int
    episode_return: float
    coverage: float
    path_length: float
    collisions: int
    success: bool


def env_factory(run: RunConfig) -> Callable[[], gym.Env]:
    """A function making one environment of ``run`` (``gymnasium.make`` of its id and kwargs).

    The first environment is made here, so that a bad id, map or setting fails at once.

    Raises:
        ConfigError: the id is not registered or its settings are refused; MapError: a bad map.
    """
    import oi  # noqa: F401  (registers the environments)

    kwargs = run.make_kwargs()

    def make() -> gym.Env:
        return gym.make(run.env_id, **kwargs)

    try:
        make().close()
    except OIError:
        raise
    except gym.error.Error as err:
        raise ConfigError(f"environment {run.env_id!r}: {err}") from None
    except (TypeError, ValueError) as err:
        raise ConfigError(f"environment {run.env_id!r} refused its settings {kwargs}: {err}") from None
    except FileNotFoundError as err:
        raise MapError(f"map {run.map_name!r} not found: {err}") from None
    return make


def env_seeds(master_seed: int, n: int, generation: int = 0) -> list[int]:
    """Independent reset seeds of ``n`` environments from the master seed.

    ``generation`` separates the seeds of a resumed run from those of the original start.
    """
    seq = np.random.SeedSequence([master_seed, generation, 0x0E])
    return [int(s.generate_state(1)[0]) for s in seq.spawn(n)]


class StepResult(NamedTuple):
    """What :meth:`EnvBatch.step` returns; arrays are over the B environments.

    Attributes:
        observation: ``uint8[B, ...]``, the next observations (a fresh episode's first one where
            an episode ended).
        available: ``bool[B, n]``: options available there (Option-Interruption; else None).
        option_finished: ``bool[B]``: the running option reached its natural end there (true
            where an episode was reset: no option runs).
        reward: ``float32[B]``.
        terminal: ``bool[B]``: the episode terminated.
        truncated: ``bool[B]``: the episode hit its step cap.
        final_observation: ``uint8[B, ...]``: the last observation of each ended episode (other
            rows: the next observation), for bootstrapping ``V`` at the cap.
        finished: The episodes that ended this step.
        features: ``float32[B, n, d]``: the options' descriptions of themselves at the next
            observations (where the batch asks for them; else None).
    """

    observation: np.ndarray
    available: np.ndarray | None
    option_finished: np.ndarray
    reward: np.ndarray
    terminal: np.ndarray
    truncated: np.ndarray
    final_observation: np.ndarray
    finished: list[EpisodeRecord]
    features: np.ndarray | None = None


def _number(info: dict[str, Any], key: str, default: float) -> float:
    value = info.get(key, default)
    try:
        return float(value)
    except (TypeError, ValueError):
        return default


class EnvBatch:
    """B environments stepped together with auto-reset (A2C; B = 1 for an A3C worker).

    Args:
        run: The run's config (environment, options, step cap).
        seeds: First reset seed of each environment; later resets continue its ``np_random``.
        options: Run the run's options (Option-Interruption) or take primitive actions (AC).
        features: Ask the options to describe themselves (agents with scored heads).
        worker_offset: Index of the first environment in episode records.
        episodes_done: Episodes each environment has already finished (when resuming).
        make_env: The environment factory (default: :func:`env_factory` of ``run``).
    """

    def __init__(
        self,
        run: RunConfig,
        seeds: list[int],
        *,
        options: bool,
        features: bool = False,
        worker_offset: int = 0,
        episodes_done: list[int] | None = None,
        make_env: Callable[[], gym.Env] | None = None,
    ) -> None:
        make = make_env if make_env is not None else env_factory(run)
        envs = [make() for _ in seeds]
        space = envs[0].observation_space
        if not isinstance(space, gym.spaces.Box):
            raise ConfigError(f"the deep agents need Box (image) observations; {run.env_id!r} has {space}")
        self.observation_shape = tuple(int(s) for s in space.shape)
        self.options: OptionBatch | None = None
        self.n_features = 0
        if options:
            factory = resolve_options(run.options)
            self.options = OptionBatch(envs, factory, vectorised=run.vectorised_options,
                                       features=features)
            self.n_choices = self.options.n_options
            self.n_features = self.options.n_features
        else:
            action_space = envs[0].action_space
            if not isinstance(action_space, gym.spaces.Discrete):
                raise ConfigError(f"AC needs a Discrete action space; {run.env_id!r} has {action_space}")
            self.n_choices = int(action_space.n)
        self.envs = envs
        self.seeds = seeds
        self.worker_offset = worker_offset
        n = len(seeds)
        self.episodes_done = list(episodes_done) if episodes_done is not None else [0] * n
        self.lengths = np.zeros(n, dtype=np.int64)
        self.returns = np.zeros(n, dtype=np.float64)
        self.observation = np.zeros((n, *self.observation_shape), dtype=np.uint8)
        self.option_finished = np.ones(n, dtype=bool)
        #: The ``info`` of each environment's last step (before an automatic reset).
        self.last_infos: list[dict[str, Any]] = [{} for _ in range(n)]

    def __len__(self) -> int:
        return len(self.envs)

    @property
    def available(self) -> np.ndarray | None:
        """``bool[B, n]``: the options available now (None for AC)."""
        return None if self.options is None else self.options.available.copy()

    @property
    def features(self) -> np.ndarray | None:
        """``float32[B, n, d]``: the options' descriptions of themselves now (None where not
        asked for, or the options have none)."""
        if self.options is None or not self.n_features:
            return None
        return self.options.features.copy()

    def _reset(self, i: int, seed: int | None) -> None:
        if self.options is not None:
            obs, _ = self.options.reset_one(i, seed=seed)
        else:
            obs, _ = self.envs[i].reset(seed=seed)
        self.observation[i] = obs
        self.option_finished[i] = True
        self.lengths[i] = 0
        self.returns[i] = 0.0

    def reset(self) -> np.ndarray:
        """Reset every environment with its seed; returns the observations."""
        for i, seed in enumerate(self.seeds):
            self._reset(i, seed)
        return self.observation.copy()

    def step(self, choice: Choice) -> StepResult:
        """Step every environment with what the actor chose; reset those whose episode ended."""
        n = len(self.envs)
        if self.options is not None:
            observations, reward, term, trunc, infos, finished_option = self.options.step(
                choice.choice, choice.option_start)
        else:
            observations, infos = [None] * n, [{}] * n
            reward, term, trunc = np.zeros(n), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
            for i, env in enumerate(self.envs):
                obs, r, te, tr, info = env.step(int(choice.choice[i]))
                observations[i], reward[i], term[i], trunc[i], infos[i] = obs, float(r), te, tr, info
            finished_option = np.ones(n, dtype=bool)
        self.last_infos = infos
        final = np.empty_like(self.observation)
        finished: list[EpisodeRecord] = []
        for i in range(n):
            final[i] = observations[i]
            self.observation[i] = observations[i]
            self.lengths[i] += 1
            self.returns[i] += reward[i]
            if term[i] or trunc[i]:
                info = infos[i]
                self.episodes_done[i] += 1
                finished.append(EpisodeRecord(
                    worker=self.worker_offset + i,
                    episode=self.episodes_done[i],
                    length=int(self.lengths[i]),
                    episode_return=float(self.returns[i]),
                    coverage=_number(info, "coverage", math.nan),
                    path_length=_number(info, "path_length", math.nan),
                    collisions=int(_number(info, "collisions", 0)),
                    success=bool(info.get("success", term[i])),
                ))
                self._reset(i, None)
            else:
                self.option_finished[i] = finished_option[i]
        return StepResult(
            self.observation.copy(),
            self.available,
            self.option_finished.copy(),
            reward.astype(np.float32),
            term & True,
            trunc & ~term,
            final,
            finished,
            self.features,
        )


class NetworkSpec(NamedTuple):
    """What the network of a run is built for.

    Attributes:
        n_choices: Options (Option-Interruption) or actions (AC).
        observation_shape: One observation's shape.
        n_features: ``d`` of the options' features (0 where not asked for or there are none).
    """

    n_choices: int
    observation_shape: tuple[int, ...]
    n_features: int


def network_spec(run: RunConfig, *, options: bool, features: bool = False) -> NetworkSpec:
    """The :class:`NetworkSpec` of a run's environments (``features``: for heads that read the
    options' features)."""
    batch = EnvBatch(run, [0], options=options, features=features)
    for env in batch.envs:
        env.close()
    return NetworkSpec(batch.n_choices, batch.observation_shape, batch.n_features)


def network_shape(run: RunConfig, *, options: bool) -> tuple[int, tuple[int, ...]]:
    """``(n_choices, observation_shape)`` of the network a run needs: the number of options
    (Option-Interruption) or of actions (AC), and the shape of one observation."""
    spec = network_spec(run, options=options)
    return spec.n_choices, spec.observation_shape
