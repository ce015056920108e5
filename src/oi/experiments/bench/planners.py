"""What the planner machinery costs, against yardsticks measured in the same run (``oi bench planners``).

* **Lookahead** (:class:`oi.explorers.lookahead.LookaheadExplorer`): whole episodes with its
  simulations compiled (:mod:`oi.explorers.rollout`, the default) and in Python (the classic
  explorer stepping the environment, :meth:`LookaheadExplorer.simulate_in_python`): wall time per
  episode and per decision, simulated steps, and whether both took the same path (they must).
* **Teacher's labels**: at the classic rule's decisions, the rest of the episode after each of
  the ``k`` best targets, bounded by the best so far plus ``slack`` (the teacher of issue 13):
  in Python, compiled, and compiled with the memo of moments already simulated
  (:func:`oi.explorers.rollout.rest_of_episode`); time per label, and the same costs.
* **Option machinery**: whole episodes of the frontier explorer alone and of the planner options
  always choosing ``gain_rate`` (``target_1``), which take the same path, through an
  :class:`oi.options.OptionsWrapper` with and without features; and the same for ``targets-nodes-8``
  (as the learned explorer deploys them) against ``frontier-gain-nodes`` alone: wall time per
  episode, steps/s and the ratio of steps/s to the explorer's (issue 16 asks at least 0.5).
* **Shipped learned explorer** (:func:`oi.models.load_explorer`, as deployed: greedy with its
  ``greedy_termination``): whole episodes (features, network, planner, the option machinery) on
  each map from the start ``seed``, against :data:`oi.models.REFERENCE` (``frontier-gain-nodes``)
  from the same start, with the environment's own step cap (as ``oi ship`` evaluates it): median
  seconds per episode of each, their ratio (issue 13 asks at most 3), and the path each took.

Every figure is a median over ``repeats``, the variants interleaved within each repeat, so that
the ratios hold while the machine's load changes.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.lookahead import LookaheadExplorer
from oi.explorers.rollout import RolloutStart, rest_of_episode
from oi.explorers.utility import RULES, UtilityExplorer
from oi.options import OptionsWrapper
from oi.options.library.planners import planner_options, target_options
from oi.planning.targets import BEST_CLASSIC_RULE, plan_route

_RULE = BEST_CLASSIC_RULE
#: The yardstick of the ``targets-nodes`` options (as the learned explorer deploys them).
NODES_BASE = "frontier-gain-nodes explorer alone"
#: The most wall time per episode the shipped explorer may take, in units of the reference's
#: (issue 13).
SHIPPED_TARGET_RATIO = 3.0


class _PythonLookahead(LookaheadExplorer):
    """The lookahead simulating in Python (the reference the compiled rollout is checked against)."""

    def _simulate(self, view: Any, pick: tuple[int, int, int], bound: float) -> float:
        return self.simulate_in_python(view, pick, bound)


def _episode(env: ExplorationEnv, policy: Any, seed: int) -> list[int]:
    obs, info = env.reset(seed=seed)
    actions: list[int] = []
    while True:
        a = policy(obs, info)
        if getattr(policy, "done", False):
            return actions
        obs, _, terminated, truncated, info = env.step(a)
        actions.append(a)
        if terminated or truncated:
            return actions


def _option_episode(env: ExplorationEnv, factory: Callable[[Any], Any], features: bool, seed: int) -> int:
    wrapped = OptionsWrapper(env, factory, features=features)
    _, info = wrapped.reset(seed=seed)
    steps, running = 0, -1
    while True:
        if running < 0:
            if not info["option_available"][0]:
                return steps
            running = 0
        _, _, terminated, truncated, info = wrapped.step(running)
        steps += 1
        if info["option_finished"]:
            running = -1
        if terminated or truncated:
            return steps


def _labels(env: ExplorationEnv, seed: int, decisions: int, k: int, slack: float) -> dict[str, Any]:
    """The teacher's labels at the first ``decisions`` decisions of a classic episode, three ways."""
    explorer = UtilityExplorer(env, _RULE)
    obs, info = env.reset(seed=seed)
    times: dict[str, float] = {"python": 0.0, "compiled": 0.0, "compiled + memo": 0.0}
    steps: dict[str, int] = {"compiled": 0, "compiled + memo": 0}
    memo: dict[tuple[int, ...], int] = {}
    labels, same, seen = 0, True, 0
    reference = LookaheadExplorer(env, candidates=k)
    while labels < decisions:
        a = explorer(obs, info)
        if explorer.done:
            break
        if explorer.decisions != seen:  # a decision was just taken here: label the moment
            seen = explorer.decisions
            labels += 1
            view = explorer.planner.prepare(env.option_state().view())
            targets = explorer.planner.targets(view)
            picks = [(int(targets.cells[i, 0]), int(targets.cells[i, 1]), int(targets.gain_pixels[i]))
                     for i in explorer.planner.order(view, _RULE)[:k].tolist()]
            costs: dict[str, list[float]] = {}
            for name in times:
                began = time.perf_counter()
                best, row = math.inf, []
                start = RolloutStart(env, explorer.planner, _RULE, view) if name != "python" else None
                for pick in picks:
                    if start is None:
                        reference.planner = explorer.planner  # simulate from the explorer's planner
                        cost = reference.simulate_in_python(view, pick, best + slack)
                    else:
                        route = plan_route(view, pick[:2], pick[2])
                        rest = rest_of_episode(start, route, best + slack,
                                               memo if name == "compiled + memo" else None)
                        cost = rest.cost if rest.exact else math.inf
                        steps[name] += rest.steps
                    # past the bound the cost is not known without the memo (with it, it may be)
                    row.append(cost if cost <= best + slack else math.inf)
                    best = min(best, cost)
                times[name] += time.perf_counter() - began
                costs[name] = row
            same = same and costs["python"] == costs["compiled"] == costs["compiled + memo"]
        obs, _, terminated, truncated, info = env.step(a)
        if terminated or truncated:
            break
    return {"labels": labels, "seconds": times, "simulated_steps": steps, "same_costs": same}


