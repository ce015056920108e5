"""Train the distilled posterior's value net (oi.explorers.distilled) on distill_label.py data, held out
by house, and report offline: the correlation of the predicted cost differences with the
posterior's and the teacher's (clipped to +-30 steps), and the regret (steps per decision over the
cheapest method on the true house) of choosing by it at several margins, beside always the
reference and the posterior's own choice. The epoch and the margin are chosen on the validation
houses by regret; the test houses are scored once. The net is written with save_net (its config
holds the chosen margin and how it was made).

Loss: "mse" (the posterior's mean differences clipped to +-CLIP), "ce" (cross-entropy of the
posterior's choice under logits -difference: the reference and every method whose target differs),
or "mix" (ce + 0.1 mse).
Usage: distill_train.py OUT_PREFIX DATA.npz[,DATA2.npz[:train]..] TRAIN_LAST VAL_LAST EPOCHS
       [LOSS [CLIP [WIDTH [SEED [LABEL [FLAGS]]]]]]   (LABEL: post (default) or true, the teacher's
costs; CLIP the labels' clip, C for +-C or LO:HI for -LO..+HI; FLAGS a comma list: "occupancy",
the net also reads the drawn houses' occupied share, data from distill_label.py with its
occupancy array; "bucket", batches of like-sized maps cropped to their largest, as deployed nets
see a map cropped to its own size, and about 1.7x faster; "weighted", the MSE weighs 5 on the
pairs the label finds better than the reference; a DATA file with the suffix ":train" holds
training houses only, whatever their numbers)"""
import json
import sys
import time

import numpy as np
import torch

from oi.explorers.distilled import CLIP, build_value_net, decision_inputs, save_net

torch.set_num_threads(1)
prefix, paths = sys.argv[1], sys.argv[2].split(",")
train_last, val_last, epochs = int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
loss_kind = sys.argv[6] if len(sys.argv) > 6 else "mix"
clip_arg = sys.argv[7] if len(sys.argv) > 7 else "10"
clip_lo, clip_hi = ((float(clip_arg.split(":")[0]), float(clip_arg.split(":")[1])) if ":" in clip_arg
                    else (float(clip_arg), float(clip_arg)))
clip = clip_lo
width = int(sys.argv[8]) if len(sys.argv) > 8 else 24
seed = int(sys.argv[9]) if len(sys.argv) > 9 else 0
which = sys.argv[10] if len(sys.argv) > 10 else "post"
flags = set(sys.argv[11].split(",")) if len(sys.argv) > 11 else set()
with_occupancy = "occupancy" in flags
bucket = "bucket" in flags
weighted = "weighted" in flags
HIDDEN, BATCH = 64, 32
MARGINS = (0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 8.0)

# ---- load and join the label files
def _load(path):
    """A label file; with the suffix ":train", every house of it is a training house (its numbers
    negated, so below any TRAIN_LAST)."""
    name, _, role = path.partition(":")
    data = dict(np.load(name))
    if role == "train":
        data["house"] = -np.abs(data["house"])
    return data


parts = [_load(p) for p in paths]
H = max(p["maps"].shape[2] for p in parts)
W = max(p["maps"].shape[3] for p in parts)
factor = int(parts[0]["factor"])
maps = np.concatenate([np.pad(p["maps"], ((0, 0), (0, 0), (0, H - p["maps"].shape[2]),
                                          (0, W - p["maps"].shape[3]))) for p in parts])
shape, robot, targets, costs, post, feats, house = (np.concatenate([p[k] for p in parts]) for k in (
    "map_shape", "robot", "targets", "costs", "posterior", "features", "house"))
occupancy = (np.concatenate([np.pad(p["occupancy"], ((0, 0), (0, H - p["occupancy"].shape[1]),
                                                    (0, W - p["occupancy"].shape[2]))) for p in parts])
             if with_occupancy else None)
routes: list[np.ndarray] = []
for p in parts:
    routes.extend(np.split(p["route_cells"].astype(np.int64), np.cumsum(p["route_lengths"])[:-1]))
n_dec, n_m = costs.shape
routes_of = [routes[i * n_m:(i + 1) * n_m] for i in range(n_dec)]

