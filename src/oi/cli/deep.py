"""Commands of the deep concern: ``oi train exploration``, ``oi eval``, ``oi reproduce
exploration`` and ``oi bench train``. Torch is imported inside the commands only."""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any

from oi.cli.backend import add_backend_arguments
from oi.cli.common import (
    DEEP_RUN_BYTES,
    add_run_arguments,
    check_output_dir,
    non_negative_float,
    non_negative_int,
    positive_float,
    positive_int,
    seed_int,
)
from oi.cli.trust import add_trust_argument


def _quiet_openmp() -> None:
    """Let idle OpenMP threads spin only briefly before sleeping (set before torch is imported).

    With libgomp's default long spin, a two-thread learner that loses a core to another process
    collapses (60 instead of 1,400 frames/s measured here); a short spin keeps it at 712 while
    costing nothing measurable on an idle machine (1,826 against 1,853).
    """
    os.environ.setdefault("GOMP_SPINCOUNT", "10000")


def _map_for_config(map_name: str) -> str:
    """A map file's absolute path (a run folder is evaluated and resumed from any directory);
    built-in names as given."""
    from oi.envs.exploration import BUILTIN_MAPS

    if map_name in ("default", "small", *BUILTIN_MAPS) or not os.path.isfile(map_name):
        return map_name
    return os.path.abspath(map_name)


def _maps_for_config(maps: str, env_id: str) -> str:
    """``--maps`` of ``oi train exploration``: ``generated``, or a folder's absolute path (a run
    folder is evaluated and resumed from any directory; its maps are read when the first
    environment is made, before any training).

    Raises:
        ConfigError: another environment than oi/Exploration-v0, or not a folder of map files.
    """
    from oi.errors import ConfigError

    if env_id != "oi/Exploration-v0":
        raise ConfigError(f"--maps is a setting of oi/Exploration-v0, not of {env_id}")
    if maps == "generated":
        return maps
    if not os.path.isdir(maps):
        raise ConfigError(f"--maps {maps!r}: expected 'generated' or a folder of map files")
    return os.path.abspath(maps)


def _add_env_arguments(
    parser: argparse.ArgumentParser, *, workers: int = 16, map_name: str = "default"
) -> None:
    parser.add_argument(
        "--map",
        dest="map_name",
        default=map_name,
        help=f"built-in map name or map file ({map_name})",
    )
    parser.add_argument(
        "--max-episode-steps", type=positive_int, default=1000, help="episode step cap (1000)"
    )
    parser.add_argument("--workers", type=positive_int, default=workers, help=f"parallel workers ({workers})")
    parser.add_argument(
        "--mode",
        choices=("async", "sync"),
        default="sync",
        help="async: A3C worker processes (the paper); sync: batched A2C (faster on CPUs)",
    )
    parser.add_argument("--device", default="cpu", help="cpu or cuda (sync mode) (cpu)")
    parser.add_argument(
        "--threads", type=non_negative_int, default=0, help="torch threads in sync mode (all)"
    )
    parser.add_argument(
        "--envs-per-worker", type=positive_int, default=1,
        help="async mode: environments each A3C process steps together and learns from in one "
             "update (workers / this many processes; 1: the paper's A3C)",
    )


