"""Two offline checks on distill_label.py data (issue 13), with distill_gbm.py's features and trees:

1. a gate: consult the posterior only at the share q of decisions where the trees (fitted to the
   posterior's differences on houses <= 64) predict the lowest difference, the reference elsewhere;
   the regret (steps per decision over the cheapest method on the true house) against q, on
   houses > 72;
2. one classifier per method (largest, gain-nodes-2nd): does the posterior choose it, fitted on
   houses <= 72, its AUC and the true saving of departing to it when the probability exceeds a
   threshold, on houses > 72.
Needs lightgbm. Usage: distill_gate.py DATA.npz[,DATA2.npz..]   (output: docs/results/distill_gate.txt)"""
import importlib.util
import sys
from pathlib import Path

import lightgbm as lgb
import numpy as np

spec = importlib.util.spec_from_file_location("distill_gbm", Path(__file__).with_name("distill_gbm.py"))
g = importlib.util.module_from_spec(spec)
argv, sys.argv = sys.argv, ["distill_gbm.py"]  # import its functions, not its main
spec.loader.exec_module(g)
sys.argv = argv
d = g.load(sys.argv[1].split(","))
td, pdl, mask = g.labels(d)
X = g.features(d)
house = d["house"]
c = d["costs"]
best = np.nanmin(c, 1)
ch = g.posterior_choice(mask, pdl)
PARAMS = g.PARAMS

# 1. the gate
tr = (house <= 64)[:, None] & mask
model = lgb.train({**PARAMS, "objective": "regression", "num_leaves": 31},
                  lgb.Dataset(X[tr], np.clip(pdl[tr], -10, 10)), num_boost_round=400)
sel = np.flatnonzero(house > 72)
P = np.full((len(sel), 7), np.inf)
mm = mask[sel]
P[mm] = model.predict(X[sel][mm])
cs, bs, chs = c[sel], best[sel], ch[sel]
idx = np.arange(len(sel))
print("test decisions", len(sel), "ref regret %.3f posterior %.3f" % ((cs[:, 0] - bs).mean(), (cs[idx, chs] - bs).mean()))
score = P.min(1)
for q in (0.1, 0.2, 0.3, 0.5, 0.7, 1.0):
    gate = score <= (np.quantile(score, q) if q < 1 else np.inf)
    pick = np.where(gate, chs, 0)
    print(f"consult the posterior at {q:.0%} of decisions (lowest predicted): regret "
          f"{(cs[idx, pick] - bs).mean():.3f}, posterior departures kept {((chs != 0) & gate).sum()}/{(chs != 0).sum()}")


# 2. a classifier per method
def auc(s, y):
    o = np.argsort(s)
    r = np.empty(len(s))
    r[o] = np.arange(1, len(s) + 1)
    p = y.sum()
    return (r[y].sum() - p * (p + 1) / 2) / (p * (len(y) - p))


for k, name in ((5, "largest"), (1, "2nd")):
    ok, y = mask[:, k], ch == k
    tr, te = ok & (house <= 72), ok & (house > 72)
    m = lgb.train({**PARAMS, "objective": "binary", "num_leaves": 15}, lgb.Dataset(X[tr, k], y[tr].astype(float)),
                  num_boost_round=300)
    p = m.predict(X[te, k])
    print(name, "train positives", y[tr].sum(), "/", tr.sum(), "test", y[te].sum(), "/", te.sum(),
          "AUC %.3f" % auc(p, y[te]))
    s = np.flatnonzero(te)
    for thr in (0.2, 0.3, 0.5, 0.7):
        saved = (c[s, 0] - c[s, k])[p > thr]
        print(f"  go {name} when p>{thr}: {np.sum(p > thr)} decisions, true saving per departure "
              f"{saved.mean() if len(saved) else 0:.2f}, posterior's own departures to it save "
              f"{(c[s, 0] - c[s, k])[y[te]].mean():.2f}")
