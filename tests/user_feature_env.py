"""A user's environment where only the options' own descriptions tell which option is good
(docs/options.md's example; not a test module).

Four arms; each episode one of them, drawn at random, pays 1 when pulled, the others 0; an
episode is four pulls. The picture the network sees is blank: nothing in it says which arm pays.
The options are "pull arm k once", and each says whether it is the marked arm (its features):
heads that score options by what they describe can learn "pull the marked one" (4 per episode),
heads with a fixed output per option index cannot do better than chance (1 per episode).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from oi.options import Option, OptionSet

ARMS, PULLS, SIDE = 4, 4, 36


class MarkedArms(gym.Env):
    """Pull the marked arm; which arm is marked is drawn at each reset."""

    metadata = {"render_modes": []}  # noqa: RUF012

    def __init__(self) -> None:
        self.observation_space = gym.spaces.Box(0, 255, (1, SIDE, SIDE), np.uint8)
        self.action_space = gym.spaces.Discrete(ARMS)
        self.arms = ARMS
        self.marked = 0
        self.pulls = 0

    def option_state(self) -> dict[str, Any]:
        """What the options read: which arm is marked (a real method would measure it)."""
        return {"marked": self.marked}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):  # type: ignore[override]
        super().reset(seed=seed)
        self.marked = int(self.np_random.integers(ARMS))
        self.pulls = 0
        return np.zeros(self.observation_space.shape, np.uint8), {}

    def step(self, action: int):  # type: ignore[override]
        self.pulls += 1
        reward = 1.0 if int(action) == self.marked else 0.0
        return np.zeros(self.observation_space.shape, np.uint8), reward, self.pulls >= PULLS, False, {}


def register() -> str:
    """Register the environment with Gymnasium (as a user's package would); returns its id."""
    env_id = "user/MarkedArms-v0"
    if env_id not in gym.registry:
        gym.register(env_id, entry_point="user_feature_env:MarkedArms", max_episode_steps=PULLS)
    return env_id


def arm_options(env: gym.Env) -> OptionSet:
    """Pull arm k once; each arm says whether it is the marked one (and a constant 1)."""

    def arm(k: int) -> Option:
        return Option.one_step(f"arm_{k}", initiation=lambda s: True, action=k,
                               features=lambda s: [float(s["marked"] == k), 1.0])

    return OptionSet([arm(k) for k in range(env.unwrapped.arms)], feature_names=("marked", "bias"))
