"""Planner options describe themselves: the target they would choose, or their own route while
they run; the top-K targets as options (``targets-K``)."""

from __future__ import annotations

import numpy as np
import pytest

import oi  # noqa: F401  (registers the environments)
from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.options import OptionsWrapper
from oi.options.library import resolve_options
from oi.options.library.planners import PlannerOption, target_options
from oi.options.library.target_features import PLANNER_FEATURES
from option_helpers import explorer_cells, first_option_cells

AT = {name: k for k, name in enumerate(PLANNER_FEATURES)}


def _planners(env: OptionsWrapper) -> dict[str, PlannerOption]:
    return {o.name: o.begin.__self__ for o in env.options if o.begin is not None}  # type: ignore[attr-defined]


def test_the_targets_library_builds_k_ranked_options_and_refuses_a_bad_k() -> None:
    env = ExplorationEnv(map_name="studio")
    options = resolve_options("targets-3")(env)
    assert options.names == ("target_1", "target_2", "target_3", "up", "down", "left", "right")
    assert options.feature_names == PLANNER_FEATURES
    assert len(resolve_options("targets-64")(env)) == 68
    for bad in ("targets-0", "targets-65", "targets-"):
        with pytest.raises(ConfigError, match="unknown options"):
            resolve_options(bad)
    with pytest.raises(ConfigError, match="k must be an integer in"):
        target_options(env, k=0)
    assert target_options(env, k=2, moves=False).names == ("target_1", "target_2")


def test_target_1_never_interrupted_is_the_frontier_gain_explorer() -> None:
    expected = explorer_cells(ExplorationEnv(map_name="apartment"), 0)
    env = OptionsWrapper(ExplorationEnv(map_name="apartment"), resolve_options("targets-4"))
    assert first_option_cells(env, 0) == expected


def _expected_row(planner: PlannerOption, state) -> tuple[int, dict[str, float]]:
    """The target ``planner.begin`` heads for and what its row should say, by hand."""
    view = planner.shared.view(state)
    targets = planner.shared.planner.targets(view)
    planner.begin(state)  # the option does not run: planning again is harmless
    assert planner.route is not None
    j = int(np.flatnonzero((targets.cells == np.array(planner.route.target)).all(axis=1))[0])
    utility = targets.gain / np.maximum(targets.distance, 1e-9)
    d_row, d_col = targets.cells[j] - np.array(view.cell)
    length = float(np.hypot(d_row, d_col))
    return j, {
        "planner": 1.0, "running": 0.0, "route_m": targets.distance[j], "gain_m2": targets.gain[j],
        "rank": float(np.argsort(-utility, kind="stable").tolist().index(j)),
        "utility_ratio": utility[j] / utility.max(),
        "bearing_sin": -d_row / length if length else 0.0, "bearing_cos": d_col / length if length else 0.0,
        "progress": 0.0, "gain_left": 1.0, "candidates": float(len(targets)),
        "total_gain_m2": float(targets.gain.sum()),
    }


def test_a_planner_option_that_does_not_run_describes_the_target_it_would_choose() -> None:
    env = OptionsWrapper(ExplorationEnv(map_name="villa"), resolve_options("planners"))
    planners = _planners(env)
    _, info = env.reset(seed=1)
    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(40):
        state = env.option_state
        features = info["option_features"]
        for w, option in enumerate(env.options):
            planner = planners.get(option.name)
            if planner is None or not info["option_available"][w] or w == env.running_option:
                continue
            _, expected = _expected_row(planner, state)
            for name, value in expected.items():
                assert features[w, AT[name]] == pytest.approx(value, rel=1e-5, abs=1e-6), (option.name, name)
            checked += 1
        choice = int(rng.choice(np.flatnonzero(info["option_available"])))
        _, _, terminated, _, info = env.step((choice, True))
        if terminated:
            break
    assert checked > 100


def test_a_running_target_option_describes_its_own_route_not_the_current_kth_target() -> None:
    env = OptionsWrapper(ExplorationEnv(map_name="villa"), target_options)
    planners = _planners(env)
    _, info = env.reset(seed=2)
    rng = np.random.default_rng(2)
    move_m = env.unwrapped.option_state().view().move_m
    own, elsewhere, routes = 0, 0, 0
    while routes < 6:
        ranked = [w for w in range(8) if info["option_available"][w]]
        w = int(rng.choice(ranked[1:] if len(ranked) > 1 else ranked))
        planner = planners[env.options.names[w]]
        _, _, terminated, truncated, info = env.step((w, True))
        route = planner.route
        routes += 1
        while not (terminated or truncated or info["option_finished"]):
            assert route is not None and planner.route is route
            row = info["option_features"][w]
            assert row[AT["running"]] == 1.0 and row[AT["planner"]] == 1.0
            assert row[AT["progress_m"]] == pytest.approx(route.taken * move_m)
            assert row[AT["route_m"]] == pytest.approx((len(route.moves) - route.taken) * move_m)
            assert row[AT["progress"]] == pytest.approx(route.taken / len(route.moves))
            assert 0 < row[AT["gain_left"]] <= 1.0 + 1e-6
            cell = env.unwrapped.robot_cell
            d_row, d_col = route.target[0] - cell[0], route.target[1] - cell[1]
            length = float(np.hypot(d_row, d_col))
            assert row[AT["bearing_cos"]] == pytest.approx(d_col / length, abs=1e-6)
            kth = planner.target_index(env.option_state)
            targets = planner.shared.targets(env.option_state)
            if kth is None or tuple(targets.cells[kth]) != route.target:
                elsewhere += 1  # the k-th candidate now is another target: the row is still its own
            own += 1
            _, _, terminated, truncated, info = env.step(w)
        if terminated or truncated:
            break
        assert info["option_features"][w, AT["running"]] == 0.0  # it ended
    assert own > 10 and elsewhere > 0


