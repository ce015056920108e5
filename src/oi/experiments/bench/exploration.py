"""Speed of the exploration simulator: environment steps per second on maps of growing size."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from oi.envs.exploration.builtin import DEFAULT_MAP, LARGE_MAP, SMALL_MAP
from oi.envs.exploration.config import ExplorationConfig
from oi.envs.exploration.env import ExplorationEnv


def steps_per_second(map_name: str, steps: int, seed: int = 0, **config: Any) -> dict[str, Any]:
    """Time ``steps`` environment steps of random collision-free moves.

    The policy draws a random move and, if it is blocked, takes the next free one in action order,
    so nearly every step moves and scans, the expensive case. Steps and resets are timed apart:
    a reset copies the known map and, the first time a start falls in a new lattice component,
    computes the area the laser can see from it (cached afterwards), so its cost does grow with
    the map, once per episode.
    """
    env = ExplorationEnv(map_name=map_name, **config)
    rng = np.random.default_rng(seed)
    draws = rng.integers(4, size=steps).tolist()
    _, info = env.reset(seed=seed)
    for _ in range(200):  # warm-up: compiled code loaded, caches filled
        _, _, terminated, truncated, info = env.step(int(np.flatnonzero(info["action_mask"])[0]))
    _, info = env.reset(seed=seed)
    moves = 0
    resets: list[float] = []
    clock = time.perf_counter
    start = clock()
    for a in draws:
        mask = info["action_mask"]
        if not mask[a]:
            a = (a + 1) % 4 if mask[(a + 1) % 4] else (a + 2) % 4 if mask[(a + 2) % 4] else (a + 3) % 4
        _, _, terminated, truncated, info = env.step(a)
        moves += not info["collided"]
        if terminated or truncated:
            began = clock()
            _, info = env.reset()
            resets.append(clock() - began)
    elapsed = clock() - start - sum(resets)
    return {
        "map": map_name,
        "map_pixels": list(env.world.plan.shape),
        "free_area_m2": round(env.world.plan.free_area_m2, 2),
        "steps": steps,
        "moving_fraction": round(moves / steps, 4),
        "seconds": round(elapsed, 4),
        "steps_per_second": round(steps / elapsed, 1),
        "microseconds_per_step": round(1e6 * elapsed / steps, 2),
        "resets": len(resets),
        "milliseconds_per_reset": round(1e3 * sum(resets) / max(len(resets), 1), 3),
        "steps_per_second_with_resets": round(steps / (elapsed + sum(resets)), 1),
    }


def new_house_resets(houses: int = 20, seed: int = 0, **config: Any) -> dict[str, Any]:
    """Time of a reset that generates a new house (``maps="generated"``), and of its parts.

    Each of ``houses`` resets of an environment with ``maps="generated"`` draws a new training
    house; the parts are timed on the same houses: generation (the layout and its contour),
    rasterising, preparing the world (where the robot fits, lattice components, free regions)
    and the reachable free area from the start (:meth:`World.seeable_free`). An episode's cost is
    the frontier-gain explorer's steps on those houses times the environment's time per step
    measured here, so the ratio says what share of a training episode a new map costs.

    Returns:
        Medians in milliseconds, the houses' mean free area and the ratio of a reset to an
        episode of steps.
    """
    from oi.envs.exploration.floorplan import rasterise
    from oi.envs.exploration.generator import house_for_seed
    from oi.envs.exploration.world import build_world
    from oi.explorers.episode import run_episode
    from oi.explorers.registry import make_explorer

    env = ExplorationEnv(maps="generated", **config)
    cfg = env.config
    clock = time.perf_counter
    env.reset(seed=seed)  # compiled code loaded
    resets: list[float] = []
    generate: list[float] = []
    raster: list[float] = []
    prepare: list[float] = []
    reachable: list[float] = []
    areas: list[float] = []
    episode_steps: list[int] = []
    step_time: list[float] = []
    for k in range(houses):
        began = clock()
        env.reset(seed=seed + 1 + k)
        resets.append(clock() - began)
        house = env.world.plan.name
        number = int(house.rsplit("-", 1)[1])
        began = clock()
        layout = house_for_seed(number)
        generate.append(clock() - began)
        began = clock()
        plan = rasterise(layout, resolution=cfg.resolution)
        raster.append(clock() - began)
        began = clock()
        world = build_world(plan, cfg.radius_pixels, cfg.step_pixels)
        prepare.append(clock() - began)
        row, col = divmod(int(world.start_cells[0]), world.padded_shape[1])
        began = clock()
        world.seeable_free(row, col, _tree_of(cfg), (cfg.range_pixels, cfg.laser_fov, cfg.laser_resolution))
        reachable.append(clock() - began)
        areas.append(plan.free_area_m2)
        result = run_episode(env, make_explorer("frontier-gain", env), seed=seed + 1 + k)
        episode_steps.append(result.steps)
        began = clock()
        _, info = env.reset(seed=seed + 1 + k)
        rng = np.random.default_rng(k)
        for _ in range(500):
            free = np.flatnonzero(info["action_mask"])
            _, _, terminated, truncated, info = env.step(int(rng.choice(free)))
            if terminated or truncated:
                break
        step_time.append((clock() - began - resets[-1]) / 500)
    ms = lambda values: round(1e3 * float(np.median(values)), 3)  # noqa: E731
    per_step = float(np.median(step_time))
    episode = float(np.mean(episode_steps)) * per_step
    return {
        "houses": houses,
        "mean_free_area_m2": round(float(np.mean(areas)), 1),
        "milliseconds_per_reset": ms(resets),
        "milliseconds_generate": ms(generate),
        "milliseconds_rasterise": ms(raster),
        "milliseconds_prepare": ms(prepare),
        "milliseconds_reachable": ms(reachable),
        "mean_episode_steps_frontier_gain": round(float(np.mean(episode_steps)), 1),
        "milliseconds_per_episode_of_steps": round(1e3 * episode, 2),
        "reset_over_episode_of_steps": round(float(np.median(resets)) / episode, 3),
    }


def _tree_of(cfg: ExplorationConfig) -> Any:
    from oi.envs.exploration.raycast import build_ray_tree

    return build_ray_tree(cfg.range_pixels, cfg.laser_fov, cfg.laser_resolution)


def bench_exploration(steps: int = 20000, seed: int = 0, houses: int = 20, **config: Any) -> dict[str, Any]:
    """Steps per second on the small, default and large built-in maps, and the reset time with a
    new generated house per episode (:func:`new_house_resets`).

    Args:
        steps: Steps per map.
        seed: Seed of the resets and of the random moves.
        houses: Generated houses of the reset timing.
        **config: Fields of :class:`ExplorationConfig` (default: the default configuration); the
            report's ``laser`` entry is read from the configuration that ran.
    """
    cfg = ExplorationConfig.from_kwargs(**config)
    maps = {"small": SMALL_MAP, "default": DEFAULT_MAP, "large": LARGE_MAP}
    rows = {key: steps_per_second(name, steps, seed, **config) for key, name in maps.items()}
    ratio = rows["large"]["microseconds_per_step"] / rows["default"]["microseconds_per_step"]
    area = rows["large"]["free_area_m2"] / rows["default"]["free_area_m2"]
    return {
        "maps": rows,
        "new_house_per_reset": new_house_resets(houses=houses, seed=seed, **config),
        "large_over_default_area": round(area, 3),
        "large_over_default_time_per_step": round(ratio, 3),
        "laser": {
            "range_m": cfg.laser_range,
            "fov_degrees": cfg.laser_fov,
            "resolution_degrees": cfg.laser_resolution,
        },
    }
