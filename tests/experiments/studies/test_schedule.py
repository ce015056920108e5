"""The interruption schedule protects the blocked world's first episodes and keeps the gain."""

from __future__ import annotations

import json
from pathlib import Path

from oi.experiments.studies.schedule import reproduce_schedule


def test_interruption_off_at_first_shortens_the_first_episodes(tmp_path: Path) -> None:
    result = reproduce_schedule(tmp_path, runs=12, episodes=120, after=60, ramp=40)
    table = result["mean_episode_length"]
    early = {name: windows["episodes 0-9"]["mean"] for name, windows in table.items()}
    # measured at 100 runs: 96 steps interrupting from the start, 36 with interruption off
    assert early["off for 60 episodes"] < 0.6 * early["interruption from the start"]
    assert early["off for 60 episodes"] < 1.3 * early["no interruption"]
    assert json.loads((tmp_path / "schedule.json").read_text())["runs"] == 12
    assert (tmp_path / "schedule.png").stat().st_size > 10_000
