"""The compiled rollout takes the steps the classic explorer takes on the environment: the same
cost, and at the end the same known map, trail, pose, step count and reached targets; stops at
decisions and at a bound change nothing; the environment is not touched."""

from __future__ import annotations

import math
from dataclasses import replace
from itertools import pairwise
from typing import Any

import numpy as np
import pytest

from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.rollout import BOUND, DECISION, DONE, TERMINATED, TRUNCATED, RolloutStart
from oi.explorers.utility import RULES, UtilityExplorer
from oi.planning.targets import FrontierPlanner, Route, plan_route


def _episode(env: ExplorationEnv, rule: str, seed: int, decisions: int) -> tuple[list[int], list[int]]:
    """The classic rule's actions up to its ``decisions + 1``-th choice, and the steps (since the
    reset) at which it chose."""
    explorer = UtilityExplorer(env, RULES[rule])
    obs, info = env.reset(seed=seed)
    actions: list[int] = []
    at: list[int] = []
    while len(at) <= decisions:
        a = explorer(obs, info)
        if explorer.done:
            break
        if explorer.decisions != len(at):
            at.append(len(actions))
        obs, _, terminated, truncated, info = env.step(a)
        actions.append(a)
        if terminated or truncated:
            break
    return actions, at[:decisions]


def _replay(env: ExplorationEnv, rule: str, seed: int, actions: list[int]) -> UtilityExplorer:
    """The environment and a classic explorer at the moment after ``actions``."""
    explorer = UtilityExplorer(env, RULES[rule])
    obs, info = env.reset(seed=seed)
    for a in actions:
        explorer(obs, info)
        obs, _, _, _, info = env.step(a)
    return explorer


def _python_rest(env: ExplorationEnv, planner: FrontierPlanner, rule: str, route: Route) -> dict[str, Any]:
    """The classic explorer stepping the environment after ``route`` (restored afterwards)."""
    snapshot = env.snapshot()
    own = FrontierPlanner(**planner.settings())  # type: ignore[arg-type]
    view = own.prepare(env.option_state().view())
    for cell in planner.reached:
        own.note_reached(view, cell)
    follower = UtilityExplorer(env, RULES[rule], own)
    follower.follow(route)
    steps, status = 0, None
    while status is None:
        action = follower.act(None, {})
        if follower.done:
            status = DONE
            break
        _, _, terminated, truncated, _ = env.step(action)
        steps += 1
        status = TERMINATED if terminated else TRUNCATED if truncated else None
    out = {"status": status, "steps": steps, "known": env.known_map.copy(), "trail": env.trail.copy(),
           "cell": env.robot_cell, "heading": env.heading, "elapsed": env.elapsed_steps,
           "reached": own.reached}
    env.restore(snapshot)
    return out


def _state(env: ExplorationEnv) -> tuple[Any, ...]:
    return (env.known_map.tobytes(), env.trail.tobytes(), env.robot_cell, env.heading, env.elapsed_steps)


@pytest.mark.parametrize(("map_name", "rule", "seed", "config"), [
    ("studio", "frontier-gain", 0, {}),
    ("apartment", "frontier-gain-nodes", 1, {}),
    ("apartment", "frontier-gain-clusters", 2, {"laser_fov": 90.0, "laser_range": 3.0}),
    ("studio", "nearest-switch", 1, {"robot_radius": 0.3, "step_length": 0.7}),
    ("studio", "gain-minus-distance", 3, {"max_steps": 120}),
])
def test_the_rollout_takes_the_python_simulation_s_steps(map_name: str, rule: str, seed: int,
                                                         config: dict[str, Any]) -> None:
    env = ExplorationEnv(map_name=map_name, **config)
    actions, at = _episode(env, rule, seed, 5)
    for t in at[::2]:
        explorer = _replay(env, rule, seed, actions[:t])
        planner = explorer.planner
        view = planner.prepare(env.option_state().view())
        before = _state(env)
        start = RolloutStart(env, planner, RULES[rule], view)
        order = planner.order(view, RULES[rule])[:3].tolist()
        targets = planner.targets(view, RULES[rule].candidates)
        for i in order:
            route = plan_route(view, (int(targets.cells[i, 0]), int(targets.cells[i, 1])),
                               int(targets.gain_pixels[i]))
            assert route is not None
            want = _python_rest(env, planner, rule, replace(route))
            rollout = start.begin(route)
            result = rollout.run()
            assert (result.status, result.steps) == (want["status"], want["steps"])
            assert np.array_equal(rollout.known_map, want["known"])
            assert np.array_equal(rollout.trail_map, want["trail"])
            assert (rollout.robot_cell, rollout.heading, rollout.elapsed_steps) == (
                want["cell"], want["heading"], want["elapsed"])
            assert rollout.reached == want["reached"]
            assert _state(env) == before  # the environment was not stepped
            # the same, stopped at every decision and at a bound of 7 steps at a time
            again = start.begin(route)
            total, status = 0, BOUND
            while status in (BOUND, DECISION):
                part = again.run(bound=7, stop_at_decisions=True)
                assert part.steps <= 7
                status, total = part.status, total + part.steps
            assert (status, total) == (result.status, result.steps)
            assert np.array_equal(again.known_map, rollout.known_map)
            assert result.cost == (float(result.steps) if result.status == TERMINATED else math.inf)


def test_a_running_route_goes_on_from_its_next_move() -> None:
    env = ExplorationEnv(map_name="apartment")
    actions, at = _episode(env, "frontier-gain", 1, 7)
    checked = 0
    for t, t_next in pairwise(at):
        for extra in {1, (t_next - t) // 2}:
            explorer = _replay(env, "frontier-gain", 1, actions[:t + extra])
            running = explorer.route
            assert running is not None
            view = explorer.planner.prepare(env.option_state().view())
            if explorer.route_ended(view):
                continue
            copy = replace(running)
            want = _python_rest(env, explorer.planner, "frontier-gain", replace(running))
            result = RolloutStart(env, explorer.planner, RULES["frontier-gain"], view).simulate(running)
            assert (result.status, result.steps) == (want["status"], want["steps"])
            assert running == copy  # not changed
            checked += 1
    assert checked >= 3


def test_a_rollout_refuses_a_route_of_another_lattice() -> None:
    env = ExplorationEnv(map_name="studio")
    explorer = _replay(env, "frontier-gain", 0, [])
    planner = explorer.planner
    view = planner.prepare(env.option_state().view())
    start = RolloutStart(env, planner, RULES["frontier-gain"], view)
    route = Route(target=(0, 0), moves=[0], gain_pixels=1, start=view.cell, step=view.step + 1)
    with pytest.raises(ValueError, match="not one of this moment's lattice"):
        start.begin(route)


def test_without_a_route_the_rule_chooses_first() -> None:
    env = ExplorationEnv(map_name="studio")
    actions, at = _episode(env, "frontier-gain", 0, 3)
    explorer = _replay(env, "frontier-gain", 0, actions[:at[2]])
    view = explorer.planner.prepare(env.option_state().view())
    route = explorer.planner.choose(view, RULES["frontier-gain"])
    assert route is not None
    start = RolloutStart(env, explorer.planner, RULES["frontier-gain"], view)
    assert start.simulate(None) == start.simulate(route)
