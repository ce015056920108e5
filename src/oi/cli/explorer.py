"""``oi reproduce explorer``: learned exploration over planner options on houses never seen in
training, against the classic explorers (:mod:`oi.experiments.studies.explorer`)."""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys

from oi.cli.backend import add_backend_arguments
from oi.cli.common import DEEP_RUN_BYTES, check_output_dir, non_negative_int, positive_int, seed_int


def _parser(groups: dict[str, argparse._SubParsersAction]) -> None:
    from oi.experiments.studies.explorer import CLASSIC, LEARNED, SIZES

    names = [f"{p.key} ({p.name}{', optional' if p.optional else ''})" for p in LEARNED] + [
        f"{key} ({label})" for key, label in CLASSIC.items()]
    p = groups["reproduce"].add_parser(
        "explorer",
        help="learned exploration over planner options on unseen houses vs the classic explorers",
        description="Train Option-Interruption (and No-Interruption) over the planner options, OI "
        "over the paper's move options and AC on a new generated house per episode; evaluate them "
        "with the nearest-frontier, gain/distance and lookahead explorers on the evaluation set "
        "(house seeds disjoint from training) or --maps DIR; write explorer.json, explorer.md and "
        "coverage.png. Started again on the same --out, it continues where it stopped. Sizes: "
        "small (minutes), default (about an hour on 2 cores: 900,000 training frames, 20 houses x "
        "5 starts, lookahead on 4 houses).",
    )
    p.add_argument("--size", choices=sorted(SIZES), default="default", help="(default)")
    p.add_argument("--frames", type=positive_int, default=None,
                   help="training frames of all learned agents together (the size's)")
    p.add_argument("--eval-maps", type=positive_int, default=None, help="evaluation houses (the size's)")
    p.add_argument("--eval-starts", type=positive_int, default=None, help="starts per house (the size's)")
    p.add_argument("--lookahead-maps", type=non_negative_int, default=None,
                   help="houses for the slow lookahead planner (the size's)")
    p.add_argument("--maps", dest="maps_dir", default=None, help="evaluate on this folder of map files")
    p.add_argument("--policies", default=None,
                   help=f"comma-separated subset of: {'; '.join(names)} (all but the optional ones)")
    p.add_argument("--seed", type=seed_int, default=0, help="master seed of training (0)")
    p.add_argument("--out", default="results/explorer", help="output folder (results/explorer)")
    p.add_argument("--stages", action="store_true",
                   help="also run `oi reproduce imitation` at the same --size into OUT/stages and print "
                   "its stage table (pure Eq. 6/7, imitation, imitation + Eq. 6/7, OI vs No-Interruption, "
                   "against frontier-gain-nodes and the teacher); about as long again")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    add_backend_arguments(p)
    p.set_defaults(func=_reproduce)


def _reproduce(args: argparse.Namespace) -> int:
    os.environ.setdefault("GOMP_SPINCOUNT", "10000")
    from oi.errors import ConfigError
    from oi.experiments.studies.explorer import LEARNED, SIZES, check_maps, reproduce_explorer

    settings = SIZES[args.size]
    changes = {k: getattr(args, k) for k in ("frames", "eval_maps", "eval_starts", "lookahead_maps",
                                             "maps_dir") if getattr(args, k) is not None}
    if args.policies is not None:
        changes["policies"] = tuple(p.strip() for p in args.policies.split(",") if p.strip())
        if not changes["policies"]:
            raise ConfigError(f"--policies {args.policies!r} names no policy; leave it out for the "
                              "default set")
    settings = dataclasses.replace(settings, seed=args.seed, **changes)
    check_maps(settings)
    check_output_dir(args.out, need=len(LEARNED) * DEEP_RUN_BYTES)
    summary = reproduce_explorer(settings, args.out, show_progress=not args.no_progress)
    from oi.experiments.studies.explorer import format_table

    print(format_table(summary))
    print(f"wrote explorer.json, explorer.md and coverage.png to {args.out}", file=sys.stderr)
    if args.stages:
        from oi.experiments.studies.imitation import SIZES as STAGE_SIZES
        from oi.experiments.studies.imitation import format_tables, reproduce_imitation

        stages_out = os.path.join(args.out, "stages")
        experiment = dataclasses.replace(STAGE_SIZES[args.size], maps_dir=settings.maps_dir)
        stages = reproduce_imitation(experiment, stages_out, show_progress=not args.no_progress,
                                     log=lambda line: print(line, file=sys.stderr, flush=True))
        print("stages (oi reproduce imitation):\n")
        print(format_tables(stages))
        print(f"wrote imitation_stages.json and imitation_stages.md to {stages_out}", file=sys.stderr)
    return 0


def _observations_parser(groups: dict[str, argparse._SubParsersAction]) -> None:
    from oi.experiments.studies.observations import OBSERVATIONS, SIZES

    p = groups["reproduce"].add_parser(
        "observations",
        help="which observation channels help a learned explorer (paper, +trail, +global)",
        description="Train deep Option-Interruption over the paper's move options in Fig. 6's "
        "setting once per observation and seed, then deploy each trained policy sampled and "
        "greedily (loop-free) from the same starts, beside the gain/distance frontier explorer; "
        "write observations.json and observations.md. Started again on the same --out, it "
        "continues where it stopped. Sizes: small (about a minute), default (4 observations x "
        "2 seeds x 50 episodes per environment, 10 starts per seed: about 20 minutes on 2 cores).",
    )
    p.add_argument("--size", choices=sorted(SIZES), default="default", help="(default)")
    p.add_argument("--observations", default=None,
                   help=f"comma-separated observation settings ({','.join(OBSERVATIONS)})")
    p.add_argument("--seeds", type=positive_int, default=None, help="training seeds each (the size's)")
    p.add_argument("--episodes", type=positive_int, default=None,
                   help="episodes per environment (the size's)")
    p.add_argument("--eval-starts", type=positive_int, default=None, help="starts per seed (the size's)")
    p.add_argument("--seed", type=seed_int, default=0, help="first training seed (0)")
    p.add_argument("--out", default="results/observations", help="output folder (results/observations)")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    add_backend_arguments(p)
    p.set_defaults(func=_observations)


def _observations(args: argparse.Namespace) -> int:
    os.environ.setdefault("GOMP_SPINCOUNT", "10000")
    from oi.experiments.studies.observations import SIZES, format_table, reproduce_observations

    changes: dict[str, object] = {k: getattr(args, k) for k in ("seeds", "episodes", "eval_starts")
                                  if getattr(args, k) is not None}
    if args.observations is not None:
        changes["observations"] = tuple(o.strip() for o in args.observations.split(",") if o.strip())
    settings = dataclasses.replace(SIZES[args.size], seed=args.seed, **changes)  # type: ignore[arg-type]
    _check_observations(settings.observations)
    check_output_dir(args.out, need=len(settings.observations) * settings.seeds * DEEP_RUN_BYTES)
    document = reproduce_observations(settings, args.out, show_progress=not args.no_progress)
    print(format_table(document))
    print(f"wrote observations.json and observations.md to {args.out}", file=sys.stderr)
    return 0


def _check_observations(observations: tuple[str, ...]) -> None:
    """Refuse an observation setting the environment does not know, before any training."""
    from oi.envs.exploration.observation import parse_observation

    for name in observations:
        parse_observation(name)


def register(groups: dict[str, argparse._SubParsersAction]) -> None:
    """Add this concern's commands to the shared verbs."""
    _parser(groups)
    _observations_parser(groups)
