"""The methods teacher against frontier-gain-nodes on the first large houses (one start each).
Usage: methods_large.py HOUSES"""
import sys
import tempfile
import time

import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.experiments.studies.explorers import write_large_houses
from oi.explorers.episode import run_episode
from oi.explorers.methods import MethodsExplorer, teacher_chooser
from oi.explorers.registry import make_explorer

red = []
with tempfile.TemporaryDirectory() as tmp:
    for path in write_large_houses(tmp, int(sys.argv[1])):
        env = ExplorationEnv(map_name=str(path), max_steps=10000)
        ref = run_episode(env, make_explorer("frontier-gain-nodes", env), seed=0)
        began = time.perf_counter()
        got = run_episode(env, MethodsExplorer(env, teacher_chooser()), seed=0)
        red.append(1 - got.path_length / ref.path_length)
        print(path.stem, ref.path_length, got.path_length, got.success, got.collisions,
              f"{time.perf_counter() - began:.0f}s", flush=True)
print("mean shorter", np.mean(red), "se", np.std(red) / np.sqrt(len(red)))
