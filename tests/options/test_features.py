"""Options that describe themselves: OptionSet stacks and checks their features, the wrapper and
both batch paths report the same ones."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import oi  # noqa: F401
from oi.envs.exploration import SMALL_MAP
from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.options import (
    Option,
    OptionBatch,
    OptionError,
    OptionFeaturesObservation,
    OptionSet,
    OptionsWrapper,
)
from oi.options.library.moves import MOVE_FEATURES, move_options


def _options(first=lambda s: [float(s), 1.0], second=lambda s: [0.0, -2.0]) -> OptionSet:
    return OptionSet([
        Option("a", lambda s: True, lambda s: 1, features=first),
        Option("b", lambda s: s > 2, lambda s: 1, features=second),
    ], feature_names=("position", "kind"))


def test_the_set_stacks_the_features_of_the_options_it_asks() -> None:
    options = _options()
    assert options.feature_names == ("position", "kind") and options.n_features == 2
    out = options.features(5)
    assert out.dtype == np.float32 and out.shape == (2, 2)
    np.testing.assert_array_equal(out, [[5.0, 1.0], [0.0, -2.0]])
    only_a = options.features(7, which=np.array([True, False]))
    np.testing.assert_array_equal(only_a, [[7.0, 1.0], [0.0, 0.0]])  # rows not asked: zeros


def test_a_description_of_the_wrong_length_names_the_option_the_state_and_the_value() -> None:
    options = _options(second=lambda s: [1.0, 2.0, 3.0])
    with pytest.raises(OptionError, match=r"option 'b' described itself with \[1.0, 2.0, 3.0\] in state 4"
                       r".*expected 2 values \(position, kind\)"):
        options.features(4)


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_a_feature_that_is_not_finite_is_named(bad: float) -> None:
    options = _options(first=lambda s: [1.0, bad])
    with pytest.raises(OptionError, match=rf"option 'a': feature 'kind' is {bad!r} in state 3"):
        options.features(3)


def test_a_feature_function_that_raises_is_named() -> None:
    options = _options(first=lambda s: [1.0 / 0.0, 1.0])
    with pytest.raises(OptionError, match="option 'a' failed to describe itself in state 3: ZeroDivision"):
        options.features(3)


def test_feature_names_and_features_go_together() -> None:
    described = Option("a", lambda s: True, lambda s: 0, features=lambda s: [1.0])
    silent = Option("b", lambda s: True, lambda s: 0)
    assert OptionSet([described]).n_features == 0  # a set without names does not describe its options
    with pytest.raises(ConfigError, match=r"option\(s\) \['b'\] have no features"):
        OptionSet([described, silent], feature_names=("x",))
    with pytest.raises(ConfigError, match="have no features"):
        OptionSet([silent], feature_names=("x",))
    with pytest.raises(ConfigError, match="unique"):
        OptionSet([described], feature_names=("x", "x"))
    with pytest.raises(ConfigError, match="empty"):
        OptionSet([described], feature_names=())
    with pytest.raises(ConfigError, match="features must be callable"):
        Option("c", lambda s: True, lambda s: 0, features=[1.0])  # type: ignore[arg-type]
    assert OptionSet([silent]).n_features == 0 and OptionSet([silent]).features(0).shape == (1, 0)


class Line(gym.Env):
    """Walk right along a line of 6 cells; the episode ends at the last one."""

    observation_space = gym.spaces.Discrete(6)
    action_space = gym.spaces.Discrete(2)

    def reset(self, *, seed=None, options=None):  # type: ignore[override]
        super().reset(seed=seed)
        self.s = 0
        return self.s, {}

    def step(self, action):  # type: ignore[override]
        self.s = min(5, self.s + 1) if action == 1 else self.s
        return self.s, 0.0, self.s == 5, False, {}


def test_the_wrapper_reports_features_beside_the_observation_and_zeros_after_the_end() -> None:
    env = OptionsWrapper(Line(), _options())
    _, info = env.reset(seed=0)
    np.testing.assert_array_equal(info["option_features"], [[0.0, 1.0], [0.0, 0.0]])  # b unavailable
    for s in range(1, 5):
        _, _, terminated, _, info = env.step(0)
        expected_b = [0.0, -2.0] if s > 2 else [0.0, 0.0]
        np.testing.assert_array_equal(info["option_features"], [[s, 1.0], expected_b])
        np.testing.assert_array_equal(env.option_features, info["option_features"])
    _, _, terminated, _, info = env.step(0)
    assert terminated and not info["option_features"].any()
    quiet = OptionsWrapper(Line(), _options(), features=False)
    _, info = quiet.reset(seed=0)
    assert "option_features" not in info and not quiet.describes


def test_the_dict_observation_joins_observation_features_and_mask() -> None:
    env = OptionFeaturesObservation(OptionsWrapper(Line(), _options()))
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    obs, *_ = env.step(0)
    assert obs["observation"] == 1 and obs["option_available"].tolist() == [1, 0]
    np.testing.assert_array_equal(obs["option_features"], [[1.0, 1.0], [0.0, 0.0]])
    with pytest.raises(ConfigError, match="do not describe themselves"):
        OptionFeaturesObservation(OptionsWrapper(Line(), OptionSet([Option("a", bool, int)])))


def _features_run(path: str, steps: int = 150) -> list[np.ndarray]:
    """Features of the described move options over random choices with interruptions, on the
    vectorised batch path, the general batch path, or one wrapper per environment."""
    B = 3
    envs = [ExplorationEnv(map_name=SMALL_MAP, max_steps=60) for _ in range(B)]
    factory = lambda env: move_options(env, "straight", features=True)  # noqa: E731
    rng = np.random.default_rng(1)
    trace = []
    if path == "wrappers":
        wrappers = [OptionsWrapper(env, factory) for env in envs]
        infos = [w.reset(seed=10 + i)[1] for i, w in enumerate(wrappers)]
        running = np.full(B, -1)
        for _ in range(steps):
            features = np.stack([info["option_features"] for info in infos])
            available = np.stack([info["option_available"] for info in infos])
            trace.append(features)
            start = (running < 0) | (rng.random(B) < 0.2)
            chosen = np.argmax(np.where(available, rng.random((B, 4)), -1.0), axis=1)
            option = np.where(start, chosen, running)
            for i, w in enumerate(wrappers):
                _, _, term, trunc, infos[i] = w.step((int(option[i]), bool(start[i])))
                running[i] = -1 if infos[i]["option_finished"] else option[i]
                if term or trunc:
                    infos[i] = w.reset()[1]
                    running[i] = -1
        return trace
    batch = OptionBatch(envs, factory, vectorised=path == "vectorised")
    assert batch.is_vectorised == (path == "vectorised") and batch.n_features == len(MOVE_FEATURES)
    for i in range(B):
        batch.reset_one(i, seed=10 + i)
    option = np.full(B, -1)
    for _ in range(steps):
        trace.append(batch.features.copy())
        start = (batch.running < 0) | (rng.random(B) < 0.2)
        chosen = np.argmax(np.where(batch.available, rng.random((B, 4)), -1.0), axis=1)
        option = np.where(start, chosen, option)
        *_, terminated, truncated, _, _ = batch.step(option, start)
        for i in np.flatnonzero(terminated | truncated):
            batch.reset_one(int(i))
    return trace


def test_the_wrapper_and_both_batch_paths_give_the_same_features() -> None:
    vectorised, general, wrappers = (_features_run(p) for p in ("vectorised", "general", "wrappers"))
    for step, (a, b, c) in enumerate(zip(vectorised, general, wrappers, strict=True)):
        np.testing.assert_array_equal(a, b, err_msg=f"vectorised and general paths at step {step}")
        np.testing.assert_array_equal(b, c, err_msg=f"general path and wrappers at step {step}")
    running = np.stack(vectorised)[..., 0]
    assert running.sum() > 50 and (running.sum(axis=2) <= 1).all()  # at most one option runs
