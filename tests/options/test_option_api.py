"""The public option API: tabulation and its errors."""

import pytest

from oi.errors import ConfigError
from oi.options import Option, OptionSet


def _right(n):
    return Option("right", lambda s: s < n - 1, lambda s: 1, lambda s: s == n - 1)


def test_tabulate_marks_availability_action_and_end():
    tables = OptionSet([_right(5)]).tabulate(5, 2, terminal_states=[4])
    assert tables.available[0].tolist() == [True, True, True, True, False]
    assert tables.finished[0].tolist() == [False, False, False, False, True]
    assert tables.action[0].tolist() == [1, 1, 1, 1, -1]
    assert tables.n_options == 1 and tables.n_states == 5


def test_bad_action_is_named():
    bad = Option("bad", lambda s: True, lambda s: 7, lambda s: False)
    with pytest.raises(ConfigError, match=r"'bad' returned action 7 in state 0"):
        OptionSet([bad]).tabulate(3, 2)


def test_state_without_options_is_named():
    with pytest.raises(ConfigError, match=r"no option is available in state\(s\) \[4\]"):
        OptionSet([_right(5)]).tabulate(5, 2)


def test_names_must_be_unique_and_set_non_empty():
    with pytest.raises(ConfigError, match="duplicates"):
        OptionSet([_right(3), _right(3)])
    with pytest.raises(ConfigError, match="at least one"):
        OptionSet([])
