"""The yardstick of ``oi bench fourrooms``: Option-Critic on Four-Rooms written as one plain numba
function, without the option API, the agents' kernels or the world's kernels (of ``oi.learn.tabular`` it
shares only the categorical draw and the logistic function).

:func:`plain_option_critic` trains Option-Critic at its default settings (intra-option
Q-learning of ``Q_Ω`` and ``Q_U``, the intra-option policy gradient at the current state, the
termination gradient, then the termination sampled with the updated ``ϑ``) on the world's arrays
(:class:`oi.agents.tabular.world.FourRoomsArrays`, the unblocked world only), every update
written out on the tables by index, the dynamics of the ``paper`` slip model inline, and each
uniform number drawn straight from the two generators. It performs the same floating-point
operations in the same order, and draws the same numbers, as the compiled loop of
:func:`oi.runners.compiled.train_fast` with the same config, so it learns the same tables bit for
bit (``tests/experiments/bench/test_bench_fourrooms.py``): the ratio of a compiled loop's steps/s
to it is what the loops' structure costs, on the same work.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from oi.agents.config import OptionCriticConfig
from oi.agents.tabular.world import FourRoomsArrays
from oi.envs.fourrooms.dynamics import SLIP_PAPER
from oi.errors import ConfigError
from oi.learn.tabular import sample_categorical, sigmoid

#: The settings the yardstick is written for (Option-Critic's defaults).
PLAIN_SETTINGS = {"state_value": "expected", "termination_order": "update_then_sample",
                  "intra_update_at": "current", "td_reference": "current",
                  "target_values": "before_update"}


@njit(cache=True)
def _softmax(table: np.ndarray, row: int, temperature: float, out: np.ndarray) -> None:
    """``out = softmax(table[row] / temperature)``, as :func:`oi.learn.tabular.boltzmann` computes
    it over every entry."""
    n = out.shape[0]
    top = -np.inf
    for k in range(n):
        x = table[row, k] / temperature
        if x > top:
            top = x
    total = 0.0
    for k in range(n):
        out[k] = math.exp(table[row, k] / temperature - top)
        total += out[k]
    for k in range(n):
        out[k] /= total


@njit(cache=True)
def plain_option_critic(world_rng: np.random.Generator, agent_rng: np.random.Generator,
                        move: np.ndarray, neighbours: np.ndarray, n_neighbours: np.ndarray,
                        goal: int, n_cells: int, slip_prob: float, n_episodes: int,
                        max_steps: int, lr_critic: float, lr_intra: float, lr_termination: float,
                        gamma: float, temperature: float, intra_temperature: float,
                        deliberation_cost: float, Q_omega: np.ndarray, Q_U: np.ndarray,
                        theta_intra: np.ndarray, vartheta: np.ndarray, lengths: np.ndarray) -> None:
    """Train for ``n_episodes`` from the given tables (``Q_U`` and ``theta_intra`` as
    ``[S * k, A]``: row ``s * k + ω``); ``lengths[e]`` receives episode ``e``'s steps."""
    k = Q_omega.shape[1]
    n_actions = Q_U.shape[1]
    probs = np.zeros(k)
    aprobs = np.zeros(n_actions)
    for episode in range(n_episodes):
        # reset: the start cell, uniform over the free cells but the goal
        count = n_cells - 1
        pick = min(int(world_rng.random() * count), count - 1)
        cell = -1
        for c in range(n_cells):
            if c == goal:
                continue
            if pick == 0:
                cell = c
                break
            pick -= 1
        s = cell
        _softmax(Q_omega, s, temperature, probs)
        omega = sample_categorical(probs, agent_rng.random())
        t = 0
        while True:
            row = s * k + omega
            _softmax(theta_intra, row, intra_temperature, aprobs)
            a = sample_categorical(aprobs, agent_rng.random())
            # the paper's slip: with probability slip_prob to a uniformly drawn neighbour
            u_slip = world_rng.random()
            u_pick = world_rng.random()
            if u_slip < slip_prob:
                n = n_neighbours[s]
                s_next = s if n == 0 else neighbours[s, min(int(u_pick * n), n - 1)]
            else:
                s_next = move[s, a]
            t += 1
            terminated = s_next == goal
            truncated = (not terminated) and t >= max_steps
            r = 1.0 if terminated else 0.0
            u_term = agent_rng.random()
            # critic: intra-option Q-learning towards r + γ U(s', ω)
            beta_next = sigmoid(vartheta[s_next, omega])
            _softmax(Q_omega, s_next, temperature, probs)
            v_next = 0.0
            for j in range(k):
                v_next += probs[j] * Q_omega[s_next, j]
            u_next = (1.0 - beta_next) * Q_omega[s_next, omega] + beta_next * v_next
            bootstrap = 0.0 if terminated else gamma * u_next
            Q_omega[s, omega] += lr_critic * (r + bootstrap - Q_omega[s, omega])
            Q_U[row, a] += lr_critic * (r + bootstrap - Q_U[row, a])
            # intra-option policy gradient at (s, ω, a), baseline Q_Ω(s, ω): π_ω(·|s) is aprobs
            step = lr_intra * (Q_U[row, a] - Q_omega[s, omega])
            for j in range(n_actions):
                indicator = 1.0 if j == a else 0.0
                theta_intra[row, j] += step * (indicator - aprobs[j]) / intra_temperature
            if terminated:
                break
            # termination gradient at s', then the termination sampled with the updated ϑ
            beta = sigmoid(vartheta[s_next, omega])
            vartheta[s_next, omega] -= (lr_termination * (Q_omega[s_next, omega] - v_next
                                                          + deliberation_cost)
                                        * beta * (1.0 - beta))
            if truncated:
                break
            if u_term < sigmoid(vartheta[s_next, omega]):
                _softmax(Q_omega, s_next, temperature, probs)
                omega = sample_categorical(probs, agent_rng.random())
            s = s_next
        lengths[episode] = t


