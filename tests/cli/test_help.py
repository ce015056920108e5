"""Every ``--help`` of the ``oi`` command prints, from the top level down, and reads as written."""

from __future__ import annotations

import argparse

import pytest

from oi.cli.main import build_parser, main


def _parsers(parser: argparse.ArgumentParser, prefix: tuple[str, ...] = ()):
    yield prefix, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _parsers(sub, (*prefix, name))


COMMANDS = [words for words, _ in _parsers(build_parser())]


def test_the_walk_finds_the_top_level_and_the_nested_commands() -> None:
    assert () in COMMANDS and ("sweep",) in COMMANDS and ("sweep", "file") in COMMANDS
    assert len(COMMANDS) > 25


@pytest.mark.parametrize("words", COMMANDS, ids=lambda w: " ".join(w) or "oi")
def test_every_help_prints_and_shows_percent_signs_as_written(
    words: tuple[str, ...], capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as stop:
        main([*words, "--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: oi")
    assert "%%" not in out and "%(" not in out


def test_the_sweep_group_help_says_95_percent(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "95% CI" in capsys.readouterr().out
