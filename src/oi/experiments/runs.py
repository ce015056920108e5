"""Independent runs of tabular methods, spread over worker processes or Ray tasks
(:func:`oi.runners.spread.spread`), with a progress bar.

Each run's seed is derived from the master seed, the method and the run index alone
(``SeedSequence([seed, method, run])``), and results are stored by index, so the outcome does not
depend on ``--jobs``, on the backend (``local`` processes or one Ray task per (method, run)) or on
the order in which the runs finish: at the same seed both backends give the same results, byte
for byte.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from tqdm import tqdm

from oi.agents.config import METHODS, AgentConfig, OptionInterruptionConfig
from oi.errors import ConfigError
from oi.experiments.budget import check_episode_cap, check_runs, effective_jobs
from oi.experiments.paper.problems import Problem, make_problem
from oi.runners.compiled import train_fast
from oi.runners.ray_cluster import Backend, current_backend, ray_session
from oi.runners.ray_tasks import map_tasks
from oi.runners.spread import spread

#: Stable method numbers for seeding.
METHOD_NUMBER = {name: i for i, name in enumerate(sorted(METHODS))}


def run_seed(seed: int, method: str, run: int) -> int:
    """The seed of one run: a pure function of the master seed, the method and the run index."""
    state = np.random.SeedSequence([seed, METHOD_NUMBER[method], run]).generate_state(1)
    return int(state[0] & 0x7FFFFFFF)


@dataclass
class MethodResult:
    """All runs of one method.

    Attributes:
        method: Short name.
        config: The config every run used.
        stats: ``int64[runs, episodes, 3]``: length, options started, options interrupted.
        arrays: Learned arrays stacked over runs (``name -> [runs, ...]``).
        seeds: The per-run seeds.
    """

    method: str
    config: AgentConfig
    stats: np.ndarray
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    seeds: list[int] = field(default_factory=list)

    @property
    def lengths(self) -> np.ndarray:
        """``[runs, episodes]`` episode lengths."""
        return self.stats[:, :, 0]

    @property
    def option_duration(self) -> np.ndarray:
        """``[runs, episodes]`` mean option duration per episode."""
        return self.stats[:, :, 0] / np.maximum(self.stats[:, :, 1], 1)


_PROBLEM: Problem | None = None
_PROBLEM_SPEC: tuple[str, int, tuple[tuple[str, Any], ...]] | None = None


def _worker_problem(spec: tuple[str, int, tuple[tuple[str, Any], ...]]) -> Problem:
    global _PROBLEM, _PROBLEM_SPEC
    if _PROBLEM is None or spec != _PROBLEM_SPEC:
        _PROBLEM = make_problem(spec[0], spec[1], **dict(spec[2]))
        _PROBLEM_SPEC = spec
    return _PROBLEM


def one_run(task: tuple[Any, ...]) -> tuple[str, int, np.ndarray, dict[str, np.ndarray]]:
    """One compiled run: ``task`` is ``(problem spec, label, config, run index, episodes, seed)``;
    returns ``(label, run index, stats[episodes, 3], learned arrays)``."""
    spec, method, config, run, n_episodes, seed = task
    problem = _worker_problem(spec)
    stats, arrays = train_fast(config, problem.world, problem.n_states, problem.tables,
                               n_episodes, problem.max_steps, seed)
    return method, run, stats, arrays


def check_configs(configs: dict[str, AgentConfig]) -> None:
    """Refuse a config filed under another method's name (the name seeds the runs and labels the
    results): ``noint`` must hold an Option-Interruption config without interruption, ``oi`` one
    with it, ``ac`` and ``oc`` their own configs."""
    for name, config in configs.items():
        if name not in METHOD_NUMBER:
            raise ConfigError(f"unknown method {name!r}; expected some of {sorted(METHODS)}")
        expected = METHODS[name]
        if not isinstance(config, expected):
            raise ConfigError(f"method {name!r} needs a {expected.__name__}, got "
                              f"{type(config).__name__}")
        if isinstance(config, OptionInterruptionConfig) and config.interruption != (name == "oi"):
            raise ConfigError(f"method {name!r} is filed with interruption={config.interruption}; "
                              "oi runs with interruption, noint without")


def check_request(problem: Problem, configs: dict[str, AgentConfig], runs: int, episodes: int,
                  keep_arrays: Sequence[str] = ("oi", "noint"), settings: int = 1) -> None:
    """Refuse, before any work, a request beyond the limits of :mod:`oi.experiments.budget`."""
    check_episode_cap(problem.max_steps)
    check_runs(len(configs), runs, episodes, settings=settings,
               kept_methods=sum(1 for m in configs if m in keep_arrays),
               n_states=problem.n_states, n_options=problem.tables.n_options)


def run_methods(problem: Problem, configs: dict[str, AgentConfig], runs: int, episodes: int,
                seed: int, jobs: int | None = 1, progress: bool = True,
                keep_arrays: Sequence[str] = ("oi", "noint"),
                backend: Backend | None = None) -> dict[str, MethodResult]:
    """Run every method ``runs`` times for ``episodes`` episodes each.

    Args:
        problem: The environment and options.
        configs: Method short name -> config (the name must match the config: see
            :func:`check_configs`).
        runs: Independent runs per method.
        episodes: Episodes per run.
        seed: Master seed.
        jobs: Worker processes of the local backend (1: in this process; None: the usable
            cores), capped by :func:`oi.experiments.budget.effective_jobs`; not read by Ray.
        progress: Show a progress bar on stderr.
        keep_arrays: Methods whose learned arrays are kept (for diagnostics).
        backend: ``local`` worker processes, or one Ray task per (method, run), retried if its
            worker is lost (None: :func:`oi.runners.ray_cluster.current_backend`).

    Raises:
        ConfigError: a misfiled config, or a request beyond :mod:`oi.experiments.budget`.
    """
    check_configs(configs)
    check_request(problem, configs, runs, episodes, keep_arrays)
    backend = current_backend() if backend is None else backend
    jobs = effective_jobs(jobs, len(configs) * runs)
    spec = (problem.env_id, problem.max_steps, tuple(sorted(problem.env_kwargs.items())))
    # Compile (or load from numba's cache) once in this process so that forked workers inherit it.
    for config in configs.values():
        train_fast(config, problem.world, problem.n_states, problem.tables, 1, 2, 0)
    tasks = [(spec, m, c, r, episodes, run_seed(seed, m, r))
             for m, c in configs.items() for r in range(runs)]
    results = {m: MethodResult(m, c, np.zeros((runs, episodes, 3), dtype=np.int64),
                               seeds=[run_seed(seed, m, r) for r in range(runs)])
               for m, c in configs.items()}
    bar = tqdm(total=len(tasks), desc="runs", unit="run", disable=not progress, file=sys.stderr,
               dynamic_ncols=True)
    try:
        outputs = (output for _, output in spread(one_run, tasks, jobs=jobs, backend=backend,
                                                   chunksize=max(1, runs // (4 * jobs))))
        _collect(outputs, results, keep_arrays, runs, bar)
    finally:
        bar.close()
    return results


def _collect(outputs: Any, results: dict[str, MethodResult], keep: Sequence[str], runs: int,
             bar: tqdm) -> None:
    for method, run, stats, arrays in outputs:
        result = results[method]
        result.stats[run] = stats
        if method in keep:
            for name, value in arrays.items():
                if name not in result.arrays:
                    result.arrays[name] = np.zeros((runs, *value.shape), dtype=value.dtype)
                result.arrays[name][run] = value
        bar.update(1)


def _train_one_agent(task: tuple[Any, ...]) -> tuple[float, int, bytes]:
    """Train one tabular agent on the Gymnasium path; its mean length over the last tenth of the
    episodes, how many episodes that is, and the agent saved as ``.npz`` bytes."""
    import tempfile

    from oi.agents.tabular import make_agent
    from oi.runners.sequential import train

    env_id, max_steps, slip, config, episodes, seed = task
    problem = make_problem(env_id, max_steps, slip=slip)
    agent = make_agent(config, problem.n_states, 4, problem.tables, seed)
    stats = train(problem.make_env(), agent, episodes, seed=seed)
    tail = stats.lengths[-max(1, episodes // 10):]
    with tempfile.TemporaryDirectory(prefix="oi-agent-") as tmp:
        path = os.path.join(tmp, "agent.npz")
        agent.save(path)
        with open(path, "rb") as handle:
            saved = handle.read()
    return float(tail.mean()), len(tail), saved


def train_saved_agent(task: tuple[Any, ...], *, backend: Backend | None = None) -> tuple[float, int, bytes]:
    """``oi train fourrooms``: train one agent here, or as one Ray task (retried if its worker
    is lost); the same seed gives the same agent on both backends.

    Args:
        task: ``(env_id, max_steps, slip, config, episodes, seed)``.
        backend: Where (None: the current backend).

    Returns:
        The mean length of the last tenth of the episodes, their number, and the saved agent
        (``.npz`` bytes, for the caller to write where it was asked).
    """
    backend = current_backend() if backend is None else backend
    if not backend.is_ray:
        return _train_one_agent(task)
    with ray_session(backend):
        ((_, result),) = list(map_tasks(_train_one_agent, [task]))
    return result  # type: ignore[no-any-return]