def _train_parser(groups: dict[str, argparse._SubParsersAction]) -> None:
    p = groups["train"].add_parser(
        "exploration",
        help="train Option-Interruption or AC on indoor exploration (Sec. IV-B)",
        description="Train the paper's CNN with A3C/A2C on the exploration environment.",
    )
    p.add_argument("--agent", choices=("oi", "ac"), default="oi", help="oi or ac (oi)")
    _add_env_arguments(p)
    p.add_argument("--frames", type=non_negative_int, default=200_000, help="total frames (200000)")
    p.add_argument(
        "--episodes-per-worker",
        type=non_negative_int,
        default=0,
        help="stop once every worker finished this many episodes (0: off)",
    )
    p.add_argument("--seed", type=seed_int, default=0, help="master seed (0)")
    p.add_argument("--out", default="runs", help="parent folder of run folders (runs)")
    p.add_argument("--checkpoint-every", type=positive_int, default=500, help="updates between checkpoints")
    p.add_argument("--log-every", type=positive_int, default=10, help="updates between scalars")
    p.add_argument("--rollout-steps", type=positive_int, default=None, help="t_max (5)")
    p.add_argument("--lr", type=positive_float, default=None,
                   help="Adam step size per A2C update, the same in every mode: A3C's workers "
                   "each step with lr / workers, Adam's decays ** (1/workers) (2.5e-4)")
    p.add_argument("--gamma", type=non_negative_float, default=None, help="discount (0.99)")
    p.add_argument("--entropy-coef", type=non_negative_float, default=None, help="(0.05)")
    p.add_argument("--value-coef", type=non_negative_float, default=None, help="(0.5)")
    p.add_argument("--advantage-scale", choices=("none", "batch_rms"), default=None,
                   help="advantages of Eq. 6 and 7 as written, or divided by their root mean "
                   "square over each update's batch (none)")
    p.add_argument("--max-grad-norm", type=non_negative_float, default=None, help="clip, 0 = off (0.5)")
    p.add_argument("--options", default=None,
                   help="oi only: the options, a library (moves, moves-one-step, planners, "
                   "planners-ranked, targets-K: the top-K targets) or package.module:function (moves)")
    p.add_argument("--heads", choices=("per_option", "scored"), default=None,
                   help="oi only: the paper's heads, one per option, or heads that score each option "
                   "from the observation and the option's features, weights shared across options "
                   "(needs options that describe themselves: planners, targets-K) (per_option)")
    p.add_argument("--maps", dest="train_maps", default=None, metavar="generated|DIR",
                   help="oi/Exploration-v0 only: instead of --map, a map per episode: 'generated' "
                   "(a new training house each episode, seeds disjoint from the evaluation set) or "
                   "a folder of map files")
    p.add_argument("--env", dest="env_id", default="oi/Exploration-v0",
                   help="a registered Gymnasium id with image observations (oi/Exploration-v0)")
    p.add_argument("--observation", default=None,
                   help="what the network sees on oi/Exploration-v0: paper, or paper joined with "
                   "global and/or trail by '+', e.g. paper+global+trail (paper)")
    p.add_argument("--termination-coef", type=non_negative_float, default=None, help="oi only (1.0)")
    p.add_argument("--termination-credit", choices=("acting_state", "sampled_state"), default=None,
                   help="oi only: the states Eq. 7 credits (acting_state)")
    p.add_argument("--interruption-after", type=non_negative_int, default=None,
                   help="oi only: episodes per worker before options may be interrupted (0)")
    p.add_argument("--interruption-ramp", type=non_negative_int, default=None,
                   help="oi only: episodes over which interruption is phased in (0)")
    p.add_argument("--greedy-termination", default=None,
                   choices=("threshold", "sampled", "preferred", "never", "loop_free"),
                   help="oi only: how the deployed greedy policy treats terminations (loop_free)")
    p.add_argument("--checkpoint-seconds", type=positive_float, default=60.0,
                   help="also checkpoint whenever this many seconds have passed (60)")
    p.add_argument("--resume", metavar="RUN_DIR", default=None, help="continue a run folder")
    p.add_argument("--init", metavar="RUN_DIR_OR_WEIGHTS", default=None,
                   help="start the network from this run folder's or checkpoint's weights (e.g. "
                   "oi train explorer-imitation's); its heads, options and observation must be this run's")
    add_trust_argument(p, "run folder of --resume")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--validation-starts", type=non_negative_int, default=10,
                   help="after training, deploy greedy or sampled, whichever does better from "
                   "this many validation starts of the training map; recorded in "
                   "RUN_DIR/deployment.json, which `oi eval` follows (0: leave it to `oi eval`) (10)")
    add_backend_arguments(p)
    # Flags that --resume would silently ignore (the run's config.json rules): refused with it.
    # Where the run goes on (--backend, --address) and what follows it are not among them.
    defaults = vars(p.parse_args([]))
    settings = {k: v for k, v in defaults.items()
                if k not in ("resume", "no_progress", "backend", "address", "trust_code",
                             "validation_starts")}
    p.set_defaults(func=_train, resume_guard=settings)


