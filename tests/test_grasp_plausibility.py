"""Plausibility bounds on grasp geometry: a length typed in mm is refused, not solved.

A 5 mm patch radius typed as 5 gave gamma = 1.77 m and a soft pinch that held a 0.12 kg
key 25 mm off its COG with 0.98 N per pad instead of 8.3 N (8.5 times too little).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tactile_grasp._checks import MAX_OBJECT_DISTANCE, MAX_PATCH_RADIUS
from tactile_grasp.contact.friction import check_torsion_coefficient, torsion_coefficient
from tactile_grasp.exceptions import InputError, OutOfRangeError
from tactile_grasp.grasp import (
    Contact,
    button_push_task,
    gravity_task,
    knob_torque_task,
    solve_contact_forces,
)
from tactile_grasp.planning.placement import MAX_COG_DISTANCE


def _raises(call, argument, *words):
    with pytest.raises(OutOfRangeError) as info:
        call()
    assert info.value.argument == argument
    text = str(info.value)
    assert "expected" in text and "mm" in text
    for w in words:
        assert w in text
    return info.value


def test_one_bound_for_hand_held_geometry():
    assert MAX_OBJECT_DISTANCE == MAX_COG_DISTANCE == 1.0
    assert MAX_PATCH_RADIUS == 0.05


def test_patch_radius_in_mm_refused():
    _raises(lambda: Contact.soft_from_patch([0.004, 0, 0], [-1, 0, 0], 0.6, 5.0), "patch_radius")
    _raises(lambda: torsion_coefficient(0.6, 2.0), "patch_radius", "0.05 m")
    # the bound itself is accepted, and the Hertz value is unchanged
    c = Contact.soft_from_patch([0.004, 0, 0], [-1, 0, 0], 0.6, MAX_PATCH_RADIUS)
    assert c.torsion_coefficient == pytest.approx(3 * math.pi / 16 * 0.6 * 0.05, rel=1e-15)


def test_torsion_coefficient_bound_is_rim_loaded_patch():
    # gamma <= mu a for any pressure (all load on the rim): mu = 0.5 -> at most 25 mm
    assert check_torsion_coefficient(0.025, 0.5) == 0.025
    err = _raises(lambda: check_torsion_coefficient(0.0251, 0.5), "torsion_coefficient")
    assert "0.025 m" in str(err)
    _raises(lambda: Contact([0.01, 0, 0], [-1, 0, 0], 0.5, "soft", 2.0), "torsion_coefficient")
    # Hertz and uniform patches of the largest radius are inside the bound
    for k in (3 * math.pi / 16, 2 / 3):
        Contact([0.01, 0, 0], [-1, 0, 0], 0.5, "soft", k * 0.5 * MAX_PATCH_RADIUS)


def test_positions_in_mm_refused():
    err = _raises(lambda: Contact([10.0, 0, 0], [-1, 0, 0], 0.5), "position", "10 m")
    assert err.value == [10.0, 0.0, 0.0]
    _raises(lambda: Contact([0.0, 30.0], [0, -1], 0.5), "position")  # planar too
    _raises(lambda: gravity_task(0.2, cog_offset=[25, 0, 0]), "cog_offset", "25 m")
    _raises(lambda: gravity_task(0.2, [0, -9.8], cog_offset=[0, 25]), "cog_offset")
    _raises(lambda: button_push_task([0, 0, 60.0], [0, 0, 1], 1.0), "tip_position")
    _raises(lambda: knob_torque_task([0, 0, 1], 0.1, axis_point=[0, 0, 40.0]), "axis_point")
    # a point right at 1 m, and a rigid move that keeps a contact in range, are accepted
    Contact([0.6, 0.8, 0.0], [-1, 0, 0], 0.5)
    gravity_task(0.2, cog_offset=[0, 0, 1.0])
    c = Contact([0.02, 0, 0], [-1, 0, 0], 0.5).moved(np.eye(3), [0.5, 0, 0])
    assert c.position[0] == pytest.approx(0.52)
    with pytest.raises(OutOfRangeError):
        Contact([0.02, 0, 0], [-1, 0, 0], 0.5).moved(np.eye(3), [1.5, 0, 0])


def test_gravity_task_refuses_a_unit_gravity_direction():
    # gravity_task(m, (0, 0, -1)) took the direction for the vector: the weight 1/9.81
    # of m g, and every grip planned on it 9.81 times too small
    _raises(lambda: gravity_task(0.3, (0, 0, -1)), "gravity", "norm 1")
    _raises(lambda: gravity_task(0.3, (0, -9810.0)), "gravity")  # planar: mm/s^2
    # planar: gravity's share in the plane, g sin(theta) or 0 on a level plane
    assert gravity_task(0.3, (0, -1.0)).vertices[0][1] == pytest.approx(-0.3)
    assert np.allclose(gravity_task(0.3, (0.0, 0.0)).vertices[0], 0.0)
    _raises(lambda: gravity_task(0.3, (0, 0, -9810.0)), "gravity")  # mm/s^2
    with pytest.raises(InputError, match=r"gravity.*\(3,\) or \(2,\)"):
        gravity_task(0.3, (0, 0, 0, -9.81))
    w = gravity_task(0.3, (0, 0, -9.81)).vertices[0]
    assert w[2] == pytest.approx(-0.3 * 9.81)  # the weight m g


def test_soft_pinch_grip_analytic_for_a_plausible_patch():
    # the reported case in range: 0.12 kg key held 25 mm off the COG by a soft pinch;
    # the torsion m g d about the pinch axis is shared by the two pads, each holding at
    # most gamma f_n (box limit surface): f_n = m g d / (2 gamma) = 8.32 N > m g / (2 mu)
    m, mu, d, a = 0.12, 0.6, 0.025, 0.005
    w = gravity_task(m, cog_offset=[0, d, 0]).vertices[0]
    cs = [
        Contact.soft_from_patch([0.004, 0, 0], [-1, 0, 0], mu, a),
        Contact.soft_from_patch([-0.004, 0, 0], [1, 0, 0], mu, a),
    ]
    fn = solve_contact_forces(cs, w).normal_forces
    gamma = torsion_coefficient(mu, a)
    np.testing.assert_allclose(fn, m * 9.80665 * d / (2 * gamma), rtol=1e-4)
