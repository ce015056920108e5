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

