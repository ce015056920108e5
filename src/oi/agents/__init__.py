"""Agents: tabular Option-Interruption and its baselines (No-Interruption, Option-Critic, AC)."""

from oi.agents.config import (
    ActorCriticConfig,
    OptionCriticConfig,
    OptionInterruptionConfig,
    config_from_dict,
    preset,
)
from oi.agents.tabular import (
    ActorCriticAgent,
    OptionCriticAgent,
    OptionInterruptionAgent,
    TabularAgent,
    load_agent,
    make_agent,
)

__all__ = [
    "ActorCriticAgent",
    "ActorCriticConfig",
    "OptionCriticAgent",
    "OptionCriticConfig",
    "OptionInterruptionAgent",
    "OptionInterruptionConfig",
    "TabularAgent",
    "config_from_dict",
    "load_agent",
    "make_agent",
    "preset",
]
