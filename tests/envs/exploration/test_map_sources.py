"""Maps per episode (generated houses, folders), the evaluation set, step caps that scale with the
map, the registered cap, fast resets computed exactly as before, snapshots."""

from __future__ import annotations

import json
from collections import deque
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from numba import njit

import oi.envs  # noqa: F401  (registers the environments)
from oi.envs.exploration.builtin import BUILTIN_SPECS, builtin_layout
from oi.envs.exploration.config import MAX_EPISODE_STEPS, ExplorationConfig
from oi.envs.exploration.constants import UNKNOWN
from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.floorplan import rasterise
from oi.envs.exploration.formats import read_houseexpo
from oi.envs.exploration.generator import (
    EVAL_SEED_START,
    HouseDistribution,
    HouseSpec,
    _doors,
    _free_cells,
    _partition,
    _trace_contour,
    generate_house,
    house_for_seed,
    max_rooms,
)
from oi.envs.exploration.kernels import component_view, lattice_components, move_free, scan
from oi.envs.exploration.maps import evaluation_houses, evaluation_seeds, write_evaluation_set
from oi.envs.exploration.raycast import build_ray_tree
from oi.envs.exploration.world import build_world
from oi.errors import ConfigError, MapError
from oi.planning.kernels import label_components


def connected_components(free: np.ndarray) -> np.ndarray:
    """Reference labelling: breadth-first search from each unlabelled free cell, row-major."""
    labels = np.full(free.shape, -1, dtype=np.int64)
    h, w = free.shape
    n = 0
    for r0, c0 in zip(*np.nonzero(free), strict=True):
        if labels[r0, c0] >= 0:
            continue
        labels[r0, c0] = n
        queue = deque([(r0, c0)])
        while queue:
            r, c = queue.popleft()
            for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
                nr, nc = r + dr, c + dc
                if 0 <= nr < h and 0 <= nc < w and free[nr, nc] and labels[nr, nc] < 0:
                    labels[nr, nc] = n
                    queue.append((nr, nc))
        n += 1
    return labels


@njit(cache=False)
def lattice_view(occupied, pose_free, d_row, d_col, skip, bounds, row, col, step, all_headings,  # type: ignore[no-untyped-def]
                 labels, label):
    """Reference count of :func:`component_view`: breadth-first search over the pose lattice,
    scanning from every pose reached."""
    h, w = occupied.shape
    seen = np.full((h, w), UNKNOWN, dtype=np.uint8)
    r0, c0 = row % step, col % step
    lw = labels.shape[1]
    queue = np.empty(labels.shape[0] * lw, dtype=np.int64)
    i0, j0 = (row - r0) // step, (col - c0) // step
    labels[i0, j0] = label
    queue[0] = i0 * lw + j0
    head, tail, total = 0, 1, 0
    moves = np.array([[-1, 0], [1, 0], [0, -1], [0, 1]])
    while head < tail:
        node = queue[head]
        head += 1
        i, j = node // lw, node % lw
        r, c = r0 + i * step, c0 + j * step
        for hd in range(4 if all_headings else 1):
            total += scan(occupied, seen, r, c, d_row, d_col, skip, bounds[hd, 0], bounds[hd, 1])
        for m in range(4):
            ni, nj = i + moves[m, 0], j + moves[m, 1]
            if 0 <= ni < labels.shape[0] and 0 <= nj < lw and labels[ni, nj] < 0 \
                    and move_free(pose_free, r, c, m, step):
                labels[ni, nj] = label
                queue[tail] = ni * lw + nj
                tail += 1
    return total


def test_a_generated_house_per_episode_is_reproducible_from_the_reset_seed() -> None:
    env = ExplorationEnv(maps="generated")
    first = [env.reset(seed=s)[0] for s in (0, 1, 2)]
    names = []
    for s in (0, 1, 2):
        obs, _ = env.reset(seed=s)
        names.append(env.map_name)
        np.testing.assert_array_equal(obs, first[s])
    assert len(set(names)) == 3
    assert all(0 <= int(n.split("-")[1]) < EVAL_SEED_START for n in names)  # training seeds only
    four = HouseDistribution(rooms=(4, 4), area_m2=(150.0, 150.0))
    other = ExplorationEnv(maps=four)
    other.reset(seed=0)
    layout = house_for_seed(int(other.map_name.split("-")[1]), four)
    assert layout.room_num == 4
    np.testing.assert_array_equal(other.world.plan.occupied, rasterise(layout).occupied)
    env.reset()  # later resets go on drawing new houses
    assert env.map_name not in names[2:]


