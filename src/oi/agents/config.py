"""One frozen, validated config per tabular agent; every field can be set from the command line.

The paper gives no learning rates. The defaults here are the ``fourrooms`` preset, chosen by the
sweep documented in the README (``oi sweep fourrooms``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from typing import Any, ClassVar, Literal, get_args, get_type_hints

from oi.errors import ConfigError

MetaUpdate = Literal["option", "nstep"]
TerminationRule = Literal["paper", "option_critic"]


def _check_rate(name: str, value: float) -> None:
    if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
        raise ConfigError(f"{name} must be a finite number >= 0, got {value!r}")


def _check_positive(name: str, value: float, minimum: float = 0.0) -> None:
    if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= minimum:
        raise ConfigError(f"{name} must be a finite number > {minimum:g}, got {value!r}")


#: Boltzmann temperatures below this make ``preference / T`` overflow.
MIN_TEMPERATURE = 1e-6


def _check_finite(name: str, value: float) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{name} must be a finite number, got {value!r}")


def _check_gamma(value: float) -> None:
    if not isinstance(value, (int, float)) or not 0.0 <= value <= 1.0:
        raise ConfigError(f"gamma must lie in [0, 1], got {value!r}")


def _check_choice(name: str, value: Any, kind: Any) -> None:
    allowed = get_args(kind)
    if value not in allowed:
        raise ConfigError(f"{name} must be one of {list(allowed)}, got {value!r}")


@dataclass(frozen=True)
class OptionInterruptionConfig:
    """Option-Interruption (Li et al. 2018, Sec. III) and, with ``interruption=False``, its
    No-Interruption ablation.

    Attributes:
        lr_meta: ``α_θ``, step size of the meta-policy gradient (Eq. 6).
        lr_termination: ``α_ϑ``, step size of the termination gradient (Eq. 7).
        lr_critic: ``α_v``, step size of the critic ``V_Ω``.
        gamma: Discount ``γ`` (the paper: 0.99).
        temperature: Boltzmann temperature of ``π_Ω``.
        interruption: Learn terminations and sample them at every step (the method); False: an
            option runs until its natural end and no termination is learned (No-Interruption).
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
        lr_option_value: Step size of ``Q_Ω`` (only used by ``termination_rule="option_critic"``).
    """

    method: ClassVar[str] = "oi"
    lr_meta: float = 20.0
    lr_termination: float = 10.0
    lr_critic: float = 0.25
    gamma: float = 0.99
    temperature: float = 1.0
    interruption: bool = True
    meta_update: MetaUpdate = "option"
    termination_rule: TerminationRule = "paper"
    deliberation_cost: float = 0.0
    lr_option_value: float = 0.5

    def __post_init__(self) -> None:
        for name in ("lr_meta", "lr_termination", "lr_critic", "lr_option_value"):
            _check_rate(name, getattr(self, name))
        _check_gamma(self.gamma)
        _check_positive("temperature", self.temperature, MIN_TEMPERATURE)
        _check_choice("meta_update", self.meta_update, MetaUpdate)
        _check_choice("termination_rule", self.termination_rule, TerminationRule)
        if not isinstance(self.interruption, bool):
            raise ConfigError(f"interruption must be true or false, got {self.interruption!r}")
        _check_finite("deliberation_cost", self.deliberation_cost)


@dataclass(frozen=True)
class OptionCriticConfig:
    """Option-Critic (Bacon, Harb and Precup 2017), tabular, options learned from scratch.

    Attributes:
        n_options: Number of options learned.
        lr_critic: Step size of intra-option Q-learning of ``Q_Ω`` and ``Q_U``.
        lr_intra: Step size of the intra-option policy gradient.
        lr_termination: Step size of the termination gradient.
        gamma: Discount ``γ``.
        temperature: Boltzmann temperature of the policy over options (over ``Q_Ω``).
        intra_temperature: Boltzmann temperature of the intra-option policies.
        deliberation_cost: ``ξ`` added to the termination advantage.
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

    def __post_init__(self) -> None:
        _check_finite("deliberation_cost", self.deliberation_cost)
        if not isinstance(self.n_options, int) or self.n_options < 1:
            raise ConfigError(f"n_options must be an integer >= 1, got {self.n_options!r}")
        for name in ("lr_critic", "lr_intra", "lr_termination"):
            _check_rate(name, getattr(self, name))
        _check_gamma(self.gamma)
        _check_positive("temperature", self.temperature, MIN_TEMPERATURE)
        _check_positive("intra_temperature", self.intra_temperature, MIN_TEMPERATURE)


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
        _check_rate("lr_policy", self.lr_policy)
        _check_rate("lr_critic", self.lr_critic)
        _check_gamma(self.gamma)
        _check_positive("temperature", self.temperature, MIN_TEMPERATURE)


AgentConfig = OptionInterruptionConfig | OptionCriticConfig | ActorCriticConfig

#: Methods of Table I and their config classes; ``noint`` is Option-Interruption without it.
METHODS: dict[str, type[AgentConfig]] = {
    "ac": ActorCriticConfig,
    "oc": OptionCriticConfig,
    "oi": OptionInterruptionConfig,
    "noint": OptionInterruptionConfig,
}

METHOD_LABELS = {
    "ac": "AC",
    "oc": "OC",
    "oi": "Option-Interruption",
    "noint": "No-Interruption",
}

#: Named presets: method -> field overrides of the class defaults.
PRESETS: dict[str, dict[str, dict[str, Any]]] = {
    "fourrooms": {
        "ac": {},
        "oc": {},
        "oi": {},
        "noint": {"interruption": False, "lr_critic": 0.1},
    },
}


def preset(method: str, name: str = "fourrooms", **overrides: Any) -> AgentConfig:
    """The config of ``method`` under preset ``name``, with ``overrides`` on top."""
    if method not in METHODS:
        raise ConfigError(f"unknown method {method!r}; expected one of {sorted(METHODS)}")
    if name not in PRESETS:
        raise ConfigError(f"unknown preset {name!r}; expected one of {sorted(PRESETS)}")
    values = {**PRESETS[name][method], **overrides}
    return config_from_dict(METHODS[method], values)


def config_from_dict(cls: type[AgentConfig], values: dict[str, Any]) -> AgentConfig:
    """Build ``cls`` from a dict, naming any unknown field."""
    known = {f.name for f in fields(cls)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ConfigError(
            f"unknown setting(s) {unknown} for {cls.__name__}; expected some of {sorted(known)}"
        )
    return cls(**values)


def parse_setting(cls: type[AgentConfig], key: str, text: str) -> Any:
    """Parse the text of one ``--set`` value into the type of field ``key`` of ``cls``."""
    hints = get_type_hints(cls)
    if key not in {f.name for f in fields(cls)}:
        raise ConfigError(
            f"unknown setting {key!r} for {cls.__name__}; expected one of "
            f"{sorted(f.name for f in fields(cls))}"
        )
    kind = hints[key]
    if kind is bool:
        if text.lower() in ("1", "true", "yes", "on"):
            return True
        if text.lower() in ("0", "false", "no", "off"):
            return False
        raise ConfigError(f"{key} must be true or false, got {text!r}")
    if kind is int:
        try:
            return int(text)
        except ValueError:
            raise ConfigError(f"{key} must be an integer, got {text!r}") from None
    if kind is float:
        try:
            return float(text)
        except ValueError:
            raise ConfigError(f"{key} must be a number, got {text!r}") from None
    return text


def config_to_dict(config: AgentConfig) -> dict[str, Any]:
    """Plain-JSON form of a config, with its method."""
    return {"method": type(config).method, **dataclasses.asdict(config)}
