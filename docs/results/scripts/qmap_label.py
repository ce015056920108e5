"""Label the methods' targets (oi.explorers.methods) by the teacher (method_costs) at every decision
of episodes on training houses, recording what a convolutional net needs: the known map pooled by
FACTOR (counts of known-free and known-obstacle pixels per coarse cell), the robot's pixel, each
method's target pixel and its route's pixels (coarse cells), the teacher's costs and the 14 hand
features. Behaviours as docs/results/scripts/methods_label.py: the reference (frontier-gain-nodes)
and the reference with a random method at a quarter of the decisions ("mixed"). Saved after every
house, atomically (temp then rename).
Usage: qmap_label.py OUT.npz FIRST_SEED HOUSES [FACTOR [BEHAVIOURS]]   (BEHAVIOURS e.g. reference,mixed)"""
import os
import sys
import time

import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.episode import run_episode
from oi.explorers.methods import METHODS, MethodsExplorer, method_costs
from oi.explorers.prediction import pool_known
from oi.explorers.qmap import route_cells as coarse_route_cells
from oi.planning.targets import plan_route

out, first, houses = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
factor = int(sys.argv[4]) if len(sys.argv) > 4 else 4
behaviours = sys.argv[5].split(",") if len(sys.argv) > 5 else ["reference", "mixed"]
rng = np.random.default_rng(first)
n = len(METHODS)

maps: list[np.ndarray] = []          # per decision uint8[2, h, w]: known-free, known-obstacle counts
robot, targets, costs, feats, episode, behaviour_of, house_of = [], [], [], [], [], [], []
route_cells: list[np.ndarray] = []   # per (decision, method) int16[k, 2] coarse cells
paths = []


def pool(known: np.ndarray) -> np.ndarray:
    """uint8[2, h, w]: the known-free and known-obstacle pixel counts of each coarse cell (the
    shares of oi.explorers.prediction.pool_known, times the cell's pixel count, exactly)."""
    return np.rint(pool_known(known, factor)[:2] * factor * factor).astype(np.uint8)


def chooser(behaviour, seed):
    def choose(explorer, view, moment):
        c = method_costs(explorer.env, explorer.planner, view, moment, explorer.memo, 10.0)
        explorer.last_costs = c
        maps.append(pool(np.asarray(explorer.env.known_map)))
        robot.append(view.cell)
        t = np.full((n, 2), -1, dtype=np.int64)
        for k, target in enumerate(moment.targets):
            cells = np.zeros((0, 2), dtype=np.int16)
            if target is not None:
                t[k] = target[:2]
                route = plan_route(view, target[:2], target[2])
                if route is not None:
                    cells = coarse_route_cells(route, factor).astype(np.int16)
            route_cells.append(cells)
        targets.append(t)
        costs.append(c)
        feats.append(moment.features)
        house_of.append(seed)
        if behaviour == "mixed" and rng.random() < 0.25:
            return int(rng.integers(n))
        return 0
    return choose


def save():
    hmax = max(m.shape[1] for m in maps)
    wmax = max(m.shape[2] for m in maps)
    grid = np.zeros((len(maps), 2, hmax, wmax), dtype=np.uint8)
    shape = np.zeros((len(maps), 2), dtype=np.int64)
    for i, m in enumerate(maps):
        grid[i, :, : m.shape[1], : m.shape[2]] = m
        shape[i] = m.shape[1:]
    lengths = np.array([len(c) for c in route_cells], dtype=np.int64)
    tmp = out + ".tmp.npz"
    np.savez_compressed(tmp, maps=grid, map_shape=shape, factor=np.array(factor), robot=np.array(robot),
                        targets=np.array(targets), costs=np.array(costs), features=np.array(feats),
                        episode=np.array(episode), behaviour=np.array(behaviour_of), house=np.array(house_of),
                        route_cells=np.concatenate(route_cells), route_lengths=lengths,
                        paths=np.array(paths, dtype=np.float64), seed=np.array(first))
    os.replace(tmp, out)


e = 0
for seed in range(first, first + houses):
    env = ExplorationEnv(map_name=f"house-{seed}", max_steps=10000)
    for b, behaviour in enumerate(("reference", "teacher", "mixed")):
        if behaviour not in behaviours:
            continue
        began = time.perf_counter()
        before = len(costs)
        explorer = MethodsExplorer(env, chooser(behaviour, seed))
        result = run_episode(env, explorer, seed=0)
        episode.extend([e] * (len(costs) - before))
        behaviour_of.extend([b] * (len(costs) - before))
        paths.append((seed, 0, b, result.path_length, result.success, result.collisions))
        print(seed, behaviour, result.path_length, result.success, result.collisions, len(costs) - before,
              f"{time.perf_counter() - began:.1f}s", flush=True)
        e += 1
    save()
