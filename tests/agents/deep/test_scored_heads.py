"""Scored heads: logit_ω = f_θ([h, φ_ω]), β_ω = σ(g_ϑ([h, φ_ω])), one set of weights for every
option; Eq. 6 and Eq. 7 unchanged on top of them."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from oi.agents.deep.actor import Choice
from oi.agents.deep.config import agent_config
from oi.agents.deep.learner import segment_loss
from oi.agents.deep.network import OptionInterruptionNet, build_network, symlog
from oi.errors import ConfigError
from oi.runners.rollout import Rollout

D = 5


def _net(seed: int = 0, n_options: int = 4, **kwargs) -> OptionInterruptionNet:
    torch.manual_seed(seed)
    return OptionInterruptionNet(n_options, (36, 36), heads="scored", n_features=D, **kwargs)


def _inputs(B: int, n: int, seed: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    obs = torch.randint(0, 256, (B, 36, 36), dtype=torch.uint8, generator=g)
    return obs, 3 * torch.randn(B, n, D, generator=g)


def _perturb(net: OptionInterruptionNet) -> None:
    """Move every weight off its initial value (β starts at exactly 1/2 everywhere)."""
    g = torch.Generator().manual_seed(7)
    with torch.no_grad():
        for p in net.parameters():
            p.add_(0.1 * torch.randn(p.shape, generator=g))


def test_permuting_the_options_permutes_the_logits_and_the_terminations() -> None:
    net = _net()
    _perturb(net)
    obs, phi = _inputs(3, 6)
    perm = torch.tensor([4, 0, 5, 2, 1, 3])
    with torch.no_grad():
        out, permuted = net(obs, phi), net(obs, phi[:, perm])
    torch.testing.assert_close(permuted.logits, out.logits[:, perm])
    torch.testing.assert_close(permuted.termination_prob, out.termination_prob[:, perm])
    torch.testing.assert_close(permuted.value, out.value)
    assert out.logits.std() > 1e-3 and out.termination_prob.std() > 1e-3  # they do vary with φ


def test_the_same_weights_serve_four_and_eight_options() -> None:
    net4 = _net(n_options=4)
    _perturb(net4)
    net8 = _net(seed=1, n_options=8)
    net8.load_state_dict(net4.state_dict())  # no parameter depends on the number of options
    obs, phi = _inputs(2, 8)
    with torch.no_grad():
        four, eight = net4(obs, phi[:, :4]), net8(obs, phi)
    assert eight.logits.shape == (2, 8) and eight.termination_prob.shape == (2, 8)
    torch.testing.assert_close(eight.logits[:, :4], four.logits)
    torch.testing.assert_close(eight.termination_prob[:, :4], four.termination_prob)


def test_scored_heads_start_uniform_with_the_initial_termination() -> None:
    net = _net(initial_termination=0.3)
    obs, phi = _inputs(4, 7)
    with torch.no_grad():
        out = net(obs, phi)
    torch.testing.assert_close(out.termination_prob, torch.full((4, 7), 0.3))
    assert float(out.logits.abs().max()) < 0.1  # near uniform (output weights of gain 0.01)


def test_scored_heads_need_features_of_the_right_shape() -> None:
    with pytest.raises(ConfigError, match="have none"):
        OptionInterruptionNet(4, (36, 36), heads="scored", n_features=0)
    with pytest.raises(ConfigError, match="option_prior"):
        OptionInterruptionNet(4, (36, 36), heads="scored", n_features=2, option_prior=(1, 0, 0, 0))
    with pytest.raises(ConfigError, match="option_prior"):
        agent_config("oi", heads="scored", option_prior=(1.0, 0.0))
    with pytest.raises(ConfigError, match="heads must be one of"):
        agent_config("oi", heads="shared")
    net = _net()
    obs, phi = _inputs(2, 3)
    with pytest.raises(ValueError, match="need the options' features"):
        net(obs)
    with pytest.raises(ValueError, match=r"shape \[2, n, 5\], got \(2, 3, 4\)"):
        net(obs, phi[..., :4])
    scored = build_network(agent_config("oi", heads="scored", score_hidden=16), 4, (36, 36), D)
    assert isinstance(scored, OptionInterruptionNet) and scored.heads == "scored"
    assert scored.meta_policy_scorer.out.in_features == 16
    assert build_network(agent_config("oi"), 4, (36, 36), D).heads == "per_option"  # type: ignore[union-attr]


def _hand_heads(net: OptionInterruptionNet, obs: torch.Tensor, phi: torch.Tensor) -> tuple[np.ndarray, ...]:
    """Logits, β and V computed by hand from the torso's embedding and the weights."""
    with torch.no_grad():
        h = net.torso(obs).double().numpy()
    x = np.sign(phi.double().numpy()) * np.log1p(np.abs(phi.double().numpy()))

    def score(scorer) -> np.ndarray:
        w = {k: v.detach().double().numpy() for k, v in scorer.state_dict().items()}
        hidden = h @ w["state.weight"].T + w["state.bias"]
        pre = np.maximum(hidden[:, None, :] + x @ w["option.weight"].T, 0.0)
        return (pre @ w["out.weight"].T)[..., 0] + w["out.bias"][0]

    value = h @ net.value.weight.detach().double().numpy().T + net.value.bias.detach().double().numpy()
    return score(net.meta_policy_scorer), 1 / (1 + np.exp(-score(net.termination_scorer))), value[:, 0]


