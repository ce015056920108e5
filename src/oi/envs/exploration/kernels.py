"""Compiled per-step work of the exploration simulator (numba).

All arrays live on the padded map (see :mod:`oi.envs.exploration.world`), so no index ever leaves
them and no bounds are checked. Every function here does work that depends on the laser and the
robot, never on the size of the map, except the once-per-map labellings :func:`lattice_components`
and :func:`component_view` (the free pixels' components are :func:`oi.planning.kernels.label_components`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from oi.envs.exploration.constants import FREE, OBSTACLE, PATCH_SIZE, ROBOT, ROBOT_HEADING, UNKNOWN

_MOVE_ROW = np.array([-1, 1, 0, 0], dtype=np.int64)
_MOVE_COL = np.array([0, 0, -1, 1], dtype=np.int64)


@njit(cache=True)
def scan(occupied, known, row, col, d_row, d_col, skip, start, end):  # type: ignore[no-untyped-def]
    """Cast the laser from ``(row, col)``; mark what it sees in ``known``; return new free pixels.

    Walks the ray tree ``[start, end)``: a free cell becomes ``FREE``; an obstacle cell becomes
    ``OBSTACLE`` and every beam continuation behind it is skipped.
    """
    new = 0
    if known[row, col] == UNKNOWN:
        known[row, col] = FREE
        new += 1
    i = start
    while i < end:
        r = row + d_row[i]
        c = col + d_col[i]
        if occupied[r, c]:
            if known[r, c] == UNKNOWN:
                known[r, c] = OBSTACLE
            i = skip[i]
        else:
            if known[r, c] == UNKNOWN:
                known[r, c] = FREE
                new += 1
            i += 1
    return new


@njit(cache=True)
def scan_flat(occupied, known, base, offset, skip, start, end):  # type: ignore[no-untyped-def]
    """:func:`scan` on the flattened padded maps: ``base`` is the robot's flat index and
    ``offset[i]`` node ``i``'s flat offset (``d_row * width + d_col``), so a node costs one add and
    two loads. The same pixels change, in the same order."""
    new = 0
    if known[base] == UNKNOWN:
        known[base] = FREE
        new += 1
    i = start
    while i < end:
        q = base + offset[i]
        if occupied[q]:
            if known[q] == UNKNOWN:
                known[q] = OBSTACLE
            i = skip[i]
        else:
            if known[q] == UNKNOWN:
                known[q] = FREE
                new += 1
            i += 1
    return new


@njit(cache=True)
def move_free(pose_free, row, col, m, step):  # type: ignore[no-untyped-def]
    """Whether the move ``m`` (0 up, 1 down, 2 left, 3 right) of ``step`` pixels from ``(row, col)``
    is collision-free: the robot fits at every pixel of the swept segment."""
    for k in range(1, step + 1):  # noqa: SIM110  (a loop: numba compiles no generator into all())
        if not pose_free[row + k * _MOVE_ROW[m], col + k * _MOVE_COL[m]]:
            return False
    return True


@njit(cache=True)
def advance(  # type: ignore[no-untyped-def]
    occupied,
    pose_free,
    known,
    offset,
    skip,
    bounds,
    state,
    action,
    step_pixels,
    mask,
    obs,
    body_row,
    body_col,
    head_row,
    head_col,
):
    """One simulator step: move (or collide), scan, update the action mask, write the observation.

    Args:
        occupied: ``bool[H, W]`` true map (padded).
        pose_free: ``bool[H, W]``: the robot's disk fits when centred on the pixel.
        known: ``uint8[H, W]`` known map, updated in place.
        offset, skip, bounds: The ray tree (:class:`oi.envs.exploration.raycast.RayTree`), its
            offsets flattened for these maps' width (``d_row * W + d_col``; see :func:`scan_flat`).
        state: ``int64[3]``: row, column, heading; updated in place.
        action: Move index (0 up, 1 down, 2 left, 3 right), or -1 to scan without moving (reset).
        step_pixels: Move length in pixels.
        mask: ``bool[4]``: on entry the mask of the current pose; on exit that of the new pose.
        obs: ``uint8[80, 80]`` written with the observation patch.
        body_row, body_col: Offsets of the robot's body pixels (drawn in the observation).
        head_row, head_col: ``int64[4, k]``: offsets of the heading line per heading.

    Returns:
        ``(collided, new_free_pixels)``.
    """
    collided = False
    new = 0
    if action >= 0:
        if mask[action]:
            state[0] += _MOVE_ROW[action] * step_pixels
            state[1] += _MOVE_COL[action] * step_pixels
            state[2] = action
        else:
            collided = True
    row, col, heading = state[0], state[1], state[2]
    if not collided:
        new = scan_flat(occupied.reshape(-1), known.reshape(-1), row * known.shape[1] + col, offset, skip,
                        bounds[heading, 0], bounds[heading, 1])
        for m in range(4):
            mask[m] = move_free(pose_free, row, col, m, step_pixels)
    half = PATCH_SIZE // 2
    for i in range(PATCH_SIZE):
        for j in range(PATCH_SIZE):
            obs[i, j] = known[row - half + i, col - half + j]
    for k in range(body_row.shape[0]):
        obs[half + body_row[k], half + body_col[k]] = ROBOT
    for k in range(head_row.shape[1]):
        obs[half + head_row[heading, k], half + head_col[heading, k]] = ROBOT_HEADING
    return collided, new


@njit(cache=True)
def _find(parent, a):  # type: ignore[no-untyped-def]
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@njit(cache=True)
def lattice_components(pose_free, step):  # type: ignore[no-untyped-def]
    """Components of the pose lattices: poses joined by collision-free moves of ``step`` pixels.

    A pose ``(r, c)`` lies on the lattice of offset ``(r % step, c % step)``; two poses one step
    apart are joined when the swept path between them is collision-free (the test of
    :func:`advance`: every pixel of the segment is a pose). Every pose belongs to exactly one
    component (run once per map); components are numbered in the row-major order of their first
    pose. Runs of poses downward and rightward make each move a constant-time test, and
    union-find joins the poses in one pass.

    Returns:
        ``labels`` ``int64[H, W]`` (``-1`` where the robot does not fit) and ``sizes``
        ``int64[n]``, the number of poses of each component.
    """
    h, w = pose_free.shape
    cap = min(step + 1, 127)  # runs only matter up to step + 1: small integers suffice
    down = np.zeros((h + 1, w), dtype=np.int8)  # poses from (r, c) downward, itself included
    right = np.zeros((h, w + 1), dtype=np.int8)
    for r in range(h - 1, -1, -1):
        for c in range(w - 1, -1, -1):
            if pose_free[r, c]:
                down[r, c] = min(down[r + 1, c] + 1, cap)
                right[r, c] = min(right[r, c + 1] + 1, cap)
    # union-find with the smaller index as root: a component's root is its first pose
    parent = np.arange(h * w, dtype=np.int32)
    for r in range(h):
        for c in range(w):
            if not pose_free[r, c]:
                continue
            p = r * w + c
            if c + step < w and right[r, c] > step:
                a, b = _find(parent, p), _find(parent, p + step)
                if a != b:
                    parent[max(a, b)] = min(a, b)
            if r + step < h and down[r, c] > step:
                a, b = _find(parent, p), _find(parent, p + step * w)
                if a != b:
                    parent[max(a, b)] = min(a, b)
    labels = np.full((h, w), -1, dtype=np.int64)
    flat = labels.reshape(h * w)
    n = 0
    for p in range(h * w):
        if pose_free[p // w, p % w]:
            root = _find(parent, p)
            if root == p:
                flat[p] = n
                n += 1
            else:
                flat[p] = flat[root]
    sizes = np.zeros(n, dtype=np.int64)
    for p in range(h * w):
        if flat[p] >= 0:
            sizes[flat[p]] += 1
    return labels, sizes


@njit(cache=True)
def _scan_counting(occupied, seen, row, col, d_row, d_col, skip, start, end, blocks, block):  # type: ignore[no-untyped-def]
    """:func:`scan` into ``seen``, also taking each newly seen free pixel off its block count."""
    new = 0
    if seen[row, col] == UNKNOWN:
        seen[row, col] = FREE
        blocks[row // block, col // block] -= 1
        new += 1
    i = start
    while i < end:
        r = row + d_row[i]
        c = col + d_col[i]
        if occupied[r, c]:
            i = skip[i]
        else:
            if seen[r, c] == UNKNOWN:
                seen[r, c] = FREE
                blocks[r // block, c // block] -= 1
                new += 1
            i += 1
    return new


@njit(cache=True)
def component_view(  # type: ignore[no-untyped-def]
    occupied, pose_free, region, d_row, d_col, skip, bounds, row, col, step, all_headings, labels, label
):
    """Free pixels the laser can see from any pose reachable from ``(row, col)`` (run per map).

    The count is that of the union of the scans from every pose of the pose lattice reachable
    from the start by collision-free moves of ``step`` pixels (its breadth-first search, scanning
    from each pose, is the reference the tests compare with), computed faster: the poses are first
    collected by a breadth-first search without scanning; then the poses of a sparse sub-lattice
    (every third node each way, less than the laser's range apart) are scanned, which sees nearly
    everything; then every other pose is scanned only if some free pixel of the start's region
    that it could reach is still unseen (per 8 x 8 block counts), since otherwise its scan adds
    nothing. Only scans that cannot add a pixel are skipped, so the count is exact.

    Args:
        occupied, pose_free: As in :func:`advance`.
        region: ``bool[H, W]``: the 4-connected free region of the start (every pixel a beam
            from a pose of the lattice can see lies in it).
        d_row, d_col, skip, bounds: The ray tree.
        row, col: The start pose (padded pixels).
        step: Move length in pixels.
        all_headings: Scan with the tree of each of the four headings (narrow field of view).
        labels: ``int64[h, w]`` lattice-node labels of this lattice (``-1``: not yet visited),
            node ``(i, j)`` being pixel ``(row % step + i * step, col % step + j * step)``;
            the nodes reached are set to ``label``.
        label: The label of this component.

    Returns:
        The number of distinct free pixels seen.
    """
    h, w = occupied.shape
    r0 = row % step
    c0 = col % step
    lh, lw = labels.shape
    queue = np.empty(lh * lw, dtype=np.int64)
    i0, j0 = (row - r0) // step, (col - c0) // step
    labels[i0, j0] = label
    queue[0] = i0 * lw + j0
    head, tail = 0, 1
    while head < tail:
        node = queue[head]
        head += 1
        i, j = node // lw, node % lw
        r, c = r0 + i * step, c0 + j * step
        for m in range(4):
            ni, nj = i + _MOVE_ROW[m], j + _MOVE_COL[m]
            if ni < 0 or nj < 0 or ni >= lh or nj >= lw or labels[ni, nj] >= 0:
                continue
            if move_free(pose_free, r, c, m, step):
                labels[ni, nj] = label
                queue[tail] = ni * lw + nj
                tail += 1
    block = 8
    bh, bw = (h + block - 1) // block, (w + block - 1) // block
    blocks = np.zeros((bh, bw), dtype=np.int64)
    for r in range(h):
        for c in range(w):
            if region[r, c]:
                blocks[r // block, c // block] += 1
    reach = 0
    for q in range(d_row.shape[0]):
        reach = max(reach, abs(d_row[q]), abs(d_col[q]))
    seen = np.full((h, w), UNKNOWN, dtype=np.uint8)
    n_headings = 4 if all_headings else 1
    total = 0
    for sweep in range(2):
        for q in range(tail):
            i, j = queue[q] // lw, queue[q] % lw
            coarse = i % 3 == 0 and j % 3 == 0
            if coarse != (sweep == 0):
                continue
            r, c = r0 + i * step, c0 + j * step
            if sweep == 1:
                useful = False
                for bi in range(max(0, (r - reach) // block), min(bh - 1, (r + reach) // block) + 1):
                    for bj in range(max(0, (c - reach) // block), min(bw - 1, (c + reach) // block) + 1):
                        if blocks[bi, bj] > 0:
                            useful = True
                            break
                    if useful:
                        break
                if not useful:
                    continue
            for hd in range(n_headings):
                total += _scan_counting(
                    occupied, seen, r, c, d_row, d_col, skip, bounds[hd, 0], bounds[hd, 1], blocks, block
                )
    return total
