"""The map reader refuses, naming the file and the limit, what would crash it or cost minutes and
hundreds of MB: deep JSON, directories, oversized rasters, contours and files."""

from __future__ import annotations

import json
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest

from oi.envs.exploration import formats
from oi.envs.exploration.floorplan import MAX_CROSSINGS, MAX_MAP_PIXELS
from oi.envs.exploration.formats import read_houseexpo, read_map_file
from oi.errors import MapError


def test_deeply_nested_json_is_a_map_error_naming_the_file(tmp_path: Path) -> None:
    path = tmp_path / "deep.json"
    path.write_text("[" * 100_000)
    for read in (read_map_file, read_houseexpo):
        with pytest.raises(MapError, match=r"deep\.json: the JSON nests too deeply"):
            read(path)


def test_every_caller_gets_the_map_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import gymnasium as gym

    import oi  # noqa: F401  (registers the environments)
    from oi.cli.main import main

    path = tmp_path / "deep.json"
    path.write_text('{"verts": ' + "[" * 100_000)
    with pytest.raises(MapError, match=r"deep\.json"):
        gym.make("oi/Exploration-v0", map_name=str(path))
    assert main(["explore", "--map", str(path), "--max-steps", "1"]) == 2
    err = capsys.readouterr().err
    assert "deep.json: the JSON nests too deeply" in err and len(err.splitlines()) == 1


def test_a_directory_is_named_a_directory(tmp_path: Path) -> None:
    folder = tmp_path / "x.json"
    folder.mkdir()
    with pytest.raises(MapError, match=r"x\.json: is a directory; expected a map file"):
        read_map_file(folder)
    with pytest.raises(MapError, match="no such map file"):
        read_map_file(tmp_path / "absent.json")


def _png_header(width: int, height: int) -> bytes:
    """A PNG declaring a size, with no pixel data (a few dozen bytes)."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", width, height, 1, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", b"") + chunk(b"IEND", b"")


def test_an_image_of_too_many_pixels_is_refused_from_its_header(tmp_path: Path) -> None:
    path = tmp_path / "photo.png"
    path.write_bytes(_png_header(4000, 3000))  # each side within 4096, 12 M pixels in all
    with pytest.raises(MapError, match=rf"photo\.png: field 'image size'.*{MAX_MAP_PIXELS:,} pixels"):
        read_map_file(path)


def test_a_contour_of_too_many_pixels_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "hall.json"
    path.write_text(json.dumps({"verts": [[0, 0], [250, 0], [250, 250], [0, 250]]}))
    with pytest.raises(MapError, match=rf"hall\.json: field 'verts'.*{MAX_MAP_PIXELS:,} pixels"):
        read_map_file(path)


def test_a_contour_crossing_the_rows_too_often_is_refused(tmp_path: Path) -> None:
    # 98,000 points zigzagging 2.6 m (42 rows) on a 127 m square: ~4.1 M crossings.
    n = 98_000
    xs = np.linspace(0.0, 127.0, n)
    ys = np.where(np.arange(n) % 2 == 0, 0.0, 2.6)
    verts = [[float(x), float(y)] for x, y in zip(xs, ys, strict=True)] + [[127, 127], [0, 127]]
    path = tmp_path / "comb.json"
    path.write_text(json.dumps({"verts": verts}))
    with pytest.raises(MapError, match=rf"comb\.json: field 'verts'.*limit is {MAX_CROSSINGS}"):
        read_map_file(path)


def test_a_file_beyond_the_size_limit_is_refused_unread(tmp_path: Path,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "big.txt"
    path.write_text("." * 100 + "\n")
    monkeypatch.setattr(formats, "MAX_MAP_FILE_BYTES", 50)
    with pytest.raises(MapError, match=r"big\.txt: the file has 101 bytes; the limit .* is 50"):
        read_map_file(path)


@pytest.mark.parametrize(("verts", "edges"), [
    ([[0, 0], [6, 6], [6, 0], [0, 6]], "edge 0 from point 0 to 1 meets edge 2"),  # a bow tie
    ([[0, 0], [6, 0], [6, 3], [3, 3], [3, 0], [1, 0], [1, 5], [0, 5]], "edge 0 from point 0"),  # overlap
    ([[0, 0], [6, 0], [3, 0], [3, 4]], "edge 0 from point 0 to 1 meets edge 1"),  # folds back
])
def test_a_contour_that_crosses_itself_is_refused(tmp_path: Path, verts: list, edges: str) -> None:
    path = tmp_path / "knot.json"
    path.write_text(json.dumps({"verts": verts}))
    with pytest.raises(MapError, match=r"knot\.json: field 'verts': the contour crosses itself") as err:
        read_map_file(path)
    assert edges in str(err.value)


def test_simple_contours_are_not_called_crossing() -> None:
    from oi.envs.exploration.builtin import BUILTIN_MAPS, builtin_layout
    from oi.envs.exploration.formats import first_self_intersection
    from oi.envs.exploration.generator import house_for_seed

    layouts = [builtin_layout(name) for name in BUILTIN_MAPS]
    layouts += [house_for_seed(seed) for seed in (*range(40), *range(1_000_000, 1_000_010))]
    assert all(first_self_intersection(layout.verts) is None for layout in layouts)
    circle = np.linspace(0, 2 * np.pi, 20_000, endpoint=False)
    assert first_self_intersection(np.c_[np.cos(circle), np.sin(circle)] * 50) is None
    closed = [[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]]  # the first point repeated at the end
    assert first_self_intersection(np.array(closed, float)) is None


def test_inverted_boxes_are_refused(tmp_path: Path) -> None:
    square = [[0, 0], [6, 0], [6, 6], [0, 6]]
    path = tmp_path / "box.json"
    path.write_text(json.dumps({"verts": square, "bbox": {"min": [6, 6], "max": [0, 0]}}))
    with pytest.raises(MapError, match=r"box\.json: field 'bbox' has min \[6.0, 6.0\] beyond max"):
        read_map_file(path)
    path.write_text(json.dumps({"verts": square, "room_category": {"kitchen": [[4, 0, 1, 3]]}}))
    with pytest.raises(MapError, match=r"'room_category': entry 'kitchen' holds the box \[4, 0, 1, 3\]"):
        read_map_file(path)
    path.write_text(json.dumps({"verts": square, "bbox": {"min": [0, 0], "max": [6, 6]},
                                "room_num": np.int64(2).item()}))
    assert read_map_file(path).occupied.any()
