"""Result folders say whether they are complete: complete.json, written last, lists each file
written with its size and hash; a folder without it, or whose files differ, is incomplete."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from oi.utils.atomic import write_json, write_text
from oi.utils.results import MANIFEST, IncompleteResultsError, check_results, file_digest, result_folder


def test_the_manifest_lists_what_was_written_and_is_written_last(tmp_path: Path) -> None:
    out = tmp_path / "out"
    with result_folder(out, command="oi reproduce x", arguments={"runs": 3, "path": tmp_path}):
        write_json(out / "table1.json", {"a": 1})
        assert not (out / MANIFEST).exists()
        write_text(out / "sub" / "curves.csv", "x\n1\n")
        write_text(tmp_path / "elsewhere.txt", "not in the folder")
        write_json(out / "table1.json", {"a": 2})  # listed once, as it ends
    doc = check_results(out)
    assert doc["command"] == "oi reproduce x" and doc["arguments"] == {"runs": 3, "path": str(tmp_path)}
    assert doc["files"] == {
        "sub/curves.csv": {"bytes": 4, "sha256": file_digest(out / "sub" / "curves.csv")},
        "table1.json": {"bytes": (out / "table1.json").stat().st_size,
                        "sha256": file_digest(out / "table1.json")},
    }


def test_incomplete_without_its_manifest_or_with_a_changed_or_missing_file(tmp_path: Path) -> None:
    with pytest.raises(IncompleteResultsError, match="does not exist"):
        check_results(tmp_path / "none")
    with pytest.raises(RuntimeError), result_folder(tmp_path, command="oi reproduce x"):
        write_json(tmp_path / "table1.json", {"a": 1})
        raise RuntimeError("killed")
    with pytest.raises(IncompleteResultsError, match=f"is incomplete: it has no {MANIFEST}"):
        check_results(tmp_path)
    with result_folder(tmp_path, command="oi reproduce x") as results:
        write_json(tmp_path / "fig.json", {"a": 1})
        results.succeeded = False  # the command failed: no manifest
    assert not (tmp_path / MANIFEST).exists()
    with result_folder(tmp_path, command="oi reproduce x"):
        write_json(tmp_path / "table1.json", {"a": 1})
        write_json(tmp_path / "fig.json", {"a": 1})
    check_results(tmp_path)
    write_json(tmp_path / "table1.json", {"a": 3})
    with pytest.raises(IncompleteResultsError, match=r"table1\.json changed after oi reproduce x"):
        check_results(tmp_path)
    write_json(tmp_path / "table1.json", {"a": 1})
    check_results(tmp_path)
    (tmp_path / "fig.json").unlink()
    with pytest.raises(IncompleteResultsError, match=r"fig\.json is missing"):
        check_results(tmp_path)
    (tmp_path / MANIFEST).write_text("{")
    with pytest.raises(IncompleteResultsError, match="cannot be read"):
        check_results(tmp_path)


def test_a_rerun_removes_the_old_manifest_at_its_first_write(tmp_path: Path) -> None:
    with result_folder(tmp_path, command="first"):
        write_json(tmp_path / "a.json", [1])
    with pytest.raises(RuntimeError), result_folder(tmp_path, command="second"):
        assert (tmp_path / MANIFEST).exists()  # nothing rewritten yet: still the first's set
        write_json(tmp_path / "b.json", [2])
        assert not (tmp_path / MANIFEST).exists()
        raise RuntimeError("killed")
    assert json.loads((tmp_path / "a.json").read_text()) == [1]
    with pytest.raises(IncompleteResultsError):
        check_results(tmp_path)
