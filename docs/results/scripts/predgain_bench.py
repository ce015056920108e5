"""The predicted-information-gain rule (oi.explorers.predicted_gain) deployed, paired with
frontier-gain-nodes on the same houses and starts.

Usage: predgain_bench.py OUT.json SET HOUSES STARTS CONFIG [CONFIG ...]
  SET: "train" (generated training houses 101.., never seen by the net, which was trained on
       1-60; for choosing the setting) or "eval" (the evaluation houses of oi bench explorers)
  CONFIG: soft | hard:WALL_AT | oracle, optionally followed by "/predicted" (the early switch on
       the predicted gain; default the optimistic one), e.g. soft hard:0.5 soft/predicted.
       "oracle" is a ceiling, not a rule: the gain on the true map (each unknown pixel free with
       probability 1 or 0 as the hidden map says), what a perfect predictor would give.
Every episode is run by both the reference and every config; the JSON (written atomically) has
one row per episode and per config a paired summary (% shorter = mean of 1 - path / reference,
paired bootstrap 95% interval, seed 0), the total-path reduction, success, collisions and the
median seconds per episode (this machine's load varies: compare within a run)."""
import json
import os
import sys
import time

import numpy as np
import torch

from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.maps import evaluation_seeds
from oi.experiments.studies.explorers import paired_reduction
from oi.explorers.episode import run_episode
from oi.explorers.predicted_gain import PredictedGainExplorer, PredictedGainSettings
from oi.explorers.prediction import SHIPPED_NET, load_net
from oi.explorers.registry import make_explorer

torch.set_num_threads(1)
out_path, which, houses, starts = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
configs = sys.argv[5:]
if which not in ("train", "eval") or not configs:
    sys.exit(__doc__)


def settings_of(config: str) -> PredictedGainSettings:
    gain, _, switch = config.partition("/")
    wall_at = None if gain in ("soft", "oracle") else float(gain.split(":")[1])
    return PredictedGainSettings(wall_at=wall_at, switch=switch or "optimistic")


class OracleGain(PredictedGainExplorer):
    """The ceiling: the expected gain with the hidden map as the prediction (reads the truth)."""

    def free_probability(self, known):
        return 1.0 - np.asarray(self.env.world.plan.occupied, dtype=np.float64)


net = load_net()
seeds = list(range(101, 101 + houses)) if which == "train" else evaluation_seeds(houses)
rows = []
for h in seeds:
    env = ExplorationEnv(map_name=f"house-{h}", max_steps=10000)
    for start in range(starts):
        t = time.perf_counter()
        ref = run_episode(env, make_explorer("frontier-gain-nodes", env), seed=start)
        row = {"house": h, "start": start, "reference": ref.path_length, "reference_success": ref.success,
               "reference_collisions": ref.collisions, "reference_seconds": time.perf_counter() - t}
        for config in configs:
            t = time.perf_counter()
            kind = OracleGain if config.startswith("oracle") else PredictedGainExplorer
            explorer = kind(env, settings_of(config), net=net)
            res = run_episode(env, explorer, seed=start)
            row[config] = {"path": res.path_length, "success": res.success, "collisions": res.collisions,
                           "seconds": time.perf_counter() - t, "decisions": explorer.decisions}
        rows.append(row)
        print(h, start, ref.path_length, {c: row[c]["path"] for c in configs}, flush=True)
b = np.array([r["reference"] for r in rows])
summary = {}
for config in configs:
    o = np.array([r[config]["path"] for r in rows])
    d = 1.0 - o / b
    summary[config] = {
        "settings": settings_of(config).__dict__,
        "shorter_than_reference": paired_reduction(b, o, np.random.default_rng(0)),
        "standard_error": float(d.std(ddof=1) / np.sqrt(len(d))) if len(d) > 1 else None,
        "total_path_reduction": float(1.0 - o.sum() / b.sum()),
        "shorter_episodes": int((o < b).sum()), "longer_episodes": int((o > b).sum()),
        "success": sum(r[config]["success"] for r in rows),
        "collisions": sum(r[config]["collisions"] for r in rows),
        "seconds_per_episode": float(np.median([r[config]["seconds"] for r in rows])),
        "decisions_per_episode": float(np.mean([r[config]["decisions"] for r in rows])),
    }
summary["reference"] = {"success": sum(r["reference_success"] for r in rows),
                        "collisions": sum(r["reference_collisions"] for r in rows),
                        "seconds_per_episode": float(np.median([r["reference_seconds"] for r in rows]))}
report = {"command": " ".join(["predgain_bench.py", *sys.argv[1:]]), "set": which, "houses": seeds,
          "starts": starts, "net": str(SHIPPED_NET.name), "bootstrap_seed": 0, "summary": summary,
          "rows": rows}
print(json.dumps(summary, indent=1))
with open(out_path + ".tmp", "w") as fh:
    json.dump(report, fh, indent=1)
os.replace(out_path + ".tmp", out_path)