# ---- labels: clipped differences from the reference, on methods whose target differs
with np.errstate(invalid="ignore"):
    post_mean = np.nanmean(post, axis=1)
true_d = costs - costs[:, :1]
post_d = post_mean - post_mean[:, :1]
same = (targets[:, :, 0] == targets[:, :1, 0]) & (targets[:, :, 1] == targets[:, :1, 1])
mask = (targets[:, :, 0] >= 0) & ~same & np.isfinite(true_d) & np.isfinite(post_d)
mask[:, 0] = False
label_d = post_d if which == "post" else true_d
src = np.where(mask, label_d, np.inf)
src[:, 0] = 0.0
choice = np.argmin(src, axis=1)
choice = np.where(src[np.arange(n_dec), choice] < 0, choice, 0)
y_all = np.nan_to_num(np.clip(label_d, -clip_lo, clip_hi))
true_c = np.nan_to_num(np.clip(true_d, -CLIP, CLIP))
post_c = np.nan_to_num(np.clip(post_d, -CLIP, CLIP))
split = np.where(house <= train_last, 0, np.where(house <= val_last, 1, 2))
tr, va, te = (np.flatnonzero(split == s) for s in range(3))
print(f"{n_dec} decisions (train/val/test {len(tr)}/{len(va)}/{len(te)}), "
      f"label departs {np.mean(choice != 0):.3f}", flush=True)


def batch(rows, flip=(False, False)):
    hh, ww = (int(shape[rows, 0].max()), int(shape[rows, 1].max())) if bucket else (H, W)
    xs, ts, rs = zip(*(decision_inputs(_pooled(i), tuple(shape[i]),
                                       tuple(robot[i]), [tuple(t) if t[0] >= 0 else None for t in targets[i]],
                                       routes_of[i], factor, (hh, ww), _occupancy(i)) for i in rows), strict=True)
    x, t, r = np.stack(xs), np.stack(ts), np.stack(rs)
    axes = tuple(a for a, f in zip((2, 3), flip, strict=True) if f)
    if axes:
        b = len(rows)
        x = np.flip(x, axes)
        t = np.flip(t.reshape(b, n_m, hh, ww), axes).reshape(b, n_m, hh * ww)
        r = np.flip(r.reshape(b, n_m, hh, ww), axes).reshape(b, n_m, hh * ww)
    return (torch.as_tensor(np.ascontiguousarray(x)), torch.as_tensor(np.ascontiguousarray(t)),
            torch.as_tensor(np.ascontiguousarray(r)), torch.as_tensor(feats[rows], dtype=torch.float32))


def _occupancy(i):
    if occupancy is None:
        return None
    return occupancy[i, : shape[i][0], : shape[i][1]].astype(np.float32) / 255.0


def _pooled(i):
    m = maps[i].astype(np.float32) / float(factor * factor)
    return np.concatenate([m, 1.0 - m.sum(axis=0, keepdims=True)])[:, : shape[i][0], : shape[i][1]]


def predict(net, rows, size=64):
    net.eval()
    out = []
    by = np.argsort(shape[rows, 0] * shape[rows, 1], kind="stable") if bucket else np.arange(len(rows))
    with torch.no_grad():
        for s in range(0, len(rows), size):
            v = net(*batch(rows[by[s:s + size]])).numpy()
            out.append(v - v[:, :1])
    pred = np.empty((len(rows), n_m))
    pred[by] = np.concatenate(out)
    return pred


def epoch_batches(rows):
    """The training rows in batches: shuffled, or with "bucket" of like-sized maps (sorted by area
    with noise, so the batches differ from epoch to epoch) in shuffled order, each cropped to its
    largest map."""
    if not bucket:
        order = g.permutation(rows)
        return [order[s:s + BATCH] for s in range(0, len(order), BATCH)]
    area = shape[rows, 0] * shape[rows, 1] + g.uniform(-400.0, 400.0, len(rows))
    order = rows[np.argsort(area, kind="stable")]
    chunks = [order[s:s + BATCH] for s in range(0, len(order), BATCH)]
    return [chunks[k] for k in g.permutation(len(chunks))]


