"""Planner options for the exploration task: existing exploration methods, each a route to a target.

Sec. III-A of the paper suggests "substituting options with path planning algorithms like A*".
Each option here is a frontier explorer with one way of choosing its target, built with the
public option API (:class:`oi.options.Option` with ``begin``), reading the exploration
environment's option state (:meth:`oi.envs.exploration.env.ExplorationEnv.option_state`):

* ``initiation``: a target of the option's kind exists and is reachable on the known map with the
  robot's clearance;
* ``begin``: choose the target and plan the A* route to it (:mod:`oi.planning.targets`);
* ``policy``: the next move of the route;
* ``is_finished`` (its natural end): the target is reached, or it has been seen (its remaining
  optimistic gain has fallen to at most ``switch_fraction`` of its gain when chosen), or the route
  is blocked (which cannot happen while the route is followed: it runs on known free space).

=================  ============================================================================
option             target
=================  ============================================================================
``gain_rate``      the best ``gain / distance`` (Gonzalez-Banos and Latombe 2002), the best
                   classic rule: always choosing it and never interrupting it is exactly the
                   ``frontier-gain`` explorer (:class:`oi.explorers.utility.UtilityExplorer`)
``nearest``        the nearest target by route length (nearest-frontier exploration)
``largest``        the largest gain, however far (go where most is unknown)
``finish_room``    the best ``gain / distance`` among targets in the robot's room (do not leave a
                   room half seen: a classic cause of long paths is coming back for it)
``frontier_up``,   the best ``gain / distance`` in the 90° sector up (down, left, right) of the
``frontier_down``, robot: a sweep direction the meta-policy can keep or change
``frontier_left``,
``frontier_right``
``gain_rate_2``,   the second (third, fourth) best target by ``gain / distance``: the candidates
``gain_rate_3``,   the lookahead planner simulates (:class:`oi.explorers.lookahead.LookaheadExplorer`),
``gain_rate_4``    so that a meta-policy over ``gain_rate`` .. ``gain_rate_4`` makes the choice the
                   lookahead makes by simulation. Not in the default set (:data:`RANKED_OPTIONS`;
                   the library ``"planners-ranked"``).
=================  ============================================================================

Why these: ``gain_rate`` is the baseline to beat, and the meta-policy can only beat it by making
choices it does not make. ``nearest`` and ``largest`` are its two extremes (all distance, all
gain); ``finish_room`` is a choice it makes only when the room's remaining frontier happens to
score best, and the four sectors let a policy pick the order in which the house is swept,
the choice the lookahead planner shows matters most (``oi bench explorers``). The centre of the
largest unknown region is left out: on a known map the unknown space outside the house's walls
is part of that region until the walls are seen, so its centre is often outside the house;
``largest`` is its reachable stand-in. With ``moves=True`` (the default) the paper's four move
options (:func:`oi.options.library.moves.move_options`, ``straight``) follow, so that some option
is available wherever the robot can move, also when no frontier target is left.

The options of one environment share one :class:`oi.planning.targets.FrontierPlanner`: the
targets of a step are computed once, however many options ask (the wrapper asks every option's
initiation at every step). Build the options per environment instance::

    env = OptionsWrapper(gym.make("oi/Exploration-v0"), planner_options)

**Ranked targets as options** (:func:`target_options`, the libraries ``targets-K``): ``target_1``
.. ``target_K``, option ``k`` heads for the k-th best target by gain / distance when it starts
(``target_1`` is ``gain_rate``). Which target is k-th changes from step to step, so a fixed head
per option name cannot tell what ``target_3`` stands for; the options therefore describe
themselves.

**Features.** Every option built here describes itself (:data:`PLANNER_FEATURES`, see
:mod:`oi.options.library.target_features`): a planner option that does not run describes the
target it would choose now, a running one its own route (how much is left, how far it has got,
how much of its target's gain is left); the move options say they are moves and in which
direction. The candidates are described once per step, vectorised; an agent that does not read
features never asks (``OptionsWrapper(..., features=False)``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import replace
from functools import partial
from typing import Any

import gymnasium as gym
import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.state import ExplorationState
from oi.errors import ConfigError
from oi.options.library.moves import MoveDescription, move_options
from oi.options.library.target_features import PLANNER_FEATURES, TargetTable, target_table
from oi.options.option import Option, OptionSet
from oi.planning.targets import (
    BEST_CLASSIC_RULE,
    FrontierPlanner,
    Route,
    SelectionRule,
    Targets,
    in_directions,
    in_room,
    ranking_rule,
)
from oi.planning.view import RobotView

#: The planner options in the order :func:`planner_options` builds them.
PLANNER_OPTIONS: tuple[str, ...] = (
    "gain_rate",
    "nearest",
    "largest",
    "finish_room",
    "frontier_up",
    "frontier_down",
    "frontier_left",
    "frontier_right",
)
#: The ranked options: the k-th best target by ``gain / distance`` (k = 2, 3, 4), built only when
#: named.
RANKED_OPTIONS: tuple[str, ...] = ("gain_rate_2", "gain_rate_3", "gain_rate_4")

#: Most options of :func:`target_options`.
MAX_TARGET_OPTIONS: int = 64

#: Width of a doorway for ``finish_room``'s rooms, metres (doors are 0.7 to 1.2 m wide).
DOOR_WIDTH_M: float = 1.2


def route_move(route: Route | None, cell: tuple[int, int]) -> int | None:
    """The next move of ``route`` from ``cell`` (the route synced to it first); None without a
    route, at its end, or off it."""
    if route is None:
        return None
    route.sync(cell)
    if route.finished or cell != route.expected_cell:
        return None
    return route.next_move


class SharedPlanner:
    """The target computation shared by the planner options of one environment.

    It turns the option state into the planner's :class:`RobotView` once per state (the wrapper
    hands every option the same state object); the targets are computed once per moment and
    kept up to date incrementally (:class:`FrontierPlanner`).
    """

    def __init__(
        self, planner: FrontierPlanner | None = None, rule: SelectionRule = BEST_CLASSIC_RULE
    ) -> None:
        self.planner = planner if planner is not None else FrontierPlanner()
        self.rule = rule  # its candidate set is the options' targets, its order the ranked options'
        self._state: ExplorationState | None = None
        self._view: RobotView | None = None
        self._table: TargetTable | None = None
        self.members: list[Any] = []
        self._described: tuple[ExplorationState, int, np.ndarray] | None = None
        self._kinds: tuple[Targets, dict[Any, np.ndarray]] | None = None

    def view(self, state: ExplorationState) -> RobotView:
        """The robot's view of ``state``."""
        if state is not self._state or self._view is None:
            self._view = self.planner.prepare(state.view())
            self._state = state
        return self._view

    def targets(self, state: ExplorationState) -> Targets:
        """The frontier targets of ``state`` (from the rule's candidate set)."""
        return self.planner.targets(self.view(state), self.rule.candidates)

    def table(self, state: ExplorationState) -> TargetTable:
        """The candidates of ``state`` described (:func:`target_table`; once per moment and set
        of targets)."""
        view = self.view(state)
        targets = self.planner.targets(view, self.rule.candidates)
        table = self._table
        if table is None or table.targets is not targets or table.heading != state.heading:
            table = target_table(view, targets, self.planner.order(view, self.rule),
                                 self.planner.room(view, DOOR_WIDTH_M), int(state.heading))
            self._table = table
        return table

    def kind_mask(self, targets: Targets, key: Any, compute: Callable[[], np.ndarray]) -> np.ndarray:
        """``compute()``, a mask over ``targets`` (read-only), computed once per set of targets
        and ``key`` (every option of a kind, and every option asking twice in a step, shares it)."""
        cached = self._kinds
        if cached is None or cached[0] is not targets:
            cached = self._kinds = (targets, {})
        mask = cached[1].get(key)
        if mask is None:
            mask = cached[1][key] = compute()
        return mask

    def sectors(self, targets: Targets) -> np.ndarray:
        """``bool[4, k]``: :func:`in_direction` of ``targets`` for the four directions."""
        return self.kind_mask(targets, "sectors", lambda: in_directions(targets))

    def register(self, member: Any) -> int:
        """Add an option that describes itself with this planner's table (it has
        ``describe(table, state) -> row``); returns its row in :meth:`described`."""
        self.members.append(member)
        self._described = None
        return len(self.members) - 1

    def described(self, state: ExplorationState) -> np.ndarray:
        """``float64[members, d]``: every registered option's features in ``state``, computed
        once per state (the wrapper asks each option in turn, with the same state object)."""
        done = self._described
        reached = self.planner.reached_count
        if done is not None and done[0] is state and done[1] == reached:
            return done[2]
        table = self.table(state)
        rows = np.empty((len(self.members), table.context.shape[0]))
        count = len(table.targets)
        moves: list[int] = []
        for i, member in enumerate(self.members):
            rank = getattr(member, "rank", None)
            if isinstance(member, _DescribedMove):
                moves.append(i)
            elif rank is not None and not member.running(state):
                # a ranked option's target is the rank-th of the table's own order (the shared
                # rule's: what :meth:`PlannerOption.target_index` reads), without the lookups
                rows[i] = table.rows[table.order[rank - 1]] if count >= rank else table.context
            else:
                rows[i] = member.describe(table, state)
        if moves:  # the move options' rows at once (:meth:`TargetTable.move_rows`)
            members = [self.members[i] for i in moves]
            rows[moves] = table.move_rows(np.array([m.move.action for m in members]),
                                          np.array([m.move.running(state) for m in members]))
        self._described = (state, reached, rows)
        return rows


