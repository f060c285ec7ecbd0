"""Bad input to the physics API (contact, grasp, hand, objects): each refusal names the
argument, the value and what was expected (found by an exploratory review)."""

from __future__ import annotations

import numpy as np
import pytest

from tactile_grasp._checks import as_array, as_finite_float
from tactile_grasp.contact import layer_compliance_factor
from tactile_grasp.exceptions import InputError, NonFiniteError
from tactile_grasp.grasp import Contact, button_push_task, solve_contact_forces
from tactile_grasp.hand import Hand
from tactile_grasp.objects.catalogue import make_knob, make_screwdriver
from tactile_grasp.objects.sections import fluted_section


def _pinch():
    return [
        Contact(np.array([0.0, 0.0, 0.01]), np.array([0.0, 0.0, -1.0]), 0.5),
        Contact(np.array([0.0, 0.0, -0.01]), np.array([0.0, 0.0, 1.0]), 0.5),
    ]


def test_text_and_bools_are_no_numbers_in_arrays():
    for bad in (["1", "2"], [True, False], np.array([1, 0], bool)):
        for dtype in (float, np.float32):  # the detector converts to float32
            with pytest.raises(InputError, match="x=.*an array of numbers"):
                as_array("x", bad, dtype=dtype)
    np.testing.assert_array_equal(as_array("x", np.array([1, 2], np.int64)), [1.0, 2.0])
    for dtype in (float, np.float32):  # one conversion must not drop an imaginary part
        with pytest.raises(InputError, match="an array of numbers"):
            as_array("x", [1.0, 2j], dtype=dtype)
    same = np.zeros(3)
    assert as_array("x", same) is same  # no copy of a float64 array
    for ragged in ([0.0, [0.0, 1.0], 0.0], [[1.0], [1.0, 2.0]]):  # numpy's ValueError before
        with pytest.raises(InputError, match="an array of numbers"):
            as_array("x", ragged)
        with pytest.raises(InputError, match="position"):
            Contact(ragged, [0.0, 0.0, 1.0], 0.5)
    with pytest.raises(InputError, match="normal"):
        Contact(np.zeros(3), [True, False, False], 0.5)


def test_non_finite_values_are_named_nan_or_inf():
    with pytest.raises(NonFiniteError, match=r"'<1 of 2 values NaN>'"):
        as_array("x", [1.0, np.nan])
    with pytest.raises(NonFiniteError, match=r"'<1 of 2 values inf>'"):
        as_array("x", [np.inf, 1.0])
    with pytest.raises(NonFiniteError, match=r"'<2 of 2 values NaN or inf>'"):
        as_array("x", [np.nan, -np.inf])
    with pytest.raises(NonFiniteError, match=r"mu='<NaN>': expected a finite number"):
        as_finite_float("mu", float("nan"))
    with pytest.raises(NonFiniteError, match=r"'<-inf>'"):
        as_finite_float("mu", -np.inf)


def test_layer_compliance_factor_checks_its_wavenumbers():
    assert float(layer_compliance_factor(40.0, 0.3)) == 1.0  # the half-space limit
    with pytest.raises(NonFiniteError, match="t="):
        layer_compliance_factor(float("nan"), 0.3)
    with pytest.raises(InputError, match="t="):
        layer_compliance_factor(-1.0, 0.3)  # gave a negative compliance, -0.416


def test_force_qp_bounds_refuse_text_and_bools():
    w = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    for name in ("f_min", "f_max"):
        for bad in ("2", True):
            with pytest.raises(InputError, match=name):
                solve_contact_forces(_pinch(), w, **{name: bad})
    with pytest.raises(InputError, match="f_min"):
        solve_contact_forces(_pinch(), w, f_min=[1.0, [2.0]])
    sol = solve_contact_forces(_pinch(), w, f_min=np.int64(2))
    assert sol.status == "optimal"
    np.testing.assert_allclose(sol.normal_forces, [2.0, 2.0], atol=1e-6)


