"""Making the shipped model from a trained run folder (``oi ship RUN_DIR``).

:func:`ship` copies the run's weights only (the checkpoint's state dict, re-saved as a plain
dict of tensors: no optimiser state, no pickled objects), its config and deployment, and writes
``provenance.json``. The four files are written into a temporary folder beside the destination,
then the folder is swapped in by two renames (the old model is moved aside, the new one takes
its name, the old one is removed), so an interrupted ship leaves the last good model: a failure
while writing leaves the destination untouched, and a failure of the second rename puts the old
model back. ``provenance.json`` records the SHA-256 of the other files, which
:func:`oi.models.shipped.load_explorer` checks, so a model is never read half old and half new.

A run whose options or environment name a module to import (user code) is refused, whatever
the user trusts: the shipped model must run with ``oi``'s built-in names only (no
``--trust-code``). So is a run trained on a map file or a folder of maps (paths of the machine
that trained it): the shipped config must name built-in maps, ``house-SEED`` houses or
``generated``.
"""

from __future__ import annotations

import datetime
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from oi.errors import ConfigError
from oi.models.shipped import (
    CONFIG_NAME,
    DEPLOYMENT_NAME,
    EXPLORER_DIR,
    HASHED,
    MAX_MODEL_BYTES,
    MODEL_FORMAT,
    PROVENANCE_NAME,
    WEIGHTS_NAME,
    check_state_dict,
    file_digest,
)
from oi.utils.atomic import write_json


def check_shippable(run_dir: str | Path) -> tuple[Any, Any, Any]:
    """The run folder and its configs, if they may be shipped.

    Raises:
        CheckpointError: no usable run folder.
        ConfigError: its options or environment name user code, it is not an exploration run,
            or it trained on map files (one line naming the value).
    """
    from oi.agents.deep.config import EXPLORATION_ID
    from oi.envs.exploration.world import builtin_name, house_seed
    from oi.runners.run_folder import open_run_folder
    from oi.runners.trust import imported_modules

    # trust_code=True only lets the configs be read; nothing is imported, and user code is
    # refused below in any case
    folder, agent, run = open_run_folder(run_dir, trust_code=True)
    where = f"run folder {str(run_dir)!r}"
    found = imported_modules(options=[run.options], env_ids=[run.env_id])
    if found:
        field, name, module = found[0]
        raise ConfigError(f"{where} names {field} {name!r} (module {module!r}, user code); a shipped "
                          "model must use oi's built-in options and environments only")
    if run.env_id != EXPLORATION_ID:
        raise ConfigError(f"{where} is a run of {run.env_id!r}; the shipped explorer is a run of "
                          f"{EXPLORATION_ID}")
    maps = run.env_kwargs.get("maps")
    if maps is not None and maps != "generated":
        raise ConfigError(f"{where} trained on the map folder {str(maps)!r}; a shipped model must "
                          "name built-in maps (train with --maps generated or a built-in --map)")
    if maps is None and builtin_name(run.map_name) is None and house_seed(run.map_name) is None:
        raise ConfigError(f"{where} trained on the map file {run.map_name!r}; a shipped model must "
                          "name built-in maps (a built-in name, house-SEED or generated houses)")
    return folder, agent, run


#: What a shipped model's evaluated figures must say (:func:`oi.models.figures.evaluate_against_classic`
#: gives them): what it was compared with, on how many episodes, and the paired difference.
EVALUATION_FIELDS = ("reference", "episodes", "paired_path_to_95")


def check_evaluation(evaluation: Any) -> None:
    """``evaluation`` is None or a dict of figures with :data:`EVALUATION_FIELDS`.

    Raises:
        ConfigError: naming what is missing.
    """
    if evaluation is None:
        return
    if not isinstance(evaluation, dict):
        raise ConfigError(f"evaluation must be a dict of figures, got {type(evaluation).__name__}")
    missing = [k for k in EVALUATION_FIELDS if k not in evaluation]
    if missing:
        raise ConfigError(f"evaluation lacks {missing}: a shipped model's figures say what they were "
                          "compared with (oi.models.evaluate_against_classic gives them)")


