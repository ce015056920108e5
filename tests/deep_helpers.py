"""Helpers of the deep tests: short runs on the small built-in map."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from oi.agents.deep.config import RunConfig


def small_run(**fields: Any) -> RunConfig:
    """A short run on the small map with few workers."""
    base: dict[str, Any] = {
        "map_name": "small",
        "max_episode_steps": 120,
        "workers": 4,
        "mode": "sync",
        "total_frames": 960,
        "seed": 0,
        "checkpoint_every": 20,
        "log_every": 5,
        "threads": 1,
    }
    base.update(fields)
    return RunConfig(**base)


def episode_lengths(folder: Path) -> list[tuple[int, int, int]]:
    """``(worker, episode, length)`` rows of a run folder's episodes.csv."""
    from oi.runners.metrics import read_episodes

    rows = read_episodes(folder / "episodes.csv")
    return [(int(r["worker"]), int(r["episode"]), int(r["length"])) for r in rows]


#: Every optimiser and loss setting of the deep Option-Interruption agent away from its default,
#: so that a path that dropped or rescaled one would be seen (tests/runners/test_settings_agree.py).
UNUSUAL_AGENT: dict[str, Any] = {
    "gamma": 0.95, "learning_rate": 1e-3, "adam_eps": 1e-6, "adam_beta1": 0.8, "adam_beta2": 0.99,
    "value_coef": 0.25, "entropy_coef": 0.01, "max_grad_norm": 1.5, "rollout_steps": 4,
    "advantage_scale": "batch_rms", "termination_coef": 0.5, "termination_credit": "sampled_state",
    "initial_termination": 0.3, "interruption_after": 1, "interruption_ramp": 2,
}


def unusual_run(mode: str) -> RunConfig:
    """A tiny run of 2 workers whose logging and checkpoint periods are not the defaults."""
    return small_run(mode=mode, workers=2, total_frames=48, log_every=2, checkpoint_every=3,
                     max_episode_steps=30)


def run_settings(folder: Path) -> dict[str, Any]:
    """What a finished run folder says it trained with, the same way for every mode and backend:
    the agent's settings and the optimiser record of config.json, the checkpoint optimiser's
    own settings (step size, decays, ε, per parameter group), the scalars' names in the order
    logged, and the updates at which they were logged."""
    import csv
    import json

    from oi.runners.checkpoint import load_checkpoint

    document = json.loads((folder / "config.json").read_text())
    state = load_checkpoint(folder / "checkpoint.pt")
    groups = [{k: g[k] for k in ("lr", "betas", "eps")} for g in state["optimizer"]["param_groups"]]
    with (folder / "scalars.csv").open() as handle:
        rows = [r for r in csv.DictReader(handle) if r["name"] != "charts/worker_restarts"]
    first = rows[0]["update"]
    return {
        "agent": document["agent"],
        "optimizer_record": document["optimizer"],
        "optimizer": groups,
        "scalar_names": [r["name"] for r in rows if r["update"] == first],
        "logged_updates": sorted({int(r["update"]) for r in rows}),
        "counters": state["counters"],
    }


def expected_settings(agent: Any, run: RunConfig) -> dict[str, Any]:
    """What a run of ``agent`` and ``run`` must say it trained with, whatever runs it."""
    import json

    from oi.agents.deep.config import effective_optimizer

    effective = effective_optimizer(agent, run)
    return {
        "agent": json.loads(json.dumps(agent.to_dict())),
        "lr": effective.learning_rate,
        "betas": [effective.adam_beta1, effective.adam_beta2],
        "eps": agent.adam_eps,
        "frames_per_update": agent.rollout_steps * (run.workers if run.mode == "sync" else 1),
    }


def check_run(folder: Path, agent: Any, run: RunConfig) -> dict[str, Any]:
    """Assert that the run in ``folder`` used ``agent`` and ``run`` as they mean; its settings."""
    import pytest

    from oi.runners.loop import SCALAR_ORDER

    expected = expected_settings(agent, run)
    seen = run_settings(folder)
    assert seen["agent"] == expected["agent"]
    for group in seen["optimizer"]:
        assert group["lr"] == pytest.approx(expected["lr"], rel=1e-12)
        assert list(group["betas"]) == pytest.approx(expected["betas"], rel=1e-12)
        assert group["eps"] == expected["eps"]
    record = seen["optimizer_record"]
    assert [record["learning_rate"], record["adam_beta1"], record["adam_beta2"]] == pytest.approx(
        [expected["lr"], *expected["betas"]], rel=1e-12)
    counters = seen["counters"]
    assert counters["frames"] == counters["updates"] * expected["frames_per_update"]
    assert counters["frames"] >= run.total_frames
    assert all(u % run.log_every == 0 for u in seen["logged_updates"])
    assert seen["scalar_names"] == [n for n in SCALAR_ORDER if n in seen["scalar_names"]]
    return seen
