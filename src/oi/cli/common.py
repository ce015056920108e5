"""Argument types shared by commands: they reject bad values with a message naming the value."""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import shutil
import tempfile

__all__ = ["DEEP_RUN_BYTES", "INT64_MAX", "MAX_SEED", "MIN_FREE_BYTES", "add_run_arguments",
           "check_output_dir", "check_output_file", "non_negative_float",
           "non_negative_int", "positive_float", "positive_int", "seed_int"]


#: Largest integer any flag takes: a signed 64-bit integer (what NumPy, numba and torch hold).
INT64_MAX = 2**63 - 1
#: Largest seed (:data:`oi.utils.numbers.MAX_SEED`, repeated here: building the parser imports
#: nothing but the standard library).
MAX_SEED = INT64_MAX


def _shown(text: str) -> str:
    """``text`` quoted for a message, cut short (a flag's value may be 5,000 digits long)."""
    return repr(text) if len(text) <= 40 else repr(text[:37] + "...")


def _parse_int(text: str, expected: str, minimum: int, maximum: int) -> int:
    try:
        value = int(text)
    except ValueError:  # also a string of more digits than Python converts
        raise argparse.ArgumentTypeError(f"expected {expected}, got {_shown(text)}") from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"expected {expected}, got {_shown(str(value))[1:-1]}")
    if value > maximum:
        raise argparse.ArgumentTypeError(f"expected {expected} within the 64-bit limit of "
                                         f"{maximum}, got {_shown(str(value))[1:-1]}")
    return value


def positive_int(text: str) -> int:
    """An integer in [1, 2^63 - 1]."""
    return _parse_int(text, "a positive integer", 1, INT64_MAX)


def non_negative_int(text: str) -> int:
    """An integer in [0, 2^63 - 1]."""
    return _parse_int(text, "an integer >= 0", 0, INT64_MAX)


def seed_int(text: str) -> int:
    """A seed: an integer in [0, :data:`MAX_SEED`]."""
    return _parse_int(text, "a seed (an integer >= 0)", 0, MAX_SEED)


def _parse_float(text: str, expected: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {expected}, got {_shown(text)}") from None


def positive_float(text: str) -> float:
    """A finite number > 0."""
    value = _parse_float(text, "a positive number")
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"expected a finite positive number, got {value}")
    return value


def non_negative_float(text: str) -> float:
    """A finite number >= 0."""
    value = _parse_float(text, "a number >= 0")
    if not (value >= 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {value}")
    return value


def add_run_arguments(parser: argparse.ArgumentParser, *, runs: int, episodes: int, out: str,
                      jobs_help: str = "worker processes (all cores)",
                      episodes_help: str = "episodes per run") -> None:
    """``--runs --episodes --seed --out --jobs``: the arguments every ``reproduce`` command takes."""
    parser.add_argument("--runs", type=positive_int, default=runs, help=f"independent runs ({runs})")
    parser.add_argument(
        "--episodes", type=positive_int, default=episodes, help=f"{episodes_help} ({episodes})"
    )
    parser.add_argument("--seed", type=seed_int, default=0, help="master seed (0)")
    parser.add_argument("--out", default=out, help=f"output folder ({out})")
    parser.add_argument(
        "--jobs", type=positive_int, default=None, help=jobs_help
    )


def _nearest_existing(path: str) -> str:
    """``path`` itself or the closest ancestor of it that exists."""
    current = os.path.abspath(path)
    while not os.path.exists(current):
        parent = os.path.dirname(current)
        if parent == current:
            break
        current = parent
    return current


#: Free space an output must find at least (every JSON, CSV and figure a command writes fits).
MIN_FREE_BYTES = 16 * 1024**2
#: Free space one deep training run needs: its checkpoint (weights and Adam's two moments,
#: about 16 MB, written beside the previous one before the rename), episode and scalar logs and
#: TensorBoard files.
DEEP_RUN_BYTES = 64 * 1024**2


def _size(n: float) -> str:
    return f"{n / 1024**2:,.0f} MiB" if n < 1024**3 else f"{n / 1024**3:,.1f} GiB"


def _probe_writable(folder: str, flag: str, path: str, need: int = MIN_FREE_BYTES) -> None:
    """Create and remove a temporary file in ``folder`` (the only test of writing that also holds
    for root and read-only mounts), and refuse a disk with less free space than ``need`` bytes
    (an estimate of what the command writes): a full disk is refused before the work, not after.
    """
    from oi.errors import ConfigError

    where = "" if os.path.abspath(folder) == os.path.abspath(path) else f" (in {folder!r})"
    try:
        fd, probe = tempfile.mkstemp(prefix=".oi-write-test-", dir=folder)
    except OSError as err:
        reason = err.strerror or type(err).__name__
        raise ConfigError(f"{flag} {path!r} cannot be written{where}: {reason}") from None
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(probe)
    try:
        free = shutil.disk_usage(folder).free
    except OSError:
        return
    if free < need:
        raise ConfigError(f"{flag} {path!r}: the disk has {_size(free)} free{where}; this command "
                          f"writes up to about {_size(need)} there: free some space or choose "
                          "another folder")


def check_output_dir(path: str, flag: str = "--out", need: int = MIN_FREE_BYTES) -> None:
    """Refuse, before any work is done, an output folder that is a file, lies under a file,
    cannot be written (read-only, no permission) or lacks ``need`` bytes of free space: the folder
    or its nearest existing ancestor is probed with a temporary file."""
    from oi.errors import ConfigError

    if not path:
        raise ConfigError(f"{flag} must name a folder, got an empty string")
    if os.path.exists(path) and not os.path.isdir(path):
        raise ConfigError(f"{flag} {path!r} is an existing file; expected a folder")
    existing = _nearest_existing(path)
    if not os.path.isdir(existing):
        raise ConfigError(f"{flag} {path!r} lies under {existing!r}, which is a file")
    _probe_writable(existing, flag, path, need)


def check_output_file(path: str, flag: str, need: int = MIN_FREE_BYTES) -> None:
    """Refuse, before any work is done, an output file that is a folder, lies under a file,
    cannot be written or lacks ``need`` bytes of free space (its folder, or the nearest existing
    ancestor of it, is probed)."""
    from oi.errors import ConfigError

    if not path:
        raise ConfigError(f"{flag} must name a file, got an empty string")
    if os.path.isdir(path):
        raise ConfigError(f"{flag} {path!r} is a folder; expected a file name")
    parent = _nearest_existing(os.path.dirname(os.path.abspath(path)))
    if not os.path.isdir(parent):
        raise ConfigError(f"{flag} {path!r} lies under {parent!r}, which is a file")
    if os.path.exists(path) and not os.path.isfile(path):
        raise ConfigError(f"{flag} {path!r} is not a regular file (a pipe, a socket or a device)")
    _probe_writable(parent, flag, path, need)
