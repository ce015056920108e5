"""Option-Critic's settings, each against a transition worked out by hand, and the preset that
follows Bacon et al.'s four-rooms code against a plain transcription of that code's order of
operations.

The kernels take their uniform numbers from the agent's buffer of draws; the tests fill it by hand.
"""

import math

import gymnasium as gym
import numpy as np
import pytest

import oi.envs  # noqa: F401
from oi.agents.config import OptionCriticConfig, config_from_dict, parse_setting, preset
from oi.agents.tabular import OptionCriticAgent, load_agent, oc_parameters
from oi.agents.tabular import kernels as K
from oi.agents.tabular import oc_kernels as OK
from oi.errors import ConfigError
from oi.runners.sequential import train

SIGMA_MINUS_50 = 1.0 / (1.0 + math.exp(50.0))  # a termination that (practically) never fires


def _agent(Q_omega, vartheta=0.0, lr_termination=0.25, **settings):
    """Three states, two options, two actions; ω = 0 runs."""
    Q_omega = np.array(Q_omega, dtype=float)
    arrays = OK.OCArrays(Q_omega, np.zeros((3, 2, 2)), np.zeros((3, 2, 2)),
                         np.full((3, 2), float(vartheta)))
    config = OptionCriticConfig(n_options=2, lr_critic=0.5, lr_intra=0.25,
                                lr_termination=lr_termination, gamma=0.9, temperature=1.0,
                                **settings)
    work = OK.new_oc_work(2, 2)
    work.q_arrival[:] = Q_omega[0]  # arrived in s = 0 with these values
    return arrays, work, oc_parameters(config)


def _observe(agent, s, a, r, s_next, draws, terminated=False, truncated=False):
    """One transition, the kernel taking its uniform numbers from ``draws`` in order."""
    arrays, work, hp = agent
    work.draws[:len(draws)] = draws
    work.run[OK.RUN_DRAW] = 0
    return OK.oc_observe(s, a, r, s_next, terminated, truncated, arrays, work, hp, False)


V_BOLTZMANN = math.e / (math.e + 1.0)  # Σ π_Ω Q_Ω over Q_Ω(s') = (1, 0) at temperature 1


@pytest.mark.parametrize(("state_value", "v_next"), [("expected", V_BOLTZMANN), ("max", 1.0)])
def test_state_value_is_the_expectation_or_the_max(state_value, v_next):
    agent = _agent([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]], state_value=state_value)
    arrays, _, _ = agent
    assert _observe(agent, 0, 1, 1.0, 1, draws=[0.943, 0.511]) == K.CONTINUE
    # U(1, 0) = 0.5 Q(1, 0) + 0.5 V(1); max: 1 + 0.9 * 1 = 1.9; expectation: 1 + 0.9 * 0.8655.
    target = 1.0 + 0.9 * (0.5 * 1.0 + 0.5 * v_next)
    assert arrays.Q_omega[0, 0] == pytest.approx(0.5 * target)
    assert arrays.Q_U[0, 0, 1] == pytest.approx(0.5 * target)
    # Termination advantage Q(1, 0) − V(1): 0 for the max, 0.269 for the expectation.
    assert arrays.vartheta[1, 0] == pytest.approx(-0.25 * (1.0 - v_next) * 0.25)
    if state_value == "max":
        assert arrays.vartheta[1, 0] == 0.0


def test_update_then_sample_learns_the_old_option_and_samples_the_updated_beta():
    agent = _agent([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]], lr_termination=20.0)
    arrays, work, _ = agent
    # ϑ_0(1) −= 20 (1 − 0.7311) 0.25 = −1.3447, so β_0(1) = 0.207 < 0.327: no switch.
    assert _observe(agent, 0, 1, 1.0, 1, draws=[0.327, 0.987]) == K.CONTINUE
    assert arrays.vartheta[1, 0] == pytest.approx(-20.0 * (1.0 - V_BOLTZMANN) * 0.25)
    assert arrays.vartheta[1, 1] == 0.0
    assert work.run[K.RUN_OMEGA] == 0


