"""Small learning runs that must beat thresholds (the faster versions of the paper's findings)."""

import numpy as np
import pytest

from oi.agents.config import preset
from oi.envs.fourrooms.layout import four_rooms_layout
from oi.experiments.paper.problems import make_problem
from oi.experiments.runs import run_methods
from oi.experiments.studies.blocked_analysis import wait_or_detour


def test_option_interruption_learns_four_rooms():
    problem = make_problem("oi/FourRooms-v0", 1000)
    results = run_methods(problem, {m: preset(m) for m in ("oi", "ac")}, runs=16, episodes=300,
                          seed=0, jobs=1, progress=False)
    oi, ac = results["oi"].lengths, results["ac"].lengths
    # Learned: the last 50 episodes average within ~30% of the optimum (12.06 under the paper's
    # slip model), far from the untrained first episodes.
    assert oi[:, -50:].mean() < 16.0
    assert oi[:, :5].mean() > 40.0
    # Options give far shorter early episodes than primitive actions.
    assert oi[:, :20].mean() < 0.5 * ac[:, :20].mean()


def test_interruption_shortens_options_and_episodes_when_hallways_are_blocked():
    problem = make_problem("oi/FourRoomsBlocked-v0", 1000)
    results = run_methods(problem, {m: preset(m) for m in ("oi", "noint")}, runs=24,
                          episodes=600, seed=0, jobs=1, progress=False)
    oi, noint = results["oi"], results["noint"]
    late = slice(400, 600)
    assert oi.option_duration[:, late].mean() < 0.8 * noint.option_duration[:, late].mean()
    assert oi.lengths[:, late].mean() < noint.lengths[:, late].mean()
    assert np.all(noint.stats[:, :, 2] == 0)
    # With (3, 6) blocked, the north-west room is better off waiting for it than going round by
    # (6, 2) (exact, under the paper's slip); the learned greedy choice agrees in most cells.
    layout = four_rooms_layout()
    north_west = wait_or_detour(problem.world, layout)[0]
    assert north_west.blocked == (3, 6) and north_west.other == (6, 2)
    heading, agreeing = north_west.learned_agreement(oi.arrays["theta"].mean(axis=0),
                                                     problem.tables, layout)
    assert heading >= 20 and agreeing >= 18, (heading, agreeing)


@pytest.mark.parametrize(("name", "config"), [
    ("algorithm 1 (nstep)", preset("oi", meta_update="nstep")),
    ("option-critic termination", preset("oi", termination_rule="option_critic",
                                         deliberation_cost=0.01)),
])
def test_named_alternatives_learn_too(name, config):
    problem = make_problem("oi/FourRooms-v0", 1000)
    # Both are Option-Interruption variants: filed under "oi", one run of the method each.
    result = run_methods(problem, {"oi": config}, runs=12, episodes=300, seed=1, jobs=1,
                         progress=False)["oi"]
    assert result.lengths[:, -50:].mean() < 18.0, name
    assert result.stats[:, :, 2].sum() > 0, name  # they do interrupt
