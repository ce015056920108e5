"""Existing methods as the options: each option follows one classic rule's current choice (the
library ``methods``).

The paper's options are existing methods, and the learner decides which to follow and when to
interrupt it. Option ``method_<name>`` (one per :data:`oi.explorers.methods.METHODS`: the
reference ``frontier-gain-nodes``' target, its second-ranked target, the tour's first stop, the
tour-weighted gain / distance, the nearest target, the largest gain, the cluster rule's target):

* ``initiation``: that method names a target now;
* ``begin``: the A* route to the method's target;
* ``policy``: the route's next move;
* ``is_finished``: the route's natural end under the reference's early switch
  (:data:`oi.explorers.methods.METHOD_RULE`: reached, or half its gain seen, or below 16 pixels).

``method_gain-nodes`` always chosen and never interrupted is ``frontier-gain-nodes``' trajectory.
Every option describes what its method's target is and what follows it
(:data:`METHOD_OPTION_FEATURES`: :data:`oi.explorers.methods.METHOD_FEATURES`, computed once per
step for all methods, then ``running``, ``progress_m`` and ``move``); the teacher's costs of
these options are :func:`oi.explorers.methods.method_costs`. With ``moves=True`` the four move
options (``straight``) follow, described by ``move`` = 1 and zeros.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import gymnasium as gym
import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.state import ExplorationState
from oi.errors import ConfigError
from oi.explorers.methods import METHOD_FEATURES, METHOD_RULE, METHODS, MethodMoment, method_moment
from oi.options.library.moves import move_options
from oi.options.library.planners import route_move
from oi.options.option import Option, OptionSet
from oi.planning.targets import FrontierPlanner, Route
from oi.planning.view import RobotView

#: The features of every option of the ``methods`` library, in order.
METHOD_OPTION_FEATURES: tuple[str, ...] = (*METHOD_FEATURES, "running", "progress_m", "move")


class SharedMethods:
    """The methods' targets and features of one environment, computed once per state."""

    def __init__(self, planner: FrontierPlanner) -> None:
        self.planner = planner
        self._at: tuple[ExplorationState, int, RobotView, MethodMoment] | None = None

    def moment(self, state: ExplorationState) -> tuple[RobotView, MethodMoment]:
        """The planner's view of ``state`` and every method's target and features there."""
        hit = self._at
        reached = self.planner.reached_count
        if hit is not None and hit[0] is state and hit[1] == reached:
            return hit[2], hit[3]
        view = self.planner.prepare(state.view())
        moment = method_moment(view, self.planner)
        self._at = (state, reached, view, moment)
        return view, moment


class MethodOption:
    """Option ``method_<name>``: head for method ``index``'s target (see the module docstring)."""

    def __init__(self, index: int, shared: SharedMethods) -> None:
        self.index = index
        self.name = f"method_{METHODS[index]}"
        self.shared = shared
        self.route: Route | None = None
        self.acted_at: tuple[int, int] | None = None

    def initiation(self, state: ExplorationState) -> bool:
        """The method names a target now."""
        return self.shared.moment(state)[1].targets[self.index] is not None

    def begin(self, state: ExplorationState) -> None:
        """Plan the route to the method's target."""
        view, moment = self.shared.moment(state)
        target = moment.targets[self.index]
        self.route = None if target is None else self.shared.planner.plan_route(view, target[:2], target[2])

    def policy(self, state: ExplorationState) -> int | None:
        """The route's next move (None off the route or without one)."""
        move = route_move(self.route, state.cell)
        if move is not None:
            self.acted_at = (int(state.episode), int(state.steps))
        return move

    def running(self, state: ExplorationState) -> bool:
        """It acted from the state just before and its route has not ended."""
        return self.route is not None and self.acted_at == (int(state.episode), int(state.steps) - 1)

    def is_finished(self, state: ExplorationState) -> bool:
        """The natural end under :data:`METHOD_RULE` (a reached target is remembered)."""
        route = self.route
        if route is None:
            return True
        planner = self.shared.planner
        view = planner.prepare(state.view())
        end = planner.end_of(view, route, METHOD_RULE)
        if end == "reached":
            planner.note_reached(view, route.target)
        if end is not None:
            self.route = None
        return end is not None

    def features(self, state: ExplorationState) -> np.ndarray:
        """:data:`METHOD_OPTION_FEATURES` of this option in ``state``."""
        row = np.zeros(len(METHOD_OPTION_FEATURES))
        view, moment = self.shared.moment(state)
        row[: len(METHOD_FEATURES)] = moment.features[self.index]
        if self.running(state):
            route = self.route
            assert route is not None
            row[len(METHOD_FEATURES)] = 1.0
            row[len(METHOD_FEATURES) + 1] = route.taken * route.step / view.resolution
        return row

    def option(self) -> Option:
        """This method as an :class:`Option`."""
        return Option(self.name, self.initiation, self.policy, self.is_finished, begin=self.begin,
                      features=self.features)


def _move_features(state: ExplorationState) -> np.ndarray:
    """A move option's :data:`METHOD_OPTION_FEATURES`: ``move`` 1, the rest 0."""
    row = np.zeros(len(METHOD_OPTION_FEATURES))
    row[-1] = 1.0
    return row


def method_options(env: gym.Env[Any, Any] | ExplorationEnv, *, moves: bool = True) -> OptionSet:
    """The ``methods`` options of one exploration environment (see the module docstring).

    Args:
        env: An exploration environment, wrapped or not (one option set per environment).
        moves: Append the four move options (``straight``), so that some option is available
            wherever the robot can move.

    Raises:
        ConfigError: not an exploration environment.
    """
    base = env.unwrapped if isinstance(env, gym.Env) else env
    if not isinstance(base, ExplorationEnv):
        raise ConfigError(f"method options need an ExplorationEnv, got {type(base).__name__}")
    shared = SharedMethods(base.frontier_planner)
    options = [MethodOption(i, shared).option() for i in range(len(METHODS))]
    if moves:
        for option in move_options(base, mode="straight"):
            options.append(dataclasses.replace(option, features=_move_features))
    return OptionSet(options, feature_names=METHOD_OPTION_FEATURES)
