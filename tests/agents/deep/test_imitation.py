"""Imitation losses: the targets against hand-worked numbers, the parts reach the right heads,
and behaviour cloning on a small synthetic data set reaches the teacher's choices."""

from __future__ import annotations

import math

import pytest
import torch

from oi.agents.deep.imitation import (
    ImitationBatch,
    ImitationLoss,
    choice_regret,
    imitation_loss,
    policy_targets,
    switch_labels,
    value_targets,
)
from oi.agents.deep.network import OptionInterruptionNet
from oi.errors import ConfigError

INF = math.inf


def test_hard_and_soft_targets_by_hand() -> None:
    costs = torch.tensor([[12.0, 10.0, 10.0, INF], [5.0, 7.0, INF, INF], [INF, INF, INF, INF]])
    available = torch.tensor([[True, True, True, True], [True, False, True, True], [True, True, True, True]])
    hard = policy_targets(costs, available, ImitationLoss(target="hard", tie_margin=0.0))
    assert hard.tolist() == [[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0]]
    soft = policy_targets(costs, available, ImitationLoss(target="soft", temperature=2.0, tie_margin=0.0))
    e = math.exp(-1.0)  # 12 is 2 steps above the best at temperature 2
    assert soft[0].tolist() == pytest.approx([e / (e + 2), 1 / (e + 2), 1 / (e + 2), 0.0])
    assert soft[1].tolist() == pytest.approx([1.0, 0.0, 0.0, 0.0])  # 7 is not available there
    assert soft[2].sum() == 0


def test_tie_margin_and_the_running_option_by_hand() -> None:
    costs = torch.tensor([[12.0, 10.0, 10.0, INF], [13.0, 10.0, 9.0, INF]])
    available = torch.ones(2, 4, dtype=torch.bool)
    hard = policy_targets(costs, available, ImitationLoss(target="hard", tie_margin=2.0))
    assert hard.tolist() == [[1, 0, 0, 0], [0, 1, 0, 0]]  # 12 is within 2 of 10; 10 within 2 of 9
    soft = policy_targets(costs, available, ImitationLoss(target="soft", temperature=1.0, tie_margin=2.0))
    # c' = [13 + 2, 10, 9 + 2]: the kept option is the second
    z = [math.exp(-5.0), 1.0, math.exp(-1.0)]
    assert soft[1, :3].tolist() == pytest.approx([v / sum(z) for v in z])
    running = torch.tensor([1, -1])
    hard = policy_targets(costs, available, ImitationLoss(target="hard", tie_margin=0.0), running)
    assert hard.tolist() == [[0, 0, 1, 0], [0, 0, 1, 0]]  # the running option's own start is left out


def test_switch_labels_by_hand() -> None:
    costs = torch.tensor([[10.0, 12.0], [10.0, 12.0], [10.0, 12.0], [INF, INF]])
    available = torch.ones(4, 2, dtype=torch.bool)
    cont = torch.tensor([13.0, 11.0, math.nan, 30.0])
    y, labelled = switch_labels(costs, available, cont, margin=2.0)
    assert labelled.tolist() == [True, True, False, False]
    assert y.tolist() == [1.0, 0.0, 0.0, 0.0]


def test_regret_of_greedy_choices() -> None:
    logits = torch.tensor([[0.0, 3.0, 1.0], [5.0, 0.0, 0.0]])
    available = torch.tensor([[True, True, True], [False, True, True]])
    costs = torch.tensor([[10.0, 14.0, INF], [INF, 8.0, 6.0]])
    agree, regret, labelled = choice_regret(logits, available, costs)
    assert agree.tolist() == [False, False]
    assert regret.tolist() == [4.0, 2.0]
    assert labelled.tolist() == [True, True]


@pytest.mark.parametrize("kwargs", [{"target": "argmax"}, {"temperature": 0.0}, {"switch_margin": -1.0},
                                    {"value_coef": math.nan}, {"cost_cap": 0.0}, {"cost_cap": INF}])
def test_bad_loss_settings_are_refused(kwargs: dict) -> None:
    with pytest.raises(ConfigError):
        ImitationLoss(**kwargs)


def _synthetic(n: int, generator: torch.Generator) -> ImitationBatch:
    """States where the teacher's best option is the one whose first feature is largest (the
    options' order is random), and it says to interrupt where the running option's second
    feature is above 0.5."""
    options, d = 5, 3
    features = torch.rand(n, options, d, generator=generator)
    score = features[:, :, 0]
    costs = 20.0 - 10.0 * score
    running = torch.randint(-1, options, (n,), generator=generator)
    rows = torch.arange(n)
    interrupt = features[rows, running.clamp(min=0), 1] > 0.5
    best = costs.min(dim=1).values
    cont = torch.where(interrupt, best + 5.0, best)
    cont = torch.where(running >= 0, cont, torch.full_like(cont, math.nan))
    return ImitationBatch(
        observation=torch.zeros(n, 1, 36, 36, dtype=torch.uint8),
        features=features,
        available=torch.ones(n, options, dtype=torch.bool),
        running=running,
        costs=costs,
        continue_cost=cont,
        value_target=torch.zeros(n),
    )


