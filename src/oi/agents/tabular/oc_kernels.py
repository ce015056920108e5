"""Compiled per-step logic of the tabular Option-Critic agent (Bacon et al. 2017).

The agent is plain arrays: what it learns (:class:`OCArrays`), its working state between steps
(:class:`OCWork`), and its hyperparameters and settings by name (:class:`OCParameters`, made by
:func:`oi.agents.tabular.option_critic.oc_parameters`; a setting is True where it takes the value
of Bacon et al.'s code). The Python agent and the compiled loop
(:func:`oi.agents.tabular.loops.run_option_critic`) call the same kernels,
:func:`oc_begin`, :func:`oc_action` and :func:`oc_observe`, and every draw of the agent happens
inside them, so both paths draw the same numbers in the same order whatever the settings.

The draws come from the agent's generator through a buffer (``OCWork.draws``): the caller tops it
up with :func:`refill_draws` before a kernel call when fewer than :data:`MAX_DRAWS_PER_CALL` are
left. The numbers taken are those of successive ``rng.random()`` calls, in order (the generator
itself runs ahead by up to a buffer); handing a generator to a compiled function from Python
would cost more than the rest of a step. The update math lives in :mod:`oi.learn.tabular`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from oi.agents.tabular.kernels import CONTINUE, EPISODE_END, INTERRUPTED, RUN_OMEGA
from oi.learn.tabular import (
    boltzmann,
    critic_step,
    expected_value,
    max_value,
    policy_gradient_step,
    sample_categorical,
    sigmoid,
    softmax_policy_gradient,
    td_error,
    termination_gradient,
    termination_step,
    upon_arrival_value,
)

#: ``OCWork.run``: the action drawn ahead for the next state (``intra_update_at="next"``), and
#: the next unused entry of ``OCWork.draws``.
RUN_ACTION, RUN_DRAW = 1, 2
#: Uniform numbers a kernel call takes at most (termination, next option, next action).
MAX_DRAWS_PER_CALL = 3
#: Size of the buffer of uniform numbers.
DRAW_BUFFER = 256


class OCParameters(NamedTuple):
    """Option-Critic's hyperparameters and settings, as the kernels read them
    (:class:`oi.agents.config.OptionCriticConfig` names each one). The five settings are True for
    the value of Bacon et al.'s code.

    Attributes:
        lr_critic: The step of intra-option Q-learning of ``Q_Ω`` and ``Q_U`` (their Eq. 2).
        lr_intra: The intra-option policy gradient's step (their Theorem 1).
        lr_termination: The termination gradient's step (their Theorem 2).
        gamma: ``γ``.
        temperature: ``T`` of the Boltzmann policy over options.
        intra_temperature: ``T`` of the intra-option policies.
        deliberation_cost: ``ξ``.
        max_value: ``state_value="max"``.
        sample_first: ``termination_order="sample_then_update"``.
        intra_next: ``intra_update_at="next"``.
        td_on_arrival: ``td_reference="on_arrival"``.
        targets_after: ``target_values="after_update"``.
    """

    lr_critic: float
    lr_intra: float
    lr_termination: float
    gamma: float
    temperature: float
    intra_temperature: float
    deliberation_cost: float
    max_value: bool
    sample_first: bool
    intra_next: bool
    td_on_arrival: bool
    targets_after: bool


@njit(cache=True, inline="always")
def unpack_oc(v: np.ndarray) -> OCParameters:
    """:class:`OCParameters` from :func:`oi.agents.tabular.kernels.pack_parameters`' vector."""
    return OCParameters(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7] != 0.0, v[8] != 0.0,
                        v[9] != 0.0, v[10] != 0.0, v[11] != 0.0)


class OCArrays(NamedTuple):
    """What Option-Critic learns (``S`` states, ``k`` options, ``A`` actions).

    Attributes:
        Q_omega: ``float64[S, k]``: option values ``Q_Ω(s, ω)``; the policy over options is
            Boltzmann over them.
        Q_U: ``float64[S, k, A]``: ``Q_U(s, ω, a)``, the value of an action within an option.
        theta_intra: ``float64[S, k, A]``: intra-option preferences,
            ``π_ω(a|s) ∝ exp(θ(s, ω, a) / T)``.
        vartheta: ``float64[S, k]``: termination logits, ``β_ω(s) = σ(ϑ(s, ω))``.
    """

    Q_omega: np.ndarray
    Q_U: np.ndarray
    theta_intra: np.ndarray
    vartheta: np.ndarray


