"""Map files: HouseExpo JSON contours, occupancy images (PNG) and text grids.

Every loader checks its input and raises :class:`oi.errors.MapError` naming the file and the field
that is wrong, never an exception from deep inside a parser.

* **HouseExpo JSON** (``.json``): an object with ``verts`` (the closed free-space contour, a list of
  at least three ``[x, y]`` points in metres) and, optionally, ``id``, ``room_num``, ``bbox``
  (``{"min": [x, y], "max": [x, y]}``) and ``room_category`` (room type -> list of
  ``[x_min, y_min, x_max, y_max]``).
* **Occupancy image** (``.png``, any mode Pillow reads): a pixel is free when its gray level is at
  least 128 (white free, black obstacle, as in the HouseExpo images), one image pixel per map pixel.
* **Text grid** (``.txt``): one line per row, ``.`` free and ``#`` obstacle, lines of one length.

Images and text grids get the same obstacle border as rasterised contours.

Limits (each refused with a :class:`~oi.errors.MapError` naming the file and the limit, before the
costly work): a raster of at most :data:`~oi.envs.exploration.floorplan.MAX_MAP_SIDE` (4096) pixels
per side and :data:`~oi.envs.exploration.floorplan.MAX_MAP_PIXELS` (2048 x 2048) pixels in all,
border included; a contour of at most :data:`~oi.envs.exploration.floorplan.MAX_VERTS` (100,000)
points crossing the pixel rows at most :data:`~oi.envs.exploration.floorplan.MAX_CROSSINGS` (2^21)
times; a JSON or text file of at most :data:`MAX_MAP_FILE_BYTES` (64 MiB); JSON nested too deeply
for Python's parser. A directory is named as one.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from oi.envs.exploration.floorplan import (
    DEFAULT_BORDER,
    DEFAULT_RESOLUTION,
    MAX_MAP_SIDE,
    MAX_VERTS,
    RESOLUTION_RANGE,
    FloorPlan,
    HouseLayout,
    check_raster_size,
    rasterise,
)
from oi.errors import MapError
from oi.utils.atomic import write_json
from oi.utils.numbers import is_integer, is_real

#: File suffixes the loaders accept.
MAP_SUFFIXES: tuple[str, ...] = (".json", ".png", ".txt")
#: Largest JSON or text map file read (a map within the raster limits needs a few MB).
MAX_MAP_FILE_BYTES: int = 64 * 1024**2
#: Largest ``room_num`` of a HouseExpo file.
MAX_ROOMS: int = 100_000


def _read_text(path: str | os.PathLike[str], where: str) -> str:
    """The file's text, refusing a file beyond :data:`MAX_MAP_FILE_BYTES` before reading it."""
    try:
        size = Path(path).stat().st_size
        if size > MAX_MAP_FILE_BYTES:
            raise MapError(f"{where}: the file has {size:,} bytes; the limit for a map file is "
                           f"{MAX_MAP_FILE_BYTES:,} bytes")
        return Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise MapError(f"{where}: cannot read the map file ({err})") from None


def read_houseexpo(path: str | os.PathLike[str]) -> HouseLayout:
    """Read and validate a HouseExpo JSON file.

    Raises:
        MapError: the file cannot be read, is not JSON, or a field is missing or malformed.
    """
    where = str(path)
    text = _read_text(path, where)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise MapError(f"{where}: not valid JSON ({err.msg} at line {err.lineno})") from None
    except RecursionError:
        raise MapError(f"{where}: the JSON nests too deeply to read; a HouseExpo map is an "
                       "object of lists of [x, y] points") from None
    return parse_houseexpo(data, where=where, default_id=Path(path).stem)


def parse_houseexpo(data: Any, *, where: str, default_id: str) -> HouseLayout:
    """Validate the decoded JSON of a HouseExpo file (``where`` names it in errors)."""
    if not isinstance(data, dict):
        raise MapError(f"{where}: expected a JSON object with a 'verts' field, got {_kind(data)}")
    if "verts" not in data:
        raise MapError(f"{where}: field 'verts' is missing; expected a list of [x, y] points")
    verts = _points(data["verts"], where)
    layout_id = data.get("id", default_id)
    if not isinstance(layout_id, str):
        raise MapError(f"{where}: field 'id' must be a string, got {_kind(layout_id)}")
    room_num = data.get("room_num", 0)
    if not is_integer(room_num) or not 0 <= room_num <= MAX_ROOMS:
        raise MapError(f"{where}: field 'room_num' must be an integer in [0, {MAX_ROOMS}], got "
                       f"{room_num!r}")
    bbox = _bbox(data.get("bbox", {}), where)
    rooms = _room_category(data.get("room_category", {}), where)
    return HouseLayout(verts=verts, id=layout_id, room_num=room_num, bbox=bbox, room_category=rooms)