def test_sample_then_update_samples_first_and_learns_the_new_option():
    agent = _agent([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]], lr_termination=20.0,
                   termination_order="sample_then_update")
    arrays, work, _ = agent
    # β_0(1) = σ(0) = 0.5 > 0.327: the option ends before ϑ learns; ω' drawn with 0.987 > π(0|1)
    # = 0.731 is option 1, whose termination learns: A = Q(1, 1) − V(1) = −0.7311.
    assert _observe(agent, 0, 1, 1.0, 1, draws=[0.327, 0.987]) == K.INTERRUPTED
    assert work.run[K.RUN_OMEGA] == 1
    assert arrays.vartheta[1, 1] == pytest.approx(20.0 * V_BOLTZMANN * 0.25)
    assert arrays.vartheta[1, 0] == 0.0
    # The critic still learned about the option that ran, ω = 0.
    assert arrays.Q_omega[0, 0] == pytest.approx(0.5 * (1.0 + 0.9 * (0.5 + 0.5 * V_BOLTZMANN)))
    assert arrays.Q_omega[0, 1] == 0.0


@pytest.mark.parametrize("where", ["current", "next"])
def test_intra_option_update_at_the_current_or_the_next_step(where):
    agent = _agent([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]], intra_update_at=where)
    arrays, work, _ = agent
    arrays.Q_U[0, 0, 1], arrays.Q_U[1, 0, 1] = 0.2, 0.6
    work.run[OK.RUN_ACTION] = 1  # the action drawn ahead in s = 0
    assert _observe(agent, 0, 1, 1.0, 1, draws=[0.943, 0.511]) == K.CONTINUE
    if where == "current":
        # At (s, ω, a) = (0, 0, 1) after the critic: A = Q_U − Q_Ω = (0.2 + 0.5 (t − 0.2)) − 0.5 t
        # = 0.1; θ += 0.25 * 0.1 * (1[k = 1] − 1/2). Nothing at s' = 1.
        assert arrays.theta_intra[0, 0] == pytest.approx([-0.0125, 0.0125])
        assert not arrays.theta_intra[1].any()
        return
    # 0.943 > β: ω' = 0; a' drawn with 0.511 from π_0(·|1) = (1/2, 1/2) is 1. At (1, 0, 1):
    # A = Q_U(1, 0, 1) − Q_Ω(1, 0) = 0.6 − 1 = −0.4; θ += 0.25 * −0.4 * (1[k = 1] − 1/2).
    assert work.run[OK.RUN_ACTION] == 1
    assert arrays.theta_intra[1, 0] == pytest.approx([0.05, -0.05])
    assert not arrays.theta_intra[0].any()
    # The next action is the one drawn ahead: act draws nothing.
    taken = work.run[OK.RUN_DRAW]
    assert OK.oc_action(1, arrays.theta_intra, work.run, work.draws, work.all_actions, work.aprobs,
                        1.0, True) == 1
    assert work.run[OK.RUN_DRAW] == taken


def test_intra_option_update_is_not_at_the_terminal_state():
    agent = _agent([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]], intra_update_at="next")
    arrays, _, _ = agent
    arrays.Q_U[1, 0, :] = 0.6
    assert _observe(agent, 0, 1, 1.0, 1, draws=[0.943, 0.511], terminated=True) == K.EPISODE_END
    assert not arrays.theta_intra.any()
    assert not arrays.vartheta.any()


@pytest.mark.parametrize(("reference", "expected"), [("current", 0.9025), ("on_arrival", 0.8775)])
def test_td_reference_current_or_on_arrival(reference, expected):
    # β ≈ 0 everywhere: U(0, 0) = Q_Ω(0, 0). Two steps that stay in s = 0 with ω = 0, r = 0.
    agent = _agent([[1.0, 0.0], [0.0, 0.0], [0.0, 0.0]], vartheta=-50.0, td_reference=reference)
    arrays, work, _ = agent
    _observe(agent, 0, 0, 0.0, 0, draws=[0.943, 0.511])
    # δ = 0.9 * 1 − 1 = −0.1 either way: Q(0, 0) = 0.95, and Q(0, ·) on arrival was (1, 0).
    assert arrays.Q_omega[0, 0] == pytest.approx(0.95)
    assert work.q_arrival[0] == pytest.approx(1.0)
    _observe(agent, 0, 0, 0.0, 0, draws=[0.943, 0.511])
    # Target 0.9 * 0.95 = 0.855. current: δ = 0.855 − 0.95; on arrival: δ = 0.855 − 1.
    assert arrays.Q_omega[0, 0] == pytest.approx(expected)
    assert arrays.vartheta[0, 0] == pytest.approx(-50.0, abs=1e-12)  # β(1 − β) ≈ 0
    assert SIGMA_MINUS_50 < 1e-20