class OCWork(NamedTuple):
    """Option-Critic's working state between steps.

    Attributes:
        run: ``int64[3]``: the running option ω, the action drawn ahead for the state the agent
            is in (``intra_update_at="next"``), the next unused entry of ``draws``.
        draws: ``float64[DRAW_BUFFER]``: uniform numbers from the agent's generator, in order.
        q_arrival: ``float64[k]``: ``Q_Ω(s, ·)`` as it was when the agent arrived in ``s`` (kept
            only where it is read, ``td_reference="on_arrival"``).
        probs: ``float64[k]``: scratch for the policy over options.
        aprobs: ``float64[A]``: scratch for the intra-option policy.
        all_options: ``bool[k]``: every option (Option-Critic's options are available everywhere).
        all_actions: ``bool[A]``: every action.
    """

    run: np.ndarray
    draws: np.ndarray
    q_arrival: np.ndarray
    probs: np.ndarray
    aprobs: np.ndarray
    all_options: np.ndarray
    all_actions: np.ndarray


@njit(cache=True)
def new_oc_work(n_options: int, n_actions: int) -> OCWork:
    """Zeroed working state for ``n_options`` options over ``n_actions`` actions, with an empty
    buffer of draws."""
    run = np.zeros(3, dtype=np.int64)
    run[RUN_DRAW] = DRAW_BUFFER
    return OCWork(run, np.zeros(DRAW_BUFFER), np.zeros(n_options), np.zeros(n_options),
                  np.zeros(n_actions), np.ones(n_options, dtype=np.bool_),
                  np.ones(n_actions, dtype=np.bool_))


@njit(cache=True)
def refill_draws(rng: np.random.Generator, work: OCWork) -> None:
    """Keep the unused draws, moved to the front, and fill the rest of the buffer from ``rng``."""
    run, draws = work.run, work.draws
    kept = draws.shape[0] - run[RUN_DRAW]
    for i in range(kept):
        draws[i] = draws[run[RUN_DRAW] + i]
    for i in range(kept, draws.shape[0]):
        draws[i] = rng.random()
    run[RUN_DRAW] = 0


@njit(cache=True, inline="always")
def needs_draws(run: np.ndarray) -> bool:
    """Whether fewer than :data:`MAX_DRAWS_PER_CALL` unused draws are left."""
    return DRAW_BUFFER - run[RUN_DRAW] < MAX_DRAWS_PER_CALL


@njit(cache=True, inline="always")
def take_uniform(run: np.ndarray, draws: np.ndarray) -> float:
    """The next uniform number of the buffer."""
    i = run[RUN_DRAW]
    run[RUN_DRAW] = i + 1
    return draws[i]


@njit(cache=True, inline="always")
def oc_choose(s: int, u: float, Q_omega: np.ndarray, all_options: np.ndarray, temperature: float,
              run: np.ndarray, probs: np.ndarray) -> int:
    """Option-Critic: draw ``ω`` from the Boltzmann policy over ``Q_Ω(s, ·)``."""
    boltzmann(Q_omega[s], all_options, temperature, probs)
    omega = sample_categorical(probs, u)
    run[RUN_OMEGA] = omega
    return omega


@njit(cache=True, inline="always")
def oc_act(s: int, u: float, theta_intra: np.ndarray, all_actions: np.ndarray,
           temperature: float, run: np.ndarray, aprobs: np.ndarray) -> int:
    """Option-Critic: draw a primitive action from the running option's softmax policy."""
    boltzmann(theta_intra[s, run[RUN_OMEGA]], all_actions, temperature, aprobs)
    return sample_categorical(aprobs, u)


@njit(cache=True, inline="always")
def state_value(q_row: np.ndarray, all_options: np.ndarray, probs: np.ndarray,
                p: OCParameters) -> float:
    """``V_Ω(s)`` from ``Q_Ω(s, ·)``: the Boltzmann expectation, or the max
    (``state_value="max"``); ``probs`` is scratch."""
    if p.max_value:
        return max_value(q_row)
    boltzmann(q_row, all_options, p.temperature, probs)
    return expected_value(q_row, probs)


