"""The learner: a segment's losses (Algorithm 1 with A3C segments) and one optimiser step.

:class:`Learner` is the one update every runner applies: sync A2C calls :meth:`Learner.update`
on the batch of all environments, each A3C worker on its own segment (its gradients applied to
the shared parameters), and Ray's workers :meth:`Learner.gradients` while the driver
:meth:`Learner.apply` -s them. The runners only supply the batches or the gradients.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import torch
from torch import nn

from oi.agents.deep.actor import evaluate_choices
from oi.agents.deep.batch import Batch
from oi.agents.deep.config import (
    DeepActorCriticConfig,
    DeepOptionInterruptionConfig,
    RunConfig,
    effective_optimizer,
)
from oi.errors import DivergenceError
from oi.learn.torch_losses import (
    advantages,
    entropy_bonus,
    meta_policy_loss,
    scaled_advantages,
    termination_loss,
    value_loss,
)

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

    The returns ``R_i`` come with the batch (Algorithm 1's n-step returns, cut at option ends:
    :func:`oi.learn.returns.option_returns`, computed from the acting pass's values when the
    segment was finished, :meth:`oi.runners.rollout.Rollout.finish`). This re-evaluates the
    stored choices with gradient and forms, with ``A_i = R_i − V(s_i)`` (scaled as
    ``advantage_scale`` says, without gradient)::

        total = policy + value_coef · critic − entropy_coef · entropy + termination_coef · termination

    * ``policy``: Eq. 6, ``−A_i ln π_Ω(ω_i|s_i)`` at option starts (AC: every step, over moves);
    * ``critic``: Algorithm 1's ``(R_i − V(s_i))²`` at every step;
    * ``entropy``: A3C's regulariser of π_Ω at option starts (not in the paper);
    * ``termination``: Eq. 7 as Algorithm 1 applies it, ``A_i β_ω(s_i)`` at the states the
      option acted from (``termination_credit="sampled_state"``: only where it had continued);
      only for Option-Interruption with interruption on (else 0).

    It also checks the update (:func:`check_update`): a non-finite loss or runaway logits
    raise :class:`DivergenceError`. It neither differentiates nor steps (:class:`Learner`).
    """
    T, B = batch.choice.shape
    is_options = config.uses_options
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


def make_optimizer(params: list[nn.Parameter], config: DeepActorCriticConfig,
                   run: RunConfig) -> torch.optim.Adam:
    """Adam over every head and the torso, with the settings ``run``'s mode steps with
    (:func:`oi.agents.deep.config.effective_optimizer`: per A3C worker in async mode); the
    fused kernel wherever torch offers it."""
    config = effective_optimizer(config, run)
    betas = (config.adam_beta1, config.adam_beta2)
    try:
        return torch.optim.Adam(params, lr=config.learning_rate, eps=config.adam_eps, betas=betas,
                                fused=True)
    except (RuntimeError, TypeError):  # pragma: no cover - a device without fused Adam
        return torch.optim.Adam(params, lr=config.learning_rate, eps=config.adam_eps, betas=betas)


def clip_gradients(model: nn.Module | Iterable[nn.Parameter], max_grad_norm: float) -> float:
    """Clip the global gradient norm of ``model`` (or of these parameters; 0: no clipping);
    returns the norm before clipping.

    The same numbers as ``torch.nn.utils.clip_grad_norm_``, which multiplies every gradient by
    ``min(1, max_grad_norm / (norm + 1e-6))``; where that factor is 1 the pass over the
    gradients is skipped (multiplying by 1 changes no bit).

    Raises:
        DivergenceError: the norm is not finite.
    """
    every = model.parameters() if isinstance(model, nn.Module) else model
    params = [p for p in every if p.grad is not None]
    if max_grad_norm <= 0:
        norm = float(torch.norm(torch.stack([p.grad.norm() for p in params])))  # type: ignore[union-attr]
        _check_norm(norm)
        return norm
    if not hasattr(nn.utils, "clip_grads_with_norm_"):  # pragma: no cover - torch before 2.6
        norm = float(nn.utils.clip_grad_norm_(params, max_grad_norm))
        _check_norm(norm)
        return norm
    total, factor = _norm_and_factor(params, max_grad_norm)
    if factor < 1.0:
        nn.utils.clip_grads_with_norm_(params, max_grad_norm, total)
    return float(total)


def _norm_and_factor(params: list[nn.Parameter], max_grad_norm: float) -> tuple[torch.Tensor, float]:
    """The global norm of the gradients (a tensor, as torch's clipping takes it) and the factor
    ``min(1, max_grad_norm / (norm + 1e-6))`` that clipping multiplies them by."""
    grads = [p.grad for p in params if p.grad is not None]
    if hasattr(nn.utils, "get_total_norm"):
        total = nn.utils.get_total_norm(grads)
    else:  # pragma: no cover - torch before 2.6
        total = torch.linalg.vector_norm(torch.stack([torch.linalg.vector_norm(g) for g in grads]))
    _check_norm(float(total))
    return total, float(torch.clamp(max_grad_norm / (total + 1e-6), max=1.0))


