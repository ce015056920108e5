"""The pretrained explorer shipped inside the package, and how it is read.

The model is a folder of four files (``oi/models/explorer/`` in the package, package data):

* ``weights.pt``: the network's state dict, a plain ``{name: tensor}`` dict saved with
  ``torch.save``, read with ``torch.load(..., weights_only=True)`` (nothing but tensors is ever
  unpickled; a file holding anything else is refused);
* ``config.json``: the run's config, the schema of a run folder's ``config.json``
  (``env_id``, ``seed``, ``agent``, ``run``, ``optimizer``);
* ``deployment.json``: which policy it deploys (greedy with its rule, or sampled) and the
  validation figures that chose it, as a run folder's ``deployment.json``;
* ``provenance.json``: how it was made (the commands, seed, git commit, date, training size) and
  its evaluated figures with what they were compared with; it also holds the SHA-256 of the other
  three files, checked when the model is read.

Its options and environment are built-in names only (:func:`oi.models.ship.ship` refuses
anything else, and :func:`load_explorer` checks again), so it runs without ``--trust-code``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path
from typing import Any

from oi.errors import CheckpointError

#: The shipped explorer's folder inside the package.
EXPLORER_DIR = Path(__file__).resolve().parent / "explorer"
#: File names of a shipped model.
WEIGHTS_NAME = "weights.pt"
CONFIG_NAME = "config.json"
DEPLOYMENT_NAME = "deployment.json"
PROVENANCE_NAME = "provenance.json"
#: The files whose digests ``provenance.json`` records.
HASHED = (WEIGHTS_NAME, CONFIG_NAME, DEPLOYMENT_NAME)
#: Largest a shipped model may be, all four files together (bytes).
MAX_MODEL_BYTES = 8 * 1024 * 1024
#: Version of the layout above.
MODEL_FORMAT = 1


def file_digest(path: Path) -> str:
    """The SHA-256 of a file, hex."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def model_bytes(folder: str | Path = EXPLORER_DIR) -> int:
    """Bytes of a shipped model's four files together."""
    base = Path(folder)
    return sum((base / name).stat().st_size for name in (*HASHED, PROVENANCE_NAME)
               if (base / name).is_file())


def _read_json(folder: Path, name: str) -> dict[str, Any]:
    path = folder / name
    if not path.is_file():
        raise CheckpointError(f"shipped model {str(folder)!r} has no {name}; ship one with `oi ship "
                              "RUN_DIR`")
    try:
        doc = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise CheckpointError(f"{str(path)!r} is not readable JSON: {err}") from err
    if not isinstance(doc, dict):
        raise CheckpointError(f"{str(path)!r} is not a JSON object")
    return doc


def read_provenance(folder: str | Path = EXPLORER_DIR) -> dict[str, Any]:
    """``provenance.json`` of a shipped model.

    Raises:
        CheckpointError: no model there, or an unreadable file.
    """
    return _read_json(Path(folder), PROVENANCE_NAME)


def read_deployment(folder: str | Path = EXPLORER_DIR) -> dict[str, Any]:
    """``deployment.json`` of a shipped model (``policy``: ``"greedy"`` or ``"sampled"``).

    Raises:
        CheckpointError: no model there, an unreadable file, or no policy in it.
    """
    doc = _read_json(Path(folder), DEPLOYMENT_NAME)
    if doc.get("policy") not in ("greedy", "sampled"):
        raise CheckpointError(f"{str(Path(folder) / DEPLOYMENT_NAME)!r} names no policy (greedy or "
                              "sampled)")
    return doc


def check_digests(folder: str | Path = EXPLORER_DIR) -> None:
    """The weights, config and deployment are the files ``provenance.json`` was written with (a
    model is never read half old, half new).

    Raises:
        CheckpointError: a file is missing or differs from its recorded digest.
    """
    base = Path(folder)
    recorded = read_provenance(base).get("sha256")
    if not isinstance(recorded, dict):
        raise CheckpointError(f"{str(base / PROVENANCE_NAME)!r} records no file digests")
    for name in HASHED:
        if not (base / name).is_file():
            raise CheckpointError(f"shipped model {str(base)!r} has no {name}")
        if recorded.get(name) != file_digest(base / name):
            raise CheckpointError(f"{str(base / name)!r} is not the file its provenance.json "
                                  "records (SHA-256 differs); ship the model again")


def load_state_dict(path: str | Path) -> dict[str, Any]:
    """A weights file: a plain dict of floating-point tensors, read weights-only.

    Raises:
        CheckpointError: missing, unreadable, holding objects other than tensors (a pickle
            with code is refused by ``weights_only=True`` before anything runs), or not a dict
            of finite floating-point tensors.
    """
    import torch

    target = Path(path)
    if not target.is_file():
        raise CheckpointError(f"no weights at {str(target)!r}")
    try:
        state = torch.load(target, map_location="cpu", weights_only=True)
    except Exception as err:
        first = next((line.strip() for line in str(err).splitlines() if line.strip()), "")
        kind = ("it holds objects other than tensors" if "Unsupported global" in str(err)
                or "WeightsUnpickler" in str(err) else "not a torch weights file")
        raise CheckpointError(f"cannot read weights {str(target)!r}: {kind} "
                              f"({type(err).__name__}: {first[:160]})") from err
    check_state_dict(state, f"weights {str(target)!r}")
    return dict(state)


