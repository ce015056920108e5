"""Saved agents: plain arrays plus config, the same greedy policy after loading, clear errors."""

import json

import numpy as np
import pytest

from oi.agents import load_agent, make_agent, preset
from oi.errors import CheckpointError
from oi.experiments.paper.problems import make_problem
from oi.runners.sequential import evaluate, train


@pytest.mark.parametrize("method", ["oi", "noint", "oc", "ac"])
def test_save_then_load_gives_the_same_policy(method, tmp_path):
    problem = make_problem("oi/FourRooms-v0", 300)
    agent = make_agent(preset(method), problem.n_states, 4, problem.tables, seed=0)
    train(problem.make_env(), agent, 15, seed=0)
    agent.save(tmp_path / "a.npz")
    loaded = load_agent(tmp_path / "a.npz")
    assert loaded.method == method and loaded.config == agent.config
    for name, value in agent.arrays().items():
        np.testing.assert_array_equal(loaded.arrays()[name], value)
    a = evaluate(problem.make_env(), agent, 4, seed=3).lengths
    b = evaluate(problem.make_env(), loaded, 4, seed=3).lengths
    np.testing.assert_array_equal(a, b)
    with np.load(tmp_path / "a.npz", allow_pickle=False) as data:  # no pickle needed to read it
        assert json.loads(str(data["meta"]))["method"] == method


def test_load_errors_name_the_file(tmp_path):
    with pytest.raises(CheckpointError, match="no saved agent"):
        load_agent(tmp_path / "missing.npz")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip file")
    with pytest.raises(CheckpointError, match=r"junk\.npz"):
        load_agent(junk)
    (tmp_path / "empty.npz").write_bytes(b"")
    with pytest.raises(CheckpointError, match="empty"):
        load_agent(tmp_path / "empty.npz")
    good = tmp_path / "good.npz"
    problem = make_problem("oi/FourRooms-v0", 100)
    make_agent(preset("oi"), problem.n_states, 4, problem.tables).save(good)
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    with pytest.raises(CheckpointError, match="truncated"):
        load_agent(truncated)
    listed = tmp_path / "listed.npz"
    np.savez(listed, meta=np.array(json.dumps([1, 2])))
    with pytest.raises(CheckpointError, match="header"):
        load_agent(listed)
    with np.load(good, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files if k != "table_names"}
    np.savez(tmp_path / "no_tables.npz", **arrays)
    with pytest.raises(CheckpointError, match="table_names"):
        load_agent(tmp_path / "no_tables.npz")
    other = tmp_path / "other.npz"
    np.savez(other, meta=np.array(json.dumps({"format": "something-else"})))
    with pytest.raises(CheckpointError, match="header"):
        load_agent(other)


def test_config_validation_names_the_field():
    from oi.errors import ConfigError

    with pytest.raises(ConfigError, match=r"lr_meta must be a finite number >= 0, got -0.1"):
        preset("oi", lr_meta=-0.1)
    with pytest.raises(ConfigError, match="meta_update"):
        preset("oi", meta_update="sometimes")
    with pytest.raises(ConfigError, match="'lr_bogus'"):
        preset("ac", lr_bogus=1.0)
    with pytest.raises(ConfigError, match="unknown method 'dqn'"):
        preset("dqn")
