"""Commands of the exploration concern (filled in by its module owner)."""

from __future__ import annotations

import argparse


def register(groups: dict[str, argparse._SubParsersAction]) -> None:
    """Add this concern's commands to the shared verbs."""
