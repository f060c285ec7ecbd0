"""tactile_grasp._bootstrap: intervals that bracket known values, narrow with n, respect
groups of correlated values, and are reproducible."""

import numpy as np
import pytest

from tactile_grasp._bootstrap import mean_interval, summary


def test_summary_brackets_the_normal_median_and_p95():
    v = np.abs(np.random.default_rng(1).normal(0.0, 1.0, 3000))
    s = summary(v)
    assert s["n"] == 3000
    lo, hi = s["median_ci95"]
    assert lo < 0.6745 < hi and lo <= s["median"] <= hi
    lo, hi = s["p95_ci95"]
    assert lo < 1.9600 < hi
    assert summary(v) == s  # fixed resampling seed: reproducible


def test_groups_of_identical_values_widen_the_interval_to_the_number_of_groups():
    # 20 frames, each contributing 10 copies of one error: there are 20 independent
    # values, not 200; resampling the copies singly would give a far narrower interval
    rng = np.random.default_rng(2)
    per_frame = rng.normal(1.0, 0.5, 20)
    values = np.repeat(per_frame, 10)
    groups = np.repeat(np.arange(20), 10)
    naive = summary(values)["median_ci95"]
    grouped = summary(values, groups=groups)["median_ci95"]
    alone = summary(per_frame)["median_ci95"]
    w = lambda ci: ci[1] - ci[0]  # noqa: E731
    assert w(grouped) > 1.8 * w(naive)
    assert w(grouped) == pytest.approx(w(alone), rel=0.35)


def test_non_finite_values_are_left_out_with_their_groups_and_bad_groups_rejected():
    s = summary([1.0, np.nan, 3.0, np.inf], groups=[0, 0, 1, 1])
    assert s["n"] == 2 and s["median"] == 2.0
    e = summary([np.nan])
    assert e["n"] == 0 and np.isnan(e["median_ci95"]).all()
    with pytest.raises(ValueError, match="groups: 1 labels for 2 values"):
        summary([1.0, 2.0], groups=[0])


def test_mean_interval():
    v = np.random.default_rng(3).normal(0.56, 0.25, 400)
    lo, hi = mean_interval(v)
    assert lo < 0.56 < hi and hi - lo < 0.06
    assert np.isnan(mean_interval([])).all()
