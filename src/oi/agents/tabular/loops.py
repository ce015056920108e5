"""Compiled training loops of the tabular methods on the Four-Rooms worlds, one per method.

Each loop is the control flow of :func:`oi.runners.sequential.train` (reset, act, step, observe)
with the world's kernels (:mod:`oi.agents.tabular.world`) and the agent's kernels
(:mod:`oi.agents.tabular.kernels`, :mod:`.oc_kernels`, :mod:`.ac_kernels`) called inside numba:
no dynamics or update is written twice. A method's :attr:`oi.agents.registry.Method.compiled_loop`
is one of the ``*_loop`` functions here (or a user's function of the same signature,
:data:`CompiledLoop`); :func:`oi.runners.compiled.train_fast` calls it.

Randomness comes from two NumPy generators, one for the world and one for the agent, drawn in
exactly the order the Gymnasium environment draws from ``env.np_random`` and the agent from its
``rng``. So a compiled loop and the plain Gymnasium path, given generators in the same state,
produce the same trajectories and the same learned tables, bit for bit
(``tests/runners/test_compiled.py``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit

from oi.agents.tabular import ac_kernels as AK
from oi.agents.tabular import divergence as D
from oi.agents.tabular import kernels as K
from oi.agents.tabular import oc_kernels as OK
from oi.agents.tabular.actor_critic import ac_parameters
from oi.agents.tabular.agents import oi_parameters
from oi.agents.tabular.option_critic import oc_parameters
from oi.agents.tabular.world import FourRoomsArrays, reset_world, step_world
from oi.options.option import OptionTables

#: A method's compiled loop: ``(config, world, n_states, tables, n_episodes, max_steps,
#: world_rng, agent_rng, stats) -> (diverged, arrays)``. It trains from zero weights, fills
#: ``stats[e] = [length, options started, options interrupted]`` of episode ``e``, and returns
#: -1 or the episode at whose end the learned values were found non-finite, and the learned
#: arrays by the names of the agent's ``arrays()``.
CompiledLoop = Callable[..., tuple[int, dict[str, np.ndarray]]]

#: How the loops compile: cached, and without numba's reference counting (``_nrt=False``). Every
#: row of a table handed to a kernel (``theta[s]``), every array read off a NamedTuple, is a view
#: whose reference numba counts with an atomic increment and decrement around its use; in these
#: loops the counting cost 20-50% of a step (``oi bench fourrooms``; docs/speed.md). A loop
#: compiled this way cannot allocate, so its arrays (the world's state, the agent's working
#: arrays) come from the Python function that calls it; the kernels it calls compile as usual.
_compiled_loop = njit(cache=True, _nrt=False)  # type: ignore[call-overload]


@_compiled_loop
def run_option_interruption(
    world_rng: np.random.Generator, agent_rng: np.random.Generator, w: FourRoomsArrays, n_episodes: int,
    max_steps: int, available: np.ndarray, action: np.ndarray, finished: np.ndarray,
    option_max_steps: np.ndarray, interrupt_weights: np.ndarray, arrays: K.OIArrays,
    work: K.OIWork, p: K.OIParameters, stats: np.ndarray, world: np.ndarray,
) -> int:
    """Train Option-Interruption (or No-Interruption) for ``n_episodes``.

    ``available``, ``action``, ``finished``, ``option_max_steps`` are the option tables
    (:class:`oi.options.OptionTables`); ``interrupt_weights[e]`` is the interruption schedule's
    weight in episode ``e``;
    ``stats[e]`` receives ``[length, options started, options interrupted]`` of episode ``e``;
    ``world`` (``int64[3]``) is scratch for the world's state.

    Returns:
        -1, or the episode at whose end the learned values were found non-finite (training
        stops there: :func:`oi.agents.tabular.divergence.oi_finite`).
    """
    for episode in range(n_episodes):
        s = reset_world(world_rng, w, world)
        K.option_choose(s, agent_rng.random(), available[:, s], arrays, work, p.temperature)
        n_options, n_cut, t = 1, 0, 0
        while True:
            omega = work.run[K.RUN_OMEGA]
            s_next = step_world(world_rng, w, action[omega, s], world)
            t += 1
            terminated = world[0] == w.goal
            truncated = (not terminated) and t >= max_steps
            bound = option_max_steps[omega]
            ended = finished[omega, s_next] or (bound > 0 and work.run[K.RUN_TAU] + 1 >= bound)
            end = K.oi_observe(s, 1.0 if terminated else 0.0, s_next, terminated, truncated,
                               ended, agent_rng.random(), interrupt_weights[episode], arrays,
                               work, p)
            if end == K.EPISODE_END:
                break
            if end != K.CONTINUE:
                if end == K.INTERRUPTED:
                    n_cut += 1
                K.option_choose(s_next, agent_rng.random(), available[:, s_next], arrays,
                                work, p.temperature)
                n_options += 1
            s = s_next
        stats[episode, 0], stats[episode, 1], stats[episode, 2] = t, n_options, n_cut
        if not D.oi_finite(arrays, s, work.run[K.RUN_START]):
            return episode
    return -1


@_compiled_loop
def run_option_critic(
    world_rng: np.random.Generator, agent_rng: np.random.Generator, w: FourRoomsArrays, n_episodes: int,
    max_steps: int, p: OK.OCParameters, Q_omega: np.ndarray, Q_U: np.ndarray,
    theta_intra: np.ndarray, vartheta: np.ndarray, stats: np.ndarray, world: np.ndarray,
    work: OK.OCWork,
) -> int:
    """Train Option-Critic for ``n_episodes``; ``stats`` and the returned value (-1, or the
    episode where the tables went non-finite) as in :func:`run_option_interruption`.

    The control flow of :class:`oi.agents.tabular.OptionCriticAgent` under
    :func:`oi.runners.sequential.train`: the agent's kernels take their draws from
    ``agent_rng`` through their buffer, topped up before each call as the agent does;
    ``world`` is scratch as in :func:`run_option_interruption`, ``work`` a fresh
    :func:`oi.agents.tabular.oc_kernels.new_oc_work`.
    """
    arrays = OK.OCArrays(Q_omega, Q_U, theta_intra, vartheta)
    run, draws, aprobs, all_actions = work.run, work.draws, work.aprobs, work.all_actions
    temperature, drawn_ahead = p.intra_temperature, p.intra_next
    for episode in range(n_episodes):
        s = reset_world(world_rng, w, world)
        if OK.needs_draws(run):
            OK.refill_draws(agent_rng, work)
        OK.oc_begin(s, arrays, work, p)
        n_options, n_cut, t = 1, 0, 0
        while True:
            if OK.needs_draws(run):
                OK.refill_draws(agent_rng, work)
            if drawn_ahead:  # OK.oc_action, written out: a call here costs the loop 8%
                a = run[OK.RUN_ACTION]
            else:
                a = OK.oc_act(s, OK.take_uniform(run, draws), theta_intra, all_actions,
                              temperature, run, aprobs)
            s_next = step_world(world_rng, w, a, world)
            t += 1
            terminated = world[0] == w.goal
            truncated = (not terminated) and t >= max_steps
            r = 1.0 if terminated else 0.0
            if OK.needs_draws(run):
                OK.refill_draws(agent_rng, work)
            end = OK.oc_observe(s, a, r, s_next, terminated, truncated, arrays, work, p,
                                not drawn_ahead)
            if end == K.EPISODE_END:
                break
            if end == K.INTERRUPTED:
                n_cut += 1
                n_options += 1
            s = s_next
        stats[episode, 0], stats[episode, 1], stats[episode, 2] = t, n_options, n_cut
        if not D.oc_finite(Q_omega, Q_U, theta_intra, vartheta, s):
            return episode
    return -1


@_compiled_loop
def run_actor_critic(
    world_rng: np.random.Generator, agent_rng: np.random.Generator, w: FourRoomsArrays, n_episodes: int,
    max_steps: int, p: AK.ACParameters, theta: np.ndarray, V: np.ndarray, stats: np.ndarray,
    world: np.ndarray, all_actions: np.ndarray, aprobs: np.ndarray,
) -> int:
    """Train Actor-Critic for ``n_episodes``; ``stats``, ``world`` and the returned value as in
    :func:`run_option_interruption`; ``all_actions`` (``bool[A]``, all true) and ``aprobs``
    (``float64[A]``, scratch) are the policy's mask and probabilities."""
    for episode in range(n_episodes):
        s = reset_world(world_rng, w, world)
        t = 0
        while True:
            a = AK.ac_act(s, agent_rng.random(), theta, all_actions, p.temperature, aprobs)
            s_next = step_world(world_rng, w, a, world)
            t += 1
            terminated = world[0] == w.goal
            truncated = (not terminated) and t >= max_steps
            AK.ac_observe(s, a, 1.0 if terminated else 0.0, s_next, terminated, theta, V,
                          all_actions, p, aprobs, True)
            if terminated or truncated:
                break
            s = s_next
        stats[episode, 0], stats[episode, 1], stats[episode, 2] = t, t, 0
        if not D.ac_finite(theta, V, s):
            return episode
    return -1


