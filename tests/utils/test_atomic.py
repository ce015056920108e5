"""Atomic writes leave the last good file when a write is interrupted."""

import os

import pytest

from oi.utils.atomic import atomic_open, write_json


def test_interrupted_write_keeps_the_previous_file(tmp_path):
    path = tmp_path / "result.json"
    write_json(path, {"a": 1})
    with pytest.raises(RuntimeError), atomic_open(path) as handle:
        handle.write('{"half":')
        raise RuntimeError("killed")
    assert path.read_text() == '{\n  "a": 1\n}\n'
    assert [p.name for p in tmp_path.iterdir()] == ["result.json"]  # no temporary left


def test_written_files_have_ordinary_permissions(tmp_path):
    path = tmp_path / "x.json"
    write_json(path, [1])
    mask = os.umask(0)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask
