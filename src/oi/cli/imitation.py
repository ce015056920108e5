"""``oi train explorer-imitation`` (imitation of the teacher, then optionally Eq. 6/7 fine-tuning)
and ``oi reproduce imitation`` (every stage evaluated as deployed). Torch is imported inside the
commands only; the defaults written in the help texts are the config's (a test checks them)."""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from typing import Any

from oi.cli.backend import add_backend_arguments
from oi.cli.common import check_output_dir, non_negative_int, positive_int

#: Flags of the imitation run: flag -> (ImitationConfig field, type, help with its default).
_IMITATION_FLAGS: dict[str, tuple[str, Any, str]] = {
    "--houses": ("houses", positive_int,
                 "labelled episodes, each on a new generated house, per iteration (16)"),
    "--teacher-houses": ("teacher_houses", non_negative_int,
                         "labelled episodes of the teacher's own (iteration 0; 0: --houses) (0)"),
    "--dagger-iterations": ("dagger_iterations", non_negative_int,
                            "iterations on the learner's own states after the teacher's (2)"),
    "--k": ("k", positive_int, "target options targets-K and the teacher's candidates (4)"),
    "--ranking": ("ranking", str,
                  "clusters: options targets-K ranked by the cluster rule, the teacher continuing with it; "
                  "nodes: targets-nodes-K and frontier-gain-nodes, the strongest classic (clusters)"),
    "--observation": ("observation", str, "what the network sees (paper+global+trail)"),
    "--mid-route-rate": ("mid_route_rate", float,
                         "share of the states along routes that are labelled (0.25)"),
    "--slack": ("slack", float, "steps a teacher's simulation may run past the best so far (10)"),
    "--teacher-share": ("teacher_share", float,
                        "DAgger's beta: probability the teacher's answer is followed at a labelled state "
                        "of the learner's episodes (0)"),
    "--epochs": ("epochs", positive_int, "passes over the data per iteration (30)"),
    "--batch-size": ("batch_size", positive_int, "states per update (64)"),
    "--lr": ("learning_rate", float, "Adam step size of the imitation (0.001)"),
    "--weight-decay": ("weight_decay", float, "Adam's L2 penalty of the imitation (0)"),
    "--reward": ("reward", str, "eq8 (the paper's) or steps (minus the steps to 95% coverage) (eq8)"),
    "--gamma": ("gamma", float, "discount of the critic's target and the fine-tuning (0.99)"),
    "--seed": ("seed", non_negative_int, "master seed (0)"),
}
#: Flags of the imitation loss: flag -> (ImitationLoss field, type, help with its default).
_LOSS_FLAGS: dict[str, tuple[str, Any, str]] = {
    "--target": ("target", str,
                 "hard: the teacher's choice; soft: softmax(-(cost - min) / temperature); value: the "
                 "logits regressed on -min(cost - min, cost cap) / temperature (hard)"),
    "--temperature": ("temperature", float, "of the soft and value targets, steps (2)"),
    "--cost-cap": ("cost_cap", float, "steps past the best start where the value target is capped (10)"),
    "--tie-margin": ("tie_margin", float,
                     "steps a start must save over a better-ranked one to be taught (2)"),
    "--switch-margin": ("switch_margin", float, "steps a start must save over continuing to interrupt (2)"),
    "--termination-coef": ("termination_coef", float, "weight of the interruption loss (1)"),
    "--value-coef": ("value_coef", float, "weight of the critic's loss (0)"),
    "--departure-weight": ("departure_weight", float,
                           "weight of the states where the teacher departs from the first option (1)"),
    "--switch-weight": ("switch_weight", float, "weight of the states where the teacher interrupts (1)"),
}


