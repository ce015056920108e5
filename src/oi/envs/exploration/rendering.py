"""RGB frames of an exploration episode: the true map, what is known of it, the path, the robot."""

from __future__ import annotations

import weakref
from typing import TYPE_CHECKING

import numpy as np

from oi.envs.exploration.constants import FREE, OBSTACLE
from oi.planning.bfs import MOVES

if TYPE_CHECKING:
    from oi.envs.exploration.env import ExplorationEnv

#: Colours of a frame (RGB).
COLOURS: dict[str, tuple[int, int, int]] = {
    "unseen_free": (178, 178, 178),
    "unseen_obstacle": (92, 92, 92),
    "known_free": (255, 255, 255),
    "known_obstacle": (0, 0, 0),
    "path": (40, 110, 230),
    "robot": (220, 40, 40),
    "heading": (255, 200, 0),
}


class _PathLayer:
    """The pixels of an episode's path drawn so far, extended by the new segments only."""

    def __init__(self, shape: tuple[int, int]) -> None:
        self.episode = -2
        self.segments = 0
        self.mask = np.zeros(shape, dtype=bool)


# One layer per environment: a frame draws only the path segments added since the last frame, so
# writing an episode of T steps costs O(T) path drawing, not O(T^2).
_LAYERS: weakref.WeakKeyDictionary[ExplorationEnv, _PathLayer] = weakref.WeakKeyDictionary()


def _path_mask(env: ExplorationEnv) -> np.ndarray:
    layer = _LAYERS.get(env)
    if layer is None or layer.mask.shape != env.world.plan.shape:
        layer = _LAYERS[env] = _PathLayer(env.world.plan.shape)
    path = env._path  # padded pixels, appended to within an episode
    if layer.episode != env.episode_index or layer.segments > max(len(path) - 1, 0):
        layer.episode = env.episode_index
        layer.segments = 0
        layer.mask[:] = False
    m = env.world.margin
    for k in range(layer.segments, len(path) - 1):
        (r0, c0), (r1, c1) = path[k], path[k + 1]
        layer.mask[min(r0, r1) - m : max(r0, r1) + 1 - m, min(c0, c1) - m : max(c0, c1) + 1 - m] = True
    layer.segments = max(len(path) - 1, 0)
    return layer.mask


def render_frame(env: ExplorationEnv, scale: int = 2) -> np.ndarray:
    """``uint8[H * scale, W * scale, 3]``: the map of ``env`` as seen now.

    Unseen space is shown in grays (lighter free, darker obstacle) so the true map stays visible;
    what the laser has seen is white (free) or black (obstacle); the path is blue and the robot red
    with a yellow heading line.
    """
    occupied = env.world.plan.occupied
    known = env.known_map
    frame = np.empty((*occupied.shape, 3), dtype=np.uint8)
    frame[~occupied] = COLOURS["unseen_free"]
    frame[occupied] = COLOURS["unseen_obstacle"]
    frame[known == FREE] = COLOURS["known_free"]
    frame[known == OBSTACLE] = COLOURS["known_obstacle"]
    frame[_path_mask(env)] = COLOURS["path"]
    row, col = env.robot_cell
    footprint = env.world.footprint
    frame[row + footprint[:, 0], col + footprint[:, 1]] = COLOURS["robot"]
    dr, dc = MOVES[env.heading]
    for k in range(int(np.abs(footprint).max()) + 1):
        frame[row + k * dr, col + k * dc] = COLOURS["heading"]
    if scale > 1:
        frame = frame.repeat(scale, axis=0).repeat(scale, axis=1)
    return frame
