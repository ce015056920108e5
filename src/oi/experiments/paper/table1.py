"""Table I and Fig. 3 of the paper: Four-Rooms navigation, AC, OC, Option-Interruption and
No-Interruption, mean episode length over runs."""

from __future__ import annotations

import io
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from oi.agents import registry
from oi.agents.config import AgentConfig, config_to_dict
from oi.envs.fourrooms.layout import four_rooms_layout
from oi.experiments.paper.problems import Problem
from oi.experiments.plots import save_curves_figure
from oi.experiments.runs import METHOD_NUMBER, MethodResult, check_request, run_methods
from oi.experiments.stats import (
    bootstrap_indices,
    first_below_estimate,
    mean_band,
    mean_estimate,
)
from oi.experiments.studies.diagnostics import ending_shares, write_diagnostics
from oi.utils.atomic import write_json, write_text

#: The paper's Table I (t=0, t=1000, n<50, n<20; None where the paper prints "-").
PAPER_TABLE1: dict[str, tuple[float, float, int | None, int | None]] = {
    "ac": (362.22, 11.28, 65, 226),
    "oc": (357.69, 15.45, 119, 622),
    "oi": (62.59, 9.97, 3, 21),
    "noint": (22.56, 10.85, None, 4),
}

N_BOOTSTRAP = 1000


@dataclass(frozen=True)
class Table1Settings:
    """What a Table I reproduction was run with."""

    runs: int
    episodes: int
    seed: int
    jobs: int



def _label(method: str) -> str:
    """How tables and figures name ``method`` (its registry label)."""
    return registry.get(method, "tabular").label

def _crossing(lengths: np.ndarray, threshold: float, indices: np.ndarray) -> dict[str, Any]:
    est = first_below_estimate(lengths, threshold, indices)
    n = lengths.shape[1]

    def show(v: float) -> int | str | None:
        if v <= 0:
            return "-"
        return None if v >= n else int(v)

    return {"episode": show(est.value), "ci95_low": show(est.low), "ci95_high": show(est.high)}


def summarise(results: dict[str, MethodResult], seed: int) -> dict[str, dict[str, Any]]:
    """The Table I entries of each method with 95% bootstrap intervals over runs.

    ``t0`` is the first episode, ``t1000`` the last; ``n_below_X`` is the first episode (0-based)
    at which the run-averaged length is below X: ``"-"`` where it starts below, ``None`` where it
    never gets there.
    """
    table: dict[str, dict[str, Any]] = {}
    for method, result in results.items():
        lengths = result.lengths.astype(float)
        # Seeded by the method, not its position, so a method's intervals do not depend on which
        # other methods were run beside it.
        rng = np.random.default_rng([seed, 7919, METHOD_NUMBER[method]])
        idx = bootstrap_indices(lengths.shape[0], N_BOOTSTRAP, rng)
        table[method] = {
            "label": _label(method),
            "t0": mean_estimate(lengths[:, 0], idx).as_dict(),
            "t1000": mean_estimate(lengths[:, -1], idx).as_dict(),
            "n_below_50": _crossing(lengths, 50.0, idx),
            "n_below_20": _crossing(lengths, 20.0, idx),
            "mean_length_all_episodes": round(float(lengths.mean()), 2),
            "config": config_to_dict(result.config),
        }
    return table


def table_caption(episodes: int) -> str:
    """What the columns of :func:`format_table` are."""
    return ("Table I (mean episode length over runs, 95% bootstrap intervals; episodes counted "
            f"from 0; t=last is episode {episodes - 1}, the paper's t=1000)")


def format_table(table: dict[str, dict[str, Any]]) -> str:
    """The table as text, ours beside the paper's."""

    def crossing(entry: dict[str, Any]) -> str:
        v = entry["episode"]
        if v in ("-", None):
            return "-" if v == "-" else "never"
        return f"{v} [{entry['ci95_low'] or '-'}, {entry['ci95_high'] or 'never'}]"

    def mean(entry: dict[str, float]) -> str:
        return f"{entry['mean']:.2f} [{entry['ci95_low']:.2f}, {entry['ci95_high']:.2f}]"

    def paper(v: float | int | None) -> str:
        return "-" if v is None else f"{v}"

    header = (f"{'method':<20} {'t=0':>24} {'t=last':>20} {'n<50':>16} {'n<20':>16}   "
              f"paper: t=0, t=1000, n<50, n<20")
    lines = [header, "-" * len(header)]
    for method, row in table.items():
        p = PAPER_TABLE1.get(method)
        paper_text = ", ".join(paper(v) for v in p) if p else ""
        lines.append(f"{row['label']:<20} {mean(row['t0']):>24} {mean(row['t1000']):>20} "
                     f"{crossing(row['n_below_50']):>16} {crossing(row['n_below_20']):>16}   "
                     f"{paper_text}")
    return "\n".join(lines)


def curves_csv(results: dict[str, MethodResult]) -> str:
    """``episode`` then, per method, the mean length and its 95% band."""
    columns = ["episode"]
    data = []
    for method, result in results.items():
        mean, low, high = mean_band(result.lengths.astype(float))
        columns += [f"{method}_mean", f"{method}_low", f"{method}_high"]
        data += [mean, low, high]
    buf = io.StringIO()
    buf.write(",".join(columns) + "\n")
    for e in range(data[0].shape[0]):
        buf.write(f"{e}," + ",".join(f"{col[e]:.4f}" for col in data) + "\n")
    return buf.getvalue()


def reproduce_table1(problem: Problem, configs: dict[str, AgentConfig], settings: Table1Settings,
                     out: str | os.PathLike[str], progress: bool = True) -> dict[str, Any]:
    """Run the four methods, write ``table1.json``, ``curves.csv``, ``fig3.png`` and the
    diagnostics into ``out``, and return what was written to ``table1.json``.

    Raises:
        ConfigError: before any work, for a request beyond :mod:`oi.experiments.budget`.
    """
    check_request(problem, configs, settings.runs, settings.episodes)
    os.makedirs(out, exist_ok=True)
    results = run_methods(problem, configs, settings.runs, settings.episodes, settings.seed,
                          settings.jobs, progress)
    table = summarise(results, settings.seed)
    diagnostics = {}
    grid = four_rooms_layout()
    for method in ("oi", "noint"):
        if method in results:
            diagnostics[method] = {
                **write_diagnostics(out, method, grid, problem.tables, results[method],
                                    label=f"{_label(method)} (Four-Rooms, mean of "
                                          f"{settings.runs} runs)"),
                "option_endings": ending_shares(results[method]),
            }
    document = {
        "env": {"id": problem.env_id, **problem.env_kwargs, "max_steps": problem.max_steps,
                "n_cells": grid.n_cells},
        "runs": settings.runs,
        "episodes": settings.episodes,
        "seed": settings.seed,
        "methods": table,
        "diagnostics": diagnostics,
        "paper": {m: dict(zip(("t0", "t1000", "n_below_50", "n_below_20"), v, strict=True))
                  for m, v in PAPER_TABLE1.items()},
    }
    write_json(os.path.join(out, "table1.json"), document)
    write_text(os.path.join(out, "curves.csv"), curves_csv(results))
    save_curves_figure(
        os.path.join(out, "fig3.png"),
        [("Four-Rooms: average episode length (Fig. 3)",
          {_label(m): r.lengths for m, r in results.items()}, "episode length", True)],
    )
    write_text(os.path.join(out, "table1.txt"), table_caption(settings.episodes) + "\n"
               + format_table(table) + "\n")
    return document
