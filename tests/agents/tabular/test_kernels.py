"""The agents' per-step logic against transitions worked out by hand."""

import numpy as np
import pytest

from oi.agents.config import OptionCriticConfig, OptionInterruptionConfig
from oi.agents.tabular import ac_kernels as AK
from oi.agents.tabular import kernels as K
from oi.agents.tabular import oc_kernels as OK
from oi.agents.tabular import oc_parameters, oi_parameters

ALL = np.ones(2, dtype=bool)


def _agent(meta_update="option", interruption=True, V=(0.5, 0.2, 0.4), **settings):
    config = OptionInterruptionConfig(lr_meta=0.5, lr_termination=0.5, lr_critic=0.1, gamma=0.9,
                                      meta_update=meta_update, interruption=interruption,
                                      advantage_scale=settings.pop("advantage_scale", "none"),
                                      **settings)
    s, k = 3, 2
    arrays = K.OIArrays(np.zeros((s, k)), np.zeros((s, k)), np.array(V, dtype=float), np.zeros((s, k)))
    return oi_parameters(config), config, arrays, K.new_work(k, 8)


def _observe(s, r, s_next, u, agent, *, finished=False, terminated=False, truncated=False,
             weight=1.0):
    parameters, _, arrays, work = agent
    return K.oi_observe(s, r, s_next, terminated, truncated, finished, u, weight, arrays, work,
                        parameters)


def test_eq6_and_eq7_one_option_step():
    agent = _agent()
    _, _, a, work = agent
    assert K.option_choose(0, 0.1, ALL, a, work, 1.0) == 0
    assert _observe(0, 1.0, 1, 0.99, agent, finished=True) == K.NATURAL
    # δ = 1 + 0.9 * 0.2 − 0.5 = 0.68; Eq. (7) at s = 0: ϑ −= 0.5 * 0.68 * 0.25.
    assert a.vartheta[0, 0] == pytest.approx(-0.085)
    assert a.V[0] == pytest.approx(0.568)
    # Eq. (6): A = 1 + 0.9 * V(1) − V(0) = 1.18 − 0.568 = 0.612; θ += 0.5 * A * (1 − 1/2).
    assert a.theta[0] == pytest.approx([0.153, -0.153])


def test_algorithm1_nstep_option_of_two_steps():
    agent = _agent(meta_update="nstep")
    _, _, a, work = agent
    K.option_choose(0, 0.1, ALL, a, work, 1.0)
    assert _observe(0, 0.0, 1, 0.99, agent) == K.CONTINUE
    assert a.V[0] == 0.5  # nothing learned before the option ends
    assert _observe(1, 1.0, 2, 0.99, agent, finished=True) == K.NATURAL
    # R_1 = 1 + 0.9 * V(2) = 1.36, R_0 = 0.9 * 1.36 = 1.224; A_1 = 1.16, A_0 = 0.724.
    assert a.vartheta[1, 0] == pytest.approx(-0.5 * 1.16 * 0.25)
    assert a.vartheta[0, 0] == pytest.approx(-0.5 * 0.724 * 0.25)
    assert a.V[:2] == pytest.approx([0.5724, 0.316])
    assert a.theta[0] == pytest.approx([0.181, -0.181])


def test_termination_sampling_interrupts_only_with_interruption():
    agent = _agent()
    K.option_choose(0, 0.1, ALL, agent[2], agent[3], 1.0)
    assert _observe(0, 0.0, 1, 0.4, agent) == K.INTERRUPTED
    agent = _agent(interruption=False)
    K.option_choose(0, 0.1, ALL, agent[2], agent[3], 1.0)
    assert _observe(0, 0.0, 1, 0.0, agent) == K.CONTINUE
    assert np.all(agent[2].vartheta == 0)  # No-Interruption learns no termination


def test_interruption_schedule_weight_scales_the_termination_draw():
    agent = _agent()
    K.option_choose(0, 0.1, ALL, agent[2], agent[3], 1.0)
    # β = 1/2: with weight 0.5 the draw must fall below 1/4 to interrupt.
    assert _observe(0, 0.0, 1, 0.3, agent, weight=0.5) == K.CONTINUE
    assert _observe(1, 0.0, 2, 0.2, agent, weight=0.5) == K.INTERRUPTED
    K.option_choose(0, 0.1, ALL, agent[2], agent[3], 1.0)
    assert _observe(0, 0.0, 1, 0.0, agent, weight=0.0) == K.CONTINUE  # off: never


def test_sampled_state_credit_skips_the_state_where_the_option_started():
    agent = _agent(termination_credit="sampled_state")
    _, _, a, work = agent
    K.option_choose(0, 0.1, ALL, a, work, 1.0)
    _observe(0, 1.0, 1, 0.99, agent)
    assert a.vartheta[0, 0] == 0.0  # β_0 was never drawn at its start state 0
    _observe(1, 0.0, 2, 0.99, agent, finished=True)
    delta = 0.0 + 0.9 * 0.4 - 0.2
    assert a.vartheta[1, 0] == pytest.approx(-0.5 * delta * 0.25)


