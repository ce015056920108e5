"""The gain cache that updates cached optimistic gains from the changes of the known map
(:mod:`oi.planning.gain_cache`): every gain it holds is the one a fresh scan gives, and the
planner's targets are those computed from scratch, along whole episodes."""

from __future__ import annotations

import numpy as np
import pytest

from oi.envs.exploration.constants import FREE, OBSTACLE, UNKNOWN
from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.utility import RULES, UtilityExplorer
from oi.planning.frame import flat_gain, flat_tree
from oi.planning.gain_cache import GainCache, refresh_tracked, sync_changes, tracked_gain
from oi.planning.targets import FrontierPlanner, frontier_targets
from oi.planning.view import RobotView

_FIELDS = ("cells", "gain_pixels", "gain", "moves", "distance", "frontier", "cluster_size")


def _fresh_gains_hold(planner: FrontierPlanner, view: RobotView) -> None:
    """Assert that every cached gain of the planner equals a fresh scan."""
    frame = planner.frame(view)
    offset, local, skip, side = frame.tree
    seen = np.zeros(side * side, dtype=np.uint8)
    flat = frame.known.reshape(-1)
    width = frame.known.shape[1]
    rows, cols = np.nonzero(frame.gain_map >= 0)
    for r, c in zip(rows.tolist(), cols.tolist(), strict=True):
        fresh = flat_gain(flat, view.free_value, view.unknown_value, r * width + c, offset, local, skip, seen,
                          -1)
        assert frame.gain_map[r, c] == fresh, (r, c)
    assert not np.any(frame.gain_map <= -2)  # the planner keeps no bounds


@pytest.mark.parametrize(("house", "config"), [
    ("house-1000000", {}), ("house-1000002", {}), ("house-1000003", {"laser_fov": 90.0, "laser_range": 3.0}),
])
def test_cached_targets_are_the_targets_from_scratch_over_whole_episodes(house: str, config: dict) -> None:
    env = ExplorationEnv(map_name=house, max_steps=400, **config)
    explorer = UtilityExplorer(env, RULES["frontier-gain-nodes"])
    planner = explorer.planner
    obs, info = env.reset(seed=0)
    kept = 0
    for step in range(400):
        view = planner.prepare(env.option_state().view())
        for candidates in ("frontier_nodes", "clusters"):
            cached = planner.targets(view, candidates)
            scratch = frontier_targets(view, candidates=candidates, exclude=planner.reached)
            for name in _FIELDS:  # bit-identical, gains included
                np.testing.assert_array_equal(getattr(cached, name), getattr(scratch, name),
                                              err_msg=f"{name} at step {step}")
        if step % 10 == 0:
            _fresh_gains_hold(planner, view)
        cache = planner.gain_cache  # built once the targets were asked at a few moments in a row
        if cache is not None:
            kept = max(kept, int((cache.slots >= 0).sum()))
        action = explorer(obs, info)
        if explorer.done:
            break
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    assert step > 50
    assert kept > 20  # what the scans of many poses reached was kept (and so updated, not rescanned)
    # a restored snapshot takes the known map back: the planner's gains still hold
    snapshot = env.snapshot()
    for _ in range(3):
        env.step(int(np.flatnonzero(env.option_state().action_mask)[0]))
        planner.targets(planner.prepare(env.option_state().view()))
    env.restore(snapshot)
    view = planner.prepare(env.option_state().view())
    cached = planner.targets(view, "frontier_nodes")
    scratch = frontier_targets(view, candidates="frontier_nodes", exclude=planner.reached)
    np.testing.assert_array_equal(cached.gain_pixels, scratch.gain_pixels)
    _fresh_gains_hold(planner, view)


def _tiny() -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray, int], GainCache]:
    """A 12 x 12 frame, walls around, unknown inside, a 3-pixel scan tree (straight beams)."""
    known = np.full((12, 12), UNKNOWN, dtype=np.uint8)
    known[0, :] = known[-1, :] = known[:, 0] = known[:, -1] = OBSTACLE
    d_row, d_col, skip = [], [], []
    for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):  # four beams of three pixels, each a chain
        start = len(d_row)
        for k in range(1, 4):
            d_row.append(dr * k)
            d_col.append(dc * k)
        skip.extend([start + 3] * 3)
    tree = flat_tree(np.array(d_row), np.array(d_col), np.array(skip), 12)
    return known, np.zeros_like(known, dtype=bool), tree, GainCache(known.shape, tree[1], tree[3])


def test_changes_update_a_cached_gain_without_a_scan_and_a_known_pixel_changed_forgets_it() -> None:
    known, trail, (offset, local, skip, side), cache = _tiny()
    gain_map = np.full(known.shape, -1, dtype=np.int64)
    seen = np.zeros(side * side, dtype=np.uint8)
    cache.reserve(2)

    def gain(r: int, c: int) -> int:
        return int(tracked_gain(known.reshape(-1), FREE, UNKNOWN, gain_map, cache.slots, cache.counts,
                                cache.nodes, cache.free, cache.top, r, c, offset, local, skip, seen, -1))

    assert gain(5, 5) == 13  # itself and 3 pixels on each beam
    live = known.copy()

    def change(r: int, c: int, value: int, *more: tuple[int, int, int]) -> None:
        for rr, cc, vv in ((r, c, value), *more):  # one step's changes
            live[rr, cc] = vv
        *box, n = sync_changes(live, known, trail, trail.copy(), 0, 0, 12, 0, 12, cache.changed, cache.old)
        refresh_tracked(known, FREE, UNKNOWN, trail, np.zeros(1, dtype=np.int64), np.zeros_like(trail),
                        np.zeros_like(trail), gain_map, 4, *box, cache.changed, cache.old, n, cache.slots,
                        cache.counts, cache.nodes, cache.free, cache.top, offset, local, skip, cache.by_pixel,
                        cache.by_pixel_start, cache.old_at, True)

    change(5, 7, FREE)  # counted, now free: one less, kept without a scan
    assert gain_map[5, 5] == 12 and cache.slots[5, 5] >= 0
    change(5, 9, OBSTACLE)  # not reached (the beam's end lies at (5, 8)): nothing changes
    assert gain_map[5, 5] == 12
    change(3, 5, OBSTACLE)  # reached, now an obstacle: neither it nor (2, 5) behind it counts
    assert gain_map[5, 5] == 10 == flat_gain(known.reshape(-1), FREE, UNKNOWN, 5 * 12 + 5, offset, local,
                                             skip, seen, -1)
    change(2, 5, FREE)  # unknown but hidden behind (3, 5), not reached: nothing changes
    assert gain_map[5, 5] == 10 and cache.slots[5, 5] >= 0
    change(5, 7, UNKNOWN)  # a known pixel back to unknown (a restored snapshot): forgotten
    assert gain_map[5, 5] == -1
    assert gain(5, 5) == 11
    change(5, 3, FREE, (5, 4, OBSTACLE))  # one step: (5, 3) turned free and hidden, (5, 4) blocks
    assert gain_map[5, 5] == 8 == flat_gain(known.reshape(-1), FREE, UNKNOWN, 5 * 12 + 5, offset, local, skip,
                                            seen, -1)
