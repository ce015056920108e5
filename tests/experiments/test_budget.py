"""Limits on what a Four-Rooms command may ask for: refused up front, naming the value and the
limit; worker processes capped."""

import pytest

from oi.agents.config import preset
from oi.errors import ConfigError
from oi.experiments import budget
from oi.experiments.paper.problems import make_problem
from oi.experiments.runs import check_configs, run_methods
from oi.utils.cores import default_jobs


def test_the_paper_sized_runs_fit():
    budget.check_runs(4, 100, 1000, kept_methods=2, n_states=416, n_options=4)
    assert budget.result_bytes(4, 100, 1000) < 0.02 * budget.MAX_RESULT_BYTES


@pytest.mark.parametrize(("runs", "episodes", "needle"), [
    (99999999999999999999, 1000, "--runs 99999999999999999999"),
    (1, 10_000_000_000_000, "--episodes 10000000000000"),
    (200_000, 1000, "needs about 48.4 GiB for its results; the limit is 2.0 GiB"),
])
def test_requests_beyond_the_limits_are_refused_naming_value_and_limit(runs, episodes, needle):
    with pytest.raises(ConfigError, match="the limit is") as err:
        budget.check_runs(4, runs, episodes)
    assert needle in str(err.value)
    assert "oi.experiments.budget" in str(err.value)


def test_memory_estimate_counts_what_the_results_hold():
    # 2 methods x 3 runs x 10 episodes: 64 bytes per episode, 1 KiB per run, and the kept tables
    # (104 states x (3 arrays x 4 options + V) x 8 bytes) of one method.
    assert budget.result_bytes(2, 3, 10, kept_methods=1, n_states=104, n_options=4) == (
        2 * 3 * (10 * 64 + 1024) + 3 * 104 * (3 * 8 * 4 + 8))


def test_episode_cap_and_gymnasium_episodes():
    budget.check_episode_cap(100_000)
    with pytest.raises(ConfigError, match="--max-steps 100,001 is beyond the limit of 100,000"):
        budget.check_episode_cap(100_001)
    with pytest.raises(ConfigError, match="--episodes 10,000,001 is beyond the limit"):
        budget.check_gym_episodes(10_000_001)


def test_jobs_are_capped_by_tasks_and_cores():
    cores = default_jobs()
    assert budget.effective_jobs(100_000, 2) == 2
    assert budget.effective_jobs(100_000, 10**6) == budget.JOBS_PER_CORE * cores
    assert budget.effective_jobs(None, 10**6) == cores
    assert budget.effective_jobs(3, 1) == 1


def test_run_methods_refuses_before_any_work():
    problem = make_problem("oi/FourRooms-v0", 1000)
    with pytest.raises(ConfigError, match="limit"):
        run_methods(problem, {"oi": preset("oi")}, 10**9, 1000, 0, progress=False)
    with pytest.raises(ConfigError, match="--max-steps"):
        run_methods(make_problem("oi/FourRooms-v0", 10**6), {"oi": preset("oi")}, 1, 1, 0,
                    progress=False)


def test_a_config_filed_under_another_methods_name_is_refused():
    with pytest.raises(ConfigError, match="'noint' is filed with interruption=True"):
        check_configs({"noint": preset("oi")})
    with pytest.raises(ConfigError, match="'oi' is filed with interruption=False"):
        check_configs({"oi": preset("noint")})
    with pytest.raises(ConfigError, match="'ac' needs a ActorCriticConfig"):
        check_configs({"ac": preset("oc")})
    with pytest.raises(ConfigError, match="unknown method 'oi2'"):
        check_configs({"oi2": preset("oi")})
    check_configs({m: preset(m) for m in ("ac", "oc", "oi", "noint")})
