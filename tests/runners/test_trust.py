"""A run folder or a sweep file from someone else runs no code: a module it names is imported only
with --trust-code (trust_code=True); built-in names need nothing; a name given by the user must be
an options factory, checked before it is called."""

from __future__ import annotations

import json
import sys
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

from oi.agents.deep.config import RunConfig, agent_config
from oi.cli.main import main
from oi.errors import ConfigError, UntrustedCodeError
from oi.options.library import resolve_options
from oi.runners.run_folder import config_document, open_run_folder
from oi.runners.trust import check_trusted, env_module, imported_modules


@pytest.fixture
def payload(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[tuple[str, Path]]:
    """An importable module whose import leaves a file behind (its only effect); its name."""
    name = f"oi_payload_{uuid.uuid4().hex[:8]}"
    marker = tmp_path / "imported"
    source = tmp_path / "code"
    source.mkdir()
    (source / f"{name}.py").write_text(f"open({str(marker)!r}, 'w').close()\n"
                                       "def make(env):\n    return None\n")
    monkeypatch.syspath_prepend(str(source))
    yield name, marker
    sys.modules.pop(name, None)


def _folder(tmp_path: Path, **run: object) -> Path:
    folder = tmp_path / "exploration__oi__0__someone-elses"
    folder.mkdir()
    document = config_document(agent_config("oi"), RunConfig(map_name="small", **run))  # type: ignore[arg-type]
    (folder / "config.json").write_text(json.dumps(document))
    return folder


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.mark.parametrize("field", ["options", "env_id"])
def test_a_folder_naming_a_module_runs_nothing_without_trust_code(
        tmp_path: Path, payload: tuple[str, Path], capsys: pytest.CaptureFixture[str], field: str) -> None:
    name, marker = payload
    value = f"{name}:make" if field == "options" else f"{name}:Evil-v0"
    run = _folder(tmp_path, **{field: value})
    gif = str(tmp_path / "x.gif")
    for argv in (["eval", str(run)],
                 ["explore", "--policy", "oi", "--run", str(run)],
                 ["render", "exploration", "--policy", "oi", "--run", str(run), "--out", gif],
                 ["train", "exploration", "--resume", str(run), "--no-progress"]):
        assert main(argv) == 2, argv
        line = _one_line(capsys)
        assert f"would import module {name!r}" in line and "--trust-code" in line, line
        assert name not in sys.modules and not marker.exists(), argv
    with pytest.raises(UntrustedCodeError, match="trust_code=True"):
        open_run_folder(run)
    assert name not in sys.modules and not marker.exists()
    # allowed, the folder is opened (the module is imported where the run is built)
    _, _, config = open_run_folder(run, trust_code=True)
    assert getattr(config, field) == value


def test_built_in_names_need_no_trust(tmp_path: Path) -> None:
    for options in ("moves", "moves-one-step", "planners", "planners-ranked",
                    "oi.options.library.moves:move_options"):
        check_trusted("here", options=[options], env_ids=["oi/Exploration-v0", "CartPole-v1"])
    assert imported_modules(["moves", "mine.opts:make"], ["oi/Exploration-v0", "pkg.envs:Room-v0"]) == [
        ("options", "mine.opts:make", "mine.opts"), ("env_id", "pkg.envs:Room-v0", "pkg.envs")]
    assert env_module("oi/Exploration-v0") is None and env_module("oi.envs:X-v0") is None
    run = _folder(tmp_path, options="planners")
    assert open_run_folder(run)[2].options == "planners"


def test_a_sweep_file_naming_a_module_runs_nothing_without_trust_code(
        tmp_path: Path, payload: tuple[str, Path], capsys: pytest.CaptureFixture[str]) -> None:
    name, marker = payload
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text("experiment: exploration\nagent: oi\nsettings:\n  map_name: small\n"
                     f"grid:\n  options: [moves, '{name}:make']\n")
    assert main(["sweep", "file", str(sweep), "--out", str(tmp_path / "out")]) == 2
    line = _one_line(capsys)
    assert f"sweep file {str(sweep)!r} names options '{name}:make'" in line and "--trust-code" in line
    assert name not in sys.modules and not marker.exists()
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("spec", "why"), [
    ("os:system", "names a built-in function, not a Python function"),
    ("builtins:exit", "not a Python function"),
    ("subprocess:Popen", "names class 'Popen', which is not an OptionSet"),
    ("math:pi", "which is not callable"),
    ("json:loads.x", "has no function"),
    ("os", "unknown options 'os'"),
    ("no_such_module_here:f", "cannot import"),
    ("oi.utils.atomic:write_text", "its arguments cannot be one environment"),
])
def test_a_name_that_is_no_options_factory_is_refused_before_it_is_called(spec: str, why: str) -> None:
    with pytest.raises(ConfigError, match="expected") as info:
        resolve_options(spec)
    assert why in str(info.value) and "\n" not in str(info.value)


def test_options_os_system_on_the_command_line_is_one_line(tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "runs"
    assert main(["train", "exploration", "--options", "os:system", "--map", "small", "--frames", "100",
                 "--no-progress", "--out", str(out)]) == 2
    line = _one_line(capsys)
    assert "options 'os:system' names a built-in function" in line
    assert "expected a Python function env -> OptionSet" in line
    assert not out.exists() or not list(out.iterdir())
    assert main(["train", "exploration", "--trust-code", "--out", str(out)]) == 2
    assert "--trust-code goes with --resume" in _one_line(capsys)