def write_houseexpo(layout: HouseLayout, path: str | os.PathLike[str]) -> None:
    """Write ``layout`` as a HouseExpo JSON file (atomically)."""
    write_json(path, layout.to_json())


def read_occupancy_image(
    path: str | os.PathLike[str],
    *,
    resolution: float = DEFAULT_RESOLUTION,
    border: int = DEFAULT_BORDER,
) -> FloorPlan:
    """Read a PNG occupancy image: gray level >= 128 is free, darker is obstacle.

    Raises:
        MapError: the file is not a readable image, is too large, or has no free pixel.
    """
    import warnings

    from PIL import Image, UnidentifiedImageError

    where = str(path)
    try:
        # Pillow refuses (or warns about) huge images while opening, before we could read the
        # size: our own, smaller limit is checked as soon as the header is read.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            image = Image.open(path)
        with image:
            width, height = image.size
            check_raster_size((height + 2 * border, width + 2 * border), where, "image size")
            gray = np.asarray(image.convert("L"))
    except Image.DecompressionBombError as err:
        raise MapError(
            f"{where}: field 'image size': the image exceeds the size limit of {MAX_MAP_SIDE} pixels "
            f"per side ({err})"
        ) from None
    except (OSError, UnidentifiedImageError) as err:
        raise MapError(f"{where}: cannot read the occupancy image ({err})") from None
    return _from_free_mask(
        gray >= 128,
        where=where,
        field="pixels",
        resolution=resolution,
        border=border,
        name=Path(path).stem,
    )


def read_text_grid(
    path: str | os.PathLike[str],
    *,
    resolution: float = DEFAULT_RESOLUTION,
    border: int = DEFAULT_BORDER,
) -> FloorPlan:
    """Read a text grid: ``.`` free, ``#`` obstacle, one line per row.

    Raises:
        MapError: unreadable file, ragged lines, an unknown character, or no free cell.
    """
    where = str(path)
    text = _read_text(path, where)
    lines = text.rstrip("\n").split("\n") if text.strip() else []
    if not lines:
        raise MapError(f"{where}: field 'rows': the grid is empty; expected lines of '.' and '#'")
    width = len(lines[0])
    check_raster_size((len(lines) + 2 * border, width + 2 * border), where, "rows")
    for number, line in enumerate(lines, start=1):
        if len(line) != width:
            raise MapError(
                f"{where}: field 'rows': line {number} has {len(line)} characters; "
                f"expected {width} like line 1"
            )
        bad = set(line) - {".", "#"}
        if bad:
            col = min(line.index(ch) for ch in bad) + 1
            raise MapError(
                f"{where}: field 'rows': line {number} column {col} holds {line[col - 1]!r}; "
                "expected '.' (free) or '#' (obstacle)"
            )
    free = np.array([[ch == "." for ch in line] for line in lines], dtype=bool)
    return _from_free_mask(
        free, where=where, field="rows", resolution=resolution, border=border, name=Path(path).stem
    )


def read_map_file(
    path: str | os.PathLike[str],
    *,
    resolution: float = DEFAULT_RESOLUTION,
    border: int = DEFAULT_BORDER,
) -> FloorPlan:
    """Read any supported map file, chosen by suffix (see :data:`MAP_SUFFIXES`)."""
    suffix = Path(path).suffix.lower()
    if Path(path).is_dir():
        raise MapError(f"{path}: is a directory; expected a map file ({', '.join(MAP_SUFFIXES)})")
    if not Path(path).exists():
        raise MapError(f"{path}: no such map file")
    if not Path(path).is_file():
        raise MapError(f"{path}: is not a regular file (a pipe, a socket or a device); expected a "
                       f"map file ({', '.join(MAP_SUFFIXES)})")
    if suffix == ".json":
        layout = read_houseexpo(path)
        return rasterise(layout, resolution=resolution, border=border, source=str(path))
    if suffix == ".png":
        return read_occupancy_image(path, resolution=resolution, border=border)
    if suffix == ".txt":
        return read_text_grid(path, resolution=resolution, border=border)
    raise MapError(f"{path}: unknown map format {suffix!r}; expected one of {list(MAP_SUFFIXES)}")


