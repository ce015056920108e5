"""frontier-gain-nodes with other early switches (fraction x floor) on training houses, paired with (0.5, 16). Usage: nodes_switch_scan.py HOUSES"""
import itertools, numpy as np, sys
from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.episode import run_episode
from oi.explorers.utility import UtilityExplorer
from oi.planning.targets import SelectionRule, FRONTIER_NODES_RULE
seeds = [int(s) for s in sys.argv[1].split(",")] if "," in sys.argv[1] else list(range(1, int(sys.argv[1]) + 1))
variants = {(fr, below): SelectionRule("gain_per_distance", switch_fraction=fr, switch_below_pixels=below, candidates="frontier_nodes")
            for fr, below in itertools.product([0.3, 0.5, 0.7], [0, 16, 32, 64])}
paths = {key: [] for key in variants}
for seed in seeds:
    env = ExplorationEnv(map_name=f"house-{seed}", max_steps=10000)
    for key, rule in variants.items():
        r = run_episode(env, UtilityExplorer(env, rule), seed=0)
        paths[key].append(r.path_length if r.success else np.nan)
ref = np.array(paths[(0.5, 16)])
for key, p in paths.items():
    p = np.array(p); red = 1 - p / ref
    print(key, f"{100*np.nanmean(red):+.2f}% se {100*np.nanstd(red)/np.sqrt(len(red)):.2f}", np.isnan(p).sum())