def test_rms_advantage_scale_divides_by_the_running_root_mean_square():
    agent = _agent(advantage_scale="rms", scale_decay=0.5)
    _, _, a, work = agent
    K.option_choose(0, 0.1, ALL, a, work, 1.0)
    _observe(0, 1.0, 1, 0.99, agent, finished=True)
    # One δ = 0.68 so far: the bias-corrected RMS is |δ|, the scaled advantage 1.
    assert a.vartheta[0, 0] == pytest.approx(-0.5 * 1.0 * 0.25)
    assert a.theta[0] == pytest.approx([0.25, -0.25])  # Eq. (6): 0.5 * 1 * (1 − 1/2)


def test_scaled_learning_does_not_depend_on_the_reward_scale():
    learned = []
    for scale in (1.0, 100.0):
        agent = _agent(advantage_scale="rms", V=(0.5 * scale, 0.2 * scale, 0.4 * scale))
        _, _, a, work = agent
        for s, r, s_next, end in ((0, 1.0, 1, False), (1, -0.5, 2, False), (2, 2.0, 0, True)):
            if s == 0:
                K.option_choose(0, 0.1, ALL, a, work, 1.0)
            _observe(s, r * scale, s_next, 0.99, agent, finished=end)
        learned.append((a.theta.copy(), a.vartheta.copy(), a.V / scale))
    for small, large in zip(*learned, strict=True):
        np.testing.assert_allclose(small, large, rtol=1e-9, atol=1e-12)


def test_masked_option_is_never_chosen():
    theta = np.array([[100.0, 0.0, 0.0]])
    arrays = K.OIArrays(theta, np.zeros((1, 3)), np.zeros(1), np.zeros((1, 3)))
    work = K.new_work(3, 4)
    available = np.array([False, True, True])
    chosen = {K.option_choose(0, u, available, arrays, work, 1.0) for u in np.linspace(0, 0.999, 50)}
    assert chosen == {1, 2}
    assert work.start_mask.tolist() == [False, True, True]


def test_actor_critic_step():
    theta, V = np.zeros((2, 4)), np.array([0.5, 0.2])
    p = AK.ACParameters(lr_policy=0.5, lr_critic=0.1, gamma=0.9, temperature=1.0)
    AK.ac_observe(0, 2, 1.0, 1, False, theta, V, np.ones(4, dtype=bool), p, np.zeros(4), False)
    assert V[0] == pytest.approx(0.568)
    assert theta[0] == pytest.approx([-0.085, -0.085, 0.255, -0.085])


def test_actor_critic_step_reuses_the_policy_of_its_act():
    """``acted=True`` reads ``π(·|s)`` from ``aprobs`` (left by ``ac_act``) instead of computing
    it: the same step, bit for bit, and a stale ``aprobs`` would show."""
    p = AK.ACParameters(lr_policy=0.5, lr_critic=0.1, gamma=0.9, temperature=0.7)
    mask = np.ones(4, dtype=bool)
    theta = np.array([[0.3, -0.2, 0.9, 0.1], [0.0, 0.0, 0.0, 0.0]])
    fresh, reused = theta.copy(), theta.copy()
    V1, V2 = np.array([0.5, 0.2]), np.array([0.5, 0.2])
    aprobs = np.zeros(4)
    a = AK.ac_act(0, 0.4, reused, mask, p.temperature, aprobs)
    AK.ac_observe(0, a, 0.0, 1, False, fresh, V1, mask, p, np.zeros(4), False)
    AK.ac_observe(0, a, 0.0, 1, False, reused, V2, mask, p, aprobs, True)
    assert np.array_equal(fresh, reused) and np.array_equal(V1, V2)
    stale = theta.copy()
    AK.ac_observe(0, a, 0.0, 1, False, stale, np.array([0.5, 0.2]), mask, p, np.full(4, 0.25),
                  True)
    assert not np.array_equal(stale, fresh)


def test_option_critic_step():
    Q_omega = np.array([[0.0, 0.0], [1.0, 0.0]])
    Q_U = np.zeros((2, 2, 2))
    Q_U[0, 0, 1] = 0.2
    arrays = OK.OCArrays(Q_omega, Q_U, np.zeros((2, 2, 2)), np.zeros((2, 2)))
    hp = oc_parameters(OptionCriticConfig(n_options=2, lr_critic=0.5, lr_intra=0.25,
                                          lr_termination=0.25, gamma=0.9, temperature=1.0))
    work = OK.new_oc_work(2, 2)
    work.draws[0], work.run[OK.RUN_DRAW] = 0.99, 0  # the termination's draw: above β_0(1) < 1/2
    end = OK.oc_observe(0, 1, 1.0, 1, False, False, arrays, work, hp, False)
    assert end == K.CONTINUE
    v_next = np.exp(1) / (np.exp(1) + 1)  # Boltzmann over Q_Ω(s') = (1, 0)
    target = 1.0 + 0.9 * (0.5 * 1.0 + 0.5 * v_next)
    assert Q_omega[0, 0] == pytest.approx(0.5 * target)
    assert Q_U[0, 0, 1] == pytest.approx(0.2 + 0.5 * (target - 0.2))
    assert arrays.theta_intra[0, 0] == pytest.approx([-0.0125, 0.0125])
    assert arrays.vartheta[1, 0] == pytest.approx(-0.25 * (1.0 - v_next) * 0.25)