_AGENT_FLAGS = {
    "rollout_steps": "rollout_steps",
    "lr": "learning_rate",
    "gamma": "gamma",
    "entropy_coef": "entropy_coef",
    "value_coef": "value_coef",
    "advantage_scale": "advantage_scale",
    "max_grad_norm": "max_grad_norm",
    "termination_coef": "termination_coef",
    "termination_credit": "termination_credit",
    "interruption_after": "interruption_after",
    "interruption_ramp": "interruption_ramp",
    "greedy_termination": "greedy_termination",
    "heads": "heads",
}
#: Flags of Option-Interruption only.
_OI_FLAGS = ("options", "termination_coef", "termination_credit", "interruption_after",
             "interruption_ramp", "greedy_termination", "heads")


def _rate_text(agent: Any, run: Any) -> str:
    """The learning rate as given and, in async mode, as each A3C worker steps with it."""
    from oi.agents.deep.config import effective_optimizer

    text = f"learning rate {agent.learning_rate:.3g}"
    if run.mode == "async":
        text += f" per A2C update, {effective_optimizer(agent, run).learning_rate:.3g} per A3C worker"
    return text


def _train(args: argparse.Namespace) -> int:
    _quiet_openmp()
    from oi.agents.deep.config import MAX_WORKERS, RunConfig, agent_config, check_segment
    from oi.errors import ConfigError
    from oi.experiments.budget import check_frames
    from oi.experiments.run_deployment import MAX_VALIDATION_STARTS
    from oi.runners.train import resume, train

    if args.validation_starts > MAX_VALIDATION_STARTS:
        raise ConfigError(f"--validation-starts {args.validation_starts}: expected at most "
                          f"{MAX_VALIDATION_STARTS}")
    if args.resume is not None:
        given = [name for name, default in args.resume_guard.items() if getattr(args, name) != default]
        if given:
            flags = ", ".join("--" + name.replace("_", "-").replace("map-name", "map") for name in given)
            raise ConfigError(
                f"--resume continues a run with the settings of its config.json; {flags} would be "
                "ignored: drop them (or edit RUN_DIR/config.json)"
            )
        folder, counters = resume(args.resume, show_progress=not args.no_progress,
                                  trust_code=args.trust_code)
    else:
        if args.trust_code:
            raise ConfigError("--trust-code goes with --resume RUN_DIR (the names given with "
                              "--options and --env are yours, and imported as given)")
        check_output_dir(args.out, need=DEEP_RUN_BYTES)
        if args.workers > MAX_WORKERS:
            raise ConfigError(f"--workers {args.workers} is more than one machine runs; expected at most "
                              f"{MAX_WORKERS}")
        check_frames(args.frames, f"--frames {args.frames:,}", "lower --frames")
        fields = {_AGENT_FLAGS[k]: getattr(args, k) for k in _AGENT_FLAGS if getattr(args, k) is not None}
        if args.agent == "ac":
            for flag in _OI_FLAGS:
                if getattr(args, flag) is not None:
                    raise ConfigError(f"--{flag.replace('_', '-')} is a setting of --agent oi, not of 'ac'")
        options = args.options if args.options is not None else "moves"
        env_kwargs = {}
        if args.observation is not None:
            from oi.envs.exploration.observation import parse_observation

            if args.env_id != "oi/Exploration-v0":
                raise ConfigError(f"--observation is a setting of oi/Exploration-v0, not of {args.env_id}")
            parse_observation(args.observation)
            env_kwargs["observation"] = args.observation
        if args.train_maps is not None:
            env_kwargs["maps"] = _maps_for_config(args.train_maps, args.env_id)
        agent = agent_config(args.agent, **fields)
        run = RunConfig(
            env_id=args.env_id,
            env_kwargs=env_kwargs,
            options=options,
            checkpoint_seconds=args.checkpoint_seconds,
            map_name=_map_for_config(args.map_name),
            max_episode_steps=args.max_episode_steps,
            workers=args.workers,
            mode=args.mode,
            total_frames=args.frames,
            episodes_per_worker=args.episodes_per_worker,
            seed=args.seed,
            device=args.device,
            checkpoint_every=args.checkpoint_every,
            log_every=args.log_every,
            threads=args.threads,
            init=os.path.abspath(args.init) if args.init else "",
            envs_per_worker=args.envs_per_worker,
        )
        check_segment(agent, run)
        print(f"preparing {args.agent} on {args.env_id} (map {args.map_name}, {args.workers} workers, "
              f"{args.mode}, {_rate_text(agent, run)}); the first figures follow after the first "
              "updates", flush=True)
        folder, counters = train(agent, run, args.out, show_progress=not args.no_progress)
    print(
        f"run {folder.path}: {counters['frames']} frames, {counters['updates']} updates, "
        f"{counters['fps']:.0f} frames/s"
    )
    if args.validation_starts:
        _choose_deployment(folder.path, args.validation_starts)  # the user's own names, or trusted
    return 0


