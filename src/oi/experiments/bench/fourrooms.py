"""``oi bench fourrooms``: environment steps per second of each agent, fast path and plain
Gymnasium path, medians over repeats, each against a yardstick measured in the same run.

The compiled loops' yardstick is the plain numba Option-Critic kernel
(:mod:`oi.experiments.bench.fourrooms_plain`: the same updates and draws as OC's compiled loop,
written as one function on the tables by index); the Gymnasium path's is the environment alone,
stepped with random actions through the same ``gym.make`` wrappers. The repeats are interleaved
(yardstick, then every method, per repeat) so that a change of load on a shared machine moves
both sides of a ratio. Steps per second are reported in wall time and in CPU time of this
process (steadier where other work shares the cores).
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np

from oi.agents.config import OptionCriticConfig, preset
from oi.agents.tabular import make_agent
from oi.agents.tabular.world import generators
from oi.experiments.bench.fourrooms_plain import run_plain_option_critic
from oi.experiments.budget import check_gym_episodes, check_runs
from oi.experiments.paper.problems import make_problem
from oi.runners.compiled import train_fast
from oi.runners.sequential import train

BENCH_METHODS = ("ac", "oc", "oi", "noint")
#: The goals of issue 16, steps/s: compiled loops, Gymnasium path.
GOAL_FAST, GOAL_GYM = 4_000_000, 100_000


def _timed(run: Any) -> tuple[int, float, float]:
    """``(steps, wall s, CPU s)`` of ``run()``, which returns its steps."""
    w0, c0 = time.perf_counter(), time.process_time()
    steps = int(run())
    return steps, time.perf_counter() - w0, max(time.process_time() - c0, 1e-9)


def _rates(samples: list[tuple[int, float, float]]) -> dict[str, Any]:
    wall = [steps / w for steps, w, _ in samples]
    cpu = [steps / c for steps, _, c in samples]
    return {"wall": statistics.median(wall), "cpu": statistics.median(cpu), "repeats": wall}


def bench_fourrooms(episodes: int = 1000, repeats: int = 5, slip: str = "paper",
                    profile: bool = False) -> dict[str, Any]:
    """Median steps per second of each method over ``repeats`` runs of ``episodes`` episodes
    (compiled) and of ``episodes / 20`` episodes (Gymnasium path, ``repeats / 2`` runs), each
    with its ratio to its yardstick; ``profile``: also the pieces of a step
    (:func:`oi.experiments.bench.fourrooms_profile.profile_pieces`)."""
    check_bench(episodes, repeats)
    problem = make_problem("oi/FourRooms-v0", 1000, slip=slip)
    world, n_states, tables, max_steps = problem.world, problem.n_states, problem.tables, \
        problem.max_steps
    start = time.perf_counter()
    configs = {m: preset(m) for m in BENCH_METHODS}
    for config in configs.values():
        train_fast(config, world, n_states, tables, 1, 2, 0)
    for config in configs.values():  # the Gymnasium path's kernels load (or compile) here
        train(problem.make_env(), make_agent(config, n_states, 4, tables, seed=0), 1, seed=0)
    plain_ok = slip == "paper"
    oc_config = configs["oc"]
    assert isinstance(oc_config, OptionCriticConfig)
    if plain_ok:
        run_plain_option_critic(oc_config, world, n_states, 1, 2, generators(0))
    compile_s = time.perf_counter() - start

    fast: dict[str, list[tuple[int, float, float]]] = {m: [] for m in ("plain", *BENCH_METHODS)}
    for r in range(repeats):
        if plain_ok:
            fast["plain"].append(_timed(lambda r=r: run_plain_option_critic(
                oc_config, world, n_states, episodes, max_steps, generators(r))[0].sum()))
        for method, config in configs.items():
            fast[method].append(_timed(lambda r=r, config=config: train_fast(
                config, world, n_states, tables, episodes, max_steps, r)[0][:, 0].sum()))

    gym_episodes = max(1, episodes // 20)
    gym: dict[str, list[tuple[int, float, float]]] = {m: [] for m in ("env", *BENCH_METHODS)}
    for r in range(max(1, repeats // 2)):
        gym["env"].append(_timed(lambda r=r: _env_alone(problem, gym_episodes, r)))
        for method, config in configs.items():
            env = problem.make_env()
            agent = make_agent(config, n_states, 4, tables, seed=r)
            gym[method].append(_timed(
                lambda env=env, agent=agent, r=r: train(env, agent, gym_episodes, seed=r)
                .lengths.sum()))

    plain = _rates(fast["plain"]) if plain_ok else None
    env_alone = _rates(gym["env"])
    report: dict[str, Any] = {
        "episodes": episodes, "repeats": repeats, "slip": slip, "compile_s": round(compile_s, 3),
        "goals": {"fast_steps_per_s": GOAL_FAST, "gym_steps_per_s": GOAL_GYM},
        "yardsticks": {
            "plain_oc_steps_per_s": round(plain["wall"]) if plain else None,
            "plain_oc_cpu_steps_per_s": round(plain["cpu"]) if plain else None,
            "gym_env_alone_steps_per_s": round(env_alone["wall"]),
            "gym_env_alone_cpu_steps_per_s": round(env_alone["cpu"]),
        },
        "methods": {},
    }
    for method in BENCH_METHODS:
        f, g = _rates(fast[method]), _rates(gym[method])
        report["methods"][method] = {
            "fast_steps_per_s": round(f["wall"]),
            "fast_cpu_steps_per_s": round(f["cpu"]),
            "fast_vs_plain": round(f["cpu"] / plain["cpu"], 2) if plain else None,
            "gym_steps_per_s": round(g["wall"]),
            "gym_cpu_steps_per_s": round(g["cpu"]),
            "gym_vs_env_alone": round(g["cpu"] / env_alone["cpu"], 2),
            "speedup": round(f["cpu"] / g["cpu"], 1),
            "fast_repeats": [round(x) for x in f["repeats"]],
        }
    if profile:
        from oi.experiments.bench.fourrooms_profile import profile_pieces

        report["profile"] = profile_pieces(problem)
    return report


def _env_alone(problem: Any, episodes: int, seed: int) -> int:
    """Steps of ``episodes`` episodes of the Gymnasium environment under uniformly random
    actions (drawn ahead, one generator of ``seed``)."""
    env = problem.make_env()
    actions = np.random.default_rng(seed).integers(0, 4, size=problem.max_steps).tolist()
    steps = 0
    env.reset(seed=seed)
    for _ in range(episodes):
        for action in actions:
            steps += 1
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
        env.reset()
    return steps


def format_bench(report: dict[str, Any]) -> str:
    """The report as the table ``oi bench fourrooms`` prints."""
    y = report["yardsticks"]
    lines = [f"Four-Rooms steps/s, medians of {report['repeats']} x {report['episodes']} episodes "
             f"(compiled) and {max(1, report['repeats'] // 2)} x "
             f"{max(1, report['episodes'] // 20)} (Gymnasium); ratios in CPU time, to the "
             "yardstick of this run"]
    plain = (f"{y['plain_oc_steps_per_s']:>11,.0f} (CPU {y['plain_oc_cpu_steps_per_s']:,.0f})"
             if y["plain_oc_steps_per_s"] is not None else "  (paper slip only)")
    lines.append(f"{'yardstick':>9}: plain numba OC kernel {plain}   Gymnasium env alone "
                 f"{y['gym_env_alone_steps_per_s']:,.0f} (CPU "
                 f"{y['gym_env_alone_cpu_steps_per_s']:,.0f})")
    for method, row in report["methods"].items():
        vs_plain = f"x{row['fast_vs_plain']:.2f}" if row["fast_vs_plain"] is not None else "  -  "
        lines.append(
            f"{method:>9}: fast {row['fast_steps_per_s']:>11,.0f} (CPU "
            f"{row['fast_cpu_steps_per_s']:>10,.0f}, {vs_plain} plain, "
            f"{row['fast_cpu_steps_per_s'] / GOAL_FAST:.2f} of 4M)   gymnasium "
            f"{row['gym_steps_per_s']:>8,.0f} (CPU {row['gym_cpu_steps_per_s']:>8,.0f}, "
            f"x{row['gym_vs_env_alone']:.2f} env alone, "
            f"{row['gym_cpu_steps_per_s'] / GOAL_GYM:.2f} of 100k)")
    lines.append(f"compile/load time {report['compile_s']:.2f} s")
    if "profile" in report:
        lines.append("pieces (CPU time per call, medians):")
        lines.extend(f"  {name}: {value:,.3f}" for name, value in report["profile"].items())
    return "\n".join(lines)


def check_bench(episodes: int, repeats: int) -> None:
    """Refuse, before any work, a benchmark beyond :mod:`oi.experiments.budget`: ``episodes x
    repeats`` compiled episodes per method and the yardstick, 1/20 of the episodes x half the
    repeats on the Gymnasium path (the methods and the environment alone)."""
    check_runs(len(BENCH_METHODS) + 1, repeats, episodes)
    check_gym_episodes((len(BENCH_METHODS) + 1) * max(1, episodes // 20) * max(1, repeats // 2),
                       "--episodes/20 x --repeats/2 x 5 runs")
