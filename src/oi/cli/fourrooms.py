"""Commands of the Four-Rooms concern: ``oi reproduce fourrooms|blocked``, ``oi bench fourrooms``,
``oi sweep fourrooms``, ``oi train fourrooms`` and ``oi play fourrooms``. The ``reproduce``,
``sweep`` and ``train`` commands take ``--backend local|ray`` and ``--address``."""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any

from oi.cli.backend import add_backend_arguments, resumed_note
from oi.cli.common import (
    MIN_FREE_BYTES,
    add_run_arguments,
    check_output_dir,
    check_output_file,
    positive_int,
    seed_int,
)
from oi.envs.fourrooms.dynamics import SLIP_MODELS
from oi.utils.cores import default_jobs

TABLE1_METHODS = ("ac", "oc", "oi", "noint")
JOBS_HELP = "worker processes, at most one per run and 2 per core (all cores)"
ENV_CHOICES = "oi/FourRooms-v0 or oi/FourRoomsBlocked-v0"
#: Bytes per method and episode of the written curves (curves.csv: about 25 measured).
CURVE_BYTES = 32


def _add_problem_arguments(parser: argparse.ArgumentParser, settings: bool = True) -> None:
    parser.add_argument("--slip", default="paper",
                        help=f"slip model: {', '.join(SLIP_MODELS)} (paper)")
    parser.add_argument("--max-steps", type=positive_int, default=1000,
                        help="episode cap, at most 100000 (1000)")
    if settings:
        parser.add_argument("--preset", default="fourrooms",
                            help="hyperparameter preset (fourrooms)")
        parser.add_argument(
            "--set", dest="settings", action="append", default=[], metavar="METHOD.FIELD=VALUE",
            help="override one config field, e.g. --set oi.lr_meta=0.5 (repeatable)",
        )


def _jobs(requested: int | None, tasks: int) -> int:
    """The worker processes to use; a note on stderr when ``--jobs`` was capped."""
    from oi.experiments.budget import JOBS_PER_CORE, effective_jobs

    jobs = effective_jobs(requested, tasks)
    if requested is not None and jobs < requested:
        print(f"note: --jobs {requested} capped at {jobs} (at most one per run, {tasks} runs; at "
              f"most {JOBS_PER_CORE} per usable core, {default_jobs()} cores)", file=sys.stderr)
    return jobs


def _configs(methods: list[str], preset_name: str, settings: list[str]) -> dict[str, Any]:
    from oi.agents import registry
    from oi.agents.config import OptionInterruptionConfig, parse_setting, preset
    from oi.errors import ConfigError

    known = list(registry.methods("tabular"))
    if not methods:
        raise ConfigError(f"--methods needs at least one of {known}, got none")
    for method in methods:
        if method not in known:
            raise ConfigError(f"unknown method {method!r}; expected some of {known}")
    repeated = sorted({m for m in methods if methods.count(m) > 1})
    if repeated:
        raise ConfigError(f"--methods names {', '.join(repeated)} more than once; give each "
                          "method once")
    overrides: dict[str, dict[str, Any]] = {m: {} for m in methods}
    for item in settings:
        key, sep, value = item.partition("=")
        method, dot, field = key.partition(".")
        if not sep or not dot:
            raise ConfigError(f"--set takes METHOD.FIELD=VALUE, got {item!r}")
        if method not in overrides:
            raise ConfigError(f"--set names method {method!r}; expected one of {methods}")
        config_class = registry.get(method, "tabular").config_class
        if field == "interruption" and issubclass(config_class, OptionInterruptionConfig):
            raise ConfigError(f"--set {item!r}: interruption is fixed by the method; use oi "
                              "(with interruption) or noint (without)")
        overrides[method][field] = parse_setting(config_class, field, value)
    return {m: preset(m, preset_name, **overrides[m]) for m in methods}


def _where(jobs: int) -> str:
    """How the runs are spread, for the header line."""
    from oi.runners.ray_cluster import current_backend

    backend = current_backend()
    if backend.is_ray:
        return f"one Ray task per run on {backend.address or 'a local Ray instance'}"
    return f"{jobs} jobs"


def _methods(text: str) -> list[str]:
    return [m.strip() for m in text.split(",") if m.strip()]


