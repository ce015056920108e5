"""Run folders, named like CleanRL's: ``{env}__{agent}__{seed}__{time}``.

A run folder holds ``config.json`` (every hyperparameter, the master seed), ``checkpoint.pt``,
``episodes.csv``, ``scalars.csv`` and TensorBoard event files.
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from oi.agents.deep.config import (
    DeepActorCriticConfig,
    RunConfig,
    agent_config_from_dict,
    optimizer_record,
    run_config_from_dict,
)
from oi.errors import CheckpointError, ConfigError
from oi.runners.checkpoint import CHECKPOINT_NAME, checkpoint_config, load_checkpoint
from oi.runners.trust import check_trusted
from oi.utils.atomic import write_json

#: Environment id of the runs, and its short name in folder names.
ENV_ID = "oi/Exploration-v0"
ENV_SHORT = "exploration"


@dataclass(frozen=True)
class RunFolder:
    """Paths of one run.

    Attributes:
        path: The folder.
    """

    path: Path

    @property
    def config(self) -> Path:
        """config.json."""
        return self.path / "config.json"

    @property
    def checkpoint(self) -> Path:
        """checkpoint.pt."""
        return self.path / CHECKPOINT_NAME

    @property
    def episodes_csv(self) -> Path:
        """One row per finished episode."""
        return self.path / "episodes.csv"

    @property
    def scalars_csv(self) -> Path:
        """One row per logged scalar."""
        return self.path / "scalars.csv"


def config_document(agent: DeepActorCriticConfig, run: RunConfig) -> dict[str, Any]:
    """The content of config.json: the settings as given, and (``optimizer``) the learning rate
    and Adam decays the run's mode steps with (:func:`oi.agents.deep.config.optimizer_record`)."""
    return {"env_id": ENV_ID, "seed": run.seed, "agent": agent.to_dict(), "run": run.to_dict(),
            "optimizer": optimizer_record(agent, run)}


