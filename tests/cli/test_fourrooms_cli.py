"""The Four-Rooms commands, end to end, and their errors (one line, exit code 2)."""

import argparse
import contextlib
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from oi.cli.main import main


def _oi(*args):
    return subprocess.run([sys.executable, "-m", "oi.cli.main", *args], capture_output=True,
                          text=True, timeout=300)


def test_reproduce_fourrooms_small(tmp_path, capsys):
    code = main(["reproduce", "fourrooms", "--runs", "4", "--episodes", "30", "--seed", "1",
                 "--jobs", "1", "--out", str(tmp_path), "--quiet"])
    assert code == 0
    out = capsys.readouterr().out
    assert "Option-Interruption" in out and "362.22" in out
    table = json.loads((tmp_path / "table1.json").read_text())
    assert table["runs"] == 4 and table["episodes"] == 30


def test_reproduce_blocked_small(tmp_path, capsys):
    code = main(["reproduce", "blocked", "--runs", "3", "--episodes", "30", "--jobs", "1",
                 "--out", str(tmp_path), "--quiet"])
    assert code == 0
    doc = json.loads((tmp_path / "fig4.json").read_text())
    assert set(doc["methods"]) == {"oi", "noint"}
    assert (tmp_path / "fig4.png").stat().st_size > 0


def test_bench_json(capsys):
    assert main(["bench", "fourrooms", "--json", "--episodes", "20", "--repeats", "1"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report["methods"]) == {"ac", "oc", "oi", "noint"}
    assert all(row["fast_steps_per_s"] > 0 for row in report["methods"].values())


def test_train_then_play(tmp_path, capsys):
    path = tmp_path / "agent.npz"
    assert main(["train", "fourrooms", "--episodes", "200", "--save", str(path)]) == 0
    assert main(["play", "fourrooms", "--agent", str(path), "--episodes", "20"]) == 0
    out = capsys.readouterr().out
    assert "reached the goal in 20" in out  # the greedy policy solves every episode


def test_output_paths_are_checked_before_any_work(tmp_path):
    a_file = tmp_path / "afile.txt"
    a_file.write_text("x")
    cases = [
        (("reproduce", "fourrooms", "--out", str(a_file)), "is an existing file"),
        (("reproduce", "blocked", "--out", ""), "empty string"),
        (("train", "fourrooms", "--save", str(tmp_path)), "is a folder"),
        (("train", "fourrooms", "--save", str(a_file / "x.npz")), "which is a file"),
        (("sweep", "fourrooms", "--grid", "lr_meta=1", "--out", str(tmp_path)), "is a folder"),
        (("play", "fourrooms", "--agent", str(a_file)), "is not a saved oi agent"),
    ]
    for args, needle in cases:
        result = _oi(*args)
        assert result.returncode == 2 and needle in result.stderr, (args, result.stderr)
        assert len(result.stderr.strip().splitlines()) == 1


def test_sweep(tmp_path, capsys):
    out = tmp_path / "sweep.json"
    assert main(["sweep", "fourrooms", "--method", "noint", "--grid", "lr_meta=0.5,5",
                 "--runs", "2", "--episodes", "20", "--jobs", "1", "--out", str(out)]) == 0
    assert len(json.loads(out.read_text())["rows"]) == 2


@pytest.mark.parametrize(("args", "needle"), [
    (["reproduce", "fourrooms", "--runs", "0"], "expected a positive integer, got 0"),
    (["reproduce", "fourrooms", "--set", "oi.lr_meta=-1", "--runs", "1"], "lr_meta"),
    (["reproduce", "fourrooms", "--methods", "oi,dqn", "--runs", "1"], "'dqn'"),
    (["reproduce", "fourrooms", "--slip", "wobble", "--runs", "1"], "'wobble'"),
    (["reproduce", "fourrooms", "--set", "oi.nonsense=1", "--runs", "1"], "'nonsense'"),
    (["train", "fourrooms", "--env", "oi/Mars-v0"], "'oi/Mars-v0'"),
    (["reproduce", "nowhere"], "invalid choice: 'nowhere'"),
    (["reproduce", "fourrooms", "--methods", ",", "--runs", "1"], "got none"),
    (["reproduce", "fourrooms", "--set", "noint.interruption=true", "--runs", "1"],
     "fixed by the method"),
    (["reproduce", "fourrooms", "--seed", "abc"], "got 'abc'"),
    (["train", "fourrooms", "--seed", "-5"], "got -5"),
    (["sweep", "fourrooms", "--grid", "lr_meta=x"], "lr_meta must be a number, got 'x'"),
])
def test_bad_values_get_one_line_and_exit_2(args, needle, tmp_path):
    result = _oi(*args, "--out", str(tmp_path)) if args[0] == "reproduce" and len(args) > 2 \
        else _oi(*args)
    assert result.returncode == 2, result.stderr
    assert needle in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr


def test_missing_agent_file(tmp_path):
    result = _oi("play", "fourrooms", "--agent", str(tmp_path / "none.npz"))
    assert result.returncode == 2 and "no saved agent" in result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.parametrize(("args", "needle"), [
    (["reproduce", "fourrooms", "--runs", "9000000000000000000"], "--runs 9000000000000000000"),
    (["reproduce", "fourrooms", "--episodes", "10000000000000"], "--episodes 10000000000000"),
    (["reproduce", "blocked", "--runs", "200000"], "the limit is 2.0 GiB"),
    (["reproduce", "fourrooms", "--max-steps", "10000000"], "--max-steps 10,000,000"),
    (["reproduce", "fourrooms", "--methods", "oi,oi"], "names oi more than once"),
    (["sweep", "fourrooms", "--grid", "lr_meta=" + ",".join(map(str, range(1, 101))),
      "--grid", "lr_critic=" + ",".join(f"0.{i}" for i in range(1, 10)), "--runs", "2000"],
     "x 900 settings"),
    (["sweep", "fourrooms", "--grid", "lr_meta=1", "--grid", "lr_meta=2"], "twice"),
    (["sweep", "fourrooms", "--grid", "lr_meta=1,-1", "--runs", "1"], "lr_meta"),
    (["train", "fourrooms", "--episodes", "100000000"], "--episodes 100,000,000"),
    (["play", "fourrooms", "--agent", "x.npz", "--episodes", "100000000"], "limit of 10,000,000"),
    (["bench", "fourrooms", "--episodes", "10000000000000"], "--episodes 10000000000000"),
])
def test_requests_that_cannot_fit_are_refused_before_any_work(args, needle, tmp_path, capsys,
                                                              monkeypatch):
    import oi.experiments.runs

    def no_work(*_args, **_kwargs):
        raise AssertionError("work started")

    monkeypatch.setattr(oi.experiments.runs, "train_fast", no_work)
    monkeypatch.chdir(tmp_path)
    extra = ["--out", str(tmp_path / "out"), "--quiet"] if args[0] == "reproduce" else []
    assert main([*args, *extra]) == 2
    err = capsys.readouterr().err
    assert needle in err and ("limit" in err or "once" in err or "twice" in err
                              or "lr_meta" in err), err
    assert len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "out").exists()


