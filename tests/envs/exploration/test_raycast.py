"""The laser: beams stop at walls, never leak through thin (diagonal) walls, and the ray tree
sees exactly what casting every beam on its own sees."""

from __future__ import annotations

import math

import numpy as np
import pytest

from oi.envs.exploration.constants import FREE, OBSTACLE, UNKNOWN
from oi.envs.exploration.kernels import scan
from oi.envs.exploration.raycast import beam_angles, beam_cells, build_ray_tree


def _scan(occupied: np.ndarray, row: int, col: int, range_px: float, res: float = 1.0):
    tree = build_ray_tree(range_px, 360.0, res)
    known = np.full(occupied.shape, UNKNOWN, dtype=np.uint8)
    new = scan(occupied, known, row, col, tree.d_row, tree.d_col, tree.skip, 0, tree.d_row.size)
    return known, int(new)


def _reference_scan(occupied: np.ndarray, row: int, col: int, range_px: float, res: float):
    """Every beam on its own, stopping at its first obstacle."""
    known = np.full(occupied.shape, UNKNOWN, dtype=np.uint8)
    known[row, col] = FREE
    for angle in beam_angles(0, 360.0, res):
        for dr, dc in beam_cells(float(angle), range_px):
            if occupied[row + dr, col + dc]:
                known[row + dr, col + dc] = OBSTACLE
                break
            known[row + dr, col + dc] = FREE
    return known


def _walled(n: int) -> np.ndarray:
    occupied = np.zeros((n, n), dtype=bool)
    occupied[0, :] = occupied[-1, :] = occupied[:, 0] = occupied[:, -1] = True
    return occupied


@pytest.mark.parametrize("angle", [0.0, 1.0, 17.0, 44.999, 45.0, 90.0, 135.0, 200.5, 315.0, 359.0])
def test_beam_cells_are_4_connected_and_within_range(angle: float) -> None:
    cells = beam_cells(angle, 10.0)
    previous = (0, 0)
    for cell in cells:
        assert abs(cell[0] - previous[0]) + abs(cell[1] - previous[1]) == 1
        previous = cell
    # the last cell is entered within range: its centre is at most range + one cell diagonal away
    assert math.hypot(*cells[-1]) <= 10.0 + math.sqrt(2)
    assert math.hypot(*cells[-1]) >= 10.0 - math.sqrt(2)


def test_beam_directions_in_the_map_frame() -> None:
    assert beam_cells(0.0, 3.0) == [(0, 1), (0, 2), (0, 3)]  # right
    assert beam_cells(90.0, 3.0) == [(-1, 0), (-2, 0), (-3, 0)]  # up: decreasing row
    assert beam_cells(180.0, 2.0) == [(0, -1), (0, -2)]
    assert beam_cells(270.0, 2.0) == [(1, 0), (2, 0)]


def test_open_room_sees_a_disk_of_the_laser_range() -> None:
    occupied = _walled(41)
    known, new = _scan(occupied, 20, 20, 8.0)
    rows, cols = np.nonzero(known == FREE)
    dist = np.hypot(rows - 20, cols - 20)
    assert new == rows.size
    assert dist.max() <= 8.0 + math.sqrt(2)
    # every pixel well inside the range is seen
    rr, cc = np.mgrid[0:41, 0:41]
    assert (known[np.hypot(rr - 20, cc - 20) <= 7.0] == FREE).all()
    assert not (known == OBSTACLE).any()


def test_beams_stop_at_a_straight_wall() -> None:
    occupied = _walled(41)
    occupied[:, 23] = True  # wall three pixels right of the robot
    known, _ = _scan(occupied, 20, 20, 10.0)
    assert (known[:, 24:] == UNKNOWN).all()
    assert (known[17:24, 23] == OBSTACLE).all()
    assert (known[20, 21:23] == FREE).all()


@pytest.mark.parametrize("res", [1.0, 0.5, 0.25])
@pytest.mark.parametrize("sign", [1, -1])
@pytest.mark.parametrize("offset", [3, 4])
def test_no_leak_through_a_one_pixel_diagonal_wall(res: float, sign: int, offset: int) -> None:
    # With an odd offset the 45-degree beams pass exactly through the corners where two wall
    # pixels touch: the case a diagonal-stepping traversal leaks through.
    n = 61
    occupied = _walled(n)
    r0 = c0 = 30
    rr, cc = np.mgrid[0:n, 0:n]
    # an 8-connected staircase: pixels touch only at corners
    along = (cc - c0) - sign * (rr - r0)
    occupied[along == offset] = True
    known, _ = _scan(occupied, r0, c0, 25.0, res)
    assert (known[along > offset] == UNKNOWN).all()
    assert (known[along == offset] != FREE).all()
    assert (known[(along == offset) & (np.abs(rr - r0) < 5)] == OBSTACLE).all()


def test_ray_tree_matches_casting_every_beam_alone() -> None:
    rng = np.random.default_rng(0)
    occupied = rng.random((81, 81)) < 0.08
    occupied |= _walled(81)
    occupied[40, 40] = False
    for res in (1.0, 3.0):
        known, _ = _scan(occupied, 40, 40, 30.0, res)
        np.testing.assert_array_equal(known, _reference_scan(occupied, 40, 40, 30.0, res))


def test_narrow_field_of_view_follows_the_heading() -> None:
    tree = build_ray_tree(10.0, 90.0, 1.0)
    assert tree.n_beams == 91
    occupied = _walled(41)
    for heading, (dr, dc) in enumerate(((-1, 0), (1, 0), (0, -1), (0, 1))):
        known = np.full(occupied.shape, UNKNOWN, dtype=np.uint8)
        start, end = tree.bounds[heading]
        scan(occupied, known, 20, 20, tree.d_row, tree.d_col, tree.skip, start, end)
        assert known[20 + 5 * dr, 20 + 5 * dc] == FREE  # ahead is seen
        assert known[20 - 5 * dr, 20 - 5 * dc] == UNKNOWN  # behind is not
