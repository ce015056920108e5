"""Commands of the exploration concern: ``oi explore``, ``oi generate-map``,
``oi bench exploration``, ``oi bench explorers`` and ``oi render exploration``."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from oi.cli.common import (
    MIN_FREE_BYTES,
    check_output_dir,
    check_output_file,
    non_negative_int,
    positive_int,
    seed_int,
)
from oi.cli.trust import add_trust_argument

#: Policies the exploration commands can run (``oi.explorers.registry.EXPLORERS`` and
#: ``VARIANTS``; written out here because building the parser must not import numpy).
POLICIES = (
    "frontier",
    "oi",
    "learned",
    "frontier-gain",
    "frontier-nearest",
    "lookahead",
    "teacher-methods",
    "random",
    "frontier-predicted-gain",
    "nearest-switch",
    "gain-minus-distance",
    "gain-per-distance",
    "frontier-gain-clusters",
    "frontier-gain-nodes",
    "frontier-tour",
    "frontier-tour-clusters",
    "frontier-tour-gain",
)

#: The map names the help texts list (``oi.envs.exploration.world.map_names_help``).
MAP_HELP = (
    "built-in map (studio, apartment, house, office, villa; aliases small=studio, "
    "default=apartment, large=villa), a generated house house-SEED (the evaluation set is "
    "house-1000000 on), or a .json/.png/.txt file"
)

#: Bytes of one generated house's HouseExpo file at most (a few kB: 2.3 kB measured for 5 rooms).
HOUSE_FILE_BYTES = 16 * 1024
#: Longest episode of ``oi bench explorers`` (its planners are slow: a reference, not a product).
MAX_EXPLORERS_STEPS = 100_000
#: Widest frame ``oi render exploration`` draws, pixels per side.
MAX_FRAME_SIDE = 4096
#: Most bytes the frames of one rendered episode may take in memory (checked before the episode).
MAX_ANIMATION_BYTES = 2 << 30


def register(groups: dict[str, argparse._SubParsersAction]) -> None:
    """Add this concern's commands to the shared verbs."""
    explore = groups["top"].add_parser(
        "explore",
        help="run an exploration policy on a map and report steps, path length, coverage",
        description="Run an exploration policy on a map (built-in name, generated house or map "
        "file) and report steps, path length (m), collisions and final coverage per episode. "
        "frontier is the stronger classic explorer (frontier-gain: gain / distance with an early "
        "switch); frontier-nearest is nearest-frontier exploration; frontier-tour heads for the "
        "first stop of a tour over the frontier regions; lookahead simulates the four best targets "
        "at each decision, teacher-methods the target of every classic method (both slow references "
        "that read the true map).",
    )
    _add_episode_arguments(explore)
    explore.add_argument("--episodes", type=positive_int, default=1, help="episodes (1)")
    explore.add_argument("--json", action="store_true", help="print JSON instead of a table")
    explore.add_argument("--out", default=None, help="also write the results to this JSON file")
    explore.set_defaults(func=_explore)

    generate = groups["top"].add_parser(
        "generate-map",
        help="generate a house floor plan and write it as a HouseExpo JSON file",
        description="Generate a seeded house (rooms, doors, corridor) and write it in the HouseExpo "
        "JSON format, usable as --map FILE by every exploration command; or, with --eval-set N, "
        "write the first N houses of the evaluation set (house-1000000 ...) into the folder --out.",
    )
    generate.add_argument("--width", type=_metres, default=12.0, help="outer width, m (12)")
    generate.add_argument("--height", type=_metres, default=9.0, help="outer height, m (9)")
    generate.add_argument("--rooms", type=positive_int, default=5, help="rooms, corridor included (5)")
    generate.add_argument("--no-corridor", action="store_true", help="no corridor strip")
    generate.add_argument("--seed", type=seed_int, default=0, help="seed (0)")
    generate.add_argument("--out", required=True, help="output .json file (a folder with --eval-set)")
    generate.add_argument("--png", default=None, help="also write the rasterised map as a PNG")
    generate.add_argument(
        "--eval-set", type=positive_int, default=None, metavar="N",
        help="write the first N evaluation houses as HouseExpo JSON files into the folder --out",
    )
    generate.add_argument(
        "--large-set", type=positive_int, default=None, metavar="N",
        help="write the first N large houses (irregular, 10-24 rooms) as HouseExpo JSON files into --out",
    )
    generate.set_defaults(func=_generate)

    bench = groups["bench"].add_parser(
        "exploration",
        help="environment steps per second and reset times on small, default and large maps",
        description="Environment steps per second of oi/Exploration-v0 (random collision-free "
        "moves, default laser) on the small, default and large built-in maps, and the time of a "
        "reset that generates a new house (generation, rasterising, preparation included).",
    )
    bench.add_argument("--steps", type=positive_int, default=20000, help="steps per map (20000)")
    bench.add_argument("--seed", type=seed_int, default=0, help="seed (0)")
    bench.add_argument(
        "--houses", type=positive_int, default=20, help="generated houses of the reset timing (20)"
    )
    bench.add_argument("--json", action="store_true", help="print JSON")
    bench.set_defaults(func=_bench)

    explorers = groups["bench"].add_parser(
        "explorers",
        help="path length to 95% coverage of the classic explorers against the strongest",
        description="Run the classic explorers (nearest frontier, nearest + early switch, "
        "gain - 0.5 distance, gain / distance, gain / distance + early switch on cluster targets and "
        "on frontier nodes, the frontier tours) and the lookahead planner (on a subset) on the "
        "evaluation houses, the large houses and a folder of maps, from the same starts; print, per "
        "set, each rule's path against the strongest rule's (paired, per episode and in total, "
        "bootstrap 95% intervals), "
        "success, collisions and wall time per episode, and the steps per second of each explorer, "
        "of the environment alone and under planner options.",
    )
    explorers.add_argument("--houses", type=non_negative_int, default=20,
                           help="evaluation houses (20; 0: none)")
    explorers.add_argument("--starts", type=positive_int, default=3, help="starts per house (3)")
    explorers.add_argument("--max-steps", type=positive_int, default=10000, help="step cap (10000)")
    explorers.add_argument(
        "--lookahead-episodes", type=non_negative_int, default=10,
        help="episodes the lookahead planner runs on (the first ones; 10)",
    )
    explorers.add_argument("--large-houses", type=non_negative_int, default=10,
                           help="large houses (10-24 rooms, 420-1,160 m2; 0: none) (10)")
    explorers.add_argument("--large-starts", type=positive_int, default=1, help="starts per large house (1)")
    explorers.add_argument("--large-lookahead-episodes", type=non_negative_int, default=1,
                           help="large-house episodes the lookahead runs on (1; minutes each)")
    explorers.add_argument("--maps", default=None, metavar="DIR",
                           help="also run on this folder of map files (e.g. HouseExpo JSON), one start each")
    explorers.add_argument("--policies", default=None, metavar="A,B,...",
                           help="the classic rules to run, comma-separated (default: all, the frontier "
                           "and tour rules; frontier-predicted-gain, the learned map predictor's gain, "
                           "only when named)")
    explorers.add_argument("--seed", type=seed_int, default=0, help="bootstrap seed (0)")
    explorers.add_argument("--json", action="store_true", help="print JSON")
    explorers.add_argument("--out", default=None, help="also write the report to this JSON file")
    explorers.set_defaults(func=_bench_explorers)

    render = groups["render"].add_parser(
        "exploration",
        help="write an exploration episode to an animated GIF or MP4",
        description="Run one exploration episode and write it to an animated GIF or MP4 "
        "(the true map in grays, what is seen in black and white, the path in blue). "
        f"Frames are at most {MAX_FRAME_SIDE} pixels per side.",
    )
    _add_episode_arguments(render)
    render.add_argument("--out", default="episode.gif", help="output .gif or .mp4 (episode.gif)")
    render.add_argument("--fps", type=positive_int, default=8, help="frames per second (8)")
    render.add_argument("--scale", type=positive_int, default=2, help="pixels per map pixel (2)")
    render.set_defaults(func=_render)


