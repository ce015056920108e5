"""Exact answers on the blocked world: wait for a blocked hallway to open, or take the detour?

In ``oi/FourRoomsBlocked-v0`` a block lasts 1..``max_block`` steps and the agent sees which hallway
is blocked but not for how long. From a room next to the blocked hallway an agent can head for it
anyway (and wait there for it to open) or head for the room's other hallway and go round. Which is
shorter is a property of the world, not of any learner, and can be computed exactly:

1. The world with the block clock made visible is a finite MDP on ``(block, steps left, cell)``;
   value iteration gives its optimal action values ``Q*`` (expected steps to the goal).
2. An agent that sees only ``(cell, block)`` holds, at a random moment, the belief
   ``P(steps left = l | block) ∝ P(duration >= l) = (max_block + 1 - l) / max_block``
   (the residual life of a uniform duration). Acting greedily on ``Σ_l P(l) Q*(b, l, a, c)`` gives
   a policy of ``(cell, block)`` alone.
3. In the room's cells and for that block, that policy is replaced by the move toward the blocked
   hallway or toward the other one (the hallway options' own moves); both policies are evaluated
   exactly on the full chain, and the expected steps to the goal are averaged over the room's
   cells and the belief.

:func:`wait_or_detour` does this for every (block, room) pair where the choice exists.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from oi.envs.fourrooms.dynamics import SLIP_PAPER
from oi.envs.fourrooms.layout import GridLayout
from oi.options.library.hallways import hallway_name, hallway_policy_table
from oi.options.option import OptionTables
from oi.runners.compiled import FourRoomsArrays

#: Value iteration and policy evaluation stop when no value moves by more than this (steps).
TOLERANCE = 1e-9
MAX_ITERATIONS = 100_000


def cell_transitions(world: FourRoomsArrays) -> np.ndarray:
    """``P[b, a, c, c']``: the cell after action ``a`` in cell ``c`` with block code ``b`` (0: none
    blocked, ``1 + i``: ``world.blockable[i]``), for the world's slip model."""
    n = world.n_cells
    n_codes = 1 + world.blockable.shape[0]
    P = np.zeros((n_codes, 4, n, n))
    p = world.slip_prob
    for b in range(n_codes):
        blocked = int(world.blockable[b - 1]) if b > 0 else -1

        def slip_from(c: int, row: np.ndarray, weight: float, blocked: int = blocked) -> None:
            empty = [int(x) for x in world.neighbours[c, : world.n_neighbours[c]] if x != blocked]
            if not empty:
                row[c] += weight
                return
            for x in empty:
                row[x] += weight / len(empty)

        for c in range(n):
            for a in range(4):
                target = int(world.move[c, a])
                if target == blocked:
                    target = c
                row = P[b, a, c]
                row[target] += 1.0 - p
                slip_from(c if world.slip_model == SLIP_PAPER else target, row, p)
    return P


def block_belief(max_block: int) -> np.ndarray:
    """``P(steps left = l)`` for ``l = 1..max_block`` of a block seen at a random moment."""
    weights = np.arange(max_block, 0, -1, dtype=float)
    return weights / weights.sum()


def _fresh_block(world: FourRoomsArrays) -> np.ndarray:
    """``P(code)`` of a newly drawn block."""
    n_blockable = world.blockable.shape[0]
    probs = np.full(1 + n_blockable, (1.0 - world.p_open) / n_blockable)
    probs[0] = world.p_open
    return probs


def _next_values(V: np.ndarray, world: FourRoomsArrays) -> np.ndarray:
    """``V`` of the state after one clock tick, ``[codes, left, cells]``, goal valued 0."""
    fresh = np.tensordot(_fresh_block(world), V.mean(axis=1), axes=(0, 0))  # [cells]
    nxt = np.empty_like(V)
    nxt[:, 1:] = V[:, :-1]  # left l -> l - 1 (index l - 1 -> l - 2)
    nxt[:, 0] = fresh
    nxt[:, :, world.goal] = 0.0
    return nxt


def optimal_action_values(world: FourRoomsArrays, P: np.ndarray) -> np.ndarray:
    """``Q*[code, left - 1, action, cell]``: expected steps to the goal of the world with its block
    clock visible, acting optimally after this action."""
    codes, n = P.shape[0], world.n_cells
    flat = P.reshape(codes, 4 * n, n)
    V = np.zeros((codes, world.max_block, n))
    for _ in range(MAX_ITERATIONS):
        # [codes, 4n, n] @ [codes, n, left] -> [codes, left, action, cell]
        Q = 1.0 + (flat @ _next_values(V, world).transpose(0, 2, 1)).reshape(
            codes, 4, n, -1).transpose(0, 3, 1, 2)
        new = Q.min(axis=2)
        new[:, :, world.goal] = 0.0
        if np.max(np.abs(new - V)) < TOLERANCE:
            return Q
        V = new
    raise RuntimeError("value iteration did not converge")  # pragma: no cover


