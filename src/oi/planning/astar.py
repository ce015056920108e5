"""A* search (Hart, Nilsson and Raphael 1968) on 4-connected grids.

The graph is given as move permissions ``bool[4, H, W]`` (``moves[m, r, c]``: move
:data:`oi.planning.bfs.MOVES` ``[m]`` may be taken from ``(r, c)``), so the same search serves a plain
occupancy grid (:func:`moves_on_grid`) and a robot's pose lattice, where a move between two cells
can be blocked even though both cells are free (:mod:`oi.planning.lattice`).
"""

from __future__ import annotations

import heapq
import itertools

import numpy as np

from oi.planning.bfs import MOVES


def moves_on_grid(free: np.ndarray) -> np.ndarray:
    """``bool[4, H, W]``: the moves between 4-neighbouring free cells of an occupancy grid."""
    if free.ndim != 2:
        raise ValueError(f"free must be a 2-D grid, got shape {free.shape}")
    moves = np.zeros((4, *free.shape), dtype=bool)
    moves[0, 1:, :] = free[1:, :] & free[:-1, :]
    moves[1, :-1, :] = free[:-1, :] & free[1:, :]
    moves[2, :, 1:] = free[:, 1:] & free[:, :-1]
    moves[3, :, :-1] = free[:, :-1] & free[:, 1:]
    return moves


def astar(moves: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> list[tuple[int, int]] | None:
    """A shortest 4-connected path from ``start`` to ``goal``.

    The heuristic is the Manhattan distance, admissible and consistent for unit moves, so the path
    is optimal. Ties are broken toward the cell found first, which keeps results deterministic.

    Args:
        moves: ``bool[4, H, W]`` move permissions.
        start: ``(row, col)`` of the start.
        goal: ``(row, col)`` of the goal.

    Returns:
        The cells from ``start`` to ``goal`` inclusive, or ``None`` if ``goal`` is unreachable.
    """
    if moves.ndim != 3 or moves.shape[0] != len(MOVES):
        raise ValueError(f"moves must have shape (4, H, W), got {moves.shape}")
    allowed = moves.tolist()
    gr, gc = goal
    best = {start: 0}
    parent: dict[tuple[int, int], tuple[int, int]] = {}
    counter = 0
    frontier: list[tuple[int, int, tuple[int, int]]] = [
        (abs(start[0] - gr) + abs(start[1] - gc), counter, start)
    ]
    closed: set[tuple[int, int]] = set()
    while frontier:
        _, _, cell = heapq.heappop(frontier)
        if cell == goal:
            path = [cell]
            while cell in parent:
                cell = parent[cell]
                path.append(cell)
            return path[::-1]
        if cell in closed:
            continue
        closed.add(cell)
        r, c = cell
        g = best[cell] + 1
        for m, (dr, dc) in enumerate(MOVES):
            if not allowed[m][r][c]:
                continue
            nxt = (r + dr, c + dc)
            if g < best.get(nxt, 1 << 62):
                best[nxt] = g
                parent[nxt] = cell
                counter += 1
                heapq.heappush(frontier, (g + abs(nxt[0] - gr) + abs(nxt[1] - gc), counter, nxt))
    return None


def path_to_actions(path: list[tuple[int, int]]) -> list[int]:
    """The move indices (into :data:`oi.planning.bfs.MOVES`) that follow a 4-connected path."""
    index = {move: m for m, move in enumerate(MOVES)}
    actions = []
    for (r0, c0), (r1, c1) in itertools.pairwise(path):
        step = (r1 - r0, c1 - c0)
        if step not in index:
            raise ValueError(f"path step {(r0, c0)} -> {(r1, c1)} is not a 4-connected move")
        actions.append(index[step])
    return actions
