"""``oi bench train``'s yardstick: the learner's ceiling measured in the same run, and the ratios."""

from __future__ import annotations

import pytest

from oi.agents.deep.config import RunConfig, agent_config
from oi.experiments.bench.train import bench_train, learner_ceiling


def test_bench_train_reports_each_mode_against_the_learner_ceiling_of_the_same_run() -> None:
    result = bench_train(workers=2, sync_frames=40, map_name="small", modes=("sync",), threads=1)
    assert result["ceiling_threads"] == result["sync_threads"] == 1
    assert result["ceiling_fps"] > 0
    assert result["sync_vs_ceiling"] == pytest.approx(result["sync_fps"] / result["ceiling_fps"], rel=1e-2)
    assert "async_vs_ceiling" not in result  # only the modes that ran
    assert result["sync_cores"] > 0 and result["ceiling_cores"] > 0
    assert result["sync_vs_ceiling_per_core"] == pytest.approx(
        result["sync_vs_ceiling"] * result["ceiling_cores"] / result["sync_cores"], rel=2e-2)


def test_a3cs_ratio_is_of_its_running_rate_and_each_ratio_has_a_per_core_twin() -> None:
    from oi.experiments.bench.train import ceiling_ratios

    results = {"ceiling_fps": 1000.0, "ceiling_cores": 1.0, "sync_fps": 800.0, "sync_cores": 1.0,
               "async_fps": 300.0, "async_running_fps": 400.0, "async_cores": 2.0}
    assert ceiling_ratios(results) == {"sync_vs_ceiling": 0.8, "sync_vs_ceiling_per_core": 0.8,
                                       "async_vs_ceiling": 0.4, "async_vs_ceiling_per_core": 0.2}
    stopped_early = {**results, "async_running_fps": float("nan"), "async_cores": 0.0}
    assert ceiling_ratios(stopped_early)["async_vs_ceiling"] == 0.3  # falls back on the whole run's
    assert "async_vs_ceiling_per_core" not in ceiling_ratios(stopped_early)


def test_the_ceiling_leaves_the_thread_count_as_it_was_and_counts_one_update_batch() -> None:
    import torch

    before = torch.get_num_threads()
    run = RunConfig(map_name="small", workers=2)
    fps = learner_ceiling(agent_config("oi"), run, threads=1, repeats=3)
    assert torch.get_num_threads() == before
    assert fps > 0
    scored = learner_ceiling(agent_config("oi", heads="scored"), RunConfig(map_name="small", workers=2,
                                                                            options="targets-4"),
                             threads=1, repeats=3)
    assert scored > 0  # the scored heads read the options' features: built and fed
