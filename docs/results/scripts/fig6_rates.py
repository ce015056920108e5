"""Summarise the Fig. 6 async-rate sweeps (docs/sweeps/fig6_rates_{oi,ac}.yaml) from their run
folders into docs/results/fig6_rates.json: per agent and learning rate, the mean episode length
over each worker's first ``episodes_per_worker`` episodes (the score ``oi sweep file`` gives) and
the curve over workers.

    python docs/results/scripts/fig6_rates.py RUNS_DIR [RUNS_DIR ...] --out docs/results/fig6_rates.json

A point whose run was stopped early (a rate at which AC collapsed) is kept with the episodes it
has and marked ``complete: false``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from oi.runners.metrics import read_episodes
from oi.utils.atomic import write_json


def summarise(folder: Path) -> dict:
    config = json.loads((folder / "config.json").read_text())
    run = config["run"]
    workers, limit = int(run["workers"]), int(run["episodes_per_worker"])
    lengths = np.full((workers, limit), np.nan)
    for row in read_episodes(folder / "episodes.csv"):
        w, k = int(row["worker"]), int(row["episode"]) - 1
        if k < limit:
            lengths[w, k] = row["length"]
    done = ~np.isnan(lengths)
    curve = [float(np.mean(col[~np.isnan(col)])) if (~np.isnan(col)).any() else None for col in lengths.T]
    return {
        "agent": config["agent"]["agent"],
        "learning_rate": config["agent"]["learning_rate"],
        "learning_rate_per_worker": config["optimizer"]["learning_rate"],
        "seed": run["seed"],
        "mean_length": float(np.nanmean(lengths)),
        "episodes": int(done.sum()),
        "complete": bool(done.all()),
        "curve": curve,
        "folder": folder.name,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="folders holding run folders")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    rows = [summarise(config.parent) for runs in args.runs for config in sorted(runs.glob("*/config.json"))]
    rows.sort(key=lambda r: (r["agent"], r["learning_rate"]))
    best = {}
    for row in rows:
        if row["complete"] and (row["agent"] not in best or row["mean_length"] < best[row["agent"]]["mean_length"]):
            best[row["agent"]] = row
    write_json(args.out, {"points": rows, "best": {a: r["learning_rate"] for a, r in best.items()}})
    for row in rows:
        print(f"{row['agent']:>3} lr {row['learning_rate']:.2e} ({row['learning_rate_per_worker']:.2e} per worker): "
              f"mean length {row['mean_length']:.1f} over {row['episodes']} episodes"
              + ("" if row["complete"] else " (stopped early)"))


if __name__ == "__main__":
    main()
