"""Deploy the lookahead on the predicted map as a rule: at every decision of MethodsExplorer take
the method whose predicted_costs (oi.explorers.prediction) is least (the reference unless one is
less by more than MARGIN steps, default 0), on the first HOUSES evaluation houses x start 0, paired
with frontier-gain-nodes.
Usage: mappred_deploy.py NET.pt OUT.json HOUSES WALL_AT [MARGIN]"""
import json
import os
import sys
import time

import numpy as np
import torch

from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.maps import evaluation_seeds
from oi.experiments.studies.explorers import paired_reduction
from oi.explorers.episode import run_episode
from oi.explorers.methods import METHODS, MethodsExplorer
from oi.explorers.prediction import build_net, predict_occupancy, predicted_costs
from oi.explorers.registry import make_explorer

torch.set_num_threads(1)
net = build_net()
net.load_state_dict(torch.load(sys.argv[1]))
net.eval()
out_path, houses, wall_at = sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
margin = float(sys.argv[5]) if len(sys.argv) > 5 else 0.0


def chooser(explorer, view, moment):
    occupancy = predict_occupancy(net, np.asarray(explorer.env.known_map))
    x = predicted_costs(explorer.env, explorer.planner, view, moment, occupancy, wall_at=wall_at)
    x = np.where(np.isfinite(x), x, np.inf)
    j = int(np.argmin(x))
    return j if x[j] < x[0] - margin else 0


rows = []
for h in evaluation_seeds(houses):
    env = ExplorationEnv(map_name=f"house-{h}", max_steps=10000)
    t = time.perf_counter()
    ref = run_episode(env, make_explorer("frontier-gain-nodes", env), seed=0)
    t_ref = time.perf_counter() - t
    t = time.perf_counter()
    explorer = MethodsExplorer(env, chooser)
    res = run_episode(env, explorer, seed=0)
    t_res = time.perf_counter() - t
    picks = np.bincount([k for _, k, _ in explorer.log], minlength=len(METHODS)).tolist()
    rows.append({"house": h, "start": 0, "reference": ref.path_length, "path": res.path_length,
                 "success": res.success, "collisions": res.collisions, "reference_success": ref.success,
                 "seconds": t_res, "reference_seconds": t_ref, "picks": picks})
    print(h, ref.path_length, res.path_length, res.success, res.collisions, f"{t_res:.1f}s", picks, flush=True)
b = np.array([r["reference"] for r in rows])
o = np.array([r["path"] for r in rows])
d = (b - o) / b
summary = {"chooser": f"predicted-map lookahead argmin, wall_at {wall_at}, margin {margin}", "episodes": len(rows),
           "shorter_than_reference": paired_reduction(b, o, np.random.default_rng(0)),
           "mean_per_episode_reduction": float(d.mean()), "standard_error": float(d.std(ddof=1) / np.sqrt(len(d))),
           "success": sum(r["success"] for r in rows), "collisions": sum(r["collisions"] for r in rows),
           "seconds_per_episode": float(np.median([r["seconds"] for r in rows])),
           "reference_seconds_per_episode": float(np.median([r["reference_seconds"] for r in rows]))}
print(json.dumps(summary, indent=1))
with open(out_path + ".tmp", "w") as fh:
    json.dump({"summary": summary, "rows": rows}, fh, indent=1)
os.replace(out_path + ".tmp", out_path)
