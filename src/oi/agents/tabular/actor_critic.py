"""Actor-Critic on primitive actions: the paper's flat baseline."""

from __future__ import annotations

import numpy as np

from oi.agents.config import ActorCriticConfig
from oi.agents.tabular import ac_kernels as AK
from oi.agents.tabular import divergence as D
from oi.agents.tabular import kernels as K
from oi.agents.tabular.base import TabularAgent
from oi.learn.tabular import boltzmann, sample_categorical


class ActorCriticAgent(TabularAgent):
    """Actor-Critic on primitive actions: Boltzmann policy, one-step TD critic."""

    config: ActorCriticConfig

    @classmethod
    def array_shapes(cls, config: ActorCriticConfig, n_states: int, n_actions: int,
                     n_options: int) -> dict[str, tuple[int, ...]]:
        """``theta``: ``(n_states, n_actions)``; ``V``: ``(n_states,)``."""
        return {"theta": (n_states, n_actions), "V": (n_states,)}

    def __init__(self, n_states: int, n_actions: int, config: ActorCriticConfig | None = None,
                 seed: int | None = None) -> None:
        super().__init__(n_states, n_actions, seed)
        self._check_config(config, ActorCriticConfig)
        n_states, n_actions = self.n_states, self.n_actions
        self._check_size(n_states * (n_actions + 1), f"{n_states} states x {n_actions} actions")
        self.config = config if config is not None else ActorCriticConfig()
        self.theta = np.zeros((n_states, n_actions))
        self.V = np.zeros(n_states)
        self.parameters = ac_parameters(self.config)
        self._packed = K.pack_parameters(self.parameters)
        self.all_actions = np.ones(n_actions, dtype=bool)
        self.aprobs = np.zeros(n_actions)
        self._acted_in = -1  # the state whose policy self.aprobs hold (act), -1: none

    def begin_episode(self, observation: int) -> None:
        """Nothing to prepare."""

    def act(self, observation: int) -> int:
        """A draw from the Boltzmann policy."""
        action = int(AK.ac_act(int(observation), self.rng.random(), self.theta, self.all_actions,
                               self.config.temperature, self.aprobs))
        self._acted_in = int(observation)
        if action < 0:  # no action has a probability: NaN preferences
            raise D.divergence_error("ac", self.config, self.arrays(), f"in state {observation}")
        return action

    def observe(self, observation: int, action: int, reward: float, next_observation: int,
                terminated: bool, truncated: bool) -> int:
        """One-step actor-critic update."""
        s = int(observation)
        acted, self._acted_in = self._acted_in == s, -1
        AK.ac_observe_packed(s, int(action), float(reward), int(next_observation),
                             bool(terminated), self.theta, self.V, self.all_actions, self._packed,
                             self.aprobs, acted)
        if not (terminated or truncated):
            return K.CONTINUE
        if not D.ac_finite(self.theta, self.V, int(observation)):
            raise D.divergence_error("ac", self.config, self.arrays(), "at the end of an episode")
        return K.EPISODE_END

    def greedy_action(self, observation: int, new_episode: bool) -> int:
        """``argmax_a θ(s, a)``."""
        return int(np.argmax(self.theta[int(observation)]))

    def sample_action(self, observation: int, rng: np.random.Generator) -> int:
        """A draw from the Boltzmann policy, without learning."""
        probs = np.zeros(self.n_actions)
        boltzmann(self.theta[int(observation)], self.all_actions, self.config.temperature, probs)
        return int(sample_categorical(probs, float(rng.random())))

    def arrays(self) -> dict[str, np.ndarray]:
        """``theta`` (policy preferences) and ``V``."""
        return {"theta": self.theta, "V": self.V}


def ac_parameters(config: ActorCriticConfig) -> AK.ACParameters:
    """The kernels' named parameters of an Actor-Critic config."""
    return AK.ACParameters(lr_policy=float(config.lr_policy), lr_critic=float(config.lr_critic),
                           gamma=float(config.gamma), temperature=float(config.temperature))