def _check_norm(norm: float) -> None:
    if not math.isfinite(norm):
        raise DivergenceError(f"training diverged: the gradient became non-finite ({norm}); lower "
                              "the learning rate or keep max_grad_norm on")


class Learner:
    """One update of Algorithm 1 from a segment: loss, backward, clip, step, divergence checks.

    Args:
        config: The agent's config (its losses' settings and ``max_grad_norm``).
        model: The network the segment's loss is computed with.
        optimizer: The optimiser that steps (:func:`make_optimizer`; A3C: the shared one).
        params: The parameters ``optimizer`` steps, when they are not ``model``'s own (A3C: the
            shared network's, which receive the local network's gradients).
    """

    def __init__(self, config: DeepActorCriticConfig, model: nn.Module,
                 optimizer: torch.optim.Optimizer | None = None,
                 params: Sequence[nn.Parameter] | None = None) -> None:
        self.config = config
        self.model = model
        self.optimizer = optimizer
        self.own = list(model.parameters())
        self.params = self.own if params is None else list(params)

    def pull(self) -> None:
        """Copy ``params`` into ``model`` (an A3C worker, before each segment)."""
        with torch.no_grad():
            for own, shared in zip(self.own, self.params, strict=True):
                own.copy_(shared)

    def gradients(self, batch: Batch, *, clip: bool = True) -> dict[str, float]:
        """The segment's loss (:func:`segment_loss`) differentiated into ``model``'s gradients,
        clipped to ``max_grad_norm`` if ``clip`` (the norm logged as ``losses/grad_norm``);
        returns the loss parts."""
        loss, parts = segment_loss(self.config, self.model, batch)
        self.model.zero_grad(set_to_none=True)
        loss.backward()
        if clip:
            parts["losses/grad_norm"] = clip_gradients(self.own, self.config.max_grad_norm)
        return parts

    def apply(self, grads: Sequence[torch.Tensor | None], *, clip: bool) -> float:
        """Step with ``grads`` (one per parameter, in order), clipped first if ``clip``;
        returns the norm before clipping (NaN when not clipped here)."""
        if self.optimizer is None:
            raise ValueError("this learner has no optimiser to step with")
        for p, g in zip(self.params, grads, strict=True):
            p.grad = g
        norm = clip_gradients(self.params, self.config.max_grad_norm) if clip else float("nan")
        self.optimizer.step()
        return norm

    def update(self, batch: Batch) -> dict[str, float]:
        """One whole update from ``batch``: :meth:`gradients` (clipped), then the optimiser's
        step on ``params``; returns the loss parts and ``losses/grad_norm``."""
        if self.params is self.own:
            parts = self.gradients(batch)
            if self.optimizer is None:
                raise ValueError("this learner has no optimiser to step with")
            self.optimizer.step()
            return parts
        # An A3C worker: the clipping rides along the shared (fused) Adam step, which divides
        # each gradient by its ``grad_scale`` as it reads it, instead of a pass of its own over
        # the gradients first (the same update up to rounding; async runs race anyway).
        parts = self.gradients(batch, clip=False)
        grads = [p.grad for p in self.own]
        factor = 1.0
        if self.config.max_grad_norm > 0:
            total, factor = _norm_and_factor(self.own, self.config.max_grad_norm)
            parts["losses/grad_norm"] = float(total)
        else:
            parts["losses/grad_norm"] = clip_gradients(self.own, 0.0)
        self._step_scaled(grads, factor)
        return parts

    def _step_scaled(self, grads: Sequence[torch.Tensor | None], factor: float) -> None:
        """Step ``params`` with ``grads`` times ``factor`` (the clipping factor, at most 1)."""
        if self.optimizer is None:
            raise ValueError("this learner has no optimiser to step with")
        for p, g in zip(self.params, grads, strict=True):
            p.grad = g
        fused = bool(self.optimizer.defaults.get("fused"))
        if factor >= 1.0:
            self.optimizer.step()
        elif fused:
            # fused Adam reads ``grad_scale`` and divides the gradients by it
            self.optimizer.grad_scale = torch.tensor(1.0 / factor)  # type: ignore[attr-defined]
            try:
                self.optimizer.step()
            finally:
                del self.optimizer.grad_scale  # type: ignore[attr-defined]
        else:  # pragma: no cover - a device without fused Adam
            for g in grads:
                if g is not None:
                    g.mul_(factor)
            self.optimizer.step()
