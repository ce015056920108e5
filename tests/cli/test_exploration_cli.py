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
    assert main(["bench", "exploration", "--json", "--steps", "300"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report["maps"]) == {"small", "default", "large"}
    for row in report["maps"].values():
        assert row["steps"] == 300 and row["steps_per_second"] > 0
    assert report["large_over_default_area"] > 3.5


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
    assert "x.avi" in capsys.readouterr().err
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
    assert main(["explore", "--map", str(out), "--json"]) == 0
    from_json = json.loads(capsys.readouterr().out)["episodes"][0]
    assert main(["explore", "--map", str(png), "--json"]) == 0
    from_png = json.loads(capsys.readouterr().out)["episodes"][0]
    assert from_json == from_png  # the PNG is the same raster
    assert main(["generate-map", "--width", "1", "--out", str(out)]) == 2


def test_map_names_in_help_match_the_builtin_maps() -> None:
    from oi.cli.exploration import register  # noqa: F401
    from oi.envs.exploration import BUILTIN_MAPS, DEFAULT_MAP

    source = Path(__file__).parents[2] / "src" / "oi" / "cli" / "exploration.py"
    text = source.read_text()
    assert f"({', '.join(BUILTIN_MAPS)})" in text and f'default="{DEFAULT_MAP}"' in text
