"""How well the predicted gain estimates the true gain, offline: at every decision of
frontier-gain-nodes (start 0) on training houses FIRST..LAST-1, for every target, the optimistic
gain, the soft and hard (0.5) predicted gains and the true gain (the expected gain with the hidden
map as the prediction: the free pixels a scan from the target would newly see). Per decision
(with at least 2 targets): Spearman correlation with the true gain and of gain / distance with the
true gain / distance, whether the estimate's best target by gain / distance is the true one, and
the mean absolute error over targets (pixels).
Usage: predgain_quality.py OUT.json FIRST LAST"""
import json
import os
import sys

import numpy as np
import torch

from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.episode import run_episode
from oi.explorers.predicted_gain import PredictedGainExplorer, PredictedGainSettings
from oi.explorers.prediction import load_net
from oi.explorers.utility import RULES, UtilityExplorer

torch.set_num_threads(1)
out_path, first, last = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
net = load_net()
ESTIMATES = ("optimistic", "soft", "hard:0.5")


def ranks(x: np.ndarray) -> np.ndarray:
    order = np.argsort(x, kind="stable")
    r = np.empty(len(x))
    r[order] = np.arange(len(x))
    for v in np.unique(x):  # average ranks of ties
        r[x == v] = r[x == v].mean()
    return r


def spearman(a: np.ndarray, b: np.ndarray) -> float:
    ra, rb = ranks(a), ranks(b)
    if ra.std() == 0 or rb.std() == 0:
        return float("nan")
    return float(np.corrcoef(ra, rb)[0, 1])


records = {k: {"corr_gain": [], "corr_value": [], "same_best": [], "abs_error": []} for k in ESTIMATES}
class Probe(UtilityExplorer):
    """frontier-gain-nodes, recording every decision's estimates before choosing as it does."""

    def __init__(self, env, soft, hard):
        super().__init__(env, RULES["frontier-gain-nodes"])
        self.soft, self.hard = soft, hard

    def choose(self, view):
        targets = self.planner.targets(view, self.rule.candidates)
        if len(targets) >= 2:
            soft, hard = self.soft, self.hard
            truth_prob = 1.0 - np.asarray(self.env.world.plan.occupied, dtype=np.float64)
            true = soft.predicted_gains(view, targets.cells, truth_prob)
            est = {"optimistic": targets.gain_pixels.astype(np.float64),
                   "soft": soft.predicted_gains(view, targets.cells, soft.free_probability(view.known)),
                   "hard:0.5": hard.predicted_gains(view, targets.cells, hard.free_probability(view.known))}
            d = np.maximum(targets.distance, 1e-9)
            for k, g in est.items():
                records[k]["corr_gain"].append(spearman(g, true))
                records[k]["corr_value"].append(spearman(g / d, true / d))
                records[k]["same_best"].append(bool(np.argmax(g / d) == np.argmax(true / d)))
                records[k]["abs_error"].append(float(np.abs(g - true).mean()))
        return super().choose(view)


for h in range(first, last):
    env = ExplorationEnv(map_name=f"house-{h}", max_steps=10000)
    soft = PredictedGainExplorer(env, PredictedGainSettings(), net=net)
    hard = PredictedGainExplorer(env, PredictedGainSettings(wall_at=0.5), net=net)
    run_episode(env, Probe(env, soft, hard), seed=0)
    print(h, len(records["soft"]["same_best"]), flush=True)
summary = {k: {m: float(np.nanmean(v)) for m, v in rec.items()} | {"decisions": len(rec["same_best"])}
           for k, rec in records.items()}
print(json.dumps(summary, indent=1))
with open(out_path + ".tmp", "w") as fh:
    json.dump({"command": " ".join(["predgain_quality.py", *sys.argv[1:]]), "summary": summary}, fh, indent=1)
os.replace(out_path + ".tmp", out_path)
