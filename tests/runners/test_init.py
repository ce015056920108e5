"""A run started from another run's weights (``RunConfig.init``, ``--init``): the weights are
loaded weights-only, and a network of another kind is refused, naming the difference."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import torch

from deep_helpers import small_run
from oi.agents.deep.config import RunConfig, agent_config
from oi.agents.deep.network import build_network
from oi.errors import CheckpointError
from oi.runners.checkpoint import save_checkpoint
from oi.runners.envs import network_spec
from oi.runners.run_folder import config_document, init_weights
from oi.runners.train import train


def _source(tmp_path: Path, agent: object, run: RunConfig) -> tuple[Path, dict[str, torch.Tensor]]:
    torch.manual_seed(7)
    model = build_network(agent, *network_spec(run, options=True, features=agent.uses_features))  # type: ignore[attr-defined]
    folder = tmp_path / "source"
    folder.mkdir()
    document = config_document(agent, run)  # type: ignore[arg-type]
    save_checkpoint(folder / "checkpoint.pt", agent="oi", config=document, model=model.state_dict(),
                    optimizer={}, counters={"frames": 0, "updates": 0, "episodes": [0]})
    return folder, model.state_dict()


def _scored() -> tuple[object, RunConfig]:
    return agent_config("oi", heads="scored", score_hidden=8), small_run(options="targets-2")


def test_init_loads_the_weights_from_a_folder_or_a_file(tmp_path: Path) -> None:
    agent, run = _scored()
    folder, weights = _source(tmp_path, agent, run)
    for where in (folder, folder / "checkpoint.pt"):
        mine = dataclasses.replace(run, init=str(where))
        torch.manual_seed(0)
        model = build_network(agent, *network_spec(mine, options=True, features=True))
        init_weights(model, agent, mine)  # type: ignore[arg-type]
        assert all(torch.equal(model.state_dict()[k], weights[k]) for k in weights)


@pytest.mark.parametrize("change, named", [
    ({"agent": {"heads": "per_option"}}, "heads"),
    ({"agent": {"score_hidden": 16}}, "score_hidden"),
    ({"run": {"options": "targets-3"}}, "options"),
    ({"run": {"env_kwargs": {"observation": "paper+trail"}}}, "observation"),
])
def test_a_network_of_another_kind_is_refused(tmp_path: Path, change: dict, named: str) -> None:
    agent, run = _scored()
    folder, _ = _source(tmp_path, agent, run)
    mine_agent = dataclasses.replace(agent, **change.get("agent", {}))  # type: ignore[type-var]
    mine_run = dataclasses.replace(run, init=str(folder), **change.get("run", {}))
    spec = network_spec(mine_run, options=True, features=mine_agent.uses_features)
    model = build_network(mine_agent, *spec)
    with pytest.raises(CheckpointError, match=named):
        init_weights(model, mine_agent, mine_run)


def test_a_missing_or_foreign_init_is_refused(tmp_path: Path) -> None:
    agent, run = _scored()
    model = build_network(agent, *network_spec(run, options=True, features=True))
    with pytest.raises(CheckpointError, match="no checkpoint"):
        init_weights(model, agent, dataclasses.replace(run, init=str(tmp_path / "nowhere")))  # type: ignore[arg-type]
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="cannot read"):
        init_weights(model, agent, dataclasses.replace(run, init=str(tmp_path / "junk.pt")))  # type: ignore[arg-type]


def test_train_starts_from_init_and_refuses_a_bad_one_before_a_folder(tmp_path: Path) -> None:
    agent, run = _scored()
    folder, weights = _source(tmp_path, agent, run)
    started = dataclasses.replace(run, init=str(folder), total_frames=40, workers=2)
    created, counters = train(agent, started, tmp_path / "runs", show_progress=False, tensorboard=False)  # type: ignore[arg-type]
    assert counters["frames"] >= 40
    after = torch.load(created.checkpoint, weights_only=True)["model"]
    # a few small Adam steps from the source, far from a fresh initialisation
    torch.manual_seed(run.seed)
    fresh = build_network(agent, *network_spec(run, options=True, features=True)).state_dict()
    key = "torso.fc.0.weight"
    assert (after[key] - weights[key]).abs().max() < 0.01 < (fresh[key] - weights[key]).abs().max()
    bad = dataclasses.replace(started, options="targets-3")
    with pytest.raises(CheckpointError, match="options"):
        train(agent, bad, tmp_path / "refused", show_progress=False)  # type: ignore[arg-type]
    assert not (tmp_path / "refused").exists()


def test_cli_init_mismatch_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from oi.cli.main import main

    code = main(["train", "exploration", "--map", "small", "--frames", "10", "--workers", "1",
                 "--init", str(tmp_path / "nowhere"), "--out", str(tmp_path / "runs"), "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "no checkpoint" in err[0]
