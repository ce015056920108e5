"""Environments as runners step them: seeding, options, auto-reset, episode records, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from oi.agents.deep.actor import Choice
from oi.agents.deep.config import RunConfig
from oi.errors import ConfigError, MapError
from oi.runners.envs import EnvBatch, env_factory, env_seeds, network_shape


def small(**fields: object) -> RunConfig:
    settings: dict[str, object] = {"map_name": "small", "max_episode_steps": 7, "workers": 2, **fields}
    return RunConfig(**settings)  # type: ignore[arg-type]


def test_seeds_are_derived_and_distinct() -> None:
    assert env_seeds(0, 4) == env_seeds(0, 4)
    assert len(set(env_seeds(0, 4))) == 4
    assert env_seeds(0, 4) != env_seeds(1, 4)
    assert env_seeds(0, 4) != env_seeds(0, 4, generation=800)


def test_auto_reset_and_records_with_primitive_actions() -> None:
    envs = EnvBatch(small(), env_seeds(0, 2), options=False, worker_offset=3)
    obs = envs.reset()
    assert obs.shape == (2, *envs.observation_shape) and obs.dtype == np.uint8
    assert envs.available is None and envs.n_choices == 4
    finished = []
    for _ in range(7):
        step = envs.step(Choice(np.zeros(2, dtype=np.int64), np.ones(2, dtype=bool), np.zeros(2)))
        finished += step.finished
    # the cap of 7 steps truncates both episodes on the 7th step (unless one succeeded first)
    assert sorted(r.worker for r in finished) == [3, 4]
    assert all(r.episode == 1 and r.length == 7 for r in finished)
    assert step.truncated.all() or step.terminal.any()
    assert envs.lengths.tolist() == [0, 0]


def test_options_run_with_the_environments_and_report_masks_and_natural_ends() -> None:
    envs = EnvBatch(small(max_episode_steps=50), env_seeds(0, 2), options=True)
    envs.reset()
    assert envs.n_choices == 4 and envs.available is not None and envs.option_finished.all()
    option = np.argmax(envs.available, axis=1)
    step = envs.step(Choice(option, np.ones(2, dtype=bool), np.zeros(2), envs.available))
    for _ in range(30):
        if step.option_finished.any():
            break
        step = envs.step(Choice(option, np.zeros(2, dtype=bool), np.zeros(2), step.available))
    assert step.option_finished.any()  # a straight move option ran into a wall, without collision


def test_network_shape_of_a_run() -> None:
    n, shape = network_shape(small(), options=True)
    assert n == 4 and shape[-2:] == (80, 80)
    n_one_step, _ = network_shape(small(options="moves-one-step"), options=True)
    assert n_one_step == 4


def test_missing_map_is_a_map_error() -> None:
    with pytest.raises(MapError, match="no-such-map"):
        env_factory(RunConfig(map_name="no-such-map.json"))


def test_unknown_environment_and_options_are_named() -> None:
    with pytest.raises(ConfigError, match="NoSuchEnv"):
        env_factory(RunConfig(env_id="oi/NoSuchEnv-v0"))
    with pytest.raises(ConfigError, match="unknown options 'teleport'"):
        EnvBatch(small(options="teleport"), [0], options=True)
    with pytest.raises(ConfigError, match="image"):
        EnvBatch(RunConfig(env_id="oi/FourRooms-v0", max_episode_steps=5), [0], options=False)


def test_features_come_with_every_step_and_fresh_episode_where_asked_for() -> None:
    from oi.options.library.target_features import PLANNER_FEATURES
    from oi.runners.envs import network_spec

    run = small(options="targets-2", max_episode_steps=6)
    silent = EnvBatch(run, env_seeds(0, 2), options=True)
    assert silent.n_features == 0 and silent.features is None
    envs = EnvBatch(run, env_seeds(0, 2), options=True, features=True)
    envs.reset()
    d = len(PLANNER_FEATURES)
    assert envs.n_features == d and envs.features is not None and envs.features.shape == (2, 6, d)
    available = envs.available
    for _ in range(6):
        option = np.argmax(available, axis=1)
        step = envs.step(Choice(option, np.ones(2, dtype=bool), np.zeros(2), available))
        assert step.features is not None and step.features.shape == (2, 6, d)
        np.testing.assert_array_equal(step.features, envs.features)
        running = envs.options.running[:, None] == np.arange(6)  # type: ignore[union-attr]
        asked = step.available | running
        assert not step.features[~asked].any()  # options neither available nor running: zeros
        assert (np.abs(step.features[asked]).sum(axis=-1) > 0).all()
        available = step.available
    assert step.finished  # the cap ended both episodes: their rows describe the fresh starts
    assert (step.features[:, :2, 0] == step.available[:, :2]).all()  # target_k rows: planner = 1
    assert network_spec(run, options=True, features=True) == (6, envs.observation_shape, d)
    assert network_spec(run, options=True).n_features == 0
