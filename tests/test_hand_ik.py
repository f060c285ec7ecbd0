"""Inverse kinematics: round trips on reachable targets, limits, unreachable targets."""

from __future__ import annotations

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError, UnknownNameError
from tactile_grasp.hand import Hand, IKTarget, solve_ik

POS_TOL = 1e-4  # 0.1 mm (the requirement)
ANG_TOL = np.deg2rad(1.0)  # 1 degree


@pytest.fixture(scope="module")
def allegro():
    return Hand.load("allegro_right")


@pytest.fixture(scope="module")
def gripper():
    return Hand.load("pinch_gripper")


def _check_result(hand, res, targets):
    assert res.converged, res
    assert hand.within_limits(res.q)
    poses = hand.pad_poses(res.q)
    for t in targets:
        # errors recomputed independently from forward kinematics
        assert np.linalg.norm(poses[t.pad].position - t.position) <= POS_TOL
        assert res.position_errors[t.pad] <= POS_TOL
        if t.normal is not None:
            ang = np.arccos(np.clip(poses[t.pad].normal @ t.normal, -1, 1))
            assert ang <= ANG_TOL
            assert res.angle_errors[t.pad] == pytest.approx(ang, abs=1e-6)


@pytest.mark.parametrize("seed", range(6))
def test_allegro_round_trip_positions_and_normals(allegro, seed):
    q_true = allegro.random_configuration(seed, margin=0.02)
    poses = allegro.pad_poses(q_true)
    targets = [IKTarget(n, p.position, p.normal) for n, p in poses.items()]
    res = allegro.solve_ik(targets)
    _check_result(allegro, res, targets)


@pytest.mark.parametrize("seed", range(6))
def test_gripper_round_trip(gripper, seed):
    q_true = gripper.random_configuration(100 + seed, margin=0.02)
    poses = gripper.pad_poses(q_true)
    targets = [IKTarget(n, p.position, p.normal) for n, p in poses.items()]
    res = solve_ik(gripper, targets)
    _check_result(gripper, res, targets)


def test_position_only_subset(allegro):
    q_true = allegro.random_configuration(42, margin=0.02)
    p = allegro.pad_pose("thumb", q_true).position
    res = allegro.solve_ik({"thumb": p})
    _check_result(allegro, res, [IKTarget("thumb", p)])
    assert res.angle_errors["thumb"] == 0.0


def test_gripper_pinch_of_a_handle(gripper):
    """Pinch a 32 mm handle lying along x at (0.03, 0.02, 0.12): pads at ±16 mm, facing in."""
    centre = np.array([0.03, 0.02, 0.12])
    targets = [
        IKTarget("left", centre + [0, 0.016, 0], normal=[0, -1, 0]),
        IKTarget("right", centre - [0, 0.016, 0], normal=[0, 1, 0]),
    ]
    res = gripper.solve_ik(targets)
    _check_result(gripper, res, targets)
    assert res.q[6] + res.q[7] == pytest.approx(0.032, abs=2e-4)


def test_unreachable_reports_distance_left(gripper):
    """Pads 80 mm apart: the stroke ends at 60 mm, so 20 mm are left over the two pads."""
    targets = [
        IKTarget("left", [0.0, 0.04, 0.105], normal=[0, -1, 0]),
        IKTarget("right", [0.0, -0.04, 0.105], normal=[0, 1, 0]),
    ]
    res = gripper.solve_ik(targets, restarts=1)
    assert not res.converged
    assert res.status in ("stalled", "max_iterations")
    assert gripper.within_limits(res.q)
    np.testing.assert_allclose(res.q[6:], 0.030, atol=1e-6)  # both fingers wide open
    total_left = res.position_errors["left"] + res.position_errors["right"]
    assert total_left == pytest.approx(0.020, abs=2e-4)


def test_unreachable_far_point(allegro):
    far = np.array([0.5, 0.0, 0.0])
    res = allegro.solve_ik([IKTarget("index", far)], restarts=1)
    assert not res.converged
    d = np.linalg.norm(allegro.pad_pose("index", res.q).position - far)
    assert res.position_errors["index"] == pytest.approx(d, abs=1e-12)
    assert d > 0.3


def test_joint_limits_respected_on_limit_target(allegro):
    """A target only reachable beyond joint limits: q stays inside them."""
    q = allegro.home()
    q[1] = allegro.upper_limits[1] + 0.4  # beyond the limit
    import pinocchio as pin

    pin.framesForwardKinematics(allegro.model, allegro.data, q)
    p = np.array(allegro.data.oMf[allegro.pad_frame_id("index")].translation)
    res = allegro.solve_ik([IKTarget("index", p)], restarts=0)
    assert allegro.within_limits(res.q)


