"""A* on occupancy grids: optimal paths (against BFS), unreachable goals, path to actions."""

from __future__ import annotations

import numpy as np
import pytest

from oi.planning.astar import astar, moves_on_grid, path_to_actions
from oi.planning.bfs import MOVES, distance_field, move_distance_field, nearest_target

GRID = [
    ".....#....",
    ".###.#.##.",
    ".#...#..#.",
    ".#.###..#.",
    ".#.......#",
    "...#####..",
]


def _free(rows: list[str]) -> np.ndarray:
    return np.array([[ch == "." for ch in row] for row in rows])


def test_astar_path_is_optimal_and_valid() -> None:
    free = _free(GRID)
    moves = moves_on_grid(free)
    start, goal = (0, 0), (0, 9)
    path = astar(moves, start, goal)
    assert path is not None and path[0] == start and path[-1] == goal
    assert all(free[r, c] for r, c in path)
    assert len(path) - 1 == distance_field(free, [goal])[start]
    assert len(path) - 1 == 19  # by hand: down column 0, along row 4, up column 6, along row 0
    actions = path_to_actions(path)
    r, c = start
    for a in actions:
        r, c = r + MOVES[a][0], c + MOVES[a][1]
    assert (r, c) == goal


def test_astar_agrees_with_bfs_on_random_grids() -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        free = rng.random((15, 15)) > 0.3
        free[0, 0] = free[-1, -1] = True
        dist = distance_field(free, [(14, 14)])
        path = astar(moves_on_grid(free), (0, 0), (14, 14))
        if dist[0, 0] < 0:
            assert path is None
        else:
            assert path is not None and len(path) - 1 == dist[0, 0]


def test_unreachable_goal_and_bad_shapes() -> None:
    free = _free(["..#..", "..#.."])
    assert astar(moves_on_grid(free), (0, 0), (0, 4)) is None
    assert astar(moves_on_grid(free), (1, 1), (1, 1)) == [(1, 1)]
    with pytest.raises(ValueError, match="shape"):
        astar(np.zeros((3, 2, 2), bool), (0, 0), (1, 1))
    with pytest.raises(ValueError, match="not a 4-connected move"):
        path_to_actions([(0, 0), (1, 1)])


def test_move_distance_field_and_nearest_target() -> None:
    free = _free(GRID)
    moves = moves_on_grid(free)
    np.testing.assert_array_equal(move_distance_field(moves, [(0, 0)]), distance_field(free, [(0, 0)]))
    targets = np.zeros_like(free)
    targets[2, 3] = targets[0, 9] = True
    assert nearest_target(moves, (0, 0), targets) == ((2, 3), 7)
    assert nearest_target(moves, (0, 0), np.zeros_like(free)) is None
