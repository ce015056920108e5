"""Small torch helpers shared by the research nets (torch imported inside, an optional dependency)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from oi.errors import ConfigError

T = TypeVar("T")


def seeded(build: Callable[[], T], seed: int) -> T:
    """``build()`` with torch's global generator seeded by ``seed``, which is restored afterwards
    (so a net's initial weights depend on ``seed`` only, and the caller's draws are undisturbed)."""
    import torch

    state = torch.random.get_rng_state()
    torch.manual_seed(seed)
    try:
        return build()
    finally:
        torch.random.set_rng_state(state)


def load_weights_only(file: Path, what: str, expected: str) -> Any:
    """What ``torch.load(file, weights_only=True)`` gives, on the CPU.

    Args:
        file: The file.
        what: What it holds, for the messages (e.g. ``"map predictor net"``).
        expected: What writes such a file, for the message when there is none.

    Raises:
        ConfigError: no such file, or torch missing (the file's load errors are the caller's).
    """
    if not file.is_file():
        raise ConfigError(f"{what} {str(file)!r}: no such file (expected {expected})")
    try:
        import torch
    except ImportError as err:
        raise ConfigError(f"the {what} needs torch: pip install 'oi[deep]'") from err
    return torch.load(file, map_location="cpu", weights_only=True)
