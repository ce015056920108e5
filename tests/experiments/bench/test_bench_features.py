"""``oi bench features`` runs and reports what it measured (figures are printed, not asserted)."""

from __future__ import annotations

import json

import pytest

from oi.cli.main import main


def test_bench_features_reports_features_and_heads(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "features", "--steps", "20", "--repeats", "1", "--options", "targets-2",
                 "--maps", "studio", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    row = result["maps"]["studio"]
    assert row["features_us"] > 0 and row["step_with_features_us"] > row["features_us"]
    heads = result["heads"]
    assert heads["options"] == 6 and heads["features"] == 23
    assert set(heads["ratios"]) == {"forward_B1_us", "heads_only_B1_us", "forward_B16_us",
                                    "heads_only_B16_us", "update_B80_us"}
    assert heads["scored"]["parameters"] > heads["per_option"]["parameters"] - 512 * 12
    assert main(["bench", "features", "--options", "teleport"]) == 2
