"""The imitation run folder: DAgger aggregates the learner's own states, a killed run goes on
from its shards and ends where an uninterrupted one does, other settings are refused, and the
folder deploys like any run folder."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

import oi.runners.imitation as imitation
from imitation_helpers import RankTeacher
from oi.errors import ConfigError
from oi.runners.imitation import ImitationConfig, train_imitation
from oi.runners.imitation_data import read_dataset, shards_in


def _config(**fields: object) -> ImitationConfig:
    base: dict[str, object] = {"k": 2, "houses": 2, "dagger_iterations": 1, "epochs": 2, "batch_size": 16,
                               "maps": "studio", "observation": "paper", "mid_route_rate": 0.5,
                               "score_hidden": 8, "max_steps": 150}
    base.update(fields)
    return ImitationConfig(**base)  # type: ignore[arg-type]


def test_dagger_labels_the_learners_own_states_and_aggregates(tmp_path: Path) -> None:
    record = train_imitation(_config(), tmp_path / "run", show_progress=False, teacher=RankTeacher(2))
    first, second = record["iterations"]
    assert first["acting"] == "teacher" and second["acting"] == "learner"
    rows0, episodes0 = read_dataset([tmp_path / "run" / "data" / "iter-00"])
    rows1, episodes1 = read_dataset([tmp_path / "run" / "data" / "iter-01"])
    assert all(e["teacher_followed"] == e["labels"] for e in episodes0)
    assert all(e["teacher_followed"] == 0 for e in episodes1)  # the learner acted throughout
    assert first["dataset_states"] == len(rows0["kind"])
    assert second["dataset_states"] == len(rows0["kind"]) + len(rows1["kind"])
    # every decision of the learner is labelled: each episode's first state, and where no option ran
    assert (rows1["step"][rows1["kind"] == 0] >= 0).all() and (rows1["step"] == 0).sum() == 2
    assert second["visited_before_training"]["states"] > 0
    assert np.isfinite(rows1["costs"][:, :2]).any(axis=1).all()
    assert (np.isinf(rows1["costs"][:, 2:])).all()  # the moves are never labelled starts


def test_a_killed_run_goes_on_from_its_shards(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    whole = train_imitation(_config(), tmp_path / "whole", show_progress=False, teacher=RankTeacher(2))
    real = imitation.collect_episode
    calls = {"n": 0}

    def dies_on_the_third(*args: object, **kwargs: object) -> object:
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(imitation, "collect_episode", dies_on_the_third)
    with pytest.raises(KeyboardInterrupt):
        train_imitation(_config(), tmp_path / "killed", show_progress=False, teacher=RankTeacher(2))
    assert len(shards_in(tmp_path / "killed" / "data" / "iter-00")) == 2
    assert len(shards_in(tmp_path / "killed" / "data" / "iter-01")) == 0
    calls["n"] = 10
    again = train_imitation(_config(), tmp_path / "killed", show_progress=False, teacher=RankTeacher(2))
    assert calls["n"] == 12  # only the two episodes of iteration 1 were labelled again
    drop = ("collect_seconds", "fit_seconds", "label_seconds", "seconds_per_label")
    for a, b in zip(whole["iterations"], again["iterations"], strict=True):
        assert {k: v for k, v in a.items() if k not in drop} == {k: v for k, v in b.items() if k not in drop}
    left = torch.load(tmp_path / "whole" / "checkpoint.pt", weights_only=True)["model"]
    right = torch.load(tmp_path / "killed" / "checkpoint.pt", weights_only=True)["model"]
    assert all(torch.equal(left[k], right[k]) for k in left)


def test_other_settings_are_refused(tmp_path: Path) -> None:
    train_imitation(_config(dagger_iterations=0), tmp_path, show_progress=False, teacher=RankTeacher(2))
    with pytest.raises(ConfigError, match="epochs"):
        train_imitation(_config(dagger_iterations=0, epochs=3), tmp_path, show_progress=False,
                        teacher=RankTeacher(2))
    with pytest.raises(ConfigError, match="targets-2"):
        train_imitation(_config(dagger_iterations=0), tmp_path, show_progress=False, teacher=RankTeacher(3))
    from oi.agents.deep.imitation import ImitationLoss

    weighted = ImitationLoss(departure_weight=4.0)
    with pytest.raises(ConfigError, match="loss"):
        train_imitation(_config(dagger_iterations=0, loss=weighted), tmp_path, show_progress=False,
                        teacher=RankTeacher(2))


def test_a_folder_from_before_a_new_setting_counts_it_at_its_default(tmp_path: Path) -> None:
    """A run written before ``departure_weight`` and ``switch_weight`` existed goes on with them at
    their defaults (1: unweighted) and is refused with others."""
    from oi.agents.deep.imitation import ImitationLoss

    train_imitation(_config(dagger_iterations=0), tmp_path, show_progress=False, teacher=RankTeacher(2))
    path = tmp_path / "imitation.json"
    record = json.loads(path.read_text())
    for key in ("departure_weight", "switch_weight"):
        del record["settings"]["loss"][key]
    path.write_text(json.dumps(record))
    again = train_imitation(_config(dagger_iterations=0), tmp_path, show_progress=False,
                            teacher=RankTeacher(2))
    assert again["iterations"] == record["iterations"]
    with pytest.raises(ConfigError, match="loss"):
        train_imitation(_config(dagger_iterations=0, loss=ImitationLoss(switch_weight=2.0)), tmp_path,
                        show_progress=False, teacher=RankTeacher(2))


def test_the_run_folder_deploys(tmp_path: Path) -> None:
    from oi.experiments.evaluate import evaluate_run

    train_imitation(_config(dagger_iterations=0), tmp_path, show_progress=False, teacher=RankTeacher(2))
    document = json.loads((tmp_path / "config.json").read_text())
    assert document["run"]["options"] == "targets-2" and document["agent"]["heads"] == "scored"
    result = evaluate_run(tmp_path, episodes=1, seed=5, max_episode_steps=60)
    assert result["episodes"][0]["steps"] > 0


@pytest.mark.parametrize("fields", [{"k": 0}, {"houses": 0}, {"mid_route_rate": 2.0}, {"reward": "area"},
                                    {"observation": "pixels"}, {"slack": -1.0}, {"ranking": "rooms"}])
def test_bad_settings_are_refused(fields: dict) -> None:
    with pytest.raises(ConfigError):
        _config(**fields)


def test_the_nodes_ranking_names_its_options_and_its_teacher() -> None:
    from oi.planning.targets import FRONTIER_NODES_RULE

    config = _config(ranking="nodes")
    assert config.run_config().options == "targets-nodes-2"
    assert config.teacher().rule == FRONTIER_NODES_RULE and config.teacher().k == 2
    assert _config().run_config().options == "targets-2"
    with pytest.raises(ConfigError, match="ranking must be one of"):
        _config(ranking="rooms")