def _shipped(maps: tuple[str, ...], seed: int, repeats: int) -> dict[str, Any]:
    """The shipped explorer's deployed episodes against the reference's, interleaved per map."""
    from oi.experiments.evaluate import frontier_episode, learned_episode_with
    from oi.models import REFERENCE, deployed_agent, load_explorer

    model, agent, run = load_explorer()  # one torch thread, as the evaluation runs it
    agent, greedy = deployed_agent(agent)
    envs = {m: ExplorationEnv(map_name=m) for m in maps}
    learned_episode_with(model, agent, run, "studio", seed, greedy=greedy)  # warm, outside the timings
    seconds: dict[str, dict[str, list[float]]] = {m: {"learned": [], "classic": []} for m in maps}
    paths: dict[str, dict[str, Any]] = {}
    for _ in range(repeats):
        for m in maps:
            began = time.perf_counter()
            mine = learned_episode_with(model, agent, run, m, seed, greedy=greedy)
            middle = time.perf_counter()
            theirs = frontier_episode(envs[m], seed, explorer=REFERENCE)
            seconds[m]["learned"].append(middle - began)
            seconds[m]["classic"].append(time.perf_counter() - middle)
            paths[m] = {"learned_steps": int(mine["steps"]),
                        "learned_path_length": float(mine["path_length"]),
                        "learned_collisions": int(mine["collisions"]), "classic_steps": int(theirs["steps"]),
                        "classic_path_length": float(theirs["path_length"])}
    rows = {m: {"learned_seconds": round(float(np.median(s["learned"])), 4),
                "classic_seconds": round(float(np.median(s["classic"])), 4), **paths[m]}
            for m, s in seconds.items()}
    for row in rows.values():
        row["ratio"] = round(row["learned_seconds"] / max(row["classic_seconds"], 1e-9), 2)
    learned = float(np.median([r["learned_seconds"] for r in rows.values()]))
    classic = float(np.median([r["classic_seconds"] for r in rows.values()]))
    total = sum(r["classic_seconds"] for r in rows.values())
    return {"reference": REFERENCE,
            "policy": f"greedy ({agent.greedy_termination})" if greedy else "sampled",
            "learned_seconds_per_episode": round(learned, 4),
            "classic_seconds_per_episode": round(classic, 4),
            "ratio": round(learned / max(classic, 1e-9), 2),
            "ratio_of_totals": round(sum(r["learned_seconds"] for r in rows.values()) / max(total, 1e-9), 2),
            "target_ratio": SHIPPED_TARGET_RATIO, "maps": rows}


