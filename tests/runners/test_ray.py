"""The Ray backend on a real local cluster: a head and two nodes on the loopback address, started
once for this module (6 to 11 s). Tabular runs and sweeps give the local backend's results; A3C
survives a killed worker and a killed driver; Ray binds loopback only; a wrong address fails fast."""

from __future__ import annotations

import json
import logging
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"  # read by Ray when it is imported
os.environ["RAY_worker_niceness"] = "0"  # noqa: SIM112 (Ray's name) nice 15 starves them here

import numpy as np
import pytest
import ray
from ray.cluster_utils import Cluster
from ray.util import placement_group_table

import ray_helpers
from deep_helpers import UNUSUAL_AGENT, check_run, small_run, unusual_run
from oi.agents.deep.config import agent_config
from oi.cli.main import main
from oi.runners.async_ import restart_seeds
from oi.runners.checkpoint import load_checkpoint
from oi.runners.ray_cluster import LOOPBACK, Backend
from oi.runners.ray_tune import run_grid
from oi.runners.train import train

TESTS = Path(__file__).resolve().parents[1]
# The command lines run this tree's code (tests/ for the user modules), not the installed one.
ENV = {**os.environ, "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0",
       "PYTHONPATH": os.pathsep.join([str(TESTS), str(TESTS.parent / "src")])}


def documented_recipe() -> str:
    """The one-machine cluster of docs/ray.md, up to where it waits for Enter."""
    text = (TESTS.parent / "docs" / "ray.md").read_text()
    block = text.split("<!-- local-cluster -->", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    return block.split("input(", 1)[0]


@pytest.fixture(scope="module")
def cluster() -> Iterator[Cluster]:
    """A head and two worker nodes, one CPU each (the machine has two cores), every one on
    127.0.0.1, started by the recipe of docs/ray.md; this process is a driver connected to it."""
    scope: dict[str, Any] = {}
    exec(documented_recipe(), scope)  # the recipe users follow, so it is tested with this Ray
    local = scope["cluster"]
    assert isinstance(local, Cluster) and len(local.list_all_nodes()) == 3
    ray.init(address=local.address, _node_ip_address=LOOPBACK, logging_level=logging.WARNING)
    try:
        yield local
    finally:
        ray.shutdown()
        local.shutdown()


def _oi(*args: str, timeout: float = 180) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "oi.cli.main", *args], capture_output=True,
                          text=True, env=ENV, timeout=timeout)


def _wait_for(predicate: Any, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.05)


def test_the_cluster_listens_on_loopback_only(cluster: Cluster) -> None:
    assert len([n for n in ray.nodes() if n["Alive"]]) == 3
    addresses = ray_helpers.listening_addresses(ray_helpers.descendants(os.getpid()))
    assert addresses and all(a.startswith("127.0.0.1:") for a in addresses), addresses


