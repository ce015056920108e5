"""Asynchronous A3C: real shared-memory worker processes, checkpoints, resume, and workers
lost and restarted."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import torch

from deep_helpers import episode_lengths, small_run
from oi.agents.deep.config import agent_config
from oi.agents.deep.network import OptionInterruptionNet
from oi.runners.async_ import restart_seed, shared_optimizer
from oi.runners.checkpoint import load_checkpoint
from oi.runners.train import resume, train


def test_shared_optimizer_state_lives_in_shared_memory_and_leaves_weights() -> None:
    net = OptionInterruptionNet()
    net.share_memory()
    before = [p.detach().clone() for p in net.parameters()]
    optimizer = shared_optimizer(net, agent_config("oi"), small_run(mode="async", workers=2))
    assert optimizer.param_groups[0]["lr"] == 2.5e-4 / 2  # one A3C worker's share of A2C's rate
    for p, q in zip(net.parameters(), before, strict=True):
        assert torch.equal(p, q)
    states = list(optimizer.state.values())
    assert len(states) == len(before)
    for s in states:
        assert float(s["step"]) == 0.0
        assert s["exp_avg"].is_shared() and s["exp_avg_sq"].is_shared()


def test_two_workers_train_the_shared_network(tmp_path) -> None:  # type: ignore[no-untyped-def]
    torch.manual_seed(0)
    initial = OptionInterruptionNet().state_dict()
    run = small_run(mode="async", workers=2, total_frames=600, checkpoint_every=40)
    folder, counters = train(agent_config("oi"), run, tmp_path, show_progress=False)
    assert counters["frames"] >= 600
    assert counters["updates"] >= 600 // agent_config("oi").rollout_steps
    assert 0 < counters["running_fps"] < math.inf  # the rate once both workers were running
    rows = episode_lengths(folder.path)
    assert {w for w, _, _ in rows} == {0, 1}  # both workers finished episodes
    state = load_checkpoint(folder.checkpoint, expected_agent="oi")
    assert state["counters"]["frames"] == counters["frames"]
    changed = [not torch.equal(initial[k], state["model"][k]) for k in initial]
    assert all(changed)  # every tensor of the shared network was updated by the workers


def test_async_run_resumes_and_finishes(tmp_path) -> None:  # type: ignore[no-untyped-def]
    run = small_run(mode="async", workers=2, total_frames=300, checkpoint_every=20)
    folder, first = train(agent_config("ac"), run, tmp_path, show_progress=False)
    config = folder.config.read_text().replace('"total_frames": 300', '"total_frames": 600')
    folder.config.write_text(config)
    _, counters = resume(folder.path, show_progress=False)
    assert first["frames"] >= 300
    assert counters["frames"] >= 600
    assert counters["updates"] > first["updates"]


def _children(pid: int) -> list[int]:
    """Live child processes of ``pid``, from /proc (no zombies)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[0] != "Z" and int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return sorted(found)


def _wait_for(predicate, timeout: float = 90.0) -> None:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.05)


def _episode_rows(out: Path) -> list[dict[str, float]]:
    from oi.runners.metrics import read_episodes

    files = list(out.glob("*/episodes.csv"))
    return read_episodes(files[0]) if files else []


def test_a_killed_worker_is_restarted_reseeded_and_the_run_finishes(tmp_path: Path) -> None:
    """A SIGKILLed worker used to let training go on without it (and hang with
    --episodes-per-worker): now it is restarted, said so in one line, and every worker finishes."""
    out = tmp_path / "runs"
    argv = [sys.executable, "-m", "oi.cli.main", "train", "exploration", "--mode", "async",
            "--agent", "ac", "--workers", "3", "--episodes-per-worker", "6", "--map", "small",
            "--max-episode-steps", "30", "--no-progress", "--threads", "1", "--out", str(out)]
    process = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(lambda: len(_children(process.pid)) == 1 and len(_children(_children(process.pid)[0])) == 3)
        (supervisor,) = _children(process.pid)
        _wait_for(lambda: len(_episode_rows(out)) >= 3)
        victim = _children(supervisor)[1]
        os.kill(victim, signal.SIGKILL)
        _, err = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, err[-3000:]
    (line,) = [x for x in err.splitlines() if "was lost" in x]
    assert "(killed by SIGKILL)" in line and "restarted it with seed" in line, line
    worker = int(line.split("A3C worker ")[1].split()[0])
    seed = int(line.split("with seed ")[1].split()[0])
    assert seed == restart_seed(0, worker, 1)
    (run,) = list(out.iterdir())
    restarts = (run / "restarts.csv").read_text().splitlines()
    assert restarts[0] == "frames,worker,restart,seed,cause" and len(restarts) == 2
    assert restarts[1].split(",")[1:4] == [str(worker), "1", str(seed)]
    rows = _episode_rows(out)
    for w in range(3):
        numbers = [int(r["episode"]) for r in rows if int(r["worker"]) == w]
        assert numbers == sorted(set(numbers)) and numbers[-1] >= 6, (w, numbers)  # continued
    state = load_checkpoint(run / "checkpoint.pt", expected_agent="ac")
    assert min(state["counters"]["episodes"]) >= 6
    assert _children(process.pid) == []


