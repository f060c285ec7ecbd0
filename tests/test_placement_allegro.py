"""Placement with the Allegro hand: an index–thumb pinch on a bar across the fingers."""

from __future__ import annotations

import numpy as np
import pytest

from tactile_grasp.hand import Hand
from tactile_grasp.hand.errors import TorqueLimitError
from tactile_grasp.planning import CylinderSurface, PlacementOptimizer, PlacementProblem

TOL_DEG = 10.0  # rounded fingertips: the flat-pad normal may tilt 10 degrees


@pytest.fixture(scope="module")
def setup():
    hand = Hand.load("allegro_right")
    q = hand.home()
    start = {"joint_1.0": 0.9, "joint_2.0": 0.7, "joint_3.0": 0.5, "joint_12.0": 1.396}
    start.update({"joint_13.0": 0.0, "joint_14.0": 0.3, "joint_15.0": 0.3})
    for name, value in start.items():
        q[hand.joint_names.index(name)] = value
    opt = PlacementOptimizer(hand, pads=("index", "thumb"), normal_tolerance=np.deg2rad(TOL_DEG))
    t = np.eye(4)
    t[:3, :3] = np.column_stack([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])  # bar axis along y
    t[:3, 3] = [0.12, 0.03, -0.02]
    return hand, opt, q, t


@pytest.mark.parametrize("cog_s", [0.005, 0.01])
def test_allegro_pinch_reaches_cog(setup, cog_s):
    hand, opt, q, t = setup
    problem = PlacementProblem(CylinderSurface.centred(0.016, 0.12), t, [0.0, 0.0, cog_s], 1.0)
    res = opt.solve(problem, q)
    assert res.success, (res.status, res.binding)
    assert hand.within_limits(res.q)
    poses = hand.pad_poses(res.q)
    for name in res.pads:
        p_obj = t[:3, :3].T @ (poses[name].position - t[:3, 3])
        assert np.hypot(p_obj[0], p_obj[1]) == pytest.approx(0.016, abs=1e-6)
        inward = -np.array([p_obj[0], p_obj[1], 0.0]) / 0.016
        z_obj = t[:3, :3].T @ poses[name].normal
        assert np.degrees(np.arccos(np.clip(z_obj @ inward, -1, 1))) <= TOL_DEG + 1e-6
    assert res.cog_distance <= 1e-3
    assert res.grasp_centre_in_object[2] == pytest.approx(cog_s, abs=5e-4)
    # 1 N squeeze stays far below the 0.7 N m joint limits
    hand.check_torques(res.joint_torques)
    ratio = np.max(np.abs(res.joint_torques) / hand.torque_limits)
    assert res.torque_ratio == pytest.approx(ratio, rel=1e-12) and 0.0 < ratio < 1.0


def test_allegro_centre_follows_cog_monotonically(setup):
    hand, opt, q, t = setup
    surf = CylinderSurface.centred(0.016, 0.12)
    centres = []
    for cog_s in (-0.004, 0.0, 0.004, 0.008):
        res = opt.solve(PlacementProblem(surf, t, [0.0, 0.0, cog_s], 1.0), q)
        assert res.success
        centres.append(res.grasp_centre_in_object[2])
    assert np.all(np.diff(centres) > 0)


def test_a_grip_beyond_the_joints_shows_in_the_torque_ratio(setup):
    """The torque limits enter the objective only: a 1000 N grip (mN typed as N) is
    solved with ``success`` and 100-odd N m on 0.7 N m joints; ``torque_ratio`` says
    so, and it scales with the grip as the torque map is linear in it."""
    hand, opt, q, t = setup
    surface = CylinderSurface.centred(0.016, 0.12)
    small = opt.solve(PlacementProblem(surface, t, [0.0, 0.0, 0.005], 1.0), q)
    big = opt.solve(PlacementProblem(surface, t, [0.0, 0.0, 0.005], 1000.0), q)
    assert small.torque_ratio < 1.0 < big.torque_ratio
    assert big.torque_ratio == pytest.approx(
        np.max(np.abs(big.joint_torques) / hand.torque_limits), rel=1e-12
    )
    with pytest.raises(TorqueLimitError):
        hand.check_torques(big.joint_torques)
