"""Calibration of the pose estimator's error bars: z = (estimate - truth)/σ."""

import math

import numpy as np
import pytest

from tactile_grasp.estimation.evaluate import calibration, evaluate_pose
from tactile_grasp.estimation.filter import ObjectFilter
from tactile_grasp.estimation.pose import PoseObservation, cog_off_axis
from tactile_grasp.exceptions import InputError
from tactile_grasp.objects import get_object


def test_calibration_summary_of_known_z():
    # z = 2, -1, 0.5, -3.5: mean -0.5, sample std sqrt(16.5/3), 2 of 4 beyond 2, 1 beyond 3
    errors = [2e-3, -1e-3, 1e-3, -7e-3]
    stds = [1e-3, 1e-3, 2e-3, 2e-3]
    c = calibration(errors, stds)
    assert c["n"] == 4
    assert c["mean"] == pytest.approx(-0.5)
    assert c["std"] == pytest.approx(math.sqrt(16.5 / 3.0))
    assert c["beyond_2"] == pytest.approx(0.25)  # |z| > 2 strictly: 2.0 is not beyond
    assert c["beyond_3"] == pytest.approx(0.25)
    # normal errors with their true σ: std 1 within its sampling spread 1/sqrt(2n)
    rng = np.random.default_rng(0)
    s = rng.uniform(0.1, 2.0, 20000)
    c = calibration(s * rng.standard_normal(s.size), s)
    assert c["std"] == pytest.approx(1.0, abs=4.0 / math.sqrt(2 * s.size))
    assert c["beyond_3"] == pytest.approx(0.0027, abs=0.0015)
    with pytest.raises(InputError, match="stds"):
        calibration([1.0], [0.0])
    with pytest.raises(InputError, match="stds"):
        calibration([1.0, 2.0], [1.0])


def test_off_axis_cog_of_the_catalogue_tools_from_their_sections():
    # the L-keys' COG lies z_cog off the long arm's axis (the short arm); pressed on an
    # edge / valley (roll 30°) a pad sees z_cog·sin 30° of it across the contact line,
    # on a flat / lobe (roll 0) none; the screwdriver's COG is on its axis
    assert cog_off_axis(get_object("screwdriver")) < 1e-9
    for name in ("hex_key", "star_key"):
        obj = get_object(name)
        z_cog = float(obj.cog_in_object[2])
        assert 2.0e-3 < z_cog < 2.5e-3
        assert cog_off_axis(obj) == pytest.approx(z_cog * math.sin(math.radians(30.0)), rel=1e-9)


def _observation(tilt, offset, var_t, var_s, bias_s):
    cov = np.array([[var_t, 0.0], [0.0, var_s + bias_s]])
    return PoseObservation(
        tilt=tilt,
        cog_offset=offset,
        covariance=cov,
        axis_angle=0.0,
        load=0.1,
        load_source="given",
        gravity_source="pose",
        bias_covariance=np.array([[0.0, 0.0], [0.0, bias_s]]),
    )


def test_common_off_axis_error_adds_after_the_pads_combination():
    """Two pads, one frame each: the offset's variance is the generalised least-squares
    combination of the pads' (white + static) variances plus the common
    ``(l·tan(tilt))²``, which moves neither the estimate nor the pads' disagreement."""
    tilt, l_off = math.radians(25.0), 1.1e-3
    obs = [
        _observation(tilt, 0.010, 1e-8, 4e-8, 1e-8),
        _observation(tilt, 0.0104, 1e-8, 9e-8, 4e-8),
    ]
    filters = [ObjectFilter(gate=0.0), ObjectFilter(gate=0.0, cog_off_axis=l_off)]
    for f in filters:
        for pad, ob in enumerate(obs):
            assert f.update(ob, pad=pad)
    plain, common = (f.estimate for f in filters)
    # per pad: one update from the (huge) prior, P ≈ R; combined with its static part
    v1, v2 = 4e-8 + 1e-8, 9e-8 + 4e-8
    v = 1.0 / (1.0 / v1 + 1.0 / v2)
    assert plain.covariance[1, 1] == pytest.approx(v, rel=1e-5)
    assert common.covariance[1, 1] == pytest.approx(v + (l_off * math.tan(tilt)) ** 2, rel=1e-5)
    assert common.cog_offset == pytest.approx(plain.cog_offset, abs=1e-12)
    assert common.cog_offset == pytest.approx(v * (0.010 / v1 + 0.0104 / v2), rel=1e-5)
    assert common.covariance[0, 0] == pytest.approx(plain.covariance[0, 0])
    assert filters[1]._pads_chi2(*filters[1].x) == pytest.approx(
        filters[0]._pads_chi2(*filters[0].x)
    )
    with pytest.raises(InputError, match="cog_off_axis"):
        ObjectFilter(cog_off_axis=-1e-3)


@pytest.mark.slow
def test_screwdriver_cog_error_bars_are_calibrated_on_fresh_pinches():
    """``eval pose``'s screwdriver pinches (default faults, seed 4, a seed the model
    floor was not read from): the std of z = error/σ of the COG offset lies within
    0.7-1.3 (a sample std of 24 normal z scatters by 1/sqrt(48) = 0.14: ±2 of that
    about 1), none beyond 3σ. With the 0.3 mm floor on every pad it read 0.5-0.7 (σ
    about twice the error's spread) on seeds 1-3."""
    rep = evaluate_pose(("screwdriver",), seed=4, n=24)
    v = rep["per_object"]["screwdriver"]
    cal = v["calibration"]["cog_offset"]
    assert cal["n"] == 24 == len(v["pinches"])
    assert 0.7 <= cal["std"] <= 1.3, cal
    assert cal["beyond_3"] == 0.0, cal
    assert abs(cal["mean"]) < 3.0 / math.sqrt(24), cal  # no bias beyond its sampling
    # the summary is the pinches' records
    z = [(p["cog_offset_m"] - p["cog_offset_true_m"]) / p["cog_offset_std_m"] for p in v["pinches"]]
    assert np.std(z, ddof=1) == pytest.approx(cal["std"], rel=1e-9)
