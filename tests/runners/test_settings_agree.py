"""Every setting of a deep run means the same in every mode and backend: the sync A2C runner and
the A3C processes here (the Ray backend's two paths: tests/runners/test_ray.py) train with the
agent's settings as given, step with the optimiser :func:`effective_optimizer` makes for the mode,
and log and count the same way."""

from __future__ import annotations

from pathlib import Path

import pytest

from deep_helpers import UNUSUAL_AGENT, check_run, unusual_run
from oi.agents.deep.config import agent_config, agent_config_from_dict
from oi.runners.ray_train import RolloutWorker
from oi.runners.train import train


def test_the_local_modes_train_with_every_setting_as_it_means(tmp_path: Path) -> None:
    agent = agent_config("oi", **UNUSUAL_AGENT)
    seen = {}
    for mode in ("sync", "async"):
        run = unusual_run(mode)
        folder, _ = train(agent, run, tmp_path / mode, show_progress=False, tensorboard=False)
        seen[mode] = check_run(folder.path, agent, run)
    # The same scalars, and A3C steps with lr / workers where A2C steps with lr.
    assert seen["sync"]["scalar_names"] == seen["async"]["scalar_names"]
    assert seen["async"]["optimizer"][0]["lr"] == pytest.approx(UNUSUAL_AGENT["learning_rate"] / 2)
    assert seen["sync"]["optimizer"][0]["lr"] == UNUSUAL_AGENT["learning_rate"]


@pytest.mark.parametrize("name", ["oi", "ac"])
def test_ray_workers_rebuild_the_agent_with_every_setting(name: str) -> None:
    settings = UNUSUAL_AGENT if name == "oi" else {
        k: v for k, v in UNUSUAL_AGENT.items() if k in agent_config("ac").to_dict()}
    agent = agent_config(name, **settings)
    run = unusual_run("async")
    worker = RolloutWorker(agent.to_dict(), run.to_dict(), [0])  # what each Ray actor holds
    assert worker.agent == agent and worker.run == run
    assert agent_config_from_dict(agent.to_dict()) == agent