def _add_episode_arguments(parser: argparse.ArgumentParser) -> None:
    # The map names are not imported here: building the parser must not load numpy.
    parser.add_argument("--policy", choices=POLICIES, default="frontier",
                        help="policy (frontier); oi: a trained run (--run RUN_DIR); learned: the "
                        "pretrained explorer shipped with oi, deployed as it was chosen "
                        "(`oi ship`; its provenance: oi.models.read_provenance())")
    parser.add_argument("--run", default=None, metavar="RUN_DIR",
                        help="with --policy oi: the run folder of `oi train exploration` (or of "
                        "`oi reproduce explorer`'s runs/)")
    parser.add_argument("--sample", action="store_true",
                        help="with --policy oi or learned: sample the policy instead of deploying "
                        "it greedily (learned: as its deployment.json says)")
    add_trust_argument(parser, "run folder of --run")
    parser.add_argument("--map", default=None, help=f"{MAP_HELP} (apartment)")
    parser.add_argument(
        "--maps", default=None, metavar="DIR|generated",
        help="instead of --map, a map per episode: a folder of map files, or 'generated' (a new "
        "training house each episode)",
    )
    parser.add_argument("--seed", type=seed_int, default=0, help="seed of the first episode")
    parser.add_argument(
        "--max-steps", type=positive_int, default=None,
        help="step cap (the environment's: 8 per m² of reachable area, 1000 to 10000)",
    )


