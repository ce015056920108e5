"""Tasks the project did not write, with options written as a user would: Gymnasium's
CliffWalking (a cost of −1 per step, −100 for the cliff), FrozenLake 8x8 (slippery moves, a single
reward of 1) and Taxi (−1 per step, +20 for a delivery, −10 for an illegal pick-up or drop-off; with
``is_rainy`` its moves slip too), beside the paper's Four-Rooms worlds.

Each task is a :class:`Task`: how to make the environment, its options (through the public
:class:`oi.options.Option` API, tabulated), the terminal states and how many episodes to train.
The options are the routines a user would hand-write for these games, not tuned to make the
agent look good: some are useful, some are not, and the agent must learn which to run where and
when to drop one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

import gymnasium as gym
import numpy as np

from oi.errors import ConfigError
from oi.options import Option, OptionSet, OptionTables
from oi.planning.bfs import distance_field, greedy_moves


@dataclass(frozen=True)
class Task:
    """A Gymnasium task with user-written options.

    Attributes:
        name: Short name.
        env_id: Gymnasium id.
        env_kwargs: Keyword arguments of ``gymnasium.make``.
        max_episode_steps: Episode cap.
        n_states: Size of the ``Discrete`` observation space.
        n_actions: Size of the ``Discrete`` action space.
        options: The options.
        terminal_states: States where episodes end (they need no option).
        episodes: Training episodes.
    """

    name: str
    env_id: str
    env_kwargs: dict[str, Any]
    max_episode_steps: int
    n_states: int
    n_actions: int
    options: OptionSet
    terminal_states: tuple[int, ...]
    episodes: int

    def make_env(self) -> gym.Env:
        """A fresh environment with its cap."""
        import oi  # noqa: F401  (registers the oi environments)

        return gym.make(self.env_id, max_episode_steps=self.max_episode_steps, **self.env_kwargs)

    def tables(self) -> OptionTables:
        """The options tabulated over the task's states."""
        return self.options.tabulate(self.n_states, self.n_actions,
                                     terminal_states=list(self.terminal_states))


# --------------------------------------------------------------------------- CliffWalking
_CLIFF_ROWS, _CLIFF_COLS = 4, 12
_UP, _RIGHT, _DOWN, _LEFT = 0, 1, 2, 3


def cliff_walking(slippery: bool = False) -> Task:
    """CliffWalking: from the bottom-left corner to the bottom-right one, beside the cliff.

    Options a user would write: step up off the start row, climb to the top row, walk east (along
    whatever row, until the east edge or the bottom row), go down the east edge, and walk west
    (useless here, but a user's library has it).
    """

    def row(s: int) -> int:
        return s // _CLIFF_COLS

    def col(s: int) -> int:
        return s % _CLIFF_COLS

    options = OptionSet([
        Option("step_up", lambda s: row(s) == 3, lambda s: _UP, lambda s: row(s) < 3),
        Option("climb_to_top", lambda s: row(s) > 0, lambda s: _UP, lambda s: row(s) == 0),
        Option("east", lambda s: row(s) < 3 and col(s) < _CLIFF_COLS - 1, lambda s: _RIGHT,
               lambda s: row(s) == 3 or col(s) == _CLIFF_COLS - 1),
        Option("descend", lambda s: col(s) == _CLIFF_COLS - 1 and row(s) < 3, lambda s: _DOWN,
               lambda s: row(s) == 3),
        Option("west", lambda s: row(s) < 3 and col(s) > 0, lambda s: _LEFT,
               lambda s: row(s) == 3 or col(s) == 0),
    ])
    goal = _CLIFF_ROWS * _CLIFF_COLS - 1
    cliff = tuple(range(3 * _CLIFF_COLS + 1, goal))
    return Task("cliff" + ("-slippery" if slippery else ""), "CliffWalking-v1",
                {"is_slippery": slippery}, 200, _CLIFF_ROWS * _CLIFF_COLS, 4, options,
                (goal, *cliff), 600)


# --------------------------------------------------------------------------- FrozenLake
def _lake() -> np.ndarray:
    env = gym.make("FrozenLake-v1", map_name="8x8")
    desc = np.asarray(env.unwrapped.desc).astype(str)  # type: ignore[attr-defined]
    env.close()
    return desc


