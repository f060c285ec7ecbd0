"""Placement optimiser: the grasp centre moves onto a known COG on a bar-shaped object."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tactile_grasp._constants import MAX_PAD_OVERHANG
from tactile_grasp.exceptions import (
    InfeasibleError,
    InputError,
    NonFiniteError,
    OutOfRangeError,
    ShapeError,
    UnknownNameError,
)
from tactile_grasp.hand import Hand
from tactile_grasp.planning import (
    CylinderSurface,
    PlacementOptimizer,
    PlacementProblem,
    PlacementWeights,
    plan_placement,
)

# the bar's axis (object z) along the base x axis, 12 cm in front of the mount
R_BAR = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def _pose(rotation=R_BAR, centre=(0.0, 0.0, 0.12)):
    t = np.eye(4)
    t[:3, :3] = rotation
    t[:3, 3] = centre
    return t


@pytest.fixture(scope="module")
def gripper():
    return Hand.load("pinch_gripper")


@pytest.fixture(scope="module")
def optimizer(gripper):
    return PlacementOptimizer(gripper)


def _q_open(gripper, opening=0.04):
    q = gripper.home()
    q[6:] = opening / 2
    return q


def _check_geometry(hand, problem, res, tol=1e-6):
    """Independent checks from forward kinematics and the cylinder's geometry."""
    assert res.success, (res.status, res.binding, res.max_violation)
    assert hand.within_limits(res.q)
    t = problem.transform_object_to_hand
    poses = hand.pad_poses(res.q)
    r = problem.surface.radius
    for i, name in enumerate(res.pads):
        pose = poses[name]
        p_obj = t[:3, :3].T @ (pose.position - t[:3, 3])
        # the pad origin lies on the cylinder
        assert np.hypot(p_obj[0], p_obj[1]) == pytest.approx(r, abs=tol)
        np.testing.assert_allclose(p_obj, res.contact_points_in_object[i], atol=tol)
        # its outward normal presses along the inward surface normal (within 2 degrees)
        z_obj = t[:3, :3].T @ pose.normal
        inward = -np.array([p_obj[0], p_obj[1], 0.0]) / r
        assert np.degrees(np.arccos(np.clip(z_obj @ inward, -1, 1))) <= 2.0 + 1e-6
        np.testing.assert_allclose(res.contact_normals_in_object[i], inward, atol=1e-5)


@pytest.mark.parametrize("cog_s", [0.0, 0.03, -0.025])
def test_centre_moves_onto_cog(gripper, optimizer, cog_s):
    problem = PlacementProblem(
        CylinderSurface.centred(0.016, 0.12), _pose(), [0.0, 0.0, cog_s], grip_force=10.0
    )
    res = optimizer.solve(problem, _q_open(gripper))
    _check_geometry(gripper, problem, res)
    np.testing.assert_allclose(res.grasp_centre_in_object, [0.0, 0.0, cog_s], atol=1e-4)
    assert res.cog_distance <= 1e-4
    # an antipodal pinch across the 32 mm diameter
    p1, p2 = res.contact_points_in_object
    assert np.linalg.norm(p1 - p2) == pytest.approx(0.032, abs=1e-6)
    n1, n2 = res.contact_normals_in_object
    assert n1 @ n2 == pytest.approx(-1.0, abs=1e-6)
    assert res.q[6] + res.q[7] == pytest.approx(0.032, abs=1e-5)  # the finger stroke
    # squeeze 10 N per pad: each finger pushes with -10 N, the wrist carries nothing
    np.testing.assert_allclose(res.joint_torques[6:], -10.0, atol=1e-3)
    np.testing.assert_allclose(res.joint_torques[:6], 0.0, atol=1e-3)
    # the fingers' 40 N continuous limit: 10 / 40 of it (the stage and wrist carry ~0)
    assert res.torque_ratio == pytest.approx(10.0 / 40.0, abs=1e-4)
    np.testing.assert_allclose(res.force_shares, 1.0, atol=1e-6)
    assert np.linalg.norm(res.net_wrench) <= 1e-4