def _from_free_mask(
    free: np.ndarray, *, where: str, field: str, resolution: float, border: int, name: str
) -> FloorPlan:
    if not free.any():
        raise MapError(f"{where}: field {field!r}: no free pixel; expected some free space")
    occupied = np.pad(~free, border, constant_values=True)
    return FloorPlan(occupied=occupied, resolution=resolution, name=name, source=where)


def _kind(value: Any) -> str:
    return f"{type(value).__name__} {value!r}"[:80]


def _number(value: Any) -> bool:
    if not is_real(value) or (isinstance(value, int) and abs(value) >= 2**1023):
        return False  # a 400-digit integer has no float
    return math.isfinite(float(value))


def _points(value: Any, where: str) -> np.ndarray:
    if not isinstance(value, list):
        raise MapError(f"{where}: field 'verts' must be a list of [x, y] points, got {_kind(value)}")
    if len(value) > MAX_VERTS:
        raise MapError(
            f"{where}: field 'verts' has {len(value)} points; the limit is {MAX_VERTS} points per contour"
        )
    for i, point in enumerate(value):
        if not (isinstance(point, (list, tuple)) and len(point) == 2 and all(map(_number, point))):
            raise MapError(
                f"{where}: field 'verts': point {i} is {point!r}; expected [x, y] of finite numbers"
            )
    if len(value) < 3:
        raise MapError(f"{where}: field 'verts' has {len(value)} point(s); a contour needs at least 3")
    verts = np.asarray(value, dtype=np.float64)
    with np.errstate(over="ignore", invalid="ignore"):  # 1e308 - (-1e308) is inf: rejected below
        extent = verts.max(axis=0) - verts.min(axis=0)
    limit_m = MAX_MAP_SIDE / RESOLUTION_RANGE[0]  # no accepted resolution fits a larger map
    if extent.max() > limit_m:
        raise MapError(
            f"{where}: field 'verts' spans {extent.max():g} m; beyond any raster within the size "
            f"limit of {MAX_MAP_SIDE} pixels per side"
        )
    crossing = first_self_intersection(verts)
    if crossing is not None:
        a, b = crossing
        raise MapError(
            f"{where}: field 'verts': the contour crosses itself (edge {a} from point {a} to "
            f"{(a + 1) % len(verts)} meets edge {b} from point {b} to {(b + 1) % len(verts)}); "
            "expected a simple closed contour around the free space"
        )
    return verts


#: Most pairs of contour edges :func:`first_self_intersection` compares (edges whose x ranges
#: overlap; a few per edge on a real floor plan).
MAX_EDGE_PAIRS = 50_000_000


