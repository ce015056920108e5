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


def test_stages_runs_the_imitation_stages_at_the_same_size_and_prints_their_table(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    import oi.experiments.studies.explorer as explorer_study
    import oi.experiments.studies.imitation as imitation_study

    calls: list[tuple[object, str]] = []
    monkeypatch.setattr(explorer_study, "reproduce_explorer", lambda settings, out, show_progress: {})
    monkeypatch.setattr(explorer_study, "format_table", lambda summary: "EXPLORER TABLE")

    def fake_imitation(experiment: object, out: str, **kwargs: object) -> dict[str, object]:
        calls.append((experiment, out))
        return {"evaluation": {}}

    monkeypatch.setattr(imitation_study, "reproduce_imitation", fake_imitation)
    monkeypatch.setattr(imitation_study, "format_tables", lambda summary: f"STAGE TABLE {sorted(summary)}")
    out = tmp_path / "run"
    assert main(["reproduce", "explorer", "--size", "small", "--out", str(out), "--no-progress"]) == 0
    assert calls == [] and "STAGE TABLE" not in capsys.readouterr().out
    assert main(["reproduce", "explorer", "--size", "small", "--out", str(out), "--no-progress",
                 "--stages"]) == 0
    printed = capsys.readouterr().out
    assert "EXPLORER TABLE" in printed and "STAGE TABLE ['evaluation']" in printed
    assert len(calls) == 1 and calls[0][1] == str(out / "stages")
    assert calls[0][0] == imitation_study.SIZES["small"]