def check_plain(config: OptionCriticConfig, world: FourRoomsArrays) -> None:
    """Refuse a config or a world the yardstick is not written for."""
    for name, value in PLAIN_SETTINGS.items():
        if getattr(config, name) != value:
            raise ConfigError(f"the plain Option-Critic kernel is written for {name}={value!r}, "
                              f"got {getattr(config, name)!r}")
    if world.slip_model != SLIP_PAPER or world.blockable.shape[0] > 0:
        raise ConfigError("the plain Option-Critic kernel is written for the unblocked world "
                          "with the paper's slip model")


def run_plain_option_critic(config: OptionCriticConfig, world: FourRoomsArrays, n_states: int,
                            n_episodes: int, max_steps: int,
                            rngs: tuple[np.random.Generator, np.random.Generator]
                            ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Train the yardstick from zero tables; returns the episode lengths and the tables, named and
    shaped as :class:`oi.agents.tabular.OptionCriticAgent`'s ``arrays()``."""
    check_plain(config, world)
    k, n_actions = config.n_options, world.move.shape[1]
    Q_omega, vartheta = np.zeros((n_states, k)), np.zeros((n_states, k))
    Q_U, theta_intra = np.zeros((n_states * k, n_actions)), np.zeros((n_states * k, n_actions))
    lengths = np.zeros(n_episodes, dtype=np.int64)
    plain_option_critic(rngs[0], rngs[1], world.move, world.neighbours, world.n_neighbours,
                        world.goal, world.n_cells, world.slip_prob, n_episodes, max_steps,
                        float(config.lr_critic), float(config.lr_intra),
                        float(config.lr_termination), float(config.gamma),
                        float(config.temperature), float(config.intra_temperature),
                        float(config.deliberation_cost), Q_omega, Q_U, theta_intra, vartheta,
                        lengths)
    return lengths, {"Q_omega": Q_omega, "Q_U": Q_U.reshape(n_states, k, n_actions),
                     "theta_intra": theta_intra.reshape(n_states, k, n_actions),
                     "vartheta": vartheta}
