"""``--trust-code``: let a file someone else may have written (a run folder's config.json, a sweep
file) name modules to import (:mod:`oi.runners.trust`)."""

from __future__ import annotations

import argparse

TRUST_HELP = ("allow the {what} to name modules to import, running their code (its own "
              "options factory 'package.module:function' or environment 'module:Name-v0'); "
              "built-in options and environments need no permission (off)")


def add_trust_argument(parser: argparse.ArgumentParser, what: str = "run folder") -> None:
    """Add ``--trust-code`` to a command that opens a ``what``."""
    parser.add_argument("--trust-code", action="store_true", help=TRUST_HELP.format(what=what))
