"""The tour rules (oi.explorers.tour): collision-free, they reach the threshold, the tour is a
short open path, and on a corridor with a dead end behind the robot the tour does not backtrack
where gain / distance must."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.experiments.studies.explorers import NewAreaRecorder
from oi.explorers.episode import run_episode
from oi.explorers.registry import TOURS, make_explorer
from oi.explorers.tour import TourExplorer, node_components, open_tour, tours_after


@pytest.mark.parametrize("name", sorted(TOURS))
def test_every_tour_rule_reaches_the_threshold_without_colliding(name: str) -> None:
    for map_name, seed in (("apartment", 0), ("house-1000003", 1), ("house-1000006", 2)):
        env = ExplorationEnv(map_name=map_name, max_steps=10000)
        result = run_episode(env, make_explorer(name, env), seed=seed)
        assert result.success and result.coverage >= 0.95 and result.collisions == 0, (name, map_name)
        assert result.path_length == pytest.approx(result.steps * 0.5)


def test_open_tour_finds_the_shortest_path_on_a_line() -> None:
    # stops on a line at 1, -2, 6 (the robot at 0): nearest neighbour goes 1, -2, 6 (length
    # 1 + 3 + 8 = 12); the best open path is -2, 1, 6 (2 + 3 + 5 = 10), which 2-opt finds
    where = np.array([0, 1, -2, 6])
    d = np.abs(where[:, None] - where[None, :]).astype(np.int64)
    order, length = open_tour(d)
    assert length == 10
    assert where[order].tolist() == [-2, 1, 6]
    # a tour that must visit 6 first: 6, then 1, then -2 (6 + 5 + 3)
    assert open_tour(d, 3)[1] == 14
    assert tours_after(d).tolist() == [open_tour(d, i)[1] for i in range(1, 4)]


def test_node_components_groups_eight_neighbours() -> None:
    # nodes (lattice i, j): (0,0),(1,1) touch diagonally; (0,3) alone; (3,3),(3,4) together
    ij = np.array([[0, 0], [1, 1], [0, 3], [3, 3], [3, 4]])
    label = node_components(ij[:, 0] * 8 + 2, ij[:, 1] * 8 + 5, 2, 5, 8, 5, 6)
    assert label.tolist() == [0, 0, 1, 2, 2]


def test_weight_zero_is_gain_per_distance_over_nodes() -> None:
    # with no weight on the tour the best of each region by gain / distance is the best overall:
    # the trajectory of frontier-gain-nodes (unless a target below the switch floor is the best)
    env = ExplorationEnv(map_name="house-1000001", max_steps=10000)
    greedy = run_episode(env, make_explorer("frontier-gain-nodes", env), seed=0)
    zero = run_episode(env, TourExplorer(env, "components", weight=0.0), seed=0)
    assert zero.path_length == greedy.path_length


def _corridor_with_dead_end(tmp_path: Path) -> tuple[str, tuple[int, int]]:
    """A 1.25 m corridor, a 1.5 m dead end bending up at its left end, a 5.4 m x 6 m room at its right
    end; the robot 3 m from the left end (16 pixels per metre)."""
    r = 16
    length = 9
    grid = np.ones((int(9.5 * r) + 4, int(15 * r) + 4), dtype=bool)
    top = int(2.5 * r)
    grid[top: top + 20, 2: length * r] = False
    grid[top - 24: top, 2: 22] = False
    grid[2: top + 3 * r, length * r: 15 * r] = False  # up to the border: 5.4 m x 6 m
    path = tmp_path / "corridor.txt"
    path.write_text("\n".join("".join("#" if v else "." for v in row) for row in grid) + "\n")
    return str(path), (top + 10, 2 + 3 * r)


def test_the_tour_does_not_backtrack_where_gain_per_distance_must(tmp_path: Path) -> None:
    where, start = _corridor_with_dead_end(tmp_path)
    env = ExplorationEnv(map_name=where, max_steps=5000)
    found = {}
    for name in ("frontier-gain-nodes", "frontier-tour"):
        recorder = NewAreaRecorder(make_explorer(name, env))
        result = run_episode(env, recorder, options={"start": start}, seed=0)
        assert result.success and result.collisions == 0, name
        found[name] = (result.path_length, recorder.breakdown()["backtracks"])
    # gain / distance heads for the room first and comes back for the dead end (36 m measured);
    # the tour clears the dead end on the way (20.5 m)
    assert found["frontier-gain-nodes"][1] >= 1
    assert found["frontier-tour"][1] == 0
    assert found["frontier-tour"][0] < 0.7 * found["frontier-gain-nodes"][0]


def test_bad_settings_are_named() -> None:
    env = ExplorationEnv(map_name="studio")
    with pytest.raises(ConfigError, match="stop set 'rooms'"):
        TourExplorer(env, "rooms")
    with pytest.raises(ConfigError, match="tour weight"):
        TourExplorer(env, weight=-1.0)
