"""The compiled rollout takes the steps the classic explorer takes on the environment: the same
cost, and at the end the same known map, trail, pose, step count and reached targets; stops at
decisions and at a bound change nothing; the environment is not touched."""

from __future__ import annotations

import hashlib
import math
from dataclasses import replace
from itertools import pairwise
from typing import Any

import numpy as np
import pytest

from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.rollout import BOUND, DECISION, DONE, TERMINATED, TRUNCATED, RolloutStart, rest_of_episode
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


def _env_key(env: ExplorationEnv, reached: frozenset[tuple[int, int]]) -> bytes:
    """The teacher's moment key (``oi.explorers.teacher.moment_key``), written out."""
    digest = hashlib.blake2b(digest_size=20)
    digest.update(np.ascontiguousarray(env.known_map).tobytes())
    digest.update(np.packbits(env.trail).tobytes())
    digest.update(np.array([*env.robot_cell, env.heading, *sorted(c for cell in reached for c in cell)],
                           dtype=np.int64).tobytes())
    return digest.digest()


class _Follower(UtilityExplorer):
    """The teacher's follower: the classic rule, looking each decision's moment up."""

    def __init__(self, env: ExplorationEnv, planner: FrontierPlanner, memo: dict[bytes, int]) -> None:
        super().__init__(env, RULES["frontier-gain"], planner)
        self.memo, self.steps, self.remaining = memo, 0, None
        self.visits: list[tuple[bytes, int]] = []

    def choose(self, view: Any) -> Any:
        key = _env_key(self.env, self.planner.reached)
        known = self.memo.get(key)
        if known is not None and self.env.elapsed_steps + known <= self.env.max_steps:
            self.remaining = known
            return None
        self.visits.append((key, self.steps))
        return super().choose(view)


def _teacher_rest(env: ExplorationEnv, planner: FrontierPlanner, route: Route, bound: float,
                  memo: dict[bytes, int]) -> tuple[float, bool, int]:
    """The teacher's simulation with its memo, on the environment (restored afterwards)."""
    snapshot = env.snapshot()
    own = FrontierPlanner(**planner.settings())  # type: ignore[arg-type]
    view = own.prepare(env.option_state().view())
    for cell in planner.reached:
        own.note_reached(view, cell)
    follower = _Follower(env, own, memo)
    follower.follow(route)
    steps = 0
    try:
        while steps < bound:
            follower.steps = steps
            action = follower.act(None, {})
            if follower.remaining is not None:
                cost = steps + follower.remaining
                for key, at in follower.visits:
                    memo[key] = cost - at
                return float(cost), True, steps
            if follower.done:
                return math.inf, True, steps
            _, _, terminated, truncated, _ = env.step(action)
            steps += 1
            if terminated:
                for key, at in follower.visits:
                    memo[key] = steps - at
                return float(steps), True, steps
            if truncated:
                return math.inf, True, steps
        return float(bound), False, steps
    finally:
        env.restore(snapshot)


def test_the_rest_of_an_episode_with_a_memo_is_the_teacher_s() -> None:
    env = ExplorationEnv(map_name="apartment")
    actions, at = _episode(env, "frontier-gain", 1, 6)
    memo_python: dict[bytes, int] = {}
    memo_rollout: dict[bytes, int] = {}
    hits = 0
    for t in at[1::2]:
        explorer = _replay(env, "frontier-gain", 1, actions[:t])
        planner = explorer.planner
        view = planner.prepare(env.option_state().view())
        start = RolloutStart(env, planner, RULES["frontier-gain"], view)
        targets = planner.targets(view)
        best = math.inf
        for i in planner.order(view, RULES["frontier-gain"])[:3].tolist():
            route = plan_route(view, (int(targets.cells[i, 0]), int(targets.cells[i, 1])),
                               int(targets.gain_pixels[i]))
            assert route is not None
            want = _teacher_rest(env, planner, replace(route), best + 5, memo_python)
            got = rest_of_episode(start, route, best + 5, memo_rollout)
            assert (got.cost, got.exact, got.steps) == want
            hits += got.remembered
            best = min(best, got.cost)
            # without the memo: the same cost where exact, more steps simulated
            plain = rest_of_episode(start, route, best + 5 if not got.exact else math.inf)
            if got.exact:
                assert plain.cost == got.cost and plain.steps >= got.steps
        # the same moments remembered with the same rests (the keys are the rollout's own)
        assert sorted(memo_rollout.values()) == sorted(memo_python.values())
    assert hits > 0


def test_a_rollout_s_moment_key_is_that_of_the_same_moment_taken_afresh() -> None:
    env = ExplorationEnv(map_name="studio")
    actions, at = _episode(env, "frontier-gain", 0, 3)
    explorer = _replay(env, "frontier-gain", 0, actions[:at[1]])
    view = explorer.planner.prepare(env.option_state().view())
    start = RolloutStart(env, explorer.planner, RULES["frontier-gain"], view)
    rollout = start.begin(None)
    assert rollout.moment_key() == start.begin(None).moment_key()
    first = rollout.moment_key()
    rollout.run(bound=5)
    assert rollout.moment_key() != first
    # the classic explorer takes the same 5 steps on the environment: a start taken there has
    # the key the rollout kept up to date
    snapshot = env.snapshot()
    follower = UtilityExplorer(env, RULES["frontier-gain"],
                               FrontierPlanner(**explorer.planner.settings()))  # type: ignore[arg-type]
    follower.planner.prepare(env.option_state().view())
    for cell in explorer.planner.reached:
        follower.planner.note_reached(view, cell)
    for _ in range(5):
        env.step(follower.act(None, {}))
    later = follower.planner.prepare(env.option_state().view())
    again = RolloutStart(env, follower.planner, RULES["frontier-gain"], later)
    assert again.begin(None).moment_key() == rollout.moment_key()
    env.restore(snapshot)
