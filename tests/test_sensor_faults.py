"""Each fault switch does what it says, seeded and reproducible."""

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError, UnknownNameError
from tactile_grasp.sensor import FaultConfig, TactileFrame, TactileSensor, get_faults, get_pad


@pytest.fixture(scope="module")
def pad():
    return get_pad()


def _frame(pad, seed=0, t=0.0, T=293.15, level=0.3):
    rng = np.random.default_rng(seed)
    f = np.zeros(pad.shape + (3,))
    f[..., 2] = level * pad.normal_range * rng.uniform(0.2, 1.0, pad.shape)
    f[..., :2] = 0.2 * pad.shear_range * rng.uniform(-1, 1, pad.shape + (2,))
    return TactileFrame(f, pad, timestamp=t, temperature=T)


def test_none_is_ideal(pad):
    fr = _frame(pad)
    out = TactileSensor(pad, "none", seed=1).read(fr)
    np.testing.assert_array_equal(out.forces, fr.forces)
    assert out.measured and out.truth is fr.truth


def test_noise_is_a_fraction_of_full_scale(pad):
    fc = FaultConfig(noise=0.02)
    s = TactileSensor(pad, fc, seed=3)
    fr = _frame(pad)
    err = np.stack([s.read(fr, timestamp=i).forces - fr.forces for i in range(20)])
    std = err.reshape(-1, 3).std(axis=0)
    np.testing.assert_allclose(std, 0.02 * pad.full_scale, rtol=0.05)
    assert abs(err.mean()) < 1e-3


def test_same_seed_same_readings_other_seed_different(pad):
    fr = _frame(pad)
    a = TactileSensor(pad, "default", seed=7).read(fr).forces
    b = TactileSensor(pad, "default", seed=7).read(fr).forces
    c = TactileSensor(pad, "default", seed=8).read(fr).forces
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(np.nan_to_num(a), np.nan_to_num(c))
    s = TactileSensor(pad, "default", seed=7)
    first = s.read(fr).forces
    s.reset()
    np.testing.assert_array_equal(s.read(fr).forces, first)


def test_crosstalk_adds_a_fraction_of_the_four_neighbours(pad):
    f = np.zeros(pad.shape + (3,))
    f[5, 6, 2] = 0.5
    out = TactileSensor(pad, FaultConfig(crosstalk=0.03), seed=0).read(TactileFrame(f, pad))
    for r, c in [(4, 6), (6, 6), (5, 5), (5, 7)]:
        assert out.normal[r, c] == pytest.approx(0.015)
    assert out.normal[5, 6] == pytest.approx(0.5)
    assert out.normal[4, 5] == 0.0


def test_saturation_clips_and_is_recorded(pad):
    f = np.zeros(pad.shape + (3,))
    f[3, 3, 2] = 2.5 * pad.normal_range
    f[4, 4, 0] = -3.0 * pad.shear_range
    out = TactileSensor(pad, "none", seed=0).read(TactileFrame(f, pad))
    assert out.normal[3, 3] == pytest.approx(pad.normal_range)
    assert out.shear[4, 4, 0] == pytest.approx(-pad.shear_range)
    assert out.saturated[3, 3] and out.saturated[4, 4] and out.saturated.sum() == 2
    off = TactileSensor(pad, FaultConfig(saturation=False), seed=0).read(TactileFrame(f, pad))
    assert off.normal[3, 3] == pytest.approx(2.5 * pad.normal_range) and off.saturated[3, 3]


@pytest.mark.parametrize("mode", ["nan", "zero"])
def test_dead_taxels(pad, mode):
    s = TactileSensor(pad, FaultConfig(dead_fraction=0.05, dead_mode=mode), seed=4)
    assert s.dead.sum() == round(0.05 * pad.rows * pad.cols)
    out = s.read(_frame(pad))
    if mode == "nan":
        assert np.all(np.isnan(out.forces[s.dead])) and np.array_equal(~out.valid, s.dead)
    else:
        assert np.all(out.forces[s.dead] == 0.0) and out.valid.all()
    assert not s.dead[~s.dead].any()


def test_shorted_pairs_read_the_same(pad):
    s = TactileSensor(pad, FaultConfig(shorted_fraction=0.1, noise=0.01), seed=2)
    assert len(s.shorted_pairs) == round(0.1 * pad.rows * pad.cols / 2)
    fr = _frame(pad)
    out = s.read(fr)
    for (r1, c1), (r2, c2) in s.shorted_pairs:
        assert abs(r1 - r2) + abs(c1 - c2) == 1
        np.testing.assert_array_equal(out.forces[r1, c1], out.forces[r2, c2])
        np.testing.assert_allclose(
            out.forces[r1, c1],
            0.5 * (fr.forces[r1, c1] + fr.forces[r2, c2]),
            atol=0.05 * pad.normal_range,
        )


