"""Label the methods' targets (oi.explorers.methods) by the teacher at every decision of episodes on
training houses, under three behaviours: the reference (frontier-gain-nodes), the teacher itself,
and the reference with a random method at a quarter of the decisions (states off both paths).
With OPTIMISTIC (1), also the optimistic lookahead's costs (oi.explorers.methods.optimistic_costs)
and only the reference and teacher behaviours.
Usage: methods_label.py OUT.npz FIRST_SEED HOUSES [STARTS [OPTIMISTIC]]"""
import sys
import time

import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.episode import run_episode
from oi.explorers.methods import METHODS, MethodsExplorer, method_costs, optimistic_costs

out, first, houses = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
starts = int(sys.argv[4]) if len(sys.argv) > 4 else 1
optimistic = len(sys.argv) > 5 and sys.argv[5] == "1"
hyp: list[np.ndarray] = []
rng = np.random.default_rng(first)


def chooser(behaviour):
    def choose(explorer, view, moment):
        costs = method_costs(explorer.env, explorer.planner, view, moment, explorer.memo, 10.0)
        explorer.last_costs = costs
        if optimistic:
            hyp.append(optimistic_costs(explorer.env, explorer.planner, view, moment))
        if behaviour == "teacher":
            best = int(np.argmin(costs))
            return best if costs[best] < costs[0] else 0
        if behaviour == "mixed" and rng.random() < 0.25:
            return int(rng.integers(len(METHODS)))
        return 0
    return choose


feats, costs, episode, behaviour_of, paths = [], [], [], [], []
e = 0
for seed in range(first, first + houses):
    env = ExplorationEnv(map_name=f"house-{seed}", max_steps=10000)
    for start in range(starts):
        for b, behaviour in enumerate(("reference", "teacher", "mixed")):
            if optimistic and behaviour == "mixed":
                continue
            began = time.perf_counter()
            explorer = MethodsExplorer(env, chooser(behaviour))
            result = run_episode(env, explorer, seed=start)
            for f, _, c in explorer.log:
                feats.append(f)
                costs.append(c)
                episode.append(e)
                behaviour_of.append(b)
            paths.append((seed, start, b, result.path_length, result.success, result.collisions))
            print(seed, start, behaviour, result.path_length, result.success, result.collisions,
                  len(explorer.log), f"{time.perf_counter() - began:.1f}s", flush=True)
            e += 1
    np.savez(out, features=np.array(feats), costs=np.array(costs), episode=np.array(episode),
             behaviour=np.array(behaviour_of), paths=np.array(paths, dtype=np.float64),
             optimistic=np.array(hyp).reshape(-1, len(METHODS)))