def git_commit(where: Path | None = None) -> tuple[str | None, bool | None]:
    """``(commit, dirty)`` of the git checkout holding ``where`` (default: this package); None
    for both outside a checkout (an installed package)."""
    base = str(where or Path(__file__).resolve().parent)
    try:
        head = subprocess.run(["git", "-C", base, "rev-parse", "HEAD"], capture_output=True,
                              text=True, timeout=10, check=True).stdout.strip()
        status = subprocess.run(["git", "-C", base, "status", "--porcelain", "--untracked-files=no"],
                                capture_output=True, text=True, timeout=10, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return None, None
    return head or None, bool(status.strip())


def _training_size(run: Any, agent: Any, counters: dict[str, Any]) -> dict[str, Any]:
    episodes = counters.get("episodes") or []
    return {
        "frames": int(counters["frames"]),
        "updates": int(counters["updates"]),
        "episodes": int(sum(episodes)),
        "workers": run.workers,
        "mode": run.mode,
        "maps": run.env_kwargs.get("maps") or run.map_name,
        "observation": run.env_kwargs.get("observation", "paper"),
        "options": run.options,
        "heads": getattr(agent, "heads", None),
    }


def ship(
    run_dir: str | Path,
    *,
    dest: str | Path | None = None,
    made_by: str | None = None,
    evaluation: dict[str, Any] | None = None,
    command: str | None = None,
    note: str | None = None,
    validation_starts: int | None = None,
    training: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Make the shipped model from a trained run folder (atomically; see the module).

    Args:
        run_dir: The run folder (of ``oi train exploration`` or ``oi reproduce explorer``).
        dest: The model's folder (default: the package's own, :data:`oi.models.EXPLORER_DIR`).
        made_by: The command that trained the run, as the user would type it (recorded).
        evaluation: Its evaluated figures with what they were compared with (recorded as
            given; :func:`oi.models.figures.evaluate_against_classic` measures them).
        command: The command that ships it (default: this process's command line).
        note: A sentence for the provenance (why this model, where it loses).
        validation_starts: Starts on which to choose the deployment when the run folder has no
            ``deployment.json`` for its checkpoint (default:
            :data:`oi.experiments.run_deployment.VALIDATION_STARTS`).
        training: More about its training size than the checkpoint's counters say (e.g. an
            imitation run's labels and epochs), merged into the provenance's ``training``.

    Returns:
        The provenance document written.

    Raises:
        ConfigError: a run that may not be shipped (:func:`check_shippable`), weights that are not
            a plain dict of tensors, or a model over :data:`oi.models.shipped.MAX_MODEL_BYTES`.
        CheckpointError: no usable run folder or checkpoint.
    """
    import torch

    from oi import __version__
    from oi.agents.deep.network import build_network
    from oi.experiments.run_deployment import VALIDATION_STARTS, run_deployment
    from oi.runners.checkpoint import load_checkpoint
    from oi.runners.envs import network_spec
    from oi.runners.run_folder import config_document

    folder, agent, run = check_shippable(run_dir)
    check_evaluation(evaluation)
    if training is not None and not isinstance(training, dict):
        raise ConfigError(f"training must be a dict, got {type(training).__name__}")
    state = load_checkpoint(folder.checkpoint, expected_agent=agent.agent)
    check_state_dict(state["model"], f"checkpoint {str(folder.checkpoint)!r}")
    weights = {name: tensor.detach().cpu().clone().contiguous() for name, tensor in state["model"].items()}
    torch.set_num_threads(1)
    network = build_network(agent, *network_spec(run, options=agent.uses_options,
                                                 features=agent.uses_features))
    network.load_state_dict(weights)  # fits the shipped config (strict)
    deployment, _ = run_deployment(folder.path, starts=validation_starts or VALIDATION_STARTS)
    target = EXPLORER_DIR if dest is None else Path(dest)
    commit, dirty = git_commit()
    provenance: dict[str, Any] = {
        "format": MODEL_FORMAT,
        "model": "explorer",
        "made_by": made_by,
        "ship_command": command if command is not None else _this_command(run_dir),
        "run_folder": str(folder.path.resolve()),
        "seed": run.seed,
        "git_commit": commit,
        "git_dirty": dirty,
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "oi_version": __version__,
        "torch_version": torch.__version__,
        "agent": agent.agent,
        "parameters": int(sum(t.numel() for t in weights.values())),
        "training": {**_training_size(run, agent, state["counters"]), **(training or {})},
        "deployment": deployment["policy"],
        "greedy_termination": deployment.get("greedy_termination"),
        "evaluation": evaluation,
        "note": note,
    }
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.oi-ship-{os.getpid()}-", dir=target.parent))
    try:
        staging.chmod(0o755)  # mkdtemp's 0700 would make the shipped folder private
        torch.save(weights, staging / WEIGHTS_NAME)
        write_json(staging / CONFIG_NAME, config_document(agent, run))
        write_json(staging / DEPLOYMENT_NAME, deployment)
        provenance["sha256"] = {name: file_digest(staging / name) for name in HASHED}
        write_json(staging / PROVENANCE_NAME, provenance)
        size = sum((staging / name).stat().st_size for name in (*HASHED, PROVENANCE_NAME))
        if size > MAX_MODEL_BYTES:
            raise ConfigError(f"the model of {str(run_dir)!r} takes {size / 2**20:.1f} MiB; a shipped "
                              f"model takes at most {MAX_MODEL_BYTES / 2**20:.0f} MiB")
        _swap_in(staging, target)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return provenance


def _this_command(run_dir: str | Path) -> str:
    """The command line of this process when it is ``oi``, else the API call."""
    if Path(sys.argv[0]).name == "oi":
        return shlex.join(["oi", *sys.argv[1:]])
    return f"oi.models.ship({str(run_dir)!r})"


def _swap_in(staging: Path, target: Path) -> None:
    """Put the folder ``staging`` in the place of ``target`` (the old one removed after)."""
    old: Path | None = None
    if target.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{target.name}.oi-old-", dir=target.parent))
        old.rmdir()
        os.rename(target, old)
    try:
        os.rename(staging, target)
    except BaseException:
        if old is not None:
            os.rename(old, target)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
