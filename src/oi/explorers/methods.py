"""Existing methods as candidates: what each classic rule would head for now, and what follows.

The paper's options are existing methods. At a moment of an exploration episode each classic
rule of :data:`METHODS` names its next target on one shared
:class:`oi.planning.targets.FrontierPlanner` (so they agree on the targets already reached):

=====================  ======================================================================
``gain-nodes``         gain / distance over the frontier-node targets (``frontier-gain-nodes``,
                       the reference)
``gain-nodes-2nd``     the second best of the same ranking
``tour``               the first stop of the tour over the frontier regions (``frontier-tour``)
``tour-gain``          gain / (distance + 0.25 x tour detour) (``frontier-tour-gain``)
``nearest``            the nearest frontier-node target (``nearest-switch``)
``largest``            the frontier-node target with the largest gain
``gain-clusters``      gain / distance over the cluster targets (``frontier-gain-clusters``)
=====================  ======================================================================

:func:`method_moment` gives every method's target and :data:`METHOD_FEATURES` for each: what the
start is (route, gain, gain per metre) and, unlike the features of the ranked target options
(:mod:`oi.options.library.target_features`), what *follows* it, from the frontier regions' stops
and their lattice distances (:mod:`oi.explorers.tour`):

=====================  ======================================================================
``route_m``            route length from the robot to the target
``gain_m2``            its optimistic gain
``gain_per_m``         their ratio
``utility_ratio``      gain per metre over the reference target's
``tour_m``             a short open tour that goes to the target first and then visits every
                       stop not within the laser's range of it (metres, route included)
``detour_m``           ``tour_m`` minus the least ``tour_m`` of the methods' targets
``next_m``             route length from the target to the nearest such stop (0: none)
``next_gain_per_m``    the best gain / distance among those stops, seen from the target
``left_gain_m2``       their summed gain (what is left after this target)
``agree``              share of the methods whose target it is
``is_reference``       it is the reference's target
``straight_m``         straight-line distance robot-target
``stops``              frontier stops now (context)
``total_gain_m2``      their summed gain (context)
=====================  ======================================================================
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.rollout import RolloutStart, rest_of_episode
from oi.explorers.tour import frontier_stops, open_tour, stop_distances
from oi.explorers.utility import UtilityExplorer
from oi.planning.targets import (
    FRONTIER_NODES_RULE,
    FrontierPlanner,
    Route,
    SelectionRule,
    Targets,
    plan_route,
    rule_order,
)
from oi.planning.view import RobotView

#: The methods, in option order (the first is the reference).
METHODS: tuple[str, ...] = ("gain-nodes", "gain-nodes-2nd", "tour", "tour-gain", "nearest", "largest",
                            "gain-clusters")
#: The per-method features, in order.
METHOD_FEATURES: tuple[str, ...] = (
    "route_m", "gain_m2", "gain_per_m", "utility_ratio", "tour_m", "detour_m", "next_m", "next_gain_per_m",
    "left_gain_m2", "agree", "is_reference", "straight_m", "stops", "total_gain_m2",
)
_AT = {name: k for k, name in enumerate(METHOD_FEATURES)}
#: Weight of the tour detour in ``tour-gain`` (as ``frontier-tour-gain``).
TOUR_WEIGHT: float = 0.25
_NEAREST = SelectionRule("nearest", switch_fraction=0.0, candidates="frontier_nodes")
_LARGEST = SelectionRule("largest", switch_fraction=0.5, switch_below_pixels=16, candidates="frontier_nodes")
_CLUSTERS = SelectionRule("gain_per_distance", switch_fraction=0.5, candidates="clusters")
#: How every method's route ends (the reference's early switch, whichever method chose it).
METHOD_RULE: SelectionRule = FRONTIER_NODES_RULE


@dataclass(frozen=True)
class MethodMoment:
    """Every method's target at one moment and the features of each.

    Attributes:
        targets: Per method ``(row, col, gain_pixels)``, or None where it has none.
        features: ``float64[len(METHODS), len(METHOD_FEATURES)]`` (zeros where None).
    """

    targets: tuple[tuple[int, int, int] | None, ...]
    features: np.ndarray


def method_moment(view: RobotView, planner: FrontierPlanner) -> MethodMoment:
    """Every method's target at ``view``'s moment on ``planner`` (its reached targets), and their
    features (see the module docstring)."""
    view = planner.prepare(view)
    nodes = planner.targets(view, "frontier_nodes")
    n = len(METHODS)
    chosen: list[tuple[int, int, int] | None] = [None] * n
    features = np.zeros((n, len(METHOD_FEATURES)))
    if len(nodes) == 0:
        return MethodMoment(tuple(chosen), features)

    def pick(targets: Targets, index: int) -> tuple[int, int, int]:
        return int(targets.cells[index, 0]), int(targets.cells[index, 1]), int(targets.gain_pixels[index])

    order = rule_order(nodes, FRONTIER_NODES_RULE)
    reference = chosen[0] = pick(nodes, int(order[0]))
    if order.size > 1:
        chosen[1] = pick(nodes, int(order[1]))
    chosen[4] = pick(nodes, int(rule_order(nodes, _NEAREST)[0]))
    chosen[5] = pick(nodes, int(rule_order(nodes, _LARGEST)[0]))
    clusters = planner.targets(view, "clusters")
    if len(clusters):
        chosen[6] = pick(clusters, int(rule_order(clusters, _CLUSTERS)[0]))
    stops = frontier_stops(view, nodes)
    m = len(stops)
    # one distance matrix over the robot, the stops and every method's target
    extra = sorted({c[:2] for c in chosen if c is not None})
    cells = np.concatenate([stops.cells, np.array(extra, dtype=np.int64).reshape(-1, 2)]).astype(np.int64)
    d = stop_distances(view.unsafe, view.step, view.cell[0], view.cell[1],
                       np.ascontiguousarray(view.action_mask, dtype=np.bool_), cells[:, 0].copy(),
                       cells[:, 1].copy())
    # the tour methods, on the stops alone (as TourExplorer)
    sub = d[: m + 1, : m + 1]
    tour_order, _ = open_tour(sub)
    chosen[2] = pick(stops, int(tour_order[0]) - 1)
    after = np.array([open_tour(sub, i + 1)[1] for i in range(m)], dtype=np.float64)
    rate = stops.gain_pixels / np.maximum(stops.moves + TOUR_WEIGHT * (after - after.min()), 1e-9)
    best = int(np.lexsort((np.arange(m), -stops.gain_pixels, stops.moves, -rate))[0])
    chosen[3] = pick(stops, best)
    # the features of each method's target
    move_m, area = view.move_m, view.pixel_area_m2
    reach = float(np.abs(view.scan[0]).max()) if view.scan[0].size else 0.0
    ref_gpd = reference[2] * area / max(nodes.moves[int(order[0])] * move_m, 1e-9)
    tours = np.full(n, np.nan)
    index_of = {(int(r), int(c)): q + 1 for q, (r, c) in reversed(list(enumerate(cells.tolist())))}
    for k, c in enumerate(chosen):
        if c is None:
            continue
        t = index_of[c[:2]]
        route = float(d[0, t]) * move_m
        far = np.hypot(stops.cells[:, 0] - c[0], stops.cells[:, 1] - c[1]) > reach
        rest = np.flatnonzero(far)
        idx = np.concatenate([[0, t], rest + 1]).astype(np.int64)
        local = np.ascontiguousarray(d[np.ix_(idx, idx)])
        tour_m = float(open_tour(local, 1)[1]) * move_m if rest.size else route
        to_rest = d[t, rest + 1].astype(np.float64) * move_m
        f = features[k]
        f[_AT["route_m"]] = route
        f[_AT["gain_m2"]] = c[2] * area
        f[_AT["gain_per_m"]] = c[2] * area / max(route, move_m)
        f[_AT["utility_ratio"]] = f[_AT["gain_per_m"]] / max(ref_gpd, 1e-9)
        f[_AT["tour_m"]] = tours[k] = tour_m
        f[_AT["next_m"]] = float(to_rest.min()) if rest.size else 0.0
        if rest.size:
            f[_AT["next_gain_per_m"]] = float((stops.gain[rest] / np.maximum(to_rest, move_m)).max())
        f[_AT["left_gain_m2"]] = float(stops.gain[rest].sum())
        f[_AT["agree"]] = sum(1 for o in chosen if o is not None and o[:2] == c[:2]) / n
        f[_AT["is_reference"]] = float(c[:2] == reference[:2])
        f[_AT["straight_m"]] = float(np.hypot(c[0] - view.cell[0], c[1] - view.cell[1])) / view.resolution
        f[_AT["stops"]] = float(m)
        f[_AT["total_gain_m2"]] = float(stops.gain.sum())
    present = ~np.isnan(tours)
    features[present, _AT["detour_m"]] = tours[present] - tours[present].min()
    return MethodMoment(tuple(chosen), features)


def method_costs(env: ExplorationEnv, planner: FrontierPlanner, view: RobotView, moment: MethodMoment,
                 memo: dict[tuple[int, ...], int] | None = None, slack: float = 10.0) -> np.ndarray:
    """``float64[len(METHODS)]``: the teacher's costs, steps to the coverage threshold after heading
    for each method's target now (its route ending by :data:`METHOD_RULE`'s early switch) and then
    exploring by the reference rule (:data:`METHOD_RULE`), by the compiled rollout on copies of
    the environment (:func:`oi.explorers.rollout.rest_of_episode`; ``env`` is not changed).

    A method without a target costs inf; equal targets are simulated once. A simulation that
    cannot come within ``slack`` steps of the best so far is stopped (its cost is then a lower
    bound, at least the best + ``slack``). The reference's target is simulated first."""
    start = RolloutStart(env, planner, METHOD_RULE, view)
    costs = np.full(len(METHODS), math.inf)
    done: dict[tuple[int, int], float] = {}
    best = math.inf
    for k, target in enumerate(moment.targets):
        if target is None:
            continue
        if target[:2] in done:
            costs[k] = done[target[:2]]
            continue
        route = plan_route(view, target[:2], target[2])
        if route is None:  # pragma: no cover - every target is reachable by construction
            continue
        rest = rest_of_episode(start, route, best + slack, memo)
        costs[k] = done[target[:2]] = rest.cost
        best = min(best, rest.cost)
    return costs