def _choose_deployment(path: Any, starts: int) -> None:
    """Measure greedy and sampled on the run's validation starts; record and print the choice."""
    from oi.experiments.run_deployment import DEPLOYMENT_NAME, choose_deployment, describe

    print(f"choosing the deployment: greedy and sampled from {starts} validation starts of the "
          "training map", file=sys.stderr, flush=True)
    doc = choose_deployment(path, starts=starts, trust_code=True)
    print(f"{describe(doc)}; recorded in {os.path.join(str(path), DEPLOYMENT_NAME)}")


#: The name ``oi eval`` takes for the shipped explorer, in the place of a run folder.
SHIPPED = "learned"


def _eval_parser(groups: dict[str, argparse._SubParsersAction]) -> None:
    p = groups["top"].add_parser(
        "eval",
        help="evaluate trained exploration runs as deployed, against the frontier explorer",
        description="Load each RUN_DIR's checkpoint (weights only) and run the policy the run "
        "deploys: the greedy or the sampled one, whichever did better on the run's validation "
        "starts (deployment.json, written by `oi train exploration`, measured now if missing). "
        "--sample, --greedy and --greedy-termination choose instead. `oi eval learned` evaluates "
        "the pretrained explorer shipped with oi the same way (as its shipped deployment.json "
        "says; nothing is written into the package).",
    )
    p.add_argument("run_dirs", metavar="RUN_DIR", nargs="+",
                   help="run folders of `oi train exploration`, or learned: the pretrained explorer "
                   f"shipped with oi (a folder named {SHIPPED!r} is ./{SHIPPED}) (several: one table "
                   "each and a combined line)")
    p.add_argument("--episodes", type=positive_int, default=5, help="evaluation episodes (5)")
    p.add_argument("--seed", type=seed_int, default=10_000, help="first start seed")
    p.add_argument("--max-episode-steps", type=positive_int, default=None, help="(the run's)")
    p.add_argument("--no-frontier", action="store_true", help="skip the frontier explorer")
    how = p.add_mutually_exclusive_group()
    how.add_argument("--sample", action="store_true",
                     help="deploy the sampled policy (default: the run's deployment.json)")
    how.add_argument("--greedy", action="store_true",
                     help="deploy the greedy policy with the run's greedy rule (default: the run's "
                     "deployment.json)")
    how.add_argument("--greedy-termination", default=None,
                     choices=("threshold", "sampled", "preferred", "never", "loop_free"),
                     help="oi only: deploy the greedy policy with this termination rule")
    p.add_argument("--map", dest="map_file", default=None,
                   help="evaluate on this map (built-in name, house-SEED or a file) (the run's)")
    p.add_argument("--maps", dest="maps_dir", default=None,
                   help="evaluate on every map file of this folder, --episodes starts each")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    add_trust_argument(p)
    p.set_defaults(func=_eval)


def _format_summary(name: str, s: dict[str, Any]) -> str:
    steps = s["mean_steps_to_threshold"]
    steps_text = f"{steps:.0f} steps" if steps is not None else "-"
    return (
        f"{name:<22} {s['episodes']} episodes  success {s['success_rate']:.0%}  to 95% coverage "
        f"{steps_text}  path {s['mean_path_length']:.1f} m  collisions {s['mean_collisions']:.1f}  "
        f"final coverage {s['mean_coverage']:.2f}"
    )


