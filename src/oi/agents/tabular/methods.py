"""The built-in tabular methods, registered in :mod:`oi.agents.registry`: AC, OC,
Option-Interruption and No-Interruption (Table I's four, in its order).

Each :class:`~oi.agents.registry.Method` names the config class, the agent class (which builds
itself, :meth:`~oi.agents.tabular.base.TabularAgent.build`, and says the shapes of what it
learns, :meth:`~oi.agents.tabular.base.TabularAgent.array_shapes`), the arrays it saves and its
compiled Four-Rooms loop (:mod:`oi.agents.tabular.loops`). Saving, loading, the compiled runner,
the presets and the command line find a method here by name; ``docs/methods.md`` shows how a new
one is added.
"""

from __future__ import annotations

from oi.agents.baseline_configs import ActorCriticConfig, OptionCriticConfig
from oi.agents.config import OptionInterruptionConfig
from oi.agents.registry import Method, register
from oi.agents.tabular.actor_critic import ActorCriticAgent
from oi.agents.tabular.agents import OptionInterruptionAgent
from oi.agents.tabular.loops import ac_loop, oc_loop, oi_loop
from oi.agents.tabular.option_critic import OptionCriticAgent

OI_ARRAYS = ("theta", "vartheta", "V", "Q")

AC = register(Method(
    name="ac", kind="tabular", config_class=ActorCriticConfig, label="AC",
    agent_class=ActorCriticAgent, arrays=("theta", "V"), compiled_loop=ac_loop))
OC = register(Method(
    name="oc", kind="tabular", config_class=OptionCriticConfig, label="OC",
    agent_class=OptionCriticAgent, arrays=("Q_omega", "Q_U", "theta_intra", "vartheta"),
    compiled_loop=oc_loop))
OI = register(Method(
    name="oi", kind="tabular", config_class=OptionInterruptionConfig, label="Option-Interruption",
    agent_class=OptionInterruptionAgent, arrays=OI_ARRAYS, compiled_loop=oi_loop))
NOINT = register(Method(
    name="noint", kind="tabular", config_class=OptionInterruptionConfig, label="No-Interruption",
    agent_class=OptionInterruptionAgent, arrays=OI_ARRAYS, compiled_loop=oi_loop,
    defaults={"interruption": False}))
