"""The methods teacher against frontier-gain-nodes at another coverage threshold. Usage: methods_threshold.py THRESHOLD HOUSES"""
import sys, time, numpy as np
from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.maps import evaluation_seeds
from oi.explorers.episode import run_episode
from oi.explorers.methods import MethodsExplorer, teacher_chooser
from oi.explorers.registry import make_explorer
thr = float(sys.argv[1]); n = int(sys.argv[2])
red = []
for h in evaluation_seeds(n):
    env = ExplorationEnv(map_name=f"house-{h}", max_steps=10000, coverage_threshold=thr)
    r = run_episode(env, make_explorer("frontier-gain-nodes", env), seed=0)
    t = run_episode(env, MethodsExplorer(env, teacher_chooser()), seed=0)
    red.append(1 - t.path_length / r.path_length)
    print(h, thr, r.path_length, r.success, t.path_length, t.success, t.collisions, flush=True)
print("mean", np.mean(red), "se", np.std(red) / np.sqrt(len(red)))
