"""Expected information gain of a scan on a predicted map (compiled, numba).

:func:`oi.planning.kernels.optimistic_gain` counts the unknown pixels an all-round scan from a pose
would see if every unknown pixel were free. With a map predictor (Shrestha et al. 2019, "Learned
map prediction for enhanced mobile robot exploration") each unknown pixel has a probability of
being free instead, and the gain becomes an expectation: a beam reaches an unknown pixel only if
every pixel before it on the beam is free, so the pixel's share of the expected gain is

    P(pixel free) x prod over the unknown pixels before it on the beam of P(free)

(pixels independent given the prediction; known free pixels let the beam through, known
obstacles and the grid's edge end it, as in :func:`optimistic_gain`). The gain is the expected
number of *free* pixels the scan would newly see, the quantity coverage counts. A pixel reached by
several beams counts once, with the largest of its beams' values (the beam most likely to reach
it). With every probability 1 this is exactly :func:`optimistic_gain`; a "hard" prediction
(probabilities 0 or 1, a threshold on the predicted occupancy) gives the optimistic gain on the
map whose predicted walls block.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def expected_gain(  # type: ignore[no-untyped-def]
    known, free_value, unknown_value, free_prob, row, col, d_row, d_col, skip, start, end, stamp, mark, best,
    cutoff,
):
    """Expected free pixels newly seen by a scan from ``(row, col)`` (see the module docstring).

    Args:
        known: ``uint8[H, W]`` known map.
        free_value, unknown_value: The values of known free and unknown space (any other value
            is a known obstacle).
        free_prob: ``float64[H, W]`` probability that each pixel is free (read at unknown pixels
            only).
        row, col: The scan's pose.
        d_row, d_col, skip, start, end: The ray tree ``[start, end)`` of the scan
            (:class:`oi.envs.exploration.raycast.RayTree`).
        stamp: ``int64[H, W]`` marks of counted pixels (pass a ``mark`` not yet in it).
        best: ``float64[H, W]`` scratch: the value counted for each pixel stamped ``mark``.
        cutoff: A beam stops once its probability of going on is at most this (0: only where it
            is surely blocked, which keeps the all-free case exact).

    Returns:
        The expected gain, pixels (a float).
    """
    h, w = known.shape
    gain = 0.0
    if known[row, col] == unknown_value:
        stamp[row, col] = mark
        best[row, col] = free_prob[row, col]
        gain += free_prob[row, col]
    depth = 0
    n = end - start
    stack_end = np.empty(n + 1, dtype=np.int64)  # end of the subtree of each open node on the path
    stack_t = np.empty(n + 1, dtype=np.float64)  # probability the beam gets past that node
    i = start
    while i < end:
        while depth > 0 and stack_end[depth - 1] <= i:
            depth -= 1
        t = stack_t[depth - 1] if depth > 0 else 1.0
        r = row + d_row[i]
        c = col + d_col[i]
        if r < 0 or c < 0 or r >= h or c >= w:
            i = skip[i]
            continue
        v = known[r, c]
        if v == unknown_value:
            p = free_prob[r, c]
            value = t * p
            if stamp[r, c] != mark:
                stamp[r, c] = mark
                best[r, c] = value
                gain += value
            elif value > best[r, c]:
                gain += value - best[r, c]
                best[r, c] = value
            t = value
        elif v != free_value:
            i = skip[i]
            continue
        if t <= cutoff:
            i = skip[i]
            continue
        if skip[i] > i + 1:  # the node has children: they see through it with probability t
            stack_end[depth] = skip[i]
            stack_t[depth] = t
            depth += 1
        i += 1
    return gain


@njit(cache=True)
def expected_gains_at(  # type: ignore[no-untyped-def]
    known, free_value, unknown_value, free_prob, cells, d_row, d_col, skip, start, end, stamp, first_mark,
    best, cutoff,
):
    """``float64[k]``: :func:`expected_gain` from each of ``cells`` (``int64[k, 2]``), marks
    ``first_mark + q``."""
    out = np.empty(cells.shape[0], dtype=np.float64)
    for q in range(cells.shape[0]):
        out[q] = expected_gain(
            known, free_value, unknown_value, free_prob, cells[q, 0], cells[q, 1], d_row, d_col, skip, start,
            end, stamp, first_mark + q, best, cutoff,
        )
    return out


class ExpectedGainScratch:
    """Reusable marking arrays for :func:`expected_gain` (so that no call allocates a map)."""

    def __init__(self) -> None:
        self._stamp = np.zeros((0, 0), dtype=np.int64)
        self._best = np.zeros((0, 0), dtype=np.float64)
        self._next = 1

    def marks(self, shape: tuple[int, int], count: int) -> tuple[np.ndarray, np.ndarray, int]:
        """The stamp and value arrays of ``shape`` and the first of ``count`` fresh marks."""
        if self._stamp.shape != shape:
            self._stamp = np.zeros(shape, dtype=np.int64)
            self._best = np.zeros(shape, dtype=np.float64)
            self._next = 1
        first = self._next
        self._next += count
        return self._stamp, self._best, first


def expected_gains(
    known: np.ndarray,
    free_value: int,
    unknown_value: int,
    free_prob: np.ndarray,
    cells: np.ndarray,
    scan: tuple[np.ndarray, np.ndarray, np.ndarray],
    scratch: ExpectedGainScratch | None = None,
    cutoff: float = 0.0,
) -> np.ndarray:
    """``float64[k]``: the expected gain (pixels) of an all-round scan from each of ``cells``.

    Args:
        known: ``uint8[H, W]`` known map.
        free_value, unknown_value: Its values of free and unknown space.
        free_prob: ``float[H, W]`` probability that each pixel is free (used at unknown pixels).
        cells: ``int[k, 2]`` poses.
        scan: ``(d_row, d_col, skip)`` the all-round ray tree (:attr:`RobotView.scan`).
        scratch: Reused marking arrays (a fresh one by default).
        cutoff: Where a beam stops (see :func:`expected_gain`).

    Raises:
        ValueError: ``free_prob`` not of the map's shape, or ``cutoff`` outside ``[0, 1)``.
    """
    if free_prob.shape != known.shape:
        raise ValueError(f"free_prob of shape {free_prob.shape} does not fit the known map {known.shape}")
    if not 0.0 <= cutoff < 1.0:
        raise ValueError(f"cutoff must be in [0, 1), got {cutoff!r}")
    scratch = scratch if scratch is not None else ExpectedGainScratch()
    cells = np.ascontiguousarray(cells, dtype=np.int64).reshape(-1, 2)
    d_row, d_col, skip = scan
    stamp, best, first = scratch.marks(known.shape, len(cells))
    return expected_gains_at(  # type: ignore[no-any-return]
        known, free_value, unknown_value, np.ascontiguousarray(free_prob, dtype=np.float64), cells, d_row,
        d_col, skip, 0, d_row.shape[0], stamp, first, best, float(cutoff),
    )
