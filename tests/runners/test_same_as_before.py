"""Behaviour unchanged: two sync A2C updates give the losses and weights main's code recorded
(before the runners shared one learner and one run loop)."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import pytest
import torch

from deep_helpers import small_run
from oi.agents.deep.config import agent_config
from oi.runners.checkpoint import load_checkpoint
from oi.runners.train import train

RECORDED = json.loads((Path(__file__).parent / "recorded_sync_updates.json").read_text())["cases"]


@pytest.mark.parametrize("case", RECORDED, ids=lambda c: f"{c['agent']}-{'-'.join(c['settings'].values())}")
def test_two_sync_updates_match_the_recorded_run(case: dict[str, Any], tmp_path: Path) -> None:
    threads = torch.get_num_threads()
    try:
        folder, counters = train(agent_config(case["agent"], **case["settings"]),
                                 small_run(total_frames=40, log_every=1, checkpoint_every=1), tmp_path,
                                 show_progress=False, tensorboard=False)
    finally:
        torch.set_num_threads(threads)
    assert counters["updates"] == 2
    with (folder.path / "scalars.csv").open() as handle:
        rows = [[r["update"], r["name"], r["value"]] for r in csv.DictReader(handle)
                if r["name"] != "charts/fps"]
    assert rows == case["scalars"]  # the same losses, to the 6 digits logged, in the same order
    model = load_checkpoint(folder.checkpoint)["model"]
    sums = {k: float(v.double().sum()) for k, v in model.items()}
    assert sums == pytest.approx(case["weight_sums"], rel=1e-6, abs=1e-8)