def frozen_lake(primitives: bool = False, user_options: bool = True) -> Task:
    """FrozenLake 8x8, slippery: each move goes where intended only one time in three.

    Options a user would write: the shortest hole-free route to the goal (BFS on the map), and
    "press on in direction d" for each direction, until the edge or until the next cell is a hole.
    With ``primitives``, also one one-step option per action, available everywhere
    (``docs/frozenlake.md``: the user's options alone cannot press against an edge, which is how
    a good policy stays clear of the holes on slippery ice); without ``user_options``, only those.
    """
    if not (primitives or user_options):
        raise ConfigError("frozen_lake needs the user's options, the primitive ones, or both")
    desc = _lake()
    n = desc.shape[0]
    holes = desc == "H"
    gr, gc = (int(x) for x in np.argwhere(desc == "G")[0])
    goal = (gr, gc)
    free = ~holes
    route = greedy_moves(distance_field(free, [goal]))  # move indices: up, down, left, right
    # FrozenLake's actions: 0 left, 1 down, 2 right, 3 up; planning.bfs's moves: up, down, left, right.
    to_action = {0: 3, 1: 1, 2: 0, 3: 2}
    deltas = {0: (0, -1), 1: (1, 0), 2: (0, 1), 3: (-1, 0)}

    def cell(s: int) -> tuple[int, int]:
        return divmod(int(s), n)

    def safe_ahead(s: int, a: int) -> bool:
        r, c = cell(s)
        dr, dc = deltas[a]
        nr, nc = r + dr, c + dc
        return 0 <= nr < n and 0 <= nc < n and not holes[nr, nc]

    def bfs_action(s: int) -> int | None:
        m = int(route[cell(s)])
        return to_action[m] if m >= 0 else None

    def press(s: int, a: int) -> int:
        return a

    def blocked(s: int, a: int) -> bool:
        return not safe_ahead(s, a)

    options = [Option("route_to_goal", lambda s: bfs_action(s) is not None, bfs_action)]
    for a, name in ((0, "press_left"), (1, "press_down"), (2, "press_right"), (3, "press_up")):
        options.append(Option(name, partial(safe_ahead, a=a), partial(press, a=a),
                              partial(blocked, a=a)))
    if not user_options:
        options = []
    if primitives:
        options += [Option.one_step(f"step_{name}", lambda s: True, a)
                    for a, name in ((0, "left"), (1, "down"), (2, "right"), (3, "up"))]
    terminal = tuple(int(r * n + c) for r, c in np.argwhere(holes | (desc == "G")))
    suffix = ("-primitives" if primitives else "") + ("" if user_options else "-only")
    return Task("frozenlake" + suffix, "FrozenLake-v1",
                {"map_name": "8x8", "is_slippery": True}, 200, n * n, 4, OptionSet(options),
                terminal, 3000)


# --------------------------------------------------------------------------- Taxi
_TAXI_LOCS = ((0, 0), (0, 4), (4, 0), (4, 3))
_TAXI_NAMES = ("R", "G", "Y", "B")
_SOUTH, _NORTH, _EAST, _WEST, _PICKUP, _DROPOFF = range(6)


def _taxi_decode(s: int) -> tuple[int, int, int, int]:
    """``(taxi_row, taxi_col, passenger, destination)`` of a Taxi state (its documented encoding)."""
    s, destination = divmod(int(s), 4)
    s, passenger = divmod(s, 5)
    row, col = divmod(s, 5)
    return row, col, passenger, destination


def _taxi_routes() -> dict[int, np.ndarray]:
    """Shortest-route moves on Taxi's 5x5 grid with its walls, to each of the four locations."""
    env = gym.make("Taxi-v4")
    desc = np.asarray(env.unwrapped.desc).astype(str)  # type: ignore[attr-defined]
    env.close()
    # A 9x9 grid of cells (even indices) and the gaps between them (odd), walls in the gaps.
    grid = np.zeros((9, 9), dtype=bool)
    for r in range(5):
        for c in range(5):
            grid[2 * r, 2 * c] = True
            if r < 4:
                grid[2 * r + 1, 2 * c] = True
            if c < 4:
                grid[2 * r, 2 * c + 1] = desc[r + 1, 2 * c + 2] != "|"
    routes = {}
    to_action = {0: _NORTH, 1: _SOUTH, 2: _WEST, 3: _EAST}
    for k, (r, c) in enumerate(_TAXI_LOCS):
        moves = greedy_moves(distance_field(grid, [(2 * r, 2 * c)]))[::2, ::2]
        routes[k] = np.vectorize(lambda m: to_action.get(int(m), -1))(moves)
    return routes


