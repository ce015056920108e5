"""Divergence of a tabular agent: which learned table went non-finite, and which setting steps it.

The compiled loops and the Gymnasium-path agents check a few entries once per episode (the state
the episode ended from, where the last updates landed; :func:`oi_finite`, :func:`ac_finite`,
:func:`oc_finite`) and the whole tables at the end of a run; with a step size too large for the
task the values grow without bound, reach infinity within a few updates and turn to NaN, which
then spreads through every bootstrapped update. Training stops there with a
:class:`oi.errors.DivergenceError` naming the setting (:func:`divergence_error`), instead of
running every later episode to its step cap on NaN probabilities.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from oi.agents.tabular import kernels as K
from oi.errors import DivergenceError

#: For each method's learned table: what it is, and the step size that moves it (the critic's
#: tables first: where divergence starts).
TABLES: dict[str, tuple[tuple[str, str, str], ...]] = {
    "oi": (("V", "the critic V", "lr_critic"), ("Q", "the option values Q", "lr_option_value"),
           ("theta", "the meta-policy preferences theta", "lr_meta"),
           ("vartheta", "the termination logits vartheta", "lr_termination")),
    "oc": (("Q_omega", "the option values Q_omega", "lr_critic"),
           ("Q_U", "the option-action values Q_U", "lr_critic"),
           ("theta_intra", "the intra-option preferences theta_intra", "lr_intra"),
           ("vartheta", "the termination logits vartheta", "lr_termination")),
    "ac": (("V", "the critic V", "lr_critic"), ("theta", "the policy preferences theta", "lr_policy")),
}


@njit(cache=True)
def _row_finite(row: np.ndarray) -> bool:
    for value in row.flat:  # noqa: SIM110 - a loop numba compiles
        if not math.isfinite(value):
            return False
    return True


@njit(cache=True)
def oi_finite(arrays: K.OIArrays, s: int, s_start: int) -> bool:
    """Whether Option-Interruption's entries at ``s`` (the last state acted from) and the last
    option's start ``s_start`` are finite."""
    return (math.isfinite(arrays.V[s]) and _row_finite(arrays.theta[s_start])
            and _row_finite(arrays.vartheta[s]) and _row_finite(arrays.Q[s]))


@njit(cache=True)
def ac_finite(theta: np.ndarray, V: np.ndarray, s: int) -> bool:
    """Whether Actor-Critic's entries at ``s`` are finite."""
    return math.isfinite(V[s]) and _row_finite(theta[s])


@njit(cache=True)
def oc_finite(Q_omega: np.ndarray, Q_U: np.ndarray, theta_intra: np.ndarray,
              vartheta: np.ndarray, s: int) -> bool:
    """Whether Option-Critic's entries at ``s`` are finite."""
    return (_row_finite(Q_omega[s]) and _row_finite(Q_U[s]) and _row_finite(theta_intra[s])
            and _row_finite(vartheta[s]))


def divergence_error(method: str, config: Any, arrays: dict[str, np.ndarray],
                     where: str) -> DivergenceError:
    """The error of a run that diverged ``where`` (e.g. ``"in episode 12"``): it names the
    tables that hold NaN or infinity and the step size of the first of them, with its value."""
    key = "oi" if method in ("oi", "noint") else method
    bad = [(what, setting) for name, what, setting in TABLES[key]
           if name in arrays and not np.isfinite(arrays[name]).all()]
    if bad:
        names = [what for what, _ in bad]
        tables = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
        setting = bad[0][1]
        return DivergenceError(
            f"training diverged: {tables} became non-finite (NaN or infinite) {where}; lower "
            f"{setting} (now {getattr(config, setting):g})")
    return DivergenceError(
        f"training diverged: the choice probabilities became non-finite {where}; lower the step "
        f"sizes or raise temperature (now {getattr(config, 'temperature', math.nan):g})")


def check_finite(method: str, config: Any, arrays: dict[str, np.ndarray], where: str) -> None:
    """Raise :func:`divergence_error` if any learned table holds NaN or infinity."""
    if not all(np.isfinite(a).all() for a in arrays.values()):
        raise divergence_error(method, config, arrays, where)
