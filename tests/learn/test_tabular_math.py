"""Each update rule against numbers worked out by hand."""

import math

import numpy as np
import pytest

from oi.learn import tabular as T


def test_sigmoid_is_stable_and_symmetric():
    assert T.sigmoid(0.0) == 0.5
    assert T.sigmoid(800.0) == 1.0
    assert T.sigmoid(-800.0) == 0.0
    assert T.sigmoid(2.0) + T.sigmoid(-2.0) == pytest.approx(1.0)


def test_boltzmann_masks_and_normalises():
    out = np.zeros(3)
    T.boltzmann(np.array([1.0, 0.0, 5.0]), np.array([True, True, False]), 1.0, out)
    e = math.exp(1.0)
    assert out == pytest.approx([e / (e + 1), 1 / (e + 1), 0.0])
    T.boltzmann(np.array([1.0, 0.0, 5.0]), np.array([True, True, False]), 0.5, out)
    e2 = math.exp(2.0)
    assert out == pytest.approx([e2 / (e2 + 1), 1 / (e2 + 1), 0.0])


def test_sample_categorical_inverse_cdf_skips_zero_mass():
    probs = np.array([0.0, 0.25, 0.0, 0.75])
    assert T.sample_categorical(probs, 0.0) == 1
    assert T.sample_categorical(probs, 0.2499) == 1
    assert T.sample_categorical(probs, 0.25) == 3
    assert T.sample_categorical(probs, 0.999999) == 3


def test_td_error_and_option_advantage():
    assert T.td_error(1.0, 0.5, 0.2, 0.9, False) == pytest.approx(0.68)
    assert T.td_error(1.0, 0.5, 0.2, 0.9, True) == pytest.approx(0.5)
    # Eq. (6): R + γ^τ V(s') − V(s) with R = 0.5, γ^τ = 0.81, V(s') = 1, V(s) = 0.3.
    assert T.option_advantage(0.5, 0.81, 1.0, 0.3, False) == pytest.approx(1.01)
    assert T.option_advantage(0.5, 0.81, 1.0, 0.3, True) == pytest.approx(0.2)


def test_softmax_policy_gradient_worked_number():
    theta = np.zeros(3)
    probs = np.zeros(3)
    mask = np.array([True, True, False])
    # π = (1/2, 1/2); ∇ ln π(0) = (1/2, −1/2); step 0.5 * 0.612 = 0.306.
    T.softmax_policy_gradient(theta, mask, 0, 1.0, 0.612, 0.5, probs)
    assert theta == pytest.approx([0.153, -0.153, 0.0])
    # Temperature divides the gradient.
    theta = np.zeros(2)
    T.softmax_policy_gradient(theta, np.array([True, True]), 1, 0.5, 1.0, 1.0, np.zeros(2))
    assert theta == pytest.approx([-1.0, 1.0])


def test_termination_gradient_sign_follows_eq7():
    logits = np.zeros(2)
    # Positive advantage of continuing: termination becomes less likely.
    T.termination_gradient(logits, 0, 0.68, 0.5)
    assert logits[0] == pytest.approx(-0.085)
    assert T.sigmoid(logits[0]) < 0.5
    # Negative advantage: more likely.
    T.termination_gradient(logits, 1, -1.0, 1.0)
    assert logits[1] == pytest.approx(0.25)


def test_upon_arrival_and_expected_value():
    assert T.upon_arrival_value(1.0, 0.5, 0.7311) == pytest.approx(0.86555)
    assert T.expected_value(np.array([1.0, 3.0]), np.array([0.25, 0.75])) == pytest.approx(2.5)


def test_critic_step():
    v = np.array([0.5, 0.0])
    T.critic_step(v, 0, 0.68, 0.1)
    assert v[0] == pytest.approx(0.568)
