"""The walls-known, doors-drawn lookahead (oi.explorers.posterior): its houses agree with what was
seen, its plumbing is the teacher's on the true house, its errors."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

import oi.explorers.posterior as posterior
from oi.envs.exploration.builtin import BUILTIN_SPECS
from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.floorplan import rasterise
from oi.envs.exploration.generator import (
    LARGE_HOUSES,
    HouseDistribution,
    HouseParts,
    generate_parts,
    house_parts_for_seed,
    large_house,
    rooms_touch,
)
from oi.errors import ConfigError
from oi.experiments.studies.explorers import write_large_houses
from oi.explorers.episode import run_episode
from oi.explorers.foresight import ForesightExplorer
from oi.explorers.methods import MethodsExplorer
from oi.explorers.posterior import CellRaster, PosteriorExplorer, door_pairs, sample_doors
from oi.explorers.utility import UtilityExplorer
from oi.planning.kernels import label_components
from oi.planning.targets import FRONTIER_NODES_RULE

HOUSE = 5  # a training house of 4 rooms


def _parts_of(env: ExplorationEnv) -> HouseParts:
    return generate_parts(*BUILTIN_SPECS["apartment"])  # the built-in map "apartment", 5 rooms


def _partly_seen(steps: int) -> tuple[ExplorationEnv, HouseParts, CellRaster, np.ndarray]:
    env = ExplorationEnv(map_name=f"house-{HOUSE}", max_steps=10000)
    parts = house_parts_for_seed(HOUSE)
    raster = CellRaster.of(parts, env.world.plan.shape, env.config.resolution)
    explorer = UtilityExplorer(env, FRONTIER_NODES_RULE)
    obs, info = env.reset(seed=0)
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(explorer.act(obs, info))
        assert not (terminated or truncated)
    return env, parts, raster, np.asarray(env.known_map)


@pytest.mark.parametrize("seed, large", [(1, False), (HOUSE, False), (1_000_003, False), (2_000_000, True)])
def test_the_cell_raster_is_the_rasterised_contour(seed: int, large: bool) -> None:
    parts = house_parts_for_seed(seed, LARGE_HOUSES if large else None)
    plan = rasterise(large_house(seed)) if large else ExplorationEnv(map_name=f"house-{seed}").world.plan
    raster = CellRaster.of(parts, plan.shape, plan.resolution)
    assert (raster.raster(parts.free()) == ~plan.occupied).all()


@pytest.mark.parametrize("seed, large", [(1, False), (2_000_001, True)])
def test_every_door_joins_two_rooms_that_share_a_wall(seed: int, large: bool) -> None:
    parts = house_parts_for_seed(seed, LARGE_HOUSES if large else None)
    pairs = door_pairs(parts)
    assert len(pairs) == len(parts.rooms) - 1 == len(set(pairs))
    assert all(rooms_touch(parts.rooms[a], parts.rooms[b]) for a, b in pairs)


def test_nothing_hidden_keeps_the_true_doors_and_everything_hidden_draws_others() -> None:
    parts = house_parts_for_seed(1)
    env = ExplorationEnv(map_name="house-1")
    raster = CellRaster.of(parts, env.world.plan.shape, env.config.resolution)
    pairs = door_pairs(parts)
    hidden = np.ones(env.world.plan.shape, dtype=bool)
    assert sample_doors(parts, pairs, raster, ~hidden, np.random.default_rng(0)) == list(parts.doors)
    drawn = [sample_doors(parts, pairs, raster, hidden, np.random.default_rng(k)) for k in range(5)]
    assert all(len(d) == len(parts.rooms) - 1 for d in drawn)
    assert any(sorted(d) != sorted(parts.doors) for d in drawn)
    for doors in drawn:  # a spanning tree of doors: the free space is one region
        _, sizes = label_components(raster.raster(replace(parts, doors=doors).free()))
        assert len(sizes) == 1


def test_a_drawn_house_agrees_with_every_seen_pixel() -> None:
    env, parts, raster, known = _partly_seen(60)
    view = env.option_state().view()
    hidden = known == view.unknown_value
    assert 0.1 < hidden.mean() < 0.9
    free_seen = known == view.free_value
    wall_seen = ~hidden & ~free_seen
    changed = 0
    for k in range(20):
        doors = sample_doors(parts, door_pairs(parts), raster, hidden, np.random.default_rng(k))
        free = raster.raster(replace(parts, doors=doors).free())
        assert free[free_seen].all() and not free[wall_seen].any()
        changed += sorted(doors) != sorted(parts.doors)
    assert changed > 0  # the unseen doors do move


def test_drawing_the_true_house_is_the_teacher(monkeypatch: pytest.MonkeyPatch) -> None:
    env = ExplorationEnv(map_name="apartment", max_steps=10000)
    teacher = run_episode(env, ForesightExplorer(env, radius=100.0, source="true"), seed=0)
    monkeypatch.setattr(posterior, "sample_doors", lambda parts, *args, **kwargs: list(parts.doors))
    record: list[dict] = []
    explorer = PosteriorExplorer(env, _parts_of, samples=2, record=record)
    result = run_episode(env, explorer, seed=0)
    assert result.success and result.collisions == 0
    assert result.path_length == teacher.path_length
    assert len(record) == len(explorer.log) > 0
    for decision in record:  # every drawn house is the true one: the same simulated costs
        np.testing.assert_array_equal(np.array(decision["samples"]), np.array([decision["true"]] * 2))


def test_the_posterior_explores_without_a_collision() -> None:
    env = ExplorationEnv(map_name="apartment", max_steps=10000)
    record: list[dict] = []
    result = run_episode(env, PosteriorExplorer(env, _parts_of, samples=2, seed=3, record=record), seed=0)
    assert result.success and result.collisions == 0
    assert any(np.array(d["samples"])[0].tolist() != d["true"] for d in record)  # not the truth
    json.dumps(record)  # the default record is plain JSON (a results file holds it)


def test_the_record_holds_the_drawn_houses_occupancy_when_asked() -> None:
    env = ExplorationEnv(map_name="house-3", max_steps=10000)
    record: list[dict] = []
    choose = posterior.posterior_chooser(None, samples=2, seed=0, record=record, level="rooms",
                                         record_occupied=True)
    checked = []

    def check(explorer, view, moment):  # the drawn houses agree with what is known at the decision
        k = choose(explorer, view, moment)
        share, known = record[-1]["occupied"], np.asarray(explorer.env.known_map)
        if share is not None:
            assert share.shape == known.shape
            assert (share[known == view.free_value] == 0).all()
            assert (share[(known != view.free_value) & (known != view.unknown_value)] == 1).all()
            checked.append(0 < share[known == view.unknown_value].mean() < 1)
        return k

    run_episode(env, MethodsExplorer(env, check), seed=0)
    assert checked and any(checked)


def test_bad_settings_and_wrong_parts_are_refused() -> None:
    with pytest.raises(ConfigError, match="samples must be an integer >= 1, got 0"):
        posterior.posterior_chooser(_parts_of, samples=0)
    env = ExplorationEnv(map_name="house-1", max_steps=10000)
    with pytest.raises(ConfigError, match="are not its map"):
        run_episode(env, PosteriorExplorer(env, _parts_of, samples=1), seed=0)


def test_drawn_rooms_tile_the_outline_as_the_generator_cuts_them() -> None:
    parts = house_parts_for_seed(1)
    nothing = np.zeros(parts.free().shape, dtype=bool)
    counts = set()
    for k in range(30):
        rng = np.random.default_rng(k)
        drawn = posterior.sample_rooms(parts.spec, HouseDistribution(), nothing, nothing, rng)
        assert drawn is not None
        rooms, kinds = drawn
        w, h = parts.free().shape[1], parts.free().shape[0]
        assert sum((x1 - x0) * (y1 - y0) for x0, y0, x1, y1 in rooms) == w * h
        assert kinds.count("corridor") <= 1
        counts.add(len(rooms))
    assert counts <= set(range(4, 9)) and len(counts) > 1


def test_a_house_drawn_from_the_known_map_agrees_with_it_and_is_one_region() -> None:
    env, parts, raster, known = _partly_seen(60)
    view = env.option_state().view()
    known_free = known == view.free_value
    known_wall = (known != view.free_value) & (known != view.unknown_value)
    cells = posterior.seen_cells(raster, parts.free().shape, known_free, known_wall)
    assert posterior.agrees(parts, raster, known_free, known_wall)
    rng = np.random.default_rng(0)
    spec, dist = parts.spec, HouseDistribution()
    drawn = [posterior.sample_house(spec, dist, raster, cells, known_free, known_wall, rng) for _ in range(5)]
    assert all(house is not None for house in drawn)
    for house in drawn:
        assert house is not None
        assert posterior.agrees(house, raster, known_free, known_wall)
        _, sizes = label_components(raster.raster(house.free()))
        assert len(sizes) == 1 and len(house.doors) == len(house.rooms) - 1
    assert any(house is not None and house.rooms != parts.rooms for house in drawn)


def test_the_rooms_posterior_explores_without_a_collision() -> None:
    env = ExplorationEnv(map_name="apartment", max_steps=10000)
    record: list[dict] = []
    explorer = PosteriorExplorer(env, _parts_of, samples=2, seed=1, record=record, level="rooms")
    result = run_episode(env, explorer, seed=0)
    assert result.success and result.collisions == 0
    assert all(1 <= d["drawn"] <= 2 for d in record)


def test_an_irregular_house_drawn_from_what_was_seen_agrees_with_it(tmp_path) -> None:  # type: ignore[no-untyped-def]
    (path,) = write_large_houses(tmp_path, 1)
    env = ExplorationEnv(map_name=str(path), max_steps=10000)
    parts = house_parts_for_seed(2_000_000, LARGE_HOUSES)
    raster = CellRaster.of(parts, env.world.plan.shape, env.config.resolution)
    explorer = UtilityExplorer(env, FRONTIER_NODES_RULE)
    obs, info = env.reset(seed=0)
    for _ in range(150):
        obs, _, _, _, info = env.step(explorer.act(obs, info))
    view = env.option_state().view()
    known = np.asarray(env.known_map)
    known_free = known == view.free_value
    known_wall = (known != view.free_value) & (known != view.unknown_value)
    cells = posterior.seen_cells(raster, parts.free().shape, known_free, known_wall)
    rng = np.random.default_rng(0)
    drawn = [posterior.sample_house(parts.spec, LARGE_HOUSES, raster, cells, known_free, known_wall, rng, 200)
             for _ in range(3)]
    assert all(house is not None for house in drawn)
    for house in drawn:
        assert house is not None
        assert posterior.agrees(house, raster, known_free, known_wall)
        assert len(house.doors) == len(house.rooms) - 1
        assert 10 <= len(house.rooms) <= 24 + 24 // 5
    with pytest.raises(ConfigError, match="posterior level 'walls'; expected one of"):
        posterior.posterior_chooser(_parts_of, level="walls")


@pytest.mark.parametrize("seed", [1, 4, 1_000_004])
def test_the_outline_read_from_the_raster_is_the_house_s(seed: int) -> None:
    env = ExplorationEnv(map_name=f"house-{seed}")
    parts = house_parts_for_seed(seed)
    spec = posterior.outline_spec(env.world.plan.shape, env.config.resolution, HouseDistribution())
    assert (spec.width, spec.height) == (parts.spec.width, parts.spec.height)
    raster = CellRaster.at((1, 1), parts.free().shape, env.world.plan.shape, env.config.resolution)
    assert (raster.raster(parts.free()) == ~env.world.plan.occupied).all()
    with pytest.raises(ConfigError, match="a raster side of 30 pixels at 16 px/m"):
        posterior.outline_spec((34, 34), 16.0, HouseDistribution())


def test_without_parts_the_rooms_posterior_reads_only_the_map() -> None:
    env = ExplorationEnv(map_name="apartment", max_steps=10000)
    with_parts = run_episode(env, PosteriorExplorer(env, _parts_of, samples=2, seed=1, level="rooms"), seed=0)
    alone = run_episode(env, PosteriorExplorer(env, None, samples=2, seed=1, level="rooms"), seed=0)
    assert alone.success and alone.collisions == 0
    assert alone.path_length == with_parts.path_length  # the parts gave it nothing but the outline
    with pytest.raises(ConfigError, match="needs the house's parts"):
        posterior.posterior_chooser(None, level="doors")
