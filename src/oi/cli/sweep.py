"""``oi sweep file SWEEP_FILE``: a sweep of tabular or deep settings described in a YAML or TOML
file (:mod:`oi.experiments.sweep_file`), run locally or as Ray Tune trials."""

from __future__ import annotations

import argparse
import os
import sys

from oi.cli.backend import add_backend_arguments, resumed_note
from oi.cli.common import DEEP_RUN_BYTES, MIN_FREE_BYTES, check_output_dir, positive_int
from oi.cli.trust import add_trust_argument


def _sweep_file(args: argparse.Namespace) -> int:
    from oi.experiments.sweep import check_sweep, format_sweep, run_sweep
    from oi.experiments.sweep_file import read_sweep_file
    from oi.runners.ray_cluster import current_backend
    from oi.utils.atomic import write_json, write_text

    spec = read_sweep_file(args.sweep_file, trust_code=args.trust_code)
    check_sweep(spec)  # budgets and settings, before the header line and any output
    runs = len(spec.points()) * spec.seeds if spec.experiment == "exploration" else 0
    check_output_dir(args.out, need=MIN_FREE_BYTES + runs * DEEP_RUN_BYTES)
    tune_dir = args.tune_dir if args.tune_dir is not None else os.path.join(args.out, "tune")
    if current_backend().is_ray:
        check_output_dir(tune_dir, "--tune-dir")
    n_points = len(spec.points())
    print(f"sweep {spec.name}: {spec.experiment}, {spec.learner}, {n_points} grid point(s) x "
          f"{spec.seeds} seed(s)", file=sys.stderr)
    rows = run_sweep(spec, out=os.path.join(args.out, "runs"), tune_dir=tune_dir,
                     jobs=args.jobs or 1, on_resume=resumed_note)
    text = format_sweep(rows, args.top)
    print(text)
    write_json(os.path.join(args.out, "sweep.json"),
               {"spec": spec.to_dict(), "fingerprint": spec.fingerprint(), "best": rows[0], "rows": rows})
    write_text(os.path.join(args.out, "sweep.txt"), format_sweep(rows, len(rows)) + "\n")
    print(f"wrote sweep.json and sweep.txt to {args.out}")
    return 0


def register(groups: dict[str, argparse._SubParsersAction]) -> None:
    """Add ``oi sweep file``."""
    text = ("a sweep described in a YAML or TOML file (experiment fourrooms or exploration, fixed "
            "settings, a grid, seeds per point): mean and 95% CI per grid point, and the best "
            "point; on --backend ray one Ray Tune trial per grid point")
    p = groups["sweep"].add_parser("file", help=text, description=text)
    p.add_argument("sweep_file", metavar="SWEEP_FILE", help="a .yaml, .yml or .toml sweep file "
                   "(example: docs/sweeps/fig6_lr_entropy.yaml)")
    p.add_argument("--out", default=os.path.join("results", "sweep"),
                   help="folder of sweep.json, sweep.txt and the deep runs (results/sweep)")
    p.add_argument("--tune-dir", default=None,
                   help="--backend ray: Tune's experiments; the same sweep started again resumes "
                        "there (OUT/tune)")
    p.add_argument("--jobs", type=positive_int, default=None,
                   help="--backend local, fourrooms: worker processes per grid point (1)")
    p.add_argument("--top", type=positive_int, default=20, help="rows to print (20)")
    add_backend_arguments(p)
    add_trust_argument(p, "sweep file")
    p.set_defaults(func=_sweep_file)