def taxi(rainy: bool = False) -> Task:
    """Taxi: fetch the passenger at one of four stands and drop them at their destination.

    Options a user would write: drive to each stand (shortest route on the map), pick up (one
    step, at a stand while the passenger is not aboard) and drop off (one step, at a stand while
    the passenger is aboard). ``rainy``: moves slip sideways (Gymnasium's ``is_rainy``).
    """
    routes = _taxi_routes()

    def at_stand(s: int) -> int:
        r, c, _, _ = _taxi_decode(s)
        return _TAXI_LOCS.index((r, c)) if (r, c) in _TAXI_LOCS else -1

    def drive(s: int, k: int) -> int | None:
        r, c, _, _ = _taxi_decode(s)
        action = int(routes[k][r, c])
        return action if action >= 0 else None

    def elsewhere(s: int, k: int) -> bool:
        return at_stand(s) != k

    def arrived(s: int, k: int) -> bool:
        return at_stand(s) == k

    options = [Option(f"drive_to_{name}", partial(elsewhere, k=k), partial(drive, k=k),
                      partial(arrived, k=k)) for k, name in enumerate(_TAXI_NAMES)]
    options.append(Option.one_step("pick_up", lambda s: at_stand(s) >= 0 and _taxi_decode(s)[2] < 4,
                                   _PICKUP))
    options.append(Option.one_step("drop_off", lambda s: at_stand(s) >= 0 and _taxi_decode(s)[2] == 4,
                                   _DROPOFF))
    # A delivered passenger (at the destination, not aboard) is terminal; so are the states the
    # environment never produces (the passenger waiting at their own destination).
    terminal = tuple(s for s in range(500) if _taxi_decode(s)[2] == _taxi_decode(s)[3])
    return Task("taxi" + ("-rainy" if rainy else ""), "Taxi-v4", {"is_rainy": rainy}, 200, 500, 6,
                OptionSet(options), terminal, 1500)


# --------------------------------------------------------------------------- the paper's worlds
def four_rooms(blocked: bool = False) -> Task:
    """The paper's Four-Rooms (or blocked) world with its hallway options."""
    from oi.experiments.paper.problems import make_problem

    env_id = "oi/FourRoomsBlocked-v0" if blocked else "oi/FourRooms-v0"
    problem = make_problem(env_id, 1000)
    from oi.envs.fourrooms import FourRoomsBlockedEnv
    from oi.options.library.hallways import hallway_options

    env = gym.make(env_id).unwrapped
    layout = env.layout  # type: ignore[attr-defined]
    n_cells = layout.n_cells
    if isinstance(env, FourRoomsBlockedEnv):
        options = hallway_options(layout, observation_to_cell=lambda obs: int(obs) % n_cells)
        terminal = tuple(layout.goal + n_cells * k for k in range(1 + len(env.blockable)))
    else:
        options = hallway_options(layout)
        terminal = (layout.goal,)
    return Task("blocked" if blocked else "fourrooms", env_id, {}, 1000, problem.n_states, 4,
                options, terminal, 1000)


#: Every task, by name.
TASKS: dict[str, Callable[[], Task]] = {
    "fourrooms": four_rooms,
    "blocked": lambda: four_rooms(blocked=True),
    "cliff": cliff_walking,
    "cliff-slippery": lambda: cliff_walking(slippery=True),
    "frozenlake": frozen_lake,
    "taxi": taxi,
    "taxi-rainy": lambda: taxi(rainy=True),
}


def task(name: str) -> Task:
    """The task ``name`` (:data:`TASKS`)."""
    if name not in TASKS:
        raise ConfigError(f"unknown task {name!r}; expected one of {sorted(TASKS)}")
    return TASKS[name]()