def _add_imitation_arguments(p: argparse.ArgumentParser) -> None:
    for flag, (_, kind, text) in {**_IMITATION_FLAGS, **_LOSS_FLAGS}.items():
        extra: dict[str, Any] = {}
        if flag == "--reward":
            extra["choices"] = ("eq8", "steps")
        if flag == "--target":
            extra["choices"] = ("hard", "soft", "value")
        if flag == "--ranking":
            extra["choices"] = ("clusters", "nodes")
        p.add_argument(flag, type=kind, default=None, help=text, **extra)
    p.add_argument("--sampled-rollouts", action="store_true",
                   help="the learner samples its policy in its DAgger episodes (default: greedy, "
                   "as deployed)")


def _imitation_config(args: argparse.Namespace, base: Any = None) -> Any:
    from oi.runners.imitation import ImitationConfig

    base = ImitationConfig() if base is None else base
    loss = {field: getattr(args, flag[2:].replace("-", "_")) for flag, (field, _, _) in _LOSS_FLAGS.items()}
    loss = {k: v for k, v in loss.items() if v is not None}
    changes = {field: getattr(args, flag[2:].replace("-", "_"))
               for flag, (field, _, _) in _IMITATION_FLAGS.items()}
    changes = {k: v for k, v in changes.items() if v is not None}
    if args.sampled_rollouts:
        changes["greedy_rollouts"] = False
    if loss:
        changes["loss"] = dataclasses.replace(base.loss, **loss)
    return dataclasses.replace(base, **changes)


def _add_fine_tune_reward(p: argparse.ArgumentParser) -> None:
    p.add_argument("--fine-tune-reward", choices=("eq8", "steps"), default=None,
                   help="the fine-tuning's reward (the imitation's: --reward)")
    p.add_argument("--fine-tune-gamma", type=float, default=None,
                   help="the fine-tuning's discount (the imitation's: --gamma)")


def _fine_tune_changes(args: argparse.Namespace, fields: dict[str, Any]) -> dict[str, Any]:
    """The experiment's fine-tuning settings the flags change."""
    changes: dict[str, Any] = {}
    if args.fine_tune_reward is not None:
        changes["fine_tune_reward"] = args.fine_tune_reward
    if args.fine_tune_gamma is not None:
        changes["fine_tune_fields"] = {**fields, "gamma": args.fine_tune_gamma}
    return changes


