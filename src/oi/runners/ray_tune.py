"""A grid of independent trials on Ray Tune: one trial per grid point (``Tuner`` with
``grid_search`` over the points' indices), failed trials rerun (``FailureConfig``), an
interrupted grid resumed where it stopped (``Tuner.restore``).

What a trial computes is the caller's function (an experiment's), run unchanged inside Tune's
trial process: this module only owns where and how often it runs.
"""

from __future__ import annotations

import json
import logging
import math
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

from oi.errors import OIError
from oi.runners.ray_cluster import require_ray


class SweepError(OIError):
    """A sweep did not finish: a trial kept failing, or the sweep was interrupted."""


#: Name of a trial's folder inside the Tune experiment.
TRIAL_DIR = "point_{index:05d}"
#: Key under which a trial reports its result (as JSON text, so any plain structure fits).
RESULT_KEY = "oi_result"


def trial_index(result: Any) -> int | None:
    """The grid point of a Tune ``Result``: its config's ``index``, else its folder's name
    (:data:`TRIAL_DIR`); None for a trial that left neither (one still pending when Ctrl-C
    stopped the grid has no config)."""
    index = (result.config or {}).get("index")
    if isinstance(index, int):
        return index
    match = re.fullmatch(r"point_(\d+)", Path(str(getattr(result, "path", "") or "")).name)
    return int(match[1]) if match else None


def finished_trials(experiment: Path) -> int:
    """Trials of a Tune experiment folder that reported a result."""
    return sum(1 for p in experiment.glob("point_*/result.json") if p.stat().st_size > 0)


def run_grid(trial: Callable[[dict[str, Any]], dict[str, Any]], points: list[dict[str, Any]], *,
             storage: Path, name: str, max_failures: int = 2, cpus_per_trial: float = 1.0,
             max_concurrent_trials: int = 0,
             on_resume: Callable[[str, int, int], None] | None = None) -> list[dict[str, Any]]:
    """Run ``trial(point)`` for every point as a Tune trial; results in the points' order.

    Needs an open Ray session. A Tune experiment ``storage/name`` that already exists is
    restored: trials that finished keep their results, the others (interrupted, or failed) run.
    ``name`` should therefore encode everything that decides the results.

    Args:
        trial: Computes one point's result (plain types); runs in Tune's trial process.
        points: The grid points.
        storage: Folder of Tune experiments (absolute; on a cluster of several machines, one
            that every node sees, or Tune's results of other nodes' trials stay there).
        name: The experiment's folder name.
        max_failures: Reruns of a failed trial (an exception, its worker or node lost).
        cpus_per_trial: CPUs reserved for each trial (on one node).
        max_concurrent_trials: Trials running at once at most (0: as many as the CPUs allow).
        on_resume: Called with the experiment's path, how many trials had finished and how
            many there are, when an existing experiment is resumed.

    Raises:
        SweepError: no node has ``cpus_per_trial`` CPUs; a trial still failed after
            ``max_failures`` reruns (naming the point and the error's last line), or the grid
            stopped before every trial finished (Ctrl-C).
    """
    ray = require_ray()
    largest = max((float(n["Resources"].get("CPU", 0)) for n in ray.nodes() if n.get("Alive")),
                  default=0.0)
    if cpus_per_trial > largest:
        raise SweepError(f"cpus_per_trial {cpus_per_trial:g} is more than any node of the cluster has "
                         f"({largest:g} CPUs): a trial runs on one node; lower cpus_per_trial")
    # Tune's newer console output ignores ``verbose=0``; the classic one honours it (the command
    # prints its own table).
    os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "0")
    from ray import tune

    def trainable(config: dict[str, Any]) -> None:
        result = trial(points[config["index"]])
        mean = float(sum(result.get("per_seed", [math.nan]))) / max(1, len(result.get("per_seed", [])))
        tune.report({RESULT_KEY: json.dumps(result), "mean_length": mean})

    resources = tune.with_resources(trainable, {"cpu": cpus_per_trial})
    experiment = storage / name
    run_config = tune.RunConfig(
        name=name,
        storage_path=str(storage),
        failure_config=tune.FailureConfig(max_failures=max_failures),
        verbose=0,
    )
    if tune.Tuner.can_restore(str(experiment)):
        if on_resume is not None:
            on_resume(str(experiment), finished_trials(experiment), len(points))
        tuner = tune.Tuner.restore(str(experiment), trainable=resources, resume_unfinished=True,
                                   resume_errored=True)
    else:
        tuner = tune.Tuner(
            resources,
            param_space={"index": tune.grid_search(list(range(len(points))))},
            tune_config=tune.TuneConfig(
                num_samples=1,
                max_concurrent_trials=max_concurrent_trials or None,
                reuse_actors=True,
                trial_dirname_creator=lambda t: TRIAL_DIR.format(index=t.config["index"]),
            ),
            run_config=run_config,
        )
    tune_logger = logging.getLogger("ray.tune")
    level = tune_logger.level
    tune_logger.setLevel(logging.ERROR)  # Tune's multi-line notes on Ctrl-C; the command says one
    try:
        grid = tuner.fit()
    finally:
        tune_logger.setLevel(level)
    results: list[dict[str, Any] | None] = [None] * len(points)
    for result in (grid[i] for i in range(len(grid))):
        index = trial_index(result)
        if index is None or not 0 <= index < len(points):
            continue  # a trial that never reported (pending or running when the grid stopped)
        if result.error is not None:
            last = (str(result.error).strip().splitlines() or [type(result.error).__name__])[-1]
            raise SweepError(f"trial {index} (setting {points[index]}) failed after {max_failures} "
                             f"rerun(s): {last}")
        if result.metrics and RESULT_KEY in result.metrics:
            results[index] = json.loads(result.metrics[RESULT_KEY])
    missing = [i for i, r in enumerate(results) if r is None]
    if missing:
        raise SweepError(f"the sweep stopped with {len(points) - len(missing)} of {len(points)} trials "
                         f"done; start it again to resume (Tune experiment {experiment})")
    return [r for r in results if r is not None]
