"""The Four-Rooms layout (Sutton, Precup and Singh 1999) and the tables derived from it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from oi.planning.bfs import MOVES
from oi.planning.kernels import label_components

#: ``w`` is wall. 13x13, 104 free cells, four rooms joined by four one-cell hallways.
FOUR_ROOMS = """\
wwwwwwwwwwwww
w     w     w
w     w     w
w           w
w     w     w
w     w     w
ww wwww     w
w     www www
w     w     w
w     w     w
w           w
w     w     w
wwwwwwwwwwwww"""

#: The goal of the paper: the east hallway, row 7, column 9.
FOUR_ROOMS_GOAL = (7, 9)

ACTION_NAMES = ("up", "down", "left", "right")


@dataclass(frozen=True)
class GridLayout:
    """A 4-connected grid world: free cells are numbered ``0..n_cells-1`` in row-major order.

    Attributes:
        free: ``bool[H, W]``.
        goal: The goal cell index.
        cells: ``int64[n_cells, 2]`` (row, col) of each cell index.
        index: ``int64[H, W]`` cell index, ``-1`` on walls.
        hallways: Cell indices of the doorways (free, walls on two opposite sides, free on the
            other two), in row-major order.
        room: ``int64[n_cells]`` room label of each cell, ``-1`` on hallways.
        move: ``int64[n_cells, 4]`` cell reached by each deterministic move (itself at a wall).
        neighbours: ``int64[n_cells, 4]`` empty adjacent cells (first ``n_neighbours[c]`` valid).
        n_neighbours: ``int64[n_cells]``.
    """

    free: np.ndarray
    goal: int
    cells: np.ndarray = field(repr=False)
    index: np.ndarray = field(repr=False)
    hallways: tuple[int, ...]
    room: np.ndarray = field(repr=False)
    move: np.ndarray = field(repr=False)
    neighbours: np.ndarray = field(repr=False)
    n_neighbours: np.ndarray = field(repr=False)

    @property
    def n_cells(self) -> int:
        """Number of free cells."""
        return int(self.cells.shape[0])

    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape ``(H, W)``."""
        return (int(self.free.shape[0]), int(self.free.shape[1]))

    def rooms_of_hallway(self, hallway: int) -> tuple[int, ...]:
        """Labels of the rooms a hallway joins."""
        return tuple(sorted({int(self.room[n]) for n in self.neighbours[hallway][
            : self.n_neighbours[hallway]] if self.room[n] >= 0}))

    def hallways_of_room(self, room: int) -> tuple[int, ...]:
        """Hallway cells that open onto ``room``."""
        return tuple(h for h in self.hallways if room in self.rooms_of_hallway(h))

    @classmethod
    def from_text(cls, text: str, goal: tuple[int, int]) -> GridLayout:
        """Build a layout from text (``w`` wall, anything else free) and the goal ``(row, col)``."""
        rows = text.splitlines()
        free = np.array([[ch != "w" for ch in row] for row in rows], dtype=bool)
        h, w = free.shape
        index = np.full((h, w), -1, dtype=np.int64)
        cells = np.argwhere(free).astype(np.int64)
        index[cells[:, 0], cells[:, 1]] = np.arange(len(cells))
        if not free[goal]:
            raise ValueError(f"goal {goal} is a wall")
        n = len(cells)
        move = np.empty((n, 4), dtype=np.int64)
        neighbours = np.full((n, 4), -1, dtype=np.int64)
        n_neighbours = np.zeros(n, dtype=np.int64)
        for c, (r, col) in enumerate(cells):
            for a, (dr, dc) in enumerate(MOVES):
                nr, nc = r + dr, col + dc
                ok = 0 <= nr < h and 0 <= nc < w and free[nr, nc]
                move[c, a] = index[nr, nc] if ok else c
                if ok:
                    neighbours[c, n_neighbours[c]] = index[nr, nc]
                    n_neighbours[c] += 1
        hallways = []
        for c, (r, col) in enumerate(cells):
            up, down, left, right = (
                0 <= r + dr < h and 0 <= col + dc < w and free[r + dr, col + dc] for dr, dc in MOVES
            )
            if (up and down and not left and not right) or (left and right and not up and not down):
                hallways.append(c)
        rooms_free = free.copy()
        for c in hallways:
            rooms_free[tuple(cells[c])] = False
        labels, _ = label_components(rooms_free)
        room = labels[cells[:, 0], cells[:, 1]]
        return cls(free, int(index[goal]), cells, index, tuple(hallways), room, move, neighbours,
                   n_neighbours)


def four_rooms_layout() -> GridLayout:
    """The paper's layout with the east-hallway goal."""
    return GridLayout.from_text(FOUR_ROOMS, FOUR_ROOMS_GOAL)