def test_a_ray_instance_started_for_a_command_listens_on_loopback_only(tmp_path: Path) -> None:
    code = ("import os, json, ray_helpers\n"
            "from oi.runners.ray_cluster import Backend, ray_session\n"
            "with ray_session(Backend('ray')) as ray:\n"
            "    assert ray.get(ray.remote(lambda: 1).remote()) == 1\n"
            "    print(json.dumps(ray_helpers.listening_addresses(ray_helpers.descendants(os.getpid()))))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=ENV,
                          timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    addresses = json.loads(done.stdout.strip().splitlines()[-1])
    assert addresses and all(a.startswith("127.0.0.1:") for a in addresses), addresses


def test_an_unreachable_address_fails_in_one_line_within_10_s(tmp_path: Path) -> None:
    with socket.socket() as probe:  # a port where nothing listens
        probe.bind((LOOPBACK, 0))
        port = probe.getsockname()[1]
    for args, env in ((["--address", f"{LOOPBACK}:{port}"], {}),
                      ([], {"RAY_ADDRESS": f"{LOOPBACK}:{port}"})):
        start = time.monotonic()
        done = subprocess.run(
            [sys.executable, "-m", "oi.cli.main", "reproduce", "fourrooms", "--backend", "ray", *args,
             "--runs", "1", "--episodes", "5", "--out", str(tmp_path / "out")],
            capture_output=True, text=True, env={**ENV, **env}, timeout=60)
        assert time.monotonic() - start < 10
        assert done.returncode == 2, done.stderr
        (line,) = done.stderr.strip().splitlines()
        assert line.startswith("oi: error: no Ray cluster answers at --address") and str(port) in line
        assert "ray start --head" in line
    assert not (tmp_path / "out").exists()


def test_table1_on_ray_is_byte_for_byte_the_local_one(cluster: Cluster, tmp_path: Path) -> None:
    args = ["reproduce", "fourrooms", "--runs", "3", "--episodes", "60", "--methods", "ac,oi",
            "--quiet", "--seed", "5"]
    assert main([*args, "--out", str(tmp_path / "local"), "--jobs", "1"]) == 0
    assert main([*args, "--out", str(tmp_path / "ray"), "--backend", "ray",
                 "--address", cluster.address]) == 0
    for name in ("table1.json", "curves.csv", "table1.txt"):
        assert (tmp_path / "local" / name).read_bytes() == (tmp_path / "ray" / name).read_bytes(), name


def test_train_fourrooms_on_ray_gives_the_local_agent(cluster: Cluster, tmp_path: Path) -> None:
    from oi.agents.tabular import load_agent

    args = ["train", "fourrooms", "--method", "oi", "--episodes", "30", "--seed", "2"]
    assert main([*args, "--save", str(tmp_path / "local.npz")]) == 0
    assert main([*args, "--save", str(tmp_path / "ray.npz"), "--backend", "ray",
                 "--address", cluster.address]) == 0
    with np.load(tmp_path / "local.npz") as a, np.load(tmp_path / "ray.npz") as b:
        assert sorted(a.files) == sorted(b.files)
        for name in a.files:
            assert np.array_equal(a[name], b[name]), name
    assert load_agent(tmp_path / "ray.npz").method == "oi"


def test_a_2x2_sweep_on_tune_gives_the_local_table(cluster: Cluster, tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    args = ["sweep", "fourrooms", "--method", "noint", "--grid", "lr_meta=0.5,5", "--grid",
            "lr_critic=0.1,0.5", "--runs", "3", "--episodes", "40"]
    assert main([*args, "--out", str(tmp_path / "local.json"), "--jobs", "1"]) == 0
    local_text = capsys.readouterr().out
    assert main([*args, "--out", str(tmp_path / "ray.json"), "--backend", "ray", "--address",
                 cluster.address, "--tune-dir", str(tmp_path / "tune")]) == 0
    assert capsys.readouterr().out == local_text
    local = json.loads((tmp_path / "local.json").read_text())
    tuned = json.loads((tmp_path / "ray.json").read_text())
    assert tuned == local and len(local["rows"]) == 4
    best = local["best"]
    assert best == local["rows"][0]
    assert all(best["mean_length"] <= r["mean_length"] for r in local["rows"])
    for row in local["rows"]:
        assert row["ci95_low"] <= row["mean_length"] <= row["ci95_high"] and row["seeds"] == 3
    assert "best: {" in local_text
    trials = sorted(p.name for p in (tmp_path / "tune").glob("*/point_*"))
    assert trials == [f"point_{i:05d}" for i in range(4)]  # one Tune trial per grid point
    again = _oi(*args, "--backend", "ray", "--address", cluster.address, "--tune-dir", str(tmp_path / "tune"))
    assert again.returncode == 0 and again.stdout == local_text  # a finished sweep is read back
    assert "had finished: reading its 4 results back" in again.stderr


@pytest.mark.slow  # 21 s; a sweep's trials finishing on Tune is in the default suite (the 2x2 sweep)
def test_an_interrupted_sweep_resumes_where_it_stopped(cluster: Cluster, tmp_path: Path) -> None:
    """Ctrl-C stops Tune with two of four trials done; started again, only the others run."""
    release = tmp_path / "release"
    points = [{"x": x, "hold": 2, "marks": str(tmp_path), "release": str(release)} for x in range(4)]
    code = ("import json, sys, ray_helpers\n"
            "ray_helpers.run_grid_driver(sys.argv[1], json.loads(sys.argv[2]), sys.argv[3], 'held')\n")
    argv = [sys.executable, "-c", code, cluster.address, json.dumps(points), str(tmp_path / "tune")]
    process = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=ENV)
    try:
        _wait_for(lambda: (tmp_path / "x2-1").exists())  # trials 0 and 1 done, 2 held
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=90)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 2, err[-3000:]
    assert "the sweep stopped with 2 of 4 trials done; start it again to resume" in err
    release.write_text("")
    ray.cloudpickle.register_pickle_by_value(ray_helpers)
    resumed: list[int] = []
    results = run_grid(ray_helpers.held_until_released, points, storage=tmp_path / "tune", name="held",
                       max_concurrent_trials=1, on_resume=lambda _, done, n: resumed.append(done))
    assert resumed == [2]
    assert [r["per_seed"] for r in results] == [[0.0], [1.0], [2.0], [3.0]]
    # finished trials were not run again; the interrupted one was
    assert sorted(p.name for p in tmp_path.glob("x*")) == ["x0-1", "x1-1", "x2-1", "x2-2", "x3-1"]


