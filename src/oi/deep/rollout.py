"""Storage of one rollout segment (T steps of B environments) and the batch it becomes."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch

from oi.deep.agent import StepRecord


class Batch(NamedTuple):
    """A finished segment, time-major ``[T, B]`` tensors.

    Attributes:
        log_prob: ``ln π_Ω(ω_t|s_t)`` (with gradient).
        entropy: Policy entropy at ``s_t`` (with gradient).
        value: ``V(s_t)`` (with gradient).
        termination_prob: ``β_{ω_t}(s_t)`` (with gradient), or None for AC.
        option_start: bool, ω_t chosen at ``s_t``.
        reward: ``r_t``.
        discount: ``γ`` or 0 where ``s_{t+1}`` is terminal.
        option_end: bool, the option ended at ``s_{t+1}`` (or the episode was truncated there).
        v_tp1: ``V(s_{t+1})`` without gradient (the final observation's for truncated episodes).
    """

    log_prob: torch.Tensor
    entropy: torch.Tensor
    value: torch.Tensor
    termination_prob: torch.Tensor | None
    option_start: torch.Tensor
    reward: torch.Tensor
    discount: torch.Tensor
    option_end: torch.Tensor
    v_tp1: torch.Tensor


class Rollout:
    """Collects steps; :meth:`finish` turns them into a :class:`Batch`.

    Args:
        gamma: Discount factor γ.
        options: Whether option boundaries cut the returns (Option-Interruption) or not (AC).
    """

    def __init__(self, gamma: float, *, options: bool) -> None:
        self.gamma = gamma
        self.options = options
        self.records: list[StepRecord] = []
        self.rewards: list[np.ndarray] = []
        self.terminals: list[np.ndarray] = []
        self.truncations: list[np.ndarray] = []
        self.final_values: list[np.ndarray | None] = []

    def __len__(self) -> int:
        return len(self.records)

    def add(
        self,
        record: StepRecord,
        reward: np.ndarray,
        terminal: np.ndarray,
        truncated: np.ndarray,
        final_value: np.ndarray | None = None,
    ) -> None:
        """Store one step of B environments.

        Args:
            record: The actor's record of the step.
            reward: ``float[B]`` rewards ``r_t``.
            terminal: ``bool[B]``: ``s_{t+1}`` is terminal (success).
            truncated: ``bool[B]``: the episode hit its step cap at ``s_{t+1}``.
            final_value: ``float[B]``: ``V`` of the final observation where truncated (else any).
        """
        self.records.append(record)
        self.rewards.append(np.asarray(reward, dtype=np.float32))
        self.terminals.append(np.asarray(terminal, dtype=bool))
        self.truncations.append(np.asarray(truncated, dtype=bool) & ~np.asarray(terminal, bool))
        self.final_values.append(None if final_value is None else np.asarray(final_value))

    def finish(self, bootstrap_value: torch.Tensor) -> Batch:
        """Stack the segment, bootstrapping with ``V(s_T)`` (``bootstrap_value``, ``[B]``)."""
        if not self.records:
            raise ValueError("cannot finish an empty rollout")
        device = self.records[0].value.device
        value = torch.stack([r.value for r in self.records])
        B = value.shape[1]
        v_tp1 = torch.cat([value[1:].detach(), bootstrap_value.detach().reshape(1, B)])
        truncated = torch.as_tensor(np.stack(self.truncations), device=device)
        for t, final in enumerate(self.final_values):
            if final is not None and self.truncations[t].any():
                final_t = torch.as_tensor(final, dtype=v_tp1.dtype, device=device)
                v_tp1[t] = torch.where(truncated[t], final_t, v_tp1[t])
        start = torch.stack([r.option_start for r in self.records])
        if self.options:
            following_start = torch.cat([start[1:], torch.ones(1, B, dtype=torch.bool, device=device)])
            option_end = following_start | truncated
        else:
            option_end = truncated
        terminal = torch.as_tensor(np.stack(self.terminals), device=device)
        discount = self.gamma * (~terminal).to(value.dtype)
        termination = (
            torch.stack([r.termination_prob for r in self.records])  # type: ignore[misc]
            if self.records[0].termination_prob is not None
            else None
        )
        return Batch(
            log_prob=torch.stack([r.log_prob for r in self.records]),
            entropy=torch.stack([r.entropy for r in self.records]),
            value=value,
            termination_prob=termination,
            option_start=start,
            reward=torch.as_tensor(np.stack(self.rewards), device=device),
            discount=discount,
            option_end=option_end,
            v_tp1=v_tp1,
        )
