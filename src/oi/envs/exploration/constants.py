"""Pixel values of the exploration observation and of the known map.

The paper's Fig. 5 shows free space white, unknown space gray and obstacles black; the robot is
drawn at the centre of the patch so that its heading can be read. The same byte values are used
for the known map the simulator keeps, so an observation is a plain crop of it plus the robot marker.
"""

from __future__ import annotations

#: Known free space (white).
FREE: int = 255
#: Not yet seen by the laser (mid gray).
UNKNOWN: int = 128
#: Known obstacle, and everything beyond the edge of the map (black).
OBSTACLE: int = 0
#: The robot's body, drawn as a disk at the centre of the observation (dark gray).
ROBOT: int = 64
#: The robot's heading: a line from the centre of the body toward the last move (light gray).
ROBOT_HEADING: int = 192

#: Side of the square observation patch, in pixels (the paper's 80 x 80).
PATCH_SIZE: int = 80

#: Action names in action order, matching :data:`oi.planning.bfs.MOVES`.
ACTION_NAMES: tuple[str, ...] = ("up", "down", "left", "right")
