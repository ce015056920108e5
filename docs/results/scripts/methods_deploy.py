"""Deploy a chooser over the methods (oi.explorers.methods) on evaluation houses, paired with the
reference frontier-gain-nodes: path, success, collisions, seconds per episode, picks.
Usage: methods_deploy.py OUT.json CHOOSER HOUSES STARTS [MODEL.npz]
CHOOSER: teacher | method:NAME | model (a linear scorer saved by methods_offline.py) |
model-optimistic (the same, fitted with the optimistic lookahead's costs as features)"""
import json
import sys
import time

import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.maps import evaluation_seeds
from oi.experiments.studies.explorers import paired_reduction
from oi.explorers.episode import run_episode
from oi.explorers.methods import METHODS, MethodsExplorer, optimistic_costs, teacher_chooser
from oi.explorers.registry import make_explorer

out_path, which, houses, starts = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
if which == "teacher":
    chooser = teacher_chooser(slack=10.0)
elif which.startswith("method:"):
    j = METHODS.index(which.split(":", 1)[1])
    chooser = lambda explorer, view, moment: j  # noqa: E731
elif which in ("model", "model-optimistic"):
    params = np.load(sys.argv[5])
    w, mu, sd, threshold = params["w"], params["mu"], params["sd"], float(params["threshold"])
    k = len(METHODS)

    def chooser(explorer, view, moment):
        """The ridge scorer of methods_offline.py: the option predicted to save the most steps
        over the reference, where that is more than the threshold."""
        f = moment.features
        if which == "model-optimistic":  # the optimistic lookahead's costs as two more features
            hyp = np.nan_to_num(optimistic_costs(explorer.env, explorer.planner, view, moment) * 0.5, nan=1500.0)
            f = np.concatenate([f, hyp[:, None], (hyp - hyp.min())[:, None]], 1)
        x = np.sign(f) * np.log1p(np.abs(f))
        xx = np.concatenate([x, x - x[:1], np.repeat(x[:1], k, 0), np.eye(k)], 1)
        saving = np.c_[(xx - mu) / sd, np.ones(k)] @ w
        saving[0] = 0.0
        saving = np.where([t is not None for t in moment.targets], saving, np.inf)
        j = int(np.argmin(saving))
        return j if saving[j] < -threshold else 0
else:
    raise SystemExit(f"unknown chooser {which!r}")
rows = []
for h in evaluation_seeds(houses):
    env = ExplorationEnv(map_name=f"house-{h}", max_steps=10000)
    for start in range(starts):
        t = time.perf_counter()
        ref = run_episode(env, make_explorer("frontier-gain-nodes", env), seed=start)
        t_ref = time.perf_counter() - t
        t = time.perf_counter()
        explorer = MethodsExplorer(env, chooser)
        res = run_episode(env, explorer, seed=start)
        t_res = time.perf_counter() - t
        picks = np.bincount([k for _, k, _ in explorer.log], minlength=len(METHODS)).tolist()
        rows.append({"house": h, "start": start, "reference": ref.path_length, "path": res.path_length,
                     "success": res.success, "collisions": res.collisions, "reference_success": ref.success,
                     "seconds": t_res, "reference_seconds": t_ref, "picks": picks})
        print(h, start, ref.path_length, res.path_length, res.success, res.collisions, f"{t_res:.1f}s", picks,
              flush=True)
b = np.array([r["reference"] for r in rows])
o = np.array([r["path"] for r in rows])
summary = {"chooser": which, "episodes": len(rows),
           "shorter_than_reference": paired_reduction(b, o, np.random.default_rng(0)),
           "success": sum(r["success"] for r in rows), "collisions": sum(r["collisions"] for r in rows),
           "seconds_per_episode": float(np.median([r["seconds"] for r in rows])),
           "reference_seconds_per_episode": float(np.median([r["reference_seconds"] for r in rows]))}
print(json.dumps(summary, indent=1))
with open(out_path, "w") as fh:
    json.dump({"summary": summary, "rows": rows}, fh, indent=1)
