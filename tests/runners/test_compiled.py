"""The compiled loop and the plain Gymnasium path run the same updates: on the same configuration
they learn the same curves, statistically."""

import numpy as np
import pytest
from scipy import stats as st

from oi.agents.config import preset
from oi.agents.tabular import make_agent
from oi.experiments.paper.problems import make_problem
from oi.runners.compiled import train_fast
from oi.runners.sequential import train

RUNS, EPISODES = 24, 60


@pytest.mark.parametrize(("method", "env_id"), [
    ("oi", "oi/FourRooms-v0"), ("noint", "oi/FourRoomsBlocked-v0"), ("ac", "oi/FourRooms-v0"),
    ("oc", "oi/FourRooms-v0"),
])
def test_fast_and_gymnasium_paths_learn_alike(method, env_id):
    problem = make_problem(env_id, 1000)
    config = preset(method)
    fast = np.array([train_fast(config, problem.world, problem.n_states, problem.tables,
                                EPISODES, 1000, 1000 + r)[0][:, 0] for r in range(RUNS)])
    plain = []
    for r in range(RUNS):
        agent = make_agent(config, problem.n_states, 4, problem.tables, seed=r)
        plain.append(train(problem.make_env(), agent, EPISODES, seed=r).lengths)
    plain = np.array(plain)
    # Early (mostly untrained) and late parts of the curve, per-run means compared by Welch's test.
    for part in (slice(0, 10), slice(EPISODES - 20, EPISODES)):
        a, b = fast[:, part].mean(axis=1), plain[:, part].mean(axis=1)
        assert st.ttest_ind(a, b, equal_var=False).pvalue > 0.001, (part, a.mean(), b.mean())
    # And learning happened in both.
    assert fast[:, -20:].mean() < fast[:, :10].mean()
    assert plain[:, -20:].mean() < plain[:, :10].mean()


def test_fast_path_is_deterministic_per_seed():
    problem = make_problem("oi/FourRoomsBlocked-v0", 1000)
    a = train_fast(preset("oi"), problem.world, problem.n_states, problem.tables, 30, 1000, 7)
    b = train_fast(preset("oi"), problem.world, problem.n_states, problem.tables, 30, 1000, 7)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1]["theta"], b[1]["theta"])


#: Option-Critic's settings one at a time, and the preset of Bacon et al.'s code with its slip.
OC_VARIANTS = [
    ("oc", "oi/FourRooms-v0", "fourrooms", {"state_value": "max"}, "paper"),
    ("oc", "oi/FourRooms-v0", "fourrooms", {"termination_order": "sample_then_update"}, "paper"),
    ("oc", "oi/FourRooms-v0", "fourrooms", {"intra_update_at": "next"}, "paper"),
    ("oc", "oi/FourRooms-v0", "fourrooms", {"td_reference": "on_arrival"}, "paper"),
    ("oc", "oi/FourRooms-v0", "fourrooms", {"target_values": "after_update"}, "paper"),
    ("oc", "oi/FourRooms-v0", "option_critic_code", {}, "move_then_slip_if_moved"),
    ("oc", "oi/FourRoomsBlocked-v0", "option_critic_code", {}, "move_then_slip_if_moved"),
    ("oc", "oi/FourRooms-v0", "option_critic_code", {"intra_update_at": "current"}, "paper"),
    ("oc", "oi/FourRooms-v0", "option_critic_code", {"termination_order": "update_then_sample"},
     "move_then_slip"),
]


@pytest.mark.parametrize(("method", "env_id", "preset_name", "settings", "slip"), [
    (method, env_id, "fourrooms", {}, "paper") for method, env_id in [
        ("oi", "oi/FourRooms-v0"), ("oi", "oi/FourRoomsBlocked-v0"),
        ("noint", "oi/FourRoomsBlocked-v0"), ("ac", "oi/FourRooms-v0"), ("oc", "oi/FourRooms-v0"),
        ("oc", "oi/FourRoomsBlocked-v0"),
    ]
] + OC_VARIANTS)
def test_fast_and_gymnasium_paths_give_identical_trajectories(method, env_id, preset_name,
                                                              settings, slip):
    """From generators in the same state, both paths make the same draws in the same order: the
    same episode lengths, option counts and learned tables, bit for bit."""
    problem = make_problem(env_id, 300, slip=slip)
    config = preset(method, preset_name, **settings)
    env_seed, agent_seed, episodes = 11, 12, 40
    stats, arrays = train_fast(config, problem.world, problem.n_states, problem.tables, episodes,
                               300, 0, rngs=(np.random.default_rng(env_seed),
                                             np.random.default_rng(agent_seed)))
    agent = make_agent(config, problem.n_states, 4, problem.tables, seed=agent_seed)
    plain = train(problem.make_env(), agent, episodes, seed=env_seed)
    np.testing.assert_array_equal(stats[:, 0], plain.lengths)
    if method != "ac":
        np.testing.assert_array_equal(stats[:, 1], plain.options)
        np.testing.assert_array_equal(stats[:, 2], plain.interrupted)
    for name, table in agent.arrays().items():
        np.testing.assert_array_equal(arrays[name], table, err_msg=name)
    assert stats[:, 0].min() < 300  # the runs learned something: not every episode capped
