"""Atomic writes leave the last good file when a write is interrupted."""

import errno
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


def test_a_failed_write_names_the_file_asked_for_not_the_temporary(tmp_path, monkeypatch):
    import oi.utils.atomic as atomic

    target = tmp_path / "table1.json"

    def full_disk(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(atomic.os, "fsync", full_disk)
    with pytest.raises(OSError, match="No space left") as err:
        write_json(target, {"a": 1})
    assert err.value.filename == str(target) and err.value.errno == errno.ENOSPC
    assert list(tmp_path.iterdir()) == []  # no temporary left behind
    monkeypatch.undo()

    def denied(*args, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied", str(tmp_path / ".table1.json.x.tmp"))

    monkeypatch.setattr(atomic.tempfile, "mkstemp", denied)
    with pytest.raises(PermissionError) as err:
        write_json(target, {"a": 1})
    assert err.value.filename == str(target)


def test_the_command_line_names_the_target(tmp_path, monkeypatch, capsys):
    import oi.utils.atomic as atomic
    from oi.cli.main import main

    real = atomic.tempfile.mkstemp

    def denied(*args, **kwargs):  # the write fails (the check before the work passed)
        if kwargs.get("prefix", "").startswith(".sweep.json"):
            raise PermissionError(errno.EACCES, "Permission denied", "/somewhere/.x.tmp")
        return real(*args, **kwargs)

    out = tmp_path / "sweep.json"
    monkeypatch.setattr(atomic.tempfile, "mkstemp", denied)
    assert main(["sweep", "fourrooms", "--method", "noint", "--grid", "lr_meta=5", "--runs", "1",
                 "--episodes", "2", "--jobs", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"cannot use {str(out)!r}: Permission denied" in err and ".tmp" not in err


def _dead_pid():
    import subprocess
    import sys

    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid  # reaped: no process has this number now (short of a wrap-around)


def test_temporaries_name_their_process_and_a_killed_writers_are_removed_by_the_next_write(tmp_path):
    import oi.utils.atomic as atomic

    seen = []
    real = atomic.tempfile.mkstemp

    def spy(*args, **kwargs):
        fd, name = real(*args, **kwargs)
        seen.append(os.path.basename(name))
        return fd, name

    atomic.tempfile.mkstemp, before = spy, atomic.tempfile.mkstemp
    try:
        write_json(tmp_path / "table1.json", {"a": 1})
    finally:
        atomic.tempfile.mkstemp = before
    assert atomic.TEMPORARY.match(seen[0])["pid"] == str(os.getpid())
    assert atomic.TEMPORARY.match(seen[0])["name"] == "table1.json"

    dead = tmp_path / f".table1.json.oi-{_dead_pid()}-abcd1234.tmp"
    mine = tmp_path / f".table1.json.oi-{os.getpid()}-abcd1234.tmp"  # this process: in progress
    parent = tmp_path / f".table1.json.oi-{os.getppid()}-abcd1234.tmp"  # a live writer
    reused = tmp_path / f".table1.json.oi-{os.getppid()}-efgh5678.tmp"  # written before it started
    legacy_old = tmp_path / ".table1.json.k2j4h6g8.tmp"  # an older oi's, from before this process
    legacy_new = tmp_path / ".table1.json.z9y8x7w6.tmp"  # possibly being written now
    other = tmp_path / f".fig3.png.oi-{_dead_pid()}-abcd1234.tmp"  # another file's: not this write's
    strangers = [tmp_path / ".notes.tmp", tmp_path / "table1.json.tmp", tmp_path / ".table1.json.x.tmp"]
    for p in (dead, mine, parent, reused, legacy_old, legacy_new, other, *strangers):
        p.write_text("half")
    for p in (reused, legacy_old):
        os.utime(p, (0, 0))
    write_json(tmp_path / "table1.json", {"a": 2})
    left = {p.name for p in tmp_path.iterdir()}
    assert dead.name not in left and reused.name not in left and legacy_old.name not in left
    assert {mine.name, parent.name, legacy_new.name, other.name, *(s.name for s in strangers)} <= left
    # a folder's stale temporaries of every name (what a reproduce command does when it starts)
    removed = atomic.clean_stale_temporaries(tmp_path)
    assert [p.name for p in removed] == [other.name]


def test_process_start_time_is_that_of_the_process():
    import time

    from oi.utils.atomic import process_start_time

    started = process_start_time(os.getpid())
    if started is None:
        pytest.skip("no /proc here")
    assert time.time() - 3600 < started <= time.time() + 2
    assert process_start_time(_dead_pid()) is None
