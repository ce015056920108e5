"""Tabular update rules of Option-Interruption and its baselines, one function per equation.

Notation follows Li et al. 2018 ("Learning to Interrupt"): ``π_Ω`` the meta-policy (Boltzmann over
preferences ``θ``), ``β_ω`` the termination of option ω (sigmoid of logits ``ϑ``), ``V_Ω`` the critic,
``γ`` the discount. Every function is compiled with numba and is the single implementation used by
both the plain Gymnasium path (:mod:`oi.agents`) and the fast experiment loops (:mod:`oi.runners.compiled`).
Functions that update take the table and modify the row in place.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Below this, ``exp`` rounds to 0.0: ``exp(-746) < 2**-1075``, under half the smallest subnormal.
EXP_ZERO = -746.0


@njit(cache=True)
def sigmoid(x: float) -> float:
    """Logistic function, numerically stable for large ``|x|``."""
    if x >= 0.0:
        return 1.0 / (1.0 + math.exp(-x))
    z = math.exp(x)
    return z / (1.0 + z)


@njit(cache=True)
def boltzmann(preferences: np.ndarray, mask: np.ndarray, temperature: float,
              out: np.ndarray) -> None:
    """Boltzmann distribution ``π(k) ∝ exp(h_k / T)`` over the entries where ``mask`` is true.

    Masked-out entries get probability 0 (an option outside its initiation set is never chosen).
    ``out`` holds ``h_k / T`` between the passes (each divided once; ``T = 1`` divides none: the
    same numbers, since ``x / 1 = x`` exactly).
    """
    unit = temperature == 1.0
    top = -np.inf
    for k in range(preferences.shape[0]):
        if mask[k]:
            x = preferences[k] if unit else preferences[k] / temperature
            out[k] = x
            if x > top:
                top = x
    total = 0.0
    for k in range(preferences.shape[0]):
        if mask[k]:
            # below EXP_ZERO, exp is 0 (libm's slow underflow path, at a low temperature often)
            gap = out[k] - top
            out[k] = 0.0 if gap < EXP_ZERO else math.exp(gap)
            total += out[k]
        else:
            out[k] = 0.0
    for k in range(preferences.shape[0]):
        out[k] /= total


@njit(cache=True)
def sample_categorical(probs: np.ndarray, u: float) -> int:
    """Inverse-CDF draw from ``probs`` with the uniform number ``u`` in [0, 1)."""
    cumulative = 0.0
    last = -1
    for k in range(probs.shape[0]):
        if probs[k] > 0.0:
            last = k
            cumulative += probs[k]
            if u < cumulative:
                return k
    return last


@njit(cache=True)
def td_error(r_t: float, v_t: float, v_tp1: float, gamma: float, terminal: bool) -> float:
    """One-step TD error ``δ_t = r_t + γ V(s_{t+1}) − V(s_t)``, with ``V(s_{t+1}) = 0`` if terminal."""
    return r_t + (0.0 if terminal else gamma * v_tp1) - v_t


@njit(cache=True)
def option_advantage(r_option: float, discount_tau: float, v_end: float, v_start: float,
                     terminal: bool) -> float:
    """The advantage of Eq. (6): ``R_{t:t+τ} + γ^τ V_Ω(s_{t+τ}) − V_Ω(s_t)``.

    Args:
        r_option: ``R_{t:t+τ}``, the discounted return accumulated over the option's τ steps.
        discount_tau: ``γ^τ``.
        v_end: ``V_Ω(s_{t+τ})`` (ignored when the option ended in a terminal state).
        v_start: ``V_Ω(s_t)``, at the state where the option was chosen.
        terminal: Whether ``s_{t+τ}`` is terminal.
    """
    return r_option + (0.0 if terminal else discount_tau * v_end) - v_start


@njit(cache=True)
def softmax_policy_gradient(preferences: np.ndarray, mask: np.ndarray, choice: int,
                            temperature: float, advantage: float, lr: float,
                            probs: np.ndarray) -> None:
    """Policy-gradient step on a Boltzmann row, Eq. (6): ``θ ← θ + α A ∇_θ ln π(choice)``.

    For ``π(k) ∝ exp(θ_k / T)``: ``∂ ln π(c) / ∂θ_k = (1[k = c] − π(k)) / T`` for available ``k``
    (unavailable entries are not part of the distribution and keep their value).
    """
    boltzmann(preferences, mask, temperature, probs)
    policy_gradient_step(preferences, mask, choice, temperature, advantage, lr, probs)


@njit(cache=True)
def policy_gradient_step(preferences: np.ndarray, mask: np.ndarray, choice: int,
                         temperature: float, advantage: float, lr: float,
                         probs: np.ndarray) -> None:
    """:func:`softmax_policy_gradient`'s step given ``probs``, the distribution
    :func:`boltzmann` gives ``preferences`` now (a caller that drew ``choice`` from them and has
    not changed the row since need not compute them again)."""
    step = lr * advantage
    unit = temperature == 1.0  # x / 1 = x exactly: the same numbers without the division
    for k in range(preferences.shape[0]):
        if mask[k]:
            indicator = 1.0 if k == choice else 0.0
            change = step * (indicator - probs[k])
            preferences[k] += change if unit else change / temperature


@njit(cache=True)
def termination_gradient(termination_logit: np.ndarray, index: int, advantage: float,
                         lr: float) -> None:
    """Termination step, Eq. (7): ``ϑ ← ϑ − α A ∇_ϑ β_ω(s)`` with ``β = σ(ϑ)``, ``∇β = β(1 − β)``.

    A positive advantage of continuing lowers the probability of terminating in ``s``. Eq. (7) uses
    ``A = δ_t`` at the state ``s_t`` the option acted from; Algorithm 1 uses ``A = R_i − V(s_i)``;
    the option-critic rule (Bacon et al. 2017) uses ``A = Q_Ω(s', ω) − V_Ω(s') + ξ`` at ``s'``.
    ``termination_logit[index]`` is ``ϑ_ω(s)``.
    """
    termination_step(termination_logit, index, advantage, lr, sigmoid(termination_logit[index]))


@njit(cache=True)
def termination_step(termination_logit: np.ndarray, index: int, advantage: float, lr: float,
                     beta: float) -> None:
    """Eq. (7) with ``∇β = β(1 − β)`` evaluated at a given ``β`` (Algorithm 1 accumulates its
    gradients at the values from before the option's updates)."""
    termination_logit[index] -= lr * advantage * beta * (1.0 - beta)


@njit(cache=True)
def critic_step(values: np.ndarray, index: int, error: float, lr: float) -> None:
    """Critic step ``V(s) ← V(s) + α_v (target − V(s))`` given ``error = target − V(s)``."""
    values[index] += lr * error


@njit(cache=True)
def upon_arrival_value(q_next: float, beta_next: float, v_next: float) -> float:
    """``U(s', ω) = (1 − β_ω(s')) Q_Ω(s', ω) + β_ω(s') V_Ω(s')`` (Bacon et al. 2017, Eq. 2)."""
    return (1.0 - beta_next) * q_next + beta_next * v_next


@njit(cache=True)
def expected_value(q_row: np.ndarray, probs: np.ndarray) -> float:
    """``V_Ω(s) = Σ_ω π_Ω(ω|s) Q_Ω(s, ω)`` (Sec. II of the paper)."""
    total = 0.0
    for k in range(q_row.shape[0]):
        total += probs[k] * q_row[k]
    return total


@njit(cache=True)
def max_value(q_row: np.ndarray) -> float:
    """``V(s) = max_ω Q_Ω(s, ω)``, the greedy state value of intra-option Q-learning (Sutton,
    Precup and Singh 1999), which Bacon et al.'s four-rooms code bootstraps from."""
    top = -np.inf
    for k in range(q_row.shape[0]):
        if q_row[k] > top:
            top = q_row[k]
    return top