def test_ik_input_errors(gripper):
    with pytest.raises(UnknownNameError):
        gripper.solve_ik([IKTarget("thumb", [0, 0, 0.1])])
    with pytest.raises(InputError):
        IKTarget("left", [0, 0, 0.1], normal=[0, 0, 2.0])
    with pytest.raises(InputError):
        gripper.solve_ik([])
    with pytest.raises(InputError):
        gripper.solve_ik([IKTarget("left", [0, 0, 0.1]), IKTarget("left", [0, 0, 0.2])])
    with pytest.raises(InputError):
        gripper.solve_ik([IKTarget("left", [0, 0, 0.1])], q0=np.zeros(3))


def test_ik_refuses_a_start_beyond_the_joint_limits(gripper):
    """A q0 in degrees (30 for 30 deg) is refused as PlacementOptimizer.solve refuses
    it, not clipped into the limits and reported converged from there."""
    target = {"left": gripper.pad_pose("left", gripper.home()).position}
    with pytest.raises(InputError, match=r"q0\[\d\]=30.0: expected joint '.*' within its limits"):
        gripper.solve_ik(target, q0=np.full(gripper.nq, 30.0))
    q = gripper.home()
    k = gripper.joint_names.index("left_finger")
    q[k] = gripper.upper_limits[k] + 5e-7  # within check_q_limits' tolerance: clipped
    res = gripper.solve_ik(target, q0=q)
    assert res.converged and gripper.within_limits(res.q)


@pytest.mark.parametrize("solver", ["daqp", "clarabel"])
def test_ik_backends(gripper, solver):
    import qpsolvers

    if solver not in qpsolvers.available_solvers:
        pytest.skip(f"{solver} not installed")
    poses = gripper.pad_poses(gripper.random_configuration(77, margin=0.02))
    targets = [IKTarget(n, p.position, p.normal) for n, p in poses.items()]
    res = gripper.solve_ik(targets, solver=solver)
    _check_result(gripper, res, targets)


@pytest.mark.parametrize(
    "option",
    [
        {"restarts": -1},
        {"restarts": 1.5},
        {"max_iterations": 0},
        {"damping": -1.0},
        {"max_step_revolute": -0.1},
        {"max_step_prismatic": 0.0},
        {"seed": -1},
    ],
)
def test_ik_options_are_checked(gripper, option):
    name = next(iter(option))
    with pytest.raises(InputError, match=name):
        solve_ik(gripper, {"left": [0.0, 0.0, 0.1]}, **option)


def test_ik_target_in_mm_is_refused(allegro):
    """A target typed in mm (the index pad's home position x 1000) is refused, naming the
    argument and the metre reading, not solved to converged=False about 0.2 m x 1000 off."""
    p = allegro.pad_pose("index", allegro.home()).position
    with pytest.raises(InputError, match=r"position=.*within 1 m of the hand base.*given in mm\?"):
        IKTarget("index", 1000.0 * p)
    with pytest.raises(InputError, match="position"):
        allegro.solve_ik({"index": 1000.0 * p})
    # the metre reading of the same point is taken and solved
    res = allegro.solve_ik({"index": p}, restarts=0)
    assert res.converged and res.max_position_error <= 1e-5


def test_a_restart_within_the_tolerances_is_returned_over_a_cheaper_miss(allegro):
    """The index finger's 4 joints cannot hold a position and a normal (5 constraints)
    exactly: a normal tilted 0.8 mrad off the reachable ones has a weighted
    least-squares optimum (angle_scale 0.1 m/rad) 31 um from the point, outside the
    10 um tolerance, where the home run stalls. The first restart starts at a pose
    exactly on the point with the normal 0.8 mrad (< 1 mrad) off: within both
    tolerances, though its weighted residual is larger. That run is the answer;
    the cheaper miss was returned, converged=False."""
    seed = 0
    q_r = allegro.random_configuration(np.random.default_rng(seed), margin=0.05)
    kin = allegro.pad_kinematics(q_r)
    pose, jac = kin.poses["index"], kin.jacobians["index"]
    idx = [allegro.joint_names.index(f"joint_{k}.0") for k in range(4)]
    self_motion = np.linalg.svd(jac[:3, idx])[2][-1]  # moves the joints, not the pad
    dz = np.cross(jac[3:, idx] @ self_motion, pose.normal)  # the normal it turns
    u = np.cross(pose.normal, dz)
    u /= np.linalg.norm(u)  # a tilt no configuration at this point reaches
    ang = 0.8e-3
    target = IKTarget("index", pose.position, np.cos(ang) * pose.normal + np.sin(ang) * u)
    miss = allegro.solve_ik([target], restarts=0, seed=seed, angle_scale=0.1)
    assert miss.status == "stalled" and miss.position_errors["index"] > 2e-5
    res = allegro.solve_ik([target], restarts=4, seed=seed, angle_scale=0.1)
    assert res.converged and res.status == "converged" and res.restarts == 1
    np.testing.assert_array_equal(res.q, q_r)
    assert res.position_errors["index"] == pytest.approx(0.0, abs=1e-12)
    assert res.angle_errors["index"] == pytest.approx(ang, rel=1e-6)
