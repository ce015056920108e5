"""RGB frames of an exploration episode: the true map, what is known of it, the path, the robot."""

from __future__ import annotations

import itertools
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
    path = env.path
    for (r0, c0), (r1, c1) in itertools.pairwise(path):
        frame[min(r0, r1) : max(r0, r1) + 1, min(c0, c1) : max(c0, c1) + 1] = COLOURS["path"]
    row, col = env.robot_cell
    footprint = env.world.footprint
    frame[row + footprint[:, 0], col + footprint[:, 1]] = COLOURS["robot"]
    dr, dc = MOVES[env.heading]
    for k in range(int(np.abs(footprint).max()) + 1):
        frame[row + k * dr, col + k * dc] = COLOURS["heading"]
    if scale > 1:
        frame = frame.repeat(scale, axis=0).repeat(scale, axis=1)
    return frame