def _world_state() -> np.ndarray:
    """The world's state ``[cell, block, block_left]`` for :func:`~.world.reset_world` and
    :func:`~.world.step_world`."""
    return np.zeros(3, dtype=np.int64)


def oi_loop(config: Any, world: FourRoomsArrays, n_states: int, tables: OptionTables | None,
            n_episodes: int, max_steps: int, world_rng: np.random.Generator,
            agent_rng: np.random.Generator, stats: np.ndarray) -> tuple[int, dict[str, np.ndarray]]:
    """:data:`CompiledLoop` of Option-Interruption and No-Interruption (needs the ``tables``)."""
    if tables is None:
        raise ValueError("Option-Interruption's compiled loop needs the option tables")
    k = tables.n_options
    learned = K.OIArrays(np.zeros((n_states, k)), np.zeros((n_states, k)), np.zeros(n_states),
                         np.zeros((n_states, k)))
    weights = np.array([config.interrupt_weight(e) for e in range(n_episodes)])
    diverged = run_option_interruption(
        world_rng, agent_rng, world, n_episodes, max_steps, tables.available, tables.action,
        tables.finished, np.asarray(tables.max_steps), weights, learned,
        K.new_work(k, max_steps + 1), oi_parameters(config), stats, _world_state())
    return diverged, learned._asdict()


