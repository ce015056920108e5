"""Indoor exploration with a range-sensing robot (Li et al. 2018, Sec. IV-B): ``oi/Exploration-v0``.

See :class:`oi.envs.exploration.env.ExplorationEnv` for the environment card and
``docs/exploration.md`` for the user documentation.
"""

from oi.envs.exploration.builtin import BUILTIN_MAPS, DEFAULT_MAP, LARGE_MAP, SMALL_MAP
from oi.envs.exploration.constants import (
    ACTION_NAMES,
    FREE,
    OBSTACLE,
    PATCH_SIZE,
    ROBOT,
    ROBOT_HEADING,
    UNKNOWN,
)

__all__ = [
    "ACTION_NAMES",
    "BUILTIN_MAPS",
    "DEFAULT_MAP",
    "FREE",
    "LARGE_MAP",
    "OBSTACLE",
    "PATCH_SIZE",
    "ROBOT",
    "ROBOT_HEADING",
    "SMALL_MAP",
    "UNKNOWN",
]
