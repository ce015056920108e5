"""How far must a lookahead see past the known map to beat the reference? (issue 13)

The teacher over the methods (``teacher-methods``) simulates each method's target, then the
reference, on the TRUE map, and is about 15% shorter than ``frontier-gain-nodes``. The optimistic
lookahead, which sees nothing past the known map (unknown space inside the grown bounding box
taken as free), is about 5% longer. This script deploys the same argmin chooser on worlds in
between: the true map revealed within R metres of the known pixels (straight-line distance),
unknown space past that optimistic (free inside the known-plus-revealed bounding box grown by
1 m, walls outside), 95% of that world's free area the threshold. R = inf is the teacher.

Usage: methods_foresight.py OUT.json HOUSES STARTS R [R ...]     (R in metres, or inf)
HOUSES: the first HOUSES evaluation houses, or largeN for the first N large houses (those of
`oi bench explorers --large-houses N`).
An R written pR (e.g. p2) reveals the band with the shipped map predictor's guess instead of the
true map (oi.explorers.prediction: a coarse cell is a wall where its predicted occupied share is
at least 0.5), and the threshold is 95% of the free region that holds the robot: a lookahead
that reads no hidden map.
Writes per (R, house, start): the reference's path, the chooser's path, success, collisions,
seconds; and per R the paired reduction with a bootstrap 95% CI (oi.experiments.studies.explorers).
The chooser is oi.explorers.foresight.foresight_chooser (scipy: the `deep` extra).
"""
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.maps import evaluation_seeds
from oi.experiments.studies.explorers import paired_reduction, write_large_houses
from oi.explorers.episode import run_episode
from oi.explorers.foresight import foresight_chooser
from oi.explorers.methods import (
    METHODS,
    MethodsExplorer,
    teacher_chooser,
)
from oi.explorers.prediction import load_net
from oi.explorers.registry import make_explorer
from oi.utils.atomic import write_json


def main() -> None:
    out_path, houses, starts = sys.argv[1], sys.argv[2], int(sys.argv[3])
    tmp = tempfile.TemporaryDirectory()
    if houses.startswith("large"):
        maps = [str(path) for path in write_large_houses(tmp.name, int(houses[5:]))]
    else:
        maps = [f"house-{h}" for h in evaluation_seeds(int(houses))]
    radii = sys.argv[4:]
    net = load_net() if any(r.startswith("p") for r in radii) else None
    torch.set_num_threads(1)
    rows: list[dict] = []
    for radius in radii:
        for h in maps:
            env = ExplorationEnv(map_name=h, max_steps=10000)
            for start in range(starts):
                ref = run_episode(env, make_explorer("frontier-gain-nodes", env), seed=start)
                if radius == "inf":
                    chooser = teacher_chooser(slack=10.0)
                elif radius.startswith("p"):
                    chooser = foresight_chooser(float(radius[1:]), "predicted", net=net)
                else:
                    chooser = foresight_chooser(float(radius), "true")
                t = time.perf_counter()
                explorer = MethodsExplorer(env, chooser)
                res = run_episode(env, explorer, seed=start)
                seconds = time.perf_counter() - t
                picks = np.bincount([k for _, k, _ in explorer.log], minlength=len(METHODS)).tolist()
                rows.append({"radius": radius, "house": Path(h).stem,
                             "start": start, "reference": ref.path_length, "path": res.path_length,
                             "success": bool(res.success), "collisions": int(res.collisions),
                             "seconds": seconds, "picks": picks})
                print(radius, h, start, round(ref.path_length, 1), round(res.path_length, 1),
                      res.success, res.collisions, round(seconds, 1), flush=True)
        summary = {}
        for r in radii:
            sel = [x for x in rows if x["radius"] == r]
            if sel:
                red = paired_reduction(np.array([x["reference"] for x in sel]),
                                       np.array([x["path"] for x in sel]), np.random.default_rng(0))
                summary[r] = {
                    "episodes": len(sel), "reduction": red,
                    "success": float(np.mean([x["success"] for x in sel])),
                    "collisions": int(sum(x["collisions"] for x in sel)),
                    "seconds": float(np.median([x["seconds"] for x in sel]))}
        write_json(out_path, {"houses": houses, "starts": starts, "margin_px": 16,
                              "summary": summary, "rows": rows})
        print(radius, summary.get(radius), flush=True)


if __name__ == "__main__":
    main()
