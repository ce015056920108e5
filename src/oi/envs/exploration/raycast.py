"""The 2D laser as a precomputed ray tree, so that a scan is one pass over array offsets.

The robot always stands on a pixel centre, so the cells a beam crosses, relative to the robot, do
not depend on where it stands. Each beam is traced once with an exact grid traversal (Amanatides
and Woo 1987) that moves to a 4-neighbour at every step: a beam therefore never passes between two
obstacle pixels that touch only at a corner, and cannot leak through a wall one pixel thick,
diagonal walls included. The beams are merged into a prefix tree stored in depth-first order with
a skip index per node: a scan walks the array, and when a cell is an obstacle jumps over every
continuation behind it (:func:`oi.envs.exploration.kernels.scan`). The work per scan is the number
of distinct cells the laser can reach, independent of the map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

#: Heading angles in degrees, in action order (up, down, left, right); 0 degrees points right.
HEADING_DEGREES: tuple[float, ...] = (90.0, 270.0, 180.0, 0.0)


@dataclass(frozen=True)
class RayTree:
    """The beams of one laser configuration, for each of the four headings.

    Attributes:
        d_row: ``int64[n]``: row offset of each tree node from the robot.
        d_col: ``int64[n]``: column offset of each tree node.
        skip: ``int64[n]``: index of the first node after this node's subtree.
        bounds: ``int64[4, 2]``: ``[start, end)`` of the tree of each heading in the arrays.
        n_beams: Beams per scan.
    """

    d_row: np.ndarray
    d_col: np.ndarray
    skip: np.ndarray
    bounds: np.ndarray
    n_beams: int


def beam_cells(angle_degrees: float, range_pixels: float) -> list[tuple[int, int]]:
    """Cells ``(d_row, d_col)`` a beam from a pixel centre enters within ``range_pixels``, in order.

    ``angle_degrees`` is counter-clockwise from the right (``+col``); 90 degrees points up
    (``-row``). A cell is included when the beam enters it at a distance of at most the range.
    """
    a = math.radians(angle_degrees)
    dx, dy = math.cos(a), -math.sin(a)
    step_x, step_y = (1 if dx > 0 else -1), (1 if dy > 0 else -1)
    delta_x = 1.0 / abs(dx) if abs(dx) > 1e-12 else math.inf
    delta_y = 1.0 / abs(dy) if abs(dy) > 1e-12 else math.inf
    t_x, t_y = 0.5 * delta_x, 0.5 * delta_y
    col = row = 0
    cells: list[tuple[int, int]] = []
    while True:
        if t_x < t_y:
            t, col, t_x = t_x, col + step_x, t_x + delta_x
        else:
            t, row, t_y = t_y, row + step_y, t_y + delta_y
        if t > range_pixels:
            return cells
        cells.append((row, col))


def beam_angles(heading: int, fov_degrees: float, resolution_degrees: float) -> np.ndarray:
    """Beam angles (degrees) of a scan for ``heading`` (an action index)."""
    if fov_degrees >= 360.0:
        n = max(1, round(360.0 / resolution_degrees))
        return np.arange(n) * (360.0 / n)
    n = math.floor(fov_degrees / resolution_degrees + 1e-9) + 1
    return HEADING_DEGREES[heading] - fov_degrees / 2 + np.arange(n) * resolution_degrees


@lru_cache(maxsize=32)
def build_ray_tree(range_pixels: float, fov_degrees: float, resolution_degrees: float) -> RayTree:
    """Build (and cache) the ray tree of a laser configuration."""
    d_row: list[int] = []
    d_col: list[int] = []
    skip: list[int] = []
    bounds = np.zeros((4, 2), dtype=np.int64)
    n_beams = 0
    headings = [0] if fov_degrees >= 360.0 else [0, 1, 2, 3]
    for heading in headings:
        angles = beam_angles(heading, fov_degrees, resolution_degrees)
        n_beams = len(angles)
        trie: dict[tuple[int, int], dict] = {}
        for angle in angles:
            node = trie
            for cell in beam_cells(float(angle), range_pixels):
                node = node.setdefault(cell, {})
        start = len(d_row)
        _flatten(trie, d_row, d_col, skip)
        bounds[heading] = (start, len(d_row))
    if len(headings) == 1:
        bounds[:] = bounds[0]
    as_array = lambda v: np.asarray(v, dtype=np.int64)  # noqa: E731
    return RayTree(as_array(d_row), as_array(d_col), as_array(skip), bounds, n_beams)


def _flatten(trie: dict, d_row: list[int], d_col: list[int], skip: list[int]) -> None:
    """Append ``trie`` in depth-first order; ``skip[i]`` is set once node ``i``'s subtree is out."""
    stack: list[tuple[tuple[int, int], dict, bool]] = [(c, t, False) for c, t in reversed(trie.items())]
    open_nodes: list[int] = []
    while stack:
        cell, children, done = stack.pop()
        if done:
            skip[open_nodes.pop()] = len(d_row)
            continue
        open_nodes.append(len(d_row))
        d_row.append(cell[0])
        d_col.append(cell[1])
        skip.append(-1)
        stack.append((cell, children, True))
        stack.extend((c, t, False) for c, t in reversed(children.items()))
