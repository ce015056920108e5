"""The validators every agent config uses: each names the field, the bad value and what was
expected (:class:`oi.errors.ConfigError`).

What counts as a number is defined once, in :mod:`oi.utils.numbers`: Python and NumPy scalars
alike (a Gymnasium space's ``n`` is ``np.int64``), never a bool. Each validator returns the value
as a plain Python scalar; a config calls :func:`plain_fields` first in ``__post_init__`` so that it
stores plain scalars (and serialises to JSON) whatever the caller passed.
"""

from __future__ import annotations

from typing import Any, get_args

from oi.errors import ConfigError
from oi.utils.numbers import as_python, check_integer, check_real, plain_fields

__all__ = ["MIN_TEMPERATURE", "check_bool", "check_choice", "check_count", "check_finite",
           "check_positive", "check_range", "check_rate", "plain_fields"]

#: Boltzmann temperatures below this make ``preference / T`` overflow.
MIN_TEMPERATURE = 1e-6


def check_rate(name: str, value: Any) -> float:
    """A finite number >= 0 (a step size or a coefficient)."""
    return check_real(name, value, 0.0)


def check_positive(name: str, value: Any, minimum: float = 0.0) -> float:
    """A finite number > ``minimum``."""
    return check_real(name, value, minimum, low_open=True)


def check_finite(name: str, value: Any) -> float:
    """A finite number."""
    return check_real(name, value)


def check_range(name: str, value: Any, low: float, high: float) -> float:
    """A number in ``[low, high]``."""
    try:
        return check_real(name, value, low, high)
    except ConfigError:
        raise ConfigError(f"{name} must lie in [{low:g}, {high:g}], got {value!r}") from None


def check_count(name: str, value: Any, minimum: int = 0, maximum: int | None = None) -> int:
    """An integer >= ``minimum`` (and <= ``maximum``)."""
    return check_integer(name, value, minimum, maximum)


def check_bool(name: str, value: Any) -> bool:
    """True or false (a Python or NumPy bool)."""
    plain = as_python(value)
    if not isinstance(plain, bool):
        raise ConfigError(f"{name} must be true or false, got {value!r}")
    return plain


def check_choice(name: str, value: Any, kind: Any) -> Any:
    """One of the values of a ``Literal`` type."""
    allowed = get_args(kind)
    if not isinstance(value, str) or value not in allowed:
        raise ConfigError(f"{name} must be one of {list(allowed)}, got {value!r}")
    return value
