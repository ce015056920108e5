"""The methods as options (oi.options.library.methods, oi.explorers.methods): the reference's
option run uninterrupted is frontier-gain-nodes, every method names a reachable target, the
features describe what follows, and the teacher's costs are those of the simulated episodes."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from tests.option_helpers import explorer_cells, first_option_cells

from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.episode import run_episode
from oi.explorers.methods import (
    METHOD_FEATURES,
    METHODS,
    MethodsExplorer,
    method_costs,
    method_moment,
    teacher_chooser,
)
from oi.explorers.registry import make_explorer
from oi.options import OptionsWrapper
from oi.options.library import resolve_options
from oi.options.library.methods import METHOD_OPTION_FEATURES
from oi.planning.targets import FRONTIER_NODES_RULE


def test_the_reference_option_uninterrupted_is_frontier_gain_nodes() -> None:
    env = ExplorationEnv(map_name="house-1000003", max_steps=10000)
    wrapped = OptionsWrapper(ExplorationEnv(map_name="house-1000003", max_steps=10000),
                             resolve_options("methods"))
    assert wrapped.options.names[0] == "method_gain-nodes" and len(wrapped.options) == len(METHODS) + 4
    assert first_option_cells(wrapped, 1) == explorer_cells(env, 1, FRONTIER_NODES_RULE)


def test_methods_explorer_defaults_to_the_reference_and_features_describe_what_follows() -> None:
    env = ExplorationEnv(map_name="apartment", max_steps=10000)
    reference = run_episode(env, make_explorer("frontier-gain-nodes", env), seed=0)
    explorer = MethodsExplorer(env)
    result = run_episode(env, explorer, seed=0)
    assert result.path_length == reference.path_length and result.collisions == 0
    features = np.stack([f for f, _, _ in explorer.log])
    at = {name: k for k, name in enumerate(METHOD_FEATURES)}
    assert features.shape[1:] == (len(METHODS), len(METHOD_FEATURES))
    ref = features[:, 0]
    assert (ref[:, at["is_reference"]] == 1).all()
    # a tour that starts with the target is at least the route there; the least detour is 0
    assert (ref[:, at["tour_m"]] >= ref[:, at["route_m"]] - 1e-9).all()
    assert np.allclose(features[:, :, at["detour_m"]].min(1), 0)
    assert (features[:, :, at["agree"]] <= 1).all() and (ref[:, at["agree"]] >= 1 / len(METHODS)).all()


def first_moment() -> tuple[ExplorationEnv, MethodsExplorer, Any, Any]:
    """The methods' first decision on house-1000001 (seed 0): env, explorer, view, moment."""
    env = ExplorationEnv(map_name="house-1000001", max_steps=10000)
    env.reset(seed=0)
    explorer = MethodsExplorer(env)
    view = explorer.planner.prepare(env.option_state().view())
    return env, explorer, view, method_moment(view, explorer.planner)


def test_method_costs_are_the_simulated_episode_lengths() -> None:
    env, explorer, view, moment = first_moment()
    costs = method_costs(env, explorer.planner, view, moment, slack=math.inf)
    # the reference's cost is its own episode's length (it starts here and then goes on by itself)
    reference = run_episode(env, make_explorer("frontier-gain-nodes", env), seed=0)
    assert costs[0] == reference.steps
    assert np.isfinite(costs).all() and (costs > 0).all()
    # the teacher acting on these costs is not longer than the reference on this house
    teacher = run_episode(env, MethodsExplorer(env, teacher_chooser()), seed=0)
    assert teacher.success and teacher.collisions == 0 and teacher.steps <= reference.steps


def test_option_features_have_the_running_and_move_columns() -> None:
    wrapped = OptionsWrapper(ExplorationEnv(map_name="studio"), resolve_options("methods"))
    _, info = wrapped.reset(seed=0)
    feats = np.asarray(info["option_features"])
    assert feats.shape == (len(METHODS) + 4, len(METHOD_OPTION_FEATURES))
    available = np.asarray(info["option_available"], dtype=bool)
    moves = np.arange(len(feats)) >= len(METHODS)
    assert (feats[moves & available, -1] == 1).all() and (moves & available).any()
    assert (feats[~moves, -1] == 0).all() and available[0]


def test_the_optimistic_lookahead_costs_every_target_without_touching_the_environment() -> None:
    from oi.explorers.methods import optimistic_costs

    env, explorer, view, moment = first_moment()
    known = env.known_map.copy()
    costs = optimistic_costs(env, explorer.planner, view, moment)
    assert np.array_equal(env.known_map, known) and env.elapsed_steps == 0
    present = np.array([t is not None for t in moment.targets])
    assert np.isnan(costs[~present]).all() and (costs[present] > 0).all() and (costs[present] <= 3000).all()
    # the same target, the same cost
    same = [k for k, t in enumerate(moment.targets) if t is not None and t[:2] == moment.targets[0][:2]]
    assert len(set(costs[same].tolist())) == 1
