"""Tour-based frontier exploration: the next target is the first stop of a short tour over all the
frontier (policies ``frontier-tour`` and its variants).

Greedy rules (gain / distance, nearest frontier) look one target ahead, and on multi-room plans
they leave pieces of frontier behind that must be fetched later by a long backtrack. Planning an
order over *every* frontier region, as a travelling-salesman path from the robot, and heading for
its first stop avoids that (Kulich, Faigl and Přeučil 2011, "distance utility with TSP"; Zhou et
al. 2021, FUEL, a global tour over frontier clusters refined locally). This module is that rule
on the robot's pose lattice:

1. *stops*: the frontier targets of the moment (:meth:`oi.planning.targets.FrontierPlanner.targets`)
   grouped into regions. With ``stops="clusters"`` each target of the cluster set (one per 1 m
   piece of frontier) is a stop; with ``stops="components"`` the frontier-node targets (every
   reachable pose within 1 m of a frontier pixel) are grouped into the connected components of
   the lattice (8-neighbours), one stop per component, its pose the component's best by gain /
   distance from the robot. Stops whose gain is below the early switch's floor are left out
   (their route would end at once), unless nothing else is left.
2. *distances*: route lengths on the lattice (breadth-first searches from the robot and from
   every stop, the graph of :func:`oi.planning.kernels.lattice_distances`).
3. *tour*: an open path from the robot through every stop, nearest neighbour then 2-opt
   (segment reversals while one shortens the path), compiled. The next target is its first stop.
4. the route is followed as by the gain / distance rule (:class:`oi.explorers.utility.UtilityExplorer`:
   the same A* route, the same early switch, collision-free); at its natural end the tour is
   planned afresh.

The per-step work is the early switch's one optimistic scan; the tour is planned only when a
route ends.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numba import njit

from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.explorers.utility import UtilityExplorer
from oi.planning.kernels import lattice_distances
from oi.planning.targets import FrontierPlanner, Route, SelectionRule, Targets
from oi.planning.view import RobotView

_MOVE_ROW = np.array([-1, 1, 0, 0], dtype=np.int64)
_MOVE_COL = np.array([0, 0, -1, 1], dtype=np.int64)
#: A route length standing for "unreachable" in the distance matrix.
_FAR = 1 << 30

#: The stop sets of :class:`TourExplorer` (name -> what a stop is).
STOP_SETS: dict[str, str] = {
    "clusters": "every target of the cluster set (one per 1 m piece of frontier)",
    "components": "one per connected component of the frontier-node targets, its best by gain / distance",
}


@njit(cache=True)
def _free_moves(unsafe, row, col, step):  # type: ignore[no-untyped-def]
    """``bool[4]``: the lattice moves from pixel ``(row, col)`` whose segment is safe."""
    h, w = unsafe.shape
    out = np.zeros(4, dtype=np.bool_)
    for m in range(4):
        ok = True
        for s in range(step + 1):
            r, c = row + _MOVE_ROW[m] * s, col + _MOVE_COL[m] * s
            if r < 0 or c < 0 or r >= h or c >= w or unsafe[r, c]:
                ok = False
                break
        out[m] = ok
    return out


@njit(cache=True)
def stop_distances(unsafe, step, robot_row, robot_col, sensed, rows, cols):  # type: ignore[no-untyped-def]
    """``int64[m + 1, m + 1]``: lattice route lengths (moves) between the robot (index 0) and the
    ``m`` stops at pixels ``rows``/``cols`` (on the robot's lattice); :data:`_FAR` where none.

    Row 0 is searched from the robot with its sensed moves; row ``a`` from stop ``a - 1`` with the
    moves its segments allow on the known map.
    """
    m = rows.shape[0]
    r0, c0 = robot_row % step, robot_col % step
    d = np.full((m + 1, m + 1), _FAR, dtype=np.int64)
    for a in range(m + 1):
        if a == 0:
            dist = lattice_distances(unsafe, robot_row, robot_col, step, sensed)
        else:
            sr, sc = rows[a - 1], cols[a - 1]
            dist = lattice_distances(unsafe, sr, sc, step, _free_moves(unsafe, sr, sc, step))
        d[a, a] = 0
        for b in range(m):
            v = dist[(rows[b] - r0) // step, (cols[b] - c0) // step]
            if v >= 0 and a != b + 1:
                d[a, b + 1] = v
    return d


@njit(cache=True)
def open_tour(d, first=-1):  # type: ignore[no-untyped-def]
    """A short open path from node 0 through every other node of the distance matrix ``d``:
    nearest neighbour (ties to the lower index), then 2-opt reversals while one shortens it.

    Args:
        d: ``int64[m + 1, m + 1]`` route lengths, node 0 the robot.
        first: A node the path must visit first (``-1``: any).

    Returns:
        ``(order int64[m], length)``: the stops (indices ``1 .. m`` of ``d``) in tour order and
        the path's length.
    """
    n = d.shape[0]
    m = n - 1
    path = np.empty(n, dtype=np.int64)
    used = np.zeros(n, dtype=np.bool_)
    path[0] = 0
    used[0] = True
    fixed = 1
    if first > 0:
        path[1] = first
        used[first] = True
        fixed = 2
    for q in range(fixed, n):
        at = path[q - 1]
        best, bv = -1, 0
        for b in range(1, n):
            if not used[b] and (best < 0 or d[at, b] < bv):
                best, bv = b, d[at, b]
        path[q] = best
        used[best] = True
    improved = True
    while improved:
        improved = False
        for i in range(fixed, m):
            for j in range(i + 1, m + 1):
                before = d[path[i - 1], path[i]]
                after = d[path[i - 1], path[j]]
                if j < m:
                    before += d[path[j], path[j + 1]]
                    after += d[path[i], path[j + 1]]
                if after < before:
                    lo, hi = i, j
                    while lo < hi:
                        path[lo], path[hi] = path[hi], path[lo]
                        lo += 1
                        hi -= 1
                    improved = True
    length = 0
    for q in range(m):
        length += d[path[q], path[q + 1]]
    return path[1:].copy(), length


@njit(cache=True)
def tours_after(d):  # type: ignore[no-untyped-def]
    """``int64[m]``: for each stop ``i`` (index ``i + 1`` of ``d``), the length of a short open
    tour that visits it first and then every other stop (:func:`open_tour` with ``first``)."""
    m = d.shape[0] - 1
    out = np.empty(m, dtype=np.int64)
    for i in range(m):
        out[i] = open_tour(d, i + 1)[1]
    return out


@njit(cache=True)
def node_components(rows, cols, r0, c0, step, nh, nw):  # type: ignore[no-untyped-def]
    """``int64[k]``: the connected component (8-neighbours on the lattice) of each of ``k`` nodes
    at pixels ``rows``/``cols`` (numbered from 0 in order of their first node)."""
    k = rows.shape[0]
    index = np.full((nh, nw), -1, dtype=np.int64)
    for q in range(k):
        index[(rows[q] - r0) // step, (cols[q] - c0) // step] = q
    label = np.full(k, -1, dtype=np.int64)
    stack = np.empty(k, dtype=np.int64)
    n = 0
    for q in range(k):
        if label[q] >= 0:
            continue
        label[q] = n
        stack[0] = q
        top = 1
        while top > 0:
            top -= 1
            p = stack[top]
            i, j = (rows[p] - r0) // step, (cols[p] - c0) // step
            for di in range(-1, 2):
                for dj in range(-1, 2):
                    ni, nj = i + di, j + dj
                    if 0 <= ni < nh and 0 <= nj < nw:
                        o = index[ni, nj]
                        if o >= 0 and label[o] < 0:
                            label[o] = n
                            stack[top] = o
                            top += 1
        n += 1
    return label


def component_stops(view: RobotView, targets: Targets) -> Targets:
    """Per connected component of the node targets on the lattice, its best by gain / distance
    (ties: the shorter route, the larger gain, the first): the stops of ``components``."""
    if len(targets) == 0:
        return targets
    step = view.step
    r0, c0 = view.cell[0] % step, view.cell[1] % step
    h, w = view.known.shape
    label = node_components(targets.cells[:, 0], targets.cells[:, 1], r0, c0, step,
                            (h - r0 + step - 1) // step, (w - c0 + step - 1) // step)
    rate = targets.gain / np.maximum(targets.distance, 1e-9)
    order = np.lexsort((np.arange(len(targets)), -targets.gain_pixels, targets.moves, -rate, label))
    first = np.ones(order.size, dtype=bool)
    first[1:] = label[order[1:]] != label[order[:-1]]
    keep = np.zeros(len(targets), dtype=bool)
    keep[order[first]] = True
    return targets.subset(keep)


def frontier_stops(view: RobotView, targets: Targets, floor: int = 16) -> Targets:
    """The frontier regions' stops of :class:`TourExplorer` (``components``): the best by gain /
    distance of each connected component of the node targets, those below the ``floor`` gain
    left out where others remain."""
    worth = targets.gain_pixels >= floor
    if worth.any():
        targets = targets.subset(worth)
    return component_stops(view, targets)


class TourExplorer(UtilityExplorer):
    """Frontier exploration whose next target is the first stop of a short tour over every
    frontier region (see the module docstring).

    Args:
        env: The exploration environment it acts in (wrapped or not).
        stops: The stop set (:data:`STOP_SETS`).
        switch_fraction, switch_below_pixels: The early switch (as the gain / distance rule's).
        planner: The target computation (a fresh :class:`FrontierPlanner` by default).

    Attributes:
        last_tour: The stops' poses of the last tour planned, in tour order (for inspection).
    """

    def __init__(
        self,
        env: gym.Env[Any, Any] | ExplorationEnv,
        stops: str = "components",
        *,
        switch_fraction: float | None = 0.5,
        switch_below_pixels: int = 16,
        weight: float | None = None,
        planner: FrontierPlanner | None = None,
    ) -> None:
        if stops not in STOP_SETS:
            raise ConfigError(f"unknown stop set {stops!r}; expected one of {sorted(STOP_SETS)}")
        candidates = "frontier_nodes" if stops == "components" else "clusters"
        rule = SelectionRule("gain_per_distance", switch_fraction=switch_fraction,
                             switch_below_pixels=switch_below_pixels, candidates=candidates)
        if weight is not None and not (np.isfinite(weight) and weight >= 0):
            raise ConfigError(f"the tour weight must be a finite number >= 0 or None, got {weight!r}")
        super().__init__(env, rule, planner)
        self.stops = stops
        self.weight = weight
        self.last_tour: list[tuple[int, int]] = []

    def tour(self, view: RobotView) -> tuple[Targets, np.ndarray, int]:
        """The moment's stops (a subset of its targets), their indices in tour order, and the
        tour's length in moves (the stops are empty when no target is left)."""
        view = self.planner.prepare(view)
        targets = self.planner.targets(view, self.rule.candidates)
        if len(targets) == 0:
            return targets, np.zeros(0, dtype=np.int64), 0
        worth = targets.gain_pixels >= self.rule.switch_below_pixels
        if worth.any():
            targets = targets.subset(worth)
        if self.stops == "components":
            targets = component_stops(view, targets)
        cells = np.ascontiguousarray(targets.cells, dtype=np.int64)
        d = stop_distances(view.unsafe, view.step, view.cell[0], view.cell[1],
                           np.ascontiguousarray(view.action_mask, dtype=np.bool_), cells[:, 0].copy(),
                           cells[:, 1].copy())
        if self.weight is None:
            order, length = open_tour(d)
            return targets, order - 1, int(length)
        after = tours_after(d)
        detour = after - after.min()
        rate = targets.gain_pixels / np.maximum(targets.moves + self.weight * detour, 1e-9)
        order = np.lexsort((np.arange(len(targets)), -targets.gain_pixels, targets.moves, -rate))
        return targets, order, int(after.min())

    def choose(self, view: RobotView) -> Route | None:
        """The route to the tour's first stop, or ``None`` when no target is left."""
        targets, order, _ = self.tour(view)
        self.last_tour = [(int(targets.cells[i, 0]), int(targets.cells[i, 1])) for i in order.tolist()]
        for index in order.tolist():
            cell = (int(targets.cells[index, 0]), int(targets.cells[index, 1]))
            route = self.planner.plan_route(view, cell, int(targets.gain_pixels[index]))
            if route is not None:  # always: the stop was reached by the same graph's search
                self.decisions += 1
                return route
        return None