def test_replan_follows_moving_cog_warm(gripper):
    opt = PlacementOptimizer(gripper)
    surf = CylinderSurface.centred(0.016, 0.12)
    q = _q_open(gripper)
    for cog_s in [0.0, 0.01, 0.02, 0.035, 0.03]:
        problem = PlacementProblem(surf, _pose(), [0.0, 0.0, cog_s])
        res = opt.solve(problem, q)
        _check_geometry(gripper, problem, res)
        assert res.grasp_centre_in_object[2] == pytest.approx(cog_s, abs=1e-4)
        q = res.q


@pytest.mark.parametrize("off_axis", [[0.0023, 0.0, 0.0], [0.0, 0.0023, 0.0]])
def test_off_axis_cog_keeps_the_antipodal_pinch(gripper, off_axis):
    """An L-key's COG 2.3 mm off the handle axis: the pads stay antipodal, the centre
    reaches the COG along the axis, and the wrist does not move for the unreachable
    radial part (before: contacts 4 deg from antipodal at the normal tolerance and, with
    the offset along the closing direction, a -1.49 rad roll and 0.10 m of wrist travel
    for a 0.35 mm shorter centre distance)."""
    opt = PlacementOptimizer(gripper)
    surf = CylinderSurface.centred(0.01, 0.2)
    cog = np.array(off_axis) + [0.0, 0.0, 0.02]
    problem = PlacementProblem(surf, _pose(centre=(0.0, 0.0, 0.11)), cog)
    q0 = _q_open(gripper, 0.02)
    res = opt.solve(problem, q0)
    _check_geometry(gripper, problem, res)
    opt.reset_warm_start()
    on_axis = opt.solve(
        PlacementProblem(surf, problem.transform_object_to_hand, cog * [0, 0, 1]), q0
    )
    n1, n2 = res.contact_normals_in_object
    assert n1 @ n2 == pytest.approx(-1.0, abs=1e-8)
    assert np.linalg.norm(res.net_wrench) <= 1e-4
    assert res.grasp_centre_in_object[2] == pytest.approx(0.02, abs=1e-6)
    np.testing.assert_allclose(res.grasp_centre_in_object[:2], 0.0, atol=1e-6)
    assert res.cog_distance == pytest.approx(0.0023, abs=1e-6)  # the radial part, left
    # the same hand configuration as for the COG on the axis: no wrist motion for it
    np.testing.assert_allclose(res.q, on_axis.q, atol=1e-5)


def test_cog_beyond_handle_stops_at_the_end(gripper, optimizer):
    """A COG past the graspable length: the centre stops at s_max minus the pad inset."""
    surf = CylinderSurface(0.016, -0.04, 0.04)
    problem = PlacementProblem(surf, _pose(), [0.0, 0.0, 0.07])
    res = optimizer.solve(problem, _q_open(gripper))
    _check_geometry(gripper, problem, res)
    # the pad reaches MAX_PAD_OVERHANG past the surface's end, no farther
    inset = 0.5 * max(gripper.pad("left").size) - MAX_PAD_OVERHANG
    assert res.grasp_centre_in_object[2] == pytest.approx(0.04 - inset, abs=1e-5)
    assert res.cog_distance == pytest.approx(0.03 + inset, abs=1e-5)


def test_cog_at_the_end_keeps_the_pads_on_the_handle(gripper, optimizer):
    """COG at the handle's end (s = 0.1 m): the pad centres stop half a pad less the
    2 mm allowance (6 mm) inside, so the pad reaches MAX_PAD_OVERHANG past the end, where
    PinchWorld.place starts to warn (before: the inset was half of half the diagonal,
    5.66 mm, and the pad reached 2.34 mm past the end)."""
    from tactile_grasp.sim.world import OVERHANG_WARN

    surf = CylinderSurface.centred(0.01, 0.2)
    problem = PlacementProblem(surf, _pose(centre=(0.0, 0.0, 0.11)), [0.0, 0.0, 0.1])
    res = optimizer.solve(problem, _q_open(gripper, 0.02))
    _check_geometry(gripper, problem, res)
    half = 0.5 * max(gripper.pad("left").size)
    np.testing.assert_allclose(res.surface_coords[:, 0], 0.1 - half + OVERHANG_WARN, atol=1e-7)
    reach = res.surface_coords[:, 0].max() + half - surf.s_max
    assert reach <= OVERHANG_WARN + 1e-7


