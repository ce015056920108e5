"""Learned map prediction (oi.explorers.prediction): pooling, snapshots, the net, the lookahead."""

import numpy as np
import pytest

from oi.envs.exploration.constants import FREE, UNKNOWN
from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.explorers.episode import run_episode
from oi.explorers.methods import MethodsExplorer, optimistic_costs
from oi.explorers.prediction import (
    Snapshots,
    collect_snapshots,
    pool_known,
    pool_truth,
    predict_occupancy,
    predicted_costs,
    train_net,
)

torch = pytest.importorskip("torch")


def test_pool_known_gives_the_shares_of_each_coarse_cell():
    known = np.full((5, 6), UNKNOWN, dtype=np.uint8)
    known[:4, :4] = FREE
    known[0, 0] = 0  # an obstacle
    x = pool_known(known, 4)
    assert x.shape == (3, 2, 2)
    np.testing.assert_allclose(x.sum(0), 1.0)
    assert x[0, 0, 0] == pytest.approx(15 / 16) and x[1, 0, 0] == pytest.approx(1 / 16)
    assert x[2, 0, 1] == 1.0 and x[2, 1, 0] == 1.0  # beyond the edge counts as unknown


def test_pool_truth_counts_beyond_the_edge_as_occupied():
    occupied = np.zeros((5, 4), dtype=bool)
    occupied[0, :2] = True
    y = pool_truth(occupied, 4)
    np.testing.assert_allclose(y, [[2 / 16], [12 / 16]])


def test_snapshots_label_the_true_map_and_weigh_unknown_cells_only():
    data = collect_snapshots([1], every=20)
    env = ExplorationEnv(map_name="house-1", max_steps=10000)
    truth = pool_truth(np.asarray(env.world.plan.occupied))
    assert len(data.inputs) >= 2 and data.seeds == [1] * len(data.inputs)
    for x, y, w in zip(data.inputs, data.labels, data.weights, strict=True):
        np.testing.assert_array_equal(y, truth)
        np.testing.assert_array_equal(w, x[2])  # the unknown share: 0 where the cell is known
    assert data.weights[0].sum() > data.weights[-1].sum()  # the map gets known
    with pytest.raises(ConfigError, match="every"):
        collect_snapshots([1], every=0)


def test_a_tiny_net_learns_one_map_and_predicts_only_unknown_pixels():
    truth = np.zeros((32, 32), dtype=bool)
    truth[:, 16:20] = True  # a wall down the middle, and walls around (on the coarse cells)
    truth[:4, :] = truth[-4:, :] = truth[:, :4] = truth[:, -4:] = True
    known = np.full((32, 32), UNKNOWN, dtype=np.uint8)
    known[:, :12] = np.where(truth[:, :12], 0, FREE)
    x = pool_known(known)
    data = Snapshots([x], [pool_truth(truth)], [x[2].copy()], [0])
    torch.set_num_threads(1)
    net, losses = train_net(data, seed=0, epochs=150, batch=1, width=4)
    assert losses[-1] < 0.2 * losses[0]
    p = predict_occupancy(net, known)
    assert p.shape == known.shape
    np.testing.assert_array_equal(p[:, :12], truth[:, :12].astype(np.float32))  # known pixels as known
    guess = p >= 0.5
    unknown = known == UNKNOWN
    assert np.mean(guess[unknown] == truth[unknown]) > 0.9
    assert guess[4:28, 16:20].all() and not guess[4:28, 22:26].any()


def test_predicted_costs_with_nothing_predicted_is_the_optimistic_lookahead():
    env = ExplorationEnv(map_name="house-1", max_steps=10000)
    got = {}

    def chooser(explorer, view, moment):
        if not got:
            zeros = np.zeros(explorer.env.known_map.shape, dtype=np.float32)
            got["pred"] = predicted_costs(explorer.env, explorer.planner, view, moment, zeros)
            got["opt"] = optimistic_costs(explorer.env, explorer.planner, view, moment)
            with pytest.raises(ConfigError, match="does not fit"):
                predicted_costs(explorer.env, explorer.planner, view, moment, zeros[1:])
            walls = np.ones_like(zeros)
            got["walls"] = predicted_costs(explorer.env, explorer.planner, view, moment, walls)
        return 0

    run_episode(env, MethodsExplorer(env, chooser), seed=0)
    np.testing.assert_array_equal(got["pred"], got["opt"])
    # all unknown walls: the world is what is known, covered at once or never cheaper than optimistic
    finite = np.isfinite(got["walls"])
    assert finite.any() and (got["walls"][finite] <= got["opt"][finite]).all()
