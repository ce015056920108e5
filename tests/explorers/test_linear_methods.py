"""The linear chooser over the methods (oi.explorers.linear_methods): the reference-initialised
weights are frontier-gain-nodes exactly, phi's columns are what its docstring says, and weights
files round-trip and refuse bad contents with a message naming the value."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from oi.envs.exploration.env import ExplorationEnv
from oi.explorers.episode import run_episode
from oi.explorers.linear_methods import (
    PHI_NAMES,
    PHI_SIZE,
    linear_chooser,
    load_weights,
    phi,
    progress,
    reference_weights,
    save_weights,
)
from oi.explorers.methods import METHOD_FEATURES, METHODS, MethodsExplorer
from oi.explorers.registry import make_explorer

K, F = len(METHODS), len(METHOD_FEATURES)


def cells_of(env: ExplorationEnv, policy, seed: int = 0) -> list[tuple[int, int]]:
    """The robot's cells along an episode of ``policy``."""
    cells: list[tuple[int, int]] = []
    run_episode(env, policy, seed=seed, on_step=lambda: cells.append(tuple(env.option_state().view().cell)))
    return cells


def test_reference_weights_are_frontier_gain_nodes_exactly() -> None:
    env = ExplorationEnv(map_name="apartment", max_steps=10000)
    reference = cells_of(env, make_explorer("frontier-gain-nodes", env))
    explorer = MethodsExplorer(env, linear_chooser(reference_weights()))
    assert cells_of(env, explorer) == reference and len(reference) > 20
    at = METHOD_FEATURES.index("is_reference")
    assert explorer.log and all(f[k, at] == 1 for f, k, _ in explorer.log)


def test_a_weight_on_one_method_follows_that_method() -> None:
    env = ExplorationEnv(map_name="apartment", max_steps=10000)
    w = reference_weights(0.0)
    w[PHI_NAMES.index("method:largest")] = 1.0
    explorer = MethodsExplorer(env, linear_chooser(w))
    result = run_episode(env, explorer, seed=0)
    reference = run_episode(env, make_explorer("frontier-gain-nodes", env), seed=0)
    assert result.success and result.collisions == 0
    assert all(k == METHODS.index("largest") for _, k, _ in explorer.log)
    assert result.path_length != reference.path_length


def test_phi_columns_on_a_known_input() -> None:
    f = np.zeros((K, F))
    f[:, METHOD_FEATURES.index("route_m")] = np.arange(K, dtype=float)  # 0, 1, ..., 6 m
    f[0, METHOD_FEATURES.index("is_reference")] = f[3, METHOD_FEATURES.index("is_reference")] = 1.0
    f[:, METHOD_FEATURES.index("total_gain_m2")] = 10.0
    f[2, METHOD_FEATURES.index("detour_m")] = -3.0  # a negative value keeps its sign
    out = phi(f, known_free_m2=30.0, decisions=25)
    assert out.shape == (K, PHI_SIZE) and len(PHI_NAMES) == PHI_SIZE == 1 + 3 * F + 3 * K
    assert progress(30.0, 10.0, 25) == (0.25, 0.5) and progress(0.0, 0.0, 80) == (0.0, 1.0)
    col = {name: j for j, name in enumerate(PHI_NAMES)}
    assert out[:, col["is_reference"]].tolist() == [1, 0, 0, 1, 0, 0, 0]
    assert np.allclose(out[:, col["x:route_m"]], np.log1p(np.arange(K)))
    assert np.allclose(out[:, col["dx:route_m"]], np.log1p(np.arange(K)))  # the reference's is log1p(0)
    assert out[2, col["x:detour_m"]] == pytest.approx(-np.log(4.0))
    assert np.allclose(out[:, col["early*dx:route_m"]], 0.25 * np.log1p(np.arange(K)))
    assert out[:, col["dx:total_gain_m2"]].tolist() == [0.0] * K
    assert np.array_equal(out[:, col["method:gain-nodes"]:col["method:gain-clusters"] + 1], np.eye(K))
    assert np.array_equal(out[:, col["early*method:gain-nodes"]:col["early*method:gain-clusters"] + 1],
                          0.25 * np.eye(K))
    assert np.array_equal(out[:, col["late*method:gain-nodes"]:], 0.5 * np.eye(K))
    with pytest.raises(ValueError, match=r"\(7, 14\), got \(7, 3\)"):
        phi(np.zeros((K, 3)), 1.0, 0)


@pytest.mark.parametrize("suffix", [".npz", ".json"])
def test_weights_round_trip(tmp_path: Path, suffix: str) -> None:
    w = np.linspace(-1, 1, PHI_SIZE)
    s = np.linspace(0.5, 2, PHI_SIZE)
    save_weights(tmp_path / f"w{suffix}", w, s)
    got_w, got_s = load_weights(tmp_path / f"w{suffix}")
    assert np.array_equal(got_w, w) and np.array_equal(got_s, s)
    assert [p.name for p in tmp_path.iterdir()] == [f"w{suffix}"]  # no temporary left behind


def test_bad_weights_are_refused_naming_the_value(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=rf"weights must have shape \({PHI_SIZE},\), got \(3,\)"):
        linear_chooser(np.zeros(3))
    with pytest.raises(ValueError, match=r"weights must be finite, got \[nan\]"):
        linear_chooser(np.r_[np.nan, np.zeros(PHI_SIZE - 1)])
    with pytest.raises(ValueError, match=r"scale must be positive, got \[-1.0\]"):
        linear_chooser(np.zeros(PHI_SIZE), np.r_[-1.0, np.ones(PHI_SIZE - 1)])
    with pytest.raises(ValueError, match=r"must end in .npz or .json, got '.*w.txt'"):
        save_weights(tmp_path / "w.txt", np.zeros(PHI_SIZE))
    bad = tmp_path / "short.json"
    bad.write_text(json.dumps({"weights": [1.0, 2.0]}))
    with pytest.raises(ValueError, match=r"short.json.*weights must have shape .*got \(2,\)"):
        load_weights(bad)
    empty = tmp_path / "empty.npz"
    np.savez(empty, other=np.zeros(2))
    with pytest.raises(ValueError, match=r"empty.npz' has no 'weights' entry"):
        load_weights(empty)
    with pytest.raises(ValueError, match=r"cannot read weights file .*missing.npz"):
        load_weights(tmp_path / "missing.npz")
    garbled = tmp_path / "garbled.json"
    garbled.write_text("{not json")
    with pytest.raises(ValueError, match=r"cannot read weights file .*garbled.json"):
        load_weights(garbled)