def test_surface_shorter_than_the_pad_is_refused(gripper, optimizer):
    """A 5 mm handle under 16 mm pads: InfeasibleError, not a pinch whose pads reach
    5.5 mm past both ends (the old 0.25 * length fallback inset); a handle as long as
    the pad less the allowance at both ends leaves one place, its middle; the tool
    task's screwdriver (15.6 mm about the COG) is planned."""
    q = _q_open(gripper, 0.02)
    short = PlacementProblem(CylinderSurface.centred(0.01, 0.005), _pose(), [0.0, 0.0, 0.0])
    with pytest.raises(InfeasibleError, match="shorter than the pads") as info:
        optimizer.solve(short, q)
    assert info.value.reason == "surface shorter than the pad"
    side = max(gripper.pad("left").size) - 2 * MAX_PAD_OVERHANG
    exact = PlacementProblem(CylinderSurface.centred(0.01, side), _pose(), [0.0, 0.0, 0.003])
    res = optimizer.solve(exact, q)
    _check_geometry(gripper, exact, res)
    np.testing.assert_allclose(res.surface_coords[:, 0], 0.0, atol=1e-7)


@pytest.mark.parametrize("seed", range(4))
def test_tilted_bars(gripper, optimizer, seed):
    rng = np.random.default_rng(seed)
    rot = Rotation.from_rotvec(rng.normal(size=3) * 0.35).as_matrix() @ R_BAR
    centre = np.array([0.0, 0.0, 0.12]) + rng.uniform(-0.03, 0.03, size=3)
    cog = [0.0, 0.0, rng.uniform(-0.03, 0.03)]
    problem = PlacementProblem(CylinderSurface.centred(0.016, 0.12), _pose(rot, centre), cog)
    res = optimizer.solve(problem, _q_open(gripper))
    _check_geometry(gripper, problem, res)
    assert res.cog_distance <= 1e-4


@pytest.mark.parametrize("radius", [0.0025, 0.02])
def test_hex_key_and_thick_handle(gripper, radius):
    """5 mm hex key and 40 mm handle: both inside the 0-60 mm stroke."""
    problem = PlacementProblem(CylinderSurface.centred(radius, 0.08), _pose(), [0.0, 0.0, 0.01])
    res = plan_placement(gripper, problem, _q_open(gripper))
    _check_geometry(gripper, problem, res)
    assert res.q[6] + res.q[7] == pytest.approx(2 * radius, abs=1e-5)
    assert res.cog_distance <= 1e-4


def test_epsilon_of_the_planned_pinch(gripper, optimizer):
    """Point pinch: no force closure (ε = 0, torsion about the pinch axis is free); soft
    fingers close it, and ε is larger with the grasp at the COG than 30 mm away."""
    grasp = pytest.importorskip("tactile_grasp.grasp")
    surf = CylinderSurface.centred(0.016, 0.12)
    res = optimizer.solve(PlacementProblem(surf, _pose(), [0.0, 0.0, 0.02]), _q_open(gripper))
    assert res.epsilon(mu=0.5) == pytest.approx(0.0, abs=1e-9)
    soft = res.contacts(mu=0.5, model="soft", torsion_coefficient=0.002)
    np.testing.assert_allclose(sum(c.position for c in soft) / 2, 0.0, atol=1e-4)
    eps_at_cog = grasp.ferrari_canny(soft, torque_scale=0.01)
    off = [grasp.Contact(c.position + [0.0, 0.0, 0.03], c.normal, 0.5, "soft", 0.002) for c in soft]
    eps_off = grasp.ferrari_canny(off, torque_scale=0.01)
    assert eps_at_cog > 0.0
    assert eps_off < eps_at_cog
    # PlacementResult.epsilon with the soft model: the normal-bound set of the same pads
    nb = grasp.ferrari_canny(soft, 8, 0.01, "normal_bound")
    eps_soft = res.epsilon(mu=0.5, model="soft", torsion_coefficient=0.002)
    assert eps_soft == pytest.approx(nb, rel=1e-12) and eps_soft > 0.0


