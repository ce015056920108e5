"""The pose lattice of a disk robot that moves a fixed number of pixels up, down, left or right.

From a pose the robot can only reach poses offset by whole steps, so planning happens on that
lattice: node ``(i, j)`` is the pixel ``(origin_row + i * step, origin_col + j * step)``. A move
between two neighbouring nodes is allowed when the robot's disk, swept along the segment, touches
no blocked pixel; the permissions come as ``bool[4, h, w]`` for :func:`oi.planning.astar.astar`
and :func:`oi.planning.bfs.move_distance_field`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PoseLattice:
    """Lattice nodes and the moves between them.

    Attributes:
        origin: Pixel ``(row, col)`` of node ``(0, 0)``.
        step: Pixels per move.
        moves: ``bool[4, h, w]`` move permissions between nodes (up, down, left, right).
        safe: ``bool[h, w]``: the robot may stand on the node.
    """

    origin: tuple[int, int]
    step: int
    moves: np.ndarray
    safe: np.ndarray

    def node_of(self, cell: tuple[int, int]) -> tuple[int, int]:
        """Lattice node of pixel ``cell`` (which must lie on the lattice)."""
        dr, dc = cell[0] - self.origin[0], cell[1] - self.origin[1]
        if dr % self.step or dc % self.step:
            raise ValueError(f"pixel {cell} is not on the lattice {self.origin} + k * {self.step}")
        return dr // self.step, dc // self.step

    def cell_of(self, node: tuple[int, int]) -> tuple[int, int]:
        """Pixel of lattice node ``node``."""
        return self.origin[0] + node[0] * self.step, self.origin[1] + node[1] * self.step


def sweep_blocked(blocked: np.ndarray, footprint: np.ndarray) -> np.ndarray:
    """``bool[H, W]``: centres where a robot with pixel offsets ``footprint`` touches ``blocked``.

    Pixels off the grid count as blocked.
    """
    k = int(np.abs(footprint).max()) if footprint.size else 0
    padded = np.pad(blocked, k, constant_values=True)
    h, w = blocked.shape
    out = np.zeros_like(blocked)
    for dr, dc in footprint.tolist():
        out |= padded[k + dr : k + dr + h, k + dc : k + dc + w]
    return out


def pose_lattice(
    blocked: np.ndarray, footprint: np.ndarray, anchor: tuple[int, int], step: int
) -> PoseLattice:
    """The lattice through pixel ``anchor`` with its move permissions.

    Args:
        blocked: ``bool[H, W]`` pixels the robot must not touch.
        footprint: ``int64[n, 2]`` pixel offsets covered by the robot.
        anchor: A pixel on the lattice (the robot's pose).
        step: Pixels per move, ``>= 1``.
    """
    if step < 1:
        raise ValueError(f"step must be >= 1, got {step}")
    unsafe = sweep_blocked(blocked, footprint)
    h, w = unsafe.shape
    r0, c0 = anchor[0] % step, anchor[1] % step
    rows = np.arange(r0, h, step)
    cols = np.arange(c0, w, step)
    safe = ~unsafe[np.ix_(rows, cols)]
    # Unsafe pixels on the segment from a node to the node below / to the right (both ends in),
    # from running sums along the lattice's own columns and rows only.
    on_cols = unsafe[:, cols].astype(np.int32)
    on_rows = unsafe[rows, :].astype(np.int32)
    down_sum = np.vstack([np.zeros((1, len(cols)), np.int32), on_cols.cumsum(axis=0)])
    right_sum = np.hstack([np.zeros((len(rows), 1), np.int32), on_rows.cumsum(axis=1)])
    seg_down = down_sum[np.minimum(rows + step + 1, h)] - down_sum[rows]
    seg_right = right_sum[:, np.minimum(cols + step + 1, w)] - right_sum[:, cols]
    down = (seg_down == 0) & (rows + step < h)[:, None]
    right = (seg_right == 0) & (cols + step < w)[None, :]
    moves = np.zeros((4, len(rows), len(cols)), dtype=bool)
    moves[1] = down
    moves[0, 1:, :] = down[:-1, :]
    moves[3] = right
    moves[2, :, 1:] = right[:, :-1]
    return PoseLattice(origin=(int(r0), int(c0)), step=step, moves=moves, safe=safe)
