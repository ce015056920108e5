"""Four-Rooms navigation (Li et al. 2018, Sec. IV-A), and the blocked-hallway variant of Fig. 4.

FourRooms
---------
Description:
    Sutton, Precup and Singh's 13x13 grid of four rooms joined by four hallways. The goal is the
    east hallway (row 7, column 9). The start is drawn uniformly from the other 103 free cells.
Actions:
    ``Discrete(4)``: 0 up, 1 down, 2 left, 3 right. A move into a wall leaves the agent in place.
    With probability ``slip_prob`` (1/3) a move fails; see ``slip`` below.
Observation:
    ``Discrete(104)``: the index of the agent's cell, free cells numbered in row-major order
    (:attr:`layout` maps indices to ``(row, col)``).
Reward:
    1 on reaching the goal, 0 otherwise.
Termination:
    On reaching the goal. Truncated at the episode cap (1000 steps; ``max_episode_steps``).
Registered ids:
    ``oi/FourRooms-v0``.
Settings:
    ``slip="paper"``: a failed move sends the agent to a uniformly drawn empty adjacent cell.
    ``slip="move_then_slip"``: the move is made, then with probability ``slip_prob`` the agent
    slips from the new cell to a random empty adjacent cell (the model of some published
    option-critic code, for comparisons with it). ``slip="move_then_slip_if_moved"``: as
    ``move_then_slip``, but a move into a wall leaves the agent in place and does not slip (the
    model of Bacon et al.'s four-rooms code, ``jeanharb/option_critic``).

FourRoomsBlocked
----------------
As FourRooms, but one of the three hallways other than the goal is blocked (it is a wall) for
``tau`` steps, ``tau`` uniform on ``{1..max_block}`` (20); when a block ends the next one is drawn
(the same hallway may be drawn again). With ``p_open`` > 0 a drawn period leaves every hallway open.
Observation: ``Discrete(104 * 4)``, ``cell + 104 * block`` where ``block`` is 0 for none, and
``1, 2, 3`` for the blockable hallways in row-major order (north (3,6)... see :attr:`blockable`):
with the default layout 1 = (3, 6) between the northern rooms, 2 = (6, 2) between the western
rooms, 3 = (10, 6) between the southern rooms. An agent standing in a hallway when it becomes
blocked may leave it but not re-enter. The start cell is drawn from the free cells other than the
goal and the blocked hallway. The block advances after each move, and the observation shows the
block that holds for the next move. Registered id ``oi/FourRoomsBlocked-v0``.
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from oi.envs.fourrooms import dynamics as dyn
from oi.envs.fourrooms.layout import GridLayout, four_rooms_layout
from oi.errors import ConfigError
from oi.utils.numbers import check_integer, check_real

#: Longest block of a hallway (``max_block``): the exact wait-or-detour analysis of Fig. 4 holds
#: one entry per step a block may last.
MAX_BLOCK = 1_000_000

_COLOURS = {
    "wall": (40, 40, 40),
    "free": (245, 245, 245),
    "goal": (220, 40, 40),
    "agent": (40, 90, 220),
    "blocked": (120, 120, 120),
}


class FourRoomsEnv(gym.Env[np.int64, np.int64]):
    """The Four-Rooms grid world; see the module docstring for its card."""

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 8}  # noqa: RUF012

    def __init__(
        self,
        render_mode: str | None = None,
        slip: str = "paper",
        slip_prob: float = 1.0 / 3.0,
        layout: GridLayout | None = None,
    ) -> None:
        if slip not in dyn.SLIP_MODELS:
            raise ConfigError(f"slip must be one of {sorted(dyn.SLIP_MODELS)}, got {slip!r}")
        slip_prob = check_real("slip_prob", slip_prob, 0.0, 1.0)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(
                f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}"
            )
        self.layout = layout if layout is not None else four_rooms_layout()
        self.slip = slip
        self.slip_model = dyn.SLIP_MODELS[slip]
        self.slip_prob = float(slip_prob)
        self.render_mode = render_mode
        self.action_space = spaces.Discrete(4)
        self.observation_space = spaces.Discrete(self.n_states)
        self.cell = 0

    # -- what subclasses change ---------------------------------------------------------------
    @property
    def n_states(self) -> int:
        """Size of the observation space."""
        return self.layout.n_cells

    @property
    def blocked_cell(self) -> int:
        """Cell index of the hallway that is a wall now, ``-1`` if none."""
        return -1

    def _observation(self) -> np.int64:
        return np.int64(self.cell)

    def _advance_world(self) -> None:
        """Hook for dynamics of the world itself (the blocks), after each move."""

    # -- Gymnasium API ------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.int64, dict[str, Any]]:
        """Start an episode in a uniformly drawn free cell other than the goal."""
        super().reset(seed=seed)
        self._reset_world()
        self.cell = int(dyn.draw_start(self.layout.n_cells, self.layout.goal, self.blocked_cell,
                                       float(self.np_random.random())))
        return self._observation(), self._info()

    def _reset_world(self) -> None:
        """Hook: draw the world's own state at the start of an episode."""

    def step(self, action: np.int64 | int) -> tuple[np.int64, SupportsFloat, bool, bool,
                                                    dict[str, Any]]:
        """Take a primitive action; see the module docstring for the slip models."""
        # A Python int in range is what agents pass; anything else gets the space's own check.
        if not (type(action) is int and 0 <= action < 4) and not self.action_space.contains(action):
            raise ConfigError(f"action must be in [0, 4), got {action!r}")
        u_slip, u_pick = self.np_random.random(2).tolist()
        layout = self.layout
        self.cell = dyn.transition(self.cell, int(action), self.slip_model, self.slip_prob,
                                   self.blocked_cell, layout.move, layout.neighbours,
                                   layout.n_neighbours, u_slip, u_pick)
        self._advance_world()
        reached = self.cell == self.layout.goal
        return self._observation(), 1.0 if reached else 0.0, reached, False, self._info()

    def _info(self) -> dict[str, Any]:
        return {"cell": self.cell}

    # -- rendering ----------------------------------------------------------------------------
    def _grid_chars(self) -> list[list[str]]:
        h, w = self.layout.shape
        chars = [["#" if not self.layout.free[r, c] else "." for c in range(w)] for r in range(h)]
        gr, gc = self.layout.cells[self.layout.goal]
        chars[gr][gc] = "G"
        if self.blocked_cell >= 0:
            br, bc = self.layout.cells[self.blocked_cell]
            chars[br][bc] = "X"
        ar, ac = self.layout.cells[self.cell]
        chars[ar][ac] = "A"
        return chars

    def render(self) -> str | np.ndarray | None:  # type: ignore[override]
        """``ansi``: the grid as text (``#`` wall, ``G`` goal, ``X`` blocked, ``A`` agent);
        ``rgb_array``: an image, 16 pixels per cell."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='ansi'")
            return None
        chars = self._grid_chars()
        if self.render_mode == "ansi":
            return "\n".join("".join(row) for row in chars) + "\n"
        palette = {"#": "wall", ".": "free", "G": "goal", "A": "agent", "X": "blocked"}
        img = np.array([[_COLOURS[palette[ch]] for ch in row] for row in chars], dtype=np.uint8)
        return np.kron(img, np.ones((16, 16, 1), dtype=np.uint8))


class FourRoomsBlockedEnv(FourRoomsEnv):
    """Four-Rooms with a randomly blocked hallway (Fig. 4); see the module docstring."""

    def __init__(
        self,
        render_mode: str | None = None,
        slip: str = "paper",
        slip_prob: float = 1.0 / 3.0,
        max_block: int = 20,
        p_open: float = 0.0,
        layout: GridLayout | None = None,
    ) -> None:
        max_block = check_integer("max_block", max_block, 1, MAX_BLOCK)
        p_open = check_real("p_open", p_open, 0.0, 1.0)
        super().__init__(render_mode=render_mode, slip=slip, slip_prob=slip_prob, layout=layout)
        self.max_block = int(max_block)
        self.p_open = float(p_open)
        self.observation_space = spaces.Discrete(self.n_states)
        self.block = 0
        self.block_left = 0

    @property
    def blockable(self) -> tuple[int, ...]:
        """Cell indices of the hallways that can be blocked: all but the goal, row-major."""
        return tuple(h for h in self.layout.hallways if h != self.layout.goal)

    @property
    def n_states(self) -> int:
        """``n_cells * (1 + number of blockable hallways)``."""
        return self.layout.n_cells * (1 + len(self.blockable))

    @property
    def blocked_cell(self) -> int:
        """Cell index of the blocked hallway, ``-1`` if none."""
        return self.blockable[self.block - 1] if self.block > 0 else -1

    def _observation(self) -> np.int64:
        return np.int64(self.cell + self.layout.n_cells * self.block)

    def _draw_block(self) -> None:
        u = self.np_random.random(3)
        self.block, self.block_left = dyn.draw_block(
            len(self.blockable), self.max_block, self.p_open, float(u[0]), float(u[1]), float(u[2])
        )

    def _reset_world(self) -> None:
        self._draw_block()

    def _advance_world(self) -> None:
        u = self.np_random.random(3)
        self.block, self.block_left = dyn.tick_block(
            self.block, self.block_left, len(self.blockable), self.max_block, self.p_open,
            float(u[0]), float(u[1]), float(u[2]))

    def _info(self) -> dict[str, Any]:
        return {"cell": self.cell, "blocked_cell": self.blocked_cell}

    def decode(self, observation: int) -> tuple[int, int]:
        """``(cell, block)`` of an observation."""
        return int(observation) % self.layout.n_cells, int(observation) // self.layout.n_cells