def test_drift_is_a_random_walk_in_time(pad):
    fc = FaultConfig(drift_rate=0.01)
    fr = _frame(pad)
    ends = []
    for seed in range(6):
        s = TactileSensor(pad, fc, seed=seed)
        s.read(fr, timestamp=0.0)
        ends.append(s.read(fr, timestamp=100.0).forces - fr.forces)
    d = np.stack(ends).reshape(-1, 3)
    # variance grows like rate^2 FS^2 t
    np.testing.assert_allclose(d.std(axis=0), 0.01 * pad.full_scale * 10.0, rtol=0.1)
    s = TactileSensor(pad, fc, seed=0)
    s.read(fr, timestamp=5.0)
    with pytest.raises(InputError):
        s.read(fr, timestamp=4.0)


def test_temperature_changes_offset_and_gain(pad):
    fc = FaultConfig(temp_offset_std=0.004, temp_gain_mean=-0.003, temp_gain_std=0.001)
    s = TactileSensor(pad, fc, seed=5)
    fr = _frame(pad)
    cold = s.read(fr, temperature=293.15).forces
    np.testing.assert_allclose(cold, fr.forces, atol=1e-12)  # nothing at T_ref
    hot = s.read(fr, temperature=313.15, timestamp=1.0).forces
    expected = (1 - 0.003 * 20) * fr.forces  # mean gain loss, plus per-taxel offsets
    resid = hot - s.gain(313.15) * fr.forces - s.offset(313.15)
    np.testing.assert_allclose(resid, 0.0, atol=1e-12)
    assert np.mean(hot[..., 2] - expected[..., 2]) == pytest.approx(0.0, abs=0.01)
    assert np.std(s.offset(313.15)[..., 2]) == pytest.approx(
        0.004 * 20 * pad.normal_range, rel=0.15
    )


def test_presets_and_bad_config():
    d = get_faults("default")
    assert d.noise == 0.02 and d.dead_fraction == 0.05 and d.temperature_effects
    assert not get_faults("none").temperature_effects
    with pytest.raises(UnknownNameError) as info:
        get_faults("awful")
    assert "harsh" in str(info.value)
    with pytest.raises(InputError):
        FaultConfig(noise=-0.1)
    with pytest.raises(InputError):
        FaultConfig(dead_mode="stuck")
    with pytest.raises(InputError):
        TactileSensor(get_pad(), "default", seed=1.5)
    with pytest.raises(InputError, match="seed=-1: expected a non-negative integer or None"):
        TactileSensor(get_pad(), "default", seed=-1)


def test_last_timestamp_follows_the_readings():
    from tactile_grasp.sensor import TactileSensor, get_pad

    pad = get_pad("fingertip_16x16")
    sensor = TactileSensor(pad, "default", seed=0)
    assert sensor.last_timestamp is None
    frame = TactileFrame(pad=pad, forces=np.zeros((pad.rows, pad.cols, 3)))
    sensor.read(frame, timestamp=0.25)
    assert sensor.last_timestamp == 0.25
    sensor.reset()
    assert sensor.last_timestamp is None


def test_read_refuses_a_temperature_outside_the_models_range(pad):
    """The temperature terms are linear about 293 K and mean nothing at 20 K or 1e6 K:
    the sensor refuses to read at such a temperature (the simulator does too)."""
    from tactile_grasp.sensor.frame import TEMPERATURE_RANGE

    assert TEMPERATURE_RANGE == (200.0, 400.0)
    sensor = TactileSensor(pad, get_faults("default"), seed=0)
    frame = TactileFrame(np.zeros((pad.rows, pad.cols, 3)), pad)
    assert np.isfinite(sensor.read(frame, temperature=310.0).forces).any()
    for bad in (20.0, 1e6):
        with pytest.raises(InputError, match="temperature"):
            sensor.read(frame, temperature=bad)
    with pytest.raises(InputError, match="temperature=500.0"):  # nor is such a frame made
        TactileFrame(np.zeros((pad.rows, pad.cols, 3)), pad, temperature=500.0)


def test_an_overloaded_dead_taxel_is_dead_not_saturated(pad):
    s = TactileSensor(pad, FaultConfig(dead_fraction=0.05, dead_mode="nan"), seed=4)
    r, c = np.argwhere(s.dead)[0]
    f = np.zeros(pad.shape + (3,))
    f[r, c, 2] = 3.0 * pad.normal_range  # would clip, but the taxel reads nothing
    out = s.read(TactileFrame(f, pad))
    assert np.isnan(out.forces[r, c]).all() and not out.saturated.any()


