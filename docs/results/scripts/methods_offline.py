"""Offline: can a simple model of the methods' features (oi.explorers.methods) beat always taking
the reference's target, held out by house?  No scikit-learn: ridge and logistic regression in
NumPy, a small network in torch.  Usage: methods_offline.py OUT.json LABELS.npz [LABELS.npz ...]"""
import json
import sys

import numpy as np
import torch

from oi.explorers.methods import METHOD_FEATURES, METHODS

torch.set_num_threads(1)
CAP, MARGIN = 10.0, 2.0
out_path, files = sys.argv[1], sys.argv[2:]
parts = [np.load(f) for f in files]
offset = 0
F, C, E, B, P = [], [], [], [], []
for p in parts:
    feats = p["features"]
    if "optimistic" in p.files and len(p["optimistic"]) == len(feats):  # the optimistic lookahead's costs
        hyp = np.nan_to_num(p["optimistic"] * 0.5, nan=1500.0)  # metres; no target: far
        feats = np.concatenate([feats, hyp[..., None], (hyp - hyp.min(1, keepdims=True))[..., None]], -1)
    F.append(feats)
    C.append(p["costs"])
    E.append(p["episode"] + offset)
    B.append(p["behaviour"])
    P.append(p["paths"])
    offset += len(p["paths"])
