"""The deep agents in the one method registry: the built-ins, configs saved by earlier code,
and a new deep agent added through the registry alone (docs/deep.md, "Adding a deep agent")."""

from __future__ import annotations

import json
import shutil
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import pytest
import torch
from torch import nn

from deep_helpers import small_run
from oi.agents.deep.actor import Actor
from oi.agents.deep.config import (
    DeepActorCriticConfig,
    DeepOptionInterruptionConfig,
    agent_config,
    agent_config_from_dict,
    run_config_from_dict,
)
from oi.agents.deep.network import (
    ActorCriticNet,
    HeadsOutput,
    OptionInterruptionNet,
    build_network,
    image_shape,
)
from oi.agents.registry import Method, methods, register, unregister
from oi.errors import ConfigError
from oi.runners.checkpoint import load_checkpoint
from oi.runners.run_folder import open_run_folder
from oi.runners.train import resume, train

SAVED = Path(__file__).parent / "saved"


def test_the_deep_agents_are_registered_with_their_config_network_and_actor() -> None:
    deep = methods("deep")
    assert {"oi", "ac"} <= set(deep)
    assert deep["oi"].config_class is DeepOptionInterruptionConfig
    assert deep["ac"].config_class is DeepActorCriticConfig
    assert deep["oi"].agent_class is Actor and deep["ac"].agent_class is Actor
    assert deep["oi"].label == "Option-Interruption" and deep["ac"].label == "Actor-Critic"
    assert isinstance(build_network("oi", 5), OptionInterruptionNet)
    assert isinstance(build_network(agent_config("ac")), ActorCriticNet)
    with pytest.raises(ConfigError, match=r"unknown agent 'ppo'; expected one of \('oi', 'ac'"):
        build_network("ppo")


@pytest.mark.parametrize("name", ["oi", "ac"])
def test_a_config_json_written_by_earlier_code_still_loads(name: str, tmp_path: Path) -> None:
    # Written by main e2fcf69's `oi train exploration --agent NAME --mode sync --map studio
    # --frames 4000 --seed 0 --threads 1 --log-every 1`.
    document = json.loads((SAVED / f"{name}_config.json").read_text())
    agent = agent_config_from_dict(document["agent"])
    assert type(agent) is methods("deep")[name].config_class
    assert json.loads(json.dumps(agent.to_dict())) == document["agent"]
    loaded = run_config_from_dict(document["run"]).to_dict()
    assert {k: loaded[k] for k in document["run"]} == document["run"]
    added = {k: v for k, v in loaded.items() if k not in document["run"]}
    assert added == {"envs_per_worker": 1}  # settings added since, at the value that means the same
    shutil.copy(SAVED / f"{name}_config.json", tmp_path / "config.json")
    _, opened, run = open_run_folder(tmp_path)
    assert opened == agent and run.map_name == "studio"


@dataclass(frozen=True)
class TinyConfig(DeepActorCriticConfig):
    """A toy deep agent: the AC baseline's losses on a network of one small layer."""

    agent: ClassVar[str] = "tiny_ac"
    hidden: int = 8


class TinyNet(nn.Module):
    """Average-pool the image to 4x4, one hidden layer, a policy and a value head."""

    def __init__(self, n_choices: int, observation_shape: tuple[int, ...], hidden: int) -> None:
        super().__init__()
        channels = image_shape(observation_shape)[0]
        self.pool = nn.AdaptiveAvgPool2d(4)
        self.body = nn.Linear(channels * 16, hidden)
        self.policy = nn.Linear(hidden, n_choices)
        self.value = nn.Linear(hidden, 1)

    def embed(self, observation: torch.Tensor) -> torch.Tensor:
        x = observation.float() / 255.0
        x = x.unsqueeze(1) if x.dim() == 3 else x
        return torch.relu(self.body(self.pool(x).flatten(1)))

    def state_value(self, observation: torch.Tensor) -> torch.Tensor:
        return self.value(self.embed(observation)).squeeze(-1)

    def forward(self, observation: torch.Tensor, features: torch.Tensor | None = None) -> HeadsOutput:
        h = self.embed(observation)
        return HeadsOutput(self.policy(h), self.value(h).squeeze(-1), None)


def tiny_network(config: Any, n_choices: int, observation_shape: tuple[int, ...],
                 n_features: int = 0) -> TinyNet:
    return TinyNet(n_choices, observation_shape, 8 if config is None else config.hidden)


@pytest.fixture
def tiny() -> Iterator[Method]:
    method = register(Method(name="tiny_ac", kind="deep", config_class=TinyConfig, label="Tiny AC",
                             agent_class=Actor, build_network=tiny_network, defaults={"hidden": 4}))
    try:
        yield method
    finally:
        unregister("tiny_ac")


def test_a_deep_agent_added_through_the_registry_alone_trains_saves_and_resumes(
        tiny: Method, tmp_path: Path) -> None:
    agent = agent_config("tiny_ac", entropy_coef=0.01)
    assert isinstance(agent, TinyConfig) and agent.hidden == 4  # the method's defaults
    folder, counters = train(agent, small_run(total_frames=80, checkpoint_every=1), tmp_path,
                             show_progress=False, tensorboard=False)
    assert counters["updates"] == 4 and folder.path.name.startswith("exploration__tiny_ac__0__")
    state = load_checkpoint(folder.checkpoint, expected_agent="tiny_ac")
    assert set(state["model"]) == {"body.weight", "body.bias", "policy.weight", "policy.bias",
                                   "value.weight", "value.bias"}
    assert state["model"]["body.weight"].shape == (4, 16)
    _, opened, _ = open_run_folder(folder.path)
    assert opened == agent
    again, more = resume(folder.path, show_progress=False, tensorboard=False)
    assert more["frames"] == 80 and again.path == folder.path
    with pytest.raises(ConfigError, match="unknown agent 'tiny_ac'"):
        unregister("tiny_ac")
        agent_config("tiny_ac")
