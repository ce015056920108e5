"""Compiled transition kernels of the Four-Rooms worlds.

These are the *only* implementation of the dynamics: the Gymnasium environments call them with
uniform draws from ``self.np_random``, and the compiled experiment loops
(:mod:`oi.runners.compiled`) call them with draws from NumPy generators in the same order.
Randomness enters only through the uniform numbers passed in.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Slip models (names in :data:`SLIP_MODELS`).
SLIP_PAPER = 0
SLIP_MOVE_THEN_SLIP = 1
SLIP_MOVE_THEN_SLIP_IF_MOVED = 2
SLIP_MODELS = {"paper": SLIP_PAPER, "move_then_slip": SLIP_MOVE_THEN_SLIP,
               "move_then_slip_if_moved": SLIP_MOVE_THEN_SLIP_IF_MOVED}


@njit(cache=True, inline="always")
def random_empty_neighbour(
    cell: int, blocked_cell: int, neighbours: np.ndarray, n_neighbours: np.ndarray, u: float
) -> int:
    """A uniformly drawn empty cell adjacent to ``cell`` (``blocked_cell`` counts as a wall).

    Returns ``cell`` itself when it has no empty neighbour.
    """
    if blocked_cell < 0:  # nothing blocked: every listed neighbour is empty (the same pick)
        n = n_neighbours[cell]
        return neighbours[cell, min(int(u * n), n - 1)] if n > 0 else cell
    count = 0
    for k in range(n_neighbours[cell]):
        if neighbours[cell, k] != blocked_cell:
            count += 1
    if count == 0:
        return cell
    pick = min(int(u * count), count - 1)
    for k in range(n_neighbours[cell]):
        c = neighbours[cell, k]
        if c != blocked_cell:
            if pick == 0:
                return c
            pick -= 1
    return cell  # pragma: no cover - unreachable


@njit(cache=True, inline="always")
def transition(
    cell: int,
    action: int,
    slip_model: int,
    slip_prob: float,
    blocked_cell: int,
    move: np.ndarray,
    neighbours: np.ndarray,
    n_neighbours: np.ndarray,
    u_slip: float,
    u_pick: float,
) -> int:
    """Next cell after taking ``action`` in ``cell``.

    ``paper`` (Li et al. 2018, Sec. IV-A): with probability ``slip_prob`` the move fails and the agent
    goes to a uniformly drawn empty adjacent cell; otherwise it makes the move, and a move into a
    wall (or the blocked hallway) leaves it where it is. ``move_then_slip``: the move is made first
    (a wall stops it), then with probability ``slip_prob`` the agent slips from the new cell to a
    uniformly drawn empty cell adjacent to it. ``move_then_slip_if_moved``: as ``move_then_slip``,
    but a move into a wall (or the blocked hallway) leaves the agent where it is and never slips,
    as in Bacon et al.'s four-rooms code (``jeanharb/option_critic``, ``fourrooms/fourrooms.py``:
    the slip is drawn only after a move that happened). Both uniform numbers are always passed, so
    the caller's draws do not depend on the outcome.
    """
    target = move[cell, action]
    if target == blocked_cell:
        target = cell
    if slip_model == SLIP_PAPER:
        if u_slip < slip_prob:
            return random_empty_neighbour(cell, blocked_cell, neighbours, n_neighbours, u_pick)
        return target
    if slip_model == SLIP_MOVE_THEN_SLIP_IF_MOVED and target == cell:
        return cell
    if u_slip < slip_prob:
        return random_empty_neighbour(target, blocked_cell, neighbours, n_neighbours, u_pick)
    return target


@njit(cache=True)
def draw_block(n_blockable: int, max_duration: int, p_open: float, u_which: float, u_len: float,
               u_open: float) -> tuple[int, int]:
    """Draw the next block: ``(code, duration)``.

    ``code`` is 0 for "no hallway blocked" (with probability ``p_open``) or ``1 + i`` for blockable
    hallway ``i`` drawn uniformly; ``duration`` is uniform on ``{1, ..., max_duration}``.
    """
    duration = 1 + min(int(u_len * max_duration), max_duration - 1)
    if u_open < p_open:
        return 0, duration
    return 1 + min(int(u_which * n_blockable), n_blockable - 1), duration


@njit(cache=True)
def tick_block(block: int, block_left: int, n_blockable: int, max_block: int, p_open: float,
               u_which: float, u_len: float, u_open: float) -> tuple[int, int]:
    """Advance the block clock by one step: ``(block, steps left)``; when a block ends the next one
    is drawn with :func:`draw_block` from the three uniform numbers."""
    block_left -= 1
    if block_left > 0:
        return block, block_left
    return draw_block(n_blockable, max_block, p_open, u_which, u_len, u_open)


@njit(cache=True)
def draw_start(n_cells: int, goal: int, blocked_cell: int, u: float) -> int:
    """A start cell drawn uniformly from the free cells other than the goal and the blocked one."""
    excluded_blocked = blocked_cell >= 0 and blocked_cell != goal
    count = n_cells - 1 - (1 if excluded_blocked else 0)
    pick = min(int(u * count), count - 1)
    for c in range(n_cells):
        if c in (goal, blocked_cell):
            continue
        if pick == 0:
            return c
        pick -= 1
    return -1  # pragma: no cover - unreachable
