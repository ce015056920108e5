"""Floor plans: a closed free-space contour in metres and its occupancy raster.

A :class:`HouseLayout` is what a HouseExpo JSON file holds (Li et al. 2019): one closed contour of
free space, in metres, whose notches are the interior walls. :func:`rasterise` turns it into a
:class:`FloorPlan`, the occupancy grid the simulator runs on: a pixel is free when its centre lies
inside the contour (even-odd rule), obstacle otherwise, and a border of obstacle pixels surrounds
the map.

Coordinates: ``x`` grows to the right and becomes the column, ``y`` grows downward and becomes the
row (the convention of the HouseExpo images). Pixel ``(row, col)`` of the raster has its centre at
``(x_min + (col - border + 0.5) / resolution, y_min + (row - border + 0.5) / resolution)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from oi.errors import MapError

#: Default raster resolution, pixels per metre.
DEFAULT_RESOLUTION: float = 16.0
#: Default border of obstacle pixels added around every map.
DEFAULT_BORDER: int = 2
#: Largest raster side accepted, in pixels (border included): 4096 px is 256 m at 16 px/m.
MAX_MAP_SIDE: int = 4096
#: Coarsest and finest raster resolutions accepted, pixels per metre.
RESOLUTION_RANGE: tuple[float, float] = (2.0, 64.0)


@dataclass(frozen=True)
class HouseLayout:
    """A floor plan in the HouseExpo JSON format.

    Attributes:
        verts: ``float64[N, 2]``: the closed free-space contour, ``(x, y)`` in metres, ``N >= 3``
            (the last point joins the first).
        id: Name of the layout.
        room_num: Number of rooms.
        bbox: ``{"min": [x, y], "max": [x, y]}`` of the contour, in metres.
        room_category: Room type -> list of ``[x_min, y_min, x_max, y_max]`` boxes, in metres.
    """

    verts: np.ndarray
    id: str
    room_num: int = 0
    bbox: dict[str, list[float]] = field(default_factory=dict)
    room_category: dict[str, list[list[float]]] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """The layout as a JSON-ready dict with HouseExpo's keys."""
        lo = self.verts.min(axis=0)
        hi = self.verts.max(axis=0)
        bbox = self.bbox or {
            "min": [float(lo[0]), float(lo[1])],
            "max": [float(hi[0]), float(hi[1])],
        }
        return {
            "id": self.id,
            "room_num": int(self.room_num),
            "bbox": {k: [float(v) for v in bbox[k]] for k in ("min", "max")},
            "room_category": {
                k: [[float(v) for v in box] for box in boxes]
                for k, boxes in sorted(self.room_category.items())
            },
            "verts": [[float(x), float(y)] for x, y in self.verts],
        }


@dataclass(frozen=True)
class FloorPlan:
    """An occupancy grid ready for the simulator.

    Attributes:
        occupied: ``bool[H, W]``, true where a pixel is an obstacle (walls, outside, border).
        resolution: Pixels per metre.
        name: Name of the map (built-in name, or file stem).
        source: The file it came from, or ``None`` for a generated map.
    """

    occupied: np.ndarray
    resolution: float
    name: str
    source: str | None = None

    @property
    def shape(self) -> tuple[int, int]:
        """``(H, W)`` in pixels."""
        return (int(self.occupied.shape[0]), int(self.occupied.shape[1]))

    @property
    def free_area_m2(self) -> float:
        """Free area in square metres."""
        return float((~self.occupied).sum()) / self.resolution**2


def check_raster_size(shape: tuple[int, int], where: str, what: str) -> None:
    """Reject a raster with a side beyond :data:`MAX_MAP_SIDE`.

    Raises:
        MapError: naming ``where`` (the file) and ``what`` (the field).
    """
    if max(shape) > MAX_MAP_SIDE:
        raise MapError(
            f"{where}: field {what!r}: map of {shape[0]} x {shape[1]} pixels exceeds the "
            f"size limit of {MAX_MAP_SIDE} pixels per side"
        )


def rasterise(
    layout: HouseLayout,
    *,
    resolution: float = DEFAULT_RESOLUTION,
    border: int = DEFAULT_BORDER,
    source: str | None = None,
) -> FloorPlan:
    """Rasterise a contour: inside is free, outside is obstacle, with a border of obstacle around.

    Args:
        layout: The contour and its metadata.
        resolution: Pixels per metre.
        border: Obstacle pixels added on every side.
        source: The file the layout came from (named in errors).

    Raises:
        MapError: the raster would exceed :data:`MAX_MAP_SIDE`, or the contour encloses no free
            pixel at this resolution.
    """
    where = source or layout.id
    verts = np.asarray(layout.verts, dtype=np.float64)
    lo = verts.min(axis=0)
    hi = verts.max(axis=0)
    width = max(1, math.ceil((hi[0] - lo[0]) * resolution))
    height = max(1, math.ceil((hi[1] - lo[1]) * resolution))
    check_raster_size((height + 2 * border, width + 2 * border), where, "verts")
    inside = _even_odd_fill((verts - lo) * resolution, height, width)
    if not inside.any():
        raise MapError(
            f"{where}: field 'verts': the contour encloses no free pixel at {resolution:g} px/m; "
            "expected a closed contour around free space"
        )
    occupied = np.ones((height + 2 * border, width + 2 * border), dtype=bool)
    occupied[border : border + height, border : border + width] = ~inside
    return FloorPlan(occupied=occupied, resolution=resolution, name=layout.id, source=source)


def _even_odd_fill(pts: np.ndarray, height: int, width: int) -> np.ndarray:
    """Pixels whose centre is inside the polygon ``pts`` (pixel units), by scanline crossings."""
    x0, y0 = pts[:, 0], pts[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    ys = np.arange(height, dtype=np.float64) + 0.5
    # Half-open rule (y0 <= y < y1 or y1 <= y < y0): a vertex on a scanline is counted once.
    lower, upper = np.minimum(y0, y1), np.maximum(y0, y1)
    crosses = (lower[None, :] <= ys[:, None]) & (ys[:, None] < upper[None, :])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (ys[:, None] - y0[None, :]) / (y1 - y0)[None, :]
    xs = np.where(crosses, x0[None, :] + t * (x1 - x0)[None, :], 0.0)
    # A crossing at x toggles every pixel whose centre (c + 0.5) lies right of x.
    first_col = np.clip(np.ceil(xs - 0.5), 0, width).astype(np.int64)
    toggles = np.zeros((height, width + 1), dtype=np.int64)
    rows = np.broadcast_to(np.arange(height)[:, None], crosses.shape)
    np.add.at(toggles, (rows[crosses], first_col[crosses]), 1)
    return (np.cumsum(toggles, axis=1)[:, :width] % 2).astype(bool)
