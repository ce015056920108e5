"""``oi bench fourrooms``: the plain Option-Critic yardstick does the compiled loop's work (the
same tables, bit for bit), and the report carries each ratio to the yardstick of its run."""

from __future__ import annotations

import numpy as np
import pytest

from oi.agents.config import preset
from oi.agents.tabular.world import generators
from oi.errors import ConfigError
from oi.experiments.bench.fourrooms import bench_fourrooms, format_bench
from oi.experiments.bench.fourrooms_plain import run_plain_option_critic
from oi.experiments.paper.problems import make_problem
from oi.runners.compiled import train_fast


@pytest.mark.parametrize("seed", [0, 3])
def test_the_plain_kernel_learns_what_the_compiled_oc_loop_learns(seed: int) -> None:
    problem = make_problem("oi/FourRooms-v0", 300, slip="paper")
    config = preset("oc")
    stats, tables = train_fast(config, problem.world, problem.n_states, None, 40, 300, seed)
    lengths, plain = run_plain_option_critic(config, problem.world, problem.n_states, 40, 300,
                                             generators(seed))
    assert np.array_equal(lengths, stats[:, 0])
    assert lengths.sum() > 40 * 20  # episodes long enough to exercise terminations and switches
    for name, table in tables.items():
        assert np.array_equal(plain[name], table), name


def test_the_plain_kernel_refuses_settings_it_is_not_written_for() -> None:
    problem = make_problem("oi/FourRooms-v0", 100, slip="paper")
    with pytest.raises(ConfigError, match="intra_update_at"):
        run_plain_option_critic(preset("oc", intra_update_at="next"), problem.world,
                                problem.n_states, 1, 10, generators(0))
    blocked = make_problem("oi/FourRoomsBlocked-v0", 100, slip="paper")
    with pytest.raises(ConfigError, match="unblocked"):
        run_plain_option_critic(preset("oc"), blocked.world, blocked.n_states, 1, 10, generators(0))


def test_bench_reports_each_method_against_the_yardsticks_of_the_same_run() -> None:
    report = bench_fourrooms(episodes=20, repeats=2, profile=True)
    y = report["yardsticks"]
    assert y["plain_oc_cpu_steps_per_s"] > 0 and y["gym_env_alone_cpu_steps_per_s"] > 0
    for method in ("ac", "oc", "oi", "noint"):
        row = report["methods"][method]
        assert row["fast_vs_plain"] == pytest.approx(
            row["fast_cpu_steps_per_s"] / y["plain_oc_cpu_steps_per_s"], abs=0.01)
        assert row["gym_vs_env_alone"] == pytest.approx(
            row["gym_cpu_steps_per_s"] / y["gym_env_alone_cpu_steps_per_s"], abs=0.01)
        assert len(row["fast_repeats"]) == 2
    assert {"draw_ns", "world_step_ns", "dispatch_plain_tuples_us"} <= set(report["profile"])
    text = format_bench(report)
    assert "plain numba OC kernel" in text and "x" in text.splitlines()[2]
