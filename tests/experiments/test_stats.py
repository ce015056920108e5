"""Statistics over runs: the bands and the Welch interval of Fig. 6."""

from __future__ import annotations

import numpy as np
import pytest

from oi.experiments.stats import gap_interval, mean_band, t_quantile


def test_t_quantiles() -> None:
    assert t_quantile(2) == 4.303 and t_quantile(2.9) == 4.303  # Welch's df rounds down
    assert t_quantile(100) == pytest.approx(1.984, abs=1e-3)
    assert t_quantile(10_000) == pytest.approx(1.960, abs=1e-3)
    with pytest.raises(ValueError, match=r"0\.5"):
        t_quantile(0.5)


def test_a_student_band_over_few_runs() -> None:
    mean, low, high = mean_band(np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]), student=True)
    half = 4.303 * 2.0 / np.sqrt(3)  # sd 2 over 3 runs
    assert mean.tolist() == [3.0, 4.0]
    assert low == pytest.approx([3.0 - half, 4.0 - half]) and high == pytest.approx([3.0 + half, 4.0 + half])
    one = mean_band(np.array([[7.0, 8.0]]), student=True)
    assert [x.tolist() for x in one] == [[7.0, 8.0]] * 3


def test_gap_interval_is_welchs() -> None:
    oi = np.array([[10.0], [12.0], [14.0]])  # mean 12, var 4
    ac = np.array([[20.0], [30.0], [40.0], [50.0]])  # mean 35, var 166.67
    low, high = gap_interval(oi, ac)
    v_oi, v_ac = 4.0 / 3, (500.0 / 3) / 4
    df = (v_oi + v_ac) ** 2 / (v_oi**2 / 2 + v_ac**2 / 3)  # 3.06: the quantile of 3
    half = 3.182 * np.sqrt(v_oi + v_ac)
    assert int(df) == 3
    assert low[0] == pytest.approx(23.0 - half) and high[0] == pytest.approx(23.0 + half)


def test_the_normal_band_is_unchanged() -> None:
    _, low, high = mean_band(np.array([[1.0], [3.0], [5.0]]))
    assert low[0] == pytest.approx(3.0 - 1.96 * 2.0 / np.sqrt(3))
    assert high[0] == pytest.approx(3.0 + 1.96 * 2.0 / np.sqrt(3))
