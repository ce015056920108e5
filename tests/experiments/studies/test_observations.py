"""The observation-channel experiment: one run per observation and seed, deployed sampled and
greedily beside the frontier explorer, written to files, and continued (not redone) when rerun."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from oi.errors import ConfigError
from oi.experiments.studies.observations import ObservationSettings, format_table, reproduce_observations

TINY = ObservationSettings(observations=("paper", "paper+trail"), seeds=1, episodes=2, workers=2,
                           max_episode_steps=60, eval_starts=2)


def test_each_observation_is_trained_deployed_and_written(tmp_path: Path) -> None:
    document = reproduce_observations(TINY, tmp_path, show_progress=False)
    assert list(document["observations"]) == ["paper", "paper+trail"]
    for name, row in document["observations"].items():
        assert len(row["curve"]) == TINY.episodes
        assert all(1 <= x <= TINY.max_episode_steps for x in row["curve"])
        for mode in ("sampled", "greedy"):
            assert row[mode]["episodes"] == 2 and 0 <= row[mode]["success"] <= 2
        marker = json.loads((tmp_path / "runs" / f"{name}__0.json").read_text())
        config = json.loads((Path(marker["folder"]) / "config.json").read_text())
        assert config["run"]["env_kwargs"]["observation"] == name
    assert document["frontier"]["success"] == 2  # the studio is explored within 60 steps
    assert json.loads((tmp_path / "observations.json").read_text())["observations"].keys() == {
        "paper", "paper+trail"}
    table = (tmp_path / "observations.md").read_text()
    assert table == format_table(document) and "`paper+trail`" in table

    # Started again, it finds its runs and trains nothing new: the same figures.
    folders = sorted(p.name for p in (tmp_path / "runs").iterdir())
    again = reproduce_observations(TINY, tmp_path, show_progress=False)
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == folders
    assert again["observations"] == document["observations"]


def test_bad_sizes_are_refused() -> None:
    with pytest.raises(ConfigError, match="seeds"):
        ObservationSettings(seeds=0)
    with pytest.raises(ConfigError, match="distinct"):
        ObservationSettings(observations=("paper", "paper"))
