"""The quasi-static pinch world: equilibrium, pivot, slide/drop, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError, OutOfRangeError, UnknownNameError
from tactile_grasp.hand import Hand
from tactile_grasp.sim.world import PinchWorld, rotation_about


@pytest.fixture(scope="module")
def hand():
    return Hand.load("pinch_gripper")


def _pad_loads(world, ws):
    """Sum of the loads the object applies to the pads (hand frame) and their moment
    about the grasp centre along the pinch axis, from the frames' ground truth."""
    poses = world.hand.pad_poses(world.q)
    f_sum = np.zeros(3)
    m_e = 0.0
    e = world.pinch_axis()
    for pad, truth in ws.truth.items():
        rot = poses[pad].rotation
        fx, fy, fn = truth.held_force
        f_sum += rot @ np.array([fx, fy, -fn])
        m_e += truth.held_torsion * float(rot[:, 2] @ e)
    return f_sum, m_e


def test_rotation_about_is_rodrigues():
    r = rotation_about([0.0, 0.0, 2.0], math.pi / 2)
    np.testing.assert_allclose(r @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-15)


def test_held_tool_is_in_equilibrium(hand):
    """The pads carry the weight, and its moment m g d cos(tilt) about the pinch axis."""
    world = PinchWorld(hand, "hex_key", seed=0)
    tilt = np.deg2rad(12.0)
    world.place(-0.02, tilt)
    assert world.in_grasp
    assert world.cog_offset() == pytest.approx(0.02, abs=1e-12)
    ws = world.step(4.0, support=0.0)
    assert not (ws.pivoted or ws.slipped or ws.dropped)
    f_sum, m_e = _pad_loads(world, ws)
    w = world.mass * world.gravity
    np.testing.assert_allclose(
        f_sum - (f_sum @ world.pinch_axis()) * world.pinch_axis(), w, atol=1e-6
    )
    # gravity's moment about the pinch axis through the grasp centre
    r = world.cog_in_hand() - world.grasp_centre()
    expected = float(np.cross(r, w) @ world.pinch_axis())
    assert abs(expected) == pytest.approx(world.mass * 9.80665 * 0.02 * math.cos(tilt), rel=0.02)
    assert m_e == pytest.approx(expected, rel=1e-3)
    # squeeze: each pad's normal force is the grip
    assert ws.normal_forces == {"left": pytest.approx(4.0), "right": pytest.approx(4.0)}


def test_support_carries_the_weight_before_the_lift(hand):
    world = PinchWorld(hand, "screwdriver", seed=0)
    world.place(-0.01, 0.0)
    ws = world.step(3.0, support=1.0)
    f_sum, m_e = _pad_loads(world, ws)
    assert np.linalg.norm(f_sum - (f_sum @ world.pinch_axis()) * world.pinch_axis()) < 1e-9
    assert abs(m_e) < 1e-12


def test_off_centre_tool_pivots_toward_hanging(hand):
    """Too little grip for gravity's torque: the tool turns about the pinch axis until
    torsional friction holds it, and its COG moves under the grasp point."""
    world = PinchWorld(hand, "screwdriver", seed=0)
    world.place(-0.035, 0.0)
    r0 = world.cog_in_hand() - world.grasp_centre()
    g = world.gravity / np.linalg.norm(world.gravity)
    horizontal0 = np.linalg.norm(r0 - (r0 @ g) * g)
    ws = world.step(2.0, support=0.0)
    assert ws.pivoted and not ws.dropped
    assert abs(ws.pivot_angle) > np.deg2rad(1.0)
    r1 = world.cog_in_hand() - world.grasp_centre()
    horizontal1 = np.linalg.norm(r1 - (r1 @ g) * g)
    assert horizontal1 < horizontal0  # the lever arm of gravity shrank
    assert r1 @ g > 0.3 * np.linalg.norm(r1)  # the COG went down, under the grasp point
    assert np.linalg.norm(r1) == pytest.approx(np.linalg.norm(r0), rel=1e-9)  # rigid
    # after the pivot the grasp holds: the next step neither pivots nor slips
    ws2 = world.step(2.0)
    assert not (ws2.pivoted or ws2.slipped or ws2.dropped)
    assert world.pivots == 1


@pytest.mark.parametrize(("name", "offset", "tilt", "grip"), [("hex_key", 0.02, 0.0, 0.5),
    ("hex_key", -0.02, 0.2, 0.5), ("screwdriver", -0.03, -0.3, 1.0),
    ("screwdriver", -0.01, 0.3, 1.0), ("star_key", 0.02, -0.2, 0.5)])  # fmt: skip
def test_a_pivot_lowers_the_cog(hand, name, offset, tilt, grip):
    # either side of the COG, tilted either way: the tool turns with gravity's moment
    world = PinchWorld(hand, name, seed=0)
    world.place(offset, tilt)
    g = world.gravity / np.linalg.norm(world.gravity)
    r0 = world.cog_in_hand() - world.grasp_centre()
    e = world.pinch_axis()
    moment = float(np.cross(r0, g) @ e)
    ws = world.step(grip, support=0.0)
    assert ws.pivoted
    r1 = world.cog_in_hand() - world.grasp_centre()
    assert r1 @ g > r0 @ g + 1e-3  # at least 1 mm lower
    assert np.sign(ws.pivot_angle) == np.sign(moment)


