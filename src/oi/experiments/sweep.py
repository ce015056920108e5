"""Grid sweeps of tabular and deep settings, locally or as Ray Tune trials.

A sweep (:class:`oi.experiments.sweep_file.SweepSpec`, from ``oi sweep fourrooms --grid ...`` or
a sweep file) runs every grid point with its seeds, and reports for each point the mean of the
score over its seeds with a 95% bootstrap interval, best point first.

* Four-Rooms (by which the ``fourrooms`` preset was chosen): a run's score is its mean episode
  length over all episodes (the area under Fig. 3's curve): it rewards learning both fast and
  well. Seeds are runs, seeded ``SeedSequence([seed, method, run])`` as in Table I.
* Exploration (Fig. 6): a seed's score is the mean episode length over every worker's episodes
  (the area under Fig. 6's curve); seed ``s`` trains with master seed ``seed + s``.

On the ``ray`` backend each grid point is one Tune trial (``Tuner`` with ``grid_search``) that runs
its seeds inside (a trial costs about 1.7 s of Tune's own time here, so one per seed would cost
more than many small runs); a failed trial is rerun (``FailureConfig``) and an interrupted
sweep resumes when the same sweep is started again. Tabular results are the same, byte for byte,
on both backends.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from oi.agents.config import METHODS, parse_setting, preset
from oi.agents.deep.config import check_segment
from oi.errors import ConfigError
from oi.experiments.budget import check_frames
from oi.experiments.paper.problems import make_problem
from oi.experiments.runs import check_request, run_methods
from oi.experiments.stats import bootstrap_indices, mean_estimate
from oi.experiments.sweep_file import SweepSpec, deep_configs
from oi.runners.ray_cluster import LOCAL, Backend, current_backend

#: Bootstrap resamples of a grid point's seeds.
N_BOOTSTRAP = 1000


def parse_grid(method: str, items: list[str]) -> dict[str, list[Any]]:
    """``["lr_meta=0.1,1"]`` -> ``{"lr_meta": [0.1, 1.0]}``, typed by the method's config."""
    if method not in METHODS:
        raise ConfigError(f"unknown method {method!r}; expected one of {sorted(METHODS)}")
    if not items:
        raise ConfigError("give at least one --grid FIELD=V1,V2,...")
    grid: dict[str, list[Any]] = {}
    for item in items:
        field, sep, values = item.partition("=")
        if not sep or not values:
            raise ConfigError(f"--grid takes FIELD=V1,V2,..., got {item!r}")
        if field in grid:
            raise ConfigError(f"--grid names field {field!r} twice; give all its values at once")
        if field == "interruption" and method in ("oi", "noint"):
            raise ConfigError(f"--grid {item!r}: interruption is fixed by the method; sweep oi "
                              "(with interruption) and noint (without) separately")
        grid[field] = [parse_setting(METHODS[method], field, v) for v in values.split(",")]
    return grid


def fourrooms_spec(method: str, grid: dict[str, list[Any]], runs: int, episodes: int, seed: int,
                   slip: str = "paper", max_steps: int = 1000,
                   preset_name: str = "fourrooms") -> SweepSpec:
    """The sweep of ``oi sweep fourrooms`` (one method, a grid of its config fields)."""
    return SweepSpec(experiment="fourrooms", learner=method, grid=grid, seeds=runs, seed=seed,
                     episodes=episodes, slip=slip, max_steps=max_steps, preset=preset_name,
                     name=f"fourrooms-{method}")


def check_sweep(spec: SweepSpec) -> None:
    """Refuse, before any work, a bad setting or a sweep beyond :mod:`oi.experiments.budget`."""
    if spec.experiment == "fourrooms":
        problem = make_problem("oi/FourRooms-v0", spec.max_steps, slip=spec.slip)
        base = preset(spec.learner, spec.preset, **spec.settings)
        check_request(problem, {spec.learner: base}, spec.seeds, spec.episodes, keep_arrays=(),
                      settings=math.prod(len(v) for v in spec.grid.values()))
        for field, values in spec.grid.items():  # a bad value is refused now, not after the others
            for value in values:
                preset(spec.learner, spec.preset, **spec.settings, **{field: value})
    else:
        from oi.runners.envs import network_shape

        agent, run = deep_configs(spec, spec.points()[0], 0)
        frames = spec.seeds * sum(deep_configs(spec, p, 0)[1].frames_at_most() for p in spec.points())
        check_frames(frames, f"{len(spec.points())} grid points x {spec.seeds} seeds", "lower the "
                     "seeds, the grid, total_frames or episodes_per_worker")
        for point in spec.points():
            check_segment(*deep_configs(spec, point, 0))
        network_shape(run, options=agent.uses_options)  # a bad env, map or options fail now