#: Chooses a method at a decision: ``chooser(explorer, view, moment) -> index into METHODS``.
Chooser = Callable[["MethodsExplorer", RobotView, MethodMoment], int]


class MethodsExplorer(UtilityExplorer):
    """An explorer whose every target is one method's (:data:`METHODS`), picked by ``chooser``
    (default: the reference, which gives ``frontier-gain-nodes``' trajectory); every route ends
    by :data:`METHOD_RULE`'s early switch.

    Attributes:
        log: Per decision ``(features, chosen index)`` (and the teacher's costs where the chooser
            put them in :attr:`last_costs`).
        last_costs: Set by a chooser that labels (e.g. :func:`teacher_chooser`).
    """

    def __init__(self, env: gym.Env[Any, Any] | ExplorationEnv, chooser: Chooser | None = None) -> None:
        super().__init__(env, METHOD_RULE, FrontierPlanner(candidates="frontier_nodes"))
        self.chooser: Chooser = chooser if chooser is not None else (lambda explorer, view, moment: 0)
        self.log: list[tuple[np.ndarray, int, np.ndarray | None]] = []
        self.last_costs: np.ndarray | None = None
        self.memo: dict[tuple[int, ...], int] = {}

    def reset(self) -> None:
        """Forget the route, the log and the memo (a new episode)."""
        super().reset()
        self.log = []
        self.memo = {}

    def choose(self, view: RobotView) -> Route | None:
        """The route to the chosen method's target (the first method with one where the chosen
        has none), or None when no target is left."""
        moment = method_moment(view, self.planner)
        if moment.targets[0] is None:
            return None
        self.last_costs = None
        k = int(self.chooser(self, view, moment))
        if moment.targets[k] is None:
            k = 0
        self.log.append((moment.features, k, self.last_costs))
        row, col, gain = moment.targets[k]  # type: ignore[misc]
        self.decisions += 1
        return self.planner.plan_route(view, (row, col), gain)