class PlannerOption:
    """One planner option: a rule for choosing a target among a kind of targets, and its route.

    Args:
        name: The option's name.
        shared: The environment's shared planner.
        rule: How the target is chosen and when its route ends early.
        kind: ``kind(shared, state, targets) -> bool[k]``: the targets of this option's kind
            (None: all).
        rank: Where ``kind`` keeps only the ``rank``-th best target by gain / distance (the
            ranked options), that rank: the target is then read off the ranking directly.

    Attributes:
        route: The route being followed (set by :meth:`begin`).
        plans: Routes planned so far.
        last_end: How the last route ended (``"reached"``, ``"seen"``, ``"blocked"``, or
            ``"no route"`` when ``begin`` found none), and its target.
    """

    def __init__(
        self,
        name: str,
        shared: SharedPlanner,
        rule: SelectionRule,
        kind: Callable[[SharedPlanner, ExplorationState, Targets], np.ndarray] | None = None,
        rank: int | None = None,
    ) -> None:
        self.name = name
        self.shared = shared
        self.rule = rule
        self.kind = kind if rank is None else _ranked(rank)
        self.rank = rank
        self.route: Route | None = None
        self.plans = 0
        self.last_end: tuple[str, tuple[int, int] | None] | None = None
        self.acted_at: tuple[int, int] | None = None
        self.slot = shared.register(self)
        self._index_of: tuple[ExplorationState, int, int | None] | None = None

    def _keep(self, state: ExplorationState, targets: Targets) -> np.ndarray | None:
        return None if self.kind is None else self.kind(self.shared, state, targets)

    def initiation(self, state: ExplorationState) -> bool:
        """``I_ω``: a target of this option's kind exists and is reachable (the target
        :meth:`target_index` names)."""
        return self.target_index(state) is not None

    def begin(self, state: ExplorationState) -> None:
        """Choose the target and plan the route to it (A* on the known map with clearance)."""
        view = self.shared.view(state)
        targets = self.shared.targets(state)
        self.route = self.shared.planner.choose(view, self.rule, self._keep(state, targets))
        self.plans += 1

    def policy(self, state: ExplorationState) -> int | None:
        """The route's next move from the robot's pose; ``None`` off the route or without one
        (the wrapper then names the option and the state)."""
        move = route_move(self.route, state.cell)
        if move is not None:
            self.acted_at = (int(state.episode), int(state.steps))
        return move

    def running(self, state: ExplorationState) -> bool:
        """Whether this option runs in ``state``: it acted from the state just before and its
        route has not ended (an interrupted option's route is stale: it did not act)."""
        return self.route is not None and self.acted_at == (int(state.episode), int(state.steps) - 1)

    def target_index(self, state: ExplorationState, table: TargetTable | None = None) -> int | None:
        """The candidate :meth:`begin` would head for in ``state`` (None: none of its kind),
        computed once per set of targets (``table``: the state's described candidates, the same
        targets; accepted for callers that have it)."""
        # the targets of a state change only where a target is reached (and never come back)
        reached = self.shared.planner.reached_count
        hit = self._index_of
        if hit is not None and hit[0] is state and hit[1] == reached:
            return hit[2]
        index = self._target_index(state, self.shared.targets(state))
        self._index_of = (state, reached, index)
        return index

    def _target_index(self, state: ExplorationState, targets: Targets) -> int | None:
        if not len(targets):
            return None
        planner, view = self.shared.planner, self.shared.view(state)
        if self.rank is not None:  # the ranking of ``_ranked``: the shared rule's
            if len(targets) < self.rank:
                return None
            return int(planner.order(view, self.shared.rule)[self.rank - 1])
        order = planner.order(view, self.rule)
        keep = self._keep(state, targets)
        if keep is None:
            return int(order[0])
        hits = np.flatnonzero(keep[order])
        return int(order[hits[0]]) if hits.size else None

    def features(self, state: ExplorationState) -> np.ndarray:
        """What this option knows about its next move (:data:`PLANNER_FEATURES`): its own
        route while it runs, else the target it would choose (its row of
        :meth:`SharedPlanner.described`)."""
        return self.shared.described(state)[self.slot]  # type: ignore[no-any-return]

    def describe(self, table: TargetTable, state: ExplorationState) -> np.ndarray:
        """:meth:`features` computed on ``state``'s described candidates."""
        if self.running(state):
            route = self.route
            assert route is not None
            route.sync(state.cell)
            return table.route_row(route, partial(self.shared.planner.remaining_gain, table.view))
        return table.row(self.target_index(state, table))

    def is_finished(self, state: ExplorationState) -> bool:
        """The natural end: target reached or seen, or no route (a reached target is remembered
        by the shared planner and not chosen again this episode)."""
        route = self.route
        if route is None:
            self.last_end = ("no route", None)
            return True
        view = self.shared.view(state)
        end = self.shared.planner.end_of(view, route, self.rule)
        if end == "reached":
            self.shared.planner.note_reached(view, route.target)
        if end is not None:
            self.route = None
            self.last_end = (end, route.target)
        return end is not None

    def option(self) -> Option:
        """This planner as an :class:`Option` (stateful: it plans in ``begin``)."""
        return Option(self.name, self.initiation, self.policy, self.is_finished, begin=self.begin,
                      features=self.features)


