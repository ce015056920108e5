"""Entry point of the ``oi`` command.

Each concern registers its own sub-commands (``register(groups)`` in its ``oi.cli`` module) into the
shared verbs: ``oi reproduce NAME``, ``oi bench NAME``, ``oi train NAME``, ``oi render NAME`` and
top-level commands (``oi explore``, ``oi eval``, ...). A command with ``--backend`` runs inside
its backend (:func:`oi.cli.backend.backend_scope`: Ray is connected once, when first needed, and
closed at the end). Library errors (:class:`oi.errors.OIError`)
become one line on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import functools
import importlib
import re
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

from oi import __version__
from oi.cli.backend import backend_scope
from oi.errors import OIError

#: Modules that add commands; each defines ``register(groups: dict[str, argparse._SubParsersAction])``.
COMMAND_MODULES = ("oi.cli.fourrooms", "oi.cli.exploration", "oi.cli.deep", "oi.cli.agents",
                   "oi.cli.explorer", "oi.cli.sweep", "oi.cli.options", "oi.cli.results",
                   "oi.cli.imitation", "oi.cli.ship")

#: Verbs under which concerns add named sub-commands.
GROUPS = {
    "reproduce": "reproduce a figure or table of the paper",
    "bench": "print speed figures (steps or frames per second)",
    "train": "train an agent",
    "sweep": "grid searches of settings: a mean and 95% CI per grid point, and the best point",
    "render": "write an episode to a GIF or MP4",
}


class PlainHelpFormatter(argparse.HelpFormatter):
    """Help texts are plain text: a ``%`` is printed as written (argparse would %-format them, so
    one "95% CI" crashed ``oi --help``); ``%(default)s`` and the like are still expanded."""

    def _expand_help(self, action: argparse.Action) -> str:
        text = self._get_help_string(action) or ""
        params = {**vars(action), "prog": self._prog}
        params = {k: v for k, v in params.items() if v is not argparse.SUPPRESS}
        for name in ("choices",):
            if params.get(name) is not None:
                params[name] = ", ".join(map(str, params[name]))
        return re.sub(r"%\((\w+)\)s", lambda m: str(params.get(m.group(1), m.group(0))), text)


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr (with a pointer to ``--help``) and
    exit code 2; sub-command parsers inherit it, and its help texts are plain text
    (:class:`PlainHelpFormatter`)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", PlainHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        """Print ``oi: error: PROG: MESSAGE`` and exit with code 2."""
        self.exit(2, f"oi: error: {self.prog}: {message} (see `{self.prog} --help`)\n")


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser, with every registered command."""
    parser = OneLineParser(
        prog="oi", description="Option-Interruption: learn when to interrupt hand-designed options."
    )
    parser.add_argument("--version", action="version", version=f"oi {__version__}")
    top = parser.add_subparsers(dest="command", metavar="COMMAND")
    top.required = True
    groups: dict[str, argparse._SubParsersAction] = {"top": top}
    for verb, help_text in GROUPS.items():
        sub = top.add_parser(verb, help=help_text, description=help_text)
        inner = sub.add_subparsers(dest="target", metavar="NAME")
        inner.required = True
        groups[verb] = inner
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(groups)
    from oi.cli.results import complete_reproduce_commands

    complete_reproduce_commands(groups)  # every reproduce command says when its --out is complete
    return parser


@functools.lru_cache(maxsize=1)
def _parser() -> argparse.ArgumentParser:
    """The parser, built once per process (a parser is not changed by parsing)."""
    return build_parser()


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    args = _parser().parse_args(argv)
    try:
        with backend_scope(args):
            return int(args.func(args) or 0)
    except OIError as err:
        print(f"oi: error: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        where = f" {err.filename!r}" if err.filename else ""
        print(f"oi: error: cannot use{where}: {err.strerror or err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("oi: interrupted; results written so far are kept", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
