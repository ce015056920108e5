"""The deployment a trained run chooses on its validation starts (deployment.json), and when a
recorded choice no longer holds."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from deep_helpers import small_run
from oi.agents.deep.config import agent_config
from oi.errors import ConfigError
from oi.experiments.run_deployment import (
    VALIDATION_SEED,
    choose,
    choose_deployment,
    describe,
    read_deployment,
    run_deployment,
)
from oi.runners.checkpoint import load_checkpoint, save_checkpoint
from oi.runners.train import train


def _summary(successes: int, mean_steps: float) -> dict[str, float]:
    return {"successes": successes, "mean_steps": mean_steps}


def test_more_successes_win_then_fewer_steps_then_greedy() -> None:
    assert choose(_summary(0, 1000), _summary(10, 300)) == "sampled"
    assert choose(_summary(8, 900), _summary(7, 100)) == "greedy"
    assert choose(_summary(10, 300), _summary(10, 100)) == "sampled"
    assert choose(_summary(10, 100), _summary(10, 100)) == "greedy"


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("deploy")
    folder, _ = train(agent_config("oi"), small_run(total_frames=200, max_episode_steps=40), out,
                      show_progress=False)
    return folder.path


def test_the_choice_is_measured_recorded_and_described(trained: Path) -> None:
    doc = choose_deployment(trained, starts=2)
    on_disk = json.loads((trained / "deployment.json").read_text())
    assert on_disk == doc and doc["policy"] in ("greedy", "sampled")
    v = doc["validation"]
    assert v["seeds"] == [VALIDATION_SEED, VALIDATION_SEED + 1] and v["map"] == "small"
    for name in ("greedy", "sampled"):
        assert v[name]["starts"] == 2 and 0 <= v[name]["successes"] <= 2
        assert all(1 <= n <= 40 for n in v[name]["steps"])
    assert doc["policy"] == choose(v["greedy"], v["sampled"])
    assert doc["greedy_termination"] == "loop_free"
    assert doc["checkpoint"]["frames"] == load_checkpoint(trained)["counters"]["frames"]
    line = describe(doc)
    label = "greedy (loop_free)" if doc["policy"] == "greedy" else "sampled"
    assert line.startswith(f"deploying the {label} policy")
    assert "of 2 validation starts on the training map, greedy (loop_free) reached 95% coverage in" in line
    assert choose_deployment(trained, starts=2) == doc  # seeded: the same choice again
    assert read_deployment(trained) == doc and run_deployment(trained, starts=2) == (doc, False)


def test_a_choice_for_other_weights_is_measured_again(trained: Path, tmp_path: Path) -> None:
    choose_deployment(trained, starts=1)
    state = load_checkpoint(trained)
    copy = tmp_path / "run"
    copy.mkdir()
    for name in ("config.json", "deployment.json"):
        (copy / name).write_text((trained / name).read_text())
    save_checkpoint(copy / "checkpoint.pt", agent="oi", config={}, model=state["model"],
                    optimizer=state["optimizer"],
                    counters={**state["counters"], "frames": state["counters"]["frames"] + 5})
    assert read_deployment(copy) is None  # the run went on since: the choice is stale
    doc, measured = run_deployment(copy, starts=1)
    assert measured and doc["checkpoint"]["frames"] == state["counters"]["frames"] + 5
    (copy / "deployment.json").write_text("{not json")
    assert read_deployment(copy) is None


def test_bad_validation_starts_are_refused(trained: Path) -> None:
    for bad in (0, -1, 10**6, True, 2.0):
        with pytest.raises(ConfigError, match="validation starts"):
            choose_deployment(trained, starts=bad)  # type: ignore[arg-type]
