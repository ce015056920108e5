"""Frontier detection and the pose lattice of a disk robot."""

from __future__ import annotations

import numpy as np

from oi.planning.frontier import frontier_cells
from oi.planning.lattice import pose_lattice, sweep_blocked


def test_frontier_cells_worked_example() -> None:
    # F free, U unknown, # obstacle
    rows = ["FFFU", "FF#U", "FFFF"]
    free = np.array([[ch == "F" for ch in r] for r in rows])
    unknown = np.array([[ch == "U" for ch in r] for r in rows])
    expected = np.array([[0, 0, 1, 0], [0, 0, 0, 0], [0, 0, 0, 1]], dtype=bool)
    np.testing.assert_array_equal(frontier_cells(free, unknown), expected)


def test_lattice_moves_check_the_swept_disk() -> None:
    blocked = np.zeros((40, 40), dtype=bool)
    blocked[0, :] = blocked[-1, :] = blocked[:, 0] = blocked[:, -1] = True
    blocked[10:30, 24] = True  # a thin wall between two lattice columns
    footprint = np.array([(dr, dc) for dr in range(-2, 3) for dc in range(-2, 3) if dr * dr + dc * dc <= 4])
    lattice = pose_lattice(blocked, footprint, anchor=(20, 20), step=7)
    assert lattice.origin == (6, 6)
    i, j = lattice.node_of((20, 20))
    assert lattice.cell_of((i, j)) == (20, 20)
    assert lattice.safe[i, j] and lattice.safe[i, j + 1]  # (20, 27): 3 px right of the wall
    assert not lattice.moves[3, i, j] and not lattice.moves[2, i, j + 1]  # sweep hits the wall
    assert lattice.moves[0, i, j] and lattice.moves[1, i - 1, j]  # vertical moves are free
    unsafe = sweep_blocked(blocked, footprint)
    assert unsafe[20, 22] and not unsafe[20, 21]
    # every allowed move keeps the disk off blocked pixels at every pixel of the segment
    for m, (dr, dc) in enumerate(((-1, 0), (1, 0), (0, -1), (0, 1))):
        for a, b in zip(*np.nonzero(lattice.moves[m]), strict=True):
            r, c = lattice.cell_of((int(a), int(b)))
            assert not any(unsafe[r + k * dr, c + k * dc] for k in range(8))
