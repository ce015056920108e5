"""Map files and generated houses: rasterising, round trips, and clear errors on malformed input."""

from __future__ import annotations

import json
import struct
import tracemalloc
import warnings
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from oi.envs.exploration import BUILTIN_MAPS, DEFAULT_MAP, LARGE_MAP
from oi.envs.exploration.builtin import builtin_layout
from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.floorplan import MAX_MAP_SIDE, MAX_VERTS, HouseLayout, rasterise
from oi.envs.exploration.formats import (
    read_houseexpo,
    read_map_file,
    read_occupancy_image,
    read_text_grid,
    write_houseexpo,
)
from oi.envs.exploration.generator import (
    LARGE_HOUSES,
    HouseSpec,
    generate_house,
    generate_parts,
    house_for_seed,
    house_layout,
    house_parts_for_seed,
)
from oi.errors import ConfigError, MapError
from oi.planning.kernels import label_components


def _write(tmp_path: Path, name: str, content: object) -> Path:
    path = tmp_path / name
    path.write_text(content if isinstance(content, str) else json.dumps(content))
    return path


def test_rasterise_a_worked_square_and_l_shape() -> None:
    square = HouseLayout(verts=np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float), id="sq")
    plan = rasterise(square, resolution=4, border=2)
    assert plan.shape == (8, 8)
    assert (~plan.occupied).sum() == 16
    assert not plan.occupied[2:6, 2:6].any() and plan.occupied[:2].all()
    ell = HouseLayout(verts=np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], float), id="ell")
    plan = rasterise(ell, resolution=8, border=1)
    assert (~plan.occupied).sum() == 3 * 64  # three square metres
    assert plan.occupied[1 + 12, 1 + 12]  # the notch is obstacle
    assert plan.free_area_m2 == pytest.approx(3.0)


def test_generated_house_is_deterministic_connected_and_one_contour() -> None:
    spec = HouseSpec(width=12, height=9, n_rooms=5)
    a, b = generate_house(spec, 4), generate_house(spec, 4)
    np.testing.assert_array_equal(a.verts, b.verts)
    assert not np.array_equal(a.verts, generate_house(spec, 5).verts)
    assert a.room_num == 5 and "hallway" in a.room_category
    plan = rasterise(a)
    _, sizes = label_components(~plan.occupied)
    assert sizes.size == 1  # one free region: every room reachable through doors
    assert 0.75 * 12 * 9 < plan.free_area_m2 < 12 * 9


def test_a_house_s_parts_are_its_layout() -> None:
    spec = HouseSpec(width=12, height=9, n_rooms=5)
    parts = generate_parts(spec, 4)
    assert len(parts.rooms) == len(parts.kinds) == 5 and len(parts.doors) == 4
    np.testing.assert_array_equal(house_layout(parts, "x").verts, generate_house(spec, 4).verts)
    for seed, dist in ((3, None), (2_000_001, LARGE_HOUSES)):
        a, b = house_layout(house_parts_for_seed(seed, dist), "x"), house_for_seed(seed, dist)
        np.testing.assert_array_equal(a.verts, b.verts)
        assert a.room_category == b.room_category


def test_houseexpo_round_trip(tmp_path: Path) -> None:
    layout = builtin_layout(DEFAULT_MAP)
    path = tmp_path / "apartment.json"
    write_houseexpo(layout, path)
    data = json.loads(path.read_text())
    assert set(data) == {"id", "room_num", "bbox", "room_category", "verts"}
    back = read_houseexpo(path)
    np.testing.assert_array_equal(back.verts, layout.verts)
    assert (back.id, back.room_num, back.bbox) == (layout.id, layout.room_num, layout.bbox)
    assert back.room_category == layout.room_category
    np.testing.assert_array_equal(rasterise(back).occupied, rasterise(layout).occupied)
    env = ExplorationEnv(map_name=str(path))
    _, info = env.reset(seed=0)
    assert env.world.plan.shape == rasterise(layout).shape and info["coverage"] > 0


