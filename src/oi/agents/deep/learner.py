"""The learner: a segment's losses (Algorithm 1 with A3C segments) and one optimiser step."""

from __future__ import annotations

import dataclasses
import math
from typing import TypeVar

import torch
from torch import nn

from oi.agents.deep.actor import evaluate_choices
from oi.agents.deep.batch import Batch
from oi.agents.deep.config import DeepActorCriticConfig, DeepOptionInterruptionConfig
from oi.errors import DivergenceError
from oi.learn.torch_losses import (
    advantages,
    entropy_bonus,
    meta_policy_loss,
    scaled_advantages,
    termination_loss,
    value_loss,
)

Config = TypeVar("Config", bound=DeepActorCriticConfig)

#: Scalar names of the update, as logged (``losses/...``).
LOSS_NAMES = (
    "losses/policy_loss",
    "losses/value_loss",
    "losses/termination_loss",
    "losses/entropy",
    "losses/total_loss",
)


def segment_loss(
    config: DeepActorCriticConfig, model: nn.Module, batch: Batch
) -> tuple[torch.Tensor, dict[str, float]]:
    """The total loss of a segment and its parts, from one batched forward pass over it.

    This is the whole path from a rollout to a gradient: the returns ``R_i`` (Algorithm 1, the
    λ-return with λ = 1 − option_end, computed with the segment), the advantages ``R_i − V(s_i)``,
    then ``policy (Eq. 6 at option starts) + value_coef·critic − entropy_coef·entropy
    + termination_coef·termination (Eq. 7)``. The termination part exists for Option-Interruption
    with interruption on; ``termination_credit`` says at which steps (every state the option
    acted from, or only those where ``β_ω`` was drawn: where the option had continued).
    """
    T, B = batch.choice.shape
    is_options = isinstance(config, DeepOptionInterruptionConfig)
    features = None if batch.features is None else batch.features.reshape(T * B, *batch.features.shape[2:])
    out = model(batch.observation.reshape(T * B, *batch.observation.shape[2:]), features)
    available = batch.available.reshape(T * B, -1) if is_options else None
    ev = evaluate_choices(out, available, batch.choice.reshape(-1))
    log_prob, entropy_t, value = (x.reshape(T, B) for x in (ev.log_prob, ev.entropy, ev.value))
    R = batch.returns
    A = scaled_advantages(advantages(R, value), config.advantage_scale)
    policy = meta_policy_loss(log_prob, A, batch.option_start)
    critic = value_loss(R, value)
    entropy = entropy_bonus(entropy_t, batch.option_start)
    total = policy + config.value_coef * critic - config.entropy_coef * entropy
    termination = torch.zeros((), device=total.device)
    if isinstance(config, DeepOptionInterruptionConfig) and config.interruption \
            and ev.termination_prob is not None:
        credit = ~batch.option_start if config.termination_credit == "sampled_state" else None
        termination = termination_loss(ev.termination_prob.reshape(T, B), A, credit)
        total = total + config.termination_coef * termination
    # The largest logit rides along the losses' one transfer: the divergence check is free.
    largest = out.logits.detach().abs().max().to(total.dtype)
    *parts, top = torch.stack([policy, critic, termination, entropy, total, largest]).detach().cpu().tolist()
    check_update(config, parts[-1], top)
    return total, dict(zip(LOSS_NAMES, parts, strict=True))


#: Largest |logit| of a network that still learns: far beyond any trained one (single digits),
#: and well below the -1e9 that masks unavailable options (:func:`oi.learn.torch_losses.masked_logits`),
#: so a diverging network is stopped before the mask stops masking.
MAX_LOGIT = 1e6


def check_update(config: DeepActorCriticConfig, total_loss: float, largest_logit: float) -> None:
    """Stop a diverging run: a non-finite loss, or logits beyond :data:`MAX_LOGIT`.

    Raises:
        DivergenceError: naming ``learning_rate`` and its value.
    """
    if not math.isfinite(total_loss):
        what = f"the loss became non-finite ({total_loss})"
    elif not math.isfinite(largest_logit) or largest_logit > MAX_LOGIT:
        what = f"the policy's logits reached {largest_logit:.3g} (a network that learns keeps them small)"
    else:
        return
    raise DivergenceError(f"training diverged: {what}; lower learning_rate (now "
                          f"{config.learning_rate:g})")


def make_optimizer(params: list[nn.Parameter], config: DeepActorCriticConfig) -> torch.optim.Adam:
    """Adam over every head and the torso; the fused kernel wherever torch offers it."""
    betas = (config.adam_beta1, config.adam_beta2)
    try:
        return torch.optim.Adam(params, lr=config.learning_rate, eps=config.adam_eps, betas=betas,
                                fused=True)
    except (RuntimeError, TypeError):  # pragma: no cover - a device without fused Adam
        return torch.optim.Adam(params, lr=config.learning_rate, eps=config.adam_eps, betas=betas)


def clip_gradients(model: nn.Module, max_grad_norm: float) -> float:
    """Clip the global gradient norm (0: no clipping); returns the norm before clipping."""
    params = [p for p in model.parameters() if p.grad is not None]
    if max_grad_norm <= 0:
        norm = float(torch.norm(torch.stack([p.grad.norm() for p in params])))  # type: ignore[union-attr]
    else:
        norm = float(nn.utils.clip_grad_norm_(params, max_grad_norm))
    if not math.isfinite(norm):
        raise DivergenceError(f"training diverged: the gradient became non-finite ({norm}); lower "
                              "the learning rate or keep max_grad_norm on")
    return norm


def per_worker_updates(config: Config, workers: int, *, scale_learning_rate: bool = True) -> Config:
    """The optimiser settings that make ``workers`` Hogwild workers, each applying its own
    update from its own segment (A3C), move the weights as fast per frame as one batched update
    of the ``workers`` segments does (A2C): ``learning_rate / workers``, and Adam's decays
    ``β ** (1 / workers)``, so that its running means average over as many frames.

    Adam's step is about ``learning_rate`` per weight and update whatever the gradient's size
    (its running means normalise it, and so does clipping), so A3C's ``workers`` times more
    updates per frame move the weights ``workers`` times faster per frame than A2C's at the
    same learning rate (``docs/deep.md`` has the measurements).

    Args:
        config: An agent's config tuned for A2C (one update per ``workers`` segments).
        workers: The A3C workers.
        scale_learning_rate: Also divide the learning rate (False: keep it, scale the decays).
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    rate = config.learning_rate / workers if scale_learning_rate else config.learning_rate
    return dataclasses.replace(
        config,
        learning_rate=rate,
        adam_beta1=config.adam_beta1 ** (1.0 / workers),
        adam_beta2=config.adam_beta2 ** (1.0 / workers),
    )
