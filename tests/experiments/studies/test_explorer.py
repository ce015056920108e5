"""The learned-explorer experiment end to end at a tiny size: training, evaluation on an unseen
house against the classic explorers, the table, the figure, and resuming from its own files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from oi.experiments.studies.explorer import CLASSIC, LEARNED, ExplorerSettings, reproduce_explorer, summarise


def test_the_experiment_runs_end_to_end_and_resumes(tmp_path: Path) -> None:
    settings = ExplorerSettings(frames=1200, workers=4, eval_maps=1, eval_starts=2, lookahead_maps=0,
                                policies=(LEARNED[0].name, "frontier-gain", "frontier-nearest"))
    summary = reproduce_explorer(settings, tmp_path, show_progress=False)
    best = CLASSIC["frontier-gain"]
    sampled = LEARNED[0].name + " (sampled)"  # over planner options: also its sampled behaviour
    assert set(summary) == {LEARNED[0].name, sampled, best, CLASSIC["frontier-nearest"]}
    assert summary[best]["success_rate"] == 1.0 and summary[best]["collisions"] == 0.0
    assert summary[best]["shorter_than_best_classic"] == 0.0  # paired with itself
    for row in summary.values():
        assert row["episodes"] == 2 and 0.0 <= row["auc"] <= 1.0
    doc = json.loads((tmp_path / "explorer.json").read_text())
    assert doc["maps"] == ["house-1000000"] and len(doc["episodes"]) == 8
    assert "| gain / distance + early switch (best classic) |" in (tmp_path / "explorer.md").read_text()
    assert (tmp_path / "coverage.png").stat().st_size > 10_000
    # Started again, it trains nothing and re-runs no episode: everything is read back.
    mtimes = {p: p.stat().st_mtime for p in (tmp_path / "eval").rglob("*.json")}
    again = reproduce_explorer(settings, tmp_path, show_progress=False)
    assert again == summary
    assert {p: p.stat().st_mtime for p in (tmp_path / "eval").rglob("*.json")} == mtimes


def test_paired_difference_against_the_reference() -> None:
    def row(policy: str, start: int, path: float) -> dict:
        return {"policy": policy, "map": "m", "start": start, "success": True, "path_to_95": path,
                "steps_to_95": int(path * 2), "path_length": path, "collisions": 0,
                "curve": [min(1.0, i / path) for i in range(601)]}

    rows = [row("ref", 0, 100.0), row("ref", 1, 50.0), row("new", 0, 90.0), row("new", 1, 45.0)]
    s = summarise(rows, "ref")
    assert abs(s["new"]["shorter_than_best_classic"] - 0.10) < 1e-12
    assert s["new"]["paired_episodes"] == 2 and s["new"]["auc"] > s["ref"]["auc"]


def test_a_policys_intervals_do_not_depend_on_the_other_rows() -> None:
    rng = np.random.default_rng(3)

    def row(policy: str, start: int, path: float) -> dict:
        return {"policy": policy, "map": "m", "start": start, "success": True, "path_to_95": path,
                "steps_to_95": int(path * 2), "path_length": path, "collisions": 0,
                "curve": [min(1.0, i / path) for i in range(601)]}

    ref = [row("ref", k, float(p)) for k, p in enumerate(rng.uniform(50, 150, 30))]
    new = [row("new", k, float(p)) for k, p in enumerate(rng.uniform(50, 150, 30))]
    other = [row("other", k, float(p)) for k, p in enumerate(rng.uniform(50, 150, 30))]
    alone = summarise(ref + new, "ref")
    crowded = summarise(other + ref + new, "ref")
    for name in ("ref", "new"):
        assert crowded[name] == alone[name]
    lo, hi = alone["new"]["path_to_95_ci"]
    assert lo < alone["new"]["path_to_95_m"] < hi
