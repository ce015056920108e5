"""The deep commands: train, resume, eval, reproduce, bench, and their errors (exit code 2)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from oi.cli.main import main

SMALL = ["--map", "small", "--max-episode-steps", "60", "--no-progress", "--threads", "1"]


@pytest.fixture(autouse=True)
def _one_thread() -> object:
    before = torch.get_num_threads()
    yield
    torch.set_num_threads(before)


def only_run(out: Path) -> Path:
    (run,) = list(out.iterdir())
    return run


def test_train_resume_eval(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "runs"
    args = ["train", "exploration", "--agent", "ac", "--workers", "2", "--frames", "200"]
    assert main([*args, *SMALL, "--out", str(out), "--seed", "4"]) == 0
    run = only_run(out)
    assert run.name.startswith("exploration__ac__4__")
    config = json.loads((run / "config.json").read_text())
    assert config["seed"] == 4 and config["agent"]["agent"] == "ac"
    assert config["run"]["workers"] == 2
    assert "200 frames" in capsys.readouterr().out
    assert main(["train", "exploration", "--resume", str(run), "--no-progress"]) == 0
    assert main(["eval", str(run), "--episodes", "1", "--max-episode-steps", "40", "--json"]) == 0
    result = json.loads(capsys.readouterr().out.split("\n", 1)[1])
    assert result["agent"] == "ac" and result["frontier"]["summary"]["episodes"] == 1


def test_train_with_another_observation_records_it(tmp_path: Path) -> None:
    argv = ["train", "exploration", "--workers", "1", "--frames", "10", "--observation", "paper+trail"]
    assert main([*argv, *SMALL, "--out", str(tmp_path)]) == 0
    config = json.loads((only_run(tmp_path) / "config.json").read_text())
    assert config["run"]["env_kwargs"] == {"observation": "paper+trail"}


def test_reproduce_writes_the_figure(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["reproduce", "exploration", "--episodes", "1", "--workers", "2", "--seed", "1"]
    assert main([*args, *SMALL, "--out", str(tmp_path)]) == 0
    assert "largest gap AC - OI" in capsys.readouterr().out
    summary = json.loads((tmp_path / "fig6.json").read_text())
    assert summary["workers"] == 2 and summary["seed"] == 1
    assert (tmp_path / "fig6.png").is_file()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["train", "exploration", "--agent", "dqn"], "invalid choice: 'dqn'"),
        (["train", "exploration", "--workers", "0"], "expected a positive integer, got 0"),
        (["train", "exploration", "--mode", "hogwild"], "invalid choice: 'hogwild'"),
    ],
)
def test_bad_flags_exit_2(argv: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    assert message in capsys.readouterr().err


def test_library_errors_are_one_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cases = [
        (["train", "exploration", "--map", "no-such-map", "--out", str(tmp_path)], "no-such-map"),
        (["eval", str(tmp_path / "missing")], "does not exist"),
        (["train", "exploration", "--resume", str(tmp_path / "missing")], "does not exist"),
        (["train", "exploration", "--agent", "ac", "--option-mode", "one_step"], "--option-mode"),
        (["train", "exploration", "--device", "tpu"], "device must be"),
        (["train", "exploration", "--observation", "paper+sonar", "--out", str(tmp_path)],
         "unknown channel(s) ['sonar']"),
        (["train", "exploration", "--observation", "paper", "--env", "CartPole-v1"],
         "--observation is a setting of oi/Exploration-v0"),
        (["reproduce", "observations", "--observations", "paper,depth", "--out", str(tmp_path / "o")],
         "unknown channel(s) ['depth']"),
        # settings given with --resume used to be ignored silently (config.json rules)
        (
            ["train", "exploration", "--resume", str(tmp_path / "missing"), "--frames", "9"],
            "--frames would be ignored",
        ),
    ]
    for argv, message in cases:
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("oi: error:") and message in err and err.count("\n") == 1
    assert not list(tmp_path.iterdir())  # nothing was created for a bad map


def test_eval_of_another_agents_checkpoint(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for agent in ("oi", "ac"):
        out = tmp_path / agent
        argv = ["train", "exploration", "--agent", agent, "--workers", "1", "--frames", "10"]
        assert main([*argv, *SMALL, "--out", str(out)]) == 0
    oi_run, ac_run = only_run(tmp_path / "oi"), only_run(tmp_path / "ac")
    (oi_run / "checkpoint.pt").write_bytes((ac_run / "checkpoint.pt").read_bytes())
    capsys.readouterr()
    assert main(["eval", str(oi_run), "--no-frontier"]) == 2
    assert "holds agent 'ac'; expected 'oi'" in capsys.readouterr().err


def test_help_does_not_import_torch() -> None:
    code = "import sys; from oi.cli.main import build_parser; build_parser(); print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_killed_training_process_resumes_and_finishes(tmp_path: Path) -> None:
    import time

    out = tmp_path / "runs"
    argv = [sys.executable, "-m", "oi.cli.main", "train", "exploration", "--agent", "oi"]
    argv += ["--workers", "2", "--frames", "1500", "--checkpoint-every", "3", "--out", str(out)]
    process = subprocess.Popen([*argv, *SMALL], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while not list(out.glob("*/checkpoint.pt")) and time.monotonic() < deadline:
            time.sleep(0.05)
        process.kill()  # SIGKILL: no cleanup, like a crash
        process.wait(timeout=10)
    finally:
        if process.poll() is None:
            process.kill()
    run = only_run(out)
    state = torch.load(run / "checkpoint.pt", weights_only=True)
    assert 0 < state["counters"]["frames"] < 1500
    assert main(["train", "exploration", "--resume", str(run), "--no-progress"]) == 0
    final = torch.load(run / "checkpoint.pt", weights_only=True)
    assert final["counters"]["frames"] == 1500


def test_ctrl_c_stops_a3c_workers_quietly(tmp_path: Path) -> None:
    """Ctrl-C (SIGINT to the process group) ends the run with one line and no worker left."""
    import os
    import signal
    import time

    out = tmp_path / "runs"
    argv = [sys.executable, "-m", "oi.cli.main", "train", "exploration", "--mode", "async"]
    argv += ["--workers", "2", "--frames", "10000000", "--checkpoint-every", "2", "--out", str(out)]
    process = subprocess.Popen(
        [*argv, *SMALL],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, as a terminal's foreground job
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        deadline = time.monotonic() + 60
        while not list(out.glob("*/checkpoint.pt")) and time.monotonic() < deadline:
            time.sleep(0.05)
        # the main process, the supervisor that restarts lost workers, and the two workers
        assert len(_process_group(process.pid)) == 4
        os.killpg(process.pid, signal.SIGINT)
        _, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130, err[-2000:]
    assert err.splitlines() == ["oi: interrupted; results written so far are kept"], err[-2000:]
    time.sleep(0.5)
    assert _process_group(process.pid) == []


def _process_group(pgid: int) -> list[int]:
    """Live processes of a process group, from /proc (no zombies)."""
    members = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[0] != "Z" and int(fields[2]) == pgid:
            members.append(int(stat.parent.name))
    return members


def test_output_and_run_paths_that_are_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A file where a folder is expected is named as such, before any work (one line, exit 2)."""
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    cases = [
        (["train", "exploration", "--out", str(a_file)], "is an existing file; expected a folder"),
        (["reproduce", "exploration", "--out", str(a_file)], "is an existing file; expected a folder"),
        # a checkpoint file given instead of its run folder used to be reported "does not exist"
        (["eval", str(a_file)], "is a file; expected a run folder"),
        (["train", "exploration", "--resume", str(a_file)], "is a file; expected a run folder"),
    ]
    for argv, message in cases:
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("oi: error:") and message in err and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_reproduce_help_gives_the_default_size_and_the_paper_flag(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with pytest.raises(SystemExit) as info:
        main(["reproduce", "exploration", "--help"])
    assert info.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "Default size: the small built-in map, synchronous A2C over 16 environments" in text
    assert "50 episodes per worker" in text and "--paper" in text and "100 episodes per worker" in text


def test_run_on_a_map_file_can_be_evaluated_from_another_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """config.json used to keep a relative map path, so eval/resume elsewhere found no map."""
    work, elsewhere = tmp_path / "work", tmp_path / "elsewhere"
    work.mkdir()
    elsewhere.mkdir()
    monkeypatch.chdir(work)
    assert main(["generate-map", "--rooms", "2", "--seed", "1", "--out", "house.json"]) == 0
    argv = ["train", "exploration", "--agent", "ac", "--workers", "1", "--frames", "10"]
    assert main([*argv, *SMALL, "--map", "house.json", "--out", "runs"]) == 0
    run = only_run(work / "runs").resolve()
    assert json.loads((run / "config.json").read_text())["run"]["map_name"] == str(work / "house.json")
    monkeypatch.chdir(elsewhere)
    capsys.readouterr()
    assert main(["eval", str(run), "--episodes", "1", "--max-episode-steps", "5", "--no-frontier"]) == 0


@pytest.mark.parametrize("flag", ["--entropy-coef", "--lr", "--max-grad-norm", "--termination-coef"])
def test_infinite_settings_exit_2(flag: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``--entropy-coef inf`` used to create a run folder and die in a traceback."""
    with pytest.raises(SystemExit) as info:
        main(["train", "exploration", flag, "inf", "--out", str(tmp_path)])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "expected a finite" in err and err.count("\n") == 1
    assert not list(tmp_path.iterdir())


def test_a_run_with_scored_heads_over_the_top_targets_trains_resumes_and_deploys(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "runs"
    args = ["train", "exploration", "--workers", "2", "--frames", "100", "--options", "targets-4",
            "--heads", "scored", "--checkpoint-every", "5"]
    assert main([*args, *SMALL, "--out", str(out)]) == 0
    run = only_run(out)
    config = json.loads((run / "config.json").read_text())
    assert config["agent"]["heads"] == "scored" and config["run"]["options"] == "targets-4"
    config["run"]["total_frames"] = 160  # extend the run, as the guide says
    (run / "config.json").write_text(json.dumps(config))
    assert main(["train", "exploration", "--resume", str(run), "--no-progress"]) == 0
    assert "160 frames" in capsys.readouterr().out
    state = torch.load(run / "checkpoint.pt", weights_only=True)
    assert any(k.startswith("meta_policy_scorer.") for k in state["model"])
    assert main(["eval", str(run), "--episodes", "1", "--max-episode-steps", "30", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["summary"]["episodes"] == 1 and result["summary"]["mean_collisions"] == 0
    report = tmp_path / "explore.json"
    assert main(["explore", "--policy", "oi", "--run", str(run), "--map", "studio", "--episodes", "1",
                 "--max-steps", "30", "--out", str(report)]) == 0
    assert json.loads(report.read_text())["episodes"][0]["steps"] <= 30


def test_scored_heads_need_options_that_describe_themselves(capsys: pytest.CaptureFixture[str],
                                                            tmp_path: Path) -> None:
    args = ["train", "exploration", "--workers", "1", "--frames", "10", "--heads", "scored"]
    assert main([*args, *SMALL, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "'moves' do not describe themselves" in err and "Traceback" not in err
    assert not list(tmp_path.iterdir())  # refused before a run folder
    assert main([*args, "--agent", "ac", *SMALL, "--out", str(tmp_path)]) == 2
    assert "--heads is a setting of --agent oi" in capsys.readouterr().err
