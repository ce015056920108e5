"""Compiled (numba) building blocks of frontier planning on a robot's known map.

The known map is ``uint8[H, W]`` with one value for known free space, one for unknown space and
anything else for a known obstacle (the values are arguments, so these kernels work on any such
grid). Nothing here allocates per node or per beam; every function is a plain loop over arrays.

* :func:`pose_unsafe`: where a disk robot may not stand (it would touch a pixel that is not known
  free), from row-wise distances to the nearest blocked pixel.
* :func:`lattice_distances` and :func:`lattice_astar`: breadth-first distances and A* routes on
  the robot's pose lattice (poses ``step`` pixels apart), a move being allowed when every pixel
  of its swept segment is a safe pose; the moves out of the robot's own pose are those its
  obstacle sensing allows.
* :func:`frontier_clusters`: frontier pixels (known free next to unknown) grouped into
  8-connected clusters of bounded size.
* :func:`optimistic_gain`: the unknown pixels a scan from a pose would see if every unknown pixel
  were free (known obstacles block), walking the laser's ray tree.
* :func:`narrow_pixels`: pixels inside a passage narrower than a door (room segmentation).
"""

from __future__ import annotations

import numpy as np
from numba import njit

_MOVE_ROW = np.array([-1, 1, 0, 0], dtype=np.int64)
_MOVE_COL = np.array([0, 0, -1, 1], dtype=np.int64)


@njit(cache=True)
def pose_unsafe(known, free_value, trail, half_widths):  # type: ignore[no-untyped-def]
    """``bool[H, W]``: centres where a disk robot would touch a pixel that is not known free.

    The disk is given row by row: ``half_widths[k + dr]`` is the largest ``|dc|`` of its pixels
    in row offset ``dr`` (``k = len(half_widths) // 2``; ``-1`` for a row it does not reach), so
    a centre is unsafe when, for some ``dr``, the nearest blocked pixel of row ``r + dr`` lies
    within that half-width of column ``c``. Pixels off the grid count as blocked. Pixels of
    ``trail`` (where the robot's centre has been) are safe whatever the map says.

    Args:
        known: ``uint8[H, W]`` known map.
        free_value: The value of known free space; every other value blocks.
        trail: ``bool[H, W]`` pixels the robot's centre has passed over.
        half_widths: ``int64[2k + 1]`` the disk's half-width per row offset.
    """
    h, w = known.shape
    k = half_widths.shape[0] // 2
    near = np.empty((h, w), dtype=np.int64)  # distance to the nearest blocked pixel in the row
    for r in range(h):
        last = -(1 << 30)
        for c in range(w):
            if known[r, c] != free_value:
                last = c
            near[r, c] = c - last
        nxt = 1 << 30
        for c in range(w - 1, -1, -1):
            if known[r, c] != free_value:
                nxt = c
            if nxt - c < near[r, c]:
                near[r, c] = nxt - c
        # the grid's edge blocks: columns -1 and w
        for c in range(w):
            edge = min(c + 1, w - c)
            if edge < near[r, c]:
                near[r, c] = edge
    unsafe = np.zeros((h, w), dtype=np.bool_)
    for r in range(h):
        for c in range(w):
            if trail[r, c]:
                continue
            if known[r, c] != free_value:  # the disk covers its own pixel
                unsafe[r, c] = True
                continue
            for i in range(2 * k + 1):
                reach = half_widths[i]
                if reach < 0:
                    continue
                rr = r + i - k
                if rr < 0 or rr >= h or near[rr, c] <= reach:
                    unsafe[r, c] = True
                    break
    return unsafe


@njit(cache=True)
def _segment_free(unsafe, r, c, m, step):  # type: ignore[no-untyped-def]
    """Whether the move ``m`` of ``step`` pixels from pixel ``(r, c)`` sweeps only safe poses."""
    h, w = unsafe.shape
    er, ec = r + _MOVE_ROW[m] * step, c + _MOVE_COL[m] * step
    if er < 0 or ec < 0 or er >= h or ec >= w:
        return False
    for s in range(step + 1):  # noqa: SIM110  (a plain loop compiles; all() of a generator does not)
        if unsafe[r + _MOVE_ROW[m] * s, c + _MOVE_COL[m] * s]:
            return False
    return True