def test_button_push_task_checks_n_lateral_when_it_is_not_used():
    for kw in ({}, {"lateral_ratio": 0.3}):
        with pytest.raises(InputError, match="n_lateral"):
            button_push_task([0.0, 0.0, 0.0], [0.0, 0.0, -1.0], 2.0, n_lateral=-5, **kw)
    with pytest.raises(InputError, match="n_lateral"):
        button_push_task([0.0, 0.0], [0.0, -1.0], 2.0, n_lateral=2.5)


def test_joint_torques_names_its_arguments():
    hand = Hand.load("pinch_gripper")
    q = hand.home()
    for wrenches, name in (
        ({"left": "abc"}, r"wrenches\['left'\]"),
        ({"left": [0.0, 1j, 0.0]}, r"wrenches\['left'\]"),
        ([[0.0, 1.0, 0.0]], "wrenches="),
    ):
        with pytest.raises(InputError, match=name):
            hand.joint_torques(wrenches, q)
    f = {"left": [1.0, 0.5, 0.2]}
    with pytest.raises(InputError, match=r"points_in_pad\['left'\].*on the pad"):
        hand.joint_torques(f, q, points_in_pad={"left": [3.0, 0.0, 0.0]})  # 3 mm in m
    with pytest.raises(InputError, match="points_in_pad="):
        hand.joint_torques(f, q, points_in_pad=[[0.0, 0.0, 0.0]])
    # a point on the pad shifts the Jacobian: tau changes by J_w^T (r x f) (r, f in
    # base axes; J_w the pad's angular rows)
    r_pad = np.array([3e-3, 0.0, 0.0])
    a = hand.joint_torques(f, q)
    b = hand.joint_torques(f, q, points_in_pad={"left": r_pad})
    kin = hand.pad_kinematics(q)
    r = kin.poses["left"].rotation @ r_pad
    expect = a + kin.jacobians["left"][3:].T @ np.cross(r, f["left"])
    np.testing.assert_allclose(b, expect, atol=1e-12)
    assert np.abs(b - a).max() > 1e-6


def test_random_configuration_checks_margin_and_seed():
    hand = Hand.load("pinch_gripper")
    for kw, name in (
        ({"margin": 0.7}, "margin"),
        ({"margin": 0.5}, "margin"),
        ({"margin": float("nan")}, "margin"),
        ({"margin": -0.1}, "margin"),
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
    ):
        with pytest.raises(InputError, match=name):
            hand.random_configuration(**kw)
    q = hand.random_configuration(3, margin=0.25)
    assert hand.within_limits(q)
    np.testing.assert_array_equal(q, hand.random_configuration(np.random.default_rng(3), 0.25))


def test_object_builders_refuse_sizes_in_mm_and_impossible_flutes():
    with pytest.raises(InputError, match="handle_diameter"):
        make_screwdriver(handle_diameter=32)  # mm: a 100 t screwdriver before
    with pytest.raises(InputError, match="flute_depth.*radius"):
        make_screwdriver(flute_depth=0.02)  # deeper than the 16 mm handle radius
    with pytest.raises(InputError, match="n_flutes"):
        fluted_section(0.016, 1e-3, n_flutes=6.5)
    with pytest.raises(InputError, match="knob"):
        make_knob(knob=3)
    with pytest.raises(InputError, match="angle"):
        make_knob(angle="0.1")
    assert make_screwdriver().mass == pytest.approx(0.1385, abs=1e-4)


def test_pose_on_pad_refuses_an_offset_off_the_object():
    from tactile_grasp.objects import get_object

    key = get_object("hex_key")
    for kw in ({"offset": 25.0}, {"offset": 0.5}, {"lateral": 3.0}):  # mm typed as m
        with pytest.raises(InputError, match=f"{next(iter(kw))}=.*the pad over hex_key"):
            key.pose_on_pad(**kw)
    key.pose_on_pad(offset=0.025)
    key.pose_on_pad(offset=0.1)  # off the pad, but a pose (pose_ranges' edges need it)
    with pytest.raises(InputError, match="offset"):
        get_object("button_round").pose_on_pad(offset=2.0)