def check_state_dict(state: Any, where: str) -> None:
    """``state`` is a non-empty ``{str: tensor}`` dict of finite floating-point tensors.

    Raises:
        CheckpointError: naming ``where`` and the first bad entry.
    """
    import torch

    if not isinstance(state, dict) or not state:
        raise CheckpointError(f"{where}: expected a state dict (parameter names to tensors), got "
                              f"{type(state).__name__}")
    for name, tensor in state.items():
        if not isinstance(name, str):
            raise CheckpointError(f"{where}: parameter name {name!r} is not a string")
        if type(tensor) is not torch.Tensor:
            raise CheckpointError(f"{where}: entry {name!r} is {type(tensor).__name__}; expected a "
                                  "plain tensor")
        if not tensor.is_floating_point():
            raise CheckpointError(f"{where}: tensor {name!r} holds {tensor.dtype} values; a "
                                  "network's weights are floating point")
        if not bool(torch.isfinite(tensor).all()):
            raise CheckpointError(f"{where}: tensor {name!r} holds NaN or infinite values")


def read_config(folder: str | Path = EXPLORER_DIR) -> tuple[Any, Any]:
    """The agent and run configs of a shipped model, refused if they name user code.

    Raises:
        CheckpointError: no model or a malformed config.json; UntrustedCodeError: its options or
            environment would import a module other than ``oi``'s.
    """
    from oi.agents.deep.config import agent_config_from_dict, run_config_from_dict
    from oi.errors import ConfigError
    from oi.runners.trust import check_trusted

    base = Path(folder)
    doc = _read_json(base, CONFIG_NAME)
    try:
        agent, run = agent_config_from_dict(doc["agent"]), run_config_from_dict(doc["run"])
    except (KeyError, TypeError, ValueError, ConfigError) as err:
        raise CheckpointError(f"config.json of the shipped model {str(base)!r} is malformed: {err}") from err
    check_trusted(f"shipped model {str(base)!r}", options=[run.options], env_ids=[run.env_id])
    return agent, run


def load_explorer(folder: str | Path | None = None) -> tuple[Any, Any, Any]:
    """The shipped explorer: ``(network, agent config, run config)``, what
    :func:`oi.experiments.evaluate.load_policy` returns for a run folder, so that
    :func:`oi.experiments.evaluate.policy_episode` runs it.

    The run config is the one it trained with, but for its step cap: ``max_episode_steps`` is 0,
    so that on any map an episode has the environment's own cap (8 per m² of reachable area,
    1,000 to 10,000 steps), not the training episodes' cap. The agent config is as trained;
    :func:`deployed_agent` gives it as deployed.

    Args:
        folder: A shipped model's folder (default: the one inside the package,
            :data:`EXPLORER_DIR`).

    Raises:
        CheckpointError: no model, files that differ from their recorded digests, unreadable
            weights (or not a plain dict of tensors), or weights that do not fit the network.
    """
    import torch

    from oi.agents.deep.network import build_network
    from oi.runners.envs import network_spec

    base = EXPLORER_DIR if folder is None else Path(folder)
    if not base.is_dir():
        raise CheckpointError(f"no shipped model at {str(base)!r}; ship one with `oi ship RUN_DIR`")
    check_digests(base)
    agent, run = read_config(base)
    state = load_state_dict(base / WEIGHTS_NAME)
    torch.set_num_threads(1)
    spec = network_spec(run, options=agent.uses_options, features=agent.uses_features)
    model = build_network(agent, *spec)
    try:
        model.load_state_dict(state)
    except RuntimeError as err:
        raise CheckpointError(f"weights in {str(base / WEIGHTS_NAME)!r} do not fit the network of "
                              f"the shipped config: {str(err).splitlines()[0]}") from err
    model.eval()
    return model, agent, dataclasses.replace(run, max_episode_steps=0)


def deployed_agent(agent: Any, folder: str | Path | None = None) -> tuple[Any, bool]:
    """The agent config as the shipped model deploys it, and whether greedily
    (``deployment.json``: its greedy rule, or sampled)."""
    doc = read_deployment(EXPLORER_DIR if folder is None else folder)
    rule = doc.get("greedy_termination")
    if doc["policy"] == "greedy" and rule and hasattr(agent, "greedy_termination"):
        agent = dataclasses.replace(agent, greedy_termination=rule)
    return agent, doc["policy"] == "greedy"
