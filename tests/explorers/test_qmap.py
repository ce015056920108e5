"""The map-and-candidate net (oi.explorers.qmap): input encoding, the net, the chooser."""

import numpy as np
import pytest

from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.explorers.episode import run_episode
from oi.explorers.methods import MethodsExplorer
from oi.explorers.qmap import CHANNELS, build_net, encode, predict, qmap_chooser, route_cells
from oi.planning.targets import Route

torch = pytest.importorskip("torch")


def _pooled(h, w):
    x = np.zeros((3, h, w), dtype=np.float32)
    x[0] = 0.5
    x[1] = 0.25
    x[2] = 0.25
    return x


def test_encode_marks_the_robot_target_and_routes_in_their_coarse_cells():
    x = encode(_pooled(4, 5), (3, 4), robot=(5, 9), target=(13, 2), route=np.array([[1, 2], [2, 2]]),
               reference_target=(0, 19), reference_route=np.array([[0, 4]]), factor=4, size=(6, 7))
    assert x.shape == (len(CHANNELS), 6, 7)
    at = {name: k for k, name in enumerate(CHANNELS)}
    assert np.argwhere(x[at["robot"]]).tolist() == [[1, 2]]
    assert np.argwhere(x[at["target"]]).tolist() == [[3, 0]]
    assert np.argwhere(x[at["reference_target"]]).tolist() == [[0, 4]]
    assert np.argwhere(x[at["route"]]).tolist() == [[1, 2], [2, 2]]
    assert np.argwhere(x[at["reference_route"]]).tolist() == [[0, 4]]
    assert x[at["inside"]].sum() == 12 and x[at["inside"], 2, 3] == 1 and x[at["inside"], 3, 0] == 0
    assert x[at["free"], 0, 0] == 0.5 and x[at["unknown"], 5, 6] == 1.0 and x[at["free"], 5, 6] == 0.0


def test_encode_rejects_a_bad_factor_and_a_small_size():
    with pytest.raises(ConfigError, match="factor"):
        encode(_pooled(2, 2), (2, 2), (0, 0), (0, 0), np.zeros((0, 2)), (0, 0), np.zeros((0, 2)), 0)
    with pytest.raises(ConfigError, match="size"):
        encode(_pooled(3, 3), (3, 3), (0, 0), (0, 0), np.zeros((0, 2)), (0, 0), np.zeros((0, 2)), 4, (2, 3))


def test_route_cells_are_the_distinct_coarse_cells_of_the_poses():
    route = Route(target=(0, 12), moves=[3, 3, 3, 1, 1], gain_pixels=0, start=(0, 0), step=3)
    assert route_cells(route, 4).tolist() == [[0, 0], [0, 1], [0, 2], [1, 2]]


def test_the_net_scores_any_number_of_any_sized_inputs_and_is_deterministic_for_a_seed():
    x = np.random.default_rng(0).random((5, len(CHANNELS), 12, 9)).astype(np.float32)
    a, b, c = (predict(build_net(4, s), x) for s in (3, 3, 4))
    assert a.shape == (5,) and np.isfinite(a).all()
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert predict(build_net(4, 3), x[:2, :, :7, :5]).shape == (2,)
    with pytest.raises(ConfigError, match="width"):
        build_net(0)


def test_the_chooser_departs_only_beyond_its_margin():
    env = ExplorationEnv(map_name="studio", max_steps=2000)
    net = build_net(4, 0)
    with torch.no_grad():  # a net that predicts -5 steps for every candidate
        for p in net.parameters():
            p.zero_()
        net.head[-1].bias.fill_(-5.0)
    reference = MethodsExplorer(env)
    run_episode(env, reference, seed=0)
    stays = MethodsExplorer(env, qmap_chooser(net, margin=5.0))
    run_episode(env, stays, seed=0)
    assert [k for _, k, _ in stays.log] == [k for _, k, _ in reference.log] == [0] * len(reference.log)
    departs = MethodsExplorer(env, qmap_chooser(net, margin=4.0))
    run_episode(env, departs, seed=0)
    assert any(k != 0 for _, k, _ in departs.log)
