"""Generated regions of the docs: figures from results files, rewritten in place, refused with a
clear error when a region or its file is wrong."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from oi.experiments.report import ReportError, regions, render, reproduce_options


def _estimate(mean: float) -> dict[str, float]:
    return {"mean": mean, "ci95_low": mean - 1, "ci95_high": mean + 1}


def _table1(tmp_path: Path) -> Path:
    methods = {}
    for key, label, t0 in (("noint", "No-Interruption", 40.0), ("oi", "Option-Interruption", 96.5),
                           ("ac", "AC", 380.9), ("oc", "OC", 393.5)):
        methods[key] = {"label": label, "t0": _estimate(t0), "t1000": _estimate(12.0),
                        "n_below_50": {"episode": "-", "ci95_low": "-", "ci95_high": "-"} if key == "noint"
                        else {"episode": 10, "ci95_low": 5, "ci95_high": 13},
                        "n_below_20": {"episode": 56, "ci95_low": 30, "ci95_high": 56},
                        "mean_length_all_episodes": 14.641}
    paper = {k: {"t0": 1.5, "t1000": 2.5, "n_below_50": None, "n_below_20": 4} for k in methods}
    path = tmp_path / "table1.json"
    path.write_text(json.dumps({"methods": methods, "paper": paper}))
    return path


def test_a_block_and_an_inline_region_are_regenerated_from_their_file(tmp_path: Path) -> None:
    _table1(tmp_path)
    text = ("Intro.\n<!-- results: table1-ours table1.json -->\nstale\n<!-- end results -->\n"
            "OI averages <!-- results: table1-oi-all table1.json -->99<!-- end results --> steps.\n")
    out = render(text, tmp_path)
    assert "stale" not in out
    assert "OI averages <!-- results: table1-oi-all table1.json -->14.64<!-- end" in out
    rows = [line for line in out.splitlines() if line.startswith("| ") and "---" not in line][1:]
    assert [r.split(" | ")[0] for r in rows] == ["| AC", "| OC", "| Option-Interruption", "| No-Interruption"]
    assert rows[0] == "| AC | 380.90 [379.90, 381.90] | 12.00 [11.00, 13.00] | 10 [5, 13] | 56 [30, 56] |"
    assert "| No-Interruption | 40.00 [39.00, 41.00] | 12.00 [11.00, 13.00] | - | 56 [30, 56] |" in out
    assert render(out, tmp_path) == out  # a rendered text is its own render
    assert [name for name, _, _ in regions(out)] == ["table1-ours", "table1-oi-all"]


def test_the_paper_columns_write_a_missing_figure_as_a_dash(tmp_path: Path) -> None:
    _table1(tmp_path)
    out = render("<!-- results: table1 table1.json --><!-- end results -->", tmp_path)
    assert out.splitlines()[1].endswith("| paper: t=0, t=1000, n<50, n<20 |")
    assert "| 1.5, 2.5, -, 4 |" in out


def test_schedule_windows_and_variants_come_in_reading_order(tmp_path: Path) -> None:
    row = {w: {"mean": m} for w, m in (("episodes 50-149", 3.0), ("episodes 0-9", 1.0),
                                        ("episodes 400-599", 4.0), ("episodes 10-49", 2.0))}
    names = ["no interruption", "off for 100 episodes", "interruption from the start"]
    (tmp_path / "schedule.json").write_text(json.dumps({"mean_episode_length": {n: row for n in names}}))
    out = render("<!-- results: schedule schedule.json --><!-- end results -->", tmp_path)
    lines = out.splitlines()
    assert lines[1] == ("| mean episode length | episodes 0-9 | episodes 10-49 | episodes 50-149 | "
                        "episodes 400-599 |")
    assert [line.split(" | ")[0] for line in lines[3:6]] == [
        "| interruption from the start", "| off for 100 episodes", "| no interruption"]
    assert lines[3].endswith("| 1.0 | 2.0 | 3.0 | 4.0 |")


def test_fig6_gap_reads_as_the_command_prints_it(tmp_path: Path) -> None:
    (tmp_path / "fig6.json").write_text(json.dumps({"largest_gap": {"steps": 547.25, "episode": 2},
                                                    "curves": {"oi": [1.0] * 12, "ac": [3.0] * 12}}))
    out = render("gap <!-- results: fig6-gap fig6.json --><!-- end results -->\n"
                 "<!-- results: fig6-windows fig6.json --><!-- end results -->", tmp_path)
    assert "gap <!-- results: fig6-gap fig6.json -->547.2 steps at episode 2<!-- end results -->" in out
    assert "| 1-5 | 1 | 3 |" in out and "| 6-10 | 1 | 3 |" in out and "| 11-12 | 1 | 3 |" in out


def test_fig6_bands_gives_each_window_a_student_t_interval_over_runs(tmp_path: Path) -> None:
    runs = {"oi": [[10.0] * 12, [20.0] * 12, [30.0] * 12],
            "ac": [[100.0] * 5 + [50.0] * 7, [100.0] * 5 + [70.0] * 7, [100.0] * 5 + [60.0] * 7]}
    doc = {"run_curves": runs, "largest_gap": {"steps": 80.0, "episode": 1, "ci": [60.5, 99.5]},
           "paper": {"steps": 143, "episode": 14}}
    (tmp_path / "fig6.json").write_text(json.dumps(doc))
    out = render("<!-- results: fig6-bands fig6.json --><!-- end results -->", tmp_path)
    # OI: mean 20, s.e. 10 / sqrt(3), t(2) = 4.303: 20 +- 24.8
    assert "| Option-Interruption (3 runs) | AC (3 runs) |" in out
    assert "| 1-5 | 20 [-5, 45] | 100 [100, 100] |" in out
    assert "| 6-10 | 20 [-5, 45] | 60 [35, 85] |" in out
    assert "episode 1, Welch 95% interval [60.5, 99.5] (the paper: 143 at episode 14)" in out
    (tmp_path / "fig6.json").write_text(json.dumps({**doc, "run_curves": {"oi": runs["oi"][:1],
                                                                          "ac": runs["ac"]}}))
    with pytest.raises(ReportError, match="at least 2 runs per agent"):
        render("<!-- results: fig6-bands fig6.json --><!-- end results -->", tmp_path)


def test_reproduce_options_names_what_every_command_takes() -> None:
    out = reproduce_options({"b": ("does b", ["--runs", "--out"]), "a": ("does a", ["--out", "--size"])})
    assert out.splitlines()[2] == "| `oi reproduce b` | does b | `--runs` `--out` |"
    assert "All of them take `--out`;" in out


@pytest.mark.parametrize(("text", "message"), [
    ("<!-- results: nonsense table1.json --><!-- end results -->", "unknown region 'nonsense'"),
    ("<!-- results: table1 missing.json --><!-- end results -->", "missing.json' does not exist"),
    ("<!-- results: fig4 table1.json --><!-- end results -->", "region 'fig4': table1.json lacks"),
    ("<!-- results: table1 table1.json table1.json --><!-- end results -->", "takes one results file"),
])
def test_a_wrong_region_is_refused_naming_what_is_wrong(text: str, message: str, tmp_path: Path) -> None:
    _table1(tmp_path)
    with pytest.raises(ReportError, match=message):
        render(text, tmp_path)


def test_a_file_that_is_not_json_is_named(tmp_path: Path) -> None:
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(ReportError, match=r"bad.json' is not JSON"):
        render("<!-- results: table1 bad.json --><!-- end results -->", tmp_path)


def test_posterior_shorter_reads_the_paired_reduction(tmp_path: Path) -> None:
    summary = {"success": 1.0, "collisions": 0,
               "reduction": {"mean": 0.0981, "ci95_low": 0.0552, "ci95_high": 0.1414, "episodes": 20}}
    (tmp_path / "p.json").write_text(json.dumps({"summary": summary, "rows": []}))
    out = render("<!-- results: posterior-shorter p.json -->x<!-- end results -->", tmp_path)
    assert ">+9.8% [+5.5%, +14.1%] over 20 episodes, 100% success and 0 collisions<" in out
    summary["reduction"]["mean"] = -0.0113
    (tmp_path / "d.json").write_text(json.dumps({"summary": summary, "rows": []}))
    out = render("<!-- results: paired-shorter d.json -->x<!-- end results -->", tmp_path)
    assert ">-1.1% [+5.5%, +14.1%] over 20 episodes, 100% success and 0 collisions<" in out
