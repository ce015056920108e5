"""Optimistic gains kept exact across changes of the known map, without rescanning.

:class:`oi.planning.targets.FrontierPlanner` caches each pose's optimistic gain per pixel
(:mod:`oi.planning.frame`) and used to forget every cached gain within the scan's reach of a
changed box, so that the gains of the candidates near the robot (most of them, at every step)
were scanned afresh at every step. A :class:`GainCache` also keeps, for each cached pose, the
pixels its scan counted (the unknown pixels an optimistic scan from it sees, as a window around
the pose: which nodes of the ray tree its scan reached, and how many reached nodes fall on each
pixel of the window around the pose), and updates a cached gain from the changes themselves. In
an episode a pixel changes only from unknown to known (free or obstacle), and free and unknown
pixels both let a beam through, so:

* a changed pixel no reached node falls on changes no beam of the pose (its nodes were not
  reached, whatever it became): nothing happens;
* a reached pixel that became an obstacle stops the beams through it: the nodes below each of
  its reached nodes (its subtree) are no longer reached, and a pixel whose last reached node
  goes was counted if it was unknown before the change: one less;
* a reached pixel that was unknown and is still reached (it became free, or an obstacle that
  still stops beams at itself) is no longer unknown: one less;
* a pixel that was already known changed (a moment restored from a snapshot takes the map
  back): the cached gain is forgotten and computed afresh when next asked for, as before.

Keeping a pose's gain up to date costs work at every change within its reach, which pays where
the gains are asked for at every step (the planner options' masks) and not where they are asked
for only now and then (an explorer alone, at its decisions): the planner tracks the gains it
computes, and updates them at a change, only where the targets were asked for at each of the
moments just before (:data:`oi.planning.targets.TRACK_AFTER` of them); otherwise it forgets them
as before.

So every gain read from the cache is the one a fresh scan gives (``tests/planning/test_gain_cache.py``
compares them along whole episodes, and the planner's targets with :func:`frontier_targets`
computed from scratch).

The kernels:

* :func:`sync_changes`: :func:`oi.planning.frame.sync_into` that also lists the known map's
  changed pixels (flat frame indices) and their old values;
* :func:`refresh_tracked`: :func:`oi.planning.frame.refresh` with the gain cache updated from
  those changes as above instead of cleared;
* :func:`tracked_scan`: :func:`oi.planning.frame.flat_gain` recording what it reached;
* :func:`tracked_gains`, :func:`tracked_gain`: :func:`oi.planning.frame.candidate_gains` and
  :func:`oi.planning.frame.cached_gain` that keep what each scan they make reached.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from oi.planning.frame import flat_gain, update_masks

#: Most poses whose reached nodes are kept (a byte per tree node and per window pixel each, about
#: 15 kB with the default laser); a gain computed beyond that is cached as before, and forgotten
#: at the next change within reach.
MAX_TRACKED: int = 1024


class GainCache:
    """What the cached gains of one frame reached (see the module docstring).

    Attributes:
        slots: ``int64[H, W]`` (frame): the pool row of pose ``(r, c)``, ``-1`` where none is kept.
        counts: ``uint8[n, side * side]``: per row, the reached tree nodes on each window pixel
            (the origin counts one).
        nodes: ``uint8[n, nodes]``: per row, 1 where a tree node was reached.
        free: ``int64[n]``: a stack of the free rows, ``top[0]`` of them.
        top: ``int64[1]``.
        by_pixel, by_pixel_start: the tree's nodes grouped by window pixel (those on pixel ``q``
            are ``by_pixel[by_pixel_start[q]: by_pixel_start[q + 1]]``).
        changed, old: ``int64[H * W]``, ``uint8[H * W]``: scratch for :func:`sync_changes`.
        old_at: ``int16[H * W]``: scratch of :func:`refresh_tracked` (``-1`` between calls).
    """

    def __init__(self, shape: tuple[int, int], local: np.ndarray, side: int) -> None:
        self.side = side
        self.local = local
        self.slots = np.full(shape, -1, dtype=np.int64)
        self.counts = np.zeros((0, side * side), dtype=np.uint8)
        self.nodes = np.zeros((0, local.shape[0]), dtype=np.uint8)
        self.free = np.zeros(0, dtype=np.int64)
        self.top = np.zeros(1, dtype=np.int64)
        self.by_pixel = np.argsort(local, kind="stable").astype(np.int64)
        starts = np.searchsorted(local[self.by_pixel], np.arange(side * side + 1))
        self.by_pixel_start = starts.astype(np.int64)
        self.changed = np.zeros(shape[0] * shape[1], dtype=np.int64)
        self.old = np.zeros(shape[0] * shape[1], dtype=np.uint8)
        self.old_at = np.full(shape[0] * shape[1], -1, dtype=np.int16)

    def fits(self, shape: tuple[int, int], local: np.ndarray, side: int) -> bool:
        """Whether this cache serves a frame of ``shape`` and a tree of ``local`` and ``side``."""
        return (self.slots.shape == shape and self.side == side and self.local.shape == local.shape
                and bool(np.array_equal(self.local, local)))

    def clear(self) -> None:
        """Forget every pose (a new episode); the rows are kept for reuse."""
        self.slots.fill(-1)
        n = self.counts.shape[0]
        self.free[:] = np.arange(n - 1, -1, -1, dtype=np.int64)
        self.top[0] = n

    def reserve(self, count: int) -> None:
        """Rows for the pool: all :data:`MAX_TRACKED` of them at the first call (zeroed memory, so
        that only the rows used are touched); ``count`` is the number needed now."""
        if self.counts.shape[0] or count <= 0:
            return
        n = MAX_TRACKED
        self.counts = np.zeros((n, self.counts.shape[1]), dtype=np.uint8)
        self.nodes = np.zeros((n, self.nodes.shape[1]), dtype=np.uint8)
        self.free = np.arange(n - 1, -1, -1, dtype=np.int64)
        self.top[0] = n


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
def tracked_scan(known, free_value, unknown_value, base, offset, local, skip, counts, nodes):  # type: ignore[no-untyped-def]
    """:func:`oi.planning.frame.flat_gain` (exact, the same value), recording the reached nodes
    in ``nodes`` and the reached nodes per window pixel in ``counts`` (both cleared here)."""
    side2 = counts.shape[0]
    for q in range(side2):
        counts[q] = 0
    end = offset.shape[0]
    for q in range(end):
        nodes[q] = 0
    counts[side2 // 2] = 1  # the origin, always reached
    gain = 1 if known[base] == unknown_value else 0
    i = 0
    while i < end:
        nodes[i] = 1
        q = local[i]
        v = known[base + offset[i]]
        if v == unknown_value:
            if counts[q] == 0:
                gain += 1
            counts[q] += 1
            i += 1
        elif v == free_value:
            counts[q] += 1
            i += 1
        else:
            counts[q] += 1
            i = skip[i]
    return gain


@njit(cache=True)
def refresh_tracked(known, free_value, unknown_value, trail, half_widths, unsafe, frontier,  # type: ignore[no-untyped-def]
                    gain_map, reach, row_lo, row_hi, col_lo, col_hi, changed, old, count, slots, counts,
                    nodes, free, top, offset, local, skip, by_pixel, by_pixel_start, old_at, track):
    """:func:`oi.planning.frame.refresh` (without bounds), the cached gains within ``reach`` of
    the box updated from the ``count`` changes of :func:`sync_changes` (the module docstring's
    rules) instead of forgotten; a gain without a pool row, or every gain when not ``track``, is
    forgotten (``-1``; its row freed)."""
    if row_lo >= row_hi:
        return
    update_masks(known, free_value, unknown_value, trail, half_widths, unsafe, frontier, row_lo,
                 row_hi, col_lo, col_hi)
    h, w = gain_map.shape
    if not track:  # forget, as refresh does (and free the rows)
        for r in range(max(row_lo - reach, 0), min(row_hi + reach, h)):
            for c in range(max(col_lo - reach, 0), min(col_hi + reach, w)):
                if gain_map[r, c] >= 0:
                    gain_map[r, c] = -1
                    s = slots[r, c]
                    if s >= 0:
                        slots[r, c] = -1
                        free[top[0]] = s
                        top[0] += 1
        return
    flat = known.reshape(-1)
    side2 = counts.shape[1]
    side = 1
    while side * side < side2:
        side += 1
    half = side // 2
    crow = np.empty(count, dtype=np.int64)  # row-major, as sync_changes lists them
    ccol = np.empty(count, dtype=np.int64)
    any_known = False
    n_block = 0
    for q in range(count):
        crow[q] = changed[q] // w
        ccol[q] = changed[q] % w
        old_at[changed[q]] = old[q]
        any_known = any_known or old[q] != unknown_value
        v = flat[changed[q]]
        if v != free_value and v != unknown_value:
            n_block += 1
    block = np.empty(n_block, dtype=np.int64)  # the changes to an obstacle, in order
    brow = np.empty(n_block, dtype=np.int64)
    n_block = 0
    for q in range(count):
        v = flat[changed[q]]
        if v != free_value and v != unknown_value:
            block[n_block] = q
            brow[n_block] = crow[q]
            n_block += 1
    for r in range(max(row_lo - reach, 0), min(row_hi + reach, h)):
        q_lo = np.searchsorted(crow, r - half)  # the changes on the window's rows
        q_hi = np.searchsorted(crow, r + half + 1)
        b_lo = np.searchsorted(brow, r - half)
        b_hi = np.searchsorted(brow, r + half + 1)
        for c in range(max(col_lo - reach, 0), min(col_hi + reach, w)):
            g = gain_map[r, c]
            if g < 0:
                continue
            s = slots[r, c]
            keep = s >= 0
            if keep and any_known:
                for q in range(q_lo, q_hi):  # a known pixel changed within reach: scan afresh
                    dc = ccol[q] - c
                    if -half <= dc <= half and old[q] != unknown_value:
                        keep = False
                        break
            if not keep:
                gain_map[r, c] = -1
                if s >= 0:
                    slots[r, c] = -1
                    free[top[0]] = s
                    top[0] += 1
                continue
            base = r * w + c
            for t0 in range(b_lo, b_hi):  # new obstacles stop the beams through them
                q = block[t0]
                dr, dc = crow[q] - r, ccol[q] - c
                if not -half <= dc <= half:
                    continue
                li = (dr + half) * side + dc + half
                if counts[s, li] == 0:
                    continue
                for t in range(by_pixel_start[li], by_pixel_start[li + 1]):
                    i = by_pixel[t]
                    if nodes[s, i] == 0:
                        continue
                    for j in range(i + 1, skip[i]):
                        if nodes[s, j] == 0:
                            continue
                        nodes[s, j] = 0
                        lj = local[j]
                        counts[s, lj] -= 1
                        if counts[s, lj] == 0:
                            y = base + offset[j]
                            was = old_at[y] if old_at[y] >= 0 else flat[y]
                            if was == unknown_value:
                                g -= 1
            for q in range(q_lo, q_hi):  # reached pixels that were unknown are known now
                dr, dc = crow[q] - r, ccol[q] - c
                if -half <= dc <= half and counts[s, (dr + half) * side + dc + half] > 0:
                    g -= 1
            gain_map[r, c] = g
    for q in range(count):
        old_at[changed[q]] = -1


@njit(cache=True)
def tracked_gain(known, free_value, unknown_value, gain_map, slots, counts, nodes, free, top, row, col,  # type: ignore[no-untyped-def]
                 offset, local, skip, seen, limit, track=True):
    """:func:`oi.planning.frame.cached_gain` (the same value, the same caching): with ``track``,
    without a limit (``limit < 0``) and with a free pool row the scan is :func:`tracked_scan`'s
    (what it reached kept in the row), else :func:`oi.planning.frame.flat_gain`'s (stopping past
    ``limit``, then not cached; a gain cached so is forgotten at the next change within reach)."""
    g = gain_map[row, col]
    if g >= 0:
        return g
    if limit >= 0 and g <= -2 and -g - 2 <= limit:
        return -g - 2
    w = gain_map.shape[1]
    if track and limit < 0 and top[0] > 0 and slots[row, col] < 0:
        s = free[top[0] - 1]
        top[0] -= 1
        g = tracked_scan(known, free_value, unknown_value, row * w + col, offset, local, skip, counts[s],
                         nodes[s])
        gain_map[row, col] = g
        slots[row, col] = s
        return g
    g = flat_gain(known, free_value, unknown_value, row * w + col, offset, local, skip, seen, limit)
    if limit < 0 or g <= limit:
        gain_map[row, col] = g
    return g


@njit(cache=True)
def tracked_gains(known, free_value, unknown_value, gain_map, slots, counts, nodes, free, top, cells, offset,  # type: ignore[no-untyped-def]
                  local, skip, seen, track):
    """``int64[k]``: :func:`tracked_gain` (exact) of each of ``cells`` (frame poses)."""
    out = np.empty(cells.shape[0], dtype=np.int64)
    for q in range(cells.shape[0]):
        out[q] = tracked_gain(known, free_value, unknown_value, gain_map, slots, counts, nodes, free, top,
                              cells[q, 0], cells[q, 1], offset, local, skip, seen, -1, track)
    return out
