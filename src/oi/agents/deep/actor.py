"""Acting: turn the network's heads at the current states into the next moves.

:class:`Actor` is batched over B environments (B = 1 for an A3C worker) and acts from a forward
pass without gradient; the learner re-evaluates the stored segment in one batched pass
(:func:`evaluate_choices`), which on CPUs is more than twice as fast as keeping a graph per step.

For the AC baseline the actor samples a primitive move from π. For Option-Interruption it runs
the options call-and-return (:mod:`oi.agents.deep.call_and_return`): in each state it first draws the running
option's termination ``β_ω(s)``, and where the option ended (naturally or interrupted) samples a
new one from the masked meta-policy ``π_Ω(·|s)``. Every random draw comes from one
``torch.Generator``, and the same number of draws is made each step, so a seed fixes the whole
trajectory.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch

from oi.agents.deep.config import DeepActorCriticConfig, DeepOptionInterruptionConfig
from oi.agents.deep.network import HeadsOutput
from oi.agents.deployment import ChoiceMemory, deployed_termination, state_key, untried
from oi.errors import DivergenceError
from oi.learn.torch_losses import masked_logits
from oi.options.wrapper import NO_OPTION


class Choice(NamedTuple):
    """What the actor chose at ``s_t``, ``[B]`` arrays.

    Attributes:
        choice: ω_t, the option acting at ``s_t`` (AC: the action ``a_t``).
        option_start: ω_t was chosen at ``s_t`` (AC: always true).
        value: ``V(s_t)`` from the acting pass (no gradient), for bootstrapping.
        available: ``bool[B, n]``: the options available at ``s_t`` (AC: None).
    """

    choice: np.ndarray
    option_start: np.ndarray
    value: np.ndarray
    available: np.ndarray | None = None


class Evaluated(NamedTuple):
    """The learner's re-evaluation of stored choices, with gradient; each of the given shape.

    Attributes:
        log_prob: ``ln π_Ω(ω_t|s_t)`` (AC: ``ln π(a_t|s_t)``).
        entropy: Entropy of the (masked) distribution at ``s_t``.
        value: ``V(s_t)``.
        termination_prob: ``β_{ω_t}(s_t)`` of the option acting from ``s_t`` (AC: None).
    """

    log_prob: torch.Tensor
    entropy: torch.Tensor
    value: torch.Tensor
    termination_prob: torch.Tensor | None


def choice_distribution(out: HeadsOutput, available: torch.Tensor | None) -> torch.Tensor:
    """Log-probabilities of the choices: π_Ω masked by the available options, or AC's plain π."""
    logits = masked_logits(out.logits, available) if available is not None else out.logits
    return torch.log_softmax(logits, dim=-1)


def evaluate_choices(out: HeadsOutput, available: torch.Tensor | None, choice: torch.Tensor) -> Evaluated:
    """Log-probability, entropy, value and termination of the stored choices.

    Args:
        out: Heads at the states ``[N, ...]`` (with gradient).
        available: ``bool[N, n]`` options available at those states (Option-Interruption), or
            None (AC's primitive actions).
        choice: ``int64[N]``: ω_t (AC: ``a_t``).
    """
    options = available is not None
    log_p = choice_distribution(out, available)
    rows = torch.arange(choice.shape[0], device=choice.device)
    entropy = -(log_p.exp() * log_p).sum(dim=-1)
    termination = None
    if options and out.termination_prob is not None:
        termination = out.termination_prob[rows, choice]
    return Evaluated(log_p[rows, choice], entropy, out.value, termination)