def test_eq6_and_eq7_on_scored_heads_equal_a_hand_computation() -> None:
    gamma, T, B, n = 0.9, 3, 2, 4
    rewards = np.array([[1.0, -1.0], [0.5, 0.0], [0.0, 2.0]])
    starts = np.array([[True, True], [False, True], [True, False]])
    choices = np.array([[0, 1], [0, 2], [3, 2]])
    available = np.ones((T, B, n), dtype=bool)
    available[:, 1, 3] = False
    net = _net()
    _perturb(net)
    config = agent_config("oi", heads="scored", value_coef=0.25, entropy_coef=0.1, termination_coef=2.0)
    obs, phi = _inputs(T * B, n, seed=3)
    logits, beta, v = (a.reshape(T, B, *a.shape[1:]) for a in _hand_heads(net, obs, phi))
    with torch.no_grad():
        out = net(obs, phi)
    np.testing.assert_allclose(out.logits.numpy().reshape(T, B, n), logits, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(out.termination_prob.numpy().reshape(T, B, n), beta, rtol=1e-4, atol=1e-6)
    rollout = Rollout(gamma, options=True)
    no = np.zeros(B, dtype=bool)
    for t in range(T):
        choice = Choice(choices[t], starts[t], v[t].astype(np.float32), available[t])
        rollout.add(obs[t * B:(t + 1) * B].numpy(), choice, rewards[t], no, no,
                    features=phi[t * B:(t + 1) * B].numpy())
    bootstrap = np.array([0.3, -0.2])
    batch = rollout.finish(bootstrap)
    assert batch.features is not None and batch.features.shape == (T, B, n, D)
    # Algorithm 1's returns by hand: an option ends where the next step starts one
    v_tp1 = np.vstack([v[1:], bootstrap[None]])
    end = np.vstack([starts[1:], np.ones((1, B), bool)])
    R = np.zeros((T, B))
    for b in range(B):
        following = v_tp1[T - 1, b]
        for t in reversed(range(T)):
            following = v_tp1[t, b] if (end[t, b] and t < T - 1) else following
            R[t, b] = rewards[t, b] + gamma * following
            following = R[t, b]
    A = R - v
    masked = np.where(available, logits, -1e9)
    log_pi = masked - masked.max(-1, keepdims=True)
    log_pi -= np.log(np.exp(log_pi).sum(-1, keepdims=True))
    chosen = np.take_along_axis(log_pi, choices[..., None], -1)[..., 0]
    policy = -(starts * A * chosen).sum() / (T * B)                          # Eq. 6, at option starts
    critic = (A ** 2).mean()
    p = np.exp(log_pi)
    entropy = (starts * -(np.where(available, p * log_pi, 0.0)).sum(-1)).sum() / (T * B)
    termination = (A * np.take_along_axis(beta, choices[..., None], -1)[..., 0]).mean()   # Eq. 7
    total, parts = segment_loss(config, net, batch)
    assert parts["losses/policy_loss"] == pytest.approx(policy, rel=1e-4)
    assert parts["losses/value_loss"] == pytest.approx(critic, rel=1e-4)
    assert parts["losses/entropy"] == pytest.approx(entropy, rel=1e-4)
    assert parts["losses/termination_loss"] == pytest.approx(termination, rel=1e-4)
    assert float(total.detach()) == pytest.approx(policy + 0.25 * critic - 0.1 * entropy + 2.0 * termination,
                                                  rel=1e-4)


def test_eq6_moves_theta_and_eq7_moves_vartheta() -> None:
    """The meta-policy loss reaches f_θ and not g_ϑ; the termination loss the other way round."""
    net = _net()
    _perturb(net)
    obs, phi = _inputs(6, 4)
    rollout = Rollout(0.9, options=True)
    no = np.zeros(2, dtype=bool)
    for t in range(3):
        choice = Choice(np.array([0, 1]), np.array([t == 0, True]), np.zeros(2, np.float32),
                        np.ones((2, 4), dtype=bool))
        rollout.add(obs[2 * t:2 * t + 2].numpy(), choice, np.array([1.0, -1.0]), no, no,
                    features=phi[2 * t:2 * t + 2].numpy())
    batch = rollout.finish(np.zeros(2))
    for coefs, moved, still in (({"termination_coef": 0.0}, "meta_policy_scorer", "termination_scorer"),
                                ({"termination_coef": 1.0, "entropy_coef": 0.0, "value_coef": 0.0},
                                 "termination_scorer", None)):
        net.zero_grad(set_to_none=True)
        total, _ = segment_loss(agent_config("oi", heads="scored", **coefs), net, batch)
        total.backward()
        assert float(getattr(net, moved).option.weight.grad.abs().sum()) > 0
        if still is not None:
            grad = getattr(net, still).option.weight.grad
            assert grad is None or float(grad.abs().sum()) == 0.0


def test_symlog_squashes_and_keeps_sign_and_order() -> None:
    x = torch.tensor([-100.0, -1.0, 0.0, 0.5, 3.0, 1e4])
    y = symlog(x)
    assert y[2] == 0 and (y.diff() > 0).all() and float(y[-1]) == pytest.approx(np.log1p(1e4))
