"""How much of the methods' teacher's gain needs the unseen doors? (issue 13)

The teacher over the methods (``teacher-methods``) simulates each method's target, then the
reference, on the TRUE house. This script deploys the same one-step rule on the Bayes average
over houses that agree with everything the robot has seen and keep every true wall, but whose
unseen doors are drawn again as the generator draws them (oi.explorers.posterior): a chooser
that knows the walls of the house but not where its unseen doors are.

Usage: methods_posterior.py OUT.json HOUSES STARTS SAMPLES [LEVEL] [SEED] [features]
(STARTS: N, or FIRST:LAST; with a 7th argument each episode's decision features go to OUT_features.npz)
       methods_posterior.py merge OUT.json IN.json [IN.json ...]   (runs of the same settings, one file)
LEVEL: doors (default: the true walls kept, the unseen doors drawn) or rooms (the outline kept,
rooms and doors drawn consistent with the known map: reads no hidden map but the outline).
HOUSES: the first HOUSES evaluation houses, or largeN for the first N large houses.
Writes per (house, start): the reference's path, the chooser's path, success, collisions,
seconds, the methods picked, and per decision the simulated costs on the true house and on each
drawn house; and the paired reduction with a bootstrap 95% CI (oi.experiments.studies.explorers).
"""
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.generator import LARGE_HOUSES, house_parts_for_seed
from oi.envs.exploration.maps import evaluation_seeds
from oi.experiments.studies.explorers import paired_reduction, write_large_houses
from oi.explorers.episode import run_episode
from oi.explorers.methods import METHODS
from oi.explorers.posterior import PosteriorExplorer
from oi.explorers.registry import make_explorer
from oi.utils.atomic import write_json


def parts_of(env):
    name = Path(str(env.map_name)).stem
    kind, seed = name.rsplit("-", 1)
    return house_parts_for_seed(int(seed), LARGE_HOUSES if kind == "large" else None)


def decision_stats(rows: list[dict], clip: float = 30.0) -> dict:
    """How well the drawn houses determine the teacher's cost differences, over every decision
    and every method with a target other than the reference's: the correlation of the mean
    drawn difference with the true one, and the share of the true differences' variance left
    within the draws (clipped to +-clip steps, as scripts/methods_optimistic.py)."""
    true_d, mean_d, within = [], [], []
    for row in rows:
        for d in row["decisions"]:
            t = np.array(d["true"], dtype=float)
            s = np.array(d["samples"], dtype=float)
            for m in range(1, len(t)):
                if np.isnan(t[m]):
                    continue
                dt = np.clip(t[m] - t[0], -clip, clip)
                ds = np.clip(s[:, m] - s[:, 0], -clip, clip)
                true_d.append(dt)
                mean_d.append(ds.mean())
                within.append(ds.var(ddof=1) if len(ds) > 1 else 0.0)
    true_d, mean_d = np.array(true_d), np.array(mean_d)
    return {"pairs": len(true_d), "corr_mean_vs_true": float(np.corrcoef(true_d, mean_d)[0, 1]),
            "true_variance": float(true_d.var()), "within_draw_variance": float(np.mean(within)),
            "share_left_within_draws": float(np.mean(within) / true_d.var())}


def summarise(rows: list[dict], samples: int, level: str, seed: int) -> dict:
    """The paired reduction, success, collisions, time and decision statistics of ``rows``."""
    ok = [x for x in rows if x["success"]]
    summary = {"samples": samples, "level": level, "seed": seed, "episodes": len(rows),
               "success": len(ok) / len(rows), "collisions": sum(x["collisions"] for x in rows),
               "seconds_per_episode": float(np.mean([x["seconds"] for x in rows])),
               "reduction": paired_reduction(np.array([x["reference"] for x in ok]),
                                             np.array([x["path"] for x in ok]), np.random.default_rng(0))}
    if len(rows) > 1:
        summary["decisions"] = decision_stats(rows)
    return summary


def merge(out_path: str, paths: list[str]) -> None:
    """One results file from several runs of the same settings (e.g. different starts)."""
    docs = [json.load(open(p)) for p in paths]
    settings = {(d["summary"]["samples"], d["summary"]["level"], d["summary"]["seed"]) for d in docs}
    if len(settings) != 1:
        raise SystemExit(f"the runs differ in (samples, level, seed): {sorted(settings)}")
    rows = sorted((r for d in docs for r in d["rows"]), key=lambda r: (r["start"], r["house"]))
    write_json(out_path, {"summary": summarise(rows, *settings.pop()), "rows": rows})
    print(json.load(open(out_path))["summary"])


def main() -> None:
    if sys.argv[1] == "merge":
        return merge(sys.argv[2], sys.argv[3:])
    out_path, houses, samples = sys.argv[1], sys.argv[2], int(sys.argv[4])
    first, _, last = sys.argv[3].partition(":")  # STARTS, or FIRST:LAST (those starts, LAST excluded)
    starts = range(int(first), int(last)) if last else range(int(first))
    level = sys.argv[5] if len(sys.argv) > 5 else "doors"
    seed = int(sys.argv[6]) if len(sys.argv) > 6 else 0
    tmp = tempfile.TemporaryDirectory()
    if houses.startswith("large"):
        maps = [str(path) for path in write_large_houses(tmp.name, int(houses[5:]))]
    else:
        maps = [f"house-{h}" for h in evaluation_seeds(int(houses))]
    rows: list[dict] = []
    features_path = out_path.replace(".json", "_features.npz") if len(sys.argv) > 7 else ""
    features: list[np.ndarray] = []
    for h in maps:
        env = ExplorationEnv(map_name=h, max_steps=10000)
        for start in starts:
            ref = run_episode(env, make_explorer("frontier-gain-nodes", env), seed=start)
            record: list[dict] = []
            t = time.perf_counter()
            large = Path(h).stem.startswith("large")
            explorer = PosteriorExplorer(env, parts_of, samples, seed=seed + 1000 * start, record=record,
                                         level=level, distribution=LARGE_HOUSES if large else None)
            res = run_episode(env, explorer, seed=start)
            seconds = time.perf_counter() - t
            picks = np.bincount([k for _, k, _ in explorer.log], minlength=len(METHODS)).tolist()
            if features_path:  # each decision's METHOD_FEATURES, for an offline model of the chooser
                features.append(np.array([f for f, _, _ in explorer.log]))
            rows.append({"house": Path(h).stem, "start": start, "reference": ref.path_length,
                         "path": res.path_length, "success": bool(res.success),
                         "collisions": int(res.collisions), "seconds": seconds, "picks": picks,
                         "decisions": record})
            print(h, start, round(ref.path_length, 1), round(res.path_length, 1), res.success,
                  res.collisions, round(seconds, 1), flush=True)
            summary = summarise(rows, samples, level, seed)
            write_json(out_path, {"summary": summary, "rows": rows})
            if features_path:
                np.savez_compressed(features_path, *features)
    print(summary)


if __name__ == "__main__":
    main()