# The helpers below take plain arrays: oc_observe unpacks its named tuples once per step.

@njit(cache=True, inline="always")
def _sample_termination(s_next: int, omega: int, u_term: float, draws: np.ndarray,
                        Q_omega: np.ndarray, vartheta: np.ndarray, all_options: np.ndarray,
                        temperature: float, run: np.ndarray, probs: np.ndarray,
                        probs_current: bool) -> bool:
    """Whether ``β_ω(s')`` fires for the uniform ``u_term``; if it does, draw ``ω'`` from
    ``π_Ω(·|s')`` (which may be ``ω`` again), from ``probs`` as they are where
    ``probs_current`` (:func:`state_value` left ``π_Ω(·|s')`` there, and ``Q_Ω(s')`` has not
    changed since)."""
    if u_term < sigmoid(vartheta[s_next, omega]):
        if probs_current:
            run[RUN_OMEGA] = sample_categorical(probs, take_uniform(run, draws))
        else:
            oc_choose(s_next, take_uniform(run, draws), Q_omega, all_options, temperature, run,
                      probs)
        return True
    return False


@njit(cache=True, inline="always")
def _intra_option_step(s: int, omega: int, a: int, Q_omega: np.ndarray, Q_U: np.ndarray,
                       theta_intra: np.ndarray, all_actions: np.ndarray, aprobs: np.ndarray,
                       p: OCParameters, acted: bool) -> None:
    """Intra-option policy gradient (Bacon et al. 2017, Theorem 1, baseline ``Q_Ω``):
    ``θ_ω(s) += α_θ (Q_U(s, ω, a) − Q_Ω(s, ω)) ∇ ln π_ω(a|s)``; ``acted``: ``aprobs`` hold
    ``π_ω(·|s)`` as :func:`oc_act` left them when it drew ``a`` (nothing else writes
    ``θ_intra``), so they are not computed again."""
    advantage = Q_U[s, omega, a] - Q_omega[s, omega]
    if acted:
        policy_gradient_step(theta_intra[s, omega], all_actions, a, p.intra_temperature,
                             advantage, p.lr_intra, aprobs)
    else:
        softmax_policy_gradient(theta_intra[s, omega], all_actions, a, p.intra_temperature,
                                advantage, p.lr_intra, aprobs)


@njit(cache=True, inline="always")
def oc_begin(s: int, arrays: OCArrays, work: OCWork, p: OCParameters) -> None:
    """Start an episode in ``s``: draw ``ω`` from ``π_Ω(·|s)``, note ``Q_Ω(s, ·)`` on arrival,
    and with ``intra_update_at="next"`` draw the first action with its option."""
    run, draws = work.run, work.draws
    oc_choose(s, take_uniform(run, draws), arrays.Q_omega, work.all_options, p.temperature, run,
              work.probs)
    if p.td_on_arrival:
        for k in range(work.q_arrival.shape[0]):  # a slice copy would allocate
            work.q_arrival[k] = arrays.Q_omega[s, k]
    if p.intra_next:
        run[RUN_ACTION] = oc_act(s, take_uniform(run, draws), arrays.theta_intra,
                                 work.all_actions, p.intra_temperature, run, work.aprobs)


@njit(cache=True)
def oc_action(s: int, theta_intra: np.ndarray, run: np.ndarray, draws: np.ndarray,
              all_actions: np.ndarray, aprobs: np.ndarray, temperature: float,
              drawn_ahead: bool) -> int:
    """The primitive action to take in ``s``: a draw from ``π_ω(·|s)`` at the intra-option
    ``temperature``, or, where ``drawn_ahead`` (``intra_update_at="next"``), the one drawn by
    :func:`oc_begin` or :func:`oc_observe`.

    Takes ``OCArrays.theta_intra``, ``OCWork``'s arrays and the two settings one by one: it runs at
    every step, and a named tuple handed to numba from Python costs more than the draw.
    """
    if drawn_ahead:
        return run[RUN_ACTION]
    return oc_act(s, take_uniform(run, draws), theta_intra, all_actions, temperature, run, aprobs)