def test_reference_temperature_is_in_kelvin_within_the_frames_range(pad):
    """A reference of 20 (a room temperature in degC) was taken as 20 K: every reading
    at 293.15 K then lay 273 K off it, the default preset's -0.2 %/K gain reading
    1 - 0.002 * 273.15 = 0.45 of the load. It is refused, naming it, with its kelvin."""
    with pytest.raises(InputError, match=r"reference_temperature=20.0: .*293\.15 K"):
        FaultConfig(reference_temperature=20.0)
    for bad in (199.0, 401.0, float("nan")):
        with pytest.raises(InputError, match="reference_temperature"):
            get_faults("default").with_(reference_temperature=bad)
    # a reference in range: no temperature terms at it, the mean gain slope 20 K off it
    fc = FaultConfig(temp_gain_mean=-0.002, reference_temperature=300.0)
    s = TactileSensor(pad, fc, seed=0)
    np.testing.assert_allclose(s.gain(300.0), 1.0, atol=1e-15)
    np.testing.assert_allclose(s.gain(320.0), 1.0 - 0.002 * 20.0, atol=1e-12)


def test_fractions_of_full_scale_refuse_a_percentage(pad):
    """noise=2 meant 2 %: it was taken as 200 % of full scale, a noise twice the range
    (the CLI's --noise takes [0, 1) only). The fractions and temperature coefficients
    are bounded, naming the argument; values in range keep their stated meaning."""
    for name in ("noise", "offset_std", "gain_std"):
        with pytest.raises(InputError, match=rf"{name}=2: expected a fraction in \[0, 1\).*0\.02"):
            FaultConfig(**{name: 2})
        with pytest.raises(InputError, match=name):
            FaultConfig(**{name: 1.0})
    for name in ("temp_offset_std", "temp_gain_std"):
        with pytest.raises(InputError, match=name):
            FaultConfig(**{name: 0.3})
    # a 2 % noise in range: its standard deviation is 2 % of each axis' full scale
    s = TactileSensor(pad, FaultConfig(noise=0.02), seed=1)
    zero = np.zeros(pad.shape + (3,))
    err = np.stack([s.measure(zero, 293.15, float(i))[0] for i in range(30)])
    np.testing.assert_allclose(err.reshape(-1, 3).std(axis=0), 0.02 * pad.full_scale, rtol=0.05)


def test_measure_takes_finite_forces_only(pad):
    """An inf force was read as a saturated full-scale taxel (clipped, no error), a NaN
    spread by the crosstalk to the four neighbours, and text failed in numpy without the
    argument's name. Each is an InputError naming ``forces``; finite forces read as
    the model says (crosstalk 3 %: the neighbours read 3 % of the taxel)."""
    s = TactileSensor(pad, FaultConfig(crosstalk=0.03), seed=0)
    f = np.zeros(pad.shape + (3,))
    for value, kind in ((np.inf, "inf"), (np.nan, "NaN")):
        bad = f.copy()
        bad[5, 6, 2] = value
        with pytest.raises(InputError, match=rf"forces='<1 of 768 values {kind}>'"):
            s.measure(bad, 293.15, 0.0)
    with pytest.raises(InputError, match="forces="):
        s.measure("0.1 N", 293.15, 0.0)
    with pytest.raises(InputError, match=r"forces=.*shape \(16, 16, 3\)"):
        s.measure(np.zeros((16, 16)), 293.15, 0.0)
    f[5, 6, 2] = 0.4
    m, sat = s.measure(f, 293.15, 0.0)
    assert m[5, 6, 2] == pytest.approx(0.4) and m[4, 6, 2] == pytest.approx(0.012)
    assert not sat.any() and f[4, 6, 2] == 0.0  # the caller's array is left alone


def test_a_measured_frame_is_not_read_again():
    """A frame the sensor has read, read again, got the faults twice (the noise's
    variance doubled, gains squared) without a word; it is refused naming the frame,
    and new ideal forces on it (measured=False) are read as any ideal frame."""
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.sensor import TactileFrame, TactileSensor, get_pad

    pad = get_pad("fingertip_16x16")
    sensor = TactileSensor(pad, "default", seed=3)
    ideal = TactileFrame(np.zeros(pad.shape + (3,)), pad, 0.1, 300.0, None)
    once = sensor.read(ideal)
    assert once.measured and not ideal.measured
    with pytest.raises(InputError, match=r"frame='<a measured TactileFrame>'.*measured=False"):
        sensor.read(once)
    again = sensor.read(once.with_forces(np.zeros(pad.shape + (3,)), measured=False))
    sd = float(np.nanstd(again.forces[..., 2] - np.nanmean(again.forces[..., 2])))
    assert (
        0.5 * sensor.faults.noise * pad.normal_range
        < sd
        < 3.0 * sensor.faults.noise * pad.normal_range
    )