def test_houses_follow_the_distribution() -> None:
    rooms, areas = [], []
    for seed in range(30):
        layout = house_for_seed(seed)
        rooms.append(layout.room_num)
        areas.append(rasterise(layout).free_area_m2)
    assert min(rooms) >= 4 and max(rooms) <= 8 and len(set(rooms)) >= 4
    assert min(areas) >= 130 and max(areas) <= 290
    with pytest.raises(ConfigError, match="rooms"):
        HouseDistribution(rooms=(5, 4))
    with pytest.raises(ConfigError, match="seed"):
        house_for_seed(-1)


def test_the_evaluation_set_is_fixed_disjoint_and_written_as_houseexpo(tmp_path: Path) -> None:
    seeds = evaluation_seeds(5)
    assert seeds == list(range(EVAL_SEED_START, EVAL_SEED_START + 5))
    paths = write_evaluation_set(tmp_path, 5)
    assert [p.name for p in paths] == [f"house-{s}.json" for s in seeds]
    for path, layout in zip(paths, evaluation_houses(5), strict=True):
        np.testing.assert_array_equal(read_houseexpo(path).verts, layout.verts)
        from_file = ExplorationEnv(map_name=str(path)).world.occupied
        by_name = ExplorationEnv(map_name=path.stem).world.occupied
        np.testing.assert_array_equal(from_file, by_name)
    with pytest.raises(ConfigError, match="evaluation set size"):
        evaluation_seeds(0)


def test_a_folder_of_maps_draws_one_per_episode(tmp_path: Path) -> None:
    write_evaluation_set(tmp_path, 3)
    (tmp_path / "notes.md").write_text("not a map")
    env = ExplorationEnv(maps=str(tmp_path))
    seen = set()
    for s in range(12):
        env.reset(seed=s)
        seen.add(env.map_name)
    assert seen == {f"house-{EVAL_SEED_START + i}" for i in range(3)}
    env.reset(seed=5)
    name = env.map_name
    env.reset(seed=5)
    assert env.map_name == name
    (tmp_path / "empty").mkdir()
    with pytest.raises(MapError, match="no map file"):
        ExplorationEnv(maps=str(tmp_path / "empty"))
    with pytest.raises(MapError, match="not a folder"):
        ExplorationEnv(maps=str(tmp_path / "missing"))
    with pytest.raises(ConfigError, match="either map_name"):
        ExplorationEnv(map_name="studio", maps="generated")


def test_the_step_cap_grows_with_the_reachable_area() -> None:
    cfg = ExplorationConfig()
    assert cfg.step_cap(50.0) == 1000  # the floor
    assert cfg.step_cap(402.7) == 3222
    assert cfg.step_cap(5000.0) == MAX_EPISODE_STEPS
    assert ExplorationConfig(max_steps=77).step_cap(400.0) == 77
    villa = ExplorationEnv(map_name="villa")
    _, info = villa.reset(seed=0)
    expected = cfg.step_cap(villa.reachable_free / 256.0)
    assert info["max_steps"] == villa.max_steps == expected > 3000
    small = ExplorationEnv(map_name="studio", max_steps=3)
    small.reset(seed=0)
    truncated = [small.step(0)[3] for _ in range(3)]
    assert truncated == [False, False, True]
    with pytest.raises(ConfigError, match="max_steps"):
        ExplorationConfig(max_steps=0)


def test_the_registered_cap_is_the_largest_scaled_cap() -> None:
    env = gym.make("oi/Exploration-v0")
    assert env.spec is not None and env.spec.max_episode_steps == MAX_EPISODE_STEPS
    _, info = env.reset(seed=0)
    assert info["max_steps"] <= env.spec.max_episode_steps


def test_map_names_aliases_and_generated_houses() -> None:
    assert ExplorationEnv(map_name="small").world is ExplorationEnv(map_name="studio").world
    assert ExplorationEnv(map_name="default").world is ExplorationEnv(map_name="apartment").world
    house = ExplorationEnv(map_name="house-1000002")
    np.testing.assert_array_equal(house.world.plan.occupied, rasterise(evaluation_houses(3)[2]).occupied)
    with pytest.raises(MapError, match="aliases small=studio"):
        ExplorationEnv(map_name="mansion")


