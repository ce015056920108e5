"""Training and evaluation of a tabular agent on any Gymnasium environment, one step at a time.

Two ways to run an Option-Interruption agent's options, with the same learning:

* tabulated options: the environment is the plain one and the agent acts with primitive actions
  (``OptionInterruptionAgent(tables, ...)``);
* live options: the environment is wrapped in :class:`oi.options.OptionsWrapper` (detected from
  ``info["option_available"]``) and the agent says which option runs; stateful options (plans
  made when they start) and one-step options of any kind run this way.

The baselines (Option-Critic, Actor-Critic) act with primitive actions on the plain environment.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import gymnasium as gym
import numpy as np

from oi.agents.deployment import ChoiceMemory, state_key
from oi.agents.tabular import OptionInterruptionAgent, TabularAgent
from oi.errors import ConfigError
from oi.options.wrapper import OptionsWrapper
from oi.utils.numbers import MAX_SEED, check_integer

#: How :func:`evaluate` runs a trained agent.
Deployment = Literal["greedy", "sampled"]


@dataclass(frozen=True)
class EpisodeStats:
    """Per-episode statistics of a run.

    Attributes:
        lengths: Steps of each episode.
        returns: Undiscounted return of each episode.
        options: Options started in each episode (primitive agents: equal to ``lengths``).
        interrupted: Options ended by a (learned or greedy) termination, per episode.
        truncated: Whether each episode hit the environment's step cap.
    """

    lengths: np.ndarray
    returns: np.ndarray
    options: np.ndarray
    interrupted: np.ndarray
    truncated: np.ndarray | None = None

    @property
    def option_duration(self) -> np.ndarray:
        """Mean option duration of each episode (steps per option)."""
        return self.lengths / np.maximum(self.options, 1)


class _Recorder:
    def __init__(self, n: int) -> None:
        self.lengths = np.zeros(n, dtype=np.int64)
        self.returns = np.zeros(n)
        self.options = np.zeros(n, dtype=np.int64)
        self.interrupted = np.zeros(n, dtype=np.int64)
        self.truncated = np.zeros(n, dtype=bool)

    def stats(self) -> EpisodeStats:
        return EpisodeStats(self.lengths, self.returns, self.options, self.interrupted,
                            self.truncated)


def _is_live(info: dict[str, Any]) -> bool:
    return "option_available" in info


def check_fits(env: gym.Env, agent: TabularAgent, n_episodes: int,
               seed: int | None) -> tuple[int, int | None]:
    """Refuse, before the first reset, an agent whose tables do not fit ``env``: another number
    of states or actions (an agent trained on one environment, run on another), or of options
    behind an :class:`oi.options.OptionsWrapper`; returns ``n_episodes`` and ``seed`` as Python
    integers (Gymnasium takes no NumPy seed).

    Raises:
        ConfigError: naming both sizes.
    """
    if not isinstance(agent, TabularAgent):
        raise ConfigError(f"expected a tabular agent (oi.agents.tabular), got {type(agent).__name__}")
    n_episodes = check_integer("n_episodes", n_episodes, 0)
    if seed is not None:
        seed = check_integer("seed", seed, 0, MAX_SEED)
    observations = env.observation_space
    if not isinstance(observations, gym.spaces.Discrete):
        raise ConfigError(f"a tabular agent needs a Discrete observation space, got {observations}")
    if int(observations.n) != agent.n_states or int(observations.start) != 0:
        raise ConfigError(f"the agent's tables cover {agent.n_states} states; the environment has "
                          f"{observations} (an agent trained on another environment?)")
    base = env
    while isinstance(base, gym.Wrapper) and not isinstance(base, OptionsWrapper):
        base = base.env
    if isinstance(base, OptionsWrapper):
        if isinstance(agent, OptionInterruptionAgent) and len(base.options) != agent.n_options:
            raise ConfigError(f"the agent chooses among {agent.n_options} options; the "
                              f"environment's OptionsWrapper has {len(base.options)}")
        actions = base.env.action_space
    else:
        actions = env.action_space
    if isinstance(actions, gym.spaces.Discrete) and int(actions.n) != agent.n_actions:
        raise ConfigError(f"the agent acts with {agent.n_actions} actions; the environment has "
                          f"{actions}")
    return n_episodes, seed


def train(env: gym.Env, agent: TabularAgent, n_episodes: int, seed: int | None = None
          ) -> EpisodeStats:
    """Train ``agent`` for ``n_episodes`` on ``env`` (seeded once, on the first reset).

    Truncation (a ``TimeLimit`` on ``env``) is passed to the agent, which bootstraps from it.

    Raises:
        ConfigError: the agent does not fit the environment (:func:`check_fits`).
        DivergenceError: the learned values became non-finite (a step size too large).
    """
    n_episodes, seed = check_fits(env, agent, n_episodes, seed)
    record = _Recorder(n_episodes)
    uses_options = agent.chooses_options
    for episode in range(n_episodes):
        obs, info = env.reset(seed=seed if episode == 0 else None)
        live = _is_live(info)
        if live and not isinstance(agent, OptionInterruptionAgent):
            raise ConfigError(f"{type(agent).__name__} acts with primitive actions; train it on "
                              "the environment without the OptionsWrapper")
        started, cut = agent.options_started, agent.options_interrupted
        if live:
            agent.begin_episode(int(obs), info["option_available"])  # type: ignore[call-arg]
        else:
            agent.begin_episode(int(obs))
        steps, total = 0, 0.0
        while True:
            if live:
                assert isinstance(agent, OptionInterruptionAgent)
                next_obs, reward, terminated, truncated, info = env.step(
                    (agent.option, agent.option_start))
                agent.observe(int(obs), int(info["primitive_action"]), float(reward), int(next_obs),
                              terminated, truncated, finished=bool(info["option_finished"]),
                              available=info["option_available"])
            else:
                action = agent.act(int(obs))
                next_obs, reward, terminated, truncated, _ = env.step(action)
                agent.observe(int(obs), action, float(reward), int(next_obs), terminated, truncated)
            steps += 1
            total += float(reward)
            obs = next_obs
            if terminated or truncated:
                break
        record.lengths[episode], record.returns[episode] = steps, total
        record.truncated[episode] = bool(truncated) and not terminated
        record.options[episode] = agent.options_started - started if uses_options else steps
        record.interrupted[episode] = agent.options_interrupted - cut
    return record.stats()


def evaluate(env: gym.Env, agent: TabularAgent, n_episodes: int, seed: int | None = None,
             policy: Deployment = "greedy") -> EpisodeStats:
    """Run a trained agent without learning.

    Args:
        env: The environment (wrapped in :class:`oi.options.OptionsWrapper` for live options).
        agent: The agent; its tables are not changed.
        n_episodes: Episodes.
        seed: Seeds the first reset and the agent's deployment draws.
        policy: ``"greedy"``: the most preferred option, terminations as
            ``config.greedy_termination`` says (primitive agents: the most probable action);
            ``"sampled"``: the agent's own stochastic behaviour (options drawn from ``π_Ω``,
            terminations drawn from ``β_ω``; primitive agents: actions drawn from their policy).
    """
    if policy not in ("greedy", "sampled"):
        raise ConfigError(f"policy must be 'greedy' or 'sampled', got {policy!r}")
    n_episodes, seed = check_fits(env, agent, n_episodes, seed)
    rng = np.random.default_rng(seed)
    record = _Recorder(n_episodes)
    memory = ChoiceMemory(agent.n_options) if isinstance(agent, OptionInterruptionAgent) else None
    for episode in range(n_episodes):
        obs, info = env.reset(seed=seed if episode == 0 else None)
        live = _is_live(info)
        if memory is not None:
            memory.reset()
        steps, total, options, cut = 0, 0.0, 0, 0
        running, finished, duration = -1, False, 0
        while True:
            s = int(obs)
            if isinstance(agent, OptionInterruptionAgent):
                available = info["option_available"] if live else None
                if policy == "greedy":
                    assert memory is not None
                    omega = agent.greedy_option(s, running, finished=finished, rng=rng,
                                                available=available,
                                                tried=memory.tried(state_key(s)))
                else:
                    omega = running
                    interrupt = (running >= 0 and not finished
                                 and rng.random() < agent.termination_prob(s, running))
                    if running < 0 or finished or interrupt:
                        omega = agent.sample_option(s, rng, available)
                start = running < 0 or finished or omega != running
                if start:
                    if memory is not None:
                        memory.record(state_key(s), omega)
                    options += 1
                    cut += int(running >= 0 and not finished)
                if live:
                    obs, reward, terminated, truncated, info = env.step((omega, start))
                    finished = bool(info["option_finished"])
                else:
                    assert agent.tables is not None
                    obs, reward, terminated, truncated, info = env.step(
                        int(agent.tables.action[omega, s]))
                    duration = 1 if start else duration + 1
                    bound = int(agent.tables.max_steps[omega])  # type: ignore[index]
                    finished = bool(agent.tables.finished[omega, int(obs)]) or (
                        0 < bound <= duration)
                running = omega
            else:
                action = agent.greedy_action(s, steps == 0) if policy == "greedy" else \
                    agent.sample_action(s, rng)
                obs, reward, terminated, truncated, info = env.step(action)
                options += 1
            steps += 1
            total += float(reward)
            if terminated or truncated:
                break
        record.lengths[episode], record.returns[episode] = steps, total
        record.options[episode], record.interrupted[episode] = options, cut
        record.truncated[episode] = bool(truncated) and not terminated
    return record.stats()


__all__ = ["Deployment", "EpisodeStats", "check_fits", "evaluate", "train"]
