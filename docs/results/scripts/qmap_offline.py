"""Score a trained map-and-candidate net (oi.explorers.qmap) offline on more qmap_label.py data
(houses it never saw): the correlation of predicted and teacher cost differences (clipped to +-30
steps), and the regret (steps per decision over the cheapest method) of its argmin at each margin,
against always the reference, per behaviour and in all, and the steps saved per house.
Usage: qmap_offline.py NET.pt WIDTH OUT.json DATA.npz[,DATA2.npz]"""
import json
import os
import sys

import numpy as np
import torch

from oi.explorers.qmap import CLIP, build_net, encode

torch.set_num_threads(1)
net = build_net(int(sys.argv[2]))
net.load_state_dict(torch.load(sys.argv[1], weights_only=True))
net.eval()
out = sys.argv[3]
MARGINS = (0.0, 1.0, 2.0, 3.0, 5.0, 8.0)
result = {"net": sys.argv[1], "data": sys.argv[4], "sets": {}}
preds, labels, per_dec, house_of = [], [], [], []  # per decision: (costs, best k, best pred, behaviour)
for path in sys.argv[4].split(","):
    p = dict(np.load(path))
    factor = int(p["factor"])
    ends = np.cumsum(p["route_lengths"])
    routes = np.split(p["route_cells"].astype(np.int64), ends[:-1])
    costs, targets = p["costs"], p["targets"]
    n_m = costs.shape[1]
    for i in range(len(costs)):
        free, obst = p["maps"][i, 0] / factor**2, p["maps"][i, 1] / factor**2
        pooled = np.stack([free, obst, 1 - free - obst]).astype(np.float32)
        ks, xs = [], []
        for k in range(1, n_m):
            if targets[i, k, 0] < 0 or tuple(targets[i, k]) == tuple(targets[i, 0]) or not np.isfinite(costs[i, k]):
                continue
            ks.append(k)
            xs.append(encode(pooled, tuple(p["map_shape"][i]), tuple(p["robot"][i]), tuple(targets[i, k]),
                             routes[i * n_m + k], tuple(targets[i, 0]), routes[i * n_m], factor))
        best = (0, 0.0)
        if ks:
            with torch.no_grad():
                d = net(torch.as_tensor(np.stack(xs))).double().numpy()
            preds.extend(d.tolist())
            labels.extend(np.clip(costs[i, ks] - costs[i, 0], -CLIP, CLIP).tolist())
            j = int(np.argmin(d))
            best = (ks[j], float(d[j]))
        per_dec.append((costs[i], best[0], best[1], int(p["behaviour"][i])))
        house_of.append(int(p["house"][i]))
cheapest = np.array([c[np.isfinite(c)].min() for c, _, _, _ in per_dec])
ref = np.array([c[0] for c, _, _, _ in per_dec]) - cheapest
behaviour = np.array([b for _, _, _, b in per_dec])
houses = np.array(house_of)
result["decisions"] = len(per_dec)
result["corr"] = float(np.corrcoef(preds, labels)[0, 1])
result["always_reference"] = {"all": float(ref.mean()), "reference_states": float(ref[behaviour == 0].mean()),
                              "mixed_states": float(ref[behaviour == 2].mean())}
for m in MARGINS:
    picks = [k if d < -m else 0 for _, k, d, _ in per_dec]
    reg = np.array([c[k] for (c, _, _, _), k in zip(per_dec, picks, strict=True)]) - cheapest
    result["sets"][str(m)] = {"regret": float(reg.mean()), "cut": float(1 - reg.mean() / ref.mean()),
                              "reference_states": float(reg[behaviour == 0].mean()),
                              "mixed_states": float(reg[behaviour == 2].mean()),
                              "departs": float(np.mean([k != 0 for k in picks])),
                              "saved_per_house": {int(h): float((ref - reg)[houses == h].sum())
                                                  for h in np.unique(houses)}}
print(json.dumps(result, indent=1))
with open(out + ".tmp", "w") as fh:
    json.dump(result, fh, indent=1)
os.replace(out + ".tmp", out)
