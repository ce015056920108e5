"""``oi ship`` / :func:`oi.models.ship`: weights only, built-in names only, atomic."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pytest
import torch

from oi.agents.deep.config import RunConfig, agent_config
from oi.agents.deep.network import build_network
from oi.cli.main import main
from oi.errors import CheckpointError, ConfigError
from oi.models import load_explorer, load_state_dict, read_provenance, ship
from oi.models import make as ship_module
from oi.models.shipped import (
    CONFIG_NAME,
    DEPLOYMENT_NAME,
    MAX_MODEL_BYTES,
    PROVENANCE_NAME,
    WEIGHTS_NAME,
    check_state_dict,
    model_bytes,
)
from oi.runners.checkpoint import save_checkpoint
from oi.runners.envs import network_spec
from oi.runners.run_folder import config_document

PROVENANCE_FIELDS = {"made_by", "ship_command", "seed", "git_commit", "date", "training", "evaluation",
                     "deployment", "sha256", "parameters", "run_folder"}


def make_run_folder(path: Path, *, options: str = "targets-2", seed: int = 3, bias: float = 0.0,
                    **run_fields: Any) -> Path:
    """A run folder by hand (an untrained network, no training): config.json, checkpoint.pt and
    a deployment.json for its checkpoint."""
    agent = agent_config("oi", heads="scored")
    fields: dict[str, Any] = {"map_name": "studio", "options": options, "workers": 2, "seed": seed,
                              "env_kwargs": {"observation": "paper"}, "max_episode_steps": 200}
    fields.update(run_fields)
    run = RunConfig(**fields)
    torch.manual_seed(seed)
    path.mkdir(parents=True)
    config = config_document(agent, run)
    (path / "config.json").write_text(json.dumps(config))
    if ":" not in options:
        spec = network_spec(run, options=True, features=True)
        state = build_network(agent, *spec).state_dict()
    else:  # a factory of user code is never imported: any weights will do
        state = {"w": torch.zeros(2)}
    state = {k: v + bias for k, v in state.items()}
    counters = {"frames": 80, "updates": 1, "episodes": [0, 0]}
    save_checkpoint(path / "checkpoint.pt", agent="oi", config=config, model=state, optimizer={},
                    counters=counters)
    deployment = {"policy": "greedy", "greedy_termination": "loop_free", "rule": "by hand",
                  "validation": {"greedy": {}, "sampled": {}},
                  "checkpoint": {"frames": 80, "updates": 1}}
    (path / "deployment.json").write_text(json.dumps(deployment))
    return path


def test_ship_copies_the_weights_only_and_records_provenance(tmp_path: Path) -> None:
    run_dir = make_run_folder(tmp_path / "run")
    dest = tmp_path / "model"
    figures = {"reference": "frontier-gain-nodes", "episodes": 1, "paired_path_to_95": None}
    made = ship(run_dir, dest=dest, made_by="by hand", evaluation=figures, command="test",
                training={"labels": 12})
    assert sorted(p.name for p in dest.iterdir()) == sorted(
        [WEIGHTS_NAME, CONFIG_NAME, DEPLOYMENT_NAME, PROVENANCE_NAME])
    weights = torch.load(dest / WEIGHTS_NAME, weights_only=True)
    original = torch.load(run_dir / "checkpoint.pt", weights_only=True)["model"]
    assert set(weights) == set(original)  # the network's weights, no optimiser state
    assert all(torch.equal(weights[k], original[k]) for k in weights)
    assert json.loads((dest / CONFIG_NAME).read_text()) == json.loads((run_dir / "config.json").read_text())
    provenance = read_provenance(dest)
    assert set(provenance) >= PROVENANCE_FIELDS
    assert provenance["seed"] == 3 and provenance["made_by"] == "by hand"
    assert provenance["training"]["frames"] == 80 and provenance["training"]["options"] == "targets-2"
    assert provenance["training"]["labels"] == 12
    assert provenance["evaluation"] == figures and made == provenance
    with pytest.raises(ConfigError, match="compared with"):
        ship(run_dir, dest=dest, evaluation={"figure": 1.0})
    model, agent, run = load_explorer(dest)
    assert run.options == "targets-2" and agent.heads == "scored" and run.max_episode_steps == 0
    assert all(torch.equal(model.state_dict()[k], original[k]) for k in original)
    assert model_bytes(dest) < MAX_MODEL_BYTES


def test_a_run_naming_user_code_is_refused_in_one_line(tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    run_dir = make_run_folder(tmp_path / "run", options="mypackage.options:make")
    with pytest.raises(ConfigError, match=r"mypackage\.options:make.*built-in"):
        ship(run_dir, dest=tmp_path / "model")
    assert main(["ship", str(run_dir), "--houses", "0", "--out", str(tmp_path / "model")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "user code" in err and "Traceback" not in err
    assert not (tmp_path / "model").exists()


def test_a_run_on_a_map_file_is_refused(tmp_path: Path) -> None:
    from oi.envs.exploration.formats import write_houseexpo
    from oi.envs.exploration.generator import house_for_seed

    plan = tmp_path / "plan.json"
    write_houseexpo(house_for_seed(5), plan)
    run_dir = make_run_folder(tmp_path / "run", map_name=str(plan))
    with pytest.raises(ConfigError, match="map file"):
        ship(run_dir, dest=tmp_path / "model")


def test_an_interrupted_ship_leaves_the_last_good_model(tmp_path: Path,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    dest = tmp_path / "model"
    ship(make_run_folder(tmp_path / "first"), dest=dest, command="first")
    before = {p.name: p.read_bytes() for p in dest.iterdir()}
    second = make_run_folder(tmp_path / "second", bias=1.0)
    real = ship_module.write_json
    calls: list[Path] = []

    def failing(path: Any, obj: Any) -> None:  # dies after the weights and config are written
        calls.append(Path(path))
        if Path(path).name == DEPLOYMENT_NAME:
            raise KeyboardInterrupt
        real(path, obj)

    monkeypatch.setattr(ship_module, "write_json", failing)
    with pytest.raises(KeyboardInterrupt):
        ship(second, dest=dest, command="second")
    assert calls and {p.name: p.read_bytes() for p in dest.iterdir()} == before
    assert sorted(os.listdir(tmp_path)) == ["first", "model", "second"]  # no temporaries left
    monkeypatch.setattr(ship_module, "write_json", real)

    renames: list[tuple[str, str]] = []
    real_rename = os.rename

    def second_rename_fails(src: Any, dst: Any) -> None:  # the new model cannot take its place
        renames.append((str(src), str(dst)))
        if len(renames) == 2:
            raise OSError(28, "No space left on device")
        real_rename(src, dst)

    monkeypatch.setattr(ship_module.os, "rename", second_rename_fails)
    with pytest.raises(OSError):
        ship(second, dest=dest, command="second")
    monkeypatch.setattr(ship_module.os, "rename", real_rename)
    assert {p.name: p.read_bytes() for p in dest.iterdir()} == before  # the old one put back
    assert read_provenance(dest)["ship_command"] == "first"
    load_explorer(dest)
    ship(second, dest=dest, command="second")
    assert read_provenance(dest)["ship_command"] == "second"
    assert sorted(os.listdir(tmp_path)) == ["first", "model", "second"]


def test_a_file_that_differs_from_its_provenance_is_refused(tmp_path: Path) -> None:
    dest = tmp_path / "model"
    ship(make_run_folder(tmp_path / "run"), dest=dest)
    config = json.loads((dest / CONFIG_NAME).read_text())
    config["run"]["seed"] = 4
    (dest / CONFIG_NAME).write_text(json.dumps(config))
    with pytest.raises(CheckpointError, match="SHA-256"):
        load_explorer(dest)


class Payload:
    """Code a pickle would run on loading."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[Any, ...]:
        return (Path.touch, (self.marker,))


def test_weights_holding_code_are_refused_before_it_runs(tmp_path: Path) -> None:
    marker = tmp_path / "ran"
    torch.save({"w": torch.zeros(2), "x": Payload(marker)}, tmp_path / "weights.pt")
    with pytest.raises(CheckpointError, match="other than tensors"):
        load_state_dict(tmp_path / "weights.pt")
    assert not marker.exists()


@pytest.mark.parametrize("state, match", [
    ({"w": [1.0]}, "expected a plain tensor"),
    ({"w": torch.zeros(2, dtype=torch.int64)}, "floating point"),
    ({"w": torch.tensor([float("nan")])}, "NaN"),
    ({}, "state dict"),
    ([torch.zeros(1)], "state dict"),
])
def test_only_a_plain_dict_of_finite_tensors_is_weights(state: Any, match: str) -> None:
    with pytest.raises(CheckpointError, match=match):
        check_state_dict(state, "test")


def test_no_run_folder_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ship", str(tmp_path / "missing"), "--houses", "0", "--out", str(tmp_path / "m")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "does not exist" in err
