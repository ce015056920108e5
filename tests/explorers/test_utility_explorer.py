"""The gain / distance explorer and the lookahead planner: they reach the threshold without
colliding, they are shorter than nearest frontier, and the lookahead never does worse."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from oi.envs.exploration import BUILTIN_MAPS
from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.explorers.episode import run_episode
from oi.explorers.frontier import FrontierExplorer
from oi.explorers.lookahead import LookaheadExplorer
from oi.explorers.registry import EXPLORERS, VARIANTS, make_explorer
from oi.explorers.utility import RULES, UtilityExplorer
from oi.planning.targets import BEST_CLASSIC_RULE


@pytest.mark.parametrize("map_name", BUILTIN_MAPS)
def test_frontier_gain_reaches_the_threshold_on_every_builtin_map(map_name: str) -> None:
    env = ExplorationEnv(map_name=map_name)
    result = run_episode(env, UtilityExplorer(env), seed=0)
    assert result.success and result.coverage >= 0.95 and result.collisions == 0
    assert result.path_length == pytest.approx(result.steps * 0.5)


def test_every_classic_rule_succeeds_and_gain_per_distance_beats_nearest_frontier() -> None:
    paths: dict[str, list[float]] = {name: [] for name in ["frontier-nearest", *RULES]}
    for house in (1000000, 1000001, 1000002, 1000003):
        env = ExplorationEnv(map_name=f"house-{house}", max_steps=10000)
        for name in paths:
            result = run_episode(env, make_explorer(name, env), seed=house % 7)
            assert result.success and result.collisions == 0, (name, house)
            paths[name].append(result.path_length)
    nearest = np.array(paths["frontier-nearest"])
    shorter = {name: float(np.mean(1 - np.array(p) / nearest)) for name, p in paths.items()}
    # measured on 20 houses x 3 starts: 47% (oi bench explorers); here a margin for 4 episodes
    assert shorter["frontier-gain"] > 0.3
    assert shorter["gain-per-distance"] > 0.2


def test_same_seed_same_episode_and_a_new_episode_resets_the_explorer() -> None:
    env = ExplorationEnv(map_name="house")
    explorer = UtilityExplorer(env)
    a = run_episode(env, explorer, seed=4)
    b = run_episode(env, explorer, seed=4)  # the same object: it notices the new episode
    assert a == b and explorer.decisions > 3


def test_a_narrow_laser_and_a_coarse_lattice_still_explore() -> None:
    for config in ({"laser_fov": 90.0, "laser_range": 3.0}, {"robot_radius": 0.3, "step_length": 0.7}):
        env = ExplorationEnv(map_name="apartment", **config)
        result = run_episode(env, UtilityExplorer(env), seed=1)
        assert result.success and result.collisions == 0, config


def test_the_explorer_is_done_when_no_target_is_left(tmp_path: Path) -> None:
    grid = np.zeros((30, 60), dtype=bool)  # two rooms joined by a slit the robot cannot pass
    grid[1:29, 1:59] = True
    grid[1:29, 40] = False
    grid[15, 40] = True
    path = tmp_path / "slit.txt"
    path.write_text("\n".join("".join("." if v else "#" for v in row) for row in grid) + "\n")
    env = ExplorationEnv(map_name=str(path), coverage_threshold=1.0, max_steps=500)
    explorer = UtilityExplorer(env)
    result = run_episode(env, explorer, seed=0)
    assert explorer.done and not result.success and result.steps < 500 and result.collisions == 0


def test_lookahead_is_never_longer_than_the_rule_it_simulates() -> None:
    seed = 1
    env = ExplorationEnv(map_name="apartment")
    classic = run_episode(env, UtilityExplorer(env, BEST_CLASSIC_RULE), seed=seed)
    lookahead = LookaheadExplorer(env)
    result = run_episode(env, lookahead, seed=seed)
    # its first decision simulates the classic choice followed by the classic rule, and each
    # later decision again includes continuing that way: the simulated cost never grows
    assert result.success and result.collisions == 0
    assert result.steps <= classic.steps
    assert lookahead.simulated_steps > result.steps and lookahead.decisions > 3


def test_registry_names_every_policy_and_refuses_others() -> None:
    env = ExplorationEnv(map_name="studio")
    assert isinstance(make_explorer("frontier-nearest", env), FrontierExplorer)
    frontier = make_explorer("frontier", env)
    assert isinstance(frontier, UtilityExplorer) and frontier.rule == BEST_CLASSIC_RULE
    for name in [*EXPLORERS, *VARIANTS]:
        assert run_episode(env, make_explorer(name, env, seed=1), seed=0).collisions == 0
    with pytest.raises(ConfigError, match="frontier-gain"):
        make_explorer("frontier-best", env)
    with pytest.raises(ConfigError, match="candidates"):
        LookaheadExplorer(env, candidates=0)


def test_the_lookahead_records_which_candidate_it_took_and_what_that_saved() -> None:
    from oi.experiments.studies.explorers import lookahead_choices

    env = ExplorationEnv(map_name="apartment")
    lookahead = LookaheadExplorer(env)
    run_episode(env, lookahead, seed=1)
    assert 0 < len(lookahead.choices) <= lookahead.decisions
    assert all(0 <= rank < 4 and saved >= 0 for rank, saved in lookahead.choices)
    assert all(saved == 0 for rank, saved in lookahead.choices if rank == 0)
    summary = lookahead_choices(lookahead.choices, 4)
    assert summary["decisions"] == len(lookahead.choices)
    assert abs(sum(summary["rank_share"]) - 1) < 1e-9
    assert lookahead_choices([(0, 0.0), (2, 6.0), (0, 0.0), (1, 2.0)], 4) == {
        "decisions": 4, "rank_share": [0.5, 0.25, 0.25, 0.0], "mean_saved_steps": 2.0,
        "mean_saved_steps_when_departing": 4.0}
    lookahead.reset()
    assert lookahead.choices == []


@pytest.mark.parametrize("map_name", BUILTIN_MAPS)
def test_the_frontier_nodes_explorer_reaches_the_threshold_on_every_builtin_map(map_name: str) -> None:
    from oi.explorers.utility import FRONTIER_NODES_RULE

    env = ExplorationEnv(map_name=map_name)
    explorer = make_explorer("frontier-gain-nodes", env)
    assert isinstance(explorer, UtilityExplorer) and explorer.rule == FRONTIER_NODES_RULE
    result = run_episode(env, explorer, seed=0)
    assert result.success and result.coverage >= 0.95 and result.collisions == 0
    again = run_episode(env, make_explorer("frontier-gain-nodes", env), seed=0)
    assert again == result  # same seed, same episode


def test_frontier_gain_is_the_best_classic_rule_under_its_own_name() -> None:
    from oi.explorers.registry import BEST_CLASSIC

    assert RULES["frontier-gain"] == BEST_CLASSIC_RULE == RULES[BEST_CLASSIC]
    env = ExplorationEnv(map_name="apartment")
    a = run_episode(env, make_explorer("frontier-gain", env), seed=3)
    b = run_episode(env, make_explorer(BEST_CLASSIC, env), seed=3)
    assert a == b


def test_the_lookahead_simulates_the_rule_it_is_given_on_its_candidate_set() -> None:
    from oi.explorers.utility import FRONTIER_NODES_RULE

    env = ExplorationEnv(map_name="studio")
    classic = run_episode(env, UtilityExplorer(env, FRONTIER_NODES_RULE), seed=1)
    lookahead = LookaheadExplorer(env, rule=FRONTIER_NODES_RULE)
    result = run_episode(env, lookahead, seed=1)
    assert result.success and result.collisions == 0 and result.steps <= classic.steps
    assert lookahead.decisions > 1 and lookahead.simulated_steps > result.steps