def fourrooms_point(spec: SweepSpec, point: dict[str, Any], jobs: int = 1) -> dict[str, Any]:
    """Train one Four-Rooms grid point's runs (in this process or ``jobs`` local processes).

    Returns:
        ``per_seed`` (each run's mean episode length), ``first_episode`` and ``last_tenth``
        (run-averaged lengths of the first episode and of the last tenth of the episodes).
    """
    problem = make_problem("oi/FourRooms-v0", spec.max_steps, slip=spec.slip)
    config = preset(spec.learner, spec.preset, **spec.settings, **point)
    result = run_methods(problem, {spec.learner: config}, spec.seeds, spec.episodes, spec.seed, jobs,
                         progress=False, keep_arrays=(), backend=LOCAL)[spec.learner]
    lengths = result.lengths.astype(float)
    return {
        "per_seed": [float(v) for v in lengths.mean(axis=1)],
        "first_episode": round(float(lengths[:, 0].mean()), 2),
        "last_tenth": round(float(lengths[:, -max(1, spec.episodes // 10):].mean()), 3),
    }


def exploration_point(spec: SweepSpec, point: dict[str, Any], out: str) -> dict[str, Any]:
    """Train one exploration grid point's seeds one after the other, each in its run folder
    under ``out`` (in this process: a trial is one unit of work).

    Returns:
        ``per_seed`` (each seed's mean episode length over its workers' episodes: with
        ``episodes_per_worker`` N, each worker's first N, the area under Fig. 6's curve; the
        episodes a worker runs on while the others finish theirs are left out),
        ``episodes`` (per seed) and ``runs`` (the run folders).
    """
    from oi.runners.metrics import read_episodes
    from oi.runners.train import train

    per_seed, episodes, runs = [], [], []
    for s in range(spec.seeds):
        agent, run = deep_configs(spec, point, s)
        folder, _ = train(agent, run, out, show_progress=False, tensorboard=False, backend=LOCAL)
        rows = read_episodes(folder.episodes_csv)
        limit = run.episodes_per_worker
        lengths = [row["length"] for row in rows if not limit or row["episode"] <= limit]
        per_seed.append(float(np.mean(lengths)) if lengths else math.nan)
        episodes.append(len(lengths))
        runs.append(str(folder.path))
    return {"per_seed": per_seed, "episodes": episodes, "runs": runs}


def _point_trial(spec: SweepSpec, out: str, jobs: int) -> Callable[[dict[str, Any]], dict[str, Any]]:
    if spec.experiment == "fourrooms":
        return lambda point: fourrooms_point(spec, point, jobs)
    return lambda point: exploration_point(spec, point, out)


def summarise_point(spec: SweepSpec, index: int, point: dict[str, Any],
                    result: dict[str, Any]) -> dict[str, Any]:
    """A table row: the point, the mean score over its seeds and a 95% bootstrap interval
    (resamples seeded by the sweep's seed and the point's index, so both backends agree)."""
    values = np.asarray(result["per_seed"], dtype=float)
    rng = np.random.default_rng([spec.seed, 0x5EE9, index])
    estimate = mean_estimate(values, bootstrap_indices(len(values), N_BOOTSTRAP, rng))
    row = {
        "setting": point,
        "mean_length": round(estimate.value, 3),
        "ci95_low": round(estimate.low, 3),
        "ci95_high": round(estimate.high, 3),
        "seeds": len(values),
    }
    row.update({k: v for k, v in result.items() if k != "per_seed"})
    row["per_seed"] = [round(v, 3) for v in values.tolist()]
    return row


def run_sweep(spec: SweepSpec, *, out: str | Path | None = None, backend: Backend | None = None,
              jobs: int = 1, tune_dir: str | Path | None = None,
              on_resume: Callable[[str, int, int], None] | None = None) -> list[dict[str, Any]]:
    """Run every grid point of ``spec``; rows sorted best (shortest mean length) first.

    Args:
        spec: The sweep.
        out: Folder of the deep runs' run folders (exploration; default ``results/sweeps``).
        backend: ``local`` (the points one after the other here; tabular runs over ``jobs``
            processes) or ``ray`` (one Tune trial per point). None: the current backend.
        jobs: Local worker processes of a tabular point.
        tune_dir: Where Tune keeps its experiment (``ray``; default ``results/tune``). A sweep
            of the same fingerprint found there is resumed: finished trials are kept.
        on_resume: Called with the experiment's path, its finished trials and all its trials
            when resuming.

    Raises:
        ConfigError: a bad setting, or a sweep beyond the limits (before any work).
        SweepError: a trial still failed after ``spec.max_failures`` reruns (``ray``), or the
            sweep was interrupted.
    """
    check_sweep(spec)
    backend = current_backend() if backend is None else backend
    runs_out = str(Path(out if out is not None else Path("results") / "sweeps").absolute())
    points = spec.points()
    if backend.is_ray:
        from oi.runners.ray_cluster import ray_session
        from oi.runners.ray_tune import run_grid

        storage = Path(tune_dir if tune_dir is not None else Path("results") / "tune").absolute()
        with ray_session(backend):
            results = run_grid(_point_trial(spec, runs_out, 1), points, storage=storage,
                               name=spec.tune_name, max_failures=spec.max_failures,
                               cpus_per_trial=spec.cpus_per_trial,
                               max_concurrent_trials=spec.max_concurrent_trials, on_resume=on_resume)
    else:
        trial = _point_trial(spec, runs_out, jobs)
        results = [trial(point) for point in points]
    rows = [summarise_point(spec, i, p, r) for i, (p, r) in enumerate(zip(points, results, strict=True))]
    rows.sort(key=lambda r: (math.isnan(r["mean_length"]), r["mean_length"]))
    return rows


def sweep(method: str, grid: dict[str, list[Any]], runs: int, episodes: int, seed: int,
          jobs: int, slip: str = "paper", max_steps: int = 1000,
          preset_name: str = "fourrooms", backend: Backend | None = None,
          tune_dir: str | Path | None = None) -> list[dict[str, Any]]:
    """Score every combination of one method's ``grid`` on Four-Rooms (``oi sweep fourrooms``);
    rows sorted best (shortest mean length) first.

    Raises:
        ConfigError: a bad setting, or a grid whose runs in all are beyond
            :mod:`oi.experiments.budget` (checked before the first run).
    """
    spec = fourrooms_spec(method, grid, runs, episodes, seed, slip, max_steps, preset_name)
    return run_sweep(spec, backend=backend, jobs=jobs, tune_dir=tune_dir)


def format_sweep(rows: list[dict[str, Any]], top: int) -> str:
    """The best ``top`` rows as text: mean and 95% interval per point, and the best point."""
    tabular = "first_episode" in rows[0] if rows else False
    extra = f" {'first ep':>9} {'last 10%':>9}" if tabular else f" {'episodes':>9}"
    lines = [f"{'mean length':>12} {'95% CI':>21} {'seeds':>5}{extra}  setting"]
    for row in rows[:top]:
        ci = f"[{row['ci95_low']:.2f}, {row['ci95_high']:.2f}]"
        if tabular:
            more = f" {row['first_episode']:>9.2f} {row['last_tenth']:>9.2f}"
        else:
            more = f" {sum(row.get('episodes', [])):>9d}"
        lines.append(f"{row['mean_length']:>12.2f} {ci:>21} {row['seeds']:>5}{more}  {row['setting']}")
    if rows:
        lines.append(f"best: {rows[0]['setting']} (mean length {rows[0]['mean_length']:.2f}, "
                     f"95% CI [{rows[0]['ci95_low']:.2f}, {rows[0]['ci95_high']:.2f}])")
    return "\n".join(lines)

