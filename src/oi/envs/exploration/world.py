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
from oi.envs.exploration.kernels import label_components, lattice_view
from oi.envs.exploration.raycast import RayTree
from oi.errors import MapError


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
        start_cells: ``int64[K]``: flat indices (padded) of the start poses: every pixel of the
            largest 4-connected region where the robot fits.
        free_region: Free pixels in the 4-connected free region that holds the start poses.
        footprint: ``int64[n, 2]``: pixel offsets covered by the robot's disk.
        step_pixels: Move length the world was prepared for.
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
    _views: dict[tuple[object, ...], tuple[np.ndarray, list[int]]] = field(
        default_factory=dict, repr=False, compare=False
    )

    def seeable_free(self, row: int, col: int, tree: RayTree, laser: tuple[float, float, float]) -> int:
        """Free pixels the laser can see from the poses reachable from padded pixel ``(row, col)``.

        This is the area coverage is measured against: what an explorer could see at all, given
        that the robot moves on the lattice of whole steps through its start. It is computed once
        per lattice component (a breadth-first search that scans from every pose) and cached.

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
            count = lattice_view(
                self.occupied,
                self.pose_free,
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
    """``int64[n, 2]`` offsets of the pixels whose centre lies within ``radius_pixels`` of ours."""
    k = int(np.floor(radius_pixels))
    dr, dc = np.mgrid[-k : k + 1, -k : k + 1]
    inside = dr**2 + dc**2 <= radius_pixels**2 + 1e-9
    return np.stack([dr[inside], dc[inside]], axis=1).astype(np.int64)


def load_floor_plan(map_name: str | os.PathLike[str], resolution: float) -> FloorPlan:
    """A built-in map by name, or a map file (``.json``, ``.png``, ``.txt``) by path.

    Raises:
        MapError: an unknown name, or a file that cannot be used.
    """
    name = str(map_name)
    if name in BUILTIN_SPECS:
        return rasterise(builtin_layout(name), resolution=resolution)
    if Path(name).suffix or os.sep in name:
        return read_map_file(name, resolution=resolution)
    raise MapError(
        f"unknown map {name!r}; expected a map file (.json, .png, .txt) or one of {list(BUILTIN_SPECS)}"
    )


def load_world(
    map_name: str | os.PathLike[str], resolution: float, radius_pixels: float, step_pixels: int
) -> World:
    """The (cached) world of a map for a robot of ``radius_pixels`` moving ``step_pixels``."""
    name = str(map_name)
    stamp = 0.0
    if name not in BUILTIN_SPECS and Path(name).is_file():
        stamp = Path(name).stat().st_mtime
    return _load_world(name, stamp, float(resolution), float(radius_pixels), int(step_pixels))


@lru_cache(maxsize=16)
def _load_world(name: str, stamp: float, resolution: float, radius_pixels: float, step_pixels: int) -> World:
    plan = load_floor_plan(name, resolution)
    footprint = disk_offsets(radius_pixels)
    margin = max(PATCH_SIZE // 2 + 1, step_pixels + 1, int(np.ceil(radius_pixels)) + 1)
    occupied = np.pad(plan.occupied, margin, constant_values=True)
    blocked = np.zeros_like(occupied)
    h, w = occupied.shape
    k = int(np.abs(footprint).max())
    for dr, dc in footprint.tolist():
        blocked[k : h - k, k : w - k] |= occupied[k + dr : h - k + dr, k + dc : w - k + dc]
    blocked[:k, :] = blocked[-k:, :] = True
    blocked[:, :k] = blocked[:, -k:] = True
    pose_free = ~blocked
    labels, sizes = label_components(pose_free)
    where = plan.source or plan.name
    if sizes.size == 0:
        raise MapError(
            f"{where}: field 'verts': no place where a robot of radius "
            f"{radius_pixels / resolution:g} m fits; expected wider free space"
        )
    largest = int(np.argmax(sizes))
    start_cells = np.flatnonzero(labels.ravel() == largest).astype(np.int64)
    free_labels, free_sizes = label_components(~occupied)
    region = int(free_sizes[free_labels.ravel()[start_cells[0]]])
    known = np.full(occupied.shape, OBSTACLE, dtype=np.uint8)
    known[margin:-margin, margin:-margin] = UNKNOWN
    for array in (occupied, pose_free, known, start_cells, footprint):
        array.setflags(write=False)
    return World(plan, margin, occupied, pose_free, known, start_cells, region, footprint, step_pixels)
