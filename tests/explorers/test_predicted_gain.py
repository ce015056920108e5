"""The predicted-information-gain explorer (oi.explorers.predicted_gain): registered, the reference's
trajectory when the prediction says "all free", deterministic, and clear errors for a bad net."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from oi.envs.exploration.env import ExplorationEnv
from oi.errors import ConfigError
from oi.explorers.episode import run_episode
from oi.explorers.registry import EXPLORERS, make_explorer

torch = pytest.importorskip("torch")

from oi.explorers.predicted_gain import PredictedGainExplorer, PredictedGainSettings  # noqa: E402
from oi.explorers.prediction import SHIPPED_NET, load_net  # noqa: E402


class _AllFree(torch.nn.Module):  # type: ignore[misc]
    """A 'net' that predicts every cell surely free (logit -1000: occupancy exactly 0)."""

    def forward(self, x: Any) -> Any:
        return torch.full((x.shape[0], x.shape[2], x.shape[3]), -1000.0)


class _Recorder:
    def __init__(self, policy: Any) -> None:
        self.policy, self.moves = policy, []

    def __call__(self, observation: Any, info: dict[str, Any]) -> int:
        move = self.policy(observation, info)
        self.moves.append(move)
        return int(move)


def _moves(env: ExplorationEnv, policy: Any, seed: int) -> tuple[list[int], Any]:
    recorder = _Recorder(policy)
    result = run_episode(env, recorder, seed=seed)
    return recorder.moves, result


def test_it_is_registered_and_runs_the_shipped_net() -> None:
    assert "frontier-predicted-gain" in EXPLORERS
    assert SHIPPED_NET.is_file()
    env = ExplorationEnv(map_name="house-3", max_steps=10000)
    explorer = make_explorer("frontier-predicted-gain", env)
    assert isinstance(explorer, PredictedGainExplorer)
    result = run_episode(env, explorer, seed=0)
    assert result.success and result.collisions == 0
    assert explorer.decisions > 3


@pytest.mark.parametrize("settings", [PredictedGainSettings(), PredictedGainSettings(wall_at=0.5),
                                      PredictedGainSettings(switch="predicted")])
def test_a_prediction_of_all_free_gives_the_reference_trajectory(settings: PredictedGainSettings) -> None:
    env = ExplorationEnv(map_name="house-3", max_steps=10000)
    reference, ref = _moves(env, make_explorer("frontier-gain-nodes", env), seed=1)
    moves, res = _moves(env, PredictedGainExplorer(env, settings, net=_AllFree()), seed=1)
    assert ref.success and moves == reference and res.path_length == ref.path_length


def test_the_shipped_net_departs_from_the_reference_and_is_deterministic() -> None:
    env = ExplorationEnv(map_name="house-4", max_steps=10000)
    net = load_net()
    first, res = _moves(env, PredictedGainExplorer(env, net=net), seed=0)
    again, _ = _moves(env, PredictedGainExplorer(env, net=load_net(SHIPPED_NET)), seed=0)
    reference, _ = _moves(env, make_explorer("frontier-gain-nodes", env), seed=0)
    assert res.success and first == again and first != reference


def test_pruning_the_gains_changes_no_choice() -> None:
    env = ExplorationEnv(map_name="house-3", max_steps=10000)
    net = load_net()
    pruned, res = _moves(env, PredictedGainExplorer(env, net=net), seed=0)
    full, _ = _moves(env, PredictedGainExplorer(env, net=net, prune=False), seed=0)
    assert res.success and pruned == full


def test_the_predicted_gain_is_below_the_optimistic_one() -> None:
    env = ExplorationEnv(map_name="house-3", max_steps=10000)
    env.reset(seed=0)
    explorer = PredictedGainExplorer(env)
    view = explorer.planner.prepare(env.option_state().view())
    targets = explorer.planner.targets(view, "frontier_nodes")
    free_prob = explorer.free_probability(view.known)
    assert free_prob.shape == view.known.shape and free_prob.min() >= 0.0 and free_prob.max() <= 1.0
    gains = explorer.predicted_gains(view, targets.cells, free_prob)
    assert np.all(gains <= targets.gain_pixels + 1e-9) and gains.sum() < 0.9 * targets.gain_pixels.sum()


def test_a_bad_net_file_gives_a_clear_error(tmp_path: Path) -> None:
    env = ExplorationEnv(map_name="studio")
    missing = tmp_path / "nope.pt"
    with pytest.raises(ConfigError, match=r"nope\.pt.*no such file"):
        PredictedGainExplorer(env, net_path=missing)
    junk = tmp_path / "junk.pt"
    torch.save({"weight": torch.zeros(3)}, junk)
    with pytest.raises(ConfigError, match=r"junk\.pt.*not a state dict"):
        load_net(junk)
    junk.write_bytes(b"not a torch file")
    with pytest.raises(ConfigError, match=r"junk\.pt"):
        load_net(junk)


@pytest.mark.parametrize("bad", [{"wall_at": 0.0}, {"wall_at": 1.5}, {"switch": "never"}, {"cutoff": 1.0}])
def test_bad_settings_are_refused(bad: dict[str, Any]) -> None:
    with pytest.raises(ConfigError):
        PredictedGainSettings(**bad)


def test_the_bench_runs_it_on_request_and_never_calls_it_the_strongest_classic() -> None:
    from oi.experiments.studies.explorers import CLASSIC, _analyse, compare_explorers

    assert "frontier-predicted-gain" not in CLASSIC  # not in the default set
    names = ["frontier-gain-nodes", "frontier-predicted-gain"]
    with pytest.raises(ConfigError, match="nothing to run"):  # the name is accepted
        compare_explorers(houses=0, large_houses=0, policies=tuple(names))
    rows = [{"policy": name, "episode": 0, "path_length": p, "steps": 2 * int(p), "collisions": 0,
             "success": True, "seconds": 0.1} for name, p in zip(names, (100.0, 80.0), strict=True)]
    out = _analyse(rows, names, np.random.default_rng(0))
    assert out["strongest"] == "frontier-gain-nodes"
    assert out["longer_than_strongest"]["frontier-predicted-gain"]["mean"] == pytest.approx(-0.2)
