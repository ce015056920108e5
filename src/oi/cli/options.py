"""Commands of the options concern: ``oi bench features`` (what options that describe themselves
and the scored heads cost). Torch is imported inside the command only."""

from __future__ import annotations

import argparse
import json

from oi.cli.common import non_negative_int, positive_int, seed_int


def _bench_features(args: argparse.Namespace) -> int:
    from oi.experiments.bench.features import bench_features, format_bench_features
    from oi.options.library import resolve_options

    resolve_options(args.options)  # an unknown library is one line, before any work
    result = bench_features(maps=tuple(args.maps), options=args.options, steps=args.steps,
                            repeats=args.repeats, seed=args.seed, hidden=args.score_hidden)
    print(json.dumps(result, sort_keys=True) if args.json else format_bench_features(result))
    return 0


def _bench_planners(args: argparse.Namespace) -> int:
    from oi.experiments.bench.planners import bench_planners, format_bench_planners

    result = bench_planners(maps=tuple(args.maps), seed=args.seed, repeats=args.repeats,
                            lookahead=not args.no_lookahead, labels=args.labels, k=args.k,
                            shipped=not args.no_shipped)
    print(json.dumps(result, sort_keys=True) if args.json else format_bench_planners(result))
    return 0


def register(groups: dict[str, argparse._SubParsersAction]) -> None:
    """Add this concern's commands to the shared verbs."""
    text = ("cost per step of the planner options' features, and of the scored heads against the "
            "per-option heads (forward at B=1 and 16, update at B=80)")
    p = groups["bench"].add_parser("features", help=text, description=text)
    p.add_argument("--maps", nargs="+", default=["default"], help="exploration maps (default)")
    p.add_argument("--options", default="targets-8", help="an option library with features (targets-8)")
    p.add_argument("--steps", type=positive_int, default=300, help="steps per repeat and map (300)")
    p.add_argument("--repeats", type=positive_int, default=5, help="repeats; medians are printed (5)")
    p.add_argument("--seed", type=int, default=0, help="seed of the episodes and choices (0)")
    p.add_argument("--score-hidden", type=positive_int, default=64, help="hidden units of the scorers (64)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_bench_features)

    text = ("wall time of the planner machinery against yardsticks of the same run: whole episodes "
            "under planner options against the frontier explorer alone, the lookahead's compiled "
            "simulations against Python ones, the teacher's labels (compiled, with its memo), and the "
            "shipped learned explorer's episodes against frontier-gain-nodes (median s/episode, ratio)")
    p = groups["bench"].add_parser("planners", help=text, description=text)
    p.add_argument("--maps", nargs="+", default=["house-1000000", "house-1000001"],
                   help="exploration maps (house-1000000 house-1000001)")
    p.add_argument("--repeats", type=positive_int, default=3, help="repeats; medians are printed (3)")
    p.add_argument("--seed", type=seed_int, default=0, help="the episodes' start (0)")
    p.add_argument("--labels", type=non_negative_int, default=10,
                   help="decisions labelled per map by the teacher's simulations (10; 0: none)")
    p.add_argument("--k", type=positive_int, default=4, help="candidates per label (4)")
    p.add_argument("--no-lookahead", action="store_true",
                   help="leave out the lookahead's whole episodes (the Python ones take seconds each)")
    p.add_argument("--no-shipped", action="store_true",
                   help="leave out the shipped learned explorer's whole episodes against frontier-gain-nodes")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_bench_planners)
