"""Imitation of a teacher's option choices and interruptions: the losses of behaviour cloning.

The teacher (:mod:`oi.explorers.teacher`) says, at a labelled state ``s``, what each option
would cost if started there (``c_ω(s)``, steps to the goal; inf where it is not a labelled
start) and, where an option ``ω_run`` runs, what continuing it costs (``c_cont(s)``). The
Option-Interruption network is taught both of its learned parts from these answers:

* the meta-policy ``π_Ω(·|s)`` (the logits Eq. 6 later moves) by cross-entropy, over the
  available options, to the teacher's choice ``argmin_ω c'_ω(s)`` (``target="hard"``) or to
  ``softmax_ω(−(c'_ω(s) − min c'(s)) / τ)`` (``target="soft"``: nearly as good starts keep some
  probability, ``τ`` in steps), or, ``target="value"``, by regression of the logits themselves on
  the scaled costs: squared error of ``logit_ω(s)`` to ``−min(c'_ω(s) − min c'(s), cap) / τ``
  over the available options at a state with a labelled start, an option the teacher did not
  cost counting as capped (an option-value target: the logits become the teacher's
  cost of each start relative to the best, in units of ``τ`` steps, capped at ``cost_cap``
  steps, beyond which the teacher's costs are only bounds; the Boltzmann policy of Eq. 6 over
  them is then the soft target's, and its greedy choice the predicted cheapest start).
  ``c' = c`` but for a tie margin ``m`` (``tie_margin``): the
  lowest-index option within ``m`` steps of the best, ``ω*``, keeps its cost and every other
  is charged ``m`` more, so a start that saves less than ``m`` steps over a better-ranked one
  is not taught (for ranked options such as ``targets-K``, index 0 is the classic rule's
  choice: the learner departs from it only where the teacher found it worth ``m`` steps).
  Where an option runs, its own start is left out of the target: its features describe the
  route it follows, not the fresh start the teacher costed;
* the termination ``β_ω_run(s)`` (the function Eq. 7 later moves) by binary cross-entropy, at
  states where an option runs, to the teacher's interruption label ``y(s) = 1`` iff
  ``min_ω c_ω(s) < c_cont(s) − margin``;
* the two rare answers may weigh more: a state whose target's first choice is not option 0 (for
  ``targets-K``: a departure from the classic rule; about one decision in ten of the teacher's)
  counts ``departure_weight`` times in the policy part, and a state where the teacher
  interrupts (a few in a hundred) ``switch_weight`` times in the termination part. With both at
  1 (the default) the losses are the plain means; with more, a learner that otherwise always
  takes the majority answer (the classic's) is pushed to depart where it is confident;
* optionally the critic ``V_Ω(s)`` (the baseline of Eq. 6 and 7 in fine-tuning) by squared
  error to the return that followed ``s`` in the labelled episode (``value_coef``).

The same heads serve both (scored heads read the options' features; per-option heads their
index), so the imitation weights are an ordinary starting point for Option-Interruption
fine-tuning (``RunConfig.init``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, NamedTuple

import torch
from torch import nn
from torch.nn import functional as F

from oi.errors import ConfigError
from oi.learn.torch_losses import masked_logits

#: Kinds of policy target.
ImitationTarget = Literal["hard", "soft", "value"]
#: The policy targets, for validation and the CLI.
IMITATION_TARGETS: tuple[str, ...] = ("hard", "soft", "value")

#: Scalar names of an imitation update, as logged.
IMITATION_LOSS_NAMES = (
    "imitation/policy_loss",
    "imitation/termination_loss",
    "imitation/value_loss",
    "imitation/total_loss",
)


@dataclass(frozen=True)
class ImitationLoss:
    """How the teacher's answers become targets.

    Attributes:
        target: ``"hard"`` (the teacher's choice), ``"soft"`` (a Boltzmann target over its
            costs with temperature ``temperature``) or ``"value"`` (the logits regressed on the
            costs relative to the best, divided by ``temperature``, capped at ``cost_cap``).
        temperature: ``τ`` of the soft and value targets, in steps.
        cost_cap: Steps beyond the best start at which the value target is capped (the
            teacher's costs past its slack are lower bounds).
        tie_margin: ``m`` (see the module docstring), steps; 0: the costs as they are.
        switch_margin: Steps a start must save over continuing for the interruption label.
        termination_coef: Weight of the termination loss.
        value_coef: Weight of the critic's loss (0: the critic is not taught).
        departure_weight: Weight, in the policy part, of states whose target's first choice is
            not option 0 (1: unweighted).
        switch_weight: Weight, in the termination part, of states the teacher interrupts at
            (1: unweighted).
    """

    target: ImitationTarget = "hard"
    temperature: float = 2.0
    tie_margin: float = 2.0
    switch_margin: float = 2.0
    termination_coef: float = 1.0
    value_coef: float = 0.0
    departure_weight: float = 1.0
    switch_weight: float = 1.0
    cost_cap: float = 10.0

    def __post_init__(self) -> None:
        if self.target not in IMITATION_TARGETS:
            raise ConfigError(f"the imitation target must be one of {list(IMITATION_TARGETS)}, got "
                              f"{self.target!r}")
        for name in ("temperature", "cost_cap"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0
                    and math.isfinite(value)):
                raise ConfigError(f"{name} must be a finite number > 0, got {value!r}")
        for name in ("tie_margin", "switch_margin", "termination_coef", "value_coef"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and not isinstance(value, bool) and value >= 0
                    and math.isfinite(value)):
                raise ConfigError(f"{name} must be a finite number >= 0, got {value!r}")
        for name in ("departure_weight", "switch_weight"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0
                    and math.isfinite(value)):
                raise ConfigError(f"{name} must be a finite number > 0, got {value!r}")


class ImitationBatch(NamedTuple):
    """Labelled states, ``[N, ...]`` tensors on the learner's device.

    Attributes:
        observation: ``uint8[N, ...]``.
        features: ``float32[N, n, d]`` (None for per-option heads).
        available: ``bool[N, n]``: the options available at ``s``.
        running: ``int64[N]``: the option running at ``s`` (−1: none).
        costs: ``float32[N, n]``: ``c_ω(s)`` (inf: not a labelled start).
        continue_cost: ``float32[N]``: ``c_cont(s)`` (NaN: nothing runs).
        value_target: ``float32[N]``: the return that followed ``s``.
    """

    observation: torch.Tensor
    features: torch.Tensor | None
    available: torch.Tensor
    running: torch.Tensor
    costs: torch.Tensor
    continue_cost: torch.Tensor
    value_target: torch.Tensor


def tie_broken(costs: torch.Tensor, labelled: torch.Tensor, margin: float) -> torch.Tensor:
    """``c'``: every labelled start but the lowest-index one within ``margin`` of the best is
    charged ``margin`` more (the module docstring; unlabelled entries as they were)."""
    if not margin:
        return costs
    filled = torch.where(labelled, costs, torch.full_like(costs, math.inf))
    best = filled.min(dim=-1, keepdim=True).values
    within = labelled & (filled <= best + margin)
    first = within.to(torch.int8).argmax(dim=-1, keepdim=True)
    keep = torch.arange(costs.shape[-1], device=costs.device) == first
    return torch.where(labelled & ~keep, costs + margin, costs)


def policy_targets(costs: torch.Tensor, available: torch.Tensor, loss: ImitationLoss,
                   running: torch.Tensor | None = None) -> torch.Tensor:
    """``float[N, n]``: the target distribution over options at each state (rows without a
    labelled start are zeros).

    Hard: one-hot at ``argmin c'`` (ties: the lowest index, the better-ranked target). Soft:
    ``softmax(−(c' − min c') / τ)`` over the labelled, available starts. ``running``
    (``int64[N]``, −1: none): the option running at each state, left out of its target.
    """
    labelled = available & torch.isfinite(costs)
    if running is not None:
        labelled = labelled & (torch.arange(costs.shape[-1], device=costs.device) != running.unsqueeze(-1))
    costs = tie_broken(costs, labelled, loss.tie_margin)
    filled = torch.where(labelled, costs, torch.full_like(costs, math.inf))
    best, index = filled.min(dim=-1)
    has = torch.isfinite(best)
    if loss.target == "hard":
        target = F.one_hot(index, costs.shape[-1]).to(costs.dtype)
    else:
        safe_best = torch.where(has, best, torch.zeros_like(best)).unsqueeze(-1)
        scaled = torch.where(labelled, -(costs - safe_best) / loss.temperature,
                             torch.full_like(costs, -math.inf))
        target = torch.softmax(torch.where(has.unsqueeze(-1), scaled, torch.zeros_like(scaled)), dim=-1)
    return target * has.unsqueeze(-1).to(costs.dtype)


def value_targets(costs: torch.Tensor, available: torch.Tensor, loss: ImitationLoss,
                  running: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """``(values, where)``, ``[N, n]``: the value target ``−min(c' − min c', cap) / τ`` of each
    available option at a state with a labelled start (an available option the teacher did not
    cost, such as a move, gets the cap: the soft target gives it no probability either), 0
    elsewhere, and where it applies (``running`` as in :func:`policy_targets`: the running
    option's own start is left out)."""
    labelled = available & torch.isfinite(costs)
    others = available
    if running is not None:
        own = torch.arange(costs.shape[-1], device=costs.device) == running.unsqueeze(-1)
        labelled, others = labelled & ~own, others & ~own
    costs = tie_broken(costs, labelled, loss.tie_margin)
    filled = torch.where(labelled, costs, torch.full_like(costs, math.inf))
    best = filled.min(dim=-1, keepdim=True).values
    has = torch.isfinite(best)
    safe_best = torch.where(has, best, torch.zeros_like(best))
    cap = torch.full_like(costs, loss.cost_cap)
    gap = torch.where(labelled, costs - safe_best, cap).clamp(max=loss.cost_cap)
    where = others & has
    return torch.where(where, -gap / loss.temperature, torch.zeros_like(gap)), where


def switch_labels(costs: torch.Tensor, available: torch.Tensor, continue_cost: torch.Tensor,
                  margin: float) -> tuple[torch.Tensor, torch.Tensor]:
    """``(y, labelled)``, ``[N]``: the teacher's interruption label (``min_ω c_ω < c_cont −
    margin``) and where it exists (an option runs and some start is labelled)."""
    labelled_starts = available & torch.isfinite(costs)
    best = torch.where(labelled_starts, costs, torch.full_like(costs, math.inf)).min(dim=-1).values
    labelled = ~torch.isnan(continue_cost) & torch.isfinite(best)
    cont = torch.where(labelled, continue_cost, torch.zeros_like(continue_cost))
    y = (best < cont - margin) & labelled
    return y.to(costs.dtype), labelled


def imitation_loss(model: nn.Module, batch: ImitationBatch, loss: ImitationLoss
                   ) -> tuple[torch.Tensor, dict[str, float]]:
    """The imitation loss of a batch of labelled states and its parts (see the module docstring).

    Each part is a mean over the states it applies to (the policy part over states with a
    labelled start, the termination part over states where an option runs, the critic's over
    all).
    """
    out = model(batch.observation, batch.features)
    if loss.target == "value":
        values, labelled = value_targets(batch.costs, batch.available, loss, batch.running)
        rows = labelled.any(dim=-1)
        error = torch.where(labelled, (out.logits - values) ** 2, torch.zeros_like(values))
        picked = -error.sum(dim=-1) / labelled.sum(dim=-1).clamp(min=1)
        departing = values.argmax(dim=-1) != 0
    else:
        log_p = torch.log_softmax(masked_logits(out.logits, batch.available), dim=-1)
        target = policy_targets(batch.costs, batch.available, loss, batch.running)
        rows = target.sum(dim=-1) > 0
        # masked options have log p of about -1e9 and target 0: leave them out of the product
        picked = torch.where(target > 0, target * log_p, torch.zeros_like(log_p)).sum(dim=-1)
        departing = target.argmax(dim=-1) != 0
    weight = rows.to(picked.dtype)
    if loss.departure_weight != 1.0:
        weight = weight * torch.where(departing, loss.departure_weight, 1.0)
    policy = -(picked * weight).sum() / weight.sum().clamp(min=1e-12)
    termination = torch.zeros((), device=policy.device)
    y, labelled = switch_labels(batch.costs, batch.available, batch.continue_cost, loss.switch_margin)
    if out.termination_prob is not None and labelled.any():
        running = batch.running.clamp(min=0)
        beta = out.termination_prob.gather(1, running.unsqueeze(1)).squeeze(1)
        beta = beta.clamp(1e-6, 1 - 1e-6)
        bce = F.binary_cross_entropy(beta, y, reduction="none")
        weight_t = labelled.to(bce.dtype) * torch.where(y > 0.5, loss.switch_weight, 1.0)
        termination = (bce * weight_t).sum() / weight_t.sum()
    value = torch.zeros((), device=policy.device)
    if loss.value_coef:
        value = F.mse_loss(out.value, batch.value_target)
    total = policy + loss.termination_coef * termination + loss.value_coef * value
    parts = torch.stack([policy, termination, value, total]).detach().cpu().tolist()
    return total, dict(zip(IMITATION_LOSS_NAMES, parts, strict=True))


def choice_regret(logits: torch.Tensor, available: torch.Tensor, costs: torch.Tensor
                  ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """How well greedy choices imitate: ``(agree, regret, labelled)``, ``[N]``.

    ``agree``: the most probable available option is the teacher's choice; ``regret``: its cost
    minus the cheapest (steps lost by choosing greedily; a lower bound where the chosen cost is
    a bound, inf where the chosen option is not a labelled start); ``labelled``: the state has
    a labelled start.
    """
    choice = masked_logits(logits, available).argmax(dim=-1)
    labelled_starts = available & torch.isfinite(costs)
    filled = torch.where(labelled_starts, costs, torch.full_like(costs, math.inf))
    best, teacher = filled.min(dim=-1)
    chosen = filled.gather(1, choice.unsqueeze(1)).squeeze(1)
    return choice == teacher, chosen - best, torch.isfinite(best)
