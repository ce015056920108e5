"""The indoor exploration environment of the paper's Sec. IV-B, as a Gymnasium environment."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from oi.envs.exploration.builtin import DEFAULT_MAP
from oi.envs.exploration.config import ExplorationConfig
from oi.envs.exploration.constants import PATCH_SIZE
from oi.envs.exploration.kernels import advance
from oi.envs.exploration.maps import HouseDistribution, MapSource, map_source
from oi.envs.exploration.observation import (
    TARGET_RANKS,
    draw_robot,
    draw_targets,
    global_position,
    observation_shape,
    parse_observation,
    shrink_known,
)
from oi.envs.exploration.raycast import build_ray_tree
from oi.envs.exploration.rendering import render_frame
from oi.envs.exploration.state import ExplorationState
from oi.envs.exploration.world import World, disk_offsets
from oi.errors import ConfigError
from oi.planning.bfs import MOVES
from oi.planning.targets import FrontierPlanner
from oi.utils.numbers import is_integer


class ExplorationEnv(gym.Env[np.ndarray, np.int64]):
    """A range-sensing disk robot explores an unknown indoor floor plan.

    **Description.** The robot (a disk, radius 0.2 m) starts at a random collision-free pose in a
    floor plan (a built-in generated house, or a HouseExpo JSON, PNG or text map file; with
    ``maps``, a new generated house or a file drawn from a folder every episode). Every step
    it moves a fixed length (0.5 m) up, down, left or right in the map frame; the whole swept path
    is checked and on a collision it stays where it was. After every move a 2D laser (2 m range,
    360 degrees, 1 degree between beams) reveals free space and obstacles. The task is to see the
    whole reachable free area with a short path (Li et al. 2018, Sec. IV-B).

    **Actions.** ``Discrete(4)``: 0 up (decreasing row), 1 down, 2 left, 3 right, in the order of
    :data:`oi.planning.bfs.MOVES`. ``info["action_mask"]`` says which moves are collision-free.

    **Observation.** ``Box(0, 255, (C, 80, 80), uint8)``, channel first; with the default
    ``observation="paper"``, ``C = 1``: the patch of the known map centred at the robot (the
    robot's pixel is ``(0, 40, 40)``): ``FREE`` 255, ``UNKNOWN`` 128, ``OBSTACLE`` 0; the robot's
    disk is drawn ``ROBOT`` 64 with a line ``ROBOT_HEADING`` 192 from its centre toward its
    heading, the direction of its last move. Beyond the edge of the map the patch reads
    ``OBSTACLE``. Extra channels (``"paper+global+trail"``): :mod:`oi.envs.exploration.observation`.

    **Reward.** Eq. 8 of the paper: ``c_s * s_t + p_time`` on a step without collision (``s_t``:
    free pixels newly seen), ``p_collision`` on a collision, plus ``r_success`` on the first
    collision-free step after which the coverage threshold is reached. Defaults: ``c_s = 1/256``
    (1 per square metre at 16 px/m), ``p_time = -0.05``, ``p_collision = -0.5``, ``r_success = 10``.

    **Termination.** Terminated (success) on the first collision-free step after which the seen
    free area is at least ``coverage_threshold`` (0.95) of the reachable free area (if the reset's
    scan alone reaches it, on the first collision-free step); truncated after the episode's step
    cap, ``max_steps`` or, by default, 8 steps per square metre of the reachable free area (at
    least 1,000, at most 10,000: :meth:`ExplorationConfig.step_cap`). ``step`` before ``reset``
    raises :class:`gymnasium.error.ResetNeeded`.

    **Registered ids.** ``oi/Exploration-v0`` (``max_episode_steps=10000``, the largest scaled cap).

    Args:
        map_name: A built-in map name or alias (:data:`oi.envs.exploration.BUILTIN_MAPS`,
            :data:`oi.envs.exploration.world.MAP_ALIASES`) or a map file path; default
            ``"apartment"``.
        maps: Instead of ``map_name``, a map per episode: ``"generated"`` (a new house each
            reset, :class:`oi.envs.exploration.maps.HouseDistribution` for other sizes and room
            counts) or a folder of map files (see :mod:`oi.envs.exploration.maps`).
        render_mode: ``None`` or ``"rgb_array"``.
        **config: Fields of :class:`oi.envs.exploration.config.ExplorationConfig`.
    """

    # Gymnasium declares ``metadata`` as an instance attribute, so it cannot be a ClassVar here.
    metadata = {"render_modes": ["rgb_array"], "render_fps": 8}  # noqa: RUF012

    def __init__(
        self,
        map_name: str | os.PathLike[str] | None = None,
        *,
        maps: str | os.PathLike[str] | HouseDistribution | None = None,
        render_mode: str | None = None,
        **config: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self.config = ExplorationConfig.from_kwargs(**config)
        cfg = self.config
        self._source: MapSource = map_source(
            map_name, maps, cfg.resolution, cfg.radius_pixels, cfg.step_pixels, DEFAULT_MAP
        )
        self._laser = (cfg.range_pixels, cfg.laser_fov, cfg.laser_resolution)
        self._tree = build_ray_tree(*self._laser)
        self._step_pixels = cfg.step_pixels
        body = disk_offsets(cfg.radius_pixels)
        self._body_row = np.ascontiguousarray(body[:, 0])
        self._body_col = np.ascontiguousarray(body[:, 1])
        reach = np.arange(int(np.floor(cfg.radius_pixels)) + 1)
        self._head_row = np.array([reach * dr for dr, _ in MOVES], dtype=np.int64)
        self._head_col = np.array([reach * dc for _, dc in MOVES], dtype=np.int64)
        self._channels = parse_observation(cfg.observation)
        #: The frontier targets of the current moment, kept up to date incrementally; the
        #: ``targets`` channel draws them, and the planner options of this environment share it
        #: (:func:`oi.options.library.planners.planner_options`), so they are computed once.
        self.frontier_planner = FrontierPlanner()
        self.observation_space = spaces.Box(0, 255, shape=observation_shape(cfg.observation), dtype=np.uint8)
        self.action_space = spaces.Discrete(4)
        self._scan_reach = int(max(np.abs(self._tree.d_row).max(), np.abs(self._tree.d_col).max())) + 1
        self._patch = np.empty((PATCH_SIZE, PATCH_SIZE), dtype=np.uint8)
        self._global = np.zeros((PATCH_SIZE, PATCH_SIZE), dtype=np.uint8)
        self._state = np.zeros(3, dtype=np.int64)
        self._mask = np.zeros(4, dtype=np.bool_)
        self._seen_free = 0
        self._reachable = 1
        self._region = 1
        self._max_steps = 1
        self._steps = 0
        self._collisions = 0
        self._moves = 0
        self._success = False
        self._episode = -1
        self._path: list[tuple[int, int]] = []
        self._use_world(self._source.first())

    def _use_world(self, world: World) -> None:
        """Make ``world`` the map of the next episode (buffers follow its shape)."""
        self.world = world
        self.map_name = self._source.describe() if not self._source.varies else world.plan.name
        self._known = world.known_template.copy()
        self._trail = np.zeros(world.plan.shape, dtype=bool)
        self._trail_layer = np.zeros(world.padded_shape, dtype=np.uint8)

    # ------------------------------------------------------------------ gymnasium API

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode at a random collision-free pose (or ``options["start"]``).

        Args:
            seed: Seeds ``self.np_random`` (the start pose and heading are drawn from it).
            options: Optional ``{"start": (row, col), "heading": int}`` in map pixels (unpadded).
        """
        super().reset(seed=seed)
        if self._source.varies:  # the map is drawn first, then the start: one seed, one episode
            self._use_world(self._source.draw(self.np_random))
        world = self.world
        width = world.padded_shape[1]
        flat = int(world.start_cells[self.np_random.integers(world.start_cells.size)])
        row, col = divmod(flat, width)
        heading = int(self.np_random.integers(4))
        if options:
            row, col, heading = self._start_from_options(options, row, col, heading)
        np.copyto(self._known, world.known_template)
        self._state[:] = (row, col, heading)
        self._steps = self._collisions = self._moves = 0
        self._success = False
        self._episode += 1
        self._path = [(row, col)]
        self._trail[:] = False
        m = world.margin
        self._trail[row - m, col - m] = True
        if "trail" in self._channels:
            self._trail_layer[:] = 0
            self._trail_layer[row, col] = 255
        _, new = self._advance(-1)
        self._seen_free = int(new)
        self._reachable = self.world.seeable_free(row, col, self._tree, self._laser)
        self._region = max(self.world.region_free(row, col), 1)
        self._max_steps = self.config.step_cap(self._reachable / self.config.resolution**2)
        if "global" in self._channels:
            h, w = world.plan.shape
            shrink_known(self._known, m, h, w, self._global, 0, h, 0, w)
        return self._observation(), self._info(int(new), False)

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """Move one step (see the class docstring for reward and termination)."""
        if self._episode < 0:
            raise ResetNeeded("call reset() before step(): the environment has no episode yet")
        a = int(action)
        if not 0 <= a < 4:
            raise ConfigError(f"action must be 0 (up), 1 (down), 2 (left) or 3 (right), got {action!r}")
        cfg = self.config
        collided, new = self._advance(a)
        self._steps += 1
        if collided:
            self._collisions += 1
            reward = cfg.collision_penalty
        else:
            self._moves += 1
            self._seen_free += new
            (r0, c0), r1, c1 = self._path[-1], int(self._state[0]), int(self._state[1])
            self._path.append((r1, c1))
            m = self.world.margin
            rows, cols = slice(min(r0, r1), max(r0, r1) + 1), slice(min(c0, c1), max(c0, c1) + 1)
            self._trail[rows.start - m : rows.stop - m, cols.start - m : cols.stop - m] = True
            if "trail" in self._channels:
                self._trail_layer[rows, cols] = 255
            if "global" in self._channels:
                h, w = self.world.plan.shape
                reach = self._scan_reach
                shrink_known(self._known, m, h, w, self._global, r1 - m - reach, r1 - m + reach + 1,
                             c1 - m - reach, c1 - m + reach + 1)
            reward = cfg.area_reward * new + cfg.time_penalty
        terminated = False
        # Success needs a collision-free step: a collision never earns r_success, even when the
        # reset alone already saw enough (the next collision-free step then completes it).
        if not collided and not self._success and self.coverage >= cfg.coverage_threshold:
            self._success = terminated = True
            reward += cfg.success_reward
        truncated = not terminated and self._steps >= self._max_steps
        return self._observation(), float(reward), terminated, truncated, self._info(int(new), bool(collided))

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """An RGB frame of the true map, what is known, the path and the robot (``rgb_array``)."""
        if self.render_mode != "rgb_array":
            return None
        return self.frame()

    def frame(self, scale: int = 2) -> np.ndarray:
        """``uint8[H * scale, W * scale, 3]``: the true map, what is known, the path, the robot."""
        return render_frame(
            self.world.plan.occupied, self.known_map, self._trail, self.robot_cell, self.heading,
            self.world.footprint, scale,
        )

    # ------------------------------------------------------------------ robot's view

    def action_mask(self) -> np.ndarray:
        """``bool[4]``: which moves are collision-free from the current pose (a copy)."""
        return self._mask.copy()

    def option_state(self) -> ExplorationState:
        """What an existing method reads to act: the known map, the pose, the obstacle sensing.

        Options (:class:`oi.options.OptionsWrapper`) and classic explorers read this, not the
        network's observation; the arrays are read-only views, valid until the next step.
        """
        mask = self._mask.view()
        mask.flags.writeable = False
        return ExplorationState(
            known=self.known_map,
            cell=self.robot_cell,
            heading=self.heading,
            action_mask=mask,
            trail=self.trail,
            step_pixels=self._step_pixels,
            footprint=self.world.footprint,
            laser_range=self.config.range_pixels,
            resolution=self.config.resolution,
            episode=self._episode,
            steps=self._steps,
            laser_resolution=self.config.laser_resolution,
        )

    def snapshot(self) -> ExplorationSnapshot:
        """A copy of the episode's state (for planners that simulate, e.g. the lookahead explorer).

        :meth:`restore` puts the environment back exactly there: known map, pose, counters,
        trail, path and the random generator.
        """
        return ExplorationSnapshot(
            world=self.world,
            arrays={
                name: getattr(self, name).copy()
                for name in ("_known", "_state", "_mask", "_trail", "_trail_layer", "_global", "_patch")
            },
            counters=(
                self._seen_free, self._reachable, self._region, self._max_steps, self._steps,
                self._collisions, self._moves, self._success, self._episode,
            ),
            path=list(self._path),
            rng_state=self.np_random.bit_generator.state,
        )

    def restore(self, snapshot: ExplorationSnapshot) -> None:
        """Return to the state of ``snapshot`` (taken from this environment)."""
        if snapshot.world is not self.world:
            self._use_world(snapshot.world)
        for name, array in snapshot.arrays.items():
            np.copyto(getattr(self, name), array)
        (
            self._seen_free, self._reachable, self._region, self._max_steps, self._steps,
            self._collisions, self._moves, self._success, self._episode,
        ) = snapshot.counters
        self._path = list(snapshot.path)
        self.np_random.bit_generator.state = snapshot.rng_state

    def move_is_free(self, action: int) -> bool:
        """Whether move ``action`` is collision-free from the current pose."""
        return bool(self._mask[action])

    @property
    def max_steps(self) -> int:
        """The step cap of the current episode (see :meth:`ExplorationConfig.step_cap`)."""
        return self._max_steps

    @property
    def coverage(self) -> float:
        """Fraction of the reachable free area seen so far."""
        return self._seen_free / self._reachable

    @property
    def reachable_free(self) -> int:
        """Free pixels the laser can see from the poses reachable from this episode's start.

        The robot moves on the lattice of whole steps through its start pose; this is the union
        of what the laser sees from every pose of that lattice it can reach (from every heading
        when the field of view is narrow), the area coverage is measured against.
        """
        return self._reachable

    @property
    def reachable_fraction(self) -> float:
        """Reachable free area over all free pixels of the start's 4-connected free region.

        Below 1 where doors or gaps let the laser see only part of the region from the poses the
        robot can reach on its lattice (see ``docs/exploration.md``, "Reachable free area").
        """
        return self._reachable / self._region

    @property
    def known_map(self) -> np.ndarray:
        """The known map (``FREE``, ``UNKNOWN``, ``OBSTACLE``) over the map, unpadded; a view."""
        m = self.world.margin
        view = self._known[m:-m, m:-m]
        view.flags.writeable = False
        return view

    @property
    def robot_cell(self) -> tuple[int, int]:
        """The robot's pixel ``(row, col)`` in map coordinates (unpadded)."""
        m = self.world.margin
        return int(self._state[0]) - m, int(self._state[1]) - m

    @property
    def heading(self) -> int:
        """Direction of the last move (an action index)."""
        return int(self._state[2])

    @property
    def step_pixels(self) -> int:
        """Move length in pixels."""
        return self._step_pixels

    @property
    def path(self) -> list[tuple[int, int]]:
        """Robot pixels visited this episode, in map coordinates (unpadded)."""
        m = self.world.margin
        return [(r - m, c - m) for r, c in self._path]

    @property
    def trail(self) -> np.ndarray:
        """``bool[H, W]``: map pixels the robot's centre has passed over this episode; a view."""
        view = self._trail.view()
        view.flags.writeable = False
        return view

    @property
    def elapsed_steps(self) -> int:
        """Steps taken since the last reset."""
        return self._steps

    @property
    def episode_index(self) -> int:
        """Resets so far, minus one: identifies the current episode."""
        return self._episode

    # ------------------------------------------------------------------ internals

    def _observation(self) -> np.ndarray:
        """The observation of the current state, channels in the order of the setting."""
        if not self._channels:  # "paper-2d"
            return self._patch.copy()
        obs = np.empty((len(self._channels), PATCH_SIZE, PATCH_SIZE), dtype=np.uint8)
        row, col = int(self._state[0]), int(self._state[1])
        half = PATCH_SIZE // 2
        for k, name in enumerate(self._channels):
            if name == "paper":
                obs[k] = self._patch
            elif name == "trail":
                obs[k] = self._trail_layer[row - half : row + half, col - half : col + half]
            elif name == "global":
                obs[k] = self._global
                draw_robot(obs[k], global_position(self.robot_cell, self.world.plan.shape))
            else:
                draw_targets(obs[k], self._ranked_targets(), self.robot_cell, self.world.plan.shape)
        return obs

    def _ranked_targets(self) -> np.ndarray:
        """``int64[k, 2]``: the best targets by gain / distance, best first (at most 4)."""
        planner = self.frontier_planner
        view = planner.prepare(self.option_state().view())
        return planner.targets(view).cells[planner.order(view)[:TARGET_RANKS]]

    def _advance(self, action: int) -> tuple[bool, int]:
        tree = self._tree
        world = self.world
        return advance(  # type: ignore[no-any-return]
            world.occupied,
            world.pose_free,
            self._known,
            tree.d_row,
            tree.d_col,
            tree.skip,
            tree.bounds,
            self._state,
            action,
            self._step_pixels,
            self._mask,
            self._patch,
            self._body_row,
            self._body_col,
            self._head_row,
            self._head_col,
        )

    def _info(self, new: int, collided: bool) -> dict[str, Any]:
        return {
            "action_mask": self._mask.copy(),
            "coverage": self.coverage,
            "path_length": self._moves * self._step_pixels / self.config.resolution,
            "collisions": self._collisions,
            "success": self._success,
            "new_area": new,
            "collided": collided,
            "steps": self._steps,
            "reachable_fraction": self.reachable_fraction,
            "max_steps": self._max_steps,
        }

    def _start_from_options(
        self, options: dict[str, Any], row: int, col: int, heading: int
    ) -> tuple[int, int, int]:
        unknown = sorted(set(options) - {"start", "heading"})
        if unknown:
            raise ConfigError(f"unknown reset option(s) {unknown}; expected 'start' and/or 'heading'")
        m = self.world.margin
        if "start" in options:
            start = options["start"]
            try:
                r, c = start
            except (TypeError, ValueError):
                r = c = None
            if not (_is_integer(r) and _is_integer(c)):
                raise ConfigError(f"reset option 'start' must be (row, col) of integers, got {start!r}")
            r, c = int(r), int(c)
            h, w = self.world.plan.shape
            if not (0 <= r < h and 0 <= c < w and self.world.pose_free[r + m, c + m]):
                raise ConfigError(
                    f"reset option 'start' {(r, c)} is not a collision-free pose of map "
                    f"{self.map_name!r} ({h} x {w} pixels)"
                )
            row, col = r + m, c + m
        if "heading" in options:
            value = options["heading"]
            if not (_is_integer(value) and 0 <= int(value) < 4):
                raise ConfigError(
                    f"reset option 'heading' must be an integer in 0..3 (an action index), got {value!r}"
                )
            heading = int(value)
        return row, col, heading


@dataclass(frozen=True)
class ExplorationSnapshot:
    """The state of an episode, from :meth:`ExplorationEnv.snapshot` (copies, not views)."""

    world: World
    arrays: dict[str, np.ndarray]
    counters: tuple[Any, ...]
    path: list[tuple[int, int]]
    rng_state: Mapping[str, Any]


def _is_integer(value: Any) -> bool:
    """A Python or NumPy integer, not a bool (``1.7`` or ``"x"`` are not silently truncated)."""
    return is_integer(value)
