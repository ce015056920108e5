"""The Four-Rooms worlds as the compiled training loops (:mod:`oi.agents.tabular.loops`) see them:
plain arrays, and reset and step kernels that draw from a NumPy generator in the order the
Gymnasium environments draw."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from oi.envs.fourrooms import FourRoomsBlockedEnv, FourRoomsEnv
from oi.envs.fourrooms import dynamics as dyn


class FourRoomsArrays(NamedTuple):
    """The arrays of a Four-Rooms world that the compiled loops need (passed into numba whole)."""

    move: np.ndarray
    neighbours: np.ndarray
    n_neighbours: np.ndarray
    goal: int
    n_cells: int
    slip_model: int
    slip_prob: float
    blockable: np.ndarray
    max_block: int
    p_open: float

    @classmethod
    def of(cls, env: FourRoomsEnv) -> FourRoomsArrays:
        """Read the world off a (unwrapped) Four-Rooms environment."""
        layout = env.layout
        blockable, max_block, p_open = np.zeros(0, dtype=np.int64), 1, 0.0
        if isinstance(env, FourRoomsBlockedEnv):
            blockable = np.array(env.blockable, dtype=np.int64)
            max_block, p_open = env.max_block, env.p_open
        return cls(layout.move, layout.neighbours, layout.n_neighbours, layout.goal,
                   layout.n_cells, env.slip_model, env.slip_prob, blockable, max_block, p_open)


def generators(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    """The world's and the agent's generators of one run, independent streams of ``seed``."""
    world_seq, agent_seq = np.random.SeedSequence(seed).spawn(2)
    return np.random.default_rng(world_seq), np.random.default_rng(agent_seq)


@njit(cache=True, inline="always")
def reset_world(rng: np.random.Generator, w: FourRoomsArrays, world: np.ndarray) -> int:
    """Reset the world state ``[cell, block, block_left]``; returns the observation.

    Draws as :meth:`oi.envs.fourrooms.FourRoomsBlockedEnv.reset`: three for the block (blocked
    world only), then one for the start cell.
    """
    if w.blockable.shape[0] > 0:
        u_which = rng.random()
        u_len = rng.random()
        u_open = rng.random()
        world[1], world[2] = dyn.draw_block(w.blockable.shape[0], w.max_block, w.p_open, u_which, u_len,
                                            u_open)
    blocked = w.blockable[world[1] - 1] if world[1] > 0 else -1
    world[0] = dyn.draw_start(w.n_cells, w.goal, blocked, rng.random())
    return world[0] + w.n_cells * world[1]


@njit(cache=True, inline="always")
def step_world(rng: np.random.Generator, w: FourRoomsArrays, action: int, world: np.ndarray) -> int:
    """Advance the world by one primitive action; returns the observation.

    Draws as :meth:`oi.envs.fourrooms.FourRoomsEnv.step`: two for the move, then three for the
    block clock (blocked world only).
    """
    blocked = w.blockable[world[1] - 1] if world[1] > 0 else -1
    u_slip = rng.random()
    u_pick = rng.random()
    world[0] = dyn.transition(world[0], action, w.slip_model, w.slip_prob, blocked, w.move,
                              w.neighbours, w.n_neighbours, u_slip, u_pick)
    if w.blockable.shape[0] > 0:
        u_which = rng.random()
        u_len = rng.random()
        u_open = rng.random()
        world[1], world[2] = dyn.tick_block(world[1], world[2], w.blockable.shape[0], w.max_block,
                                            w.p_open, u_which, u_len, u_open)
    return world[0] + w.n_cells * world[1]
