"""The classic-explorer comparison of ``oi bench explorers``: paired differences against the
strongest rule, its sets of maps, and its refusals (the figures themselves are the benchmark's)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from oi.cli.main import main
from oi.errors import ConfigError
from oi.experiments.studies.explorers import _analyse, compare_explorers, format_report, paired_difference


def test_paired_difference_per_episode_and_in_total() -> None:
    rng = np.random.default_rng(0)
    reference = np.array([100.0, 200.0, 50.0])
    other = np.array([110.0, 180.0, 60.0])
    d = paired_difference(reference, other, rng, resamples=2000)
    assert d["mean"] == pytest.approx(np.mean([0.1, -0.1, 0.2]))
    assert d["total"] == pytest.approx(350.0 / 350.0 - 1.0)
    assert d["ci95_low"] <= d["mean"] <= d["ci95_high"] and d["episodes"] == 3
    same = paired_difference(reference, reference, rng, resamples=100)
    assert same["mean"] == same["ci95_low"] == same["ci95_high"] == same["total"] == 0.0
    with pytest.raises(ValueError, match="equal"):
        paired_difference(reference, other[:2], rng)


def _rows(paths: dict[str, list[float]], success: dict[str, list[bool]] | None = None) -> list[dict]:
    return [{"policy": name, "episode": e, "path_length": p, "steps": int(2 * p), "collisions": 0,
             "success": True if success is None else success.get(name, [True] * len(ps))[e], "seconds": 0.1}
            for name, ps in paths.items() for e, p in enumerate(ps)]


def test_the_strongest_rule_is_the_shortest_that_always_succeeds_and_every_rule_is_paired_with_it() -> None:
    rng = np.random.default_rng(1)
    paths = {"a": [100.0, 120.0], "b": [90.0, 100.0], "c": [50.0, 60.0], "lookahead": [80.0]}
    out = _analyse(_rows(paths, {"c": [True, False]}), ["a", "b", "c"], rng)
    assert out["strongest"] == "b"  # c is shorter but failed once
    assert out["longer_than_strongest"]["a"]["mean"] == pytest.approx(np.mean([100 / 90 - 1, 120 / 100 - 1]))
    assert out["longer_than_strongest"]["lookahead"]["episodes"] == 1
    assert out["longer_than_strongest"]["c"]["episodes"] == 1  # paired on the episodes both succeeded
    assert out["summary"]["a"]["seconds_per_episode"] == pytest.approx(0.1)


def test_a_small_comparison_runs_on_evaluation_large_and_folder_maps(tmp_path: Path) -> None:
    from oi.envs.exploration.maps import write_evaluation_set

    write_evaluation_set(tmp_path, 1)
    report = compare_explorers(houses=1, starts=1, large_houses=0, lookahead_episodes=0, speed_steps=50,
                               maps=str(tmp_path), policies=("gain-per-distance", "frontier-gain-clusters"))
    assert set(report["sets"]) == {"evaluation", "maps"}
    for block in report["sets"].values():
        assert set(block["summary"]) == {"gain-per-distance", "frontier-gain-clusters"}
        assert all(r["success"] and r["collisions"] == 0 for r in block["episodes"])
    # the folder holds the first evaluation house: the same episode as on the evaluation houses
    paths = [[r["path_length"] for r in report["sets"][k]["episodes"]] for k in ("evaluation", "maps")]
    assert paths[0] == paths[1]
    text = format_report(report)
    assert "evaluation houses" in text and "maps of the folder" in text and "the strongest" in text
    json.dumps(report)
    with pytest.raises(ConfigError, match="unknown classic rule"):
        compare_explorers(houses=1, policies=("teleport",))
    with pytest.raises(ConfigError, match="nothing to run"):
        compare_explorers(houses=0, large_houses=0)


def test_the_commands_refuse_a_bad_folder_and_write_the_large_set(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    assert main(["bench", "explorers", "--maps", str(tmp_path / "missing"), "--houses", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a folder" in err[0]
    assert main(["generate-map", "--large-set", "2", "--out", str(tmp_path / "large")]) == 0
    assert "large-2000000 to large-2000001" in capsys.readouterr().out
    written = sorted(p.name for p in (tmp_path / "large").iterdir())
    assert written == ["large-2000000.json", "large-2000001.json"]
    assert main(["generate-map", "--large-set", "2", "--eval-set", "2", "--out", str(tmp_path / "x")]) == 2


def test_the_recorder_counts_idle_steps_and_backtracks() -> None:
    from oi.experiments.studies.explorers import BACKTRACK_STEPS, NewAreaRecorder

    class Done:
        done = True

        def __call__(self, observation: object, info: dict) -> int:
            return 2

    recorder = NewAreaRecorder(Done())
    assert recorder.done
    pattern = [50, *[0] * 3, 7, *[0] * BACKTRACK_STEPS, 9, *[0] * (BACKTRACK_STEPS + 2)]
    for area in [123, *pattern]:  # the first call carries the reset's scan
        assert recorder(None, {"new_area": area}) == 2
    assert recorder.new_area == pattern
    assert recorder.breakdown() == {"idle_steps": 3 + 2 * BACKTRACK_STEPS + 2,
                                    "backtrack_steps": 2 * BACKTRACK_STEPS + 2, "backtracks": 2}