def _reference_contour(free: np.ndarray) -> np.ndarray:
    """The contour tracing of the first release, in pure Python."""
    padded = np.pad(free, 1)
    nxt = {}
    for r, c in zip(*np.nonzero(free), strict=True):
        pr, pc = r + 1, c + 1
        if not padded[pr - 1, pc]:
            nxt[(c + 1, r)] = (c, r)
        if not padded[pr + 1, pc]:
            nxt[(c, r + 1)] = (c + 1, r + 1)
        if not padded[pr, pc - 1]:
            nxt[(c, r)] = (c, r + 1)
        if not padded[pr, pc + 1]:
            nxt[(c + 1, r + 1)] = (c + 1, r)
    start = min(nxt)
    loop, point = [start], nxt[start]
    while point != start:
        loop.append(point)
        point = nxt[point]
    pts = np.array(loop, dtype=np.float64)
    prev, after = np.roll(pts, 1, axis=0), np.roll(pts, -1, axis=0)
    turn = (pts - prev)[:, 0] * (after - pts)[:, 1] - (pts - prev)[:, 1] * (after - pts)[:, 0]
    return pts[turn != 0]


def test_compiled_contour_tracing_matches_the_pure_python_one() -> None:
    traced = 0
    for seed in range(12):
        spec = HouseSpec(width=8 + seed % 9, height=7 + seed % 5, n_rooms=2 + seed % 6)
        rng = np.random.default_rng(seed)
        rooms, kinds = _partition(spec, rng)
        doors = _doors(rooms, kinds, spec, rng)
        if doors is None:
            continue
        free = _free_cells(rooms, doors, spec)
        np.testing.assert_array_equal(_trace_contour(free), _reference_contour(free))
        traced += 1
    assert traced >= 8
    for name in BUILTIN_SPECS:  # the built-in maps keep their rooms
        assert builtin_layout(name).room_num == BUILTIN_SPECS[name][0].n_rooms


def test_the_generator_refuses_nothing_it_can_make_and_names_the_most_rooms() -> None:
    spec = HouseSpec(width=5, height=5, n_rooms=100)
    assert max_rooms(spec) == 4 and generate_house(spec, 0).room_num <= 4
    assert max_rooms(HouseSpec()) == 16 and generate_house(HouseSpec(n_rooms=13), 0).room_num == 13


def test_fast_labelling_and_lattices_match_breadth_first_references() -> None:
    rng = np.random.default_rng(0)
    for p in (0.4, 0.6, 0.9):
        free = rng.random((23, 31)) < p
        labels, sizes = label_components(free)
        np.testing.assert_array_equal(labels, connected_components(free))
        assert sizes.tolist() == np.bincount(labels[labels >= 0]).tolist()
        for step in (1, 2, 3):
            lattice, lattice_sizes = lattice_components(free, step)
            # two poses one step apart are joined iff the whole segment is free
            for r, c in zip(*np.nonzero(free), strict=True):
                if c + step < free.shape[1] and free[r, c : c + step + 1].all():
                    assert lattice[r, c] == lattice[r, c + step]
                if r + step < free.shape[0] and free[r : r + step + 1, c].all():
                    assert lattice[r, c] == lattice[r + step, c]
            assert lattice_sizes.sum() == free.sum()
            assert lattice_sizes.tolist() == np.bincount(lattice[lattice >= 0]).tolist()


