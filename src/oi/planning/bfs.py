"""Breadth-first search on 4-connected occupancy grids."""

from __future__ import annotations

from collections import deque

import numpy as np

#: Moves in action order: up, down, left, right (row, column deltas).
MOVES: tuple[tuple[int, int], ...] = ((-1, 0), (1, 0), (0, -1), (0, 1))


def distance_field(free: np.ndarray, targets: list[tuple[int, int]]) -> np.ndarray:
    """Shortest 4-connected path length from every cell to the nearest target.

    Args:
        free: ``bool[H, W]``, true where a cell can be entered.
        targets: Cells ``(row, col)`` at distance 0; each must be free.

    Returns:
        ``int64[H, W]`` distances, ``-1`` where no target can be reached (walls included).
    """
    if free.ndim != 2:
        raise ValueError(f"free must be a 2-D grid, got shape {free.shape}")
    dist = np.full(free.shape, -1, dtype=np.int64)
    queue: deque[tuple[int, int]] = deque()
    for r, c in targets:
        if not free[r, c]:
            raise ValueError(f"target {(r, c)} is not a free cell")
        dist[r, c] = 0
        queue.append((r, c))
    h, w = free.shape
    while queue:
        r, c = queue.popleft()
        for dr, dc in MOVES:
            nr, nc = r + dr, c + dc
            if 0 <= nr < h and 0 <= nc < w and free[nr, nc] and dist[nr, nc] < 0:
                dist[nr, nc] = dist[r, c] + 1
                queue.append((nr, nc))
    return dist


def greedy_moves(dist: np.ndarray) -> np.ndarray:
    """For each cell, the first move (index into :data:`MOVES`) that decreases ``dist``.

    Ties are broken by move order. Cells at distance 0 or unreachable get ``-1``.
    """
    h, w = dist.shape
    moves = np.full((h, w), -1, dtype=np.int64)
    for r in range(h):
        for c in range(w):
            d = dist[r, c]
            if d <= 0:
                continue
            for m, (dr, dc) in enumerate(MOVES):
                nr, nc = r + dr, c + dc
                if 0 <= nr < h and 0 <= nc < w and dist[nr, nc] == d - 1:
                    moves[r, c] = m
                    break
    return moves


def move_distance_field(moves: np.ndarray, sources: list[tuple[int, int]]) -> np.ndarray:
    """Like :func:`distance_field`, on a graph given by which moves each cell allows.

    Args:
        moves: ``bool[4, H, W]``: ``moves[m, r, c]`` is true where move ``MOVES[m]`` may be taken
            from ``(r, c)`` (the target is then assumed to be in the grid).
        sources: Cells at distance 0.

    Returns:
        ``int64[H, W]`` number of moves from the nearest source, ``-1`` where none is reachable.
    """
    if moves.ndim != 3 or moves.shape[0] != len(MOVES):
        raise ValueError(f"moves must have shape (4, H, W), got {moves.shape}")
    dist = np.full(moves.shape[1:], -1, dtype=np.int64)
    queue: deque[tuple[int, int]] = deque()
    for r, c in sources:
        dist[r, c] = 0
        queue.append((r, c))
    allowed = moves.tolist()  # nested lists: much faster to index from Python than the array
    while queue:
        r, c = queue.popleft()
        d = dist[r, c] + 1
        for m, (dr, dc) in enumerate(MOVES):
            if allowed[m][r][c] and dist[r + dr, c + dc] < 0:
                dist[r + dr, c + dc] = d
                queue.append((r + dr, c + dc))
    return dist


def nearest_target(
    moves: np.ndarray, start: tuple[int, int], targets: np.ndarray
) -> tuple[tuple[int, int], int] | None:
    """The target cell nearest to ``start`` by moves, found by BFS that stops at the first one.

    Args:
        moves: ``bool[4, H, W]`` move permissions (see :func:`move_distance_field`).
        start: ``(row, col)`` to search from (itself a candidate at distance 0).
        targets: ``bool[H, W]``, true at target cells.

    Returns:
        ``((row, col), distance)``, ties broken by move order; ``None`` if no target is reachable.
    """
    if moves.ndim != 3 or moves.shape[0] != len(MOVES) or moves.shape[1:] != targets.shape:
        raise ValueError(f"moves {moves.shape} and targets {targets.shape} do not match")
    allowed = moves.tolist()
    is_target = targets.tolist()
    seen = {start: 0}
    queue: deque[tuple[int, int]] = deque([start])
    while queue:
        r, c = queue.popleft()
        d = seen[(r, c)]
        if is_target[r][c]:
            return (r, c), d
        for m, (dr, dc) in enumerate(MOVES):
            nxt = (r + dr, c + dc)
            if allowed[m][r][c] and nxt not in seen:
                seen[nxt] = d + 1
                queue.append(nxt)
    return None
