"""Gymnasium tasks with user-written options: the options do what they say."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from oi.experiments.studies.gym_tasks import TASKS, _taxi_decode, task


@pytest.mark.parametrize("name", sorted(TASKS))
def test_every_task_tabulates_its_options(name: str) -> None:
    spec = task(name)
    tables = spec.tables()
    assert tables.n_states == spec.n_states and tables.n_options == len(spec.options)
    env = spec.make_env()
    obs, _ = env.reset(seed=0)
    assert tables.available[:, int(obs)].any()


def test_taxi_drive_options_take_a_shortest_route_to_their_stand() -> None:
    spec = task("taxi")
    tables = spec.tables()
    env = gym.make("Taxi-v4").unwrapped
    for k, stand in enumerate(((0, 0), (0, 4), (4, 0), (4, 3))):
        for start in range(0, 500, 20):
            row, col, passenger, dest = _taxi_decode(start)
            if passenger == dest or (row, col) == stand:
                continue
            env.reset(seed=0)
            env.s = start
            s, steps = start, 0
            while not tables.finished[k, s]:
                s, _, _, _, _ = env.step(int(tables.action[k, s]))
                steps += 1
                assert steps <= 16
            assert _taxi_decode(s)[:2] == stand


def test_frozen_lake_route_reaches_the_goal_without_slips() -> None:
    spec = task("frozenlake")
    tables = spec.tables()
    env = gym.make("FrozenLake-v1", map_name="8x8", is_slippery=False)
    s, _ = env.reset(seed=0)
    for _ in range(14):
        s, reward, terminated, _, _ = env.step(int(tables.action[0, s]))
        if terminated:
            break
    assert reward == 1.0  # 14 moves: the shortest hole-free route


def test_cliff_options_give_the_thirteen_step_route() -> None:
    spec = task("cliff")
    tables = spec.tables()
    env = spec.make_env()
    s, _ = env.reset(seed=0)
    total = 0.0
    for option in (0, 2, 3):  # step up, east, descend
        while True:
            s, r, terminated, _, _ = env.step(int(tables.action[option, s]))
            total += r
            if tables.finished[option, s] or terminated:
                break
    assert total == -13.0 and np.all(tables.max_steps == 0)
