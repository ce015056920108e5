"""Small learning runs that must beat thresholds (the faster versions of the paper's findings)."""

import numpy as np

from oi.agents.config import preset
from oi.experiments.problems import make_problem
from oi.experiments.runs import run_methods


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


def test_named_alternatives_learn_too():
    problem = make_problem("oi/FourRooms-v0", 1000)
    configs = {"oi": preset("oi", meta_update="nstep"),
               "noint": preset("oi", termination_rule="option_critic", deliberation_cost=0.01)}
    results = run_methods(problem, configs, runs=12, episodes=300, seed=1, jobs=1,
                          progress=False)
    for result in results.values():
        assert result.lengths[:, -50:].mean() < 18.0
        assert result.stats[:, :, 2].sum() > 0  # they do interrupt
