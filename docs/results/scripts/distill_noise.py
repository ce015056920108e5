"""How well must a chooser predict the rooms posterior's cost differences to beat the reference?
On distill_label.py data, the posterior's mean differences (clipped to +-30) plus independent
Gaussian noise of standard deviation SD stand in for a learned predictor of correlation r with the
posterior; the chooser takes the least predicted difference when it is below -margin. Reports, per
SD, the correlation and the regret (steps per decision over the cheapest method on the true house)
at each margin, the mean of 5 noise draws (seed 0), beside always the reference and the
posterior's own choice. The best margin is read off the same decisions, so the figures are
optimistic for the noisy choosers.
Usage: distill_noise.py DATA.npz[,DATA2.npz..]"""
import sys

import numpy as np

from distill_gbm import labels, load

MARGINS = (0.0, 1.0, 2.0, 3.0, 5.0, 8.0, 12.0)
SDS = (0.0, 1.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 16.0)

d = load(sys.argv[1].split(","))
costs = d["costs"]
_, label, mask = labels(d)  # the posterior's mean differences, clipped to +-30
best = np.nanmin(costs, axis=1)
idx = np.arange(len(costs))


def regret(pred, margin):
    scores = np.where(mask, pred, np.inf)
    k = np.argmin(scores, axis=1)
    pick = np.where(scores[idx, k] < -margin, k, 0)
    return float(np.mean(costs[idx, pick] - best)), float(np.mean(pick != 0))


print(f"{len(costs)} decisions, {int(mask.sum())} pairs; regret: always the reference "
      f"{np.mean(costs[:, 0] - best):.3f}, the posterior's choice {regret(label, 0.0)[0]:.3f}")
g = np.random.default_rng(0)
for sd in SDS:
    rows = []
    for _ in range(5):
        pred = label + g.normal(0.0, sd, label.shape)
        rows.append([np.corrcoef(pred[mask], label[mask])[0, 1]]
                    + [v for m in MARGINS for v in regret(pred, m)])
    r = np.mean(rows, axis=0)
    at = {m: (r[1 + 2 * i], r[2 + 2 * i]) for i, m in enumerate(MARGINS)}
    m_best = min(MARGINS, key=lambda m: at[m][0])
    print(f"sd {sd:4.1f}: corr {r[0]:.3f}  best margin {m_best:4.1f}: regret {at[m_best][0]:.3f} "
          f"departs {at[m_best][1]:.3f}  | " + " ".join(f"m{m:g} {at[m][0]:.3f}" for m in MARGINS), flush=True)
