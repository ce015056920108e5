"""Compiled per-step logic of the tabular Option-Interruption agent: choose, observe.

The agent is a set of plain arrays: its learned tables (:class:`OIArrays`), its working state
(:class:`OIWork`: the running option, its accumulated return, the n-step buffers, the running
advantage scales), and its hyperparameters and settings by name (:class:`OIParameters`, made by
:func:`oi.agents.tabular.agents.oi_parameters`), each learning rate read at its equation. The
Python agent (:mod:`oi.agents.tabular`) and the compiled loops (:mod:`oi.agents.tabular.loops`)
call these same functions; the update math itself lives in :mod:`oi.learn.tabular` and
:mod:`oi.learn.returns`.

The kernels never read option tables: the caller says which options are available where one is
chosen (``available``) and whether the running option reached its natural end
(``finished_next``), from :class:`oi.options.OptionTables` or from
:class:`oi.options.OptionsWrapper`'s ``info``.

Option ends reported by ``*_observe``: :data:`CONTINUE`, :data:`NATURAL` (the option's own end),
:data:`INTERRUPTED` (a learned termination fired first), :data:`EPISODE_END`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from oi.learn.returns import lambda_returns
from oi.learn.tabular import (
    boltzmann,
    critic_step,
    option_advantage,
    sample_categorical,
    sigmoid,
    softmax_policy_gradient,
    td_error,
    termination_gradient,
    termination_step,
    upon_arrival_value,
)

CONTINUE, NATURAL, INTERRUPTED, EPISODE_END = 0, 1, 2, 3

#: Advantage scales (:attr:`OIParameters.advantage_scale`): none, running RMS of the advantages,
#: largest |reward|.
SCALE_NONE, SCALE_RMS, SCALE_REWARD = 0, 1, 2
# Run state of the agent (int vector), its accumulators and its advantage scales (float vectors).
RUN_OMEGA, RUN_START, RUN_TAU = range(3)
ACC_RETURN, ACC_DISCOUNT = range(2)
SC_TD_MS, SC_TD_W, SC_META_MS, SC_META_W, SC_REWARD = range(5)


class OIParameters(NamedTuple):
    """Option-Interruption's hyperparameters and settings, as the kernels read them
    (:class:`oi.agents.config.OptionInterruptionConfig` names each one).

    Attributes:
        lr_meta: ``α_θ``, the meta-policy step of Eq. (6).
        lr_termination: ``α_ϑ``, the termination step of Eq. (7) (or the option-critic rule's).
        lr_critic: ``α_v``, the critic ``V_Ω``'s step (one-step TD, or Algorithm 1's ``R_i``).
        lr_option_value: The step of ``Q_Ω`` by intra-option TD.
        gamma: ``γ``.
        temperature: ``T`` of the Boltzmann meta-policy ``π_Ω``.
        deliberation_cost: ``ξ`` of the option-critic termination rule.
        scale_decay: Decay of the running mean squares (``advantage_scale="rms"``).
        interruption: Terminations are learned and sampled (False: No-Interruption).
        nstep: ``meta_update="nstep"`` (Algorithm 1).
        option_critic_rule: ``termination_rule="option_critic"``.
        credit_sampled_state: ``termination_credit="sampled_state"``.
        advantage_scale: :data:`SCALE_NONE`, :data:`SCALE_RMS` or :data:`SCALE_REWARD`.
        learn_option_values: ``Q_Ω`` is learned
            (:attr:`~oi.agents.config.OptionInterruptionConfig.learns_option_values`).
    """

    lr_meta: float
    lr_termination: float
    lr_critic: float
    lr_option_value: float
    gamma: float
    temperature: float
    deliberation_cost: float
    scale_decay: float
    interruption: bool
    nstep: bool
    option_critic_rule: bool
    credit_sampled_state: bool
    advantage_scale: int
    learn_option_values: bool


def pack_parameters(parameters: tuple[float | int | bool, ...]) -> np.ndarray:
    """A parameters NamedTuple (:class:`OIParameters`, :class:`~.oc_kernels.OCParameters`,
    :class:`~.ac_kernels.ACParameters`) as one ``float64`` vector in field order.

    The Python agents hand their parameters to the kernels this way, and the ``*_packed`` kernels
    name them again (``unpack_*``) before any equation reads them: a NamedTuple argument costs
    numba's dispatcher 2-5 µs per call from Python (its type is worked out field by field), a
    vector about a tenth of that. The compiled loops pass the NamedTuple itself. For the same
    reason Option-Interruption's ``*_packed`` kernels take the agent's arrays as three buffers
    (:func:`new_state`) and Option-Critic's as plain tuples (``tuple(arrays)``: 1.5 µs for 16
    arrays against 3.4 µs as NamedTuples), named again inside.
    """
    return np.array([float(value) for value in parameters], dtype=np.float64)


@njit(cache=True, inline="always")
def unpack_oi(v: np.ndarray) -> OIParameters:
    """:class:`OIParameters` from :func:`pack_parameters`' vector."""
    return OIParameters(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8] != 0.0, v[9] != 0.0,
                        v[10] != 0.0, v[11] != 0.0, int(v[12]), v[13] != 0.0)