f = np.concatenate(F).astype(np.float64)
costs = np.concatenate(C).astype(np.float64)
episode = np.concatenate(E)
behaviour = np.concatenate(B)
paths = np.concatenate(P)
house_of_episode = paths[:, 0].astype(int)
house = house_of_episode[episode]
n, k, d = f.shape
avail = np.isfinite(costs)
best = np.where(avail, costs, np.inf).min(1)
ok = np.isfinite(best) & avail[:, 0]
houses = np.unique(house)
held_houses = houses[len(houses) - max(1, len(houses) // 4):]
held = np.isin(house, held_houses) & ok
train = ~np.isin(house, held_houses) & ok
inner_houses = np.unique(house[train])[-max(1, len(np.unique(house[train])) // 4):]
tr_in = train & ~np.isin(house, inner_houses)
tr_val = train & np.isin(house, inner_houses)


def regret(choice, mask):
    c = costs[np.arange(n), choice]
    c = np.where(np.isfinite(c), c, costs[:, 0])
    return float(np.mean((c - best)[mask]))


def squash(x):
    return np.sign(x) * np.log1p(np.abs(x))


ONE_HOT = np.eye(k)


def design(mask):
    """Per option: its squashed features, their difference to option 1's, option 1's, and which
    method it is (one-hot)."""
    x = squash(f[mask])
    x0 = np.repeat(x[:, :1], k, 1)
    return np.concatenate([x, x - x0, x0, np.broadcast_to(ONE_HOT, (len(x), k, k))], -1)


W = 3 * d + k  # design width


saving = np.clip(np.nan_to_num(costs - costs[:, :1], nan=CAP, posinf=CAP), -CAP, CAP)
departs = best < costs[:, 0] - MARGIN
names = list(METHOD_FEATURES) + (["optimistic_m", "optimistic_detour_m"] if d > len(METHOD_FEATURES) else [])
out = {"files": files, "decisions": int(ok.sum()), "train": int(train.sum()), "held": int(held.sum()),
       "held_houses": held_houses.tolist(), "methods": list(METHODS), "features": names,
       "by_behaviour": {}}
for b, name in enumerate(("reference", "teacher", "mixed")):
    m = held & (behaviour == b)
    if m.any():
        out["by_behaviour"][name] = {
            "held_decisions": int(m.sum()), "regret_reference": regret(np.zeros(n, int), m),
            "departure_share": float(departs[m].mean()),
            "regret_each_method": {METHODS[j]: regret(np.full(n, j), m) for j in range(k)},
            "best_method_share": {METHODS[j]: float((np.argmin(np.where(avail, costs, np.inf), 1) == j)[m].mean())
                                  for j in range(k)}}
out["held_regret_reference"] = regret(np.zeros(n, int), held)
out["held_regret_oracle"] = 0.0
out["held_departure_share"] = float(departs[held].mean())
# the paths of the behaviours: the teacher's headroom over the reference on the training houses
ref = paths[paths[:, 2] == 0]
tea = paths[paths[:, 2] == 1]
out["teacher_shorter_than_reference_train_houses"] = float(np.mean(1 - tea[:, 3] / ref[:, 3]))


def choose_from(score, mask, t):
    """score[m, k]: predicted saving (lower = better) of each option vs option 1 (option 1: 0)."""
    s = np.where(avail[mask], score, np.inf)
    s[:, 0] = 0.0
    j = s.argmin(1)
    pick = np.where(s[np.arange(len(j)), j] < -t, j, 0)
    full = np.zeros(n, int)
    full[mask] = pick
    return full


def auc(score, label):
    order = np.argsort(score)
    ranks = np.empty(len(score)); ranks[order] = np.arange(1, len(score) + 1)
    pos = label.sum(); neg = len(label) - pos
    return float((ranks[label].sum() - pos * (pos + 1) / 2) / max(pos * neg, 1))


def report(label, fit):
    thresholds = [0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 1e9]
    predict = fit(tr_in)
    val = {t: regret(choose_from(predict(tr_val), tr_val, t), tr_val) for t in thresholds}
    t_best = min(val, key=val.get)
    predict = fit(train)
    ph = predict(held)
    curve = {str(t): regret(choose_from(ph, held, t), held) for t in thresholds}
    choice = choose_from(ph, held, t_best)
    if hasattr(predict, "params"):  # the deployable linear scorer, fitted on every training house
        np.savez(out_path.replace(".json", f"_{label}.npz"), threshold=t_best, **predict.params)
    score = -np.where(avail[held], ph, np.inf)[:, 1:].min(1)
    per = {name: {"regret": regret(choice, held & (behaviour == b)),
                  "reference": regret(np.zeros(n, int), held & (behaviour == b))}
           for b, name in enumerate(("reference", "teacher", "mixed")) if (held & (behaviour == b)).any()}
    out[label] = {"threshold_by_inner_validation": t_best, "held_regret": curve[str(t_best)],
                  "held_regret_by_behaviour": per,
                  "held_regret_by_threshold": curve, "held_departures": float((choice[held] != 0).mean()),
                  "held_departure_auc": auc(score, departs[held]),
                  "cut_of_reference_regret": 1 - curve[str(t_best)] / out["held_regret_reference"]}
    print(label, out[label]["held_regret"], out["held_regret_reference"], t_best, per, flush=True)


def ridge_fit(mask, alpha=10.0):
    x = design(mask)[:, 1:].reshape(-1, W)
    y = saving[mask][:, 1:].reshape(-1)
    a = avail[mask][:, 1:].reshape(-1)
    x, y = x[a], y[a]
    mu, sd = x.mean(0), x.std(0) + 1e-9
    z = np.c_[(x - mu) / sd, np.ones(len(x))]
    w = np.linalg.solve(z.T @ z + alpha * np.eye(z.shape[1]), z.T @ y)

    def predict(m):
        xx = design(m).reshape(-1, W)
        return (np.c_[(xx - mu) / sd, np.ones(len(xx))] @ w).reshape(-1, k)
    predict.params = {"w": w, "mu": mu, "sd": sd}
    return predict


def logistic_fit(mask, l2=1.0, steps=300):
    """Per option: P(option beats option 1 by more than the margin); score = -P."""
    x = design(mask)[:, 1:].reshape(-1, W)
    y = (saving[mask][:, 1:].reshape(-1) < -MARGIN).astype(np.float64)
    a = avail[mask][:, 1:].reshape(-1)
    x, y = x[a], y[a]
    mu, sd = x.mean(0), x.std(0) + 1e-9
    z = torch.tensor(np.c_[(x - mu) / sd, np.ones(len(x))])
    t = torch.tensor(y)
    w = torch.zeros(z.shape[1], dtype=torch.float64, requires_grad=True)
    opt = torch.optim.LBFGS([w], max_iter=steps)

    def closure():
        opt.zero_grad()
        loss = torch.nn.functional.binary_cross_entropy_with_logits(z @ w, t) + l2 * (w[:-1] ** 2).sum() / len(t)
        loss.backward()
        return loss
    opt.step(closure)
    wn = w.detach().numpy()

    def predict(m):
        xx = design(m).reshape(-1, W)
        p = 1 / (1 + np.exp(-(np.c_[(xx - mu) / sd, np.ones(len(xx))] @ wn)))
        return -CAP * p.reshape(-1, k)  # a saving-like score: thresholds apply to CAP * P
    return predict


def network_fit(mask, hidden=64, epochs=300, seed=0, tau=2.0):
    """A small network scores each option from its features (weights shared across options);
    trained listwise: softmax over the options against softmax(-(cost - best) / tau)."""
    torch.manual_seed(seed)
    x = design(mask)
    mu, sd = x.reshape(-1, W).mean(0), x.reshape(-1, W).std(0) + 1e-9
    xt = torch.tensor((x - mu) / sd, dtype=torch.float32)
    a = torch.tensor(avail[mask])
    c = np.where(avail[mask], np.minimum(costs[mask] - best[mask][:, None], CAP), CAP)
    target = torch.softmax(torch.tensor(-c / tau, dtype=torch.float32), 1)
    net = torch.nn.Sequential(torch.nn.Linear(W, hidden), torch.nn.Tanh(), torch.nn.Linear(hidden, 1))
    opt = torch.optim.Adam(net.parameters(), lr=3e-3, weight_decay=1e-4)
    for _ in range(epochs):
        opt.zero_grad()
        logits = net(xt).squeeze(-1).masked_fill(~a, -1e9)
        loss = -(target * torch.log_softmax(logits, 1)).sum(1).mean()
        loss.backward()
        opt.step()

    def predict(m):
        xx = torch.tensor((design(m) - mu) / sd, dtype=torch.float32)
        with torch.no_grad():
            s = net(xx).squeeze(-1).numpy()
        return -(s - s[:, :1])  # predicted advantage over option 1 as a saving
    return predict


if d > len(METHOD_FEATURES):
    hyp_cost = f[:, :, -2]
    for t in (0.0, 1.0, 2.5, 5.0):
        pick = np.argmin(np.where(avail, hyp_cost, np.inf), 1)
        pick = np.where(hyp_cost[np.arange(n), pick] < hyp_cost[:, 0] - t, pick, 0)
        out[f"optimistic_argmin_margin_{t}m"] = {"held_regret": regret(pick, held),
                                                 "held_departures": float((pick[held] != 0).mean())}
        print("optimistic argmin, margin", t, "m:", out[f"optimistic_argmin_margin_{t}m"], flush=True)
report("ridge_saving", ridge_fit)
report("logistic_beats", logistic_fit)
report("network_listwise", network_fit)
with open(out_path, "w") as fh:
    json.dump(out, fh, indent=1)
print(json.dumps({key: out[key] for key in ("decisions", "held", "held_regret_reference",
                                             "held_departure_share", "teacher_shorter_than_reference_train_houses")}))
print(json.dumps(out["by_behaviour"], indent=1))