def test_png_and_text_grids(tmp_path: Path) -> None:
    free = np.zeros((30, 40), dtype=bool)
    free[3:27, 3:37] = True
    free[3:27, 20] = False
    free[14:20, 20] = True  # a door
    Image.fromarray(np.where(free, 255, 0).astype(np.uint8)).save(tmp_path / "m.png")
    plan = read_occupancy_image(tmp_path / "m.png", border=2)
    np.testing.assert_array_equal(plan.occupied, np.pad(~free, 2, constant_values=True))
    text = "\n".join("".join("." if v else "#" for v in row) for row in free) + "\n"
    (tmp_path / "m.txt").write_text(text)
    np.testing.assert_array_equal(read_text_grid(tmp_path / "m.txt").occupied, plan.occupied)
    env = ExplorationEnv(map_name=str(tmp_path / "m.png"))
    env.reset(seed=1)
    assert env.world.free_region == free.sum()
    assert 0.9 * free.sum() < env.reachable_free <= free.sum()


@pytest.mark.parametrize(
    ("content", "field"),
    [
        ("{not json", "not valid JSON"),
        ([1, 2, 3], "expected a JSON object"),
        ({"id": "x"}, "'verts' is missing"),
        ({"verts": "square"}, "'verts' must be a list"),
        ({"verts": [[0, 0], [1, "a"], [1, 1]]}, "point 1"),
        ({"verts": [[0, 0], [1, 0], [1, 1, 2]]}, "point 2"),
        ({"verts": [[0, 0], [1, 0]]}, "at least 3"),
        ({"verts": [[0, 0], [1, 1], [2, 2]]}, "encloses no free"),
        ({"verts": [[0, 0], [300, 0], [300, 300], [0, 300]]}, "size limit"),
        ({"verts": [[0, 0], [1, 0], [1, 1]], "bbox": [0, 1]}, "'bbox'"),
        ({"verts": [[0, 0], [1, 0], [1, 1]], "room_num": -2}, "'room_num'"),
        ({"verts": [[0, 0], [1, 0], [1, 1]], "room_category": {"k": [1]}}, "'room_category'"),
    ],
)
def test_malformed_houseexpo_files_name_the_file_and_field(
    tmp_path: Path, content: object, field: str
) -> None:
    path = _write(tmp_path, "bad_map.json", content)
    with pytest.raises(MapError, match=r"bad_map\.json") as err:
        read_map_file(path)
    assert field in str(err.value)
    with pytest.raises(MapError, match=field.replace("'", ".")):
        ExplorationEnv(map_name=str(path))


def test_size_limit_is_the_documented_one(tmp_path: Path) -> None:
    side_m = (MAX_MAP_SIDE + 10) / 16
    path = _write(tmp_path, "huge.json", {"verts": [[0, 0], [side_m, 0], [side_m, 1], [0, 1]]})
    with pytest.raises(MapError, match=f"huge.json: field 'verts'.*{MAX_MAP_SIDE} pixels"):
        read_map_file(path)


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("ragged.txt", "....\n...\n", "line 2 has 3 characters"),
        ("letters.txt", "..#.\n..x.\n", "line 2 column 3"),
        ("walls.txt", "####\n####\n", "no free pixel"),
        ("empty.txt", "\n", "empty"),
        ("fake.png", "not a png", "cannot read the occupancy image"),
        ("map.yaml", "verts: []", "unknown map format"),
    ],
)
def test_malformed_grid_files(tmp_path: Path, name: str, content: str, message: str) -> None:
    path = _write(tmp_path, name, content)
    with pytest.raises(MapError, match=name) as err:
        read_map_file(path)
    assert message in str(err.value)


def test_missing_file_and_tiny_free_space(tmp_path: Path) -> None:
    with pytest.raises(MapError, match="no such map file"):
        read_map_file(tmp_path / "absent.json")
    path = _write(tmp_path, "closet.json", {"verts": [[0, 0], [0.3, 0], [0.3, 0.3], [0, 0.3]]})
    with pytest.raises(MapError, match=r"closet\.json.*fits"):
        ExplorationEnv(map_name=str(path))


def test_builtin_maps() -> None:
    areas = {}
    for name in BUILTIN_MAPS:
        plan = rasterise(builtin_layout(name))
        _, sizes = label_components(~plan.occupied)
        assert sizes.size == 1, name
        areas[name] = plan.free_area_m2
    assert 3.5 < areas[LARGE_MAP] / areas[DEFAULT_MAP] < 4.5
    with pytest.raises(MapError, match="unknown map 'nope'"):
        builtin_layout("nope")


def test_generator_rejects_bad_specs() -> None:
    with pytest.raises(ConfigError, match="n_rooms"):
        generate_house(HouseSpec(n_rooms=0), 0)
    with pytest.raises(ConfigError, match="smaller than"):
        generate_house(HouseSpec(width=2, height=2), 0)