def report(rows, pred):
    m = mask[rows]
    out = {"decisions": len(rows), "pairs": int(m.sum()),
           "corr_teacher": float(np.corrcoef(pred[m], true_c[rows][m])[0, 1]),
           "corr_posterior": float(np.corrcoef(pred[m], post_c[rows][m])[0, 1])}
    c = costs[rows]
    best = np.nanmin(c, axis=1)
    idx = np.arange(len(rows))
    out["regret_reference"] = float(np.mean(c[:, 0] - best))
    out["regret_posterior"] = float(np.mean(c[idx, choice[rows]] - best))
    pv = np.where(m, pred, np.inf)
    k = np.argmin(pv, axis=1)
    for margin in MARGINS:
        pick = np.where(pv[idx, k] < -margin, k, 0)
        out[f"regret_m{margin:g}"] = float(np.mean(c[idx, pick] - best))
        out[f"departs_m{margin:g}"] = float(np.mean(pick != 0))
    return out


net = build_value_net(width, HIDDEN, seed, occupancy=with_occupancy)
f_tr = feats[tr][mask[tr] | (np.arange(n_m) == 0)[None]]
net.mu.copy_(torch.as_tensor(f_tr.mean(0), dtype=torch.float32))
net.sd.copy_(torch.as_tensor(f_tr.std(0) + 1e-6, dtype=torch.float32))
opt = torch.optim.Adam(net.parameters(), lr=1e-3, weight_decay=1e-5)
g = np.random.default_rng(seed)
y, mk, ch = torch.as_tensor(y_all, dtype=torch.float32), torch.as_tensor(mask), torch.as_tensor(choice)
# "weighted": the pairs the posterior finds better than the reference (its candidate departures) weigh 5
wt = torch.as_tensor(np.where(np.nan_to_num(label_d, nan=np.inf) < 0, 5.0, 1.0), dtype=torch.float32)
history, best = [], (np.inf, None, None)
began = time.perf_counter()
for epoch in range(1, epochs + 1):
    net.train()
    losses = []
    for rows in epoch_batches(tr):
        v = net(*batch(rows, tuple(bool(b) for b in g.integers(0, 2, 2))))
        dv = v - v[:, :1]
        mm = mk[rows]
        err = (dv - y[rows]) ** 2
        mse = ((err * wt[rows])[mm].sum() / wt[rows][mm].sum()) if weighted else err[mm].mean()
        logits = torch.where(mm | (torch.arange(n_m) == 0)[None], -dv, torch.tensor(-1e9))
        ce = torch.nn.functional.cross_entropy(logits, ch[rows])
        loss = mse if loss_kind == "mse" else ce if loss_kind == "ce" else ce + 0.1 * mse
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    val = report(va, predict(net, va))
    history.append({"epoch": epoch, "loss": float(np.mean(losses)), **val,
                    "seconds": time.perf_counter() - began})
    print(json.dumps({k: round(v, 3) if isinstance(v, float) else v for k, v in history[-1].items()
                      if not k.startswith("departs")}), flush=True)
    margin = min(MARGINS, key=lambda m: val[f"regret_m{m:g}"])
    if val[f"regret_m{margin:g}"] < best[0]:
        state = {k: t.clone() for k, t in net.state_dict().items()}
        best = (val[f"regret_m{margin:g}"], state, (epoch, margin))
net.load_state_dict(best[1])
epoch, margin = best[2]
result = {"data": paths, "occupancy": with_occupancy, "train_houses": f"<= {train_last}", "val_houses": f"{train_last + 1}-{val_last}",
          "test_houses": f"> {val_last}", "label": which, "loss": loss_kind, "clip": clip_arg, "width": width,
          "hidden": HIDDEN, "seed": seed, "epoch": epoch, "margin": margin, "history": history,
          "val": report(va, predict(net, va)), "test": report(te, predict(net, te))}
save_net(prefix + ".pt", net, {"width": width, "hidden": HIDDEN, "margin": float(margin), "factor": factor,
                               "occupancy": with_occupancy,
                               "made_by": "docs/results/scripts/distill_train.py " + " ".join(sys.argv[1:]),
                               "epoch": epoch, "label": which, "loss": loss_kind})
with open(prefix + ".json", "w") as f:
    json.dump(result, f, indent=1)
print("TEST", json.dumps({k: round(v, 3) for k, v in result["test"].items()}), "margin", margin,
      "epoch", epoch, flush=True)