class Actor:
    """Chooses for B environments from the network's heads.

    Args:
        config: The agent's config; ``uses_options`` says whether it chooses options (with
            the settings of :class:`DeepOptionInterruptionConfig`) or primitive actions.
        n_envs: B.
        generator: Source of every random draw.
        greedy: Deploy: take the most probable option (or action), terminations as
            ``config.greedy_termination`` says, instead of sampling.
        episodes_done: Episodes each environment has finished (the interruption schedule's
            clock; when resuming).
    """

    def __init__(
        self,
        config: DeepActorCriticConfig,
        n_envs: int,
        generator: torch.Generator,
        *,
        greedy: bool = False,
        episodes_done: list[int] | None = None,
    ) -> None:
        self.config = config
        self.is_options = config.uses_options
        self.generator = generator
        self.greedy = greedy
        self.option = np.full(n_envs, NO_OPTION, dtype=np.int64)
        self.interruptions = np.zeros(n_envs, dtype=np.int64)
        self.episodes_done = np.array(episodes_done if episodes_done is not None else [0] * n_envs,
                                      dtype=np.int64)
        self.memories: list[ChoiceMemory] = []
        # The interruption schedule's weight per environment, recomputed when an episode ends
        # (it changes only then), not at every step.
        self._weight = self._schedule_weights()

    def _schedule_weights(self) -> np.ndarray:
        if not isinstance(self.config, DeepOptionInterruptionConfig):
            return np.ones(len(self.episodes_done))
        return np.array([self.config.interrupt_weight(int(e)) for e in self.episodes_done])

    def episode_reset(self, env_index: int) -> None:
        """Forget the running option of ``env_index`` (its episode ended)."""
        self.option[env_index] = NO_OPTION
        self.episodes_done[env_index] += 1
        if isinstance(self.config, DeepOptionInterruptionConfig):
            self._weight[env_index] = self.config.interrupt_weight(int(self.episodes_done[env_index]))
        if self.memories:
            self.memories[env_index].reset()

    def _loop_free(self) -> bool:
        return (self.greedy and isinstance(self.config, DeepOptionInterruptionConfig)
                and self.config.greedy_termination == "loop_free")

    def act(self, out: HeadsOutput, available: np.ndarray | None = None,
            finished: np.ndarray | None = None, observation: np.ndarray | None = None) -> Choice:
        """What each environment does in its current state.

        Args:
            out: The network's heads at the current states ``s_t`` (``[B, ...]``).
            available: ``bool[B, n]``: the options available at ``s_t`` (Option-Interruption).
            finished: ``bool[B]``: the running option reached its natural end at ``s_t``.
            observation: ``[B, ...]`` the observations at ``s_t`` (read by the ``loop_free``
                deployment mode only, which remembers the choices made at each).

        Returns:
            The :class:`Choice`: for AC the actions, for Option-Interruption the option of each
            environment and whether it starts now (for :meth:`oi.options.OptionBatch.step`).
        """
        B = out.logits.shape[0]
        logits = _cpu_float(out.logits)
        value = _cpu_float(out.value).numpy()
        if not self.is_options:
            actions = self._choose(logits)
            return Choice(actions, np.ones(B, dtype=bool), value)
        assert isinstance(self.config, DeepOptionInterruptionConfig)
        assert out.termination_prob is not None and available is not None and finished is not None
        given = np.asarray(available, dtype=bool)
        allowed = given
        keys: list[bytes] = []
        if self._loop_free() and observation is not None:
            if not self.memories:
                self.memories = [ChoiceMemory(allowed.shape[1]) for _ in range(B)]
            keys = [state_key(observation[i]) for i in range(B)]
            allowed = np.stack([untried(allowed[i], self.memories[i].tried(keys[i])) for i in range(B)])
        beta = _cpu_float(out.termination_prob).numpy()
        running = self.option >= 0
        rows = np.arange(B)
        beta_running = beta[rows, np.maximum(self.option, 0)]
        draw = torch.rand(B, generator=self.generator).numpy()
        if self.greedy and self.config.greedy_termination != "sampled":
            # nothing reads the draw of the choice here: the most preferred option, in NumPy
            sampled = _greedy_choice(logits.numpy(), allowed, self.config.learning_rate)
        else:
            sampled = self._choose(masked_logits(logits, torch.from_numpy(np.ascontiguousarray(allowed))))
        ended = ~running | np.asarray(finished, dtype=bool)
        if not self.config.interruption:
            interrupt = np.zeros(B, dtype=bool)
        elif self.greedy:
            interrupt = self._greedy_interrupt(beta_running, draw, sampled)
        else:
            interrupt = draw < self._weight * beta_running
        interrupt &= ~ended
        choose = ended | interrupt
        masked_rows = choose & allowed.any(axis=1)
        if not allowed[rows, sampled][masked_rows].all():  # only logits beyond the mask
            raise DivergenceError(
                f"training diverged: the meta-policy's logits reached {float(logits.abs().max()):.3g},"
                " beyond the mask of unavailable options; lower learning_rate (now "
                f"{self.config.learning_rate:g})")
        self.interruptions += interrupt
        self.option = np.where(choose, sampled, self.option)
        for i in np.flatnonzero(choose) if keys else ():
            self.memories[i].record(keys[i], int(self.option[i]))
        return Choice(self.option.copy(), choose, value, given.copy())

    def _greedy_interrupt(self, beta: np.ndarray, draw: np.ndarray, best: np.ndarray) -> np.ndarray:
        assert isinstance(self.config, DeepOptionInterruptionConfig)
        # the one rule of both sides ("value" is refused by the deep config)
        return np.asarray(deployed_termination(self.config.greedy_termination, beta, best, self.option, draw))

    def _choose(self, logits: torch.Tensor) -> np.ndarray:
        probs = torch.softmax(logits, dim=-1)
        try:
            drawn = torch.multinomial(probs, 1, generator=self.generator).squeeze(1).numpy()
        except RuntimeError:
            if bool(torch.isfinite(probs).all()):
                raise
            raise DivergenceError(
                "training diverged: the network's choice probabilities became non-finite (NaN); "
                f"lower learning_rate (now {self.config.learning_rate:g})") from None
        if self.greedy:
            return logits.argmax(dim=-1).numpy().astype(np.int64)
        return drawn.astype(np.int64)


def _greedy_choice(logits: np.ndarray, allowed: np.ndarray, learning_rate: float) -> np.ndarray:
    """``int64[B]``: the most probable option of each row of the masked meta-policy: the first
    largest of the logits over the allowed options (a row with none allowed: over all), as
    ``masked_logits(...).argmax(-1)`` takes it.

    Raises:
        DivergenceError: non-finite logits (their probabilities would be NaN).
    """
    if not np.isfinite(logits).all():
        raise DivergenceError(
            "training diverged: the network's choice probabilities became non-finite (NaN); "
            f"lower learning_rate (now {learning_rate:g})")
    keep = allowed | ~allowed.any(axis=1, keepdims=True)
    return np.where(keep, logits, np.float32(-1e9)).argmax(axis=1).astype(np.int64)  # type: ignore[no-any-return]


def _cpu_float(x: torch.Tensor) -> torch.Tensor:
    """``x`` without gradient as a float32 CPU tensor (itself, detached, where it is one)."""
    x = x.detach()
    if x.dtype != torch.float32 or x.device.type != "cpu":
        x = x.float().cpu()
    return x

