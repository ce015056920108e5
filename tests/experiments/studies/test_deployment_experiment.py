"""Deployment experiment: every policy is measured per seed, and greedy with sampled terminations
(the default) neither loops nor falls behind the agent's sampled behaviour."""

from __future__ import annotations

from oi.experiments.studies.deployment import (
    GREEDY_MODES,
    default_config,
    deployment_runs,
    format_summary,
    summarise,
)


def test_deployment_rows_and_the_default_rule_on_a_cost_per_step_task() -> None:
    rows = deployment_runs("taxi", default_config("default"), seeds=[0, 1], eval_episodes=30)
    assert [r["seed"] for r in rows] == [0, 1]
    for row in rows:
        for key in ["sampled", *[f"greedy_{m}" for m in GREEDY_MODES]]:
            assert set(row[key]) == {"return", "capped", "steps"}
        default = row["greedy_sampled"]
        assert default["capped"] == 0.0
        assert default["return"] >= row["sampled"]["return"] - 1.0
        assert row["greedy_never"]["return"] < default["return"]  # options alone loop on taxi
    table = summarise(rows)["taxi"]
    assert table["greedy_sampled"]["worse_than_sampled"] == 0
    text = format_summary(summarise(rows))
    assert "| greedy, sampled |" in text and "### taxi" in text
