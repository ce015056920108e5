"""Direct policy search over the methods: augmented random search (Mania et al. 2018, ARS V1-t) of the
linear chooser's weights (oi.explorers.linear_methods) on the path length to 95% coverage itself.

Objective of weights w on a batch of training episodes (generated houses, not evaluation houses):
the mean over the episodes of path / path of frontier-gain-nodes on the same episode - 1 (the
reference's path precomputed once per episode); an episode that fails (not 95% within 3 x the
reference's steps + 100, or the explorer stops short) or collides adds PENALTY. The reward is minus
that. Each iteration draws a fresh batch from the pool, DIRECTIONS Gaussian directions d, runs
w + nu d and w - nu d on the same episodes, keeps the TOP directions by max(r+, r-) and steps
w += alpha / (TOP sigma_R) sum (r+ - r-) d, sigma_R the std of the kept 2 x TOP rewards. w starts
at the reference (reference_weights: 1 on is_reference) and the search runs on phi / scale, scale
the std of phi's columns over the reference's decisions of the first SCALE_EPISODES pool episodes
(is_reference: 1). nu is calibrated so that a perturbation of the start departs from the reference
at about DEPART of the decisions (on those same decisions); alpha = nu / 4.
Every iteration logs the current w's objective on its batch; every VALIDATE_EVERY iterations
the current w is run on a fixed validation set of training episodes (houses 5001-5024, start 0),
and the best of those is kept as the best-on-training w.
Everything is drawn from one seed (argument SEED).
Usage: methods_ars.py OUT_PREFIX SEED ITERATIONS BUDGET_MINUTES
Writes OUT_PREFIX.json (log, rewritten atomically each iteration), OUT_PREFIX_final.npz and
OUT_PREFIX_best.npz (weights files of oi.explorers.linear_methods)."""
import json
import os
import sys
import time

import numpy as np
import torch

from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.episode import run_episode
from oi.explorers.linear_methods import (
    PHI_NAMES,
    PHI_SIZE,
    linear_chooser,
    reference_weights,
    save_weights,
    view_phi,
)
from oi.explorers.methods import METHOD_FEATURES, MethodsExplorer
from oi.explorers.registry import make_explorer

torch.set_num_threads(1)
prefix, seed, iterations, budget = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]) * 60
DIRECTIONS, TOP, BATCH = 8, 4, 24
if os.environ.get("ARS_SMOKE"):  # a quick check of the script
    DIRECTIONS, TOP, BATCH = 2, 1, 2
POOL_HOUSES, POOL_STARTS = range(1, 401), range(5)
VALIDATION = [(h, 0) for h in range(5001, 5025)]
VALIDATE_EVERY = 5
SCALE_EPISODES = 16
if os.environ.get("ARS_SMOKE"):
    VALIDATION, VALIDATE_EVERY, SCALE_EPISODES = VALIDATION[:2], 1, 2
DEPART = 0.08
PENALTY = 1.0
MAX_STEPS = 10000
IS_REF = METHOD_FEATURES.index("is_reference")
rng = np.random.default_rng(seed)
began = time.perf_counter()
references: dict[tuple[int, int], tuple[float, int]] = {}
envs: dict[int, ExplorationEnv] = {}


def env_of(house):
    if house not in envs:
        if len(envs) > 64:
            envs.clear()
        envs[house] = ExplorationEnv(map_name=f"house-{house}", max_steps=MAX_STEPS)
    return envs[house]


def reference(episode):
    if episode not in references:
        r = run_episode(env_of(episode[0]), make_explorer("frontier-gain-nodes", env_of(episode[0])),
                        seed=episode[1])
        assert r.success and r.collisions == 0, (episode, r)
        references[episode] = (r.path_length, r.steps)
    return references[episode]


class Capped:
    """The explorer, stopped (done) after ``cap`` steps."""

    def __init__(self, explorer, cap):
        self.explorer, self.cap, self.calls, self.done = explorer, cap, 0, False

    def __call__(self, obs, info):
        self.calls += 1
        action = self.explorer(obs, info)
        self.done = bool(getattr(self.explorer, "done", False)) or self.calls > self.cap
        return action


def objective(theta, episodes):
    """(mean relative excess with penalties, failures, collisions, departure share)."""
    chooser = linear_chooser(theta, scale)  # scores phi / scale . theta
    rel, fails, hits, departs, decisions = [], 0, 0, 0, 0
    for ep in episodes:
        ref_path, ref_steps = reference(ep)
        env = env_of(ep[0])
        explorer = MethodsExplorer(env, chooser)
        r = run_episode(env, Capped(explorer, 3 * ref_steps + 100), seed=ep[1])
        x = r.path_length / ref_path - 1.0
        if not r.success:
            x, fails = x + PENALTY, fails + 1
        if r.collisions:
            x, hits = x + PENALTY, hits + 1
        rel.append(x)
        departs += sum(1 for f, k, _ in explorer.log if f[k, IS_REF] < 0.5)  # another target
        decisions += len(explorer.log)
    return float(np.mean(rel)), fails, hits, departs / max(decisions, 1)


