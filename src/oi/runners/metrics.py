"""Scalars of a run to TensorBoard event files and to CSV, under fixed names.

Names: ``charts/episode_length``, ``charts/coverage``, ``charts/episode_return``,
``charts/path_length``, ``charts/collisions``, ``charts/fps``, ``charts/interruptions`` and the
``losses/*`` of :data:`oi.agents.deep.learner.LOSS_NAMES`. The x axis is the global frame count.
"""

from __future__ import annotations

import csv
import io
import struct
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from oi.runners.envs import EpisodeRecord
from oi.utils.atomic import atomic_open, write_text

#: TensorBoard's event files in a run folder.
EVENT_FILES = "events.out.tfevents.*"

EPISODE_COLUMNS = (
    "frames",
    "worker",
    "episode",
    "length",
    "episode_return",
    "coverage",
    "path_length",
    "collisions",
    "success",
)
SCALAR_COLUMNS = ("frames", "update", "name", "value")


def _truncate_csv(path: Path, columns: tuple[str, ...], max_frames: int) -> None:
    """Keep the header and the rows with ``frames <= max_frames`` (rewritten atomically)."""
    if not path.is_file():
        return
    with path.open(newline="") as handle:
        rows = [r for r in csv.DictReader(handle) if int(r["frames"]) <= max_frames]
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(columns), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    write_text(path, buffer.getvalue())


def _event_records(data: bytes) -> Iterator[tuple[bytes, int]]:
    """``(raw record, step)`` of each whole record of a TensorBoard event file (TFRecord framing:
    length, its CRC, the ``Event`` proto, its CRC); a record torn by a kill ends the file."""
    from tensorboard.compat.proto.event_pb2 import Event

    offset = 0
    while offset + 12 <= len(data):
        (length,) = struct.unpack_from("<Q", data, offset)
        end = offset + 12 + length + 4
        if end > len(data):
            return
        try:
            event = Event.FromString(data[offset + 12:offset + 12 + length])
        except Exception:  # protobuf's DecodeError: a damaged record ends the readable part
            return
        yield data[offset:end], int(event.step)
        offset = end


def _truncate_events(folder: Path, max_frames: int) -> None:
    """Drop, from every TensorBoard event file of ``folder``, the events of steps after
    ``max_frames`` (and a torn last record), rewriting each file atomically under its own name:
    every reader then sees what the truncated CSV files hold, not only TensorBoard's own purge."""
    paths = sorted(folder.glob(EVENT_FILES))
    if not paths:
        return
    try:
        import tensorboard.compat.proto.event_pb2  # noqa: F401
    except ImportError:  # pragma: no cover - the files were written with it
        return
    for path in paths:
        data = path.read_bytes()
        kept = [raw for raw, step in _event_records(data) if step <= max_frames]
        text = b"".join(kept)
        if len(text) != len(data):
            with atomic_open(path, "wb") as handle:
                handle.write(text)


def read_events(folder: str | Path) -> list[tuple[str, int, float]]:
    """``(tag, step, value)`` of every scalar in a run folder's event files, in file order (as a
    plain reader sees them, without TensorBoard's purge of restarted runs)."""
    from tensorboard.compat.proto.event_pb2 import Event

    found = []
    for path in sorted(Path(folder).glob(EVENT_FILES)):
        for raw, step in _event_records(path.read_bytes()):
            event = Event.FromString(raw[12:-4])
            for value in event.summary.value:
                if value.HasField("simple_value"):
                    found.append((value.tag, step, float(value.simple_value)))
                elif value.HasField("tensor") and value.tensor.float_val:
                    found.append((value.tag, step, float(value.tensor.float_val[0])))
    return found


def read_episodes(path: str | Path) -> list[dict[str, float]]:
    """The rows of an ``episodes.csv`` as numbers."""
    with Path(path).open(newline="") as handle:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(handle)]


class RunLogger:
    """Writes episodes and update scalars of one run folder.

    Args:
        folder: The run folder.
        resume_frames: When resuming, the checkpoint's frame count: rows and events logged
            after it are dropped from the CSV and TensorBoard files (and TensorBoard is told to
            purge them too, ``purge_step``), so the resumed run's logs continue without overlap.
        tensorboard: Also write TensorBoard event files.
    """

    def __init__(self, folder: Path, *, resume_frames: int | None = None, tensorboard: bool = True) -> None:
        self.folder = folder
        episodes, scalars = folder / "episodes.csv", folder / "scalars.csv"
        if resume_frames is not None:
            _truncate_csv(episodes, EPISODE_COLUMNS, resume_frames)
            _truncate_csv(scalars, SCALAR_COLUMNS, resume_frames)
            _truncate_events(folder, resume_frames)
        self._episodes = self._open(episodes, EPISODE_COLUMNS)
        self._scalars = self._open(scalars, SCALAR_COLUMNS)
        self._writer: Any = None
        if tensorboard:
            from torch.utils.tensorboard import SummaryWriter

            self._writer = SummaryWriter(
                log_dir=str(folder), purge_step=resume_frames + 1 if resume_frames is not None else None
            )

    @staticmethod
    def _open(path: Path, columns: tuple[str, ...]) -> tuple[Any, Any]:
        new = not path.is_file() or path.stat().st_size == 0
        handle = path.open("a", newline="")
        writer = csv.writer(handle, lineterminator="\n")
        if new:  # on disk at once: a second opener of the file must not see it empty and add another
            writer.writerow(columns)
            handle.flush()
        return handle, writer

    def episode(self, frames: int, record: EpisodeRecord) -> None:
        """Log one finished episode."""
        handle, writer = self._episodes
        writer.writerow([frames, *(int(v) if isinstance(v, bool) else v for v in record)])
        handle.flush()
        if self._writer is not None:
            self._writer.add_scalar("charts/episode_length", record.length, frames)
            self._writer.add_scalar("charts/coverage", record.coverage, frames)
            self._writer.add_scalar("charts/episode_return", record.episode_return, frames)
            self._writer.add_scalar("charts/path_length", record.path_length, frames)
            self._writer.add_scalar("charts/collisions", record.collisions, frames)

    def scalars(self, frames: int, update: int, values: dict[str, float]) -> None:
        """Log named scalars of one update."""
        handle, writer = self._scalars
        for name, value in values.items():
            writer.writerow([frames, update, name, f"{value:.6g}"])
            if self._writer is not None:
                self._writer.add_scalar(name, value, frames)
        handle.flush()

    def close(self) -> None:
        """Flush and close every file."""
        self._episodes[0].close()
        self._scalars[0].close()
        if self._writer is not None:
            self._writer.close()
