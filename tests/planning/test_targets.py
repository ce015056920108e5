"""Frontier targets on the robot's view: every compiled kernel against a slow reference, and the
incremental planner against the from-scratch computation along real episodes."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from oi.envs.exploration.constants import FREE, OBSTACLE, UNKNOWN
from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.raycast import beam_angles, beam_cells, build_ray_tree
from oi.envs.exploration.world import disk_offsets
from oi.explorers.utility import UtilityExplorer
from oi.planning.bfs import MOVES, move_distance_field
from oi.planning.frontier import frontier_cells
from oi.planning.kernels import (
    frontier_clusters,
    label_components,
    lattice_astar,
    lattice_distances,
    narrow_pixels,
    optimistic_gain,
    pose_unsafe,
    update_unsafe,
)
from oi.planning.lattice import pose_lattice, sweep_blocked
from oi.planning.targets import (
    FrontierPlanner,
    GainScratch,
    Route,
    SelectionRule,
    best_target,
    find_room,
    frontier_targets,
    gain_minus_distance,
    gain_per_distance,
    in_direction,
    in_directions,
    plan_route,
    remaining_gain,
    route_end,
)
from oi.planning.view import RobotView, disk_half_widths

TREE = build_ray_tree(6.0, 360.0, 4.0)


def _random_known(rng: np.random.Generator, shape: tuple[int, int], p_obstacle: float = 0.15) -> np.ndarray:
    draw = rng.random(shape)
    return np.where(draw < p_obstacle, OBSTACLE, np.where(draw < 0.55, UNKNOWN, FREE)).astype(np.uint8)


def _slow_gain(known: np.ndarray, row: int, col: int) -> int:
    """The optimistic gain from first principles: walk every beam of the laser cell by cell from
    the robot, stop at a known obstacle or the grid's edge, count the distinct unknown cells."""
    h, w = known.shape
    seen: set[tuple[int, int]] = {(row, col)} if known[row, col] == UNKNOWN else set()
    for angle in beam_angles(0, 360.0, 4.0):
        for dr, dc in beam_cells(float(angle), 6.0):
            r, c = row + dr, col + dc
            if not (0 <= r < h and 0 <= c < w) or known[r, c] == OBSTACLE:
                break
            if known[r, c] == UNKNOWN:
                seen.add((r, c))
    return len(seen)


def test_optimistic_gain_matches_a_slow_reference_on_small_maps() -> None:
    rng = np.random.default_rng(3)
    for trial in range(6):
        known = _random_known(rng, (15, 19), p_obstacle=0.05 + 0.05 * trial)
        stamp = np.zeros(known.shape, dtype=np.int64)
        for mark, (r, c) in enumerate(((7, 9), (0, 0), (14, 18), (3, 15)), start=1):
            got = optimistic_gain(known, FREE, UNKNOWN, r, c, TREE.d_row, TREE.d_col, TREE.skip, 0,
                                  TREE.d_row.size, stamp, mark)
            assert got == _slow_gain(known, r, c), (trial, r, c)


def test_optimistic_gain_worked_example() -> None:
    # a corridor of unknown cells, a wall across it at column 5: only what lies before the wall counts
    known = np.full((3, 12), OBSTACLE, dtype=np.uint8)
    known[1, :] = UNKNOWN
    known[1, 0] = FREE
    known[1, 5] = OBSTACLE
    tree = build_ray_tree(20.0, 360.0, 1.0)
    stamp = np.zeros(known.shape, dtype=np.int64)
    got = optimistic_gain(known, FREE, UNKNOWN, 1, 0, tree.d_row, tree.d_col, tree.skip, 0, tree.d_row.size,
                          stamp, 1)
    assert got == 4  # columns 1..4


