"""One reading of a setting's value into its field's type, for ``--set``, ``--grid`` and sweep files.

A value comes either as text (the command line) or already typed (YAML, TOML, JSON); both are
read by :func:`typed_setting`, so a setting means the same wherever it is given.
"""

from __future__ import annotations

import types
import typing
from typing import Any

from oi.errors import ConfigError
from oi.utils.numbers import is_integer, is_real

__all__ = ["typed_setting"]

_TRUE = ("1", "true", "yes", "on")
_FALSE = ("0", "false", "no", "off")
#: Words that mean "not set" for an optional field.
_NONE = ("none", "auto", "null")


def _optional(kind: Any) -> tuple[Any, bool]:
    """``(T, True)`` for ``T | None``, ``(kind, False)`` otherwise."""
    if isinstance(kind, types.UnionType) or typing.get_origin(kind) is typing.Union:
        args = [a for a in typing.get_args(kind) if a is not type(None)]
        if len(args) == 1 and len(typing.get_args(kind)) == 2:
            return args[0], True
    return kind, False


def typed_setting(name: str, value: Any, kind: Any) -> Any:
    """``value`` read as a ``kind`` (``bool``, ``int``, ``float``, ``str``, or one of them ``| None``).

    Text is parsed (``true``/``false``, ``1``/``0``, ``yes``/``no``, ``on``/``off`` for a bool;
    ``none``/``auto``/``null`` for ``None`` where the field is optional); an integer is taken where
    a float is expected; any other kind is handed on as given.

    Raises:
        ConfigError: naming ``name``, what was expected and the value.
    """
    kind, optional = _optional(kind)
    if optional and (value is None or (isinstance(value, str) and value.lower() in _NONE)):
        return None
    text = value.lower() if isinstance(value, str) else None
    if kind is bool:
        if isinstance(value, bool):
            return value
        if text in _TRUE or text in _FALSE:
            return text in _TRUE
        raise ConfigError(f"{name} must be true or false, got {value!r}")
    if kind is int:
        if is_integer(value):
            return int(value)
        try:
            return int(value) if isinstance(value, str) else _fail()
        except ValueError:
            raise ConfigError(f"{name} must be an integer, got {value!r}") from None
    if kind is float:
        if is_real(value) and (not isinstance(value, int) or abs(value) < 2**1023):
            return float(value)
        try:
            return float(value) if isinstance(value, str) else _fail()
        except ValueError:
            raise ConfigError(f"{name} must be a number, got {value!r}") from None
    if kind is str:
        if isinstance(value, str):
            return value
        raise ConfigError(f"{name} must be text, got {value!r}")
    return value


def _fail() -> Any:
    raise ValueError