def _png_header(width: int, height: int) -> bytes:
    """A PNG of a huge declared size: signature, IHDR, an empty IDAT, IEND (a few dozen bytes)."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", width, height, 1, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", b"") + chunk(b"IEND", b"")


@pytest.mark.parametrize("side", [20_000, 10_000, 5_000])
def test_huge_png_is_a_map_error_not_a_decompression_bomb(tmp_path: Path, side: int) -> None:
    # 20000^2 is beyond Pillow's own limit (DecompressionBombError), 10000^2 draws its warning.
    path = tmp_path / "bomb.png"
    path.write_bytes(_png_header(side, side))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(MapError, match=rf"bomb\.png: field 'image size'.*{MAX_MAP_SIDE}"):
            read_map_file(path)


def test_huge_coordinates_give_one_error_and_no_warning(tmp_path: Path) -> None:
    path = _write(tmp_path, "far.json", {"verts": [[-1e308, 0], [1e308, 0], [1e308, 1e308]]})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(MapError, match=r"far\.json: field 'verts'.*size limit"):
            read_map_file(path)


def test_many_contour_points_need_memory_of_the_crossings_only(tmp_path: Path) -> None:
    # A zigzag top edge of 20,000 points on a 30 m square: rows x points would be ~500 MB.
    n = 20_000
    xs = np.linspace(0.0, 30.0, n)
    ys = np.where(np.arange(n) % 2 == 0, 0.0, 0.5)
    verts = [[float(x), float(y)] for x, y in zip(xs, ys, strict=True)] + [[30.0, 30.0], [0.0, 30.0]]
    path = _write(tmp_path, "zigzag.json", {"verts": verts})
    tracemalloc.start()
    try:
        plan = read_map_file(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert plan.shape == (484, 484)
    assert peak < 60e6, f"peak {peak / 1e6:.0f} MB"
    assert 29.5 * 30 < plan.free_area_m2 < 30 * 30
    too_many = _write(tmp_path, "many.json", {"verts": [[0, 0], [1, 0], [1, 1]] * 40_000})
    with pytest.raises(MapError, match=rf"many\.json: field 'verts'.*{MAX_VERTS}"):
        read_map_file(too_many)


def test_scanline_fill_matches_pixel_centre_test() -> None:
    """The even-odd fill against a direct point-in-polygon test of every pixel centre."""
    from oi.envs.exploration.floorplan import _even_odd_fill

    rng = np.random.default_rng(0)
    rr, cc = np.mgrid[0:30, 0:30] + 0.5
    for trial in range(40):
        pts = rng.uniform(0, 30, (int(rng.integers(3, 12)), 2)).round(1 if trial % 2 else 3)
        inside = np.zeros((30, 30), dtype=bool)
        for (x0, y0), (x1, y1) in zip(pts, np.roll(pts, -1, axis=0), strict=True):
            crosses = (np.minimum(y0, y1) <= rr) & (rr < np.maximum(y0, y1))
            with np.errstate(divide="ignore", invalid="ignore"):
                x = x0 + (rr - y0) / (y1 - y0) * (x1 - x0)
            inside ^= crosses & (x <= cc)  # a centre on the edge counts as right of it
        np.testing.assert_array_equal(_even_odd_fill(pts, 30, 30), inside)


@pytest.mark.parametrize(
    ("name", "field"), [("closet.txt", "'rows'"), ("closet.png", "'pixels'"), ("closet.json", "'verts'")]
)
def test_robot_fits_nowhere_names_the_field_of_the_format(tmp_path: Path, name: str, field: str) -> None:
    free = np.zeros((9, 9), dtype=bool)
    free[3:6, 3:6] = True  # 3 x 3 pixels: too small for a 0.2 m robot at 16 px/m
    if name.endswith(".txt"):
        (tmp_path / name).write_text("\n".join("".join("." if v else "#" for v in r) for r in free) + "\n")
    elif name.endswith(".png"):
        Image.fromarray(np.where(free, 255, 0).astype(np.uint8)).save(tmp_path / name)
    else:
        _write(tmp_path, name, {"verts": [[0, 0], [0.2, 0], [0.2, 0.2], [0, 0.2]]})
    with pytest.raises(MapError, match=rf"{name}: field {field}: no place where a robot") as err:
        ExplorationEnv(map_name=str(tmp_path / name))
    assert "verts" not in str(err.value) or field == "'verts'"
