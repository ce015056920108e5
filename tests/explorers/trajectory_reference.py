"""What the explorers and the planner options do, recorded so that speed work can be checked to
change nothing: every action, every chosen target, every simulated cost of the lookahead, every
option choice, availability mask, feature vector and observation (as digests).

``python tests/explorers/trajectory_reference.py`` writes ``trajectories_main.json`` beside this
file; it was run on main (commit 03321a7) before the speed work of issue 16 / issue 13 item 7,
and ``test_same_trajectories.py`` replays the same cases and compares.
"""

from __future__ import annotations

import hashlib
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.formats import write_houseexpo
from oi.envs.exploration.generator import large_house
from oi.explorers.lookahead import LookaheadExplorer
from oi.explorers.utility import RULES, UtilityExplorer
from oi.options import OptionsWrapper
from oi.options.library.planners import planner_options, target_options

REFERENCE = Path(__file__).with_name("trajectories_main.json")


def _digest(*arrays: Any) -> str:
    h = hashlib.blake2b(digest_size=6)
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def make_env(map_name: str, folder: str, **config: Any) -> ExplorationEnv:
    """The environment of a case; ``large-SEED`` is written to ``folder`` as HouseExpo JSON."""
    if map_name.startswith("large-"):
        path = Path(folder) / f"{map_name}.json"
        if not path.exists():
            write_houseexpo(large_house(int(map_name.split("-")[1])), path)
        return ExplorationEnv(map_name=str(path), max_steps=10_000, **config)
    return ExplorationEnv(map_name=map_name, max_steps=10_000, **config)


def classic_case(env: ExplorationEnv, rule: str, seed: int, observe: bool = False) -> dict[str, Any]:
    """One episode of a classic rule: actions, chosen targets (target, gain, moves), and the
    observations' digest when ``observe``."""
    explorer = UtilityExplorer(env, RULES[rule])
    obs, info = env.reset(seed=seed)
    actions: list[int] = []
    targets: list[list[int]] = []
    seen = hashlib.blake2b(digest_size=8)
    seen.update(obs.tobytes())
    route = None
    while True:
        a = explorer(obs, info)
        if explorer.route is not route and explorer.route is not None:
            route = explorer.route
            targets.append([*route.target, route.gain_pixels, len(route.moves)])
        if explorer.done:
            break
        obs, _, terminated, truncated, info = env.step(a)
        actions.append(a)
        if observe:
            seen.update(obs.tobytes())
        if terminated or truncated:
            break
    out: dict[str, Any] = {"actions": "".join(map(str, actions)), "targets": targets,
                           "coverage": round(float(info["coverage"]), 12), "decisions": explorer.decisions}
    if observe:
        out["observations"] = seen.hexdigest()
    return out


class _Recording(LookaheadExplorer):
    """The lookahead, recording each simulation's cost (inf where it was cut off or failed)."""

    def __init__(self, env: ExplorationEnv, rule: str) -> None:
        super().__init__(env, rule=RULES[rule])
        self.costs: list[list[float]] = []
        self.picks: list[list[list[int]]] = []

    def choose(self, view: Any) -> Any:
        self.costs.append([])
        return super().choose(view)

    def _simulate(self, view: Any, pick: tuple[int, int, int], bound: float) -> float:
        cost = super()._simulate(view, pick, bound)
        self.costs[-1].append(cost)
        return cost


def lookahead_case(env: ExplorationEnv, rule: str, seed: int) -> dict[str, Any]:
    """One lookahead episode: actions, per decision the simulated costs (None: past the bound),
    the chosen ranks and what they saved, and the simulated steps."""
    explorer = _Recording(env, rule)
    obs, info = env.reset(seed=seed)
    actions: list[int] = []
    while True:
        a = explorer(obs, info)
        if explorer.done:
            break
        obs, _, terminated, truncated, info = env.step(a)
        actions.append(a)
        if terminated or truncated:
            break
    costs = [[c if np.isfinite(c) else None for c in row] for row in explorer.costs]
    return {"actions": "".join(map(str, actions)), "costs": costs,
            "choices": [list(c) for c in explorer.choices], "simulated_steps": explorer.simulated_steps}


