"""What a researcher looks at after training Option-Interruption: learned terminations, the
greedy meta-policy, and how options end."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from oi.envs.fourrooms.layout import GridLayout
from oi.experiments.plots import save_diagnostics_figure
from oi.experiments.runs import MethodResult
from oi.options.option import OptionTables


def termination_probabilities(vartheta: np.ndarray) -> np.ndarray:
    """``β_ω(s) = σ(ϑ_ω(s))``, shape as ``vartheta``."""
    return 1.0 / (1.0 + np.exp(-vartheta))


def greedy_meta_actions(theta: np.ndarray, tables: OptionTables) -> np.ndarray:
    """For each state, the first move of the greedy option ``argmax θ(s, ·)`` over available ones
    (-1 where no option is available)."""
    prefs = np.where(tables.available.T, theta, -np.inf)
    best = np.argmax(prefs, axis=1)
    moves = tables.action[best, np.arange(theta.shape[0])]
    return np.where(tables.available.any(axis=0), moves, -1)


def ending_shares(result: MethodResult) -> dict[str, float]:
    """Share of options that ended by interruption, naturally, and with the episode (the last
    option of every episode, cut by the goal or the step cap)."""
    started = float(result.stats[:, :, 1].sum())
    interrupted = float(result.stats[:, :, 2].sum())
    with_episode = float(result.stats.shape[0] * result.stats.shape[1])
    return {"interrupted": round(interrupted / started, 4),
            "natural": round((started - interrupted - with_episode) / started, 4),
            "with_episode": round(with_episode / started, 4)}


def write_diagnostics(out: str | os.PathLike[str], name: str, layout: GridLayout,
                      tables: OptionTables, result: MethodResult, block: int = 0,
                      label: str = "", blocked_cell: int = -1) -> dict[str, Any]:
    """Save ``{name}_diagnostics.png`` (terminations averaged over runs; greedy meta-policy of the
    run-averaged preferences) for the states of block code ``block`` (the observations
    ``cell + n_cells * block``), with ``blocked_cell`` marked; returns ``{"figure": file name}``.

    How options ended is not per block: the compiled loops count endings per episode
    (:func:`ending_shares` gives the share over all of them).
    """
    n_cells = layout.n_cells
    states = np.arange(n_cells) + n_cells * block
    beta = termination_probabilities(result.arrays["vartheta"]).mean(axis=0)[states].T
    if not getattr(result.config, "interruption", True):
        beta = np.zeros_like(beta)
    theta = result.arrays["theta"].mean(axis=0)
    greedy = greedy_meta_actions(theta, tables)[states]
    available = tables.available[:, states]
    path = os.path.join(os.fspath(out), f"{name}_diagnostics.png")
    save_diagnostics_figure(path, layout, tables.names, beta, available, greedy,
                            label or name, blocked_cell=blocked_cell)
    return {"figure": os.path.basename(path)}
