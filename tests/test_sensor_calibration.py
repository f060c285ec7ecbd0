"""Calibration removes the temperature effect (issue 2 §4 criterion)."""

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError
from tactile_grasp.sensor import TactileFrame, TactileSensor, calibrate, compensation_error, get_pad


def _loads(pad, rng):
    f = np.zeros(pad.shape + (3,))
    f[..., 2] = rng.uniform(0.0, 0.6, pad.shape) * pad.normal_range
    f[..., :2] = rng.uniform(-0.3, 0.3, pad.shape + (2,)) * pad.shear_range
    return f


@pytest.mark.parametrize("preset", ["default", "harsh"])
def test_compensated_error_at_plus_15K_within_1p5x_of_calibration_temperature(preset):
    pad = get_pad()
    sensor = TactileSensor(pad, preset, seed=11)
    cal = calibrate(sensor, start_time=0.0, seed=3)
    t_cal = cal.reference_temperature
    rng = np.random.default_rng(99)
    t = 200.0
    err = {0.0: [], 15.0: []}
    raw = {0.0: [], 15.0: []}
    for _ in range(15):
        for dT in (0.0, 15.0):
            f = _loads(pad, rng)
            m = sensor.read(TactileFrame(f, pad, timestamp=t, temperature=t_cal + dT))
            t += 0.01
            err[dT].append(compensation_error(cal, m, f))
            ok = cal.usable & np.isfinite(m.forces).all(axis=-1)
            raw[dT].append(np.sqrt(np.mean((m.forces[ok] - f[ok]) ** 2)))
    e0, e15 = np.mean(err[0.0]), np.mean(err[15.0])
    r15 = np.mean(raw[15.0])
    assert e15 <= 1.5 * e0, (e0, e15)
    # and the compensation really does something: uncompensated is clearly worse
    assert r15 > (1.5 if preset == "default" else 1.2) * e15


def test_calibration_finds_dead_and_shorted_taxels():
    pad = get_pad()
    sensor = TactileSensor(pad, "harsh", seed=5)  # dead taxels stuck at 0, shorted pairs
    cal = calibrate(sensor, seed=1)
    np.testing.assert_array_equal(cal.dead, sensor.dead)
    np.testing.assert_array_equal(cal.shorted, sensor.shorted)
    m = sensor.read(TactileFrame(np.zeros(pad.shape + (3,)), pad, timestamp=1e3))
    comp = cal.compensate(m)
    assert np.all(np.isnan(comp.forces[~cal.usable])) and np.isfinite(comp.forces[cal.usable]).all()


def test_negative_seed_is_named():
    sensor = TactileSensor(get_pad("uskin_4x4"), "default", seed=2)
    with pytest.raises(InputError, match="seed=-1: expected a non-negative integer"):
        calibrate(sensor, seed=-1)
    assert sensor.last_timestamp is None  # rejected before any reading


def test_fitted_coefficients_match_the_realisation():
    pad = get_pad("uskin_4x4")
    sensor = TactileSensor(pad, "default", seed=2)
    cal = calibrate(sensor, n_loads=20, repeats=5, seed=0)
    ok = cal.usable
    np.testing.assert_allclose(cal.gain[ok], sensor.gain0[ok], atol=0.03)
    true_tc = (sensor.gain0 * sensor.gain_tc)[ok]
    np.testing.assert_allclose(cal.gain_tc[ok], true_tc, atol=1.5e-3)
    assert np.mean(cal.gain_tc[ok]) == pytest.approx(np.mean(true_tc), abs=3e-4)
    np.testing.assert_allclose(
        cal.offset_tc[ok], sensor.offset_tc[ok], atol=3e-4 * pad.normal_range
    )


def test_retare_away_from_the_calibration_temperature_reads_zero():
    # offsets and gains only (no noise, drift or crosstalk): the model is exact, so a
    # retare at T_cal + 15 K followed by compensation at that temperature reads 0
    from tactile_grasp.sensor import FaultConfig

    pad = get_pad("uskin_4x4")
    faults = FaultConfig(offset_std=0.02, gain_std=0.05, temp_offset_std=0.004,
                         temp_gain_mean=-0.002, temp_gain_std=0.001)  # fmt: skip
    sensor = TactileSensor(pad, faults, seed=3)
    cal = calibrate(sensor, seed=0)
    # T_cal is the second of three or more temperatures (the default's T_ref)
    assert cal.reference_temperature == pytest.approx(faults.reference_temperature)
    hot = cal.reference_temperature + 15.0
    zero = np.zeros(pad.shape + (3,))
    tare = sensor.read(TactileFrame(zero, pad, timestamp=10.0, temperature=hot))
    cal2 = cal.retare(tare)
    np.testing.assert_allclose(cal2.offset, cal.offset, atol=1e-9 * pad.normal_range)
    f = _loads(pad, np.random.default_rng(1))
    m = sensor.read(TactileFrame(f, pad, timestamp=11.0, temperature=hot))
    np.testing.assert_allclose(cal2.compensate(m).forces, f, atol=1e-9 * pad.normal_range)
