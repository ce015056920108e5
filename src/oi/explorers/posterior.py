"""A lookahead over the classic methods that knows every wall but not the unseen doors (issue 13).

The methods' teacher (``teacher-methods``) reads the whole hidden house. This module asks how
much of its gain survives when only part of what is hidden is known: every wall of the house,
room by room, but not which of the unseen walls have a door. At each decision of
:class:`oi.explorers.methods.MethodsExplorer` it draws ``samples`` houses that agree with all the
robot has seen and differ from the true house only in their doors, simulates every method's
target and then the reference (``frontier-gain-nodes``) to 95% coverage on each (the compiled
rollout of :mod:`oi.explorers.rollout`), and takes the method whose *mean* simulated cost is least
(ties: the reference's target). That is the Bayes choice of the teacher's one-step rule under the
generator's door distribution, given the known map and the walls.

A chooser that knows the walls knows more than one that reads only the known map, so its saving
over the reference bounds from above what such a one-step chooser over these methods could save
with a perfect model of the houses (:func:`posterior_chooser`, a diagnostic: it reads the hidden
walls). Only the generated houses (:mod:`oi.envs.exploration.generator`) have parts to resample.

How a door set is drawn (:func:`sample_doors`), as the generator draws doors:

* a door of the true house any of whose pixels the robot has seen stays where it is;
* every other pair of rooms that share a wall gets a door position drawn as the generator draws
  it, kept only if the robot has seen none of its pixels (up to ``tries`` draws; otherwise the
  pair gets no door);
* the doors are the seen doors plus a random spanning tree over the rest (corridor links first),
  as the generator's Kruskal order.

So a drawn house agrees with the known map everywhere, has every room reachable, and differs from
the true house only where the robot has not looked.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import gymnasium as gym
import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.envs.exploration.generator import (
    CELL,
    HouseParts,
    Rect,
    _cells,
    _door_between,
    _touch,
    _wall_sides,
)
from oi.errors import ConfigError
from oi.explorers.foresight import band_world
from oi.explorers.methods import METHOD_RULE, Chooser, MethodMoment, MethodsExplorer, imagined_costs
from oi.explorers.rollout import RolloutStart
from oi.planning.view import RobotView


@dataclass(frozen=True)
class CellRaster:
    """Where the construction cells of a generated house fall on its raster.

    A pixel is free when its centre lies in a free cell (the rasteriser's rule for the house's
    contour), so the raster of any cell grid is a lookup: pixel ``(r, c)`` shows cell
    ``(rows[r], cols[c])`` (``-1``: outside the grid).
    """

    rows: np.ndarray
    cols: np.ndarray

    @staticmethod
    def of(parts: HouseParts, shape: tuple[int, int], resolution: float, border: int = 2) -> CellRaster:
        """The lookup for ``parts`` rasterised at ``resolution`` pixels per metre into ``shape``."""
        free = parts.free()
        ys, xs = np.nonzero(free)
        x0, y0 = int(xs.min()), int(ys.min())  # the contour's corner, in cells

        def index(n: int, start: int, size: int) -> np.ndarray:
            centre = start * CELL + (np.arange(n) - border + 0.5) / resolution
            cells = np.floor(centre / CELL + 1e-9).astype(np.int64)
            return np.where((cells >= 0) & (cells < size), cells, -1)

        return CellRaster(index(shape[0], y0, free.shape[0]), index(shape[1], x0, free.shape[1]))

    def raster(self, free_cells: np.ndarray) -> np.ndarray:
        """``bool[H, W]``: the free pixels of a cell grid."""
        out = np.zeros((len(self.rows), len(self.cols)), dtype=bool)
        r, c = self.rows >= 0, self.cols >= 0
        out[np.ix_(r, c)] = free_cells[np.ix_(self.rows[r], self.cols[c])]
        return out

    def pixels(self, rect: Rect) -> tuple[slice, slice]:
        """The pixels whose centres lie in the cell rectangle ``rect`` (rows, columns)."""
        x0, y0, x1, y1 = rect
        r = np.nonzero((self.rows >= y0) & (self.rows < y1))[0]
        c = np.nonzero((self.cols >= x0) & (self.cols < x1))[0]
        if len(r) == 0 or len(c) == 0:
            return slice(0, 0), slice(0, 0)
        return slice(int(r[0]), int(r[-1]) + 1), slice(int(c[0]), int(c[-1]) + 1)


def door_pairs(parts: HouseParts) -> list[tuple[int, int]]:
    """For each door of ``parts``, the two rooms it joins (``ValueError`` if one joins none)."""
    pairs = []
    for x0, y0, x1, y1 in parts.doors:
        found = None
        for a, ra in enumerate(parts.rooms):
            for b in range(a + 1, len(parts.rooms)):
                rb = parts.rooms[b]
                if not _touch(ra, rb):
                    continue
                if ra[2] == rb[0] or rb[2] == ra[0]:  # a vertical shared wall at x = s
                    s = ra[2] if ra[2] == rb[0] else rb[2]
                    across = x0 <= s <= x1
                    along = max(ra[1], rb[1]) <= y0 and y1 <= min(ra[3], rb[3])
                else:
                    s = ra[3] if ra[3] == rb[1] else rb[3]
                    across = y0 <= s <= y1
                    along = max(ra[0], rb[0]) <= x0 and x1 <= min(ra[2], rb[2])
                if across and along:
                    found = (a, b)
                    break
            if found is not None:
                break
        if found is None:
            raise ValueError(f"door {(x0, y0, x1, y1)} joins no two rooms")
        pairs.append(found)
    return pairs


def sample_doors(parts: HouseParts, pairs: list[tuple[int, int]], raster: CellRaster, hidden: np.ndarray,
                 rng: np.random.Generator, tries: int = 8) -> list[Rect]:
    """A door set for ``parts``' rooms that agrees with what the robot has seen (module doc).

    Args:
        parts: The true house.
        pairs: :func:`door_pairs` of ``parts``.
        raster: :meth:`CellRaster.of` ``parts`` on the environment's raster.
        hidden: ``bool[H, W]``: the pixels the robot has not seen.
        rng: The draws.
        tries: Door positions drawn per pair before it is given up.

    Returns:
        The doors (the true ones when no spanning tree can be drawn, which cannot happen while
        every unseen true door is itself a candidate position).
    """
    spec, rooms, kinds = parts.spec, parts.rooms, parts.kinds
    irregular = spec.style == "irregular"
    width, sides = _cells(spec.door_width), _wall_sides(spec)
    fixed: list[tuple[int, int, Rect]] = []
    unseen_true: dict[tuple[int, int], Rect] = {}
    for door, pair in zip(parts.doors, pairs, strict=True):
        rows, cols = raster.pixels(door)
        if hidden[rows, cols].all():
            unseen_true[pair] = door
        else:
            fixed.append((*pair, door))
    fixed_pairs = {(a, b) for a, b, _ in fixed}
    candidates: list[tuple[int, int, int, Rect]] = []
    for a in range(len(rooms)):
        for b in range(a + 1, len(rooms)):
            if (a, b) in fixed_pairs or not _touch(rooms[a], rooms[b]):
                continue
            corridor = "corridor" in (kinds[a], kinds[b])
            for _ in range(tries):
                if irregular:
                    w = width + int(rng.integers(-1, 4))
                    opening = bool(rng.random() < (0.1 if corridor else 0.3))
                    cut = _door_between(rooms[a], rooms[b], w, sides, rng, whole_wall=opening)
                else:
                    cut = _door_between(rooms[a], rooms[b], width, sides, rng)
                if cut is None:
                    break
                rows, cols = raster.pixels(cut)
                if hidden[rows, cols].all():
                    candidates.append((0 if corridor else 1, a, b, cut))
                    break
            else:
                if (a, b) in unseen_true:  # the true door is always a consistent position
                    candidates.append((0 if corridor else 1, a, b, unseen_true[(a, b)]))
    parent = list(range(len(rooms)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    doors = []
    for a, b, door in fixed:
        parent[root(a)] = root(b)
        doors.append(door)
    keys = rng.permutation(len(candidates))
    ranked = sorted(zip(keys.tolist(), candidates, strict=True), key=lambda kc: (kc[1][0], kc[0]))
    for _, (_, a, b, cut) in ranked:
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[ra] = rb
            doors.append(cut)
    return doors if len(doors) == len(rooms) - 1 else list(parts.doors)


def posterior_chooser(parts_of: Any, samples: int = 8, seed: int = 0, bound: int = 3000,
                      record: list[dict[str, Any]] | None = None) -> Chooser:
    """A :data:`oi.explorers.methods.Chooser`: the method whose mean simulated cost over
    ``samples`` houses drawn by :func:`sample_doors` is least (the reference on ties).

    Args:
        parts_of: ``env -> HouseParts`` of the environment's current house (e.g.
            ``lambda env: house_parts_for_seed(seed)``).
        samples: Houses drawn per decision (at least 1).
        seed: Seed of the draws (one generator per chooser, drawn in decision order).
        bound: Steps after which a simulation stops.
        record: If given, each decision appends ``{"true": costs on the true house, "samples":
            costs on each drawn house, "chosen": index}`` (the true costs cost one more
            simulation per decision).

    Raises:
        ConfigError: ``samples`` below 1.
    """
    if not (isinstance(samples, int) and samples >= 1):
        raise ConfigError(f"posterior samples must be an integer >= 1, got {samples!r}")
    rng = np.random.default_rng(seed)
    cache: dict[int, tuple[Any, HouseParts, list[tuple[int, int]], CellRaster]] = {}

    def choose(explorer: MethodsExplorer, view: RobotView, moment: MethodMoment) -> int:
        env = explorer.env
        key = id(env.world)
        if key not in cache or cache[key][0] is not env.world:
            parts = parts_of(env)
            raster = CellRaster.of(parts, env.world.plan.shape, env.config.resolution)
            if not (raster.raster(parts.free()) == ~env.world.plan.occupied).all():
                raise ConfigError(f"the house parts given for {env.map_name!r} are not its map")
            cache.clear()
            cache[key] = (env.world, parts, door_pairs(parts), raster)
        _, parts, pairs, raster = cache[key]
        start = RolloutStart(env, explorer.planner, METHOD_RULE, view)
        frame, free, unknown = start.frame, view.free_value, view.unknown_value
        known, p = frame.known, frame.pad
        truth = start.occupied.copy()
        hidden = np.asarray(env.known_map) == unknown
        costs = []
        for _ in range(samples):
            drawn = replace(parts, doors=sample_doors(parts, pairs, raster, hidden, rng))
            occupied = truth.copy()
            occupied[p:-p, p:-p] = ~raster.raster(drawn.free())
            world = band_world(known, occupied, np.inf, p, free, unknown)
            costs.append(imagined_costs(start, view, moment, world, int((world == free).sum()), bound))
        table = np.array(costs)  # nan: the method has no target (on every drawn house alike)
        mean = table.mean(axis=0)
        mean = np.where(np.isfinite(mean), mean, np.inf)
        best = int(np.argmin(mean))
        chosen = best if mean[best] < mean[0] else 0
        if record is not None:
            world = band_world(known, truth, np.inf, p, free, unknown)
            true_costs = imagined_costs(start, view, moment, world, int((world == free).sum()), bound)
            record.append({"true": true_costs.tolist(), "samples": table.tolist(), "chosen": chosen})
        return chosen

    return choose


class PosteriorExplorer(MethodsExplorer):
    """:class:`oi.explorers.methods.MethodsExplorer` choosing by :func:`posterior_chooser`."""

    def __init__(self, env: gym.Env[Any, Any] | ExplorationEnv, parts_of: Any, samples: int = 8,
                 seed: int = 0, record: list[dict[str, Any]] | None = None) -> None:
        super().__init__(env, posterior_chooser(parts_of, samples, seed, record=record))
        self.samples, self.seed = samples, seed
