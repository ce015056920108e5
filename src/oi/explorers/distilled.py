"""The rooms posterior distilled into a net: a learned chooser over the methods' targets (issue 13).

The rooms posterior (:func:`oi.explorers.posterior.posterior_chooser`) averages every method's
simulated cost over houses drawn given the known map; it is shorter than the reference
(``frontier-gain-nodes``) but runs hundreds of rollouts per decision. Its choice is a function of
what the robot knows, so a net can learn it. This net reads the known map and every method's
target and route, and predicts each method's cost difference from the reference's; it is trained
by regression on the posterior's mean differences at decisions of episodes on generated training
houses (``docs/results/scripts/distill_label.py`` and ``distill_train.py``; measured results in
docs/explorers.md, "The posterior distilled").

**Input** (:func:`decision_inputs`): the known map pooled by ``factor`` (shares of each coarse
cell's pixels known free, known obstacle and unknown, :func:`oi.explorers.prediction.pool_known`),
an inside-the-map channel and the robot's coarse cell (:data:`CHANNELS`); per method its target's
coarse cell and its route's coarse cells (rows of ``tmask`` and ``rmask`` that average the map's
embedding there); and the 14 hand features of :data:`oi.explorers.methods.METHOD_FEATURES`.

**Net** (:func:`build_value_net`): five 3 x 3 convolutions at the coarse resolution (dilations 1,
2, 4, 8, 1; receptive field 65 coarse cells), then per method the embedding at its target, the
mean along its route, the embedding's mean and max over the map, its standardised features and
their difference from the reference's, and a two-layer head to one value ``v``. The predicted
cost difference of method ``m`` is ``v_m - v_0``. The weights are shared across methods.

**Chooser** (:func:`distilled_chooser`): the method with the least predicted difference, the
reference unless that difference is below ``-margin`` steps (as the posterior, which takes the
least mean and the reference on ties).

torch is imported lazily (an optional dependency, ``pip install oi[deep]``).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.explorers.methods import METHOD_FEATURES, METHODS, Chooser, MethodMoment, MethodsExplorer
from oi.explorers.posterior import HousePosterior
from oi.explorers.prediction import pool_known
from oi.explorers.qmap import route_cells
from oi.planning.targets import plan_route
from oi.planning.view import RobotView
from oi.utils.torch_nets import load_weights_only, seeded

#: Map channels, in order.
CHANNELS: tuple[str, ...] = ("free", "obstacle", "unknown", "inside", "robot")
#: The optional channel after them: the share of houses drawn by the rooms posterior that occupy
#: each coarse cell (``occupancy=True`` nets; the posterior's sampler without its rollouts).
OCCUPANCY: str = "drawn_occupied"
#: Training labels (cost differences, steps) are clipped to +-CLIP.
CLIP: float = 30.0


def decision_inputs(pooled: np.ndarray, shape: tuple[int, int], robot: tuple[int, int],
                    targets: Sequence[tuple[int, int] | None], routes: Sequence[np.ndarray], factor: int,
                    size: tuple[int, int] | None = None, occupancy: np.ndarray | None = None
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The net's input at one decision: ``x`` ``float32[len(CHANNELS), H, W]`` (one more channel,
    :data:`OCCUPANCY`, with ``occupancy``), and ``tmask`` and
    ``rmask`` ``float32[len(targets), H * W]``, the rows that average the map's embedding at each
    target's coarse cell and along its route's (zero rows where a method has no target).

    Args:
        pooled: ``float[3, h, w]`` shares known free, known obstacle, unknown per coarse cell.
        shape: The coarse cells ``(rows, cols)`` of the map (the rest, up to ``size``, is outside).
        robot: The robot's pixel.
        targets: Per method its target pixel ``(row, col)``, or None.
        routes: Per method ``int[k, 2]`` its route's coarse cells (ignored where no target).
        factor: Pixels per side of a coarse cell.
        size: ``(H, W)`` to pad to (at least ``pooled``'s); default ``pooled``'s.
        occupancy: ``float[h, w]`` the drawn houses' occupied share per coarse cell (1 beyond it).

    Raises:
        ConfigError: ``factor`` not positive, ``size`` smaller than ``pooled``, ``routes`` and
            ``targets`` of different lengths, or ``occupancy`` not of the pooled map's shape.
    """
    if factor < 1:
        raise ConfigError(f"factor must be a positive integer, got {factor!r}")
    if len(routes) != len(targets):
        raise ConfigError(f"one route per target: {len(targets)} targets, {len(routes)} routes")
    h, w = pooled.shape[1:]
    hh, ww = size if size is not None else (h, w)
    if hh < h or ww < w:
        raise ConfigError(f"size must be at least the pooled map's {(h, w)}, got {size!r}")
    if occupancy is not None and np.shape(occupancy) != (h, w):
        raise ConfigError(f"occupancy must have the pooled map's shape {(h, w)}, got {np.shape(occupancy)}")
    x = np.zeros((len(CHANNELS) + (occupancy is not None), hh, ww), dtype=np.float32)
    if occupancy is not None:
        x[len(CHANNELS)] = 1.0
        x[len(CHANNELS), :h, :w] = occupancy
    x[2] = 1.0  # beyond the pooled map: unknown
    x[:3, :h, :w] = pooled
    x[2, shape[0]:, :] = 1.0
    x[2, :, shape[1]:] = 1.0
    x[:2, shape[0]:, :] = 0.0
    x[:2, :, shape[1]:] = 0.0
    x[3, : shape[0], : shape[1]] = 1.0
    x[4, int(robot[0]) // factor, int(robot[1]) // factor] = 1.0
    tmask = np.zeros((len(targets), hh * ww), dtype=np.float32)
    rmask = np.zeros((len(targets), hh * ww), dtype=np.float32)
    for k, (target, cells) in enumerate(zip(targets, routes, strict=True)):
        if target is None:
            continue
        tmask[k, (int(target[0]) // factor) * ww + int(target[1]) // factor] = 1.0
        cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        if len(cells):
            rmask[k, cells[:, 0] * ww + cells[:, 1]] = 1.0 / len(cells)
    return x, tmask, rmask


def pool_occupied(occupied: np.ndarray, factor: int) -> np.ndarray:
    """``float32[ceil(H / factor), ceil(W / factor)]``: the mean of a map-sized ``occupied`` share
    over each coarse cell (the map zero-padded to a multiple of ``factor``)."""
    h, w = -(-occupied.shape[0] // factor), -(-occupied.shape[1] // factor)
    padded = np.zeros((h * factor, w * factor), np.float32)
    padded[: occupied.shape[0], : occupied.shape[1]] = occupied
    return padded.reshape(h, factor, w, factor).mean(axis=(1, 3))


def method_routes(view: RobotView, moment: MethodMoment, factor: int = 4
                  ) -> tuple[list[tuple[int, int] | None], list[np.ndarray]]:
    """Per method of ``moment`` its target pixel (None without one, or without a route) and the
    coarse cells of its route from ``view`` (``int64[k, 2]``; empty without a target)."""
    targets: list[tuple[int, int] | None] = []
    routes: list[np.ndarray] = []
    for t in moment.targets:
        route = plan_route(view, t[:2], t[2]) if t is not None else None
        if t is None or route is None:
            targets.append(None)
            routes.append(np.zeros((0, 2), np.int64))
        else:
            targets.append(t[:2])
            routes.append(route_cells(route, factor))
    return targets, routes


def moment_inputs(known: np.ndarray, view: RobotView, moment: MethodMoment, factor: int = 4,
                  occupied: np.ndarray | None = None
                  ) -> tuple[list[int], tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """At one decision of :class:`oi.explorers.methods.MethodsExplorer`: the methods (indices)
    whose target differs from the reference's, and :func:`decision_inputs` for every method
    (with ``occupied``, a map-sized share of drawn houses, its channel pooled by ``factor``)."""
    pooled = pool_known(known, factor)
    shape = (-(-known.shape[0] // factor), -(-known.shape[1] // factor))
    targets, routes = method_routes(view, moment, factor)
    ref = targets[0]
    candidates = [k for k, t in enumerate(targets)
                  if k > 0 and t is not None and ref is not None and t != ref]
    share = pool_occupied(occupied, factor) if occupied is not None else None
    return candidates, decision_inputs(pooled, shape, view.cell, targets, routes, factor, occupancy=share)


def build_value_net(width: int = 24, hidden: int = 64, seed: int = 0, occupancy: bool = False) -> Any:
    """The net of the module docstring (with ``occupancy``, one more input channel,
    :data:`OCCUPANCY`), its weights drawn from ``seed``. ``forward(x, tmask,
    rmask, features)`` takes ``[B, C, H, W]``, ``[B, M, H * W]`` twice and ``[B, M, F]`` raw
    features (standardised inside by the buffers ``mu`` and ``sd``) and gives ``v`` ``[B, M]``.

    Raises:
        ConfigError: ``width`` or ``hidden`` below 1.
    """
    import torch
    from torch import nn

    if not (isinstance(width, int) and width >= 1 and isinstance(hidden, int) and hidden >= 1):
        raise ConfigError(f"width and hidden must be positive integers, got {width!r}, {hidden!r}")
    n_f = len(METHOD_FEATURES)

    class ValueNet(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            c = len(CHANNELS) + bool(occupancy)
            self.enc = nn.Sequential(
                nn.Conv2d(c, width, 3, padding=1), nn.ReLU(),
                nn.Conv2d(width, width, 3, padding=2, dilation=2), nn.ReLU(),
                nn.Conv2d(width, width, 3, padding=4, dilation=4), nn.ReLU(),
                nn.Conv2d(width, width, 3, padding=8, dilation=8), nn.ReLU(),
                nn.Conv2d(width, width, 3, padding=1), nn.ReLU(),
            )
            self.head = nn.Sequential(nn.Linear(4 * width + 2 * n_f, hidden), nn.ReLU(),
                                      nn.Linear(hidden, hidden), nn.ReLU(), nn.Linear(hidden, 1))
            self.mu: torch.Tensor
            self.sd: torch.Tensor
            self.register_buffer("mu", torch.zeros(n_f))
            self.register_buffer("sd", torch.ones(n_f))

        def forward(self, x: torch.Tensor, tmask: torch.Tensor, rmask: torch.Tensor,
                    features: torch.Tensor) -> torch.Tensor:
            z = self.enc(x).flatten(2)  # B, C, HW
            inside = x[:, 3:4].flatten(2)  # pooled over the map only: padding differs
            pooled = torch.cat([(z * inside).sum(2) / inside.sum(2).clamp(min=1.0), (z * inside).amax(2)], 1)
            at_target = torch.bmm(tmask, z.transpose(1, 2))
            on_route = torch.bmm(rmask, z.transpose(1, 2))
            f = (features - self.mu) / self.sd
            m = f.shape[1]
            h = torch.cat([at_target, on_route, pooled[:, None, :].expand(-1, m, -1), f,
                           f - f[:, :1].expand_as(f)], 2)
            return self.head(h).squeeze(2)

    return seeded(ValueNet, seed)


def predicted_differences(net: Any, inputs: tuple[np.ndarray, np.ndarray, np.ndarray],
                          features: np.ndarray) -> np.ndarray:
    """``float64[M]``: the net's predicted cost difference of every method from the reference's
    at one decision (``inputs`` from :func:`decision_inputs`, ``features`` ``[M, F]``)."""
    import torch

    x, tmask, rmask = (torch.as_tensor(a[None]) for a in inputs)
    with torch.no_grad():
        v = net(x, tmask, rmask, torch.as_tensor(np.asarray(features, dtype=np.float32)[None]))[0]
    return (v - v[0]).double().numpy()


def distilled_chooser(net: Any, margin: float = 0.0, factor: int = 4, houses: HousePosterior | None = None
                      ) -> Chooser:
    """A :data:`oi.explorers.methods.Chooser`: the method with the least predicted cost
    difference, the reference unless that is below ``-margin`` steps. A net that reads the
    :data:`OCCUPANCY` channel needs ``houses``, the rooms posterior that draws them (its sampler
    only: no rollouts); where it draws none the channel is the known map's obstacles.

    Raises:
        ConfigError: a negative or non-finite ``margin``.
    """
    if not (isinstance(margin, (int, float)) and np.isfinite(margin) and margin >= 0):
        raise ConfigError(f"margin must be a finite number >= 0 (steps), got {margin!r}")

    def choose(explorer: MethodsExplorer, view: RobotView, moment: MethodMoment) -> int:
        known = np.asarray(explorer.env.known_map)
        occupied = None
        if houses is not None:
            occupied = houses.occupied(explorer.env, view)
            if occupied is None:
                occupied = np.zeros(known.shape, np.float32)
        candidates, inputs = moment_inputs(known, view, moment, factor, occupied)
        if not candidates:
            return 0
        d = predicted_differences(net, inputs, moment.features)[candidates]
        j = int(np.argmin(d))
        return candidates[j] if d[j] < -margin else 0

    return choose


def save_net(path: str | Path, net: Any, config: dict[str, Any]) -> None:
    """Write ``{"state": net.state_dict(), "config": config}`` to ``path`` atomically (loadable
    with ``weights_only``; ``config`` holds plain numbers and strings: width, hidden, margin,
    factor and how the net was made)."""
    import io

    import torch

    from oi.utils.atomic import atomic_open

    buffer = io.BytesIO()
    torch.save({"state": net.state_dict(), "config": dict(config)}, buffer)
    with atomic_open(path, "wb") as f:
        f.write(buffer.getvalue())


def load_net(path: str | Path) -> tuple[Any, dict[str, Any]]:
    """The net at ``path`` (none is shipped: no distilled net has beaten the reference), loaded
    with ``weights_only``, in eval mode, and its config; torch is set to one thread (one decision
    at a time).

    Raises:
        ConfigError: no file at ``path``, torch missing, or a file :func:`save_net` did not write.
    """
    file = Path(path)
    try:
        saved = load_weights_only(file, "distilled net", "one written by oi.explorers.distilled.save_net")
        config = dict(saved["config"])
        net = build_value_net(int(config["width"]), int(config["hidden"]),
                              occupancy=bool(config.get("occupancy", False)))
        net.load_state_dict(saved["state"])
    except ConfigError:
        raise
    except Exception as err:  # a broken or foreign file: say which and why, without a traceback
        raise ConfigError(f"distilled net {str(file)!r} is not a file of oi.explorers.distilled.save_net: "
                          f"{type(err).__name__}: {err}") from err
    import torch

    net.eval()
    torch.set_num_threads(1)
    return net, config


class DistilledExplorer(MethodsExplorer):
    """:class:`oi.explorers.methods.MethodsExplorer` choosing by :func:`distilled_chooser` with the
    net at ``path`` (:func:`load_net`) at its config's margin unless ``margin`` is given; a net
    that reads drawn houses gets a rooms :class:`oi.explorers.posterior.HousePosterior` of its
    config's ``samples`` (4 by default) seeded by ``seed``."""

    def __init__(self, env: gym.Env[Any, Any] | ExplorationEnv, path: str | Path,
                 margin: float | None = None, seed: int = 0) -> None:
        net, config = load_net(path)
        self.config = config
        self.margin = float(config.get("margin", 0.0)) if margin is None else margin
        houses = (HousePosterior(None, int(config.get("samples", 4)), seed, level="rooms")
                  if config.get("occupancy", False) else None)
        super().__init__(env, distilled_chooser(net, self.margin, int(config.get("factor", 4)), houses))


__all__ = ["CHANNELS", "CLIP", "METHODS", "OCCUPANCY", "DistilledExplorer", "build_value_net",
           "decision_inputs", "distilled_chooser", "load_net", "method_routes", "moment_inputs",
           "pool_occupied", "predicted_differences", "save_net"]
