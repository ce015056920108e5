"""The static world of an episode: the padded map, where the robot fits, where it starts.

Everything here is computed once per (map, resolution, robot) and shared, read-only, by every
environment that uses it. The map is padded with a margin of obstacle (``margin`` pixels on every
side, at least half the observation patch) so that the compiled step never indexes outside an
array. In the known map that margin is pre-filled with ``OBSTACLE``: beyond the edge of the map an
observation shows obstacle.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from oi.envs.exploration.builtin import BUILTIN_SPECS, builtin_layout
from oi.envs.exploration.constants import OBSTACLE, PATCH_SIZE, UNKNOWN
from oi.envs.exploration.floorplan import FloorPlan, rasterise
from oi.envs.exploration.formats import read_map_file
from oi.envs.exploration.generator import house_for_seed
from oi.envs.exploration.kernels import component_view, lattice_components
from oi.envs.exploration.raycast import RayTree
from oi.errors import MapError
from oi.planning.kernels import label_components, pose_unsafe
from oi.planning.view import disk_half_widths

#: A start pose must lie on a lattice component with at least this share of the poses of the
#: largest lattice component (see :func:`_start_cells`).
START_SHARE: float = 0.9


@dataclass(frozen=True)
class World:
    """A map prepared for the simulator.

    Attributes:
        plan: The floor plan (unpadded).
        margin: Padding on every side, pixels.
        occupied: ``bool[H + 2m, W + 2m]``: the true map, padded with obstacle.
        pose_free: ``bool[H + 2m, W + 2m]``: the robot's disk fits when centred here.
        known_template: ``uint8[...]``: the known map at the start of an episode: ``UNKNOWN`` on the
            map, ``OBSTACLE`` in the margin.
        start_cells: ``int64[K]``: flat indices (padded) of the start poses: the poses of the
            lattice components with at least :data:`START_SHARE` of the poses of the largest
            (in the 4-connected region where the robot fits that holds the largest).
        free_region: Free pixels in the 4-connected free region that holds the start poses.
        footprint: ``int64[n, 2]``: pixel offsets covered by the robot's disk.
        step_pixels: Move length the world was prepared for.
        free_labels: ``int64[H + 2m, W + 2m]``: 4-connected free region of every pixel (-1 off).
        free_sizes: ``int64[n]``: free pixels of every region.
    """

    plan: FloorPlan
    margin: int
    occupied: np.ndarray
    pose_free: np.ndarray
    known_template: np.ndarray
    start_cells: np.ndarray
    free_region: int
    footprint: np.ndarray
    step_pixels: int
    free_labels: np.ndarray = field(
        repr=False, compare=False, default_factory=lambda: np.zeros((0, 0), np.int64)
    )
    free_sizes: np.ndarray = field(repr=False, compare=False, default_factory=lambda: np.zeros(0, np.int64))
    _views: dict[tuple[object, ...], tuple[np.ndarray, list[int]]] = field(
        default_factory=dict, repr=False, compare=False
    )

    def region_free(self, row: int, col: int) -> int:
        """Free pixels of the 4-connected free region holding padded pixel ``(row, col)``."""
        label = int(self.free_labels[row, col])
        return int(self.free_sizes[label]) if label >= 0 else 0

    def seeable_free(self, row: int, col: int, tree: RayTree, laser: tuple[float, float, float]) -> int:
        """Free pixels the laser can see from the poses reachable from padded pixel ``(row, col)``.

        This is the area coverage is measured against: what an explorer could see at all, given
        that the robot moves on the lattice of whole steps through its start. It is computed once
        per lattice component (:func:`oi.envs.exploration.kernels.component_view`: a
        breadth-first search over the lattice, then scans from its poses, skipping those that
        cannot see anything new) and cached.

        Args:
            row, col: The start pose (padded pixels).
            tree: The ray tree of the laser.
            laser: ``(range_pixels, fov_degrees, resolution_degrees)`` of ``tree`` (cache key).
        """
        step = self.step_pixels
        all_headings = laser[1] < 360.0
        key = (row % step, col % step, *laser)
        if key not in self._views:
            h, w = self.padded_shape
            shape = ((h - key[0] + step - 1) // step, (w - key[1] + step - 1) // step)
            self._views[key] = (np.full(shape, -1, dtype=np.int64), [])
        labels, counts = self._views[key]
        i, j = (row - key[0]) // step, (col - key[1]) // step
        if labels[i, j] < 0:
            count = component_view(
                self.occupied,
                self.pose_free,
                self.free_labels == self.free_labels[row, col],
                tree.d_row,
                tree.d_col,
                tree.skip,
                tree.bounds,
                row,
                col,
                step,
                all_headings,
                labels,
                len(counts),
            )
            counts.append(int(count))
        return counts[int(labels[i, j])]

    @property
    def padded_shape(self) -> tuple[int, int]:
        """Shape of the padded arrays."""
        return (int(self.occupied.shape[0]), int(self.occupied.shape[1]))


def disk_offsets(radius_pixels: float) -> np.ndarray:
    """``int64[n, 2]`` offsets of the pixels the robot's disk overlaps when centred on ours.

    The test is strict: a pixel counts when any part of its square lies within ``radius_pixels``
    of the disk's centre (the nearest point of the square, not its centre, is measured), so the
    true disk never overlaps an obstacle pixel of a collision-free pose. A pixel the disk only
    touches at a single point (distance exactly ``radius_pixels``) does not count.
    """
    k = int(np.ceil(radius_pixels + 0.5))
    dr, dc = np.mgrid[-k : k + 1, -k : k + 1]
    near_r = np.maximum(np.abs(dr) - 0.5, 0.0)
    near_c = np.maximum(np.abs(dc) - 0.5, 0.0)
    inside = near_r**2 + near_c**2 < radius_pixels**2 - 1e-9
    inside[k, k] = True  # the robot's own pixel, whatever its radius
    return np.stack([dr[inside], dc[inside]], axis=1).astype(np.int64)


#: Other names of built-in maps (the names of the speed benchmark and of the deep runs).
MAP_ALIASES: dict[str, str] = {"small": "studio", "default": "apartment", "large": "villa"}


def builtin_name(map_name: str | os.PathLike[str]) -> str | None:
    """The built-in map ``map_name`` names (directly or by an alias), or ``None``."""
    name = str(map_name)
    name = MAP_ALIASES.get(name, name)
    return name if name in BUILTIN_SPECS else None


def map_names_help() -> str:
    """The built-in names and aliases, for messages (``studio, ... (aliases small=studio, ...)``)."""
    aliases = ", ".join(f"{k}={v}" for k, v in MAP_ALIASES.items())
    return f"{', '.join(BUILTIN_SPECS)} (aliases {aliases}), or house-SEED (a generated house)"


def house_seed(map_name: str) -> int | None:
    """The seed of a generated-house name ``house-SEED`` (``house-1000000``), else ``None``."""
    prefix, _, digits = map_name.partition("-")
    if prefix == "house" and digits.isdigit() and len(digits) <= 12:
        return int(digits)
    return None


def load_floor_plan(map_name: str | os.PathLike[str], resolution: float) -> FloorPlan:
    """A built-in map by name or alias (:data:`MAP_ALIASES`), a generated house by its name
    ``house-SEED`` (:func:`oi.envs.exploration.generator.house_for_seed`; the evaluation set's
    are ``house-1000000`` on), or a map file (``.json``, ``.png``, ``.txt``) by path.

    Raises:
        MapError: an unknown name, or a file that cannot be used.
    """
    name = str(map_name)
    builtin = builtin_name(name)
    if builtin is not None:
        return rasterise(builtin_layout(builtin), resolution=resolution)
    seed = house_seed(name) if not Path(name).exists() else None
    if seed is not None:
        return rasterise(house_for_seed(seed), resolution=resolution)
    if Path(name).suffix or os.sep in name:
        return read_map_file(name, resolution=resolution)
    raise MapError(
        f"unknown map {name!r}; expected a map file (.json, .png, .txt) or a built-in map: {map_names_help()}"
    )


def load_world(
    map_name: str | os.PathLike[str], resolution: float, radius_pixels: float, step_pixels: int
) -> World:
    """The (cached) world of a map for a robot of ``radius_pixels`` moving ``step_pixels``."""
    name = str(map_name)
    builtin = builtin_name(name)
    stamp = 0.0
    if builtin is None and Path(name).is_file():
        stamp = Path(name).stat().st_mtime
    return _load_world(builtin or name, stamp, float(resolution), float(radius_pixels), int(step_pixels))


@lru_cache(maxsize=16)
def _load_world(name: str, stamp: float, resolution: float, radius_pixels: float, step_pixels: int) -> World:
    return build_world(load_floor_plan(name, resolution), radius_pixels, step_pixels)


def build_world(plan: FloorPlan, radius_pixels: float, step_pixels: int) -> World:
    """Prepare ``plan`` for a robot of ``radius_pixels`` moving ``step_pixels`` (not cached).

    The work is compiled and linear in the map's pixels (where the disk fits, the lattice
    components, the free regions): a few milliseconds for a house of 200 m² at 16 px/m.

    Raises:
        MapError: the robot fits nowhere on the map.
    """
    resolution = plan.resolution
    footprint = disk_offsets(radius_pixels)
    k = int(np.abs(footprint).max())
    margin = max(PATCH_SIZE // 2 + 1, step_pixels + 1, k + 1)
    occupied = np.pad(plan.occupied, margin, constant_values=True)
    no_trail = np.zeros(occupied.shape, dtype=np.bool_)
    pose_free = ~pose_unsafe(occupied.view(np.uint8), 0, no_trail, disk_half_widths(footprint))
    if not pose_free.any():
        raise MapError(
            f"{_where(plan)}: no place where a robot of radius {radius_pixels / resolution:g} m fits; "
            "expected wider free space"
        )
    start_cells = _start_cells(pose_free, step_pixels)
    free_labels, free_sizes = label_components(~occupied)
    region = int(free_sizes[free_labels.ravel()[start_cells[0]]])
    known = np.full(occupied.shape, OBSTACLE, dtype=np.uint8)
    known[margin:-margin, margin:-margin] = UNKNOWN
    for array in (occupied, pose_free, known, start_cells, footprint, free_labels, free_sizes):
        array.setflags(write=False)
    return World(
        plan,
        margin,
        occupied,
        pose_free,
        known,
        start_cells,
        region,
        footprint,
        step_pixels,
        free_labels,
        free_sizes,
    )


def _start_cells(pose_free: np.ndarray, step_pixels: int) -> np.ndarray:
    """Flat indices of the start poses: the well-connected lattice components (see START_SHARE).

    A robot moving in whole steps only ever stands on the lattice component of its start; on a
    house whose doors are narrower than about two steps, many lattices cannot pass some door and a
    start on them could see only part of the house. So the starts are the poses of the lattice
    components with at least :data:`START_SHARE` times as many poses as the largest one, in the
    4-connected pose region that holds the largest.
    """
    lattice, sizes = lattice_components(pose_free, step_pixels)
    best = int(np.argmax(sizes))
    regions, _ = label_components(pose_free)
    flat_lattice = lattice.ravel()
    best_region = regions.ravel()[np.flatnonzero(flat_lattice == best)[0]]
    good = np.flatnonzero(sizes >= START_SHARE * sizes[best])
    chosen = np.isin(flat_lattice, good) & (regions.ravel() == best_region)
    return np.flatnonzero(chosen).astype(np.int64)


def _where(plan: FloorPlan) -> str:
    """The file and field (or the built-in map) a map error is about."""
    if plan.source is None:
        return f"map {plan.name!r}"
    suffix = Path(plan.source).suffix.lower()
    field_name = {".json": "verts", ".png": "pixels", ".txt": "rows"}.get(suffix, "map")
    return f"{plan.source}: field {field_name!r}"
