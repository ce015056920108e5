"""``oi bench fourrooms``: environment steps per second of each agent, fast path and plain
Gymnasium path, medians over repeats."""

from __future__ import annotations

import statistics
import time
from typing import Any

from oi.agents.config import preset
from oi.agents.tabular import make_agent
from oi.experiments.budget import check_gym_episodes, check_runs
from oi.experiments.paper.problems import make_problem
from oi.runners.compiled import train_fast
from oi.runners.sequential import train

BENCH_METHODS = ("ac", "oc", "oi", "noint")


def bench_fourrooms(episodes: int = 1000, repeats: int = 5, slip: str = "paper"
                    ) -> dict[str, Any]:
    """Median steps per second of each method over ``repeats`` runs of ``episodes`` episodes."""
    check_bench(episodes, repeats)
    problem = make_problem("oi/FourRooms-v0", 1000, slip=slip)
    start = time.perf_counter()
    configs = {m: preset(m) for m in BENCH_METHODS}
    for config in configs.values():
        train_fast(config, problem.world, problem.n_states, problem.tables, 1, 2, 0)
    compile_s = time.perf_counter() - start
    report: dict[str, Any] = {"episodes": episodes, "repeats": repeats, "slip": slip,
                              "compile_s": round(compile_s, 3), "methods": {}}
    for method, config in configs.items():
        fast = []
        for r in range(repeats):
            t0 = time.perf_counter()
            stats, _ = train_fast(config, problem.world, problem.n_states, problem.tables,
                                  episodes, problem.max_steps, r)
            fast.append(stats[:, 0].sum() / (time.perf_counter() - t0))
        gym_rates = []
        gym_episodes = max(1, episodes // 20)
        for r in range(max(1, repeats // 2)):
            env = problem.make_env()
            agent = make_agent(config, problem.n_states, 4, problem.tables, seed=r)
            t0 = time.perf_counter()
            stats_gym = train(env, agent, gym_episodes, seed=r)
            gym_rates.append(stats_gym.lengths.sum() / (time.perf_counter() - t0))
        fast_rate = statistics.median(fast)
        gym_rate = statistics.median(gym_rates)
        report["methods"][method] = {
            "fast_steps_per_s": round(fast_rate),
            "gym_steps_per_s": round(gym_rate),
            "speedup": round(fast_rate / gym_rate, 1),
            "fast_repeats": [round(x) for x in fast],
        }
    return report


def check_bench(episodes: int, repeats: int) -> None:
    """Refuse, before any work, a benchmark beyond :mod:`oi.experiments.budget`: ``episodes x
    repeats`` compiled episodes per method, 1/20 of the episodes x half the repeats on the
    Gymnasium path."""
    check_runs(len(BENCH_METHODS), repeats, episodes)
    check_gym_episodes(len(BENCH_METHODS) * max(1, episodes // 20) * max(1, repeats // 2),
                       "--episodes/20 x --repeats/2 x 4 methods")
