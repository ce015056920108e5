"""Commands of the options concern: ``oi bench features`` (what options that describe themselves
and the scored heads cost). Torch is imported inside the command only."""

from __future__ import annotations

import argparse
import json

from oi.cli.common import positive_int


def _bench_features(args: argparse.Namespace) -> int:
    from oi.experiments.bench_features import bench_features, format_bench_features
    from oi.options.library import resolve_options

    resolve_options(args.options)  # an unknown library is one line, before any work
    result = bench_features(maps=tuple(args.maps), options=args.options, steps=args.steps,
                            repeats=args.repeats, seed=args.seed, hidden=args.score_hidden)
    print(json.dumps(result, sort_keys=True) if args.json else format_bench_features(result))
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