def _deployment_of(run_dir: str, args: argparse.Namespace) -> tuple[bool, dict[str, Any]]:
    """Whether to deploy ``run_dir`` greedily, and what to record about why."""
    if args.sample:
        return False, {"policy": "sampled", "source": "--sample"}
    if args.greedy or args.greedy_termination is not None:
        flag = "--greedy" if args.greedy else f"--greedy-termination {args.greedy_termination}"
        return True, {"policy": "greedy", "source": flag}
    from oi.experiments.run_deployment import DEPLOYMENT_NAME, VALIDATION_STARTS, describe, run_deployment

    if run_dir == SHIPPED:
        from oi.models import read_deployment

        shipped = read_deployment()
        return shipped["policy"] == "greedy", {**shipped, "source": f"the shipped {DEPLOYMENT_NAME}",
                                               "line": describe(shipped)}

    doc, measured = run_deployment(run_dir, starts=VALIDATION_STARTS, trust_code=args.trust_code)
    if measured:
        print(f"oi eval: {run_dir} had no {DEPLOYMENT_NAME} for its checkpoint; chose on "
              f"{VALIDATION_STARTS} validation starts and wrote it", file=sys.stderr)
    return doc["policy"] == "greedy", {**doc, "source": DEPLOYMENT_NAME, "line": describe(doc)}


def _pooled(results: list[dict[str, Any]], part: str) -> dict[str, Any] | None:
    from oi.experiments.evaluate import summarise_episodes

    if part == "frontier":
        rows = [r for res in results if res["frontier"] is not None for r in res["frontier"]["episodes"]]
    else:
        rows = [r for res in results for r in res["episodes"]]
    return summarise_episodes(rows) if rows else None


def _eval(args: argparse.Namespace) -> int:
    _quiet_openmp()
    from oi.agents.deep.config import MAX_EPISODE_STEPS
    from oi.envs.registration import EXPLORATION_MAX_EPISODE_STEPS
    from oi.errors import ConfigError
    from oi.experiments.budget import check_exploration_steps
    from oi.experiments.evaluate import check_eval_maps, evaluate_run
    from oi.runners.run_folder import open_run_folder

    if args.max_episode_steps is not None and args.max_episode_steps > MAX_EPISODE_STEPS:
        raise ConfigError(f"--max-episode-steps {args.max_episode_steps:,} is beyond the limit of "
                          f"{MAX_EPISODE_STEPS:,} (oi.agents.deep.config.MAX_EPISODE_STEPS)")
    cap = args.max_episode_steps or EXPLORATION_MAX_EPISODE_STEPS
    maps = 1
    if args.maps_dir is not None and os.path.isdir(args.maps_dir):
        maps = max(1, len(os.listdir(args.maps_dir)))
    policies = 1 if args.no_frontier else 2
    runs = len(args.run_dirs)
    check_exploration_steps(runs * args.episodes * maps * policies * cap,
                            f"{runs} run(s) x --episodes {args.episodes:,} x {maps} map(s) x "
                            f"{policies} policies x a step cap of {cap:,}",
                            "lower --episodes or --max-episode-steps")
    shipped = None
    for run_dir in args.run_dirs:  # every folder and map is checked before any work
        if run_dir == SHIPPED:
            from oi.models import load_explorer

            shipped = load_explorer()
            run = shipped[2]
        else:
            _, _, run = open_run_folder(run_dir, trust_code=args.trust_code)
        check_eval_maps(run, args.map_file, args.maps_dir)
    several = len(args.run_dirs) > 1
    results = []
    for run_dir in args.run_dirs:
        greedy, deployment = _deployment_of(run_dir, args)
        how = {"episodes": args.episodes, "seed": args.seed, "frontier": not args.no_frontier,
               "max_episode_steps": args.max_episode_steps, "greedy": greedy,
               "map_file": args.map_file, "maps_dir": args.maps_dir,
               "greedy_termination": args.greedy_termination, "deployment": deployment}
        if run_dir == SHIPPED and shipped is not None:
            from oi.experiments.evaluate import evaluate_policy
            from oi.models import deployed_agent

            model, agent, run = shipped
            agent, _ = deployed_agent(agent)
            result = evaluate_policy(model, agent, run, **how)  # nothing written into the package
        else:
            result = evaluate_run(run_dir, **how, trust_code=args.trust_code)
            print(f"wrote {os.path.join(run_dir, 'eval.json')}", file=sys.stderr)
        results.append({"run": run_dir, **result} if several else result)
        if args.json:
            continue
        if several:
            print(run_dir)
        if "line" in deployment:
            print(deployment["line"])
        name = "learned" if run_dir == SHIPPED else result["agent"]
        print(_format_summary(f"{name} ({result['policy']})", result["summary"]))
        if result["frontier"] is not None:
            print(_format_summary("frontier (gain/distance)", result["frontier"]["summary"]))
    pooled, pooled_frontier = _pooled(results, "policy"), _pooled(results, "frontier")
    if args.json:
        combined = {"runs": len(results), "summary": pooled, "frontier": pooled_frontier}
        print(json.dumps({"runs": results, "combined": combined} if several else results[0],
                         indent=2, sort_keys=True))
        return 0
    if several and pooled is not None:
        labels = "/".join(sorted({f"{r['agent']} {r['policy']}" for r in results}))
        print(_format_summary(f"{len(results)} runs ({labels})", pooled))
        if pooled_frontier is not None:
            print(_format_summary(f"{len(results)} runs, frontier", pooled_frontier))
    return 0


