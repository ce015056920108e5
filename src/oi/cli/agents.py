"""Commands about trained agents as products: ``oi reproduce deployment`` (greedy against sampled
behaviour, per seed, on the paper's worlds and on Gymnasium tasks the project did not write) and
``oi reproduce schedule`` (the interruption schedule on the blocked world)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from oi.cli.backend import add_backend_arguments
from oi.cli.common import check_output_dir, non_negative_int, positive_int, seed_int
from oi.utils.cores import default_jobs

#: Most seeds and evaluation episodes a deployment run may ask for.
MAX_SEEDS, MAX_EVAL_EPISODES = 1000, 100_000


def _deployment_parser(groups: dict[str, argparse._SubParsersAction]) -> None:
    from oi.experiments.studies.gym_tasks import TASKS

    p = groups["reproduce"].add_parser(
        "deployment",
        help="trained Option-Interruption deployed greedily (every termination rule) vs sampled",
        description="Train one tabular Option-Interruption agent per task and seed (options "
        "written as a user would), then evaluate it sampled and greedily under every "
        "greedy_termination mode; writes deployment.json and deployment.md.",
    )
    p.add_argument("--tasks", default=",".join(TASKS),
                   help=f"comma-separated tasks ({','.join(TASKS)})")
    p.add_argument("--seeds", type=positive_int, default=10, help="seeds per task (10)")
    p.add_argument("--eval-episodes", type=positive_int, default=100,
                   help="evaluation episodes per policy and seed (100)")
    p.add_argument("--preset", default="default",
                   help="agent preset: default (scale-free) or fourrooms (default)")
    p.add_argument("--jobs", type=positive_int, default=None, help="worker processes (all cores)")
    p.add_argument("--out", default="results/deployment", help="output folder (results/deployment)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_backend_arguments(p)
    p.set_defaults(func=_deployment)


def _deployment(args: argparse.Namespace) -> int:
    from pathlib import Path

    from oi.errors import ConfigError
    from oi.experiments.studies.deployment import (
        default_config,
        format_summary,
        reproduce_deployment,
        summarise,
    )
    from oi.experiments.studies.gym_tasks import TASKS
    from oi.utils.atomic import write_json, write_text

    tasks = [t.strip() for t in args.tasks.split(",") if t.strip()]
    unknown = sorted(set(tasks) - set(TASKS))
    if unknown or not tasks or len(set(tasks)) != len(tasks):
        raise ConfigError(f"--tasks {args.tasks!r}: expected distinct names among {sorted(TASKS)}")
    if args.seeds > MAX_SEEDS or args.eval_episodes > MAX_EVAL_EPISODES:
        raise ConfigError(f"--seeds at most {MAX_SEEDS} and --eval-episodes at most "
                          f"{MAX_EVAL_EPISODES}, got {args.seeds} and {args.eval_episodes}")
    check_output_dir(args.out)
    config = default_config(args.preset)
    jobs = min(args.jobs or default_jobs(), len(tasks) * args.seeds)
    rows = reproduce_deployment(tasks, range(args.seeds), config, args.eval_episodes, jobs,
                                progress=not args.no_progress)
    summary = summarise(rows)
    out = Path(args.out)
    write_json(out / "deployment.json", {"preset": args.preset, "config": _plain(config),
                                         "seeds": args.seeds, "eval_episodes": args.eval_episodes,
                                         "summary": summary, "runs": rows})
    text = format_summary(summary)
    write_text(out / "deployment.md", text)
    print(text)
    print(f"wrote deployment.json and deployment.md to {out}", file=sys.stderr)
    return 0


def _schedule_parser(groups: dict[str, argparse._SubParsersAction]) -> None:
    p = groups["reproduce"].add_parser(
        "schedule",
        help="the interruption schedule on the blocked world (interruption off at first)",
        description="Option-Interruption on oi/FourRoomsBlocked-v0 with interruption from the "
        "start, off for the first episodes, phased in, and without interruption; writes "
        "schedule.json and schedule.png.",
    )
    p.add_argument("--runs", type=positive_int, default=100, help="runs per variant (100)")
    p.add_argument("--episodes", type=positive_int, default=600, help="episodes per run (600)")
    p.add_argument("--after", type=non_negative_int, default=100,
                   help="episodes without interruption (100)")
    p.add_argument("--ramp", type=non_negative_int, default=100, help="episodes of phase-in (100)")
    p.add_argument("--seed", type=seed_int, default=0, help="master seed (0)")
    p.add_argument("--out", default="results/schedule", help="output folder (results/schedule)")
    add_backend_arguments(p)
    p.set_defaults(func=_schedule)


def _schedule(args: argparse.Namespace) -> int:
    from oi.errors import ConfigError
    from oi.experiments.studies.schedule import reproduce_schedule

    if args.runs * args.episodes > 10**7:
        raise ConfigError(f"--runs x --episodes = {args.runs * args.episodes} is more than the "
                          "10,000,000 episodes this command runs")
    check_output_dir(args.out)
    result = reproduce_schedule(args.out, args.runs, args.episodes, args.seed, args.after, args.ramp)
    for name, windows in result["mean_episode_length"].items():
        cells = "  ".join(f"{w}: {v['mean']:.1f}" for w, v in windows.items())
        print(f"{name:32s} {cells}")
    print(f"wrote schedule.json and schedule.png to {args.out}", file=sys.stderr)
    return 0


def _frozenlake_parser(groups: dict[str, argparse._SubParsersAction]) -> None:
    p = groups["reproduce"].add_parser(
        "frozenlake",
        help="slippery FrozenLake 8x8: what limits Option-Interruption, its rates or its options",
        description="Exact ceilings of the user's options (dynamic programming over the "
        "environment's transitions), then Option-Interruption with the user's options, with them "
        "and one-step primitive options, at the default and the fourrooms rates, and AC; each run "
        "evaluated greedy and sampled after each --episodes checkpoint; writes frozenlake.json "
        "and frozenlake.md (docs/frozenlake.md).",
    )
    p.add_argument("--seeds", type=positive_int, default=5, help="seeds per learner (5)")
    p.add_argument("--episodes", default="3000,10000",
                   help="comma-separated training episodes after which each run is evaluated "
                   "(3000,10000)")
    p.add_argument("--eval-episodes", type=positive_int, default=1000,
                   help="evaluation episodes per policy and checkpoint (1000)")
    p.add_argument("--jobs", type=positive_int, default=None, help="worker processes (all cores)")
    p.add_argument("--out", default="results/frozenlake", help="output folder (results/frozenlake)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_backend_arguments(p)
    p.set_defaults(func=_frozenlake)


#: Most training episodes one FrozenLake run, and the whole study, may ask for.
MAX_FROZENLAKE_EPISODES, MAX_FROZENLAKE_TOTAL = 1_000_000, 10_000_000


def _frozenlake(args: argparse.Namespace) -> int:
    from pathlib import Path

    from oi.errors import ConfigError
    from oi.experiments.studies.frozenlake import VARIANTS, format_table, reproduce_frozenlake
    from oi.utils.atomic import write_json, write_text

    try:
        checkpoints = sorted({int(x) for x in args.episodes.split(",")})
    except ValueError:
        checkpoints = []
    if not checkpoints or checkpoints[0] < 1 or checkpoints[-1] > MAX_FROZENLAKE_EPISODES:
        raise ConfigError(f"--episodes {args.episodes!r}: expected comma-separated episode counts "
                          f"in [1, {MAX_FROZENLAKE_EPISODES}]")
    if args.seeds > MAX_SEEDS or args.eval_episodes > MAX_EVAL_EPISODES:
        raise ConfigError(f"--seeds at most {MAX_SEEDS} and --eval-episodes at most "
                          f"{MAX_EVAL_EPISODES}, got {args.seeds} and {args.eval_episodes}")
    total = len(VARIANTS) * args.seeds * checkpoints[-1]
    if total > MAX_FROZENLAKE_TOTAL:
        raise ConfigError(f"{len(VARIANTS)} learners x --seeds {args.seeds} x {checkpoints[-1]} "
                          f"episodes = {total} training episodes, more than the "
                          f"{MAX_FROZENLAKE_TOTAL:,} this command runs")
    check_output_dir(args.out)
    jobs = min(args.jobs or default_jobs(), len(VARIANTS) * args.seeds)
    doc = reproduce_frozenlake(range(args.seeds), checkpoints, args.eval_episodes, jobs,
                               progress=not args.no_progress)
    out = Path(args.out)
    write_json(out / "frozenlake.json", doc)
    text = format_table(doc)
    write_text(out / "frozenlake.md", text)
    print(text)
    print(f"wrote frozenlake.json and frozenlake.md to {out}", file=sys.stderr)
    return 0


def _plain(config: Any) -> dict[str, Any]:
    from oi.agents.config import config_values

    return config_values(config)


def register(groups: dict[str, argparse._SubParsersAction]) -> None:
    """Add this concern's commands to the shared verbs."""
    _deployment_parser(groups)
    _schedule_parser(groups)
    _frozenlake_parser(groups)
