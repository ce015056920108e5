"""Train the map-and-candidate net (oi.explorers.qmap) on qmap_label.py data, held out by house, and
report offline: the correlation of predicted and teacher cost differences (clipped to +-30 steps),
and the regret (steps per decision over the cheapest method) of choosing by it, against always the
reference and a ridge scorer on the 14 hand features on the same split. The epoch and the margin
are chosen on the validation houses, the test houses are scored once.
Usage: qmap_train.py OUT_PREFIX DATA.npz[,DATA2.npz] TRAIN_LAST VAL_LAST EPOCHS [WIDTH [SEED]]
(houses <= TRAIN_LAST train, <= VAL_LAST validate, the rest test)"""
import json
import os
import sys
import time

import numpy as np
import torch

from oi.explorers.qmap import CLIP, build_net, encode

torch.set_num_threads(1)
prefix, paths = sys.argv[1], sys.argv[2].split(",")
train_last, val_last, epochs = int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
width = int(sys.argv[6]) if len(sys.argv) > 6 else 16
seed = int(sys.argv[7]) if len(sys.argv) > 7 else 0
MARGINS = (0.0, 1.0, 2.0, 3.0, 5.0, 8.0, 12.0)

# ---- load and join the label files
parts = [dict(np.load(p)) for p in paths]
H = max(p["maps"].shape[2] for p in parts)
W = max(p["maps"].shape[3] for p in parts)
factor = int(parts[0]["factor"])
maps, shape, robot, targets, costs, feats, house, routes = [], [], [], [], [], [], [], []
for p in parts:
    m = np.zeros((len(p["maps"]), 2, H, W), dtype=np.uint8)
    m[:, :, : p["maps"].shape[2], : p["maps"].shape[3]] = p["maps"]
    maps.append(m)
    shape.append(p["map_shape"])
    robot.append(p["robot"])
    targets.append(p["targets"])
    costs.append(p["costs"])
    feats.append(p["features"])
    house.append(p["house"])
    ends = np.cumsum(p["route_lengths"])
    rc = np.split(p["route_cells"].astype(np.int64), ends[:-1])
    routes.extend(rc)
maps, shape, robot = np.concatenate(maps), np.concatenate(shape), np.concatenate(robot)
targets, costs, feats, house = (np.concatenate(a) for a in (targets, costs, feats, house))
n_dec, n_m = costs.shape
routes = [routes[i * n_m:(i + 1) * n_m] for i in range(n_dec)]
pooled_scale = float(factor * factor)

# samples: (decision, method) with a target other than the reference's
samples = [(i, k) for i in range(n_dec) for k in range(1, n_m)
           if targets[i, k, 0] >= 0 and tuple(targets[i, k]) != tuple(targets[i, 0]) and np.isfinite(costs[i, k])]
samples = np.array(samples, dtype=np.int64)
label = np.clip(costs[samples[:, 0], samples[:, 1]] - costs[samples[:, 0], 0], -CLIP, CLIP)
split = np.where(house[samples[:, 0]] <= train_last, 0, np.where(house[samples[:, 0]] <= val_last, 1, 2))
print(f"{n_dec} decisions, {len(samples)} samples (train/val/test {np.bincount(split, minlength=3).tolist()})",
      flush=True)


def inputs(rows):
    xs = []
    for i, k in samples[rows]:
        free = maps[i, 0] / pooled_scale
        obst = maps[i, 1] / pooled_scale
        pooled = np.stack([free, obst, 1.0 - free - obst]).astype(np.float32)
        xs.append(encode(pooled, tuple(shape[i]), tuple(robot[i]), tuple(targets[i, k]), routes[i][k],
                         tuple(targets[i, 0]), routes[i][0], factor))
    return torch.as_tensor(np.stack(xs))


def predict_rows(net, rows, batch=256):
    net.eval()
    out = []
    with torch.no_grad():
        for s in range(0, len(rows), batch):
            out.append(net(inputs(rows[s:s + batch])).numpy())
    return np.concatenate(out).astype(np.float64) if out else np.zeros(0)


def split_decisions(which):
    lo = {0: -np.inf, 1: train_last, 2: val_last}[which]
    hi = {0: train_last, 1: val_last, 2: np.inf}[which]
    return np.flatnonzero((house > lo) & (house <= hi))


def full_regret(which, rows, pred, margin):
    """Mean regret (steps per decision over the cheapest method) over every decision of the
    split when choosing by ``pred`` (the least predicted difference, the reference unless below
    -margin; the reference where no method's target differs from it), and the departure share."""
    best_pred = {}
    for r, p in zip(rows, pred):
        i, k = samples[r]
        if i not in best_pred or p < best_pred[i][1]:
            best_pred[i] = (k, p)
    reg, departs = [], 0
    for i in split_decisions(which):
        k, p = best_pred.get(i, (0, 0.0))
        pick = k if p < -margin else 0
        departs += pick != 0
        reg.append(costs[i, pick] - costs[i][np.isfinite(costs[i])].min())
    return float(np.mean(reg)), departs / len(reg)


