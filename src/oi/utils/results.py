"""Result folders that say whether they are complete.

A command that writes a set of results into a folder (every ``oi reproduce`` command) runs inside
:func:`result_folder`: it first removes the stale temporaries that a killed earlier run left there
(:func:`oi.utils.atomic.clean_stale_temporaries`), then notes every file it writes atomically. The
first write removes an earlier ``complete.json`` (the folder is being rewritten, so it is no
longer a complete set); when the command has finished, ``complete.json`` is written last,
atomically: the command and its arguments, when it finished, and each file it wrote (below the
folder) with its size and SHA-256. A folder is complete when ``complete.json`` is there and every
file it lists is as listed (:func:`check_results`); a kill at any moment leaves either no
``complete.json`` or one whose files disagree, and both read as incomplete.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from oi.errors import OIError
from oi.utils.atomic import clean_stale_temporaries, watch_writes, write_json

#: The manifest of a complete result folder.
MANIFEST = "complete.json"
#: Version of the manifest's layout.
MANIFEST_FORMAT = 1


class IncompleteResultsError(OIError):
    """A result folder is not a complete set: no ``complete.json`` (the command that writes it was
    interrupted, failed, or is still running), or a listed file is missing or changed."""


def file_digest(path: str | os.PathLike[str]) -> str:
    """SHA-256 of a file's bytes, as hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@dataclass
class ResultSet:
    """The folder of :func:`result_folder`.

    Attributes:
        path: The folder (absolute).
        written: The files written into it so far (absolute), in the order of their first write.
        succeeded: Write ``complete.json`` at the end (clear it when the command failed).
    """

    path: Path
    written: list[Path] = field(default_factory=list)
    succeeded: bool = True


@contextlib.contextmanager
def result_folder(out: str | os.PathLike[str], *, command: str,
                  arguments: dict[str, Any] | None = None) -> Iterator[ResultSet]:
    """Run a command that writes its results into ``out``; when the block ends without an
    exception (and ``succeeded`` was not cleared), write ``complete.json``.

    Args:
        out: The result folder.
        command: What wrote it (``"oi reproduce fourrooms"``), recorded in the manifest.
        arguments: The command's settings (plain types), recorded in the manifest.
    """
    folder = Path(out).absolute()
    manifest = folder / MANIFEST
    results = ResultSet(folder)
    written = results.written
    clean_stale_temporaries(folder)

    def noted(target: Path) -> None:
        if target == manifest or not target.is_relative_to(folder):
            return
        if not written:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(manifest)  # no longer the set it described
        if target not in written:
            written.append(target)

    with watch_writes(noted):
        yield results
    if not results.succeeded:
        return
    files = {str(p.relative_to(folder)): {"bytes": p.stat().st_size, "sha256": file_digest(p)}
             for p in sorted(written) if p.is_file()}
    write_json(manifest, {
        "format": MANIFEST_FORMAT,
        "command": command,
        "arguments": json.loads(json.dumps(arguments or {}, default=str)),
        "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "files": files,
    })


def check_results(out: str | os.PathLike[str]) -> dict[str, Any]:
    """The manifest of a complete result folder.

    Raises:
        IncompleteResultsError: no such folder, no (readable) ``complete.json``, or a file it
            lists is missing or differs (size or SHA-256) from what was written.
    """
    folder = Path(out)
    where = f"results folder {str(out)!r}"
    if not folder.is_dir():
        raise IncompleteResultsError(f"{where} does not exist")
    manifest = folder / MANIFEST
    if not manifest.is_file():
        raise IncompleteResultsError(
            f"{where} is incomplete: it has no {MANIFEST} (the command that writes it was "
            "interrupted or failed, or is still running); run the command again")
    try:
        doc = json.loads(manifest.read_text())
        files = doc["files"]
        command = str(doc["command"])
        if not isinstance(files, dict):
            raise TypeError("files is not a mapping")
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise IncompleteResultsError(f"{where}: {MANIFEST} cannot be read ({err})") from None
    for name, entry in sorted(files.items()):
        path = folder / name
        if not path.is_file():
            raise IncompleteResultsError(f"{where} is incomplete: {name} is missing (listed in "
                                         f"{MANIFEST} by {command})")
        if path.stat().st_size != entry.get("bytes") or file_digest(path) != entry.get("sha256"):
            raise IncompleteResultsError(
                f"{where} is incomplete: {name} changed after {command} wrote it (an interrupted "
                "rerun, or an edit); run the command again")
    return dict(doc)
