"""A teacher that answers at once (costs by rank), for tests of the imitation machinery."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from oi.explorers.teacher import TeacherLabel
from oi.planning.targets import FrontierPlanner, Route


class RankTeacher:
    """Starting the i-th best target costs ``10 + i`` steps, except that, where the robot's row is
    even, the second best costs 9 (so imitation has something to learn that the rule does not
    do); continuing a route costs 9.5."""

    def __init__(self, k: int) -> None:
        self.k = k
        self.calls = 0

    def label(self, env: Any, planner: FrontierPlanner, running: Route | None = None) -> TeacherLabel:
        self.calls += 1
        base = env.unwrapped if hasattr(env, "unwrapped") else env
        view = planner.prepare(base.option_state().view())
        n = min(self.k, len(planner.targets(view)))
        costs = np.full(self.k, np.inf)
        costs[:n] = 10.0 + np.arange(n)
        if n > 1 and (base.robot_cell[0] // base.step_pixels) % 2 == 0:
            costs[1] = 9.0
        return TeacherLabel(costs, np.ones(self.k, bool), 9.5 if running is not None else math.nan,
                            running is not None, (), 0, 1e-4)