def _reproduce_fourrooms(args: argparse.Namespace) -> int:
    from oi.experiments.paper.problems import make_problem
    from oi.experiments.paper.table1 import (
        Table1Settings,
        format_table,
        reproduce_table1,
        table_caption,
    )
    from oi.experiments.runs import check_request

    configs = _configs(_methods(args.methods), args.preset, args.settings)
    problem = make_problem("oi/FourRooms-v0", args.max_steps, slip=args.slip)
    check_request(problem, configs, args.runs, args.episodes)
    check_output_dir(args.out, need=MIN_FREE_BYTES + CURVE_BYTES * len(configs) * args.episodes)
    jobs = _jobs(args.jobs, len(configs) * args.runs)
    settings = Table1Settings(args.runs, args.episodes, args.seed, jobs)
    print(f"Four-Rooms, {args.runs} runs x {args.episodes} episodes, seed {args.seed}, "
          f"slip {args.slip}, {_where(settings.jobs)}", file=sys.stderr)
    document = reproduce_table1(problem, configs, settings, args.out, progress=not args.quiet)
    print(f"\n{table_caption(args.episodes)}")
    print(format_table(document["methods"]))
    for method, diag in document["diagnostics"].items():
        share = diag["option_endings"]
        print(f"{method}: of all options, {100 * share['interrupted']:.1f}% were interrupted, "
              f"{100 * share['natural']:.1f}% ended naturally, "
              f"{100 * share['with_episode']:.1f}% ended with the episode")
    print(f"\nwrote table1.json, table1.txt, curves.csv, fig3.png, *_diagnostics.png to {args.out}")
    return 0


def _reproduce_blocked(args: argparse.Namespace) -> int:
    from oi.experiments.paper.fig4 import reproduce_fig4
    from oi.experiments.paper.problems import make_problem
    from oi.experiments.runs import check_request

    configs = _configs(["oi", "noint"], args.preset, args.settings)
    problem = make_problem("oi/FourRoomsBlocked-v0", args.max_steps, slip=args.slip)
    check_request(problem, configs, args.runs, args.episodes)
    check_output_dir(args.out, need=MIN_FREE_BYTES + CURVE_BYTES * len(configs) * args.episodes)
    jobs = _jobs(args.jobs, len(configs) * args.runs)
    print(f"Blocked Four-Rooms, {args.runs} runs x {args.episodes} episodes, seed {args.seed}, "
          f"{_where(jobs)}", file=sys.stderr)
    doc = reproduce_fig4(problem, configs, args.runs, args.episodes, args.seed, jobs, args.out,
                         progress=not args.quiet)
    print("\nFig. 4 (averages over runs, last fifth of training):")
    for row in doc["methods"].values():
        print(f"  {row['label']:<20} episode length {row['episode_length_last_fifth']:8.2f}   "
              f"option duration {row['option_duration_last_fifth']:6.2f}   "
              f"interrupted {100 * row['option_endings']['interrupted']:.1f}% of options")
    ahead = doc["interruption_ahead_from_episode"]
    print(f"  interruption gives shorter episodes from episode: "
          f"{ahead if ahead is not None else 'never'}")
    print("\nWait for the blocked hallway or go round? Expected steps to the goal from the room "
          "(exact, the block's remaining steps unseen), and the learned greedy choice:")
    for row in doc["wait_or_detour"]:
        learned = ""
        if "learned_cells_toward_blocked" in row:
            learned = (f"; learned: {row['learned_cells_toward_blocked']} of {row['room_cells']} "
                       f"cells wait, {row['learned_cells_agreeing']} agree with the exact choice")
        print(f"  {tuple(row['blocked_hallway'])} blocked, room by {tuple(row['other_hallway'])}: "
              f"wait {row['expected_steps_toward_blocked']:.2f}, go round "
              f"{row['expected_steps_detour']:.2f} (waiting is shorter in "
              f"{row['cells_where_waiting_is_shorter']} cells){learned}")
    print(f"\nwrote fig4.json, fig4.png, fig4_curves.csv, oi_block*_diagnostics.png to {args.out}")
    return 0


