"""Fig. 4 of the paper: the blocked-hallway Four-Rooms, with and without interruption:
(a) average episode length, (b) average option duration."""

from __future__ import annotations

import io
import os
from typing import Any

import numpy as np

from oi.agents import registry
from oi.agents.config import OptionInterruptionConfig, config_to_dict
from oi.envs.fourrooms.layout import four_rooms_layout
from oi.experiments.paper.problems import Problem
from oi.experiments.plots import save_curves_figure
from oi.experiments.runs import check_request, run_methods
from oi.experiments.stats import mean_band
from oi.experiments.studies.blocked_analysis import wait_or_detour
from oi.experiments.studies.diagnostics import ending_shares, write_diagnostics
from oi.utils.atomic import write_json, write_text


def _window_means(values: np.ndarray, size: int) -> list[float]:
    """Run-averaged values, averaged over consecutive windows of ``size`` episodes."""
    mean = values.mean(axis=0)
    n = mean.shape[0] // size
    return [round(float(mean[i * size:(i + 1) * size].mean()), 3) for i in range(n)]


def reproduce_fig4(problem: Problem, configs: dict[str, OptionInterruptionConfig], runs: int,
                   episodes: int, seed: int, jobs: int, out: str | os.PathLike[str],
                   progress: bool = True) -> dict[str, Any]:
    """Run Option-Interruption and No-Interruption on the blocked world; write ``fig4.json``,
    ``fig4.png``, ``fig4_curves.csv`` and diagnostics; return the JSON document.

    ``option_endings`` of each method counts every option of every episode, whatever the block
    (the compiled loops count endings per episode, not per block state); the diagnostics per
    block hold the learned terminations and the greedy meta-policy of that block's states.

    Raises:
        ConfigError: before any work, for a request beyond :mod:`oi.experiments.budget`.
    """
    check_request(problem, dict(configs), runs, episodes)
    os.makedirs(out, exist_ok=True)
    results = run_methods(problem, dict(configs), runs, episodes, seed, jobs, progress)
    window = max(1, episodes // 20)
    summary: dict[str, Any] = {}
    for method, result in results.items():
        lengths = result.lengths.astype(float)
        duration = result.option_duration
        tail = slice(max(0, episodes - max(1, episodes // 5)), episodes)
        summary[method] = {
            "label": registry.get(method, "tabular").label,
            "episode_length_last_fifth": round(float(lengths[:, tail].mean()), 3),
            "option_duration_last_fifth": round(float(duration[:, tail].mean()), 3),
            "episode_length_windows": _window_means(lengths, window),
            "option_duration_windows": _window_means(duration, window),
            "option_endings": ending_shares(result),  # over all block states
            "config": config_to_dict(result.config),
        }
    crossover: int | None = None
    if "oi" in results and "noint" in results:
        gap = results["noint"].lengths.mean(axis=0) - results["oi"].lengths.mean(axis=0)
        smooth = np.convolve(gap, np.ones(window) / window, mode="valid")
        after = np.flatnonzero(smooth > 0)
        # The first episode from which interruption stays ahead (smoothed over a window).
        for first in after:
            if np.all(smooth[first:] > 0):
                crossover = int(first + window // 2)
                break
    grid = four_rooms_layout()
    diagnostics = {}
    if "oi" in results:
        blockable = [h for h in grid.hallways if h != grid.goal]
        for block in range(1, len(blockable) + 1):
            cell = blockable[block - 1]
            where = [int(v) for v in grid.cells[cell]]
            diagnostics[f"block_{block}"] = {
                **write_diagnostics(
                    out, f"oi_block{block}", grid, problem.tables, results["oi"], block=block,
                    label=f"Option-Interruption, hallway {tuple(where)} blocked "
                          f"(mean of {runs} runs)", blocked_cell=cell),
                "blocked_hallway": where,
            }
    # Wait for the blocked hallway or go round? The exact answer, and what was learned.
    choices = []
    for choice in wait_or_detour(problem.world, grid):
        row = choice.as_dict()
        if "oi" in results:
            heading, agreeing = choice.learned_agreement(results["oi"].arrays["theta"].mean(axis=0),
                                                         problem.tables, grid)
            row["learned_cells_toward_blocked"] = heading
            row["learned_cells_agreeing"] = agreeing
        choices.append(row)
    document = {
        "env": {"id": problem.env_id, **problem.env_kwargs, "max_steps": problem.max_steps},
        "runs": runs, "episodes": episodes, "seed": seed, "window": window,
        "methods": summary,
        "interruption_ahead_from_episode": crossover,
        "diagnostics": diagnostics,
        "wait_or_detour": choices,
    }
    write_json(os.path.join(out, "fig4.json"), document)
    buf = io.StringIO()
    cols = ["episode"]
    data = []
    for method, result in results.items():
        for name, values in (("length", result.lengths.astype(float)),
                             ("duration", result.option_duration)):
            mean, low, high = mean_band(values)
            cols += [f"{method}_{name}_mean", f"{method}_{name}_low", f"{method}_{name}_high"]
            data += [mean, low, high]
    buf.write(",".join(cols) + "\n")
    for e in range(episodes):
        buf.write(f"{e}," + ",".join(f"{c[e]:.4f}" for c in data) + "\n")
    write_text(os.path.join(out, "fig4_curves.csv"), buf.getvalue())
    labels = {"oi": "with interruption", "noint": "without interruption"}
    save_curves_figure(os.path.join(out, "fig4.png"), [  # the caption says how many runs
        ("(a) average episode length", {labels[m]: r.lengths for m, r in results.items()},
         "episode length", True),
        ("(b) average option duration", {labels[m]: r.option_duration
                                          for m, r in results.items()}, "steps per option", False),
    ])
    return document
