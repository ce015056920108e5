"""Independent pieces of work spread over this process, local worker processes or Ray tasks.

What every independent run of the experiments goes through (``--jobs``, ``--backend``): the
function is given the item alone (every seed is in the item), so a result does not depend on
where it ran or in what order the items finished.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from functools import partial
from typing import Any

from oi.runners.ray_cluster import Backend, current_backend, ray_session
from oi.runners.ray_tasks import map_tasks
from oi.utils.workers import init_worker


def _indexed(fn: Callable[[Any], Any], pair: tuple[int, Any]) -> tuple[int, Any]:
    index, item = pair
    return index, fn(item)


def spread(fn: Callable[[Any], Any], items: Sequence[Any], *, jobs: int = 1,
           backend: Backend | None = None, chunksize: int = 1) -> Iterator[tuple[int, Any]]:
    """``fn(item)`` for every item: in this process (``jobs`` 1), over ``jobs`` local worker
    processes, or as one Ray task per item (retried if its worker is lost); yields
    ``(index, result)`` as each finishes (in order only in this process). What every independent
    run of the experiments goes through, so that they all take ``--backend``.

    Args:
        fn: A module-level function of one item (every seed in the item): it gives the same
            result wherever it runs.
        items: The work.
        jobs: Local worker processes (not read by Ray).
        backend: Where (None: :func:`oi.runners.ray_cluster.current_backend`).
        chunksize: Items per hand-out to a local worker.
    """
    backend = current_backend() if backend is None else backend
    if backend.is_ray:
        with ray_session(backend):
            yield from map_tasks(fn, items)
    elif jobs <= 1 or len(items) <= 1:
        for index, item in enumerate(items):
            yield index, fn(item)
    else:
        context = mp.get_context("fork" if sys.platform.startswith("linux") else "spawn")
        with context.Pool(min(jobs, len(items)), initializer=init_worker,
                          initargs=(os.getpid(),)) as pool:
            yield from pool.imap_unordered(partial(_indexed, fn), enumerate(items), chunksize=chunksize)


def gather(fn: Callable[[Any], Any], items: Sequence[Any], *, jobs: int = 1, backend: Backend | None = None,
           desc: str = "run", progress: bool = True) -> list[Any]:
    """:func:`spread` with a progress bar (one tick per item, on stderr), the results in the
    order of ``items`` whatever order they finished in."""
    from tqdm import tqdm

    results: list[Any] = [None] * len(items)
    with tqdm(total=len(items), desc=desc, unit="run", disable=not progress, file=sys.stderr) as bar:
        for index, result in spread(fn, items, jobs=jobs, backend=backend):
            results[index] = result
            bar.update(1)
    return results
