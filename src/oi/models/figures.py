"""A trained explorer's figures as a product: as deployed, on evaluation houses it never trained
on, paired with the strongest classic rule from the same starts.

Each episode is one house of the evaluation set (:func:`oi.envs.exploration.maps.evaluation_seeds`,
seeds disjoint from the training houses) from ``reset(seed=k)``, ``k < starts``, with the
environment's own step cap; the classic explorer (by default ``frontier-gain-nodes``) explores the
same house from the same start. The figure of merit is the path length (m) to 95% coverage; the
paired difference ``learned / classic - 1`` (positive: the learned explorer is longer) is given
per episode and in total, with paired bootstrap 95% intervals
(:func:`oi.experiments.studies.explorers.paired_difference`), over the episodes where both reached
95%; success, collisions, wins and losses are counted over all.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from oi.errors import ConfigError
from oi.utils.numbers import check_integer

#: The classic rule a shipped explorer is compared with: the strongest measured by
#: ``oi bench explorers`` on the evaluation houses.
REFERENCE = "frontier-gain-nodes"
#: Bootstrap seed of the intervals.
BOOTSTRAP_SEED = 0


def _on_house(run: Any, house: str) -> Any:
    kwargs = {k: v for k, v in run.env_kwargs.items() if k not in ("maps", "map_name")}
    kwargs["map_name"] = house
    return dataclasses.replace(run, env_kwargs=kwargs, max_episode_steps=0)


def evaluate_against_classic(
    model: Any, agent: Any, run: Any, *, greedy: bool, houses: int = 20, starts: int = 5,
    reference: str = REFERENCE, progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run a trained explorer and ``reference`` on the evaluation houses; paired figures.

    Args:
        model, agent, run: What :func:`oi.experiments.evaluate.load_policy` (or
            :func:`oi.models.load_explorer`) returns.
        greedy: Deploy greedily (the agent's ``greedy_termination``) or sampled.
        houses: Houses of the evaluation set (the first ones).
        starts: Starts per house (reset seeds ``0 .. starts - 1``).
        reference: The classic explorer (:func:`oi.explorers.registry.make_explorer` name).
        progress: Called with a line after each house.

    Returns:
        ``{"maps", "starts", "policy", "reference", "learned": {...}, "classic": {...},
        "paired_path_to_95": {...}, "wins", "losses", "ties", "episodes": [...]}``.

    Raises:
        ConfigError: sizes out of range or an unknown reference.
    """
    import torch

    from oi.envs.exploration.env import ExplorationEnv
    from oi.envs.exploration.maps import evaluation_seeds
    from oi.experiments.evaluate import frontier_episode, policy_episode
    from oi.experiments.studies.explorers import paired_difference
    from oi.explorers.registry import EXPLORERS, VARIANTS

    torch.set_num_threads(1)  # one episode at a time; a second thread only spins on a busy machine
    starts = check_integer("starts", starts, 1, 1000)
    seeds = evaluation_seeds(check_integer("houses", houses, 1))
    if reference not in EXPLORERS and reference not in VARIANTS:
        raise ConfigError(f"unknown classic explorer {reference!r}; expected one of "
                          f"{sorted({*EXPLORERS, *VARIANTS})}")
    rows: list[dict[str, Any]] = []
    learned_s = classic_s = 0.0
    for seed in seeds:
        house = f"house-{seed}"
        here = _on_house(run, house)
        env = ExplorationEnv(map_name=house)
        for k in range(starts):
            t0 = time.perf_counter()
            mine = policy_episode(model, agent, here, k, greedy=greedy)
            t1 = time.perf_counter()
            theirs = frontier_episode(env, k, explorer=reference)
            t2 = time.perf_counter()
            learned_s += t1 - t0
            classic_s += t2 - t1
            rows.append({"map": house, "start": k, "learned": _row(mine), "classic": _row(theirs)})
        if progress is not None:
            progress(f"{house}: {starts} starts")
        env.close()
    both = [r for r in rows if r["learned"]["success"] and r["classic"]["success"]]
    paired = None
    if both:
        mine_a = np.array([r["learned"]["path_length"] for r in both])
        theirs_a = np.array([r["classic"]["path_length"] for r in both])
        paired = paired_difference(theirs_a, mine_a, np.random.default_rng(BOOTSTRAP_SEED))
    diffs = [r["learned"]["path_length"] - r["classic"]["path_length"] for r in both]
    return {
        "maps": f"evaluation houses house-{seeds[0]} to house-{seeds[-1]} (seeds disjoint from training)",
        "houses": len(seeds),
        "starts": starts,
        "episodes": len(rows),
        "policy": ("greedy (" + str(getattr(agent, "greedy_termination", "")) + ")") if greedy else "sampled",
        "reference": reference,
        "learned": _summary([r["learned"] for r in rows], learned_s),
        "classic": _summary([r["classic"] for r in rows], classic_s),
        "paired_path_to_95": paired,
        "wins": sum(d < -1e-9 for d in diffs),
        "losses": sum(d > 1e-9 for d in diffs),
        "ties": sum(abs(d) <= 1e-9 for d in diffs),
        "rows": rows,
    }


def _row(result: dict[str, Any]) -> dict[str, Any]:
    return {"success": bool(result["success"]), "steps": int(result["steps"]),
            "path_length": float(result["path_length"]), "collisions": int(result["collisions"]),
            "coverage": float(result["coverage"])}


def _summary(rows: list[dict[str, Any]], seconds: float) -> dict[str, Any]:
    reached = [r["path_length"] for r in rows if r["success"]]
    return {
        "success_rate": sum(r["success"] for r in rows) / len(rows),
        "mean_path_to_95": float(np.mean(reached)) if reached else None,
        "collisions": int(sum(r["collisions"] for r in rows)),
        "seconds_per_episode": seconds / len(rows),
    }


def describe(figures: dict[str, Any]) -> str:
    """One line: the learned explorer against the classic rule, paired."""
    p = figures["paired_path_to_95"]
    mine, theirs = figures["learned"], figures["classic"]

    def path(s: dict[str, Any]) -> str:
        return "-" if s["mean_path_to_95"] is None else f"{s['mean_path_to_95']:.1f} m"

    def pct(key: str) -> str:
        return f"{p[key] * 100:+.1f}" if p is not None else ""

    versus = ("no episode reached 95% with both" if p is None else
              f"{pct('mean')}% per episode [{pct('ci95_low')}, {pct('ci95_high')}], {pct('total')}% in "
              f"total [{pct('total_ci95_low')}, {pct('total_ci95_high')}] (positive: longer)")
    return (f"{figures['episodes']} episodes ({figures['houses']} evaluation houses x {figures['starts']} "
            f"starts), {figures['policy']}: success {mine['success_rate']:.0%}, path to 95% {path(mine)}, "
            f"collisions {mine['collisions']}; {figures['reference']}: success {theirs['success_rate']:.0%}, "
            f"{path(theirs)}; learned vs {figures['reference']}: {versus}; shorter on {figures['wins']}, "
            f"longer on {figures['losses']}, equal on {figures['ties']}")
