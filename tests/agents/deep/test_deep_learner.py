"""The learner: Algorithm 1's losses against values computed by hand from the network's heads."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from oi.agents.deep.actor import Choice
from oi.agents.deep.config import agent_config
from oi.agents.deep.learner import segment_loss
from oi.agents.deep.network import OptionInterruptionNet
from oi.runners.rollout import Rollout

GAMMA = 0.9
REWARDS = np.array([[1.0, -1.0], [0.5, 0.0], [0.0, 2.0]])
STARTS = np.array([[True, True], [False, True], [True, False]])
CHOICES = np.array([[0, 1], [0, 2], [3, 2]])
AVAILABLE = np.ones((3, 2, 4), dtype=bool)
AVAILABLE[:, 1, 3] = False


def batch_and_observations(values: np.ndarray, bootstrap: np.ndarray):
    rng = np.random.default_rng(0)
    rollout = Rollout(GAMMA, options=True)
    observations = []
    for t in range(3):
        obs = rng.integers(0, 256, (2, 80, 80), dtype=np.uint8)
        observations.append(obs)
        choice = Choice(CHOICES[t], STARTS[t], values[t].astype(np.float32), AVAILABLE[t])
        no = np.zeros(2, dtype=bool)
        rollout.add(obs, choice, REWARDS[t], no, no)
    return rollout.finish(bootstrap), np.stack(observations)


def test_losses_match_a_hand_computation_of_algorithm_1() -> None:
    torch.manual_seed(0)
    net = OptionInterruptionNet()
    config = agent_config("oi", value_coef=0.25, entropy_coef=0.1, termination_coef=2.0)
    obs = np.random.default_rng(0).integers(0, 256, (3, 2, 80, 80), dtype=np.uint8)
    with torch.no_grad():
        heads = net(torch.from_numpy(obs.reshape(6, 80, 80)))
    v = heads.value.numpy().reshape(3, 2)
    bootstrap = np.array([0.3, -0.2])
    batch, _ = batch_and_observations(v, bootstrap)
    # Returns by hand. Option ends where the next step starts one (and at the segment's end).
    v_tp1 = np.vstack([v[1:], bootstrap[None]])
    end = np.vstack([STARTS[1:], np.ones((1, 2), bool)])
    R = np.zeros((3, 2))
    for b in range(2):
        following = v_tp1[2, b]
        for t in (2, 1, 0):
            following = v_tp1[t, b] if (end[t, b] and t < 2) else following
            R[t, b] = REWARDS[t, b] + GAMMA * following
            following = R[t, b]
    np.testing.assert_allclose(batch.returns.numpy(), R, rtol=1e-5)
    A = R - v
    logits = heads.logits.numpy().reshape(3, 2, 4)
    masked = np.where(AVAILABLE, logits, -1e9)
    log_pi = masked - np.log(np.exp(masked - masked.max(-1, keepdims=True)).sum(-1, keepdims=True)) \
        - masked.max(-1, keepdims=True)
    chosen = np.take_along_axis(log_pi, CHOICES[..., None], -1)[..., 0]
    policy = -(STARTS * A * chosen).sum() / 6
    critic = ((R - v) ** 2).mean()
    p = np.exp(log_pi)
    entropy = (STARTS * -(np.where(AVAILABLE, p * log_pi, 0.0)).sum(-1)).sum() / 6
    beta = heads.termination_prob.numpy().reshape(3, 2, 4)
    termination = (A * np.take_along_axis(beta, CHOICES[..., None], -1)[..., 0]).mean()
    total, parts = segment_loss(config, net, batch)
    assert parts["losses/policy_loss"] == pytest.approx(policy, rel=1e-4)
    assert parts["losses/value_loss"] == pytest.approx(critic, rel=1e-4)
    assert parts["losses/entropy"] == pytest.approx(entropy, rel=1e-4)
    assert parts["losses/termination_loss"] == pytest.approx(termination, rel=1e-4, abs=1e-7)
    expected = policy + 0.25 * critic - 0.1 * entropy + 2.0 * termination
    assert float(total.detach()) == pytest.approx(expected, rel=1e-4)


def test_sampled_state_credit_leaves_option_starts_out_of_eq7() -> None:
    torch.manual_seed(0)
    net = OptionInterruptionNet()
    batch, _ = batch_and_observations(np.zeros((3, 2)), np.zeros(2))
    _, every = segment_loss(agent_config("oi"), net, batch)
    _, sampled = segment_loss(agent_config("oi", termination_credit="sampled_state"), net, batch)
    with torch.no_grad():
        heads = net(batch.observation.reshape(6, 80, 80))
    beta = heads.termination_prob.numpy().reshape(3, 2, 4)
    A = batch.returns.numpy() - heads.value.numpy().reshape(3, 2)
    chosen = np.take_along_axis(beta, CHOICES[..., None], -1)[..., 0]
    assert sampled["losses/termination_loss"] == pytest.approx((~STARTS * A * chosen).sum() / 6, rel=1e-4)
    assert every["losses/termination_loss"] != pytest.approx(sampled["losses/termination_loss"])


def test_no_termination_loss_without_interruption() -> None:
    net = OptionInterruptionNet()
    batch, _ = batch_and_observations(np.zeros((3, 2)), np.zeros(2))
    total, parts = segment_loss(agent_config("oi", interruption=False), net, batch)
    assert parts["losses/termination_loss"] == 0.0
    total.backward()
    assert net.termination.weight.grad is None


def test_actor_and_termination_losses_leave_the_critic_alone() -> None:
    """The advantage enters Eq. 6 and Eq. 7 detached: without the value loss V gets no gradient."""
    torch.manual_seed(0)
    net = OptionInterruptionNet()
    config = agent_config("oi", value_coef=0.0, entropy_coef=0.0, termination_coef=1.0)
    batch, _ = batch_and_observations(np.zeros((3, 2)), np.zeros(2))
    total, parts = segment_loss(config, net, batch)
    assert parts["losses/policy_loss"] != 0.0 and parts["losses/termination_loss"] != 0.0
    total.backward()
    assert net.value.weight.grad is not None  # reached through the graph, but zero
    assert float(net.value.weight.grad.abs().sum()) == 0.0
    assert float(net.value.bias.grad.abs().sum()) == 0.0  # type: ignore[union-attr]
    assert float(net.meta_policy.weight.grad.abs().sum()) > 0  # type: ignore[union-attr]
    assert float(net.termination.weight.grad.abs().sum()) > 0  # type: ignore[union-attr]


def test_batch_rms_scales_the_advantages_of_eq6_and_eq7_only() -> None:
    """``advantage_scale="batch_rms"`` divides the advantages of the policy and termination
    losses by their root mean square over the segment; the critic still fits the raw returns."""
    torch.manual_seed(0)
    net = OptionInterruptionNet()
    batch, _ = batch_and_observations(np.zeros((3, 2)), np.array([0.3, -0.2]))
    _, raw = segment_loss(agent_config("oi"), net, batch)
    _, scaled = segment_loss(agent_config("oi", advantage_scale="batch_rms"), net, batch)
    with torch.no_grad():
        heads = net(batch.observation.reshape(6, 80, 80))
    A = batch.returns.numpy() - heads.value.numpy().reshape(3, 2)
    rms = float(np.sqrt((A ** 2).mean()))
    assert rms > 0.1
    for name in ("losses/policy_loss", "losses/termination_loss"):
        assert scaled[name] == pytest.approx(raw[name] / rms, rel=1e-4)
    assert scaled["losses/value_loss"] == pytest.approx(raw["losses/value_loss"], rel=1e-6)
    assert scaled["losses/entropy"] == pytest.approx(raw["losses/entropy"], rel=1e-6)


def test_the_optimizer_steps_per_a3c_worker_with_the_users_rate_divided() -> None:
    """``learning_rate`` and Adam's decays mean one A2C update in every mode; A3C's workers each
    step with ``lr / workers`` and ``beta ** (1 / workers)``."""
    from oi.agents.deep.config import RunConfig, effective_optimizer, optimizer_record
    from oi.agents.deep.learner import make_optimizer

    config = agent_config("ac", learning_rate=1e-3)
    params = [torch.nn.Parameter(torch.zeros(3))]
    cases = (("sync", 8, 1e-3, 0.9, "A2C"), ("async", 8, 1.25e-4, 0.9 ** (1 / 8), "A3C"))
    for mode, workers, lr, beta1, name in cases:
        run = RunConfig(mode=mode, workers=workers)
        group = make_optimizer(params, config, run).param_groups[0]
        assert group["lr"] == pytest.approx(lr) and group["betas"][0] == pytest.approx(beta1)
        assert effective_optimizer(config, run).learning_rate == pytest.approx(lr)
        record = optimizer_record(config, run)
        assert record["learning_rate"] == pytest.approx(lr) and record["rule"].startswith(name)
    assert effective_optimizer(config, RunConfig(mode="async", workers=1)) == config


def _params_with_grads(scale: float) -> list[torch.nn.Parameter]:
    generator = torch.Generator().manual_seed(3)
    params = [torch.nn.Parameter(torch.randn(5, 7, generator=generator)),
              torch.nn.Parameter(torch.randn(11, generator=generator))]
    for p in params:
        p.grad = scale * torch.randn(p.shape, generator=generator)
    return params


@pytest.mark.parametrize("scale", [1e-3, 10.0])
def test_clipping_gives_torchs_numbers_bit_for_bit(scale: float) -> None:
    from oi.agents.deep.learner import clip_gradients

    ours, theirs = _params_with_grads(scale), _params_with_grads(scale)
    before = [p.grad.clone() for p in ours]  # type: ignore[union-attr]
    norm = clip_gradients(ours, 0.5)
    expected = float(torch.nn.utils.clip_grad_norm_(theirs, 0.5))
    assert norm == expected
    assert all(torch.equal(a.grad, b.grad) for a, b in zip(ours, theirs, strict=True))  # type: ignore[arg-type]
    if scale < 1:  # under the limit: the gradients are left as they were
        assert all(torch.equal(p.grad, g) for p, g in zip(ours, before, strict=True))  # type: ignore[arg-type]


def test_a_non_finite_gradient_stops_the_update() -> None:
    from oi.agents.deep.learner import clip_gradients
    from oi.errors import DivergenceError

    params = _params_with_grads(1.0)
    params[0].grad[0, 0] = float("nan")  # type: ignore[index]
    for limit in (0.5, 0.0):
        with pytest.raises(DivergenceError, match="non-finite"):
            clip_gradients(params, limit)


@pytest.mark.parametrize("max_grad_norm", [1e-3, 1e3, 0.0])
def test_an_a3c_workers_update_is_a_clipped_adam_step_on_the_shared_weights(max_grad_norm: float) -> None:
    """The worker's clipping rides along the shared fused Adam (its ``grad_scale``): the same step,
    up to rounding, as torch's clipping and then Adam; the local weights stay as they were."""
    from oi.agents.deep.config import RunConfig
    from oi.agents.deep.learner import Learner, make_optimizer

    config = agent_config("oi", max_grad_norm=max_grad_norm)
    run = RunConfig(mode="async", workers=4)
    values = np.zeros((3, 2))
    batch, _ = batch_and_observations(values, np.zeros(2))
    torch.manual_seed(0)
    local, shared, reference = OptionInterruptionNet(), OptionInterruptionNet(), OptionInterruptionNet()
    shared.load_state_dict(local.state_dict())
    reference.load_state_dict(local.state_dict())
    optimizer = make_optimizer(list(shared.parameters()), config, run)
    learner = Learner(config, local, optimizer, params=list(shared.parameters()))
    parts = learner.update(batch)
    assert not hasattr(optimizer, "grad_scale")  # a one-step setting, not left behind
    assert all(torch.equal(a, b) for a, b in zip(local.parameters(), reference.parameters(), strict=True))

    ref_optimizer = make_optimizer(list(reference.parameters()), config, run)
    loss, _ = segment_loss(config, reference, batch)
    loss.backward()
    if max_grad_norm > 0:
        norm = float(torch.nn.utils.clip_grad_norm_(list(reference.parameters()), max_grad_norm))
    else:
        norm = float(torch.norm(torch.stack([p.grad.norm() for p in reference.parameters()])))  # type: ignore[union-attr]
    ref_optimizer.step()
    assert parts["losses/grad_norm"] == pytest.approx(norm, rel=1e-6)
    pairs = zip(shared.parameters(), local.parameters(), strict=True)
    moved = [float((a - b).detach().abs().max()) for a, b in pairs]
    assert max(moved) > 0  # the shared weights took the step
    for a, b in zip(shared.parameters(), reference.parameters(), strict=True):
        assert torch.allclose(a, b, rtol=1e-5, atol=1e-7)
