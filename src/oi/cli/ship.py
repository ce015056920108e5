"""``oi ship RUN_DIR``: make the pretrained explorer shipped inside the package from a run folder
(:func:`oi.models.ship`), evaluated first on the evaluation houses against the strongest classic
rule (:func:`oi.models.evaluate_against_classic`), its figures recorded in ``provenance.json``."""

from __future__ import annotations

import argparse
import sys

from oi.cli.common import non_negative_int, positive_int

#: The classic rule the figures are paired with (``oi.models.figures.REFERENCE``; written out
#: here because building the parser must not import numpy).
REFERENCE = "frontier-gain-nodes"


def register(groups: dict[str, argparse._SubParsersAction]) -> None:
    """Add ``oi ship``."""
    p = groups["top"].add_parser(
        "ship",
        help="make the shipped explorer (oi explore --policy learned) from a trained run folder",
        description="Evaluate a trained exploration run as it deploys (deployment.json) on the "
        f"evaluation houses against {REFERENCE} from the same starts, then copy its weights "
        "(a plain state dict, loaded weights-only), config and deployment into the package's "
        "oi/models/explorer/ with provenance.json (the commands, seed, git commit, date, training "
        "size and the figures). Written atomically: an interrupted ship leaves the last good "
        "model. A run naming user code (options or environment module) or map files is refused.",
    )
    p.add_argument("run_dir", metavar="RUN_DIR", help="run folder of `oi train exploration`")
    p.add_argument("--made-by", default=None, metavar="COMMAND",
                   help="the command that trained the run, recorded in provenance.json")
    p.add_argument("--houses", type=non_negative_int, default=20,
                   help="evaluation houses for the figures (20; 0: ship without figures)")
    p.add_argument("--starts", type=positive_int, default=5, help="starts per house (5)")
    p.add_argument("--note", default=None, help="a sentence for provenance.json")
    p.add_argument("--training", default=None, metavar="JSON",
                   help="a JSON object of more training size than the checkpoint's frames and updates "
                   "(e.g. an imitation run's labels and epochs), recorded in provenance.json")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="write the model here instead of the package's oi/models/explorer/")
    p.set_defaults(func=_ship)


def _ship(args: argparse.Namespace) -> int:
    import dataclasses
    import os

    os.environ.setdefault("GOMP_SPINCOUNT", "10000")  # before torch is imported (oi.cli.deep)

    from oi.envs.exploration.maps import EVAL_SET_SIZE
    from oi.errors import ConfigError
    from oi.experiments.budget import check_exploration_steps
    from oi.experiments.evaluate import load_policy
    from oi.experiments.run_deployment import run_deployment
    from oi.models import EXPLORER_DIR, check_shippable, evaluate_against_classic, ship
    from oi.models.figures import describe

    if args.houses > EVAL_SET_SIZE:
        raise ConfigError(f"--houses {args.houses:,}: the evaluation set has {EVAL_SET_SIZE:,} houses")
    check_exploration_steps(2 * args.houses * args.starts * 10_000,
                            f"--houses {args.houses:,} x --starts {args.starts:,} x 2 explorers",
                            "lower --houses or --starts")
    training = None
    if args.training is not None:
        import json

        try:
            training = json.loads(args.training)
        except json.JSONDecodeError as err:
            raise ConfigError(f"--training {args.training[:40]!r} is not JSON: {err}") from None
        if not isinstance(training, dict):
            raise ConfigError("--training must be a JSON object, e.g. '{\"labels\": 4076}'")
    check_shippable(args.run_dir)  # refused in one line before any work
    figures = None
    if args.houses:
        doc, _ = run_deployment(args.run_dir)
        model, agent, run = load_policy(args.run_dir)
        if doc["policy"] == "greedy" and doc.get("greedy_termination"):
            agent = dataclasses.replace(agent, greedy_termination=doc["greedy_termination"])
        figures = evaluate_against_classic(
            model, agent, run, greedy=doc["policy"] == "greedy", houses=args.houses,
            starts=args.starts, reference=REFERENCE,
            progress=lambda line: print(line, file=sys.stderr, flush=True))
        print(describe(figures))
    made = ship(args.run_dir, dest=args.out, made_by=args.made_by, evaluation=figures, note=args.note,
                training=training)
    where = args.out or str(EXPLORER_DIR)
    print(f"shipped {args.run_dir} to {where}: {made['training']['frames']:,} training frames, "
          f"{made['parameters']:,} parameters, deploys {made['deployment']}, commit "
          f"{(made['git_commit'] or 'unknown')[:7]}{' (uncommitted changes)' if made['git_dirty'] else ''}")
    return 0
