"""Frontiers (Yamauchi 1997): known free cells next to unknown ones, where exploration continues."""

from __future__ import annotations

import numpy as np


def frontier_cells(known_free: np.ndarray, unknown: np.ndarray) -> np.ndarray:
    """``bool[H, W]``: cells that are known free and have a 4-neighbour that is unknown.

    Args:
        known_free: ``bool[H, W]`` cells seen to be free.
        unknown: ``bool[H, W]`` cells not seen yet (cells off the grid count as not unknown).
    """
    if known_free.shape != unknown.shape:
        raise ValueError(f"shapes differ: {known_free.shape} and {unknown.shape}")
    near = np.zeros_like(unknown)
    near[1:, :] |= unknown[:-1, :]
    near[:-1, :] |= unknown[1:, :]
    near[:, 1:] |= unknown[:, :-1]
    near[:, :-1] |= unknown[:, 1:]
    return known_free & near


def count_within(mask: np.ndarray, radius: int) -> np.ndarray:
    """``int64[H, W]``: cells of ``mask`` within Chebyshev distance ``radius`` of each cell.

    A summed-area table makes this ``O(H W)`` whatever the radius.
    """
    if radius < 0:
        raise ValueError(f"radius must be >= 0, got {radius}")
    h, w = mask.shape
    table = np.zeros((h + 1, w + 1), dtype=np.int64)
    table[1:, 1:] = mask.astype(np.int64).cumsum(axis=0).cumsum(axis=1)
    rows = np.arange(h)
    cols = np.arange(w)
    r0 = np.clip(rows - radius, 0, h)[:, None]
    r1 = np.clip(rows + radius + 1, 0, h)[:, None]
    c0 = np.clip(cols - radius, 0, w)[None, :]
    c1 = np.clip(cols + radius + 1, 0, w)[None, :]
    return table[r1, c1] - table[r0, c1] - table[r1, c0] + table[r0, c0]  # type: ignore[no-any-return]