def _fit(loss: ImitationLoss, generator: torch.Generator) -> tuple[dict[str, float], object, ImitationBatch]:
    """A small scored network fitted for 200 steps of ``loss`` on synthetic teacher labels; its
    last loss parts, its outputs on held-out labels and those labels."""
    torch.manual_seed(0)
    model = OptionInterruptionNet(5, (1, 36, 36), heads="scored", n_features=3, hidden=32)
    train, held_out = _synthetic(512, generator), _synthetic(256, generator)
    optimizer = torch.optim.Adam(model.parameters(), lr=5e-3)
    parts: dict[str, float] = {}
    for _ in range(200):
        index = torch.randint(0, 512, (32,), generator=generator)
        batch = ImitationBatch(*(None if x is None else x[index] for x in train))
        total, parts = imitation_loss(model, batch, loss)
        optimizer.zero_grad()
        total.backward()
        optimizer.step()
    with torch.no_grad():
        out = model(held_out.observation, held_out.features)
    return parts, out, held_out


def test_behaviour_cloning_reaches_the_teachers_choices_and_interruptions() -> None:
    generator = torch.Generator().manual_seed(1)
    parts, out, held_out = _fit(ImitationLoss(target="hard", switch_margin=2.0, tie_margin=0.0), generator)
    agree, regret, _ = choice_regret(out.logits, held_out.available, held_out.costs)
    assert agree.float().mean() > 0.9
    assert regret.mean() < 0.3  # of up to 10 steps
    y, labelled = switch_labels(held_out.costs, held_out.available, held_out.continue_cost, 2.0)
    beta = out.termination_prob.gather(1, held_out.running.clamp(min=0).unsqueeze(1)).squeeze(1)
    assert ((beta > 0.5) == (y > 0.5))[labelled].float().mean() > 0.85  # chance: 0.5
    assert set(parts) == {"imitation/policy_loss", "imitation/termination_loss", "imitation/value_loss",
                          "imitation/total_loss"}


def test_policy_part_reaches_theta_and_termination_part_reaches_vartheta() -> None:
    torch.manual_seed(0)
    model = OptionInterruptionNet(5, (1, 36, 36), heads="scored", n_features=3, hidden=8)
    batch = _synthetic(16, torch.Generator().manual_seed(2))
    policy_only, _ = imitation_loss(model, batch, ImitationLoss(termination_coef=0.0))
    both, parts = imitation_loss(model, batch, ImitationLoss(termination_coef=1.0))
    assert parts["imitation/termination_loss"] > 0
    theta = list(model.meta_policy_scorer.parameters())
    vartheta = list(model.termination_scorer.parameters())
    g_policy = torch.autograd.grad(policy_only, theta + vartheta, allow_unused=True, retain_graph=True)
    g_termination = torch.autograd.grad(both - policy_only, theta + vartheta, allow_unused=True)
    assert any(g is not None and g.abs().sum() > 0 for g in g_policy[: len(theta)])
    assert all(g is None or g.abs().sum() == 0 for g in g_policy[len(theta):])
    assert all(g is None or g.abs().sum() == 0 for g in g_termination[: len(theta)])
    assert any(g is not None and g.abs().sum() > 0 for g in g_termination[len(theta):])