def test_describing_the_options_does_not_change_what_they_do() -> None:
    described = OptionsWrapper(ExplorationEnv(map_name="apartment"), target_options)
    silent = OptionsWrapper(ExplorationEnv(map_name="apartment"), target_options, features=False)
    _, a = described.reset(seed=3)
    _, b = silent.reset(seed=3)
    rng = np.random.default_rng(3)
    for _ in range(150):
        assert a["option_available"].tolist() == b["option_available"].tolist()
        assert described.unwrapped.robot_cell == silent.unwrapped.robot_cell
        start = described.running_option < 0 or rng.random() < 0.15
        w = int(rng.choice(np.flatnonzero(a["option_available"]))) if start else described.running_option
        _, _, term, trunc, a = described.step((w, start))
        _, _, _, _, b = silent.step((w, start))
        assert a["option_finished"] == b["option_finished"]
        if term or trunc:
            break
    assert "option_features" in a and "option_features" not in b


def test_move_options_of_a_planner_set_say_they_are_moves_and_where_they_go() -> None:
    env = OptionsWrapper(ExplorationEnv(map_name="studio"), resolve_options("targets-2"))
    _, info = env.reset(seed=0)
    free = [w for w in range(2, 6) if info["option_available"][w]]
    w = free[0]
    _, _, _, _, info = env.step((w, True))
    rows = info["option_features"]
    bearings = {2: (1.0, 0.0), 3: (-1.0, 0.0), 4: (0.0, -1.0), 5: (0.0, 1.0)}  # up, down, left, right
    for k in range(2, 6):
        if info["option_available"][k] or k == env.running_option:
            assert rows[k, AT["move"]] == 1.0 and rows[k, AT["planner"]] == 0.0
            assert (rows[k, AT["bearing_sin"]], rows[k, AT["bearing_cos"]]) == bearings[k]
            # the heading is the last move's (w): relative cos is the cos of the angle between them
            assert rows[k, AT["relative_cos"]] == pytest.approx(np.dot(bearings[k], bearings[w]))
            assert rows[k, AT["running"]] == float(k == env.running_option)
    assert env.running_option == w


def test_the_context_of_each_candidate_matches_a_hand_computation() -> None:
    env = OptionsWrapper(ExplorationEnv(map_name="villa"), target_options)
    planner = _planners(env)["target_1"]
    _, info = env.reset(seed=4)
    rng = np.random.default_rng(4)
    checked = 0
    for _ in range(60):
        state = env.option_state
        table = planner.shared.table(state)
        targets, view = table.targets, table.view
        k = len(targets)
        if k > 2:
            cells = targets.cells.astype(float)
            apart = np.hypot(*(cells[:, None, :] - cells[None, :, :]).transpose(2, 0, 1)) / view.resolution
            np.fill_diagonal(apart, np.inf)
            near = apart <= 3.0
            in_room = table.room.contains(targets.frontier)
            heading = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])[state.heading]
            rows = table.rows
            np.testing.assert_allclose(rows[:, AT["nearest_other_m"]], apart.min(axis=1), rtol=1e-9)
            np.testing.assert_array_equal(rows[:, AT["neighbours_3m"]], near.sum(axis=1))
            np.testing.assert_allclose(rows[:, AT["gain_near_m2"]], near @ targets.gain, rtol=1e-9)
            np.testing.assert_array_equal(rows[:, AT["same_room"]], in_room)
            np.testing.assert_array_equal(rows[:, AT["last_in_room"]], in_room & (in_room.sum() == 1))
            np.testing.assert_allclose(rows[:, AT["frontier_m"]], targets.cluster_size / view.resolution)
            bearing = rows[:, [AT["bearing_sin"], AT["bearing_cos"]]]
            np.testing.assert_allclose(rows[:, AT["relative_cos"]], bearing @ heading, atol=1e-12)
            np.testing.assert_allclose(np.hypot(*bearing.T), 1.0)
            checked += 1
        choice = int(rng.choice(np.flatnonzero(info["option_available"])))
        _, _, terminated, _, info = env.step((choice, True))
        if terminated:
            break
    assert checked > 20
