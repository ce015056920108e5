"""Deploy the map-and-candidate net (oi.explorers.qmap) as a rule: at every decision of
MethodsExplorer the method with the least predicted cost difference from the reference, the
reference unless it is below -MARGIN steps, on the first HOUSES evaluation houses x start 0 (or
training houses FIRST.. with SET=train), paired with frontier-gain-nodes on the same episodes.
Usage: qmap_deploy.py NET.pt OUT.json HOUSES MARGIN [WIDTH [SET [FIRST]]]"""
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
from oi.explorers.qmap import build_net, qmap_chooser
from oi.explorers.registry import make_explorer

torch.set_num_threads(1)
out_path, houses, margin = sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
width = int(sys.argv[5]) if len(sys.argv) > 5 else 16
which = sys.argv[6] if len(sys.argv) > 6 else "eval"
first = int(sys.argv[7]) if len(sys.argv) > 7 else 61
net = build_net(width)
net.load_state_dict(torch.load(sys.argv[1], weights_only=True))
net.eval()
seeds = evaluation_seeds(houses) if which == "eval" else list(range(first, first + houses))

rows = []
for h in seeds:
    env = ExplorationEnv(map_name=f"house-{h}", max_steps=10000)
    t = time.perf_counter()
    ref = run_episode(env, make_explorer("frontier-gain-nodes", env), seed=0)
    t_ref = time.perf_counter() - t
    t = time.perf_counter()
    explorer = MethodsExplorer(env, qmap_chooser(net, margin))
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
summary = {"chooser": f"qmap net argmin, margin {margin}", "set": which, "houses": seeds, "episodes": len(rows),
           "shorter_than_reference": paired_reduction(b, o, np.random.default_rng(0)),
           "in_total": float(1 - o.sum() / b.sum()),
           "mean_per_episode_reduction": float(d.mean()), "standard_error": float(d.std(ddof=1) / np.sqrt(len(d))),
           "success": sum(r["success"] for r in rows), "collisions": sum(r["collisions"] for r in rows),
           "seconds_per_episode": float(np.median([r["seconds"] for r in rows])),
           "reference_seconds_per_episode": float(np.median([r["reference_seconds"] for r in rows]))}
print(json.dumps(summary, indent=1))
with open(out_path + ".tmp", "w") as fh:
    json.dump({"summary": summary, "rows": rows}, fh, indent=1)
os.replace(out_path + ".tmp", out_path)
