"""``oi bench planners`` measures what it names: the same paths and costs on both sides of each
comparison (the timings themselves are printed, never asserted)."""

from __future__ import annotations

from typing import Any

import pytest

from oi.cli.main import main
from oi.experiments.bench.planners import bench_planners, format_bench_planners


def test_the_bench_compares_like_with_like() -> None:
    result = bench_planners(maps=("studio",), repeats=1, labels=2, k=3)
    options = result["options"]
    # always the first option is the frontier explorer's path: the same steps
    assert len({row["steps"] for row in options.values()}) == 1
    assert options["frontier explorer alone"]["ratio"] == 1.0
    assert result["lookahead"]["same_paths"] is True
    row = result["lookahead"]["maps"]["studio"]
    assert row["compiled"]["decisions"] == row["python"]["decisions"] > 0
    assert row["compiled"]["simulated_steps"] > 0
    labels = result["teacher_labels"]
    assert labels["labels_per_map"] == 2 and labels["same_costs"] is True
    text = format_bench_planners(result)
    assert "x the frontier explorer" in text and "per label" in text


def test_the_command_prints_and_refuses_in_one_line(capsys: Any) -> None:
    assert main(["bench", "planners", "--maps", "studio", "--repeats", "1", "--labels", "0",
                 "--no-lookahead"]) == 0
    out = capsys.readouterr().out
    assert "planner options, features" in out and "lookahead" not in out.split("\n", 1)[1]
    assert main(["bench", "planners", "--maps", "no-such-map", "--repeats", "1"]) == 2
    assert "no-such-map" in capsys.readouterr().err
    with pytest.raises(SystemExit) as stop:
        main(["bench", "planners", "--repeats", "0"])
    assert stop.value.code == 2
