"""What the learner consumes: one rollout segment, time-major."""

from __future__ import annotations

from typing import NamedTuple

import torch


class Batch(NamedTuple):
    """A finished segment; time-major ``[T, B, ...]`` tensors on the learner's device.

    Attributes:
        observation: ``uint8[T, B, ...]``: ``s_t`` (the paper: 80x80 patches).
        available: ``bool[T, B, n]``: the options available at ``s_t`` (AC: all true).
        choice: ``int64[T, B]``: ω_t (AC: ``a_t``).
        option_start: ``bool[T, B]``: ω_t chosen at ``s_t``.
        reward: ``r_t``.
        discount: ``γ``, or 0 where ``s_{t+1}`` is terminal.
        option_end: bool, the option ended at ``s_{t+1}`` (or the episode was truncated there).
        v_tp1: ``V(s_{t+1})`` from acting (the final observation's for truncated episodes).
        returns: ``R_i`` of Algorithm 1 (:func:`oi.learn.returns.option_returns`), computed
            when the segment is finished.
        features: ``float32[T, B, n, d]``: the options' descriptions of themselves at ``s_t``
            (agents that read them: the scored heads; else None).
    """

    observation: torch.Tensor
    available: torch.Tensor
    choice: torch.Tensor
    option_start: torch.Tensor
    reward: torch.Tensor
    discount: torch.Tensor
    option_end: torch.Tensor
    v_tp1: torch.Tensor
    returns: torch.Tensor
    features: torch.Tensor | None = None
