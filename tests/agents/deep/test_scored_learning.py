"""Only the features tell which option is good (docs/options.md's example, run from the guide):
the scored heads learn it within a few thousand frames, the per-option heads cannot."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

from oi.experiments.evaluate import load_policy, policy_episode
from oi.runners.metrics import read_episodes
from oi.runners.train import train

GUIDE = Path(__file__).resolve().parents[3] / "docs" / "options.md"


def _guide_block() -> str:
    section = GUIDE.read_text().split("## Options that describe themselves", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)  # type: ignore[union-attr]


def _returns(folder: Path) -> np.ndarray:
    return np.array([r["episode_return"] for r in read_episodes(folder / "episodes.csv")])


def test_the_guides_scored_heads_learn_what_only_the_features_say(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    scope: dict = {}
    exec(compile(_guide_block(), str(GUIDE), "exec"), scope)  # the guide's code, as a user runs it
    features = scope["info"]["option_features"]
    assert features.shape == (4, 2) and features[:, 0].sum() == 1.0
    scored = _returns(scope["folder"].path)
    per_option_folder, _ = train(dataclasses.replace(scope["agent"], heads="per_option"), scope["run"],
                                 tmp_path / "per_option", show_progress=False, tensorboard=False)
    per_option = _returns(per_option_folder.path)
    last = len(scored) // 4
    # measured: scored 1.3 -> 3.4 pulls of 4 on the marked arm (first -> last quarter), per_option ~1.0
    assert scored[-last:].mean() > 2.5
    assert per_option[-last:].mean() < 1.5
    model, agent, run = load_policy(scope["folder"].path, trust_code=True)  # its own module
    # deployed greedily: the most probable arm at each pull ("loop_free" would read the blank,
    # repeated picture as a loop and try every arm in turn)
    agent = dataclasses.replace(agent, greedy_termination="threshold")
    greedy = [policy_episode(model, agent, run, 100 + k)["return"] for k in range(10)]
    assert np.mean(greedy) == pytest.approx(4.0)
