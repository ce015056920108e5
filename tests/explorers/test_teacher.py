"""The teacher: its costs are the simulated rests of the episode, the environment is left as it
was, and acting on its answers it is the lookahead planner (and never longer than the classic)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.explorers.episode import run_episode
from oi.explorers.lookahead import LookaheadExplorer
from oi.explorers.teacher import CONTINUATION_RULE, Teacher, TeacherExplorer, TeacherLabel
from oi.explorers.utility import UtilityExplorer
from oi.planning.targets import BEST_CLASSIC_RULE, plan_route


def _classic_rest(env: ExplorationEnv, planner, route, rule=CONTINUATION_RULE) -> int:
    """Steps to the threshold from now when ``route`` is followed, then the classic ``rule``."""
    snapshot = env.snapshot()
    follower = UtilityExplorer(env, rule)
    view = follower.planner.prepare(env.option_state().view())
    for cell in planner.reached:
        follower.planner.note_reached(view, cell)
    follower.follow(route)
    steps = 0
    while True:
        _, _, terminated, truncated, _ = env.step(follower.act(None, {}))
        steps += 1
        if terminated or truncated:
            break
    env.restore(snapshot)
    return steps if terminated else -1


def _advance(env: ExplorationEnv, explorer: UtilityExplorer, steps: int) -> None:
    obs, info = env.reset(seed=3)
    for _ in range(steps):
        obs, _, _, _, info = env.step(explorer(obs, info))


def test_the_continuation_is_the_best_classic_rule() -> None:
    assert CONTINUATION_RULE is BEST_CLASSIC_RULE


def test_costs_are_the_simulated_rests_and_the_environment_is_restored() -> None:
    env = ExplorationEnv(map_name="studio")
    explorer = UtilityExplorer(env)
    _advance(env, explorer, 5)
    before = env.snapshot()
    teacher = Teacher(3, slack=1000)
    label = teacher.label(env, explorer.planner, explorer.route)
    after = env.snapshot()
    for name, array in before.arrays.items():
        np.testing.assert_array_equal(array, after.arrays[name], err_msg=name)
    assert before.counters == after.counters and before.path == after.path
    view = explorer.planner.prepare(env.option_state().view())
    assert label.exact.all()
    for i, (row, col, gain) in enumerate(label.targets):
        assert label.costs[i] == _classic_rest(env, explorer.planner, plan_route(view, (row, col), gain))
    assert explorer.route is not None
    from dataclasses import replace
    assert label.continue_cost == _classic_rest(env, explorer.planner, replace(explorer.route))
    assert label.simulated_steps > 0 and label.seconds > 0


def test_a_simulation_past_the_bound_is_stopped_and_flagged() -> None:
    env = ExplorationEnv(map_name="studio")
    explorer = UtilityExplorer(env)
    _advance(env, explorer, 2)
    full = Teacher(4, slack=1000).label(env, explorer.planner)
    tight = Teacher(4, slack=0).label(env, explorer.planner)
    assert tight.simulated_steps <= full.simulated_steps
    np.testing.assert_array_equal(tight.costs[tight.exact], full.costs[tight.exact])
    # a stopped cost is a lower bound at the best so far
    assert (full.costs[~tight.exact] >= tight.costs[~tight.exact]).all()
    assert tight.choice == full.choice


def test_label_choice_and_switch() -> None:
    label = TeacherLabel(np.array([12.0, 10.0, 10.0, np.inf]), np.ones(4, bool), 13.0, True, (), 0, 0.0)
    assert label.best == 10.0 and label.choice == 1  # ties: the better-ranked
    assert label.switch(2.0) is True and label.switch(3.0) is False
    idle = TeacherLabel(np.array([5.0]), np.ones(1, bool), math.nan, False, (), 0, 0.0)
    assert idle.switch(0.0) is False
    none = TeacherLabel(np.full(2, np.inf), np.ones(2, bool), math.nan, False, (), 0, 0.0)
    assert none.choice is None and none.best == math.inf


def test_acting_on_its_answers_it_is_the_lookahead_and_never_longer_than_the_classic() -> None:
    env = ExplorationEnv(map_name="studio")
    classic = run_episode(env, UtilityExplorer(env), seed=1)
    lookahead = run_episode(env, LookaheadExplorer(env), seed=1)
    teacher = TeacherExplorer(env, Teacher(4, slack=0))
    mine = run_episode(env, teacher, seed=1)
    assert mine == lookahead
    assert mine.success and mine.steps <= classic.steps
    interrupting = TeacherExplorer(env, Teacher(4, slack=5), mid_route_rate=1.0)
    result = run_episode(env, interrupting, seed=1)
    assert result.success and result.steps <= classic.steps
    assert interrupting.labels > teacher.labels  # it also asked along its routes


@pytest.mark.parametrize("kwargs", [{"k": 0}, {"k": 2.5}, {"k": 2, "slack": -1}, {"k": 2, "slack": math.inf}])
def test_bad_settings_are_refused(kwargs: dict) -> None:
    with pytest.raises(ConfigError):
        Teacher(**kwargs)


def test_bad_mid_route_rate_is_refused() -> None:
    with pytest.raises(ConfigError, match="mid_route_rate"):
        TeacherExplorer(ExplorationEnv(map_name="studio"), mid_route_rate=1.5)


def test_remembered_moments_give_the_same_answers() -> None:
    env = ExplorationEnv(map_name="studio")
    remembering, plain = Teacher(4, slack=3), Teacher(4, slack=3, memo=False)
    explorer = TeacherExplorer(env, remembering)
    obs, info = env.reset(seed=2)
    compared = 0
    for _ in range(40):
        if explorer.route is not None:
            a = remembering.label(env, explorer.planner, explorer.route)
            b = plain.label(env, explorer.planner, explorer.route)
            both = a.exact & b.exact
            np.testing.assert_array_equal(a.costs[both], b.costs[both])
            # where only the remembered one is exact, it found the rest past the bound
            assert (a.costs[a.exact & ~b.exact] >= b.costs[a.exact & ~b.exact]).all()
            assert a.continue_cost == b.continue_cost and a.choice == b.choice
            compared += 1
        obs, _, terminated, truncated, info = env.step(explorer(obs, info))
        if terminated or truncated:
            break
    assert compared > 10
    assert remembering.memo_hits > 0 and remembering.simulated_steps < plain.simulated_steps


def test_the_compiled_teacher_gives_the_python_teachers_answers() -> None:
    """The compiled rollout (the default) against the step-by-step simulation on the environment,
    with and without the memo, at every moment of an episode with a running route."""
    env = ExplorationEnv(map_name="studio")
    teachers = {(c, m): Teacher(4, slack=3, memo=m, compiled=c) for c in (True, False) for m in (True, False)}
    explorer = TeacherExplorer(env, Teacher(4, slack=3))
    obs, info = env.reset(seed=3)
    compared = 0
    for _ in range(60):
        labels = {key: t.label(env, explorer.planner, explorer.route) for key, t in teachers.items()}
        for memo in (True, False):
            a, b = labels[(True, memo)], labels[(False, memo)]
            np.testing.assert_array_equal(a.costs, b.costs)
            np.testing.assert_array_equal(a.exact, b.exact)
            assert a.targets == b.targets and a.choice == b.choice
            np.testing.assert_array_equal(a.continue_cost, b.continue_cost)  # NaN == NaN here
            assert a.simulated_steps == b.simulated_steps
        compared += 1
        obs, _, terminated, truncated, info = env.step(explorer(obs, info))
        if terminated or truncated:
            break
    assert compared > 10
    assert teachers[(True, True)].memo_hits == teachers[(False, True)].memo_hits > 0


def test_under_the_nodes_rule_its_candidates_are_the_nodes_ranking_and_its_rests_follow_it() -> None:
    from dataclasses import replace

    from oi.planning.targets import FRONTIER_NODES_RULE

    env = ExplorationEnv(map_name="studio")
    explorer = UtilityExplorer(env, FRONTIER_NODES_RULE)
    _advance(env, explorer, 5)
    teacher = Teacher(3, slack=1000, rule=FRONTIER_NODES_RULE)
    label = teacher.label(env, explorer.planner, explorer.route)
    view = explorer.planner.prepare(env.option_state().view())
    targets = explorer.planner.targets(view, "frontier_nodes")
    order = explorer.planner.order(view, FRONTIER_NODES_RULE)[:3]
    assert label.targets == tuple((int(targets.cells[i, 0]), int(targets.cells[i, 1]),
                                   int(targets.gain_pixels[i])) for i in order.tolist())
    assert label.targets != Teacher(3, slack=1000).label(env, explorer.planner, explorer.route).targets

    for i, (row, col, gain) in enumerate(label.targets):
        assert label.costs[i] == _classic_rest(env, explorer.planner, plan_route(view, (row, col), gain),
                                              FRONTIER_NODES_RULE)
    assert explorer.route is not None
    assert label.continue_cost == _classic_rest(env, explorer.planner, replace(explorer.route),
                                                FRONTIER_NODES_RULE)
    acting = TeacherExplorer(env, teacher)
    assert acting.rule == FRONTIER_NODES_RULE
