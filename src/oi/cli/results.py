"""Result folders of the ``reproduce`` commands: every one of them writes ``complete.json`` last
(:mod:`oi.utils.results`, applied to them all by :func:`complete_reproduce_commands`), and
``oi verify RESULTS_DIR`` says whether a folder is complete."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any


def _completing(func: Callable[[argparse.Namespace], int], command: str
                ) -> Callable[[argparse.Namespace], int]:
    """``func`` run inside :func:`oi.utils.results.result_folder` of its ``--out``; the manifest
    is written only when it returns 0."""

    def run(args: argparse.Namespace) -> int:
        from oi.utils.results import result_folder

        arguments = {k: v for k, v in vars(args).items() if not callable(v)}
        with result_folder(args.out, command=command, arguments=arguments) as results:
            code = int(func(args) or 0)
            results.succeeded = code == 0
        return code

    return run


def complete_reproduce_commands(groups: dict[str, argparse._SubParsersAction]) -> None:
    """Make every registered ``oi reproduce NAME`` command write ``complete.json`` into its
    ``--out`` when it finishes (and clean the stale temporaries there when it starts)."""
    for name, parser in groups["reproduce"].choices.items():
        func = parser.get_default("func")
        if func is not None and parser.get_default("out") is not None:
            parser.set_defaults(func=_completing(func, f"oi reproduce {name}"))


def _verify(args: argparse.Namespace) -> int:
    from oi.utils.results import MANIFEST, check_results

    doc = check_results(args.results_dir)
    files: dict[str, Any] = doc["files"]
    print(f"{args.results_dir} is complete: {len(files)} files of `{doc['command']}` (finished "
          f"{doc.get('finished', '?')}), as {MANIFEST} lists them")
    return 0


def register(groups: dict[str, argparse._SubParsersAction]) -> None:
    """Add ``oi verify``."""
    text = ("say whether a results folder of `oi reproduce ...` is complete: its complete.json is "
            "there and every file it lists is unchanged (exit 0), else one line saying what is "
            "missing (exit 2)")
    p = groups["top"].add_parser("verify", help=text, description=text)
    p.add_argument("results_dir", metavar="RESULTS_DIR", help="the --out folder of a reproduce command")
    p.set_defaults(func=_verify)
