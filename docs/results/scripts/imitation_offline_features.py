"""Offline check outside the network: can any model of the per-option features beat always-option-1's
held-out regret?  Held out by episode.  Usage: offline_features.py NAME FOLDER [FOLDER...]"""
import json
import sys
from pathlib import Path

import numpy as np
from sklearn.ensemble import HistGradientBoostingClassifier, HistGradientBoostingRegressor
from sklearn.linear_model import LogisticRegression, Ridge
from sklearn.metrics import roc_auc_score
from sklearn.preprocessing import StandardScaler

from oi.runners.imitation_data import read_dataset

K, CAP, MARGIN = 4, 10.0, 2.0
name, folders = sys.argv[1], [Path(f) for f in sys.argv[2:]]
rows, episodes = read_dataset(folders)
# hold out the last quarter of each folder's episodes
held_eps = set()
for folder in folders:
    mine = [i for i, e in enumerate(episodes) if Path(e["shard"]).parent == folder]
    held_eps |= set(mine[len(mine) - max(1, len(mine) // 4):])
dec = (rows["running"] < 0) & np.isfinite(rows["costs"][:, :K]).any(1)
costs = np.where(rows["available"][:, :K], rows["costs"][:, :K], np.inf).astype(np.float64)
f = rows["features"][:, :K].astype(np.float64)
held = np.isin(rows["episode"], sorted(held_eps))
train_d, held_d = dec & ~held, dec & held
best = costs.min(1)


def regret(choice, mask):
    c = costs[mask, choice[mask]] if choice.ndim else costs[mask, choice]
    return float(np.mean(c - best[mask]))


def design(idx):
    """Per (decision, option i>=1): f_i, f_i - f_0, f_0."""
    x = np.concatenate([f[idx, 1:], f[idx, 1:] - f[idx, :1], np.repeat(f[idx, :1], K - 1, 1)], -1)
    return x.reshape(-1, x.shape[-1])


def saving(idx):
    d = costs[idx, 1:] - costs[idx, :1]
    return np.clip(np.nan_to_num(d, nan=CAP, posinf=CAP), -CAP, CAP).reshape(-1)


avail = np.isfinite(costs)
departs = best < costs[:, 0] - MARGIN
out = {"name": name, "decisions_train": int(train_d.sum()), "decisions_held": int(held_d.sum()),
       "held_episodes": len(held_eps), "episodes": len(episodes),
       "departure_share_train": float(departs[train_d].mean()), "departure_share_held": float(departs[held_d].mean()),
       "held_regret_option1": regret(np.zeros(len(costs), int), held_d),
       "held_regret_oracle": 0.0}
tr, he = np.flatnonzero(train_d), np.flatnonzero(held_d)
# inner validation split of the training episodes (for the departure threshold)
tr_eps = sorted(set(rows["episode"][tr].tolist()))
inner_val = set(tr_eps[len(tr_eps) - max(1, len(tr_eps) // 4):])
tr_in = tr[~np.isin(rows["episode"][tr], sorted(inner_val))]
tr_val = tr[np.isin(rows["episode"][tr], sorted(inner_val))]


def choose(pred, idx, t):
    p = pred.reshape(len(idx), K - 1)
    p = np.where(avail[idx, 1:], p, np.inf)
    j = p.argmin(1)
    pick = np.where(p[np.arange(len(idx)), j] < -t, j + 1, 0)
    full = np.zeros(len(costs), int)
    full[idx] = pick
    return full, -p.min(1)


def scaled(model):
    class S:
        def fit(self, x, y):
            self.s = StandardScaler().fit(x)
            self.m = model().fit(self.s.transform(x), y)
            return self

        def predict(self, x):
            return self.m.predict(self.s.transform(x))

        def predict_proba(self, x):
            return self.m.predict_proba(self.s.transform(x))
    return S


def evaluate(make, label):
    thresholds = [0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0]
    m = make().fit(design(tr_in), saving(tr_in))
    pv = m.predict(design(tr_val))
    val = {t: regret(choose(pv, tr_val, t)[0], np.isin(np.arange(len(costs)), tr_val)) for t in thresholds}
    t_best = min(val, key=val.get)
    m = make().fit(design(tr), saving(tr))
    ph = m.predict(design(he))
    mask = np.isin(np.arange(len(costs)), he)
    curve = {t: regret(choose(ph, he, t)[0], mask) for t in thresholds}
    choice, score = choose(ph, he, t_best)
    pt = m.predict(design(tr))
    _, score_tr = choose(pt, tr, 0)
    out[label] = {"threshold_by_inner_validation": t_best, "held_regret": curve[t_best],
                  "held_departures": float((choice[he] != 0).mean()),
                  "held_regret_by_threshold": curve,
                  "held_departure_auc": float(roc_auc_score(departs[he], score)),
                  "train_departure_auc": float(roc_auc_score(departs[tr], score_tr))}


evaluate(scaled(lambda: Ridge(alpha=10.0)), "ridge_saving")
evaluate(lambda: HistGradientBoostingRegressor(max_iter=200, learning_rate=0.05, max_leaf_nodes=15,
                                               min_samples_leaf=20, random_state=0), "gbt_saving")
# per option: does option i beat option 1 by more than the margin?  depart to the most probable
# where its probability passes a threshold chosen on the inner validation episodes
def beats(idx):
    d = costs[idx, 1:] - costs[idx, :1]
    return (np.nan_to_num(d, nan=CAP, posinf=CAP) < -MARGIN).reshape(-1)


def evaluate_classifier(make, label):
    thresholds = [0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.01]
    m = make().fit(design(tr_in), beats(tr_in))
    pv = -m.predict_proba(design(tr_val))[:, 1]
    val_mask = np.isin(np.arange(len(costs)), tr_val)
    val = {t: regret(choose(pv, tr_val, t)[0], val_mask) for t in thresholds}
    t_best = min(val, key=val.get)
    m = make().fit(design(tr), beats(tr))
    ph = -m.predict_proba(design(he))[:, 1]
    mask = np.isin(np.arange(len(costs)), he)
    curve = {t: regret(choose(ph, he, t)[0], mask) for t in thresholds}
    choice, score = choose(ph, he, t_best)
    out[label] = {"threshold_by_inner_validation": t_best, "held_regret": curve[t_best],
                  "held_departures": float((choice[he] != 0).mean()), "held_regret_by_threshold": curve,
                  "held_departure_auc": float(roc_auc_score(departs[he], score))}


evaluate_classifier(lambda: HistGradientBoostingClassifier(max_iter=200, learning_rate=0.05, max_leaf_nodes=15,
                                                           min_samples_leaf=20, random_state=0), "gbt_option_beats")
evaluate_classifier(scaled(lambda: LogisticRegression(C=0.1, max_iter=2000)), "logistic_option_beats")
# departure classifiers on the decision (4 options' features stacked + differences to option 1)
xd = np.concatenate([f[:, :K].reshape(len(f), -1), (f[:, 1:K] - f[:, :1]).reshape(len(f), -1)], 1)
for label, make in (("logistic_departs", lambda: LogisticRegression(C=0.1, max_iter=2000)),
                    ("gbt_departs", lambda: HistGradientBoostingClassifier(max_iter=200, learning_rate=0.05,
                                                                         max_leaf_nodes=15, min_samples_leaf=20,
                                                                         random_state=0))):
    s = StandardScaler().fit(xd[tr])
    m = make().fit(s.transform(xd[tr]), departs[tr])
    out[label] = {"train_auc": float(roc_auc_score(departs[tr], m.predict_proba(s.transform(xd[tr]))[:, 1])),
                  "held_auc": float(roc_auc_score(departs[he], m.predict_proba(s.transform(xd[he]))[:, 1]))}
print(json.dumps(out, indent=1))