def test_jobs_beyond_the_tasks_are_capped_with_a_note(tmp_path, capsys):
    code = main(["reproduce", "fourrooms", "--methods", "oi", "--runs", "1", "--episodes", "5",
                 "--jobs", "100000", "--out", str(tmp_path), "--quiet"])
    assert code == 0
    err = capsys.readouterr().err
    assert "note: --jobs 100000 capped at 1" in err and "1 jobs" in err


def _children(pid):
    """Pids whose parent is ``pid``, read from /proc."""
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as handle:
                    fields = handle.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry))
    return found


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as handle:
            return handle.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_workers_die_quietly_when_the_parent_is_killed(tmp_path):
    # Untrained AC (learning rates 0) walks at random: ~0.2 s per run of 1000 episodes, so each
    # worker's chunk of 25 runs still has seconds of work left when the parent is killed.
    proc = subprocess.Popen(
        [sys.executable, "-m", "oi.cli.main", "reproduce", "fourrooms", "--methods", "ac",
         "--set", "ac.lr_policy=0", "--set", "ac.lr_critic=0", "--runs", "200",
         "--episodes", "1000", "--jobs", "2", "--quiet", "--out", str(tmp_path)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        workers = []
        while len(workers) < 2 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.1)
            workers = _children(proc.pid)
        assert len(workers) >= 2, "the pool did not start"
        time.sleep(0.5)  # the workers are inside their runs
        proc.send_signal(signal.SIGKILL)
        _, err = proc.communicate(timeout=30)  # returns when every writer of stderr is gone
        deadline = time.monotonic() + 5
        while any(_alive(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not [w for w in workers if _alive(w)], "a worker survived its parent"
        lines = [line for line in err.splitlines() if line.strip()]
        assert all(line.startswith("Four-Rooms, 200 runs") for line in lines), err
    finally:
        if proc.poll() is None:
            proc.kill()
        for w in _children(proc.pid):
            with contextlib.suppress(ProcessLookupError):
                os.kill(w, signal.SIGKILL)


_STALL_THIRD_WRITE = """
import os, sys, time
flag, calls, real = sys.argv[1], [], os.fsync
def stall(fd):  # the third result file (curves.csv) stalls mid-write, its temporary on disk
    calls.append(fd)
    if len(calls) == 3:
        open(flag, "w").close()
        time.sleep(120)
    real(fd)
os.fsync = stall
from oi.cli.main import main
sys.exit(main(sys.argv[2:]))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_kill_mid_write_leaves_an_incomplete_folder_and_a_rerun_a_complete_one(tmp_path):
    from oi.utils.atomic import TEMPORARY

    out, flag = tmp_path / "out", tmp_path / "stalled"
    args = ["reproduce", "fourrooms", "--methods", "oi", "--runs", "1", "--episodes", "5", "--jobs", "1",
            "--quiet", "--out", str(out)]
    proc = subprocess.Popen([sys.executable, "-c", _STALL_THIRD_WRITE, str(flag), *args],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not flag.exists() and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        assert flag.exists(), proc.stderr.read() if proc.poll() is not None else "no stall"
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    stale = [p.name for p in out.iterdir() if p.name.endswith(".tmp")]
    assert len(stale) == 1 and TEMPORARY.match(stale[0])["pid"] == str(proc.pid), stale
    assert TEMPORARY.match(stale[0])["name"] == "curves.csv"
    assert (out / "table1.json").is_file() and not (out / "fig3.png").exists()
    done = _oi("verify", str(out))
    assert done.returncode == 2 and done.stdout == ""
    (line,) = done.stderr.strip().splitlines()
    assert line == (f"oi: error: results folder {str(out)!r} is incomplete: it has no complete.json "
                    "(the command that writes it was interrupted or failed, or is still running); run "
                    "the command again")
    assert main(args) == 0
    assert not [p.name for p in out.iterdir() if p.name.endswith(".tmp")]  # the stale one is gone
    manifest = json.loads((out / "complete.json").read_text())
    assert manifest["command"] == "oi reproduce fourrooms" and manifest["arguments"]["runs"] == 1
    assert {"table1.json", "table1.txt", "curves.csv", "fig3.png"} <= set(manifest["files"])
    done = _oi("verify", str(out))
    assert done.returncode == 0 and "is complete: " in done.stdout, done.stderr


def test_every_reproduce_command_takes_backend_and_address_and_writes_its_manifest():
    from oi.cli.main import build_parser

    parser = build_parser()
    top = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    reproduce = next(a for a in top.choices["reproduce"]._actions
                     if isinstance(a, argparse._SubParsersAction))
    assert len(reproduce.choices) >= 7
    for name, sub in reproduce.choices.items():
        assert sub.get_default("out"), name
        assert sub.get_default("func").__qualname__.startswith("_completing."), name
        flags = {flag for action in sub._actions for flag in action.option_strings}
        assert {"--backend", "--address", "--out"} <= flags, (name, sorted(flags))
        args = sub.parse_args(["--backend", "ray", "--address", "127.0.0.1:6379"])
        assert (args.backend, args.address) == ("ray", "127.0.0.1:6379"), name


def _unwritable(folder):
    """Whether not even this process (root included) can create a file in ``folder``."""
    try:
        fd, name = tempfile.mkstemp(dir=folder)
    except OSError:
        return True
    os.close(fd)
    os.unlink(name)
    return False


@pytest.mark.skipif(not os.path.isdir("/sys") or not _unwritable("/sys"),
                    reason="needs a folder nobody can write (sysfs)")
def test_an_output_folder_that_cannot_be_written_is_refused_before_the_work(capsys, monkeypatch):
    import oi.experiments.runs

    def no_work(*_args, **_kwargs):
        raise AssertionError("work started")

    monkeypatch.setattr(oi.experiments.runs, "train_fast", no_work)
    for out in ("/sys/oi-results", "/sys"):
        assert main(["reproduce", "fourrooms", "--runs", "1", "--out", out, "--quiet"]) == 2
        err = capsys.readouterr().err
        assert f"--out {out!r} cannot be written" in err and len(err.splitlines()) == 1, err
    assert main(["train", "fourrooms", "--save", "/sys/agent.npz"]) == 2
    assert "--save '/sys/agent.npz' cannot be written" in capsys.readouterr().err


def test_play_suggests_the_environment_the_agent_was_trained_on(tmp_path, capsys):
    path = tmp_path / "blocked.npz"
    assert main(["train", "fourrooms", "--env", "oi/FourRoomsBlocked-v0", "--episodes", "2",
                 "--save", str(path)]) == 0
    capsys.readouterr()
    assert main(["play", "fourrooms", "--agent", str(path), "--episodes", "1"]) == 2
    err = capsys.readouterr().err
    assert "trained on 416 states; oi/FourRooms-v0 has 104; run it with --env " \
           "oi/FourRoomsBlocked-v0" in err


@pytest.mark.parametrize("command", [
    ["reproduce", "fourrooms"], ["reproduce", "blocked"], ["sweep", "fourrooms"],
    ["train", "fourrooms"], ["play", "fourrooms"], ["bench", "fourrooms"],
])
def test_every_option_has_a_description_and_its_default(command):
    from oi.cli.main import build_parser

    parser = build_parser()
    for name in command:
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        parser = sub.choices[name]
    assert parser.description, command
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        assert action.help, (command, action.dest)
        takes_value = action.nargs != 0
        if takes_value and not action.required:
            assert re.search(r"\(.+\)$", action.help), (command, action.dest, action.help)


def test_readme_table_i_uses_the_programs_column_names():
    from oi.experiments.paper.table1 import format_table

    header = format_table({}).splitlines()[0].split()
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    table_rows = [line for line in readme.splitlines() if line.startswith("| method | t=0")]
    assert table_rows, "README has no Table I"
    for row in table_rows:
        assert "| t=last |" in row and "t=last" in header, row


def test_the_local_backend_needs_no_ray(tmp_path):
    """With Ray impossible to import, local commands work and --backend ray says what to install."""
    code = ("import sys; sys.modules['ray'] = None\n"
            "from oi.cli.main import main\n"
            "sys.exit(main(sys.argv[1:]))\n")
    base = [sys.executable, "-c", code, "reproduce", "fourrooms", "--runs", "1", "--episodes", "5",
            "--methods", "oi", "--quiet", "--out", str(tmp_path / "out")]
    local = subprocess.run(base, capture_output=True, text=True, timeout=300)
    assert local.returncode == 0, local.stderr
    assert (tmp_path / "out" / "table1.json").is_file()
    remote = subprocess.run([*base, "--backend", "ray"], capture_output=True, text=True, timeout=300)
    assert remote.returncode == 2
    assert remote.stderr.strip() == ("oi: error: --backend ray needs Ray, which is not installed: "
                                     "pip install 'oi[ray]'")


@pytest.mark.parametrize(("args", "needle"), [
    (["--address", "127.0.0.1:6379"], "--address '127.0.0.1:6379' needs --backend ray"),
    (["--backend", "ray", "--address", "headnode"], "--address must be HOST:PORT"),
    (["--backend", "ray", "--address", "127.0.0.1:70000"], "port 70000 is outside 1..65535"),
    (["--backend", "dask"], "invalid choice: 'dask'"),
])
def test_bad_backends_get_one_line_and_exit_2(args, needle, tmp_path):
    for command in (["reproduce", "fourrooms", "--out", str(tmp_path / "out")],
                    ["sweep", "fourrooms", "--grid", "lr_meta=1"],
                    ["train", "fourrooms", "--save", str(tmp_path / "a.npz")]):
        result = _oi(*command, *args)
        assert result.returncode == 2 and needle in result.stderr, (command, result.stderr)
        assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_slip_help_names_every_slip_model(capsys):
    from oi.envs.fourrooms.dynamics import SLIP_MODELS

    with pytest.raises(SystemExit):
        main(["reproduce", "fourrooms", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert all(name in text for name in SLIP_MODELS), text


def test_play_help_describes_the_current_greedy_rule(capsys):
    """``oi play --help`` used to describe the old rule (interrupt where beta > 1/2)."""
    from oi.agents.config import OptionInterruptionConfig

    with pytest.raises(SystemExit):
        main(["play", "fourrooms", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    default = OptionInterruptionConfig().greedy_termination
    assert f"by default '{default}', the termination drawn from its probability" in text
    assert "exceeds 1/2" not in text
