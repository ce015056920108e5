"""Optimistic lookahead, a lookahead that does not read the true map: at each decision simulate
each method's target, then the reference, on a hypothetical world (unknown space inside the known
map's bounding box, grown by MARGIN pixels, taken as free; outside it walls) to 95% of that
world's free area.  Prints how the simulated cost differences correlate with the teacher's
(true-map) ones on the reference's decisions, and the regret of choosing by them.
Usage: methods_optimistic.py FIRST_SEED END_SEED MARGIN   (training houses)
The deployed version (docs/explorers.md) chose argmin of hyp_costs at every decision through
oi.explorers.methods.MethodsExplorer on the evaluation houses."""
import numpy as np, sys, math
from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.episode import run_episode
from oi.explorers.methods import MethodsExplorer, method_costs, METHOD_FEATURES, METHODS, METHOD_RULE
from oi.explorers.rollout import RolloutStart, TERMINATED
from oi.planning.kernels import pose_unsafe
from oi.planning.targets import plan_route

def hyp_costs(env, planner, view, moment, margin=int(sys.argv[3]), bound=3000):
    start = RolloutStart(env, planner, METHOD_RULE, view)
    fr = start.frame
    known = fr.known
    fv, uv = view.free_value, view.unknown_value
    obstacle = (known != fv) & (known != uv)
    p = fr.pad
    inner = np.zeros_like(obstacle); inner[p:-p, p:-p] = True
    obs_in = obstacle & inner
    rows, cols = np.nonzero(obs_in | ((known == fv) & inner))
    r0, r1, c0, c1 = rows.min() - margin, rows.max() + margin + 1, cols.min() - margin, cols.max() + margin + 1
    box = np.zeros_like(obstacle); box[max(r0, p):min(r1, known.shape[0]-p), max(c0, p):min(c1, known.shape[1]-p)] = True
    hyp = known.copy()
    hyp[(known == uv) & box] = fv
    occupied = ~(hyp == fv)
    start.occupied = np.ascontiguousarray(occupied)
    start.pose_free = np.ascontiguousarray(~pose_unsafe(hyp, fv, fr.trail, fr.half_widths))
    seen = int((known == fv).sum())
    start.scalars[3] = seen
    start.reachable = int((hyp == fv).sum())
    out = np.full(len(METHODS), np.nan)
    done = {}
    for k, t in enumerate(moment.targets):
        if t is None: continue
        if t[:2] not in done:
            route = plan_route(view, t[:2], t[2])
            res = start.begin(route).run(float(bound))
            done[t[:2]] = float(res.steps) if res.status == TERMINATED else float(bound)
        out[k] = done[t[:2]]
    return out

rows = []
def chooser(explorer, view, moment):
    c = method_costs(explorer.env, explorer.planner, view, moment, explorer.memo, 10.0)
    h = hyp_costs(explorer.env, explorer.planner, view, moment)
    rows.append((c, h, moment.features[:, METHOD_FEATURES.index("tour_m")], moment.features[:, 0]))
    return 0
for seed in range(int(sys.argv[1]), int(sys.argv[2])):
    env = ExplorationEnv(map_name=f"house-{seed}", max_steps=10000)
    run_episode(env, MethodsExplorer(env, chooser), seed=0)
    print(seed, len(rows), flush=True)
c = np.array([r[0] for r in rows]); kr = np.array([r[1] for r in rows]); tm = np.array([r[2] for r in rows]); rm = np.array([r[3] for r in rows])
ok = np.isfinite(c) & np.isfinite(kr) & np.isfinite(c[:, :1])
dc = np.clip((c - c[:, :1]), -30, 30)
for name, x in (("hyp_rest", kr * 0.5), ("tour_m", tm), ("route_m", rm)):
    dx = x - x[:, :1]
    m = ok.copy(); m[:, 0] = False
    m &= np.isfinite(dx)
    print(name, "corr with cost diff", np.corrcoef(dx[m], dc[m])[0, 1])
best = np.where(np.isfinite(c), c, np.inf).min(1)
for margin_steps in (0, 2, 5, 10):
    pick = np.where(np.isfinite(kr), kr, np.inf).argmin(1)
    pick = np.where(kr[np.arange(len(kr)), pick] < kr[:, 0] - margin_steps, pick, 0)
    cc = c[np.arange(len(c)), pick]
    print("margin", margin_steps, "regret ref", np.mean(c[:, 0] - best), "regret hyp-lookahead", np.mean(np.where(np.isfinite(cc), cc, c[:, 0]) - best), "departs", (pick != 0).mean())