class OIArrays(NamedTuple):
    """What the agent learns (``S`` states, ``k`` options).

    Attributes:
        theta: ``float64[S, k]``: meta-policy preferences, ``π_Ω(ω|s) ∝ exp(θ(s, ω) / T)``.
        vartheta: ``float64[S, k]``: termination logits, ``β_ω(s) = σ(ϑ(s, ω))``.
        V: ``float64[S]``: the critic ``V_Ω``.
        Q: ``float64[S, k]``: option values ``Q_Ω(s, ω)`` by intra-option TD (learned for the
            option-critic termination rule and for value-based deployment only).
    """

    theta: np.ndarray
    vartheta: np.ndarray
    V: np.ndarray
    Q: np.ndarray


class OIWork(NamedTuple):
    """The agent's working state between steps.

    Attributes:
        run: ``int64[3]``: the running option ω, the state it started in, its steps so far.
        acc: ``float64[2]``: the option's discounted return so far and ``γ^τ``.
        start_mask: ``bool[k]``: the options available where ω started (Eq. 6's softmax).
        probs: ``float64[k]``: scratch for the Boltzmann probabilities.
        buf_s: ``int64[L]``: states of the running option (Algorithm 1).
        buf_r: ``float64[L]``: its rewards.
        buf_ret: ``float64[L]``: its returns ``R_i``, then advantages.
        buf_beta: ``float64[L]``: ``β_ω(s_i)`` before the option's updates.
        buf_disc: ``float64[L]``, ``buf_v``: ``float64[L]``, ``buf_lambda``: ``float64[L]``:
            the λ-return's inputs.
        scale: ``float64[5]``: running advantage scales (mean squares and their weights, the
            largest absolute reward seen).
    """

    run: np.ndarray
    acc: np.ndarray
    start_mask: np.ndarray
    probs: np.ndarray
    buf_s: np.ndarray
    buf_r: np.ndarray
    buf_ret: np.ndarray
    buf_beta: np.ndarray
    buf_disc: np.ndarray
    buf_v: np.ndarray
    buf_lambda: np.ndarray
    scale: np.ndarray


def new_work(n_options: int, max_duration: int) -> OIWork:
    """Zeroed working state for ``n_options`` options and options of up to ``max_duration`` steps."""
    return OIWork(np.zeros(3, dtype=np.int64), np.zeros(2), np.zeros(n_options, dtype=np.bool_),
                  np.zeros(n_options), np.zeros(max_duration, dtype=np.int64),
                  np.zeros(max_duration), np.zeros(max_duration), np.zeros(max_duration),
                  np.zeros(max_duration), np.zeros(max_duration), np.zeros(max_duration),
                  np.zeros(5))


