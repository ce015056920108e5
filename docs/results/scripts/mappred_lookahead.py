"""Does a lookahead on the predicted map track the teacher? On the reference's (frontier-gain-nodes)
decisions of held-out training houses FIRST..END-1 (start 0): the teacher's costs (method_costs,
true map), the optimistic lookahead (optimistic_costs, unknown = free in the grown box) and the
lookahead on the predicted map (oi.explorers.prediction.predicted_costs, walls where the
predicted occupancy >= each WALL_AT). Prints the correlation of each one's cost differences
(method - reference) with the teacher's (clipped to +-30 steps, as scripts/methods_optimistic.py),
and the regret of choosing each one's argmin.
Usage: mappred_lookahead.py NET.pt OUT.json FIRST END WALL_AT [WALL_AT ...]"""
import json
import os
import sys
import time

import numpy as np
import torch

from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.episode import run_episode
from oi.explorers.methods import MethodsExplorer, method_costs, optimistic_costs
from oi.explorers.prediction import build_net, predict_occupancy, predicted_costs

torch.set_num_threads(1)
net = build_net()
net.load_state_dict(torch.load(sys.argv[1]))
net.eval()
out_path, first, end = sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
walls = [float(a) for a in sys.argv[5:]]
rows = []
seconds = {"teacher": 0.0, "optimistic": 0.0, **{f"pred@{a}": 0.0 for a in walls}}


def chooser(explorer, view, moment):
    t = time.perf_counter()
    teacher = method_costs(explorer.env, explorer.planner, view, moment, explorer.memo, 10.0)
    seconds["teacher"] += time.perf_counter() - t
    t = time.perf_counter()
    row = {"teacher": teacher, "optimistic": optimistic_costs(explorer.env, explorer.planner, view, moment)}
    seconds["optimistic"] += time.perf_counter() - t
    occupancy = predict_occupancy(net, np.asarray(explorer.env.known_map))
    for a in walls:
        t = time.perf_counter()
        row[f"pred@{a}"] = predicted_costs(explorer.env, explorer.planner, view, moment, occupancy, wall_at=a)
        seconds[f"pred@{a}"] += time.perf_counter() - t
    rows.append(row)
    return 0


for seed in range(first, end):
    env = ExplorationEnv(map_name=f"house-{seed}", max_steps=10000)
    run_episode(env, MethodsExplorer(env, chooser), seed=0)
    print(seed, len(rows), flush=True)
c = np.array([r["teacher"] for r in rows])
dc = np.clip(c - c[:, :1], -30, 30)
best = np.where(np.isfinite(c), c, np.inf).min(1)
summary = {"houses": [first, end], "decisions": len(rows), "seconds": seconds,
           "reference_regret": float(np.mean(c[:, 0] - best))}
for name in ["optimistic"] + [f"pred@{a}" for a in walls]:
    x = np.array([r[name] for r in rows])
    dx = x - x[:, :1]
    m = np.isfinite(c) & np.isfinite(dx)
    m[:, 0] = False
    pick = np.where(np.isfinite(x), x, np.inf).argmin(1)
    pick = np.where(x[np.arange(len(x)), pick] < x[:, 0], pick, 0)
    cc = c[np.arange(len(c)), pick]
    cc = np.where(np.isfinite(cc), cc, c[:, 0])
    # rank agreement within each decision: does it order the methods as the teacher does
    summary[name] = {"corr_cost_diff": float(np.corrcoef(dx[m], dc[m])[0, 1]),
                     "regret_argmin": float(np.mean(cc - best)), "departs": float(np.mean(pick != 0)),
                     "bound_hits": int(np.sum(x >= 3000))}
    print(name, summary[name], flush=True)
print("reference regret", summary["reference_regret"])
with open(out_path + ".tmp", "w") as fh:
    json.dump({"summary": summary, "rows": [{k: v.tolist() for k, v in r.items()} for r in rows]}, fh, indent=1)
os.replace(out_path + ".tmp", out_path)
