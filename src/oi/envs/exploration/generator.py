"""A seeded procedural house generator: rooms, doors and corridors, written as a HouseExpo contour.

The house rectangle is cut into rooms by binary space partitioning (an optional corridor strip
first, along the long side), walls of ``wall`` metres separate neighbouring rooms, and doors are
cut through the walls along a random spanning tree of the room adjacency graph: every room is
reachable, and because the doors form a tree the free space has no hole, so its boundary is one
closed contour, exactly what the HouseExpo format stores.

Two styles (:data:`STYLES`): ``"rectangular"``, the houses above (every built-in map, the
training and evaluation houses); and ``"irregular"``, closer to real floor plans where it matters
for exploration: a corridor that branches (a second corridor across one side of the first), an
outline that is not a rectangle (rooms on the outer wall left out: L, T and U shapes), doors of
different widths, and open-plan rooms (some doors widened to the whole shared wall, which joins
two rooms into one L-shaped or long space). :data:`LARGE_HOUSES` and :func:`large_house` give the
large houses of that style (10 to 24 rooms, about 420 to 1,160 m² free, up to 50 m across), on
seeds of their own (:data:`LARGE_SEED_START` on), disjoint from the training and evaluation seeds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from oi.envs.exploration.floorplan import HouseLayout
from oi.errors import ConfigError
from oi.utils.numbers import MAX_SEED, check_integer, check_real, is_integer, is_real, plain_fields

#: Side of the construction grid, in metres: every coordinate of a generated house is a multiple.
CELL: float = 0.1

#: A rectangle of construction cells: ``(x0, y0, x1, y1)``, half-open.
Rect = tuple[int, int, int, int]  # x0, y0, x1, y1 in cells, half-open

#: Houses of seeds below this are training houses; the evaluation set starts here
#: (:mod:`oi.envs.exploration.maps`).
EVAL_SEED_START: int = 1_000_000

#: Seeds of the large houses (:func:`large_house`) start here, past the evaluation set's.
LARGE_SEED_START: int = 2_000_000

#: Generator styles (name -> what it draws).
STYLES: dict[str, str] = {
    "rectangular": "a rectangle cut into rooms, one corridor along the long side, 1 m doors",
    "irregular": "a branching corridor, an outline with rooms left out, doors 0.9 to 1.3 m wide, "
    "some rooms open to each other along their whole shared wall",
}

#: Room types written to ``room_category``, from the HouseExpo vocabulary.
_ROOM_TYPES = ("bedroom", "kitchen", "bathroom", "dining_room", "office", "bedroom", "bathroom")


@dataclass(frozen=True)
class HouseSpec:
    """Parameters of a generated house.

    Attributes:
        width: Outer width, metres.
        height: Outer height, metres.
        n_rooms: Rooms to cut, the corridor included (fewer if the house is too small for them).
        corridor: Start with a corridor strip along the long side (needs ``n_rooms >= 3``).
        door_width: Width of every door, metres.
        wall: Thickness of interior walls, metres.
        min_room: Smallest side of a room, metres.
        corridor_width: Width of the corridor strip, metres.
        style: ``"rectangular"`` or ``"irregular"`` (:data:`STYLES`); with ``"irregular"`` the
            doors are ``door_width`` -0.1 to +0.3 m wide.
    """

    width: float = 12.0
    height: float = 9.0
    n_rooms: int = 5
    corridor: bool = True
    door_width: float = 1.0
    wall: float = 0.2
    min_room: float = 2.4
    corridor_width: float = 1.4
    style: str = "rectangular"

    def validate(self) -> None:
        """Raise :class:`ConfigError` on a value outside what the generator accepts."""
        plain_fields(self)
        if self.style not in STYLES:
            raise ConfigError(f"unknown house style {self.style!r}; expected one of {sorted(STYLES)}")
        check_integer("n_rooms", self.n_rooms, 1)
        for name in ("width", "height", "door_width", "wall", "min_room", "corridor_width"):
            check_real(name, getattr(self, name), 0.0, low_open=True)
        if not isinstance(self.corridor, bool):
            raise ConfigError(f"corridor must be true or false, got {self.corridor!r}")
        if min(self.width, self.height) < self.min_room:
            raise ConfigError(
                f"house of {self.width} x {self.height} m is smaller than min_room={self.min_room} m"
            )
        if self.min_room < self.door_width + 2 * self.wall:
            raise ConfigError(
                f"min_room={self.min_room} m cannot hold a door of {self.door_width} m between walls"
            )
        if max(self.width, self.height) > 200:
            raise ConfigError(f"house sides must be at most 200 m, got {self.width} x {self.height}")


def _pair(name: str, value: object, expected: str) -> tuple:  # type: ignore[type-arg]
    """``value`` as a pair, or a ConfigError naming ``name``."""
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise ConfigError(f"{name} must be {expected}, got {value!r}")
    return tuple(value)


@dataclass(frozen=True)
class HouseDistribution:
    """The distribution of generated houses (sizes and room counts).

    The house rectangle's area is uniform in ``area_m2``, its aspect ratio (long over short side)
    uniform in ``aspect``, its orientation (wide or tall) a coin flip, its room count uniform in
    ``rooms`` (both ends included; a corridor counts as a room), and it has a corridor with
    probability ``corridor_probability``. With the defaults the free area is about 145 to 270 m²
    (walls take the rest), from 4 to 8 rooms.

    Attributes:
        rooms: ``(fewest, most)`` rooms.
        area_m2: ``(smallest, largest)`` outer area, square metres.
        aspect: ``(lowest, highest)`` ratio of the long side to the short one.
        corridor_probability: Probability of a corridor strip.
        door_width: Width of every door, metres.
        style: The generator's style (:data:`STYLES`; it draws nothing more from the seed's
            generator, so the houses of the default style are those of the first release).
        wall: Thickness of interior walls, metres.
    """

    rooms: tuple[int, int] = (4, 8)
    area_m2: tuple[float, float] = (150.0, 300.0)
    aspect: tuple[float, float] = (1.0, 1.6)
    corridor_probability: float = 0.6
    door_width: float = 1.0
    style: str = "rectangular"
    wall: float = 0.2

    def __post_init__(self) -> None:
        plain_fields(self)
        if self.style not in STYLES:
            raise ConfigError(f"unknown house style {self.style!r}; expected one of {sorted(STYLES)}")
        lo, hi = _pair("rooms", self.rooms, "(fewest, most) integers with 1 <= fewest <= most <= 40")
        if not (is_integer(lo) and is_integer(hi) and 1 <= lo <= hi <= 40):
            raise ConfigError(
                f"rooms must be (fewest, most) integers with 1 <= fewest <= most <= 40, got {self.rooms!r}"
            )
        a0, a1 = _pair("area_m2", self.area_m2, "(smallest, largest) within [10, 10000] m²")
        if not (is_real(a0) and is_real(a1) and math.isfinite(a0) and math.isfinite(a1)
                and 10 <= a0 <= a1 <= 10_000):
            raise ConfigError(
                f"area_m2 must be (smallest, largest) within [10, 10000] m², got {self.area_m2!r}"
            )
        r0, r1 = _pair("aspect", self.aspect, "(lowest, highest) within [1, 4]")
        if not (is_real(r0) and is_real(r1) and math.isfinite(r0) and math.isfinite(r1)
                and 1 <= r0 <= r1 <= 4):
            raise ConfigError(f"aspect must be (lowest, highest) within [1, 4], got {self.aspect!r}")
        check_real("corridor_probability", self.corridor_probability, 0.0, 1.0)
        check_real("door_width", self.door_width, 0.5, 2.0)
        check_real("wall", self.wall, 0.05, 0.5)

    def spec(self, rng: np.random.Generator) -> HouseSpec:
        """A house specification drawn from the distribution."""
        area = float(rng.uniform(*self.area_m2))
        ratio = float(rng.uniform(*self.aspect))
        long_side = math.sqrt(area * ratio)
        short_side = area / long_side
        wide = bool(rng.integers(2))
        rooms = int(rng.integers(self.rooms[0], self.rooms[1] + 1))
        corridor = bool(rng.random() < self.corridor_probability)
        width, height = (long_side, short_side) if wide else (short_side, long_side)
        return HouseSpec(
            width=round(width, 1), height=round(height, 1), n_rooms=rooms, corridor=corridor,
            door_width=self.door_width, style=self.style, wall=self.wall,
        )


#: The large houses (:func:`large_house`): irregular, 10 to 24 rooms, 450 to 1,300 m² outside
#: (about 420 to 1,160 m² free once rooms are left out of the outline and walls drawn), aspect
#: ratio up to 2 (up to about 50 m across), always a corridor.
LARGE_HOUSES: HouseDistribution = HouseDistribution(
    rooms=(10, 24), area_m2=(450.0, 1300.0), aspect=(1.0, 2.0), corridor_probability=1.0, style="irregular"
)


def large_house_seeds(count: int) -> list[int]:
    """The seeds of the first ``count`` large houses (``LARGE_SEED_START`` on).

    Raises:
        ConfigError: ``count`` outside ``1 .. 10000``.
    """
    if not 1 <= count <= 10_000:
        raise ConfigError(f"large house set size must be in 1..10000, got {count}")
    return [LARGE_SEED_START + i for i in range(count)]


def large_house(seed: int) -> HouseLayout:
    """The large house of ``seed`` (:data:`LARGE_HOUSES`), named ``large-SEED``."""
    layout = house_for_seed(seed, LARGE_HOUSES)
    return HouseLayout(layout.verts, f"large-{seed}", layout.room_num, layout.bbox, layout.room_category)


def house_for_seed(seed: int, distribution: HouseDistribution | None = None) -> HouseLayout:
    """The house of ``seed``: its specification and its layout both drawn from the seed.

    Raises:
        ConfigError: a negative seed.
    """
    parts = house_parts_for_seed(seed, distribution)
    return house_layout(parts, f"house-{seed}")


def house_parts_for_seed(seed: int, distribution: HouseDistribution | None = None) -> HouseParts:
    """The rooms and doors of the house of ``seed`` (:func:`house_for_seed` is their layout).

    Raises:
        ConfigError: a negative seed.
    """
    seed = check_integer("house seed", seed, 0, MAX_SEED)
    dist = distribution if distribution is not None else HouseDistribution()
    rng = np.random.default_rng([seed, 0x48534545])
    for _ in range(10):  # a specification with no connected layout draws another (rare)
        spec = dist.spec(rng)
        try:
            return generate_parts(spec, int(rng.integers(2**31)))
        except ConfigError:
            continue
    raise ConfigError(f"no house could be generated for seed {seed} from {dist}")


@dataclass(frozen=True)
class HouseParts:
    """What a generated house is made of, in construction cells (:data:`CELL`).

    Attributes:
        spec: Its specification.
        rooms: Each room's rectangle ``(x0, y0, x1, y1)``, half-open, walls included.
        kinds: Each room's type (``"corridor"`` for a corridor).
        doors: Each door's rectangle, cut through a wall along the spanning tree of the rooms.
    """

    spec: HouseSpec
    rooms: list[Rect]
    kinds: list[str]
    doors: list[Rect]

    def free(self) -> np.ndarray:
        """``bool[h, w]``: the free construction cells (rooms inside their walls, and doors)."""
        return _free_cells(self.rooms, self.doors, self.spec)


def generate_house(spec: HouseSpec, seed: int, *, name: str | None = None) -> HouseLayout:
    """Generate a house from ``spec``; the same ``(spec, seed)`` always gives the same layout.

    Raises:
        ConfigError: ``spec`` is invalid, or no connected layout was found for it.
    """
    return house_layout(generate_parts(spec, seed), name or f"generated-{seed}")


def generate_parts(spec: HouseSpec, seed: int) -> HouseParts:
    """The rooms and doors :func:`generate_house` draws for ``(spec, seed)``.

    Raises:
        ConfigError: ``spec`` is invalid, or no connected layout was found for it.
    """
    spec.validate()
    rng = np.random.default_rng(seed)
    irregular = spec.style == "irregular"
    best: tuple[list[Rect], list[str], list[Rect]] | None = None
    for _ in range(50):  # random cuts can leave rooms too small to cut again: try other cuts
        if irregular:
            rooms, kinds = _partition_irregular(spec, rng)
            doors = _doors(rooms, kinds, spec, rng, irregular=True)
        else:
            rooms, kinds = _partition(spec, rng)
            doors = _doors(rooms, kinds, spec, rng)
        if doors is None:
            continue
        if best is None or len(rooms) > len(best[0]):
            best = (rooms, kinds, doors)
        if len(rooms) >= spec.n_rooms:
            break
    if best is None:
        raise ConfigError(f"no connected house found for {spec} with seed {seed}")
    return HouseParts(spec, *best)


def house_layout(parts: HouseParts, name: str) -> HouseLayout:
    """The HouseExpo contour of ``parts``, named ``name``."""
    spec, rooms, kinds = parts.spec, parts.rooms, parts.kinds
    irregular = spec.style == "irregular"
    verts = _trace_contour(parts.free()) * CELL
    if irregular:  # the outline may not fill the rectangle: the contour's own box
        lo, hi = verts.min(axis=0), verts.max(axis=0)
        box = {"min": [round(float(lo[0]), 6), round(float(lo[1]), 6)],
               "max": [round(float(hi[0]), 6), round(float(hi[1]), 6)]}
    categories: dict[str, list[list[float]]] = {}
    for rect, kind in zip(rooms, kinds, strict=True):
        category = "hallway" if kind == "corridor" else kind  # HouseExpo's name for it
        categories.setdefault(category, []).append([round(v * CELL, 6) for v in rect])
    w, h = to_cells(spec.width), to_cells(spec.height)
    if not irregular:
        box = {"min": [0.0, 0.0], "max": [round(w * CELL, 6), round(h * CELL, 6)]}
    return HouseLayout(
        verts=verts,
        id=name,
        room_num=len(rooms),
        bbox=box,
        room_category=categories,
    )


def max_rooms(spec: HouseSpec) -> int:
    """The most rooms :func:`generate_house` can cut for ``spec``'s size (corridor included).

    Every cut leaves both parts at least ``min_room`` wide, so a side of ``s`` metres holds at
    most ``floor(s / min_room)`` rooms across, and the house at most the product (plus the
    corridor, whose strip is taken first). The generator reaches it only with lucky cuts; it
    tries 50 partitions and keeps the one with the most rooms.
    """
    spec.validate()
    w, h = to_cells(spec.width), to_cells(spec.height)
    side = to_cells(spec.min_room)
    cw = to_cells(spec.corridor_width)
    grid = (w // side) * (h // side)
    span, across = (h, w) if w >= h else (w, h)
    if spec.corridor and spec.n_rooms >= 3 and span >= 2 * side + cw:
        return 1 + (across // side) * ((span - cw) // side)
    return grid


def to_cells(metres: float) -> int:
    """``metres`` in construction cells (:data:`CELL`), rounded."""
    return round(metres / CELL)



def _partition(spec: HouseSpec, rng: np.random.Generator) -> tuple[list[Rect], list[str]]:
    w, h = to_cells(spec.width), to_cells(spec.height)
    min_side = to_cells(spec.min_room)
    rooms: list[Rect] = [(0, 0, w, h)]
    kinds = ["room"]
    cw = to_cells(spec.corridor_width)
    if spec.corridor and spec.n_rooms >= 3:
        long_x = w >= h
        span = h if long_x else w
        if span >= 2 * min_side + cw:
            at = int(rng.integers(min_side, span - min_side - cw + 1))
            rooms = corridor_cut((0, 0, w, h), at, cw, vertical=not long_x)
            kinds = ["room", "corridor", "room"]
    while len(rooms) < spec.n_rooms:
        order = sorted(
            (i for i, k in enumerate(kinds) if k != "corridor"),
            key=lambda i: -(rooms[i][2] - rooms[i][0]) * (rooms[i][3] - rooms[i][1]),
        )
        for i in order:
            halves = _split(rooms[i], min_side, rng)
            if halves is not None:
                rooms[i : i + 1] = list(halves)
                kinds[i : i + 1] = ["room", "room"]
                break
        else:
            break
    order = sorted(
        range(len(rooms)), key=lambda i: -(rooms[i][2] - rooms[i][0]) * (rooms[i][3] - rooms[i][1])
    )
    names = iter(_ROOM_TYPES[int(j) % len(_ROOM_TYPES)] for j in rng.permutation(64))
    labels = list(kinds)
    first = True
    for i in order:
        if labels[i] == "corridor":
            continue
        labels[i] = "living_room" if first else next(names)
        first = False
    return rooms, labels


def _partition_irregular(spec: HouseSpec, rng: np.random.Generator) -> tuple[list[Rect], list[str]]:
    """Rooms of the ``"irregular"`` style: a main corridor along the long side, a branch across
    the larger side (when it fits), rooms cut as in :func:`_partition`, then up to a quarter of
    the rooms on the outer wall left out (the outline), keeping the rooms connected."""
    w, h = to_cells(spec.width), to_cells(spec.height)
    min_side = to_cells(spec.min_room)
    cw = to_cells(spec.corridor_width)
    rooms: list[Rect] = [(0, 0, w, h)]
    kinds = ["room"]
    drop = int(rng.integers(0, max(1, spec.n_rooms // 5) + 1)) if spec.n_rooms >= 6 else 0
    target = spec.n_rooms + drop
    if spec.corridor and spec.n_rooms >= 3:
        long_x = w >= h
        span = h if long_x else w
        if span >= 2 * min_side + cw:
            at = int(rng.integers(min_side, span - min_side - cw + 1))
            rooms = corridor_cut((0, 0, w, h), at, cw, vertical=not long_x)
            kinds = ["room", "corridor", "room"]
            side = 0 if rect_area(rooms[0]) >= rect_area(rooms[2]) else 2
            x0, y0, x1, y1 = rooms[side]
            length = x1 - x0 if long_x else y1 - y0  # along the main corridor
            if target >= 8 and length >= 2 * min_side + cw:
                cut = int(rng.integers(min_side, length - min_side - cw + 1))
                rooms[side : side + 1] = corridor_cut(rooms[side], cut, cw, vertical=long_x)
                kinds[side : side + 1] = ["room", "corridor", "room"]
    while len(rooms) < target:
        order = sorted((i for i, k in enumerate(kinds) if k != "corridor"),
                       key=lambda i: -rect_area(rooms[i]))
        for i in order:
            halves = _split(rooms[i], min_side, rng)
            if halves is not None:
                rooms[i : i + 1] = list(halves)
                kinds[i : i + 1] = ["room", "room"]
                break
        else:
            break
    for _ in range(drop):
        outer = [i for i, k in enumerate(kinds) if k != "corridor" and on_outline(rooms[i], w, h)]
        for i in rng.permutation(len(outer)).tolist():
            rest = rooms[: outer[i]] + rooms[outer[i] + 1 :]
            if len(rest) > spec.n_rooms - 1 and rooms_connected(rest):
                del rooms[outer[i]]
                del kinds[outer[i]]
                break
    names = iter(_ROOM_TYPES[int(j) % len(_ROOM_TYPES)] for j in rng.permutation(64))
    labels = list(kinds)
    first = True
    for i in sorted(range(len(rooms)), key=lambda i: -rect_area(rooms[i])):
        if labels[i] != "corridor":
            labels[i] = "living_room" if first else next(names)
            first = False
    return rooms, labels


def corridor_cut(rect: Rect, at: int, width: int, *, vertical: bool) -> list[Rect]:
    """``rect`` cut into a room, a strip of ``width`` cells from ``at`` (a corridor) and a room:
    across x (walls along y) when ``vertical``, across y otherwise."""
    x0, y0, x1, y1 = rect
    if vertical:
        return [(x0, y0, x0 + at, y1), (x0 + at, y0, x0 + at + width, y1), (x0 + at + width, y0, x1, y1)]
    return [(x0, y0, x1, y0 + at), (x0, y0 + at, x1, y0 + at + width), (x0, y0 + at + width, x1, y1)]


def rect_area(rect: Rect) -> int:
    """The area of ``rect``, cells."""
    return (rect[2] - rect[0]) * (rect[3] - rect[1])


def on_outline(rect: Rect, w: int, h: int) -> bool:
    """Whether ``rect`` touches the outer wall of a ``w`` x ``h`` cell house."""
    return rect[0] == 0 or rect[1] == 0 or rect[2] == w or rect[3] == h


def rooms_touch(a: Rect, b: Rect) -> bool:
    """Whether two rooms share a stretch of wall (not just a corner)."""
    if a[2] == b[0] or b[2] == a[0]:
        return min(a[3], b[3]) - max(a[1], b[1]) > 0
    if a[3] == b[1] or b[3] == a[1]:
        return min(a[2], b[2]) - max(a[0], b[0]) > 0
    return False


def rooms_connected(rooms: list[Rect]) -> bool:
    """Whether every room can be reached from the first through shared walls."""
    seen = {0}
    todo = [0]
    while todo:
        a = todo.pop()
        for b in range(len(rooms)):
            if b not in seen and rooms_touch(rooms[a], rooms[b]):
                seen.add(b)
                todo.append(b)
    return len(seen) == len(rooms)


def _split(rect: Rect, min_side: int, rng: np.random.Generator) -> tuple[Rect, Rect] | None:
    x0, y0, x1, y1 = rect
    w, h = x1 - x0, y1 - y0
    vertical = w >= h  # cut across the longer side
    span = w if vertical else h
    if span < 2 * min_side:
        return None
    at = int(rng.integers(min_side, span - min_side + 1))
    if vertical:
        return (x0, y0, x0 + at, y1), (x0 + at, y0, x1, y1)
    return (x0, y0, x1, y0 + at), (x0, y0 + at, x1, y1)


def _doors(
    rooms: list[Rect], kinds: list[str], spec: HouseSpec, rng: np.random.Generator, *, irregular: bool = False
) -> list[Rect] | None:
    """Doors along a random spanning tree of the adjacency graph (corridor links first).

    With ``irregular``, each door's width is drawn from ``door_width - 0.1 .. door_width + 0.3`` m,
    and a door between two rooms (one between a room and a corridor) is widened to the whole
    shared wall with probability 0.3 (0.1): an open-plan opening.
    """
    door = to_cells(spec.door_width)
    sides = wall_sides(spec)
    candidates: list[tuple[int, int, int, Rect]] = []
    for a in range(len(rooms)):
        for b in range(a + 1, len(rooms)):
            if irregular:
                corridor = "corridor" in (kinds[a], kinds[b])
                width = door + int(rng.integers(-1, 4))
                opening = bool(rng.random() < (0.1 if corridor else 0.3))
                cut = door_between(rooms[a], rooms[b], width, sides, rng, whole_wall=opening)
            else:
                cut = door_between(rooms[a], rooms[b], door, sides, rng)
            if cut is not None:
                corridor = "corridor" in (kinds[a], kinds[b])
                candidates.append((0 if corridor else 1, a, b, cut))
    return spanning_doors(len(rooms), candidates, rng)


def spanning_doors(n_rooms: int, candidates: list[tuple[int, int, int, Rect]], rng: np.random.Generator,
                   fixed: list[tuple[int, int, Rect]] | None = None) -> list[Rect] | None:
    """The doors of a random spanning tree of ``n_rooms`` rooms (Kruskal's order).

    Args:
        n_rooms: Rooms to join.
        candidates: ``(rank, a, b, door)`` per pair of rooms that can have a door; lower ranks
            come first (corridor links), in a random order within a rank.
        rng: Draws the order.
        fixed: ``(a, b, door)`` of doors that must be in the tree, joined first.

    Returns:
        The fixed doors, then the tree's other doors; ``None`` when the fixed doors close a cycle
        or the candidates cannot join every room.
    """
    parent = list(range(n_rooms))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    doors: list[Rect] = []
    for a, b, cut in fixed or []:
        if root(a) == root(b):
            return None
        parent[root(a)] = root(b)
        doors.append(cut)
    keys = rng.permutation(len(candidates))
    ranked = sorted(zip(keys.tolist(), candidates, strict=True), key=lambda kc: (kc[1][0], kc[0]))
    for _, (_, a, b, cut) in ranked:
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[ra] = rb
            doors.append(cut)
    return doors if len(doors) == n_rooms - 1 else None


def door_between(
    a: Rect, b: Rect, door: int, sides: tuple[int, int], rng: np.random.Generator, *, whole_wall: bool = False
) -> Rect | None:
    """A door of ``door`` cells at a random place of the wall rooms ``a`` and ``b`` share (with
    ``whole_wall``, the whole wall but its ends), or ``None`` if they share none wide enough."""
    ax0, ay0, ax1, ay1 = a
    bx0, by0, bx1, by1 = b
    below, above = sides
    margin = max(below, above) + 1
    for shared, lo, hi, vertical in (
        (ax1 if ax1 == bx0 else bx1 if bx1 == ax0 else None, max(ay0, by0), min(ay1, by1), True),
        (ay1 if ay1 == by0 else by1 if by1 == ay0 else None, max(ax0, bx0), min(ax1, bx1), False),
    ):
        if shared is None or hi - lo < door + 2 * margin:
            continue
        if whole_wall:  # the whole shared wall but its ends (the walls that meet it stay whole)
            door = hi - lo - 2 * margin
        at = int(rng.integers(lo + margin, hi - margin - door + 1))
        if vertical:
            return (shared - above, at, shared + below, at + door)
        return (at, shared - above, at + door, shared + below)
    return None


def wall_sides(spec: HouseSpec) -> tuple[int, int]:
    """Cells of a wall on the high and low side of the line it is drawn on: ``(lo, hi)``, a wall
    along ``x = s`` covering cells ``s - hi .. s + lo - 1``. ``"rectangular"``: ``wall / 2`` each
    side (at least one cell); ``"irregular"``: ``wall`` in all, at least one cell (0.1 m)."""
    if spec.style == "irregular":
        cells = max(1, to_cells(spec.wall))
        return cells // 2, (cells + 1) // 2
    half = max(1, to_cells(spec.wall) // 2)
    return half, half


def _free_cells(rooms: list[Rect], doors: list[Rect], spec: HouseSpec) -> np.ndarray:
    w, h = to_cells(spec.width), to_cells(spec.height)
    lo, hi = wall_sides(spec)
    free = np.zeros((h, w), dtype=bool)
    for x0, y0, x1, y1 in rooms:
        free[y0 + lo : y1 - hi, x0 + lo : x1 - hi] = True
    for x0, y0, x1, y1 in doors:
        free[y0:y1, x0:x1] = True
    return free


def _trace_contour(free: np.ndarray) -> np.ndarray:
    """The boundary of a simply connected set of cells, as corner points ``(x, y)`` in cells.

    The boundary edges are oriented with the free cells on their left-hand side when walking
    with ``y`` downward; the walk starts at the smallest corner ``(x, y)`` and corners where the
    boundary goes straight on are dropped.
    """
    w = free.shape[1]
    nxt, edges = _boundary_edges(np.ascontiguousarray(free, dtype=np.bool_))
    loop = _walk_loop(nxt, w + 1)
    if loop.shape[0] != edges:
        raise ConfigError("the generated free space has a hole; it cannot be a single contour")
    pts = loop.astype(np.float64)
    prev, after = np.roll(pts, 1, axis=0), np.roll(pts, -1, axis=0)
    cross = (pts[:, 0] - prev[:, 0]) * (after[:, 1] - pts[:, 1]) - (pts[:, 1] - prev[:, 1]) * (
        after[:, 0] - pts[:, 0]
    )
    return pts[cross != 0]


@njit(cache=True)
def _boundary_edges(free):  # type: ignore[no-untyped-def]
    """``next[corner]`` of every boundary corner (``-1`` elsewhere; corner ``(x, y)`` is
    ``y * (w + 1) + x``) and the number of corners with an edge, cells taken in row-major order
    (a later edge out of the same corner replaces an earlier one)."""
    h, w = free.shape
    width = w + 1
    nxt = np.full((h + 1) * width, -1, dtype=np.int64)
    for r in range(h):
        for c in range(w):
            if not free[r, c]:
                continue
            if r == 0 or not free[r - 1, c]:
                nxt[r * width + c + 1] = r * width + c
            if r == h - 1 or not free[r + 1, c]:
                nxt[(r + 1) * width + c] = (r + 1) * width + c + 1
            if c == 0 or not free[r, c - 1]:
                nxt[r * width + c] = (r + 1) * width + c
            if c == w - 1 or not free[r, c + 1]:
                nxt[(r + 1) * width + c + 1] = r * width + c + 1
    edges = 0
    for k in range(nxt.shape[0]):
        if nxt[k] >= 0:
            edges += 1
    return nxt, edges


@njit(cache=True)
def _walk_loop(nxt, width):  # type: ignore[no-untyped-def]
    """The corners ``(x, y)`` of the loop through the smallest corner (by ``x``, then ``y``)."""
    start = -1
    for k in range(nxt.shape[0]):
        if nxt[k] >= 0:
            x, y = k % width, k // width
            if start < 0 or x < start % width or (x == start % width and y < start // width):
                start = k
    out = np.empty((nxt.shape[0], 2), dtype=np.int64)
    n = 0
    point = start
    while True:
        out[n, 0], out[n, 1] = point % width, point // width
        n += 1
        point = nxt[point]
        if point == start or point < 0 or n >= nxt.shape[0]:
            break
    return out[:n].copy()
