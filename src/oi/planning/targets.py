"""Frontier targets on the robot's view, how to score them, and the routes to them.

One implementation serves the classic explorers (:mod:`oi.explorers`) and the planner options
(:mod:`oi.options.library.planners`):

1. :func:`frontier_targets`: the candidate poses, from one of two sets (:data:`CANDIDATE_SETS`):
   ``"clusters"``, the frontier pixels grouped into clusters
   (:func:`oi.planning.kernels.frontier_clusters`), each cluster's target the reachable pose of
   the robot's lattice nearest to the cluster's representative pixel; or ``"frontier_nodes"``,
   every reachable lattice pose within 1 m of a frontier pixel
   (:func:`oi.planning.kernels.nodes_near_frontier`). For each target: its
   *gain*, the unknown area an optimistic all-round scan from it would see on the known map
   (unknown space treated as free, known obstacles block), and its *distance*, the length of a
   shortest route there on the known map with the robot's clearance (one breadth-first search
   over the pose lattice gives all of them; :func:`plan_route` then plans the chosen route with
   A*, of the same length).
2. A utility per target: :func:`gain_per_distance` (Gonzalez-Banos and Latombe 2002),
   :func:`gain_minus_distance` and :func:`negative_distance` (nearest frontier); and filters
   (:func:`in_direction`, :func:`in_room`); :func:`best_target` picks the best.
3. :class:`Route`: the moves to the chosen target; :func:`route_end` says when following it
   should stop: the target is reached, its remaining gain has collapsed (it has been seen), or
   the next move is blocked.

:class:`FrontierPlanner` caches the targets of a moment and remembers, per episode, the targets
already reached, so that several options of one environment share one computation per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, NamedTuple

import numpy as np

from oi.planning.frame import (
    block_value,
    cached_gain,
    candidate_gains,
    cluster_candidates,
    flat_tree,
    keep_gains,
    node_candidates,
    refresh,
    sync_into,
)
from oi.planning.gain_cache import GainCache, refresh_tracked, sync_changes, tracked_gains
from oi.planning.kernels import (
    cluster_frontier,
    frontier_clusters,
    gains_at,
    lattice_astar,
    lattice_distances,
    nearest_reachable_nodes,
    nodes_near_frontier,
    optimistic_gain,
    pose_unsafe,
    room_at,
    update_frontier,
)
from oi.planning.view import RobotView, disk_half_widths

#: Moments in a row whose targets were computed before :class:`FrontierPlanner` tracks its gains
#: (:mod:`oi.planning.gain_cache`).
TRACK_AFTER: int = 4

#: How a followed route ended (see :func:`route_end`).
RouteEnd = Literal["reached", "seen", "blocked"]

#: Directions of :func:`in_direction`, in action order (up = decreasing row).
DIRECTIONS: tuple[str, ...] = ("up", "down", "left", "right")


@dataclass(frozen=True)
class Targets:
    """The frontier targets of one moment, one per reachable frontier cluster.

    Attributes:
        cells: ``int64[k, 2]``: the pose (pixel) of each target.
        gain_pixels: ``int64[k]``: unknown pixels an optimistic scan from the target would see.
        gain: ``float64[k]``: the same, square metres.
        moves: ``int64[k]``: moves of a shortest route from the robot.
        distance: ``float64[k]``: the route's length, metres.
        frontier: ``int64[k, 2]``: the representative frontier pixel of the target's cluster.
        cluster_size: ``int64[k]``: frontier pixels of that cluster.
        robot: The robot's pixel.
    """

    cells: np.ndarray
    gain_pixels: np.ndarray
    gain: np.ndarray
    moves: np.ndarray
    distance: np.ndarray
    frontier: np.ndarray
    cluster_size: np.ndarray
    robot: tuple[int, int]

    def __len__(self) -> int:
        return int(self.cells.shape[0])

    def subset(self, keep: np.ndarray) -> Targets:
        """The targets where ``keep`` (``bool[k]``) is true, in the same order."""
        return Targets(
            self.cells[keep], self.gain_pixels[keep], self.gain[keep], self.moves[keep],
            self.distance[keep], self.frontier[keep], self.cluster_size[keep], self.robot,
        )


class GainScratch:
    """A reusable marking array for :func:`optimistic_gain` (so that no call allocates a map)."""

    def __init__(self) -> None:
        self._stamp = np.zeros((0, 0), dtype=np.int64)
        self._next = 1

    def marks(self, shape: tuple[int, int], count: int) -> tuple[np.ndarray, int]:
        """A stamp array of ``shape`` and the first of ``count`` fresh marks."""
        if self._stamp.shape != shape:
            self._stamp = np.zeros(shape, dtype=np.int64)
            self._next = 1
        first = self._next
        self._next += count
        return self._stamp, first


@dataclass(frozen=True)
class Candidates:
    """Target poses of the frontier clusters, before their gains (see :func:`frontier_candidates`).

    Attributes:
        cells: ``int64[k, 2]`` target poses; ``frontier``: ``int64[k, 2]`` their clusters'
            representative pixels; ``cluster_size``: ``int64[k]``; ``moves``: ``int64[k]`` moves
            of a shortest route from the robot.
    """

    cells: np.ndarray
    frontier: np.ndarray
    cluster_size: np.ndarray
    moves: np.ndarray


def frontier_candidates(
    view: RobotView,
    *,
    cluster_length_m: float = 1.0,
    goal_radius_m: float = 2.0,
    exclude: frozenset[tuple[int, int]] | set[tuple[int, int]] = frozenset(),
    clusters: tuple[np.ndarray, np.ndarray] | None = None,
) -> Candidates:
    """The target pose of every reachable frontier cluster (the first half of
    :func:`frontier_targets`: no gain yet).

    Args:
        view, cluster_length_m, goal_radius_m, exclude: See :func:`frontier_targets`.
        clusters: ``(representatives, sizes)`` of :func:`oi.planning.kernels.frontier_clusters`
            when the caller has them (computed from ``view`` otherwise).
    """
    step = view.step
    row, col = view.cell
    r0, c0 = row % step, col % step
    dist = lattice_distances(view.unsafe, row, col, step, view.action_mask)
    if clusters is None:
        clusters = frontier_clusters(
            view.known, view.free_value, view.unknown_value, cluster_pixels(view, cluster_length_m)
        )[2:]
    reps, sizes = clusters
    radius = max(1, round(goal_radius_m * view.resolution))
    usable = dist
    if exclude:  # a cluster whose nearest pose was reached already gets its next nearest one
        usable = dist.copy()
        for r, c in exclude:
            if (r - r0) % step == 0 and (c - c0) % step == 0:
                i, j = (r - r0) // step, (c - c0) // step
                if 0 <= i < usable.shape[0] and 0 <= j < usable.shape[1]:
                    usable[i, j] = -1
    here = ((row - r0) // step, (col - c0) // step)
    nodes = nearest_reachable_nodes(usable, r0, c0, step, reps, radius, *here)
    ok = nodes[:, 0] >= 0
    nodes, reps, sizes = nodes[ok], reps[ok], sizes[ok]
    cells = np.stack([r0 + nodes[:, 0] * step, c0 + nodes[:, 1] * step], axis=1).astype(np.int64)
    # distinct poses: a pose nearest to several clusters is one target, their sizes add up
    index: dict[tuple[int, int], int] = {}
    picked: list[int] = []
    total: list[int] = []
    for q, key in enumerate(map(tuple, cells.tolist())):
        if key in index:
            total[index[key]] += int(sizes[q])
        elif key not in exclude:
            index[key] = len(picked)
            picked.append(q)
            total.append(int(sizes[q]))
    chosen = np.asarray(picked, dtype=np.int64)
    cells, nodes, reps = (a[chosen].reshape(-1, 2) for a in (cells, nodes, reps))
    moves = dist[nodes[:, 0], nodes[:, 1]].astype(np.int64)
    return Candidates(cells, reps, np.asarray(total, dtype=np.int64), moves)


#: The candidate sets of :func:`frontier_targets` (name -> what a target is).
CANDIDATE_SETS: dict[str, str] = {
    "clusters": "one target per frontier cluster (1 m pieces): the reachable lattice pose nearest to "
    "the cluster's representative pixel, within 2 m (Chebyshev)",
    "frontier_nodes": "every reachable lattice pose within 1 m (Euclidean) of a frontier pixel",
}


def check_candidates(candidates: str) -> str:
    """``candidates`` if it names a candidate set (:data:`CANDIDATE_SETS`).

    Raises:
        ValueError: an unknown name.
    """
    if candidates not in CANDIDATE_SETS:
        raise ValueError(f"unknown candidate set {candidates!r}; expected one of {sorted(CANDIDATE_SETS)}")
    return candidates


def frontier_node_candidates(
    view: RobotView,
    *,
    frontier_radius_m: float = 1.0,
    exclude: frozenset[tuple[int, int]] | set[tuple[int, int]] = frozenset(),
    frontier: np.ndarray | None = None,
) -> Candidates:
    """Every reachable pose of the robot's lattice within ``frontier_radius_m`` of a frontier pixel
    (the candidate set ``"frontier_nodes"``; no gain yet).

    Reachable is what :func:`oi.planning.kernels.lattice_distances` reaches (the known map with
    the robot's clearance); the robot's own pose and the poses of ``exclude`` are left out. Each
    candidate's ``frontier`` is the frontier pixel nearest to it and its ``cluster_size`` the
    number of frontier pixels within the radius.

    Args:
        view: The robot's view.
        frontier_radius_m: Metres (Euclidean) from the pose to its nearest frontier pixel, at most.
        exclude: Poses (pixels) to leave out, e.g. targets already reached.
        frontier: ``bool[H, W]`` the frontier mask when the caller keeps it (computed otherwise).

    Returns:
        The candidates in row-major order of their poses.
    """
    step = view.step
    row, col = view.cell
    r0, c0 = row % step, col % step
    dist = lattice_distances(view.unsafe, row, col, step, view.action_mask)
    if frontier is None:
        h, w = view.known.shape
        frontier = np.zeros((h, w), dtype=np.bool_)
        update_frontier(frontier, view.known, view.free_value, view.unknown_value, 0, h, 0, w)
    radius = max(1, round(frontier_radius_m * view.resolution))
    here = ((row - r0) // step, (col - c0) // step)
    nodes, nearest, counts = nodes_near_frontier(dist, r0, c0, step, frontier, radius, *here)
    cells = np.stack([r0 + nodes[:, 0] * step, c0 + nodes[:, 1] * step], axis=1).astype(np.int64)
    if exclude:
        width = view.known.shape[1]
        left_out = np.array([r * width + c for r, c in exclude], dtype=np.int64)
        keep = ~np.isin(cells[:, 0] * width + cells[:, 1], left_out)
        cells, nodes, nearest, counts = cells[keep], nodes[keep], nearest[keep], counts[keep]
    moves = dist[nodes[:, 0], nodes[:, 1]].astype(np.int64)
    return Candidates(cells.reshape(-1, 2), nearest.reshape(-1, 2), counts, moves)


def cluster_pixels(view: RobotView, cluster_length_m: float) -> int:
    """Most pixels of a frontier cluster: ``cluster_length_m`` metres of frontier."""
    return max(1, round(cluster_length_m * view.resolution))


def frontier_targets(
    view: RobotView,
    *,
    cluster_length_m: float = 1.0,
    goal_radius_m: float = 2.0,
    min_gain_pixels: int = 1,
    exclude: frozenset[tuple[int, int]] | set[tuple[int, int]] = frozenset(),
    scratch: GainScratch | None = None,
    candidates: str = "clusters",
    frontier_radius_m: float = 1.0,
) -> Targets:
    """The frontier targets the robot can reach now (see the module docstring).

    Args:
        view: The robot's view.
        cluster_length_m: A frontier cluster holds at most this many metres of frontier pixels
            (``cluster_length_m * resolution`` pixels); longer frontiers are cut into pieces
            (1 m: measured on training houses, 0.5 to 1.5 m give paths within 2% of each other).
        goal_radius_m: A target pose lies within this distance (Chebyshev) of its cluster's
            representative pixel, the nearest such reachable pose (2 m, the default laser's
            range: a pose from which the cluster could be seen); clusters with none are left
            out.
        min_gain_pixels: Targets whose optimistic scan would see fewer unknown pixels are left
            out (with 1, a target must see something).
        exclude: Target poses (pixels) to leave out, e.g. targets already reached (a cluster
            whose nearest pose is excluded gets its nearest other pose).
        scratch: Reused marking array (allocated if None).
        candidates: The candidate set (:data:`CANDIDATE_SETS`): ``"clusters"``, a target per
            frontier cluster (:func:`frontier_candidates`; ``cluster_length_m`` and
            ``goal_radius_m`` apply), or ``"frontier_nodes"``, every reachable pose within
            ``frontier_radius_m`` of a frontier pixel (:func:`frontier_node_candidates`).
        frontier_radius_m: See :func:`frontier_node_candidates`.

    Returns:
        The targets, distinct poses: with ``"clusters"`` in the order of their clusters
        (row-major by the first pixel of each frontier), with ``"frontier_nodes"`` row-major.
    """
    if check_candidates(candidates) == "frontier_nodes":
        found = frontier_node_candidates(view, frontier_radius_m=frontier_radius_m, exclude=exclude)
    else:
        found = frontier_candidates(view, cluster_length_m=cluster_length_m, goal_radius_m=goal_radius_m,
                                    exclude=exclude)
    gain_px = _gains(view, found.cells, scratch if scratch is not None else GainScratch())
    return with_gains(view, found, gain_px, min_gain_pixels)


def with_gains(view: RobotView, found: Candidates, gain_px: np.ndarray, min_gain_pixels: int) -> Targets:
    """:class:`Targets` of candidates with their gains (those below ``min_gain_pixels`` left out)."""
    keep = gain_px >= min_gain_pixels
    return Targets(
        cells=found.cells[keep],
        gain_pixels=gain_px[keep],
        gain=gain_px[keep] * view.pixel_area_m2,
        moves=found.moves[keep],
        distance=found.moves[keep] * view.move_m,
        frontier=found.frontier[keep],
        cluster_size=found.cluster_size[keep],
        robot=view.cell,
    )


def _gains(view: RobotView, cells: np.ndarray, scratch: GainScratch) -> np.ndarray:
    d_row, d_col, skip = view.scan
    stamp, first = scratch.marks(view.known.shape, len(cells))
    return gains_at(  # type: ignore[no-any-return]
        view.known, view.free_value, view.unknown_value, np.ascontiguousarray(cells, dtype=np.int64),
        d_row, d_col, skip, 0, d_row.shape[0], stamp, first,
    )


def remaining_gain(view: RobotView, cell: tuple[int, int], scratch: GainScratch | None = None) -> int:
    """Unknown pixels an optimistic all-round scan from pose ``cell`` would see now."""
    scratch = scratch if scratch is not None else GainScratch()
    d_row, d_col, skip = view.scan
    stamp, mark = scratch.marks(view.known.shape, 1)
    return int(
        optimistic_gain(
            view.known, view.free_value, view.unknown_value, cell[0], cell[1], d_row, d_col, skip, 0,
            d_row.shape[0], stamp, mark,
        )
    )


# ---------------------------------------------------------------------------- utilities


def gain_per_distance(targets: Targets) -> np.ndarray:
    """``gain / distance`` (m² per m), the utility of Gonzalez-Banos and Latombe (2002)."""
    return targets.gain / np.maximum(targets.distance, 1e-9)  # type: ignore[no-any-return]


def gain_minus_distance(targets: Targets, cost_per_m: float = 0.5) -> np.ndarray:
    """``gain - λ distance`` (m²), with ``λ = cost_per_m`` square metres per metre."""
    return targets.gain - cost_per_m * targets.distance  # type: ignore[no-any-return]


def negative_distance(targets: Targets) -> np.ndarray:
    """``-distance``: the nearest target is the best (nearest-frontier exploration)."""
    return -targets.distance  # type: ignore[no-any-return]


#: Utilities by name.
UTILITIES: dict[str, str] = {
    "gain_per_distance": "gain / distance (Gonzalez-Banos and Latombe 2002)",
    "gain_minus_distance": "gain - 0.5 m²/m x distance",
    "nearest": "the nearest target by route length",
    "largest": "the target with the largest gain",
}


def utility(targets: Targets, name: str, cost_per_m: float = 0.5) -> np.ndarray:
    """The utility ``name`` (a key of :data:`UTILITIES`) of every target.

    Raises:
        ValueError: an unknown name.
    """
    if name == "gain_per_distance":
        return gain_per_distance(targets)
    if name == "gain_minus_distance":
        return gain_minus_distance(targets, cost_per_m)
    if name == "nearest":
        return negative_distance(targets)
    if name == "largest":
        return targets.gain.astype(np.float64)
    raise ValueError(f"unknown utility {name!r}; expected one of {sorted(UTILITIES)}")


def best_target(targets: Targets, values: np.ndarray) -> int | None:
    """Index of the target with the highest ``values``; ties go to the shorter route, then the
    larger gain, then the first. ``None`` when there is no target."""
    if len(targets) == 0:
        return None
    order = np.lexsort((np.arange(len(targets)), -targets.gain_pixels, targets.moves, -values))
    return int(order[0])


def ranked_targets(targets: Targets, values: np.ndarray) -> np.ndarray:
    """Target indices from best to worst (the order of :func:`best_target`)."""
    return np.lexsort((np.arange(len(targets)), -targets.gain_pixels, targets.moves, -values))  # type: ignore[no-any-return]


# ---------------------------------------------------------------------------- filters


def in_directions(targets: Targets) -> np.ndarray:
    """``bool[4, k]``: :func:`in_direction` of ``targets`` for the four directions at once."""
    d_row = targets.cells[:, 0] - targets.robot[0]
    d_col = targets.cells[:, 1] - targets.robot[1]
    a_row, a_col = np.abs(d_row), np.abs(d_col)
    return np.stack([(d_row < 0) & (-d_row >= a_col), (d_row > 0) & (d_row >= a_col),
                     (d_col < 0) & (-d_col >= a_row), (d_col > 0) & (d_col >= a_row)])


def in_direction(targets: Targets, direction: int) -> np.ndarray:
    """``bool[k]``: targets in the 90° sector around ``direction`` (0 up, 1 down, 2 left, 3 right).

    A target lies in the sector of "up" when it is at least as far above the robot as it is to
    either side (``-d_row >= |d_col|``, ``d_row < 0``), and likewise for the other directions, so
    the four sectors cover the map (a target on a diagonal is in two).
    """
    d_row = targets.cells[:, 0] - targets.robot[0]
    d_col = targets.cells[:, 1] - targets.robot[1]
    if direction == 0:
        return (d_row < 0) & (-d_row >= np.abs(d_col))  # type: ignore[no-any-return]
    if direction == 1:
        return (d_row > 0) & (d_row >= np.abs(d_col))  # type: ignore[no-any-return]
    if direction == 2:
        return (d_col < 0) & (-d_col >= np.abs(d_row))  # type: ignore[no-any-return]
    if direction == 3:
        return (d_col > 0) & (d_col >= np.abs(d_row))  # type: ignore[no-any-return]
    raise ValueError(f"direction must be 0 (up), 1 (down), 2 (left) or 3 (right), got {direction!r}")


@dataclass(frozen=True)
class Room:
    """The robot's room, as marks in a scratch array (see :func:`find_room`).

    Attributes:
        stamps: ``int64[H, W]``: equal to ``mark`` on the room's pixels.
        mark: The mark of this room.
        size: Pixels of the room (0: the robot stands in a doorway).
    """

    stamps: np.ndarray
    mark: int
    size: int

    def contains(self, pixels: np.ndarray) -> np.ndarray:
        """``bool[k]``: which of ``pixels`` (``int64[k, 2]``) lie in the room."""
        return self.stamps[pixels[:, 0], pixels[:, 1]] == self.mark  # type: ignore[no-any-return]

    @property
    def mask(self) -> np.ndarray:
        """``bool[H, W]``: the room's pixels."""
        return self.stamps == self.mark  # type: ignore[no-any-return]


def find_room(view: RobotView, door_width_m: float = 1.2, scratch: RoomScratch | None = None) -> Room:
    """The robot's room on the known map (empty when it stands in a doorway).

    A room is a 4-connected region of known free pixels that are not in a passage at most
    ``door_width_m`` wide (:func:`oi.planning.kernels.narrow_pixels`: a doorway between two
    rooms is such a passage along its wall; rooms and corridors are wider), found by a search
    from the robot (:func:`oi.planning.kernels.room_at`) that visits the room only.
    """
    scratch = scratch if scratch is not None else RoomScratch()
    stamps, segments, stack, mark = scratch.marks(view.known.shape)
    size = room_at(view.known, view.free_value, view.unknown_value, view.cell[0], view.cell[1],
                   max(1, round(door_width_m * view.resolution)), stamps, segments, stack, mark)
    return Room(stamps[0], mark, int(size))


class RoomScratch:
    """Reusable scratch arrays for :func:`oi.planning.kernels.room_at`."""

    def __init__(self) -> None:
        self._stamps = np.zeros((2, 0, 0), dtype=np.int32)
        self._segments = np.zeros((2, 0, 3), dtype=np.int64)
        self._stack = np.zeros(0, dtype=np.int64)
        self._next = 1

    def marks(self, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """The scratch arrays for a map of ``shape`` (stamps, segments, stack) and a fresh mark."""
        if self._stamps.shape[1:] != shape or self._next >= 2**31 - 1:  # the marks are int32
            self._stamps = np.zeros((2, *shape), dtype=np.int32)
            self._segments = np.zeros((2, max(shape), 3), dtype=np.int64)
            self._stack = np.zeros(shape[0] * shape[1], dtype=np.int64)
            self._next = 1
        mark = self._next
        self._next += 1
        return self._stamps, self._segments, self._stack, mark

    @property
    def stamps(self) -> np.ndarray:
        """The stamps array now (replaced when the map's shape changes)."""
        return self._stamps


def in_room(targets: Targets, room: Room) -> np.ndarray:
    """``bool[k]``: targets whose frontier pixel lies in ``room`` (from :func:`find_room`)."""
    return room.contains(targets.frontier.reshape(-1, 2))


# ---------------------------------------------------------------------------- routes


@dataclass
class Route:
    """The moves to a target, followed one at a time.

    Attributes:
        target: The target pose (pixel).
        moves: The moves (0 up, 1 down, 2 left, 3 right) from the pose where it was planned.
        gain_pixels: The target's gain when it was chosen (for the early switch).
        start: The pose where it was planned.
        step: Pixels per move.
        taken: Moves taken so far.
    """

    target: tuple[int, int]
    moves: list[int]
    gain_pixels: int
    start: tuple[int, int]
    step: int
    taken: int = 0
    _cells: list[tuple[int, int]] = field(default_factory=list, repr=False)

    def __post_init__(self) -> None:
        if not self._cells:
            cells = [self.start]
            step = self.step
            for m in self.moves:
                r, c = cells[-1]
                dr, dc = ((-1, 0), (1, 0), (0, -1), (0, 1))[m]
                cells.append((r + dr * step, c + dc * step))
            self._cells = cells

    @property
    def finished(self) -> bool:
        """Whether every move has been taken (the target is reached)."""
        return self.taken >= len(self.moves)

    @property
    def expected_cell(self) -> tuple[int, int]:
        """Where the robot should stand before the next move."""
        return self._cells[min(self.taken, len(self.moves))]

    @property
    def next_move(self) -> int:
        """The next move (the route must not be finished)."""
        return self.moves[self.taken]

    def sync(self, cell: tuple[int, int]) -> None:
        """Count the next move as taken if the robot now stands where it leads.

        Progress is read from the robot's pose, not from the calls that asked for moves, so
        asking twice for the move of one state does no harm.
        """
        if not self.finished and tuple(cell) == self._cells[self.taken + 1]:
            self.taken += 1


def plan_route(view: RobotView, target: tuple[int, int], gain_pixels: int = 0) -> Route | None:
    """A* from the robot's pose to pose ``target`` on its lattice; ``None`` if unreachable.

    The graph is that of :func:`frontier_targets` (the known map with the robot's clearance;
    the moves out of the robot's pose are those its sensing allows), so the route's length is
    the target's ``moves``.

    Raises:
        ValueError: ``target`` is not on the robot's lattice.
    """
    step = view.step
    row, col = view.cell
    if (target[0] - row) % step or (target[1] - col) % step:
        raise ValueError(f"target {target} is not on the lattice of the robot at {view.cell} (step {step})")
    r0, c0 = row % step, col % step
    moves = lattice_astar(
        view.unsafe, row, col, step, view.action_mask, (target[0] - r0) // step, (target[1] - c0) // step
    )
    if moves.size == 1 and moves[0] < 0:
        return None
    return Route(
        target=(int(target[0]), int(target[1])),
        moves=[int(m) for m in moves],
        gain_pixels=int(gain_pixels),
        start=view.cell,
        step=step,
    )


def route_end(
    view: RobotView,
    route: Route,
    *,
    switch_fraction: float | None,
    scratch: GainScratch | None = None,
    switch_below_pixels: int = 0,
) -> RouteEnd | None:
    """Why following ``route`` should stop now, or ``None`` to go on.

    The route is first brought up to date with the robot's pose (:meth:`Route.sync`).

    * ``"reached"``: every move has been taken (the robot stands on the target);
    * ``"blocked"``: the robot is not where the route expects it, or the next move is not allowed
      by its sensing (neither happens while the route is followed: the route runs on known free
      space);
    * ``"seen"`` (the early switch, only when ``switch_fraction`` is not None): the target's
      remaining gain is at most ``switch_fraction`` times its gain when it was chosen (with 0:
      when nothing is left to see there), or below ``switch_below_pixels`` (an absolute floor:
      a target with a few unknown pixels left is not worth the rest of the route).
    """
    route.sync(view.cell)
    if route.finished:
        return "reached"
    if view.cell != route.expected_cell or not view.action_mask[route.next_move]:
        return "blocked"
    if switch_fraction is not None:
        left = remaining_gain(view, route.target, scratch)
        if left <= switch_fraction * route.gain_pixels or left < switch_below_pixels:
            return "seen"
    return None


# ---------------------------------------------------------------------------- choosing


@dataclass(frozen=True)
class SelectionRule:
    """How a target is chosen and when following it stops early.

    Attributes:
        utility: A key of :data:`UTILITIES`.
        cost_per_m: ``λ`` of ``gain_minus_distance``, square metres per metre.
        switch_fraction: The early switch: stop following a target once its remaining gain is
            at most this fraction of its gain when it was chosen (:func:`route_end`); ``None``:
            follow every route to its target.
        switch_below_pixels: With the early switch, also stop once the remaining gain is below
            this many pixels (0: no absolute floor).
        candidates: The candidate set the targets are drawn from (:data:`CANDIDATE_SETS`).
    """

    utility: str = "gain_per_distance"
    cost_per_m: float = 0.5
    switch_fraction: float | None = 0.5
    switch_below_pixels: int = 0
    candidates: str = "clusters"

    def __post_init__(self) -> None:
        if self.utility not in UTILITIES:
            raise ValueError(f"unknown utility {self.utility!r}; expected one of {sorted(UTILITIES)}")
        check_candidates(self.candidates)
        if not (isinstance(self.switch_below_pixels, int) and self.switch_below_pixels >= 0):
            raise ValueError(f"switch_below_pixels must be an integer >= 0, got {self.switch_below_pixels!r}")
        if not (math.isfinite(self.cost_per_m) and self.cost_per_m >= 0):
            raise ValueError(f"cost_per_m must be finite and >= 0, got {self.cost_per_m!r}")
        if self.switch_fraction is not None and not 0 <= self.switch_fraction < 1:
            raise ValueError(f"switch_fraction must be in [0, 1) or None, got {self.switch_fraction!r}")


#: The best classic rule measured (``oi bench explorers``): gain / distance with the early switch at
#: half the gain, on the cluster targets. The ``frontier-gain`` explorer and the ``gain_rate``
#: planner option both use it, and :class:`FrontierPlanner`'s default candidate set is its. The
#: candidate set ``"frontier_nodes"`` with the 16-pixel floor (issue 13's careful reference) was
#: measured against it and not found shorter beyond the noise on the large houses (see
#: docs/exploration.md), so it did not replace it.
BEST_CLASSIC_RULE: SelectionRule = SelectionRule(
    "gain_per_distance", switch_fraction=0.5, candidates="clusters"
)
#: Gain / distance with the early switch on the candidate set ``"frontier_nodes"``: every
#: reachable lattice pose within 1 m of a frontier pixel is a target, and a route also ends once
#: its target's remaining gain is below 16 pixels (the "careful implementation" of issue 13; the
#: ``frontier-gain-nodes`` explorer, the strongest classic of ``oi bench explorers`` on the
#: evaluation houses, docs/explorer.md).
FRONTIER_NODES_RULE: SelectionRule = SelectionRule(
    "gain_per_distance", switch_fraction=0.5, switch_below_pixels=16, candidates="frontier_nodes"
)
#: Gain / distance with the early switch on the candidate set ``"clusters"`` (a target per 1 m
#: piece of frontier), as first shipped.
CLUSTER_RULE: SelectionRule = SelectionRule("gain_per_distance", switch_fraction=0.5, candidates="clusters")
#: Rankings of the ranked target options (``targets-K``: ``clusters``; ``targets-nodes-K``:
#: ``nodes``) and of the teacher's candidates and continuation: name -> the rule whose candidate
#: set and order they take.
RANKINGS: dict[str, SelectionRule] = {"clusters": CLUSTER_RULE, "nodes": FRONTIER_NODES_RULE}


def ranking_rule(name: str) -> SelectionRule:
    """The rule of the ranking ``name`` (a key of :data:`RANKINGS`).

    Raises:
        ValueError: an unknown name (the message lists the names).
    """
    if name not in RANKINGS:
        raise ValueError(f"unknown ranking {name!r}; expected one of {sorted(RANKINGS)}")
    return RANKINGS[name]


def rule_order(targets: Targets, rule: SelectionRule) -> np.ndarray:
    """Target indices from best to worst by ``rule``'s utility (the order :func:`choose_route`
    tries them in; the candidates of the lookahead and of the ranked planner options)."""
    return ranked_targets(targets, utility(targets, rule.utility, rule.cost_per_m))


def choose_route(
    view: RobotView, targets: Targets, rule: SelectionRule, keep: np.ndarray | None = None
) -> Route | None:
    """The route to the best target by ``rule`` among ``targets`` (where ``keep``, if given).

    Returns:
        The route (A*, :func:`plan_route`), or ``None`` when no target qualifies.
    """
    if keep is not None:
        targets = targets.subset(keep)
    for index in rule_order(targets, rule).tolist():
        route = plan_route(view, (int(targets.cells[index, 0]), int(targets.cells[index, 1])),
                           int(targets.gain_pixels[index]))
        if route is not None:  # always: the target was reached by the same graph's search
            return route
    return None


# ---------------------------------------------------------------------------- shared cache


class PlannerFrame(NamedTuple):
    """A :class:`FrontierPlanner`'s state at one moment, on its padded frame (see
    :mod:`oi.planning.frame`); the arrays are the planner's own (copy before changing them).

    Attributes:
        pad: Pixels of padding on every side (frame pixel ``(r + pad, c + pad)`` is map pixel
            ``(r, c)``).
        known: ``uint8[H + 2p, W + 2p]`` the known map, the pad a blocking value.
        trail: ``bool[...]`` the trail.
        unsafe: ``bool[...]`` the pose map (:attr:`RobotView.unsafe`).
        frontier: ``bool[...]`` the frontier mask.
        gain_map: ``int64[...]`` optimistic gains computed since the last change within reach
            (``-1``: not known).
        reached: ``bool[...]`` the targets reached this episode.
        half_widths: The robot's disk per row (:func:`oi.planning.view.disk_half_widths`).
        tree: ``(offset, local, skip, side)`` of :func:`oi.planning.frame.flat_tree` for this
            frame's width (the optimistic all-round scan).
        reach: Pixels within which a change can alter a pose's optimistic gain.
    """

    pad: int
    known: np.ndarray
    trail: np.ndarray
    unsafe: np.ndarray
    frontier: np.ndarray
    gain_map: np.ndarray
    reached: np.ndarray
    half_widths: np.ndarray
    tree: tuple[np.ndarray, np.ndarray, np.ndarray, int]
    reach: int


class FrontierPlanner:
    """Frontier targets of the current moment, kept up to date incrementally (one per environment).

    What :func:`frontier_targets` computes from scratch, the planner updates: between two calls
    only the known map near the robot changes, so it keeps a copy of the known map and the trail
    (on a padded frame, :mod:`oi.planning.frame`), finds the box of pixels that changed
    (:func:`oi.planning.frame.sync_into`), recomputes the pose map and the frontier mask only
    there (:func:`oi.planning.frame.refresh`), reclusters the frontier only when something
    changed, and recomputes a pose's gain only when a change lies within the scan's reach of it
    (the gains are kept per pixel, shared by both candidate sets and by the early switch); where
    the targets are asked for at every step (:data:`TRACK_AFTER` moments in a row), it updates a
    cached gain from the changes instead (:mod:`oi.planning.gain_cache`). The
    targets are the same as :func:`frontier_targets` gives (a test checks it); they are computed
    at most once per moment and candidate set, however many options ask.

    It also remembers, per episode, the targets already reached (:meth:`note_reached`), which
    are left out of later targets: a target is never chosen twice (with a narrow field of view
    an optimistic gain can stay above zero where the robot has stood).

    Args:
        cluster_length_m, goal_radius_m, min_gain_pixels, frontier_radius_m: See
            :func:`frontier_targets`.
        candidates: The candidate set of :meth:`targets` when none is named (the one the
            planner options and the ``targets`` channel use): that of
            :data:`BEST_CLASSIC_RULE` by default.
    """

    def __init__(
        self,
        *,
        cluster_length_m: float = 1.0,
        goal_radius_m: float = 2.0,
        min_gain_pixels: int = 1,
        candidates: str | None = None,
        frontier_radius_m: float = 1.0,
    ) -> None:
        if not (cluster_length_m > 0 and math.isfinite(cluster_length_m)):
            raise ValueError(f"cluster_length_m must be > 0, got {cluster_length_m!r}")
        if not (goal_radius_m > 0 and math.isfinite(goal_radius_m)):
            raise ValueError(f"goal_radius_m must be > 0, got {goal_radius_m!r}")
        if not (frontier_radius_m > 0 and math.isfinite(frontier_radius_m)):
            raise ValueError(f"frontier_radius_m must be > 0, got {frontier_radius_m!r}")
        self.cluster_length_m = cluster_length_m
        self.goal_radius_m = goal_radius_m
        self.frontier_radius_m = frontier_radius_m
        self.min_gain_pixels = int(min_gain_pixels)
        self.candidates = check_candidates(BEST_CLASSIC_RULE.candidates if candidates is None else candidates)
        self.scratch = GainScratch()
        self.room_scratch = RoomScratch()
        self._episode: int | None = None
        self._reached: set[tuple[int, int]] = set()
        self._pad = 0
        self._known = np.zeros((0, 0), dtype=np.uint8)
        self._flat_known = self._known.reshape(-1)
        self._trail = np.zeros((0, 0), dtype=bool)
        self._unsafe = np.zeros((0, 0), dtype=bool)
        self._frontier = np.zeros((0, 0), dtype=bool)
        self._gain_map = np.zeros((0, 0), dtype=np.int64)  # -1: not computed since the last change
        self._reached_map = np.zeros((0, 0), dtype=bool)
        self._widths = np.zeros(0, dtype=np.int64)
        self._reach = 0
        self._tree: tuple[np.ndarray, np.ndarray, np.ndarray, int] | None = None
        self._tree_of: tuple[np.ndarray, int] | None = None
        self._cache: GainCache | None = None
        self._asked: tuple[int, int] | None = None  # the last moment whose targets were computed
        self._streak = 0  # for how many moments before it they were, without a gap
        self._track = False  # whether that moment's gains were tracked
        self._seen = np.zeros(0, dtype=np.uint8)
        self._clusters: tuple[np.ndarray, np.ndarray] | None = None
        self._dist: np.ndarray | None = None
        self._view: RobotView | None = None
        self._targets: dict[str, tuple[int, Targets]] = {}
        self._orders: dict[SelectionRule, np.ndarray] = {}
        self._room: Room | None = None
        self._version = 0  # counts the changes of the known map (and trail) on the frame
        self._last_room: tuple[int, int, np.ndarray, Room, int] | None = None

    def settings(self) -> dict[str, object]:
        """The keyword arguments that build a planner computing the same targets."""
        return {"cluster_length_m": self.cluster_length_m, "goal_radius_m": self.goal_radius_m,
                "min_gain_pixels": self.min_gain_pixels, "candidates": self.candidates,
                "frontier_radius_m": self.frontier_radius_m}

    def prepare(self, view: RobotView) -> RobotView:
        """``view`` with the planner's up-to-date pose map (the view every method works on).

        Brings the incremental state up to date with ``view`` (at most once per moment). From
        one step to the next the known map and the trail change only within the scan's reach of
        the robot's new pose (one move, one scan), so only that window is compared then; after
        any other gap (several steps, or a moment restored from a snapshot) the whole map is.
        """
        last = self._view
        if last is not None and last.moment == view.moment and self._episode == view.moment[0]:
            return last
        h, w = view.known.shape
        if view.moment[0] != self._episode or self._known.shape != (h + 2 * self._pad, w + 2 * self._pad):
            self._start_episode(view)
        else:
            p = self._pad
            reach = self._reach
            if last is not None and view.moment[1] == last.moment[1] + 1:
                (r, c), (r_last, c_last) = view.cell, last.cell
                window = (min(r, r_last) - reach, max(r, r_last) + reach + 1,
                          min(c, c_last) - reach, max(c, c_last) + reach + 1)
            else:
                window = (0, h, 0, w)
            track = self._tracking(view)
            cache, tree = self._cache, self._tree
            if track and cache is None and tree is not None:  # built at the first tracked moment
                cache = self._cache = GainCache(self._known.shape, tree[1], tree[3])
            if cache is None or tree is None:  # (no gain was tracked: the planner as before)
                lo, hi, left, right = sync_into(view.known, self._known, view.trail, self._trail, p, *window)
                if hi > lo:
                    refresh(self._known, view.free_value, view.unknown_value, self._trail, self._widths,
                            self._unsafe, self._frontier, self._gain_map, reach, lo, hi, left, right)
            else:
                lo, hi, left, right, count = sync_changes(view.known, self._known, view.trail, self._trail, p,
                                                          *window, cache.changed, cache.old)
                if hi > lo:
                    refresh_tracked(self._known, view.free_value, view.unknown_value, self._trail,
                                    self._widths, self._unsafe, self._frontier, self._gain_map, reach, lo, hi,
                                    left, right, cache.changed, cache.old, count, cache.slots, cache.counts,
                                    cache.nodes, cache.free, cache.top, tree[0], tree[1], tree[2],
                                    cache.by_pixel, cache.by_pixel_start, cache.old_at, track)
            if hi > lo:
                self._clusters = None
                self._version += 1
        self._check_tree(view)
        p = self._pad
        self._view = RobotView(view.known, view.free_value, view.unknown_value, view.cell, view.action_mask,
                               view.trail, view.step, view.footprint, view.resolution, view.scan, view.moment,
                               self._unsafe[p: p + h, p: p + w])
        self._targets = {}
        self._orders = {}
        self._room = None
        self._dist = None
        return self._view

    def _start_episode(self, view: RobotView) -> None:
        """The planner's state for a new episode (or a map of another shape), from scratch."""
        self._episode = view.moment[0]
        self._version += 1
        self._reached = set()
        self._widths = disk_half_widths(view.footprint)
        k = self._widths.shape[0] // 2
        p = self._pad = max(view.step + 1, k + 1, 2)
        h, w = view.known.shape
        self._known = np.full((h + 2 * p, w + 2 * p), block_value(view.free_value, view.unknown_value),
                              dtype=np.uint8)
        self._known[p: p + h, p: p + w] = view.known
        self._flat_known = self._known.reshape(-1)
        self._trail = np.zeros(self._known.shape, dtype=bool)
        self._trail[p: p + h, p: p + w] = view.trail
        self._unsafe = pose_unsafe(self._known, view.free_value, self._trail, self._widths)
        self._frontier = np.zeros(self._known.shape, dtype=np.bool_)
        update_frontier(self._frontier, self._known, view.free_value, view.unknown_value, 0,
                        self._known.shape[0], 0, self._known.shape[1])
        self._gain_map = np.full(self._known.shape, -1, dtype=np.int64)
        self._reached_map = np.zeros(self._known.shape, dtype=bool)
        self._clusters = None
        self._tree_of = None

    def _tracking(self, view: RobotView) -> bool:
        """Whether gains are tracked at ``view``'s moment: the targets were computed at each of
        the :data:`TRACK_AFTER` moments before it (as the planner options ask for them, at every
        step; an explorer alone asks at its decisions only, and keeping its gains would not pay).
        """
        episode, steps = view.moment
        return self._asked == (episode, steps - 1) and self._streak + 1 >= TRACK_AFTER

    def _check_tree(self, view: RobotView) -> None:
        """The flat ray tree of ``view``'s scan on this frame (rebuilt when either changes)."""
        d_row, d_col, skip = view.scan
        width = self._known.shape[1]
        if self._tree_of is None or self._tree_of[0] is not d_row or self._tree_of[1] != width:
            self._tree = flat_tree(d_row, d_col, skip, width)
            self._tree_of = (d_row, width)
            self._seen = np.zeros(self._tree[3] ** 2, dtype=np.uint8)
            cache = self._cache
            if cache is not None and cache.fits(self._known.shape, self._tree[1], self._tree[3]):
                cache.clear()  # (its rows reused from episode to episode)
            else:
                self._cache = None  # built when first needed (see _tracking)
            self._gain_map[self._gain_map >= 0] = -1  # (gains of another scan are not kept)
            self._reach = max(int(np.abs(d_row).max()), int(np.abs(d_col).max())) + 1 if d_row.size else 1

    def frame(self, view: RobotView) -> PlannerFrame:
        """The planner's state at ``view``'s moment (:class:`PlannerFrame`; its own arrays)."""
        self.prepare(view)
        assert self._tree is not None
        return PlannerFrame(self._pad, self._known, self._trail, self._unsafe, self._frontier, self._gain_map,
                            self._reached_map, self._widths, self._tree, self._reach)

    def _distances(self, view: RobotView) -> np.ndarray:
        """Lattice distances from the robot at this moment, on the frame (once per moment)."""
        if self._dist is None:
            p = self._pad
            self._dist = lattice_distances(self._unsafe, view.cell[0] + p, view.cell[1] + p, view.step,
                                           view.action_mask)
        return self._dist

    def targets(self, view: RobotView, candidates: str | None = None) -> Targets:
        """The targets of ``view``'s moment from the candidate set ``candidates`` (default: the
        planner's), computed at most once per moment and set."""
        if view is not self._view:
            view = self.prepare(view)
        kind = self.candidates if candidates is None else candidates
        cached = self._targets.get(kind)
        if cached is not None and cached[0] == len(self._reached):
            return cached[1]
        check_candidates(kind)
        p, step = self._pad, view.step
        row, col = view.cell[0] + p, view.cell[1] + p
        r0, c0 = row % step, col % step
        here_i, here_j = (row - r0) // step, (col - c0) // step
        dist = self._distances(view)
        if kind == "frontier_nodes":
            radius = max(1, round(self.frontier_radius_m * view.resolution))
            found = node_candidates(dist, r0, c0, step, self._frontier, radius, here_i, here_j,
                                    self._reached_map)
        else:
            if self._clusters is None:
                most = cluster_pixels(view, self.cluster_length_m)
                self._clusters = cluster_frontier(self._frontier, most, p, p)[2:]
            radius = max(1, round(self.goal_radius_m * view.resolution))
            reps, counts = self._clusters
            found = cluster_candidates(dist, r0, c0, step, reps, counts, radius, here_i, here_j,
                                       self._reached_map)
        assert self._tree is not None
        offset, local, skip, _ = self._tree
        cache = self._cache
        # gains are tracked (and then updated at each change) where the targets are asked for at
        # every moment (see oi.planning.gain_cache)
        if self._asked != view.moment:
            self._track = self._tracking(view)
            follows = self._asked == (view.moment[0], view.moment[1] - 1)
            self._streak = self._streak + 1 if follows else 0
            self._asked = view.moment
        if cache is None or not self._track:
            gains = candidate_gains(self._flat_known, view.free_value, view.unknown_value, self._gain_map,
                                    found[0], offset, local, skip, self._seen)
        else:
            cache.reserve(found[0].shape[0])
            gains = tracked_gains(self._flat_known, view.free_value, view.unknown_value, self._gain_map,
                                  cache.slots, cache.counts, cache.nodes, cache.free, cache.top, found[0],
                                  offset, local, skip, self._seen, True)
        cells, frontier, sizes, moves, gain_px = keep_gains(found[0], found[1], found[2], found[3], gains,
                                                            self.min_gain_pixels)
        cells -= p
        frontier -= p
        targets = Targets(cells=cells, gain_pixels=gain_px, gain=gain_px * view.pixel_area_m2, moves=moves,
                          distance=moves * view.move_m, frontier=frontier, cluster_size=sizes,
                          robot=view.cell)
        self._targets[kind] = (len(self._reached), targets)
        self._orders = {}
        return targets

    def order(self, view: RobotView, rule: SelectionRule = BEST_CLASSIC_RULE) -> np.ndarray:
        """:func:`rule_order` of this moment's targets of ``rule``'s candidate set (computed at
        most once per moment and rule)."""
        targets = self.targets(view, rule.candidates)
        order = self._orders.get(rule)
        if order is None:
            order = self._orders[rule] = rule_order(targets, rule)
        return order

    def room(self, view: RobotView, door_width_m: float = 1.2) -> Room:
        """:func:`find_room` of ``view``'s moment (computed at most once per moment)."""
        view = self.prepare(view)
        if self._room is None:
            p = self._pad
            h, w = view.known.shape
            width = max(1, round(door_width_m * view.resolution))
            row, col = view.cell[0] + p, view.cell[1] + p
            last = self._last_room
            # the known map has not changed since the last room and the robot stands in it: the
            # same room (the component of the same pixels), its marks still in the scratch array
            if (last is not None and last[0] == self._version and last[1] == width
                    and last[2] is self.room_scratch.stamps and last[3].size > 0
                    and last[2][0, row, col] == last[3].mark):
                self._room = last[3]
            else:
                stamps, segments, stack, mark = self.room_scratch.marks(self._known.shape)
                size = room_at(self._known, view.free_value, view.unknown_value, row, col, width, stamps,
                               segments, stack, mark)
                self._room = Room(stamps[0, p: p + h, p: p + w], mark, int(size))
                self._last_room = (self._version, width, stamps, self._room, mark)
        return self._room

    @property
    def gain_cache(self) -> GainCache | None:
        """The counted pixels of the cached gains (:mod:`oi.planning.gain_cache`; None before the
        first moment)."""
        return self._cache

    @property
    def reached(self) -> frozenset[tuple[int, int]]:
        """The targets reached this episode (left out of the targets)."""
        return frozenset(self._reached)

    @property
    def reached_count(self) -> int:
        """How many targets were reached this episode (``len(reached)``, without a copy)."""
        return len(self._reached)

    def note_reached(self, view: RobotView, cell: tuple[int, int]) -> None:
        """Remember that target ``cell`` was reached in ``view``'s episode."""
        self.prepare(view)
        cell = (int(cell[0]), int(cell[1]))
        self._reached.add(cell)
        p = self._pad
        self._reached_map[cell[0] + p, cell[1] + p] = True

    def remaining_gain(self, view: RobotView, cell: tuple[int, int]) -> int:
        """:func:`remaining_gain` at ``view``'s moment (from the planner's gain cache)."""
        view = self.prepare(view)
        return int(self._gain_of(view, cell, -1))

    def _gain_of(self, view: RobotView, cell: tuple[int, int], limit: int) -> int:
        assert self._tree is not None
        offset, local, skip, _ = self._tree
        p = self._pad
        # with a limit the scan may stop early: never tracked (tracked_gain), the same as cached_gain
        return cached_gain(self._flat_known, view.free_value, view.unknown_value, self._gain_map,  # type: ignore[no-any-return]
                           int(cell[0]) + p, int(cell[1]) + p, offset, local, skip, self._seen, limit)

    def route_end(
        self, view: RobotView, route: Route, switch_fraction: float | None, switch_below_pixels: int = 0
    ) -> RouteEnd | None:
        """:func:`route_end` at ``view``'s moment: the same answer, the remaining gain read from the
        planner's gain cache or counted only as far as the decision needs (the switch fires when
        it is at most ``max(floor(switch_fraction * gain), switch_below_pixels - 1)`` pixels)."""
        view = self.prepare(view)
        route.sync(view.cell)
        if route.finished:
            return "reached"
        if view.cell != route.expected_cell or not view.action_mask[route.next_move]:
            return "blocked"
        if switch_fraction is not None:
            limit = max(math.floor(switch_fraction * route.gain_pixels), switch_below_pixels - 1)
            if self._gain_of(view, route.target, limit) <= limit:
                return "seen"
        return None

    def end_of(self, view: RobotView, route: Route, rule: SelectionRule) -> RouteEnd | None:
        """:func:`route_end` of ``route`` under ``rule``'s early switch."""
        return self.route_end(view, route, rule.switch_fraction, rule.switch_below_pixels)

    def plan_route(self, view: RobotView, target: tuple[int, int], gain_pixels: int = 0) -> Route | None:
        """:func:`plan_route` at ``view``'s moment, on the planner's frame (the same route)."""
        view = self.prepare(view)
        step = view.step
        row, col = view.cell
        if (target[0] - row) % step or (target[1] - col) % step:
            raise ValueError(f"target {target} is not on the lattice of the robot at {view.cell} "
                             f"(step {step})")
        p = self._pad
        r0, c0 = (row + p) % step, (col + p) % step
        moves = lattice_astar(self._unsafe, row + p, col + p, step, view.action_mask,
                              (target[0] + p - r0) // step, (target[1] + p - c0) // step)
        if moves.size == 1 and moves[0] < 0:
            return None
        return Route(target=(int(target[0]), int(target[1])), moves=moves.tolist(),
                     gain_pixels=int(gain_pixels), start=view.cell, step=step)

    def choose(self, view: RobotView, rule: SelectionRule, keep: np.ndarray | None = None) -> Route | None:
        """:func:`choose_route` on this moment's targets of ``rule``'s candidate set (``keep``
        selects among them)."""
        view = self.prepare(view)
        targets = self.targets(view, rule.candidates)
        if keep is not None:
            targets = targets.subset(keep)
        for index in rule_order(targets, rule).tolist():
            route = self.plan_route(view, (int(targets.cells[index, 0]), int(targets.cells[index, 1])),
                                    int(targets.gain_pixels[index]))
            if route is not None:  # always: the target was reached by the same graph's search
                return route
        return None


def pose_unsafe_of(view: RobotView) -> np.ndarray:
    """:attr:`RobotView.unsafe` computed afresh (a writable array)."""
    return pose_unsafe(view.known, view.free_value, view.trail, disk_half_widths(view.footprint))  # type: ignore[no-any-return]
