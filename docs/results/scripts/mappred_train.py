"""Train the map predictor (oi.explorers.prediction) on snapshots of frontier-gain-nodes episodes
on training houses FIRST..END-1 (start 0, every EVERY-th decision), at most SECONDS of training,
and measure its prediction on held-out training houses HELD_FIRST..HELD_END-1 (every decision):
accuracy and IoU on the unknown pixels inside the known map's bounding box grown by 16 pixels,
against "unknown = free" and "unknown = wall".
Usage: mappred_train.py OUT_PREFIX FIRST END EVERY SECONDS HELD_FIRST HELD_END
Writes OUT_PREFIX.pt (state dict) and OUT_PREFIX.json (atomically)."""
import json
import os
import sys
import time

import numpy as np
import torch

from oi.envs.exploration.constants import UNKNOWN
from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.episode import run_episode
from oi.explorers.methods import MethodsExplorer
from oi.explorers.prediction import collect_snapshots, predict_occupancy, train_net

torch.set_num_threads(1)
prefix = sys.argv[1]
first, end, every, seconds, hfirst, hend = (int(a) for a in sys.argv[2:8])
t = time.perf_counter()
data = collect_snapshots(range(first, end), every=every)
t_data = time.perf_counter() - t
print("snapshots", len(data.inputs), f"{t_data:.0f}s", flush=True)
t = time.perf_counter()
net, losses = train_net(data, seed=0, epochs=50, max_seconds=seconds)
t_train = time.perf_counter() - t
print("losses", [round(x, 4) for x in losses], f"{t_train:.0f}s", flush=True)
torch.save(net.state_dict(), prefix + ".pt.tmp")
os.replace(prefix + ".pt.tmp", prefix + ".pt")

# held-out prediction quality, per pixel of unknown inside the grown bounding box
THRESHOLDS = (0.3, 0.4, 0.5, 0.6)
counts = {name: np.zeros(4) for name in ["free", "wall"] + [f"pred@{a}" for a in THRESHOLDS]}  # tp fp fn tn
n_snap = 0
for seed in range(hfirst, hend):
    env = ExplorationEnv(map_name=f"house-{seed}", max_steps=10000)
    grabbed = []
    run_episode(env, MethodsExplorer(env, lambda e, v, m: grabbed.append(np.array(e.env.known_map)) or 0), seed=0)
    truth = np.asarray(env.world.plan.occupied)
    for known in grabbed:
        unknown = known == UNKNOWN
        r, c = np.nonzero(~unknown)
        box = np.zeros_like(unknown)
        box[max(r.min() - 16, 0): r.max() + 17, max(c.min() - 16, 0): c.max() + 17] = True
        cell = unknown & box
        y = truth[cell]
        p = predict_occupancy(net, known)[cell]
        guesses = {"free": np.zeros_like(y), "wall": np.ones_like(y)}
        for a in THRESHOLDS:
            guesses[f"pred@{a}"] = p >= a
        for name, g in guesses.items():
            counts[name] += [np.sum(g & y), np.sum(g & ~y), np.sum(~g & y), np.sum(~g & ~y)]
        n_snap += 1
quality = {}
for name, (tp, fp, fn, tn) in counts.items():
    quality[name] = {"accuracy": (tp + tn) / (tp + fp + fn + tn), "iou_occupied": tp / max(tp + fp + fn, 1),
                     "iou_free": tn / max(tn + fn + fp, 1)}
    quality[name]["mean_iou"] = (quality[name]["iou_occupied"] + quality[name]["iou_free"]) / 2
    print(name, {k: round(v, 3) for k, v in quality[name].items()})
out = {"train_houses": [first, end], "every": every, "snapshots": len(data.inputs), "data_seconds": t_data,
       "train_seconds": t_train, "epoch_losses": losses, "held_out_houses": [hfirst, hend],
       "held_out_snapshots": n_snap, "unknown_share_occupied": counts["wall"][0] / counts["wall"][:2].sum(),
       "quality": quality, "seed": 0}
with open(prefix + ".json.tmp", "w") as fh:
    json.dump(out, fh, indent=1)
os.replace(prefix + ".json.tmp", prefix + ".json")
