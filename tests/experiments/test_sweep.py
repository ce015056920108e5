"""Sweeps on the local backend: sweep files (YAML, TOML) and their errors, the table (mean and
95% CI per grid point, the best point), tabular and deep grid points."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from oi.cli.main import main
from oi.errors import ConfigError
from oi.experiments.sweep import format_sweep, fourrooms_spec, run_sweep, summarise_point, sweep
from oi.experiments.sweep_file import read_sweep_file, sweep_from_dict

DOCS = Path(__file__).resolve().parents[2] / "docs" / "sweeps"


def test_the_example_files_parse() -> None:
    fig6 = read_sweep_file(DOCS / "fig6_lr_entropy.yaml")
    assert fig6.experiment == "exploration" and fig6.learner == "ac" and fig6.seeds == 2
    assert fig6.grid == {"learning_rate": [2.5e-4, 5e-4, 1e-3], "entropy_coef": [0.01, 0.05]}
    assert len(fig6.points()) == 6 and fig6.points()[1] == {"learning_rate": 2.5e-4, "entropy_coef": 0.05}
    assert fig6.settings["workers"] == 16 and fig6.cpus_per_trial == 16
    four = read_sweep_file(DOCS / "fourrooms_oi.toml")
    assert four.experiment == "fourrooms" and four.seeds == 20 and len(four.points()) == 9
    assert four.settings == {"lr_termination": 10.0}


@pytest.mark.parametrize(("data", "needle"), [
    ({"experiment": "mars", "grid": {"x": [1]}}, "experiment must be one of"),
    ({"experiment": "fourrooms", "grid": {}}, "grid must map at least one field"),
    ({"experiment": "fourrooms", "grid": {"lr_meta": []}}, "grid.lr_meta must be a non-empty list"),
    ({"experiment": "fourrooms", "grid": {"lr_meta": [1]}, "colour": 1}, "unknown key(s) ['colour']"),
    ({"experiment": "fourrooms", "grid": {"lr_meat": [1]}}, "grid.lr_meat is not a setting of method 'oi'"),
    ({"experiment": "fourrooms", "grid": {"lr_meta": ["fast"]}}, "grid.lr_meta must be a number, got 'fast'"),
    ({"experiment": "fourrooms", "grid": {"lr_meta": [-1]}}, "lr_meta"),
    ({"experiment": "fourrooms", "grid": {"lr_meta": [1]}, "settings": {"lr_meta": 2}},
     "both in settings and in the grid"),
    ({"experiment": "fourrooms", "grid": {"lr_meta": [1]}, "seeds": 0}, "seeds must be an integer >= 1"),
    ({"experiment": "fourrooms", "method": "noint", "grid": {"interruption": [True]}}, "fixed by the method"),
    ({"experiment": "exploration", "agent": "ac", "grid": {"termination_coef": [1]}},
     "grid.termination_coef is not a setting of agent 'ac'"),
    ({"experiment": "exploration", "grid": {"learning_rate": [0]}}, "learning_rate must be"),
    ({"experiment": "exploration", "grid": {"workers": [1]}, "settings": {"mode": "hogwild"}},
     "mode must be one of"),
    ({"experiment": "exploration", "grid": {"seed": [1, 2]}}, "grid.seed is not a setting"),
    ({"experiment": "exploration", "grid": {"entropy_coef": [0.1]}, "cpus_per_trial": 0},
     "cpus_per_trial must be a positive number"),
])
def test_bad_sweeps_are_refused_naming_the_key(data: dict, needle: str) -> None:  # type: ignore[type-arg]
    with pytest.raises(ConfigError) as info:
        sweep_from_dict(data, where="sweep file 'x.yaml'")
    message = str(info.value)
    assert message.startswith("sweep file 'x.yaml': ") and needle in message, message
    assert "\n" not in message


def test_unreadable_files_are_named(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("grid: [unclosed\n")
    text = tmp_path / "grid.txt"
    text.write_text("x")
    for path, needle in ((bad, "cannot be parsed"), (text, "expected a .yaml, .yml or .toml file"),
                         (tmp_path / "none.toml", "does not exist")):
        with pytest.raises(ConfigError, match=needle):
            read_sweep_file(path)


def test_a_sweep_file_gives_the_table_of_sweep_fourrooms(tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "s.yaml"
    spec.write_text("experiment: fourrooms\nmethod: noint\nseeds: 3\nepisodes: 30\nseed: 4\n"
                    "grid:\n  lr_meta: [0.5, 5]\n  lr_critic: [0.1]\n")
    assert main(["sweep", "file", str(spec), "--out", str(tmp_path / "out")]) == 0
    printed = capsys.readouterr().out
    doc = json.loads((tmp_path / "out" / "sweep.json").read_text())
    rows = sweep("noint", {"lr_meta": [0.5, 5.0], "lr_critic": [0.1]}, 3, 30, 4, jobs=1)
    assert doc["rows"] == rows and doc["best"] == rows[0]
    assert rows[0]["mean_length"] <= rows[1]["mean_length"]
    assert format_sweep(rows, 10) in printed and "best: {" in printed
    assert (tmp_path / "out" / "sweep.txt").read_text().startswith(" mean length")


def test_a_point_reports_the_mean_and_a_bootstrap_interval_over_its_seeds() -> None:
    spec = fourrooms_spec("oi", {"lr_meta": [1.0]}, runs=4, episodes=10, seed=0)
    row = summarise_point(spec, 0, {"lr_meta": 1.0}, {"per_seed": [10.0, 12.0, 14.0, 20.0]})
    assert row["mean_length"] == 14.0 and row["seeds"] == 4
    assert 10.0 <= row["ci95_low"] < 14.0 < row["ci95_high"] <= 20.0
    assert row == summarise_point(spec, 0, {"lr_meta": 1.0}, {"per_seed": [10.0, 12.0, 14.0, 20.0]})


def test_a_deep_sweep_trains_each_point_and_seed(tmp_path: Path) -> None:
    spec = sweep_from_dict({
        "experiment": "exploration", "agent": "ac", "seeds": 2, "seed": 3,
        "settings": {"map_name": "small", "workers": 1, "total_frames": 40, "max_episode_steps": 10,
                     "threads": 1},
        "grid": {"entropy_coef": [0.01, 0.05]},
    })
    rows = run_sweep(spec, out=tmp_path)
    assert sorted(r["setting"]["entropy_coef"] for r in rows) == [0.01, 0.05]
    for row in rows:
        assert row["seeds"] == 2 and row["episodes"] == [4, 4]  # 40 frames of 10-step episodes
        assert row["per_seed"] == [10.0, 10.0] and not math.isnan(row["mean_length"])
        seeds = [json.loads((Path(r) / "config.json").read_text())["seed"] for r in row["runs"]]
        assert seeds == [3, 4]


def test_an_episode_limited_point_scores_each_workers_first_episodes(tmp_path: Path,
                                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    """With episodes_per_worker N, the score is the area under Fig. 6's curve: each worker's
    first N episodes, not those a fast worker runs on while the others finish theirs."""
    import types

    import oi.runners.train as train_module
    from oi.experiments.sweep import exploration_point

    csv = tmp_path / "episodes.csv"
    csv.write_text("worker,episode,length\n0,1,100\n0,2,50\n0,3,10\n0,4,10\n1,1,300\n1,2,150\n")
    folder = types.SimpleNamespace(episodes_csv=csv, path=tmp_path)
    monkeypatch.setattr(train_module, "train", lambda *args, **kwargs: (folder, {}))
    spec = sweep_from_dict({
        "experiment": "exploration", "agent": "ac", "seeds": 1,
        "settings": {"map_name": "small", "workers": 2, "episodes_per_worker": 2, "mode": "async"},
        "grid": {"entropy_coef": [0.01]},
    })
    result = exploration_point(spec, {"entropy_coef": 0.01}, str(tmp_path))
    assert result["per_seed"] == [150.0] and result["episodes"] == [4]
