"""The classic rule simulated to the end of the episode in one compiled call (the lookahead's and
the teacher's continuation).

A simulation of the lookahead planner (:mod:`oi.explorers.lookahead`) follows a first route and
then explores by a classic rule (:class:`oi.planning.targets.SelectionRule`, gain / distance with
the early switch) until the coverage threshold: exactly what
:class:`oi.explorers.utility.UtilityExplorer` does on the environment, step after step in Python.
:class:`RolloutStart` does the same in one numba call, without per-step Python: the environment's
step (move, scan, action mask, coverage, termination, truncation), the planner's incremental
update in the changed box (:func:`oi.planning.frame.refresh`), the route's natural end, and at
each decision the targets of the rule's candidate set, their gains from the cache, the rule's
best and its A* route. Every piece is the kernel the Python path runs (or, for the environment's
scan, a twin that also reports the changed box), in the same order with the same ties, so a
rollout takes the same steps: ``tests/explorers/test_classic_rollout.py`` compares them with the Python
simulation, and the lookahead's recorded choices and simulated costs are unchanged.

It works on copies: the environment and the planner it starts from are not touched (no snapshot
or restore is needed). The start (:class:`RolloutStart`) is taken once per moment and shared by
every simulation from it (each copies the arrays it changes: the known map, the trail, the pose
map, the frontier mask, the gain cache and the reached targets, on the planner's padded frame).

A rollout can also stop at each decision of the rule (``stop_at_decisions``), so that a caller
may look the moment up (a memo of moments already simulated) before it goes on
(:class:`Rollout`).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from numba import njit

from oi.envs.exploration.constants import FREE, OBSTACLE, UNKNOWN
from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.episode import exploration_env
from oi.planning.frame import (
    UTILITY_CODES,
    cached_gain,
    cluster_candidates,
    lazy_best,
    node_candidates,
    refresh,
)
from oi.planning.kernels import cluster_frontier, lattice_astar, lattice_distances
from oi.planning.targets import FrontierPlanner, Route, SelectionRule, cluster_pixels
from oi.planning.view import RobotView

#: How a rollout ended (:attr:`RolloutResult.status`).
TERMINATED, TRUNCATED, DONE, BOUND, DECISION = 0, 1, 2, 3, 4
STATUS: dict[int, str] = {TERMINATED: "terminated", TRUNCATED: "truncated", DONE: "done", BOUND: "bound",
                          DECISION: "decision"}

_MOVE_ROW = np.array([-1, 1, 0, 0], dtype=np.int64)
_MOVE_COL = np.array([0, 0, -1, 1], dtype=np.int64)

# the rollout's scalars, in one int64 array (so that a stopped rollout can go on)
(_ROW, _COL, _HEADING, _SEEN, _STEPS, _SUCCESS, _HAVE_ROUTE, _N_MOVES, _TAKEN, _EXP_ROW, _EXP_COL,
 _TARGET_ROW, _TARGET_COL, _GAIN, _N_REACHED) = range(15)
_SCALARS = 15


@dataclass(frozen=True)
class RolloutResult:
    """What a rollout did.

    Attributes:
        status: :data:`TERMINATED` (the coverage threshold was reached), :data:`TRUNCATED` (the
            episode's step cap), :data:`DONE` (no target was left), :data:`BOUND` (``bound``
            steps were taken first), or :data:`DECISION` (stopped at a decision, on request).
        steps: Steps taken by this call.
    """

    status: int
    steps: int

    @property
    def cost(self) -> float:
        """The steps to the threshold where it was reached, else ``inf`` (the lookahead's cost)."""
        return float(self.steps) if self.status == TERMINATED else math.inf


@njit(cache=True)
def _route_ended(st, moves, mask, step, known_flat, free_value, unknown_value, gain_map, reached,
                 reached_list, offset, local, skip, seen, has_switch, switch_fraction, switch_below):  # type: ignore[no-untyped-def]
    """:meth:`FrontierPlanner.route_end` on the rollout's state (a reached target is noted)."""
    n, taken = st[_N_MOVES], st[_TAKEN]
    row, col = st[_ROW], st[_COL]
    if taken < n:  # Route.sync
        m = moves[taken]
        nr, nc = st[_EXP_ROW] + _MOVE_ROW[m] * step, st[_EXP_COL] + _MOVE_COL[m] * step
        if row == nr and col == nc:
            taken += 1
            st[_TAKEN] = taken
            st[_EXP_ROW], st[_EXP_COL] = nr, nc
    if taken >= n:
        tr, tc = st[_TARGET_ROW], st[_TARGET_COL]
        if not reached[tr, tc]:
            reached[tr, tc] = True
            reached_list[st[_N_REACHED], 0], reached_list[st[_N_REACHED], 1] = tr, tc
            st[_N_REACHED] += 1
        return True
    if row != st[_EXP_ROW] or col != st[_EXP_COL] or not mask[moves[taken]]:
        return True
    if has_switch:
        limit = max(int(np.floor(switch_fraction * st[_GAIN])), switch_below - 1)
        left = cached_gain(known_flat, free_value, unknown_value, gain_map, st[_TARGET_ROW], st[_TARGET_COL],
                           offset, local, skip, seen, limit)
        if left <= limit:
            return True
    return False


@njit(cache=True)
def _choose(st, moves, unsafe, mask, step, pad, frontier, known_flat, free_value, unknown_value, gain_map,
            reached, offset, local, skip, seen, nodes_set, most, radius, min_gain, utility, cost_per_m,
            pixel_area, move_m):  # type: ignore[no-untyped-def]
    """The rule's choice at the rollout's moment (:meth:`FrontierPlanner.choose`): its route in
    ``moves`` and ``st``; False when no target is left."""
    row, col = st[_ROW], st[_COL]
    r0, c0 = row % step, col % step
    here_i, here_j = (row - r0) // step, (col - c0) // step
    dist = lattice_distances(unsafe, row, col, step, mask)
    if nodes_set:
        found = node_candidates(dist, r0, c0, step, frontier, radius, here_i, here_j, reached)
    else:
        clusters = cluster_frontier(frontier, most, pad, pad)
        found = cluster_candidates(dist, r0, c0, step, clusters[2], clusters[3], radius, here_i, here_j,
                                   reached)
    cells, target_moves = found[0], found[3]
    gain_px = np.empty(cells.shape[0], dtype=np.int64)
    while True:  # the rule's order, as choose_route tries it (A* always finds the first)
        best = lazy_best(known_flat, free_value, unknown_value, gain_map, cells, target_moves, min_gain,
                         utility, cost_per_m, pixel_area, move_m, offset, local, skip, seen, gain_px)
        if best < 0:
            return False
        gr, gc = cells[best, 0], cells[best, 1]
        route = lattice_astar(unsafe, row, col, step, mask, (gr - r0) // step, (gc - c0) // step)
        n = route.shape[0]
        if not (n == 1 and route[0] < 0):
            break
        target_moves[best] = -1  # pragma: no cover - unreachable: found by the same graph; left out
    for q in range(n):
        moves[q] = route[q]
    st[_HAVE_ROUTE], st[_N_MOVES], st[_TAKEN] = 1, n, 0
    st[_EXP_ROW], st[_EXP_COL] = row, col
    st[_TARGET_ROW], st[_TARGET_COL], st[_GAIN] = gr, gc, gain_px[best]
    return True


@njit(cache=True)
def _grow(box, r, c):  # type: ignore[no-untyped-def]
    """Grow ``box`` (row_lo, row_hi, col_lo, col_hi, half-open) over pixel ``(r, c)``."""
    box[0] = min(box[0], r)
    box[1] = max(box[1], r + 1)
    box[2] = min(box[2], c)
    box[3] = max(box[3], c + 1)


@njit(cache=True)
def _scan_hashed(occupied, known, base, offset, skip, start, end, width, box, zobrist, key):  # type: ignore[no-untyped-def]
    """:func:`oi.envs.exploration.kernels.scan_flat` (the same pixels change, in the same order),
    also growing ``box`` over the changed pixels and folding each change into the moment's key
    (:func:`_zobrist_of`)."""
    new = 0
    if known[base] == UNKNOWN:
        known[base] = FREE
        new += 1
        key[0] ^= zobrist[base, 0, 0]
        key[1] ^= zobrist[base, 0, 1]
        _grow(box, base // width, base % width)
    i = start
    while i < end:
        q = base + offset[i]
        if occupied[q]:
            if known[q] == UNKNOWN:
                known[q] = OBSTACLE
                key[0] ^= zobrist[q, 1, 0]
                key[1] ^= zobrist[q, 1, 1]
                _grow(box, q // width, q % width)
            i = skip[i]
        else:
            if known[q] == UNKNOWN:
                known[q] = FREE
                new += 1
                key[0] ^= zobrist[q, 0, 0]
                key[1] ^= zobrist[q, 0, 1]
                _grow(box, q // width, q % width)
            i += 1
    return new


@njit(cache=True)
def _zobrist_of(known, trail, free_value, unknown_value, zobrist, key):  # type: ignore[no-untyped-def]
    """The moment's key of a known map and trail (flat, on the frame), from scratch: the XOR of
    ``zobrist[q, 0]`` over the known free pixels, ``zobrist[q, 1]`` over the other known ones
    (obstacles, the pad) and ``zobrist[q, 2]`` over the trail (two independent 64-bit words)."""
    key[0], key[1] = 0, 0
    for q in range(known.shape[0]):
        v = known[q]
        if v != unknown_value:
            code = 0 if v == free_value else 1
            key[0] ^= zobrist[q, code, 0]
            key[1] ^= zobrist[q, code, 1]
        if trail[q]:
            key[0] ^= zobrist[q, 2, 0]
            key[1] ^= zobrist[q, 2, 1]


_ZOBRIST: OrderedDict[int, np.ndarray] = OrderedDict()


def zobrist_table(n_pixels: int) -> np.ndarray:
    """``uint64[n_pixels, 3, 2]``: the random words of the moment keys of a frame of
    ``n_pixels`` (the same for every frame of that size: drawn from a fixed seed)."""
    table = _ZOBRIST.get(n_pixels)
    if table is None:
        table = np.random.default_rng(0x5EED_0F_0E).integers(0, 2**64, size=(n_pixels, 3, 2), dtype=np.uint64,
                                                              endpoint=False)
        _ZOBRIST[n_pixels] = table
        if len(_ZOBRIST) > 4:
            _ZOBRIST.popitem(last=False)
    return table


@njit(cache=True)
def classic_rollout(  # type: ignore[no-untyped-def]
    st, moves, occupied, pose_free, known, trail, unsafe, frontier, gain_map, reached, reached_list, mask,
    env_offset, env_skip, env_bounds, half_widths, reach, offset, local, skip, seen,
    free_value, unknown_value, step, pad, reachable, threshold, max_steps,
    nodes_set, most, radius, min_gain, utility, cost_per_m, has_switch, switch_fraction, switch_below,
    pixel_area, move_m, bound, stop_at_decisions, chose_here, zobrist, key,
):
    """Follow the route in ``st``/``moves`` to its natural end, then the rule, until the episode
    ends, no target is left, ``bound`` steps are taken or (``stop_at_decisions``) the rule is
    about to choose; every array is changed in place (see :class:`Rollout`).

    Returns:
        ``(status, steps)``: the :data:`STATUS` code and the steps taken by this call.
    """
    known_flat = known.reshape(-1)
    occupied_flat = occupied.reshape(-1)
    width = known.shape[1]
    box = np.empty(4, dtype=np.int64)
    steps = 0
    first = True
    while steps < bound:
        # the explorer's act(): the route's natural end, then a choice where none runs
        if st[_HAVE_ROUTE] and not (first and chose_here) and _route_ended(
                st, moves, mask, step, known_flat, free_value, unknown_value, gain_map, reached, reached_list,
                offset, local, skip, seen, has_switch, switch_fraction, switch_below):
            st[_HAVE_ROUTE] = 0
        if not st[_HAVE_ROUTE]:
            if stop_at_decisions and not (first and chose_here):
                return DECISION, steps
            if not _choose(st, moves, unsafe, mask, step, pad, frontier, known_flat, free_value,
                           unknown_value, gain_map, reached, offset, local, skip, seen, nodes_set, most,
                           radius, min_gain, utility, cost_per_m, pixel_area, move_m):
                return DONE, steps
        first = False
        action = moves[st[_TAKEN]]
        # the environment's step()
        row, col = st[_ROW], st[_COL]
        steps += 1
        st[_STEPS] += 1
        if mask[action]:
            nr, nc = row + _MOVE_ROW[action] * step, col + _MOVE_COL[action] * step
            st[_ROW], st[_COL], st[_HEADING] = nr, nc, action
            box[0], box[1], box[2], box[3] = 1 << 40, 0, 1 << 40, 0
            new = _scan_hashed(occupied_flat, known_flat, nr * width + nc, env_offset, env_skip,
                               env_bounds[action, 0], env_bounds[action, 1], width, box, zobrist, key)
            for m in range(4):
                ok = True
                for k in range(1, step + 1):
                    if not pose_free[nr + k * _MOVE_ROW[m], nc + k * _MOVE_COL[m]]:
                        ok = False
                        break
                mask[m] = ok
            st[_SEEN] += new
            for r in range(min(row, nr), max(row, nr) + 1):
                for c in range(min(col, nc), max(col, nc) + 1):
                    if not trail[r, c]:
                        trail[r, c] = True
                        key[0] ^= zobrist[r * width + c, 2, 0]
                        key[1] ^= zobrist[r * width + c, 2, 1]
                        if r < box[0]:
                            box[0] = r
                        if r + 1 > box[1]:
                            box[1] = r + 1
                        if c < box[2]:
                            box[2] = c
                        if c + 1 > box[3]:
                            box[3] = c + 1
            if box[1] > box[0]:
                refresh(known, free_value, unknown_value, trail, half_widths, unsafe, frontier, gain_map,
                        reach, box[0], box[1], box[2], box[3], True)
            if not st[_SUCCESS] and st[_SEEN] / reachable >= threshold:
                st[_SUCCESS] = 1
                return TERMINATED, steps
        if st[_STEPS] >= max_steps:
            return TRUNCATED, steps
    return BOUND, steps


_WORLDS: OrderedDict[tuple[int, int], tuple[Any, np.ndarray, np.ndarray]] = OrderedDict()


def _world_on_frame(env: ExplorationEnv, pad: int) -> tuple[np.ndarray, np.ndarray]:
    """The true map and where the robot fits, on a planner frame of ``pad`` (cached per world)."""
    world = env.world
    key = (id(world), pad)
    hit = _WORLDS.get(key)
    if hit is not None and hit[0] is world:
        _WORLDS.move_to_end(key)
        return hit[1], hit[2]
    m = world.margin
    if m < pad:  # pragma: no cover - the world's margin is at least one step and the disk
        raise ValueError(f"the world's margin {m} is narrower than the planner's pad {pad}")
    h, w = world.plan.shape
    cut = (slice(m - pad, m + h + pad), slice(m - pad, m + w + pad))
    occupied = np.ascontiguousarray(world.occupied[cut])
    pose_free = np.ascontiguousarray(world.pose_free[cut])
    _WORLDS[key] = (world, occupied, pose_free)
    if len(_WORLDS) > 16:
        _WORLDS.popitem(last=False)
    return occupied, pose_free


@dataclass(frozen=True)
class _Rule:
    nodes_set: bool
    most: int
    radius: int
    min_gain: int
    utility: int
    cost_per_m: float
    has_switch: bool
    switch_fraction: float
    switch_below: int


class RolloutStart:
    """A moment of an episode to simulate the classic rule from, any number of times.

    Args:
        env: The exploration environment (wrapped or not), at the moment; it is not changed.
        planner: The planner whose state (and reached targets) the simulations start from (the
            explorer's own, at this moment).
        rule: The rule the simulations follow after their first route.
        view: The planner's view of the moment (prepared from ``env`` if None).
    """

    def __init__(self, env: gym.Env[Any, Any] | ExplorationEnv, planner: FrontierPlanner, rule: SelectionRule,
                 view: RobotView | None = None) -> None:
        base = exploration_env(env, type(self).__name__)
        self.env = base
        self.planner = planner
        self.rule = rule
        self.view = planner.prepare(view if view is not None else base.option_state().view())
        frame = planner.frame(self.view)
        self.frame = frame
        p = frame.pad
        self.occupied, self.pose_free = _world_on_frame(base, p)
        tree = base.ray_tree  # the environment's own laser (its field of view per heading)
        self.env_tree = (tree.d_row * frame.known.shape[1] + tree.d_col, tree.skip)
        self.env_bounds = tree.bounds
        candidates = rule.candidates
        self.settings = _Rule(
            nodes_set=candidates == "frontier_nodes",
            most=cluster_pixels(self.view, planner.cluster_length_m),
            radius=max(1, round((planner.frontier_radius_m if candidates == "frontier_nodes"
                                 else planner.goal_radius_m) * self.view.resolution)),
            min_gain=planner.min_gain_pixels,
            utility=UTILITY_CODES[rule.utility],
            cost_per_m=float(rule.cost_per_m),
            has_switch=rule.switch_fraction is not None,
            switch_fraction=float(rule.switch_fraction or 0.0),
            switch_below=int(rule.switch_below_pixels),
        )
        row, col = self.view.cell
        self.scalars = np.zeros(_SCALARS, dtype=np.int64)
        #: The targets reached so far, frame pixels (sorted).
        self.reached = np.array(sorted(planner.reached), dtype=np.int64).reshape(-1, 2) + p
        self.scalars[[_ROW, _COL, _HEADING, _SEEN, _STEPS, _SUCCESS, _N_REACHED]] = (
            row + p, col + p, base.heading, base.seen_free, base.elapsed_steps, int(base.success),
            len(self.reached))
        self.mask = base.action_mask()
        self.reachable = int(base.reachable_free)
        self.threshold = float(base.config.coverage_threshold)
        self.max_steps = int(base.max_steps)
        self.zobrist = zobrist_table(frame.known.size)
        self.key = np.zeros(2, dtype=np.uint64)
        _zobrist_of(frame.known.reshape(-1), frame.trail.reshape(-1), self.view.free_value,
                    self.view.unknown_value, self.zobrist, self.key)
        shape, step = frame.known.shape, self.view.step
        self.capacity = max(1, (shape[0] // step + 1) * (shape[1] // step + 1))

    def begin(self, route: Route | None) -> Rollout:
        """A simulation from this moment that follows ``route`` first to its natural end (None:
        the rule chooses first). ``route`` may be partly taken (a running route goes on from its
        next move, as :class:`oi.explorers.utility.UtilityExplorer` would follow it); it is not
        changed.

        Raises:
            ValueError: ``route`` is not on this moment's lattice (another step) or has more
                moves than the frame has lattice nodes.
        """
        return Rollout(self, route)

    def simulate(self, route: Route | None, bound: float = math.inf) -> RolloutResult:
        """Follow ``route``, then the rule, until the episode ends, no target is left or
        ``bound`` steps are taken (:meth:`Rollout.run`)."""
        return self.begin(route).run(bound)


class Rollout:
    """One simulation from a :class:`RolloutStart` (its own copies of what a step changes).

    Attributes:
        start: Where it started.
        steps: Steps taken so far.
    """

    def __init__(self, start: RolloutStart, route: Route | None) -> None:
        self.start = start
        frame = start.frame
        self.known = frame.known.copy()
        self.trail = frame.trail.copy()
        self.unsafe = frame.unsafe.copy()
        self.frontier = frame.frontier.copy()
        self.gain_map = frame.gain_map.copy()
        self.reached_map = frame.reached.copy()
        self.key = start.key.copy()
        self.reached_list = np.zeros((start.capacity + len(start.reached) + 1, 2), dtype=np.int64)
        self.reached_list[: len(start.reached)] = start.reached
        self.mask = start.mask.copy()
        self.st = start.scalars.copy()
        self.moves = np.zeros(start.capacity, dtype=np.int64)
        self.seen = np.zeros(frame.tree[3] ** 2, dtype=np.uint8)
        self.steps = 0
        self._chose_here = False
        if route is not None:
            p = frame.pad
            n = len(route.moves)
            if route.step != start.view.step or not 0 <= route.taken <= n or n > self.moves.shape[0]:
                raise ValueError(f"the route (step {route.step}, {route.taken} of {n} moves taken) is not "
                                 f"one of this moment's lattice (step {start.view.step})")
            self.moves[:n] = route.moves
            (er, ec), (tr, tc) = route.expected_cell, route.target
            self.st[[_HAVE_ROUTE, _N_MOVES, _TAKEN, _EXP_ROW, _EXP_COL, _TARGET_ROW, _TARGET_COL, _GAIN]] = (
                1, n, route.taken, er + p, ec + p, tr + p, tc + p, route.gain_pixels)

    def run(self, bound: float = math.inf, stop_at_decisions: bool = False) -> RolloutResult:
        """Go on until the episode ends, no target is left, ``bound`` more steps are taken, or
        (``stop_at_decisions``) the rule is about to choose a target; after a stop at a
        decision, ``run`` again chooses there and goes on."""
        s = self.start
        r = s.settings
        frame = s.frame
        view = s.view
        offset, local, skip, _ = frame.tree
        env_offset, env_skip = s.env_tree
        status, steps = classic_rollout(
            self.st, self.moves, s.occupied, s.pose_free, self.known, self.trail, self.unsafe, self.frontier,
            self.gain_map, self.reached_map, self.reached_list, self.mask, env_offset, env_skip, s.env_bounds,
            frame.half_widths, frame.reach, offset, local, skip, self.seen, view.free_value,
            view.unknown_value, view.step, frame.pad, s.reachable, s.threshold, s.max_steps, r.nodes_set,
            r.most, r.radius, r.min_gain, r.utility, r.cost_per_m, r.has_switch,
            r.switch_fraction, r.switch_below,
            view.pixel_area_m2, view.move_m, float(bound), bool(stop_at_decisions), self._chose_here,
            s.zobrist, self.key,
        )
        self._chose_here = status == DECISION
        self.steps += int(steps)
        return RolloutResult(int(status), int(steps))

    # what the moment is, for a caller that looks moments up (unpadded, as the environment says it)
    @property
    def known_map(self) -> np.ndarray:
        """The known map now (a view)."""
        p = self.start.frame.pad
        return self.known[p:-p, p:-p]

    @property
    def trail_map(self) -> np.ndarray:
        """The trail now (a view)."""
        p = self.start.frame.pad
        return self.trail[p:-p, p:-p]

    @property
    def robot_cell(self) -> tuple[int, int]:
        """The robot's pixel now."""
        p = self.start.frame.pad
        return int(self.st[_ROW]) - p, int(self.st[_COL]) - p

    @property
    def heading(self) -> int:
        """The robot's heading now."""
        return int(self.st[_HEADING])

    @property
    def elapsed_steps(self) -> int:
        """Steps since the episode's reset (the environment's count)."""
        return int(self.st[_STEPS])

    @property
    def reached(self) -> frozenset[tuple[int, int]]:
        """The targets reached this episode."""
        p = self.start.frame.pad
        cells = (self.reached_list[: self.st[_N_REACHED]] - p).tolist()
        return frozenset((int(r), int(c)) for r, c in cells)

    def moment_key(self) -> tuple[int, ...]:
        """What the classic rule's rest of the episode depends on now (at a decision): the known
        map and the trail (two 64-bit Zobrist words, kept up to date as pixels change: equal
        maps give equal words, different ones differ but with a chance of 2**-128), the pose,
        the heading and the targets reached. Equal keys of two rollouts of one episode mean
        the same moment (whatever their starts); cheap (no pass over the map)."""
        reached = sorted(self.reached)
        return (int(self.key[0]), int(self.key[1]), *self.robot_cell, self.heading,
                *(c for cell in reached for c in cell))


@dataclass(frozen=True)
class Rest:
    """The rest of an episode after a first route (:func:`rest_of_episode`).

    Attributes:
        cost: Steps to the coverage threshold (``inf``: the episode cannot reach it that way);
            where not ``exact``, the bound it was stopped at (the cost is at least that).
        exact: Whether ``cost`` is the true cost.
        steps: Steps simulated.
        remembered: Whether it ended at a moment of ``memo``.
    """

    cost: float
    exact: bool
    steps: int
    remembered: bool


def rest_of_episode(start: RolloutStart, route: Route | None, bound: float = math.inf,
                    memo: dict[tuple[int, ...], int] | None = None) -> Rest:
    """Follow ``route`` from ``start``, then the classic rule, to the end of the episode, as the
    teacher's simulation does (``oi.explorers.teacher.Teacher._simulate``), compiled.

    Stopped once ``bound`` steps are taken (then ``cost`` is ``bound``, not exact). With
    ``memo`` (moment key, :meth:`Rollout.moment_key` -> steps still taken from there), at each
    moment where the rule chooses a target the rest is looked up: a remembered moment ends the
    simulation with its remembered rest (exact, where it fits in the episode's step cap), and a
    simulation that reaches the threshold remembers every moment it chose at. The keys are the
    rollouts' own (not the teacher's digests): a memo is filled and read by this function only,
    for one episode (its moments' keys mean nothing in another).
    """
    rollout = start.begin(route)
    visits: list[tuple[tuple[int, ...], int]] = []
    while True:
        result = rollout.run(bound - rollout.steps, stop_at_decisions=memo is not None)
        if result.status == DECISION:
            assert memo is not None
            key = rollout.moment_key()
            known = memo.get(key)
            if known is not None and rollout.elapsed_steps + known <= start.max_steps:
                cost = rollout.steps + known
                for seen, at in visits:
                    memo[seen] = cost - at
                return Rest(float(cost), True, rollout.steps, True)
            visits.append((key, rollout.steps))
            continue
        if result.status == TERMINATED:
            if memo is not None:
                for seen, at in visits:
                    memo[seen] = rollout.steps - at
            return Rest(float(rollout.steps), True, rollout.steps, False)
        if result.status == BOUND:
            return Rest(float(bound), False, rollout.steps, False)
        return Rest(math.inf, True, rollout.steps, False)  # truncated, or no target left

