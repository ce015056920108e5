"""The distilled posterior (oi.explorers.distilled): inputs, the value net, the chooser, files."""

import numpy as np
import pytest

from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.explorers.distilled import (
    CHANNELS,
    DistilledExplorer,
    build_value_net,
    decision_inputs,
    distilled_chooser,
    load_net,
    moment_inputs,
    pool_occupied,
    predicted_differences,
    save_net,
)
from oi.explorers.episode import run_episode
from oi.explorers.methods import METHOD_FEATURES, METHODS, MethodsExplorer
from oi.explorers.registry import make_explorer

torch = pytest.importorskip("torch")


def _pooled(h, w):
    x = np.zeros((3, h, w), dtype=np.float32)
    x[0], x[1], x[2] = 0.5, 0.25, 0.25
    return x


def test_decision_inputs_mark_the_robot_targets_and_routes_in_their_coarse_cells():
    routes = [np.array([[1, 2], [2, 2]]), np.zeros((0, 2)), np.array([[0, 4]])]
    x, tmask, rmask = decision_inputs(_pooled(4, 5), (3, 4), robot=(5, 9), targets=[(13, 2), None, (0, 19)],
                                      routes=routes, factor=4, size=(6, 7))
    at = {name: k for k, name in enumerate(CHANNELS)}
    assert x.shape == (len(CHANNELS), 6, 7) and tmask.shape == rmask.shape == (3, 42)
    assert np.argwhere(x[at["robot"]]).tolist() == [[1, 2]]
    assert np.flatnonzero(tmask[0]).tolist() == [3 * 7 + 0] and tmask[2, 0 * 7 + 4] == 1.0
    assert not tmask[1].any() and not rmask[1].any()
    np.testing.assert_allclose(rmask[0][[1 * 7 + 2, 2 * 7 + 2]], [0.5, 0.5])
    assert rmask.sum(axis=1).tolist() == [1.0, 0.0, 1.0]
    # the map is inside, the rest (the pooled map's 4th row and 5th column too) outside and unknown
    assert x[at["inside"]].sum() == 12 and x[at["inside"], 2, 3] == 1 and x[at["inside"], 3, 0] == 0
    assert x[at["free"], 0, 0] == 0.5 and x[at["free"], 3, 0] == 0.0 and x[at["unknown"], 3, 0] == 1.0
    assert x[at["unknown"], 5, 6] == 1.0 and x[at["obstacle"], 5, 6] == 0.0


def test_decision_inputs_reject_a_bad_factor_size_or_route_count():
    with pytest.raises(ConfigError, match="factor"):
        decision_inputs(_pooled(2, 2), (2, 2), (0, 0), [None], [np.zeros((0, 2))], 0)
    with pytest.raises(ConfigError, match="size"):
        decision_inputs(_pooled(3, 3), (3, 3), (0, 0), [None], [np.zeros((0, 2))], 4, (2, 3))
    with pytest.raises(ConfigError, match="one route per target"):
        decision_inputs(_pooled(3, 3), (3, 3), (0, 0), [None, None], [np.zeros((0, 2))], 4)


def _random_inputs(rng, m=7, h=11, w=9):
    x = rng.random((2, len(CHANNELS), h, w)).astype(np.float32)
    tmask = np.zeros((2, m, h * w), np.float32)
    tmask[:, np.arange(m), rng.integers(0, h * w, m)] = 1.0
    rmask = rng.random((2, m, h * w)).astype(np.float32) / (h * w)
    feats = rng.normal(size=(2, m, len(METHOD_FEATURES))).astype(np.float32)
    return [torch.as_tensor(a) for a in (x, tmask, rmask, feats)]


def test_the_value_net_scores_methods_alike_whatever_their_order_and_is_seeded():
    x, tmask, rmask, feats = _random_inputs(np.random.default_rng(0))
    net = build_value_net(6, 8, seed=3)
    with torch.no_grad():
        v = net(x, tmask, rmask, feats)
        order = torch.tensor([0, 3, 1, 2, 6, 5, 4])  # the reference first, the others shuffled
        w = net(x, tmask[:, order], rmask[:, order], feats[:, order])
        again = build_value_net(6, 8, seed=3)(x, tmask, rmask, feats)
        other = build_value_net(6, 8, seed=4)(x, tmask, rmask, feats)
    assert v.shape == (2, len(METHODS)) and torch.isfinite(v).all()
    torch.testing.assert_close(w, v[:, order])
    torch.testing.assert_close(again, v)
    assert not torch.allclose(other, v)
    with pytest.raises(ConfigError, match="width"):
        build_value_net(0)


def test_padding_the_map_beyond_its_inside_leaves_the_pooled_embedding_alone():
    net = build_value_net(4, 8, seed=0)
    rng = np.random.default_rng(1)
    targets, routes = [(4, 4), (12, 8)], [np.array([[1, 1]]), np.array([[3, 2], [2, 2]])]
    small = decision_inputs(_pooled(6, 5), (6, 5), (8, 8), targets, routes, 4)
    big = decision_inputs(_pooled(6, 5), (6, 5), (8, 8), targets, routes, 4, size=(6, 40))
    feats = rng.normal(size=(2, len(METHOD_FEATURES)))
    a, b = predicted_differences(net, small, feats), predicted_differences(net, big, feats)
    assert a[0] == 0.0 and b[0] == 0.0
    # the convolutions see zero padding in one and an unknown, outside band in the other: close, not equal
    assert abs(a[1] - b[1]) < 0.5 * max(abs(a[1]), 1e-3) + 0.05