def teacher_chooser(slack: float = 10.0, margin: float = 0.0) -> Chooser:
    """A chooser that simulates every method's target (:func:`method_costs`) and takes the
    cheapest (ties and savings of at most ``margin`` steps: the reference)."""

    def choose(explorer: MethodsExplorer, view: RobotView, moment: MethodMoment) -> int:
        costs = method_costs(explorer.env, explorer.planner, view, moment, explorer.memo, slack)
        explorer.last_costs = costs
        best = int(np.argmin(costs))
        return best if costs[best] < costs[0] - margin else 0
    return choose



def optimistic_costs(env: ExplorationEnv, planner: FrontierPlanner, view: RobotView, moment: MethodMoment,
                     margin: int = 16, bound: int = 3000) -> np.ndarray:
    """``float64[len(METHODS)]``: an optimistic lookahead that does not read the true map: the
    steps to 95% coverage after heading for each method's target and then exploring by the
    reference, simulated (compiled rollout) on a hypothetical world where unknown space inside
    the known map's bounding box grown by ``margin`` pixels is free and outside it walls, 95% of
    that world's free area being the threshold. ``nan`` where a method has no target; ``bound``
    where the simulation did not reach the threshold within ``bound`` steps.

    Measured (docs/explorers.md): its cost differences correlate at 0.23 with the true ones, and
    choosing by it alone is 4.6% longer than the reference."""
    start = RolloutStart(env, planner, METHOD_RULE, view)
    frame = start.frame
    known, unknown = frame.known, view.unknown_value
    world = known.copy()
    world[(known == unknown) & grown_box(known, unknown, frame.pad, margin)] = view.free_value
    return imagined_costs(start, view, moment, world, int((world == view.free_value).sum()), bound)


