"""``oi bench planners`` measures what it names: the same paths and costs on both sides of each
comparison (the timings themselves are printed, never asserted)."""

from __future__ import annotations

from typing import Any

import pytest

from oi.cli.main import main
from oi.experiments.bench.planners import NODES_BASE, bench_planners, format_bench_planners


def test_the_bench_compares_like_with_like() -> None:
    result = bench_planners(maps=("studio",), repeats=1, labels=2, k=3)
    options = result["options"]
    # always the first option is its yardstick's path: the same steps as the explorer alone
    for base in ("frontier explorer alone", NODES_BASE):
        group = [row for row in options.values() if row["baseline"] == base]
        assert len(group) >= 3 and len({row["steps"] for row in group}) == 1
        assert options[base]["ratio"] == options[base]["steps_per_second_ratio"] == 1.0
    assert options["targets-nodes-8, features"]["baseline"] == NODES_BASE
    assert options["targets-8, features"]["baseline"] == "frontier explorer alone"
    assert result["lookahead"]["same_paths"] is True
    row = result["lookahead"]["maps"]["studio"]
    assert row["compiled"]["decisions"] == row["python"]["decisions"] > 0
    assert row["compiled"]["simulated_steps"] > 0
    labels = result["teacher_labels"]
    assert labels["labels_per_map"] == 2 and labels["same_costs"] is True
    text = format_bench_planners(result)
    assert "x the steps/s of frontier-gain alone" in text and "per label" in text
    assert "x the steps/s of frontier-gain-nodes alone" in text
    # the shipped explorer against the reference from the same start, as deployed
    shipped = result["shipped"]
    assert shipped["reference"] == "frontier-gain-nodes" and shipped["policy"].startswith("greedy")
    row = shipped["maps"]["studio"]
    assert row["learned_steps"] > 0 and row["classic_steps"] > 0 and row["learned_collisions"] == 0
    assert row["ratio"] == round(row["learned_seconds"] / row["classic_seconds"], 2)
    assert "shipped learned explorer (greedy" in text and "vs frontier-gain-nodes" in text


def test_the_command_prints_and_refuses_in_one_line(capsys: Any) -> None:
    assert main(["bench", "planners", "--maps", "studio", "--repeats", "1", "--labels", "0",
                 "--no-lookahead", "--no-shipped"]) == 0
    out = capsys.readouterr().out
    assert "planner options, features" in out and "lookahead" not in out.split("\n", 1)[1]
    assert "shipped" not in out
    assert main(["bench", "planners", "--maps", "no-such-map", "--repeats", "1"]) == 2
    assert "no-such-map" in capsys.readouterr().err
    with pytest.raises(SystemExit) as stop:
        main(["bench", "planners", "--repeats", "0"])
    assert stop.value.code == 2
