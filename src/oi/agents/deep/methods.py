"""The deep agents in the one method registry (:mod:`oi.agents.registry`).

Each deep agent is a :class:`oi.agents.registry.Method` of kind ``"deep"``: its config class
(whose ``agent`` class variable is the name saved in ``config.json`` and checkpoints), its
network builder ``(config, n_choices, observation_shape, n_features) -> nn.Module`` and the
actor that runs it. :func:`oi.agents.deep.config.agent_config`,
:func:`oi.agents.deep.config.agent_config_from_dict` and
:func:`oi.agents.deep.network.build_network` look the name up here; ``docs/deep.md`` ("Adding a
deep agent") shows how a new one is added.
"""

from __future__ import annotations

from oi.agents.deep.actor import Actor
from oi.agents.deep.config import DeepActorCriticConfig, DeepOptionInterruptionConfig
from oi.agents.deep.network import actor_critic_network, option_interruption_network
from oi.agents.registry import Method, register

OPTION_INTERRUPTION = register(Method(
    name=DeepOptionInterruptionConfig.agent,
    kind="deep",
    config_class=DeepOptionInterruptionConfig,
    label="Option-Interruption",
    agent_class=Actor,
    build_network=option_interruption_network,
))

ACTOR_CRITIC = register(Method(
    name=DeepActorCriticConfig.agent,
    kind="deep",
    config_class=DeepActorCriticConfig,
    label="Actor-Critic",
    agent_class=Actor,
    build_network=actor_critic_network,
))
