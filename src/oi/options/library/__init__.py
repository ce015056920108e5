"""Libraries of options written with the public option API: the hallway options of Four-Rooms
(:mod:`.hallways`), the exploration task's move options (:mod:`.moves`) and planner options
(:mod:`.planners`).

Runs name their options by a string (stored in run folders, so that a run is evaluated and resumed
with the same options): a library name of :data:`LIBRARIES`, ``targets-K`` (the top-K targets as
options, :func:`oi.options.library.planners.target_options`), or ``"package.module:function"`` for
a user's own factory ``env -> OptionSet``.
"""

from __future__ import annotations

import importlib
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
}
#: ``targets-K``, K in 1..64: the top-K targets by gain / distance as options.
TARGETS_LIBRARY = re.compile(r"targets-([1-9]|[1-5][0-9]|6[0-4])")


def resolve_options(spec: str) -> Callable[[Any], OptionSet]:
    """The options factory ``env -> OptionSet`` that ``spec`` names.

    Args:
        spec: A library name (:data:`LIBRARIES`) or ``"package.module:function"``.

    Raises:
        ConfigError: an unknown name, a module or function that cannot be imported.
    """
    ranked = TARGETS_LIBRARY.fullmatch(spec)
    if ranked:
        from oi.options.library.planners import target_options

        return partial(target_options, k=int(ranked.group(1)))
    target, kwargs = LIBRARIES.get(spec, (spec, {}))
    if ":" not in target:
        raise ConfigError(f"unknown options {spec!r}; expected one of {sorted(LIBRARIES)} or "
                          "'package.module:function' (a function env -> OptionSet)")
    module_name, _, function_name = target.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as err:
        raise ConfigError(f"options {spec!r}: cannot import {module_name!r} ({err})") from err
    factory = getattr(module, function_name, None)
    if not callable(factory):
        raise ConfigError(f"options {spec!r}: {module_name!r} has no function {function_name!r}")
    return partial(factory, **kwargs) if kwargs else factory  # type: ignore[no-any-return]
