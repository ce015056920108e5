"""Collisions against the true map: the swept disk never crosses a one-pixel wall, the action mask
is the motion the robot actually makes, and a collision-free pose never overlaps an obstacle pixel.

The checks here recompute the geometry from the true map (distance from the robot's centre to the
nearest point of every obstacle pixel's square), not from the simulator's own precomputed maps.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.world import disk_offsets

MOVES = ((-1, 0), (1, 0), (0, -1), (0, 1))


def _write_grid(path: Path, occupied: np.ndarray) -> Path:
    path.write_text("\n".join("".join("#" if v else "." for v in row) for row in occupied) + "\n")
    return path


def _clearance(occupied: np.ndarray, row: int, col: int) -> float:
    """Distance from pixel centre ``(row, col)`` to the nearest point of any obstacle pixel."""
    rows, cols = np.nonzero(occupied)
    near_r = np.maximum(np.abs(rows - row) - 0.5, 0.0)
    near_c = np.maximum(np.abs(cols - col) - 0.5, 0.0)
    return float(np.sqrt(near_r**2 + near_c**2).min())


def _move_is_free(env: ExplorationEnv, action: int) -> bool:
    """The whole swept path of ``action`` keeps the disk off obstacle pixels of the true map."""
    occupied = np.pad(env.world.plan.occupied, env.step_pixels + 8, constant_values=True)
    pad = env.step_pixels + 8
    row, col = env.robot_cell
    dr, dc = MOVES[action]
    radius = env.config.radius_pixels
    return all(
        _clearance(occupied, row + pad + k * dr, col + pad + k * dc) >= radius
        for k in range(1, env.step_pixels + 1)
    )


def _random_walk(env: ExplorationEnv, start: tuple[int, int], side, steps: int, seed: int) -> int:
    """Random moves from ``start``; asserts the side never changes and the mask is the motion."""
    rng = np.random.default_rng(seed)
    _, info = env.reset(seed=seed, options={"start": start})
    assert side(*env.robot_cell)
    moved = 0
    for _ in range(steps):
        action = int(rng.integers(4))
        before = env.robot_cell
        allowed = bool(info["action_mask"][action])
        assert allowed == _move_is_free(env, action), (before, action)
        _, _, terminated, truncated, info = env.step(action)
        dr, dc = MOVES[action]
        if allowed:
            assert env.robot_cell == (before[0] + dr * env.step_pixels, before[1] + dc * env.step_pixels)
            moved += 1
        else:
            assert env.robot_cell == before and info["collided"]
        assert side(*env.robot_cell), f"crossed the wall at {before} -> {env.robot_cell}"
        if terminated or truncated:
            break
    return moved


def _straight_wall(tmp_path: Path) -> tuple[Path, int]:
    occupied = np.zeros((40, 60), dtype=bool)
    wall = 30
    occupied[:, wall] = True  # one pixel wide, floor to ceiling
    return _write_grid(tmp_path / "wall.txt", occupied), wall + 2  # + the 2-pixel border


def test_robot_never_crosses_a_one_pixel_straight_wall(tmp_path: Path) -> None:
    path, wall = _straight_wall(tmp_path)
    env = ExplorationEnv(map_name=str(path), laser_range=0.1, max_steps=10_000)  # short laser: no early end
    pose_free = env.world.pose_free
    m = env.world.margin
    # The pose just clear of the wall, one step from a pose just clear of its other side: a check
    # of the end pose alone would let this move through.
    rows = [r for r in range(pose_free.shape[0]) if pose_free[r, wall - 4 + m]]
    start = (rows[len(rows) // 2] - m, wall - 4)
    assert pose_free[start[0] + m, start[1] + 8 + m]  # the far side pose itself is free
    env.reset(seed=0, options={"start": start})
    assert not env.action_mask()[3]
    _, reward, _, _, info = env.step(3)
    assert info["collided"] and env.robot_cell == start and reward == env.config.collision_penalty
    moved = 0
    for k in range(4):
        left = (start[0], start[1] - k)
        right = (start[0], start[1] + 8 + k)
        moved += _random_walk(env, left, lambda r, c: c < wall, 150, seed=k)
        moved += _random_walk(env, right, lambda r, c: c > wall, 150, seed=10 + k)
    assert moved > 300


def test_robot_never_crosses_a_one_pixel_diagonal_wall(tmp_path: Path) -> None:
    n = 96
    rr, cc = np.mgrid[0:n, 0:n]
    occupied = (cc - rr) == 8  # an 8-connected staircase: wall pixels touch only at corners
    path = _write_grid(tmp_path / "diagonal.txt", occupied)
    # A 16-pixel step could clear the diagonal's 5.7-pixel band if only its end were checked.
    env = ExplorationEnv(map_name=str(path), step_length=1.0, laser_range=0.1, max_steps=10_000)
    assert env.step_pixels == 16
    pose_free = env.world.pose_free
    m = env.world.margin
    along = lambda r, c: c - r  # noqa: E731  (border shifts rows and columns alike)
    start = next(
        (r, c)
        for r in range(20, n)
        for c in range(n)
        if along(r, c) == 0 and pose_free[r + m, c + m] and pose_free[r + m, c + 16 + m]
    )
    env.reset(seed=0, options={"start": start})
    assert not env.action_mask()[3]
    _, _, _, _, info = env.step(3)
    assert info["collided"] and env.robot_cell == start
    far = (start[0], start[1] + 16)
    moved = 0
    for k in range(4):
        moved += _random_walk(env, start, lambda r, c: along(r, c) < 8, 150, seed=k)
        moved += _random_walk(env, far, lambda r, c: along(r, c) > 8, 150, seed=10 + k)
    assert moved > 200


def test_collision_free_poses_keep_the_whole_disk_off_obstacle_pixels(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    occupied = rng.random((40, 40)) < 0.03
    occupied[:, 20] = True
    occupied[18:23, 20] = False
    env = ExplorationEnv(map_name=str(_write_grid(tmp_path / "rocks.txt", occupied)))
    plan = np.pad(env.world.plan.occupied, 8, constant_values=True)
    m = env.world.margin
    radius = env.config.radius_pixels
    rows, cols = np.nonzero(env.world.pose_free)
    assert rows.size > 100
    for r, c in zip(rows.tolist(), cols.tolist(), strict=True):
        assert _clearance(plan, r - m + 8, c - m + 8) >= radius, (r - m, c - m)


def test_strict_disk_counts_every_pixel_the_disk_overlaps() -> None:
    offsets = {tuple(o) for o in disk_offsets(3.2).tolist()}
    # (3, 2): centre 3.6 px away, but its nearest point only 2.9 px: the disk overlaps it.
    assert (3, 2) in offsets and (2, 3) in offsets and (-3, -2) in offsets
    assert (3, 3) not in offsets and (4, 0) not in offsets  # nearest points 3.54 and 3.5 px away
    assert {tuple(o) for o in disk_offsets(0.4).tolist()} == {(0, 0)}
    assert len(disk_offsets(0.6)) == 5  # the centre and its 4 neighbours
    assert {tuple(o) for o in disk_offsets(0.5).tolist()} == {(0, 0)}  # 4 neighbours only touched


@pytest.mark.parametrize("resolution", [2.0, 3.0, 4.0, 4.9])
def test_a_robot_smaller_than_a_pixel_fits_at_coarse_resolutions(resolution: float) -> None:
    env = ExplorationEnv(map_name="studio", resolution=resolution)
    _, info = env.reset(seed=0)
    assert env.world.pose_free.sum() > 10
    assert info["coverage"] > 0 and info["action_mask"].any()
    _, _, _, _, info = env.step(int(np.flatnonzero(info["action_mask"])[0]))
    assert not info["collided"]
