"""Label the methods' targets (oi.explorers.methods) at every decision of episodes on TRAINING
houses by both the teacher (each method's cost on the true house) and the rooms posterior
(oi.explorers.posterior: each method's cost on K houses drawn given the known map and the box),
recording what the map-and-candidate net (oi.explorers.qmap) reads: the known map pooled by
FACTOR, the robot's pixel, each method's target pixel and its route's coarse cells, and the 14
hand features. The behaviour is the posterior's own choice, with a random method at a share
EPS of the decisions (states near those a good imitator visits, with some spread). Saved after
every house, atomically (temp then rename), in qmap_label.py's format plus ``posterior``
(float[decisions, K, methods]; nan where a method has no target), ``drawn`` and ``occupancy``
(uint8[decisions, h, w]: the drawn houses' share occupying each coarse cell, x 255; 0 where none
was drawn).
With FOLLOW, a net of oi.explorers.distilled (save_net), the behaviour is that net's choice at
its margin instead (dataset aggregation on the learner's own states).
Usage: distill_label.py OUT.npz FIRST_SEED HOUSES [K [EPS [FACTOR [FOLLOW.pt]]]]"""
import os
import sys
import time

import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.episode import run_episode
from oi.explorers.distilled import method_routes, pool_occupied
from oi.explorers.methods import METHODS, MethodsExplorer
from oi.explorers.posterior import posterior_chooser
from oi.explorers.prediction import pool_known

out, first, houses = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
K = int(sys.argv[4]) if len(sys.argv) > 4 else 4
eps = float(sys.argv[5]) if len(sys.argv) > 5 else 0.2
factor = int(sys.argv[6]) if len(sys.argv) > 6 else 4
rng = np.random.default_rng(first)
follow = None
if len(sys.argv) > 7:
    from oi.explorers.distilled import distilled_chooser, load_net
    net, config = load_net(sys.argv[7])
    follow = distilled_chooser(net, float(config["margin"]), int(config["factor"]))
n = len(METHODS)

maps, robot, targets, costs, post, drawn, feats, episode, house_of = [], [], [], [], [], [], [], [], []
occupancy: list[np.ndarray] = []  # per decision uint8[h, w]: the drawn houses' occupied share (x 255)
route_cells: list[np.ndarray] = []
paths = []


def pool(known):
    return np.rint(pool_known(known, factor)[:2] * factor * factor).astype(np.uint8)


def chooser(seed):
    record: list[dict] = []
    posterior = posterior_chooser(None, samples=K, seed=seed, record=record, level="rooms",
                                  record_occupied=True)

    def choose(explorer, view, moment):
        chosen = posterior(explorer, view, moment)
        r = record[-1]
        table = np.full((K, n), np.nan)
        s = np.array(r["samples"], dtype=float)
        table[: len(s)] = s
        post.append(table)
        drawn.append(r["drawn"])
        known = np.asarray(explorer.env.known_map)
        occ = r["occupied"] if r["occupied"] is not None else np.zeros(known.shape, np.float32)
        occupancy.append(np.rint(255 * pool_occupied(occ, factor)).astype(np.uint8))
        costs.append(np.array(r["true"], dtype=float))
        maps.append(pool(np.asarray(explorer.env.known_map)))
        robot.append(view.cell)
        goals, routes = method_routes(view, moment, factor)
        targets.append(np.array([g if g is not None else (-1, -1) for g in goals], dtype=np.int64))
        route_cells.extend(r.astype(np.int16) for r in routes)
        feats.append(moment.features)
        house_of.append(seed)
        if rng.random() < eps:
            return int(rng.integers(n))
        return follow(explorer, view, moment) if follow is not None else chosen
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
    occ = np.zeros((len(maps), hmax, wmax), dtype=np.uint8)
    for i, o in enumerate(occupancy):
        occ[i, : o.shape[0], : o.shape[1]] = o
    tmp = out + ".tmp.npz"
    np.savez_compressed(tmp, maps=grid, map_shape=shape, factor=np.array(factor), robot=np.array(robot),
                        targets=np.array(targets), costs=np.array(costs), posterior=np.array(post),
                        drawn=np.array(drawn), occupancy=occ, features=np.array(feats), episode=np.array(episode),
                        behaviour=np.full(len(costs), 3 if follow is None else 4), house=np.array(house_of),
                        route_cells=np.concatenate(route_cells), route_lengths=lengths,
                        paths=np.array(paths, dtype=np.float64), seed=np.array(first), samples=np.array(K),
                        eps=np.array(eps))
    os.replace(tmp, out)


for e, seed in enumerate(range(first, first + houses)):
    env = ExplorationEnv(map_name=f"house-{seed}", max_steps=10000)
    began = time.perf_counter()
    before = len(costs)
    explorer = MethodsExplorer(env, chooser(seed))
    result = run_episode(env, explorer, seed=0)
    episode.extend([e] * (len(costs) - before))
    paths.append((seed, 0, 3 if follow is None else 4, result.path_length, result.success, result.collisions))
    print(seed, result.path_length, result.success, result.collisions, len(costs) - before,
          f"{time.perf_counter() - began:.1f}s", flush=True)
    save()