def options_case(env: ExplorationEnv, library: str, seed: int, steps: int) -> dict[str, Any]:
    """Option episodes under ``planners`` (a random available option at each natural end) or
    ``targets-8`` (that, and a random interruption at 10% of the steps): per step the option,
    the primitive action, the availability mask and the features (digests)."""
    factory = planner_options if library == "planners" else (lambda e: target_options(e, k=8))
    wrapped = OptionsWrapper(env, factory)
    rng = np.random.default_rng(seed)
    _, info = wrapped.reset(seed=seed)
    record = hashlib.blake2b(digest_size=8)
    record.update(info["option_available"].tobytes())
    record.update(info["option_features"].tobytes())
    chosen: list[str] = []
    per_step: list[str] = []
    running = -1
    episodes = 0
    for _ in range(steps):
        available = np.flatnonzero(info["option_available"])
        interrupt = library != "planners" and rng.random() < 0.1
        if running < 0 or interrupt:
            running = int(rng.choice(available))
            start = True
        else:
            start = False
        _, _, terminated, truncated, info = wrapped.step((running, start))
        chosen.append(f"{running}:{info['primitive_action']}")
        step = _digest(info["option_available"], info["option_features"])
        per_step.append(step)
        record.update(step.encode())
        if info["option_finished"]:
            running = -1
        if terminated or truncated:
            episodes += 1
            _, info = wrapped.reset(seed=seed + episodes)
            running = -1
    return {"steps": " ".join(chosen), "digest": record.hexdigest(), "per_step": per_step,
            "episodes": episodes}


#: The cases: (kind, map, rule or library, seed, config, extra).
CASES: list[tuple[str, str, str, int, dict[str, Any], dict[str, Any]]] = [
    ("classic", "studio", "frontier-gain", 0, {}, {}),
    ("classic", "apartment", "frontier-gain", 0, {"observation": "paper+global+trail+targets"},
     {"observe": True}),
    ("classic", "apartment", "frontier-gain", 1, {}, {}),
    ("classic", "apartment", "frontier-gain-nodes", 1, {}, {}),
    ("classic", "house-1000000", "frontier-gain", 0, {}, {}),
    ("classic", "house-1000001", "frontier-gain-nodes", 2, {}, {}),
    ("classic", "house-1000002", "nearest-switch", 1, {}, {}),
    ("classic", "house-1000003", "gain-minus-distance", 1, {}, {}),
    ("classic", "house-1000004", "gain-per-distance", 1, {}, {}),
    ("classic", "apartment", "frontier-gain", 1, {"laser_fov": 90.0, "laser_range": 3.0}, {}),
    ("classic", "apartment", "frontier-gain-nodes", 2, {"robot_radius": 0.3, "step_length": 0.7}, {}),
    ("classic", "villa", "frontier-gain", 0, {}, {}),
    ("classic", "large-2000000", "frontier-gain", 0, {}, {}),
    ("classic", "large-2000001", "frontier-gain-nodes", 0, {}, {}),
    ("lookahead", "studio", "frontier-gain", 0, {}, {}),
    ("lookahead", "studio", "frontier-gain-nodes", 1, {}, {}),
    ("lookahead", "apartment", "frontier-gain", 1, {}, {}),
    ("lookahead", "house-1000000", "frontier-gain", 0, {}, {}),
    ("options", "apartment", "planners", 0, {}, {"steps": 600}),
    ("options", "house-1000000", "planners", 3, {"observation": "paper+targets"}, {"steps": 400}),
    ("options", "house-1000001", "targets-8", 0, {}, {"steps": 600}),
    ("options", "apartment", "targets-8", 5, {"laser_fov": 90.0}, {"steps": 300}),
]


def case_key(case: tuple[str, str, str, int, dict[str, Any], dict[str, Any]]) -> str:
    kind, map_name, rule, seed, config, _ = case
    extra = ",".join(f"{k}={v}" for k, v in sorted(config.items()))
    return f"{kind}/{map_name}/{rule}/{seed}" + (f"/{extra}" if extra else "")


def run_case(case: tuple[str, str, str, int, dict[str, Any], dict[str, Any]], folder: str) -> dict[str, Any]:
    kind, map_name, rule, seed, config, extra = case
    env = make_env(map_name, folder, **config)
    if kind == "classic":
        return classic_case(env, rule, seed, **extra)
    if kind == "lookahead":
        return lookahead_case(env, rule, seed)
    return options_case(env, rule, seed, **extra)


def main() -> None:
    keys = set(sys.argv[1:])
    out: dict[str, Any] = json.loads(REFERENCE.read_text()) if REFERENCE.exists() else {}
    with tempfile.TemporaryDirectory() as folder:
        for case in CASES:
            key = case_key(case)
            if keys and key not in keys:
                continue
            out[key] = run_case(case, folder)
            print(key, flush=True)
    REFERENCE.write_text(json.dumps(out, indent=0, sort_keys=True) + "\n")


if __name__ == "__main__":
    main()