def test_handle_too_thick_is_infeasible(gripper, optimizer):
    """A 70 mm bar does not fit the 60 mm stroke: failure, named binding constraint."""
    problem = PlacementProblem(CylinderSurface.centred(0.035, 0.12), _pose(), [0.0, 0.0, 0.0])
    res = optimizer.solve(problem, _q_open(gripper))
    assert not res.success
    with pytest.raises(InfeasibleError) as err:
        res.raise_if_failed()
    assert err.value.reason == res.binding and res.binding


def test_out_of_reach_is_infeasible(gripper):
    opt = PlacementOptimizer(gripper)
    problem = PlacementProblem(
        CylinderSurface.centred(0.016, 0.12), _pose(centre=(0.0, 0.0, 0.6)), [0.0, 0.0, 0.0]
    )
    res = opt.solve(problem, _q_open(gripper))
    assert not res.success
    assert res.max_violation > 0.1  # the stage ends 0.35 m short
    assert "surface" in res.binding


def test_build_nlp_for_inspection(optimizer):
    nlp = optimizer.build_nlp()
    assert nlp["g"].shape[0] == len(nlp["g_names"]) == len(nlp["lbg"]) == len(nlp["ubg"])
    # 3 + 1 per pad, one clearance pair, one share sum
    assert len(nlp["g_names"]) == 2 * 4 + 1 + 1
    assert nlp["x"].shape[0] == 8 + 3 * 2


@pytest.mark.parametrize(
    ("kwargs", "argument", "error"),
    [
        ({"s_min": "-0.1"}, "s_min", InputError),  # text
        ({"s_min": False, "s_max": True}, "s_min", InputError),  # bools
        ({"s_min": np.nan}, "s_min", NonFiniteError),  # named itself, not s_max
        ({"s_min": [-0.1]}, "s_min", InputError),  # was a raw TypeError
        ({"s_min": -np.inf, "s_max": np.inf}, "s_min", NonFiniteError),
        ({"s_max": np.nan}, "s_max", NonFiniteError),
        ({"s_min": -100.0}, "s_min", OutOfRangeError),  # -100 mm typed as m
        ({"s_max": 100.0}, "s_max", OutOfRangeError),
        ({"radius": 10.0}, "radius", OutOfRangeError),  # 10 mm typed as m
        ({"radius": True}, "radius", InputError),
    ],
)
def test_cylinder_surface_inputs(kwargs, argument, error):
    args = {"radius": 0.01, "s_min": -0.1, "s_max": 0.1, **kwargs}
    with pytest.raises(error) as info:
        CylinderSurface(**args)
    assert info.value.argument == argument
    assert "expected" in str(info.value)


def test_cylinder_surface_bounds_accepted():
    s = CylinderSurface(np.float64(0.1), -1.0, 1.0)  # the bounds themselves, numpy floats
    assert (type(s.radius), s.radius, s.s_min, s.s_max) == (float, pytest.approx(0.1), -1.0, 1.0)
    assert CylinderSurface.centred(0.01, 0.2) == CylinderSurface(0.01, -0.1, 0.1)


def test_input_errors(gripper, optimizer):
    surf = CylinderSurface.centred(0.016, 0.12)
    with pytest.raises(InputError):
        CylinderSurface(0.01, 0.05, 0.0)
    with pytest.raises(InputError):
        CylinderSurface.centred(-0.01, 0.1)
    with pytest.raises(InputError):
        PlacementProblem(surf, np.diag([1.0, 1.0, -1.0, 1.0]), [0, 0, 0])
    with pytest.raises(ShapeError):
        PlacementProblem(surf, np.eye(4), [0, 0])
    with pytest.raises(InputError):
        PlacementProblem(surf, np.eye(4), [0, 0, 0], grip_force=0.0)
    with pytest.raises(InputError):
        PlacementOptimizer(gripper, pads=["left"])
    with pytest.raises(UnknownNameError):
        PlacementOptimizer(gripper, pads=["left", "thumb"])
    with pytest.raises(UnknownNameError):
        PlacementWeights(align_axis="z")
    with pytest.raises(ShapeError):
        optimizer.solve(PlacementProblem(surf, _pose(), [0, 0, 0]), np.zeros(3))
    # a COG 30 (mm typed as m) from the handle, a configuration in degrees: refused
    with pytest.raises(InputError, match=r"cog_in_object=.*within 1 m .*in mm\?"):
        PlacementProblem(surf, _pose(), [0.0, 0.0, 30.0])
    PlacementProblem(surf, _pose(), [0.0, 0.0, 0.2])  # beyond the handle's end: fine
    q = gripper.home()
    q[3] = 90.0
    with pytest.raises(InputError, match=r"q0\[3\].*limits"):
        optimizer.solve(PlacementProblem(surf, _pose(), [0, 0, 0]), q)


