"""Configuration of the exploration environment: one frozen dataclass, checked on construction."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from oi.envs.exploration.floorplan import DEFAULT_RESOLUTION, RESOLUTION_RANGE
from oi.envs.exploration.observation import parse_observation
from oi.envs.registration import EXPLORATION_MAX_EPISODE_STEPS
from oi.errors import ConfigError
from oi.utils.numbers import is_integer, is_real, plain_fields

#: The largest step cap of a scaled episode: the cap ``oi/Exploration-v0`` is registered with
#: (``env.spec.max_episode_steps``).
MAX_EPISODE_STEPS: int = EXPLORATION_MAX_EPISODE_STEPS
#: The largest step cap one may set (``max_steps``): an episode keeps its path, a pose per step.
MAX_STEP_CAP: int = 1_000_000


@dataclass(frozen=True)
class ExplorationConfig:
    """Every tunable of :class:`oi.envs.exploration.env.ExplorationEnv`.

    The reward is the paper's Eq. 8 (Li et al. 2018, Sec. IV-B): ``s_t * c_s + p_time`` on a step
    without collision (``s_t`` = free pixels newly seen), ``p_collision`` on a collision, and
    ``r_success`` added on the step that completes the exploration.

    Attributes:
        resolution: Map raster resolution, pixels per metre.
        robot_radius: Radius of the disk robot, metres.
        step_length: Length of every move, metres (rounded to whole pixels; default 0.5 m, more
            than the robot's 0.4 m diameter).
        laser_range: Range of the 2D laser, metres.
        laser_fov: Field of view of the laser, degrees, centred on the heading (360 = all round).
        laser_resolution: Angle between two beams, degrees.
        area_reward: ``c_s``: reward per newly seen free pixel (1/256: one per square metre at
            16 px/m).
        time_penalty: ``p_time``: added on every step without collision.
        collision_penalty: ``p_collision``: the reward of a step that collides.
        success_reward: ``r_success``: added when the coverage threshold is reached.
        coverage_threshold: Fraction of the reachable free area that counts as "all explored".
        max_steps: Step cap: the episode is truncated after this many steps. ``None`` (the
            default): the cap grows with the map, ``steps_per_m2`` steps per square metre of the
            episode's reachable free area, at least ``min_steps``, at most
            :data:`MAX_EPISODE_STEPS` (see :meth:`step_cap`).
        steps_per_m2: Steps of the scaled cap per square metre of reachable free area (8: about
            four times what the nearest-frontier explorer needs).
        min_steps: Smallest scaled cap.
        observation: What the network sees: ``"paper"`` (the paper's 80 x 80 patch, as
            ``(1, 80, 80)``), channel names joined by ``+`` (``"paper+global+trail"``), or
            ``"paper-2d"`` (the patch as ``(80, 80)``); see
            :mod:`oi.envs.exploration.observation`.
    """

    resolution: float = DEFAULT_RESOLUTION
    robot_radius: float = 0.2
    step_length: float = 0.5
    laser_range: float = 2.0
    laser_fov: float = 360.0
    laser_resolution: float = 1.0
    area_reward: float = 1.0 / 256.0
    time_penalty: float = -0.05
    collision_penalty: float = -0.5
    success_reward: float = 10.0
    coverage_threshold: float = 0.95
    max_steps: int | None = None
    steps_per_m2: float = 8.0
    min_steps: int = 1000
    observation: str = "paper"

    def __post_init__(self) -> None:
        plain_fields(self)
        for name, value in asdict(self).items():
            if name == "observation" or (name == "max_steps" and value is None):
                continue
            if not is_real(value):
                raise ConfigError(f"{name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ConfigError(f"{name} must be finite, got {value!r}")
        lo, hi = RESOLUTION_RANGE
        _check(lo <= self.resolution <= hi, "resolution", self.resolution, f"in [{lo:g}, {hi:g}] px/m")
        _check(self.robot_radius > 0, "robot_radius", self.robot_radius, "> 0 m")
        _check(self.step_length > 0, "step_length", self.step_length, "> 0 m")
        _check(self.step_pixels >= 1, "step_length", self.step_length, "at least one pixel")
        _check(self.step_pixels <= 64, "step_length", self.step_length, "at most 64 pixels")
        _check(self.laser_range > 0, "laser_range", self.laser_range, "> 0 m")
        _check(self.range_pixels <= 256, "laser_range", self.laser_range, "at most 256 pixels")
        _check(0 < self.laser_fov <= 360, "laser_fov", self.laser_fov, "in (0, 360] degrees")
        _check(
            0 < self.laser_resolution <= min(self.laser_fov, 90),
            "laser_resolution",
            self.laser_resolution,
            "in (0, min(laser_fov, 90)] degrees",
        )
        _check(
            0 < self.coverage_threshold <= 1,
            "coverage_threshold",
            self.coverage_threshold,
            "in (0, 1]",
        )
        _check(
            self.max_steps is None or (is_integer(self.max_steps) and 1 <= self.max_steps <= MAX_STEP_CAP),
            "max_steps",
            self.max_steps,
            f"an integer in [1, {MAX_STEP_CAP}] or None (scaled with the map)",
        )
        _check(self.steps_per_m2 > 0, "steps_per_m2", self.steps_per_m2, "> 0")
        _check(
            is_integer(self.min_steps) and 1 <= self.min_steps <= MAX_EPISODE_STEPS,
            "min_steps",
            self.min_steps,
            f"an integer in [1, {MAX_EPISODE_STEPS}]",
        )
        parse_observation(self.observation)

    def step_cap(self, reachable_m2: float) -> int:
        """The episode's step cap: ``max_steps``, or scaled with the reachable free area.

        ``min(MAX_EPISODE_STEPS, max(min_steps, ceil(steps_per_m2 * reachable_m2)))`` when
        ``max_steps`` is None: 1,000 steps on the default map (98 m²), 3,222 on the 403 m²
        villa, 10,000 (the registered cap) from 1,250 m² on.
        """
        if self.max_steps is not None:
            return self.max_steps
        scaled = math.ceil(self.steps_per_m2 * reachable_m2 - 1e-9)
        return min(MAX_EPISODE_STEPS, max(self.min_steps, scaled))

    @property
    def step_pixels(self) -> int:
        """Move length in pixels."""
        return round(self.step_length * self.resolution)

    @property
    def radius_pixels(self) -> float:
        """Robot radius in pixels."""
        return self.robot_radius * self.resolution

    @property
    def range_pixels(self) -> float:
        """Laser range in pixels."""
        return self.laser_range * self.resolution

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> ExplorationConfig:
        """Build from keyword arguments, naming any unknown one.

        Raises:
            ConfigError: an unknown keyword or a bad value.
        """
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise ConfigError(f"unknown exploration option(s) {unknown}; expected some of {sorted(known)}")
        return cls(**kwargs)


def _check(ok: bool, name: str, value: Any, expected: str) -> None:
    if not ok:
        raise ConfigError(f"{name} must be {expected}, got {value!r}")
