"""Table I reproduction: determinism, the files written, and the statistics."""

import json

import numpy as np
import pytest

from oi.agents.config import preset
from oi.experiments.problems import make_problem
from oi.experiments.stats import first_below, first_below_estimate, mean_estimate
from oi.experiments.table1 import Table1Settings, reproduce_table1

METHODS = ("ac", "oc", "oi", "noint")


def _run(out, jobs, seed=3):
    problem = make_problem("oi/FourRooms-v0", 1000)
    configs = {m: preset(m) for m in METHODS}
    return reproduce_table1(problem, configs, Table1Settings(6, 40, seed, jobs), out,
                            progress=False)


def test_same_seed_same_table_byte_for_byte_whatever_the_jobs(tmp_path):
    _run(tmp_path / "a", jobs=1)
    _run(tmp_path / "b", jobs=2)
    _run(tmp_path / "c", jobs=1, seed=4)
    a = (tmp_path / "a" / "table1.json").read_bytes()
    assert a == (tmp_path / "b" / "table1.json").read_bytes()
    assert a != (tmp_path / "c" / "table1.json").read_bytes()
    assert (tmp_path / "a" / "curves.csv").read_bytes() == (tmp_path / "b" / "curves.csv").read_bytes()


def test_files_and_keys(tmp_path):
    doc = _run(tmp_path, jobs=1)
    for name in ("table1.json", "curves.csv", "fig3.png", "oi_diagnostics.png", "table1.txt"):
        assert (tmp_path / name).stat().st_size > 0
    table = json.loads((tmp_path / "table1.json").read_text())
    assert table["seed"] == 3 and table["runs"] == 6
    assert set(table["methods"]) == set(METHODS)
    for row in table["methods"].values():
        assert {"t0", "t1000", "n_below_50", "n_below_20"} <= set(row)
        assert row["t0"]["ci95_low"] <= row["t0"]["mean"] <= row["t0"]["ci95_high"]
    # With options the first episodes are far shorter than with primitive actions.
    assert table["methods"]["noint"]["t0"]["mean"] < table["methods"]["ac"]["t0"]["mean"]
    header = (tmp_path / "curves.csv").read_text().splitlines()[0]
    assert header.startswith("episode,ac_mean,ac_low,ac_high")
    assert len((tmp_path / "curves.csv").read_text().splitlines()) == 41
    assert doc["diagnostics"]["noint"]["option_endings"]["interrupted"] == 0.0


def test_first_below_and_bootstrap():
    assert first_below(np.array([80.0, 60.0, 40.0, 55.0]), 50) == 2
    assert first_below(np.array([80.0, 60.0]), 50) == 2  # never: the length of the curve
    lengths = np.array([[100.0, 40.0, 10.0], [60.0, 60.0, 10.0]])
    rng = np.random.default_rng(0)
    idx = rng.integers(0, 2, size=(200, 2))
    est = first_below_estimate(lengths, 50.0, idx)
    # Run-averaged curve (80, 50, 10): 50 is not below 50, so the first crossing is episode 2;
    # a resample of run 0 twice gives (100, 40, 10), crossing at episode 1.
    assert (est.value, est.low, est.high) == (2.0, 1.0, 2.0)
    mean = mean_estimate(np.array([1.0, 3.0]), idx)
    assert mean.value == 2.0 and 1.0 <= mean.low <= mean.high <= 3.0


def test_unknown_environment_is_named():
    from oi.errors import ConfigError

    with pytest.raises(ConfigError, match="oi/Nowhere-v0"):
        make_problem("oi/Nowhere-v0")


def test_a_methods_intervals_do_not_depend_on_the_others(tmp_path):
    problem = make_problem("oi/FourRooms-v0", 1000)
    settings = Table1Settings(5, 30, 2, 1)
    alone = reproduce_table1(problem, {"oi": preset("oi")}, settings, tmp_path / "a",
                             progress=False)
    together = reproduce_table1(problem, {m: preset(m) for m in METHODS}, settings,
                                tmp_path / "b", progress=False)
    assert alone["methods"]["oi"] == together["methods"]["oi"]
