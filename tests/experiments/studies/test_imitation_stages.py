"""The stage table of ``oi reproduce imitation``: every row paired with the reference classic,
the share of the teacher's reduction on the teacher's episodes, wall time against the
reference, and the rows in the stages' order."""

from __future__ import annotations

import pytest

from oi.experiments.studies.imitation import (
    CLASSIC_LABEL,
    CLUSTER_LABEL,
    SAMPLED,
    TEACHER_LABEL,
    format_tables,
    stage_summary,
)


def _row(policy: str, map_name: str, start: int, path: float, seconds: float) -> dict:
    return {"policy": policy, "map": map_name, "start": start, "success": True, "path_to_95": path,
            "steps_to_95": int(2 * path), "collisions": 0, "path_length": path, "seconds": seconds,
            "curve": [0.5] * 200}


def test_shares_of_the_teachers_reduction_and_time_against_the_reference() -> None:
    rows = []
    for m in ("a", "b"):
        rows.append(_row(CLASSIC_LABEL, m, 0, 100.0, 0.5))
        rows.append(_row(TEACHER_LABEL, m, 0, 80.0, 10.0))  # 20% shorter
        rows.append(_row("imitation (behaviour cloning)", m, 0, 90.0, 1.0))  # 10% shorter: half of it
        rows.append(_row("imitation (behaviour cloning)" + SAMPLED, m, 0, 110.0, 1.5))
    rows.append(_row(CLASSIC_LABEL, "c", 0, 100.0, 0.5))  # not a teacher episode
    rows.append(_row("imitation (behaviour cloning)", "c", 0, 50.0, 1.0))
    summary = stage_summary(rows)
    bc = summary["imitation (behaviour cloning)"]
    assert bc["teacher_episodes"] == 2
    assert bc["shorter_on_teacher_episodes"] == pytest.approx(0.10)
    assert bc["teacher_reduction_kept"] == pytest.approx(0.5)
    assert bc["shorter_than_best_classic"] == pytest.approx((0.1 + 0.1 + 0.5) / 3)
    assert bc["time_vs_classic"] == pytest.approx(2.0)
    assert summary["imitation (behaviour cloning)" + SAMPLED]["teacher_reduction_kept"] == pytest.approx(-0.5)
    assert summary[TEACHER_LABEL]["teacher_reduction_kept"] == pytest.approx(1.0)


def test_rows_come_in_the_stages_order_a_sampled_row_after_its_greedy_one() -> None:
    rows = []
    for policy in ("Eq. 6/7 alone (no imitation)", "imitation (behaviour cloning)" + SAMPLED,
                   TEACHER_LABEL, "imitation (behaviour cloning)", CLUSTER_LABEL, CLASSIC_LABEL):
        rows.append(_row(policy, "a", 0, 100.0, 1.0))
    text = format_tables({"evaluation": stage_summary(rows)})
    lines = [line.split(" | ")[0].strip("| ") for line in text.splitlines() if line.startswith("| ")][1:]
    assert lines == [CLASSIC_LABEL, CLUSTER_LABEL, TEACHER_LABEL, "imitation (behaviour cloning)",
                     "imitation (behaviour cloning)" + SAMPLED, "Eq. 6/7 alone (no imitation)"]
    assert text.startswith("### evaluation houses")
