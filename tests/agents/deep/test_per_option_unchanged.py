"""The per_option agent is unchanged by the scored heads and the option features: the same seed
gives the same choices, losses and weights as recorded on main before they existed
(``per_option_reference.txt``, printed by ``per_option_reference.py`` there)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
from per_option_reference import trajectory

RECORDED = {
    line.split(" ", 1)[0]: ast.literal_eval(line.split(" ", 1)[1])
    for line in (Path(__file__).parent / "per_option_reference.txt").read_text().splitlines() if line
}


@pytest.mark.parametrize("options", ["moves", "planners-ranked"])
def test_the_per_option_agent_makes_the_choices_and_losses_recorded_before(options: str) -> None:
    now, before = trajectory(options), RECORDED[options]
    assert now["choices"] == before["choices"]
    for update, (a, b) in enumerate(zip(now["losses"], before["losses"], strict=True)):
        assert a == pytest.approx(b, rel=1e-6, abs=1e-7), f"losses of update {update}"
    assert now["weights"] == pytest.approx(before["weights"], rel=1e-9)