@pytest.mark.parametrize(("reads", "q_u", "vartheta"), [
    ("before_update", 0.45, 0.25 * 0.05 * 0.25), ("after_update", 0.4275, 0.0)])
def test_target_values_before_or_after_the_critic_update(reads, q_u, vartheta):
    # s' = s = 0, ω = 0, β = 1/2, V = max: U(0, 0) = 0.5 Q(0, 0) + 0.5 max Q(0, ·).
    agent = _agent([[1.0, 0.0], [0.0, 0.0], [0.0, 0.0]], state_value="max", target_values=reads)
    arrays, _, _ = agent
    _observe(agent, 0, 1, 0.0, 0, draws=[0.943, 0.511])
    # Q_Ω(0, 0): target 0.9 * 1 = 0.9, so 1 + 0.5 (0.9 − 1) = 0.95 either way.
    assert arrays.Q_omega[0, 0] == pytest.approx(0.95)
    # Q_U(0, 0, 1) towards 0.9 U: U = 1 before the update, 0.95 after it.
    assert arrays.Q_U[0, 0, 1] == pytest.approx(q_u)
    # Termination advantage Q(0, 0) − max Q(0, ·) = 0.95 − 1 before, 0.95 − 0.95 after.
    assert arrays.vartheta[0, 0] == pytest.approx(vartheta)


@pytest.mark.parametrize(("field", "value"), [
    ("state_value", "mean"), ("termination_order", "random"), ("intra_update_at", "later"),
    ("td_reference", 1.0), ("target_values", None)])
def test_bad_settings_are_refused_naming_the_value(field, value):
    with pytest.raises(ConfigError, match=rf"{field} must be one of \[.*\], got {value!r}"):
        OptionCriticConfig(**{field: value})


def test_settings_parse_from_the_command_line_form():
    assert parse_setting(OptionCriticConfig, "state_value", "max") == "max"
    config = config_from_dict(OptionCriticConfig, {"intra_update_at": "next"})
    assert config.intra_update_at == "next"


def test_option_critic_code_preset():
    config = preset("oc", "option_critic_code")
    assert isinstance(config, OptionCriticConfig)
    assert (config.n_options, config.gamma, config.temperature, config.intra_temperature) == (
        4, 0.99, 0.01, 0.01)
    assert (config.lr_critic, config.lr_termination, config.deliberation_cost) == (0.5, 0.25, 0.0)
    # Their intra-option step 0.25 without the 1/T factor is ours 0.25 T.
    assert config.lr_intra == pytest.approx(0.25 * config.intra_temperature)
    assert (config.state_value, config.termination_order, config.intra_update_at,
            config.td_reference, config.target_values) == (
        "max", "sample_then_update", "next", "on_arrival", "after_update")
    # The other methods are the fourrooms preset's.
    for method in ("ac", "oi", "noint"):
        assert preset(method, "option_critic_code") == preset(method, "fourrooms")


def test_a_saved_agent_keeps_its_settings(tmp_path):
    env = gym.make("oi/FourRooms-v0", slip="move_then_slip_if_moved", max_episode_steps=200)
    agent = OptionCriticAgent(104, 4, preset("oc", "option_critic_code"), seed=0)
    train(env, agent, 5, seed=0)
    agent.save(tmp_path / "oc.npz")
    loaded = load_agent(tmp_path / "oc.npz")
    assert loaded.config == agent.config
    for name, table in agent.arrays().items():
        np.testing.assert_array_equal(loaded.arrays()[name], table)


def test_defaults_are_this_projects_reading():
    config = OptionCriticConfig()
    assert (config.state_value, config.termination_order, config.intra_update_at,
            config.td_reference, config.target_values) == (
        "expected", "update_then_sample", "current", "current", "before_update")


def test_the_buffer_of_draws_gives_the_generators_numbers_in_order():
    work = OK.new_oc_work(2, 2)
    rng, reference = np.random.default_rng(5), np.random.default_rng(5)
    taken = []
    for _ in range(3 * OK.DRAW_BUFFER):
        if OK.DRAW_BUFFER - work.run[OK.RUN_DRAW] < OK.MAX_DRAWS_PER_CALL:
            OK.refill_draws(rng, work)
        taken.append(OK.take_uniform(work.run, work.draws))
    np.testing.assert_array_equal(taken, [reference.random() for _ in taken])


