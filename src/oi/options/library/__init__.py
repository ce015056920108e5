"""Libraries of options written with the public option API: the hallway options of Four-Rooms
(:mod:`.hallways`), the exploration task's move options (:mod:`.moves`) and planner options
(:mod:`.planners`).

Runs name their options by a string (stored in run folders, so that a run is evaluated and resumed
with the same options): a library name of :data:`LIBRARIES`, ``targets-K`` (the top-K targets as
options, :func:`oi.options.library.planners.target_options`), or ``"package.module:function"`` for
a user's own factory ``env -> OptionSet``. Resolving a ``package.module:function`` name imports the
module, which runs its code: a name read from a file someone else wrote is resolved only when
the user allows it (:mod:`oi.runners.trust`); a library name imports nothing but ``oi``'s own
modules.
"""

from __future__ import annotations

import functools
import importlib
import inspect
import re
from collections.abc import Callable
from functools import partial
from typing import Any

from oi.errors import ConfigError
from oi.options.option import OptionSet

#: Named option factories ``env -> OptionSet``: ``module:function`` plus keyword arguments.
LIBRARIES: dict[str, tuple[str, dict[str, Any]]] = {
    "moves": ("oi.options.library.moves:move_options", {"mode": "straight"}),
    "moves-one-step": ("oi.options.library.moves:move_options", {"mode": "one_step"}),
    "planners": ("oi.options.library.planners:planner_options", {}),
    "planners-ranked": ("oi.options.library.planners:planner_options",
                        {"names": ("gain_rate", "gain_rate_2", "gain_rate_3", "gain_rate_4")}),
    "methods": ("oi.options.library.methods:method_options", {}),
}
#: ``targets-K``, K in 1..64: the top-K targets by gain / distance as options (the cluster
#: candidates, ranking ``clusters``); ``targets-nodes-K``: the same over the candidates and order
#: of ``frontier-gain-nodes`` (ranking ``nodes``).
TARGETS_LIBRARY = re.compile(r"targets-(?:(nodes)-)?([1-9]|[1-5][0-9]|6[0-4])")

#: What an options name must be, for error messages.
EXPECTED = (f"one of {sorted(LIBRARIES)}, 'targets-K' or 'targets-nodes-K' (K in 1..64) or "
            "'package.module:function' (a Python function env -> OptionSet)")


def targets_library(k: int, ranking: str = "clusters") -> str:
    """The library name of the top-``k`` target options under ``ranking`` (``targets-K`` or
    ``targets-nodes-K``)."""
    return f"targets-{k}" if ranking == "clusters" else f"targets-{ranking}-{k}"


def is_own_module(module_name: str) -> bool:
    """Whether ``module_name`` is ``oi`` or one of its modules (importing it runs only ``oi``'s
    code)."""
    return module_name == "oi" or module_name.startswith("oi.")


def options_module(spec: str) -> str | None:
    """The module that resolving ``spec`` would import, when it is not ``oi``'s own (None for a
    library name or an ``oi.*`` module).

    Raises:
        ConfigError: ``spec`` is neither a library name nor ``module:function``.
    """
    if TARGETS_LIBRARY.fullmatch(spec):
        return None
    target, _ = LIBRARIES.get(spec, (spec, {}))
    module_name, sep, function_name = target.partition(":")
    if not sep or not module_name or not function_name:
        raise ConfigError(f"unknown options {spec!r}; expected {EXPECTED}")
    return None if is_own_module(module_name) else module_name


def check_factory(spec: str, factory: Any) -> None:
    """Refuse, before it is called with anything, what cannot be an options factory.

    A factory is a Python function (or a ``functools.partial`` of one) that takes the environment
    as its one required argument, or an :class:`OptionSet` subclass built from the environment.
    What it returns is checked when it is called (:class:`oi.options.OptionsWrapper`).

    Raises:
        ConfigError: not callable, a built-in (``os:system``), a class that is not an
            OptionSet, or a function whose arguments cannot be one environment.
    """
    expected = "expected a Python function env -> OptionSet"
    target = factory.func if isinstance(factory, functools.partial) else factory
    if not callable(target):
        raise ConfigError(f"options {spec!r} names {type(target).__name__} {target!r}, which is not "
                          f"callable; {expected}")
    if isinstance(target, type):
        if not issubclass(target, OptionSet):
            raise ConfigError(f"options {spec!r} names class {target.__qualname__!r}, which is not an "
                              f"OptionSet; {expected}")
    elif not inspect.isfunction(target):
        kind = "a built-in function" if inspect.isbuiltin(target) else f"a {type(target).__name__}"
        raise ConfigError(f"options {spec!r} names {kind}, not a Python function; {expected}")
    try:
        signature = inspect.signature(factory)
        signature.bind(object())
    except (TypeError, ValueError) as err:
        raise ConfigError(f"options {spec!r}: its arguments cannot be one environment ({err}); "
                          f"{expected}") from None


def resolve_options(spec: str) -> Callable[[Any], OptionSet]:
    """The options factory ``env -> OptionSet`` that ``spec`` names (importing its module).

    Args:
        spec: A library name (:data:`LIBRARIES`) or ``"package.module:function"``.

    Raises:
        ConfigError: an unknown name, a module or function that cannot be imported, or something
            that is not an options factory (:func:`check_factory`).
    """
    ranked = TARGETS_LIBRARY.fullmatch(spec)
    if ranked:
        from oi.options.library.planners import target_options

        if ranked.group(1):
            return partial(target_options, k=int(ranked.group(2)), ranking=ranked.group(1))
        return partial(target_options, k=int(ranked.group(2)))
    options_module(spec)  # the form of the name, before anything is imported
    target, kwargs = LIBRARIES.get(spec, (spec, {}))
    module_name, _, function_name = target.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as err:
        raise ConfigError(f"options {spec!r}: cannot import {module_name!r} ({err}); expected "
                          f"{EXPECTED}") from err
    except Exception as err:  # the module's own code failed while it was imported
        raise ConfigError(f"options {spec!r}: importing {module_name!r} failed: "
                          f"{type(err).__name__}: {err}") from err
    factory = getattr(module, function_name, None)
    if factory is None:
        raise ConfigError(f"options {spec!r}: {module_name!r} has no function {function_name!r}; "
                          f"expected {EXPECTED}")
    resolved = partial(factory, **kwargs) if kwargs else factory
    check_factory(spec, resolved)
    return resolved  # type: ignore[no-any-return]