def test_pose_unsafe_matches_the_swept_footprint_and_updates_in_windows() -> None:
    rng = np.random.default_rng(5)
    for radius in (0.4, 1.6, 3.2):
        footprint = disk_offsets(radius)
        widths = disk_half_widths(footprint)
        known = _random_known(rng, (30, 41), p_obstacle=0.02)
        known[rng.random(known.shape) < 0.5] = FREE
        trail = rng.random(known.shape) < 0.05
        expected = sweep_blocked(known != FREE, footprint) & ~trail
        np.testing.assert_array_equal(pose_unsafe(known, FREE, trail, widths), expected)
        # change a patch, update only the window around it
        unsafe = pose_unsafe(known, FREE, trail, widths)
        known[10:14, 20:27] = OBSTACLE
        k = widths.size // 2
        update_unsafe(unsafe, known, FREE, trail, widths, 10 - k, 14 + k, 20 - k, 27 + k)
        np.testing.assert_array_equal(unsafe, sweep_blocked(known != FREE, footprint) & ~trail)


def _env_view(
    map_name: str = "apartment", seed: int = 0, moves: int = 12, **config: object
) -> tuple[ExplorationEnv, RobotView]:
    env = ExplorationEnv(map_name=map_name, **config)
    _, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(moves):
        _, _, _, _, info = env.step(int(rng.choice(np.flatnonzero(info["action_mask"]))))
    return env, env.option_state().view()