@njit(cache=True, inline="always")
def oc_observe(s: int, a: int, r: float, s_next: int, terminated: bool, truncated: bool,
               arrays: OCArrays, work: OCWork, p: OCParameters, acted: bool) -> int:
    """Option-Critic (Bacon et al. 2017, Algorithm 1) learning from one transition
    ``(s, ω, a, r, s')``, then deciding which option runs from ``s'``.

    In order, with the default settings:

    1. Critic, intra-option Q-learning (their Eq. 2 for ``U``): ``Q_Ω(s, ω)`` and
       ``Q_U(s, ω, a)`` move towards ``r + γ U(s', ω)`` (``r`` alone if ``s'`` is terminal),
       ``U(s', ω) = (1 − β_ω(s')) Q_Ω(s', ω) + β_ω(s') V_Ω(s')``.
    2. Intra-option policy gradient at ``(s, ω, a)`` (their Theorem 1).
    3. Termination gradient at ``s'`` (their Theorem 2):
       ``ϑ_ω(s') −= α_ϑ (Q_Ω(s', ω) − V_Ω(s') + ξ) ∇β_ω(s')``.
    4. ``β_ω(s')`` sampled with the updated ``ϑ``; if it fires, ``ω'`` is drawn from ``π_Ω``.

    The settings (:class:`oi.agents.config.OptionCriticConfig`) change this as Bacon et al.'s code
    does: ``sample_then_update`` moves step 4 first (``ω'`` drawn before anything learns) and
    learns the termination of ``ω'`` in step 3; ``intra_update_at="next"`` draws ``a'`` with
    ``ω'`` and takes step 2 at ``(s', ω', a')`` after step 3; ``state_value``, ``td_reference`` and
    ``target_values`` choose the values step 1 and step 3 read. At a truncated step the updates at
    ``s'`` that need ``ω'`` still happen (the episode ends after them); at a terminal ``s'``
    nothing is learned there. Draws: one uniform for the termination at every step, used or
    not; one for ``ω'`` where the termination fires; one for ``a'`` with ``intra_update_at="next"``
    wherever ``ω'`` is settled.

    ``acted``: ``a`` was drawn in ``s`` by :func:`oc_act` (:func:`oc_action`) just before, and
    ``work.aprobs`` still hold the policy it drew from (``intra_update_at="current"`` reads them
    in step 2; False: computed again).

    Returns:
        :data:`EPISODE_END`, :data:`INTERRUPTED` (``ω'`` was drawn: ``run[RUN_OMEGA]`` holds it,
        possibly ``ω`` again) or :data:`CONTINUE`.
    """
    # The two settings that reorder the step are passed on as constants, so that each order
    # compiles to its own straight code.
    if p.sample_first:
        if p.intra_next:
            return _observe(s, a, r, s_next, terminated, truncated, arrays, work, p, True, True, acted)
        return _observe(s, a, r, s_next, terminated, truncated, arrays, work, p, True, False, acted)
    if p.intra_next:
        return _observe(s, a, r, s_next, terminated, truncated, arrays, work, p, False, True, acted)
    return _observe(s, a, r, s_next, terminated, truncated, arrays, work, p, False, False, acted)


