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
    out = capsys.readouterr().out
    result = json.loads(out[out.index("\n{") + 1:])  # after the resumed run's lines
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
        (["train", "exploration", "--agent", "ac", "--options", "moves-one-step"], "--options is a setting"),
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
@pytest.mark.parametrize("mode", ["async", "sync"])
def test_lr_means_the_same_in_every_mode(mode: str, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    """``--mode async --lr X`` used to step every A3C worker with X (A2C's rate), which collapses
    A3C; now each worker steps with X / workers, as ``reproduce exploration`` always did."""
    from oi.runners.checkpoint import load_checkpoint

    argv = ["train", "exploration", "--agent", "ac", "--mode", mode, "--workers", "2", "--lr", "1e-3",
            "--frames", "40", "--validation-starts", "0", *SMALL, "--out", str(tmp_path)]
    assert main(argv) == 0
    run = only_run(tmp_path)
    per_update = 5e-4 if mode == "async" else 1e-3
    config = json.loads((run / "config.json").read_text())
    assert config["agent"]["learning_rate"] == 1e-3  # the user's rate, as given
    assert config["optimizer"]["learning_rate"] == pytest.approx(per_update)
    group = load_checkpoint(run)["optimizer"]["param_groups"][0]
    assert group["lr"] == pytest.approx(per_update)  # what the workers stepped with
    beta1 = 0.9 ** 0.5 if mode == "async" else 0.9
    assert group["betas"][0] == pytest.approx(beta1)
    assert config["optimizer"]["adam_beta1"] == pytest.approx(beta1)
    expected = "learning rate 0.001 per A2C update, 0.0005 per A3C worker" if mode == "async" \
        else "learning rate 0.001)"
    assert expected in capsys.readouterr().out


def test_paper_takes_the_papers_size_and_refuses_a_conflicting_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """``--paper`` used to override ``--workers`` and ``--mode`` silently."""
    import oi.experiments.paper.fig6 as fig6
    from oi.agents.deep.config import RunConfig, effective_optimizer

    seen = []

    def fake(config: object, out: object, show_progress: bool = True) -> dict:
        seen.append(config)
        return {"largest_gap": {"steps": 1.0, "episode": 1}}

    monkeypatch.setattr(fig6, "reproduce_fig6", fake)
    for extra in ([], ["--workers", "16", "--mode", "async"]):
        assert main(["reproduce", "exploration", "--paper", *extra, "--out", str(tmp_path)]) == 0
    for config in seen:
        assert (config.mode, config.workers, config.episodes) == ("async", 16, 100)
        run = RunConfig(mode="async", workers=16)
        assert effective_optimizer(fig6.fig6_agent("oi", config), run).learning_rate == pytest.approx(2e-5)
    assert main(["reproduce", "exploration", "--paper", "--episodes", "50", "--out", str(tmp_path)]) == 0
    assert seen[-1].episodes == 50  # --episodes 50 given: kept (it used to read as not given)
    assert main(["reproduce", "exploration", "--out", str(tmp_path)]) == 0
    last = seen[-1]
    assert (last.mode, last.workers, last.episodes, last.learning_rate) == ("sync", 16, 50, None)
    capsys.readouterr()
    for extra, needle in ((["--workers", "4"], "--workers 4 contradicts it"),
                          (["--mode", "sync"], "--mode sync contradicts it")):
        assert main(["reproduce", "exploration", "--paper", *extra, "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("oi: error: --paper runs the paper's") and needle in err
        assert err.count("\n") == 1


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """Two tiny runs in one folder, as two `oi train exploration` of the README leave them."""
    out = tmp_path_factory.mktemp("two")
    for seed in ("0", "1"):
        argv = ["train", "exploration", "--workers", "1", "--frames", "10", "--seed", seed,
                "--validation-starts", "2", *SMALL, "--out", str(out)]
        assert main(argv) == 0
    return sorted(out.iterdir())


def test_train_records_its_deployment_and_eval_follows_it(
    two_runs: list[Path], capsys: pytest.CaptureFixture[str]
) -> None:
    run = two_runs[0]
    doc = json.loads((run / "deployment.json").read_text())
    assert doc["validation"]["greedy"]["starts"] == 2
    for policy in ("sampled", "greedy"):
        (run / "deployment.json").write_text(json.dumps({**doc, "policy": policy}))
        capsys.readouterr()
        assert main(["eval", str(run), "--episodes", "1", "--no-frontier"]) == 0
        lines = capsys.readouterr().out.splitlines()
        label = "greedy (loop_free)" if policy == "greedy" else "sampled"
        assert lines[0].startswith(f"deploying the {label} policy: of 2 validation starts")
        assert lines[1].startswith(f"oi ({policy})")
        assert json.loads((run / "eval.json").read_text())["deployment"]["policy"] == policy
    for flag, policy in (("--sample", "sampled"), ("--greedy", "greedy")):
        assert main(["eval", str(run), "--episodes", "1", "--no-frontier", flag]) == 0
        lines = capsys.readouterr().out.splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"oi ({policy})")  # as asked: no line
    (run / "deployment.json").unlink()  # eval chooses (once) where train did not
    assert main(["eval", str(run), "--episodes", "1", "--no-frontier"]) == 0
    captured = capsys.readouterr()
    assert "had no deployment.json for its checkpoint; chose on 10 validation starts" in captured.err
    assert captured.out.startswith("deploying the ")
    assert json.loads((run / "deployment.json").read_text())["validation"]["greedy"]["starts"] == 10


def test_eval_refuses_two_deployments_at_once(two_runs: list[Path],
                                              capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["eval", str(two_runs[0]), "--sample", "--greedy-termination", "never"])
    assert info.value.code == 2 and "not allowed with argument" in capsys.readouterr().err


def test_eval_of_several_runs_gives_one_table_each_and_a_combined_line(
    two_runs: list[Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``oi eval runs/exploration__oi__0__*`` after two runs used to fail on the second folder."""
    paths = [str(p) for p in two_runs]
    capsys.readouterr()
    assert main(["eval", *paths, "--episodes", "2", "--max-episode-steps", "20", "--sample"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [lines[0], lines[3]] == paths
    assert lines[1].startswith("oi (sampled)") and lines[2].startswith("frontier (gain/distance)")
    assert lines[-2].startswith("2 runs (oi sampled)") and " 4 episodes " in lines[-2]
    assert lines[-1].startswith("2 runs, frontier") and " 4 episodes " in lines[-1]
    assert main(["eval", *paths, "--episodes", "2", "--max-episode-steps", "20", "--sample",
                 "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert [r["run"] for r in result["runs"]] == paths
    pooled = [e["steps"] for r in result["runs"] for e in r["episodes"]]
    assert result["combined"]["summary"]["mean_steps"] == pytest.approx(sum(pooled) / 4)
    # every folder is checked before any work
    assert main(["eval", paths[0], str(tmp_path / "missing"), "--sample"]) == 2
    assert "does not exist" in capsys.readouterr().err
