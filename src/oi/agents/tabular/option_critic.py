"""Option-Critic (Bacon, Harb and Precup 2017), tabular: options learned from scratch."""

from __future__ import annotations

import numpy as np

from oi.agents.config import OptionCriticConfig
from oi.agents.deployment import deployed_termination
from oi.agents.tabular import divergence as D
from oi.agents.tabular import kernels as K
from oi.agents.tabular import oc_kernels as OK
from oi.agents.tabular.base import TabularAgent
from oi.learn.tabular import sigmoid


class OptionCriticAgent(TabularAgent):
    """Option-Critic (Bacon, Harb and Precup 2017): options learned from scratch.

    Every draw (options, actions, terminations) happens in the compiled kernels
    (:mod:`oi.agents.tabular.oc_kernels`), from the agent's generator through the kernels' buffer
    of draws, as in the compiled loop.
    """

    config: OptionCriticConfig
    chooses_options = True

    @classmethod
    def array_shapes(cls, config: OptionCriticConfig, n_states: int, n_actions: int,
                     n_options: int) -> dict[str, tuple[int, ...]]:
        """``Q_omega``, ``vartheta``: ``(S, k)``; ``Q_U``, ``theta_intra``: ``(S, k, A)``, with
        ``k = config.n_options`` (it learns its own options)."""
        n, k, a = n_states, config.n_options, n_actions
        return {"Q_omega": (n, k), "Q_U": (n, k, a), "theta_intra": (n, k, a), "vartheta": (n, k)}

    def __init__(self, n_states: int, n_actions: int, config: OptionCriticConfig | None = None,
                 seed: int | None = None) -> None:
        super().__init__(n_states, n_actions, seed)
        self._check_config(config, OptionCriticConfig)
        n_states, n_actions = self.n_states, self.n_actions
        self.config = config if config is not None else OptionCriticConfig()
        k = self.config.n_options
        self._check_size(n_states * k * (2 * n_actions + 2),
                         f"{n_states} states x {k} options x {n_actions} actions")
        self.Q_omega = np.zeros((n_states, k))
        self.Q_U = np.zeros((n_states, k, n_actions))
        self.theta_intra = np.zeros((n_states, k, n_actions))
        self.vartheta = np.zeros((n_states, k))
        self.parameters = oc_parameters(self.config)
        self._packed = K.pack_parameters(self.parameters)
        self.learned = OK.OCArrays(self.Q_omega, self.Q_U, self.theta_intra, self.vartheta)
        self.work = OK.new_oc_work(k, n_actions)
        self.run = self.work.run
        self._plain = (tuple(self.learned), tuple(self.work))  # what the *_packed kernels take
        self._acted_in = -1  # the state act() drew from π_ω in (work.aprobs hold it), -1: none

    def _top_up_draws(self) -> None:
        if OK.DRAW_BUFFER - self.run[OK.RUN_DRAW] < OK.MAX_DRAWS_PER_CALL:
            OK.refill_draws(self.rng, self.work)

    def begin_episode(self, observation: int) -> None:
        """Choose the first option from the Boltzmann policy over ``Q_Ω``."""
        self._top_up_draws()
        OK.oc_begin_packed(int(observation), *self._plain, self._packed)
        self.options_started += 1

    def act(self, observation: int) -> int:
        """A draw from the running option's intra-option policy (drawn ahead of time where
        ``intra_update_at="next"``)."""
        self._top_up_draws()
        w = self.work
        drawn_ahead = self.config.intra_update_at == "next"
        action = int(OK.oc_action(int(observation), self.theta_intra, w.run, w.draws,
                                  w.all_actions, w.aprobs, self.config.intra_temperature,
                                  drawn_ahead))
        self._acted_in = -1 if drawn_ahead else int(observation)
        if action < 0:  # no action has a probability: NaN preferences
            raise D.divergence_error("oc", self.config, self.arrays(), f"in state {observation}")
        return action

    def observe(self, observation: int, action: int, reward: float, next_observation: int,
                terminated: bool, truncated: bool) -> int:
        """Learn critic, intra-option policy and termination; re-choose if the option ended."""
        self._top_up_draws()
        acted, self._acted_in = self._acted_in == int(observation), -1
        end = OK.oc_observe_packed(int(observation), int(action), float(reward),
                                   int(next_observation), bool(terminated), bool(truncated),
                                   *self._plain, self._packed, acted)
        self._count(end)
        if end == K.INTERRUPTED:
            self.options_started += 1
        elif end == K.EPISODE_END and not D.oc_finite(self.Q_omega, self.Q_U, self.theta_intra,
                                                     self.vartheta, int(observation)):
            raise D.divergence_error("oc", self.config, self.arrays(), "at the end of an episode")
        return int(end)

    def greedy_action(self, observation: int, new_episode: bool) -> int:
        """Greedy option over ``Q_Ω`` (re-chosen where ``β_ω(s) > 1/2``: the ``threshold`` rule of
        :func:`oi.agents.deployment.deployed_termination`), greedy action within."""
        s = int(observation)
        omega = int(self.run[K.RUN_OMEGA])
        if new_episode or deployed_termination("threshold", sigmoid(self.vartheta[s, omega])):
            omega = int(np.argmax(self.Q_omega[s]))
            self.run[K.RUN_OMEGA] = omega
        return int(np.argmax(self.theta_intra[s, omega]))

    def arrays(self) -> dict[str, np.ndarray]:
        """``Q_omega``, ``Q_U``, ``theta_intra``, ``vartheta``."""
        return {"Q_omega": self.Q_omega, "Q_U": self.Q_U, "theta_intra": self.theta_intra,
                "vartheta": self.vartheta}


def oc_parameters(config: OptionCriticConfig) -> OK.OCParameters:
    """The kernels' named parameters of an Option-Critic config (each setting True where it takes
    Bacon et al.'s code's value, :mod:`oi.agents.tabular.oc_kernels`)."""
    return OK.OCParameters(
        lr_critic=float(config.lr_critic), lr_intra=float(config.lr_intra),
        lr_termination=float(config.lr_termination), gamma=float(config.gamma),
        temperature=float(config.temperature), intra_temperature=float(config.intra_temperature),
        deliberation_cost=float(config.deliberation_cost),
        max_value=config.state_value == "max",
        sample_first=config.termination_order == "sample_then_update",
        intra_next=config.intra_update_at == "next",
        td_on_arrival=config.td_reference == "on_arrival",
        targets_after=config.target_values == "after_update")
