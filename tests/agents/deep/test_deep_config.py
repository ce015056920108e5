"""Configs reject bad values with messages naming them."""

from __future__ import annotations

import pytest

from oi.agents.deep.config import (
    DeepOptionInterruptionConfig,
    RunConfig,
    agent_config,
    agent_config_from_dict,
    run_config_from_dict,
)
from oi.errors import ConfigError


def test_unknown_agent() -> None:
    with pytest.raises(ConfigError, match=r"unknown agent 'ppo'.*'oi', 'ac'"):
        agent_config("ppo")


def test_field_of_another_agent() -> None:
    with pytest.raises(ConfigError, match="termination_credit"):
        agent_config("ac", termination_credit="sampled_state")


@pytest.mark.parametrize(
    ("fields", "match"),
    [
        ({"workers": 0}, "workers must be an integer >= 1, got 0"),
        ({"mode": "hogwild"}, "mode must be one of"),
        ({"total_frames": 0, "episodes_per_worker": 0}, "total_frames or episodes_per_worker"),
        ({"device": "tpu"}, "device must be"),
        ({"mode": "async", "workers": 16, "envs_per_worker": 3}, "envs_per_worker 3 must divide workers 16"),
        ({"mode": "sync", "envs_per_worker": 2}, "envs_per_worker 2 applies to async mode"),
        ({"mode": "async", "envs_per_worker": 0}, "envs_per_worker must be"),
    ],
)
def test_bad_run_config(fields: dict[str, object], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        RunConfig(**fields)  # type: ignore[arg-type]


def test_bad_agent_values() -> None:
    with pytest.raises(ConfigError, match="gamma"):
        agent_config("oi", gamma=1.5)
    with pytest.raises(ConfigError, match=r"greedy_termination must be one of .*'forever'"):
        DeepOptionInterruptionConfig(greedy_termination="forever")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="interruption_after must be an integer >= 0, got -1"):
        DeepOptionInterruptionConfig(interruption_after=-1)


def test_round_trip_through_plain_dicts() -> None:
    agent = agent_config("oi", learning_rate=1e-3, termination_credit="sampled_state",
                         interruption_after=3)
    assert agent_config_from_dict(agent.to_dict()) == agent
    run = RunConfig(workers=3, seed=7, options="moves-one-step", env_kwargs={"observation": "paper"})
    assert run_config_from_dict(run.to_dict()) == run


@pytest.mark.parametrize(
    "fields",
    [
        {"entropy_coef": float("inf")},
        {"learning_rate": float("inf")},
        {"max_grad_norm": float("nan")},
        {"termination_coef": float("inf")},
    ],
)
def test_infinite_coefficients_are_refused(fields: dict[str, float]) -> None:
    """``--entropy-coef inf`` used to start training and crash on NaN probabilities."""
    with pytest.raises(ConfigError, match="must be a finite number"):
        agent_config("oi", **fields)


def test_shared_vocabulary_with_the_tabular_agent() -> None:
    """Tabular and deep Option-Interruption share their interruption settings, names and
    validators."""
    import dataclasses

    from oi.agents.config import InterruptionSettings, OptionInterruptionConfig

    shared = {f.name for f in dataclasses.fields(InterruptionSettings)}
    deep = {f.name for f in dataclasses.fields(DeepOptionInterruptionConfig)}
    tabular = {f.name for f in dataclasses.fields(OptionInterruptionConfig)}
    assert shared <= deep and shared <= tabular
    for cls in (DeepOptionInterruptionConfig, OptionInterruptionConfig):
        with pytest.raises(ConfigError, match="termination_credit must be one of"):
            cls(termination_credit="everywhere")  # type: ignore[arg-type]


def test_old_run_folders_config_is_read() -> None:
    """A config.json of oi 0.1 (option_mode, termination_greedy_threshold) still loads."""
    old = {"agent": "oi", "option_mode": "straight", "termination_greedy_threshold": 0.5,
           "learning_rate": 1e-3}
    assert agent_config_from_dict(old).learning_rate == 1e-3


def test_a3c_processes_that_step_several_environments_step_at_the_rate_of_their_number() -> None:
    from oi.agents.deep.config import effective_optimizer

    config = agent_config("oi", learning_rate=1e-3)
    run = RunConfig(mode="async", workers=16, envs_per_worker=4)
    assert run.update_processes == 4
    assert effective_optimizer(config, run).learning_rate == pytest.approx(1e-3 / 4)
    assert RunConfig(mode="async", workers=16).update_processes == 16  # the paper's A3C