def _bench(args: argparse.Namespace) -> int:
    from oi.experiments.bench.fourrooms import bench_fourrooms, check_bench, format_bench

    check_bench(args.episodes, args.repeats)
    report = bench_fourrooms(args.episodes, args.repeats, args.slip, profile=args.profile)
    if args.json:
        print(json.dumps(report, indent=2, sort_keys=True))
    else:
        print(format_bench(report))
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from oi.experiments.sweep import format_sweep, fourrooms_spec, parse_grid, run_sweep

    grid = parse_grid(args.method, args.grid)
    if args.out is not None:
        check_output_file(args.out, "--out")
    if args.tune_dir is not None:
        check_output_dir(args.tune_dir, "--tune-dir")
    spec = fourrooms_spec(args.method, grid, args.runs, args.episodes, args.seed, slip=args.slip,
                          max_steps=args.max_steps, preset_name=args.preset)
    rows = run_sweep(spec, jobs=_jobs(args.jobs, args.runs), tune_dir=args.tune_dir,
                     on_resume=resumed_note)
    print(format_sweep(rows, args.top))
    if args.out is not None:
        from oi.utils.atomic import write_json

        write_json(args.out, {"method": args.method, "runs": args.runs, "episodes": args.episodes,
                              "seed": args.seed, "best": rows[0], "rows": rows})
    return 0


def _train(args: argparse.Namespace) -> int:
    from oi.experiments.budget import check_episode_cap, check_gym_episodes
    from oi.experiments.paper.problems import make_problem
    from oi.experiments.runs import train_saved_agent
    from oi.runners.ray_cluster import current_backend
    from oi.utils.atomic import atomic_open

    check_gym_episodes(args.episodes)
    check_episode_cap(args.max_steps)
    configs = _configs([args.method], args.preset, args.settings)
    make_problem(args.env, args.max_steps, slip=args.slip)  # a bad env or slip fails here
    check_output_file(args.save, "--save")
    task = (args.env, args.max_steps, args.slip, configs[args.method], args.episodes, args.seed)
    tail_mean, tail, saved = train_saved_agent(task, backend=current_backend())
    print(f"trained {args.method} on {args.env} for {args.episodes} episodes (seed {args.seed}): "
          f"mean length of the last {tail} episodes {tail_mean:.2f}")
    with atomic_open(args.save, "wb") as handle:
        handle.write(saved)
    print(f"saved to {args.save}")
    return 0


def _play(args: argparse.Namespace) -> int:
    from oi.agents.tabular import load_agent
    from oi.errors import CheckpointError
    from oi.experiments.budget import check_episode_cap, check_gym_episodes
    from oi.experiments.paper.problems import ENV_IDS, make_problem
    from oi.runners.sequential import evaluate

    check_gym_episodes(args.episodes)
    check_episode_cap(args.max_steps)
    agent = load_agent(args.agent)
    problem = make_problem(args.env, args.max_steps, slip=args.slip)
    if agent.n_states != problem.n_states:
        fits = [e for e in ENV_IDS if e != args.env
                and make_problem(e, args.max_steps, slip=args.slip).n_states == agent.n_states]
        hint = f"; run it with --env {fits[0]}" if fits else ""
        raise CheckpointError(f"{args.agent!r} was trained on {agent.n_states} states; "
                              f"{args.env} has {problem.n_states}{hint}")
    stats = evaluate(problem.make_env(), agent, args.episodes, seed=args.seed)
    print(f"greedy {agent.method} over {args.episodes} episodes: mean length "
          f"{stats.lengths.mean():.2f}, reached the goal in {int(stats.returns.sum())}")
    return 0


