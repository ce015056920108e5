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
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.state import ExplorationState
from oi.errors import ConfigError
from oi.options.library.moves import move_options
from oi.options.option import Option, OptionSet
from oi.planning.targets import (
    BEST_CLASSIC_RULE,
    FrontierPlanner,
    Route,
    SelectionRule,
    Targets,
    in_direction,
    in_room,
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

#: Width of a doorway for ``finish_room``'s rooms, metres (doors are 0.7 to 1.2 m wide).
DOOR_WIDTH_M: float = 1.2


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

    def view(self, state: ExplorationState) -> RobotView:
        """The robot's view of ``state``."""
        if state is not self._state or self._view is None:
            self._view = self.planner.prepare(state.view())
            self._state = state
        return self._view

    def targets(self, state: ExplorationState) -> Targets:
        """The frontier targets of ``state`` (from the rule's candidate set)."""
        return self.planner.targets(self.view(state), self.rule.candidates)


class PlannerOption:
    """One planner option: a rule for choosing a target among a kind of targets, and its route.

    Args:
        name: The option's name.
        shared: The environment's shared planner.
        rule: How the target is chosen and when its route ends early.
        kind: ``kind(shared, state, targets) -> bool[k]``: the targets of this option's kind
            (None: all).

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
    ) -> None:
        self.name = name
        self.shared = shared
        self.rule = rule
        self.kind = kind
        self.route: Route | None = None
        self.plans = 0
        self.last_end: tuple[str, tuple[int, int] | None] | None = None

    def _keep(self, state: ExplorationState, targets: Targets) -> np.ndarray | None:
        return None if self.kind is None else self.kind(self.shared, state, targets)

    def initiation(self, state: ExplorationState) -> bool:
        """``I_ω``: a target of this option's kind exists and is reachable."""
        targets = self.shared.targets(state)
        keep = self._keep(state, targets)
        return bool(len(targets)) if keep is None else bool(keep.any())

    def begin(self, state: ExplorationState) -> None:
        """Choose the target and plan the route to it (A* on the known map with clearance)."""
        view = self.shared.view(state)
        targets = self.shared.targets(state)
        self.route = self.shared.planner.choose(view, self.rule, self._keep(state, targets))
        self.plans += 1

    def policy(self, state: ExplorationState) -> int | None:
        """The route's next move from the robot's pose; ``None`` off the route or without one
        (the wrapper then names the option and the state)."""
        route = self.route
        if route is None:
            return None
        route.sync(state.cell)
        if route.finished or state.cell != route.expected_cell:
            return None
        return route.next_move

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
        return Option(self.name, self.initiation, self.policy, self.is_finished, begin=self.begin)


def _in_room(shared: SharedPlanner, state: ExplorationState, targets: Targets) -> np.ndarray:
    view = shared.view(state)
    return in_room(targets, shared.planner.room(view, DOOR_WIDTH_M))


def _in_sector(direction: int) -> Callable[[SharedPlanner, ExplorationState, Targets], np.ndarray]:
    def kind(shared: SharedPlanner, state: ExplorationState, targets: Targets) -> np.ndarray:
        return in_direction(targets, direction)

    return kind


def _ranked(rank: int) -> Callable[[SharedPlanner, ExplorationState, Targets], np.ndarray]:
    def kind(shared: SharedPlanner, state: ExplorationState, targets: Targets) -> np.ndarray:
        keep = np.zeros(len(targets), dtype=bool)
        if len(targets) >= rank:
            keep[shared.planner.order(shared.view(state), shared.rule)[rank - 1]] = True
        return keep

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
            ``straight`` mode).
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
    base = env.unwrapped if isinstance(env, gym.Env) else env
    if not isinstance(base, ExplorationEnv):
        raise ConfigError(f"planner_options needs an ExplorationEnv, got {type(base).__name__}")
    base_rule = BEST_CLASSIC_RULE if rule is None else rule
    if switch_fraction is None:
        switch_fraction = base_rule.switch_fraction
    if not (isinstance(switch_fraction, (int, float)) and math.isfinite(switch_fraction)
            and 0 <= switch_fraction < 1):
        raise ConfigError(f"switch_fraction must be in [0, 1), got {switch_fraction!r}")
    chosen = PLANNER_OPTIONS if names is None else tuple(names)
    known = PLANNER_OPTIONS + RANKED_OPTIONS
    unknown = [n for n in chosen if n not in known]
    if unknown or not chosen:
        raise ConfigError(f"unknown planner option(s) {unknown}; expected some of {list(known)}")
    rate = replace(base_rule, switch_fraction=switch_fraction)
    shared = SharedPlanner(base.frontier_planner, rate)  # the env's: its targets channel shows these
    specs: dict[str, tuple[SelectionRule, Any]] = {
        "gain_rate": (rate, None),
        "nearest": (replace(rate, utility="nearest"), None),
        "largest": (replace(rate, utility="largest"), None),
        "finish_room": (rate, _in_room),
        "frontier_up": (rate, _in_sector(0)),
        "frontier_down": (rate, _in_sector(1)),
        "frontier_left": (rate, _in_sector(2)),
        "frontier_right": (rate, _in_sector(3)),
        **{name: (rate, _ranked(k)) for k, name in enumerate(RANKED_OPTIONS, start=2)},
    }
    options = [PlannerOption(n, shared, *specs[n]).option() for n in chosen]
    if moves:
        options.extend(move_options(base, mode="straight"))
    return OptionSet(options)