def test_a_trial_whose_process_dies_is_rerun(cluster: Cluster, tmp_path: Path) -> None:
    ray.cloudpickle.register_pickle_by_value(ray_helpers)
    points = [{"x": x, "fail": 1, "marks": str(tmp_path)} for x in range(3)]
    results = run_grid(ray_helpers.kill_once_then_score, points, storage=tmp_path / "tune",
                       name="dies-once", max_failures=1)
    assert [r["per_seed"] for r in results] == [[0.0], [1.0], [2.0]]
    assert sorted(p.name for p in tmp_path.glob("x*")) == ["x0-1", "x1-1", "x1-2", "x2-1"]


def _workers(run: Path) -> list[dict[str, Any]]:
    try:
        return list(json.loads((run / "workers.json").read_text())["workers"])
    except (OSError, ValueError, KeyError):
        return []


def _episodes(run: Path) -> list[dict[str, float]]:
    from oi.runners.metrics import read_episodes

    return read_episodes(run / "episodes.csv") if (run / "episodes.csv").is_file() else []


@pytest.mark.slow  # 29 s; the local A3C's killed-worker test is in the default suite
def test_ray_a3c_survives_a_killed_worker(cluster: Cluster, tmp_path: Path) -> None:
    """Four A3C workers on three 1-CPU nodes (an equal share of the CPUs, 0.74 each, fits once
    per node: the fourth was never placed); a killed one is restarted; only oi's lines reach the
    user's stdout (not Ray's multi-line "A worker died ...")."""
    out = tmp_path / "runs"
    argv = [sys.executable, "-m", "oi.cli.main", "train", "exploration", "--backend", "ray",
            "--address", cluster.address, "--mode", "async", "--agent", "ac", "--workers", "4",
            "--episodes-per-worker", "4", "--map", "small", "--max-episode-steps", "30",
            "--validation-starts", "0", "--no-progress", "--out", str(out)]
    process = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    try:
        _wait_for(lambda: len(list(out.glob("*/workers.json"))) == 1)
        (run,) = list(out.iterdir())
        _wait_for(lambda: len(_episodes(run)) >= 3)
        before = _workers(run)
        os.kill(before[1]["pid"], signal.SIGKILL)
        stdout, err = process.communicate(timeout=180)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, err[-3000:]
    lines = stdout.strip().splitlines()
    assert len(lines) == 2 and lines[0].startswith("preparing ac") and lines[1].startswith("run "), stdout
    assert json.loads((run / "workers.json").read_text())["cpus_per_actor"] == 0.49
    (line,) = [x for x in err.splitlines() if "was lost" in x]
    seed = restart_seeds(0, 1, 1, 1)[0]
    assert line.startswith("oi: Ray worker 1 was lost") and f"with seed {seed} (restart 1 of" in line
    after = _workers(run)
    assert after[1]["restarts"] == 1 and after[1]["seeds"] == [seed] and after[1]["pid"] != before[1]["pid"]
    assert [w["restarts"] for w in after] == [0, 1, 0, 0]
    restarts = (run / "restarts.csv").read_text().splitlines()
    assert len(restarts) == 2 and restarts[1].split(",")[1:4] == ["1", "1", str(seed)]
    rows = _episodes(run)
    for w in range(4):
        numbers = [int(r["episode"]) for r in rows if int(r["worker"]) == w]
        assert numbers == sorted(set(numbers)) and numbers[-1] >= 4, (w, numbers)
    assert min(load_checkpoint(run, expected_agent="ac")["counters"]["episodes"]) >= 4


