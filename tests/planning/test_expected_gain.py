"""The expected gain on a predicted map (oi.planning.expected_gain): the optimistic gain when every
pixel is surely free, nothing behind a sure wall, products along a beam, the best beam per pixel."""

from __future__ import annotations

import numpy as np
import pytest

from oi.envs.exploration.raycast import build_ray_tree
from oi.planning.expected_gain import ExpectedGainScratch, expected_gain, expected_gains
from oi.planning.kernels import optimistic_gain

FREE, UNKNOWN, WALL = 0, 1, 2


def _map(seed: int, shape: tuple[int, int] = (60, 70)) -> np.ndarray:
    rng = np.random.default_rng(seed)
    known = rng.choice(np.array([FREE, UNKNOWN, WALL], dtype=np.uint8), size=shape, p=[0.45, 0.45, 0.1])
    known[20:40, 20:40] = FREE
    return known


def _scan() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    tree = build_ray_tree(20.0, 360.0, 1.0)
    return tree.d_row, tree.d_col, tree.skip


def _optimistic(known: np.ndarray, cells: np.ndarray) -> np.ndarray:
    d_row, d_col, skip = _scan()
    stamp = np.zeros(known.shape, dtype=np.int64)
    return np.array([optimistic_gain(known, FREE, UNKNOWN, r, c, d_row, d_col, skip, 0, d_row.shape[0], stamp,
                                     q + 1) for q, (r, c) in enumerate(cells)])


CELLS = np.array([[30, 30], [22, 38], [5, 5], [0, 69], [59, 0], [35, 21]])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_surely_free_unknown_space_gives_the_optimistic_gain_exactly(seed: int) -> None:
    known = _map(seed)
    got = expected_gains(known, FREE, UNKNOWN, np.ones(known.shape), CELLS, _scan())
    np.testing.assert_array_equal(got, _optimistic(known, CELLS).astype(np.float64))
    assert got.min() > 0


@pytest.mark.parametrize("seed", [0, 3])
def test_a_hard_prediction_is_the_optimistic_gain_with_the_predicted_walls_blocking(seed: int) -> None:
    known = _map(seed)
    predicted_wall = np.random.default_rng(seed + 10).random(known.shape) < 0.2
    free_prob = (~predicted_wall).astype(np.float64)
    walled = known.copy()
    walled[(known == UNKNOWN) & predicted_wall] = WALL
    got = expected_gains(known, FREE, UNKNOWN, free_prob, CELLS, _scan(), ExpectedGainScratch())
    np.testing.assert_array_equal(got, _optimistic(walled, CELLS).astype(np.float64))


def test_nothing_is_gained_behind_a_sure_wall_of_unknown_pixels() -> None:
    known = np.full((41, 41), UNKNOWN, dtype=np.uint8)
    known[15:26, 15:26] = FREE
    free_prob = np.ones(known.shape)
    ring = np.zeros(known.shape, dtype=bool)
    ring[14:27, 14:27] = True
    ring[15:26, 15:26] = False
    free_prob[ring] = 0.0  # the unknown ring around the free room is surely a wall
    assert expected_gains(known, FREE, UNKNOWN, free_prob, np.array([[20, 20]]), _scan())[0] == 0.0
    free_prob[ring] = 0.5
    half = expected_gains(known, FREE, UNKNOWN, free_prob, np.array([[20, 20]]), _scan())[0]
    full = expected_gains(known, FREE, UNKNOWN, np.ones(known.shape), np.array([[20, 20]]), _scan())[0]
    assert 0.0 < half < 0.5 * full


def _one(known: np.ndarray, p: np.ndarray, d_row: list[int], d_col: list[int], skip: list[int]) -> float:
    a = [np.array(v, dtype=np.int64) for v in (d_row, d_col, skip)]
    stamp = np.zeros(known.shape, dtype=np.int64)
    best = np.zeros(known.shape)
    return float(expected_gain(known, FREE, UNKNOWN, p, 0, 0, a[0], a[1], a[2], 0, len(d_row), stamp, 1, best,
                               0.0))


def test_a_beam_multiplies_the_probabilities_and_a_pixel_counts_its_best_beam() -> None:
    known = np.full((2, 4), UNKNOWN, dtype=np.uint8)
    known[0, 0] = FREE
    p = np.array([[1.0, 0.5, 0.4, 0.3], [0.8, 0.2, 1.0, 1.0]])
    # one beam (0,1) -> (0,2) -> (0,3): p1 + p1 p2 + p1 p2 p3
    assert _one(known, p, [0, 0, 0], [1, 2, 3], [3, 3, 3]) == pytest.approx(0.5 + 0.2 + 0.06)
    # a fork at (0,1): children (0,2) and (1,2)
    assert _one(known, p, [0, 0, 1], [1, 2, 2], [3, 2, 3]) == pytest.approx(0.5 + 0.5 * 0.4 + 0.5 * 1.0)
    # two beams reach (0,2): through (0,1) (0.5) and through (1,1) (0.2); it counts 0.4 x 0.5 once
    assert _one(known, p, [0, 0, 1, 0], [1, 2, 1, 2], [2, 2, 4, 4]) == pytest.approx(0.5 + 0.2 + 0.5 * 0.4)
    assert _one(known, p, [1, 0, 0, 0], [1, 2, 1, 2], [2, 2, 4, 4]) == pytest.approx(0.2 + 0.5 + 0.5 * 0.4)
    # a known obstacle ends the beam; a known free pixel lets it through unchanged
    known[0, 1] = WALL
    assert _one(known, p, [0, 0, 0], [1, 2, 3], [3, 3, 3]) == 0.0
    known[0, 1] = FREE
    assert _one(known, p, [0, 0, 0], [1, 2, 3], [3, 3, 3]) == pytest.approx(0.4 + 0.12)


def test_bad_inputs_say_what_was_expected() -> None:
    known = _map(0)
    with pytest.raises(ValueError, match="does not fit the known map"):
        expected_gains(known, FREE, UNKNOWN, np.ones((3, 3)), CELLS, _scan())
    with pytest.raises(ValueError, match="cutoff"):
        expected_gains(known, FREE, UNKNOWN, np.ones(known.shape), CELLS, _scan(), cutoff=1.0)