def test_truncation_bootstraps_and_termination_does_not():
    for terminated, expected in ((False, 0.0 + 0.9 * 0.2 - 0.5), (True, -0.5)):
        agent = _agent()
        K.option_choose(0, 0.1, ALL, agent[2], agent[3], 1.0)
        end = _observe(0, 0.0, 1, 0.99, agent, terminated=terminated, truncated=not terminated)
        assert end == K.EPISODE_END
        assert agent[2].V[0] == pytest.approx(0.5 + 0.1 * expected)


def test_option_values_and_option_critic_termination_rule_worked_number():
    agent = _agent(termination_rule="option_critic", deliberation_cost=0.1, lr_option_value=0.5)
    _, _, a, work = agent
    a.Q[1, 0] = 1.0
    K.option_choose(0, 0.1, ALL, a, work, 1.0)
    _observe(0, 1.0, 1, 0.99, agent)
    # Q_Ω(0, 0) towards r + γ U(1, 0), U = 0.5 Q(1, 0) + 0.5 V(1) = 0.6: 0.5 * (1.54 − 0) = 0.77.
    assert a.Q[0, 0] == pytest.approx(0.77)
    # ϑ(1, 0) −= 0.5 (Q(1, 0) − V(1) + ξ) β(1 − β) = 0.5 * 0.9 * 0.25; ϑ(0, ·) untouched.
    assert a.vartheta[1, 0] == pytest.approx(-0.1125)
    assert a.vartheta[0, 0] == 0.0


def test_option_values_are_learned_for_value_based_deployment():
    agent = _agent(lr_option_value=0.5, greedy_termination="value")
    _, _, a, work = agent
    K.option_choose(0, 0.1, ALL, a, work, 1.0)
    _observe(0, 1.0, 1, 0.99, agent, finished=True)
    # Finished at s' = 1: U = V(1) = 0.2, target 1 + 0.9 * 0.2 = 1.18.
    assert a.Q[0, 0] == pytest.approx(0.59)


def test_option_values_are_not_learned_where_nothing_reads_them():
    agent = _agent(lr_option_value=0.5, greedy_termination="threshold")
    K.option_choose(0, 0.1, ALL, agent[2], agent[3], 1.0)
    _observe(0, 1.0, 1, 0.99, agent, finished=True)
    assert not agent[2].Q.any()


def test_packed_parameters_keep_every_field():
    """The Python agents hand their parameters over packed; unpacking restores each by name."""
    from oi.agents.config import ActorCriticConfig
    from oi.agents.tabular import ac_parameters

    oi = oi_parameters(OptionInterruptionConfig(meta_update="nstep", termination_rule="option_critic",
                                                advantage_scale="reward", lr_meta=0.3))
    oc = oc_parameters(OptionCriticConfig(state_value="max", intra_update_at="next", lr_intra=0.7))
    ac = ac_parameters(ActorCriticConfig(lr_policy=0.2, temperature=0.5))
    assert K.unpack_oi(K.pack_parameters(oi)) == oi
    assert (oi.nstep, oi.option_critic_rule, oi.advantage_scale, oi.lr_meta) == (True, True,
                                                                                K.SCALE_REWARD, 0.3)
    assert OK.unpack_oc(K.pack_parameters(oc)) == oc
    assert AK.unpack_ac(K.pack_parameters(ac)) == ac


def test_state_views_name_disjoint_parts_of_the_three_buffers():
    """The Python agent's arrays are views of ``new_state``'s buffers (what its ``*_packed``
    kernels take): each has its shape, and together they cover every entry once."""
    floats, ints, bools = K.new_state(5, 3, 7)
    arrays, work = K.state_views(floats, ints, bools)
    assert [a.shape for a in arrays] == [(5, 3), (5, 3), (5,), (5, 3)]
    assert [w.shape for w in work] == [(3,), (2,), (3,), (3,), (7,), *[(7,)] * 6, (5,)]
    for buffer, dtype in ((floats, np.float64), (ints, np.int64), (bools, np.bool_)):
        views = [v for v in (*arrays, *work) if v.dtype == dtype]
        for i, v in enumerate(views):
            assert np.shares_memory(v, buffer)
            v[...] = i + 1 if dtype is not np.bool_ else True
        owned = buffer[3:] if dtype is np.int64 else buffer
        assert owned.all() and sum(v.size for v in views) == owned.size
    assert ints[:3].tolist() == [5, 3, 7]
