"""The explorers by name, as ``oi explore --policy NAME`` and ``oi bench explorers`` know them."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.explorers.episode import Policy
from oi.explorers.frontier import FrontierExplorer
from oi.explorers.lookahead import LookaheadExplorer
from oi.explorers.methods import MethodsExplorer, teacher_chooser
from oi.explorers.tour import TourExplorer
from oi.explorers.utility import RULES, UtilityExplorer
from oi.planning.targets import BEST_CLASSIC_RULE

#: Policy name -> what it is. ``frontier`` is the stronger classic explorer, ``frontier-gain``.
EXPLORERS: dict[str, str] = {
    "frontier-nearest": "nearest frontier (Yamauchi 1997), the first shipped explorer",
    "frontier-gain": "gain / distance with the early switch (Gonzalez-Banos and Latombe 2002)",
    "frontier": "the stronger classic explorer: frontier-gain",
    "lookahead": "simulates the 4 best targets to the end of the episode at each decision (slow)",
    "teacher-methods": "at each decision, simulates the target of every classic method (frontier-gain-nodes, "
    "its 2nd, the tours, nearest, largest, the cluster rule) then frontier-gain-nodes to the end; takes the "
    "cheapest (slow: it reads the true map)",
    "random": "a random collision-free move",
    "frontier-predicted-gain": "frontier-gain-nodes with the gain expected on a learned map prediction "
    "(Shrestha et al. 2019; the shipped net, needs torch)",
}
#: The other classic rules measured by ``oi bench explorers``.
VARIANTS: dict[str, str] = {
    "nearest-switch": "nearest target with the early switch once it is seen",
    "gain-minus-distance": "gain - 0.5 m²/m x distance",
    "gain-per-distance": "gain / distance, every route followed to its target",
    "frontier-gain-clusters": "gain / distance + early switch, a target per 1 m piece of frontier "
    "(first shipped)",
    "frontier-gain-nodes": "gain / distance + early switch (also below 16 px), every lattice pose within "
    "1 m of a frontier pixel a target",
}
#: The tour rules measured by ``oi bench explorers`` (:mod:`oi.explorers.tour`): name -> (what it
#: is, its stop set, its tour weight).
TOURS: dict[str, tuple[str, str, float | None]] = {
    "frontier-tour": ("first stop of a nearest-neighbour + 2-opt tour over the frontier regions "
                      "(Kulich et al. 2011, FUEL 2021), early switch", "components", None),
    "frontier-tour-clusters": ("the same tour over every 1 m piece of frontier", "clusters", None),
    "frontier-tour-gain": ("gain / (distance + 0.25 x the tour's detour of visiting the target first), "
                           "early switch", "components", 0.25),
}
VARIANTS.update({name: what for name, (what, _, _) in TOURS.items()})
#: The ``frontier-gain-*`` rule that ``frontier-gain`` (and ``frontier``) is: the strongest
#: measured (``oi bench explorers``), :data:`oi.planning.targets.BEST_CLASSIC_RULE`.
BEST_CLASSIC: str = next(
    name for name in ("frontier-gain-clusters", "frontier-gain-nodes") if RULES[name] == BEST_CLASSIC_RULE
)


def make_explorer(name: str, env: gym.Env[Any, Any] | ExplorationEnv, *, seed: int = 0) -> Policy:
    """A fresh explorer ``name`` (a key of :data:`EXPLORERS` or :data:`VARIANTS`) acting in ``env``.

    Args:
        name: The policy.
        env: The exploration environment.
        seed: Seed of the random policy's draws (the others are deterministic).

    Raises:
        ConfigError: an unknown name (the message lists the names).
    """
    if name == "frontier-nearest":
        return FrontierExplorer(env)
    if name in ("frontier", "frontier-gain"):
        return UtilityExplorer(env, BEST_CLASSIC_RULE)
    if name in TOURS:
        _, stops, weight = TOURS[name]
        return TourExplorer(env, stops, weight=weight)
    if name in VARIANTS:
        return UtilityExplorer(env, RULES[name])
    if name == "teacher-methods":
        return MethodsExplorer(env, teacher_chooser())
    if name == "lookahead":
        return LookaheadExplorer(env)
    if name == "frontier-predicted-gain":
        from oi.explorers.predicted_gain import PredictedGainExplorer  # torch only when asked for

        return PredictedGainExplorer(env)
    if name == "random":
        return RandomExplorer(seed)
    raise ConfigError(f"unknown explorer {name!r}; expected one of {[*EXPLORERS, *VARIANTS]}")


class RandomExplorer:
    """A random collision-free move each step (a move at random when none is free)."""

    def __init__(self, seed: int = 0) -> None:
        self.rng = np.random.default_rng(seed)

    def __call__(self, observation: Any, info: dict[str, Any]) -> int:
        """A random move among those ``info["action_mask"]`` allows."""
        free = np.flatnonzero(info["action_mask"])
        return int(self.rng.choice(free)) if free.size else int(self.rng.integers(4))