def described_moves(base: ExplorationEnv, shared: SharedPlanner) -> list[Option]:
    """The four move options (``straight``) describing themselves in a planner set's terms
    (:meth:`TargetTable.move_row`)."""
    options = []
    for action, option in enumerate(move_options(base, mode="straight")):
        member = _DescribedMove(MoveDescription(action, "straight"), shared)
        options.append(dataclasses.replace(option, policy=member.move.policy, features=member.features))
    return options


class _DescribedMove:
    """A move option of a planner set, described in the set's terms."""

    def __init__(self, move: MoveDescription, shared: SharedPlanner) -> None:
        self.move = move
        self.shared = shared
        self.slot = shared.register(self)

    def describe(self, table: TargetTable, state: ExplorationState) -> np.ndarray:
        return table.move_row(self.move.action, self.move.running(state))

    def features(self, state: ExplorationState) -> np.ndarray:
        return self.shared.described(state)[self.slot]  # type: ignore[no-any-return]


class PlannerOptionSet(OptionSet):
    """The options of a planner set, with the set's availability and features computed at once.

    The wrapper asks the set, not each option, at every step (:meth:`OptionSet.available_mask`,
    :meth:`OptionSet.features`): here the moment's targets are looked up once for every planner
    option, a ranked option (``target_k``) is available exactly where at least ``k`` targets
    exist (the test its initiation makes, without the calls), and the features are the rows of
    :meth:`SharedPlanner.described` (every registered option's description, computed once per
    state) read as one array. Each option's own ``initiation`` and ``features`` are unchanged and
    give the same values (``tests/options/library/test_planner_set.py`` compares them over whole
    episodes).

    Args:
        options: The set's options, the registered members of ``shared`` in their order (the
            factories of this module build them so); any other order is refused.
        shared: Their shared planner.

    Raises:
        ConfigError: ``options`` are not ``shared``'s members in order.
    """

    def __init__(self, options: list[Option], shared: SharedPlanner) -> None:
        super().__init__(options, feature_names=PLANNER_FEATURES)
        if len(options) != len(shared.members):
            raise ConfigError(f"a planner option set holds its shared planner's {len(shared.members)} "
                              f"registered options in order, got {len(options)} options")
        self.shared = shared
        self._ranks: list[int | None] = []
        self._planners: list[PlannerOption | None] = []
        self._moves: list[int] = []
        for option, member in zip(options, shared.members, strict=True):
            planner = member if isinstance(member, PlannerOption) else None
            owner = getattr(option.features, "__self__", None)
            if owner is not member:
                raise ConfigError(f"option {option.name!r} is not its shared planner's member "
                                  "in that place")
            if planner is None and not isinstance(member, _DescribedMove):
                raise ConfigError(f"option {option.name!r} is neither a planner nor a move option")
            self._planners.append(planner)
            self._ranks.append(None if planner is None else planner.rank)
            self._moves.append(member.move.action if isinstance(member, _DescribedMove) else -1)

    def available_mask(self, state: Any) -> np.ndarray:
        """``bool[n_options]``: each option's :meth:`Option.available`, the targets looked up once."""
        count = len(self.shared.targets(state))
        out = np.empty(len(self), dtype=bool)
        for w, planner in enumerate(self._planners):
            if planner is None:  # a straight move: free ahead (its initiation, and not blocked)
                out[w] = bool(state.action_mask[self._moves[w]])
            elif self._ranks[w] is not None:
                out[w] = count >= self._ranks[w]  # type: ignore[operator]
            else:
                out[w] = planner.target_index(state) is not None
        return out

    def features(self, state: Any, which: np.ndarray | None = None) -> np.ndarray:
        """``float32[n_options, d]``: :meth:`OptionSet.features`, read off the shared rows."""
        if which is not None and not np.any(which):
            return np.zeros((len(self), self.n_features), dtype=np.float32)
        out = self.shared.described(state).astype(np.float32)
        if not np.isfinite(out).all():
            return super().features(state, which)  # names the option and the bad value
        if which is not None:
            out[~np.asarray(which, dtype=bool)] = 0.0
        return out


