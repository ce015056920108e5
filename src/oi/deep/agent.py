"""Acting: turn one forward pass into the next moves, keeping what Algorithm 1's update needs.

:class:`Actor` is batched over B environments (B = 1 for an A3C worker). For the AC baseline it
samples a primitive move from π. For Option-Interruption it runs the options call-and-return
(:mod:`oi.deep.options`): in each state it first draws the running option's termination
``β_ω(s)``, and where the option ended (naturally or interrupted) samples a new one from the
masked meta-policy ``π_Ω(·|s)``. Every random draw comes from one ``torch.Generator``, and the
same number of draws is made each step, so a seed fixes the whole trajectory.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch

from oi.deep.config import ActorCriticConfig, OptionInterruptionConfig
from oi.deep.losses import masked_logits
from oi.deep.network import HeadsOutput
from oi.deep.options import NO_OPTION, needs_new_option, option_action


class StepRecord(NamedTuple):
    """What one step keeps for the update, each ``[B]`` and attached to the graph.

    Attributes:
        log_prob: ``ln π_Ω(ω_t|s_t)`` (AC: ``ln π(a_t|s_t)``) of the option acting at ``s_t``.
        entropy: Entropy of the (masked) distribution at ``s_t``.
        value: ``V(s_t)``.
        termination_prob: ``β_{ω_t}(s_t)`` of the option acting from ``s_t`` (AC: None).
        option_start: bool: ω_t was chosen at ``s_t`` (AC: always true).
    """

    log_prob: torch.Tensor
    entropy: torch.Tensor
    value: torch.Tensor
    termination_prob: torch.Tensor | None
    option_start: torch.Tensor


class Actor:
    """Chooses moves for B environments from the network's heads.

    Args:
        config: The agent's config; its type says which agent acts.
        n_envs: B.
        generator: Source of every random draw.
        greedy: Take the most probable option/move and interrupt where ``β_ω(s)`` exceeds
            ``termination_greedy_threshold`` (evaluation) instead of sampling.
    """

    def __init__(
        self,
        config: ActorCriticConfig,
        n_envs: int,
        generator: torch.Generator,
        *,
        greedy: bool = False,
    ) -> None:
        self.config = config
        self.is_options = isinstance(config, OptionInterruptionConfig)
        self.generator = generator
        self.greedy = greedy
        self.option = np.full(n_envs, NO_OPTION, dtype=np.int64)
        self.interruptions = np.zeros(n_envs, dtype=np.int64)

    def episode_reset(self, env_index: int) -> None:
        """Forget the running option of ``env_index`` (its episode ended)."""
        self.option[env_index] = NO_OPTION

    def act(self, out: HeadsOutput, action_mask: np.ndarray) -> tuple[np.ndarray, StepRecord]:
        """Moves for the current states, and the step's record.

        Args:
            out: The network's heads at the current states ``s_t`` (``[B, ...]``).
            action_mask: ``bool[B, 4]``, collision-free moves at ``s_t`` (``info["action_mask"]``).

        Returns:
            ``(actions, record)``: ``int64[B]`` primitive moves and the :class:`StepRecord`.
        """
        B = out.logits.shape[0]
        device = out.logits.device
        rows = torch.arange(B, device=device)
        if self.is_options:
            assert isinstance(self.config, OptionInterruptionConfig)
            assert out.termination_prob is not None
            available = torch.as_tensor(action_mask, device=device)
            logits = masked_logits(out.logits, available)
            running = torch.as_tensor(np.maximum(self.option, 0), device=device)
            beta_running = out.termination_prob.detach()[rows, running].cpu()
            if self.greedy:
                interrupt = (beta_running > self.config.termination_greedy_threshold).numpy()
            else:
                draw = torch.rand(B, generator=self.generator)
                interrupt = (draw < beta_running).numpy()
            choose, interrupted = needs_new_option(
                self.option, action_mask, interrupt, self.config.option_mode
            )
            self.interruptions += interrupted
            sampled = self._choose(logits)
            self.option = np.where(choose, sampled, self.option)
            chosen = torch.as_tensor(self.option, device=device)
            actions = option_action(self.option)
            termination_prob: torch.Tensor | None = out.termination_prob[rows, chosen]
            start = torch.as_tensor(choose, device=device)
        else:
            logits = out.logits
            actions = self._choose(logits)
            chosen = torch.as_tensor(actions, device=device)
            termination_prob = None
            start = torch.ones(B, dtype=torch.bool, device=device)
        log_p = torch.log_softmax(logits, dim=-1)
        entropy = -(log_p.exp() * log_p).sum(dim=-1)
        record = StepRecord(log_p[rows, chosen], entropy, out.value, termination_prob, start)
        return actions, record

    def _choose(self, logits: torch.Tensor) -> np.ndarray:
        if self.greedy:
            return logits.detach().argmax(dim=-1).cpu().numpy().astype(np.int64)
        probs = torch.softmax(logits.detach().float(), dim=-1).cpu()
        return torch.multinomial(probs, 1, generator=self.generator).squeeze(1).numpy()
