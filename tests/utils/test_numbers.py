"""What counts as a number: Python and NumPy scalars, never a bool; validated values come back as
plain Python scalars."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import pytest

from oi.errors import ConfigError
from oi.utils.numbers import as_python, check_integer, check_real, is_integer, is_real, plain_fields


@pytest.mark.parametrize("value", [3, np.int64(3), np.uint8(3), np.int32(-3), np.array(3)])
def test_integers(value: object) -> None:
    assert is_integer(value) and is_real(value)
    assert type(check_integer("n", value)) is int


@pytest.mark.parametrize("value", [2.5, np.float32(2.5), np.float64(2.5), np.array(2.5), Fraction(5, 2)])
def test_reals(value: object) -> None:
    assert is_real(value) and not is_integer(value)
    assert check_real("x", value) == 2.5 and type(check_real("x", value)) is float


@pytest.mark.parametrize("value", [True, False, np.True_, np.bool_(False), "3", None, [3], np.array([3]),
                                   1 + 2j, np.complex64(1)])
def test_not_numbers(value: object) -> None:
    assert not is_integer(value) and not is_real(value)
    with pytest.raises(ConfigError, match="must be an integer"):
        check_integer("n", value)
    with pytest.raises(ConfigError, match="must be a finite number"):
        check_real("x", value)


def test_bounds_and_non_finite_values_are_named() -> None:
    with pytest.raises(ConfigError, match=r"^n must be an integer >= 1, got np.int64\(0\)$"):
        check_integer("n", np.int64(0), 1)
    with pytest.raises(ConfigError, match=r"^n must be an integer <= 10, got 11$"):
        check_integer("n", 11, 0, 10)
    for bad in (np.nan, np.inf, -np.inf, np.float32("nan"), 10**400):
        with pytest.raises(ConfigError, match="must be a finite number"):
            check_real("x", bad)
    assert check_real("x", np.inf, finite=False) == np.inf
    with pytest.raises(ConfigError, match=r"must be a number in \(0, 1\], got 0"):
        check_real("p", 0, 0.0, 1.0, low_open=True)


def test_plain_fields_turns_numpy_scalars_into_python_ones() -> None:
    @dataclass(frozen=True)
    class Settings:
        size: object
        rate: object
        flag: object
        pair: object

    settings = Settings(np.int64(4), np.float32(0.5), np.True_, (np.int64(1), 2.0))
    plain_fields(settings)
    assert (type(settings.size), type(settings.rate), type(settings.flag)) == (int, float, bool)
    assert settings.pair == (1, 2.0) and type(settings.pair[0]) is int
    assert as_python("text") == "text" and as_python(np.str_("x")) == "x"
