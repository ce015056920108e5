"""What a planner option knows about its own next move: features of the frontier targets.

The planner options of one environment share one :class:`oi.planning.targets.FrontierPlanner`;
:func:`target_table` describes every candidate target of a moment at once (NumPy over the
candidates, computed once per step however many options ask), and each option reads the row of
the target it would choose (:meth:`TargetTable.row`), or, while it runs, describes its own route
(:meth:`TargetTable.route_row`: the target it is heading for, not today's k-th candidate). The
move options of a planner set say that they are moves, in which direction, and the context
(:meth:`TargetTable.move_row`).

The values are in natural units (metres, square metres, counts); the scored heads squash them
(``sign(x) log(1 + |x|)``) before their first layer. :data:`PLANNER_FEATURES` names them:

=====================  =========================================================================
``planner``, ``move``  1 for a planner option (a move option)
``running``            the option runs (it acted from the state just before and did not end)
``route_m``            length of the route to its target (running: what is left of its own route)
``gain_m2``            optimistic gain of its target now: unknown area a scan from there would see
``gain_per_m``         ``gain_m2 / route_m`` (route at least one move)
``rank``               rank of its target among the candidates by gain / distance (0: the best)
``utility_ratio``      its gain / distance over the best candidate's
``bearing_sin/cos``    direction from the robot to its target (x to the right, y up; 0, 0 there)
``relative_sin/cos``   the same relative to the robot's heading (cos 1: straight ahead)
``same_room``          its target's frontier lies in the robot's room
``progress``           fraction of its own route taken (0 unless running)
``progress_m``         metres of its own route taken
``gain_left``          its target's gain now over its gain when chosen (1 unless running)
``frontier_m``         length of its target's frontier cluster
``nearest_other_m``    straight-line distance from its target to the nearest other candidate
                       (0: none left; where the robot goes next after this one)
``neighbours_3m``      other candidates within 3 m of its target
``gain_near_m2``       their summed gain (does going there open a region, or finish one)
``last_in_room``       its target is the only candidate in the robot's room (leave it now and
                       the robot comes back for it: a dead end the classic rule ignores)
``candidates``         candidate targets now (context, the same for every option)
``total_gain_m2``      their summed gain (context)
=====================  =========================================================================
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit

from oi.options.library.moves import MOVE_BEARINGS
from oi.planning.targets import Room, Route, Targets, gain_per_distance
from oi.planning.view import RobotView

#: The features of every option of a planner set, in order.
PLANNER_FEATURES: tuple[str, ...] = (
    "planner", "move", "running", "route_m", "gain_m2", "gain_per_m", "rank", "utility_ratio",
    "bearing_sin", "bearing_cos", "relative_sin", "relative_cos", "same_room", "progress",
    "progress_m", "gain_left", "frontier_m", "nearest_other_m", "neighbours_3m", "gain_near_m2",
    "last_in_room", "candidates", "total_gain_m2",
)
_AT = {name: k for k, name in enumerate(PLANNER_FEATURES)}
# The columns as constants, for the compiled kernel (the order of PLANNER_FEATURES).
(PLANNER, MOVE, RUNNING, ROUTE_M, GAIN_M2, GAIN_PER_M, RANK, UTILITY_RATIO, BEARING_SIN, BEARING_COS,
 RELATIVE_SIN, RELATIVE_COS, SAME_ROOM, PROGRESS, PROGRESS_M, GAIN_LEFT, FRONTIER_M, NEAREST_OTHER_M,
 NEIGHBOURS_3M, GAIN_NEAR_M2, LAST_IN_ROOM, CANDIDATES, TOTAL_GAIN_M2) = range(len(PLANNER_FEATURES))
#: Radius of ``neighbours_3m`` and ``gain_near_m2``, metres.
NEAR_M: float = 3.0


def _relative(sin: np.ndarray, cos: np.ndarray, heading: int) -> tuple[np.ndarray, np.ndarray]:
    """``(sin, cos)`` of a bearing minus the heading's angle (heading: an action index)."""
    h_sin, h_cos = (float(v) for v in MOVE_BEARINGS[heading])
    return sin * h_cos - cos * h_sin, cos * h_cos + sin * h_sin


