"""Checkpoints: atomic save, weights-only load, clear errors."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest
import torch

from oi.deep.checkpoint import checkpoint_config, load_checkpoint, save_checkpoint
from oi.deep.network import OptionInterruptionNet
from oi.errors import CheckpointError


class Payload:
    """An arbitrary object; weights-only loading must refuse it."""


def save(path: Path, agent: str = "oi") -> OptionInterruptionNet:
    net = OptionInterruptionNet()
    opt = torch.optim.Adam(net.parameters())
    save_checkpoint(
        path,
        agent=agent,
        config={"seed": 3},
        model=net.state_dict(),
        optimizer=opt.state_dict(),
        counters={"frames": 10, "updates": 2, "episodes": [1, 0]},
        generator=torch.Generator().manual_seed(1).get_state(),
    )
    return net


def test_round_trip(tmp_path: Path) -> None:
    net = save(tmp_path / "checkpoint.pt")
    state = load_checkpoint(tmp_path, expected_agent="oi")
    fresh = OptionInterruptionNet()
    fresh.load_state_dict(state["model"])
    for a, b in zip(net.parameters(), fresh.parameters(), strict=True):
        assert torch.equal(a, b)
    assert state["counters"] == {"frames": 10, "updates": 2, "episodes": [1, 0]}
    assert checkpoint_config(state) == {"seed": 3}
    assert not list(tmp_path.glob(".*tmp"))  # no temporary file left behind


def test_checkpoint_of_another_agent(tmp_path: Path) -> None:
    save(tmp_path / "checkpoint.pt", agent="oi")
    with pytest.raises(CheckpointError, match="holds agent 'oi'; expected 'ac'"):
        load_checkpoint(tmp_path / "checkpoint.pt", expected_agent="ac")


def test_missing_and_malformed(tmp_path: Path) -> None:
    with pytest.raises(CheckpointError, match="no checkpoint"):
        load_checkpoint(tmp_path / "nope.pt")
    (tmp_path / "bad.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="cannot read"):
        load_checkpoint(tmp_path / "bad.pt")


def test_arbitrary_objects_are_never_unpickled(tmp_path: Path) -> None:
    path = tmp_path / "evil.pt"
    with path.open("wb") as handle:
        torch.save({"format": 1, "payload": Payload()}, handle, pickle_module=pickle)
    with pytest.raises(CheckpointError, match="cannot read"):
        load_checkpoint(path)