def new_state(n_states: int, n_options: int,
              max_duration: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A zeroed agent (:class:`OIArrays` and :class:`OIWork`) held in three buffers, ``float64``,
    ``int64`` (its first three entries ``S, k, L``) and ``bool``; :func:`state_views` names the
    arrays in them.

    The Python agent keeps its arrays this way because numba's dispatcher unboxes every array
    argument on every call from Python: the 16 arrays of an agent cost
    :func:`oi_observe_packed` about 2.5 µs a call, three buffers a fraction of that.
    """
    S, k, L = n_states, n_options, max_duration
    ints = np.zeros(3 + 3 + L, dtype=np.int64)
    ints[:3] = S, k, L
    return np.zeros(3 * S * k + S + 2 + k + 6 * L + 5), ints, np.zeros(k, dtype=np.bool_)


@njit(cache=True, inline="always")
def state_views(floats: np.ndarray, ints: np.ndarray, bools: np.ndarray) -> tuple[OIArrays, OIWork]:
    """The arrays of :func:`new_state`'s buffers, as views (from Python too: they share the
    buffers' memory)."""
    S, k, L = ints[0], ints[1], ints[2]
    o = 0
    theta = floats[o:o + S * k].reshape((S, k))
    o += S * k
    vartheta = floats[o:o + S * k].reshape((S, k))
    o += S * k
    V = floats[o:o + S]
    o += S
    Q = floats[o:o + S * k].reshape((S, k))
    o += S * k
    acc = floats[o:o + 2]
    o += 2
    probs = floats[o:o + k]
    o += k
    bufs = floats[o:o + 6 * L].reshape((6, L))
    o += 6 * L
    scale = floats[o:o + 5]
    work = OIWork(ints[3:6], acc, bools, probs, ints[6:6 + L], bufs[0], bufs[1], bufs[2], bufs[3],
                  bufs[4], bufs[5], scale)
    return OIArrays(theta, vartheta, V, Q), work


@njit(cache=True, inline="always")
def option_choose(s: int, u: float, available: np.ndarray, arrays: OIArrays, work: OIWork,
                  temperature: float) -> int:
    """Draw ``ω ~ π_Ω(·|s)`` (Boltzmann over the options ``available`` in ``s``) and start it."""
    boltzmann(arrays.theta[s], available, temperature, work.probs)
    omega = sample_categorical(work.probs, u)
    for k in range(available.shape[0]):  # a slice copy allocates (numba guards overlap)
        work.start_mask[k] = available[k]
    work.run[RUN_OMEGA] = omega
    work.run[RUN_START] = s
    work.run[RUN_TAU] = 0
    work.acc[ACC_RETURN] = 0.0
    work.acc[ACC_DISCOUNT] = 1.0
    return omega


@njit(cache=True)
def _scaled(value: float, scale: np.ndarray, ms: int, weight: int, mode: int, decay: float) -> float:
    """``value`` divided by its running scale (after updating the scale with it)."""
    if mode == SCALE_RMS:
        scale[ms] = decay * scale[ms] + (1.0 - decay) * value * value
        scale[weight] = decay * scale[weight] + (1.0 - decay)
        rms = math.sqrt(scale[ms] / scale[weight])
        return value / rms if rms > 1e-12 else 0.0
    if mode == SCALE_REWARD:
        return value / scale[SC_REWARD] if scale[SC_REWARD] > 0.0 else value
    return value


@njit(cache=True, inline="always")
def oi_observe(s: int, r: float, s_next: int, terminated: bool, truncated: bool,
               finished_next: bool, u_term: float, interrupt_weight: float, arrays: OIArrays,
               work: OIWork, p: OIParameters) -> int:
    """Learn from one transition of the running option and say whether (and how) it ended.

    ``meta_update="option"``: the critic and the termination (Eq. 7) learn by one-step TD at
    every step; when the option ends, the meta-policy takes the step of Eq. (6) with the return
    over the option's duration (:func:`_one_step_updates`). ``meta_update="nstep"``: Algorithm 1;
    the option's transitions are kept and, at its end, the critic and terminations learn from the
    n-step returns ``R_i`` (:func:`_nstep_updates`). ``Q_Ω`` and the option-critic termination
    rule learn first (:func:`_option_value_updates`).

    Args:
        s, r, s_next: The transition.
        terminated, truncated: How the episode stands at ``s_next``.
        finished_next: The running option reached its natural end at ``s_next``.
        u_term: A uniform draw for the termination ``β_ω(s_next)``.
        interrupt_weight: The interruption schedule's weight in [0, 1]: the option is
            interrupted where ``u_term < interrupt_weight * β_ω(s_next)``.
        arrays, work, p: The agent.

    Returns:
        :data:`CONTINUE`, :data:`NATURAL`, :data:`INTERRUPTED` or :data:`EPISODE_END`.
    """
    run, acc, scale = work.run, work.acc, work.scale
    omega = run[RUN_OMEGA]
    termination_prob = sigmoid(arrays.vartheta[s_next, omega])
    if terminated or truncated:
        end = EPISODE_END
    elif finished_next:
        end = NATURAL
    elif p.interruption and u_term < interrupt_weight * termination_prob:
        end = INTERRUPTED
    else:
        end = CONTINUE
    if abs(r) > scale[SC_REWARD]:
        scale[SC_REWARD] = abs(r)
    _option_value_updates(s, r, s_next, omega, terminated, finished_next, termination_prob,
                          arrays, p)
    tau = run[RUN_TAU]
    acc[ACC_RETURN] += acc[ACC_DISCOUNT] * r
    acc[ACC_DISCOUNT] *= p.gamma
    run[RUN_TAU] = tau + 1
    if not p.nstep:
        _one_step_updates(s, r, s_next, omega, tau, terminated, end != CONTINUE, arrays, work, p)
        return end
    # Algorithm 1: n-step returns inside the option.
    if tau >= work.buf_s.shape[0]:
        raise ValueError("option longer than the n-step buffer; raise the agent's max_duration")
    work.buf_s[tau] = s
    work.buf_r[tau] = r
    if end != CONTINUE:
        _nstep_updates(s_next, omega, tau + 1, terminated, arrays, work, p)
    return end


@njit(cache=True, inline="always")
def _option_value_updates(s: int, r: float, s_next: int, omega: int, terminated: bool,
                          finished_next: bool, termination_prob: float, arrays: OIArrays,
                          p: OIParameters) -> None:
    """``Q_Ω`` by intra-option TD towards ``r + γ U(s', ω)`` (Bacon et al. 2017, Eq. 2), where it
    is learned (:attr:`OIParameters.learn_option_values`), then the option-critic termination
    rule's gradient at ``s'``, ``ϑ_ω(s') −= α_ϑ (Q_Ω(s', ω) − V_Ω(s') + ξ) ∇β_ω(s')``."""
    vartheta, V, Q = arrays.vartheta, arrays.V, arrays.Q
    if p.learn_option_values:
        arrival_termination = 1.0 if finished_next else termination_prob
        u_next = upon_arrival_value(Q[s_next, omega], arrival_termination, V[s_next])
        critic_step(Q[s], omega, td_error(r, Q[s, omega], u_next, p.gamma, terminated),
                    p.lr_option_value)
    if p.interruption and p.option_critic_rule and not terminated and not finished_next:
        termination_gradient(vartheta[s_next], omega, Q[s_next, omega] - V[s_next]
                             + p.deliberation_cost, p.lr_termination)


@njit(cache=True, inline="always")
def _credits(p: OIParameters, i: int) -> bool:
    """Whether Eq. (7) learns at the option's ``i``-th state: the paper's rule, and not at the
    start state under ``termination_credit="sampled_state"`` (β_ω was never drawn there)."""
    return p.interruption and not p.option_critic_rule and not (p.credit_sampled_state and i == 0)


@njit(cache=True, inline="always")
def _one_step_updates(s: int, r: float, s_next: int, omega: int, tau: int, terminated: bool,
                      ended: bool, arrays: OIArrays, work: OIWork, p: OIParameters) -> None:
    """``meta_update="option"``: with ``δ = r + γ V_Ω(s') − V_Ω(s)``, the termination step of
    Eq. (7) at ``s``, ``ϑ_ω(s) −= α_ϑ δ ∇β_ω(s)``, and the critic's ``V_Ω(s) += α_v δ``; where the
    option ``ended``, Eq. (6) at its start state ``s_0`` with the advantage of its return,
    ``θ(s_0) += α_θ (G + γ^τ V_Ω(s') − V_Ω(s_0)) ∇ ln π_Ω(ω|s_0)``."""
    theta, vartheta, V = arrays.theta, arrays.vartheta, arrays.V
    scale, decay, mode = work.scale, p.scale_decay, p.advantage_scale
    delta = td_error(r, V[s], V[s_next], p.gamma, terminated)
    if _credits(p, tau):
        termination_gradient(vartheta[s], omega,
                             _scaled(delta, scale, SC_TD_MS, SC_TD_W, mode, decay),
                             p.lr_termination)  # Eq. (7)
    critic_step(V, s, delta, p.lr_critic)
    if ended:
        s0 = work.run[RUN_START]
        advantage = option_advantage(work.acc[ACC_RETURN], work.acc[ACC_DISCOUNT], V[s_next], V[s0],
                                     terminated)
        softmax_policy_gradient(theta[s0], work.start_mask, omega, p.temperature,
                                _scaled(advantage, scale, SC_META_MS, SC_META_W, mode, decay),
                                p.lr_meta, work.probs)  # Eq. (6)


@njit(cache=True, inline="always")
def _nstep_updates(s_next: int, omega: int, n: int, terminated: bool, arrays: OIArrays,
                   work: OIWork, p: OIParameters) -> None:
    """Algorithm 1 at the end of an option of ``n`` steps: the returns ``R_i`` (λ = 1 inside the
    option, bootstrapped from ``V_Ω(s')`` at its end, 0 if terminal), then Eq. (7) at each
    ``s_i`` with ``R_i − V_Ω(s_i)``, the critic towards ``R_i``, and Eq. (6) at ``s_0``."""
    theta, vartheta, V = arrays.theta, arrays.vartheta, arrays.V
    scale, decay, mode = work.scale, p.scale_decay, p.advantage_scale
    work.buf_disc[:n] = p.gamma
    work.buf_v[:n] = 0.0
    work.buf_lambda[:n] = 1.0
    if terminated:
        work.buf_disc[n - 1] = 0.0
    else:
        work.buf_v[n - 1] = V[s_next]
    lambda_returns(work.buf_r[:n], work.buf_disc[:n], work.buf_v[:n], work.buf_lambda[:n],
                   work.buf_ret[:n])
    # Algorithm 1 accumulates dϑ, dθ_v, dθ with the values from before the option's updates: the
    # advantages, and the termination probabilities.
    for i in range(n):
        work.buf_ret[i] -= V[work.buf_s[i]]
        work.buf_beta[i] = sigmoid(vartheta[work.buf_s[i], omega])
    s0 = work.run[RUN_START]
    start_advantage = work.buf_ret[0]
    for i in range(n):
        if _credits(p, i):
            termination_step(vartheta[work.buf_s[i]], omega,
                             _scaled(work.buf_ret[i], scale, SC_TD_MS, SC_TD_W, mode, decay),
                             p.lr_termination, work.buf_beta[i])  # Eq. (7)
        critic_step(V, work.buf_s[i], work.buf_ret[i], p.lr_critic)
    softmax_policy_gradient(theta[s0], work.start_mask, omega, p.temperature,
                            _scaled(start_advantage, scale, SC_META_MS, SC_META_W, mode, decay),
                            p.lr_meta, work.probs)  # Eq. (6)


@njit(cache=True)
def oi_observe_packed(s: int, r: float, s_next: int, terminated: bool, truncated: bool,
                      finished_next: bool, u_term: float, interrupt_weight: float,
                      floats: np.ndarray, ints: np.ndarray, bools: np.ndarray,
                      packed: np.ndarray) -> int:
    """:func:`oi_observe` called from Python: its parameters packed (:func:`pack_parameters`),
    the agent as :func:`new_state`'s buffers."""
    arrays, work = state_views(floats, ints, bools)
    return oi_observe(s, r, s_next, terminated, truncated, finished_next, u_term,
                      interrupt_weight, arrays, work, unpack_oi(packed))


@njit(cache=True)
def option_choose_packed(s: int, u: float, available: np.ndarray, floats: np.ndarray,
                         ints: np.ndarray, bools: np.ndarray, temperature: float) -> int:
    """:func:`option_choose` called from Python, the agent as :func:`new_state`'s buffers."""
    arrays, work = state_views(floats, ints, bools)
    return option_choose(s, u, available, arrays, work, temperature)
