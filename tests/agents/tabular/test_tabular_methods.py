"""The tabular methods' registry: the built-ins, a method added through the registry alone, and
agents saved by the code before it."""

from pathlib import Path

import numpy as np
import pytest

from oi.agents import registry
from oi.agents.config import OptionInterruptionConfig, method_of, preset
from oi.agents.tabular import OptionInterruptionAgent, load_agent, make_agent
from oi.agents.tabular.io import expected_shapes
from oi.agents.tabular.loops import oi_loop
from oi.cli.main import main
from oi.experiments.paper.problems import make_problem
from oi.runners.compiled import train_fast
from oi.runners.sequential import evaluate, train

DATA = Path(__file__).parent / "data"
TOY_DEFAULTS = {"temperature": 0.5, "lr_meta": 2.0}


@pytest.fixture
def toy():
    """Option-Interruption under another name and other defaults, registered for one test."""
    method = registry.register(registry.Method(
        name="toy_oi", kind="tabular", config_class=OptionInterruptionConfig, label="Toy OI",
        agent_class=OptionInterruptionAgent, arrays=("theta", "vartheta", "V", "Q"),
        compiled_loop=oi_loop, defaults=TOY_DEFAULTS))
    yield method
    registry.unregister("toy_oi")


def test_builtins_in_table_order_with_their_arrays():
    problem = make_problem("oi/FourRooms-v0", 100)
    found = registry.methods("tabular")
    assert list(found)[:4] == ["ac", "oc", "oi", "noint"]
    assert [found[m].label for m in ("oi", "noint")] == ["Option-Interruption", "No-Interruption"]
    for name in ("ac", "oc", "oi", "noint"):
        config = preset(name)
        assert method_of(config) == name
        shapes = expected_shapes(config, problem.n_states, 4, problem.tables.n_options)
        assert tuple(shapes) == found[name].arrays
        agent = make_agent(config, problem.n_states, 4, problem.tables, seed=0)
        assert {k: v.shape for k, v in agent.arrays().items()} == shapes


def test_a_method_added_through_the_registry_trains_saves_and_loads(toy, tmp_path):
    problem = make_problem("oi/FourRooms-v0", 300)
    config = preset("toy_oi")
    assert (config.temperature, config.lr_meta) == (0.5, 2.0)
    assert method_of(config) == "toy_oi"
    # The compiled runner: the same run as Option-Interruption with those settings.
    stats, arrays = train_fast(config, problem.world, problem.n_states, problem.tables, 20, 300, 4)
    same, same_arrays = train_fast(OptionInterruptionConfig(**TOY_DEFAULTS), problem.world,
                                   problem.n_states, problem.tables, 20, 300, 4, method="oi")
    np.testing.assert_array_equal(stats, same)
    for name in arrays:
        np.testing.assert_array_equal(arrays[name], same_arrays[name])
    # The Gymnasium path, saving and loading.
    agent = make_agent(config, problem.n_states, 4, problem.tables, seed=1)
    assert agent.method == "toy_oi"
    train(problem.make_env(), agent, 10, seed=1)
    agent.save(tmp_path / "toy.npz")
    loaded = load_agent(tmp_path / "toy.npz")
    assert loaded.method == "toy_oi" and loaded.config == config
    for name, value in agent.arrays().items():
        np.testing.assert_array_equal(loaded.arrays()[name], value)
    np.testing.assert_array_equal(evaluate(problem.make_env(), agent, 3, seed=2).lengths,
                                  evaluate(problem.make_env(), loaded, 3, seed=2).lengths)


def test_the_command_line_finds_an_added_method(toy, tmp_path, capsys):
    path = tmp_path / "toy.npz"
    assert main(["train", "fourrooms", "--method", "toy_oi", "--episodes", "20",
                 "--set", "toy_oi.lr_critic=0.2", "--save", str(path)]) == 0
    loaded = load_agent(path)
    assert loaded.method == "toy_oi"
    assert (loaded.config.temperature, loaded.config.lr_critic) == (0.5, 0.2)
    assert main(["play", "fourrooms", "--agent", str(path), "--episodes", "3"]) == 0
    assert "greedy toy_oi" in capsys.readouterr().out


def test_an_unregistered_method_in_a_file_is_named(toy, tmp_path):
    agent = make_agent(preset("toy_oi"), 104, 4, make_problem("oi/FourRooms-v0", 100).tables)
    agent.save(tmp_path / "toy.npz")
    registry.unregister("toy_oi")
    with pytest.raises(Exception, match="toy_oi"):
        load_agent(tmp_path / "toy.npz")


@pytest.mark.parametrize("method", ["ac", "oc", "oi", "noint"])
def test_agents_saved_before_the_registry_load_unchanged(method):
    """``data/main_*.npz`` were written by the code before the registry (main e2fcf69): the
    fourrooms preset, seed 3, 5 episodes of ``oi.runners.sequential.train``."""
    problem = make_problem("oi/FourRooms-v0", 1000)
    loaded = load_agent(DATA / f"main_{method}.npz")
    assert loaded.method == method and loaded.config == preset(method)
    again = make_agent(preset(method), problem.n_states, 4, problem.tables, seed=3)
    train(problem.make_env(), again, 5, seed=3)
    for name, value in again.arrays().items():
        np.testing.assert_array_equal(loaded.arrays()[name], value)
