"""A step size too large for the task makes the learned values non-finite: training stops there
with one line naming the setting, on the compiled loops and on the Gymnasium path alike (before:
"action must be in [0, 4), got -1", or every run stuck at the step cap with exit code 0)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from oi.agents.config import preset
from oi.agents.tabular import ActorCriticAgent, OptionInterruptionAgent
from oi.agents.tabular.divergence import check_finite, divergence_error
from oi.cli.main import main
from oi.errors import ConfigError, DivergenceError
from oi.experiments.paper.problems import make_problem
from oi.runners.compiled import train_fast
from oi.runners.sequential import train


@pytest.mark.parametrize(("method", "setting"), [("oi", "lr_critic"), ("noint", "lr_critic"),
                                                  ("ac", "lr_critic"), ("oc", "lr_critic")])
def test_the_compiled_loop_stops_at_the_first_non_finite_episode(method: str, setting: str) -> None:
    problem = make_problem("oi/FourRooms-v0", 1000)
    config = preset(method, "fourrooms", **{setting: 1e9})
    with pytest.raises(DivergenceError, match=rf"training diverged: .* in episode \d+ of a run of "
                                              rf"200 \({method}\); lower {setting} \(now 1e\+09\)"):
        train_fast(config, problem.world, problem.n_states, problem.tables, 200, 1000, seed=0)


def test_valid_step_sizes_train_as_before() -> None:
    problem = make_problem("oi/FourRooms-v0", 1000)
    stats, arrays = train_fast(preset("oi", "fourrooms"), problem.world, problem.n_states,
                               problem.tables, 50, 1000, seed=0)
    assert stats[:, 0].min() > 0 and all(np.isfinite(a).all() for a in arrays.values())


def test_the_gymnasium_path_stops_with_the_setting_not_an_action_of_minus_one() -> None:
    problem = make_problem("oi/FourRooms-v0", 1000)
    agent = OptionInterruptionAgent(problem.tables, 4, preset("oi", "fourrooms", lr_critic=1e6), seed=0)
    with pytest.raises(DivergenceError, match=r"the critic V.*lower lr_critic \(now 1e\+06\)"):
        train(problem.make_env(), agent, 200, seed=0)
    flat = ActorCriticAgent(problem.n_states, 4, preset("ac", "fourrooms", lr_critic=1e9), seed=0)
    with pytest.raises(DivergenceError, match=r"lower lr_critic \(now 1e\+09\)"):
        train(problem.make_env(), flat, 200, seed=0)


def test_the_message_names_the_first_table_and_its_step_size() -> None:
    config = preset("oi", "fourrooms")
    arrays = {"theta": np.array([np.nan]), "V": np.zeros(1), "vartheta": np.zeros(1), "Q": np.zeros(1)}
    err = divergence_error("oi", config, arrays, "in episode 3")
    assert isinstance(err, ConfigError)
    assert str(err) == ("training diverged: the meta-policy preferences theta became non-finite (NaN "
                        f"or infinite) in episode 3; lower lr_meta (now {config.lr_meta:g})")
    check_finite("oi", config, {"V": np.zeros(2)}, "anywhere")  # finite: nothing raised


@pytest.mark.parametrize("argv", [
    ["reproduce", "fourrooms", "--methods", "oi", "--set", "oi.lr_critic=1e6", "--runs", "2",
     "--episodes", "30", "--jobs", "1", "--quiet"],
    ["train", "fourrooms", "--set", "oi.lr_critic=1e6", "--episodes", "100"],
])
def test_from_the_command_line_one_line_and_exit_2(argv: list[str], tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main([*argv, *(["--out", "out"] if argv[0] == "reproduce" else ["--save", "a.npz"])]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("oi: error: training diverged:") and "lower lr_critic (now 1e+06)" in err[-1]
    assert not (tmp_path / "a.npz").exists() and not (tmp_path / "out" / "table1.json").exists()


def test_a_valid_gymnasium_run_is_not_stopped() -> None:
    env = gym.make("FrozenLake-v1")
    agent = ActorCriticAgent(env.observation_space.n, env.action_space.n, seed=0)
    train(env, agent, 5, seed=0)  # a valid run is not stopped
