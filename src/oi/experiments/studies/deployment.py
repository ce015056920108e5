"""Trained agents as they are deployed: greedy execution (each way of treating terminations)
against the agent's own sampled behaviour, per seed, on the paper's worlds and on Gymnasium tasks
the project did not write (:mod:`oi.experiments.studies.gym_tasks`).

For each task and seed an Option-Interruption agent is trained on the plain Gymnasium path, then
run without learning: sampled (options from ``π_Ω``, terminations from ``β_ω``) and greedy under
every ``greedy_termination`` mode. Reported per seed: the mean return and the share of episodes
that hit the step cap (on these tasks a capped greedy episode is a loop).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from oi.agents.config import OptionInterruptionConfig, preset
from oi.agents.tabular import OptionInterruptionAgent
from oi.experiments.studies.gym_tasks import task
from oi.runners.ray_cluster import Backend
from oi.runners.sequential import evaluate, train
from oi.runners.spread import gather

#: The greedy modes measured (``OptionInterruptionConfig.greedy_termination``).
GREEDY_MODES = ("threshold", "sampled", "preferred", "value", "never", "loop_free")


def deployment_runs(task_name: str, config: OptionInterruptionConfig, seeds: Sequence[int],
                    eval_episodes: int = 20, episodes: int | None = None) -> list[dict[str, Any]]:
    """Train one agent per seed on ``task_name`` and evaluate it every way.

    Args:
        task_name: A task of :data:`oi.experiments.studies.gym_tasks.TASKS`.
        config: The agent's config (its ``greedy_termination`` is varied at evaluation; option
            values are learned for the ``value`` mode).
        seeds: Seeds of the runs (training resets, the agent's draws, and the evaluation's).
        eval_episodes: Episodes per evaluation.
        episodes: Training episodes (default: the task's).

    Returns:
        One row per seed: training figures, then ``{"sampled": {...}, "greedy_<mode>": {...}}``
        with ``return`` (mean), ``capped`` (share of episodes at the step cap) and ``steps``.
    """
    spec = task(task_name)
    tables = spec.tables()
    learn = dataclasses.replace(config, learn_option_values=True)  # Q_Ω, read by the "value" mode
    rows = []
    for seed in seeds:
        env = spec.make_env()
        agent = OptionInterruptionAgent(tables, spec.n_actions, learn, seed=seed)
        stats = train(env, agent, episodes or spec.episodes, seed=seed)
        row: dict[str, Any] = {
            "task": task_name,
            "seed": int(seed),
            "train_return_last100": float(stats.returns[-100:].mean()),
            "beta_above_half": float(np.mean(1 / (1 + np.exp(-agent.vartheta[tables.available.T]))
                                             > 0.5)) if config.interruption else 0.0,
        }
        sampled = evaluate(env, agent, eval_episodes, seed=10_000 + seed, policy="sampled")
        row["sampled"] = _figures(sampled)
        for mode in GREEDY_MODES:
            agent.config = dataclasses.replace(learn, greedy_termination=mode)  # type: ignore[arg-type]
            greedy = evaluate(env, agent, eval_episodes, seed=10_000 + seed, policy="greedy")
            row[f"greedy_{mode}"] = _figures(greedy)
        agent.config = learn
        rows.append(row)
    return rows


def _figures(stats: Any) -> dict[str, float]:
    capped = stats.truncated if stats.truncated is not None else np.zeros(len(stats.lengths), bool)
    return {"return": float(stats.returns.mean()), "capped": float(capped.mean()),
            "steps": float(stats.lengths.mean())}


def default_config(preset_name: str) -> OptionInterruptionConfig:
    """Option-Interruption under a named preset (``default``: the scale-free class defaults)."""
    config = preset("oi", preset_name)
    assert isinstance(config, OptionInterruptionConfig)
    return config


def _one(task_seed: tuple[str, int, dict[str, Any], int]) -> dict[str, Any]:
    name, seed, fields, eval_episodes = task_seed
    config = OptionInterruptionConfig(**fields)
    return deployment_runs(name, config, [seed], eval_episodes)[0]


def reproduce_deployment(tasks: Sequence[str], seeds: Sequence[int], config: OptionInterruptionConfig,
                         eval_episodes: int = 100, jobs: int = 1, progress: bool = True,
                         backend: Backend | None = None) -> list[dict[str, Any]]:
    """:func:`deployment_runs` for every task and seed, spread over ``jobs`` processes or one Ray
    task each (:func:`oi.runners.spread.spread`; None: the current backend); rows in the order
    (task, seed), the same on every backend."""


    fields = {f.name: getattr(config, f.name) for f in dataclasses.fields(config)}
    work = [(name, int(seed), fields, eval_episodes) for name in tasks for seed in seeds]
    return gather(_one, work, jobs=jobs, backend=backend, desc="task x seed", progress=progress)


def summarise(rows: list[dict[str, Any]]) -> dict[str, dict[str, dict[str, float]]]:
    """Per task and policy: mean return and steps over seeds, the share of capped episodes, and
    the seeds where greedy returned less than sampled by more than 5% of the task's return range
    (``worse_than_sampled``)."""
    out: dict[str, dict[str, dict[str, float]]] = {}
    for name in dict.fromkeys(r["task"] for r in rows):
        mine = [r for r in rows if r["task"] == name]
        sampled = np.array([r["sampled"]["return"] for r in mine])
        spread = max(float(np.ptp([r[k]["return"] for r in mine for k in r if isinstance(r[k], dict)])), 1e-9)
        table: dict[str, dict[str, float]] = {}
        for key in ["sampled"] + [f"greedy_{m}" for m in GREEDY_MODES]:
            ret = np.array([r[key]["return"] for r in mine])
            table[key] = {
                "return": float(ret.mean()),
                "steps": float(np.mean([r[key]["steps"] for r in mine])),
                "capped": float(np.mean([r[key]["capped"] for r in mine])),
                "worse_than_sampled": int(np.sum(ret < sampled - 0.05 * spread)),
            }
        out[name] = table
    return out


#: Labels of the policies in the summary table.
POLICY_LABELS = {"sampled": "sampled (its own behaviour)",
                 **{f"greedy_{m}": f"greedy, {m}" for m in GREEDY_MODES}}


def format_summary(summary: dict[str, dict[str, dict[str, float]]]) -> str:
    """A Markdown table per task: mean return and steps over seeds, capped share, and the number
    of seeds where the greedy policy returned less than the sampled one."""
    lines = []
    for name, table in summary.items():
        lines += [f"### {name}", "", "| policy | return | steps | capped episodes | seeds below sampled |",
                  "|---|---|---|---|---|"]
        for key, v in table.items():
            below = "-" if key == "sampled" else str(v["worse_than_sampled"])
            lines.append(f"| {POLICY_LABELS.get(key, key)} | {v['return']:.2f} | {v['steps']:.1f} | "
                         f"{v['capped']:.1%} | {below} |")
        lines.append("")
    return "\n".join(lines)