@pytest.mark.parametrize("config", [{}, {"laser_fov": 90.0, "laser_range": 3.0}])
def test_the_reachable_area_is_what_scanning_from_every_pose_sees(config: dict) -> None:
    env = ExplorationEnv(map_name="house-7", **config)
    cfg = env.config
    world, step = env.world, env.step_pixels
    tree = build_ray_tree(cfg.range_pixels, cfg.laser_fov, cfg.laser_resolution)
    for flat in world.start_cells[:: max(1, world.start_cells.size // 3)]:
        row, col = divmod(int(flat), world.padded_shape[1])
        shape = ((world.padded_shape[0] - row % step + step - 1) // step,
                 (world.padded_shape[1] - col % step + step - 1) // step)
        slow_labels, fast_labels = np.full(shape, -1), np.full(shape, -1)
        all_headings = env.config.laser_fov < 360
        slow = lattice_view(world.occupied, world.pose_free, tree.d_row, tree.d_col, tree.skip, tree.bounds,
                            row, col, step, all_headings, slow_labels, 0)
        region = world.free_labels == world.free_labels[row, col]
        fast = component_view(world.occupied, world.pose_free, region, tree.d_row, tree.d_col, tree.skip,
                              tree.bounds, row, col, step, all_headings, fast_labels, 0)
        assert fast == slow
        np.testing.assert_array_equal(fast_labels, slow_labels)


def test_a_restored_snapshot_continues_exactly_as_the_original() -> None:
    env = ExplorationEnv(map_name="apartment", observation="paper+global+trail")
    _, info = env.reset(seed=3)
    rng = np.random.default_rng(3)
    for _ in range(10):
        _, _, _, _, info = env.step(int(rng.choice(np.flatnonzero(info["action_mask"]))))
    snapshot = env.snapshot()
    actions = [int(a) for a in rng.integers(4, size=30)]
    first = [env.step(a) for a in actions]
    env.restore(snapshot)
    again = [env.step(a) for a in actions]
    for (o1, r1, t1, u1, i1), (o2, r2, t2, u2, i2) in zip(first, again, strict=True):
        np.testing.assert_array_equal(o1, o2)
        assert (r1, t1, u1) == (r2, t2, u2)
        assert json.dumps({k: np.asarray(v).tolist() for k, v in i1.items()}) == \
            json.dumps({k: np.asarray(v).tolist() for k, v in i2.items()})


def test_build_world_prepares_a_plan_without_the_cache() -> None:
    plan = rasterise(house_for_seed(11))
    world = build_world(plan, 3.2, 8)
    assert world.pose_free.any() and world.start_cells.size > 100
    assert world.free_region == (~plan.occupied).sum()


#: SHA-1 of the packed rasters of the built-in maps as first shipped (before the compiled
#: contour tracing and the partition retries): they must not change.
BUILTIN_RASTERS = {
    "studio": "729a8a31fe9ec070da96653fc6de9c6447d5fa70",
    "apartment": "4ff2d14e361188c2a2c4b28556070aa4396929fd",
    "house": "821803dfa7b3ac82fa8450613f33d094ec72a88c",
    "office": "134567b1b108f993c6d69bacabce077e8c1bbebd",
    "villa": "2c433d6cd2ab844f1d8a9644357167f85e9e9c33",
}


def test_the_built_in_maps_are_the_ones_first_shipped() -> None:
    import hashlib

    for name, digest in BUILTIN_RASTERS.items():
        raster = rasterise(builtin_layout(name)).occupied
        assert hashlib.sha1(np.packbits(raster).tobytes()).hexdigest() == digest, name


def test_the_irregular_style_is_seeded_one_contour_and_leaves_the_default_style_alone() -> None:
    from dataclasses import replace

    spec = HouseSpec(width=24, height=16, n_rooms=12, style="irregular")
    a, b = generate_house(spec, 3), generate_house(spec, 3)
    np.testing.assert_array_equal(a.verts, b.verts)
    assert a.room_num >= 12
    plan = rasterise(a)
    _, sizes = label_components(~plan.occupied)
    assert sizes.size == 1
    rectangular = generate_house(replace(spec, style="rectangular"), 3)
    assert not np.array_equal(a.verts, rectangular.verts)
    default = generate_house(HouseSpec(width=24, height=16, n_rooms=12), 3)
    np.testing.assert_array_equal(rectangular.verts, default.verts)
    # the default distribution's houses are unchanged by the new fields
    explicit = house_for_seed(5, HouseDistribution(style="rectangular", wall=0.2))
    np.testing.assert_array_equal(house_for_seed(5).verts, explicit.verts)
    thin = generate_house(replace(spec, wall=0.1), 3)
    assert rasterise(thin).free_area_m2 > plan.free_area_m2  # thinner walls, more floor
    with pytest.raises(ConfigError, match="style"):
        HouseSpec(style="gothic").validate()
    with pytest.raises(ConfigError, match="style"):
        HouseDistribution(style="gothic")
    with pytest.raises(ConfigError, match="wall"):
        HouseDistribution(wall=0.01)


def test_large_houses_have_many_rooms_a_large_area_and_seeds_of_their_own(tmp_path: Path) -> None:
    from oi.envs.exploration.generator import LARGE_SEED_START, large_house, large_house_seeds
    from oi.experiments.studies.explorers import write_large_houses

    seeds = large_house_seeds(4)
    assert seeds[0] == LARGE_SEED_START > EVAL_SEED_START + 10_000  # past the evaluation set
    for seed in seeds:
        layout = large_house(seed)
        plan = rasterise(layout)
        _, sizes = label_components(~plan.occupied)
        assert layout.room_num >= 10 and plan.free_area_m2 >= 300 and sizes.size == 1, seed
        assert layout.id == f"large-{seed}"
    paths = write_large_houses(tmp_path, 2)
    assert [p.name for p in paths] == [f"large-{s}.json" for s in seeds[:2]]
    np.testing.assert_array_equal(read_houseexpo(paths[0]).verts, large_house(seeds[0]).verts)
    env = ExplorationEnv(maps=str(tmp_path))
    env.reset(seed=0)
    assert env.map_name in {"large-2000000", "large-2000001"}
    with pytest.raises(ConfigError, match="large house set size"):
        large_house_seeds(0)
