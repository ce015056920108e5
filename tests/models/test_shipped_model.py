"""The explorer shipped inside the package: loads weights-only, runs from every command that
takes it, small, with its provenance."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest
import torch

from oi.cli.main import main
from oi.experiments.evaluate import policy_episode
from oi.models import (
    EXPLORER_DIR,
    MAX_MODEL_BYTES,
    deployed_agent,
    load_explorer,
    read_deployment,
    read_provenance,
)
from oi.models.shipped import CONFIG_NAME, WEIGHTS_NAME, model_bytes
from oi.runners.trust import imported_modules


def test_the_shipped_files_load_weights_only_and_name_built_ins_only() -> None:
    weights = torch.load(EXPLORER_DIR / WEIGHTS_NAME, map_location="cpu", weights_only=True)
    assert isinstance(weights, dict) and all(type(v) is torch.Tensor for v in weights.values())
    config = json.loads((EXPLORER_DIR / CONFIG_NAME).read_text())
    assert set(config) >= {"env_id", "seed", "agent", "run", "optimizer"}  # a run folder's schema
    assert imported_modules([config["run"]["options"]], [config["run"]["env_id"]]) == []
    assert read_deployment()["policy"] in ("greedy", "sampled")


def test_the_shipped_model_is_small_and_says_how_it_was_made() -> None:
    assert model_bytes() < MAX_MODEL_BYTES
    made = read_provenance()
    for field in ("made_by", "ship_command", "seed", "git_commit", "date", "training", "evaluation"):
        assert made.get(field) is not None, field
    trained = made["training"]
    assert trained["frames"] > 0 or trained.get("labelled_states", 0) > 0  # reward or imitation
    figures = made["evaluation"]
    assert figures["reference"] == "frontier-gain-nodes" and figures["episodes"] > 0
    assert {"mean", "ci95_low", "ci95_high"} <= set(figures["paired_path_to_95"])


def test_policy_episode_runs_the_shipped_model_on_a_map_it_never_trained_on() -> None:
    model, agent, run = load_explorer()
    agent, greedy = deployed_agent(agent)
    kwargs = {k: v for k, v in run.env_kwargs.items() if k != "maps"}
    here = dataclasses.replace(run, env_kwargs={**kwargs, "map_name": "studio"})
    first = policy_episode(model, agent, here, 0, greedy=greedy)
    again = policy_episode(model, agent, here, 0, greedy=greedy)
    assert first["steps"] > 0 and first["collisions"] == 0
    assert first == again  # same seed, same episode


def test_oi_explore_runs_the_shipped_model(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out = tmp_path / "explore.json"
    assert main(["explore", "--policy", "learned", "--map", "studio", "--episodes", "1",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "policy learned (the shipped explorer" in text
    report = json.loads(out.read_text())
    row = report["episodes"][0]
    assert row["map"] == "studio" and row["steps"] > 0 and row["coverage"] > 0.5


def test_oi_explore_runs_it_on_a_house_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    from oi.envs.exploration.formats import write_houseexpo
    from oi.envs.exploration.generator import HouseSpec, generate_house

    plan = tmp_path / "plan.json"  # a house of another size than the training houses
    write_houseexpo(generate_house(HouseSpec(width=8.0, height=6.0, n_rooms=3), 7, name="mine"), plan)
    assert main(["explore", "--policy", "learned", "--map", str(plan), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["episodes"][0]["collisions"] == 0 and report["episodes"][0]["steps"] > 0


def test_oi_eval_and_oi_render_take_it(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["eval", "learned", "--map", "studio", "--episodes", "1", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["episodes"][0]["map"] == "studio" and result["frontier"] is not None
    assert result["deployment"]["source"] == "the shipped deployment.json"
    gif = tmp_path / "episode.gif"
    assert main(["render", "exploration", "--policy", "learned", "--map", "studio", "--max-steps", "15",
                 "--out", str(gif)]) == 0
    assert gif.stat().st_size > 0 and "frames" in capsys.readouterr().out


@pytest.mark.parametrize("words, says", [
    (["explore", "--policy", "learned", "--run", "x"], "--run and --trust-code go with --policy oi"),
    (["explore", "--policy", "learned", "--trust-code"], "--run and --trust-code"),
    (["explore", "--policy", "learned", "--maps", "generated"], "not --maps"),
    (["explore", "--policy", "frontier", "--sample"], "--sample also with --policy learned"),
    (["explore", "--policy", "learned", "--map", "nowhere.json"], "nowhere.json"),
])
def test_bad_input_is_one_line(words: list[str], says: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(words) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and says in err and "Traceback" not in err


def test_the_shipped_model_takes_the_paths_its_provenance_records() -> None:
    # speed work on the features, network and option machinery must not change a trajectory:
    # greedy on two evaluation houses from start 0, the steps, path and coverage `oi ship` recorded
    model, agent, run = load_explorer()
    agent, greedy = deployed_agent(agent)
    recorded = {(r["map"], r["start"]): r["learned"] for r in read_provenance()["evaluation"]["rows"]}
    kwargs = {k: v for k, v in run.env_kwargs.items() if k != "maps"}
    for house in ("house-1000000", "house-1000003"):
        here = dataclasses.replace(run, env_kwargs={**kwargs, "map_name": house})
        got = policy_episode(model, agent, here, 0, greedy=greedy)
        want = recorded[(house, 0)]
        assert (got["steps"], got["path_length"], got["collisions"]) == (
            want["steps"], want["path_length"], want["collisions"]), house
        assert got["coverage"] == want["coverage"], house
