"""Configs of the tabular baselines: Option-Critic (Bacon, Harb and Precup 2017) and Actor-Critic."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from oi.agents.validate import (
    MIN_TEMPERATURE,
    check_choice,
    check_count,
    check_finite,
    check_positive,
    check_range,
    check_rate,
    plain_fields,
)

#: Most options an Option-Critic agent may learn (its tables hold ``states x options x actions``).
MAX_OC_OPTIONS = 1024

#: ``V_Ω(s')`` where Option-Critic bootstraps: the Boltzmann expectation or the max over options.
StateValue = Literal["expected", "max"]
#: Whether the termination at ``s'`` is learned before it is sampled, or sampled first.
TerminationOrder = Literal["update_then_sample", "sample_then_update"]
#: Where the intra-option policy gradient is taken: ``(s, ω, a)`` or ``(s', ω', a')``.
IntraUpdateAt = Literal["current", "next"]
#: Which ``Q_Ω(s, ω)`` the critic's TD error subtracts: the current one, or the one read on arrival.
TdReference = Literal["current", "on_arrival"]
#: Whether ``U(s', ·)`` and ``V_Ω(s')`` read ``Q_Ω`` before or after this step's critic update.
TargetValues = Literal["before_update", "after_update"]


@dataclass(frozen=True)
class OptionCriticConfig:
    """Option-Critic (Bacon, Harb and Precup 2017), tabular, options learned from scratch.

    One transition ``(s, ω, a, r, s')`` of Algorithm 1 of Bacon et al. learns the critic by
    intra-option Q-learning, ``Q_Ω(s, ω)`` and ``Q_U(s, ω, a)`` towards
    ``r + γ U(s', ω)`` with ``U(s', ω) = (1 − β_ω(s')) Q_Ω(s', ω) + β_ω(s') V_Ω(s')`` (their
    Eq. 2); the intra-option policy by ``θ += α_θ (Q_U − Q_Ω) ∇ ln π_ω(a|s)`` (their Theorem 1,
    with the baseline ``Q_Ω``); the termination by ``ϑ −= α_ϑ (Q_Ω(s', ω) − V_Ω(s') + ξ)
    ∇β_ω(s')`` (their Theorem 2). The paper leaves the order of these steps and a few choices
    open; the last five fields below name them. Their defaults are this project's reading; the
    other values are what Bacon et al.'s published four-rooms code does (``jeanharb/option_critic``,
    ``fourrooms/transfer.py``), and the preset ``option_critic_code`` sets all five
    (``docs/option_critic.md``).

    Attributes:
        n_options: Number of options learned.
        lr_critic: Step size of intra-option Q-learning of ``Q_Ω`` and ``Q_U``.
        lr_intra: Step size of the intra-option policy gradient. Our gradient of the Boltzmann
            log-policy carries its ``1/intra_temperature`` factor, ``(1[k = a] − π(k)) / T``; a
            code without it (Bacon et al.'s) with step size ``α`` is ours with ``α T``: their
            0.25 at ``T = 0.01`` is our 0.0025.
        lr_termination: Step size of the termination gradient.
        gamma: Discount ``γ``.
        temperature: Boltzmann temperature of the policy over options (over ``Q_Ω``).
        intra_temperature: Boltzmann temperature of the intra-option policies.
        deliberation_cost: ``ξ`` added to the termination advantage.
        state_value: ``V_Ω(s')`` in the target ``U(s', ω)`` and in the termination advantage.
            ``"expected"``: ``Σ_ω π_Ω(ω|s') Q_Ω(s', ω)`` under the Boltzmann policy over options
            (the definition of Sec. II of Li et al. and of Bacon et al.'s ``V_Ω``). ``"max"``:
            ``max_ω Q_Ω(s', ω)``, the greedy value of intra-option Q-learning (Sutton, Precup and
            Singh 1999), which Bacon et al.'s code uses in both places.
        termination_order: ``"update_then_sample"``: the termination of the option that ran,
            ``ϑ_ω(s')``, is learned, then ``β_ω(s')`` is sampled with the updated value and, if it
            fires, ``ω'`` is drawn after the step's updates. ``"sample_then_update"`` (Bacon et
            al.'s code): ``β_ω(s')`` is sampled first with ``ϑ`` as it is, ``ω'`` is drawn at once
            (before the critic learns), and the termination learned is that of ``ω'``, the option
            active after a possible switch: ``ϑ_ω'(s') −= α_ϑ (Q_Ω(s', ω') − V_Ω(s') + ξ)
            ∇β_ω'(s')``.
        intra_update_at: ``"current"``: the policy gradient is taken at ``(s, ω, a)`` after the
            critic learned from the transition. ``"next"`` (Bacon et al.'s code): it is taken one
            step later, at ``(s', ω', a')``, with ``a'`` drawn from ``π_ω'(·|s')`` before the
            update and then taken; ``Q_U(s', ω', a') − Q_Ω(s', ω')`` read after the critic's
            update. The first action of an episode is drawn with its option and never updated
            at; the state where an episode is truncated is.
        td_reference: The ``Q_Ω(s, ω)`` that the critic's TD error subtracts. ``"current"``: its
            value now. ``"on_arrival"`` (Bacon et al.'s code, its critic's ``last_value``): its
            value when the agent arrived in ``s``, read before that step's update; the two differ
            after a step that stays in ``s`` with ``ω``.
        target_values: ``"before_update"``: ``U(s', ω)`` and ``V_Ω(s')`` are computed once, from
            ``Q_Ω`` before this step's update of ``Q_Ω(s, ω)``, and serve both critics and the
            termination advantage. ``"after_update"`` (Bacon et al.'s code): ``Q_U``'s target and
            the termination advantage read ``Q_Ω(s', ·)`` after that update. They differ only
            when ``s' = s``.
    """

    method: ClassVar[str] = "oc"
    n_options: int = 4
    lr_critic: float = 0.5
    lr_intra: float = 10.0
    lr_termination: float = 5.0
    gamma: float = 0.99
    temperature: float = 0.001
    intra_temperature: float = 1.0
    deliberation_cost: float = 0.0
    state_value: StateValue = "expected"
    termination_order: TerminationOrder = "update_then_sample"
    intra_update_at: IntraUpdateAt = "current"
    td_reference: TdReference = "current"
    target_values: TargetValues = "before_update"

    def __post_init__(self) -> None:
        plain_fields(self)
        check_finite("deliberation_cost", self.deliberation_cost)
        check_count("n_options", self.n_options, 1, MAX_OC_OPTIONS)
        for name in ("lr_critic", "lr_intra", "lr_termination"):
            check_rate(name, getattr(self, name))
        check_range("gamma", self.gamma, 0.0, 1.0)
        check_positive("temperature", self.temperature, MIN_TEMPERATURE)
        check_positive("intra_temperature", self.intra_temperature, MIN_TEMPERATURE)
        check_choice("state_value", self.state_value, StateValue)
        check_choice("termination_order", self.termination_order, TerminationOrder)
        check_choice("intra_update_at", self.intra_update_at, IntraUpdateAt)
        check_choice("td_reference", self.td_reference, TdReference)
        check_choice("target_values", self.target_values, TargetValues)


@dataclass(frozen=True)
class ActorCriticConfig:
    """Actor-Critic on primitive actions: Boltzmann policy, one-step TD critic.

    Attributes:
        lr_policy: Step size of the policy gradient.
        lr_critic: Step size of the critic.
        gamma: Discount ``γ``.
        temperature: Boltzmann temperature.
    """

    method: ClassVar[str] = "ac"
    lr_policy: float = 5.0
    lr_critic: float = 0.5
    gamma: float = 0.99
    temperature: float = 1.0

    def __post_init__(self) -> None:
        plain_fields(self)
        check_rate("lr_policy", self.lr_policy)
        check_rate("lr_critic", self.lr_critic)
        check_range("gamma", self.gamma, 0.0, 1.0)
        check_positive("temperature", self.temperature, MIN_TEMPERATURE)
