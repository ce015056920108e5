"""Fig. 6: curves averaged over workers, the largest gap, and the files written."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from oi.experiments.paper.fig6 import Fig6Config, episode_curve, largest_gap, reproduce_fig6, write_results


def rows(lengths: dict[int, list[int]]) -> list[dict[str, float]]:
    return [
        {"worker": w, "episode": k + 1, "length": float(n)}
        for w, ns in lengths.items()
        for k, n in enumerate(ns)
    ]


def test_curve_is_the_mean_over_workers_per_episode() -> None:
    curve = episode_curve(rows({0: [100, 50, 7], 1: [300, 150]}), workers=2, episodes=2)
    assert curve.tolist() == [200.0, 100.0]


def test_curve_needs_every_worker() -> None:
    with pytest.raises(ValueError, match=r"workers \[1\]"):
        episode_curve(rows({0: [1, 2], 1: [3]}), workers=2, episodes=2)


def test_largest_gap_is_one_based_and_signed() -> None:
    oi = np.array([100.0, 80.0, 60.0])
    ac = np.array([150.0, 223.0, 70.0])
    assert largest_gap(oi, ac) == {"steps": 143.0, "episode": 2}


def test_write_results(tmp_path: Path) -> None:
    summary = write_results(
        tmp_path,
        {"oi": np.array([10.0, 5.0]), "ac": np.array([20.0, 30.0])},
        {"workers": 2},
    )
    assert summary["largest_gap"] == {"steps": 25.0, "episode": 2}
    assert (tmp_path / "fig6.png").stat().st_size > 1000
    assert (tmp_path / "curves.csv").read_text().splitlines() == [
        "episode,oi,ac,gap",
        "1,10.000,20.000,10.000",
        "2,5.000,30.000,25.000",
    ]
    assert json.loads((tmp_path / "fig6.json").read_text())["paper"] == {
        "steps": 143,
        "episode": 14,
    }


def test_reproduce_tiny(tmp_path: Path) -> None:
    config = Fig6Config(episodes=2, workers=2, map_name="small", max_episode_steps=60, threads=1)
    summary = reproduce_fig6(config, tmp_path, show_progress=False)
    assert len(summary["curves"]["oi"]) == 2 and len(summary["curves"]["ac"]) == 2
    assert all(0 < x <= 60 for x in summary["curves"]["oi"] + summary["curves"]["ac"])
    assert len(list((tmp_path / "runs").iterdir())) == 2
    assert (tmp_path / "fig6.png").is_file() and (tmp_path / "curves.csv").is_file()
    # the thread count a sync run repeats at is recorded with the results
    assert summary["threads"] == {"setting": 1, "oi": [1], "ac": [1]}