def first_self_intersection(verts: np.ndarray) -> tuple[int, int] | None:
    """Two edges of the closed contour ``verts`` (edge ``i`` joins point ``i`` to ``i + 1``, the
    last one back to point 0) that cross or overlap, or None for a simple contour.

    Edges that share a point are neighbours and may meet there, not fold back onto each other;
    other edges may touch at a point (a pinch) but not cross or run along each other. Repeated
    points (a zero-length edge, or the first point repeated at the end) are ignored. The edges are
    swept in the order of their leftmost x, each compared only with those whose x ranges overlap.

    Raises:
        MapError: more than :data:`MAX_EDGE_PAIRS` pairs to compare.
    """
    points = np.asarray(verts, dtype=np.float64)
    keep = np.ones(len(points), dtype=bool)
    keep[1:] = np.any(points[1:] != points[:-1], axis=1)
    index = np.flatnonzero(keep)
    if len(index) > 1 and np.all(points[index[-1]] == points[index[0]]):
        index = index[:-1]
    if len(index) < 3:
        return None
    p = points[index]
    q = np.roll(p, -1, axis=0)
    n = len(p)
    scale = max(float(np.abs(p).max()), 1.0)
    eps = 1e-9 * scale * scale

    def orient(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
        value = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
        return np.where(np.abs(value) <= eps, 0.0, np.sign(value))

    if not orient(np.repeat(p[:1], n, axis=0), np.repeat(p[1:2], n, axis=0), p).any():
        return None  # all on one line: it encloses nothing (the rasteriser says so)
    # Neighbouring edges: a fold back (a 180-degree turn) overlaps the previous edge.
    prev_p, prev_q = np.roll(p, 1, axis=0), p
    turn = orient(prev_p, prev_q, q)
    back = (turn == 0) & (np.einsum("ij,ij->i", prev_q - prev_p, q - p) < 0)
    if back.any():
        i = int(np.flatnonzero(back)[0])
        return int(index[(i - 1) % n]), int(index[i])
    x_lo, x_hi = np.minimum(p[:, 0], q[:, 0]), np.maximum(p[:, 0], q[:, 0])
    y_lo, y_hi = np.minimum(p[:, 1], q[:, 1]), np.maximum(p[:, 1], q[:, 1])
    order = np.argsort(x_lo, kind="stable")
    sorted_lo = x_lo[order]
    ends = np.searchsorted(sorted_lo, x_hi[order] + eps, side="right")
    counts = np.maximum(ends - np.arange(n) - 1, 0)
    if int(counts.sum()) > MAX_EDGE_PAIRS:
        raise MapError(f"the contour's {n} edges overlap too much to check that it does not cross "
                       f"itself (more than {MAX_EDGE_PAIRS:,} pairs of edges)")
    chunk = 1 << 20
    cumulative = np.cumsum(counts)
    starts = cumulative - counts
    first = 0
    while first < n:
        last = max(int(np.searchsorted(cumulative, starts[first] + chunk, side="right")), first + 1)
        rows = np.repeat(np.arange(first, last), counts[first:last])
        offsets = np.arange(len(rows)) - np.repeat(starts[first:last] - starts[first],
                                                   counts[first:last])
        a = order[rows]
        b = order[rows + 1 + offsets]
        gap = np.abs(a - b)
        candidate = (gap != 1) & (gap != n - 1) & (y_lo[a] <= y_hi[b] + eps) & (
            y_lo[b] <= y_hi[a] + eps)
        a, b = a[candidate], b[candidate]
        if len(a):
            d1, d2 = orient(p[a], q[a], p[b]), orient(p[a], q[a], q[b])
            d3, d4 = orient(p[b], q[b], p[a]), orient(p[b], q[b], q[a])
            proper = (d1 * d2 < 0) & (d3 * d4 < 0)
            # Collinear edges that share more than one point.
            collinear = (d1 == 0) & (d2 == 0)
            if collinear.any():
                axis = np.where(x_hi[a] - x_lo[a] >= y_hi[a] - y_lo[a], 0, 1)
                lo_a = np.where(axis == 0, x_lo[a], y_lo[a])
                hi_a = np.where(axis == 0, x_hi[a], y_hi[a])
                lo_b = np.where(axis == 0, x_lo[b], y_lo[b])
                hi_b = np.where(axis == 0, x_hi[b], y_hi[b])
                collinear &= np.minimum(hi_a, hi_b) - np.maximum(lo_a, lo_b) > eps
            hit = np.flatnonzero(proper | collinear)
            if hit.size:
                i, j = sorted((int(index[a[hit[0]]]), int(index[b[hit[0]]])))
                return i, j
        first = last
    return None


def _bbox(value: Any, where: str) -> dict[str, list[float]]:
    if value == {}:
        return {}
    ok = isinstance(value, dict) and all(
        isinstance(value.get(k), list) and len(value[k]) == 2 and all(map(_number, value[k]))
        for k in ("min", "max")
    )
    if not ok:
        raise MapError(f"{where}: field 'bbox' is {_kind(value)}; expected {{'min': [x, y], 'max': "
                       "[x, y]}")
    box = {k: [float(v) for v in value[k]] for k in ("min", "max")}
    if box["min"][0] > box["max"][0] or box["min"][1] > box["max"][1]:
        raise MapError(f"{where}: field 'bbox' has min {box['min']} beyond max {box['max']}; "
                       "expected min <= max in x and in y")
    return box


def _room_category(value: Any, where: str) -> dict[str, list[list[float]]]:
    if not isinstance(value, dict):
        raise MapError(f"{where}: field 'room_category' must be an object, got {_kind(value)}")
    rooms: dict[str, list[list[float]]] = {}
    for name, boxes in value.items():
        if not isinstance(boxes, list) or not all(
            isinstance(b, list) and len(b) == 4 and all(map(_number, b)) for b in boxes
        ):
            raise MapError(
                f"{where}: field 'room_category': entry {name!r} is {boxes!r}; expected a list of "
                "[x_min, y_min, x_max, y_max] boxes"
            )
        inverted = [b for b in boxes if b[0] > b[2] or b[1] > b[3]]
        if inverted:
            raise MapError(f"{where}: field 'room_category': entry {name!r} holds the box "
                           f"{inverted[0]!r} with x_min > x_max or y_min > y_max")
        rooms[str(name)] = [[float(v) for v in b] for b in boxes]
    return rooms
