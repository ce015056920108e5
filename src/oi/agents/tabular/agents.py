"""Option-Interruption (Li et al. 2018) over user-written options, and its No-Interruption ablation.

The per-step logic is the compiled code of :mod:`oi.agents.tabular.kernels`, so the plain
Gymnasium path and the compiled loops of :mod:`oi.runners.compiled` run the very same updates.

The agent runs its options in one of two ways, with the same learning:

* **tabulated** (``OptionInterruptionAgent(tables, ...)``): the options were evaluated once on
  every state (:meth:`oi.options.OptionSet.tabulate`); the agent reads availability, actions and
  natural ends from the tables and acts with primitive actions on the plain environment.
* **live** (:meth:`OptionInterruptionAgent.live`): the options run inside the environment
  (:class:`oi.options.OptionsWrapper`), which reports availability and natural ends in ``info``;
  the agent says which option runs (:attr:`option`, :attr:`option_start`). Stateful and one-step
  options of any kind work here.

Greedy deployment (:meth:`OptionInterruptionAgent.greedy_option`) follows
``config.greedy_termination`` (see :class:`oi.agents.config.InterruptionSettings`).
"""

from __future__ import annotations

import numpy as np

from oi.agents.config import OptionInterruptionConfig
from oi.agents.deployment import deployed_termination, untried
from oi.agents.tabular import divergence as D
from oi.agents.tabular import kernels as K
from oi.agents.tabular.base import TabularAgent
from oi.errors import ConfigError
from oi.learn.tabular import boltzmann, sample_categorical, sigmoid
from oi.options.option import OptionSet, OptionTables
from oi.utils.numbers import check_integer

#: Longest option the n-step (Algorithm 1) buffer may be asked to hold.
MAX_OPTION_DURATION = 10**7


