"""Where a distilled net (oi.explorers.distilled, distill_train.py) errs: on held-out distill_label.py
decisions, the (decision, method) pairs binned by the rooms posterior's mean cost difference from
the reference, with per bin the teacher's mean difference (the true house; both clipped to +-30),
the net's mean predicted difference and its share below -5 steps. Each decision's map is cropped
to its own size, as at deployment.
Usage: distill_bins.py NET.pt DATA.npz"""
import sys

import numpy as np
import torch

from distill_gbm import labels, load
from oi.explorers.distilled import decision_inputs, load_net

torch.set_num_threads(1)
BINS = ((-99, -15), (-15, -8), (-8, -3), (-3, 0), (0, 3), (3, 10), (10, 99))
net, config = load_net(sys.argv[1])
net.eval()
d = load([sys.argv[2]])
factor, costs, targets = d["factor"], d["costs"], d["targets"]
true_d, post_d, mask = labels(d)  # clipped to +-30
pred = np.zeros_like(post_d)
with torch.no_grad():
    for i in range(len(costs)):
        shape = tuple(int(s) for s in d["shape"][i])
        m = d["maps"][i][:, : shape[0], : shape[1]].astype(np.float32) / float(factor * factor)
        pooled = np.concatenate([m, 1.0 - m.sum(axis=0, keepdims=True)])
        x, t, r = decision_inputs(pooled, shape, tuple(d["robot"][i]),
                                  [tuple(q) if q[0] >= 0 else None for q in targets[i]], d["routes"][i], factor)
        v = net(torch.as_tensor(x[None]), torch.as_tensor(t[None]), torch.as_tensor(r[None]),
                torch.as_tensor(d["feats"][i:i + 1], dtype=torch.float32)).numpy()[0]
        pred[i] = v - v[0]
print(f"{sys.argv[1]} on {sys.argv[2]}: {len(costs)} decisions, {int(mask.sum())} pairs")
for lo, hi in BINS:
    s = mask & (post_d >= lo) & (post_d < hi)
    print(f"posterior in [{lo:4d}, {hi:3d}): {int(s.sum()):5d} pairs, teacher {true_d[s].mean():6.2f}, "
          f"net {pred[s].mean():6.2f}, net below -5 {np.mean(pred[s] < -5):.2f}")
