"""The interruption schedule on the blocked world (the paper's future work, Sec. V: "disable the
termination function at first to protect our fragile robot").

Option-Interruption starts with every termination at ``β = 1/2``, so in its first episodes it
re-chooses an option at about every other step and its episodes are long (Fig. 4: without
interruption the agent is better during the first ~100 episodes). With the schedule
(``interruption_after``, ``interruption_ramp``) options are not interrupted at first, while the
terminations already learn; then interruption is switched on or phased in. This experiment runs
the variants side by side with the compiled loops and reports the mean episode length in windows
of episodes, with 95% bootstrap intervals over runs.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from oi.agents.config import OptionInterruptionConfig, preset
from oi.experiments.paper.problems import make_problem
from oi.experiments.plots import save_curves_figure
from oi.experiments.runs import one_run, run_seed
from oi.experiments.stats import bootstrap_indices, mean_estimate
from oi.runners.ray_cluster import Backend
from oi.runners.spread import spread
from oi.utils.atomic import write_json

#: Windows of episodes reported (start, end).
WINDOWS = ((0, 10), (10, 50), (50, 150), (150, 300), (-200, None))


def schedule_variants(after: int = 100, ramp: int = 100) -> dict[str, OptionInterruptionConfig]:
    """The variants compared, on the ``fourrooms`` preset."""
    variants: dict[str, Any] = {
        "interruption from the start": preset("oi"),
        f"off for {after} episodes": preset("oi", interruption_after=after),
        f"off for {after // 2}, ramp over {ramp}": preset("oi", interruption_after=after // 2,
                                                           interruption_ramp=ramp),
        "no interruption": preset("noint"),
    }
    return variants


def reproduce_schedule(out: str | Path, runs: int = 100, episodes: int = 600, seed: int = 0,
                       after: int = 100, ramp: int = 100, *, jobs: int = 1,
                       backend: Backend | None = None) -> dict[str, Any]:
    """Train every variant ``runs`` times and write ``schedule.json`` and ``schedule.png``.

    Run ``r`` of every variant has seed ``run_seed(seed, "oi", r)``; the runs go through
    :func:`oi.runners.spread.spread` (``jobs`` local processes, or one Ray task each on the
    ``ray`` backend; None: the current backend), with the same results everywhere.
    """
    out = Path(out)
    problem = make_problem("oi/FourRoomsBlocked-v0", 1000)
    variants = schedule_variants(after, ramp)
    spec = (problem.env_id, problem.max_steps, tuple(sorted(problem.env_kwargs.items())))
    tasks = [(spec, name, config, r, episodes, run_seed(seed, "oi", r))
             for name, config in variants.items() for r in range(runs)]
    curves = {name: np.zeros((runs, episodes), dtype=np.int64) for name in variants}
    for _, (name, r, stats, _) in spread(one_run, tasks, jobs=jobs, backend=backend):
        curves[name][r] = stats[:, 0]
    indices = bootstrap_indices(runs, 1000, np.random.default_rng([seed, 7]))
    table: dict[str, dict[str, Any]] = {}
    for name, lengths in curves.items():
        table[name] = {}
        for start, end in WINDOWS:
            if (start >= 0 and start >= episodes) or (start < 0 and episodes < 2 * -start):
                continue  # a window the run does not reach
            end = None if end is None else min(end, episodes)
            label = f"episodes {start % episodes}-{(end or episodes) - 1}"
            table[name][label] = mean_estimate(lengths[:, start:end].mean(axis=1), indices).as_dict()
    result = {"seed": seed, "runs": runs, "episodes": episodes, "after": after, "ramp": ramp,
              "mean_episode_length": table}
    write_json(out / "schedule.json", result)
    save_curves_figure(out / "schedule.png", [("Blocked world: the interruption schedule", curves,
                                               "episode length", True)])
    return result
