"""Segment storage: option boundaries, terminal discounts and truncation bootstraps."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from oi.deep.agent import StepRecord
from oi.deep.rollout import Rollout


def record(value: float, start: bool) -> StepRecord:
    v = torch.tensor([value])
    return StepRecord(v * 0, v * 0, v, v * 0 + 0.5, torch.tensor([start]))


def test_option_end_is_the_next_steps_option_start() -> None:
    rollout = Rollout(0.9, options=True)
    no = np.array([False])
    for value, start in ((1.0, True), (2.0, False), (3.0, True), (4.0, False)):
        rollout.add(record(value, start), np.array([1.0]), no, no)
    batch = rollout.finish(torch.tensor([5.0]))
    assert batch.option_end.flatten().tolist() == [False, True, False, True]
    assert batch.v_tp1.flatten().tolist() == [2.0, 3.0, 4.0, 5.0]
    assert batch.discount.flatten().tolist() == pytest.approx([0.9] * 4)


def test_ac_returns_are_not_cut_by_choices() -> None:
    rollout = Rollout(0.9, options=False)
    no = np.array([False])
    for value in (1.0, 2.0):
        rollout.add(record(value, True), np.array([0.0]), no, no)
    assert not rollout.finish(torch.tensor([0.0])).option_end.any()


def test_terminal_and_truncated_steps() -> None:
    rollout = Rollout(0.5, options=False)
    rollout.add(record(1.0, True), np.array([1.0]), np.array([True]), np.array([False]))
    # truncated at the cap: bootstrap with V of the final observation (7), not the reset one (3)
    rollout.add(record(2.0, True), np.array([1.0]), np.array([False]), np.array([True]), np.array([7.0]))
    rollout.add(record(3.0, True), np.array([1.0]), np.array([False]), np.array([False]))
    batch = rollout.finish(torch.tensor([9.0]))
    assert batch.discount.flatten().tolist() == [0.0, 0.5, 0.5]
    assert batch.v_tp1.flatten().tolist() == [2.0, 7.0, 9.0]
    assert batch.option_end.flatten().tolist() == [False, True, False]