def oc_loop(config: Any, world: FourRoomsArrays, n_states: int, tables: OptionTables | None,
            n_episodes: int, max_steps: int, world_rng: np.random.Generator,
            agent_rng: np.random.Generator, stats: np.ndarray) -> tuple[int, dict[str, np.ndarray]]:
    """:data:`CompiledLoop` of Option-Critic (learns its own options: ``tables`` unread)."""
    k = config.n_options
    arrays = {"Q_omega": np.zeros((n_states, k)), "Q_U": np.zeros((n_states, k, 4)),
              "theta_intra": np.zeros((n_states, k, 4)), "vartheta": np.zeros((n_states, k))}
    diverged = run_option_critic(world_rng, agent_rng, world, n_episodes, max_steps,
                                 oc_parameters(config), arrays["Q_omega"], arrays["Q_U"],
                                 arrays["theta_intra"], arrays["vartheta"], stats, _world_state(),
                                 OK.new_oc_work(k, 4))
    return diverged, arrays


def ac_loop(config: Any, world: FourRoomsArrays, n_states: int, tables: OptionTables | None,
            n_episodes: int, max_steps: int, world_rng: np.random.Generator,
            agent_rng: np.random.Generator, stats: np.ndarray) -> tuple[int, dict[str, np.ndarray]]:
    """:data:`CompiledLoop` of Actor-Critic (primitive actions: ``tables`` unread)."""
    arrays = {"theta": np.zeros((n_states, 4)), "V": np.zeros(n_states)}
    diverged = run_actor_critic(world_rng, agent_rng, world, n_episodes, max_steps,
                                ac_parameters(config), arrays["theta"], arrays["V"], stats,
                                _world_state(), np.ones(4, dtype=np.bool_), np.zeros(4))
    return diverged, arrays