@njit(cache=True, inline="always")
def _observe(s: int, a: int, r: float, s_next: int, terminated: bool, truncated: bool,
             arrays: OCArrays, work: OCWork, p: OCParameters, sample_first: bool,
             intra_next: bool, acted: bool) -> int:
    """:func:`oc_observe` for one ``termination_order`` (``sample_first``) and one
    ``intra_update_at`` (``intra_next``)."""
    Q_omega, Q_U, theta_intra, vartheta = arrays
    run, draws, q_arrival, probs, aprobs, all_options, all_actions = work
    omega = run[RUN_OMEGA]
    gamma, lr_critic, temperature = p.gamma, p.lr_critic, p.temperature
    switched = False
    u_term = take_uniform(run, draws)  # drawn at every step, used or not
    if sample_first and not terminated:
        switched = _sample_termination(s_next, omega, u_term, draws, Q_omega, vartheta, all_options,
                                       temperature, run, probs, False)
        if intra_next:
            run[RUN_ACTION] = oc_act(s_next, take_uniform(run, draws), theta_intra, all_actions,
                                     p.intra_temperature, run, aprobs)
    # 1. Critic.
    beta_next = sigmoid(vartheta[s_next, omega])
    v_next = state_value(Q_omega[s_next], all_options, probs, p)
    u_next = upon_arrival_value(Q_omega[s_next, omega], beta_next, v_next)
    reference = q_arrival[omega] if p.td_on_arrival else Q_omega[s, omega]
    if p.td_on_arrival:
        for k in range(q_arrival.shape[0]):  # a slice copy would allocate (numba guards overlap)
            q_arrival[k] = Q_omega[s_next, k]
    critic_step(Q_omega[s], omega, td_error(r, reference, u_next, gamma, terminated), lr_critic)
    if p.targets_after:
        v_next = state_value(Q_omega[s_next], all_options, probs, p)
        u_next = upon_arrival_value(Q_omega[s_next, omega], beta_next, v_next)
    critic_step(Q_U[s, omega], a, td_error(r, Q_U[s, omega, a], u_next, gamma, terminated),
                lr_critic)
    # 2. Intra-option policy gradient at (s, ω, a).
    if not intra_next:
        _intra_option_step(s, omega, a, Q_omega, Q_U, theta_intra, all_actions, aprobs, p, acted)
    if terminated:
        return EPISODE_END
    # 3. Termination gradient at s', of ω' (sampled first) or of ω (whose β_ω(s') is beta_next:
    # nothing wrote ϑ since).
    if sample_first:
        learner = run[RUN_OMEGA]
        termination_gradient(vartheta[s_next], learner,
                             Q_omega[s_next, learner] - v_next + p.deliberation_cost,
                             p.lr_termination)
    else:
        termination_step(vartheta[s_next], omega,
                         Q_omega[s_next, omega] - v_next + p.deliberation_cost, p.lr_termination,
                         beta_next)
    # 4. Sample the termination with the updated ϑ (a truncated step only where 2 needs ω'); the
    # critic wrote Q_Ω(s) only, so π_Ω(·|s') from state_value holds unless s' = s (or
    # target_values="after_update" computed it after that write).
    if not sample_first and (intra_next or not truncated):
        switched = _sample_termination(s_next, omega, u_term, draws, Q_omega, vartheta, all_options,
                                       temperature, run, probs,
                                       not p.max_value and (s_next != s or p.targets_after))
        if intra_next:
            run[RUN_ACTION] = oc_act(s_next, take_uniform(run, draws), theta_intra, all_actions,
                                     p.intra_temperature, run, aprobs)
    # 2, one step later: at (s', ω', a'), whose policy oc_act just left in aprobs.
    if intra_next:
        _intra_option_step(s_next, run[RUN_OMEGA], run[RUN_ACTION], Q_omega, Q_U, theta_intra,
                           all_actions, aprobs, p, True)
    if truncated:
        return EPISODE_END
    return INTERRUPTED if switched else CONTINUE


@njit(cache=True)
def oc_begin_packed(s: int, arrays: tuple[np.ndarray, ...], work: tuple[np.ndarray, ...],
                    packed: np.ndarray) -> None:
    """:func:`oc_begin` called from Python, its parameters packed, ``arrays`` and ``work`` as
    plain tuples (``tuple(OCArrays)``, ``tuple(OCWork)``: a NamedTuple argument costs numba's
    dispatcher twice as much, :func:`oi.agents.tabular.kernels.pack_parameters`)."""
    oc_begin(s, OCArrays(*arrays), OCWork(*work), unpack_oc(packed))


@njit(cache=True)
def oc_observe_packed(s: int, a: int, r: float, s_next: int, terminated: bool, truncated: bool,
                      arrays: tuple[np.ndarray, ...], work: tuple[np.ndarray, ...],
                      packed: np.ndarray, acted: bool) -> int:
    """:func:`oc_observe` called from Python, its parameters packed, ``arrays`` and ``work`` as
    plain tuples (:func:`oc_begin_packed`)."""
    return oc_observe(s, a, r, s_next, terminated, truncated, OCArrays(*arrays), OCWork(*work),
                      unpack_oc(packed), acted)
