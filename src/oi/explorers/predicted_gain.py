"""Frontier exploration by predicted information gain (policy ``frontier-predicted-gain``).

Shrestha et al. (2019, "Learned map prediction for enhanced mobile robot exploration") use a map
predictor to estimate the information a candidate viewpoint would give; this explorer does that
inside ``frontier-gain-nodes`` (:data:`oi.planning.targets.FRONTIER_NODES_RULE`) and changes
nothing else: the same targets (every reachable lattice pose within 1 m of a frontier pixel), the
same distance (the route's length on the lattice), the same A* route and the same early switch.
Only the *gain* in gain / distance differs: instead of the optimistic gain (unknown space treated
as free, :func:`oi.planning.kernels.optimistic_gain`) it is the expected gain on the predicted map
(:func:`oi.planning.expected_gain.expected_gain`), with each unknown pixel free with the
probability the net (:mod:`oi.explorers.prediction`, the shipped :data:`SHIPPED_NET` by default)
gives its 4 x 4 cell:

* ``wall_at=None`` (soft): a beam is attenuated by the predicted occupancy of the unknown pixels
  it crosses, and a pixel counts with the probability that it is free and reached;
* ``wall_at=x`` (hard): unknown pixels whose predicted occupancy is at least ``x`` are walls (they
  block and count nothing), the others free.

The prediction is made once per decision (when a target is chosen), not per step. The early
switch reads the target's remaining gain either as ``frontier-gain-nodes`` does (``switch=
"optimistic"``: the optimistic gain against the optimistic gain when chosen) or on the prediction
made at the decision (``switch="predicted"``: the expected gain on today's known map against the
expected gain when chosen, the same 1/2 and 16-pixel thresholds). Measured results:
docs/explorers.md ("Predicted information gain").
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.explorers.prediction import load_net, predict_occupancy
from oi.explorers.utility import UtilityExplorer
from oi.planning.expected_gain import ExpectedGainScratch, expected_gains
from oi.planning.targets import FRONTIER_NODES_RULE, FrontierPlanner, Route
from oi.planning.view import RobotView

#: How the early switch reads the remaining gain.
SWITCHES: tuple[str, ...] = ("optimistic", "predicted")


@dataclass(frozen=True)
class PredictedGainSettings:
    """How the predicted gain is computed and used.

    Attributes:
        wall_at: ``None``: the soft expected gain; a number in ``(0, 1]``: the hard version,
            unknown pixels predicted occupied at least this much block.
        switch: A key of :data:`SWITCHES` (see the module docstring).
        cutoff: A beam stops once its probability of going on is at most this (0: only where
            it is surely blocked).
    """

    wall_at: float | None = None
    switch: str = "optimistic"
    cutoff: float = 0.0

    def __post_init__(self) -> None:
        if self.wall_at is not None and not 0.0 < self.wall_at <= 1.0:
            raise ConfigError(f"wall_at must be None or in (0, 1], got {self.wall_at!r}")
        if self.switch not in SWITCHES:
            raise ConfigError(f"unknown switch {self.switch!r}; expected one of {list(SWITCHES)}")
        if not 0.0 <= self.cutoff < 1.0:
            raise ConfigError(f"cutoff must be in [0, 1), got {self.cutoff!r}")


#: The setting of the ``frontier-predicted-gain`` policy: the soft expected gain, the early switch
#: on the predicted gain. Chosen on training houses 101-140 x 2 starts among soft / hard at 0.5 /
#: hard at 0.7 and the two switches, by the mean per-episode reduction against
#: ``frontier-gain-nodes`` (+1.6% [-1.7, +4.6], soft with the optimistic switch +1.4%; the hard
#: ones longer; ``docs/results/predgain_train.json``, docs/explorers.md).
DEFAULT_SETTINGS: PredictedGainSettings = PredictedGainSettings(switch="predicted")


class PredictedGainExplorer(UtilityExplorer):
    """``frontier-gain-nodes`` with the expected gain on a predicted map in place of the
    optimistic gain (see the module docstring).

    Args:
        env: The exploration environment it acts in (wrapped or not).
        settings: How the gain is predicted and used (default :data:`DEFAULT_SETTINGS`).
        net: A trained map predictor (:func:`oi.explorers.prediction.build_net`); default: the
            net at ``net_path``.
        net_path: The state dict to load when ``net`` is not given (default: the shipped net).
        planner: The target computation (a fresh :class:`FrontierPlanner` by default).
        prune: Compute the predicted gain only of the targets that can be the best (the same
            choices, faster; see :meth:`choose`); False: of every target.

    Raises:
        ConfigError: a net file that is missing or not such a net, or torch missing.
    """

    def __init__(
        self,
        env: gym.Env[Any, Any] | ExplorationEnv,
        settings: PredictedGainSettings | None = None,
        *,
        net: Any = None,
        net_path: str | Path | None = None,
        planner: FrontierPlanner | None = None,
        prune: bool = True,
    ) -> None:
        super().__init__(env, FRONTIER_NODES_RULE, planner)
        self.prune = prune
        self.settings = settings if settings is not None else DEFAULT_SETTINGS
        self.net = net if net is not None else load_net(net_path)
        self._scratch = ExpectedGainScratch()
        self._free_prob: np.ndarray | None = None
        self._chosen_gain = 0.0

    def free_probability(self, known: np.ndarray) -> np.ndarray:
        """``float64[H, W]``: the probability that each pixel of ``known`` is free, from one
        prediction of the net (hard: 0 or 1 by the threshold)."""
        occupancy = predict_occupancy(self.net, known)
        if self.settings.wall_at is None:
            return (1.0 - occupancy).astype(np.float64)
        return (occupancy < self.settings.wall_at).astype(np.float64)

    def predicted_gains(self, view: RobotView, cells: np.ndarray, free_prob: np.ndarray) -> np.ndarray:
        """``float64[k]``: the expected gain (pixels) of a scan from each of ``cells``."""
        return expected_gains(view.known, view.free_value, view.unknown_value, free_prob, cells, view.scan,
                              self._scratch, self.settings.cutoff)

    def choose(self, view: RobotView) -> Route | None:
        """The route to the target of the best predicted gain / distance, or ``None``.

        Ties go to the shorter route, then the larger predicted gain, then the first target (the
        order of :func:`oi.planning.targets.ranked_targets`). With :attr:`prune` the gains are
        computed best bound first and only while a target can still win: the expected gain is at
        most the optimistic gain (every pixel counts at most 1, and only where the optimistic scan
        reaches), so optimistic gain / distance bounds a target's value."""
        targets = self.planner.targets(view, self.rule.candidates)
        if len(targets) == 0:
            return None
        free_prob = self.free_probability(view.known)
        distance = np.maximum(targets.distance, 1e-9)
        if self.prune:
            bounds = targets.gain_pixels * view.pixel_area_m2 / distance
            gains = self._bounded_gains(view, targets.cells, bounds, distance, free_prob)
        else:
            gains = self.predicted_gains(view, targets.cells, free_prob)
        values = gains * view.pixel_area_m2 / distance
        order = np.lexsort((np.arange(len(targets)), -gains, targets.moves, -values))
        for index in order.tolist():
            cell = (int(targets.cells[index, 0]), int(targets.cells[index, 1]))
            route = self.planner.plan_route(view, cell, int(targets.gain_pixels[index]))
            if route is not None:  # always: the target was reached by the same graph's search
                self.decisions += 1
                self._free_prob = free_prob
                self._chosen_gain = float(gains[index])
                return route
        return None

    def _bounded_gains(self, view: RobotView, cells: np.ndarray, bounds: np.ndarray, distance: np.ndarray,
                       free_prob: np.ndarray, batch: int = 16) -> np.ndarray:
        """The predicted gains of the targets that can be the best one, ``-1`` for the others:
        computed in the order of their ``bounds`` (values at least theirs), a batch at a time,
        until the next bound is below the best value found (the others' values are below it)."""
        gains = np.full(len(cells), -1.0)
        area = view.pixel_area_m2
        by_bound = np.argsort(-bounds, kind="stable")
        best = -np.inf
        for s in range(0, len(by_bound), batch):
            if bounds[by_bound[s]] < best:
                break
            chunk = by_bound[s: s + batch]
            gains[chunk] = self.predicted_gains(view, cells[chunk], free_prob)
            best = max(best, float((gains[chunk] * area / distance[chunk]).max()))
        return gains

    def follow(self, route: Route) -> None:
        """Follow ``route`` from now on, as if it had been chosen (its early switch is the
        optimistic one: no prediction was made for it)."""
        super().follow(route)
        self._free_prob = None

    def route_ended(self, view: RobotView) -> bool:
        """Whether the route has reached its natural end (the early switch as ``settings.switch``
        says)."""
        if self.settings.switch == "optimistic" or self._free_prob is None:
            return super().route_ended(view)
        assert self.route is not None
        end = self.planner.route_end(view, self.route, None)
        if end == "reached":
            self.planner.note_reached(view, self.route.target)
        if end is not None:
            return True
        rule = self.rule
        assert rule.switch_fraction is not None
        left = float(self.predicted_gains(view, np.array([self.route.target]), self._free_prob)[0])
        return left <= rule.switch_fraction * self._chosen_gain or left < rule.switch_below_pixels