def bench_planners(*, maps: tuple[str, ...] = ("house-1000000", "house-1000001"), seed: int = 0,
                   repeats: int = 3, lookahead: bool = True, labels: int = 10, k: int = 4,
                   slack: float = 10.0, max_steps: int = 10_000, shipped: bool = True) -> dict[str, Any]:
    """The figures of the module docstring on ``maps`` (one start, ``seed``), medians of ``repeats``.

    Args:
        maps: Exploration maps (built-in names, ``house-SEED`` or files).
        seed: The episodes' start.
        repeats: Repeats (interleaved variants; medians reported).
        lookahead: Also time the lookahead's whole episodes (the Python variant takes seconds to
            minutes per episode).
        labels: Decisions labelled per map by the teacher's simulations (0: none).
        k: Candidates per label; ``slack``: steps beyond the best a simulation may run.
        max_steps: The episodes' step cap (not the shipped explorer's: the environment's own).
        shipped: Also time the shipped learned explorer against the reference.
    """
    envs = {m: ExplorationEnv(map_name=m, max_steps=max_steps) for m in maps}
    warm = ExplorationEnv(map_name="studio", max_steps=max_steps)
    _episode(warm, LookaheadExplorer(warm), seed)  # compile once, outside the timings
    _option_episode(warm, lambda e: target_options(e, k=8), True, seed)
    out: dict[str, Any] = {"settings": {"maps": list(maps), "seed": seed, "repeats": repeats, "k": k,
                                        "slack": slack, "labels": labels, "max_steps": max_steps}}
    # option machinery
    nodes = partial(target_options, k=8, ranking="nodes")
    variants: dict[str, Callable[[ExplorationEnv], int]] = {
        "frontier explorer alone": lambda env: len(_episode(env, UtilityExplorer(env, RULES["frontier-gain"]),
                                                             seed)),
        "planner options, no features": lambda env: _option_episode(env, planner_options, False, seed),
        "planner options, features": lambda env: _option_episode(env, planner_options, True, seed),
        "targets-8, features": lambda env: _option_episode(env, lambda e: target_options(e, k=8), True, seed),
        NODES_BASE: lambda env: len(_episode(env, UtilityExplorer(env, RULES["frontier-gain-nodes"]), seed)),
        "targets-nodes-8, no features": lambda env: _option_episode(env, nodes, False, seed),
        "targets-nodes-8, features": lambda env: _option_episode(env, nodes, True, seed),
    }
    seconds: dict[str, list[float]] = {name: [] for name in variants}
    steps: dict[str, int] = {}
    for _ in range(repeats):
        for name, run in variants.items():
            began, n = time.perf_counter(), 0
            for env in envs.values():
                n += run(env)
            seconds[name].append(time.perf_counter() - began)
            steps[name] = n
    out["options"] = {}
    for name, s in seconds.items():
        nodes_row = name.startswith(("targets-nodes", NODES_BASE))
        base_name = NODES_BASE if nodes_row else "frontier explorer alone"
        base = float(np.median(seconds[base_name]))
        rate, base_rate = steps[name] / float(np.median(s)), steps[base_name] / base
        out["options"][name] = {"steps": steps[name], "seconds": round(float(np.median(s)), 4),
                                "steps_per_second": round(rate, 1), "baseline": base_name,
                                "ratio": round(float(np.median(s)) / base, 2),
                                "steps_per_second_ratio": round(rate / base_rate, 2)}
    if shipped:
        out["shipped"] = _shipped(maps, seed, repeats)
    # the lookahead's whole episodes
    if lookahead:
        rows: dict[str, dict[str, list[float]]] = {"compiled": {}, "python": {}}
        same = True
        for _ in range(repeats):
            for name, cls in (("compiled", LookaheadExplorer), ("python", _PythonLookahead)):
                for m, env in envs.items():
                    explorer = cls(env)
                    began = time.perf_counter()
                    actions = _episode(env, explorer, seed)
                    wall = time.perf_counter() - began
                    row = rows[name].setdefault(m, [])
                    row.append(wall)
                    rows[name].setdefault(m + "/decisions", [float(explorer.decisions)])
                    rows[name].setdefault(m + "/simulated_steps", [float(explorer.simulated_steps)])
                    rows[name].setdefault(m + "/actions", [float(hash(tuple(actions)))])
        for m in maps:
            same = same and rows["compiled"][m + "/actions"] == rows["python"][m + "/actions"]
        out["lookahead"] = {
            "same_paths": same,
            "maps": {m: {name: {"seconds": round(float(np.median(rows[name][m])), 3),
                                "decisions": int(rows[name][m + "/decisions"][0]),
                                "ms_per_decision": round(1e3 * float(np.median(rows[name][m]))
                                                         / max(rows[name][m + "/decisions"][0], 1), 2),
                                "simulated_steps": int(rows[name][m + "/simulated_steps"][0])}
                         for name in rows}
                     for m in maps},
        }
    if labels:
        per: dict[str, list[float]] = {}
        label_count, same_costs, simulated = 0, True, {}
        for _ in range(repeats):
            for env in envs.values():
                got = _labels(env, seed, labels, k, slack)
                for name, s in got["seconds"].items():
                    per.setdefault(name, []).append(s / max(got["labels"], 1))
                label_count = got["labels"]
                same_costs = same_costs and got["same_costs"]
                simulated = got["simulated_steps"]
        out["teacher_labels"] = {"labels_per_map": label_count, "same_costs": same_costs,
                                 "ms_per_label": {n: round(1e3 * float(np.median(v)), 2)
                                                  for n, v in per.items()},
                                 "simulated_steps_last_map": simulated}
    return out


