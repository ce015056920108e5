"""Deploy linear choosers over the methods (oi.explorers.linear_methods weights files, as made by
methods_ars.py) greedily through MethodsExplorer, paired with frontier-gain-nodes on the same
episodes: on the first HOUSES evaluation houses x STARTS starts (reset seeds 0 .. STARTS - 1) and on
the first LARGE large houses (oi bench explorers' --large-houses, one start, seed 0). Per set and
chooser: paired_reduction (shorter is positive, bootstrap 95% CI, seed 0), success, collisions,
median seconds per episode against the reference's, the share of decisions that head for another
target than the reference's, and the picks per method.
Usage: methods_ars_deploy.py OUT.json HOUSES STARTS LARGE NAME=WEIGHTS.npz [NAME=WEIGHTS.npz ...]"""
import json
import os
import sys
import tempfile
import time

import numpy as np
import torch

from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.maps import evaluation_seeds
from oi.experiments.studies.explorers import paired_reduction, write_large_houses
from oi.explorers.episode import run_episode
from oi.explorers.linear_methods import linear_chooser, load_weights
from oi.explorers.methods import METHOD_FEATURES, METHODS, MethodsExplorer
from oi.explorers.registry import make_explorer

torch.set_num_threads(1)
out_path, houses, starts, large = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
choosers = {}
for arg in sys.argv[5:]:
    name, path = arg.split("=", 1)
    choosers[name] = (path, linear_chooser(*load_weights(path)))
IS_REF = METHOD_FEATURES.index("is_reference")


def run_set(label, maps, n_starts):
    rows = []
    for plan in maps:
        env = ExplorationEnv(map_name=plan, max_steps=10000)
        for start in range(n_starts):
            t = time.perf_counter()
            ref = run_episode(env, make_explorer("frontier-gain-nodes", env), seed=start)
            row = {"map": os.path.basename(plan), "start": start, "reference": ref.path_length,
                   "reference_success": ref.success, "reference_collisions": ref.collisions,
                   "reference_seconds": time.perf_counter() - t}
            for name, (_, chooser) in choosers.items():
                t = time.perf_counter()
                explorer = MethodsExplorer(env, chooser)
                res = run_episode(env, explorer, seed=start)
                row[name] = {"path": res.path_length, "success": res.success, "collisions": res.collisions,
                             "seconds": time.perf_counter() - t, "decisions": len(explorer.log),
                             "departs": sum(1 for f, k, _ in explorer.log if f[k, IS_REF] < 0.5),
                             "picks": np.bincount([k for _, k, _ in explorer.log],
                                                  minlength=len(METHODS)).tolist()}
            rows.append(row)
            print(label, row["map"], start, ref.path_length,
                  {n: (row[n]["path"], row[n]["success"], row[n]["collisions"]) for n in choosers},
                  flush=True)
    b = np.array([r["reference"] for r in rows])
    summary = {"episodes": len(rows), "reference_mean_m": float(b.mean()),
               "reference_success": sum(r["reference_success"] for r in rows),
               "reference_collisions": sum(r["reference_collisions"] for r in rows),
               "reference_seconds_per_episode": float(np.median([r["reference_seconds"] for r in rows]))}
    for name in choosers:
        o = np.array([r[name]["path"] for r in rows])
        summary[name] = {"shorter_than_reference": paired_reduction(b, o, np.random.default_rng(0)),
                         "in_total": float(1 - o.sum() / b.sum()), "mean_m": float(o.mean()),
                         "shorter_episodes": int((o < b).sum()), "longer_episodes": int((o > b).sum()),
                         "success": sum(r[name]["success"] for r in rows),
                         "collisions": sum(r[name]["collisions"] for r in rows),
                         "seconds_per_episode": float(np.median([r[name]["seconds"] for r in rows])),
                         "depart_share": sum(r[name]["departs"] for r in rows)
                         / max(sum(r[name]["decisions"] for r in rows), 1),
                         "picks": np.sum([r[name]["picks"] for r in rows], axis=0).tolist()}
    print(label, json.dumps(summary, indent=1), flush=True)
    return {"summary": summary, "rows": rows}


result = {"choosers": {n: p for n, (p, _) in choosers.items()}, "houses": houses, "starts": starts,
          "large_houses": large, "sets": {}}


def write():
    tmp = out_path + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(result, fh, indent=1)
    os.replace(tmp, out_path)


if houses:
    plans = [f"house-{h}" for h in evaluation_seeds(houses)]
    result["sets"]["evaluation"] = run_set("evaluation", plans, starts)
    write()
if large:
    with tempfile.TemporaryDirectory(prefix="oi-large-houses-") as tmp:
        result["sets"]["large"] = run_set("large", [str(p) for p in write_large_houses(tmp, large)], 1)
    write()