def _bearings(cells: np.ndarray, robot: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(sin, cos, straight-line distance in pixels)`` from the robot to each of ``cells``."""
    d_row = (cells[:, 0] - robot[0]).astype(np.float64)
    d_col = (cells[:, 1] - robot[1]).astype(np.float64)
    length = np.hypot(d_row, d_col)
    safe = np.where(length > 0, length, 1.0)
    return np.where(length > 0, -d_row / safe, 0.0), np.where(length > 0, d_col / safe, 0.0), length


@dataclass(frozen=True)
class TargetTable:
    """The candidates of one moment, described (see the module docstring).

    Attributes:
        targets: The candidates.
        rows: ``float64[k, d]``: each candidate's row as a planner option that does not run
            would describe it.
        order: Candidates from best to worst by gain / distance (the rank's order).
        utility: ``float64[k]``: gain / distance of each candidate.
        best_utility: The best of them (0 without candidates).
        context: ``float64[d]``: the context columns (zeros elsewhere), shared by every row.
        room: The robot's room.
        view: The moment's view.
        heading: The robot's heading (an action index).
    """

    targets: Targets
    rows: np.ndarray
    order: np.ndarray
    utility: np.ndarray
    best_utility: float
    context: np.ndarray
    room: Room
    view: RobotView
    heading: int

    def row(self, index: int | None) -> np.ndarray:
        """The row of candidate ``index`` (None: the context only, no target)."""
        if index is None:
            return self.context.copy()
        return self.rows[index].copy()

    def move_row(self, action: int, running: bool) -> np.ndarray:
        """What a move option of a planner set says: a move, its direction, whether it runs."""
        out = self.context.copy()
        out[_AT["move"]] = 1.0
        out[_AT["running"]] = float(running)
        sin, cos = MOVE_BEARINGS[action]
        h_sin, h_cos = MOVE_BEARINGS[self.heading]
        out[_AT["bearing_sin"]], out[_AT["bearing_cos"]] = sin, cos
        out[_AT["relative_sin"]] = sin * h_cos - cos * h_sin
        out[_AT["relative_cos"]] = cos * h_cos + sin * h_sin
        return out

    def move_rows(self, actions: np.ndarray, running: np.ndarray) -> np.ndarray:
        """:meth:`move_row` of each of ``actions`` (``int[m]``), ``running`` (``bool[m]``) each,
        as one ``float64[m, d]`` (the same values)."""
        out = np.tile(self.context, (len(actions), 1))
        bearings = MOVE_BEARINGS[actions]
        sin, cos = bearings[:, 0], bearings[:, 1]
        h_sin, h_cos = MOVE_BEARINGS[self.heading]
        out[:, MOVE] = 1.0
        out[:, RUNNING] = running
        out[:, BEARING_SIN], out[:, BEARING_COS] = sin, cos
        out[:, RELATIVE_SIN] = sin * h_cos - cos * h_sin
        out[:, RELATIVE_COS] = cos * h_cos + sin * h_sin
        return out

    def route_row(self, route: Route, gain_now: Callable[[tuple[int, int]], int]) -> np.ndarray:
        """What a running planner option says about its own route: the rest of the route, its
        target's gain now (read from the candidates where its target is one of them, else
        ``gain_now(target)``, optimistic gain pixels), how far it has got."""
        targets, view = self.targets, self.view
        target = np.array([route.target], dtype=np.int64)
        own = None
        if len(targets):
            cells = targets.cells
            same = np.flatnonzero((cells[:, 0] == route.target[0]) & (cells[:, 1] == route.target[1]))
            own = int(same[0]) if same.size else None
        if own is not None:
            out = self.rows[own].copy()
            gain_px = int(targets.gain_pixels[own])
        else:
            out = self.context.copy()
            gain_px = int(gain_now(route.target))
            out[_AT["same_room"]] = float(self.room.contains(target)[0])
            sin, cos, _ = _bearings(target, view.cell)
            rel_sin, rel_cos = _relative(sin, cos, self.heading)
            out[_AT["bearing_sin"]], out[_AT["bearing_cos"]] = sin[0], cos[0]
            out[_AT["relative_sin"]], out[_AT["relative_cos"]] = rel_sin[0], rel_cos[0]
            if len(targets):
                apart = np.hypot(*(targets.cells - target).T.astype(np.float64)) / view.resolution
                near = apart <= NEAR_M
                out[_AT["nearest_other_m"]] = float(apart.min())
                out[_AT["neighbours_3m"]] = float(near.sum())
                out[_AT["gain_near_m2"]] = float(targets.gain[near].sum())
        moves = len(route.moves)
        left_m = (moves - route.taken) * view.move_m
        gain_m2 = gain_px * view.pixel_area_m2
        utility = gain_m2 / max(left_m, 1e-9)
        out[_AT["planner"]] = 1.0
        out[_AT["running"]] = 1.0
        out[_AT["route_m"]] = left_m
        out[_AT["gain_m2"]] = gain_m2
        out[_AT["gain_per_m"]] = gain_m2 / max(left_m, view.move_m)
        better = int((self.utility > utility).sum())  # the others better than its own route
        if own is not None and self.utility[own] > utility:
            better -= 1
        out[_AT["rank"]] = float(better)
        out[_AT["utility_ratio"]] = utility / self.best_utility if self.best_utility > 0 else 1.0
        out[_AT["progress"]] = route.taken / moves if moves else 1.0
        out[_AT["progress_m"]] = route.taken * view.move_m
        out[_AT["gain_left"]] = gain_px / max(route.gain_pixels, 1)
        return out


def target_table(view: RobotView, targets: Targets, order: np.ndarray, room: Room, heading: int
                 ) -> TargetTable:
    """Describe every candidate of a moment (:func:`candidate_rows`, compiled, over the
    candidates).

    Args:
        view: The moment's view (the planner's).
        targets: Its candidates.
        order: Their order by gain / distance (:meth:`FrontierPlanner.order` of the best
            classic rule), for the rank.
        room: The robot's room (:meth:`FrontierPlanner.room`).
        heading: The robot's heading (an action index).
    """
    k, d = len(targets), len(PLANNER_FEATURES)
    context = np.zeros(d)
    context[CANDIDATES] = k
    context[TOTAL_GAIN_M2] = float(targets.gain.sum())
    rows = np.tile(context, (k, 1))
    if k == 0:
        return TargetTable(targets, rows, order, np.zeros(0), 0.0, context, room, view, heading)
    utility = gain_per_distance(targets)
    same_room = room.contains(targets.frontier.reshape(-1, 2))
    h_sin, h_cos = (float(v) for v in MOVE_BEARINGS[heading])
    candidate_rows(targets.cells, targets.distance, targets.gain, targets.cluster_size, same_room,
                   np.ascontiguousarray(order, dtype=np.int64), view.cell[0], view.cell[1], h_sin, h_cos,
                   float(view.resolution), float(view.move_m), NEAR_M, rows)
    return TargetTable(targets, rows, order, utility, float(utility[order[0]]), context, room, view, heading)


@njit(cache=True)
def candidate_rows(cells: np.ndarray, distance: np.ndarray, gain: np.ndarray, cluster_size: np.ndarray,
                   same_room: np.ndarray, order: np.ndarray, robot_row: int, robot_col: int,
                   heading_sin: float, heading_cos: float, resolution: float, move_m: float,
                   near_m: float, rows: np.ndarray) -> None:  # pragma: no cover - compiled
    """Fill ``rows`` (``float64[k, d]``, the context columns set) with each candidate's row as a
    planner option that does not run describes it (see the module docstring)."""
    k = cells.shape[0]
    best = gain[order[0]] / max(distance[order[0]], 1e-9)
    in_room = 0
    for i in range(k):
        in_room += same_room[i]
    for i in range(k):
        row = rows[i]
        d_row = float(cells[i, 0] - robot_row)
        d_col = float(cells[i, 1] - robot_col)
        length = math.sqrt(d_row * d_row + d_col * d_col)
        sin = -d_row / length if length > 0 else 0.0
        cos = d_col / length if length > 0 else 0.0
        row[PLANNER] = 1.0
        row[ROUTE_M] = distance[i]
        row[GAIN_M2] = gain[i]
        row[GAIN_PER_M] = gain[i] / max(distance[i], move_m)
        row[UTILITY_RATIO] = (gain[i] / max(distance[i], 1e-9)) / best
        row[BEARING_SIN] = sin
        row[BEARING_COS] = cos
        row[RELATIVE_SIN] = sin * heading_cos - cos * heading_sin
        row[RELATIVE_COS] = cos * heading_cos + sin * heading_sin
        row[SAME_ROOM] = 1.0 if same_room[i] else 0.0
        row[GAIN_LEFT] = 1.0
        row[FRONTIER_M] = cluster_size[i] / resolution
        nearest = math.inf
        neighbours = 0
        gain_near = 0.0
        for j in range(k):
            if j == i:
                continue
            a = float(cells[j, 0] - cells[i, 0])
            b = float(cells[j, 1] - cells[i, 1])
            apart = math.sqrt(a * a + b * b) / resolution
            nearest = min(nearest, apart)
            if apart <= near_m:
                neighbours += 1
                gain_near += gain[j]
        row[NEAREST_OTHER_M] = nearest if k > 1 else 0.0
        row[NEIGHBOURS_3M] = neighbours
        row[GAIN_NEAR_M2] = gain_near
        row[LAST_IN_ROOM] = 1.0 if same_room[i] and in_room == 1 else 0.0
    for r in range(k):
        rows[order[r], RANK] = r
