"""An agent trained on one environment is refused on another of a different size (before: an
``IndexError`` deep in the kernels, or on a smaller environment a run that reads states that are
not there), before the first reset."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from oi.agents.tabular import ActorCriticAgent, OptionInterruptionAgent
from oi.errors import ConfigError
from oi.options import Option, OptionSet, OptionsWrapper
from oi.runners.sequential import evaluate, train


def _moves(n_states: int) -> OptionInterruptionAgent:
    options = OptionSet([Option.one_step(f"a{a}", lambda s: True, a) for a in range(4)])
    return OptionInterruptionAgent(options.tabulate(n_states, 4), 4, seed=0)


@pytest.mark.parametrize("run", [train, evaluate])
def test_tables_of_another_size_are_refused(run) -> None:  # type: ignore[no-untyped-def]
    small = gym.make("FrozenLake-v1", map_name="4x4")
    large = gym.make("FrozenLake-v1", map_name="8x8")
    with pytest.raises(ConfigError, match=r"the agent's tables cover 16 states; the environment "
                                          r"has Discrete\(64\)"):
        run(large, _moves(16), 3, seed=0)
    with pytest.raises(ConfigError, match=r"the agent's tables cover 64 states; the environment "
                                          r"has Discrete\(16\)"):
        run(small, _moves(64), 3, seed=0)
    with pytest.raises(ConfigError, match=r"the agent acts with 6 actions; the environment has "
                                          r"Discrete\(4\)"):
        run(small, ActorCriticAgent(16, 6, seed=0), 3, seed=0)
    with pytest.raises(ConfigError, match="needs a Discrete observation space"):
        run(gym.make("CartPole-v1"), _moves(16), 3, seed=0)


def test_an_options_wrapper_with_other_options_is_refused() -> None:
    env = gym.make("FrozenLake-v1")
    three = OptionSet([Option.one_step(f"a{a}", lambda s: True, a) for a in range(3)])
    agent = OptionInterruptionAgent.live(16, OptionSet([Option.one_step(f"a{a}", lambda s: True, a)
                                                        for a in range(4)]), 4, seed=0)
    with pytest.raises(ConfigError, match="chooses among 4 options; the environment's OptionsWrapper "
                                          "has 3"):
        train(OptionsWrapper(env, three), agent, 2, seed=0)


def test_episode_counts_and_seeds_are_checked() -> None:
    env = gym.make("FrozenLake-v1")
    with pytest.raises(ConfigError, match="n_episodes must be an integer >= 0, got -1"):
        train(env, _moves(16), -1)
    with pytest.raises(ConfigError, match="seed must be an integer"):
        evaluate(env, _moves(16), 2, seed=np.float64(1.5))
    assert train(env, _moves(16), np.int64(2), seed=np.uint8(3)).lengths.shape == (2,)
