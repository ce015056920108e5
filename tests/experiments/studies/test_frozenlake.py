"""The FrozenLake study: exact ceilings by dynamic programming (checked on a chain solved by
hand), the primitive options, one seeded run, the summary table and the command."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from oi.cli.main import main
from oi.experiments.studies.frozenlake import (
    VARIANTS,
    best_success,
    ceilings,
    discounted_greedy,
    format_table,
    summarise,
    variant_run,
)
from oi.experiments.studies.gym_tasks import frozen_lake

# A start (0), the goal (1) and a hole (2): action 0 reaches the goal one time in two and
# otherwise stays; action 1 reaches it at once six times in ten, else falls into the hole.
P = np.zeros((3, 2, 3))
P[0, 0, [0, 1]] = 0.5
P[0, 1, [1, 2]] = 0.6, 0.4
GOAL = np.array([0.0, 1.0, 0.0])
TERMINAL = np.array([False, True, True])


def test_best_success_and_the_discounted_policy_on_a_chain_solved_by_hand() -> None:
    both = np.ones((3, 2), dtype=bool)
    # one step left: risk it (0.6); two: wait once (0.5 + 0.5 * 0.6); three: 0.5 + 0.5 * 0.8
    assert best_success(P, both, GOAL, TERMINAL, 3)[0] == pytest.approx(0.9)
    only_risky = np.array([[False, True]] * 3)
    assert best_success(P, only_risky, GOAL, TERMINAL, 3)[0] == pytest.approx(0.6)
    # waiting is worth 0.5 / (1 − 0.5 γ) discounted: below the risk's 0.6 once γ < 1/3
    assert discounted_greedy(P, both, GOAL, TERMINAL, 0.99)[0].tolist() == [True, False]
    assert discounted_greedy(P, both, GOAL, TERMINAL, 0.1)[0].tolist() == [False, True]


def test_the_user_options_cap_what_interruption_can_reach() -> None:
    user, more = ceilings(frozen_lake()), ceilings(frozen_lake(primitives=True))
    assert user["every_action"] >= user["every_action_gamma_optimal"] > 0.8
    assert user["every_action"] > 4 * user["options_interrupted_at_every_step"]
    interrupted, to_end = user["options_interrupted_at_every_step"], user["options_to_their_end"]
    assert interrupted > to_end > user["route_to_goal_alone"]
    # one-step options for every action give back every policy, with or without interruption
    assert more["options_interrupted_at_every_step"] == pytest.approx(more["every_action"])
    assert more["options_to_their_end"] == pytest.approx(more["every_action"])


def test_primitive_options_are_one_step_and_everywhere() -> None:
    task = frozen_lake(primitives=True)
    tables = task.tables()
    assert tables.names[-4:] == ("step_left", "step_down", "step_right", "step_up")
    alive = np.setdiff1d(np.arange(task.n_states), task.terminal_states)
    assert tables.available[-4:, alive].all() and tables.max_steps[-4:].tolist() == [1, 1, 1, 1]
    assert tables.action[-4:, 0].tolist() == [0, 1, 2, 3]
    alone = frozen_lake(primitives=True, user_options=False).tables()
    assert alone.names == tables.names[-4:]


def test_a_run_is_evaluated_at_each_checkpoint_and_is_seeded() -> None:
    a = variant_run(VARIANTS[2], 3, checkpoints=(10, 4), eval_episodes=5)
    assert a == variant_run(VARIANTS[2], 3, checkpoints=(4, 10), eval_episodes=5)
    assert list(a["after"]) == ["4", "10"]
    for figures in a["after"].values():
        assert set(figures) == {"greedy", "sampled", "train_last500"}
        assert all(0.0 <= v <= 1.0 for v in figures.values())


def test_summary_and_table() -> None:
    rows = [{"variant": "x", "seed": s, "after": {"5": {"greedy": g, "sampled": 0.5}}}
            for s, g in enumerate((0.1, 0.3))]
    summary = summarise(rows)
    assert summary["x"]["5"]["greedy"]["mean"] == pytest.approx(0.2)
    assert summary["x"]["5"]["greedy"]["ci95_low"] == pytest.approx(0.1)
    doc = {"ceilings": {"user options": ceilings(frozen_lake()),
                        "user + primitive options": ceilings(frozen_lake(primitives=True))},
           "checkpoints": [5], "seeds": [0, 1], "summary": summary}
    text = format_table(doc)
    assert "| x | 0.200 [0.100, 0.300] | 0.500 [0.500, 0.500] |" in text
    assert "| options, interrupted at every step (OI's ceiling) | 0.201 | 0.913 |" in text


def test_the_command_writes_its_files_and_refuses_bad_counts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for bad in ("", "ten", "0", "5,2000000"):
        assert main(["reproduce", "frozenlake", "--episodes", bad, "--out", str(tmp_path / "x")]) == 2
        err = capsys.readouterr().err
        assert "--episodes" in err and err.count("\n") == 1
    assert main(["reproduce", "frozenlake", "--seeds", "1000", "--out", str(tmp_path / "x")]) == 2
    assert "more than the 10,000,000 this command runs" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
    argv = ["reproduce", "frozenlake", "--seeds", "1", "--episodes", "3", "--eval-episodes", "2",
            "--jobs", "1", "--no-progress", "--out", str(tmp_path)]
    assert main(argv) == 0
    doc = json.loads((tmp_path / "frozenlake.json").read_text())
    assert len(doc["runs"]) == len(VARIANTS) and doc["checkpoints"] == [3]
    assert (tmp_path / "frozenlake.md").read_text() in capsys.readouterr().out
