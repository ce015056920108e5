"""Configs of every agent: one vocabulary, one set of validators.

Tabular and deep Option-Interruption are two representations of the same method, so what they
share is named once, in :class:`InterruptionSettings`: the discount, whether options are
interrupted, which state Eq. 7 credits, the interruption schedule, and how a trained agent is
deployed (greedy execution). Each agent's own config (this module for the tabular agents,
:mod:`oi.agents.deep.config` for the deep ones) adds its learning rates and checks every field with
the validators below.

The paper gives no learning rates. The ``fourrooms`` preset holds the values of the sweep
documented in the README (``oi sweep fourrooms``); the class defaults of
:class:`OptionInterruptionConfig` are scale-free (advantages divided by a running scale) so that
they work across reward scales.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar, Literal, get_type_hints

from oi.agents import registry
from oi.agents.baseline_configs import ActorCriticConfig, OptionCriticConfig
from oi.agents.presets import PRESETS
from oi.agents.validate import (
    MIN_TEMPERATURE,
    check_bool,
    check_choice,
    check_count,
    check_finite,
    check_positive,
    check_range,
    check_rate,
    plain_fields,
)
from oi.errors import ConfigError
from oi.utils.settings import typed_setting

#: Metadata key of a config field written to saved configs only where it is not None (a setting
#: added later whose None means the earlier behaviour: results files stay byte-identical).
SAVED_WHEN_SET = "saved_when_set"

MetaUpdate = Literal["option", "nstep"]
TerminationRule = Literal["paper", "option_critic"]
#: Which states Eq. 7 credits: every state the option acted from (Algorithm 1 read literally,
#: including the state where it started, where β_ω was never drawn), or only those where β_ω was
#: drawn (the option had continued into them).
TerminationCredit = Literal["acting_state", "sampled_state"]
#: How a trained agent runs its options when deployed greedily (see :func:`greedy_interrupts`).
GreedyTermination = Literal["threshold", "sampled", "preferred", "value", "never", "loop_free"]
#: How advantages are scaled before the policy and termination steps (tabular agents).
AdvantageScale = Literal["none", "rms", "reward"]


@dataclass(frozen=True)
class InterruptionSettings:
    """What every Option-Interruption agent, tabular or deep, is configured by.

    Attributes:
        gamma: Discount ``γ`` (the paper: 0.99).
        interruption: Learn terminations and sample them at every state the option reaches (the
            method); False: an option runs until its natural end and no termination is learned
            (No-Interruption).
        termination_credit: ``"acting_state"``: Eq. 7 at every state the option acted from
            (Algorithm 1 read literally, including the state where the option started, where
            ``β_ω`` was never drawn); ``"sampled_state"``: only at states where ``β_ω`` was drawn.
        interruption_after: The interruption schedule (Sec. V: "disable the termination function
            at first to protect our fragile robot"): options are not interrupted during the
            first this-many episodes (terminations still learn).
        interruption_ramp: Then, over this many episodes, the chance of acting on a termination
            draw rises linearly from 0 to 1 (0: at once).
        greedy_termination: How a deployed (greedy) agent treats terminations: the option is
            always the most preferred available one; ``"sampled"`` (the default, chosen by
            ``oi reproduce deployment``: the only rule that neither loops nor falls behind the
            agent's own sampled behaviour on any measured task) draws the termination
            (``u < β_ω(s)``); ``"threshold"`` interrupts where ``β_ω(s) > 1/2``;
            ``"preferred"`` interrupts where ``β_ω(s) > 1/2`` and another option is preferred
            (Sutton, Precup and Singh 1999, Sec. 5); ``"value"`` interrupts where another option
            has a higher learned value ``Q_Ω(s, ·)`` (tabular only); ``"never"`` runs options to
            their natural end; ``"loop_free"`` is ``"preferred"`` choosing, in a state it has
            been in before this episode, among the options it started there least often
            (:mod:`oi.agents.deployment`).
    """

    gamma: float = 0.99
    interruption: bool = True
    termination_credit: TerminationCredit = "acting_state"
    interruption_after: int = 0
    interruption_ramp: int = 0
    greedy_termination: GreedyTermination = "sampled"

    def check_interruption_settings(self) -> None:
        """Validate the shared fields (each config calls it from ``__post_init__``)."""
        check_range("gamma", self.gamma, 0.0, 1.0)
        check_bool("interruption", self.interruption)
        check_choice("termination_credit", self.termination_credit, TerminationCredit)
        check_count("interruption_after", self.interruption_after)
        check_count("interruption_ramp", self.interruption_ramp)
        check_choice("greedy_termination", self.greedy_termination, GreedyTermination)

    def interrupt_weight(self, episodes_done: int) -> float:
        """The schedule's weight after ``episodes_done`` finished episodes: 0 before
        ``interruption_after``, then rising linearly to 1 over ``interruption_ramp`` episodes."""
        return interrupt_weight(episodes_done, self.interruption_after, self.interruption_ramp)


def interrupt_weight(episodes_done: int, after: int, ramp: int) -> float:
    """The interruption schedule: 0 for ``episodes_done < after``, then linear to 1 over ``ramp``."""
    if episodes_done < after:
        return 0.0
    if ramp <= 0:
        return 1.0
    return min(1.0, (episodes_done - after + 1) / ramp)


@dataclass(frozen=True)
class OptionInterruptionConfig(InterruptionSettings):
    """Tabular Option-Interruption (Li et al. 2018, Sec. III) and, with ``interruption=False``,
    its No-Interruption ablation.

    Attributes:
        lr_meta: ``α_θ``, step size of the meta-policy gradient (Eq. 6).
        lr_termination: ``α_ϑ``, step size of the termination gradient (Eq. 7).
        lr_critic: ``α_v``, step size of the critic ``V_Ω``.
        temperature: Boltzmann temperature of ``π_Ω``.
        meta_update: ``"option"``: Eq. (6) at the option's end with the option's return, and the
            critic and Eq. (7) by one-step TD at every step (the paper's Sec. III-B and its "all
            value functions are updated by one-step learning"). ``"nstep"``: Algorithm 1, where
            the critic and terminations use the n-step returns ``R_i`` inside the option, applied
            when the option ends.
        termination_rule: ``"paper"``: Eq. (7), ``ϑ -= α_ϑ A ∇β_ω(s_t)`` with the TD error (or
            Algorithm 1's ``R_i − V(s_i)``) at the state the option acted from. ``"option_critic"``:
            Bacon et al.'s termination gradient ``ϑ -= α_ϑ (Q_Ω(s', ω) − V_Ω(s') + ξ) ∇β_ω(s')``, with
            ``Q_Ω`` learned by intra-option TD.
        deliberation_cost: ``ξ`` added to the option-critic termination advantage (Harb et al.
            2018); ignored by the paper's rule.
        lr_option_value: Step size of ``Q_Ω`` (intra-option TD; read by the option-critic rule and
            by ``greedy_termination="value"``).
        learn_option_values: Whether ``Q_Ω`` is learned during training. ``None`` (the default,
            the behaviour of every earlier version): where something reads it, the option-critic
            termination rule or ``greedy_termination="value"``; ``True``: always (so that a
            trained agent can be deployed with ``"value"`` whatever its training setting);
            ``False``: never (refused with the option-critic rule or ``"value"``, which read it).
            Saved configs record it where it is not ``None``.
        advantage_scale: ``"none"``: the advantages of Eq. 6 and Eq. 7 as they are (the
            ``fourrooms`` preset); ``"rms"``: each divided by its running root mean square, so
            the step sizes do not depend on the reward's scale (the default); ``"reward"``:
            divided by the largest absolute reward seen.
        scale_decay: Decay of the running mean squares (``"rms"``), bias-corrected.

    The default step sizes (``lr_meta`` 1, ``lr_termination`` 3, ``lr_critic`` 0.5, with
    ``advantage_scale="rms"``) come from a sweep over seven tasks with rewards from a single 1
    (Four-Rooms) to −1 per step with −100 (CliffWalking) and +20/−10 (Taxi), slippery or not
    (``docs/sweeps/scale_free_defaults.json``): the best mean of the per-task normalised scores,
    and within 0.82 of the best setting on every task.
    """

    method: ClassVar[str] = "oi"
    lr_meta: float = 1.0
    lr_termination: float = 3.0
    lr_critic: float = 0.5
    temperature: float = 1.0
    meta_update: MetaUpdate = "option"
    termination_rule: TerminationRule = "paper"
    deliberation_cost: float = 0.0
    lr_option_value: float = 0.5
    advantage_scale: AdvantageScale = "rms"
    scale_decay: float = 0.999
    learn_option_values: bool | None = field(default=None, metadata={SAVED_WHEN_SET: True})

    def __post_init__(self) -> None:
        plain_fields(self)
        self.check_interruption_settings()
        for name in ("lr_meta", "lr_termination", "lr_critic", "lr_option_value"):
            check_rate(name, getattr(self, name))
        check_positive("temperature", self.temperature, MIN_TEMPERATURE)
        check_choice("meta_update", self.meta_update, MetaUpdate)
        check_choice("termination_rule", self.termination_rule, TerminationRule)
        check_finite("deliberation_cost", self.deliberation_cost)
        check_choice("advantage_scale", self.advantage_scale, AdvantageScale)
        check_range("scale_decay", self.scale_decay, 0.0, 0.999999)
        if self.learn_option_values is not None:
            check_bool("learn_option_values", self.learn_option_values)
        if self.learn_option_values is False and self.reads_option_values:
            raise ConfigError(
                "learn_option_values=False leaves Q_Ω unlearned, but "
                + ("termination_rule='option_critic'" if self.termination_rule == "option_critic"
                   else "greedy_termination='value'")
                + " reads it; set learn_option_values to True or None")

    @property
    def reads_option_values(self) -> bool:
        """Whether the settings read ``Q_Ω`` (the option-critic rule, value-based deployment)."""
        return self.termination_rule == "option_critic" or self.greedy_termination == "value"

    @property
    def learns_option_values(self) -> bool:
        """Whether training learns ``Q_Ω``: ``learn_option_values``, or where it is None, whether
        the settings read it (:attr:`reads_option_values`)."""
        if self.learn_option_values is None:
            return self.reads_option_values
        return self.learn_option_values


AgentConfig = OptionInterruptionConfig | OptionCriticConfig | ActorCriticConfig

#: The built-in methods of Table I and their config classes, in the order that numbers their runs'
#: seeds (:data:`oi.experiments.runs.METHOD_NUMBER`). Every tabular method, these and any added
#: with :func:`oi.agents.registry.register`, is found through the registry.
METHODS: dict[str, type[AgentConfig]] = {
    "ac": ActorCriticConfig,
    "oc": OptionCriticConfig,
    "oi": OptionInterruptionConfig,
    "noint": OptionInterruptionConfig,
}


def method_of(config: Any) -> str:
    """The name of the registered tabular method ``config`` belongs to.

    Among the methods registered with exactly ``config``'s class, the one whose
    :attr:`~oi.agents.registry.Method.defaults` ``config`` holds, the most specific (the most
    defaults) first, then the first registered: an Option-Interruption config is ``noint``
    without interruption and ``oi`` with it. A new method sharing a config class is recognised
    by its defaults; give it a default no other method's configs hold, or its own class.
    """
    best, matched = None, -1
    for name, entry in registry.methods("tabular").items():
        if type(config) is not entry.config_class or len(entry.defaults) <= matched:
            continue
        if all(getattr(config, key, _MISSING) == value for key, value in entry.defaults.items()):
            best, matched = name, len(entry.defaults)
    if best is None:
        raise ConfigError(f"no registered tabular method takes a {type(config).__name__}")
    return best


_MISSING = object()


def preset(method: str, name: str = "fourrooms", **overrides: Any) -> AgentConfig:
    """The config of registered tabular ``method`` under preset ``name``: the config class's
    defaults, then the method's own (:attr:`~oi.agents.registry.Method.defaults`), then the
    preset's (none for a method the preset does not name), then ``overrides``."""
    known = registry.methods("tabular")
    if method not in known:
        raise ConfigError(f"unknown method {method!r}; expected one of {sorted(known)}")
    entry = known[method]
    if name not in PRESETS:
        raise ConfigError(f"unknown preset {name!r}; expected one of {sorted(PRESETS)}")
    values = {**entry.defaults, **PRESETS[name].get(method, {}), **overrides}
    return config_from_dict(entry.config_class, values)  # type: ignore[no-any-return]


def config_from_dict(cls: type[Any], values: dict[str, Any]) -> Any:
    """Build ``cls`` from a dict, naming any unknown field."""
    known = {f.name for f in fields(cls)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ConfigError(
            f"unknown setting(s) {unknown} for {cls.__name__}; expected some of {sorted(known)}"
        )
    return cls(**values)


def parse_setting(cls: type[Any], key: str, text: str) -> Any:
    """Parse the text of one ``--set`` value into the type of field ``key`` of ``cls``."""
    hints = get_type_hints(cls)
    if key not in {f.name for f in fields(cls)}:
        raise ConfigError(
            f"unknown setting {key!r} for {cls.__name__}; expected one of "
            f"{sorted(f.name for f in fields(cls))}"
        )
    return typed_setting(key, text, hints[key])


def config_to_dict(config: AgentConfig) -> dict[str, Any]:
    """Plain-JSON form of a config, with its method (:func:`config_values`)."""
    return {"method": type(config).method, **config_values(config)}


def config_values(config: Any) -> dict[str, Any]:
    """A config's fields by name, those marked :data:`SAVED_WHEN_SET` only where not None."""
    values = dataclasses.asdict(config)
    for f in fields(config):
        if f.metadata.get(SAVED_WHEN_SET) and values[f.name] is None:
            del values[f.name]
    return values


__all__ = [
    "MIN_TEMPERATURE", "PRESETS", "ActorCriticConfig", "AgentConfig", "InterruptionSettings",
    "OptionCriticConfig", "OptionInterruptionConfig", "check_bool", "check_choice", "check_count",
    "check_finite", "check_positive", "check_range", "check_rate", "config_from_dict",
    "config_to_dict", "config_values", "interrupt_weight", "method_of", "parse_setting", "preset",
]
