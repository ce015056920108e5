"""Optimistic gains kept exact across changes of the known map, without rescanning.

:class:`oi.planning.targets.FrontierPlanner` caches each pose's optimistic gain per pixel
(:mod:`oi.planning.frame`) and used to forget every cached gain within the scan's reach of a
changed box, so that the gains of the candidates near the robot (most of them, at every step)
were scanned afresh at every step. A :class:`GainCache` also keeps, for each cached pose, the
pixels its scan counted (the unknown pixels an optimistic scan from it sees, as a window around
the pose: the ``seen`` marks :func:`oi.planning.frame.flat_gain` leaves), and updates a cached
gain from the changes themselves:

* a changed pixel that was unknown and that the pose's scan did not count was not reached by any
  beam (an unknown pixel a beam reaches is counted), so whatever it became, no beam of the pose
  changes: the gain stays;
* a counted unknown pixel that became free: free and unknown pixels both let a beam through, so
  the beams reach the same pixels and the gain is one less (the pixel is no longer counted);
* anything else (a counted unknown pixel became an obstacle and may hide what lay behind it, a
  known pixel changed, a pixel became unknown again after a restored snapshot): the cached gain
  is forgotten and computed afresh when next asked for, as before.

So every gain read from the cache is the one a fresh scan gives (``tests/planning/test_gain_cache.py``
compares them along whole episodes, and the planner's targets with :func:`frontier_targets`
computed from scratch).

The kernels:

* :func:`sync_changes`: :func:`oi.planning.frame.sync_into` that also lists the known map's
  changed pixels (flat frame indices) and their old values;
* :func:`refresh_tracked`: :func:`oi.planning.frame.refresh` with the gain cache updated from
  those changes as above instead of cleared;
* :func:`tracked_gains`, :func:`tracked_gain`: :func:`oi.planning.frame.candidate_gains` and
  :func:`oi.planning.frame.cached_gain` that keep the counted pixels of each gain they compute.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from oi.planning.frame import flat_gain
from oi.planning.kernels import update_frontier, update_unsafe

#: Most poses whose counted pixels are kept (a window of ``side * side`` bytes each); a gain
#: computed beyond that is cached as before, and forgotten at the next change within reach.
MAX_TRACKED: int = 4096


class GainCache:
    """The counted pixels of the cached gains of one frame (see the module docstring).

    Attributes:
        slots: ``int64[H, W]`` (frame): the pool row holding pose ``(r, c)``'s counted pixels,
            ``-1`` where none is kept.
        pool: ``uint8[n, side * side]``: the rows.
        free: ``int64[n]``: a stack of the free rows, ``top[0]`` of them.
        top: ``int64[1]``.
        changed, old: ``int64[H * W]``, ``uint8[H * W]``: scratch for :func:`sync_changes`.
    """

    def __init__(self, shape: tuple[int, int], side: int) -> None:
        self.side = side
        self.slots = np.full(shape, -1, dtype=np.int64)
        self.pool = np.zeros((0, side * side), dtype=np.uint8)
        self.free = np.zeros(0, dtype=np.int64)
        self.top = np.zeros(1, dtype=np.int64)
        self.changed = np.zeros(shape[0] * shape[1], dtype=np.int64)
        self.old = np.zeros(shape[0] * shape[1], dtype=np.uint8)

    def reserve(self, count: int) -> None:
        """At least ``count`` free rows (fewer where :data:`MAX_TRACKED` would be passed)."""
        have = int(self.top[0])
        if have >= count:
            return
        n = self.pool.shape[0]
        grow = min(max(count - have, n, 64), MAX_TRACKED - n)
        if grow <= 0:
            return
        self.pool = np.concatenate([self.pool, np.zeros((grow, self.pool.shape[1]), dtype=np.uint8)])
        free = np.empty(n + grow, dtype=np.int64)
        free[:have] = self.free[:have]
        free[have: have + grow] = np.arange(n + grow - 1, n - 1, -1, dtype=np.int64)
        self.free = free
        self.top[0] = have + grow


@njit(cache=True)
def sync_changes(known, known_copy, trail, trail_copy, pad, row_lo, row_hi, col_lo, col_hi, changed, old):  # type: ignore[no-untyped-def]
    """:func:`oi.planning.frame.sync_into` (the same copies, the same box), also listing each
    known-map pixel that changed: its flat index on the frame in ``changed`` and its value before
    in ``old``.

    Returns:
        ``(row_lo, row_hi, col_lo, col_hi, count)``: the box on the frame (``(0, 0, 0, 0)`` when
        nothing differed) and how many known-map pixels changed.
    """
    h, w = known.shape
    fw = known_copy.shape[1]
    r0, r1, c0, c1 = 1 << 40, 0, 1 << 40, 0
    n = 0
    for r in range(max(row_lo, 0), min(row_hi, h)):
        for c in range(max(col_lo, 0), min(col_hi, w)):
            v = known[r, c]
            was = known_copy[r + pad, c + pad]
            if v != was or trail[r, c] != trail_copy[r + pad, c + pad]:
                if v != was:
                    changed[n] = (r + pad) * fw + c + pad
                    old[n] = was
                    n += 1
                known_copy[r + pad, c + pad] = v
                trail_copy[r + pad, c + pad] = trail[r, c]
                r0 = min(r0, r + pad)
                r1 = max(r1, r + pad + 1)
                c0 = min(c0, c + pad)
                c1 = max(c1, c + pad + 1)
    if r0 >= r1:
        return 0, 0, 0, 0, 0
    return r0, r1, c0, c1, n


@njit(cache=True)
def refresh_tracked(known, free_value, unknown_value, trail, half_widths, unsafe, frontier, gain_map, reach,  # type: ignore[no-untyped-def]
                    row_lo, row_hi, col_lo, col_hi, changed, old, count, slots, pool, free, top):
    """:func:`oi.planning.frame.refresh` (without bounds), the cached gains within ``reach`` of
    the box updated from the ``count`` changes of :func:`sync_changes` (the module docstring's
    rules) instead of forgotten; a gain without counted pixels is forgotten (``-1``)."""
    if row_lo >= row_hi:
        return
    k = half_widths.shape[0] // 2
    update_unsafe(unsafe, known, free_value, trail, half_widths, row_lo - k, row_hi + k, col_lo - k,
                  col_hi + k)
    update_frontier(frontier, known, free_value, unknown_value, row_lo - 1, row_hi + 1, col_lo - 1,
                    col_hi + 1)
    h, w = gain_map.shape
    side2 = pool.shape[1]
    side = 1
    while side * side < side2:
        side += 1
    half = side // 2
    for r in range(max(row_lo - reach, 0), min(row_hi + reach, h)):
        for c in range(max(col_lo - reach, 0), min(col_hi + reach, w)):
            g = gain_map[r, c]
            if g < 0:
                continue
            s = slots[r, c]
            if s < 0:
                gain_map[r, c] = -1
                continue
            keep = True
            for q in range(count):
                x = changed[q]
                dr = x // w - r
                dc = x % w - c
                if dr < -half or dr > half or dc < -half or dc > half:
                    continue
                if old[q] != unknown_value:  # a known pixel changed: scan afresh
                    keep = False
                    break
                li = (dr + half) * side + dc + half
                if pool[s, li] == 0:  # not reached by the pose's beams: nothing changes
                    continue
                if known[x // w, x % w] == free_value:  # counted, now free: the same beams
                    pool[s, li] = 0
                    g -= 1
                else:  # counted, now an obstacle (it may hide what lay behind it)
                    keep = False
                    break
            if keep:
                gain_map[r, c] = g
            else:
                gain_map[r, c] = -1
                slots[r, c] = -1
                free[top[0]] = s
                top[0] += 1


@njit(cache=True)
def tracked_gain(known, free_value, unknown_value, gain_map, slots, pool, free, top, row, col, offset, local,  # type: ignore[no-untyped-def]
                 skip, seen, limit):
    """:func:`oi.planning.frame.cached_gain` (the same value, the same caching), a computed
    gain's counted pixels kept in a free pool row when one is left (``seen`` is the scratch
    otherwise)."""
    g = gain_map[row, col]
    if g >= 0:
        return g
    if limit >= 0 and g <= -2 and -g - 2 <= limit:
        return -g - 2
    w = gain_map.shape[1]
    if top[0] > 0:
        s = free[top[0] - 1]
        g = flat_gain(known, free_value, unknown_value, row * w + col, offset, local, skip, pool[s], limit)
        if limit < 0 or g <= limit:
            gain_map[row, col] = g
            old = slots[row, col]
            if old >= 0:  # (not expected: a pose with a row has a cached gain) give it back
                free[top[0] - 1] = old
            else:
                top[0] -= 1
            slots[row, col] = s
        return g
    g = flat_gain(known, free_value, unknown_value, row * w + col, offset, local, skip, seen, limit)
    if limit < 0 or g <= limit:
        gain_map[row, col] = g
    return g


@njit(cache=True)
def tracked_gains(known, free_value, unknown_value, gain_map, slots, pool, free, top, cells, offset, local,  # type: ignore[no-untyped-def]
                  skip, seen):
    """``int64[k]``: :func:`tracked_gain` (exact) of each of ``cells`` (frame poses)."""
    out = np.empty(cells.shape[0], dtype=np.int64)
    for q in range(cells.shape[0]):
        out[q] = tracked_gain(known, free_value, unknown_value, gain_map, slots, pool, free, top, cells[q, 0],
                              cells[q, 1], offset, local, skip, seen, -1)
    return out
