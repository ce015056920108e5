"""One registry of learning methods, tabular and deep: the one place a new method is added.

A :class:`Method` names everything the rest of the library needs to use a method without
knowing it: its config class (built and validated from a dict, saved as a dict), the agent
class, the arrays an agent saves, the compiled training loop (tabular), and the network builder
(deep). Saving writes ``{"method": name, "config": {...}}``; loading, the compiled runner, the
presets and the command line look the name up here instead of branching on types.

The built-in methods register themselves in the modules of :data:`BUILTIN_MODULES`, imported on
the first lookup (so that ``import oi`` does not import torch). A user's method registers with
:func:`register` and is then found by name everywhere, the command line included.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

from oi.errors import ConfigError

#: What a method learns over: a table of states (``tabular``) or images through a network (``deep``).
Kind = Literal["tabular", "deep"]
KINDS: tuple[str, ...] = ("tabular", "deep")

#: Modules whose import registers the built-in methods.
BUILTIN_MODULES: tuple[str, ...] = ("oi.agents.tabular.methods", "oi.agents.deep.methods")


@dataclass(frozen=True)
class Method:
    """Everything the library needs to train, save, load and deploy one method.

    Attributes:
        name: The method's name (``--method`` / ``--agent``, the ``method`` key of saved files).
        kind: ``"tabular"`` or ``"deep"``.
        config_class: The dataclass of its settings.
        label: How tables and figures name it (e.g. ``"Option-Interruption"``).
        agent_class: The agent (tabular) or actor (deep) class, when it has its own.
        arrays: Names of the arrays an agent of this method saves and loads (tabular).
        compiled_loop: The compiled training loop (tabular), called by the compiled runner.
        build_network: ``(config, n_choices, observation_shape) -> nn.Module`` (deep).
        defaults: Config fields this method sets on top of the config class's defaults
            (``noint`` is Option-Interruption with ``interruption=False``).
        extra: Anything else a method's own code needs to find by name.
    """

    name: str
    kind: Kind
    config_class: type
    label: str = ""
    agent_class: type | None = None
    arrays: tuple[str, ...] = ()
    compiled_loop: Callable[..., Any] | None = None
    build_network: Callable[..., Any] | None = None
    defaults: dict[str, Any] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not (isinstance(self.name, str) and self.name.isidentifier()):
            raise ConfigError(f"a method's name must be an identifier, got {self.name!r}")
        if self.kind not in KINDS:
            raise ConfigError(f"method {self.name!r}: kind must be one of {KINDS}, got {self.kind!r}")
        if not isinstance(self.config_class, type):
            raise ConfigError(
                f"method {self.name!r}: config_class must be a class, got {self.config_class!r}")


#: Registered methods by kind, then name: a tabular and a deep method may share a name (``oi``
#: is both), since every caller knows which kind it needs.
_METHODS: dict[str, dict[str, Method]] = {kind: {} for kind in KINDS}
_loaded = False


def register(method: Method, *, replace: bool = False) -> Method:
    """Add ``method`` to the registry (``replace=True`` to redefine a name) and return it."""
    if not isinstance(method, Method):
        raise ConfigError(f"register takes a Method, got {type(method).__name__}")
    known = _METHODS[method.kind]
    if method.name in known and not replace and known[method.name] != method:
        raise ConfigError(f"{method.kind} method {method.name!r} is already registered; pass replace=True "
                          "to redefine it")
    known[method.name] = method
    return method


def unregister(name: str, kind: str | None = None) -> None:
    """Remove a method added by :func:`register` (of ``kind``, or of every kind; tests and
    notebooks)."""
    for k in KINDS if kind is None else (_check_kind(kind),):
        _METHODS[k].pop(name, None)


def _check_kind(kind: str) -> str:
    if kind not in KINDS:
        raise ConfigError(f"kind must be one of {KINDS}, got {kind!r}")
    return kind


def _load_builtins() -> None:
    global _loaded
    if not _loaded:
        _loaded = True
        for module in BUILTIN_MODULES:
            try:
                importlib.import_module(module)
            except ModuleNotFoundError as error:
                if error.name != module:  # a real missing dependency, not a missing module
                    raise


def methods(kind: str) -> dict[str, Method]:
    """The registered methods of ``kind`` by name, in registration order."""
    _load_builtins()
    return dict(_METHODS[_check_kind(kind)])


def get(name: str, kind: str) -> Method:
    """The ``kind`` method called ``name``; a :class:`ConfigError` naming the known ones otherwise."""
    known = methods(kind)
    if name not in known:
        raise ConfigError(f"unknown {kind} method {name!r}; expected one of {sorted(known)}")
    return known[name]