# the scale of phi, and the rows seen, on the reference's decisions
pool = [(h, s) for h in POOL_HOUSES for s in POOL_STARTS]
order = rng.permutation(len(pool))
scale_eps = [pool[i] for i in order[:SCALE_EPISODES]]
rows = []
for ep in scale_eps:
    env = env_of(ep[0])

    def record(explorer, view, moment):
        rows.append((view_phi(explorer, view, moment), np.array([t is not None for t in moment.targets])))
        return 0
    run_episode(env, MethodsExplorer(env, record), seed=ep[1])
stacked = np.concatenate([p[m] for p, m in rows])
scale = np.maximum(stacked.std(axis=0), 1e-3)
scale[0] = 1.0
z_rows = [(p / scale, m) for p, m in rows]
theta = reference_weights()  # on phi / scale
probe = rng.standard_normal((32, PHI_SIZE))


def depart_rate(th):
    n = d = 0
    for z, m in z_rows:
        s = z @ th
        s[~m] = -np.inf
        d += int(z[int(np.argmax(s)), 0] < 0.5)  # another target than the reference's
        n += 1
    return d / n


grid = [0.005, 0.01, 0.02, 0.03, 0.05, 0.08, 0.12, 0.2]
rates = {nu: float(np.median([depart_rate(theta + nu * p) for p in probe])) for nu in grid}
nu = min(grid, key=lambda v: abs(rates[v] - DEPART))
alpha = nu / 4
print(f"{len(z_rows)} decisions for the scale; departure rate by nu {rates}; nu {nu}", flush=True)

log = {"seed": seed, "directions": DIRECTIONS, "top": TOP, "batch": BATCH, "nu": nu, "alpha": alpha,
       "depart_target": DEPART, "depart_by_nu": {str(k): v for k, v in rates.items()}, "penalty": PENALTY,
       "pool": "training houses 1-400 x starts 0-4", "validation": "training houses 5001-5024, start 0",
       "scale_episodes": scale_eps, "phi_names": list(PHI_NAMES), "scale": scale.tolist(), "iterations": []}
val0 = objective(theta, VALIDATION)
log["validation_start"] = val0
best_val, best_theta, best_iter = val0[0], theta.copy(), 0
print("validation at the reference", val0, flush=True)


def write_log():
    tmp = f"{prefix}.json.tmp"
    with open(tmp, "w") as fh:
        json.dump(log, fh, indent=1)
    os.replace(tmp, f"{prefix}.json")


for it in range(1, iterations + 1):
    if time.perf_counter() - began > budget:
        print("budget spent", flush=True)
        break
    t0 = time.perf_counter()
    batch = [pool[i] for i in rng.choice(len(pool), BATCH, replace=False)]
    current = objective(theta, batch)
    deltas = rng.standard_normal((DIRECTIONS, PHI_SIZE))
    plus, minus, dep = [], [], []
    for d in deltas:
        p = objective(theta + nu * d, batch)
        m = objective(theta - nu * d, batch)
        plus.append(-p[0])
        minus.append(-m[0])
        dep += [p[3], m[3]]
    plus_a, minus_a = np.array(plus), np.array(minus)
    top = np.argsort(-np.maximum(plus_a, minus_a))[:TOP]
    sigma = float(np.concatenate([plus_a[top], minus_a[top]]).std())
    step = (plus_a[top] - minus_a[top]) @ deltas[top]
    if sigma > 1e-12:
        theta = theta + alpha / (TOP * sigma) * step
    entry = {"iteration": it, "batch_objective_current": current[0], "batch_fails": current[1],
             "batch_collisions": current[2], "batch_depart": current[3],
             "perturbed_depart": float(np.mean(dep)),
             "reward_plus": plus, "reward_minus": minus, "sigma_R": sigma,
             "theta_norm_off_reference": float(np.linalg.norm(theta - reference_weights())),
             "seconds": time.perf_counter() - t0, "batch": batch}
    if it % VALIDATE_EVERY == 0:
        val = objective(theta, VALIDATION)
        entry["validation"] = val
        if val[0] < best_val:
            best_val, best_theta, best_iter = val[0], theta.copy(), it
            save_weights(f"{prefix}_best.npz", best_theta, scale)
    log["iterations"].append(entry)
    log["theta"] = theta.tolist()
    log["best_iteration"], log["best_validation"] = best_iter, best_val
    save_weights(f"{prefix}_final.npz", theta, scale)
    write_log()
    print(it, f"current {current[0]:+.4f} (fails {current[1]}, depart {current[3]:.3f})",
          f"perturbed depart {np.mean(dep):.3f} sigma {sigma:.4f}", entry.get("validation", ""),
          f"{entry['seconds']:.0f}s", flush=True)
val = objective(theta, VALIDATION)
log["validation_final"] = val
if val[0] < best_val:
    best_val, best_theta, best_iter = val[0], theta.copy(), len(log["iterations"])
log["best_iteration"], log["best_validation"] = best_iter, best_val
save_weights(f"{prefix}_best.npz", best_theta, scale)
save_weights(f"{prefix}_final.npz", theta, scale)
log["seconds"] = time.perf_counter() - began
write_log()
print("final validation", val, "best", best_iter, best_val, flush=True)
