"""Checkpoints: a dict of tensors and plain types, written atomically, loaded weights-only.

Layout (``checkpoint.pt`` in the run folder)::

    {"format": 1, "agent": "oi"|"ac", "config_json": str,
     "model": state_dict, "optimizer": state_dict,
     "counters": {"frames": int, "updates": int, "episodes": [int per worker]},
     "generator": ByteTensor (the sampling generator's state, sync mode)}

Loading uses ``torch.load(..., weights_only=True)``: nothing but tensors and plain containers is
ever unpickled.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any

import torch

from oi.errors import CheckpointError
from oi.utils.atomic import atomic_open
from oi.utils.numbers import is_integer

#: Version of the layout above.
CHECKPOINT_FORMAT = 1
#: File name of the checkpoint inside a run folder.
CHECKPOINT_NAME = "checkpoint.pt"


def save_checkpoint(
    path: str | os.PathLike[str],
    *,
    agent: str,
    config: dict[str, Any],
    model: dict[str, torch.Tensor],
    optimizer: dict[str, Any],
    counters: dict[str, Any],
    generator: torch.Tensor | None = None,
) -> None:
    """Write a checkpoint atomically (a crash leaves the previous one intact).

    Args:
        path: The ``.pt`` file.
        agent: ``"oi"`` or ``"ac"``.
        config: The run's config.json content (stored as JSON text).
        model: The network's state dict.
        optimizer: The optimiser's state dict.
        counters: ``frames``, ``updates`` and per-worker ``episodes``.
        generator: State of the sampling generator, if any.
    """
    state: dict[str, Any] = {
        "format": CHECKPOINT_FORMAT,
        "agent": agent,
        "config_json": json.dumps(config, sort_keys=True),
        "model": {k: v.detach().cpu().clone() for k, v in model.items()},
        "optimizer": optimizer,
        "counters": counters,
    }
    if generator is not None:
        state["generator"] = generator
    try:
        with atomic_open(path, "wb") as handle:
            torch.save(state, handle)
    except RuntimeError as err:
        # Ctrl-C inside torch.save surfaces as the zip writer's RuntimeError on closing; report
        # the interrupt itself (the previous checkpoint is intact either way).
        if isinstance(err.__context__, KeyboardInterrupt):
            raise err.__context__ from None
        raise


def load_checkpoint(path: str | os.PathLike[str], *, expected_agent: str | None = None) -> dict[str, Any]:
    """Read a checkpoint written by :func:`save_checkpoint` (weights only).

    Raises:
        CheckpointError: the file is missing or malformed, or holds another agent than
            ``expected_agent``.
    """
    target = Path(path)
    if target.is_dir():
        target = target / CHECKPOINT_NAME
    if not target.is_file():
        raise CheckpointError(f"no checkpoint at {str(target)!r}; expected a file {CHECKPOINT_NAME}")
    try:
        state = torch.load(target, map_location="cpu", weights_only=True)
    except Exception as err:
        raise CheckpointError(f"cannot read checkpoint {str(target)!r}: {_load_failure(err)}") from err
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{str(target)!r} is not an oi checkpoint of format {CHECKPOINT_FORMAT}")
    for key in ("agent", "config_json", "model", "optimizer", "counters"):
        if key not in state:
            raise CheckpointError(f"checkpoint {str(target)!r} lacks its {key!r} entry")
    if expected_agent is not None and state["agent"] != expected_agent:
        raise CheckpointError(
            f"checkpoint {str(target)!r} holds agent {state['agent']!r}; expected {expected_agent!r}"
        )
    for part, what in (("model", "model tensor"), ("optimizer", "optimiser state")):
        bad = _first_non_finite(state[part], ())
        if bad is not None:
            names, count = bad
            raise CheckpointError(
                f"checkpoint {str(target)!r}: {what} {'.'.join(names)!r} holds {count} NaN or "
                "infinite value(s); a checkpoint's weights and optimiser state must be finite"
            )
    _check_layout(target, state)
    return dict(state)


#: Largest counter a checkpoint may hold (a signed 64-bit integer).
MAX_COUNTER = 2**63 - 1


def _check_layout(target: Path, state: dict[str, Any]) -> None:
    """The entries a resume reads are of their types: weights are floating-point tensors, the
    optimiser's state a dict, the counters non-negative integers, the generator's state bytes.

    Raises:
        CheckpointError: naming the checkpoint and the entry.
    """
    where = f"checkpoint {str(target)!r}"
    model = state["model"]
    if not isinstance(model, dict) or not model:
        raise CheckpointError(f"{where}: 'model' must map parameter names to tensors")
    for name, tensor in model.items():
        if not isinstance(tensor, torch.Tensor):
            raise CheckpointError(f"{where}: model entry {name!r} is {type(tensor).__name__}; "
                                  "expected a tensor")
        if not tensor.is_floating_point():
            raise CheckpointError(f"{where}: model tensor {name!r} holds {tensor.dtype} values; a "
                                  "network's weights are floating point")
    if not isinstance(state["optimizer"], dict):  # whether it fits: oi.runners.train.check_resumable
        raise CheckpointError(f"{where}: 'optimizer' is not an optimiser state (a dict)")
    if not isinstance(state["config_json"], str):
        raise CheckpointError(f"{where}: 'config_json' must be JSON text")
    check_counters(state["counters"], where)
    generator = state.get("generator")
    if generator is not None and (not isinstance(generator, torch.Tensor)
                                  or generator.dtype != torch.uint8 or generator.dim() != 1):
        raise CheckpointError(f"{where}: 'generator' must be a generator's state (a 1-d uint8 "
                              "tensor)")


def check_counters(counters: Any, where: str, workers: int | None = None) -> None:
    """``counters`` as a checkpoint stores them: ``frames`` and ``updates`` integers >= 0,
    ``episodes`` one integer >= 0 per worker (``workers`` of them, where given).

    Raises:
        CheckpointError: naming ``where`` and the counter.
    """
    if not isinstance(counters, dict):
        raise CheckpointError(f"{where}: 'counters' must be a dict of frames, updates and "
                              f"episodes, got {type(counters).__name__}")
    for key in ("frames", "updates"):
        value: Any = counters.get(key)
        if not is_integer(value) or not 0 <= value <= MAX_COUNTER:
            raise CheckpointError(f"{where}: counter {key!r} is {value!r}; expected an integer >= 0")
    episodes = counters.get("episodes")
    if not isinstance(episodes, (list, tuple)) or not all(
            is_integer(e) and 0 <= e <= MAX_COUNTER for e in episodes):
        raise CheckpointError(f"{where}: counter 'episodes' is {str(episodes)[:60]}; expected a "
                              "list of integers >= 0, one per worker")
    if workers is not None and len(episodes) != workers:
        raise CheckpointError(f"{where}: counter 'episodes' has {len(episodes)} entries; the run "
                              f"has {workers} workers")


def _first_non_finite(value: Any, path: tuple[str, ...]) -> tuple[tuple[str, ...], int] | None:
    """``(path, count)`` of the first floating tensor under ``value`` (dicts and lists walked in
    order) that holds NaN or infinity; None when every one is finite."""
    if isinstance(value, torch.Tensor):
        if value.is_floating_point() or value.is_complex():
            count = int((~torch.isfinite(value)).sum())
            if count:
                return path, count
        return None
    items: Any = ()
    if isinstance(value, dict):
        items = value.items()
    elif isinstance(value, (list, tuple)):
        items = enumerate(value)
    for key, item in items:
        found = _first_non_finite(item, (*path, str(key)))
        if found is not None:
            return found
    return None


def _load_failure(err: Exception) -> str:
    """One line saying why ``torch.load`` failed (its own messages span many lines, in colour)."""
    lines = [re.sub(r"\x1b\[[0-9;]*m", "", line).strip() for line in str(err).splitlines()]
    for i, line in enumerate(lines):
        if "WeightsUnpickler error:" in line:
            rest = [line.split("WeightsUnpickler error:", 1)[1].strip(), *lines[i + 1 :]]
            reason = next((x for x in rest if x), "").split(" Please use", 1)[0]
            if reason.startswith("Unsupported global"):
                return f"it holds objects other than tensors and plain containers ({reason})"
            return f"not a readable torch checkpoint ({reason})"
    first = next((line for line in lines if line), "")
    first = first.split(". ", 1)[0][:200]
    return f"not a readable torch checkpoint ({type(err).__name__}: {first})"


def checkpoint_config(state: dict[str, Any]) -> dict[str, Any]:
    """The config.json content stored in a loaded checkpoint."""
    config = json.loads(state["config_json"])
    if not isinstance(config, dict):
        raise CheckpointError("checkpoint config is not a JSON object")
    return config
