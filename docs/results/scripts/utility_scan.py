"""frontier-gain-nodes with other utility forms (gain^a / d, gain exp(-lambda d), gain / (d + d0)) on training houses, paired with gain / distance. Usage: utility_scan.py HOUSES [START]"""
import sys, time, numpy as np
import oi.planning.targets as T
from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.episode import run_episode
from oi.explorers.utility import UtilityExplorer
from oi.planning.targets import SelectionRule

FORMS = {}
def form(name, fn):
    FORMS[name] = fn; T.UTILITIES[name] = name
for a in (0.5, 0.75, 1.25, 1.5, 2.0):
    form(f"pow{a}", lambda t, p, a=a: np.power(t.gain, a) / np.maximum(t.distance, 1e-9))
for lam in (0.05, 0.1, 0.2, 0.4, 0.8):
    form(f"exp{lam}", lambda t, p, lam=lam: t.gain * np.exp(-lam * t.distance))
for d0 in (0.5, 1.0, 2.0, 4.0):
    form(f"off{d0}", lambda t, p, d0=d0: t.gain / (t.distance + d0))
orig = T.utility
def patched(targets, name, cost_per_m=0.5):
    return FORMS[name](targets, cost_per_m) if name in FORMS else orig(targets, name, cost_per_m)
T.utility = patched

seeds = list(range(1, int(sys.argv[1]) + 1)) if "," not in sys.argv[1] else [int(s) for s in sys.argv[1].split(",")]
start = int(sys.argv[2]) if len(sys.argv) > 2 else 0
names = ["gain_per_distance", *FORMS]
rules = {n: SelectionRule(n, switch_fraction=0.5, switch_below_pixels=16, candidates="frontier_nodes") for n in names}
paths = {n: [] for n in names}
t0 = time.time()
for seed in seeds:
    env = ExplorationEnv(map_name=f"house-{seed}", max_steps=10000)
    for n, rule in rules.items():
        r = run_episode(env, UtilityExplorer(env, rule), seed=start)
        paths[n].append(r.path_length if r.success else np.nan)
ref = np.array(paths["gain_per_distance"])
for n in names:
    p = np.array(paths[n]); red = 1 - p / ref
    print(f"{n:20s} {100*np.nanmean(red):+6.2f}% se {100*np.nanstd(red)/np.sqrt(len(red)):.2f} total {100*(1-np.nansum(p)/np.nansum(ref)):+6.2f}% fail {np.isnan(p).sum()}")
print(f"{time.time()-t0:.0f} s")
