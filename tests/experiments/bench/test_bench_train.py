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