@pytest.mark.parametrize("opening", [0.0, 0.005, 0.03])
def test_pad_pad_clearance_constraint_is_the_sphere_distance(gripper, optimizer, opening):
    """Facing pads `opening` apart: finger spheres of radius ρ behind each pad are
    2ρ + opening apart, so the scaled constraint reads ((2ρ + d) / 2ρ)²."""
    import casadi as ca

    nlp = optimizer.build_nlp()
    row = nlp["g_names"].index("pad-pad clearance left/right")
    g = ca.Function("g", [nlp["x"], nlp["p"]], [nlp["g"][row]])
    q = gripper.home()
    q[6:] = opening / 2
    x = np.concatenate([q, np.zeros(4), np.ones(2)])
    p = np.concatenate([np.eye(3).reshape(-1), np.zeros(3), np.zeros(3), q, [5.0, 0.016]])
    rho = gripper.pad("left").half_diagonal
    assert float(g(x, p)) == pytest.approx(((2 * rho + opening) / (2 * rho)) ** 2, rel=1e-12)
    assert nlp["lbg"][row] == 1.0


def test_plan_placement_does_not_depend_on_earlier_calls(gripper):
    """Each call starts the solver cold: the same problem gives the same bits after
    another problem was solved (a kept warm start changed them)."""
    a = PlacementProblem(CylinderSurface.centred(0.0025, 0.08), _pose(), [0.0, 0.0, 0.01])
    b = PlacementProblem(CylinderSurface.centred(0.02, 0.08), _pose(), [0.0, 0.0, -0.02])
    first = plan_placement(gripper, a, _q_open(gripper)).q.copy()
    plan_placement(gripper, b, _q_open(gripper))
    np.testing.assert_array_equal(plan_placement(gripper, a, _q_open(gripper)).q, first)


def test_object_pose_in_mm_is_refused(gripper, optimizer):
    """The bar 120 mm in front of the mount typed as 120 (m): it was accepted and IPOPT
    reported 'left on surface (y)' violated by 119.7 m; now the pose is refused, naming
    the argument and the distance. 0.6 m (out of the stage's reach) is still solved
    and reported infeasible (test_out_of_reach_is_infeasible)."""
    surf = CylinderSurface.centred(0.016, 0.12)
    with pytest.raises(
        OutOfRangeError,
        match=r"transform_object_to_hand translation=\[0\.0, 0\.0, 120\.0\]: expected a point "
        r"in m within 1 m of the hand base frame's origin .*given in mm\? 120 mm = 0\.12 m",
    ):
        PlacementProblem(surf, _pose(centre=(0.0, 0.0, 120.0)), [0.0, 0.0, 0.0])
    res = optimizer.solve(PlacementProblem(surf, _pose(), [0.0, 0.0, 0.0]), _q_open(gripper))
    assert res.success and res.cog_distance <= 1e-4  # 0.12 m: the same bar, solved


def test_a_grip_force_in_mn_is_refused():
    """As tasks refuse ``grip_max`` above 1000 N: a grip in mN (5000 for 5 N) planned
    with 1000-fold joint torques, ``success`` and all."""
    surface = CylinderSurface.centred(0.016, 0.12)
    with pytest.raises(
        OutOfRangeError, match=r"grip_force=5000.0: expected a grip force in N up to 1000.*mN\?"
    ):
        PlacementProblem(surface, _pose(), [0.0, 0.0, 0.0], grip_force=5000.0)
    assert (
        PlacementProblem(surface, _pose(), [0.0, 0.0, 0.0], grip_force=1000.0).grip_force == 1000.0
    )