def split_regret_all(which):
    """Always the reference: mean regret over every decision of the split, and their number."""
    decs = split_decisions(which)
    return float(np.mean([costs[i, 0] - costs[i][np.isfinite(costs[i])].min() for i in decs])), len(decs)


# ---- ridge on the hand features (the same split), a baseline
def ridge_x(rows):
    i, k = samples[rows, 0], samples[rows, 1]
    return np.concatenate([feats[i, k], feats[i, k] - feats[i, 0]], axis=1)


tr, va, te = (np.flatnonzero(split == s) for s in range(3))
xt = ridge_x(tr)
mu, sd = xt.mean(0), xt.std(0) + 1e-9
A = np.c_[(xt - mu) / sd, np.ones(len(tr))]
wr = np.linalg.solve(A.T @ A + 1.0 * np.eye(A.shape[1]), A.T @ label[tr])


def ridge_pred(rows):
    return np.c_[(ridge_x(rows) - mu) / sd, np.ones(len(rows))] @ wr


# ---- train the net (MSE on the clipped difference, random dihedral transforms of the input)
net = build_net(width, seed)
opt = torch.optim.Adam(net.parameters(), lr=1e-3, weight_decay=1e-5)
g = np.random.default_rng(seed)
torch.manual_seed(seed)
y = torch.as_tensor(label, dtype=torch.float32)
history, best = [], None
began = time.perf_counter()
for epoch in range(epochs):
    net.train()
    order = g.permutation(tr)
    losses = []
    for s in range(0, len(order), 32):
        rows = order[s:s + 32]
        x = inputs(rows)
        t = int(g.integers(8))
        x = torch.rot90(x, t % 4, dims=(2, 3))
        if t >= 4:
            x = torch.flip(x, dims=(3,))
        loss = torch.nn.functional.mse_loss(net(x), y[rows])
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss))
    pv = predict_rows(net, va)
    corr = float(np.corrcoef(pv, label[va])[0, 1])
    regs = {m: full_regret(1, va, pv, m)[0] for m in MARGINS}
    m_best = min(regs, key=regs.get)
    history.append({"epoch": epoch + 1, "train_mse": float(np.mean(losses)), "val_corr": corr,
                    "val_regret": regs, "seconds": time.perf_counter() - began})
    print(json.dumps(history[-1]), flush=True)
    if best is None or regs[m_best] < best[0]:
        best = (regs[m_best], epoch + 1, m_best, {k: v.clone() for k, v in net.state_dict().items()})

net.load_state_dict(best[3])
pt = predict_rows(net, te)
pv = predict_rows(net, va)
rt, rv = ridge_pred(te), ridge_pred(va)
r_regs = {m: full_regret(1, va, rv, m)[0] for m in MARGINS}
r_margin = min(r_regs, key=r_regs.get)
base_te, n_te = split_regret_all(2)
base_va, n_va = split_regret_all(1)
rows_out = {}
for name, p, m in (("net", pt, best[2]), ("net, margin 0", pt, 0.0), ("ridge (hand features)", rt, r_margin),
                   ("ridge, margin 0", rt, 0.0)):
    reg, dep = full_regret(2, te, p, m)
    rows_out[name] = {"margin": m, "test_regret": reg, "cut_vs_reference": 1 - reg / base_te, "departs": dep,
                      "corr": float(np.corrcoef(p, label[te])[0, 1])}
summary = {"data": paths, "decisions": int(n_dec), "samples": [int(len(tr)), int(len(va)), int(len(te))],
           "houses": {"train": f"<= {train_last}", "val": f"{train_last + 1}-{val_last}", "test": f"> {val_last}"},
           "width": width, "seed": seed, "epochs": epochs, "chosen_epoch": best[1], "chosen_margin": best[2],
           "weights": int(sum(p.numel() for p in net.parameters())),
           "always_reference": {"test_regret": base_te, "test_decisions": n_te, "val_regret": base_va},
           "test": rows_out, "ridge_val_regret": r_regs, "history": history}
print(json.dumps({k: v for k, v in summary.items() if k != "history"}, indent=1))
with open(prefix + ".json.tmp", "w") as fh:
    json.dump(summary, fh, indent=1)
os.replace(prefix + ".json.tmp", prefix + ".json")
torch.save(net.state_dict(), prefix + ".pt.tmp")
os.replace(prefix + ".pt.tmp", prefix + ".pt")