def create_run_folder(out: str | Path, agent: DeepActorCriticConfig, run: RunConfig) -> RunFolder:
    """Make ``out/{env}__{agent}__{seed}__{time}`` and write its config.json."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    base = Path(out) / f"{ENV_SHORT}__{agent.agent}__{run.seed}__{stamp}"
    path, k = base, 1
    while path.exists():
        k += 1
        path = base.with_name(f"{base.name}-{k}")
    path.mkdir(parents=True)
    folder = RunFolder(path)
    write_json(folder.config, config_document(agent, run))
    return folder


def open_run_folder(path: str | Path, *, trust_code: bool = False
                    ) -> tuple[RunFolder, DeepActorCriticConfig, RunConfig]:
    """An existing run folder with its configs.

    A folder may come from someone else: its config.json's options and environment id are
    imported later only if they are built-in names, or if ``trust_code`` (:mod:`oi.runners.trust`).

    Args:
        path: The run folder.
        trust_code: Allow the folder to name modules to import (a ``package.module:function``
            options factory, a ``module:Name-v0`` environment id).

    Raises:
        CheckpointError: no such folder (or a file instead), or no readable config.json in it.
        UntrustedCodeError: the config names a module to import and ``trust_code`` is false
            (nothing was imported).
    """
    folder = RunFolder(Path(path))
    if folder.path.is_file():
        raise CheckpointError(
            f"{str(path)!r} is a file; expected a run folder (the folder holding {CHECKPOINT_NAME})"
        )
    if not folder.path.is_dir():
        raise CheckpointError(f"run folder {str(path)!r} does not exist")
    if not folder.config.is_file():
        raise CheckpointError(f"run folder {str(path)!r} has no config.json")
    try:
        doc = json.loads(folder.config.read_text())
        agent, run = agent_config_from_dict(doc["agent"]), run_config_from_dict(doc["run"])
    except (ValueError, KeyError, TypeError, ConfigError) as err:  # ValueError: JSON, UTF-8
        raise CheckpointError(f"config.json of {str(path)!r} is malformed: {err}") from err
    check_trusted(f"run folder {str(path)!r}", options=[run.options], env_ids=[run.env_id],
                  trust_code=trust_code)
    return folder, agent, run


class CheckpointClock:
    """When to checkpoint: every ``run.checkpoint_every`` updates, and whenever
    ``run.checkpoint_seconds`` have passed since the last checkpoint (so that a kill loses at most
    that much wall time)."""

    def __init__(self, run: RunConfig, start_updates: int = 0) -> None:
        self.every = run.checkpoint_every
        self.seconds = run.checkpoint_seconds
        self.next_update = (start_updates // self.every + 1) * self.every
        self._last = time.monotonic()

    def due(self, updates: int) -> bool:
        """Whether a checkpoint is due after ``updates`` updates."""
        return updates >= self.next_update or time.monotonic() - self._last >= self.seconds

    def reset(self, updates: int) -> None:
        """A checkpoint was written after ``updates`` updates."""
        self._last = time.monotonic()
        self.next_update = (updates // self.every + 1) * self.every


def load_weights(model: Any, state: Mapping[str, Any], folder: RunFolder) -> None:
    """Load a checkpoint's weights into ``model``.

    Raises:
        CheckpointError: the weights do not fit the network (another agent, options or
            observation shape).
    """
    try:
        model.load_state_dict(state["model"])
    except RuntimeError as err:
        raise CheckpointError(
            f"weights in {str(folder.checkpoint)!r} do not fit the network of this run: {err}"
        ) from err


def init_weights(model: Any, agent: DeepActorCriticConfig, run: RunConfig) -> None:
    """Load the weights ``run.init`` names (a run folder or a checkpoint file) into ``model``.

    Only the network is taken, read weights-only. The source must be a network of this run's
    kind: the same agent, heads (and their size), options and observation (and environment);
    then its tensors must fit ``model`` exactly.

    Raises:
        CheckpointError: no readable checkpoint there, one of another kind (the message names
            each difference), or weights that do not fit.
    """
    where = Path(run.init)
    state = load_checkpoint(where / CHECKPOINT_NAME if where.is_dir() else where)
    source = checkpoint_config(state)
    theirs_agent: dict[str, Any] = source["agent"] if isinstance(source.get("agent"), dict) else {}
    theirs_run: dict[str, Any] = source["run"] if isinstance(source.get("run"), dict) else {}
    mine_agent = agent.to_dict()
    differences = []
    if state["agent"] != agent.agent:
        differences.append(f"agent {state['agent']!r}, this run's {agent.agent!r}")
    for key, default in (("heads", "per_option"), ("score_hidden", 64)):
        if key in mine_agent and theirs_agent.get(key, default) != mine_agent[key]:
            differences.append(f"{key} {theirs_agent.get(key, default)!r}, this run's {mine_agent[key]!r}")
    for key, default in (("env_id", ENV_ID), ("options", "moves")):
        if theirs_run.get(key, default) != getattr(run, key):
            differences.append(f"{key} {theirs_run.get(key, default)!r}, this run's {getattr(run, key)!r}")
    theirs_kwargs = theirs_run["env_kwargs"] if isinstance(theirs_run.get("env_kwargs"), dict) else {}
    theirs_obs = theirs_kwargs.get("observation", "paper")
    mine_obs = run.env_kwargs.get("observation", "paper")
    if theirs_obs != mine_obs:
        differences.append(f"observation {theirs_obs!r}, this run's {mine_obs!r}")
    if differences:
        raise CheckpointError(f"init {run.init!r} holds another kind of network than this run's: "
                              f"{'; '.join(differences)}")
    try:
        model.load_state_dict(state["model"])
    except RuntimeError as err:
        first = str(err).strip().splitlines()
        raise CheckpointError(f"the weights of init {run.init!r} do not fit this run's network: "
                              f"{' '.join(x.strip() for x in first[:3])}") from err
