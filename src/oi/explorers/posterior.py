"""A lookahead over the classic methods that knows every wall but not the unseen doors (issue 13).

The methods' teacher (``teacher-methods``) reads the whole hidden house. This module asks how
much of its gain survives when only part of what is hidden is known: every wall of the house,
room by room, but not which of the unseen walls have a door. At each decision of
:class:`oi.explorers.methods.MethodsExplorer` it draws ``samples`` houses that agree with all the
robot has seen and differ from the true house only in their doors, simulates every method's
target and then the reference (``frontier-gain-nodes``) to 95% coverage on each (the compiled
rollout of :mod:`oi.explorers.rollout`), and takes the method whose *mean* simulated cost is least
(ties: the reference's target). That is the Bayes choice of the teacher's one-step rule under the
generator's door distribution, given the known map and the walls.

A chooser that knows the walls knows more than one that reads only the known map, so its saving
over the reference bounds from above what such a one-step chooser over these methods could save
with a perfect model of the houses (:func:`posterior_chooser`, a diagnostic: it reads the hidden
walls). Only the generated houses (:mod:`oi.envs.exploration.generator`) have parts to resample.

How a door set is drawn (:func:`sample_doors`), as the generator draws doors:

* a door of the true house any of whose pixels the robot has seen stays where it is;
* every other pair of rooms that share a wall gets a door position drawn as the generator draws
  it, kept only if the robot has seen none of its pixels (up to ``tries`` draws; otherwise the
  pair gets no door);
* the doors are the seen doors plus a random spanning tree over the rest (corridor links first),
  as the generator's Kruskal order.

So a drawn house agrees with the known map everywhere, has every room reachable, and differs from
the true house only where the robot has not looked.

The level ``"rooms"`` knows less: only the house's outer rectangle. It draws the rooms as the
generator cuts them (:func:`sample_rooms`: room count and corridor from the houses'
distribution, then each cut's position among those consistent with what was seen, favouring cuts
along seen walls), their doors (:func:`sample_room_doors`: through every seen opening, the rest
along a random spanning tree), and keeps a house only if it shows every seen pixel as seen
(:func:`agrees`). Without the true parts it reads the rectangle of a rectangular house from the
map's raster (:func:`outline_spec`), and then nothing of the hidden house at all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import gymnasium as gym
import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.floorplan import DEFAULT_BORDER
from oi.envs.exploration.generator import (
    CELL,
    HouseDistribution,
    HouseParts,
    HouseSpec,
    Rect,
    corridor_cut,
    door_between,
    on_outline,
    rect_area,
    rooms_connected,
    rooms_touch,
    spanning_doors,
    to_cells,
    wall_sides,
)
from oi.errors import ConfigError
from oi.explorers.foresight import band_world
from oi.explorers.methods import METHOD_RULE, Chooser, MethodMoment, MethodsExplorer, imagined_costs
from oi.explorers.rollout import RolloutStart
from oi.planning.view import RobotView


@dataclass(frozen=True)
class CellRaster:
    """Where the construction cells of a generated house fall on its raster.

    A pixel is free when its centre lies in a free cell (the rasteriser's rule for the house's
    contour), so the raster of any cell grid is a lookup: pixel ``(r, c)`` shows cell
    ``(rows[r], cols[c])`` (``-1``: outside the grid).
    """

    rows: np.ndarray
    cols: np.ndarray

    @staticmethod
    def of(parts: HouseParts, shape: tuple[int, int], resolution: float,
           border: int = DEFAULT_BORDER) -> CellRaster:
        """The lookup for ``parts`` rasterised at ``resolution`` pixels per metre into ``shape``."""
        free = parts.free()
        ys, xs = np.nonzero(free)
        return CellRaster.at((int(ys.min()), int(xs.min())), free.shape, shape, resolution, border)

    @staticmethod
    def at(corner: tuple[int, int], cells: tuple[int, int], shape: tuple[int, int], resolution: float,
           border: int = DEFAULT_BORDER) -> CellRaster:
        """The lookup for a grid of ``cells`` whose first free cell (the contour's corner) is
        ``corner`` (row, column), rasterised at ``resolution`` into ``shape``."""

        def index(n: int, start: int, size: int) -> np.ndarray:
            centre = start * CELL + (np.arange(n) - border + 0.5) / resolution
            at = np.floor(centre / CELL + 1e-9).astype(np.int64)
            return np.where((at >= 0) & (at < size), at, -1)

        return CellRaster(index(shape[0], corner[0], cells[0]), index(shape[1], corner[1], cells[1]))

    def raster(self, free_cells: np.ndarray) -> np.ndarray:
        """``bool[H, W]``: the free pixels of a cell grid."""
        out = np.zeros((len(self.rows), len(self.cols)), dtype=bool)
        r, c = self.rows >= 0, self.cols >= 0
        out[np.ix_(r, c)] = free_cells[np.ix_(self.rows[r], self.cols[c])]
        return out

    def pixels(self, rect: Rect) -> tuple[slice, slice]:
        """The pixels whose centres lie in the cell rectangle ``rect`` (rows, columns)."""
        x0, y0, x1, y1 = rect
        r = np.nonzero((self.rows >= y0) & (self.rows < y1))[0]
        c = np.nonzero((self.cols >= x0) & (self.cols < x1))[0]
        if len(r) == 0 or len(c) == 0:
            return slice(0, 0), slice(0, 0)
        return slice(int(r[0]), int(r[-1]) + 1), slice(int(c[0]), int(c[-1]) + 1)


def outline_spec(shape: tuple[int, int], resolution: float, distribution: HouseDistribution,
                 border: int = DEFAULT_BORDER) -> HouseSpec:
    """The specification of a rectangular generated house whose raster has ``shape``: its outer
    size read from the raster (the rooms' walls inside the outer wall), its room count and
    corridor left at the defaults (they are drawn), the rest from ``distribution``.

    Raises:
        ConfigError: no house side gives that raster side.
    """
    spec = HouseSpec(door_width=distribution.door_width, wall=distribution.wall)
    lo, hi = wall_sides(spec)  # the outer wall's cells on the low and the high side

    def side(pixels: int) -> float:
        for cells in range(lo + hi + 1, 2001):  # the rasteriser's arithmetic, to the rounding
            if math.ceil(((cells - hi) * CELL - lo * CELL) * resolution) == pixels:
                return round(cells * CELL, 1)
        raise ConfigError(f"a raster side of {pixels} pixels at {resolution:g} px/m is no generated house's")

    return replace(spec, width=side(shape[1] - 2 * border), height=side(shape[0] - 2 * border))


def door_pairs(parts: HouseParts) -> list[tuple[int, int]]:
    """For each door of ``parts``, the two rooms it joins (``ValueError`` if one joins none)."""
    pairs = []
    for x0, y0, x1, y1 in parts.doors:
        for a in range(len(parts.rooms)):
            hit = next((b for b in range(a + 1, len(parts.rooms))
                        if _joins((x0, y0, x1, y1), _shared_wall(parts.rooms[a], parts.rooms[b]))), None)
            if hit is not None:
                pairs.append((a, hit))
                break
        else:
            raise ValueError(f"door {(x0, y0, x1, y1)} joins no two rooms")
    return pairs


def _joins(door: Rect, shared: tuple[int, int, int, bool] | None) -> bool:
    """Whether ``door`` crosses the wall ``shared`` (:func:`_shared_wall`) within its length."""
    if shared is None:
        return False
    s, lo, hi, vertical = shared
    x0, y0, x1, y1 = door
    across, along = ((x0, x1), (y0, y1)) if vertical else ((y0, y1), (x0, x1))
    return across[0] <= s <= across[1] and lo <= along[0] and along[1] <= hi


def sample_doors(parts: HouseParts, pairs: list[tuple[int, int]], raster: CellRaster, hidden: np.ndarray,
                 rng: np.random.Generator, tries: int = 8) -> list[Rect]:
    """A door set for ``parts``' rooms that agrees with what the robot has seen (module doc).

    Args:
        parts: The true house.
        pairs: :func:`door_pairs` of ``parts``.
        raster: :meth:`CellRaster.of` ``parts`` on the environment's raster.
        hidden: ``bool[H, W]``: the pixels the robot has not seen.
        rng: The draws.
        tries: Door positions drawn per pair before it is given up.

    Returns:
        The doors (the true ones when no spanning tree can be drawn, which cannot happen while
        every unseen true door is itself a candidate position).
    """
    spec, rooms, kinds = parts.spec, parts.rooms, parts.kinds
    irregular = spec.style == "irregular"
    width, sides = to_cells(spec.door_width), wall_sides(spec)
    fixed: list[tuple[int, int, Rect]] = []
    unseen_true: dict[tuple[int, int], Rect] = {}
    for door, pair in zip(parts.doors, pairs, strict=True):
        rows, cols = raster.pixels(door)
        if hidden[rows, cols].all():
            unseen_true[pair] = door
        else:
            fixed.append((*pair, door))
    fixed_pairs = {(a, b) for a, b, _ in fixed}
    candidates: list[tuple[int, int, int, Rect]] = []
    for a in range(len(rooms)):
        for b in range(a + 1, len(rooms)):
            if (a, b) in fixed_pairs or not rooms_touch(rooms[a], rooms[b]):
                continue
            corridor = "corridor" in (kinds[a], kinds[b])
            for _ in range(tries):
                if irregular:
                    w = width + int(rng.integers(-1, 4))
                    opening = bool(rng.random() < (0.1 if corridor else 0.3))
                    cut = door_between(rooms[a], rooms[b], w, sides, rng, whole_wall=opening)
                else:
                    cut = door_between(rooms[a], rooms[b], width, sides, rng)
                if cut is None:
                    break
                rows, cols = raster.pixels(cut)
                if hidden[rows, cols].all():
                    candidates.append((0 if corridor else 1, a, b, cut))
                    break
            else:
                if (a, b) in unseen_true:  # the true door is always a consistent position
                    candidates.append((0 if corridor else 1, a, b, unseen_true[(a, b)]))
    doors = spanning_doors(len(rooms), candidates, rng, fixed)
    return doors if doors is not None else list(parts.doors)


def seen_cells(raster: CellRaster, shape: tuple[int, int], known_free: np.ndarray,
               known_wall: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``bool[h, w]`` twice: the construction cells with a pixel seen free, and with one seen as
    an obstacle (pixels outside the cell grid are left out)."""
    free = np.zeros(shape, dtype=bool)
    wall = np.zeros(shape, dtype=bool)
    r, c = raster.rows >= 0, raster.cols >= 0
    rows, cols = np.meshgrid(raster.rows[r], raster.cols[c], indexing="ij")
    free[rows[known_free[np.ix_(r, c)]], cols[known_free[np.ix_(r, c)]]] = True
    wall[rows[known_wall[np.ix_(r, c)]], cols[known_wall[np.ix_(r, c)]]] = True
    return free, wall


def _cut_weights(rect: Rect, positions: np.ndarray, vertical: bool, free: np.ndarray, wall: np.ndarray,
                 sides: tuple[int, int], door: int, boost: float, open_weight: float = 0.0) -> np.ndarray:
    """Proposal weights of cutting ``rect`` at each of ``positions``: ``open_weight`` where the
    wall would run through a seen free stretch longer than a door (0: impossible; an open-plan
    wall of the irregular style makes it possible), ``1 + boost`` where it runs along a seen
    obstacle (it explains it), 1 elsewhere."""
    x0, y0, x1, y1 = rect
    lo, hi = sides
    if not vertical:  # the same question on the transposed grids
        return _cut_weights((y0, x0, y1, x1), positions, True, free.T, wall.T, sides, door, boost,
                            open_weight)
    rows = slice(y0 + lo, y1 - hi)
    lines = x0 + np.asarray(positions)
    seen_free = np.zeros((y1 - hi - y0 - lo, len(lines)), dtype=bool)
    seen_wall = np.zeros(len(lines), dtype=bool)
    for offset in range(-hi, lo):  # the wall's columns, line - hi .. line + lo - 1
        seen_free |= free[rows, lines + offset]
        seen_wall |= wall[rows, lines + offset].any(axis=0)
    run = np.zeros(len(lines), dtype=np.int64)
    longest = np.zeros(len(lines), dtype=np.int64)
    for row in seen_free:  # the longest seen free stretch along each wall
        run = (run + 1) * row
        np.maximum(longest, run, out=longest)
    return np.where(longest > door, open_weight, 1.0 + boost * seen_wall)


def sample_rooms(spec: HouseSpec, distribution: HouseDistribution, free: np.ndarray, wall: np.ndarray,
                 rng: np.random.Generator, boost: float = 100.0) -> tuple[list[Rect], list[str]] | None:
    """Rooms of a house of ``spec``'s outline and style, drawn as :mod:`~oi.envs.exploration.
    generator` cuts them (room count and corridor from ``distribution``; the irregular style's
    branch corridor and rooms left out of the outline too, never one the robot has seen free
    space in), each cut's and corridor's position
    drawn among those consistent with the seen cells ``free`` and ``wall`` (weights of
    :func:`_cut_weights`); ``None`` where a room cannot be cut consistently or a seen obstacle
    is left inside a room."""
    w, h = to_cells(spec.width), to_cells(spec.height)
    min_side, cw, door = to_cells(spec.min_room), to_cells(spec.corridor_width), to_cells(spec.door_width)
    sides = wall_sides(spec)
    irregular = spec.style == "irregular"
    n_rooms = int(rng.integers(distribution.rooms[0], distribution.rooms[1] + 1))
    corridor = bool(rng.random() < distribution.corridor_probability)
    drop = int(rng.integers(0, max(1, n_rooms // 5) + 1)) if irregular and n_rooms >= 6 else 0
    target = n_rooms + drop
    if irregular:  # doors up to 0.3 m wider, and walls open along their whole length
        door, open_weight = door + 3, 0.3
    else:
        open_weight = 0.0

    def pick_pair(rect: Rect, positions: np.ndarray, gap: int, vertical: bool) -> int | None:
        """A position of two parallel walls ``gap`` cells apart (a corridor's)."""
        def weigh(at: np.ndarray) -> np.ndarray:
            return _cut_weights(rect, at, vertical, free, wall, sides, door, boost, open_weight)

        weights = weigh(positions) * weigh(positions + gap)
        if weights.sum() <= 0:
            return None
        return int(positions[rng.choice(len(positions), p=weights / weights.sum())])

    def pick(rect: Rect, positions: np.ndarray, vertical: bool) -> int | None:
        weights = _cut_weights(rect, positions, vertical, free, wall, sides, door, boost, open_weight)
        if weights.sum() <= 0:
            return None
        return int(positions[rng.choice(len(positions), p=weights / weights.sum())])

    rooms: list[Rect] = [(0, 0, w, h)]
    kinds = ["room"]
    if corridor and n_rooms >= 3:
        long_x = w >= h
        span = h if long_x else w
        if span >= 2 * min_side + cw:
            at = pick_pair(rooms[0], np.arange(min_side, span - min_side - cw + 1), cw, not long_x)
            if at is None:
                return None
            rooms = corridor_cut((0, 0, w, h), at, cw, vertical=not long_x)
            kinds = ["room", "corridor", "room"]
            if irregular:  # a branch corridor across the larger side, as the generator's
                side = 0 if rect_area(rooms[0]) >= rect_area(rooms[2]) else 2
                x0, y0, x1, y1 = rooms[side]
                length = x1 - x0 if long_x else y1 - y0
                if target >= 8 and length >= 2 * min_side + cw:
                    a = pick_pair(rooms[side], np.arange(min_side, length - min_side - cw + 1), cw, long_x)
                    if a is None:
                        return None
                    rooms[side : side + 1] = corridor_cut(rooms[side], a, cw, vertical=long_x)
                    kinds[side : side + 1] = ["room", "corridor", "room"]
    while len(rooms) < target:
        order = sorted((i for i, k in enumerate(kinds) if k != "corridor"),
                       key=lambda i: -(rooms[i][2] - rooms[i][0]) * (rooms[i][3] - rooms[i][1]))
        for i in order:
            x0, y0, x1, y1 = rooms[i]
            vertical = x1 - x0 >= y1 - y0
            span = x1 - x0 if vertical else y1 - y0
            if span < 2 * min_side:
                continue
            cut = pick(rooms[i], np.arange(min_side, span - min_side + 1), vertical)
            if cut is None:
                return None
            halves = ((x0, y0, x0 + cut, y1), (x0 + cut, y0, x1, y1)) if vertical else \
                ((x0, y0, x1, y0 + cut), (x0, y0 + cut, x1, y1))
            rooms[i : i + 1] = list(halves)
            kinds[i : i + 1] = ["room", "room"]
            break
        else:
            break
    for _ in range(drop):  # rooms on the outer wall left out, none the robot has seen free space in
        outer = [i for i, k in enumerate(kinds) if k != "corridor" and on_outline(rooms[i], w, h)]
        for i in rng.permutation(len(outer)).tolist():
            x0, y0, x1, y1 = rooms[outer[i]]
            if free[y0:y1, x0:x1].any():
                continue
            rest = rooms[: outer[i]] + rooms[outer[i] + 1 :]
            if len(rest) > n_rooms - 1 and rooms_connected(rest):
                del rooms[outer[i]]
                del kinds[outer[i]]
                break
    lo, hi = sides
    for x0, y0, x1, y1 in rooms:  # a seen obstacle inside a room: no later cut explains it
        if wall[y0 + lo : y1 - hi, x0 + lo : x1 - hi].any():
            return None
    return rooms, kinds


def _shared_wall(a: Rect, b: Rect) -> tuple[int, int, int, bool] | None:
    """The wall two rooms share: ``(line, from, to, vertical)`` in cells, or ``None``."""
    if a[2] == b[0] or b[2] == a[0]:
        s, lo, hi, vertical = (a[2] if a[2] == b[0] else b[2]), max(a[1], b[1]), min(a[3], b[3]), True
    elif a[3] == b[1] or b[3] == a[1]:
        s, lo, hi, vertical = (a[3] if a[3] == b[1] else b[3]), max(a[0], b[0]), min(a[2], b[2]), False
    else:
        return None
    return (s, lo, hi, vertical) if hi > lo else None


def _door_rect(s: int, at: int, vertical: bool, door: int, sides: tuple[int, int]) -> Rect:
    """The door of ``door`` cells from ``at`` through the wall on line ``s`` (the generator's)."""
    below, above = sides
    return (s - above, at, s + below, at + door) if vertical else (at, s - above, at + door, s + below)


def _irregular_door(seen_free: np.ndarray, seen_wall: np.ndarray, lo: int, hi: int, margin: int, door: int,
                    p_open: float, rng: np.random.Generator) -> tuple[int, int] | None:
    """A door ``(from, width)`` on a wall from ``lo`` to ``hi`` of the irregular style, drawn from
    the generator's prior (width ``door - 1 .. door + 3`` cells, uniform position; the whole wall
    but its ends with probability ``p_open``) given the seen cells: no seen obstacle in it, and
    every seen free cell (``seen_free``: their positions along the wall) inside it."""
    count = np.concatenate([[0], np.cumsum(seen_wall)])
    first, last = (int(seen_free.min()), int(seen_free.max())) if len(seen_free) else (None, None)

    def valid(at: np.ndarray, width: int) -> np.ndarray:
        ok = count[at - lo + width] - count[at - lo] == 0
        if first is not None:
            ok &= (at <= first) & (last < at + width)
        return np.asarray(ok)

    widths = range(door - 1, door + 4)
    options: list[tuple[int, int]] = []
    weights: list[float] = []
    for width in widths:
        at = np.arange(lo + margin, hi - margin - width + 1)
        if len(at) == 0:
            continue
        keep = at[valid(at, width)]
        options += [(int(x), width) for x in keep.tolist()]
        weights += [(1 - p_open) / len(widths) / len(at)] * len(keep)
    whole = hi - lo - 2 * margin
    if whole >= door - 1 and valid(np.array([lo + margin]), whole)[0]:
        options.append((lo + margin, whole))
        weights.append(p_open)
    if not options:
        return None
    w = np.array(weights)
    return options[int(rng.choice(len(options), p=w / w.sum()))]


def sample_room_doors(rooms: list[Rect], kinds: list[str], spec: HouseSpec, free: np.ndarray,
                      wall: np.ndarray, rng: np.random.Generator) -> list[Rect] | None:
    """Doors for ``rooms`` consistent with the seen cells: a door through every seen free stretch
    of a wall (those pairs are joined), the rest along a random spanning tree of the pairs whose
    door can lie in unseen wall (corridor links first); ``None`` if that is impossible."""
    door = to_cells(spec.door_width)
    below, above = wall_sides(spec)
    margin = max(below, above) + 1
    irregular = spec.style == "irregular"
    fixed: list[tuple[int, int, Rect]] = []
    optional: list[tuple[int, int, int, Rect]] = []
    for a in range(len(rooms)):
        for b in range(a + 1, len(rooms)):
            shared = _shared_wall(rooms[a], rooms[b])
            if shared is None:
                continue
            s, lo, hi, vertical = shared
            across = slice(s - above, s + below)
            strip = (slice(lo, hi), across) if vertical else (across, slice(lo, hi))
            seen_free = np.nonzero(free[strip].any(axis=1 if vertical else 0))[0] + lo
            seen_wall = np.asarray(wall[strip].any(axis=1 if vertical else 0))
            if irregular:  # doors of several widths, some walls open along their whole length
                corridor = "corridor" in (kinds[a], kinds[b])
                p_open = 0.1 if corridor else 0.3
                choice = _irregular_door(seen_free, seen_wall, lo, hi, margin, door, p_open, rng)
                if choice is None:
                    if len(seen_free):
                        return None
                    continue
                cut = _door_rect(s, choice[0], vertical, choice[1], (below, above))
                if len(seen_free):
                    fixed.append((a, b, cut))
                else:
                    optional.append((0 if corridor else 1, a, b, cut))
                continue
            positions = np.arange(lo + margin, hi - margin - door + 1).tolist()
            clear = [at for at in positions if not seen_wall[at - lo : at - lo + door].any()]
            if len(seen_free):  # a seen opening: the door is there
                first, last = int(seen_free.min()), int(seen_free.max())
                ok = [at for at in clear if at <= first and last < at + door]
                if not ok:
                    return None
                at = ok[int(rng.integers(len(ok)))]
                fixed.append((a, b, _door_rect(s, at, vertical, door, (below, above))))
            elif clear:
                at = clear[int(rng.integers(len(clear)))]
                cut = _door_rect(s, at, vertical, door, (below, above))
                optional.append((0 if "corridor" in (kinds[a], kinds[b]) else 1, a, b, cut))
    return spanning_doors(len(rooms), optional, rng, fixed)


def sample_house(spec: HouseSpec, distribution: HouseDistribution, raster: CellRaster,
                 seen: tuple[np.ndarray, np.ndarray], known_free: np.ndarray, known_wall: np.ndarray,
                 rng: np.random.Generator, attempts: int = 50) -> HouseParts | None:
    """A house of ``spec``'s outer rectangle and style whose rooms and doors are drawn
    (:func:`sample_rooms`, :func:`sample_room_doors`) and that shows every seen pixel as it was
    seen; ``None`` after ``attempts`` draws that all fail."""
    free_cells, wall_cells = seen
    for _ in range(attempts):
        drawn = sample_rooms(spec, distribution, free_cells, wall_cells, rng)
        if drawn is None:
            continue
        doors = sample_room_doors(*drawn, spec, free_cells, wall_cells, rng)
        if doors is None:
            continue
        parts = HouseParts(spec, drawn[0], drawn[1], doors)
        if agrees(parts, raster, known_free, known_wall):
            return parts
    return None


def agrees(parts: HouseParts, raster: CellRaster, known_free: np.ndarray, known_wall: np.ndarray) -> bool:
    """Whether ``parts`` shows every pixel seen free as free and every seen obstacle as one."""
    free = raster.raster(parts.free())
    return bool(free[known_free].all() and not free[known_wall].any())


#: What the posterior draws again, from most to least known (:func:`posterior_chooser`).
LEVELS: dict[str, str] = {
    "doors": "every true wall kept, the unseen doors drawn again (reads the hidden walls)",
    "rooms": "the house's outer rectangle kept, its rooms and doors drawn again consistent with the known "
    "map (reads the outer rectangle only)",
}


class HousePosterior:
    """The houses one posterior keeps over an episode (``"doors"`` or ``"rooms"``, see
    :func:`posterior_chooser`): :meth:`draw` gives the houses for the current moment, drawing
    new ones from one generator seeded by ``seed``, in decision order.

    Raises:
        ConfigError: ``samples`` below 1, an unknown level, or no parts for ``"doors"``.
    """

    def __init__(self, parts_of: Any, samples: int = 8, seed: int = 0, level: str = "doors",
                 distribution: HouseDistribution | None = None, attempts: int = 50) -> None:
        if not (isinstance(samples, int) and samples >= 1):
            raise ConfigError(f"posterior samples must be an integer >= 1, got {samples!r}")
        if level not in LEVELS:
            raise ConfigError(f"posterior level {level!r}; expected one of {list(LEVELS)}")
        if parts_of is None and level != "rooms":
            raise ConfigError(f"posterior level {level!r} needs the house's parts (parts_of)")
        self.parts_of, self.samples, self.level, self.attempts = parts_of, samples, level, attempts
        self.distribution = distribution if distribution is not None else HouseDistribution()
        self.rng = np.random.default_rng(seed)
        self._cache: dict[int, tuple[Any, HouseParts, list[tuple[int, int]], CellRaster]] = {}
        self._pool: list[HouseParts] = []

    def raster_of(self, env: Any) -> tuple[HouseParts, list[tuple[int, int]], CellRaster]:
        """The parts known of ``env``'s house (the outline only without ``parts_of``), its door
        pairs and its raster (computed once per house)."""
        key = id(env.world)
        if key not in self._cache or self._cache[key][0] is not env.world:
            shape, resolution = env.world.plan.shape, env.config.resolution
            if self.parts_of is None:  # the outline only, read from the raster
                spec = outline_spec(shape, resolution, self.distribution)
                parts = HouseParts(spec, [], [], [])
                corner = wall_sides(spec)[0]
                raster = CellRaster.at((corner, corner), parts.free().shape, shape, resolution)
            else:
                parts = self.parts_of(env)
                raster = CellRaster.of(parts, shape, resolution)
                if not (raster.raster(parts.free()) == ~env.world.plan.occupied).all():
                    raise ConfigError(f"the house parts given for {env.map_name!r} are not its map")
            self._cache.clear()
            self._pool.clear()
            self._cache[key] = (env.world, parts, door_pairs(parts), raster)
        _, parts, pairs, raster = self._cache[key]
        return parts, pairs, raster

    def draw(self, env: Any, view: RobotView) -> tuple[list[HouseParts], CellRaster]:
        """The houses for this moment of ``env`` (up to ``samples``; none where nothing agrees
        after ``attempts`` tries) and the raster that maps their cells onto the map."""
        parts, pairs, raster = self.raster_of(env)
        free, unknown = view.free_value, view.unknown_value
        seen = np.asarray(env.known_map)
        hidden = seen == unknown
        if self.level == "doors":
            return [replace(parts, doors=sample_doors(parts, pairs, raster, hidden, self.rng))
                    for _ in range(self.samples)], raster
        known_free, known_wall = seen == free, ~hidden & (seen != free)
        pool = self._pool
        pool[:] = [h for h in pool if agrees(h, raster, known_free, known_wall)]
        if len(pool) < self.samples:  # the seen cells only when houses must be drawn
            cells = seen_cells(raster, parts.free().shape, known_free, known_wall)
        while len(pool) < self.samples:
            house = sample_house(parts.spec, self.distribution, raster, cells, known_free, known_wall,
                                 self.rng, self.attempts)
            if house is None:
                break
            pool.append(house)
        return list(pool), raster

    def occupied(self, env: Any, view: RobotView) -> np.ndarray | None:
        """``float32[map]``: the share of this moment's drawn houses occupying each pixel, or
        None where none was drawn (:meth:`draw`)."""
        return occupied_share(*self.draw(env, view))


def occupied_share(houses: list[HouseParts], raster: CellRaster) -> np.ndarray | None:
    """``float32[map]``: the share of ``houses`` occupying each pixel of the map (``raster``), or
    None for no house."""
    if not houses:
        return None
    return np.asarray(np.mean([~raster.raster(h.free()) for h in houses], axis=0, dtype=np.float32))


def posterior_chooser(parts_of: Any, samples: int = 8, seed: int = 0, bound: int = 3000,
                      record: list[dict[str, Any]] | None = None, level: str = "doors",
                      distribution: HouseDistribution | None = None, attempts: int = 50,
                      record_occupied: bool = False) -> Chooser:
    """A :data:`oi.explorers.methods.Chooser`: the method whose mean simulated cost over
    ``samples`` drawn houses is least (the reference on ties).

    Args:
        parts_of: ``env -> HouseParts`` of the environment's current house (e.g.
            ``lambda env: house_parts_for_seed(seed)``); ``"rooms"`` reads only its outline, and
            with ``None`` it reads the outline from the map's raster (:func:`outline_spec`): then
            the chooser reads nothing the robot has not seen but the box the house fills.
        samples: Houses drawn per decision (at least 1).
        seed: Seed of the draws (one generator per chooser, drawn in decision order).
        bound: Steps after which a simulation stops.
        record: If given, each decision appends ``{"true": costs on the true house, "samples":
            costs on each drawn house, "chosen": index, "drawn": how many houses were drawn}``
            (the true costs cost one more simulation per decision); with ``record_occupied`` also
            ``"occupied"``: float32[map] the share of the drawn houses occupying each pixel, or
            None (:func:`occupied_share`; not JSON, so off by default).
        level: A key of :data:`LEVELS`. ``"doors"`` draws :func:`sample_doors` afresh at every
            decision. ``"rooms"`` draws :func:`sample_house` (room count and corridor from
            ``distribution``, the generator's default by default) and keeps the drawn houses
            that still agree with the known map from one decision to the next, drawing new ones
            (up to ``attempts`` tries each) to make up ``samples``; with none, the decision
            takes the optimistic world (unknown free inside the known map's grown box).
            (:class:`HousePosterior` keeps them.)

    Raises:
        ConfigError: ``samples`` below 1, an unknown level, or no parts for ``"doors"``.
    """
    posterior = HousePosterior(parts_of, samples, seed, level, distribution, attempts)

    def choose(explorer: MethodsExplorer, view: RobotView, moment: MethodMoment) -> int:
        env = explorer.env
        posterior.raster_of(env)  # a new house resets the pool before the start is taken
        start = RolloutStart(env, explorer.planner, METHOD_RULE, view)
        frame, free, unknown = start.frame, view.free_value, view.unknown_value
        known, p = frame.known, frame.pad
        truth = start.occupied.copy()
        drawn, raster = posterior.draw(env, view)
        costs = []
        for house in drawn:
            occupied = truth.copy()
            occupied[p:-p, p:-p] = ~raster.raster(house.free())
            world = band_world(known, occupied, np.inf, p, free, unknown)
            costs.append(imagined_costs(start, view, moment, world, int((world == free).sum()), bound))
        if not drawn:  # nothing agrees: the optimistic world
            world = band_world(known, truth, 0.0, p, free, unknown)
            costs.append(imagined_costs(start, view, moment, world, int((world == free).sum()), bound))
        table = np.array(costs)  # nan: the method has no target (on every drawn house alike)
        mean = table.mean(axis=0)
        mean = np.where(np.isfinite(mean), mean, np.inf)
        best = int(np.argmin(mean))
        chosen = best if mean[best] < mean[0] else 0
        if record is not None:
            world = band_world(known, truth, np.inf, p, free, unknown)
            true_costs = imagined_costs(start, view, moment, world, int((world == free).sum()), bound)
            entry = {"true": true_costs.tolist(), "samples": table.tolist(), "chosen": chosen,
                     "drawn": len(drawn)}
            if record_occupied:
                entry["occupied"] = occupied_share(drawn, raster)
            record.append(entry)
        return chosen

    return choose


class PosteriorExplorer(MethodsExplorer):
    """:class:`oi.explorers.methods.MethodsExplorer` choosing by :func:`posterior_chooser`."""

    def __init__(self, env: gym.Env[Any, Any] | ExplorationEnv, parts_of: Any, samples: int = 8,
                 seed: int = 0, record: list[dict[str, Any]] | None = None, level: str = "doors",
                 distribution: HouseDistribution | None = None) -> None:
        super().__init__(env, posterior_chooser(parts_of, samples, seed, record=record, level=level,
                                                distribution=distribution))
        self.samples, self.seed, self.level = samples, seed, level
