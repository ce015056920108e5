"""Environments, registered with Gymnasium under the ``oi/`` namespace on ``import oi.envs``."""

from oi.envs.registration import register_envs

register_envs()
