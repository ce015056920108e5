"""Helpers of the Ray tests: processes and their listening sockets from /proc, and trial
functions that Tune runs in its own processes (sent by value)."""

from __future__ import annotations

import os
import signal
from pathlib import Path
from typing import Any


def descendants(root: int) -> list[int]:
    """Live descendants of process ``root`` (not itself), from /proc."""
    parents: dict[int, int] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[0] != "Z":
            parents[int(stat.parent.name)] = int(fields[1])
    found, frontier = [], [root]
    while frontier:
        parent = frontier.pop()
        children = [pid for pid, ppid in parents.items() if ppid == parent]
        found += children
        frontier += children
    return sorted(found)


def _socket_inodes(pid: int) -> set[int]:
    inodes = set()
    try:
        for fd in Path(f"/proc/{pid}/fd").iterdir():
            try:
                target = os.readlink(fd)
            except OSError:
                continue
            if target.startswith("socket:["):
                inodes.add(int(target[8:-1]))
    except OSError:
        pass
    return inodes


def _address(hex_address: str) -> str:
    host, port = hex_address.split(":")
    raw = bytes.fromhex(host)
    if len(raw) == 4:
        return ".".join(str(b) for b in raw[::-1]) + f":{int(port, 16)}"
    words = [raw[i:i + 4][::-1] for i in range(0, 16, 4)]
    full = b"".join(words)
    if full[:12] == b"\x00" * 10 + b"\xff\xff":
        return ".".join(str(b) for b in full[12:]) + f":{int(port, 16)}"
    return full.hex() + f":{int(port, 16)}"


def listening_addresses(pids: list[int]) -> list[str]:
    """``host:port`` of every TCP socket in state LISTEN owned by one of ``pids``."""
    owned = set().union(*(_socket_inodes(pid) for pid in pids)) if pids else set()
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A" and int(fields[9]) in owned:
                found.append(_address(fields[1]))
    return sorted(found)


def kill_once_then_score(point: dict[str, Any]) -> dict[str, Any]:
    """A trial whose process dies (SIGKILL) the first time it runs point ``fail``; its score
    is ``x``. Attempts are counted in files under ``marks``."""
    marks = Path(point["marks"])
    attempt = len(list(marks.glob(f"x{point['x']}-*"))) + 1
    (marks / f"x{point['x']}-{attempt}").write_text("")
    if point["x"] == point["fail"] and attempt == 1:
        os.kill(os.getpid(), signal.SIGKILL)
    return {"per_seed": [float(point["x"])]}


def held_until_released(point: dict[str, Any]) -> dict[str, Any]:
    """A trial that, for point ``hold``, waits until the file ``release`` exists (at most two
    minutes); its score is ``x``. Attempts are counted in files under ``marks``."""
    import time

    marks = Path(point["marks"])
    attempt = len(list(marks.glob(f"x{point['x']}-*"))) + 1
    (marks / f"x{point['x']}-{attempt}").write_text("")
    deadline = time.monotonic() + 120
    while point["x"] == point["hold"] and not Path(point["release"]).exists():
        if time.monotonic() > deadline:
            raise TimeoutError("never released")
        time.sleep(0.05)
    return {"per_seed": [float(point["x"])]}


def run_grid_driver(address: str, points: list[dict[str, Any]], storage: str, name: str,
                    max_concurrent_trials: int = 1) -> None:
    """A driver process of its own: join the cluster, run the grid (see ``held_until_released``)."""
    import logging
    import sys

    import ray

    from oi.runners.ray_tune import SweepError, run_grid

    ray.init(address=address, _node_ip_address="127.0.0.1", logging_level=logging.WARNING)
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    try:
        run_grid(held_until_released, points, storage=Path(storage), name=name,
                 max_concurrent_trials=max_concurrent_trials)
    except SweepError as err:
        print(err, file=sys.stderr)
        sys.exit(2)
