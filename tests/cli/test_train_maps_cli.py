"""``oi train exploration --maps generated|DIR``: a map per episode."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from oi.cli.main import main


@pytest.mark.parametrize("maps, says", [
    ("nowhere", "expected 'generated' or a folder of map files"),
])
def test_bad_maps_are_one_line_before_any_run_folder(maps: str, says: str, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "runs"
    assert main(["train", "exploration", "--maps", maps, "--frames", "10", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and says in err
    assert not out.exists() or not any(out.iterdir())


def test_maps_of_another_environment_are_refused(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["train", "exploration", "--maps", "generated", "--env", "CartPole-v1", "--frames", "10",
                 "--out", str(tmp_path)]) == 2
    assert "--maps is a setting of oi/Exploration-v0" in capsys.readouterr().err


def test_generated_maps_are_recorded_in_the_run(tmp_path: Path) -> None:
    out = tmp_path / "runs"
    assert main(["train", "exploration", "--agent", "oi", "--options", "targets-2", "--heads", "scored",
                 "--maps", "generated", "--workers", "2", "--threads", "1", "--frames", "20",
                 "--rollout-steps", "5", "--out", str(out), "--no-progress",
                 "--validation-starts", "0"]) == 0
    (run,) = out.iterdir()
    config = json.loads((run / "config.json").read_text())
    assert config["run"]["env_kwargs"]["maps"] == "generated"
