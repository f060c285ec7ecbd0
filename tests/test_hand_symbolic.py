"""casadi kinematics against Pinocchio, and their Jacobians against finite differences."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from tactile_grasp.hand import Hand


@pytest.fixture(scope="module", params=["allegro_right", "pinch_gripper"])
def hand(request):
    return Hand.load(request.param)


@pytest.mark.parametrize("seed", range(10))
def test_casadi_equals_pinocchio(hand, seed):
    q = hand.random_configuration(seed)
    sym = hand.symbolic().evaluate(q)
    ref = hand.pad_poses(q)
    for name in hand.pad_names:
        np.testing.assert_allclose(sym[name].position, ref[name].position, atol=1e-9, rtol=0)
        np.testing.assert_allclose(sym[name].rotation, ref[name].rotation, atol=1e-9, rtol=0)


def test_casadi_any_frame_equals_pinocchio(hand):
    sk = hand.symbolic()
    q = hand.random_configuration(11)
    qs = ca.SX.sym("q", hand.nq)
    for frame in [f.name for f in hand.model.frames][::3]:
        p, r = sk.frame_pose_expr(frame, qs)
        fun = ca.Function("f", [qs], [p, r])
        p_num, r_num = (np.array(v) for v in fun(q))
        ref = hand.frame_pose(frame, q)
        np.testing.assert_allclose(p_num.reshape(3), ref.position, atol=1e-9)
        np.testing.assert_allclose(r_num, ref.rotation, atol=1e-9)


def test_casadi_works_on_mx(hand):
    sk = hand.symbolic()
    qm = ca.MX.sym("q", hand.nq)
    name = hand.pad_names[0]
    p, r = sk.pad_poses_expr(qm)[name]
    fun = ca.Function("f", [qm], [p])
    q = hand.random_configuration(5)
    np.testing.assert_allclose(
        np.array(fun(q)).reshape(3), hand.pad_pose(name, q).position, atol=1e-9
    )


@pytest.mark.parametrize("seed", range(4))
def test_casadi_jacobians_equal_finite_differences(hand, seed):
    sk = hand.symbolic()
    q = hand.random_configuration(seed + 20, margin=0.01)
    jac = sk.position_jacobians(q)
    h = 1e-6
    for k in range(hand.nq):
        dq = np.zeros(hand.nq)
        dq[k] = h
        a, b = sk.evaluate(q + dq), sk.evaluate(q - dq)
        for name in hand.pad_names:
            fd = (a[name].position - b[name].position) / (2 * h)
            np.testing.assert_allclose(jac[name][:, k], fd, atol=1e-8)
    # and against Pinocchio's analytic linear Jacobian
    kin = hand.pad_kinematics(q)
    for name in hand.pad_names:
        np.testing.assert_allclose(jac[name], kin.jacobians[name][:3], atol=1e-10)


def test_casadi_normal_jacobian_equals_angular_velocity_map(hand):
    """d z / dq = ω × z: casadi AD of the normal against Pinocchio's angular Jacobian."""
    sk = hand.symbolic()
    qs = ca.SX.sym("q", hand.nq)
    q = hand.random_configuration(33)
    kin = hand.pad_kinematics(q)
    for name, (_p, r) in sk.pad_poses_expr(qs).items():
        dz = np.array(ca.Function("dz", [qs], [ca.jacobian(r[:, 2], qs)])(q))
        z = kin.poses[name].normal
        jw = kin.jacobians[name][3:]
        np.testing.assert_allclose(
            dz, -np.array([[0, -z[2], z[1]], [z[2], 0, -z[0]], [-z[1], z[0], 0]]) @ jw, atol=1e-10
        )
