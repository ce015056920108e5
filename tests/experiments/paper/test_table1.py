"""Table I reproduction: determinism, the files written, and the statistics."""

import json
import os

import numpy as np
import pytest

from oi.agents.config import preset
from oi.experiments.paper.problems import make_problem
from oi.experiments.paper.table1 import Table1Settings, reproduce_table1
from oi.experiments.stats import first_below, first_below_estimate, mean_estimate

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


def _figure_texts(monkeypatch):
    """Record every text of every figure the experiments save (titles, captions, legends)."""
    import oi.experiments.plots as plots

    seen: dict[str, dict[str, object]] = {}

    def record(fig, path, **_kwargs):
        texts = [t.get_text() for t in fig.texts]
        if getattr(fig, "_suptitle", None) is not None:
            texts.append(fig._suptitle.get_text())
        for legend in fig.legends + [ax.get_legend() for ax in fig.axes if ax.get_legend()]:
            texts += [t.get_text() for t in legend.get_texts()]
        bands = [c.get_alpha() for ax in fig.axes for c in ax.collections
                 if type(c).__name__ in ("PolyCollection", "FillBetweenPolyCollection")]
        seen[os.path.basename(os.fspath(path))] = {"texts": " | ".join(texts), "bands": bands}

    monkeypatch.setattr(plots, "save_figure", record)
    return seen


def test_figures_say_what_they_show(tmp_path, monkeypatch):
    seen = _figure_texts(monkeypatch)
    _run(tmp_path, jobs=1)
    fig3 = seen["fig3.png"]
    assert "Mean of 6 runs" in fig3["texts"] and "95% interval" in fig3["texts"]
    assert len(fig3["bands"]) == 4 and min(fig3["bands"]) >= 0.3  # one visible band per method
    diagnostics = seen["oi_diagnostics.png"]["texts"]
    for needle in ("option not available", "goal", "wall", "greedy option", "mean of 6 runs"):
        assert needle in diagnostics, needle


def test_blocked_diagnostics_are_per_block_and_say_which(tmp_path, monkeypatch):
    from oi.experiments.paper.fig4 import reproduce_fig4

    seen = _figure_texts(monkeypatch)
    problem = make_problem("oi/FourRoomsBlocked-v0", 1000)
    doc = reproduce_fig4(problem, {m: preset(m) for m in ("oi", "noint")}, 4, 40, 0, 1, tmp_path,
                         progress=False)
    assert "Mean of 4 runs" in seen["fig4.png"]["texts"]
    for block, hallway in ((1, [3, 6]), (2, [6, 2]), (3, [10, 6])):
        entry = doc["diagnostics"][f"block_{block}"]
        # How options ended is counted over all blocks, so it is given per method only.
        assert entry == {"figure": f"oi_block{block}_diagnostics.png", "blocked_hallway": hallway}
        assert "blocked hallway" in seen[entry["figure"]]["texts"]
        assert f"hallway {tuple(hallway)} blocked" in seen[entry["figure"]]["texts"]
    assert set(doc["methods"]["oi"]["option_endings"]) == {"interrupted", "natural",
                                                           "with_episode"}
    first = doc["wait_or_detour"][0]
    assert first["blocked_hallway"] == [3, 6] and first["other_hallway"] == [6, 2]
    assert first["expected_steps_toward_blocked"] < first["expected_steps_detour"]
    assert 0 <= first["learned_cells_agreeing"] <= first["room_cells"] == 25


def test_table_text_names_the_last_episode(tmp_path):
    _run(tmp_path, jobs=1)
    text = (tmp_path / "table1.txt").read_text()
    assert "t=last is episode 39, the paper's t=1000" in text
    assert "t=last" in text.splitlines()[1]


def test_moving_average_keeps_the_ends():
    from oi.experiments.stats import moving_average

    values = np.array([[0.0, 10.0, 20.0, 30.0, 40.0]])
    # Window 3, centred: the ends average the two episodes there are.
    np.testing.assert_allclose(moving_average(values, 3), [[5.0, 10.0, 20.0, 30.0, 35.0]])
    np.testing.assert_allclose(moving_average(values, 1), values)