def evaluate(world: FourRoomsArrays, P: np.ndarray, policy: np.ndarray) -> np.ndarray:
    """``V[code, left - 1, cell]`` of a policy ``policy[code, cell]`` of what the agent sees."""
    cells = np.arange(world.n_cells)
    M = P[np.arange(P.shape[0])[:, None], policy, cells[None, :]]  # [codes, cells, cells]
    V = np.zeros((P.shape[0], world.max_block, world.n_cells))
    for _ in range(MAX_ITERATIONS):
        new = 1.0 + (M @ _next_values(V, world).transpose(0, 2, 1)).transpose(0, 2, 1)
        new[:, :, world.goal] = 0.0
        if np.max(np.abs(new - V)) < TOLERANCE:
            return new
        V = new
    raise RuntimeError("policy evaluation did not converge")  # pragma: no cover


@dataclass(frozen=True)
class HallwayChoice:
    """Wait for the blocked hallway or take the detour, from one room.

    Attributes:
        block: Block code (``1 + i`` for ``blockable[i]``).
        blocked: ``(row, col)`` of the blocked hallway.
        other: ``(row, col)`` of the room's other hallway.
        room_cells: Cell indices of the room.
        toward_blocked: Expected steps to the goal heading for the blocked hallway (mean over the
            room's cells and the belief about the block's remaining steps).
        detour: The same, heading for the other hallway.
        blocked_better: ``bool[room cells]``: where heading for the blocked hallway is shorter.
    """

    block: int
    blocked: tuple[int, int]
    other: tuple[int, int]
    room_cells: np.ndarray
    toward_blocked: float
    detour: float
    blocked_better: np.ndarray

    def learned_agreement(self, theta: np.ndarray, tables: OptionTables, layout: GridLayout
                          ) -> tuple[int, int]:
        """``(cells heading for the blocked hallway, cells agreeing with the exact answer)``
        under the greedy option of the preferences ``theta[state, option]``."""
        states = self.room_cells + layout.n_cells * self.block
        names = list(tables.names)
        blocked_option = names.index(hallway_name(layout, int(layout.index[self.blocked])))
        other_option = names.index(hallway_name(layout, int(layout.index[self.other])))
        prefers_blocked = theta[states, blocked_option] > theta[states, other_option]
        return int(prefers_blocked.sum()), int((prefers_blocked == self.blocked_better).sum())

    def as_dict(self) -> dict[str, object]:
        """JSON-ready summary."""
        return {"block": self.block, "blocked_hallway": list(self.blocked),
                "other_hallway": list(self.other), "room_cells": int(self.room_cells.size),
                "expected_steps_toward_blocked": round(self.toward_blocked, 3),
                "expected_steps_detour": round(self.detour, 3),
                "cells_where_waiting_is_shorter": int(self.blocked_better.sum())}


def wait_or_detour(world: FourRoomsArrays, layout: GridLayout) -> list[HallwayChoice]:
    """For each block and each room next to the blocked hallway whose other hallway is not the
    goal, the exact expected steps of waiting versus the detour (see the module docstring)."""
    P = cell_transitions(world)
    Q = optimal_action_values(world, P)
    belief = block_belief(world.max_block)
    base = np.einsum("l,blac->bac", belief, Q).argmin(axis=1)  # [codes, cells]
    choices = []
    for i, hallway in enumerate(int(h) for h in world.blockable):
        block = i + 1
        for room in layout.rooms_of_hallway(hallway):
            others = [h for h in layout.hallways_of_room(room) if h != hallway]
            if len(others) != 1 or others[0] == layout.goal:
                continue
            other = others[0]
            cells = np.flatnonzero(layout.room == room)
            values = []
            for target in (hallway, other):
                policy = base.copy()
                policy[block, cells] = hallway_policy_table(layout, target)[cells]
                V = evaluate(world, P, policy)
                values.append(belief @ V[block][:, cells])  # [room cells]
            choices.append(HallwayChoice(
                block, tuple(int(v) for v in layout.cells[hallway]),  # type: ignore[arg-type]
                tuple(int(v) for v in layout.cells[other]),  # type: ignore[arg-type]
                cells, float(values[0].mean()), float(values[1].mean()), values[0] < values[1]))
    return choices
