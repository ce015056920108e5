"""The one greedy-deployment rule (oi.agents.deployment.deployed_termination) and the explicit
setting for learning option values (OptionInterruptionConfig.learn_option_values)."""

import json

import numpy as np
import pytest

from oi.agents.config import OptionInterruptionConfig as Config
from oi.agents.config import config_to_dict, config_values, parse_setting, preset
from oi.agents.deployment import GREEDY_THRESHOLD, deployed_termination
from oi.agents.tabular import load_agent, make_agent
from oi.errors import ConfigError
from oi.experiments.paper.problems import make_problem
from oi.runners.compiled import train_fast


def test_each_mode_on_scalars_and_arrays():
    assert GREEDY_THRESHOLD == 0.5
    assert deployed_termination("threshold", 0.6) and not deployed_termination("threshold", 0.5)
    assert deployed_termination("sampled", 0.3, draw=0.29)
    assert not deployed_termination("sampled", 0.3, draw=0.3)
    assert not deployed_termination("preferred", 0.9, best=2, running=2)
    assert deployed_termination("preferred", 0.9, best=1, running=2)
    assert not deployed_termination("loop_free", 0.4, best=1, running=2)
    assert not deployed_termination("never", 1.0)
    assert deployed_termination("value", 0.0, value_better=True)
    beta = np.array([0.2, 0.7, 0.9])
    best, running = np.array([0, 1, 2]), np.array([0, 0, 2])
    np.testing.assert_array_equal(deployed_termination("preferred", beta, best, running),
                                  [False, True, False])
    np.testing.assert_array_equal(deployed_termination("threshold", beta), [False, True, True])
    np.testing.assert_array_equal(deployed_termination("never", beta), [False] * 3)
    np.testing.assert_array_equal(deployed_termination("sampled", beta, draw=np.full(3, 0.5)),
                                  [False, True, True])
    with pytest.raises(ValueError, match="'sometimes'"):
        deployed_termination("sometimes", 0.5)


def _run(config):
    problem = make_problem("oi/FourRooms-v0", 300)
    return train_fast(config, problem.world, problem.n_states, problem.tables, 30, 300, 5)


def test_option_values_learn_where_read_or_where_asked():
    stats, arrays = _run(preset("oi"))
    assert not arrays["Q"].any()  # None: the paper's rule and sampled deployment read no Q_Ω
    asked_stats, asked = _run(preset("oi", learn_option_values=True))
    assert asked["Q"].any()
    np.testing.assert_array_equal(asked_stats, stats)  # Q_Ω feeds nothing else here
    for name in ("theta", "vartheta", "V"):
        np.testing.assert_array_equal(asked[name], arrays[name])
    _, implicit = _run(preset("oi", greedy_termination="value"))
    np.testing.assert_array_equal(implicit["Q"], asked["Q"])  # the old implicit switch
    assert preset("oi", termination_rule="option_critic").learns_option_values


@pytest.mark.parametrize("reader", [{"termination_rule": "option_critic"},
                                    {"greedy_termination": "value"}])
def test_not_learning_what_is_read_is_refused(reader):
    with pytest.raises(ConfigError, match="learn_option_values=False"):
        Config(learn_option_values=False, **reader)
    with pytest.raises(ConfigError, match="learn_option_values"):
        Config(learn_option_values="yes")


def test_the_setting_is_saved_where_set_and_parsed(tmp_path):
    assert "learn_option_values" not in config_to_dict(preset("oi"))  # results files unchanged
    assert "learn_option_values" not in config_values(preset("oi"))
    assert config_to_dict(preset("oi", learn_option_values=False))["learn_option_values"] is False
    assert parse_setting(Config, "learn_option_values", "true") is True
    assert parse_setting(Config, "learn_option_values", "none") is None
    problem = make_problem("oi/FourRooms-v0", 100)
    agent = make_agent(preset("oi", learn_option_values=True), problem.n_states, 4, problem.tables)
    agent.save(tmp_path / "a.npz")
    with np.load(tmp_path / "a.npz") as data:
        assert json.loads(str(data["meta"]))["config"]["learn_option_values"] is True
    assert load_agent(tmp_path / "a.npz").config.learn_option_values is True
