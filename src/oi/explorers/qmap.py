"""A convolutional net that reads the known map and one candidate method's target and route, and
predicts the teacher's cost difference from the reference's (a research prototype).

The methods of :mod:`oi.explorers.methods` each name a target; the teacher
(:func:`oi.explorers.methods.method_costs`) simulates each on the true map. Hand features of the
targets did not predict where the teacher departs from the reference (docs/explorers.md). This
net sees the map itself: the known map pooled by ``factor`` (:func:`oi.explorers.prediction.pool_known`:
the shares of each coarse cell's pixels known free, known obstacle and unknown), an inside-the-map
channel, the robot's coarse cell, and for the candidate and for the reference their target cell and
route cells (:data:`CHANNELS`). A small stack of convolutions, global mean and max pooling and a
linear head give one number: the predicted ``cost(candidate) - cost(reference)`` in steps (the
labels clipped to +-:data:`CLIP`). Weights are shared across candidates, so any number of them can
be scored.

:func:`qmap_chooser` deploys it as a rule for :class:`oi.explorers.methods.MethodsExplorer`: the
method with the least predicted difference, the reference unless that difference is below
``-margin`` steps.

torch is imported lazily (an optional dependency, ``pip install oi[deep]``). Measured results:
docs/explorers.md ("A convolutional net on the map and the candidate").
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from oi.errors import ConfigError
from oi.explorers.prediction import pool_known
from oi.utils.torch_nets import seeded

#: Input channels, in order.
CHANNELS: tuple[str, ...] = ("free", "obstacle", "unknown", "inside", "robot", "target", "route",
                             "reference_target", "reference_route")
#: Labels (cost differences, steps) are clipped to +-CLIP.
CLIP: float = 30.0


def encode(pooled: np.ndarray, shape: tuple[int, int], robot: tuple[int, int], target: tuple[int, int],
           route: np.ndarray, reference_target: tuple[int, int], reference_route: np.ndarray,
           factor: int, size: tuple[int, int] | None = None) -> np.ndarray:
    """``float32[len(CHANNELS), H, W]``: the net's input for one candidate.

    Args:
        pooled: ``float[3, h, w]`` shares known free, known obstacle, unknown per coarse cell
            (:func:`oi.explorers.prediction.pool_known`); ``h, w`` may exceed ``shape`` (padding).
        shape: The coarse cells ``(rows, cols)`` that cover the map (the rest is outside).
        robot: The robot's pixel.
        target: The candidate's target pixel.
        route: ``int[k, 2]`` the coarse cells of the candidate's route.
        reference_target: The reference's target pixel.
        reference_route: ``int[k, 2]`` the coarse cells of the reference's route.
        factor: Pixels per side of a coarse cell.
        size: ``(H, W)`` to pad to (at least ``pooled``'s); default ``pooled``'s.

    Raises:
        ConfigError: If ``factor`` is not positive or ``size`` is smaller than ``pooled``.
    """
    if factor < 1:
        raise ConfigError(f"factor must be a positive integer, got {factor!r}")
    h, w = pooled.shape[1:]
    hh, ww = size if size is not None else (h, w)
    if hh < h or ww < w:
        raise ConfigError(f"size must be at least the pooled map's {(h, w)}, got {size!r}")
    x = np.zeros((len(CHANNELS), hh, ww), dtype=np.float32)
    x[2] = 1.0  # beyond the pooled map: unknown
    x[:3, :h, :w] = pooled
    x[3, : shape[0], : shape[1]] = 1.0
    for channel, cell in ((4, robot), (5, target), (7, reference_target)):
        x[channel, int(cell[0]) // factor, int(cell[1]) // factor] = 1.0
    for channel, cells in ((6, route), (8, reference_route)):
        cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        x[channel, cells[:, 0], cells[:, 1]] = 1.0
    return x


def route_cells(route: Any, factor: int) -> np.ndarray:
    """``int64[k, 2]``: the distinct coarse cells of an :class:`oi.planning.targets.Route`'s poses."""
    r, c = route.start
    pts = [(r, c)]
    for m in route.moves:
        dr, dc = ((-1, 0), (1, 0), (0, -1), (0, 1))[m]
        r, c = r + dr * route.step, c + dc * route.step
        pts.append((r, c))
    return np.unique(np.array(pts, dtype=np.int64) // factor, axis=0)


def build_net(width: int = 16, seed: int = 0) -> Any:
    """The net: three 3x3 convolution blocks (``width``, ``2 width``, ``2 width`` channels, ReLU,
    the first two followed by 2x2 max pooling), global mean and max pooling, and a linear head to
    one output (the predicted cost difference, steps). Its weights are drawn from ``seed``."""
    import torch
    from torch import nn

    if width < 1:
        raise ConfigError(f"width must be a positive integer, got {width!r}")

    class QMapNet(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            c = len(CHANNELS)
            self.body = nn.Sequential(
                nn.Conv2d(c, width, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2),
                nn.Conv2d(width, 2 * width, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2),
                nn.Conv2d(2 * width, 2 * width, 3, padding=1), nn.ReLU(),
            )
            self.head = nn.Sequential(nn.Linear(4 * width, 2 * width), nn.ReLU(), nn.Linear(2 * width, 1))

        def forward(self, x: torch.Tensor) -> torch.Tensor:
            z = self.body(x)
            z = torch.cat([z.mean(dim=(2, 3)), z.amax(dim=(2, 3))], dim=1)
            return self.head(z).squeeze(1)

    return seeded(QMapNet, seed)


def predict(net: Any, inputs: Sequence[np.ndarray] | np.ndarray) -> np.ndarray:
    """``float64[n]``: the net's predicted cost differences for a batch of same-sized inputs."""
    import torch

    with torch.no_grad():
        x = torch.as_tensor(np.ascontiguousarray(np.stack(list(inputs)) if not isinstance(inputs, np.ndarray)
                                                 else inputs))
        return net(x).double().numpy()


def moment_inputs(known: np.ndarray, view: Any, moment: Any, factor: int = 4) -> tuple[list[int], np.ndarray]:
    """The inputs at one decision of :class:`oi.explorers.methods.MethodsExplorer`: the methods
    (indices) whose target differs from the reference's, and ``float32[k, C, H, W]`` one input each.
    ``known`` is the environment's known map; ``view``/``moment`` as a chooser receives them."""
    from oi.planning.targets import plan_route

    pooled = pool_known(known, factor)
    shape = (-(-known.shape[0] // factor), -(-known.shape[1] // factor))
    ref = moment.targets[0]
    ref_route = plan_route(view, ref[:2], ref[2])
    ref_cells = route_cells(ref_route, factor) if ref_route is not None else np.zeros((0, 2), np.int64)
    ks, xs = [], []
    for k, t in enumerate(moment.targets):
        if k == 0 or t is None or t[:2] == ref[:2]:
            continue
        route = plan_route(view, t[:2], t[2])
        if route is None:  # pragma: no cover - every target is reachable by construction
            continue
        ks.append(k)
        cells = route_cells(route, factor)
        xs.append(encode(pooled, shape, view.cell, t[:2], cells, ref[:2], ref_cells, factor))
    return ks, np.stack(xs) if xs else np.zeros((0, len(CHANNELS), *pooled.shape[1:]), np.float32)


def qmap_chooser(net: Any, margin: float = 0.0, factor: int = 4) -> Any:
    """A :data:`oi.explorers.methods.Chooser`: the method with the least predicted cost difference
    from the reference, the reference unless that is below ``-margin`` steps."""

    def choose(explorer: Any, view: Any, moment: Any) -> int:
        ks, x = moment_inputs(np.asarray(explorer.env.known_map), view, moment, factor)
        if not ks:
            return 0
        d = predict(net, x)
        j = int(np.argmin(d))
        return ks[j] if d[j] < -margin else 0
    return choose