@njit(cache=True)
def lattice_distances(unsafe, row, col, step, sensed):  # type: ignore[no-untyped-def]
    """Moves from the robot's pose to every node of its pose lattice (breadth-first search).

    Node ``(i, j)`` is pixel ``(row % step + i * step, col % step + j * step)``. A move between
    neighbouring nodes is allowed when all ``step + 1`` pixels of its segment are safe poses;
    from the robot's own node the allowed moves are ``sensed`` (its obstacle sensing), whatever
    the known map says.

    Args:
        unsafe: ``bool[H, W]`` from :func:`pose_unsafe`.
        row, col: The robot's pixel.
        step: Pixels per move.
        sensed: ``bool[4]`` moves the robot's sensing allows from where it stands.

    Returns:
        ``int64[h, w]`` moves to each node, ``-1`` where it cannot be reached.
    """
    h, w = unsafe.shape
    r0, c0 = row % step, col % step
    nh, nw = (h - r0 + step - 1) // step, (w - c0 + step - 1) // step
    dist = np.full((nh, nw), -1, dtype=np.int64)
    i0, j0 = (row - r0) // step, (col - c0) // step
    queue = np.empty(nh * nw, dtype=np.int64)
    dist[i0, j0] = 0
    queue[0] = i0 * nw + j0
    head, tail = 0, 1
    while head < tail:
        node = queue[head]
        head += 1
        i, j = node // nw, node % nw
        r, c = r0 + i * step, c0 + j * step
        for m in range(4):
            ni, nj = i + _MOVE_ROW[m], j + _MOVE_COL[m]
            if ni < 0 or nj < 0 or ni >= nh or nj >= nw or dist[ni, nj] >= 0:
                continue
            ok = sensed[m] if (i == i0 and j == j0) else _segment_free(unsafe, r, c, m, step)
            if ok:
                dist[ni, nj] = dist[i, j] + 1
                queue[tail] = ni * nw + nj
                tail += 1
    return dist