def _in_room(shared: SharedPlanner, state: ExplorationState, targets: Targets) -> np.ndarray:
    view = shared.view(state)
    return shared.kind_mask(targets, "room",
                            lambda: in_room(targets, shared.planner.room(view, DOOR_WIDTH_M)))


def _in_sector(direction: int) -> Callable[[SharedPlanner, ExplorationState, Targets], np.ndarray]:
    def kind(shared: SharedPlanner, state: ExplorationState, targets: Targets) -> np.ndarray:
        return shared.sectors(targets)[direction]  # type: ignore[no-any-return]

    return kind


def _ranked(rank: int) -> Callable[[SharedPlanner, ExplorationState, Targets], np.ndarray]:
    def kind(shared: SharedPlanner, state: ExplorationState, targets: Targets) -> np.ndarray:
        def compute() -> np.ndarray:
            keep = np.zeros(len(targets), dtype=bool)
            if len(targets) >= rank:
                keep[shared.planner.order(shared.view(state), shared.rule)[rank - 1]] = True
            return keep

        return shared.kind_mask(targets, ("rank", rank), compute)

    return kind


def planner_options(
    env: gym.Env[Any, Any] | ExplorationEnv,
    *,
    switch_fraction: float | None = None,
    moves: bool = True,
    names: tuple[str, ...] | None = None,
    rule: SelectionRule | None = None,
) -> OptionSet:
    """The planner options of one exploration environment (see the module docstring).

    Args:
        env: An exploration environment, wrapped or not (each environment needs its own options:
            they keep their routes).
        switch_fraction: The early switch of every planner option: its route ends once the
            target's remaining gain is at most this fraction of its gain when chosen (default:
            that of :data:`oi.planning.targets.BEST_CLASSIC_RULE`, so that ``gain_rate`` is the
            ``frontier-gain`` explorer).
        moves: Append the paper's four move options (``up``, ``down``, ``left``, ``right``,
            ``straight`` mode), described in the planner options' terms (:func:`described_moves`).
        names: The planner options to build, in this order (default: all,
            :data:`PLANNER_OPTIONS`).
        rule: The rule of ``gain_rate`` (default :data:`oi.planning.targets.BEST_CLASSIC_RULE`,
            with ``switch_fraction`` when given): every planner option draws its targets from
            the rule's candidate set and shares its switch floor; the others differ from it in
            their utility or their kind of target.

    Raises:
        ConfigError: not an exploration environment, an unknown option name, or a bad
            ``switch_fraction``.
    """
    base, shared, rate = _planner_parts(env, switch_fraction, rule)
    chosen = PLANNER_OPTIONS if names is None else tuple(names)
    known = PLANNER_OPTIONS + RANKED_OPTIONS
    unknown = [n for n in chosen if n not in known]
    if unknown or not chosen:
        raise ConfigError(f"unknown planner option(s) {unknown}; expected some of {list(known)}")
    specs: dict[str, tuple[SelectionRule, Any]] = {
        "gain_rate": (rate, None),
        "nearest": (replace(rate, utility="nearest"), None),
        "largest": (replace(rate, utility="largest"), None),
        "finish_room": (rate, _in_room),
        "frontier_up": (rate, _in_sector(0)),
        "frontier_down": (rate, _in_sector(1)),
        "frontier_left": (rate, _in_sector(2)),
        "frontier_right": (rate, _in_sector(3)),
    }
    ranks = {name: k for k, name in enumerate(RANKED_OPTIONS, start=2)}
    options = [PlannerOption(n, shared, rate, rank=ranks[n]).option() if n in ranks
               else PlannerOption(n, shared, *specs[n]).option() for n in chosen]
    if moves:
        options.extend(described_moves(base, shared))
    return PlannerOptionSet(options, shared)


