"""Acting: masks respected, call-and-return decisions, the interruption schedule, greedy
deployment modes."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from oi.agents.deep.actor import Actor, evaluate_choices
from oi.agents.deep.config import DeepActorCriticConfig, DeepOptionInterruptionConfig
from oi.agents.deep.network import HeadsOutput


def heads(B: int, logits: list[float], beta: float, requires_grad: bool = False) -> HeadsOutput:
    lg = torch.tensor([logits] * B, requires_grad=requires_grad)
    return HeadsOutput(lg, torch.zeros(B), torch.full((B, 4), beta))


def no_end(B: int) -> np.ndarray:
    return np.zeros(B, dtype=bool)


def test_masked_option_is_never_chosen() -> None:
    B = 256
    actor = Actor(DeepOptionInterruptionConfig(), B, torch.Generator().manual_seed(0))
    mask = np.zeros((B, 4), dtype=bool)
    rng = np.random.default_rng(0)
    for _ in range(20):
        mask[:] = rng.random((B, 4)) < 0.5
        mask[np.arange(B), rng.integers(4, size=B)] = True
        logits = [5.0, -5.0, 5.0, -5.0]  # the masked options have by far the largest logits
        record = actor.act(heads(B, logits, beta=1.0), mask, no_end(B))
        assert mask[np.arange(B), record.choice].all()
        assert bool(record.option_start.all())  # β = 1: every option interrupted, new choice
        ev = evaluate_choices(heads(B, logits, beta=1.0), torch.from_numpy(mask),
                              torch.from_numpy(record.choice))
        assert torch.isfinite(ev.log_prob).all()


def test_running_option_continues_until_its_natural_end() -> None:
    actor = Actor(DeepOptionInterruptionConfig(), 2, torch.Generator().manual_seed(1))
    free = np.ones((2, 4), dtype=bool)
    first = actor.act(heads(2, [0.0] * 4, beta=0.0), free, no_end(2))
    assert bool(first.option_start.all())
    for _ in range(5):
        record = actor.act(heads(2, [0.0] * 4, beta=0.0), free, no_end(2))
        assert record.choice.tolist() == first.choice.tolist()
        assert not bool(record.option_start.any())
    # the options reached their natural end: a new (available) option is chosen
    blocked = free.copy()
    blocked[np.arange(2), first.choice] = False
    record = actor.act(heads(2, [0.0] * 4, beta=0.0), blocked, np.ones(2, dtype=bool))
    assert bool(record.option_start.all())
    assert (record.choice != first.choice).all()
    assert actor.interruptions.tolist() == [0, 0]  # natural ends are not interruptions


def test_interruption_schedule_holds_terminations_off_then_phases_them_in() -> None:
    config = DeepOptionInterruptionConfig(interruption_after=2, interruption_ramp=2)
    B = 4000
    actor = Actor(config, B, torch.Generator().manual_seed(0))
    free = np.ones((B, 4), dtype=bool)
    actor.act(heads(B, [0.0] * 4, beta=0.0), free, no_end(B))
    rates = []
    for _ in range(5):
        record = actor.act(heads(B, [0.0] * 4, beta=1.0), free, no_end(B))
        rates.append(float(record.option_start.mean()))
        for i in range(B):
            actor.episode_reset(i)
        actor.act(heads(B, [0.0] * 4, beta=0.0), free, no_end(B))  # the next episode's start
    # episodes done 0, 1: off; 2: weight 1/2; 3, 4: on
    assert rates[0] == 0.0 and rates[1] == 0.0
    assert rates[2] == pytest.approx(0.5, abs=0.03)
    assert rates[3] == 1.0 and rates[4] == 1.0


def test_evaluation_gathers_beta_and_log_prob_of_the_acting_option() -> None:
    beta = torch.tensor([[0.1, 0.2, 0.3, 0.4]])
    out = HeadsOutput(torch.tensor([[0.0, 0.0, 1.0, 0.0]], requires_grad=True), torch.zeros(1), beta)
    mask = torch.tensor([[True, False, True, True]])
    ev = evaluate_choices(out, mask, torch.tensor([2]))
    assert ev.termination_prob is not None and float(ev.termination_prob[0]) == pytest.approx(0.3)
    # π_Ω over the available options 0, 2, 3 with logits 0, 1, 0: e / (2 + e)
    assert float(ev.log_prob[0].detach().exp()) == pytest.approx(np.e / (2 + np.e))
    ev.log_prob.sum().backward()
    assert out.logits.grad is not None and float(out.logits.grad[0, 1]) == 0.0


@pytest.mark.parametrize(("mode", "beta", "preferred_moves", "switches"), [
    ("threshold", 0.6, False, True),   # β > 1/2 interrupts, even with nothing better
    ("threshold", 0.4, True, False),
    ("preferred", 0.6, False, False),  # β > 1/2 but the running option is still the best
    ("preferred", 0.6, True, True),
    ("never", 0.99, True, False),
])
def test_greedy_deployment_modes(mode: str, beta: float, preferred_moves: bool, switches: bool) -> None:
    config = DeepOptionInterruptionConfig(greedy_termination=mode)  # type: ignore[arg-type]
    actor = Actor(config, 1, torch.Generator(), greedy=True)
    free = np.ones((1, 4), dtype=bool)
    assert actor.act(heads(1, [0.0, 0.0, 0.0, 1.0], beta=0.0), free, no_end(1)).choice.tolist() == [3]
    logits = [2.0, 0.0, 0.0, 1.0] if preferred_moves else [0.0, 0.0, 0.0, 1.0]
    record = actor.act(heads(1, logits, beta=beta), free, no_end(1))
    assert bool(record.option_start[0]) == switches
    assert record.choice.tolist() == ([0] if switches and preferred_moves else [3])


def test_greedy_value_mode_is_refused_for_the_deep_agent() -> None:
    from oi.errors import ConfigError

    with pytest.raises(ConfigError, match="option values"):
        DeepOptionInterruptionConfig(greedy_termination="value")


def test_ac_chooses_every_step_among_all_actions() -> None:
    actor = Actor(DeepActorCriticConfig(), 64, torch.Generator().manual_seed(0))
    out = HeadsOutput(torch.zeros(64, 4), torch.zeros(64), None)
    record = actor.act(out)
    assert set(record.choice.tolist()) > {0}  # primitive moves may collide: AC learns that
    assert bool(record.option_start.all())
    ev = evaluate_choices(out, None, torch.from_numpy(record.choice))
    assert ev.termination_prob is None
    assert torch.allclose(ev.log_prob, torch.full((64,), float(np.log(0.25))))


def test_same_generator_seed_same_choices() -> None:
    def run(seed: int) -> list[int]:
        actor = Actor(DeepOptionInterruptionConfig(), 8, torch.Generator().manual_seed(seed))
        out = []
        for _ in range(10):
            record = actor.act(heads(8, [0.0] * 4, beta=0.5), np.ones((8, 4), dtype=bool), no_end(8))
            out += record.choice.tolist()
        return out

    assert run(4) == run(4)
    assert run(4) != run(5)


def test_a_resumed_actor_interrupts_as_its_environments_episode_counts_say() -> None:
    config = DeepOptionInterruptionConfig(interruption_after=3, interruption_ramp=1)
    B = 6
    actor = Actor(config, B, torch.Generator().manual_seed(0), episodes_done=[0, 5] * 3)
    free = np.ones((B, 4), dtype=bool)
    actor.act(heads(B, [0.0] * 4, beta=0.0), free, no_end(B))
    record = actor.act(heads(B, [0.0] * 4, beta=1.0), free, no_end(B))
    assert record.option_start.tolist() == [False, True] * 3  # before the schedule, and after it
    for i in (0, 2, 4):
        for _ in range(3):
            actor.episode_reset(i)  # now 3 episodes done: on
    actor.act(heads(B, [0.0] * 4, beta=0.0), free, no_end(B))
    assert bool(actor.act(heads(B, [0.0] * 4, beta=1.0), free, no_end(B)).option_start.all())