@njit(cache=True)
def _route_moves(came, goal, length, nw):  # type: ignore[no-untyped-def]
    """The ``length`` moves that reached ``goal``, traced back through ``came``."""
    moves = np.empty(length, dtype=np.int64)
    node = goal
    for k in range(length - 1, -1, -1):
        m = came[node]
        moves[k] = m
        node = (node // nw - _MOVE_ROW[m]) * nw + node % nw - _MOVE_COL[m]
    return moves


@njit(cache=True)
def lattice_astar(unsafe, row, col, step, sensed, goal_i, goal_j):  # type: ignore[no-untyped-def]
    """A* (Hart, Nilsson and Raphael 1968) from the robot's pose to lattice node ``(goal_i, goal_j)``.

    Same graph as :func:`lattice_distances`; the heuristic is the Manhattan distance in nodes
    (admissible and consistent for unit moves, so the route is a shortest one). Ties in ``f`` are
    broken toward the node pushed first, so the route is deterministic.

    Returns:
        ``int64[n]`` the moves (0 up, 1 down, 2 left, 3 right) of the route, or ``int64[1]``
        holding ``-1`` when the goal cannot be reached.
    """
    h, w = unsafe.shape
    r0, c0 = row % step, col % step
    nh, nw = (h - r0 + step - 1) // step, (w - c0 + step - 1) // step
    i0, j0 = (row - r0) // step, (col - c0) // step
    n = nh * nw
    best = np.full(n, 1 << 60, dtype=np.int64)
    came = np.full(n, -1, dtype=np.int64)  # move that reached the node
    closed = np.zeros(n, dtype=np.bool_)
    # binary heap of (f, counter, node)
    cap = 4 * n + 4
    heap_f = np.empty(cap, dtype=np.int64)
    heap_k = np.empty(cap, dtype=np.int64)
    heap_n = np.empty(cap, dtype=np.int64)
    counter = 0
    start = i0 * nw + j0
    goal = goal_i * nw + goal_j
    best[start] = 0
    heap_f[0] = abs(i0 - goal_i) + abs(j0 - goal_j)
    heap_k[0] = 0
    heap_n[0] = start
    size = 1
    while size > 0:
        node = heap_n[0]
        # pop
        size -= 1
        heap_f[0], heap_k[0], heap_n[0] = heap_f[size], heap_k[size], heap_n[size]
        p = 0
        while True:
            left = 2 * p + 1
            if left >= size:
                break
            child = left
            right = left + 1
            if right < size and (
                heap_f[right] < heap_f[left]
                or (heap_f[right] == heap_f[left] and heap_k[right] < heap_k[left])
            ):
                child = right
            if heap_f[child] < heap_f[p] or (heap_f[child] == heap_f[p] and heap_k[child] < heap_k[p]):
                heap_f[p], heap_f[child] = heap_f[child], heap_f[p]
                heap_k[p], heap_k[child] = heap_k[child], heap_k[p]
                heap_n[p], heap_n[child] = heap_n[child], heap_n[p]
                p = child
            else:
                break
        if node == goal:
            return _route_moves(came, goal, best[goal], nw)
        if closed[node]:
            continue
        closed[node] = True
        i, j = node // nw, node % nw
        r, c = r0 + i * step, c0 + j * step
        g = best[node] + 1
        for m in range(4):
            ni, nj = i + _MOVE_ROW[m], j + _MOVE_COL[m]
            if ni < 0 or nj < 0 or ni >= nh or nj >= nw:
                continue
            nxt = ni * nw + nj
            if g >= best[nxt]:
                continue
            ok = sensed[m] if node == start else _segment_free(unsafe, r, c, m, step)
            if not ok:
                continue
            best[nxt] = g
            came[nxt] = m
            counter += 1
            # push
            q = size
            size += 1
            heap_f[q] = g + abs(ni - goal_i) + abs(nj - goal_j)
            heap_k[q] = counter
            heap_n[q] = nxt
            while q > 0:
                parent = (q - 1) // 2
                if heap_f[q] < heap_f[parent] or (heap_f[q] == heap_f[parent] and heap_k[q] < heap_k[parent]):
                    heap_f[q], heap_f[parent] = heap_f[parent], heap_f[q]
                    heap_k[q], heap_k[parent] = heap_k[parent], heap_k[q]
                    heap_n[q], heap_n[parent] = heap_n[parent], heap_n[q]
                    q = parent
                else:
                    break
    return np.full(1, -1, dtype=np.int64)


@njit(cache=True)
def update_frontier(frontier, known, free_value, unknown_value, row_lo, row_hi, col_lo, col_hi):  # type: ignore[no-untyped-def]
    """Recompute the frontier mask (known free with an unknown 4-neighbour) on ``[lo, hi)``.

    Call it on the changed pixels' box grown by one pixel (a change alters its neighbours'
    status); with the whole map it computes the mask from scratch.
    """
    h, w = known.shape
    for r in range(max(row_lo, 0), min(row_hi, h)):
        for c in range(max(col_lo, 0), min(col_hi, w)):
            frontier[r, c] = known[r, c] == free_value and (
                (r > 0 and known[r - 1, c] == unknown_value)
                or (r + 1 < h and known[r + 1, c] == unknown_value)
                or (c > 0 and known[r, c - 1] == unknown_value)
                or (c + 1 < w and known[r, c + 1] == unknown_value)
            )


@njit(cache=True)
def cluster_frontier(frontier, max_size, origin_row=0, origin_col=0):  # type: ignore[no-untyped-def]
    """:func:`frontier_clusters` from a frontier mask: the same clusters and representatives.

    ``origin_row``, ``origin_col``: the pixel of the mask that is the map's ``(0, 0)`` (on a
    padded frame); the centroids are computed in map coordinates, so that the representatives
    (nearest to the centroid, a floating-point comparison) are those of the bare map.
    """
    h, w = frontier.shape
    # the frontier's pixels in row-major order, eight at a time (most of a map is no frontier)
    flat = np.ascontiguousarray(frontier).reshape(-1)
    total = flat.shape[0]
    n_words = total // 8
    words = flat[: n_words * 8].view(np.uint64)
    count = 0
    for q8 in range(n_words):
        if words[q8] != 0:
            for q in range(q8 * 8, q8 * 8 + 8):
                if flat[q]:
                    count += 1
    for q in range(n_words * 8, total):
        if flat[q]:
            count += 1
    order = np.empty(count, dtype=np.int64)
    count = 0
    for q8 in range(n_words):
        if words[q8] != 0:
            for q in range(q8 * 8, q8 * 8 + 8):
                if flat[q]:
                    order[count] = q
                    count += 1
    for q in range(n_words * 8, total):
        if flat[q]:
            order[count] = q
            count += 1
    pixels = np.empty((count, 2), dtype=np.int64)
    cluster = np.empty(count, dtype=np.int64)
    reps = np.empty((count, 2), dtype=np.int64)
    sizes = np.empty(count, dtype=np.int64)
    done = np.zeros((h, w), dtype=np.bool_)
    n = 0
    k = 0
    for o in range(count):
        r0, c0 = order[o] // w, order[o] % w
        if done[r0, c0]:
            continue
        first = n
        done[r0, c0] = True
        pixels[n, 0], pixels[n, 1] = r0, c0
        n += 1
        head = first
        while head < n:
            r, c = pixels[head, 0], pixels[head, 1]
            head += 1
            for dr in range(-1, 2):
                for dc in range(-1, 2):
                    rr, cc = r + dr, c + dc
                    if 0 <= rr < h and 0 <= cc < w and frontier[rr, cc] and not done[rr, cc]:
                        done[rr, cc] = True
                        pixels[n, 0], pixels[n, 1] = rr, cc
                        n += 1
        size = n - first
        pieces = (size + max_size - 1) // max_size
        for p in range(pieces):
            lo = first + (p * size) // pieces
            hi = first + ((p + 1) * size) // pieces
            sr = 0.0
            sc = 0.0
            for q in range(lo, hi):
                cluster[q] = k
                sr += pixels[q, 0] - origin_row
                sc += pixels[q, 1] - origin_col
            mr, mc = sr / (hi - lo), sc / (hi - lo)
            best = 1e300
            for q in range(lo, hi):
                d = (pixels[q, 0] - origin_row - mr) ** 2 + (pixels[q, 1] - origin_col - mc) ** 2
                if d < best:
                    best = d
                    reps[k, 0], reps[k, 1] = pixels[q, 0], pixels[q, 1]
            sizes[k] = hi - lo
            k += 1
    return pixels, cluster, reps[:k].copy(), sizes[:k].copy()


@njit(cache=True)
def frontier_clusters(known, free_value, unknown_value, max_size):  # type: ignore[no-untyped-def]
    """Frontier pixels grouped into 8-connected clusters of at most ``max_size`` pixels.

    A frontier pixel is known free with a 4-neighbour that is unknown (Yamauchi 1997). Each
    8-connected group of frontier pixels is cut, in breadth-first order from its first pixel
    (row-major), into ``ceil(n / max_size)`` pieces of nearly equal size, so that a long frontier
    (an open corridor) gives several targets. A cluster's representative is its pixel nearest to
    the cluster's centroid (the first such in breadth-first order).

    Returns:
        ``(pixels int64[n, 2], cluster int64[n], representative int64[k, 2], size int64[k])``:
        the frontier pixels in cluster order, the cluster of each, and per cluster its
        representative pixel and its number of pixels.
    """
    h, w = known.shape
    frontier = np.zeros((h, w), dtype=np.bool_)
    update_frontier(frontier, known, free_value, unknown_value, 0, h, 0, w)
    return cluster_frontier(frontier, max_size)


@njit(cache=True)
def nearest_reachable_nodes(dist, r0, c0, step, reps, radius, skip_i, skip_j):  # type: ignore[no-untyped-def]
    """For each representative pixel, the reachable lattice node nearest to it (Euclidean).

    Only nodes within ``radius`` pixels (Chebyshev) of the pixel are considered; ties go to the
    node with the shorter route, then to the first in row-major order. Node ``(skip_i, skip_j)``
    (the robot's own) is never chosen.

    Args:
        dist: ``int64[h, w]`` from :func:`lattice_distances` (``-1``: unreachable).
        r0, c0: Pixel of node ``(0, 0)``.
        step: Pixels per move.
        reps: ``int64[k, 2]`` pixels.
        radius: Search radius, pixels.

    Returns:
        ``int64[k, 2]`` nodes, ``(-1, -1)`` where none qualifies.
    """
    nh, nw = dist.shape
    out = np.full((reps.shape[0], 2), -1, dtype=np.int64)
    for q in range(reps.shape[0]):
        pr, pc = reps[q, 0], reps[q, 1]
        i_lo = max(0, (pr - radius - r0 + step - 1) // step)
        i_hi = min(nh - 1, (pr + radius - r0) // step)
        j_lo = max(0, (pc - radius - c0 + step - 1) // step)
        j_hi = min(nw - 1, (pc + radius - c0) // step)
        best_d = 1 << 60
        best_m = 1 << 60
        for i in range(i_lo, i_hi + 1):
            for j in range(j_lo, j_hi + 1):
                if dist[i, j] < 0 or (i == skip_i and j == skip_j):
                    continue
                dr = r0 + i * step - pr
                dc = c0 + j * step - pc
                d = dr * dr + dc * dc
                if d < best_d or (d == best_d and dist[i, j] < best_m):
                    best_d, best_m = d, dist[i, j]
                    out[q, 0], out[q, 1] = i, j
    return out


@njit(cache=True)
def optimistic_gain(  # type: ignore[no-untyped-def]
    known, free_value, unknown_value, row, col, d_row, d_col, skip, start, end, stamp, mark
):
    """Unknown pixels a scan from ``(row, col)`` would see if unknown space were free.

    Walks the ray tree ``[start, end)`` (:class:`oi.envs.exploration.raycast.RayTree`) over the
    known map: a known obstacle (any value but ``free_value`` and ``unknown_value``) or the edge
    of the grid ends a beam and everything behind it; free and unknown pixels let it through. An
    unknown pixel reached by several beams counts once (``stamp`` is set to ``mark`` on counted
    pixels: pass a value not yet in ``stamp``).
    """
    h, w = known.shape
    gain = 0
    if known[row, col] == unknown_value and stamp[row, col] != mark:
        stamp[row, col] = mark
        gain += 1
    i = start
    while i < end:
        r = row + d_row[i]
        c = col + d_col[i]
        if r < 0 or c < 0 or r >= h or c >= w:
            i = skip[i]
            continue
        v = known[r, c]
        if v == unknown_value:
            if stamp[r, c] != mark:
                stamp[r, c] = mark
                gain += 1
            i += 1
        elif v == free_value:
            i += 1
        else:
            i = skip[i]
    return gain


@njit(cache=True)
def gains_at(  # type: ignore[no-untyped-def]
    known, free_value, unknown_value, cells, d_row, d_col, skip, start, end, stamp, first_mark
):
    """:func:`optimistic_gain` from each of ``cells`` (``int64[k, 2]``), marks ``first_mark + q``."""
    out = np.empty(cells.shape[0], dtype=np.int64)
    for q in range(cells.shape[0]):
        out[q] = optimistic_gain(
            known, free_value, unknown_value, cells[q, 0], cells[q, 1], d_row, d_col, skip, start, end,
            stamp, first_mark + q,
        )
    return out


@njit(cache=True)
def narrow_pixels(known, obstacle_free, unknown_value, width):  # type: ignore[no-untyped-def]
    """``bool[H, W]``: pixels inside a passage at most ``width`` pixels wide (a door).

    Runs of non-obstacle pixels (known free or unknown) are measured along each row and each
    column, bounded by known obstacles or the grid's edge; a pixel lies in a passage where its
    horizontal or vertical run is at most ``width`` long. Between two rooms this marks the
    doorway, whose run along the wall is the door's width, while inside a room or a corridor both
    runs are longer.

    Args:
        known: ``uint8[H, W]`` known map.
        obstacle_free: The value of known free space.
        unknown_value: The value of unknown space (also not an obstacle).
        width: Longest run, pixels, that still counts as a passage.
    """
    h, w = known.shape
    out = np.zeros((h, w), dtype=np.bool_)
    for r in range(h):
        c = 0
        while c < w:
            v = known[r, c]
            if v != obstacle_free and v != unknown_value:
                c += 1
                continue
            e = c
            while e < w and (known[r, e] == obstacle_free or known[r, e] == unknown_value):
                e += 1
            if e - c <= width:
                for q in range(c, e):
                    out[r, q] = True
            c = e
    for c in range(w):
        r = 0
        while r < h:
            v = known[r, c]
            if v != obstacle_free and v != unknown_value:
                r += 1
                continue
            e = r
            while e < h and (known[e, c] == obstacle_free or known[e, c] == unknown_value):
                e += 1
            if e - r <= width:
                for q in range(r, e):
                    out[q, c] = True
            r = e
    return out


@njit(cache=True)
def label_components(free):  # type: ignore[no-untyped-def]
    """4-connected components of ``free``: labels ``int64[H, W]`` (``-1`` off) and their sizes.

    Components are numbered in the row-major order of their first pixel. The runs of each row
    are joined to the overlapping runs of the row above by union-find, so the work is one pass
    over the pixels and one over the runs (no per-pixel search).
    """
    h, w = free.shape
    # the runs, row by row
    starts = np.empty(h * (w + 1) // 2 + h, dtype=np.int64)
    ends = np.empty_like(starts)
    row_first = np.empty(h + 1, dtype=np.int64)
    n_runs = 0
    for r in range(h):
        row_first[r] = n_runs
        c = 0
        while c < w:
            if free[r, c]:
                e = c
                while e < w and free[r, e]:
                    e += 1
                starts[n_runs], ends[n_runs] = c, e
                n_runs += 1
                c = e
            else:
                c += 1
    row_first[h] = n_runs
    parent = np.arange(n_runs)
    for r in range(1, h):
        j, j_end = row_first[r - 1], row_first[r]
        for i in range(row_first[r], row_first[r + 1]):
            while j < j_end and ends[j] <= starts[i]:
                j += 1
            k = j
            while k < j_end and starts[k] < ends[i]:
                a, b = i, k  # union of the two runs' roots, the smaller index as root
                while parent[a] != a:
                    parent[a] = parent[parent[a]]
                    a = parent[a]
                while parent[b] != b:
                    parent[b] = parent[parent[b]]
                    b = parent[b]
                if a < b:
                    parent[b] = a
                elif b < a:
                    parent[a] = b
                k += 1
    labels = np.full((h, w), -1, dtype=np.int64)
    run_label = np.full(n_runs, -1, dtype=np.int64)
    sizes = np.zeros(n_runs, dtype=np.int64)
    n = 0
    for r in range(h):
        for i in range(row_first[r], row_first[r + 1]):
            root = i
            while parent[root] != root:
                root = parent[root]
            if run_label[root] < 0:
                run_label[root] = n
                n += 1
            lab = run_label[root]
            sizes[lab] += ends[i] - starts[i]
            for c in range(starts[i], ends[i]):
                labels[r, c] = lab
    return labels, sizes[:n].copy()


@njit(cache=True)
def update_unsafe(unsafe, known, free_value, trail, half_widths, row_lo, row_hi, col_lo, col_hi):  # type: ignore[no-untyped-def]
    """Recompute :func:`pose_unsafe` in place on rows/cols ``[lo, hi)`` only.

    Exactly what :func:`pose_unsafe` gives there; call it on the changed pixels' box grown by the
    disk's reach.
    """
    h, w = known.shape
    k = half_widths.shape[0] // 2
    row_lo, row_hi = max(row_lo, 0), min(row_hi, h)
    col_lo, col_hi = max(col_lo, 0), min(col_hi, w)
    if row_lo >= row_hi or col_lo >= col_hi:
        return
    reach = 0
    for i in range(2 * k + 1):
        reach = max(reach, half_widths[i])
    # blocked counts per row over the columns the window's disks can touch
    a, b = col_lo - reach, col_hi + reach
    span = b - a
    prefix = np.empty((row_hi - row_lo + 2 * k, span + 1), dtype=np.int32)
    for q in range(row_hi - row_lo + 2 * k):
        r = row_lo - k + q
        inside = 0 <= r < h
        acc = 0
        prefix[q, 0] = 0
        for t in range(span):
            c = a + t
            if not inside or c < 0 or c >= w or known[r, c] != free_value:
                acc += 1
            prefix[q, t + 1] = acc
    # row by row, the blocked pixels under the disk summed over its rows (branch-free over the
    # columns, so that the compiler vectorises it): a pose is unsafe where the sum is positive
    width = col_hi - col_lo
    blocked = np.empty(width, dtype=np.int32)
    for r in range(row_lo, row_hi):
        for t in range(width):
            blocked[t] = 0
        for i in range(2 * k + 1):
            half = half_widths[i]
            if half < 0:
                continue
            row = prefix[r - row_lo + i]
            upper = row[col_lo + half + 1 - a: col_lo + half + 1 - a + width]
            lower = row[col_lo - half - a: col_lo - half - a + width]
            for t in range(width):
                blocked[t] += upper[t] - lower[t]
        for t in range(width):
            unsafe[r, col_lo + t] = (blocked[t] > 0) & (not trail[r, col_lo + t])


@njit(cache=True)
def _passable(value, free_value, unknown_value):  # type: ignore[no-untyped-def]
    return (value == free_value) | (value == unknown_value)


@njit(cache=True)
def _run_long(known, free_value, unknown_value, segments, axis, line, at, width, mark):  # type: ignore[no-untyped-def]
    """Whether the run of passable pixels through pixel ``at`` of row (``axis`` 0) or column
    (``axis`` 1) ``line`` is longer than ``width``; the run is measured once and remembered in
    ``segments[axis, line]`` (``mark, lo, hi``) for the other pixels of the same run."""
    seg = segments[axis, line]
    if seg[0] == mark and seg[1] <= at <= seg[2]:
        return seg[2] - seg[1] + 1 > width
    h, w = known.shape
    a = at
    b = at
    if axis == 0:
        while a > 0 and _passable(known[line, a - 1], free_value, unknown_value):
            a -= 1
        while b + 1 < w and _passable(known[line, b + 1], free_value, unknown_value):
            b += 1
    else:
        while a > 0 and _passable(known[a - 1, line], free_value, unknown_value):
            a -= 1
        while b + 1 < h and _passable(known[b + 1, line], free_value, unknown_value):
            b += 1
    seg[0], seg[1], seg[2] = mark, a, b
    return b - a + 1 > width


@njit(cache=True)
def room_at(known, free_value, unknown_value, row, col, width, stamps, segments, stack, mark):  # type: ignore[no-untyped-def]
    """Mark the room of pixel ``(row, col)``: the 4-connected known free pixels reached from it
    without entering a passage at most ``width`` wide (see :func:`narrow_pixels`).

    Only the room and its rim are visited, and a run is measured where the search meets it (once
    per row or column while the search stays in one run of it; nothing is written per pixel of
    a run), so the cost grows with the room's extent, not with the map; the scratch arrays are
    reused between calls (no allocation per call).

    Args:
        known, free_value, unknown_value: The known map.
        row, col: Where the robot stands.
        width: Longest run, pixels, of a passage (a doorway).
        stamps: ``int32[2, H, W]`` scratch: ``stamps[0] == mark`` where a pixel is in the room
            (the result), ``stamps[1] == mark`` where it was queued.
        segments: ``int64[2, max(H, W), 3]`` scratch: per row (``[0]``) and column (``[1]``) the
            last run measured (``mark, lo, hi``).
        stack: ``int64[H * W]`` scratch.
        mark: A value not yet used in ``stamps`` and ``segments``.

    Returns:
        The number of pixels of the room (0 when ``(row, col)`` is in a doorway or not known free).
    """
    h, w = known.shape
    if known[row, col] != free_value:
        return 0
    stack[0] = row * w + col
    top = 1
    stamps[1, row, col] = mark
    size = 0
    while top > 0:
        top -= 1
        cell = stack[top]
        r, c = cell // w, cell % w
        if not (_run_long(known, free_value, unknown_value, segments, 0, r, c, width, mark)
                and _run_long(known, free_value, unknown_value, segments, 1, c, r, width, mark)):
            continue  # a doorway pixel: the room does not go on through it
        stamps[0, r, c] = mark
        size += 1
        for m in range(4):
            nr, nc = r + _MOVE_ROW[m], c + _MOVE_COL[m]
            if 0 <= nr < h and 0 <= nc < w and stamps[1, nr, nc] != mark and known[nr, nc] == free_value:
                stamps[1, nr, nc] = mark
                stack[top] = nr * w + nc
                top += 1
    return size


@njit(cache=True)
def frontier_within(dist, r0, c0, step, frontier, radius):  # type: ignore[no-untyped-def]
    """For each reachable lattice node (``dist >= 0``; node ``(i, j)`` at pixel
    ``(r0 + i * step, c0 + j * step)``): the number of frontier pixels within ``radius`` pixels
    (Euclidean) and the nearest of them (the first in row-major order among equals).

    Returns:
        ``(count, near_r, near_c)``, each ``int64[nh, nw]`` (``near_*`` where ``count > 0``).
    """
    nh, nw = dist.shape
    h, w = frontier.shape
    count = np.zeros((nh, nw), dtype=np.int64)
    best = np.full((nh, nw), 1 << 60, dtype=np.int64)
    near_r = np.zeros((nh, nw), dtype=np.int64)
    near_c = np.zeros((nh, nw), dtype=np.int64)
    r2 = radius * radius
    for pr in range(h):
        for pc in range(w):
            if not frontier[pr, pc]:
                continue
            i_lo = max(0, (pr - radius - r0 + step - 1) // step)
            i_hi = min(nh - 1, (pr + radius - r0) // step)
            j_lo = max(0, (pc - radius - c0 + step - 1) // step)
            j_hi = min(nw - 1, (pc + radius - c0) // step)
            for i in range(i_lo, i_hi + 1):
                dr = r0 + i * step - pr
                for j in range(j_lo, j_hi + 1):
                    if dist[i, j] < 0:
                        continue
                    dc = c0 + j * step - pc
                    d = dr * dr + dc * dc
                    if d > r2:
                        continue
                    count[i, j] += 1
                    if d < best[i, j]:
                        best[i, j] = d
                        near_r[i, j] = pr
                        near_c[i, j] = pc
    return count, near_r, near_c


@njit(cache=True)
def nodes_near_frontier(dist, r0, c0, step, frontier, radius, skip_i, skip_j):  # type: ignore[no-untyped-def]
    """Reachable lattice nodes with a frontier pixel within ``radius`` pixels (Euclidean).

    Every frontier pixel marks the nodes of the disc of ``radius`` around it; a node is kept
    when it is reachable (``dist >= 0``) and is not node ``(skip_i, skip_j)`` (the robot's own).

    Args:
        dist: ``int64[h, w]`` from :func:`lattice_distances` (``-1``: unreachable).
        r0, c0: Pixel of node ``(0, 0)``.
        step: Pixels per move.
        frontier: ``bool[H, W]`` frontier mask (:func:`update_frontier`).
        radius: Pixels; a node qualifies when ``dr² + dc² <= radius²`` for some frontier pixel.
        skip_i, skip_j: A node never kept.

    Returns:
        ``(nodes int64[k, 2], nearest int64[k, 2], count int64[k])``: the nodes in row-major
        order, for each the frontier pixel nearest to it (the first in row-major order among
        equals) and the number of frontier pixels within ``radius``.
    """
    nh, nw = dist.shape
    count, near_r, near_c = frontier_within(dist, r0, c0, step, frontier, radius)
    k = 0
    for i in range(nh):
        for j in range(nw):
            if count[i, j] > 0 and not (i == skip_i and j == skip_j):
                k += 1
    nodes = np.empty((k, 2), dtype=np.int64)
    nearest = np.empty((k, 2), dtype=np.int64)
    counts = np.empty(k, dtype=np.int64)
    q = 0
    for i in range(nh):
        for j in range(nw):
            if count[i, j] > 0 and not (i == skip_i and j == skip_j):
                nodes[q, 0], nodes[q, 1] = i, j
                nearest[q, 0], nearest[q, 1] = near_r[i, j], near_c[i, j]
                counts[q] = count[i, j]
                q += 1
    return nodes, nearest, counts
