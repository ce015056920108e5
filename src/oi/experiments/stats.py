"""Statistics over independent runs: means and first-crossing episodes with bootstrap intervals,
per-episode bands (normal or Student-t), and the Welch interval of a difference of means."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def first_below(curve: np.ndarray, threshold: float) -> int:
    """Index of the first episode whose value is below ``threshold``; ``len(curve)`` if none."""
    below = np.flatnonzero(curve < threshold)
    return int(below[0]) if below.size else int(curve.shape[0])


@dataclass(frozen=True)
class Estimate:
    """A statistic with a 95% bootstrap interval over runs."""

    value: float
    low: float
    high: float

    def as_dict(self, digits: int = 2) -> dict[str, float]:
        """``{"mean", "ci95_low", "ci95_high"}`` rounded to ``digits``."""
        return {"mean": round(self.value, digits), "ci95_low": round(self.low, digits),
                "ci95_high": round(self.high, digits)}


def bootstrap_indices(n_runs: int, n_resamples: int, rng: np.random.Generator) -> np.ndarray:
    """``int[n_resamples, n_runs]``: runs drawn with replacement."""
    return rng.integers(0, n_runs, size=(n_resamples, n_runs))


def mean_estimate(values: np.ndarray, indices: np.ndarray) -> Estimate:
    """Mean over runs of ``values`` (one per run) with a percentile bootstrap interval."""
    boot = values[indices].mean(axis=1)
    low, high = np.percentile(boot, [2.5, 97.5])
    return Estimate(float(values.mean()), float(low), float(high))


def first_below_estimate(lengths: np.ndarray, threshold: float, indices: np.ndarray) -> Estimate:
    """First episode at which the run-averaged curve of ``lengths[runs, episodes]`` is below
    ``threshold``, with a percentile bootstrap interval (resampling whole runs)."""
    value = first_below(lengths.mean(axis=0), threshold)
    boot = np.array([first_below(lengths[idx].mean(axis=0), threshold) for idx in indices])
    low, high = np.percentile(boot, [2.5, 97.5])
    return Estimate(float(value), float(np.floor(low)), float(np.ceil(high)))


def mean_band(lengths: np.ndarray, *, student: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-episode ``(mean, low, high)`` over the runs of ``lengths[runs, episodes]``: a 95% band,
    mean ± 1.96 s.e. (the normal approximation, for many runs), or with ``student`` mean ± the
    Student-t quantile of ``runs - 1`` degrees of freedom x s.e. (for a few runs); low = high =
    mean with one run."""
    mean = lengths.mean(axis=0)
    n = lengths.shape[0]
    if n < 2:
        return mean, mean.copy(), mean.copy()
    se = lengths.std(axis=0, ddof=1) / np.sqrt(n)
    z = t_quantile(n - 1) if student else 1.96
    return mean, mean - z * se, mean + z * se


#: Two-sided 95% quantiles of Student's t for 1 to 30 degrees of freedom.
_T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
         2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
         2.060, 2.056, 2.052, 2.048, 2.045, 2.042)


def t_quantile(df: float) -> float:
    """Student's t two-sided 95% quantile at ``df`` degrees of freedom (a fractional ``df``, as
    Welch's, is rounded down; past 30, the Cornish-Fisher expansion around 1.96)."""
    if df < 1:
        raise ValueError(f"degrees of freedom must be at least 1, got {df}")
    if df < len(_T975) + 1:
        return _T975[int(df) - 1]
    z = 1.959964
    return z + (z**3 + z) / (4 * df) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2)


def gap_interval(oi_curves: np.ndarray, ac_curves: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` per episode of the 95% Welch interval of ``mean(AC) − mean(OI)`` from
    ``curves[runs, episodes]`` of each agent (the point itself with one run of either)."""
    gap = ac_curves.mean(axis=0) - oi_curves.mean(axis=0)
    n_oi, n_ac = oi_curves.shape[0], ac_curves.shape[0]
    if n_oi < 2 or n_ac < 2:
        return gap.copy(), gap.copy()
    v_oi = oi_curves.var(axis=0, ddof=1) / n_oi
    v_ac = ac_curves.var(axis=0, ddof=1) / n_ac
    se = np.sqrt(v_oi + v_ac)
    with np.errstate(invalid="ignore", divide="ignore"):
        df = (v_oi + v_ac) ** 2 / (v_oi**2 / (n_oi - 1) + v_ac**2 / (n_ac - 1))
    half = np.array([t_quantile(d) if np.isfinite(d) else 0.0 for d in np.maximum(df, 1.0)]) * se
    return gap - half, gap + half


def moving_average(values: np.ndarray, window: int) -> np.ndarray:
    """Centred moving average along the last axis over ``window`` episodes; near the ends the
    window shrinks to the episodes there are (so the first episodes are not dragged down by
    later ones more than ``window // 2`` episodes away)."""
    if window <= 1:
        return values.astype(float)
    n = values.shape[-1]
    half = window // 2
    cumulative = np.concatenate([np.zeros((*values.shape[:-1], 1)),
                                 np.cumsum(values, axis=-1, dtype=float)], axis=-1)
    lo = np.clip(np.arange(n) - half, 0, n)
    hi = np.clip(np.arange(n) + (window - half), 0, n)
    return (cumulative[..., hi] - cumulative[..., lo]) / (hi - lo)
