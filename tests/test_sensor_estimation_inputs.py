"""Bad input to the sensor, perception and pose-estimation API: units (m not mm, K not
degC), calibrating twice, compensating twice, and arguments of the wrong type (found by
an exploratory review)."""

from __future__ import annotations

import numpy as np
import pytest

from tactile_grasp.estimation import PadContext, PinchEstimator
from tactile_grasp.estimation.evaluate import build_scene
from tactile_grasp.estimation.measure import measure_contact
from tactile_grasp.exceptions import InputError
from tactile_grasp.perception import perceive
from tactile_grasp.sensor import TactileSensor, calibrate, simulate

PRESS = np.zeros((16, 16, 3))
PRESS[5:11, 5:11, 2] = 0.1


def test_a_pitch_in_mm_is_refused():
    for fn in (perceive, measure_contact):
        with pytest.raises(InputError, match="pitch=1.25: expected a taxel pitch in m"):
            fn(PRESS, pitch=1.25)  # gave a 56 m^2 contact
    c = perceive(PRESS, pitch=1.25e-3).contact
    assert c.projected_area == pytest.approx(36 * 1.25e-3**2)


def test_temperatures_are_in_kelvin():
    s = TactileSensor("fingertip_16x16", "default", seed=1)
    with pytest.raises(InputError, match="temperatures.*kelvin"):
        calibrate(s, temperatures=(10.0, 20.0, 30.0))  # degC: T_cal was 20 K
    with pytest.raises(InputError, match="temperature"):
        s.measure(np.zeros((16, 16, 3)), 20.0, 0.0)  # read() refused it, measure() not


def test_a_second_calibration_names_start_time():
    s = TactileSensor("fingertip_16x16", "default", seed=1)
    cal = calibrate(s, n_loads=2, repeats=1)
    last = s.last_timestamp
    with pytest.raises(InputError, match=r"start_time=0.0: expected a time >= the sensor's last"):
        calibrate(s, n_loads=2, repeats=1)  # said 'timestamp=0.0'
    again = calibrate(s, n_loads=2, repeats=1, start_time=last + 0.01)
    assert again.reference_temperature == cal.reference_temperature
    for kw, name in (
        ({"n_loads": 2.5}, "n_loads"),
        ({"n_loads": "3"}, "n_loads"),
        ({"repeats": 0}, "repeats"),
        ({"min_gain": float("nan")}, "min_gain"),
        ({"min_gain": -1.0}, "min_gain"),
        ({"start_time": float("nan")}, "start_time"),
    ):
        with pytest.raises(InputError, match=name):
            calibrate(TactileSensor("fingertip_16x16", "default", seed=1), **kw)
    # two temperatures: T_cal is the first (the docstring said the second)
    two = calibrate(
        TactileSensor("fingertip_16x16", "default", seed=1),
        temperatures=(293.15, 303.15),
        n_loads=2,
        repeats=1,
    )
    assert two.reference_temperature == 293.15


def test_a_frame_is_compensated_once():
    s = TactileSensor("fingertip_16x16", "default", seed=2)
    cal = calibrate(s, n_loads=2, repeats=1)
    t = s.last_timestamp + 0.01
    raw = simulate("fingertip_16x16", "button_round", normal_force=1.0, sensor=s, timestamp=t)
    done = cal.compensate(raw)
    with pytest.raises(InputError, match="a raw frame"):
        cal.compensate(done)
    with pytest.raises(InputError, match="a raw frame"):
        cal.retare(done)
    with pytest.raises(InputError, match="TactileFrame"):
        cal.retare(raw.forces)
    with pytest.raises(InputError, match="pad"):
        cal.retare(simulate("fingertip_32x32", "button_round", normal_force=1.0))


