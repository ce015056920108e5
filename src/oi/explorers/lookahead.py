"""A lookahead planner: the reference that estimates how much better target choices can still do.

At each decision (when its route ends) it takes the ``candidates`` (4) best targets by the
classic rule (gain / distance), and for each one simulates the rest of the episode on the
environment itself (:meth:`oi.envs.exploration.env.ExplorationEnv.snapshot` and ``restore``):
go to that target, then explore by the classic rule (gain / distance with the early switch)
until the coverage threshold is reached. It commits to the candidate whose simulated episode
was shortest (ties: the classic rule's order) and follows it until its natural end. The
environment is deterministic, so a simulation is exactly what would happen.

It is slow (each decision simulates up to ``candidates`` whole episodes; a simulation stops as
soon as it is longer than the best so far) and meant as a measurement, the policy
``lookahead`` of ``oi explore`` and ``oi bench explorers``, not as an explorer to deploy: a
learned meta-policy over planner options should get close to it at the cost of the classic rule.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.utility import UtilityExplorer
from oi.planning.targets import (
    BEST_CLASSIC_RULE,
    FrontierPlanner,
    Route,
    SelectionRule,
    plan_route,
)
from oi.planning.view import RobotView


class LookaheadExplorer(UtilityExplorer):
    """Chooses each target by simulating the best few candidates to the end of the episode.

    It is a :class:`UtilityExplorer` (the same routes, natural ends and reached targets) whose
    choice of target is made by simulation instead of by the rule alone.

    Args:
        env: The exploration environment (wrapped or not); it is stepped for the simulations
            and restored after each, so nothing of them is seen from outside.
        candidates: Targets simulated per decision (the best by ``rule``).
        rule: The rule that ranks the candidates and that each simulation follows afterwards.

    Attributes:
        done: True once no frontier target can be reached.
        decisions: Decisions taken this episode; ``simulated_steps``: steps simulated.
        choices: Per decision with more than one candidate this episode: ``(rank, saved)``, the
            rank of the chosen candidate (0: the rule's best) and the simulated steps it saves
            against the rule's best (0 when that one is kept).
    """

    def __init__(
        self,
        env: gym.Env[Any, Any] | ExplorationEnv,
        candidates: int = 4,
        rule: SelectionRule = BEST_CLASSIC_RULE,
    ) -> None:
        if candidates < 1:
            from oi.errors import ConfigError

            raise ConfigError(f"candidates must be >= 1, got {candidates}")
        super().__init__(env, rule)
        self.candidates = int(candidates)
        self.simulated_steps = 0
        self.choices: list[tuple[int, float]] = []

    def reset(self) -> None:
        """Forget the route and the counts (called on its own when a new episode starts)."""
        super().reset()
        self.simulated_steps = 0
        self.choices = []

    def choose(self, view: RobotView) -> Route | None:
        """The route to the candidate whose simulated rest of the episode is shortest."""
        targets = self.planner.targets(view, self.rule.candidates)
        if len(targets) == 0:
            return None
        self.decisions += 1
        order = self.planner.order(view, self.rule)
        picks = [(int(targets.cells[i, 0]), int(targets.cells[i, 1]), int(targets.gain_pixels[i]))
                 for i in order[: self.candidates].tolist()]
        if len(picks) == 1:
            return plan_route(view, picks[0][:2], picks[0][2])
        snapshot = self.env.snapshot()
        best, best_cost, rank, first_cost = picks[0], np.inf, 0, np.inf
        for k, pick in enumerate(picks):
            cost = self._simulate(view, pick, best_cost)
            self.env.restore(snapshot)
            if k == 0:
                first_cost = cost
            if cost < best_cost:
                best, best_cost, rank = pick, cost, k
        saved = float(first_cost - best_cost) if np.isfinite(first_cost) else 0.0
        self.choices.append((rank, saved))
        return plan_route(view, best[:2], best[2])

    def _simulate(self, view: RobotView, pick: tuple[int, int, int], bound: float) -> float:
        """Steps of the rest of the episode after choosing ``pick`` (inf past ``bound`` or when
        the episode ends without reaching the coverage threshold)."""
        route = plan_route(view, pick[:2], pick[2])
        if route is None:  # pragma: no cover - the targets are reachable by construction
            return np.inf
        planner = FrontierPlanner(**self.planner.settings())  # type: ignore[arg-type]
        start = planner.prepare(view)
        for cell in self.planner.reached:
            planner.note_reached(start, cell)
        follower = UtilityExplorer(self.env, self.rule, planner)
        follower.follow(route)
        steps = 0
        while steps < bound:
            action = follower.act(None, {})
            if follower.done:
                return np.inf
            _, _, terminated, truncated, _ = self.env.step(action)
            steps += 1
            self.simulated_steps += 1
            if terminated:
                return float(steps)
            if truncated:
                return np.inf
        return np.inf
