"""A deep run whose step size makes the network diverge stops with one line naming
learning_rate (before: ``--lr 1`` ended in "option 'right' is not available", ``--lr 1e308`` in
torch's "probability tensor contains either inf, nan or element < 0")."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from oi.agents.deep.actor import Actor
from oi.agents.deep.config import agent_config
from oi.agents.deep.learner import MAX_LOGIT, check_update, clip_gradients
from oi.agents.deep.network import HeadsOutput
from oi.cli.main import main
from oi.errors import DivergenceError


def _out(logits: torch.Tensor, n: int) -> HeadsOutput:
    b = logits.shape[0]
    return HeadsOutput(logits=logits, value=torch.zeros(b), termination_prob=torch.full((b, n), 0.5))


def test_the_update_check_names_the_learning_rate() -> None:
    config = agent_config("oi", learning_rate=0.5)
    check_update(config, 1.0, 10.0)  # a learning network passes
    with pytest.raises(DivergenceError, match=r"the loss became non-finite \(nan\); lower "
                                              r"learning_rate \(now 0.5\)"):
        check_update(config, float("nan"), 1.0)
    with pytest.raises(DivergenceError, match="logits reached 1e\\+07"):
        check_update(config, 1.0, 10 * MAX_LOGIT)


def test_the_actor_refuses_nan_probabilities_and_choices_beyond_the_mask() -> None:
    config = agent_config("oi", learning_rate=1.0)
    actor = Actor(config, 2, torch.Generator().manual_seed(0))
    available = np.array([[True, False, True, True], [True, True, True, True]])
    finished = np.zeros(2, dtype=bool)
    with pytest.raises(DivergenceError, match="choice probabilities became non-finite"):
        actor.act(_out(torch.full((2, 4), float("nan")), 4), available, finished)
    huge = torch.tensor([[-1e12, -1e12, -1e12, -1e12], [0.0, 0.0, 0.0, 0.0]])
    huge[0, 1] = -1e8  # the unavailable option outranks the masked ones' -1e9
    with pytest.raises(DivergenceError, match="beyond the mask of unavailable options"):
        actor.act(_out(huge, 4), available, finished)


def test_a_non_finite_gradient_is_refused() -> None:
    layer = torch.nn.Linear(2, 1)
    layer(torch.tensor([[float("inf"), 1.0]])).sum().backward()
    with pytest.raises(DivergenceError, match="gradient became non-finite"):
        clip_gradients(layer, 0.5)


def test_lr_1_stops_with_one_line(tmp_path, capsys) -> None:
    code = main(["train", "exploration", "--lr", "1", "--frames", "400", "--map", "studio",
                 "--workers", "2", "--threads", "1", "--out", str(tmp_path), "--no-progress"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("oi: error: training diverged:")
    assert err[0].endswith("lower learning_rate (now 1)")