def _train_parser(groups: dict[str, argparse._SubParsersAction]) -> None:
    p = groups["train"].add_parser(
        "explorer-imitation",
        help="a learned explorer that imitates the teacher (DAgger), then optionally learns from reward",
        description="Label the teacher's own episodes on new generated training houses (the cost of "
        "starting each of the K best targets, then the best classic rule, found by simulation), train "
        "Option-Interruption with scored heads over targets-K to imitate its choices and interruptions, "
        "then roll out the learner on fresh houses, label its own states, aggregate and train again "
        "(--dagger-iterations). With --fine-tune-frames, Option-Interruption A2C (Eq. 6 and 7) goes on "
        "from the imitation weights. OUT is a run folder (oi eval, oi explore --policy oi --run, "
        "oi train exploration --init take it); started again with the same settings it goes on from "
        "its files.",
    )
    p.add_argument("--out", required=True, help="the run folder")
    _add_imitation_arguments(p)
    p.add_argument("--fine-tune-frames", type=non_negative_int, default=0,
                   help="then Eq. 6/7 fine-tuning for this many frames into OUT/runs (0: none)")
    p.add_argument("--fine-tune-workers", type=positive_int, default=16, help="A2C environments (16)")
    _add_fine_tune_reward(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.set_defaults(func=_train)


def _train(args: argparse.Namespace) -> int:
    os.environ.setdefault("GOMP_SPINCOUNT", "10000")
    from oi.experiments.studies.imitation import ImitationExperiment, fine_tune
    from oi.runners.imitation import train_imitation

    config = _imitation_config(args)
    check_output_dir(args.out)
    record = train_imitation(config, args.out, show_progress=not args.no_progress,
                             log=lambda line: print(line, flush=True))
    last = record["iterations"][-1]
    print(f"imitation run {args.out}: {len(record['iterations'])} iterations, "
          f"{last['dataset_states']} labelled states; last fit: agreement {last['fit']['agreement']:.2f}, "
          f"regret {last['fit']['regret_steps']:.2f} steps per decision")
    if args.fine_tune_frames:
        experiment = ImitationExperiment(config, fine_tune_frames=args.fine_tune_frames,
                                         fine_tune_workers=args.fine_tune_workers)
        experiment = dataclasses.replace(experiment, **_fine_tune_changes(args, experiment.fine_tune_fields))
        folder = fine_tune(args.out, experiment, os.path.join(args.out, "runs"),
                           show_progress=not args.no_progress)
        print(f"fine-tuned run {folder}")
    return 0


def _reproduce_parser(groups: dict[str, argparse._SubParsersAction]) -> None:
    p = groups["reproduce"].add_parser(
        "imitation",
        help="the learned explorer's stages (imitation, DAgger, + Eq. 6/7, with and without "
        "interruption) against the best classic explorer and the teacher",
        description="Train the imitation run, the Eq. 6/7 fine-tuning from it (with and without "
        "interruption), then evaluate every stage greedily and sampled on the evaluation houses "
        "(seeds disjoint from training) or --maps DIR, beside frontier-gain and the teacher; write "
        "imitation_stages.json and imitation_stages.md. Started again on the same --out, it goes on "
        "where it stopped. Sizes: small (minutes), default.",
    )
    p.add_argument("--size", choices=("small", "default"), default="default", help="(default)")
    _add_imitation_arguments(p)
    p.add_argument("--fine-tune-frames", type=non_negative_int, default=None, help="(the size's)")
    _add_fine_tune_reward(p)
    p.add_argument("--pure-frames", type=non_negative_int, default=None,
                   help="also Eq. 6/7 alone over the same options for this many frames (the size's: 0)")
    p.add_argument("--eval-maps", type=positive_int, default=None, help="(the size's)")
    p.add_argument("--eval-starts", type=positive_int, default=None, help="(the size's)")
    p.add_argument("--teacher-maps", type=non_negative_int, default=None, help="(the size's)")
    p.add_argument("--maps", dest="maps_dir", default=None, help="evaluate on this folder of map files")
    p.add_argument("--large-maps", type=non_negative_int, default=None,
                   help="also evaluate on this many large houses, the teacher left out (the size's)")
    p.add_argument("--out", default="results/imitation", help="output folder (results/imitation)")
    p.add_argument("--results", default=None, metavar="FILE",
                   help="also write the results JSON here (e.g. docs/results/imitation.json)")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    add_backend_arguments(p)  # where the Eq. 6/7 runs train; labelling and evaluation run here
    p.set_defaults(func=_reproduce)


def _reproduce(args: argparse.Namespace) -> int:
    os.environ.setdefault("GOMP_SPINCOUNT", "10000")
    from oi.experiments.studies.imitation import SIZES, format_tables, reproduce_imitation

    experiment = SIZES[args.size]
    changes: dict[str, Any] = {k: getattr(args, k) for k in ("fine_tune_frames", "pure_frames", "eval_maps",
                                                             "eval_starts", "teacher_maps", "maps_dir",
                                                             "large_maps")
                               if getattr(args, k) is not None}
    changes.update(_fine_tune_changes(args, experiment.fine_tune_fields))
    experiment = dataclasses.replace(experiment, imitation=_imitation_config(args, experiment.imitation),
                                     **changes)
    check_output_dir(args.out)
    if args.results is not None:
        check_output_dir(os.path.dirname(os.path.abspath(args.results)), "--results")
    summary = reproduce_imitation(experiment, args.out, show_progress=not args.no_progress,
                                  log=lambda line: print(line, flush=True), results=args.results)
    print(format_tables(summary))
    also = f" and {args.results}" if args.results else ""
    print(f"wrote imitation_stages.json and imitation_stages.md to {args.out}{also}", file=sys.stderr)
    return 0


def register(groups: dict[str, argparse._SubParsersAction]) -> None:
    """Add this concern's commands to the shared verbs."""
    _train_parser(groups)
    _reproduce_parser(groups)
