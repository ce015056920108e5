"""``oi bench fourrooms --profile``: what one piece of a Four-Rooms step costs, each timed alone.

Compiled pieces (ns per call, timed inside one numba loop of ``n`` calls): a uniform draw from a
NumPy generator, the world's step (:func:`oi.agents.tabular.world.step_world`, two draws and the
transition), a Boltzmann distribution over 4 entries and a draw from it, a sigmoid. Python
pieces (µs per call): numba's dispatcher with a NamedTuple of 16 arrays against the same arrays as
a plain tuple (what the ``*_packed`` kernels take), and the Gymnasium environment's step through
``gym.make``'s wrappers (what an agent's step on the Gymnasium path adds to it is the rest of
``1 / gym steps/s``). The figures say where a step's time goes; they are CPU time of this
process, medians of ``repeats``.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit

from oi.agents.tabular import kernels as K
from oi.agents.tabular.world import FourRoomsArrays, generators, reset_world, step_world
from oi.learn.tabular import boltzmann, sample_categorical, sigmoid


@njit(cache=True)
def _draws(rng: np.random.Generator, n: int) -> float:
    total = 0.0
    for _ in range(n):
        total += rng.random()
    return total


@njit(cache=True)
def _world_steps(rng: np.random.Generator, w: FourRoomsArrays, n: int) -> int:
    world = np.zeros(3, dtype=np.int64)
    s = reset_world(rng, w, world)
    for i in range(n):
        s = step_world(rng, w, i & 3, world)
    return s


@njit(cache=True)
def _boltzmann_draws(table: np.ndarray, us: np.ndarray, n: int) -> int:
    mask = np.ones(table.shape[1], dtype=np.bool_)
    probs = np.zeros(table.shape[1])
    total = 0
    for i in range(n):
        boltzmann(table[i % table.shape[0]], mask, 1.0, probs)
        total += sample_categorical(probs, us[i % us.shape[0]])
    return total


@njit(cache=True)
def _sigmoids(xs: np.ndarray, n: int) -> float:
    total = 0.0
    for i in range(n):
        total += sigmoid(xs[i % xs.shape[0]])
    return total


@njit(cache=True)
def _dispatch(arrays: Any, work: Any) -> int:
    return 0


def _median_ns(call: Callable[[], object], n: int, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        call()
        times.append((time.process_time() - t0) / n * 1e9)
    return statistics.median(times)


def profile_pieces(problem: Any, n: int = 2_000_000, calls: int = 20_000,
                   repeats: int = 5) -> dict[str, float]:
    """Median cost of each piece: ``*_ns`` per compiled call over ``n`` calls, ``*_us`` per
    Python call over ``calls`` calls."""
    world = problem.world
    world_rng, _ = generators(0)
    table = np.random.default_rng(1).normal(size=(104, 4))
    us = np.random.default_rng(2).random(4096)
    xs = np.random.default_rng(3).normal(size=4096)
    _draws(world_rng, 10)
    _world_steps(world_rng, world, 10)
    _boltzmann_draws(table, us, 10)
    _sigmoids(xs, 10)
    out = {
        "draw_ns": _median_ns(lambda: _draws(world_rng, n), n, repeats),
        "world_step_ns": _median_ns(lambda: _world_steps(world_rng, world, n), n, repeats),
        "boltzmann4_and_draw_ns": _median_ns(lambda: _boltzmann_draws(table, us, n), n, repeats),
        "sigmoid_ns": _median_ns(lambda: _sigmoids(xs, n), n, repeats),
    }
    arrays = K.OIArrays(table, table.copy(), np.zeros(104), table.copy())
    work = K.new_work(4, 1001)
    plain = (tuple(arrays), tuple(work))
    _dispatch(arrays, work)
    _dispatch(*plain)

    def repeat(call: Callable[[], object]) -> Callable[[], None]:
        def run() -> None:
            for _ in range(calls):
                call()
        return run

    out["dispatch_namedtuples_us"] = _median_ns(repeat(lambda: _dispatch(arrays, work)), calls,
                                                repeats) / 1e3
    out["dispatch_plain_tuples_us"] = _median_ns(repeat(lambda: _dispatch(*plain)), calls,
                                                 repeats) / 1e3
    env = problem.make_env()
    env.reset(seed=0)
    actions = [int(a) for a in np.random.default_rng(4).integers(0, 4, size=calls)]

    def env_steps() -> None:
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()

    out["gym_env_step_us"] = _median_ns(env_steps, calls, repeats) / 1e3
    return {name: round(value, 3) for name, value in out.items() if math.isfinite(value)}