def test_a_killed_ray_driver_resumes_from_its_checkpoint(cluster: Cluster, tmp_path: Path) -> None:
    out = tmp_path / "runs"
    argv = [sys.executable, "-m", "oi.cli.main", "train", "exploration", "--backend", "ray",
            "--address", cluster.address, "--mode", "async", "--agent", "oi", "--workers", "2",
            "--frames", "800", "--checkpoint-every", "10", "--map", "small", "--max-episode-steps",
            "40", "--no-progress", "--out", str(out)]
    process = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=ENV)
    try:
        _wait_for(lambda: len(list(out.glob("*/checkpoint.pt"))) == 1)
        (run,) = list(out.iterdir())
        pids = [w["pid"] for w in _workers(run)]
        process.kill()  # SIGKILL: no cleanup, like a crash
        process.wait(timeout=10)
    finally:
        if process.poll() is None:
            process.kill()
    frames = load_checkpoint(run)["counters"]["frames"]
    assert 0 < frames < 800
    # Ray ends the dead driver's workers itself.
    _wait_for(lambda: not any(Path(f"/proc/{pid}").exists() for pid in pids), timeout=60)
    assert main(["train", "exploration", "--resume", str(run), "--backend", "ray", "--address",
                 cluster.address, "--no-progress"]) == 0
    state = load_checkpoint(run, expected_agent="oi")
    final = state["counters"]
    assert 800 <= final["frames"] < 800 + 2 * 5
    # A3C on Ray steps per worker, as here: the default rate 2.5e-4 over the 2 workers
    assert state["optimizer"]["param_groups"][0]["lr"] == pytest.approx(2.5e-4 / 2)
    assert all(int(r["frames"]) <= final["frames"] for r in _episodes(run))


def test_ray_a2c_averages_the_workers_gradients(cluster: Cluster, tmp_path: Path) -> None:
    run = small_run(mode="sync", workers=4, total_frames=400, log_every=1, max_episode_steps=40)
    folder, counters = train(agent_config("oi"), run, tmp_path, show_progress=False, tensorboard=False,
                             backend=Backend("ray", cluster.address), actors=2)
    assert counters["frames"] == 400 and counters["updates"] == 400 // (4 * 5)
    assert counters["actors"] == 2
    placement = json.loads((folder.path / "workers.json").read_text())
    assert placement["mode"].startswith("A2C") and [w["environments"] for w in placement["workers"]] \
        == [[0, 1], [2, 3]]
    assert {int(r["worker"]) for r in _episodes(folder.path)} == {0, 1, 2, 3}
    state = load_checkpoint(folder.checkpoint, expected_agent="oi")
    assert state["counters"]["updates"] == 20


def test_ray_trains_with_every_setting_as_the_local_runners_do(cluster: Cluster, tmp_path: Path) -> None:
    # tests/runners/test_settings_agree.py checks the local sync and async runners the same way.
    agent = agent_config("oi", **UNUSUAL_AGENT)
    seen = {}
    for mode in ("sync", "async"):
        run = unusual_run(mode)
        folder, _ = train(agent, run, tmp_path / mode, show_progress=False, tensorboard=False,
                          backend=Backend("ray", cluster.address), actors=2)
        seen[mode] = check_run(folder.path, agent, run)
    assert seen["sync"]["scalar_names"] == seen["async"]["scalar_names"]
    assert seen["async"]["optimizer"][0]["lr"] == pytest.approx(UNUSUAL_AGENT["learning_rate"] / 2)


