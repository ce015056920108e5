"""Utility-based frontier exploration: targets scored by gain and distance (policy ``frontier-gain``).

Gonzalez-Banos and Latombe (2002) score candidate viewpoints by the area a scan from there would
reveal against the cost of getting there; this explorer does that on the frontier targets of
:func:`oi.planning.targets.frontier_targets`:

* *gain*: the unknown area an optimistic all-round scan of the laser's range would see from the
  target on the known map (unknown space treated as free, known obstacles block), computed with
  the laser's own ray tree (:func:`oi.planning.kernels.optimistic_gain`);
* *distance*: the length of a shortest route there on the known map with the robot's clearance;
* the target with the best *utility* (``gain / distance`` by default) is chosen, its route
  planned with A*, and followed until its natural end (:func:`oi.planning.targets.route_end`):
  the target is reached, or, with the *early switch*, its remaining gain has fallen to at most
  ``switch_fraction`` (0.5) of its gain when it was chosen; then the next target is chosen.

The per-step work is one optimistic scan from the current target (compiled, independent of the
map's size); the targets are recomputed only when a route ends. The same functions, with the same
rule, are the planner option ``gain_rate`` (:mod:`oi.options.library.planners`): always choosing
that option and never interrupting it gives this explorer's trajectory.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.episode import exploration_env
from oi.planning.targets import (
    BEST_CLASSIC_RULE,
    CLUSTER_RULE,
    FRONTIER_NODES_RULE,
    FrontierPlanner,
    Route,
    SelectionRule,
)
from oi.planning.view import RobotView

#: The classic rules measured by ``oi bench explorers`` (name -> rule). ``frontier-gain`` is
#: :data:`oi.planning.targets.BEST_CLASSIC_RULE`, one of the two ``frontier-gain-*`` rules.
RULES: dict[str, SelectionRule] = {
    "nearest-switch": SelectionRule(utility="nearest", switch_fraction=0.0),
    "gain-minus-distance": SelectionRule(utility="gain_minus_distance", cost_per_m=0.5, switch_fraction=None),
    "gain-per-distance": SelectionRule(utility="gain_per_distance", switch_fraction=None),
    "frontier-gain-clusters": CLUSTER_RULE,
    "frontier-gain-nodes": FRONTIER_NODES_RULE,
    "frontier-gain": BEST_CLASSIC_RULE,
}


class UtilityExplorer:
    """Frontier exploration that chooses targets by a utility of gain and distance.

    Args:
        env: The exploration environment it acts in (wrapped or not).
        rule: How targets are chosen and when a route ends early (default: gain / distance with
            the early switch at half the gain, the ``frontier-gain`` policy).
        planner: The target computation (a fresh :class:`FrontierPlanner` by default).

    Attributes:
        done: True once no frontier target can be reached (the episode has nothing left).
        route: The route being followed, if any.
        decisions: Targets chosen this episode.
    """

    def __init__(
        self,
        env: gym.Env[Any, Any] | ExplorationEnv,
        rule: SelectionRule | None = None,
        planner: FrontierPlanner | None = None,
    ) -> None:
        self.env = exploration_env(env, type(self).__name__)
        self.rule = rule if rule is not None else RULES["frontier-gain"]
        self.planner = planner if planner is not None else FrontierPlanner()
        self.done = False
        self.route: Route | None = None
        self.decisions = 0
        self._episode: int | None = None

    def reset(self) -> None:
        """Forget the route (called on its own when a new episode starts)."""
        self.done = False
        self.route = None
        self.decisions = 0
        self._episode = self.env.episode_index

    def act(self, observation: Any, info: dict[str, Any]) -> int:
        """The next move (0 up, 1 down, 2 left, 3 right) after ``observation`` and ``info``."""
        if self._episode != self.env.episode_index:
            self.reset()
        view = self.planner.prepare(self.env.option_state().view())
        if self.route is not None and self.route_ended(view):
            self.route = None
        if self.route is None:
            self.route = self.choose(view)
            if self.route is None:
                self.done = True
                free = np.flatnonzero(view.action_mask)
                return int(free[0]) if free.size else 0
        return self.route.next_move

    __call__ = act

    def follow(self, route: Route) -> None:
        """Follow ``route`` from now on (in the current episode), as if it had been chosen."""
        self._episode = self.env.episode_index
        self.done = False
        self.route = route
        self.decisions += 1

    def route_ended(self, view: RobotView) -> bool:
        """Whether the route has reached its natural end (a reached target is remembered)."""
        assert self.route is not None
        end = self.planner.end_of(view, self.route, self.rule)
        if end == "reached":
            self.planner.note_reached(view, self.route.target)
        return end is not None

    def choose(self, view: RobotView) -> Route | None:
        """The route to the best target now, or ``None`` when none is left."""
        route = self.planner.choose(view, self.rule)
        if route is not None:
            self.decisions += 1
        return route
