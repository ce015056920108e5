"""What the library accepts as a number: one definition for every validator.

A Gymnasium user's sizes are NumPy scalars (``env.observation_space.n`` is ``np.int64``), so a
number is a Python *or* NumPy scalar (anything registered as :class:`numbers.Integral` or
:class:`numbers.Real`, and 0-d arrays), never a bool (``True`` is an ``int`` to Python, but no
one means 1 by it). Validated values are handed on as plain Python ``int`` and ``float``, so that
configs compare, hash and serialise to JSON as if they had been typed by hand.

This module imports nothing heavy (no NumPy): the command line's parser uses it too.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import Any

from oi.errors import ConfigError

__all__ = ["MAX_SEED", "as_python", "check_integer", "check_real", "is_integer", "is_real",
           "plain_fields"]

#: Largest seed anywhere (a signed 64-bit integer: what NumPy, numba and torch all hold; torch's
#: generators take up to 2^64 - 1, so a seed plus a worker's or an episode's offset still fits).
MAX_SEED = 2**63 - 1


def as_python(value: Any) -> Any:
    """``value`` with a NumPy (or other array-library) scalar or 0-d array turned into the Python
    scalar it holds (``np.int64(48)`` -> ``48``, ``np.True_`` -> ``True``); anything else as is."""
    if type(value) in (bool, int, float, str) or value is None:
        return value
    if getattr(value, "shape", None) == () and hasattr(value, "dtype") and callable(
            getattr(value, "item", None)):
        try:
            return value.item()
        except (TypeError, ValueError):  # pragma: no cover - an exotic scalar type
            return value
    return value


def is_integer(value: Any) -> bool:
    """An integer (Python or NumPy, or a 0-d integer array), not a bool."""
    value = as_python(value)
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def is_real(value: Any) -> bool:
    """A real number (integer or floating, Python or NumPy, or a 0-d array), not a bool; NaN and
    infinity included (see :func:`check_real` for finiteness)."""
    value = as_python(value)
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _bounds(minimum: int | None, maximum: int | None) -> str:
    if minimum is not None and maximum is not None:
        return f"in [{minimum}, {maximum}]"
    if minimum is not None:
        return f">= {minimum}"
    if maximum is not None:
        return f"<= {maximum}"
    return ""


def check_integer(name: str, value: Any, minimum: int | None = None,
                  maximum: int | None = None) -> int:
    """``value`` as a Python ``int``, refusing a non-integer, a bool and a value outside
    ``[minimum, maximum]``.

    Raises:
        ConfigError: naming ``name``, the value and what was expected.
    """
    plain = as_python(value)
    if not is_integer(plain):
        bounds = _bounds(minimum, maximum)
        raise ConfigError(f"{name} must be an integer{' ' + bounds if bounds else ''}, got "
                          f"{_shown(value)}")
    if minimum is not None and plain < minimum:
        raise ConfigError(f"{name} must be an integer >= {minimum}, got {_shown(value)}")
    if maximum is not None and plain > maximum:
        raise ConfigError(f"{name} must be an integer <= {maximum:,}, got {_shown(value)}")
    return int(plain)


def check_real(name: str, value: Any, low: float | None = None, high: float | None = None, *,
               low_open: bool = False, high_open: bool = False, finite: bool = True) -> float:
    """``value`` as a Python ``float``, refusing a non-number, a bool, NaN (always), infinity
    (where ``finite``) and a value outside ``low..high`` (open ends where ``low_open`` or
    ``high_open``).

    Raises:
        ConfigError: naming ``name``, the value and what was expected.
    """
    plain = as_python(value)
    ok = is_real(plain)
    number = math.nan
    if ok:
        number = float(plain) if not isinstance(plain, int) or abs(plain) < 2**1023 else math.inf
        ok = not math.isnan(number) and (math.isfinite(number) or not finite)
        if ok and low is not None:
            ok = number > low if low_open else number >= low
        if ok and high is not None:
            ok = number < high if high_open else number <= high
    if not ok:
        raise ConfigError(f"{name} must be {_expected(low, high, low_open, high_open, finite)}, "
                          f"got {_shown(value)}")
    return number


def _expected(low: float | None, high: float | None, low_open: bool, high_open: bool,
              finite: bool) -> str:
    kind = "a finite number" if finite else "a number"
    if low is not None and high is not None:
        return f"a number in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
    if low is not None:
        return f"{kind} {'>' if low_open else '>='} {low:g}"
    if high is not None:
        return f"{kind} {'<' if high_open else '<='} {high:g}"
    return kind


def _shown(value: Any) -> str:
    if isinstance(value, int) and value.bit_length() > 256:
        return f"an integer of about {int(value.bit_length() * math.log10(2)) + 1:,} digits"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def plain_fields(instance: Any) -> None:
    """Replace the NumPy scalars among a (frozen) dataclass's fields by the Python scalars they
    hold, in place; each config calls it first in ``__post_init__``, before its checks."""
    for f in dataclasses.fields(instance):
        value = getattr(instance, f.name)
        plain = as_python(value)
        if isinstance(value, (tuple, list)):
            items = [as_python(v) for v in value]
            if any(a is not b for a, b in zip(items, value, strict=True)):
                plain = type(value)(items)
        if plain is not value:
            object.__setattr__(instance, f.name, plain)