def test_grip_on_the_cog_does_not_pivot(hand):
    world = PinchWorld(hand, "screwdriver", seed=0)
    world.place(-0.0005, 0.0)
    ws = world.step(2.0, support=0.0)
    assert not ws.pivoted


def test_too_little_friction_drops_the_tool(hand):
    """Weight beyond 2 mu N: the tool slides out (drop), the pads read no contact."""
    world = PinchWorld(hand, "screwdriver", seed=0, mu_scale=0.05)
    world.place(-0.005, 0.0)
    mu = world.mu
    grip = 0.8 * world.mass * 9.80665 / (2 * mu)  # 80 % of what friction needs
    ws = world.step(grip, support=0.0)
    assert ws.dropped and world.dropped and not world.in_grasp
    ws2 = world.step(grip)
    assert all(np.nansum(f.forces[..., 2]) < 0.05 for f in ws2.frames.values())
    # with 20 % more than needed it holds
    world = PinchWorld(hand, "screwdriver", seed=0, mu_scale=0.05)
    world.place(-0.0, 0.0)
    ws = world.step(1.25 * world.mass * 9.80665 / (2 * mu), support=0.0)
    assert not ws.dropped


def test_regrasp_execution_error_is_seeded(hand):
    errs = []
    for seed in range(40):
        world = PinchWorld(hand, "hex_key", seed=seed)
        world.place(-0.02, 0.0)
        q = world.q.copy()
        q[0] += 0.01
        errs.append(world.regrasp(q)["execution_error"])
        assert world.in_grasp
    errs = np.array(errs)
    assert np.std(errs) == pytest.approx(2e-4, rel=0.25)
    a = PinchWorld(hand, "hex_key", seed=7)
    b = PinchWorld(hand, "hex_key", seed=7)
    for w in (a, b):
        w.place(-0.02, 0.1)
    np.testing.assert_array_equal(
        a.regrasp(a.q)["execution_error"], b.regrasp(b.q)["execution_error"]
    )


def test_default_faults_drop_frames_deterministically(hand):
    def frames(seed):
        w = PinchWorld(hand, "hex_key", faults="default", seed=seed)
        w.place(-0.01, 0.0)
        w.calibrate(seed)
        out = []
        for _ in range(60):
            ws = w.step(3.0, support=0.0)
            out.append([None if f is None else f.forces for f in ws.frames.values()])
        return out

    a, b = frames(3), frames(3)
    dropped = sum(f is None for pair in a for f in pair)
    assert 1 <= dropped <= 15  # 1 in 20 of 120 frames
    for pa, pb in zip(a, b):
        for fa, fb in zip(pa, pb):
            assert (fa is None) == (fb is None)
            if fa is not None:
                np.testing.assert_array_equal(fa, fb)


def test_bad_world_arguments(hand):
    with pytest.raises(InputError):
        PinchWorld(hand, "hex_key", mass_scale=-1.0)
    with pytest.raises(InputError):
        PinchWorld(hand, "hex_key", faults="awful")
    with pytest.raises(InputError):
        PinchWorld(Hand.load("allegro_right"), "hex_key")
    with pytest.raises(InputError, match="seed=-1: expected a non-negative integer"):
        PinchWorld(hand, "hex_key", seed=-1)
    world = PinchWorld(hand, "hex_key")
    # the hex key's long arm spans about -51..+29 mm from the COG: a grasp beyond it
    # would leave both pads reading 0 N
    with pytest.raises(
        InputError, match=r"offset=1.0: expected an offset in \[-0.05073, 0.02927\] m"
    ):
        world.place(1.0, 0.1)
    with pytest.raises(InputError, match="offset"):
        world.place(-0.052, 0.0)
    with pytest.raises(InputError, match="tilt"):
        world.place(-0.01, float("nan"))
    world.place(-0.01, 0.0)
    with pytest.raises(InputError):
        world.step(-1.0)


@pytest.mark.parametrize("name", ["button_rect", "knob_eccentric", "spanner"])
def test_pinch_world_names_the_tools_it_can_hold(hand, name):
    """PinchWorld(hand, 'button_rect').place(0, 0) failed inside the cap geometry with
    a pose error; the constructor now refuses a name that is not a catalogue tool."""
    with pytest.raises(UnknownNameError) as info:
        PinchWorld(hand, name)
    assert str(info.value) == (
        f"object_name={name!r}: expected one of hex_key, screwdriver, star_key"
    )


