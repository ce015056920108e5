"""The planner's state on a padded frame, kept up to date and queried by compiled kernels.

:class:`oi.planning.targets.FrontierPlanner` keeps its own copy of the known map and the trail,
padded on every side by ``pad`` pixels of a blocking value (neither free nor unknown), together
with the pose map, the frontier mask and a per-pixel cache of optimistic gains, all on that frame
(:class:`Frame`). On the padded frame no kernel needs a bounds check: an optimistic beam stops at
the first blocking pixel of the pad (as it stops at the grid's edge on the bare map), a pose in
the pad is unsafe (as a pose off the grid is), and the pad holds no frontier. Every result is the
one the bare-map kernels of :mod:`oi.planning.kernels` give, translated by ``pad`` (the searches
break ties by push order and row-major order, which a translation keeps); a test checks it along
episodes. The compiled classic rollout (:mod:`oi.explorers.rollout`) works on copies of a frame.

The kernels here:

* :func:`flat_tree`: the laser's ray tree as offsets into the flattened frame (so a scan is one
  add and one load per node) and indices into a small window around the scan's origin (so that
  marking the pixels already counted touches a few kilobytes, not a map-sized array);
* :func:`flat_gain`: the optimistic gain of a pose on the flattened frame, optionally stopping as
  soon as it exceeds a limit (where only "more than the limit" matters: the early switch);
* :func:`sync_into`: bring the frame's copies up to date with the live (bare) maps in a window;
* :func:`refresh`: after a change, the pose map, the frontier mask and the gain cache in the
  changed box;
* :func:`cluster_candidates`, :func:`node_candidates` and :func:`candidate_gains`: the targets of
  either candidate set with their gains, in the order :func:`oi.planning.targets.frontier_targets`
  gives them.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from oi.planning.kernels import frontier_within, update_frontier, update_unsafe


def block_value(free_value: int, unknown_value: int) -> int:
    """The smallest ``uint8`` that is neither ``free_value`` nor ``unknown_value`` (the pad)."""
    return next(v for v in range(256) if v not in (free_value, unknown_value))


def flat_tree(d_row: np.ndarray, d_col: np.ndarray, skip: np.ndarray, width: int
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """The ray tree on a frame ``width`` pixels wide: ``(offset, local, skip, side)``.

    ``offset[i]`` is node ``i``'s flat offset from the scan's origin, ``local[i]`` its index in
    the ``side x side`` window centred on the origin (``side = 2 * reach + 1``); the origin itself
    is ``local`` index ``reach * side + reach``.
    """
    reach = int(max(np.abs(d_row).max(), np.abs(d_col).max())) if d_row.size else 0
    side = 2 * reach + 1
    offset = (d_row * width + d_col).astype(np.int64)
    local = ((d_row + reach) * side + (d_col + reach)).astype(np.int32)
    return offset, local, skip.astype(np.int32), side


@njit(cache=True)
def flat_gain(known, free_value, unknown_value, base, offset, local, skip, seen, limit):  # type: ignore[no-untyped-def]
    """:func:`oi.planning.kernels.optimistic_gain` from flat index ``base`` of the flattened padded
    frame ``known`` (no bounds checks: the pad blocks every beam).

    Args:
        known: ``uint8[H * W]`` the padded known map, flattened.
        base: Flat index of the scan's origin.
        offset, local, skip: From :func:`flat_tree` (same width).
        seen: ``uint8[side * side]`` scratch (cleared here).
        limit: Stop as soon as the gain exceeds it (then ``limit + 1`` is returned); negative:
            no limit, the exact gain.
    """
    side2 = seen.shape[0]
    for q in range(side2):
        seen[q] = 0
    gain = 0
    if known[base] == unknown_value:
        seen[side2 // 2] = 1
        gain = 1
        if 0 <= limit < gain:
            return gain
    end = offset.shape[0]
    i = 0
    while i < end:
        v = known[base + offset[i]]
        if v == unknown_value:
            q = local[i]
            if seen[q] == 0:
                seen[q] = 1
                gain += 1
                if 0 <= limit < gain:
                    return gain
            i += 1
        elif v == free_value:
            i += 1
        else:
            i = skip[i]
    return gain


@njit(cache=True)
def cached_gain(known, free_value, unknown_value, gain_map, row, col, offset, local, skip, seen, limit):  # type: ignore[no-untyped-def]
    """The optimistic gain of pose ``(row, col)`` of the frame, read from ``gain_map`` where it is
    valid (``>= 0``) and computed (and stored) otherwise; with ``limit >= 0`` a computation stops
    once the gain exceeds it (then nothing is stored and a value above ``limit`` is returned),
    and a bound (:func:`gain_bound`) of at most ``limit`` is returned as it is (the gain is at
    most that)."""
    g = gain_map[row, col]
    if g >= 0:
        return g
    if limit >= 0 and g <= -2 and -g - 2 <= limit:  # a bound says enough
        return -g - 2
    w = gain_map.shape[1]
    g = flat_gain(known, free_value, unknown_value, row * w + col, offset, local, skip, seen, limit)
    if limit < 0 or g <= limit:
        gain_map[row, col] = g
    return g


@njit(cache=True)
def sync_into(known, known_copy, trail, trail_copy, pad, row_lo, row_hi, col_lo, col_hi):  # type: ignore[no-untyped-def]
    """Copy the pixels of the bare maps ``known``/``trail`` that differ from the padded copies,
    on bare rows/cols ``[lo, hi)`` (clipped); the box of those pixels on the frame.

    Returns:
        ``(row_lo, row_hi, col_lo, col_hi)`` on the frame, half-open; ``(0, 0, 0, 0)`` when
        nothing differed.
    """
    h, w = known.shape
    r0, r1, c0, c1 = 1 << 40, 0, 1 << 40, 0
    for r in range(max(row_lo, 0), min(row_hi, h)):
        for c in range(max(col_lo, 0), min(col_hi, w)):
            if known[r, c] != known_copy[r + pad, c + pad] or trail[r, c] != trail_copy[r + pad, c + pad]:
                known_copy[r + pad, c + pad] = known[r, c]
                trail_copy[r + pad, c + pad] = trail[r, c]
                r0 = min(r0, r + pad)
                r1 = max(r1, r + pad + 1)
                c0 = min(c0, c + pad)
                c1 = max(c1, c + pad + 1)
    if r0 >= r1:
        return 0, 0, 0, 0
    return r0, r1, c0, c1


@njit(cache=True)
def update_masks(known, free_value, unknown_value, trail, half_widths, unsafe, frontier, row_lo,  # type: ignore[no-untyped-def]
                 row_hi, col_lo, col_hi):
    """The unsafe mask and the frontier mask brought up to date where the known map changed in the
    box ``[row_lo, row_hi) x [col_lo, col_hi)`` (each grown by the reach of what it depends on)."""
    k = half_widths.shape[0] // 2
    update_unsafe(unsafe, known, free_value, trail, half_widths, row_lo - k, row_hi + k, col_lo - k,
                  col_hi + k)
    update_frontier(frontier, known, free_value, unknown_value, row_lo - 1, row_hi + 1, col_lo - 1,
                    col_hi + 1)


@njit(cache=True)
def refresh(known, free_value, unknown_value, trail, half_widths, unsafe, frontier, gain_map, reach,  # type: ignore[no-untyped-def]
            row_lo, row_hi, col_lo, col_hi, keep_bounds=False):
    """After the pixels of box ``[lo, hi)`` (frame) changed: the pose map (within the disk's
    reach of the box), the frontier mask (within one pixel) and the gain cache (within the ray
    tree's ``reach``, where a scan could read a changed pixel) there.

    With ``keep_bounds`` a gain that was known becomes a *bound* (stored as ``-gain - 2``, see
    :func:`gain_bound`) instead of unknown (``-1``): where the known map only gains knowledge
    (unknown pixels become free or obstacle, as in an episode, never back), an optimistic gain
    never grows, so the old value bounds the new one from above. The planner itself does not
    keep bounds (its known map can go back, after a restored snapshot)."""
    if row_lo >= row_hi:
        return
    update_masks(known, free_value, unknown_value, trail, half_widths, unsafe, frontier, row_lo,
                 row_hi, col_lo, col_hi)
    h, w = gain_map.shape
    for r in range(max(row_lo - reach, 0), min(row_hi + reach, h)):
        for c in range(max(col_lo - reach, 0), min(col_hi + reach, w)):
            g = gain_map[r, c]
            if g >= 0:
                gain_map[r, c] = -g - 2 if keep_bounds else -1


@njit(cache=True)
def gain_bound(value):  # type: ignore[no-untyped-def]
    """What a gain cache entry says: the gain (``value >= 0``), an upper bound of it
    (``value <= -2``: ``-value - 2``), or nothing (``-1``: ``1 << 60``)."""
    if value >= 0:
        return value
    if value == -1:
        return 1 << 60
    return -value - 2


@njit(cache=True)
def cluster_candidates(dist, r0, c0, step, reps, sizes, radius, here_i, here_j, reached):  # type: ignore[no-untyped-def]
    """:func:`oi.planning.targets.frontier_candidates` on the frame: for each cluster the
    reachable lattice node nearest to its representative pixel (Euclidean, within ``radius``
    Chebyshev; ties: the shorter route, then row-major), never the robot's node nor a pose of
    ``reached``; distinct poses in the order of their first cluster, their sizes summed.

    Args:
        dist: ``int64[h, w]`` lattice distances (:func:`oi.planning.kernels.lattice_distances`).
        r0, c0, step: The lattice (node ``(i, j)`` is pixel ``(r0 + i * step, c0 + j * step)``).
        reps, sizes: The clusters (:func:`oi.planning.kernels.cluster_frontier`).
        radius: Pixels.
        here_i, here_j: The robot's node.
        reached: ``bool[H, W]`` poses already reached (left out).

    Returns:
        ``(cells int64[k, 2], frontier int64[k, 2], size int64[k], moves int64[k])``.
    """
    nh, nw = dist.shape
    n = reps.shape[0]
    slot = np.full((nh, nw), -1, dtype=np.int64)
    cells = np.empty((n, 2), dtype=np.int64)
    front = np.empty((n, 2), dtype=np.int64)
    total = np.empty(n, dtype=np.int64)
    moves = np.empty(n, dtype=np.int64)
    k = 0
    for q in range(n):
        pr, pc = reps[q, 0], reps[q, 1]
        i_lo = max(0, (pr - radius - r0 + step - 1) // step)
        i_hi = min(nh - 1, (pr + radius - r0) // step)
        j_lo = max(0, (pc - radius - c0 + step - 1) // step)
        j_hi = min(nw - 1, (pc + radius - c0) // step)
        best_d = 1 << 60
        best_m = 1 << 60
        bi, bj = -1, -1
        for i in range(i_lo, i_hi + 1):
            for j in range(j_lo, j_hi + 1):
                if dist[i, j] < 0 or (i == here_i and j == here_j) or reached[r0 + i * step, c0 + j * step]:
                    continue
                dr = r0 + i * step - pr
                dc = c0 + j * step - pc
                d = dr * dr + dc * dc
                if d < best_d or (d == best_d and dist[i, j] < best_m):
                    best_d, best_m = d, dist[i, j]
                    bi, bj = i, j
        if bi < 0:
            continue
        s = slot[bi, bj]
        if s >= 0:
            total[s] += sizes[q]
            continue
        slot[bi, bj] = k
        cells[k, 0], cells[k, 1] = r0 + bi * step, c0 + bj * step
        front[k, 0], front[k, 1] = pr, pc
        total[k] = sizes[q]
        moves[k] = dist[bi, bj]
        k += 1
    return cells[:k].copy(), front[:k].copy(), total[:k].copy(), moves[:k].copy()


@njit(cache=True)
def node_candidates(dist, r0, c0, step, frontier, radius, here_i, here_j, reached):  # type: ignore[no-untyped-def]
    """:func:`oi.planning.targets.frontier_node_candidates` on the frame: every reachable lattice
    node with a frontier pixel within ``radius`` (Euclidean), row-major, never the robot's node
    nor a pose of ``reached``; with the nearest frontier pixel (the first in row-major order
    among equals) and the number within the radius.

    Returns:
        ``(cells int64[k, 2], frontier int64[k, 2], count int64[k], moves int64[k])``.
    """
    nh, nw = dist.shape
    count, near_r, near_c = frontier_within(dist, r0, c0, step, frontier, radius)
    k = 0
    for i in range(nh):
        for j in range(nw):
            if count[i, j] > 0 and not (i == here_i and j == here_j) \
                    and not reached[r0 + i * step, c0 + j * step]:
                k += 1
    cells = np.empty((k, 2), dtype=np.int64)
    front = np.empty((k, 2), dtype=np.int64)
    counts = np.empty(k, dtype=np.int64)
    moves = np.empty(k, dtype=np.int64)
    q = 0
    for i in range(nh):
        for j in range(nw):
            if count[i, j] > 0 and not (i == here_i and j == here_j) \
                    and not reached[r0 + i * step, c0 + j * step]:
                cells[q, 0], cells[q, 1] = r0 + i * step, c0 + j * step
                front[q, 0], front[q, 1] = near_r[i, j], near_c[i, j]
                counts[q] = count[i, j]
                moves[q] = dist[i, j]
                q += 1
    return cells, front, counts, moves


@njit(cache=True)
def candidate_gains(known, free_value, unknown_value, gain_map, cells, offset, local, skip, seen):  # type: ignore[no-untyped-def]
    """``int64[k]``: the optimistic gain of each of ``cells`` (frame poses), from the cache where
    valid, computed and cached otherwise."""
    out = np.empty(cells.shape[0], dtype=np.int64)
    for q in range(cells.shape[0]):
        out[q] = cached_gain(known, free_value, unknown_value, gain_map, cells[q, 0], cells[q, 1], offset,
                             local, skip, seen, -1)
    return out


@njit(cache=True)
def keep_gains(cells, front, sizes, moves, gains, min_gain):  # type: ignore[no-untyped-def]
    """The candidates whose gain is at least ``min_gain``, in order (``with_gains``'s filter)."""
    n = cells.shape[0]
    k = 0
    for q in range(n):
        if gains[q] >= min_gain:
            k += 1
    c2 = np.empty((k, 2), dtype=np.int64)
    f2 = np.empty((k, 2), dtype=np.int64)
    s2 = np.empty(k, dtype=np.int64)
    m2 = np.empty(k, dtype=np.int64)
    g2 = np.empty(k, dtype=np.int64)
    j = 0
    for q in range(n):
        if gains[q] >= min_gain:
            c2[j, 0], c2[j, 1] = cells[q, 0], cells[q, 1]
            f2[j, 0], f2[j, 1] = front[q, 0], front[q, 1]
            s2[j], m2[j], g2[j] = sizes[q], moves[q], gains[q]
            j += 1
    return c2, f2, s2, m2, g2


#: Utilities by number, for the compiled kernels (the keys of ``oi.planning.targets.UTILITIES``).
UTILITY_CODES: dict[str, int] = {"gain_per_distance": 0, "gain_minus_distance": 1, "nearest": 2, "largest": 3}


@njit(cache=True)
def best_index(gains, moves, kind, cost_per_m, pixel_area, move_m):  # type: ignore[no-untyped-def]
    """The index :func:`oi.planning.targets.best_target` picks under utility ``kind``
    (:data:`UTILITY_CODES`): the highest utility, ties to the shorter route, the larger gain, the
    first; ``-1`` without targets (those with a negative gain are left out). The utilities are
    computed as there (``gain = pixels * pixel_area``, ``distance = moves * move_m``), so the
    comparisons are the same."""
    best = -1
    bv = 0.0
    for q in range(gains.shape[0]):
        if gains[q] < 0:  # left out
            continue
        gain = gains[q] * pixel_area
        distance = moves[q] * move_m
        if kind == 0:
            v = gain / max(distance, 1e-9)
        elif kind == 1:
            v = gain - cost_per_m * distance
        elif kind == 2:
            v = -distance
        else:
            v = gain
        if best < 0:
            best, bv = q, v
            continue
        if -v < -bv or (-v == -bv and (moves[q] < moves[best] or (moves[q] == moves[best]
                                                              and -gains[q] < -gains[best]))):
            best, bv = q, v
    return best


@njit(cache=True)
def lazy_best(known, free_value, unknown_value, gain_map, cells, moves, min_gain, kind, cost_per_m,
              pixel_area, move_m, offset, local, skip, seen, gains):  # type: ignore[no-untyped-def]
    """The index :func:`best_index` picks among the candidates ``cells`` (frame poses, route
    lengths ``moves``) whose gain is at least ``min_gain`` (:func:`keep_gains`), computing only
    the gains the choice needs; ``-1`` when none is left.

    Every utility grows with the gain (for a fixed route) and so does the order's tie-break, so
    a cached bound (:func:`gain_bound`) orders a candidate at least as high as its gain would:
    the best by bounds is computed exactly (and cached), until the best is exact; then no other
    can be above it. ``gains`` (``int64[k]``, out) holds each candidate's gain or bound, ``-1``
    for those left out (below ``min_gain``, or a negative ``moves``); the chosen one's is exact.
    """
    n = cells.shape[0]
    exact = np.zeros(n, dtype=np.bool_)
    for q in range(n):
        if moves[q] < 0:  # left out by the caller
            gains[q] = -1
            exact[q] = True
            continue
        g = gain_map[cells[q, 0], cells[q, 1]]
        if g == -1:
            g = cached_gain(known, free_value, unknown_value, gain_map, cells[q, 0], cells[q, 1], offset,
                            local, skip, seen, -1)
        if g >= 0:
            exact[q] = True
            gains[q] = g if g >= min_gain else -1
        else:
            gains[q] = -g - 2 if -g - 2 >= min_gain else -1
    while True:
        best = best_index(gains, moves, kind, cost_per_m, pixel_area, move_m)
        if best < 0 or exact[best]:
            return best
        g = cached_gain(known, free_value, unknown_value, gain_map, cells[best, 0], cells[best, 1], offset,
                        local, skip, seen, -1)
        exact[best] = True
        gains[best] = g if g >= min_gain else -1
