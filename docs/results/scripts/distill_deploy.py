"""Deploy a distilled posterior net (oi.explorers.distilled, a file of distill_train.py) as the chooser of
MethodsExplorer on the first HOUSES evaluation houses x STARTS, paired with frontier-gain-nodes on the
same episodes (shorter is positive, bootstrap 95% CI), with success, collisions and the median wall
time per episode of both (same process, one after the other). MARGIN: the net's own (from its
config) unless given.
Usage: distill_deploy.py NET.pt OUT.json HOUSES STARTS [MARGIN]   (STARTS: N, or FIRST:LAST)"""
import json
import sys
import time

import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.maps import evaluation_seeds
from oi.experiments.studies.explorers import paired_reduction
from oi.explorers.distilled import DistilledExplorer
from oi.explorers.episode import run_episode
from oi.explorers.methods import METHODS
from oi.explorers.registry import make_explorer
from oi.utils.atomic import write_json


def summarise(rows, net, margin):
    """The paired summary of deployed episodes ``rows`` (shorter than the reference is positive)."""
    ok = [r for r in rows if r["success"]]
    b, o = np.array([r["reference"] for r in ok]), np.array([r["path"] for r in ok])
    picks = np.sum([r["picks"] for r in rows], axis=0)
    return {"net": net, "margin": margin, "episodes": len(rows), "success": len(ok) / len(rows),
            "collisions": sum(r["collisions"] for r in rows),
            "seconds_per_episode": float(np.median([r["seconds"] for r in rows])),
            "reference_seconds_per_episode": float(np.median([r["reference_seconds"] for r in rows])),
            "departs": float(1 - picks[0] / picks.sum()), "picks": dict(zip(METHODS, picks.tolist(), strict=True)),
            "reduction": paired_reduction(b, o, np.random.default_rng(0))}


def main():
    net_path, out_path, houses = sys.argv[1], sys.argv[2], int(sys.argv[3])
    starts = range(*map(int, sys.argv[4].split(":"))) if ":" in sys.argv[4] else range(int(sys.argv[4]))
    margin = float(sys.argv[5]) if len(sys.argv) > 5 else None

    rows = []
    for h in evaluation_seeds(houses):
        env = ExplorationEnv(map_name=f"house-{h}", max_steps=10000)
        for start in starts:
            t = time.perf_counter()
            ref = run_episode(env, make_explorer("frontier-gain-nodes", env), seed=start)
            t_ref = time.perf_counter() - t
            explorer = DistilledExplorer(env, net_path, margin)
            t = time.perf_counter()
            res = run_episode(env, explorer, seed=start)
            t_res = time.perf_counter() - t
            picks = np.bincount([k for _, k, _ in explorer.log], minlength=len(METHODS)).tolist()
            rows.append({"house": h, "start": start, "reference": ref.path_length, "path": res.path_length,
                         "success": res.success, "collisions": res.collisions, "reference_success": ref.success,
                         "seconds": t_res, "reference_seconds": t_ref, "picks": picks})
            print(h, start, ref.path_length, res.path_length, res.success, res.collisions,
                  f"{t_res:.2f}s/{t_ref:.2f}s", picks, flush=True)
    summary = summarise(rows, net_path, explorer.margin)
    write_json(out_path, {"summary": summary, "rows": rows})
    print(json.dumps(summary), flush=True)


if __name__ == "__main__":
    main()
