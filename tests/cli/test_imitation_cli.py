"""``oi train explorer-imitation`` and ``oi reproduce imitation``: the defaults their help texts
name are the config's, and bad values are one line and exit code 2, before any file is written."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest

from oi.cli.imitation import _IMITATION_FLAGS, _LOSS_FLAGS
from oi.cli.main import main
from oi.runners.imitation import ImitationConfig


@pytest.mark.parametrize("flag", sorted({**_IMITATION_FLAGS, **_LOSS_FLAGS}))
def test_help_names_the_configs_default(flag: str) -> None:
    field, _, text = {**_IMITATION_FLAGS, **_LOSS_FLAGS}[flag]
    config = ImitationConfig()
    default = getattr(config.loss if flag in _LOSS_FLAGS else config, field)
    named = re.search(r"\(([^()]*)\)$", text)
    assert named is not None, text
    value = named.group(1)
    if isinstance(default, str):
        assert value == default
    else:
        assert float(value) == float(default)


def _run(argv: list[str]) -> int:
    try:
        return main(argv)
    except SystemExit as stop:  # argparse's refusals
        return int(stop.code or 0)


@pytest.mark.parametrize("argv, says", [
    (["--houses", "0"], "--houses"),
    (["--reward", "area"], "--reward"),
    (["--mid-route-rate", "3"], "mid_route_rate"),
    (["--observation", "pixels"], "pixels"),
    (["--temperature", "0"], "temperature"),
    (["--target", "argmax"], "--target"),
])
def test_bad_values_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str],
                                 says: str) -> None:
    out = tmp_path / "run"
    code = _run(["train", "explorer-imitation", "--out", str(out), "--no-progress", *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and says in err[0]
    assert not out.exists()


def test_reproduce_refuses_a_bad_value_before_any_work(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    code = _run(["reproduce", "imitation", "--size", "small", "--fine-tune-reward", "area",
                 "--out", str(tmp_path / "r"), "--no-progress"])
    assert code == 2 and "--fine-tune-reward" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_configs_round_trip_through_json() -> None:
    import json

    config = dataclasses.replace(ImitationConfig(), houses=3)
    again = ImitationConfig(**json.loads(json.dumps(config.to_dict())))
    assert again == config
