"""A planner option set computes its availability and features for the whole set at once
(:class:`oi.options.library.planners.PlannerOptionSet`); over whole episodes, with random choices
and interruptions, they equal what each option's own ``initiation`` and ``features`` say (the
generic :class:`oi.options.OptionSet` path), and a set built out of order is refused."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.options import OptionSet, OptionsWrapper
from oi.options.library import resolve_options
from oi.options.library.planners import PlannerOptionSet


def _episode_checks(library: str, map_name: str, seed: int, steps: int) -> int:
    env = OptionsWrapper(ExplorationEnv(map_name=map_name, max_steps=steps), resolve_options(library))
    options = env.options
    assert isinstance(options, PlannerOptionSet)
    rng = np.random.default_rng(seed)
    _, info = env.reset(seed=seed)
    running, checked, starts = -1, 0, set()
    for _ in range(steps):
        state = env.option_state
        which = info["option_available"].copy()
        if running >= 0:
            which[running] = True
        # the wrapper asked the fast path; now each option, one by one
        assert info["option_available"].tolist() == OptionSet.available_mask(options, state).tolist()
        assert np.array_equal(info["option_features"], OptionSet.features(options, state, which))
        table = options.shared.table(state)  # and each member describing itself on the table
        own = np.stack([m.describe(table, state) for m in options.shared.members]).astype(np.float32)
        own[~which] = 0.0
        assert np.array_equal(info["option_features"], own)
        checked += 1
        if running < 0 or rng.random() < 0.15:  # a random interruption now and then
            running = int(rng.choice(np.flatnonzero(info["option_available"])))
            starts.add(running)
            _, _, terminated, truncated, info = env.step((running, True))
        else:
            _, _, terminated, truncated, info = env.step(running)
        if info["option_finished"]:
            running = -1
        if terminated or truncated:
            break
    assert len(starts) >= 3  # several options (ranks, moves) were run and described
    return checked


@pytest.mark.parametrize("library, map_name, seed", [
    ("targets-nodes-8", "apartment", 0),
    ("targets-8", "house-1000001", 1),
    ("planners", "apartment", 2),
    ("planners-ranked", "apartment", 3),
])
def test_the_set_at_once_equals_each_option_asked_in_turn(library: str, map_name: str, seed: int) -> None:
    assert _episode_checks(library, map_name, seed, 250) > 50


def test_a_planner_set_out_of_its_planners_order_is_refused() -> None:
    options = resolve_options("targets-3")(ExplorationEnv(map_name="apartment"))
    assert isinstance(options, PlannerOptionSet)
    swapped: list[Any] = [options[1], options[0], *list(options)[2:]]
    with pytest.raises(ConfigError, match="target_2"):
        PlannerOptionSet(swapped, options.shared)
    with pytest.raises(ConfigError, match="registered options"):
        PlannerOptionSet(list(options)[:-1], options.shared)
