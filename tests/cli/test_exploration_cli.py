"""The exploration commands: oi explore, oi bench exploration, oi render exploration."""

from __future__ import annotations

import json
from pathlib import Path

import imageio.v3 as iio
import pytest

from oi.cli.main import main


def test_explore_reports_steps_path_collisions_coverage(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "explore.json"
    code = main(
        ["explore", "--policy", "frontier", "--map", "studio", "--episodes", "2", "--json", "--out", str(out)]
    )
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    assert report == json.loads(out.read_text())
    assert [e["seed"] for e in report["episodes"]] == [0, 1]
    for episode in report["episodes"]:
        assert episode["success"] and episode["coverage"] >= 0.95 and episode["collisions"] == 0
        assert episode["path_length"] == pytest.approx(0.5 * episode["steps"])
    assert main(["explore", "--map", "studio", "--policy", "random", "--max-steps", "30"]) == 0
    table = capsys.readouterr().out
    assert "coverage" in table and "random" in table


def test_bench_prints_steps_per_second(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "exploration", "--json", "--steps", "300", "--houses", "2"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report["maps"]) == {"small", "default", "large"}
    for row in report["maps"].values():
        assert row["steps"] == 300 and row["steps_per_second"] > 0
    assert report["large_over_default_area"] > 3.5
    resets = report["new_house_per_reset"]
    assert resets["houses"] == 2 and resets["milliseconds_per_reset"] > 0
    parts = ("generate", "rasterise", "prepare", "reachable")
    assert all(resets[f"milliseconds_{p}"] > 0 for p in parts)


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_render_writes_an_animation(tmp_path: Path, suffix: str) -> None:
    out = tmp_path / f"episode{suffix}"
    assert main(["render", "exploration", "--map", "studio", "--out", str(out), "--scale", "1"]) == 0
    frames = iio.imread(out) if suffix == ".gif" else None
    if frames is not None:
        assert frames.ndim == 4 and frames.shape[0] > 5 and frames.shape[3] in (3, 4)
    assert out.stat().st_size > 1000
    assert not list(tmp_path.glob(".*"))  # no temporary file left behind


def test_bad_input_is_one_line_and_exit_code_2(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["explore", "--map", "nowhere"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("oi: error:") and "nowhere" in err and "\n" not in err
    assert main(["render", "exploration", "--map", "studio", "--out", str(tmp_path / "x.avi")]) == 2
    err = capsys.readouterr().err.strip()
    assert "x.avi" in err and "\n" not in err
    with pytest.raises(SystemExit) as exit_info:
        main(["explore", "--episodes", "0"])
    assert exit_info.value.code == 2


def test_generate_map_writes_a_usable_houseexpo_file(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out, png = tmp_path / "h.json", tmp_path / "h.png"
    assert main(["generate-map", "--rooms", "4", "--seed", "2", "--out", str(out), "--png", str(png)]) == 0
    assert "4 rooms" in capsys.readouterr().out
    assert json.loads(out.read_text())["room_num"] == 4
    # The PNG holds the raster with its border, and gets a second border when read: the same
    # house two pixels further in. Nearest frontier does not depend on where the house lies in
    # the grid (the optimistic gain of frontier-gain does: it counts unknown space up to the
    # grid's edge).
    policy = ["--policy", "frontier-nearest"]
    assert main(["explore", "--map", str(out), "--json", *policy]) == 0
    from_json = json.loads(capsys.readouterr().out)["episodes"][0]
    assert main(["explore", "--map", str(png), "--json", *policy]) == 0
    from_png = json.loads(capsys.readouterr().out)["episodes"][0]
    del from_json["map"], from_png["map"]
    assert from_json == from_png
    assert main(["generate-map", "--width", "1", "--out", str(out)]) == 2


def test_map_names_and_policies_in_help_match_the_library() -> None:
    from oi.cli.exploration import MAP_HELP, POLICIES
    from oi.envs.exploration import BUILTIN_MAPS, DEFAULT_MAP
    from oi.envs.exploration.world import MAP_ALIASES
    from oi.explorers.registry import EXPLORERS, VARIANTS

    assert f"({', '.join(BUILTIN_MAPS)};" in MAP_HELP
    assert all(f"{alias}={name}" in MAP_HELP for alias, name in MAP_ALIASES.items())
    assert DEFAULT_MAP == "apartment"  # the default the help names
    # every classic explorer, plus "oi": a trained agent read from --run, and "learned": the
    # shipped one
    assert set(POLICIES) == set(EXPLORERS) | set(VARIANTS) | {"oi", "learned"}


@pytest.mark.parametrize("alias", ["small", "default"])
def test_the_map_aliases_of_the_deep_runs_work_everywhere(
    capsys: pytest.CaptureFixture[str], alias: str
) -> None:
    assert main(["explore", "--map", alias, "--json", "--max-steps", "3", "--policy", "random"]) == 0
    assert json.loads(capsys.readouterr().out)["episodes"][0]["map"] == alias
    assert main(["explore", "--map", "nowhere"]) == 2
    err = capsys.readouterr().err
    assert "small=studio" in err and "default=apartment" in err and "house-SEED" in err


def test_render_checks_the_output_suffix_before_running_the_episode(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import oi.explorers.frontier

    def no_episode(*args: object, **kwargs: object) -> None:
        raise AssertionError("the episode ran before the output path was checked")

    monkeypatch.setattr(oi.explorers.frontier, "run_episode", no_episode)
    assert main(["render", "exploration", "--map", "villa", "--out", str(tmp_path / "x.avi")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("oi: error:") and "x.avi" in err and "\n" not in err


def _png(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


_BAD_FILES = {
    "bad.json": "{not json",
    "noverts.json": json.dumps({"id": "x"}),
    "nonnumeric.json": json.dumps({"verts": [[0, 0], [1, "a"], [1, 1]]}),
    "two.json": json.dumps({"verts": [[0, 0], [1, 0]]}),
    "zero.json": json.dumps({"verts": [[0, 0], [1, 1], [2, 2]]}),
    "huge.json": json.dumps({"verts": [[0, 0], [300, 0], [300, 300], [0, 300]]}),
    "far.json": json.dumps({"verts": [[-1e308, 0], [1e308, 0], [1e308, 1e308]]}),
    "ragged.txt": "....\n...\n",
    "closet.txt": "...\n...\n...\n",
    "fake.png": "not a png",
}


@pytest.mark.filterwarnings("error")  # a warning before the error line would be a second line
@pytest.mark.parametrize("name", [*_BAD_FILES, "bomb.png"])
def test_explore_on_a_malformed_map_file_is_one_line_and_exit_code_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, name: str
) -> None:
    path = tmp_path / name
    if name == "bomb.png":  # a header declaring 20000 x 20000 pixels
        import struct
        import zlib

        def chunk(kind: bytes, data: bytes) -> bytes:
            return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

        ihdr = struct.pack(">IIBBBBB", 20000, 20000, 1, 0, 0, 0, 0)
        path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IEND", b""))
    else:
        path.write_text(_BAD_FILES[name])
    assert main(["explore", "--map", str(path)]) == 2
    captured = capsys.readouterr()
    err = captured.err
    assert err.startswith("oi: error:") and err.count("\n") == 1, err
    assert str(path) in err and "Traceback" not in err and "Warning" not in err
    assert captured.out == ""


def test_explore_on_a_map_the_first_scan_covers_reports_success(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = tmp_path / "small.json"
    path.write_text(json.dumps({"verts": [[0, 0], [1.2, 0], [1.2, 1.2], [0, 1.2]]}))
    assert main(["explore", "--map", str(path), "--json"]) == 0
    (episode,) = json.loads(capsys.readouterr().out)["episodes"]
    assert episode["coverage"] >= 0.95 and episode["success"]


def test_generate_map_refuses_more_rooms_than_fit_naming_the_maximum(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "h.json"
    assert main(["generate-map", "--rooms", "100", "--width", "5", "--height", "5", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--rooms 100" in err and "at most 4 rooms" in err and err.count("\n") == 1
    assert not out.exists()
    assert main(["generate-map", "--rooms", "1000", "--out", str(out)]) == 2
    assert "at most 16 rooms" in capsys.readouterr().err
    assert main(["generate-map", "--rooms", "13", "--out", str(out)]) == 0
    assert json.loads(out.read_text())["room_num"] == 13
    assert main(["generate-map", "--rooms", "4", "--out", str(out)]) == 0
    assert capsys.readouterr().err == ""


def test_generate_map_writes_the_evaluation_set(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    from oi.envs.exploration.maps import EVAL_SEED_START, evaluation_houses

    assert main(["generate-map", "--eval-set", "3", "--out", str(tmp_path / "eval")]) == 0
    assert "house-1000000 to house-1000002" in capsys.readouterr().out
    files = sorted((tmp_path / "eval").glob("*.json"))
    assert [f.name for f in files] == [f"house-{EVAL_SEED_START + i}.json" for i in range(3)]
    expected = evaluation_houses(3)
    assert [json.loads(f.read_text())["verts"] for f in files] == [h.to_json()["verts"] for h in expected]
    assert main(["explore", "--maps", str(tmp_path / "eval"), "--episodes", "2", "--json"]) == 0
    episodes = json.loads(capsys.readouterr().out)["episodes"]
    assert all(e["success"] and e["collisions"] == 0 for e in episodes)
    assert {e["map"] for e in episodes} <= {f.stem for f in files}


def test_render_refuses_frames_too_large_before_the_episode(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "x.gif"
    assert main(["render", "exploration", "--map", "villa", "--scale", "1000", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--scale 1000" in err and "at most 10" in err and err.count("\n") == 1
    assert main(["render", "exploration", "--map", "villa", "--max-steps", "9000", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "GiB" in err and "--max-steps" in err and err.count("\n") == 1
    assert not out.exists()


def test_bench_reports_the_laser_it_ran_with() -> None:
    from oi.experiments.bench.exploration import bench_exploration

    report = bench_exploration(steps=50, houses=1, laser_range=1.0, laser_fov=180.0)
    assert report["laser"] == {"range_m": 1.0, "fov_degrees": 180.0, "resolution_degrees": 1.0}


@pytest.fixture(scope="module")
def trained_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from deep_helpers import small_run
    from oi.agents.deep.config import agent_config
    from oi.runners.train import train

    folder, _ = train(agent_config("oi"), small_run(total_frames=200), tmp_path_factory.mktemp("run"),
                      show_progress=False, tensorboard=False)
    return Path(folder.path)


def test_explore_and_render_a_trained_explorer_on_a_map_of_ones_choice(
    trained_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "oi.json"
    code = main(["explore", "--policy", "oi", "--run", str(trained_run), "--map", "house-1000002",
                 "--episodes", "2", "--max-steps", "60", "--out", str(out)])
    assert code == 0
    report = json.loads(out.read_text())
    assert report["policy"] == "oi" and len(report["episodes"]) == 2
    assert all(r["collisions"] == 0 and 1 <= r["steps"] <= 60 for r in report["episodes"])
    assert "policy oi (greedy)" in capsys.readouterr().out
    gif = tmp_path / "oi.gif"
    assert main(["render", "exploration", "--policy", "oi", "--run", str(trained_run), "--map", "studio",
                 "--out", str(gif), "--sample"]) == 0
    assert iio.imread(gif).shape[0] >= 2  # frames of the episode


def test_a_learned_policy_needs_its_run(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["explore", "--policy", "oi", "--map", "studio"]) == 2
    assert "--policy oi needs --run RUN_DIR" in capsys.readouterr().err
    assert main(["explore", "--policy", "frontier", "--sample"]) == 2