class OptionInterruptionAgent(TabularAgent):
    """Option-Interruption (Li et al. 2018) over user-written options; No-Interruption when
    ``config.interruption`` is False.

    Args:
        tables: The options tabulated over the state space (:meth:`oi.options.OptionSet.tabulate`).
        n_actions: Size of the primitive action space.
        config: Hyperparameters.
        seed: Seed of the agent's own draws (option choices and terminations).
        max_duration: Longest option the n-step (Algorithm 1) buffer holds.
    """

    config: OptionInterruptionConfig
    needs_option_tables = True
    chooses_options = True

    def __init__(self, tables: OptionTables | None, n_actions: int,
                 config: OptionInterruptionConfig | None = None, seed: int | None = None,
                 max_duration: int = 100_000, *, n_states: int | None = None,
                 option_names: tuple[str, ...] | None = None) -> None:
        if tables is None and (n_states is None or option_names is None):
            raise ConfigError("an agent without option tables needs n_states and option_names "
                              "(use OptionInterruptionAgent.live)")
        if tables is not None and not isinstance(tables, OptionTables):
            raise ConfigError(f"tables must be oi.options.OptionTables (OptionSet.tabulate()), got "
                              f"{type(tables).__name__}")
        if config is not None and not isinstance(config, OptionInterruptionConfig):
            raise ConfigError(f"config must be an OptionInterruptionConfig, got {config!r}")
        names = tables.names if tables is not None else tuple(option_names or ())
        states = tables.n_states if tables is not None else n_states
        super().__init__(states, n_actions, seed)  # type: ignore[arg-type]
        max_duration = check_integer("max_duration", max_duration, 1, MAX_OPTION_DURATION)
        self.config = config if config is not None else OptionInterruptionConfig()
        self.tables = tables
        self.option_names = names
        s, k = self.n_states, len(names)
        self._check_size(s * (3 * k + 1), f"{s} states x {k} options")
        self._state = K.new_state(s, k, max_duration)  # what the *_packed kernels take
        self.learned, self.work = K.state_views(*self._state)
        self.parameters = oi_parameters(self.config)
        self._packed = K.pack_parameters(self.parameters)
        self.option_start = True
        self.episodes_done = 0
        self._weight = self.config.interrupt_weight(0)

    @classmethod
    def live(cls, n_states: int, options: OptionSet, n_actions: int,
             config: OptionInterruptionConfig | None = None, seed: int | None = None,
             max_duration: int = 100_000) -> OptionInterruptionAgent:
        """An agent whose options run inside the environment (:class:`oi.options.OptionsWrapper`).

        Args:
            n_states: Size of the ``Discrete`` observation space.
            options: The options (only their names and number are read here).
            n_actions: Size of the primitive action space.
            config: Hyperparameters.
            seed: Seed of the agent's draws.
            max_duration: Longest option the n-step buffer holds.
        """
        return cls(None, n_actions, config, seed, max_duration, n_states=n_states,
                   option_names=tuple(options.names))

    @classmethod
    def build(cls, config: OptionInterruptionConfig, n_states: int, n_actions: int,
              tables: OptionTables | None, seed: int | None) -> OptionInterruptionAgent:
        """The agent of ``config`` over the options ``tables`` (over ``n_states`` states)."""
        if tables is None:
            raise ConfigError("Option-Interruption needs options: pass tables=OptionSet.tabulate()")
        if tables.n_states != n_states:
            raise ConfigError(
                f"option tables cover {tables.n_states} states, the environment has {n_states}"
            )
        return cls(tables, n_actions, config, seed)

    @classmethod
    def array_shapes(cls, config: OptionInterruptionConfig, n_states: int, n_actions: int,
                     n_options: int) -> dict[str, tuple[int, ...]]:
        """``theta``, ``vartheta``, ``Q``: ``(n_states, n_options)``; ``V``: ``(n_states,)``."""
        n, k = n_states, n_options
        return {"theta": (n, k), "vartheta": (n, k), "V": (n,), "Q": (n, k)}

    # ------------------------------------------------------------------ learned tables
    @property
    def theta(self) -> np.ndarray:
        """``θ[s, ω]``: meta-policy preferences."""
        return self.learned.theta

    @property
    def vartheta(self) -> np.ndarray:
        """``ϑ[s, ω]``: termination logits, ``β_ω(s) = σ(ϑ[s, ω])``."""
        return self.learned.vartheta

    @property
    def V(self) -> np.ndarray:  # noqa: N802 - the paper's notation
        """``V_Ω[s]``: the critic."""
        return self.learned.V

    @property
    def Q(self) -> np.ndarray:  # noqa: N802 - the paper's notation
        """``Q_Ω[s, ω]``: option values by intra-option TD."""
        return self.learned.Q

    @property
    def n_options(self) -> int:
        """Number of options."""
        return len(self.option_names)

    @property
    def option(self) -> int:
        """Index of the running option."""
        return self.work.run.item(K.RUN_OMEGA)  # type: ignore[no-any-return]

    # ------------------------------------------------------------------ learning
    def begin_episode(self, observation: int, available: np.ndarray | None = None) -> None:
        """Choose the first option of the episode from ``π_Ω``.

        Args:
            observation: The first state.
            available: ``bool[n_options]`` (live mode: ``info["option_available"]``); read from
                the tables where None.
        """
        self._choose(int(observation), self._mask(int(observation), available))

    def _mask(self, s: int, available: np.ndarray | None) -> np.ndarray:
        if available is not None:
            return np.ascontiguousarray(available, dtype=np.bool_)
        if self.tables is None:
            raise ConfigError("a live agent needs info['option_available'] from the OptionsWrapper")
        return self.tables.available[:, s]

    def _finished(self, s_next: int, finished: bool | None) -> bool:
        if finished is not None:
            return bool(finished)
        if self.tables is None:
            raise ConfigError("a live agent needs info['option_finished'] from the OptionsWrapper")
        run, tables = self.work.run, self.tables  # .item(): Python numbers, without NumPy scalars
        omega = run.item(K.RUN_OMEGA)
        bound = tables.max_steps.item(omega)  # type: ignore[union-attr]
        return bool(tables.finished.item(omega, s_next)) or (
            bound > 0 and run.item(K.RUN_TAU) + 1 >= bound)

    def _choose(self, s: int, available: np.ndarray) -> None:
        omega = K.option_choose_packed(s, self.rng.random(), available, *self._state,
                                       self.config.temperature)
        if omega < 0:  # no option has a probability: NaN preferences
            raise D.divergence_error(self.method, self.config, self.arrays(),
                                     f"in state {s} of episode {self.episodes_done}")
        self.option_start = True
        self.options_started += 1

    def act(self, observation: int) -> int:
        """``π_ω(s)`` of the running option (tabulated options)."""
        if self.tables is None:
            raise ConfigError("a live agent does not act with primitive actions: step the "
                              "OptionsWrapper with (agent.option, agent.option_start)")
        return self.tables.action.item(self.work.run.item(K.RUN_OMEGA), int(observation))  # type: ignore[no-any-return]

    def observe(self, observation: int, action: int, reward: float, next_observation: int,
                terminated: bool, truncated: bool, *, finished: bool | None = None,
                available: np.ndarray | None = None) -> int:
        """Learn (Eq. 6, Eq. 7 or Algorithm 1) and start a new option if this one ended.

        Args:
            observation, action, reward, next_observation, terminated, truncated: The step.
            finished: Live mode: ``info["option_finished"]``.
            available: Live mode: ``info["option_available"]`` at the next state.
        """
        s_next = int(next_observation)
        end = K.oi_observe_packed(
            int(observation), float(reward), s_next, bool(terminated), bool(truncated),
            self._finished(s_next, finished), self.rng.random(), self._weight, *self._state,
            self._packed,
        )
        self._count(end)
        self.option_start = False
        if end in (K.NATURAL, K.INTERRUPTED):
            self._choose(s_next, self._mask(s_next, available))
        elif end == K.EPISODE_END:
            if not D.oi_finite(self.learned, int(observation), int(self.work.run[K.RUN_START])):
                raise D.divergence_error(self.method, self.config, self.arrays(),
                                         f"in episode {self.episodes_done}")
            self.episodes_done += 1
            self._weight = self.config.interrupt_weight(self.episodes_done)
        return int(end)

    # ------------------------------------------------------------------ deployment
    def termination_prob(self, observation: int, option: int) -> float:
        """``β_ω(s)``: the learned probability of interrupting ``option`` in ``observation``."""
        if not self.config.interruption:
            return 0.0
        return float(sigmoid(self.vartheta[int(observation), option]))

    def preferred_option(self, observation: int, available: np.ndarray | None = None) -> int:
        """``argmax_ω θ(s, ω)`` over the available options."""
        s = int(observation)
        prefs = np.where(self._mask(s, available), self.theta[s], -np.inf)
        return int(np.argmax(prefs))

    def sample_option(self, observation: int, rng: np.random.Generator,
                      available: np.ndarray | None = None) -> int:
        """A draw from ``π_Ω(·|s)`` without learning (the agent's sampled behaviour)."""
        s = int(observation)
        probs = np.zeros(self.n_options)
        boltzmann(self.theta[s], self._mask(s, available), self.config.temperature, probs)
        return int(sample_categorical(probs, float(rng.random())))

    def greedy_option(self, observation: int, running: int, *, finished: bool,
                      rng: np.random.Generator, available: np.ndarray | None = None,
                      tried: np.ndarray | None = None) -> int:
        """The option a deployed agent runs in ``observation`` (``config.greedy_termination``).

        Args:
            observation: The current state.
            running: The option that ran into it (``-1`` at the start of an episode).
            finished: Whether ``running`` reached its natural end here.
            rng: Draws of ``greedy_termination="sampled"``.
            available: Live mode: the available options; tabulated: read from the tables.
            tried: ``loop_free``: the options already started here in this episode
                (:class:`oi.agents.deployment.ChoiceMemory`).

        Returns:
            ``running`` if it goes on, else the option that starts here.
        """
        s = int(observation)
        mask = self._mask(s, available)
        mode = self.config.greedy_termination
        if mode == "loop_free" and tried is not None:
            mask = untried(mask, tried)
        best = self.preferred_option(s, mask)
        if running < 0 or finished:
            return best
        if not self.config.interruption or mode == "never":
            return running
        beta = self.termination_prob(s, running)
        if mode == "value":  # Sutton, Precup and Singh, Sec. 5: the option of highest Q_Ω
            values = np.where(mask, self.Q[s], -np.inf)
            better = int(np.argmax(values))
            return better if deployed_termination(
                mode, beta, value_better=values[better] > self.Q[s, running]) else running
        draw = rng.random() if mode == "sampled" else None
        return best if deployed_termination(mode, beta, best, running, draw) else running

    def greedy_action(self, observation: int, new_episode: bool) -> int:
        """Greedy execution with tabulated options: the primitive action of :meth:`greedy_option`."""
        if self.tables is None:
            raise ConfigError("a live agent acts through the OptionsWrapper: use greedy_option")
        s = int(observation)
        running = -1 if new_episode else self.option
        finished = running >= 0 and self._finished(s, None)
        omega = self.greedy_option(s, running, finished=finished, rng=self.rng)
        if running < 0 or finished or omega != running:  # a new option starts here
            self.work.run[K.RUN_OMEGA] = omega
            self.work.run[K.RUN_TAU] = 0
        else:  # steps the option had taken before arriving here (what _finished counts)
            self.work.run[K.RUN_TAU] += 1
        return int(self.tables.action[omega, s])

    def arrays(self) -> dict[str, np.ndarray]:
        """``theta`` (meta-policy), ``vartheta`` (termination logits), ``V``, ``Q``."""
        return {"theta": self.theta, "vartheta": self.vartheta, "V": self.V, "Q": self.Q}

    def _tables(self) -> dict[str, np.ndarray]:
        if self.tables is None:
            return {"names": np.array(self.option_names)}
        return self.tables.to_arrays()


def oi_parameters(config: OptionInterruptionConfig) -> K.OIParameters:
    """The kernels' named parameters of an Option-Interruption config."""
    return K.OIParameters(
        lr_meta=float(config.lr_meta), lr_termination=float(config.lr_termination),
        lr_critic=float(config.lr_critic), lr_option_value=float(config.lr_option_value),
        gamma=float(config.gamma), temperature=float(config.temperature),
        deliberation_cost=float(config.deliberation_cost), scale_decay=float(config.scale_decay),
        interruption=bool(config.interruption), nstep=config.meta_update == "nstep",
        option_critic_rule=config.termination_rule == "option_critic",
        credit_sampled_state=config.termination_credit == "sampled_state",
        advantage_scale={"none": K.SCALE_NONE, "rms": K.SCALE_RMS,
                         "reward": K.SCALE_REWARD}[config.advantage_scale],
        learn_option_values=config.learns_option_values)