def test_the_seed_of_a_preset_sensor_is_its_own():
    a = simulate("fingertip_16x16", "button_round", sensor="default", seed=5)
    b = simulate("fingertip_16x16", "button_round", sensor="default", seed=5)
    c = simulate("fingertip_16x16", "button_round", sensor="default", seed=6)
    np.testing.assert_array_equal(np.nan_to_num(a.forces), np.nan_to_num(b.forces))
    assert not np.array_equal(np.nan_to_num(a.forces), np.nan_to_num(c.forces))
    ideal = simulate("fingertip_16x16", "button_round", seed=5)  # nothing random in it
    np.testing.assert_array_equal(ideal.forces, simulate("fingertip_16x16", "button_round").forces)


def test_estimator_arguments_of_the_wrong_type():
    sc = build_scene("hex_key", offset=0.012, tilt=0.1)
    with pytest.raises(InputError, match=r"tares\[0\]"):
        PinchEstimator(sc.contexts, tares=[5, 5])  # AttributeError in step before
    est = PinchEstimator(sc.contexts, class_name="hex_key")
    with pytest.raises(InputError, match="frames=.*TactileFrame.*one per pad"):
        est.step(sc.frames[0])  # a frame, not a list of frames
    for bad in (True, np.bool_(True), 0.5, 2, "1"):
        with pytest.raises(InputError, match="view_sign"):
            PadContext(gravity_in_pad=(0.0, -1.0), view_sign=bad)
    for sign in (np.int64(-1), np.sign(-0.3), 1.0):  # np.sign(n1 @ n2) is a float
        ctx = PadContext(gravity_in_pad=(0.0, -1.0), view_sign=sign)
        assert ctx.view_sign == int(sign) and type(ctx.view_sign) is int
    with pytest.raises(InputError, match="delta"):
        est.regrasp(5.0)  # 5 mm typed as m
    est.regrasp(0.005)


def test_perceive_names_an_unknown_option():
    from tactile_grasp.exceptions import UnknownNameError

    with pytest.raises(UnknownNameError, match="segment_options='foo'.*edge_angle"):
        perceive(PRESS, pitch=1.25e-3, foo=1)
    assert perceive(PRESS, pitch=1.25e-3, edge_angle=0.3).contact is not None


def test_a_callers_offset_bound_is_kept_by_set_class():
    sc = build_scene("hex_key", offset=0.012, tilt=0.1)
    assert PinchEstimator(sc.contexts, filter_kwargs={"max_offset": 0.1}).filter.max_offset == 0.1
    est = PinchEstimator(sc.contexts, class_name="hex_key", filter_kwargs={"max_offset": 0.05})
    assert est.filter.max_offset == 0.05  # narrower than the key's 0.09 m
    est.set_class("screwdriver")
    assert est.filter.max_offset == 0.05
    est.set_class(None)
    assert est.filter.max_offset == 0.05


def test_a_frame_in_mn_is_refused_by_measure_contact():
    """``measure_contact`` of a pad's frame in mN measured it 1000 x too strong, and
    the COG offset from it with it; as the estimators do, it now names the frame
    (a bare array has no pad to compare with and is measured as given)."""
    from tactile_grasp.estimation.measure import measure_contacts
    from tactile_grasp.sensor import TactileFrame

    good = simulate("fingertip_16x16", "screwdriver", normal_force=3.0)
    m = measure_contact(good)
    assert m.normal_force == pytest.approx(float(np.nansum(good.forces[..., 2])), rel=1e-2)
    mn = TactileFrame(good.forces * 1000.0, good.pad, good.timestamp)
    with pytest.raises(InputError, match=r"frame='<fn up to .*a frame in mN\?"):
        measure_contact(mn)
    with pytest.raises(InputError, match=r"frames\[1\]="):
        measure_contacts([good, mn])
    assert measure_contact(good.forces, pitch=good.pad.pitch).normal_force == m.normal_force
    # a caller that checked its frames itself (PinchEstimator.step) skips the test
    assert measure_contacts([mn], check_range=False)[0].normal_force > 900.0 * m.normal_force
