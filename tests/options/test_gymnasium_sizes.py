"""Options, agents and configs take the sizes and numbers a Gymnasium user has: NumPy scalars
(``env.observation_space.n`` is ``np.int64``), stored as plain Python numbers; bools are refused
(issue 14: ``tabulate(env.observation_space.n, env.action_space.n)`` raised "must be positive
integers, got np.int64(48)", ``tabulate(True, 4)`` a raw ``TypeError``)."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

from oi.agents.config import OptionInterruptionConfig, config_to_dict
from oi.agents.deep.config import DeepOptionInterruptionConfig, RunConfig
from oi.agents.tabular import ActorCriticAgent, OptionCriticAgent, OptionInterruptionAgent
from oi.errors import ConfigError
from oi.options import Option, OptionSet


@pytest.mark.parametrize("env_id", ["FrozenLake-v1", "Taxi-v4", "CliffWalking-v1"])
def test_options_tabulate_with_gymnasiums_own_sizes(env_id: str) -> None:
    env = gym.make(env_id)
    n_states, n_actions = env.observation_space.n, env.action_space.n
    assert isinstance(n_states, np.integer)  # what every Gymnasium user hands over
    options = OptionSet([Option.one_step(f"a{a}", lambda s: True, np.int64(a))
                         for a in range(int(n_actions))])
    tables = options.tabulate(n_states, n_actions)
    assert tables.n_states == int(n_states) and type(tables.n_states) is int
    agent = OptionInterruptionAgent(tables, n_actions, OptionInterruptionConfig(), seed=np.int64(0))
    assert (agent.n_states, agent.n_actions) == (int(n_states), int(n_actions))
    assert type(agent.n_actions) is int
    for cls in (ActorCriticAgent, OptionCriticAgent):
        baseline = cls(n_states, n_actions)
        assert type(baseline.n_states) is int


def test_numpy_numbers_in_configs_are_stored_as_python_numbers() -> None:
    config = OptionInterruptionConfig(lr_meta=np.float32(0.5), gamma=np.float64(0.9),
                                      interruption_after=np.int64(3), interruption=np.True_)
    assert config == OptionInterruptionConfig(lr_meta=float(np.float32(0.5)), gamma=0.9,
                                              interruption_after=3, interruption=True)
    assert type(config.interruption_after) is int and type(config.lr_meta) is float
    assert type(config.interruption) is bool
    json.dumps(config_to_dict(config))  # np.int64 would not serialise
    run = RunConfig(workers=np.int64(4), seed=np.uint32(7), total_frames=np.int64(100))
    assert type(run.workers) is int and run.seed == 7
    json.dumps(run.to_dict())
    deep = DeepOptionInterruptionConfig(learning_rate=np.float32(1e-4), rollout_steps=np.int16(5),
                                        option_prior=(np.float32(1.0), 0))
    assert deep.option_prior == (1.0, 0.0) and type(deep.rollout_steps) is int
    json.dumps(deep.to_dict())


def test_a_tabular_agent_trains_on_gymnasium_sizes_end_to_end() -> None:
    from oi.runners.sequential import evaluate, train

    env = gym.make("FrozenLake-v1", is_slippery=False)
    n, a = env.observation_space.n, env.action_space.n
    options = OptionSet([Option.one_step(f"a{k}", lambda s: True, k) for k in range(int(a))])
    agent = OptionInterruptionAgent(options.tabulate(n, a, terminal_states=np.array([5, 7, 11, 12, 15])),
                                    a, seed=0)
    stats = train(env, agent, np.int64(30), seed=np.int64(0))
    assert stats.lengths.shape == (30,)
    assert evaluate(env, agent, np.int64(3), seed=0).lengths.shape == (3,)


def test_bools_are_not_sizes() -> None:
    moves = OptionSet([Option.one_step(f"a{k}", lambda s: True, k) for k in range(4)])
    with pytest.raises(ConfigError, match="n_states must be an integer"):
        moves.tabulate(True, 4)
    with pytest.raises(ConfigError, match="n_actions must be an integer"):
        moves.tabulate(16, np.True_)
