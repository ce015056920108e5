"""Synchronous A2C: determinism, logs on disk, checkpoints and resume."""

from __future__ import annotations

import csv
from pathlib import Path

import torch

from deep_helpers import episode_lengths, small_run
from oi.agents.deep.config import agent_config
from oi.runners.checkpoint import load_checkpoint
from oi.runners.train import resume, train


def scalar_rows(folder: Path) -> list[dict[str, str]]:
    with (folder / "scalars.csv").open() as handle:
        return list(csv.DictReader(handle))


def test_same_seed_same_training_curve(tmp_path: Path) -> None:
    run = small_run(total_frames=1440)
    a, _ = train(agent_config("oi"), run, tmp_path / "a", show_progress=False, tensorboard=False)
    b, _ = train(agent_config("oi"), run, tmp_path / "b", show_progress=False, tensorboard=False)
    c, _ = train(
        agent_config("oi"),
        small_run(total_frames=1440, seed=1),
        tmp_path / "c",
        show_progress=False,
        tensorboard=False,
    )
    assert episode_lengths(a.path) == episode_lengths(b.path)

    def learned(folder: Path) -> list[tuple[str, str]]:
        return [(r["name"], r["value"]) for r in scalar_rows(folder) if r["name"] != "charts/fps"]

    assert learned(a.path) == learned(b.path)
    assert len(episode_lengths(a.path)) > 4
    assert episode_lengths(a.path) != episode_lengths(c.path)
    wa = load_checkpoint(a.checkpoint)["model"]
    wb = load_checkpoint(b.checkpoint)["model"]
    assert all(torch.equal(wa[k], wb[k]) for k in wa)


def test_run_folder_holds_config_logs_events_and_checkpoint(tmp_path: Path) -> None:
    folder, counters = train(agent_config("ac"), small_run(), tmp_path, show_progress=False)
    assert folder.path.name.startswith("exploration__ac__0__")
    steps = agent_config("ac").rollout_steps
    assert counters["frames"] == 960 and counters["updates"] == 960 // (4 * steps)
    names = {r["name"] for r in scalar_rows(folder.path)}
    assert {"losses/policy_loss", "losses/value_loss", "losses/entropy", "charts/fps"} <= names
    assert list(folder.path.glob("events.out.tfevents.*"))
    state = load_checkpoint(folder.checkpoint, expected_agent="ac")
    assert state["counters"]["frames"] == 960


def test_killed_run_resumes_from_its_checkpoint_and_finishes(tmp_path: Path) -> None:
    run = small_run(total_frames=1600, checkpoint_every=10)
    folder, _ = train(agent_config("oi"), run, tmp_path, show_progress=False)
    # Simulate a kill after the checkpoint at 800 frames: put that checkpoint back
    # and leave logs written after it, as a killed process would.
    mid_run = small_run(total_frames=800, checkpoint_every=10)
    mid, _ = train(agent_config("oi"), mid_run, tmp_path / "mid", show_progress=False)
    folder.checkpoint.write_bytes(mid.checkpoint.read_bytes())
    resumed, counters = resume(folder.path, show_progress=False)
    assert counters["frames"] == 1600
    assert counters["updates"] == 1600 // (4 * agent_config("oi").rollout_steps)
    rows = episode_lengths(resumed.path)
    frames = [int(r["frames"]) for r in _episode_frames(resumed.path)]
    assert frames == sorted(frames)  # rows after the checkpoint were dropped, then redone
    assert rows
    assert load_checkpoint(resumed.checkpoint)["counters"]["frames"] == 1600


def _episode_frames(folder: Path) -> list[dict[str, str]]:
    with (folder / "episodes.csv").open() as handle:
        return list(csv.DictReader(handle))


def test_thread_calibration_leaves_weights_and_global_rng_alone() -> None:
    from oi.agents.deep.network import ActorCriticNet
    from oi.runners.sync import calibrate_threads, configure_threads

    torch.manual_seed(0)
    net = ActorCriticNet()
    before = {k: v.clone() for k, v in net.state_dict().items()}
    rng_before = torch.get_rng_state()
    speeds = calibrate_threads(net, 8, 2)
    assert set(speeds) == {1, 2} and all(v > 0 for v in speeds.values())
    assert all(torch.equal(before[k], v) for k, v in net.state_dict().items())
    assert torch.equal(rng_before, torch.get_rng_state())
    assert all(p.grad is None for p in net.parameters())
    assert configure_threads(1, net, 8) == (1, {})
    assert torch.get_num_threads() == 1


def test_scored_heads_same_seed_same_run(tmp_path: Path) -> None:
    agent = agent_config("oi", heads="scored")
    run = small_run(total_frames=200, workers=2, options="targets-4")
    a, _ = train(agent, run, tmp_path / "a", show_progress=False, tensorboard=False)
    b, _ = train(agent, run, tmp_path / "b", show_progress=False, tensorboard=False)
    assert episode_lengths(a.path) == episode_lengths(b.path) and episode_lengths(a.path)
    wa, wb = load_checkpoint(a.checkpoint)["model"], load_checkpoint(b.checkpoint)["model"]
    assert "meta_policy_scorer.state.weight" in wa and all(torch.equal(wa[k], wb[k]) for k in wa)
