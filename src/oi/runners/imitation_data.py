"""The imitation data set on disk: one compressed ``.npz`` shard per labelled episode.

Labelling is the expensive part of imitation (each answer simulates several rests of the
episode), so each episode's labelled states are written as soon as the episode ends, atomically
(a temporary file, then a rename): a killed run loses at most the episode it was in, and a run
started again reuses every shard it finds. Shards hold plain arrays only and are read with
``allow_pickle=False``.

Arrays of a shard, one row per labelled state (:data:`ROW_FIELDS`), and the episode's figures as
0-d arrays (:data:`EPISODE_FIELDS`).
"""

from __future__ import annotations

import os
import re
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from oi.errors import CheckpointError
from oi.utils.atomic import atomic_open

#: Per-row arrays and what they hold.
ROW_FIELDS: dict[str, str] = {
    "observation": "uint8[N, C, H, W]: what the network sees at the state",
    "features": "float32[N, n, d]: the options' descriptions of themselves there",
    "available": "bool[N, n]: the options available there",
    "running": "int16[N]: the option running there (-1: none, a decision state)",
    "costs": "float32[N, n]: the teacher's steps to the goal after starting each option there "
             "(inf: not a labelled start)",
    "exact": "bool[N, n]: the cost is exact (false: a lower bound, the simulation was stopped)",
    "continue_cost": "float32[N]: the teacher's steps to the goal when the running option goes on "
                     "(NaN: none runs)",
    "kind": "uint8[N]: 0 a decision (no option runs), 1 a sampled state along a route, "
            "2 the learner interrupted there",
    "step": "int32[N]: the step of the episode",
    "return_to_go": "float32[N]: the discounted reward that followed in the episode",
    "steps_to_go": "int32[N]: the steps that followed in the episode",
}
#: Per-episode figures (0-d arrays) of a shard.
EPISODE_FIELDS: tuple[str, ...] = (
    "seed", "steps", "success", "path_length", "classic_steps", "labels", "label_seconds", "simulated_steps",
    "teacher_followed", "interruptions", "departures",
)
#: The names of the kinds of row.
KINDS = {0: "decision", 1: "along a route", 2: "learner interruption"}

_SHARD = re.compile(r"episode-(\d+)\.npz")


def shard_path(folder: str | os.PathLike[str], episode: int) -> Path:
    """The shard of episode ``episode`` in ``folder``."""
    return Path(folder) / f"episode-{episode:04d}.npz"


def write_shard(path: str | os.PathLike[str], rows: dict[str, np.ndarray], episode: dict[str, Any]) -> None:
    """Write one episode's labelled states and figures atomically (compressed).

    Raises:
        ValueError: a row field is missing or the rows differ in number.
    """
    missing = sorted(set(ROW_FIELDS) - set(rows))
    if missing:
        raise ValueError(f"a shard needs the row fields {missing}")
    counts = {name: len(rows[name]) for name in ROW_FIELDS}
    if len(set(counts.values())) != 1:
        raise ValueError(f"every row field needs the same number of rows, got {counts}")
    arrays = {name: np.asarray(rows[name]) for name in ROW_FIELDS}
    arrays.update({f"episode_{name}": np.asarray(episode[name]) for name in EPISODE_FIELDS})
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(path, "wb") as handle:
        np.savez_compressed(handle, **arrays)  # type: ignore[arg-type]


def read_shard(path: str | os.PathLike[str]) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """One shard's rows and episode figures.

    Raises:
        CheckpointError: the file is not a readable shard.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            rows = {name: data[name] for name in ROW_FIELDS}
            episode = {name: data[f"episode_{name}"].item() for name in EPISODE_FIELDS}
    except (OSError, KeyError, ValueError, zipfile.BadZipFile) as err:
        raise CheckpointError(f"imitation shard {str(path)!r} is not readable: {err}") from err
    return rows, episode


def shards_in(folder: str | os.PathLike[str]) -> list[Path]:
    """The shards of ``folder``, by episode."""
    base = Path(folder)
    if not base.is_dir():
        return []
    found = [(int(m.group(1)), p) for p in base.iterdir() if (m := _SHARD.fullmatch(p.name))]
    return [p for _, p in sorted(found)]


def read_dataset(folders: list[Path]) -> tuple[dict[str, np.ndarray], list[dict[str, Any]]]:
    """Every shard of ``folders`` joined: ``(rows, episodes)``; ``rows`` gains ``episode``
    (int32, the episode's index in ``episodes``).

    Raises:
        CheckpointError: no shard, or shards of different shapes.
    """
    parts: list[dict[str, np.ndarray]] = []
    episodes: list[dict[str, Any]] = []
    for folder in folders:
        for path in shards_in(folder):
            rows, episode = read_shard(path)
            rows["episode"] = np.full(len(rows["kind"]), len(episodes), dtype=np.int32)
            episode["shard"] = str(path)
            parts.append(rows)
            episodes.append(episode)
    if not parts:
        raise CheckpointError(f"no imitation shards in {[str(f) for f in folders]}")
    try:
        joined = {name: np.concatenate([p[name] for p in parts]) for name in parts[0]}
    except ValueError as err:
        raise CheckpointError(f"imitation shards of different shapes in {[str(f) for f in folders]}: "
                              f"{err}") from err
    return joined, episodes