@pytest.mark.parametrize("tilt", [20.0, -7.0, 0.5 * math.pi, -math.pi])
def test_place_refuses_a_tilt_at_or_beyond_a_right_angle(hand, tilt):
    """place(offset, tilt=20) (degrees for radians) placed the tool 20 rad about the
    pinch axis without a word."""
    world = PinchWorld(hand, "hex_key")
    with pytest.raises(OutOfRangeError) as info:
        world.place(-0.01, tilt)
    msg = str(info.value)
    assert msg.startswith(f"tilt={tilt!r}: expected a tilt of the tool axis from the horizontal")
    assert "in (-pi/2, pi/2) rad" in msg
    if 0.5 * math.pi < abs(tilt) < 90.0:  # at +-pi/2 the value is no degree slip
        assert f"in degrees? {tilt:g} deg = {math.radians(tilt):.4g} rad" in msg
    world.place(-0.01, np.deg2rad(20.0))  # the trials' range, in radians
    assert world.in_grasp


def test_a_configuration_beyond_the_joint_limits_is_refused():
    """A target of 100 (m or rad) is no configuration: refused by joint, not clipped."""

    hand = Hand.load("pinch_gripper")
    world = PinchWorld(hand, "hex_key", seed=0)
    world.place(-0.025, 0.1)
    q = world.q.copy()
    q[0] = 100.0
    with pytest.raises(InputError, match=r"q_target\[0\].*limits"):
        world.regrasp(q)
    with pytest.raises(InputError, match=r"q\[0\].*limits"):
        PinchWorld(hand, "hex_key", seed=0).place(-0.025, 0.1, q=q)


def test_a_grasp_whose_pads_reach_past_the_surface_end_is_said(hand):
    # hex key at +25 mm: the pads (8 mm half-width) reach the bend at +29.5 mm, its
    # short arm presses into one pad, and the estimated tool axis was 42 deg off
    world = PinchWorld(hand, "hex_key", seed=0)
    lo, hi = world.catalogue_object.contact_surface(world.surface).sweep_range
    with pytest.warns(RuntimeWarning, match="within their half-width"):
        world.place(0.025, 0.1)
    with pytest.warns(RuntimeWarning, match="within their half-width"):
        world.place(lo + 0.0059, 0.1)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        world.place(hi - 0.0061, 0.1)  # 1.9 mm past the end: a taxel or two
        world.place(lo + 0.0061, 0.1)


def test_the_pads_torsion_balances_gravity_about_the_patches(hand):
    """After a re-grasp the pad centres lie off the tool axis (its execution error);
    with the fingers square to a tool tilted against gravity that offset has a lever
    arm about the pinch axis. The pads' torsion is gravity's moment about the pinch
    axis through the contact patches (their centres of pressure, from the frames),
    not through the pad centres: taken there, 0.5 mm off the axis at 30 deg, the
    screwdriver's 0.5 mm lever arm read 0.3 mm off from an ideal sensor."""
    g, tilt, delta = 9.80665, np.deg2rad(30.0), 5e-4
    probe = PinchWorld(hand, "screwdriver")
    probe.place(-5e-4, 0.0)
    finger = probe.hand.pad_poses(probe.q)[probe.pads[0]].rotation[:, 0]
    h = probe.axis_in_hand()  # the tool across the fingers, square to them
    gravity = g * (math.cos(tilt) * finger + math.sin(tilt) * h)
    world = PinchWorld(hand, "screwdriver", gravity_in_hand=gravity, execution_error=0.0)
    world.place(-5e-4, 0.0)
    q = world.q.copy()
    q[:3] += delta * finger  # the wrist's translation, hand base frame
    assert world.regrasp(q)["closed"]
    centre = world.grasp_centre()
    ws = world.step(3.0, support=0.0)
    assert not (ws.pivoted or ws.slipped or ws.dropped)
    poses = world.hand.pad_poses(world.q)
    cops = []
    for pad in world.pads:
        fr, tp, rot = ws.frames[pad], world.tactile_pads[pad], poses[pad].rotation
        ri, ci = np.divmod(np.arange(tp.rows * tp.cols), tp.cols)
        xy = np.stack(
            [(ci - 0.5 * (tp.cols - 1)) * tp.pitch, (ri - 0.5 * (tp.rows - 1)) * tp.pitch]
        )
        fn = fr.forces[..., 2].ravel()
        cops.append(poses[pad].position + rot[:, :2] @ (xy @ fn / fn.sum()))
    c = 0.5 * (cops[0] + cops[1])
    e = world.pinch_axis()
    assert float((centre - c) @ finger) == pytest.approx(delta, abs=2e-5)  # pads off the axis
    _, m_e = _pad_loads(world, ws)
    w = world.mass * world.gravity
    expected = float(np.cross(world.cog_in_hand() - c, w) @ e)
    about_pads = float(np.cross(world.cog_in_hand() - centre, w) @ e)
    assert abs(expected - about_pads) == pytest.approx(
        world.mass * g * delta * math.sin(tilt), rel=0.02
    )
    assert m_e == pytest.approx(expected, abs=0.03 * abs(expected - about_pads))
    np.testing.assert_allclose(world.contact_centre(), c, atol=3e-5)
