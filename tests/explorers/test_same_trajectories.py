"""The speed work changes no trajectory: the classic explorers, the lookahead and the planner
options do exactly what they did on main before it (``trajectories_main.json``, recorded by
``trajectory_reference.py`` at commit 03321a7): the same actions, chosen targets, simulated
costs, option choices, availability masks, features and observations."""

from __future__ import annotations

import json
from typing import Any

import pytest
from trajectory_reference import CASES, REFERENCE, case_key, run_case

_REFERENCE: dict[str, Any] = json.loads(REFERENCE.read_text())
#: The long cases (a lookahead on a house, the large houses), outside the default suite.
_SLOW = {"lookahead/apartment/frontier-gain/1", "lookahead/house-1000000/frontier-gain/0",
         "classic/large-2000001/frontier-gain-nodes/0"}


def _first_difference(a: str, b: str) -> int:
    return next((i for i, (x, y) in enumerate(zip(a, b, strict=False)) if x != y), min(len(a), len(b)))


def _compare(key: str, got: dict[str, Any], want: dict[str, Any]) -> None:
    for name in ("actions", "steps"):
        if name in want:
            i = _first_difference(got[name], want[name])
            assert got[name] == want[name], f"{key}: {name} differ from position {i}"
    if "per_step" in want:
        diff = [i for i, (x, y) in enumerate(zip(got["per_step"], want["per_step"], strict=True)) if x != y]
        assert not diff, f"{key}: masks or features differ from step {diff[:1]}"
    if "simulated_steps" in want:
        # the simulated costs: the same where the simulation finished, none where it was cut off
        assert got["costs"] == want["costs"], key
        assert got["choices"] == want["choices"], key
        assert got["simulated_steps"] <= want["simulated_steps"], key
    for name in ("targets", "coverage", "decisions", "observations", "digest", "episodes"):
        if name in want:
            assert got[name] == want[name], f"{key}: {name}"


@pytest.mark.parametrize(
    "case",
    [pytest.param(c, id=case_key(c), marks=[pytest.mark.slow] if case_key(c) in _SLOW else [])
     for c in CASES],
)
def test_the_same_trajectory_as_before_the_speed_work(case: Any, tmp_path: Any) -> None:
    key = case_key(case)
    _compare(key, run_case(case, str(tmp_path)), _REFERENCE[key])
