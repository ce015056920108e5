"""The optimistic lookahead over the methods when the house's box is known (issue 13, a control
for oi.explorers.posterior's 'rooms' level, which knows the outline).

At each decision: simulate every method's target and then the reference on the known map with
every unknown pixel inside the map's box free (the raster's obstacle border kept as walls), take
the cheapest (ties: the reference). Usage: methods_box.py OUT.json HOUSES STARTS
"""
import sys
import time

import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.floorplan import DEFAULT_BORDER
from oi.envs.exploration.maps import evaluation_seeds
from oi.experiments.studies.explorers import paired_reduction
from oi.explorers.episode import run_episode
from oi.explorers.methods import METHOD_RULE, MethodsExplorer, imagined_costs
from oi.explorers.registry import make_explorer
from oi.explorers.rollout import RolloutStart
from oi.utils.atomic import write_json


def box_chooser(explorer, view, moment):
    start = RolloutStart(explorer.env, explorer.planner, METHOD_RULE, view)
    known, p, free, unknown = start.frame.known, start.frame.pad, view.free_value, view.unknown_value
    wall = next(v for v in (0, 1, 2) if v not in (free, unknown))
    world = np.full(known.shape, wall, dtype=known.dtype)
    b = p + DEFAULT_BORDER
    inner = known[b:-b, b:-b]
    world[b:-b, b:-b] = np.where(inner == unknown, free, inner)
    costs = imagined_costs(start, view, moment, world, int((world == free).sum()), 3000)
    costs = np.where(np.isfinite(costs), costs, np.inf)
    best = int(np.argmin(costs))
    return best if costs[best] < costs[0] else 0


def main() -> None:
    out_path, houses, starts = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    rows = []
    for h in evaluation_seeds(houses):
        env = ExplorationEnv(map_name=f"house-{h}", max_steps=10000)
        for start in range(starts):
            ref = run_episode(env, make_explorer("frontier-gain-nodes", env), seed=start)
            t = time.perf_counter()
            res = run_episode(env, MethodsExplorer(env, box_chooser), seed=start)
            rows.append({"house": h, "start": start, "reference": ref.path_length, "path": res.path_length,
                         "success": bool(res.success), "collisions": int(res.collisions),
                         "seconds": time.perf_counter() - t})
            print(h, start, ref.path_length, res.path_length, res.success, res.collisions, flush=True)
    ok = [x for x in rows if x["success"]]
    summary = {"episodes": len(rows), "success": len(ok) / len(rows),
               "collisions": sum(x["collisions"] for x in rows),
               "reduction": paired_reduction(np.array([x["reference"] for x in ok]),
                                             np.array([x["path"] for x in ok]), np.random.default_rng(0))}
    write_json(out_path, {"summary": summary, "rows": rows})
    print(summary)


if __name__ == "__main__":
    main()