def test_a_worker_lost_beyond_its_restarts_stops_with_a_resumable_checkpoint(tmp_path: Path) -> None:
    code = (
        "import sys\n"
        "from deep_helpers import small_run\n"
        "from oi.agents.deep.config import agent_config\n"
        "from oi.errors import OIError\n"
        "from oi.runners.train import train\n"
        "run = small_run(mode='async', workers=2, total_frames=10**7, checkpoint_every=10**6)\n"
        "try:\n"
        f"    train(agent_config('ac'), run, {str(tmp_path)!r}, show_progress=False, max_restarts=0)\n"
        "except OIError as err:\n"
        "    print(err, file=sys.stderr); sys.exit(2)\n"
    )
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[1])}
    process = subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.PIPE, text=True, env=env)
    try:
        _wait_for(lambda: len(_children(process.pid)) == 1 and len(_children(_children(process.pid)[0])) == 2)
        _wait_for(lambda: len(_episode_rows(tmp_path)) >= 1)
        os.kill(_children(_children(process.pid)[0])[0], signal.SIGKILL)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 2, err[-3000:]
    (run,) = list(tmp_path.iterdir())
    (line,) = err.strip().splitlines()
    assert "was lost again (killed by SIGKILL) after 0 restart(s)" in line
    assert f"--resume {run}" in line
    state = load_checkpoint(run / "checkpoint.pt", expected_agent="ac")
    assert state["counters"]["frames"] > 0
    frames = state["counters"]["frames"]
    config = (run / "config.json").read_text().replace('"total_frames": 10000000',
                                                       f'"total_frames": {frames + 100}')
    (run / "config.json").write_text(config)
    _, counters = resume(run, show_progress=False)  # and it goes on from there
    assert counters["frames"] >= frames + 100


def test_the_shared_network_starts_from_the_agents_priors(tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """The A3C master network is built from the agent's config, so its option prior and initial
    termination hold at frame 0 (they used to be dropped: it was built from the agent's name)."""
    from oi.runners import async_

    built: list[dict[str, torch.Tensor]] = []
    real = async_.build_network

    def recording(agent, *args, **kwargs):  # type: ignore[no-untyped-def]
        net = real(agent, *args, **kwargs)
        built.append({k: v.clone() for k, v in net.state_dict().items()})
        return net

    monkeypatch.setattr(async_, "build_network", recording)
    prior = (2.0, 0.0, 0.0, 0.0)
    agent = agent_config("oi", initial_termination=0.1, option_prior=prior)
    run = small_run(mode="async", workers=1, total_frames=20, checkpoint_every=1000)
    train(agent, run, tmp_path, show_progress=False)
    master = built[0]
    beta0 = torch.sigmoid(master["termination.bias"])
    assert torch.allclose(beta0, torch.full_like(beta0, 0.1), atol=1e-6)
    assert torch.equal(master["meta_policy.bias"], torch.tensor(prior))


def test_a3c_workers_train_scored_heads_over_the_top_targets(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """The workers ask their options for features and pass them to the network (acting and
    re-evaluating); the run's checkpoint holds the scorers."""
    agent = agent_config("oi", heads="scored")
    run = small_run(mode="async", workers=2, total_frames=100, checkpoint_every=10, options="targets-4")
    folder, counters = train(agent, run, tmp_path, show_progress=False, tensorboard=False)
    assert counters["frames"] >= 100
    state = load_checkpoint(folder.checkpoint, expected_agent="oi")
    torch.manual_seed(0)
    fresh = OptionInterruptionNet(8, (80, 80), heads="scored", n_features=23).state_dict()
    assert set(state["model"]) == set(fresh)
    assert not torch.equal(state["model"]["meta_policy_scorer.option.weight"],
                           fresh["meta_policy_scorer.option.weight"])


def test_the_running_rate_counts_from_the_first_mark_to_the_last() -> None:
    from oi.runners.async_ import _running_fps

    assert _running_fps([(10.0, 100), (12.0, 500)]) == 200.0
    assert math.isnan(_running_fps([(10.0, 100)]))  # stopped before every worker had updated
    assert math.isnan(_running_fps([]))
    assert math.isnan(_running_fps([(10.0, 100), (10.0, 100)]))


def test_workers_stepping_several_environments_each_train_and_count_every_one(tmp_path: Path) -> None:
    import json

    run = small_run(mode="async", workers=4, envs_per_worker=2, total_frames=480, max_episode_steps=40,
                    checkpoint_every=10**6)
    folder, counters = train(agent_config("oi"), run, tmp_path, show_progress=False)
    assert counters["frames"] >= 480
    assert len(counters["restarts"]) == 2  # two processes
    assert len(counters["episodes"]) == 4 and min(counters["episodes"]) >= 1  # every environment's own
    assert {w for w, _, _ in episode_lengths(folder.path)} == {0, 1, 2, 3}
    record = json.loads((folder.path / "config.json").read_text())["optimizer"]
    assert record["learning_rate"] == agent_config("oi").learning_rate / 2  # two updating processes
