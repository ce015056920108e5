"""Can the methods' hand features imitate the posterior lookahead? (issue 13, offline)

Reads a results file of methods_posterior.py run with its features (OUT.json and
OUT_features.npz): per decision, every method's cost on each drawn house and on the true house,
and the 14 METHOD_FEATURES of every method. Fits a ridge regression, shared across methods, from a
method's features (and their difference to the reference's) to the posterior's mean cost
difference from the reference (clipped to +-30 steps), over the methods whose target is not the
reference's, holding out by house, and reports how well
it tracks the posterior and what its choices would cost on the true houses.
Usage: posterior_offline.py OUT.json [HELD_OUT_SHARE]
"""
import json
import sys

import numpy as np


def main() -> None:
    path = sys.argv[1]
    share = float(sys.argv[2]) if len(sys.argv) > 2 else 0.3
    rows = json.load(open(path))["rows"]
    feats = np.load(path.replace(".json", "_features.npz"))
    feats = [feats[f"arr_{i}"] for i in range(len(feats.files))]
    houses = sorted({r["house"] for r in rows})
    held = set(houses[int(len(houses) * (1 - share)):])
    X, y, group, true_d, dec_id = [], [], [], [], []
    decisions = []
    for row, F in zip(rows, feats):
        assert len(F) == len(row["decisions"]), (len(F), len(row["decisions"]))
        for f, d in zip(F, row["decisions"]):
            s = np.array(d["samples"], dtype=float)
            t = np.array(d["true"], dtype=float)
            mean = s.mean(axis=0)
            k = len(decisions)
            decisions.append((row["house"] in held, t, mean, d["chosen"]))
            for m in range(1, len(t)):
                if np.isnan(t[m]) or np.array_equal(f[m], f[0]):  # no target, or the reference's own
                    continue
                X.append(np.concatenate([f[m], f[m] - f[0], [1.0]]))
                y.append(np.clip(mean[m] - mean[0], -30, 30))
                true_d.append(np.clip(t[m] - t[0], -30, 30))
                group.append(row["house"] in held)
                dec_id.append((k, m))
    X, y, group, true_d = np.array(X), np.array(y), np.array(group), np.array(true_d)
    mu, sd = X[~group].mean(0), X[~group].std(0) + 1e-9
    sd[-1], mu[-1] = 1.0, 0.0
    Z = (X - mu) / sd
    out = {}
    for lam in (0.1, 1.0, 10.0, 100.0):
        A = Z[~group]
        w = np.linalg.solve(A.T @ A + lam * np.eye(A.shape[1]), A.T @ y[~group])
        pred = Z @ w
        corr_post = float(np.corrcoef(pred[group], y[group])[0, 1])
        corr_true = float(np.corrcoef(pred[group], true_d[group])[0, 1])
        # choices on held-out decisions: the method of least predicted difference, below -margin
        by_dec: dict[int, list[tuple[int, float]]] = {}
        for (k, m), p, g in zip(dec_id, pred, group):
            if g:
                by_dec.setdefault(k, []).append((m, p))
        for margin in (0.0, 2.0, 5.0):
            regret, regret_ref, regret_post, departs = [], [], [], 0
            for k, cands in by_dec.items():
                _, t, mean, chosen = decisions[k]
                best_true = np.nanmin(t)
                m, p = min(cands, key=lambda c: c[1])
                pick = m if p < -margin else 0
                departs += pick != 0
                regret.append(t[pick] - best_true)
                regret_ref.append(t[0] - best_true)
                regret_post.append(t[chosen] - best_true)
            out[f"lambda {lam}, margin {margin}"] = {
                "corr_with_posterior": round(corr_post, 3), "corr_with_truth": round(corr_true, 3),
                "regret": round(float(np.mean(regret)), 3), "regret_reference": round(float(np.mean(regret_ref)), 3),
                "regret_posterior": round(float(np.mean(regret_post)), 3),
                "departs": round(departs / len(by_dec), 3), "decisions": len(by_dec)}
    for k, v in out.items():
        print(k, v)
    print("posterior vs truth corr (held out):", round(float(np.corrcoef(y[group], true_d[group])[0, 1]), 3),
          "train pairs", int((~group).sum()), "held-out pairs", int(group.sum()), "held-out houses", sorted(held))


if __name__ == "__main__":
    main()