# -- the preset against a plain transcription of Bacon et al.'s order of operations ------------

def _softmax(x, temperature):
    z = np.exp(x / temperature - np.max(x / temperature))
    return z / z.sum()


def _draw(probs, u):
    return int(min(np.searchsorted(np.cumsum(probs), u, side="right"), len(probs) - 1))


def _transcribed_option_critic(env, rng, n_states, n_episodes, seed):
    """Option-Critic as ``jeanharb/option_critic``'s ``fourrooms/transfer.py`` orders it, written
    out step by step (our own transcription, from its description in ``docs/option_critic.md``),
    with its own step sizes (no ``1/T`` in the policy gradient), drawing in the kernels' order."""
    temp, gamma, lr_critic, lr_intra, lr_term = 0.01, 0.99, 0.5, 0.25, 0.25
    Q = np.zeros((n_states, 4))
    Q_U = np.zeros((n_states, 4, 4))
    theta = np.zeros((n_states, 4, 4))
    vartheta = np.zeros((n_states, 4))

    def beta(s, w):
        return 1.0 / (1.0 + math.exp(-vartheta[s, w]))

    lengths = []
    for episode in range(n_episodes):
        s, _ = env.reset(seed=seed if episode == 0 else None)
        s = int(s)
        w = _draw(_softmax(Q[s], temp), rng.random())
        a = _draw(_softmax(theta[s, w], temp), rng.random())
        q_last = Q[s, w]  # the critic's value of (s, ω), read on arrival
        steps = 0
        while True:
            s2, r, terminated, truncated, _ = env.step(a)
            s2, steps = int(s2), steps + 1
            u = rng.random()
            # The termination is sampled at s' first, then ω' and a' are drawn.
            w2, a2 = w, -1
            if not terminated:
                if u < beta(s2, w):
                    w2 = _draw(_softmax(Q[s2], temp), rng.random())
                a2 = _draw(_softmax(theta[s2, w2], temp), rng.random())
            # Critic of Q_Ω, against the value read on arrival; max over options at s'.
            row = Q[s2].copy()
            b = beta(s2, w)
            target = r if terminated else r + gamma * ((1 - b) * row[w] + b * row.max())
            Q[s, w] += lr_critic * (target - q_last)
            q_last = row[w2]
            # Critic of Q_U, reading Q_Ω after that update.
            target = r if terminated else r + gamma * ((1 - b) * Q[s2, w] + b * Q[s2].max())
            Q_U[s, w, a] += lr_critic * (target - Q_U[s, w, a])
            if terminated:
                break
            # Intra-option gradient at (s', ω', a'), then the termination of ω' at s'.
            advantage = Q_U[s2, w2, a2] - Q[s2, w2]
            theta[s2, w2] -= lr_intra * advantage * _softmax(theta[s2, w2], temp)
            theta[s2, w2, a2] += lr_intra * advantage
            b2 = beta(s2, w2)
            vartheta[s2, w2] -= lr_term * b2 * (1 - b2) * (Q[s2, w2] - Q[s2].max())
            if truncated:
                break
            s, w, a = s2, w2, a2
        lengths.append(steps)
    return np.array(lengths), {"Q_omega": Q, "Q_U": Q_U, "theta_intra": theta,
                               "vartheta": vartheta}


def test_option_critic_code_preset_follows_the_transcribed_order_of_operations():
    """Short episode cap, so that truncated steps (updates at s' still due) are exercised."""
    def env():
        return gym.make("oi/FourRooms-v0", slip="move_then_slip_if_moved", max_episode_steps=120)

    seed, episodes = 3, 25
    lengths, tables = _transcribed_option_critic(env(), np.random.default_rng(seed), 104,
                                                 episodes, seed)
    agent = OptionCriticAgent(104, 4, preset("oc", "option_critic_code"), seed=seed)
    stats = train(env(), agent, episodes, seed=seed)
    np.testing.assert_array_equal(stats.lengths, lengths)
    assert (lengths == 120).any() and (lengths < 120).any()
    for name, table in agent.arrays().items():
        np.testing.assert_allclose(table, tables[name], rtol=1e-9, atol=1e-12, err_msg=name)