def _metres(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a length in metres, got {text!r}") from None
    if not 0 < value <= 200:
        raise argparse.ArgumentTypeError(f"expected a length in (0, 200] m, got {value}")
    return value


def _generate(args: argparse.Namespace) -> int:
    from oi.errors import ConfigError

    if args.eval_set is not None and args.large_set is not None:
        raise ConfigError("give --eval-set or --large-set, not both")
    if args.eval_set is not None:
        return _write_eval_set(args)
    if args.large_set is not None:
        return _write_large_set(args)
    import numpy as np
    from PIL import Image

    from oi.envs.exploration.floorplan import rasterise
    from oi.envs.exploration.formats import write_houseexpo
    from oi.envs.exploration.generator import HouseSpec, generate_house, max_rooms
    from oi.utils.atomic import atomic_open

    spec = HouseSpec(width=args.width, height=args.height, n_rooms=args.rooms, corridor=not args.no_corridor)
    most = max_rooms(spec)
    if args.rooms > most:
        raise ConfigError(
            f"--rooms {args.rooms}: a {args.width:g} m x {args.height:g} m house holds at most {most} "
            f"rooms of at least {spec.min_room:g} m a side; ask for at most {most} or a larger house"
        )
    check_output_file(args.out, "--out")
    if args.png is not None:
        check_output_file(args.png, "--png")
    layout = generate_house(spec, args.seed, name=f"house-{args.seed}")
    if layout.room_num < args.rooms:
        raise ConfigError(
            f"--rooms {args.rooms}: the generator cut only {layout.room_num} rooms into a {args.width:g} m x "
            f"{args.height:g} m house with seed {args.seed} (50 partitions tried; at most {most} fit in "
            f"theory); ask for at most {layout.room_num}, another --seed or a larger house"
        )
    write_houseexpo(layout, args.out)
    plan = rasterise(layout)
    if args.png is not None:
        with atomic_open(args.png, "wb") as handle:
            Image.fromarray(np.where(plan.occupied, 0, 255).astype(np.uint8)).save(handle, "PNG")
    print(
        f"wrote {args.out}: {layout.room_num} rooms, {len(layout.verts)} contour points, "
        f"{plan.free_area_m2:.1f} m2 free"
    )
    return 0


def _write_eval_set(args: argparse.Namespace) -> int:
    from oi.envs.exploration.maps import evaluation_seeds, write_evaluation_set

    evaluation_seeds(args.eval_set)  # checks the size before anything is written
    check_output_dir(args.out, need=MIN_FREE_BYTES + HOUSE_FILE_BYTES * args.eval_set)
    paths = write_evaluation_set(args.out, args.eval_set)
    seeds = evaluation_seeds(args.eval_set)
    print(f"wrote {len(paths)} evaluation houses (house-{seeds[0]} to house-{seeds[-1]}) to {args.out}")
    return 0


def _write_large_set(args: argparse.Namespace) -> int:
    from oi.envs.exploration.generator import large_house_seeds
    from oi.experiments.studies.explorers import write_large_houses

    seeds = large_house_seeds(args.large_set)  # checks the size before anything is written
    check_output_dir(args.out)
    paths = write_large_houses(args.out, args.large_set)
    print(f"wrote {len(paths)} large houses (large-{seeds[0]} to large-{seeds[-1]}) to {args.out}")
    return 0


def _make_env(args: argparse.Namespace, render_mode: str | None = None) -> Any:
    from oi.envs.exploration.env import ExplorationEnv

    config = {} if args.max_steps is None else {"max_steps": args.max_steps}
    return ExplorationEnv(map_name=args.map, maps=args.maps, render_mode=render_mode, **config)


def _step_cap(args: argparse.Namespace) -> int:
    """The episodes' step cap at most: ``--max-steps``, else the environment's largest."""
    from oi.envs.registration import EXPLORATION_MAX_EPISODE_STEPS

    return int(args.max_steps) if args.max_steps is not None else EXPLORATION_MAX_EPISODE_STEPS


def _check_max_steps(args: argparse.Namespace) -> None:
    from oi.envs.exploration.config import MAX_STEP_CAP
    from oi.errors import ConfigError

    if args.max_steps is not None and args.max_steps > MAX_STEP_CAP:
        raise ConfigError(f"--max-steps {args.max_steps:,} is beyond the largest step cap of "
                          f"{MAX_STEP_CAP:,} (oi.envs.exploration.config.MAX_STEP_CAP)")


def _explore(args: argparse.Namespace) -> int:
    from oi.experiments.budget import check_exploration_steps
    from oi.explorers.episode import run_episode
    from oi.explorers.registry import make_explorer

    _check_max_steps(args)
    check_exploration_steps(args.episodes * _step_cap(args),
                            f"--episodes {args.episodes:,} x a step cap of {_step_cap(args):,}",
                            "lower --episodes or --max-steps")
    if args.out is not None:
        check_output_file(args.out, "--out")
    if args.policy == "oi":
        return _explore_learned(args)
    if args.policy == "learned":
        return _explore_shipped(args)
    _refuse_run_flags(args)
    env = _make_env(args)
    results = []
    for k in range(args.episodes):
        seed = args.seed + k
        row = run_episode(env, make_explorer(args.policy, env, seed=seed), seed=seed).to_dict()
        row["map"] = env.map_name
        results.append(row)
    where = args.maps if args.maps is not None else (args.map or "apartment")
    report = {"map": where, "policy": args.policy, "episodes": results}
    return _report(args, report, f"map {where}, policy {args.policy}", "map")


def _report(args: argparse.Namespace, report: dict[str, Any], title: str, last: str) -> int:
    """Write ``report`` to ``--out``, then print it as JSON or as a table of its episodes (its
    last column the episodes' ``last`` field)."""
    from oi.utils.atomic import write_json

    if args.out is not None:
        write_json(args.out, report)
    if args.json:
        print(json.dumps(report, indent=2, sort_keys=True))
        return 0
    print(title)
    print(f"{'seed':>6} {'steps':>7} {'path (m)':>9} {'collisions':>10} {'coverage':>9} success  {last}")
    for r in report["episodes"]:
        print(f"{r['seed']:>6} {r['steps']:>7} {r['path_length']:>9.1f} {r['collisions']:>10} "
              f"{r['coverage']:>9.3f} {r['success']!s:7s}  {r[last]}")
    return 0


def _learned_run(args: argparse.Namespace) -> str:
    from oi.errors import ConfigError

    if not args.run:
        raise ConfigError("--policy oi needs --run RUN_DIR, a run folder of `oi train exploration`")
    if args.maps is not None:
        raise ConfigError("--policy oi runs on --map (or the run's own maps), not --maps")
    return str(args.run)


def _refuse_run_flags(args: argparse.Namespace, *, sample: bool = False) -> None:
    from oi.errors import ConfigError

    if args.policy == "learned" and (args.run is not None or args.trust_code):
        raise ConfigError("--policy learned runs the shipped model: --run and --trust-code go with "
                          "--policy oi (built-in options need no --trust-code)")
    if args.run is not None or (args.sample and not sample) or args.trust_code:
        raise ConfigError("--run, --sample and --trust-code go with --policy oi (--sample also with "
                          "--policy learned)")


def _shipped(args: argparse.Namespace) -> tuple[Any, Any, Any, bool]:
    """The shipped explorer as deployed: ``(model, agent, run, greedy)`` (``--sample``: sampled)."""
    from oi.errors import ConfigError
    from oi.models import deployed_agent, load_explorer

    _refuse_run_flags(args, sample=True)
    if args.maps is not None:
        raise ConfigError("--policy learned runs on --map (studio, a house-SEED, a map file), not --maps")
    model, agent, run = load_explorer()
    agent, greedy = deployed_agent(agent)
    return model, agent, run, greedy and not args.sample


def _explore_shipped(args: argparse.Namespace) -> int:
    from oi.experiments.evaluate import learned_episode_with
    from oi.models import read_provenance

    model, agent, run, greedy = _shipped(args)
    map_name = args.map or "apartment"
    results = []
    for k in range(args.episodes):
        seed = args.seed + k
        row = learned_episode_with(model, agent, run, map_name, seed, greedy=greedy,
                                   max_steps=args.max_steps)
        results.append({"seed": seed, **row, "map": map_name})
    deployment = f"greedy ({agent.greedy_termination})" if greedy else "sampled"
    made = read_provenance()
    report = {"map": map_name, "policy": "learned", "deployment": deployment,
              "model": {"date": made.get("date"), "git_commit": made.get("git_commit"),
                        "training": made.get("training")},
              "episodes": results}
    title = f"map {map_name}, policy learned (the shipped explorer, {deployment})"
    return _report(args, report, title, "options")


def _explore_learned(args: argparse.Namespace) -> int:
    from oi.experiments.evaluate import learned_episode_on

    run_dir = _learned_run(args)
    results = []
    for k in range(args.episodes):
        seed = args.seed + k
        row = learned_episode_on(run_dir, args.map, seed, greedy=not args.sample,
                                 max_steps=args.max_steps, trust_code=args.trust_code)
        results.append({"seed": seed, **row, "map": args.map or "(the run's)"})
    report = {"map": args.map, "policy": "oi", "run": run_dir,
              "deployment": "sampled" if args.sample else "greedy", "episodes": results}
    title = f"map {args.map or '(the run s own)'}, policy oi ({report['deployment']}) from {run_dir}"
    return _report(args, report, title, "options")


def _bench(args: argparse.Namespace) -> int:
    from oi.envs.registration import EXPLORATION_MAX_EPISODE_STEPS
    from oi.experiments.bench.exploration import bench_exploration
    from oi.experiments.budget import check_exploration_steps

    check_exploration_steps(3 * args.steps + args.houses * EXPLORATION_MAX_EPISODE_STEPS,
                            f"--steps {args.steps:,} on 3 maps and --houses {args.houses:,} "
                            f"episodes of up to {EXPLORATION_MAX_EPISODE_STEPS:,} steps",
                            "lower --steps or --houses")

    report = bench_exploration(steps=args.steps, seed=args.seed, houses=args.houses)
    if args.json:
        print(json.dumps(report, indent=2, sort_keys=True))
        return 0
    for name, row in report["maps"].items():
        print(
            f"{name:>8} {row['map']:>10} {row['free_area_m2']:7.1f} m2  "
            f"{row['steps_per_second']:9.0f} steps/s  {row['microseconds_per_step']:6.1f} us/step  "
            f"{row['milliseconds_per_reset']:6.2f} ms/reset"
        )
    print(f"large / default time per step: {report['large_over_default_time_per_step']:.2f}")
    new = report["new_house_per_reset"]
    print(
        f"reset with a new generated house: {new['milliseconds_per_reset']:.2f} ms (generation "
        f"{new['milliseconds_generate']:.2f}, rasterise {new['milliseconds_rasterise']:.2f}, prepare "
        f"{new['milliseconds_prepare']:.2f}, reachable area {new['milliseconds_reachable']:.2f}); "
        f"an episode of frontier-gain there: {new['milliseconds_per_episode_of_steps']:.1f} ms of steps"
    )
    return 0


def _bench_explorers(args: argparse.Namespace) -> int:
    from oi.envs.exploration.maps import EVAL_SET_SIZE
    from oi.errors import ConfigError
    from oi.experiments.budget import check_exploration_steps
    from oi.experiments.studies.explorers import CLASSIC, ON_REQUEST, compare_explorers, format_report
    from oi.utils.atomic import write_json

    policies = tuple(CLASSIC) if args.policies is None else tuple(
        name.strip() for name in args.policies.split(",") if name.strip())
    unknown = [name for name in policies if name not in CLASSIC and name not in ON_REQUEST]
    if unknown or not policies:
        raise ConfigError(f"--policies {args.policies!r}: unknown rule(s) {unknown}; expected some of "
                          f"{', '.join([*CLASSIC, *ON_REQUEST])}")
    if args.houses > EVAL_SET_SIZE:
        raise ConfigError(f"--houses {args.houses:,}: the evaluation set has {EVAL_SET_SIZE:,} houses")
    if args.max_steps > MAX_EXPLORERS_STEPS:
        raise ConfigError(f"--max-steps {args.max_steps:,} is beyond the limit of "
                          f"{MAX_EXPLORERS_STEPS:,} steps per episode")
    check_exploration_steps(args.houses * args.starts * len(policies) * args.max_steps,
                            f"--houses {args.houses:,} x --starts {args.starts:,} x {len(policies)} "
                            "explorers x "
                            f"--max-steps {args.max_steps:,}", "lower --houses, --starts or --max-steps")
    if args.out is not None:
        check_output_file(args.out, "--out")
    progress = None if args.json else (lambda line: print(line, file=sys.stderr, flush=True))
    report = compare_explorers(
        houses=args.houses, starts=args.starts, max_steps=args.max_steps,
        lookahead_episodes=args.lookahead_episodes, seed=args.seed, progress=progress,
        large_houses=args.large_houses, large_starts=args.large_starts,
        large_lookahead_episodes=args.large_lookahead_episodes, maps=args.maps, policies=policies,
    )
    if args.out is not None:
        write_json(args.out, report)
    if args.json:
        print(json.dumps(report, indent=2, sort_keys=True))
    else:
        print(format_report(report))
    return 0


def _render(args: argparse.Namespace) -> int:

    from oi.envs.exploration.video import check_animation, write_animation
    from oi.explorers.episode import run_episode
    from oi.explorers.registry import make_explorer

    check_animation(args.out, args.fps, args.scale)  # before the episode, not after
    _check_max_steps(args)
    check_output_file(args.out, "--out")
    if args.policy in ("oi", "learned"):
        return _render_learned(args)
    _refuse_run_flags(args)
    env = _make_env(args, render_mode="rgb_array")
    _check_frame_budget(args, env)
    frames: list[Any] = []
    result = run_episode(
        env,
        make_explorer(args.policy, env, seed=args.seed),
        seed=args.seed,
        on_step=lambda: frames.append(env.frame(scale=1)),
    )
    write_animation(frames, args.out, fps=args.fps, scale=args.scale)
    print(
        f"wrote {args.out}: {len(frames)} frames, {result.steps} steps, coverage {result.coverage:.3f}",
        file=sys.stdout,
    )
    return 0


def _render_learned(args: argparse.Namespace) -> int:
    from oi.envs.exploration.video import write_animation
    from oi.experiments.evaluate import learned_episode_on, learned_episode_with

    frames: list[Any] = []

    def grab(env: Any) -> None:
        if not frames:
            _check_frame_budget(args, env, reset=False)
        frames.append(env.frame(scale=1))

    if args.policy == "learned":
        model, agent, run, greedy = _shipped(args)
        row = learned_episode_with(model, agent, run, args.map or "apartment", args.seed,
                                   greedy=greedy, render=True, max_steps=args.max_steps, on_step=grab)
    else:
        row = learned_episode_on(_learned_run(args), args.map, args.seed, greedy=not args.sample,
                                 render=True, max_steps=args.max_steps, on_step=grab,
                                 trust_code=args.trust_code)
    write_animation(frames, args.out, fps=args.fps, scale=args.scale)
    print(f"wrote {args.out}: {len(frames)} frames, {row['steps']} steps, coverage {row['coverage']:.3f}")
    return 0


def _check_frame_budget(args: argparse.Namespace, env: Any, *, reset: bool = True) -> None:
    """Refuse, before the episode, frames too large or an episode whose frames could not fit in memory."""
    from oi.errors import ConfigError

    if reset:
        env.reset(seed=args.seed)  # the episode's map and cap are known after its reset
    h, w = env.world.plan.shape
    if max(h, w) * args.scale > MAX_FRAME_SIDE:
        most = max(1, MAX_FRAME_SIDE // max(h, w))
        raise ConfigError(
            f"--scale {args.scale}: frames of map {env.map_name!r} ({h} x {w} pixels) would be "
            f"{h * args.scale} x {w * args.scale} pixels; at most {MAX_FRAME_SIDE} per side, so --scale "
            f"at most {most}"
        )
    frames = env.max_steps + 1
    need = frames * h * w * 3  # the frames are kept at one pixel per map pixel, RGB, until written
    if need > MAX_ANIMATION_BYTES:
        raise ConfigError(
            f"map {env.map_name!r}: up to {frames} frames of {h} x {w} pixels (the step cap "
            f"{env.max_steps}) would need {need / 2**30:.1f} GiB (at most "
            f"{MAX_ANIMATION_BYTES / 2**30:.0f} GiB); use a smaller --max-steps"
        )
