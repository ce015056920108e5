"""Compiled training loops on the Four-Rooms worlds.

Each loop is the control flow of :func:`oi.runners.sequential.train` (reset, act, step, observe) with
the environment's kernels (:mod:`oi.envs.fourrooms.dynamics`) and the agent's kernels
(:mod:`oi.agents.tabular.kernels`) called inside numba: no dynamics or update is written twice.

Randomness comes from two NumPy generators, one for the world and one for the agent, drawn in
exactly the order the Gymnasium environment draws from ``env.np_random`` and the agent from its
``rng``. So the compiled loop and the plain Gymnasium path, given generators in the same state,
produce the same trajectories and the same learned tables, bit for bit
(``tests/runners/test_compiled.py``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from oi.agents.config import (
    ActorCriticConfig,
    AgentConfig,
    OptionCriticConfig,
    OptionInterruptionConfig,
)
from oi.agents.tabular import ac_parameters, oc_parameters, oi_parameters
from oi.agents.tabular import divergence as D
from oi.agents.tabular import kernels as K
from oi.options.option import OptionTables
from oi.runners.compiled_baselines import run_actor_critic, run_option_critic
from oi.runners.compiled_world import World, generators, reset_world, step_world

__all__ = ["World", "generators", "train_fast"]


@njit(cache=True)
def run_option_interruption(
    world_rng: np.random.Generator, agent_rng: np.random.Generator, w: World, n_episodes: int,
    max_steps: int, available: np.ndarray, action: np.ndarray, finished: np.ndarray,
    option_max_steps: np.ndarray, interrupt_weights: np.ndarray, arrays: K.OIArrays,
    work: K.OIWork, hp: np.ndarray, flags: np.ndarray, stats: np.ndarray,
) -> int:
    """Train Option-Interruption (or No-Interruption) for ``n_episodes``.

    ``available``, ``action``, ``finished``, ``option_max_steps`` are the option tables
    (:class:`oi.options.OptionTables`); ``interrupt_weights[e]`` is the interruption schedule's
    weight in episode ``e``;
    ``stats[e]`` receives ``[length, options started, options interrupted]`` of episode ``e``.

    Returns:
        -1, or the episode at whose end the learned values were found non-finite (training
        stops there: :func:`oi.agents.tabular.divergence.oi_finite`).
    """
    world = np.zeros(3, dtype=np.int64)
    for episode in range(n_episodes):
        s = reset_world(world_rng, w, world)
        K.option_choose(s, agent_rng.random(), available[:, s], arrays, work, hp[K.OI_TEMP])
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
                               work, hp, flags)
            if end == K.EPISODE_END:
                break
            if end != K.CONTINUE:
                if end == K.INTERRUPTED:
                    n_cut += 1
                K.option_choose(s_next, agent_rng.random(), available[:, s_next], arrays,
                                work, hp[K.OI_TEMP])
                n_options += 1
            s = s_next
        stats[episode, 0], stats[episode, 1], stats[episode, 2] = t, n_options, n_cut
        if not D.oi_finite(arrays, s, work.run[K.RUN_START]):
            return episode
    return -1


def train_fast(config: AgentConfig, world: World, n_states: int, tables: OptionTables | None,
               n_episodes: int, max_steps: int, seed: int,
               rngs: tuple[np.random.Generator, np.random.Generator] | None = None,
               ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Train one run from zero weights in the compiled loop.

    Args:
        config: The method's config.
        world: The world's arrays.
        n_states: Size of the observation space.
        tables: The options, tabulated (Option-Interruption only).
        n_episodes: Episodes to train.
        max_steps: Episode cap.
        seed: The run's seed; the world and the agent draw from :func:`generators` of it.
        rngs: ``(world_rng, agent_rng)`` to draw from instead (they advance).

    Returns:
        ``stats`` (``int64[n_episodes, 3]``: length, options started, options interrupted) and
        the learned arrays, named as in the agent classes' ``arrays()``.
    """
    stats = np.zeros((n_episodes, 3), dtype=np.int64)
    world_rng, agent_rng = rngs if rngs is not None else generators(seed)
    if isinstance(config, OptionInterruptionConfig):
        assert tables is not None
        k = tables.n_options
        learned = K.OIArrays(np.zeros((n_states, k)), np.zeros((n_states, k)), np.zeros(n_states),
                             np.zeros((n_states, k)))
        hp, flags = oi_parameters(config)
        weights = np.array([config.interrupt_weight(e) for e in range(n_episodes)])
        diverged = run_option_interruption(
            world_rng, agent_rng, world, n_episodes, max_steps, tables.available, tables.action,
            tables.finished, np.asarray(tables.max_steps), weights, learned,
            K.new_work(k, max_steps + 1), hp, flags, stats)
        arrays = learned._asdict()
    elif isinstance(config, OptionCriticConfig):
        k = config.n_options
        arrays = {"Q_omega": np.zeros((n_states, k)), "Q_U": np.zeros((n_states, k, 4)),
                  "theta_intra": np.zeros((n_states, k, 4)), "vartheta": np.zeros((n_states, k))}
        diverged = run_option_critic(world_rng, agent_rng, world, n_episodes, max_steps,
                                     oc_parameters(config), arrays["Q_omega"], arrays["Q_U"],
                                     arrays["theta_intra"], arrays["vartheta"], stats)
    elif isinstance(config, ActorCriticConfig):
        arrays = {"theta": np.zeros((n_states, 4)), "V": np.zeros(n_states)}
        diverged = run_actor_critic(world_rng, agent_rng, world, n_episodes, max_steps,
                                    ac_parameters(config), arrays["theta"], arrays["V"], stats)
    else:  # pragma: no cover - configs are validated upstream
        raise TypeError(f"no fast loop for {type(config).__name__}")
    method = method_of(config)
    if diverged >= 0:
        raise D.divergence_error(method, config, arrays,
                                 f"in episode {diverged} of a run of {n_episodes} ({method})")
    D.check_finite(method, config, arrays, f"by the end of a run of {n_episodes} episodes ({method})")
    return stats, arrays


def method_of(config: AgentConfig) -> str:
    """``oi``, ``noint``, ``oc`` or ``ac``."""
    if isinstance(config, OptionInterruptionConfig):
        return "oi" if config.interruption else "noint"
    return type(config).method