def _reproduce_parser(groups: dict[str, argparse._SubParsersAction]) -> None:
    p = groups["reproduce"].add_parser(
        "exploration",
        help="Fig. 6: average episode length of Option-Interruption and AC",
        description="Train OI and AC on one map; write fig6.png, curves.csv and fig6.json. "
        "Default size: the small built-in map, synchronous A2C over 16 environments, 50 episodes "
        "per worker, one run (about 5 minutes on 2 cores). The paper's size is --paper "
        "(A3C, 16 worker processes, 100 episodes per worker).",
    )
    add_run_arguments(p, runs=1, episodes=50, out="results/fig6",
                      episodes_help="episodes per worker, the x axis of Fig. 6")
    _add_env_arguments(p, map_name="small")
    p.add_argument(
        "--paper",
        action="store_true",
        help="the paper's setting: A3C (--mode async), 16 workers, 100 episodes per worker "
        "(unless --episodes is given), learning rate 3.2e-4 per A2C update, i.e. 2e-5 per A3C "
        "worker (unless --lr is given); a conflicting --mode or --workers is refused",
    )
    p.add_argument("--lr", type=positive_float, default=None,
                   help="Adam step size of both agents per A2C update; A3C workers step with "
                   "lr / workers (2.5e-4)")
    p.add_argument("--lr-oi", type=positive_float, default=None,
                   help="Option-Interruption's step size, in place of --lr (e.g. the rate "
                   "docs/sweeps/fig6_rates_oi.yaml chose)")
    p.add_argument("--lr-ac", type=positive_float, default=None,
                   help="AC's step size, in place of --lr (docs/sweeps/fig6_rates_ac.yaml)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_backend_arguments(p)
    # None: not given (--paper fills in its own, and refuses a conflicting one).
    p.set_defaults(func=_reproduce, mode=None, workers=None, episodes=None)


#: ``oi reproduce exploration --paper``: A3C with the paper's 16 workers, 100 episodes each.
PAPER_MODE, PAPER_WORKERS, PAPER_EPISODES = "async", 16, 100
#: The step size of each A3C worker under ``--paper`` (2e-5, about 2.5e-4 / 16); the rate per
#: A2C update that ``--lr`` means is ``workers`` times it.
PAPER_LR_PER_WORKER = 2e-5


def _fig6_size(args: argparse.Namespace) -> tuple[str, int, int, float | None]:
    """``(mode, workers, episodes, learning_rate)`` of ``oi reproduce exploration``.

    Raises:
        ConfigError: ``--paper`` with a ``--mode`` or ``--workers`` other than the paper's.
    """
    from oi.errors import ConfigError

    if not args.paper:
        return args.mode or "sync", args.workers or PAPER_WORKERS, args.episodes or 50, args.lr
    for flag, given, paper in (("--mode", args.mode, PAPER_MODE), ("--workers", args.workers, PAPER_WORKERS)):
        if given is not None and given != paper:
            raise ConfigError(f"--paper runs the paper's {flag} {paper}; {flag} {given} contradicts "
                              "it: drop one of them")
    lr = args.lr if args.lr is not None else PAPER_LR_PER_WORKER * PAPER_WORKERS
    return PAPER_MODE, PAPER_WORKERS, args.episodes or PAPER_EPISODES, lr


def _reproduce(args: argparse.Namespace) -> int:
    _quiet_openmp()
    from oi.experiments.paper.fig6 import Fig6Config, reproduce_fig6

    mode, workers, episodes, lr = _fig6_size(args)
    threads = args.threads or (args.jobs or 0)
    config = Fig6Config(
        episodes=episodes,
        workers=workers,
        mode=mode,
        runs=args.runs,
        seed=args.seed,
        map_name=_map_for_config(args.map_name),
        max_episode_steps=args.max_episode_steps,
        threads=threads,
        device=args.device,
        learning_rate=lr,
        oi_learning_rate=args.lr_oi,
        ac_learning_rate=args.lr_ac,
    )
    check_output_dir(args.out, need=2 * args.runs * DEEP_RUN_BYTES)
    summary = reproduce_fig6(config, args.out, show_progress=not args.no_progress)
    gap = summary["largest_gap"]
    ci = f", 95% CI [{gap['ci'][0]:.1f}, {gap['ci'][1]:.1f}] over {args.runs} runs" if args.runs > 1 else ""
    print(
        f"largest gap AC - OI: {gap['steps']:.1f} steps at episode {gap['episode']}{ci} "
        f"(paper: 143 at episode 14); results in {args.out}"
    )
    return 0


def _bench_parser(groups: dict[str, argparse._SubParsersAction]) -> None:
    p = groups["bench"].add_parser(
        "train",
        help="frames per second of A3C (async) and A2C (sync) training",
        description="Train briefly in each mode with the real environment; print frames/s.",
    )
    p.add_argument("--workers", type=positive_int, default=16, help="workers (16)")
    p.add_argument("--agent", choices=("oi", "ac"), default="oi", help="(oi)")
    p.add_argument("--map", dest="map_name", default="default", help="(default)")
    p.add_argument("--sync-frames", type=positive_int, default=24_000, help="(24000)")
    p.add_argument("--async-frames", type=positive_int, default=6_000, help="(6000)")
    p.add_argument("--rollout-steps", type=positive_int, default=None, help="t_max (the agent's)")
    p.add_argument("--threads", type=non_negative_int, default=0, help="sync learner threads (auto)")
    p.add_argument("--envs-per-worker", type=positive_int, default=1,
                   help="A3C: environments each worker process steps together (1)")
    p.add_argument("--modes", nargs="+", choices=("sync", "async"), default=["sync", "async"], help="(both)")
    p.add_argument("--json", action="store_true", help="print JSON")
    add_backend_arguments(p)
    p.set_defaults(func=_bench)


def _bench(args: argparse.Namespace) -> int:
    _quiet_openmp()
    from oi.experiments.bench.train import bench_train

    result = bench_train(
        workers=args.workers,
        sync_frames=args.sync_frames,
        async_frames=args.async_frames,
        map_name=args.map_name,
        agent=args.agent,
        rollout_steps=args.rollout_steps,
        threads=args.threads,
        modes=tuple(args.modes),
        envs_per_worker=args.envs_per_worker,
    )
    if args.json:
        print(json.dumps(result, sort_keys=True))
    else:
        for key, value in result.items():
            print(f"{key}: {value}")
    return 0


def register(groups: dict[str, argparse._SubParsersAction]) -> None:
    """Add this concern's commands to the shared verbs."""
    _train_parser(groups)
    _eval_parser(groups)
    _reproduce_parser(groups)
    _bench_parser(groups)
