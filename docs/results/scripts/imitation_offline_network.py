"""Offline: the scored-heads network trained with each policy target on the training episodes,
measured on held-out episodes (decision regret against always-option-1's, departure AUC).
Usage: offline_network.py OUT.json RANKING FOLDER [FOLDER...]"""
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch
from sklearn.metrics import roc_auc_score

from oi.agents.deep.imitation import ImitationLoss
from oi.runners.imitation import ImitationConfig, _new_model, batch_of, fit, imitation_figures
from oi.runners.imitation_data import read_dataset

torch.set_num_threads(1)
out_path, ranking, folders = sys.argv[1], sys.argv[2], [Path(f) for f in sys.argv[3:]]
rows, episodes = read_dataset(folders)
held_eps = set()
for folder in folders:
    mine = [i for i, e in enumerate(episodes) if Path(e["shard"]).parent == folder]
    held_eps |= set(mine[len(mine) - max(1, len(mine) // 4):])
held = np.isin(rows["episode"], sorted(held_eps))
train = {k: v[~held] for k, v in rows.items()}
test = {k: v[held] for k, v in rows.items()}
K = 4
variants = {
    "hard": ImitationLoss(value_coef=0.1),
    "soft_tau1": ImitationLoss(target="soft", temperature=1.0, value_coef=0.1),
    "soft_tau3": ImitationLoss(target="soft", temperature=3.0, value_coef=0.1),
    "value_tau2": ImitationLoss(target="value", temperature=2.0, value_coef=0.1),
    "value_tau2_dep5": ImitationLoss(target="value", temperature=2.0, value_coef=0.1, departure_weight=5.0),
}
import os
EPOCHS = int(os.environ.get("EPOCHS", "20"))
if os.environ.get("VARIANTS"):
    variants = {k: variants[k] for k in os.environ["VARIANTS"].split(",")}
variants.update({"value_tau2": ImitationLoss(target="value", temperature=2.0, value_coef=0.1)}
                if "value_tau2" in variants else {})
results = {"train_states": int(len(train["kind"])), "held_states": int(len(test["kind"])),
           "held_episodes": sorted(int(e) for e in held_eps), "episodes": len(episodes)}


def auc(model, data):
    dec = data["running"] < 0
    with torch.no_grad():
        b = batch_of(data, np.flatnonzero(dec))
        logits = model(b.observation, b.features).logits[:, :K].numpy()
    costs = np.where(data["available"][dec, :K], data["costs"][dec, :K], np.inf)
    departs = costs.min(1) < costs[:, 0] - 2.0
    avail = data["available"][dec, 1:K]
    score = np.where(avail, logits[:, 1:], -np.inf).max(1) - logits[:, 0]
    score = np.where(np.isfinite(score), score, -1e9)
    return float(roc_auc_score(departs, score)) if 0 < departs.sum() < len(departs) else float("nan")


for name, loss in variants.items():
    config = ImitationConfig(ranking=ranking, seed=1234, epochs=EPOCHS, loss=loss)
    model = _new_model(config, config.run_config())
    began = time.perf_counter()
    fit(model, train, loss, epochs=EPOCHS, batch_size=64, learning_rate=1e-3, seed=1234000)
    model.eval()
    results[name] = {"train": imitation_figures(model, train, loss), "held": imitation_figures(model, test, loss),
                     "train_departure_auc": auc(model, train), "held_departure_auc": auc(model, test),
                     "seconds": time.perf_counter() - began}
    h = results[name]["held"]
    print(name, f"held regret {h['regret_steps']:.3f} (option 1 {h['first_option_regret_steps']:.3f}) departs "
          f"{h['departures']:.3f} AUC {results[name]['held_departure_auc']:.3f} "
          f"(train {results[name]['train_departure_auc']:.3f}, regret {results[name]['train']['regret_steps']:.3f})",
          flush=True)
    Path(out_path).write_text(json.dumps(results, indent=1))