def test_ray_a3c_trains_scored_heads(cluster: Cluster, tmp_path: Path) -> None:
    run = small_run(mode="async", workers=2, total_frames=100, max_episode_steps=40, options="targets-4")
    folder, counters = train(agent_config("oi", heads="scored"), run, tmp_path, show_progress=False,
                             tensorboard=False, backend=Backend("ray", cluster.address))
    assert counters["frames"] >= 100
    state = load_checkpoint(folder.checkpoint, expected_agent="oi")
    assert "termination_scorer.option.weight" in state["model"]


def test_rollout_workers_that_cannot_be_placed_are_refused_in_one_line(
        cluster: Cluster, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import oi.runners.ray_train as ray_train
    from oi.errors import ConfigError

    nodes = r"cannot be placed on this cluster's live nodes \(CPUs \[1\.0, 1\.0, 1\.0\]\)"
    with pytest.raises(ConfigError, match=nodes):
        ray_train.actor_cpus([1.0, 1.0, 1.0], 400)
    start = time.monotonic()  # what no node can hold is refused after the timeout, not waited for
    with pytest.raises(ConfigError, match=r"Ray could not place the 2 rollout workers \(2 CPU each\)"):
        ray_train.reserve_workers(ray, 2, 2.0, timeout=1.0)
    assert time.monotonic() - start < 30
    monkeypatch.setattr(ray_train, "actor_cpus", lambda cpus, actors: 2.0)  # more than any node has
    monkeypatch.setattr(ray_train, "PLACEMENT_TIMEOUT_S", 1.0)
    with pytest.raises(ConfigError) as info:  # and a run asking for it stops, in one line
        train(agent_config("ac"), small_run(mode="async", workers=2, total_frames=50), tmp_path,
              show_progress=False, tensorboard=False, backend=Backend("ray", cluster.address))
    assert str(info.value).startswith("Ray could not place the 2 rollout workers (2 CPU each) within 1 s")
    assert "\n" not in str(info.value)
    assert all(g["state"] == "REMOVED" for g in placement_group_table().values())  # nothing held


def test_schedule_on_ray_is_byte_for_byte_the_local_one(cluster: Cluster, tmp_path: Path) -> None:
    args = ["reproduce", "schedule", "--runs", "2", "--episodes", "20", "--after", "4", "--ramp", "4"]
    assert main([*args, "--out", str(tmp_path / "local")]) == 0
    assert main([*args, "--out", str(tmp_path / "ray"), "--backend", "ray",
                 "--address", cluster.address]) == 0
    local, remote = (tmp_path / "local" / "schedule.json"), (tmp_path / "ray" / "schedule.json")
    assert local.read_bytes() == remote.read_bytes()
    assert json.loads((tmp_path / "ray" / "complete.json").read_text())["arguments"]["backend"] == "ray"


@pytest.mark.slow  # 20 s; Ctrl-C of local A3C workers is in the default suite
def test_ctrl_c_of_a_sweep_with_trials_pending_is_one_line(cluster: Cluster, tmp_path: Path) -> None:
    """Ctrl-C while three trials run (one per CPU) and two wait for a CPU: a waiting trial has no
    result and no config (Tune's ``KeyError: 'index'`` before); the sweep says how far it got."""
    points = [{"x": x, "hold": x, "marks": str(tmp_path), "release": str(tmp_path / "never")}
              for x in range(5)]
    code = ("import json, sys, ray_helpers\n"
            "ray_helpers.run_grid_driver(sys.argv[1], json.loads(sys.argv[2]), sys.argv[3], 'pending', 0)\n")
    argv = [sys.executable, "-c", code, cluster.address, json.dumps(points), str(tmp_path / "tune")]
    process = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=ENV)
    try:
        _wait_for(lambda: len(list(tmp_path.glob("x*-1"))) >= 3)  # every CPU holds a trial
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=90)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 2, err[-3000:]
    assert "Traceback" not in err and "KeyError" not in err
    assert "the sweep stopped with 0 of 5 trials done; start it again to resume" in err