def grown_box(known: np.ndarray, unknown: int, pad: int, margin: int) -> np.ndarray:
    """``bool`` mask of ``known``'s bounding box of known pixels (inside the ``pad``-pixel
    border) grown by ``margin`` pixels, clipped to the map."""
    inner = np.zeros(known.shape, dtype=bool)
    inner[pad:-pad, pad:-pad] = True
    rows, cols = np.nonzero((known != unknown) & inner)
    box = np.zeros(known.shape, dtype=bool)
    box[max(int(rows.min()) - margin, pad): min(int(rows.max()) + margin + 1, known.shape[0] - pad),
        max(int(cols.min()) - margin, pad): min(int(cols.max()) + margin + 1, known.shape[1] - pad)] = True
    return box


def imagined_costs(start: RolloutStart, view: RobotView, moment: MethodMoment, world: np.ndarray,
                   reachable: int, bound: int) -> np.ndarray:
    """``float64[len(METHODS)]``: the lookahead of :func:`optimistic_costs` on an imagined
    ``world`` (padded like the rollout's frame; ``reachable`` free pixels, 95% of them the
    threshold): per method, the simulated steps after heading for its target and then exploring
    by the reference; ``nan`` without a target, ``bound`` where the threshold was not reached."""
    from oi.explorers.rollout import TERMINATED
    from oi.planning.kernels import pose_unsafe

    frame, free = start.frame, view.free_value
    start.occupied = np.ascontiguousarray(world != free)
    start.pose_free = np.ascontiguousarray(~pose_unsafe(world, free, frame.trail, frame.half_widths))
    start.scalars[3] = int((frame.known == free).sum())  # the free area seen so far (_SEEN)
    start.reachable = reachable
    out = np.full(len(METHODS), np.nan)
    done: dict[tuple[int, int], float] = {}
    for k, target in enumerate(moment.targets):
        if target is None:
            continue
        if target[:2] not in done:
            route = plan_route(view, target[:2], target[2])
            if route is None:  # pragma: no cover - every target is reachable by construction
                continue
            result = start.begin(route).run(float(bound))
            done[target[:2]] = float(result.steps) if result.status == TERMINATED else float(bound)
        out[k] = done[target[:2]]
    return out
