"""Compiled per-step logic of the tabular Actor-Critic baseline."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from oi.learn.tabular import (
    boltzmann,
    critic_step,
    policy_gradient_step,
    sample_categorical,
    softmax_policy_gradient,
    td_error,
)


class ACParameters(NamedTuple):
    """Actor-Critic's hyperparameters (:class:`oi.agents.config.ActorCriticConfig`).

    Attributes:
        lr_policy: ``α_θ``, the policy gradient's step.
        lr_critic: ``α_v``, the critic's step.
        gamma: ``γ``.
        temperature: ``T`` of the Boltzmann policy.
    """

    lr_policy: float
    lr_critic: float
    gamma: float
    temperature: float


@njit(cache=True, inline="always")
def ac_act(s: int, u: float, theta: np.ndarray, all_actions: np.ndarray, temperature: float,
           aprobs: np.ndarray) -> int:
    """Actor-Critic: draw a primitive action from the Boltzmann policy."""
    boltzmann(theta[s], all_actions, temperature, aprobs)
    return sample_categorical(aprobs, u)


@njit(cache=True, inline="always")
def ac_observe(s: int, a: int, r: float, s_next: int, terminated: bool, theta: np.ndarray,
               V: np.ndarray, all_actions: np.ndarray, p: ACParameters, aprobs: np.ndarray,
               acted: bool) -> None:
    """Actor-Critic: ``δ = r + γV(s') − V(s)``; ``V(s) += α_v δ``; ``θ_s += α_θ δ ∇ ln π(a|s)``.

    ``acted``: ``aprobs`` still hold ``π(·|s)`` as :func:`ac_act` left them in ``s`` (the critic's
    step does not change ``θ``), so the gradient does not compute them again.
    """
    delta = td_error(r, V[s], V[s_next], p.gamma, terminated)
    critic_step(V, s, delta, p.lr_critic)
    if acted:
        policy_gradient_step(theta[s], all_actions, a, p.temperature, delta, p.lr_policy, aprobs)
    else:
        softmax_policy_gradient(theta[s], all_actions, a, p.temperature, delta, p.lr_policy,
                                aprobs)


@njit(cache=True, inline="always")
def unpack_ac(v: np.ndarray) -> ACParameters:
    """:class:`ACParameters` from :func:`oi.agents.tabular.kernels.pack_parameters`' vector."""
    return ACParameters(v[0], v[1], v[2], v[3])


@njit(cache=True)
def ac_observe_packed(s: int, a: int, r: float, s_next: int, terminated: bool,
                      theta: np.ndarray, V: np.ndarray, all_actions: np.ndarray,
                      packed: np.ndarray, aprobs: np.ndarray, acted: bool) -> None:
    """:func:`ac_observe` called from Python, its parameters packed."""
    ac_observe(s, a, r, s_next, terminated, theta, V, all_actions, unpack_ac(packed), aprobs,
               acted)
