"""Gradient-boosted trees imitating the rooms posterior's cost differences (issue 13, a baseline for
oi.explorers.distilled): per method its 14 hand features and their difference from the reference's,
and window features of the pooled known map around its target (shares unknown, obstacle and free
within RADII coarse cells, distance to the map's edge, to the reference's target and to the robot,
the unknown total and the map's size), on distill_label.py data held out by house. Reports the
correlation with the posterior's and the teacher's differences (clipped to +-30) and the regret
(steps per decision over the cheapest method on the true house) at several margins, beside always
the reference and the posterior's own choice, for trees fitted to the posterior's differences and
to the teacher's. Needs lightgbm (pip install lightgbm; not a dependency of oi).
Usage: distill_gbm.py DATA.npz[,DATA2.npz..] TRAIN_LAST VAL_LAST [CLIP [TRAIN_UP_TO]]
(a DATA file with the suffix ":train" holds training houses only, whatever their numbers)"""
import sys

import lightgbm as lgb
import numpy as np

N_M = 7
CLIP = 30.0

RADII = (3, 6, 12, 24)
#: The trees' settings (the objective and leaves set per use).
PARAMS = {"learning_rate": 0.03, "min_data_in_leaf": 20, "bagging_fraction": 0.8, "bagging_freq": 1,
          "feature_fraction": 0.8, "verbose": -1, "seed": 0, "num_threads": 1}


def posterior_choice(mask, post_d):
    """Per decision the posterior's choice: the least mean difference among the methods of
    ``mask``, the reference (0) unless it is below 0."""
    src = np.where(mask, post_d, np.inf)
    src[:, 0] = 0
    ch = np.argmin(src, 1)
    return np.where(src[np.arange(len(ch)), ch] < 0, ch, 0)


def load(paths):
    parts = []
    for path in paths:  # the suffix ":train": every house of the file is a training house
        name, _, role = path.partition(":")
        part = dict(np.load(name))
        if role == "train":
            part["house"] = -np.abs(part["house"])
        parts.append(part)
    H = max(p["maps"].shape[2] for p in parts)
    W = max(p["maps"].shape[3] for p in parts)
    out = {k: [] for k in ("maps", "shape", "robot", "targets", "costs", "post", "feats", "house", "drawn",
                           "routes", "episode")}
    e0 = 0
    for p in parts:
        m = np.zeros((len(p["maps"]), 2, H, W), dtype=np.uint8)
        m[:, :, : p["maps"].shape[2], : p["maps"].shape[3]] = p["maps"]
        out["maps"].append(m)
        out["shape"].append(p["map_shape"])
        out["robot"].append(p["robot"])
        out["targets"].append(p["targets"])
        out["costs"].append(p["costs"])
        out["post"].append(p["posterior"])
        out["feats"].append(p["features"])
        out["house"].append(p["house"])
        out["drawn"].append(p["drawn"])
        out["episode"].append(p["episode"] + e0)
        e0 += int(p["episode"].max()) + 1 if len(p["episode"]) else 0
        ends = np.cumsum(p["route_lengths"])
        rc = np.split(p["route_cells"].astype(np.int64), ends[:-1])
        out["routes"].extend(rc)
    d = {k: (np.concatenate(v) if k != "routes" else v) for k, v in out.items()}
    n = len(d["costs"])
    d["routes"] = [d["routes"][i * N_M:(i + 1) * N_M] for i in range(n)]
    d["factor"] = int(parts[0]["factor"])
    return d


def labels(d):
    """(true Δ, posterior Δ, mask) per (decision, method): clipped differences from the reference;
    the mask: a target other than the reference's, finite labels, some drawn house."""
    c = d["costs"]
    with np.errstate(invalid="ignore"):
        pm = np.nanmean(d["post"], axis=1)
    true_d = np.clip(c - c[:, :1], -CLIP, CLIP)
    post_d = np.clip(pm - pm[:, :1], -CLIP, CLIP)
    t = d["targets"]
    same = (t[:, :, 0] == t[:, :1, 0]) & (t[:, :, 1] == t[:, :1, 1])
    mask = (t[:, :, 0] >= 0) & ~same & np.isfinite(true_d) & np.isfinite(post_d)
    mask[:, 0] = False
    return np.nan_to_num(true_d), np.nan_to_num(post_d), mask