def _constant_net(difference):
    """A net whose every non-reference method is predicted ``difference`` steps from the reference."""
    net = build_value_net(4, 8, seed=0)
    with torch.no_grad():
        for p in net.parameters():
            p.zero_()
        # v = head(features): is_reference is 1 for the reference, 0 elsewhere (standardised as is)
        net.head[0].weight[0, 4 * 4 + METHOD_FEATURES.index("is_reference")] = 1.0
        net.head[2].weight[0, 0] = 1.0
        net.head[4].weight[0, 0] = -difference
    return net


def test_the_chooser_departs_only_beyond_its_margin_and_is_the_reference_otherwise():
    env = ExplorationEnv(map_name="studio", max_steps=2000)
    net = _constant_net(-5.0)
    reference = run_episode(env, make_explorer("frontier-gain-nodes", env), seed=0)
    stays = MethodsExplorer(env, distilled_chooser(net, margin=5.0))
    same = run_episode(env, stays, seed=0)
    assert [k for _, k, _ in stays.log] == [0] * len(stays.log)
    assert same.path_length == reference.path_length
    departs = MethodsExplorer(env, distilled_chooser(net, margin=4.0))
    run_episode(env, departs, seed=0)
    assert any(k != 0 for _, k, _ in departs.log)
    with pytest.raises(ConfigError, match="margin"):
        distilled_chooser(net, margin=-1.0)


def test_moment_inputs_name_the_methods_whose_target_differs_from_the_reference():
    env = ExplorationEnv(map_name="house-3", max_steps=2000)
    seen = []

    def record(explorer, view, moment):
        candidates, (x, tmask, _) = moment_inputs(np.asarray(explorer.env.known_map), view, moment)
        seen.append((candidates, moment.targets, x.shape, tmask.sum(axis=1)))
        return 0

    run_episode(env, MethodsExplorer(env, record), seed=0)
    assert seen and any(c for c, *_ in seen)
    for candidates, targets, shape, rows in seen:
        assert all(targets[k] is not None and targets[k][:2] != targets[0][:2] for k in candidates)
        assert shape[0] == len(CHANNELS)
        assert rows.tolist() == [1.0 if t is not None else 0.0 for t in targets]


def test_a_saved_net_loads_with_its_config_and_predicts_the_same(tmp_path):
    net = build_value_net(4, 8, seed=2)
    path = tmp_path / "net.pt"
    save_net(path, net, {"width": 4, "hidden": 8, "margin": 1.5, "factor": 4})
    loaded, config = load_net(path)
    assert config["margin"] == 1.5 and not loaded.training
    inputs = decision_inputs(_pooled(5, 5), (5, 5), (2, 2), [(4, 4), (12, 8)],
                             [np.array([[1, 1]]), np.array([[3, 2]])], 4)
    feats = np.random.default_rng(0).normal(size=(2, len(METHOD_FEATURES)))
    np.testing.assert_array_equal(predicted_differences(loaded, inputs, feats),
                                  predicted_differences(net, inputs, feats))
    assert [p.name for p in tmp_path.iterdir()] == ["net.pt"]  # no temporary left


def test_loading_a_missing_or_foreign_file_says_which_file(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load_net(tmp_path / "absent.pt")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a torch file")
    with pytest.raises(ConfigError, match=r"bad\.pt"):
        load_net(bad)


def test_the_occupancy_channel_holds_the_drawn_share_inside_and_occupied_beyond():
    share = np.full((4, 5), 0.25, np.float32)
    x, _, _ = decision_inputs(_pooled(4, 5), (4, 5), (0, 0), [None], [np.zeros((0, 2))], 4, (6, 7), share)
    assert x.shape == (len(CHANNELS) + 1, 6, 7)
    assert x[-1, 3, 4] == 0.25 and x[-1, 5, 6] == 1.0 and x[-1, 0, 6] == 1.0
    with pytest.raises(ConfigError, match="occupancy"):
        decision_inputs(_pooled(4, 5), (4, 5), (0, 0), [None], [np.zeros((0, 2))], 4, occupancy=share[:3])
    net = build_value_net(4, 8, occupancy=True)
    assert net.enc[0].in_channels == len(CHANNELS) + 1


def test_pool_occupied_averages_each_coarse_cell_of_the_zero_padded_map():
    occupied = np.ones((5, 6), np.float32)
    pooled = pool_occupied(occupied, 4)
    assert pooled.shape == (2, 2)
    np.testing.assert_allclose(pooled, [[1.0, 8 / 16], [4 / 16, 2 / 16]])


def test_a_net_reading_drawn_houses_explores_a_generated_house_and_saves_its_config(tmp_path):
    net = build_value_net(4, 8, seed=0, occupancy=True)
    path = tmp_path / "occ.pt"
    config = {"width": 4, "hidden": 8, "margin": 0.0, "factor": 4, "occupancy": True, "samples": 2}
    save_net(path, net, config)
    env = ExplorationEnv(map_name="house-5", max_steps=3000)
    explorer = DistilledExplorer(env, path, seed=1)
    result = run_episode(env, explorer, seed=0)
    assert result.success and result.collisions == 0 and explorer.config["occupancy"] is True
