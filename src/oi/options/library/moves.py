"""The options of the exploration task: the four moves, equipped with obstacle avoidance.

The paper (Sec. IV-B) gives Option-Interruption "one-step actions same as typical RL but equipped
with the obstacle avoidance ability, i.e. for each option, the initialization set ``I_ω`` only
contains the available adjacent free cells". The options are written with the public option API
(:class:`oi.options.Option`) and read the environment's option state
(:class:`oi.envs.exploration.state.ExplorationState`): like a real obstacle-avoiding controller that
queries its range sensor, they ask whether the move is collision-free from the current pose
(``action_mask``, the same test as ``info["action_mask"]``).

Two modes:

* ``"one_step"``: the paper's literal reading: each option makes one collision-free move and ends
  (``Option.one_step``), so a learned termination never has anything to interrupt.
* ``"straight"``: the option keeps moving in its direction until the next move would collide,
  which is its natural end; a learned termination can interrupt it earlier.

In both modes ``I_ω`` is "the move is collision-free from the current pose". The set carries a
vectorised twin (:class:`MoveOptionsVector`) that the batched runners use; a test shows both give
the same trajectories.

With ``features=True`` the moves describe themselves (:data:`MOVE_FEATURES`): whether the move is
the running option, and its direction as a bearing (``sin``, ``cos`` of its angle, x to the
right, y up), so that heads with weights shared across options can tell them apart.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from oi.envs.exploration.constants import ACTION_NAMES
from oi.errors import ConfigError
from oi.options.batched import VectorisedOptions
from oi.options.option import Option, OptionSet

#: The option modes :func:`move_options` accepts.
MODES: tuple[str, ...] = ("one_step", "straight")
#: What a move option says about itself (``move_options(..., features=True)``).
MOVE_FEATURES: tuple[str, ...] = ("running", "bearing_sin", "bearing_cos")
#: ``(sin, cos)`` of each move's direction (up, down, left, right; x to the right, y up).
MOVE_BEARINGS: np.ndarray = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, -1.0], [0.0, 1.0]], dtype=np.float32)


class MoveOptionsVector(VectorisedOptions):
    """The four move options over B environments, from their stacked ``info["action_mask"]``."""

    state_key = "action_mask"

    def __init__(self, mode: str, *, features: bool = False) -> None:
        if mode not in MODES:
            raise ConfigError(f"mode must be one of {list(MODES)}, got {mode!r}")
        self.mode = mode
        self.n_features = len(MOVE_FEATURES) if features else 0

    def available(self, state: np.ndarray) -> np.ndarray:
        """``I_ω``: move ω is collision-free (and so not finished, in either mode)."""
        return np.asarray(state, dtype=bool).copy()

    def actions(self, state: np.ndarray, option: np.ndarray) -> np.ndarray:
        """Option ω moves in direction ω."""
        return np.asarray(option, dtype=np.int64).copy()

    def finished(self, state: np.ndarray, option: np.ndarray, steps: np.ndarray) -> np.ndarray:
        """``one_step``: after one move; ``straight``: the next move in ω's direction collides."""
        if self.mode == "one_step":
            return np.asarray(steps) >= 1
        rows = np.arange(len(option))
        return ~np.asarray(state, dtype=bool)[rows, np.asarray(option)]

    def features(self, state: np.ndarray, running: np.ndarray) -> np.ndarray:
        """:data:`MOVE_FEATURES` of the four moves in each environment."""
        if not self.n_features:
            return super().features(state, running)
        B = len(running)
        out = np.zeros((B, 4, len(MOVE_FEATURES)), dtype=np.float32)
        out[:, :, 0] = np.asarray(running)[:, None] == np.arange(4)
        out[:, :, 1:] = MOVE_BEARINGS
        return out


class MoveDescription:
    """What one move option says about itself (:data:`MOVE_FEATURES`); it notes the state of its
    last action, so that it knows whether it runs (it acted from the state just before and has
    not reached its natural end).

    Args:
        action: The move (0 up, 1 down, 2 left, 3 right).
        mode: The option mode (a one-step move never runs on).
    """

    def __init__(self, action: int, mode: str) -> None:
        self.action = action
        self.mode = mode
        self.acted_at: tuple[int, int] | None = None

    def policy(self, state: Any) -> int:
        """Move ``action`` (and remember where)."""
        self.acted_at = (int(state.episode), int(state.steps))
        return self.action

    def running(self, state: Any) -> bool:
        """Whether the move runs on in ``state``: it acted from the state just before, and the
        next move in its direction is free (``straight``)."""
        return (self.mode == "straight" and self.acted_at == (int(state.episode), int(state.steps) - 1)
                and bool(state.action_mask[self.action]))

    def features(self, state: Any) -> list[float]:
        """:data:`MOVE_FEATURES` in ``state``."""
        return [float(self.running(state)), *map(float, MOVE_BEARINGS[self.action])]


def move_options(env: Any = None, mode: str = "straight", *, features: bool = False) -> OptionSet:
    """The four obstacle-avoiding move options (in action order: up, down, left, right).

    Args:
        env: Ignored (the options read the option state); accepted so that ``move_options`` is
            an options factory ``env -> OptionSet``.
        mode: ``"one_step"`` or ``"straight"`` (see the module docstring).
        features: The moves describe themselves (:data:`MOVE_FEATURES`; build them per
            environment then: each move remembers its last action).

    Raises:
        ConfigError: an unknown mode.
    """
    if mode not in MODES:
        raise ConfigError(f"mode must be one of {list(MODES)}, got {mode!r}")
    options = []
    for action, name in enumerate(ACTION_NAMES):
        free = _free_move(action)
        described = MoveDescription(action, mode) if features else None
        policy = described.policy if described is not None else _constant(action)
        features_fn = described.features if described is not None else None
        if mode == "straight":
            options.append(Option(name, free, policy, _blocked_move(action), features=features_fn))
        else:
            options.append(Option.one_step(name, free, policy, features=features_fn))
    return OptionSet(options, vectorised=MoveOptionsVector(mode, features=features),
                     feature_names=MOVE_FEATURES if features else None)


def _free_move(action: int) -> Any:
    return lambda state: bool(state.action_mask[action])


def _blocked_move(action: int) -> Any:
    return lambda state: not bool(state.action_mask[action])


def _constant(action: int) -> Any:
    return lambda state: action