def test_departure_and_switch_weights_are_weighted_means_by_hand() -> None:
    """The policy part weighs states whose target is not option 0 ``departure_weight`` times, the
    termination part states the teacher interrupts at ``switch_weight`` times (weighted means)."""
    torch.manual_seed(0)
    model = OptionInterruptionNet(5, (1, 36, 36), heads="scored", n_features=3, hidden=8)
    batch = _synthetic(32, torch.Generator().manual_seed(3))
    with torch.no_grad():
        for p in model.parameters():  # far from uniform, so that the weights change the means
            p.add_(0.5 * torch.randn_like(p))
        out = model(batch.observation, batch.features)
        plain = ImitationLoss(tie_margin=0.0)
        weighted = ImitationLoss(tie_margin=0.0, departure_weight=3.0, switch_weight=5.0)
        _, p_plain = imitation_loss(model, batch, plain)
        _, p_weighted = imitation_loss(model, batch, weighted)
        target = policy_targets(batch.costs, batch.available, plain, batch.running)
        nll = -(target * torch.log_softmax(out.logits, dim=-1)).sum(dim=-1)
        w = torch.where(target.argmax(dim=-1) != 0, 3.0, 1.0)
        y, labelled = switch_labels(batch.costs, batch.available, batch.continue_cost, plain.switch_margin)
        beta = out.termination_prob.gather(1, batch.running.clamp(min=0).unsqueeze(1)).squeeze(1)
        beta = beta.clamp(1e-6, 1 - 1e-6)
        bce = -(y * torch.log(beta) + (1 - y) * torch.log(1 - beta))
        wt = labelled.float() * torch.where(y > 0.5, 5.0, 1.0)
    assert 0 < (target.argmax(dim=-1) != 0).float().mean() < 1 and 0 < y[labelled].mean() < 1
    assert p_plain["imitation/policy_loss"] == pytest.approx(float(nll.mean()), rel=1e-5)
    assert p_weighted["imitation/policy_loss"] == pytest.approx(float((w * nll).sum() / w.sum()), rel=1e-5)
    assert p_weighted["imitation/termination_loss"] == pytest.approx(float((wt * bce).sum() / wt.sum()),
                                                                     rel=1e-5)
    assert p_weighted["imitation/policy_loss"] != pytest.approx(p_plain["imitation/policy_loss"], rel=1e-3)
    assert p_weighted["imitation/termination_loss"] != pytest.approx(p_plain["imitation/termination_loss"],
                                                                     rel=1e-2)


@pytest.mark.parametrize("kwargs", [{"departure_weight": 0.0}, {"switch_weight": -1.0},
                                    {"departure_weight": math.inf}])
def test_bad_weights_are_refused(kwargs: dict) -> None:
    with pytest.raises(ConfigError, match="must be a finite number > 0"):
        ImitationLoss(**kwargs)


def test_value_targets_by_hand_and_a_model_that_matches_them_has_zero_policy_loss() -> None:
    costs = torch.tensor([[12.0, 10.0, 40.0, INF], [5.0, 7.0, INF, INF]])
    available = torch.tensor([[True, True, True, True], [True, False, True, True]])
    loss = ImitationLoss(target="value", temperature=2.0, tie_margin=0.0, cost_cap=10.0)
    values, labelled = value_targets(costs, available, loss)
    assert labelled.tolist() == [[True, True, True, True], [True, False, True, True]]
    # 30 steps worse: capped at 10; not costed (inf) but available: the cap
    assert values.tolist() == [[-1.0, 0.0, -5.0, -5.0], [0.0, 0.0, -5.0, -5.0]]
    # the running option's own start is left out; a state without a labelled start has none
    _, labelled = value_targets(costs, available, loss, torch.tensor([1, -1]))
    assert labelled[0].tolist() == [True, False, True, True]
    none = value_targets(torch.full((1, 4), INF), available[:1], loss)[1]
    assert not none.any()

    class Fixed(torch.nn.Module):
        def __init__(self, logits: torch.Tensor) -> None:
            super().__init__()
            self.logits = logits

        def forward(self, observation: torch.Tensor, features: torch.Tensor | None) -> object:
            from types import SimpleNamespace
            return SimpleNamespace(logits=self.logits, termination_prob=None, value=torch.zeros(2))

    batch = ImitationBatch(torch.zeros(2, 1, 4, 4, dtype=torch.uint8), None, available,
                           torch.tensor([-1, -1]), costs, torch.full((2,), math.nan), torch.zeros(2))
    exact = torch.tensor([[-1.0, 0.0, -5.0, -5.0], [0.0, 3.0, -5.0, -5.0]])  # unavailable: anything
    _, parts = imitation_loss(Fixed(exact), batch, loss)
    assert parts["imitation/policy_loss"] == 0.0
    _, parts = imitation_loss(Fixed(exact + torch.tensor([[1.0, 0, 0, 0], [0, 0, 0, 0]])), batch, loss)
    # row 0: one squared error of 1 over its 4 available options; row 1: none; then the mean of the rows
    assert parts["imitation/policy_loss"] == pytest.approx((1.0 / 4) / 2)


def test_value_target_learns_the_cheapest_start() -> None:
    generator = torch.Generator().manual_seed(1)
    _, out, held_out = _fit(ImitationLoss(target="value", temperature=2.0, tie_margin=0.0), generator)
    agree, regret, _ = choice_regret(out.logits, held_out.available, held_out.costs)
    assert agree.float().mean() > 0.8
    assert regret.mean() < 0.5  # of up to 10 steps
