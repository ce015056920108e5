"""Hostile API calls: each raises :class:`oi.errors.ConfigError` (or a subclass) naming the bad
value, never a raw ``TypeError`` or ``AttributeError`` from deep inside (the NumPy numbers a
Gymnasium user passes are accepted: ``tests/options/test_gymnasium_sizes.py``)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from oi.agents.config import (
    ActorCriticConfig,
    OptionCriticConfig,
    OptionInterruptionConfig,
    preset,
)
from oi.agents.deep.config import DeepActorCriticConfig, DeepOptionInterruptionConfig, RunConfig
from oi.agents.tabular import ActorCriticAgent, OptionCriticAgent, OptionInterruptionAgent
from oi.agents.validate import check_count, check_positive, check_range, check_rate
from oi.envs.exploration.config import ExplorationConfig
from oi.envs.exploration.generator import HouseDistribution, HouseSpec, house_for_seed
from oi.envs.fourrooms import FourRoomsBlockedEnv, FourRoomsEnv
from oi.errors import ConfigError
from oi.experiments.paper.fig6 import Fig6Config
from oi.experiments.paper.problems import make_problem
from oi.experiments.studies.explorer import ExplorerSettings
from oi.experiments.studies.observations import ObservationSettings
from oi.experiments.sweep_file import sweep_from_dict
from oi.options import Option, OptionSet
from oi.utils.numbers import check_integer, check_real

MOVES = OptionSet([Option.one_step(f"move{a}", lambda s: True, a) for a in range(4)])
NAN32 = np.float32("nan")

#: (call, a fragment the message must hold: the field and the bad value).
HOSTILE: list[tuple[Callable[[], Any], str]] = [
    (lambda: MOVES.tabulate(True, 4), "n_states must be an integer"),
    (lambda: MOVES.tabulate(16, np.True_), "n_actions must be an integer"),
    (lambda: MOVES.tabulate(np.int64(0), 4), "n_states must be an integer >= 1, got np.int64(0)"),
    (lambda: MOVES.tabulate("16", 4), "n_states must be an integer"),
    (lambda: MOVES.tabulate(16.0, 4), "n_states must be an integer"),
    (lambda: MOVES.tabulate(None, 4), "n_states must be an integer"),
    (lambda: MOVES.tabulate(10**12, 4), "n_states must be an integer <= 10,000,000"),
    (lambda: MOVES.tabulate(16, 4, terminal_states=[np.int64(16)]), "terminal_states [16]"),
    (lambda: MOVES.tabulate(16, 4, terminal_states=[True]), "terminal_states [True]"),
    (lambda: MOVES.tabulate(16, 4, terminal_states=5), "terminal_states must be a sequence"),
    (lambda: MOVES.tabulate(16, 4, decode="identity"), "decode must be a function"),
    (lambda: Option("x", lambda s: True, lambda s: 0, max_steps=True), "max_steps must be"),
    (lambda: Option("x", lambda s: True, lambda s: 0, max_steps=np.float64(2.5)), "max_steps must be"),
    (lambda: OptionInterruptionConfig(lr_meta=True), "lr_meta must be a finite number >= 0, got True"),
    (lambda: OptionInterruptionConfig(lr_meta=NAN32), "lr_meta must be a finite number >= 0"),
    (lambda: OptionInterruptionConfig(lr_critic="0.5"), "lr_critic must be a finite number >= 0, got '0.5'"),
    (lambda: OptionInterruptionConfig(lr_termination=np.inf), "lr_termination must be a finite number"),
    (lambda: OptionInterruptionConfig(gamma=np.float64(1.5)), "gamma must lie in [0, 1], got 1.5"),
    (lambda: OptionInterruptionConfig(temperature=0), "temperature must be a finite number > 1e-06"),
    (lambda: OptionInterruptionConfig(interruption=1), "interruption must be true or false, got 1"),
    (lambda: OptionInterruptionConfig(interruption_after=np.float64(3)),
     "interruption_after must be an integer"),
    (lambda: OptionInterruptionConfig(interruption_after=-1), "interruption_after must be an integer >= 0"),
    (lambda: OptionInterruptionConfig(meta_update=["option"]), "meta_update must be one of"),
    (lambda: OptionInterruptionConfig(scale_decay=1), "scale_decay must lie in"),
    (lambda: OptionCriticConfig(n_options=True), "n_options must be an integer"),
    (lambda: OptionCriticConfig(n_options=10**9), "n_options must be an integer <= 1,024"),
    (lambda: ActorCriticConfig(lr_policy=-np.float32(1)), "lr_policy must be a finite number >= 0"),
    (lambda: preset("oi", "fourrooms", lr_bogus=1), "unknown setting(s) ['lr_bogus']"),
    (lambda: DeepActorCriticConfig(learning_rate=np.inf), "learning_rate must be a finite number"),
    (lambda: DeepActorCriticConfig(learning_rate=1e308), "learning_rate must be at most 1"),
    (lambda: DeepActorCriticConfig(rollout_steps=True), "rollout_steps must be an integer"),
    (lambda: DeepActorCriticConfig(rollout_steps=10**9), "rollout_steps must be an integer <= 8,192"),
    (lambda: DeepActorCriticConfig(adam_beta1=True), "adam_beta1 must lie in [0, 1), got True"),
    (lambda: DeepOptionInterruptionConfig(option_prior=(1.0, np.nan)), "option_prior must be"),
    (lambda: DeepOptionInterruptionConfig(option_prior=(True,)), "option_prior must be"),
    (lambda: RunConfig(workers=np.int64(0)), "workers must be an integer >= 1, got 0"),
    (lambda: RunConfig(workers=10**6), "workers must be an integer <= 256"),
    (lambda: RunConfig(seed=-1), "seed must be an integer >= 0, got -1"),
    (lambda: RunConfig(seed=2**64), "seed must be an integer <= 9,223,372,036,854,775,807"),
    (lambda: RunConfig(threads=True), "threads must be an integer"),
    (lambda: RunConfig(total_frames=10**20), "total_frames must be an integer <= 100,000,000"),
    (lambda: RunConfig(total_frames=0, episodes_per_worker=10**12), "the limit is 100,000,000"),
    (lambda: RunConfig(checkpoint_seconds=np.nan), "checkpoint_seconds must be a finite number"),
    (lambda: RunConfig(device=0), "device must be 'cpu' or 'cuda', got 0"),
    (lambda: RunConfig(map_name=None), "map_name must name a map, got None"),
    (lambda: ActorCriticAgent(True, 4), "n_states must be an integer"),
    (lambda: ActorCriticAgent(16, np.True_), "n_actions must be an integer"),
    (lambda: ActorCriticAgent(10**7, 10**4), "table entries"),
    (lambda: ActorCriticAgent(16, 4, seed=-1), "seed must be an integer >= 0, got -1"),
    (lambda: ActorCriticAgent(16, 4, {"lr_policy": 1}), "config must be a ActorCriticConfig"),
    (lambda: OptionCriticAgent(16, 4, ActorCriticConfig()), "config must be a OptionCriticConfig"),
    (lambda: OptionInterruptionAgent(MOVES.tabulate(16, 4), 4, max_duration=0), "max_duration"),
    (lambda: OptionInterruptionAgent({"names": ()}, 4), "tables must be oi.options.OptionTables"),
    (lambda: ExplorationConfig(step_length=np.nan), "step_length must be finite"),
    (lambda: ExplorationConfig(max_steps=10**12), "max_steps must be an integer in [1, 1000000]"),
    (lambda: ExplorationConfig(max_steps=True), "max_steps must be a number, got True"),
    (lambda: ExplorationConfig(min_steps=2.5), "min_steps must be an integer"),
    (lambda: HouseSpec(n_rooms=True).validate(), "n_rooms must be an integer"),
    (lambda: HouseSpec(width="12").validate(), "width must be a finite number"),
    (lambda: HouseDistribution(rooms=(4,)), "rooms must be (fewest, most)"),
    (lambda: HouseDistribution(rooms="48"), "rooms must be (fewest, most)"),
    (lambda: HouseDistribution(area_m2=(100.0, "x")), "area_m2 must be"),
    (lambda: HouseDistribution(corridor_probability=True), "corridor_probability must be"),
    (lambda: house_for_seed(-1), "house seed must be an integer >= 0, got -1"),
    (lambda: house_for_seed(1.5), "house seed must be an integer"),
    (lambda: ExplorerSettings(frames=True), "frames must be an integer"),
    (lambda: ExplorerSettings(frames=10**12), "the limit is 100,000,000"),
    (lambda: ExplorerSettings(eval_maps=10**6), "eval_maps must be an integer <= 10,000"),
    (lambda: ExplorerSettings(maps_dir=""), "maps_dir must name a folder"),
    (lambda: ObservationSettings(seeds=0), "seeds must be an integer >= 1, got 0"),
    (lambda: ObservationSettings(observations=("x-ray",)), "observation"),
    (lambda: ObservationSettings(observations="paper"), "observations must be a tuple"),
    (lambda: Fig6Config(runs=10**9), "the limit is 100,000,000"),
    (lambda: Fig6Config(workers=0), "workers must be an integer >= 1"),
    (lambda: Fig6Config(learning_rate=3.0), "learning_rate must be at most 1"),
    (lambda: sweep_from_dict({"experiment": "fourrooms", "grid": {"lr_meta": [1]}, "seeds": True}),
     "seeds must be an integer"),
    (lambda: sweep_from_dict({"experiment": "fourrooms", "grid": {"lr_meta": ["x"]}}),
     "lr_meta must be a number, got 'x'"),
    (lambda: sweep_from_dict({"experiment": "fourrooms", "grid": {"lr_meta": [1]},
                              "cpus_per_trial": np.inf}), "cpus_per_trial must be a positive number"),
    (lambda: FourRoomsBlockedEnv(max_block=True), "max_block must be an integer"),
    (lambda: FourRoomsBlockedEnv(max_block="20"), "max_block must be an integer"),
    (lambda: FourRoomsBlockedEnv(max_block=10**12), "max_block must be an integer <= 1,000,000"),
    (lambda: FourRoomsBlockedEnv(p_open=np.nan), "p_open must be a number in [0, 1]"),
    (lambda: FourRoomsEnv(slip_prob="1/3"), "slip_prob must be a number in [0, 1]"),
    (lambda: make_problem("oi/FourRooms-v0", "1000"), "max_steps must be an integer"),
    (lambda: make_problem(None), "unknown environment None"),
    (lambda: check_rate("lr", np.complex128(1)), "lr must be a finite number >= 0"),
    (lambda: check_positive("eps", np.float16(0)), "eps must be a finite number > 0"),
    (lambda: check_range("p", np.bool_(True), 0, 1), "p must lie in [0, 1], got np.True_"),
    (lambda: check_count("n", np.uint8(3), 5), "n must be an integer >= 5"),
    (lambda: check_integer("n", 10**5000, 0, 10),
     "n must be an integer <= 10, got an integer of about 5,001 digits"),
    (lambda: check_real("x", 10**400), "x must be a finite number"),
]


@pytest.mark.parametrize(("call", "needle"), HOSTILE, ids=[n for _, n in HOSTILE])
def test_hostile_call_raises_a_config_error_naming_the_value(call: Callable[[], Any],
                                                              needle: str) -> None:
    with pytest.raises(ConfigError) as err:
        call()
    assert needle in str(err.value)
    assert "\n" not in str(err.value)


def test_the_api_table_is_large() -> None:
    assert len(HOSTILE) >= 60
