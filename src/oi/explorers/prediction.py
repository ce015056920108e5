"""Learned map prediction: guess the occupancy of the unknown part of a partly explored map.

A research prototype after the idea of Shrestha et al. (2019, "Learned map prediction for
enhanced mobile robot exploration"): a small convolutional encoder-decoder (a U-Net of two
levels) reads the known map of an exploration episode, pooled by :data:`FACTOR` (each coarse cell
holds the shares of its pixels known free, known obstacle and unknown), and predicts for every
coarse cell the share of its pixels that the true map occupies. The data are free: snapshots of
the known map at the decisions of ``frontier-gain-nodes`` episodes on generated training houses,
the true map as the label, the loss counted on cells with unknown pixels only.

:func:`predicted_costs` is the optimistic lookahead of :func:`oi.explorers.methods.optimistic_costs`
with the prediction in place of "unknown = free": an unknown pixel is a wall where the predicted
occupancy of its coarse cell is at least ``wall_at``. Measured results: docs/explorers.md
("Learned map prediction").

:func:`load_net` loads a trained net (by default the one shipped with the package,
:data:`SHIPPED_NET`, trained as docs/explorers.md says); the ``frontier-predicted-gain`` explorer
(:mod:`oi.explorers.predicted_gain`) scores targets by the expected gain on its prediction.

torch is imported lazily (an optional dependency, ``pip install oi[deep]``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from oi.envs.exploration.constants import FREE, UNKNOWN
from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.utils.torch_nets import load_weights_only

#: Pixels per side of a coarse cell.
FACTOR: int = 4
#: Input channels: shares of a coarse cell's pixels known free, known obstacle, unknown.
CHANNELS: int = 3
#: The trained net shipped with the package (:func:`build_net` of width 16, trained on the
#: training houses 1-60 by ``docs/results/scripts/mappred_train.py``; the same bytes as
#: ``docs/results/mappred_net.pt``).
SHIPPED_NET: Path = Path(__file__).resolve().parent / "data" / "mappred_net.pt"


def pool_known(known: np.ndarray, factor: int = FACTOR) -> np.ndarray:
    """``float32[3, ceil(H/f), ceil(W/f)]``: per coarse cell the shares of its pixels known free,
    known obstacle and unknown (pixels beyond the map's edge count as unknown)."""
    h, w = known.shape
    hh, ww = -(-h // factor), -(-w // factor)
    pad = np.full((hh * factor, ww * factor), UNKNOWN, dtype=known.dtype)
    pad[:h, :w] = known
    blocks = pad.reshape(hh, factor, ww, factor)
    free = (blocks == FREE).mean(axis=(1, 3))
    unknown = (blocks == UNKNOWN).mean(axis=(1, 3))
    return np.stack([free, 1.0 - free - unknown, unknown]).astype(np.float32)


def pool_truth(occupied: np.ndarray, factor: int = FACTOR) -> np.ndarray:
    """``float32[ceil(H/f), ceil(W/f)]``: share of each coarse cell's pixels the true map
    occupies (beyond the edge: occupied)."""
    h, w = occupied.shape
    hh, ww = -(-h // factor), -(-w // factor)
    pad = np.ones((hh * factor, ww * factor), dtype=np.float32)
    pad[:h, :w] = occupied
    return pad.reshape(hh, factor, ww, factor).mean(axis=(1, 3)).astype(np.float32)


@dataclass
class Snapshots:
    """Known maps of exploration episodes and their labels, pooled.

    Attributes:
        inputs: Per snapshot ``float32[3, h, w]`` (:func:`pool_known`).
        labels: Per snapshot ``float32[h, w]``: the true occupancy share (:func:`pool_truth`).
        weights: Per snapshot ``float32[h, w]``: the unknown share of each cell (the loss counts
            unknown pixels only; 0 where the map is fully known).
        seeds: The house seed of each snapshot.
    """

    inputs: list[np.ndarray]
    labels: list[np.ndarray]
    weights: list[np.ndarray]
    seeds: list[int]


def collect_snapshots(seeds: Sequence[int], every: int = 1, max_steps: int = 10000) -> Snapshots:
    """Run ``frontier-gain-nodes`` (:class:`oi.explorers.methods.MethodsExplorer`, always the
    reference) from start 0 on the generated houses ``house-SEED`` and keep the known map at every
    ``every``-th decision, the true map as the label.

    Raises:
        ConfigError: ``every`` below 1 or no seeds.
    """
    from oi.explorers.episode import run_episode
    from oi.explorers.methods import MethodsExplorer

    if every < 1:
        raise ConfigError(f"every must be at least 1, got {every}")
    if not seeds:
        raise ConfigError("collect_snapshots needs at least one seed")
    out = Snapshots([], [], [], [])
    for seed in seeds:
        env = ExplorationEnv(map_name=f"house-{int(seed)}", max_steps=max_steps)
        grabbed: list[np.ndarray] = []

        def chooser(explorer: Any, view: Any, moment: Any, grabbed: list[np.ndarray] = grabbed) -> int:
            grabbed.append(np.array(explorer.env.known_map))
            return 0

        run_episode(env, MethodsExplorer(env, chooser), seed=0)
        label = pool_truth(np.asarray(env.world.plan.occupied))
        for known in grabbed[::every]:
            x = pool_known(known)
            out.inputs.append(x)
            out.labels.append(label)
            out.weights.append(x[2].copy())
            out.seeds.append(int(seed))
    return out


def build_net(width: int = 16) -> Any:
    """A two-level U-Net ``3 -> 1`` (logits of the occupancy share), ``width`` channels at the top."""
    import torch
    from torch import nn

    def block(cin: int, cout: int) -> nn.Module:
        return nn.Sequential(nn.Conv2d(cin, cout, 3, padding=1), nn.ReLU(),
                             nn.Conv2d(cout, cout, 3, padding=1), nn.ReLU())

    class UNet(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            w = width
            self.e1, self.e2, self.e3 = block(CHANNELS + 1, w), block(w, 2 * w), block(2 * w, 4 * w)
            self.u2, self.d2 = nn.ConvTranspose2d(4 * w, 2 * w, 2, stride=2), block(4 * w, 2 * w)
            self.u1, self.d1 = nn.ConvTranspose2d(2 * w, w, 2, stride=2), block(2 * w, w)
            self.out = nn.Conv2d(w, 1, 1)

        def forward(self, x: torch.Tensor) -> torch.Tensor:
            a = self.e1(x)
            b = self.e2(nn.functional.max_pool2d(a, 2))
            c = self.e3(nn.functional.max_pool2d(b, 2))
            b = self.d2(torch.cat([self.u2(c), b], 1))
            a = self.d1(torch.cat([self.u1(b), a], 1))
            return self.out(a)[:, 0]

    return UNet()


def load_net(path: str | Path | None = None, width: int = 16) -> Any:
    """The trained :func:`build_net` of ``width`` from the state dict at ``path`` (default:
    :data:`SHIPPED_NET`), loaded with ``weights_only`` and in eval mode; torch is set to one
    thread (as the shipped explorer's loader does).

    Raises:
        ConfigError: no file at ``path``, torch missing, or a file that is not such a state dict.
    """
    file = SHIPPED_NET if path is None else Path(path)
    expected = "a state dict saved by torch.save(net.state_dict()), e.g. docs/results/mappred_net.pt"
    try:
        state = load_weights_only(file, "map predictor net", expected)
        net = build_net(width)
        net.load_state_dict(state)
    except ConfigError:
        raise
    except Exception as err:  # a broken or foreign file: say which and why, without a traceback
        raise ConfigError(f"map predictor net {str(file)!r} is not a state dict of the width-{width} U-Net "
                          f"of oi.explorers.prediction.build_net: {type(err).__name__}: {err}") from err
    import torch

    net.eval()
    torch.set_num_threads(1)  # one map at a time: a second thread only spins on a busy machine
    return net


def _batch(arrays: Sequence[np.ndarray], fill: float) -> np.ndarray:
    """Stack arrays of ``[..., h, w]`` padded to a common size, a multiple of 4, with ``fill``."""
    h = max(a.shape[-2] for a in arrays)
    w = max(a.shape[-1] for a in arrays)
    h, w = -(-h // 4) * 4, -(-w // 4) * 4
    out = np.full((len(arrays), *arrays[0].shape[:-2], h, w), fill, dtype=np.float32)
    for i, a in enumerate(arrays):
        out[i, ..., : a.shape[-2], : a.shape[-1]] = a
    return out


def _inputs(xs: Sequence[np.ndarray]) -> np.ndarray:
    """The net's input: the pooled channels plus an 'inside the map' channel, batched."""
    inside = [np.ones((1, *x.shape[1:]), dtype=np.float32) for x in xs]
    return _batch([np.concatenate([x, m]) for x, m in zip(xs, inside, strict=True)], 0.0)


def train_net(data: Snapshots, seed: int, epochs: int = 4, batch: int = 8, lr: float = 2e-3,
              width: int = 16, max_seconds: float | None = None) -> tuple[Any, list[float]]:
    """Train :func:`build_net` on ``data`` by Adam on the unknown-weighted binary cross-entropy
    of the occupancy share; every draw from ``seed``. Returns the net (eval mode) and the mean
    loss of each epoch. ``max_seconds`` stops early (after a batch)."""
    import time

    import torch

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    net = build_net(width)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    n = len(data.inputs)
    losses: list[float] = []
    t0 = time.perf_counter()
    for _ in range(epochs):
        order = rng.permutation(n)
        total, count = 0.0, 0
        for s in range(0, n, batch):
            idx = order[s: s + batch]
            x = torch.from_numpy(_inputs([data.inputs[i] for i in idx]))
            y = torch.from_numpy(_batch([data.labels[i] for i in idx], 1.0))
            wt = torch.from_numpy(_batch([data.weights[i] for i in idx], 0.0))
            logits = net(x)
            bce = torch.nn.functional.binary_cross_entropy_with_logits(logits, y, reduction="none")
            loss = (bce * wt).sum()
            loss = loss / wt.sum().clamp_min(1.0)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(idx)
            count += len(idx)
            if max_seconds is not None and time.perf_counter() - t0 > max_seconds:
                break
        losses.append(total / max(count, 1))
        if max_seconds is not None and time.perf_counter() - t0 > max_seconds:
            break
    net.eval()
    return net, losses


def predict_occupancy(net: Any, known: np.ndarray, factor: int = FACTOR) -> np.ndarray:
    """``float32[H, W]``: the predicted occupancy share of the coarse cell of every pixel of the
    known map ``known`` (``FREE``/``UNKNOWN``/obstacle); known pixels are 0 (free) or 1."""
    import torch

    x = pool_known(known, factor)
    with torch.no_grad():
        p = torch.sigmoid(net(torch.from_numpy(_inputs([x]))))[0].numpy()
    h, w = known.shape
    fine = np.repeat(np.repeat(p[: x.shape[1], : x.shape[2]], factor, 0), factor, 1)[:h, :w]
    fine = fine.astype(np.float32)
    fine[known == FREE] = 0.0
    fine[(known != FREE) & (known != UNKNOWN)] = 1.0
    return fine


def _component(free: np.ndarray, cell: tuple[int, int]) -> np.ndarray:
    """The 4-connected region of ``free`` holding ``cell`` (by repeated dilation)."""
    region = np.zeros_like(free)
    if not free[cell]:
        return region
    region[cell] = True
    while True:
        grown = region.copy()
        grown[1:] |= region[:-1]
        grown[:-1] |= region[1:]
        grown[:, 1:] |= region[:, :-1]
        grown[:, :-1] |= region[:, 1:]
        grown &= free
        if (grown == region).all():
            return region
        region = grown


def predicted_costs(env: ExplorationEnv, planner: Any, view: Any, moment: Any, occupancy: np.ndarray,
                    wall_at: float = 0.5, margin: int = 16, bound: int = 3000) -> np.ndarray:
    """``float64[len(METHODS)]``: :func:`oi.explorers.methods.optimistic_costs` on the predicted
    world: unknown pixels inside the known map's bounding box grown by ``margin`` are free where
    ``occupancy`` (:func:`predict_occupancy`, unpadded map pixels) is below ``wall_at`` and walls
    elsewhere; outside the box walls. The threshold is 95% of the predicted free region that
    holds the robot. ``nan`` where a method has no target; ``bound`` where the simulation did not
    reach the threshold within ``bound`` steps. Reads no hidden map."""
    from oi.explorers.methods import METHOD_RULE, grown_box, imagined_costs
    from oi.explorers.rollout import RolloutStart

    start = RolloutStart(env, planner, METHOD_RULE, view)
    frame = start.frame
    known, free, unknown, p = frame.known, view.free_value, view.unknown_value, frame.pad
    if occupancy.shape != (known.shape[0] - 2 * p, known.shape[1] - 2 * p):
        raise ConfigError(f"occupancy of shape {occupancy.shape} does not fit the map "
                          f"{(known.shape[0] - 2 * p, known.shape[1] - 2 * p)}")
    wall = np.zeros(known.shape, dtype=bool)
    wall[p:-p, p:-p] = occupancy >= wall_at
    world = known.copy()
    world[(known == unknown) & grown_box(known, unknown, p, margin) & ~wall] = free
    row, col = view.cell
    reachable = int(_component(world == free, (row + p, col + p)).sum())
    return imagined_costs(start, view, moment, world, reachable, bound)
