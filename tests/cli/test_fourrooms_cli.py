"""The Four-Rooms commands, end to end, and their errors (one line, exit code 2)."""

import json
import subprocess
import sys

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
