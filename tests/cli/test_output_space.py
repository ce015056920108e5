"""A full disk is refused before the work, not after it (the write probe alone passes on a full
disk: creating an empty file needs no free block). Each command compares the free space with
an estimate of what it writes."""

from __future__ import annotations

from collections import namedtuple
from pathlib import Path

import pytest

from oi.cli import common
from oi.cli.main import main
from oi.errors import ConfigError

Usage = namedtuple("Usage", "total used free")


@pytest.mark.parametrize("argv", [
    ["reproduce", "fourrooms", "--runs", "2", "--episodes", "10", "--out", "{tmp}/out"],
    ["train", "fourrooms", "--episodes", "10", "--save", "{tmp}/agent.npz"],
    ["train", "exploration", "--frames", "100", "--out", "{tmp}/runs"],
    ["explore", "--out", "{tmp}/episodes.json"],
    ["generate-map", "--out", "{tmp}/house.json"],
])
def test_a_full_disk_is_refused_before_any_work(argv: list[str], tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str],
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(common.shutil, "disk_usage", lambda _: Usage(10**9, 10**9 - 4096, 4096))
    assert main([a.format(tmp=tmp_path) for a in argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "the disk has 0 MiB free" in err[0] and "writes up to about" in err[0]
    assert list(tmp_path.iterdir()) == []


def test_the_estimate_grows_with_what_is_written(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(common.shutil, "disk_usage", lambda _: Usage(10**12, 0, 40 * 1024**2))
    common.check_output_dir(str(tmp_path))  # 40 MiB free: a table and its figures fit
    with pytest.raises(ConfigError, match="writes up to about 64 MiB"):
        common.check_output_dir(str(tmp_path), need=common.DEEP_RUN_BYTES)
