"""Compiled training loops of the baselines on the Four-Rooms worlds: Option-Critic and
Actor-Critic. Same world kernels and the same two generators as :mod:`oi.runners.compiled`."""

from __future__ import annotations

import numpy as np
from numba import njit

from oi.agents.tabular import ac_kernels as AK
from oi.agents.tabular import divergence as D
from oi.agents.tabular import kernels as K
from oi.agents.tabular import oc_kernels as OK
from oi.runners.compiled_world import World, reset_world, step_world


@njit(cache=True)
def run_option_critic(
    world_rng: np.random.Generator, agent_rng: np.random.Generator, w: World, n_episodes: int,
    max_steps: int,
    hp: np.ndarray, Q_omega: np.ndarray, Q_U: np.ndarray, theta_intra: np.ndarray,
    vartheta: np.ndarray, stats: np.ndarray,
) -> int:
    """Train Option-Critic for ``n_episodes``; ``stats`` and the returned value (-1, or the
    episode where the tables went non-finite) as in :func:`run_option_interruption`.

    The control flow of :class:`oi.agents.tabular.OptionCriticAgent` under
    :func:`oi.runners.sequential.train`: the agent's kernels take their draws from
    ``agent_rng`` through their buffer, topped up before each call as the agent does.
    """
    world = np.zeros(3, dtype=np.int64)
    arrays = OK.OCArrays(Q_omega, Q_U, theta_intra, vartheta)
    work = OK.new_oc_work(Q_omega.shape[1], Q_U.shape[2])
    run, draws, aprobs, all_actions = work.run, work.draws, work.aprobs, work.all_actions
    temperature, drawn_ahead = hp[OK.OC_TEMP_INTRA], hp[OK.OC_INTRA_NEXT] != 0.0
    for episode in range(n_episodes):
        s = reset_world(world_rng, w, world)
        if OK.needs_draws(run):
            OK.refill_draws(agent_rng, work)
        OK.oc_begin(s, arrays, work, hp)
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
            end = OK.oc_observe(s, a, r, s_next, terminated, truncated, arrays, work, hp)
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


@njit(cache=True)
def run_actor_critic(
    world_rng: np.random.Generator, agent_rng: np.random.Generator, w: World, n_episodes: int,
    max_steps: int,
    hp: np.ndarray, theta: np.ndarray, V: np.ndarray, stats: np.ndarray,
) -> int:
    """Train Actor-Critic for ``n_episodes``; ``stats`` and the returned value as in
    :func:`run_option_interruption`."""
    world = np.zeros(3, dtype=np.int64)
    all_actions = np.ones(theta.shape[1], dtype=np.bool_)
    aprobs = np.zeros(theta.shape[1])
    for episode in range(n_episodes):
        s = reset_world(world_rng, w, world)
        t = 0
        while True:
            a = AK.ac_act(s, agent_rng.random(), theta, all_actions, hp[AK.AC_TEMP], aprobs)
            s_next = step_world(world_rng, w, a, world)
            t += 1
            terminated = world[0] == w.goal
            truncated = (not terminated) and t >= max_steps
            AK.ac_observe(s, a, 1.0 if terminated else 0.0, s_next, terminated, theta, V,
                         all_actions, hp, aprobs)
            if terminated or truncated:
                break
            s = s_next
        stats[episode, 0], stats[episode, 1], stats[episode, 2] = t, t, 0
        if not D.ac_finite(theta, V, s):
            return episode
    return -1