def target_options(
    env: gym.Env[Any, Any] | ExplorationEnv,
    *,
    k: int = 8,
    switch_fraction: float | None = None,
    moves: bool = True,
    ranking: str = "clusters",
) -> OptionSet:
    """The top-``k`` targets as options: ``target_1`` .. ``target_k``, option ``i`` heading for
    the i-th best target by gain / distance when it starts (the libraries ``targets-K``, ranking
    ``clusters``, and ``targets-nodes-K``, ranking ``nodes``).

    Option ``i`` may start where at least ``i`` targets exist; while it runs, it follows its own
    route (and describes it), whatever the ranking becomes. ``target_1`` always chosen and never
    interrupted is the ranking's classic explorer: ``frontier-gain`` (clusters) or
    ``frontier-gain-nodes`` (nodes: every lattice pose within 1 m of a frontier pixel a
    candidate, the 16-pixel switch floor).

    Args:
        env: An exploration environment, wrapped or not (one option set per environment).
        k: How many targets (at least 1).
        switch_fraction: The early switch (see :func:`planner_options`).
        moves: Append the four described move options (so that some option is available
            wherever the robot can move, also when no target is left).
        ranking: Whose candidates and order: a key of :data:`oi.planning.targets.RANKINGS`
            (``clusters``: :data:`~oi.planning.targets.CLUSTER_RULE`; ``nodes``:
            :data:`~oi.planning.targets.FRONTIER_NODES_RULE`).

    Raises:
        ConfigError: not an exploration environment, a bad ``k``, ``switch_fraction`` or
            ``ranking``.
    """
    if isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= MAX_TARGET_OPTIONS:
        raise ConfigError(f"k must be an integer in [1, {MAX_TARGET_OPTIONS}], got {k!r}")
    try:
        rule = ranking_rule(ranking)
    except ValueError as err:
        raise ConfigError(str(err)) from None
    base, shared, rate = _planner_parts(env, switch_fraction, rule)
    options = [PlannerOption(f"target_{i}", shared, rate, rank=i).option() for i in range(1, k + 1)]
    if moves:
        options.extend(described_moves(base, shared))
    return PlannerOptionSet(options, shared)


def _planner_parts(env: gym.Env[Any, Any] | ExplorationEnv, switch_fraction: float | None,
                   rule: SelectionRule | None = None) -> tuple[ExplorationEnv, SharedPlanner, SelectionRule]:
    """The environment, its shared planner and the gain / distance rule (``rule``, default
    :data:`BEST_CLASSIC_RULE`) with ``switch_fraction``."""
    base = env.unwrapped if isinstance(env, gym.Env) else env
    if not isinstance(base, ExplorationEnv):
        raise ConfigError(f"planner options need an ExplorationEnv, got {type(base).__name__}")
    base_rule = BEST_CLASSIC_RULE if rule is None else rule
    if switch_fraction is None:
        switch_fraction = base_rule.switch_fraction
    if not (isinstance(switch_fraction, (int, float)) and math.isfinite(switch_fraction)
            and 0 <= switch_fraction < 1):
        raise ConfigError(f"switch_fraction must be in [0, 1), got {switch_fraction!r}")
    rate = replace(base_rule, switch_fraction=switch_fraction)
    shared = SharedPlanner(base.frontier_planner, rate)  # the env's: its targets channel shows these
    return base, shared, rate