def register(groups: dict[str, argparse._SubParsersAction]) -> None:
    """Add the Four-Rooms commands."""
    text = "Table I and Fig. 3: AC, OC, Option-Interruption, No-Interruption"
    p = groups["reproduce"].add_parser("fourrooms", help=text, description=text)
    add_run_arguments(p, runs=100, episodes=1000, out=os.path.join("results", "fourrooms"),
                      jobs_help=JOBS_HELP)
    p.add_argument("--methods", default=",".join(TABLE1_METHODS),
                   help="comma-separated subset of ac,oc,oi,noint, each once (all four)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_problem_arguments(p)
    add_backend_arguments(p)
    p.set_defaults(func=_reproduce_fourrooms)

    text = "Fig. 4: blocked hallways, with and without interruption"
    p = groups["reproduce"].add_parser("blocked", help=text, description=text)
    add_run_arguments(p, runs=100, episodes=1000, out=os.path.join("results", "blocked"),
                      jobs_help=JOBS_HELP)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_problem_arguments(p)
    add_backend_arguments(p)
    p.set_defaults(func=_reproduce_blocked)

    text = ("environment steps per second of each agent: compiled loops against a plain numba "
            "Option-Critic kernel, and the plain Gymnasium path against the environment alone, "
            "measured in the same run (medians over interleaved repeats)")
    p = groups["bench"].add_parser("fourrooms", help=text, description=text)
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--episodes", type=positive_int, default=1000,
                   help="episodes per compiled repeat; the Gymnasium path runs 1/20 of them "
                        "(1000)")
    p.add_argument("--repeats", type=positive_int, default=5,
                   help="compiled repeats; the Gymnasium path runs half as many (5)")
    p.add_argument("--slip", default="paper", help=f"slip model: {', '.join(SLIP_MODELS)} (paper; "
                   "the plain yardstick is written for it)")
    p.add_argument("--profile", action="store_true",
                   help="also time each piece of a step alone (draw, world step, Boltzmann, "
                        "sigmoid, numba dispatch, Gymnasium step)")
    p.set_defaults(func=_bench)

    text = ("grid search of one method's settings on Four-Rooms, scored by the mean episode "
            "length over all runs and episodes; mean and 95% CI over runs per setting, the best "
            "setting last")
    p = groups["sweep"].add_parser("fourrooms", help=text, description=text)
    p.add_argument("--method", default="oi", help="ac, oc, oi or noint (oi)")
    p.add_argument("--grid", action="append", default=[], metavar="FIELD=V1,V2,...",
                   help="values of one config field; all combinations are run (at least one; "
                        "repeatable, each field once)")
    p.add_argument("--runs", type=positive_int, default=20, help="runs per setting (20)")
    p.add_argument("--episodes", type=positive_int, default=1000, help="episodes per run (1000)")
    p.add_argument("--seed", type=seed_int, default=0, help="master seed (0)")
    p.add_argument("--jobs", type=positive_int, default=None, help=JOBS_HELP)
    p.add_argument("--top", type=positive_int, default=10, help="rows to print (10)")
    p.add_argument("--out", default=None, help="also write all rows to this JSON file (none)")
    p.add_argument("--preset", default="fourrooms",
                   help="preset the grid's fields override (fourrooms)")
    p.add_argument("--tune-dir", default=None,
                   help="--backend ray: folder of Tune's experiments; the same sweep started again "
                        "resumes there (results/tune)")
    _add_problem_arguments(p, settings=False)
    add_backend_arguments(p)
    p.set_defaults(func=_sweep)

    text = "train one tabular agent on the Gymnasium path and save it"
    p = groups["train"].add_parser("fourrooms", help=text, description=text)
    p.add_argument("--method", default="oi", help="ac, oc, oi or noint (oi)")
    p.add_argument("--env", default="oi/FourRooms-v0", help=f"{ENV_CHOICES} (oi/FourRooms-v0)")
    p.add_argument("--episodes", type=positive_int, default=500, help="training episodes (500)")
    p.add_argument("--seed", type=seed_int, default=0,
                   help="seed of the environment and the agent (0)")
    p.add_argument("--save", default="agent.npz", help="where to save the agent (agent.npz)")
    _add_problem_arguments(p)
    add_backend_arguments(p)
    p.set_defaults(func=_train)

    p = groups["top"].add_parser("play", help="run a saved tabular agent greedily",
                                 description="run a saved tabular agent greedily")
    inner = p.add_subparsers(dest="target", metavar="NAME")
    inner.required = True
    text = ("greedy evaluation of a saved agent on Four-Rooms. Option-Interruption and "
            "No-Interruption run the most preferred option and end it as the agent's "
            "greedy_termination says: by default 'sampled', the termination drawn from its "
            "probability beta(s) (the rule that neither looped nor fell behind the sampled "
            "behaviour on any task of `oi reproduce deployment`); 'threshold' (beta > 1/2), "
            "'preferred', 'value', 'never' and 'loop_free' are the others, chosen at "
            "training (`oi train fourrooms --set oi.greedy_termination=threshold`). AC takes the "
            "most probable action, Option-Critic the option of highest Q, re-chosen where "
            "beta > 1/2 (its own rule).")
    p = inner.add_parser("fourrooms", help=text, description=text)
    p.add_argument("--agent", required=True, help="file written by `oi train fourrooms`")
    p.add_argument("--env", default="oi/FourRooms-v0",
                   help=f"{ENV_CHOICES}, the one the agent was trained on (oi/FourRooms-v0)")
    p.add_argument("--episodes", type=positive_int, default=100, help="episodes (100)")
    p.add_argument("--seed", type=seed_int, default=0,
                   help="seed of the first episode (0)")
    _add_problem_arguments(p, settings=False)
    p.set_defaults(func=_play)
