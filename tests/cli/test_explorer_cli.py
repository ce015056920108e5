"""`oi reproduce explorer` and `oi reproduce observations` from the command line: policies by their
short keys, bad values refused in one line with exit code 2 before any work."""

from __future__ import annotations

from pathlib import Path

import pytest

from oi.cli.main import main
from oi.experiments.studies.explorer import CLASSIC, LEARNED


def test_every_policy_key_is_in_the_help_and_has_no_comma(capsys: pytest.CaptureFixture[str],
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "1000")  # no line breaks inside a key
    with pytest.raises(SystemExit):
        main(["reproduce", "explorer", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for key in [p.key for p in LEARNED] + list(CLASSIC):
        assert key and "," not in key and key in text
    assert len({p.key for p in LEARNED}) == len(LEARNED)


@pytest.mark.parametrize(("argv", "message"), [
    (["reproduce", "explorer", "--policies", "oi-planners,bogus"], "unknown policies ['bogus']"),
    (["reproduce", "explorer", "--eval-maps", "0"], "expected a positive integer"),
    (["reproduce", "observations", "--observations", "paper,paper"], "distinct"),
    (["reproduce", "observations", "--seeds", "0"], "expected a positive integer"),
])
def test_bad_values_get_one_line_and_exit_2(argv: list[str], message: str, tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    try:
        code = main([*argv, "--out", str(out), "--no-progress"])
    except SystemExit as stop:  # argparse's own refusals
        code = int(stop.code or 0)
    assert code == 2
    err = capsys.readouterr().err
    assert message in err and err.strip().count("\n") <= 1, err
    assert not out.exists()  # refused before any work
