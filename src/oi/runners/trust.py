"""Which names of a run would import code, and the user's permission to import it.

A run names its options and its environment by strings (``RunConfig.options``,
``RunConfig.env_id``), stored in the run folder's ``config.json`` and written in sweep files. Two
forms import a module, and so run whatever code the module runs when it is imported:

* options ``"package.module:function"`` (a user's factory ``env -> OptionSet``);
* an environment id with a module prefix, ``"package.module:Name-v0"`` (Gymnasium imports the
  module, which is expected to register the id).

Names typed by the user (``--options``, ``--env``, a ``RunConfig`` built in Python) are the user's
own choice and are imported as given. Names read from a file that someone else may have written
(a run folder of :func:`oi.runners.run_folder.open_run_folder`, a sweep file) are imported only
when the user allows it: ``trust_code=True`` in the API, ``--trust-code`` on the command line (the
``trust_remote_code`` convention). Without it nothing is imported and
:class:`oi.errors.UntrustedCodeError` names the module. Built-in names need no permission: the
option libraries (``moves``, ``moves-one-step``, ``planners``, ``planners-ranked``), ``oi``'s own
modules, and environment ids without a module prefix (``oi/Exploration-v0``, Gymnasium's own, or
ids the user's code registered), which are looked up in Gymnasium's registry, not imported by
name. Checkpoints are loaded weights-only (:mod:`oi.runners.checkpoint`), so with these checks a
run folder is as safe to open as its checkpoint.
"""

from __future__ import annotations

from collections.abc import Iterable

from oi.errors import UntrustedCodeError
from oi.options.library import is_own_module, options_module

#: How the user allows a file's modules to be imported, for messages.
ALLOW_HINT = "--trust-code (trust_code=True in the API)"


def env_module(env_id: str) -> str | None:
    """The module that ``gymnasium.make(env_id)`` imports by name, when it is not ``oi``'s own:
    the ``module`` of ``"module:Name-v0"`` (None for an id without a module prefix)."""
    module_name, sep, _ = env_id.partition(":")
    if not sep or not module_name or is_own_module(module_name):
        return None
    return module_name


def imported_modules(options: Iterable[str] = (), env_ids: Iterable[str] = ()) -> list[tuple[str, str, str]]:
    """``(field, name, module)`` for every name that would import a module other than ``oi``'s.

    Raises:
        ConfigError: an options name of neither accepted form.
    """
    found = []
    for spec in options:
        module = options_module(spec)
        if module is not None:
            found.append(("options", spec, module))
    for env_id in env_ids:
        module = env_module(env_id)
        if module is not None:
            found.append(("env_id", env_id, module))
    return found


def check_trusted(where: str, *, options: Iterable[str] = (), env_ids: Iterable[str] = (),
                  trust_code: bool = False) -> None:
    """Refuse, before anything is imported, names from ``where`` that would import a module,
    unless the user allowed it.

    Args:
        where: What the names were read from, for the message (``"run folder 'runs/x'"``).
        options: Options names (``RunConfig.options``).
        env_ids: Environment ids (``RunConfig.env_id``).
        trust_code: The user allows importing them.

    Raises:
        UntrustedCodeError: a name imports a module and ``trust_code`` is false (one line: the
            name, the module and how to allow it).
    """
    found = imported_modules(options, env_ids)
    if found and not trust_code:
        field, name, module = found[0]
        more = f" (and {len(found) - 1} more)" if len(found) > 1 else ""
        raise UntrustedCodeError(
            f"{where} names {field} {name!r}, which would import module {module!r} and run its "
            f"code{more}; if you trust where it came from, add {ALLOW_HINT}")
