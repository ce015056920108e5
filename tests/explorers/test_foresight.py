"""The foresight lookahead (oi.explorers.foresight): its world, its limits, its errors."""

from __future__ import annotations

import numpy as np
import pytest

from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.explorers.episode import run_episode
from oi.explorers.foresight import ForesightExplorer, band_world, distance_to_known, foresight_chooser
from oi.explorers.methods import MethodsExplorer, teacher_chooser

FREE, UNKNOWN, WALL = 255, 127, 0


def _known() -> np.ndarray:
    known = np.full((12, 12), UNKNOWN, dtype=np.uint8)
    known[1:-1, 1:4] = FREE  # a known strip on the left (inside a 1-pixel pad)
    return known


def test_distance_to_known_is_euclidean_and_inf_without_known_pixels() -> None:
    hidden = np.ones((5, 5), dtype=bool)
    assert np.isinf(distance_to_known(hidden)).all()
    hidden[0, 0] = False
    d = distance_to_known(hidden)
    assert d[0, 0] == 0 and d[3, 4] == pytest.approx(5.0)


def test_band_world_reveals_the_band_and_is_optimistic_past_it() -> None:
    known = _known()
    walls = np.zeros(known.shape, dtype=bool)
    walls[:, 5] = True  # a wall two pixels right of the known strip, one more beyond
    walls[:, 7] = True
    world = band_world(known, walls, radius_px=2.0, pad=1, free=FREE, unknown=UNKNOWN, margin=2)
    assert not (world == UNKNOWN).any()
    assert (world[1:-1, 1:4] == FREE).all()  # known pixels kept
    assert (world[1:-1, 5] != FREE).all()  # inside the band: the wall it is given
    assert (world[1:-1, 4] == FREE).all()
    assert (world[1:-1, 6:8] == FREE).all()  # past the band: free inside the box, the wall unseen
    assert (world[:, 8:] != FREE).all()  # outside the box (known and band, grown by 2): walls
    optimistic = band_world(known, walls, radius_px=0.0, pad=1, free=FREE, unknown=UNKNOWN, margin=2)
    assert (optimistic[1:-1, 5] == FREE).all()  # no band: the wall is not seen


def test_a_band_wider_than_the_house_is_the_methods_teacher() -> None:
    env = ExplorationEnv(map_name="apartment", max_steps=10000)
    teacher = run_episode(env, MethodsExplorer(env, teacher_chooser()), seed=0)
    seen = run_episode(env, ForesightExplorer(env, radius=100.0, source="true"), seed=0)
    assert seen.success and seen.collisions == 0
    assert seen.path_length == teacher.path_length


def test_the_predicted_band_explores_without_a_collision() -> None:
    env = ExplorationEnv(map_name="apartment", max_steps=10000)
    explorer = ForesightExplorer(env, radius=2.0)
    result = run_episode(env, explorer, seed=0)
    assert result.success and result.collisions == 0
    assert len(explorer.log) > 0


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"radius": -1.0}, "radius -1.0"),
    ({"radius": float("nan")}, "radius nan"),
    ({"source": "oracle"}, "source 'oracle'"),
    ({"wall_at": 0.0}, "wall_at 0.0"),
])
def test_bad_settings_name_the_value(kwargs: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        foresight_chooser(**{"source": "true", **kwargs})
