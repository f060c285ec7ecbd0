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
    # 20 sensors of the default preset (2 % noise, 1 % crosstalk, a dead taxel now and
    # then), each calibrated with its own loads: the fitted coefficients scatter about
    # the sensor's own (per-element bounds on one sensor were a 2.5 sigma test of 45
    # values), and the offsets carry no crosstalk bias (fitted without the neighbours'
    # loads they read 2.5e-3 FS high on average, 1.4e-3 too much gain)
    pad = get_pad("uskin_4x4")
    fs = pad.full_scale
    d_otc, d_gain, d_gtc, d_off = [], [], [], []
    for seed in range(20):
        sensor = TactileSensor(pad, "default", seed=seed)
        cal = calibrate(sensor, n_loads=20, repeats=5, seed=seed)
        ok = cal.usable
        d_otc.append(((cal.offset_tc - sensor.offset_tc) / fs)[ok])
        d_gain.append((cal.gain - sensor.gain0)[ok])
        d_gtc.append(cal.gain_tc[ok] - (sensor.gain0 * sensor.gain_tc)[ok])
        t_cal = cal.reference_temperature
        d_off.append(((cal.offset - sensor.offset(t_cal)) / fs)[ok])
    d_otc, d_gain, d_gtc, d_off = (np.concatenate(d) for d in (d_otc, d_gain, d_gtc, d_off))
    rms = lambda d: float(np.sqrt(np.mean(d**2)))  # noqa: E731
    assert rms(d_otc) < 1.2e-4 and np.abs(d_otc).max() < 5e-4  # [1/K of full scale]
    assert abs(d_otc.mean()) < 2e-5
    assert rms(d_gain) < 0.006 and abs(d_gain.mean()) < 5e-4
    assert rms(d_gtc) < 5e-4 and abs(d_gtc.mean()) < 1e-4
    assert rms(d_off) < 2.5e-3 and abs(d_off.mean()) < 3e-4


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


@pytest.mark.parametrize("crosstalk", [0.01, 0.04])
def test_crosstalk_leaves_the_offsets_unbiased(crosstalk):
    # an exact sensor but for offsets, gains and crosstalk: the calibration loads of a
    # taxel's neighbours (mean normal load 0.3 FS) reach it through the crosstalk, and a
    # fit without them put 4c x 0.3 FS into every offset: an unloaded pad read
    # -4 mN a taxel after compensation (-0.96 N over the 16 x 16 pad at 1 %). With the
    # neighbours' loads in the fit the unloaded pad reads 0, and c is recovered.
    from tactile_grasp.sensor import FaultConfig

    pad = get_pad()
    faults = FaultConfig(offset_std=0.02, gain_std=0.05, temp_offset_std=0.004,
                         temp_gain_mean=-0.002, temp_gain_std=0.001,
                         crosstalk=crosstalk)  # fmt: skip
    sensor = TactileSensor(pad, faults, seed=3)
    cal = calibrate(sensor, seed=0)
    assert cal.crosstalk == pytest.approx(crosstalk, rel=1e-6)
    zero = np.zeros(pad.shape + (3,))
    for dT in (0.0, 15.0):
        t = cal.reference_temperature + dT
        m = sensor.read(TactileFrame(zero, pad, timestamp=10.0 + dT, temperature=t))
        np.testing.assert_allclose(cal.compensate(m).forces, 0.0, atol=1e-7 * pad.normal_range)
    # under a load the crosstalk stays (compensate does not invert it): c times the
    # neighbours' sum, here a uniform normal load of 0.2 N on an interior taxel
    f = zero.copy()
    f[..., 2] = 0.2
    m = sensor.read(TactileFrame(f, pad, timestamp=40.0, temperature=cal.reference_temperature))
    assert cal.compensate(m).forces[8, 8, 2] == pytest.approx(0.2 * (1 + 4 * crosstalk))


def test_a_sensor_without_crosstalk_fits_none():
    sensor = TactileSensor(get_pad(), "none", seed=1)
    assert calibrate(sensor, seed=2).crosstalk == pytest.approx(0.0, abs=1e-6)


def test_too_few_loads_to_fit_the_crosstalk_leave_it_out():
    # n_loads=1 at three temperatures gives each taxel three tare rows (spanning 1, ΔT)
    # and three loads: rank 5 for the six columns of the crosstalk fit, whose n
    # coefficient is then arbitrary (an ideal sensor fitted c = -0.16, gains off by
    # up to 24). The crosstalk is not fitted (NaN) and the 4-term fit stays exact.
    from tactile_grasp.sensor import FaultConfig

    pad = get_pad()
    sensor = TactileSensor(pad, "none", seed=1)
    cal = calibrate(sensor, temperatures=(283.15, 293.15, 303.15), n_loads=1, seed=1)
    assert np.isnan(cal.crosstalk)
    assert cal.usable.all()
    np.testing.assert_allclose(cal.gain, 1.0, atol=1e-4)
    f = _loads(pad, np.random.default_rng(2))
    m = sensor.read(TactileFrame(f, pad, timestamp=10.0, temperature=298.15))
    np.testing.assert_allclose(cal.compensate(m).forces, f, atol=1e-5 * pad.normal_range)
    # one load at four temperatures determines it: an exact crosstalk sensor's c
    faults = FaultConfig(gain_std=0.05, offset_std=0.02, crosstalk=0.03)
    temps = (283.15, 293.15, 303.15, 313.15)
    cal = calibrate(TactileSensor(pad, faults, seed=2), temperatures=temps, n_loads=1)
    assert cal.crosstalk == pytest.approx(0.03, rel=1e-4)
