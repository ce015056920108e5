"""A lookahead over the classic methods that sees a band past the known map (issue 13).

At each decision of :class:`oi.explorers.methods.MethodsExplorer` it simulates, for every
method's target, heading there and then exploring by the reference (``frontier-gain-nodes``) to
95% coverage, with the compiled rollout of :mod:`oi.explorers.rollout`, and takes the cheapest
(ties: the reference's target). The world it simulates on is the known map, plus a *band* of
``radius`` metres past it (straight-line distance to the nearest known pixel), plus the rest
taken as free inside the bounding box of the known map and the band grown by ``margin`` pixels
(walls outside): the optimistic lookahead of :func:`oi.explorers.methods.optimistic_costs`, with
foresight. What fills the band is the ``source``:

* ``"predicted"``: the shipped map predictor's guess (:mod:`oi.explorers.prediction`: a 4 x 4
  cell is a wall where its predicted occupied share is at least ``wall_at``); the threshold is
  95% of the free region holding the robot. It reads no hidden map: a deployable explorer.
* ``"true"``: the true map, a diagnostic that reads the hidden map. It measures how far a
  lookahead must see for the methods' teacher's gain (docs/explorers.md, "How far a lookahead
  must see"): with ``radius`` large it takes the teacher's (``teacher-methods``) trajectory.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.explorers.methods import (
    METHOD_RULE,
    Chooser,
    MethodMoment,
    MethodsExplorer,
    grown_box,
    imagined_costs,
)
from oi.explorers.rollout import RolloutStart
from oi.planning.kernels import label_components
from oi.planning.view import RobotView

#: What fills the band past the known map.
SOURCES: tuple[str, ...] = ("predicted", "true")


def distance_to_known(hidden: np.ndarray) -> np.ndarray:
    """``float64[H, W]``: each pixel's straight-line distance in pixels to the nearest pixel
    where ``hidden`` is False (0 there); ``inf`` everywhere when every pixel is hidden."""
    from scipy.ndimage import distance_transform_edt

    if hidden.all():
        return np.full(hidden.shape, np.inf)
    return np.asarray(distance_transform_edt(hidden), dtype=np.float64)


def band_world(known: np.ndarray, band_walls: np.ndarray, radius_px: float, pad: int, free: int,
               unknown: int, margin: int = 16) -> np.ndarray:
    """The world a foresight lookahead simulates on.

    Args:
        known: The planner frame's known map (``free``, ``unknown``, any other value a wall).
        band_walls: ``bool`` like ``known``: where the band is a wall (its other pixels free).
        radius_px: The band's width, pixels (0: no band, the optimistic world).
        pad: The frame's border, pixels.
        free, unknown: The values of known free and unknown pixels.
        margin: The box around the known map and the band inside which the rest is free.

    Returns:
        ``known``'s dtype and shape, with no unknown pixel left.
    """
    wall = next(v for v in (0, 1, 2) if v not in (free, unknown))
    hidden = known == unknown
    world = known.copy()
    band = hidden & (distance_to_known(hidden) <= radius_px)
    world[band] = np.where(band_walls[band], wall, free)
    rest = hidden & ~band
    if rest.any():
        box = grown_box(world, unknown, pad, margin)
        world[rest & box] = free
        world[rest & ~box] = wall
    return world


def foresight_chooser(radius: float = 2.0, source: str = "predicted", wall_at: float = 0.5,
                      net: Any = None, margin: int = 16, bound: int = 3000) -> Chooser:
    """A :data:`oi.explorers.methods.Chooser`: the method whose simulated cost on the
    :func:`band_world` is least (the reference on ties).

    Args:
        radius: The band's width, metres (at least 0).
        source: A key of :data:`SOURCES`.
        wall_at: ``"predicted"``: the predicted occupied share from which a cell is a wall.
        net: ``"predicted"``: the map predictor (default: the shipped one, loaded once).
        margin, bound: Of the box (pixels) and of a simulation (steps).

    Raises:
        ConfigError: a negative or non-finite radius, an unknown source or a ``wall_at`` outside
            ``(0, 1]``.
    """
    if not np.isfinite(radius) or radius < 0:
        raise ConfigError(f"foresight radius {radius!r} must be a finite number of metres >= 0")
    if source not in SOURCES:
        raise ConfigError(f"foresight source {source!r}; expected one of {list(SOURCES)}")
    if not 0 < wall_at <= 1:
        raise ConfigError(f"wall_at {wall_at!r} must be in (0, 1]")
    if source == "predicted" and net is None:
        from oi.explorers.prediction import load_net

        net = load_net()

    def choose(explorer: MethodsExplorer, view: RobotView, moment: MethodMoment) -> int:
        start = RolloutStart(explorer.env, explorer.planner, METHOD_RULE, view)
        frame, free, unknown = start.frame, view.free_value, view.unknown_value
        known, p = frame.known, frame.pad
        if source == "true":
            walls = start.occupied
        else:
            from oi.explorers.prediction import predict_occupancy

            walls = np.ones(known.shape, dtype=bool)
            walls[p:-p, p:-p] = predict_occupancy(net, np.asarray(explorer.env.known_map)) >= wall_at
        world = band_world(known, walls, radius * explorer.env.config.resolution, p, free, unknown, margin)
        if source == "predicted":  # the predicted free region that holds the robot
            regions, sizes = label_components(world == free)
            row, col = view.cell
            reachable = int(sizes[regions[row + p, col + p]])
        else:
            reachable = int((world == free).sum())
        costs = imagined_costs(start, view, moment, world, reachable, bound)
        costs = np.where(np.isfinite(costs), costs, np.inf)
        best = int(np.argmin(costs))
        return best if costs[best] < costs[0] else 0

    return choose


class ForesightExplorer(MethodsExplorer):
    """:class:`oi.explorers.methods.MethodsExplorer` choosing by :func:`foresight_chooser`
    (policy ``frontier-foresight``: the predicted band of 2 m)."""

    def __init__(self, env: gym.Env[Any, Any] | ExplorationEnv, radius: float = 2.0,
                 source: str = "predicted", wall_at: float = 0.5, net: Any = None) -> None:
        super().__init__(env, foresight_chooser(radius, source, wall_at, net))
        self.radius, self.source, self.wall_at = radius, source, wall_at