def format_bench_planners(result: dict[str, Any]) -> str:
    """The figures of :func:`bench_planners` as lines of text."""
    s = result["settings"]
    lines = [f"planner machinery on {', '.join(s['maps'])} (start {s['seed']}), medians of {s['repeats']} "
             "interleaved repeats"]
    lines.append("whole episodes (always the first option: the frontier explorer's path):")
    for name, row in result["options"].items():
        yardstick = "frontier-gain-nodes" if row["baseline"] == NODES_BASE else "frontier-gain"
        lines.append(f"  {name:36s} {row['seconds']:8.3f} s  {row['steps_per_second']:8.0f} steps/s  "
                     f"{row['steps_per_second_ratio']:5.2f}x the steps/s of {yardstick} alone")
    if "shipped" in result:
        sh = result["shipped"]
        lines.append(f"shipped learned explorer ({sh['policy']}) vs {sh['reference']}, whole episodes: "
                     f"median {sh['learned_seconds_per_episode']:.3f} s vs "
                     f"{sh['classic_seconds_per_episode']:.3f} s per episode, {sh['ratio']:.2f}x "
                     f"({sh['ratio_of_totals']:.2f}x in total; target at "
                     f"most {sh['target_ratio']:g}x)")
        for m, row in sh["maps"].items():
            lines.append(f"  {m}: {row['learned_seconds']:.3f} s ({row['learned_steps']} steps, "
                         f"{row['learned_path_length']:g} m) vs {row['classic_seconds']:.3f} s "
                         f"({row['classic_steps']} steps, {row['classic_path_length']:g} m), "
                         f"{row['ratio']:.2f}x")
    if "lookahead" in result:
        look = result["lookahead"]
        lines.append(f"lookahead, whole episodes (same paths: {look['same_paths']}):")
        for m, row in look["maps"].items():
            c, p = row["compiled"], row["python"]
            lines.append(f"  {m}: compiled {c['seconds']:.2f} s ({c['ms_per_decision']:.1f} ms/decision), "
                         f"python {p['seconds']:.2f} s ({p['ms_per_decision']:.1f} ms/decision), "
                         f"{p['seconds'] / max(c['seconds'], 1e-9):.1f}x; {c['decisions']} decisions, "
                         f"{c['simulated_steps']} simulated steps")
    if "teacher_labels" in result:
        t = result["teacher_labels"]
        per = t["ms_per_label"]
        lines.append(f"teacher's labels (k {s['k']}, slack {s['slack']:g}; {t['labels_per_map']} per map; "
                     f"same costs: {t['same_costs']}):")
        for name, ms in per.items():
            lines.append(f"  {name:16s} {ms:9.2f} ms per label  ({per['python'] / max(ms, 1e-9):.1f}x "
                         "faster than python)")
    return "\n".join(lines)
