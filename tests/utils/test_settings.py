"""One reading of a setting's value, text or typed, into its field's type."""

from __future__ import annotations

import numpy as np
import pytest

from oi.errors import ConfigError
from oi.utils.settings import typed_setting


@pytest.mark.parametrize(("value", "kind", "expected"), [
    ("true", bool, True), ("Off", bool, False), (True, bool, True), ("1", bool, True),
    ("none", bool | None, None), (None, bool | None, None), ("yes", bool | None, True),
    ("12", int, 12), (np.int64(3), int, 3), ("auto", int | None, None), ("7", int | None, 7),
    ("2.5e-3", float, 0.0025), (4, float, 4.0), (np.float32(0.5), float, 0.5),
    ("straight", str, "straight"), ("loop_free", "Literal", "loop_free"),
])
def test_text_and_typed_values_read_the_same(value: object, kind: object, expected: object) -> None:
    got = typed_setting("x", value, kind)
    assert got == expected and type(got) is type(expected)


@pytest.mark.parametrize(("value", "kind", "message"), [
    ("maybe", bool, "x must be true or false, got 'maybe'"),
    (1, bool, "x must be true or false, got 1"),
    ("1.5", int, "x must be an integer, got '1.5'"),
    (True, int, "x must be an integer, got True"),
    ("fast", float, "x must be a number, got 'fast'"),
    (True, float, "x must be a number, got True"),
    (10**400, float, "x must be a number"),
    (3, str, "x must be text, got 3"),
])
def test_bad_values_are_named(value: object, kind: object, message: str) -> None:
    with pytest.raises(ConfigError) as error:
        typed_setting("x", value, kind)
    assert message in str(error.value)