def window_sums(a, r, c, R):
    """Sums of a[h, w] over the (2R+1)^2 window around (r, c) (clipped), via an integral image."""
    h, w = a.shape
    ii = np.zeros((h + 1, w + 1))
    ii[1:, 1:] = a.cumsum(0).cumsum(1)
    r0, r1 = np.clip(r - R, 0, h), np.clip(r + R + 1, 0, h)
    c0, c1 = np.clip(c - R, 0, w), np.clip(c + R + 1, 0, w)
    return ii[r1, c1] - ii[r0, c1] - ii[r1, c0] + ii[r0, c0]


def features(d):
    f = d["factor"]
    n = len(d["costs"])
    rows = []
    for i in range(n):
        h, w = d["shape"][i]
        m = d["maps"][i][:, :h, :w].astype(float) / (f * f)
        unk = 1.0 - m[0] - m[1]
        t = d["targets"][i] // f
        valid = d["targets"][i, :, 0] >= 0
        r, c = np.where(valid, t[:, 0], 0), np.where(valid, t[:, 1], 0)
        rr, rc = d["robot"][i] // f
        cols = []
        for R in RADII:
            area = window_sums(np.ones((h, w)), r, c, R)
            for ch in (unk, m[1], m[0]):
                cols.append(window_sums(ch, r, c, R) / area)
        edge = np.minimum.reduce([r, c, h - 1 - r, w - 1 - c]).astype(float)
        cols.append(edge)
        cols.append(np.hypot(r - r[0], c - c[0]))
        cols.append(np.hypot(r - rr, c - rc))
        cols.append(np.full(N_M, unk.sum()))
        cols.append(np.full(N_M, float(h * w)))
        mf = np.stack(cols, 1)  # M, G
        hf = d["feats"][i]
        x = np.concatenate([mf, mf - mf[:1], hf, hf - hf[:1], np.eye(N_M)], 1)
        rows.append(x)
    return np.stack(rows)  # n, M, D


if __name__ == "__main__":
    paths = sys.argv[1].split(",")
    train_last, val_last = int(sys.argv[2]), int(sys.argv[3])
    clip = float(sys.argv[4]) if len(sys.argv) > 4 else 10.0
    d = load(paths)
    td, pdl, mask = labels(d)
    X = features(d)
    house = d["house"]
    split = np.where(house <= train_last, 0, np.where(house <= val_last, 1, 2))
    c = d["costs"]
    best = np.nanmin(c, 1)
    ch = posterior_choice(mask, pdl)
    for label_name, Y in (("post", pdl), ("true", td)):
        tr = ((split == 0) & (house <= int(sys.argv[5]) if len(sys.argv) > 5 else split == 0))[:, None] & mask
        params = {**PARAMS, "objective": "regression", "num_leaves": 31}
        model = lgb.train(params, lgb.Dataset(X[tr], np.clip(Y[tr], -clip, clip)), num_boost_round=400)
        for s, name in ((1, "val"), (2, "test")):
            sel = np.flatnonzero(split == s)
            P = np.full((len(sel), N_M), np.inf)
            mm = mask[sel]
            P[mm] = model.predict(X[sel][mm])
            idx = np.arange(len(sel))
            k = np.argmin(P, 1)
            out = [f"ref {np.mean(c[sel, 0] - best[sel]):.3f}",
                   f"post {np.mean(c[sel, ch[sel]] - best[sel]):.3f}",
                   f"corr_post {np.corrcoef(P[mm], np.clip(pdl[sel][mm], -30, 30))[0, 1]:.3f}",
                   f"corr_true {np.corrcoef(P[mm], np.clip(td[sel][mm], -30, 30))[0, 1]:.3f}"]
            for mg in (0, 0.5, 1, 2, 3, 5):
                pk = np.where(P[idx, k] < -mg, k, 0)
                out.append(f"m{mg}: {np.mean(c[sel][idx, pk] - best[sel]):.3f}/{np.mean(pk != 0):.2f}")
            print(label_name, name, " ".join(out), flush=True)