def test_lattice_distances_and_astar_agree_with_the_reference_lattice() -> None:
    _, view = _env_view()
    lattice = pose_lattice(view.unsafe, np.zeros((1, 2), dtype=np.int64), view.cell, view.step)
    start = lattice.node_of(view.cell)
    moves = lattice.moves.copy()
    for m in range(len(MOVES)):  # the robot's own moves come from its sensing
        moves[m, start[0], start[1]] = bool(view.action_mask[m])
    reference = move_distance_field(moves, [start])
    dist = lattice_distances(view.unsafe, *view.cell, view.step, view.action_mask)
    np.testing.assert_array_equal(dist, reference)
    reachable = np.argwhere(dist > 0)
    for i, j in reachable[:: max(1, len(reachable) // 15)]:
        route = lattice_astar(view.unsafe, *view.cell, view.step, view.action_mask, int(i), int(j))
        assert route.size == dist[i, j]
        node = start
        for m in route.tolist():
            assert moves[m, node[0], node[1]]
            node = (node[0] + MOVES[m][0], node[1] + MOVES[m][1])
        assert node == (i, j)
    far = np.argwhere(dist < 0)[0]
    unreachable = lattice_astar(view.unsafe, *view.cell, view.step, view.action_mask, *map(int, far))
    assert unreachable.tolist() == [-1]


def _components8(mask: np.ndarray) -> list[set[tuple[int, int]]]:
    left = {tuple(p) for p in np.argwhere(mask)}
    groups = []
    while left:
        todo = [left.pop()]
        group = set(todo)
        while todo:
            r, c = todo.pop()
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    q = (r + dr, c + dc)
                    if q in left:
                        left.remove(q)
                        group.add(q)
                        todo.append(q)
        groups.append(group)
    return groups


def test_frontier_clusters_partition_each_frontier_into_bounded_pieces() -> None:
    _, view = _env_view("villa", moves=30)
    known = view.known
    frontier = frontier_cells(known == FREE, known == UNKNOWN)
    for max_size in (5, 16, 10_000):
        pixels, cluster, reps, sizes = frontier_clusters(known, FREE, UNKNOWN, max_size)
        assert {tuple(p) for p in pixels} == {tuple(p) for p in np.argwhere(frontier)}
        assert sizes.sum() == len(pixels) and (sizes <= max_size).all()
        assert np.bincount(cluster).tolist() == sizes.tolist()
        groups = _components8(frontier)
        for k in range(len(sizes)):  # each piece lies in one 8-connected frontier, its representative in it
            members = {tuple(p) for p in pixels[cluster == k]}
            assert sum(members <= g for g in groups) == 1
            assert tuple(reps[k]) in members
        if max_size == 10_000:
            assert len(sizes) == len(groups)


def test_targets_are_reachable_poses_with_gain_and_route_length() -> None:
    _, view = _env_view("house", moves=20)
    targets = frontier_targets(view)
    assert len(targets) > 3
    dist = lattice_distances(view.unsafe, *view.cell, view.step, view.action_mask)
    r0, c0 = view.cell[0] % view.step, view.cell[1] % view.step
    for k in range(len(targets)):
        r, c = targets.cells[k]
        assert (r - r0) % view.step == 0 and (c - c0) % view.step == 0
        assert dist[(r - r0) // view.step, (c - c0) // view.step] == targets.moves[k] > 0
        assert targets.gain_pixels[k] == remaining_gain(view, (int(r), int(c))) > 0
        assert max(abs(r - targets.frontier[k, 0]), abs(c - targets.frontier[k, 1])) <= 2 * view.resolution
    assert targets.distance == pytest.approx(targets.moves * 0.5)
    assert targets.gain == pytest.approx(targets.gain_pixels / 256.0)
    # utilities by hand for the first target
    assert gain_per_distance(targets)[0] == pytest.approx(targets.gain[0] / targets.distance[0])
    assert gain_minus_distance(targets, 0.5)[0] == pytest.approx(targets.gain[0] - 0.5 * targets.distance[0])
    best = best_target(targets, gain_per_distance(targets))
    route = plan_route(view, tuple(targets.cells[best]), int(targets.gain_pixels[best]))
    assert route is not None and len(route.moves) == targets.moves[best]


@pytest.mark.parametrize(("config", "candidates"), [
    ({}, "clusters"), ({"laser_fov": 90.0, "laser_range": 3.0}, "clusters"), ({}, "frontier_nodes"),
])
def test_incremental_planner_gives_the_targets_computed_from_scratch(config: dict, candidates: str) -> None:
    env = ExplorationEnv(map_name="office", **config)
    planner = FrontierPlanner(candidates=candidates)
    _, info = env.reset(seed=2)
    rng = np.random.default_rng(2)
    for step in range(80):
        view = env.option_state().view()
        if step % 3 != 1:  # also skip moments: the planner must catch up over several steps
            incremental = planner.targets(view)
            scratch = frontier_targets(view, candidates=candidates)
            for name in ("cells", "gain_pixels", "moves", "frontier", "cluster_size"):
                np.testing.assert_array_equal(getattr(incremental, name), getattr(scratch, name),
                                              err_msg=name)
            np.testing.assert_array_equal(planner.prepare(view).unsafe, view.unsafe)
        _, _, terminated, _, info = env.step(int(rng.choice(np.flatnonzero(info["action_mask"]))))
        if terminated:
            break
    snapshot = env.snapshot()  # a moment restored from a snapshot: the planner compares everything
    env.step(int(np.flatnonzero(info["action_mask"])[0]))
    planner.targets(env.option_state().view())
    env.restore(snapshot)
    view = env.option_state().view()
    scratch = frontier_targets(view, candidates=candidates)
    np.testing.assert_array_equal(planner.targets(view).cells, scratch.cells)


def test_one_planner_serves_both_candidate_sets_at_one_moment() -> None:
    _, view = _env_view("house", moves=20)
    planner = FrontierPlanner(candidates="clusters")
    nodes = planner.targets(view, "frontier_nodes")
    clusters = planner.targets(view)
    np.testing.assert_array_equal(nodes.cells, frontier_targets(view, candidates="frontier_nodes").cells)
    np.testing.assert_array_equal(clusters.cells, frontier_targets(view).cells)
    assert len(nodes) > len(clusters) > 0
    with pytest.raises(ValueError, match="candidate set"):
        planner.targets(view, "everything")


def _small_view(known: np.ndarray, cell: tuple[int, int], step: int = 3) -> RobotView:
    """A robot view of a hand-made map: a one-pixel robot, the test laser (6 px, 4° beams)."""
    return RobotView(
        known=known, free_value=FREE, unknown_value=UNKNOWN, cell=cell, action_mask=np.ones(4, dtype=bool),
        trail=np.zeros(known.shape, dtype=bool), step=step, footprint=np.zeros((1, 2), dtype=np.int64),
        resolution=4.0, scan=(TREE.d_row, TREE.d_col, TREE.skip), moment=(0, 0),
    )


def test_frontier_nodes_are_the_reachable_lattice_poses_near_the_frontier_with_brute_force_gains() -> None:
    rng = np.random.default_rng(11)
    for trial in range(4):
        known = _random_known(rng, (26, 31), p_obstacle=0.03)
        known[6:20, 5:25] = np.where(rng.random((14, 20)) < 0.08, OBSTACLE, FREE)  # a known room with clutter
        known[12, 14] = FREE
        view = _small_view(known, (12, 14))
        action_mask = np.array([view.unsafe[12 + 3 * dr, 14 + 3 * dc] == 0 and
                                not view.unsafe[12 + dr * np.arange(4), 14 + dc * np.arange(4)].any()
                                for dr, dc in MOVES])
        view = replace(view, action_mask=action_mask)
        targets = frontier_targets(view, candidates="frontier_nodes", frontier_radius_m=1.0)
        # brute force: the reference lattice's breadth-first search, every frontier pixel, every pose
        lattice = pose_lattice(known != FREE, np.zeros((1, 2), dtype=np.int64), view.cell, view.step)
        start = lattice.node_of(view.cell)
        moves = lattice.moves.copy()
        for m in range(len(MOVES)):
            moves[m, start[0], start[1]] = bool(view.action_mask[m])
        dist = move_distance_field(moves, [start])
        frontier = np.argwhere(frontier_cells(known == FREE, known == UNKNOWN))
        expected = {}
        for i, j in np.argwhere(dist > 0):
            r, c = lattice.cell_of((int(i), int(j)))
            near = ((frontier - (r, c)) ** 2).sum(axis=1)
            gain = _slow_gain(known, r, c)
            if near.size and near.min() <= 4 * 4 and gain >= 1:  # 1 m at 4 px/m, Euclidean
                expected[(r, c)] = (int(dist[i, j]), gain, int((near <= 16).sum()))
        got = {(int(r), int(c)): (int(m), int(g), int(n)) for (r, c), m, g, n in
               zip(targets.cells, targets.moves, targets.gain_pixels, targets.cluster_size, strict=True)}
        assert got == expected, trial
        assert len(got) > 5, trial
        for (r, c), f in zip(targets.cells.tolist(), targets.frontier.tolist(), strict=True):
            assert frontier_cells(known == FREE, known == UNKNOWN)[f[0], f[1]]
            assert (r - f[0]) ** 2 + (c - f[1]) ** 2 == min(((frontier - (r, c)) ** 2).sum(axis=1))


def test_room_search_matches_the_component_of_non_doorway_pixels() -> None:
    for map_name, moves in (("apartment", 15), ("villa", 40)):
        _, view = _env_view(map_name, moves=moves)
        width = round(1.2 * view.resolution)
        narrow = narrow_pixels(view.known, FREE, UNKNOWN, width)
        labels, _ = label_components((view.known == FREE) & ~narrow)
        room = find_room(view)
        label = labels[view.cell]
        expected = labels == label if label >= 0 else np.zeros_like(narrow)
        np.testing.assert_array_equal(room.mask, expected)
        assert room.size == expected.sum()


def test_narrow_pixels_mark_a_doorway_not_a_room() -> None:
    known = np.full((20, 41), FREE, dtype=np.uint8)
    known[:, 20] = OBSTACLE  # a wall with a door of 4 pixels
    known[8:12, 20] = FREE
    known[0, :] = known[-1, :] = OBSTACLE
    narrow = narrow_pixels(known, FREE, UNKNOWN, 5)
    assert narrow[8:12, 20].all() and narrow.sum() == 4


def test_sectors_cover_every_target_around_the_robot() -> None:
    _, view = _env_view("villa", moves=25)
    targets = frontier_targets(view)
    sectors = np.stack([in_direction(targets, d) for d in range(4)])
    assert sectors.any(axis=0).all()
    d_row = targets.cells[:, 0] - view.cell[0]
    d_col = targets.cells[:, 1] - view.cell[1]
    assert (d_row[sectors[0]] < 0).all() and (d_col[sectors[3]] > 0).all()
    with pytest.raises(ValueError, match="direction"):
        in_direction(targets, 4)


def test_a_route_ends_when_reached_seen_or_blocked() -> None:
    env, view = _env_view("apartment", moves=4)
    targets = frontier_targets(view)
    k = best_target(targets, gain_per_distance(targets))
    route = plan_route(view, tuple(targets.cells[k]), int(targets.gain_pixels[k]))
    assert route is not None
    scratch = GainScratch()
    assert route_end(view, route, switch_fraction=0.5, scratch=scratch) is None
    fake = Route(route.target, route.moves, 10**9, route.start, route.step)  # its gain "collapsed"
    assert route_end(view, fake, switch_fraction=0.5, scratch=scratch) == "seen"
    assert route_end(view, fake, switch_fraction=None, scratch=scratch) is None
    off = Route(route.target, route.moves, 1, (route.start[0] + 1, route.start[1]), route.step)
    assert route_end(view, off, switch_fraction=None) == "blocked"
    ends = []
    while True:
        end = route_end(env.option_state().view(), route, switch_fraction=None)
        if end is not None:
            ends.append(end)
            break
        env.step(route.next_move)
    assert ends == ["reached"] and env.robot_cell == route.target


def test_selection_rule_and_planner_check_their_settings() -> None:
    with pytest.raises(ValueError, match="utility"):
        SelectionRule("closest")
    with pytest.raises(ValueError, match="switch_fraction"):
        SelectionRule(switch_fraction=1.0)
    with pytest.raises(ValueError, match="cluster_length_m"):
        FrontierPlanner(cluster_length_m=math.nan)
    with pytest.raises(ValueError, match="frontier_radius_m"):
        FrontierPlanner(frontier_radius_m=0.0)
    with pytest.raises(ValueError, match="candidate set 'all'"):
        SelectionRule(candidates="all")
    with pytest.raises(ValueError, match="switch_below_pixels"):
        SelectionRule(switch_below_pixels=-1)


def test_the_switch_floor_ends_a_route_whose_gain_left_is_small() -> None:
    _, view = _env_view("apartment", moves=4)
    targets = frontier_targets(view)
    k = best_target(targets, gain_per_distance(targets))
    route = plan_route(view, tuple(targets.cells[k]), int(targets.gain_pixels[k]))
    assert route is not None
    left = remaining_gain(view, route.target)
    assert left > 0
    assert route_end(view, route, switch_fraction=0.5, switch_below_pixels=left) is None
    assert route_end(view, route, switch_fraction=0.5, switch_below_pixels=left + 1) == "seen"
    assert route_end(view, route, switch_fraction=None, switch_below_pixels=left + 1) is None


def test_the_planner_s_room_is_find_room_s_at_every_step() -> None:
    # along a classic episode, with steps that see nothing new (the room is then reused where
    # the robot stays in it) and steps back and forth between rooms
    env = ExplorationEnv(map_name="apartment")
    explorer = UtilityExplorer(env)
    obs, info = env.reset(seed=1)
    reused = 0
    last = None
    for _ in range(400):
        a = explorer(obs, info)
        if explorer.done:
            break
        obs, _, terminated, truncated, info = env.step(a)
        if terminated or truncated:
            break
        view = explorer.planner.prepare(env.option_state().view())
        room = explorer.planner.room(view)
        want = find_room(view)
        assert room.size == want.size
        assert np.array_equal(room.mask, want.mask)
        reused += room is last
        last = room
    assert reused > 0


def test_the_four_sectors_at_once_are_each_sector() -> None:
    _, view = _env_view("villa", moves=30)
    targets = frontier_targets(view)
    assert len(targets) > 4
    both = in_directions(targets)
    for d in range(4):
        assert np.array_equal(both[d], in_direction(targets, d))
