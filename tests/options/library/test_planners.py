"""Planner options: built with the public option API, each ends on its target without colliding,
and "always gain_rate, never interrupt" is exactly the frontier-gain explorer."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import oi  # noqa: F401  (registers the environments)
from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.explorers.utility import FRONTIER_NODES_RULE
from oi.options import OptionError, OptionSet, OptionsWrapper
from oi.options.library import resolve_options, targets_library
from oi.options.library.planners import (
    PLANNER_OPTIONS,
    RANKED_OPTIONS,
    PlannerOption,
    planner_options,
    target_options,
)
from oi.planning.targets import SelectionRule, in_direction
from option_helpers import explorer_cells, first_option_cells


@pytest.mark.parametrize(("map_name", "seed", "rule"), [
    ("apartment", 0, None), ("house-1000003", 1, None), ("villa", 2, None),
    ("house-1000003", 1, FRONTIER_NODES_RULE),  # the property holds for the other candidate set too
])
def test_always_gain_rate_never_interrupted_is_the_frontier_gain_explorer(
    map_name: str, seed: int, rule: SelectionRule | None
) -> None:
    expected = explorer_cells(ExplorationEnv(map_name=map_name), seed, rule)
    env = OptionsWrapper(ExplorationEnv(map_name=map_name), lambda e: planner_options(e, rule=rule))
    assert env.options.names[0] == "gain_rate"
    _, info = env.reset(seed=seed)
    cells = [env.unwrapped.robot_cell]
    starts = 0
    while info["option_available"][0]:
        _, _, terminated, truncated, info = env.step(0)  # continue it, or start it afresh when it ended
        starts += info["option_start"]
        cells.append(env.unwrapped.robot_cell)
        if terminated or truncated:
            break
    assert cells == expected
    assert starts > 5  # it did end and start again, many times


def _planners(env: OptionsWrapper) -> dict[str, PlannerOption]:
    return {o.name: o.begin.__self__ for o in env.options if o.begin is not None}  # type: ignore[attr-defined]


@pytest.mark.parametrize("house", [1000000, 1000005, 1000011])
def test_every_planner_option_ends_on_its_target_or_when_it_is_seen_without_colliding(house: int) -> None:
    env = OptionsWrapper(ExplorationEnv(map_name=f"house-{house}", max_steps=3000), planner_options)
    planners = _planners(env)
    assert tuple(planners) == PLANNER_OPTIONS
    rng = np.random.default_rng(house)
    _, info = env.reset(seed=0)
    ends: dict[str, list[str]] = {name: [] for name in PLANNER_OPTIONS}
    running = -1
    while True:
        if running < 0:
            choices = [w for w in range(len(PLANNER_OPTIONS)) if info["option_available"][w]]
            if not choices:
                break
            running = int(rng.choice(choices))
            name = PLANNER_OPTIONS[running]
        _, _, terminated, truncated, info = env.step(running)
        assert not info["collided"]
        if info["option_finished"]:
            end, target = planners[name].last_end  # type: ignore[misc]
            ends[name].append(end)
            if end == "reached":
                assert env.unwrapped.robot_cell == target
            running = -1
        if terminated or truncated:
            break
    assert terminated and info["collisions"] == 0
    for name, seen in ends.items():
        assert set(seen) <= {"reached", "seen"}, (name, seen)
    assert sum(len(v) for v in ends.values()) > 10
    assert all(len(ends[n]) > 0 for n in ("gain_rate", "nearest", "largest"))


SECTORS = ("frontier_up", "frontier_down", "frontier_left", "frontier_right")


def test_initiation_is_a_reachable_target_of_the_option_kind() -> None:
    env = OptionsWrapper(ExplorationEnv(map_name="villa"), planner_options)
    planners = _planners(env)
    _, info = env.reset(seed=3)
    rng = np.random.default_rng(3)
    for _ in range(60):
        state = env.option_state
        shared = planners["gain_rate"].shared
        targets = shared.targets(state)
        for direction, name in enumerate(SECTORS):
            assert planners[name].initiation(state) == bool(in_direction(targets, direction).any())
        assert planners["gain_rate"].initiation(state) == (len(targets) > 0)
        for name, planner in planners.items():
            if planner.initiation(state):
                planner.begin(state)
                assert planner.route is not None and planner.policy(state) in range(4)
                target = planner.route.target
                assert any(tuple(c) == target for c in targets.cells), name
                if name.startswith("frontier_"):
                    k = next(i for i, c in enumerate(targets.cells) if tuple(c) == target)
                    assert in_direction(targets, SECTORS.index(name))[k]
        choice = int(rng.choice(np.flatnonzero(info["option_available"])))
        _, _, terminated, _, info = env.step((choice, True))
        if terminated:
            break


def test_the_move_options_follow_and_something_is_always_available() -> None:
    env = OptionsWrapper(gym.make("oi/Exploration-v0", map_name="studio"), planner_options)
    assert env.options.names[-4:] == ("up", "down", "left", "right")
    assert len(OptionSet(list(planner_options(env.unwrapped, moves=False)))) == len(PLANNER_OPTIONS)
    _, info = env.reset(seed=0)
    assert info["option_available"][-4:].tolist() == info["action_mask"].tolist()


def test_a_planner_option_without_a_route_is_a_clear_error_or_a_natural_end() -> None:
    env = OptionsWrapper(ExplorationEnv(map_name="apartment"), planner_options)
    env.reset(seed=0)
    option = env.options[0]
    planner = _planners(env)["gain_rate"]
    assert planner.route is None
    assert option.is_finished(env.option_state)  # no route: its natural end
    with pytest.raises(OptionError, match=r"option 'gain_rate' has no action in state"):
        option.checked_action(env.option_state, 4)


def test_bad_settings_are_config_errors_naming_them() -> None:
    env = ExplorationEnv(map_name="studio")
    with pytest.raises(ConfigError, match="teleport"):
        planner_options(env, names=("gain_rate", "teleport"))
    with pytest.raises(ConfigError, match="switch_fraction"):
        planner_options(env, switch_fraction=1.5)
    with pytest.raises(ConfigError, match="ExplorationEnv"):
        planner_options(gym.make("CliffWalking-v1"))
    names = planner_options(env, names=("nearest", "largest"), moves=False).names
    assert names == ("nearest", "largest")


def test_the_library_name_builds_them() -> None:
    from oi.options.library import resolve_options

    options = resolve_options("planners")(ExplorationEnv(map_name="studio"))
    assert options.names[: len(PLANNER_OPTIONS)] == PLANNER_OPTIONS


def test_the_ranked_options_go_to_the_lookaheads_candidates_in_order() -> None:
    """``gain_rate_k`` plans to the k-th best target by gain / distance (the lookahead's k-th
    candidate); it can start only where there are at least k targets."""
    from oi.options.library import resolve_options
    from oi.planning.targets import BEST_CLASSIC_RULE, ranked_targets, utility

    env = OptionsWrapper(ExplorationEnv(map_name="villa"), resolve_options("planners-ranked"))
    assert env.options.names == ("gain_rate", *RANKED_OPTIONS, "up", "down", "left", "right")
    planners = _planners(env)
    _, info = env.reset(seed=1)
    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(80):
        state = env.option_state
        targets = planners["gain_rate"].shared.targets(state)
        order = ranked_targets(targets, utility(targets, BEST_CLASSIC_RULE.utility,
                                                BEST_CLASSIC_RULE.cost_per_m))
        for rank, name in enumerate(("gain_rate", *RANKED_OPTIONS), start=1):
            planner = planners[name]
            assert planner.initiation(state) == (len(targets) >= rank)
            if planner.initiation(state):
                planner.begin(state)
                assert planner.route is not None
                assert planner.route.target == tuple(targets.cells[order[rank - 1]])
                checked += 1
        choice = int(rng.choice(np.flatnonzero(info["option_available"])))
        _, _, terminated, _, info = env.step((choice, True))
        if terminated:
            break
    assert checked > 40


@pytest.mark.parametrize(("map_name", "seed"), [("apartment", 0), ("house-1000003", 1)])
def test_target_1_of_targets_nodes_never_interrupted_is_the_frontier_gain_nodes_explorer(
    map_name: str, seed: int
) -> None:
    expected = explorer_cells(ExplorationEnv(map_name=map_name), seed, FRONTIER_NODES_RULE)
    env = OptionsWrapper(ExplorationEnv(map_name=map_name), resolve_options("targets-nodes-4"))
    assert env.options.names[:4] == ("target_1", "target_2", "target_3", "target_4")
    cells = first_option_cells(env, seed)
    assert cells == expected
    # and it is not the cluster rule's path (the ranking changes what target_1 is)
    assert cells != explorer_cells(ExplorationEnv(map_name=map_name), seed)


def test_the_targets_nodes_library_ranks_by_the_nodes_rule_and_refuses_a_bad_ranking() -> None:
    env = ExplorationEnv(map_name="studio")
    assert resolve_options("targets-nodes-3")(env).names[:3] == ("target_1", "target_2", "target_3")
    for bad in ("targets-nodes-0", "targets-nodes-65", "targets-node-3", "targets-nodes-"):
        with pytest.raises(ConfigError, match="unknown options"):
            resolve_options(bad)
    with pytest.raises(ConfigError, match="unknown ranking 'rooms'"):
        target_options(env, k=2, ranking="rooms")
    assert targets_library(4) == "targets-4" and targets_library(4, "nodes") == "targets-nodes-4"
