"""Atomic file writes: a temporary file beside the target, then ``os.replace``.

An interrupted run therefore leaves either the previous good file or the new one, never half of one.
A failure to write (no permission, read-only or full disk) is reported as an ``OSError`` whose
``filename`` is the file asked for, never the hidden temporary one.

The temporary of ``NAME`` is ``.NAME.oi-PID-RANDOM.tmp``, PID the writing process. A process
killed while writing (SIGKILL, a lost machine) cannot remove it; the next write of ``NAME`` in that
folder does (:func:`clean_stale_temporaries`): a temporary is stale when its process is gone, or
when the process of that number started after the temporary was last written (the number was
reused). Temporaries of earlier versions (``.NAME.XXXXXXXX.tmp``, no process) are stale once
they are older than the process that cleans.
"""

from __future__ import annotations

import contextlib
import contextvars
import json
import os
import re
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np

#: A temporary of :func:`atomic_open`: ``.NAME.oi-PID-RANDOM.tmp``.
TEMPORARY = re.compile(r"^\.(?P<name>.+)\.oi-(?P<pid>\d+)-[A-Za-z0-9_]+\.tmp$")
#: A temporary of earlier versions (``tempfile.mkstemp``'s 8 random characters, no process).
LEGACY_TEMPORARY = re.compile(r"^\.(?P<name>.+)\.[a-z0-9_]{8}\.tmp$")
#: Seconds of slack between a file's time and a process's start (``/proc`` gives whole ticks).
_CLOCK_SLACK_S = 2.0

#: Called with each target before it is written (:func:`watch_writes`).
_WATCHER: contextvars.ContextVar[Callable[[Path], None] | None] = contextvars.ContextVar(
    "oi_write_watcher", default=None)


@contextlib.contextmanager
def watch_writes(callback: Callable[[Path], None]) -> Iterator[None]:
    """Call ``callback(target)`` (an absolute path) before every atomic write in this context
    (this thread and process), e.g. to list the files a command wrote."""
    token = _WATCHER.set(callback)
    try:
        yield
    finally:
        _WATCHER.reset(token)


def process_start_time(pid: int) -> float | None:
    """When process ``pid`` started (seconds since the epoch), from ``/proc``; None where that
    cannot be read (no such process, or no ``/proc``)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        boot = next(float(line.split()[1]) for line in Path("/proc/stat").read_text().splitlines()
                    if line.startswith("btime "))
        ticks = int(stat.rsplit(")", 1)[1].split()[19])  # field 22: starttime
        return boot + ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError, StopIteration):
        return None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    except OverflowError:
        return False
    return True


def _stale(entry: os.DirEntry[str], now_started: float | None) -> bool:
    """Whether ``entry`` is a temporary of ours that no live process will finish."""
    try:
        written = entry.stat(follow_symlinks=False).st_mtime
    except OSError:
        return False
    match = TEMPORARY.match(entry.name)
    if match is not None:
        pid = int(match["pid"])
        if pid == os.getpid():
            return False  # this process's own write, in progress
        if not _alive(pid):
            return True
        started = process_start_time(pid)
        return started is not None and started > written + _CLOCK_SLACK_S
    if LEGACY_TEMPORARY.match(entry.name):
        return now_started is not None and written + _CLOCK_SLACK_S < now_started
    return False


def clean_stale_temporaries(folder: str | os.PathLike[str], name: str | None = None) -> list[Path]:
    """Remove the stale temporaries (see the module docstring) in ``folder`` (not below it).

    Args:
        folder: Where to look.
        name: Only the temporaries of the file of this name (None: of every file).

    Returns:
        The temporaries removed.
    """
    removed: list[Path] = []
    prefix = f".{name}." if name is not None else "."
    now_started = process_start_time(os.getpid())
    try:
        entries = [e for e in os.scandir(folder) if e.name.startswith(prefix) and e.name.endswith(".tmp")]
    except OSError:
        return removed
    for entry in entries:
        found = TEMPORARY.match(entry.name) or LEGACY_TEMPORARY.match(entry.name)
        if found is None or (name is not None and found["name"] != name):
            continue
        if entry.is_file(follow_symlinks=False) and _stale(entry, now_started):
            with contextlib.suppress(OSError):
                os.unlink(entry.path)
                removed.append(Path(entry.path))
    return removed


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w") -> Iterator[IO[Any]]:
    """Open a temporary file next to ``path``; on success rename it onto ``path``.

    Args:
        path: Final location of the file.
        mode: ``"w"`` for text or ``"wb"`` for bytes.
    """
    target = Path(path)
    watcher = _WATCHER.get()
    if watcher is not None:
        watcher(target.absolute())
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        clean_stale_temporaries(target.parent, target.name)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.oi-{os.getpid()}-", suffix=".tmp",
                                   dir=target.parent)
    except OSError as err:
        raise _about(err, target) from None
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file ordinary permissions
        with os.fdopen(fd, mode) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException as err:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(err, OSError) and err.filename in (tmp, None) and err.errno is not None:
            raise _about(err, target) from None
        raise


def _about(err: OSError, target: Path) -> OSError:
    """The same error (same class and errno), about ``target``."""
    return type(err)(err.errno, err.strerror or str(err), str(target))


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_open(path, "w") as handle:
        handle.write(text)


def write_json(path: str | os.PathLike[str], obj: Any) -> None:
    """Write ``obj`` as indented, key-sorted JSON (byte-for-byte reproducible) atomically."""
    write_text(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def write_npz(path: str | os.PathLike[str], **arrays: np.ndarray) -> None:
    """Write plain arrays to an ``.npz`` file atomically (loadable with ``allow_pickle=False``)."""
    with atomic_open(path, "wb") as handle:
        np.savez(handle, **arrays)  # type: ignore[arg-type]


def save_figure(fig: Any, path: str | os.PathLike[str], **kwargs: Any) -> None:
    """Save a matplotlib figure atomically; the format follows the suffix of ``path``."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    with atomic_open(path, "wb") as handle:
        fig.savefig(handle, format=fmt, **kwargs)
