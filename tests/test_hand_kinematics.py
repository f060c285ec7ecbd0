"""Hand loading, pad frames, forward kinematics, Jacobians, limits and torque mapping."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from tactile_grasp.exceptions import InputError, OutOfRangeError, ShapeError, UnknownNameError
from tactile_grasp.hand import Hand, HandFileError, PadMount, TorqueLimitError
from tactile_grasp.hand.pads import pad_rotation_from_axes
from tactile_grasp.sensor import get_pad

HANDS = ["allegro_right", "pinch_gripper"]


@pytest.fixture(scope="module", params=HANDS)
def hand(request):
    return Hand.load(request.param)


@pytest.fixture(scope="module")
def gripper():
    return Hand.load("pinch_gripper")


def test_available_hands():
    assert set(HANDS) <= set(Hand.available())


def test_unknown_hand_lists_valid_names():
    with pytest.raises(UnknownNameError) as err:
        Hand.load("shadow_hand")
    msg = str(err.value)
    assert "shadow_hand" in msg and "allegro_right" in msg and "pinch_gripper" in msg
    assert set(HANDS) <= set(err.value.valid)


def test_bad_urdf_path(tmp_path):
    with pytest.raises(InputError) as err:
        Hand.from_urdf(
            tmp_path / "missing.urdf",
            pads=[{"name": "a", "link": "x", "preset": "fingertip_16x16"}],
        )
    assert "missing.urdf" in str(err.value) and "URDF" in str(err.value)


def test_unparsable_urdf(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j' type='revolute'>")
    with pytest.raises(HandFileError):
        Hand.from_urdf(bad, pads=[{"name": "a", "link": "a", "preset": "fingertip_16x16"}])


def test_pad_on_unknown_link(gripper):
    with pytest.raises(HandFileError) as err:
        Hand.from_urdf(
            gripper.urdf_path,
            pads=[{"name": "p", "link": "no_such_link", "preset": "fingertip_16x16"}],
        )
    assert "no_such_link" in str(err.value) and "left_finger" in str(err.value)


@pytest.mark.parametrize("bad", [np.zeros(3), np.zeros((8, 1)), np.zeros(17)])
def test_wrong_q_size(hand, bad):
    with pytest.raises(ShapeError) as err:
        hand.pad_poses(bad)
    assert "q" in str(err.value) and f"({hand.nq},)" in str(err.value)


def test_nonfinite_q(hand):
    q = hand.home()
    q[0] = np.nan
    with pytest.raises(InputError):
        hand.pad_poses(q)


def test_from_urdf_with_pad_file_equals_load(gripper):
    from tactile_grasp.hand.pads import hand_file_path

    other = Hand.from_urdf(gripper.urdf_path, pads=hand_file_path("pinch_gripper"))
    q = gripper.random_configuration(3)
    for name in gripper.pad_names:
        np.testing.assert_allclose(
            other.pad_pose(name, q).transform, gripper.pad_pose(name, q).transform, atol=1e-15
        )


def test_pad_rotations_are_proper(hand):
    for seed in range(5):
        for pose in hand.pad_poses(hand.random_configuration(seed)).values():
            r = pose.rotation
            np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
            assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-12)


def test_gripper_analytic_pad_poses(gripper):
    """Wrist angles zero: pads face each other across the opening q_l + q_r."""
    x, y, z, ql, qr = 0.02, -0.01, 0.03, 0.012, 0.007
    q = np.array([x, y, z, 0.0, 0.0, 0.0, ql, qr])
    poses = gripper.pad_poses(q)
    np.testing.assert_allclose(poses["left"].position, [x, y + ql, z + 0.105], atol=1e-12)
    np.testing.assert_allclose(poses["right"].position, [x, y - qr, z + 0.105], atol=1e-12)
    np.testing.assert_allclose(poses["left"].normal, [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(poses["right"].normal, [0, 1, 0], atol=1e-12)
    opening = np.linalg.norm(poses["left"].position - poses["right"].position)
    assert opening == pytest.approx(ql + qr, abs=1e-12)


def test_gripper_analytic_wrist_rotation(gripper):
    """Yaw of 90°: closing axis y turns into -x; roll of 90°: approach z turns into -y."""
    q = np.zeros(8)
    q[3] = np.pi / 2
    q[6] = q[7] = 0.01
    left = gripper.pad_pose("left", q)
    np.testing.assert_allclose(left.position, [-0.01, 0.0, 0.105], atol=1e-12)
    np.testing.assert_allclose(left.normal, [1.0, 0.0, 0.0], atol=1e-12)
    q = np.zeros(8)
    q[5] = np.pi / 2
    left = gripper.pad_pose("left", q)
    # roll about x maps z to -y and y to z: pad at (0, -0.105, 0), normal -z
    np.testing.assert_allclose(left.position, [0.0, -0.105, 0.0], atol=1e-12)
    np.testing.assert_allclose(left.normal, [0.0, 0.0, -1.0], atol=1e-12)


def test_gripper_stroke_covers_tools(gripper):
    lo, hi = gripper.lower_limits[6:], gripper.upper_limits[6:]
    assert lo.sum() <= 0.003 and hi.sum() >= 0.040  # 3 mm hex key to 40 mm handle
    assert hi.sum() == pytest.approx(0.060)


def test_allegro_pad_is_tangent_to_fingertip():
    hand = Hand.load("allegro_right")
    q = hand.random_configuration(7)
    for pad, link in [("index", "link_3.0_tip"), ("thumb", "link_15.0_tip")]:
        tip = hand.frame_pose(link, q)
        pose = hand.pad_pose(pad, q)
        # 12 mm from the tip-sphere centre along the pad normal
        np.testing.assert_allclose(pose.position - tip.position, 0.012 * pose.normal, atol=1e-12)


def test_limits_and_torque_limits(hand):
    assert hand.lower_limits.shape == (hand.nq,) and np.all(hand.lower_limits < hand.upper_limits)
    if hand.name == "allegro_right":
        np.testing.assert_allclose(hand.torque_limits, 0.7)  # datasheet override
        assert hand.lower_limits[hand.joint_names.index("joint_12.0")] == pytest.approx(0.263)
    else:
        assert hand.torque_limits[hand.joint_names.index("left_finger")] == pytest.approx(40.0)
        assert hand.torque_limits[hand.joint_names.index("wrist_roll")] == pytest.approx(10.0)
    assert hand.within_limits(hand.home())


def _fd_jacobian(hand, pad, q, h=1e-6):
    """Central differences of position and of the rotation (log map, base axes)."""
    jac = np.zeros((6, hand.nv))
    for k in range(hand.nv):
        dq = np.zeros(hand.nq)
        dq[k] = h
        a, b = hand.pad_pose(pad, q + dq), hand.pad_pose(pad, q - dq)
        jac[:3, k] = (a.position - b.position) / (2 * h)
        jac[3:, k] = pin.log3(a.rotation @ b.rotation.T) / (2 * h)
    return jac


@pytest.mark.parametrize("seed", range(4))
def test_jacobians_match_finite_differences(hand, seed):
    q = hand.random_configuration(seed, margin=0.01)
    kin = hand.pad_kinematics(q)
    for pad in hand.pad_names:
        fd = _fd_jacobian(hand, pad, q)
        np.testing.assert_allclose(kin.jacobians[pad], fd, atol=1e-7)
        np.testing.assert_allclose(hand.pad_jacobian(pad, q), fd, atol=1e-7)


def test_frame_jacobian_references(gripper):
    q = gripper.random_configuration(2)
    lwa = gripper.frame_jacobian("left", q)
    local = gripper.frame_jacobian("left", q, reference="local")
    r = gripper.pad_pose("left", q).rotation
    np.testing.assert_allclose(lwa[:3], r @ local[:3], atol=1e-12)
    np.testing.assert_allclose(lwa[3:], r @ local[3:], atol=1e-12)
    with pytest.raises(UnknownNameError):
        gripper.frame_jacobian("left", q, reference="global")


def test_gripper_squeeze_torques(gripper):
    """Antipodal squeeze F: each finger pushes with -F along its axis, nothing else loads."""
    q = np.array([0.01, 0.0, -0.02, 0.0, 0.0, 0.0, 0.016, 0.016])
    force = 12.0
    poses = gripper.pad_poses(q)
    wrenches = {n: force * p.normal for n, p in poses.items()}
    tau = gripper.joint_torques(wrenches, q)
    expected = np.zeros(8)
    expected[6] = expected[7] = -force
    np.testing.assert_allclose(tau, expected, atol=1e-12)
    # a weight m g shared by both pads loads the z stage by -m g
    tau_w = gripper.joint_torques({"left": [0, 0, -2.0], "right": [0, 0, -2.0]}, q)
    assert tau_w[2] == pytest.approx(-4.0)
    assert tau_w[0] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_torques_equal_virtual_work(hand, seed):
    """τ_k = Σ f·∂p/∂q_k (finite differences), with an offset contact point and a moment."""
    rng = np.random.default_rng(seed)
    q = hand.random_configuration(seed, margin=0.01)
    forces = {n: rng.normal(size=3) for n in hand.pad_names}
    offset = {hand.pad_names[0]: np.array([0.003, -0.002, 0.0])}
    tau = hand.joint_torques(forces, q, points_in_pad=offset)
    h = 1e-6
    expected = np.zeros(hand.nv)
    for k in range(hand.nv):
        dq = np.zeros(hand.nq)
        dq[k] = h
        for name, f in forces.items():
            r = offset.get(name, np.zeros(3))
            pa = hand.pad_pose(name, q + dq).transform @ np.append(r, 1.0)
            pb = hand.pad_pose(name, q - dq).transform @ np.append(r, 1.0)
            expected[k] += f @ (pa[:3] - pb[:3]) / (2 * h)
    np.testing.assert_allclose(tau, expected, atol=1e-7)
    # a pure moment m about the base axes does virtual work m·ω
    m = rng.normal(size=3)
    name = hand.pad_names[-1]
    tau_m = hand.joint_torques({name: np.concatenate([np.zeros(3), m])}, q)
    np.testing.assert_allclose(tau_m, _fd_jacobian(hand, name, q)[3:].T @ m, atol=1e-7)


def test_torque_limit_names_joint(gripper):
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.016, 0.016])
    poses = gripper.pad_poses(q)
    ok = {n: 30.0 * p.normal for n, p in poses.items()}
    gripper.joint_torques(ok, q, check=True)  # 30 N < 40 N
    too_much = {"left": 55.0 * poses["left"].normal, "right": 10.0 * poses["right"].normal}
    with pytest.raises(TorqueLimitError) as err:
        gripper.joint_torques(too_much, q, check=True)
    assert err.value.joint == "left_finger"
    assert err.value.torque == pytest.approx(-55.0)
    assert err.value.limit == pytest.approx(40.0)
    assert "left_finger" in str(err.value)
    # the argument the efforts came from, and the unit of that (prismatic) joint
    assert str(err.value).startswith("wrenches=") and "<= 40 N at joint" in str(err.value)
    with pytest.raises(TorqueLimitError, match=r"^tau="):
        gripper.check_torques(gripper.joint_torques(too_much, q))


def test_bad_wrench_inputs(gripper):
    q = gripper.home()
    with pytest.raises(UnknownNameError):
        gripper.joint_torques({"thumb": [0, 0, 1]}, q)
    with pytest.raises(ShapeError):
        gripper.joint_torques({"left": [0, 0, 1, 0]}, q)
    # a contact point of an unknown pad, or of a pad without a wrench, is not dropped
    with pytest.raises(UnknownNameError, match="points_in_pad key='rightx'"):
        gripper.joint_torques({"left": [0, 0, 1]}, q, points_in_pad={"rightx": [0, 0, 0]})
    with pytest.raises(InputError, match=r"points_in_pad\['right'\]"):
        gripper.joint_torques({"left": [0, 0, 1]}, q, points_in_pad={"right": [0, 0, 0]})


def test_pad_mount_validation():
    with pytest.raises(InputError):
        PadMount("p", "l", rotation_pad_to_link=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(InputError):
        PadMount("p", "l", size=(0.016, -0.01))
    m = PadMount.from_dict(
        {
            "name": "p",
            "link": "l",
            "preset": "fingertip_16x16",
            "z_axis": [0, 0, 2],
            "x_axis": [1, 0, 5e-4],  # within MAX_AXIS_TILT of the pad plane: projected
        }
    )
    np.testing.assert_allclose(m.rotation_pad_to_link, np.eye(3), atol=1e-12)


def test_pad_file_torque_override(tmp_path, gripper):
    h = Hand.from_urdf(
        gripper.urdf_path,
        pads=[{"name": "left", "link": "left_finger", "preset": "fingertip_16x16"}],
        torque_limits={"left_finger": 25.0},
    )
    assert h.torque_limits[h.joint_names.index("left_finger")] == 25.0
    with pytest.raises(UnknownNameError):
        Hand.from_urdf(
            gripper.urdf_path,
            pads=[{"name": "a", "link": "palm", "preset": "fingertip_16x16"}],
            torque_limits={"j": 1},
        )


def test_pad_presets_resolve_and_match_size(hand):
    sensor = pytest.importorskip("tactile_grasp.sensor")
    for mount in hand.pads:
        pad = get_pad(mount.preset)
        assert isinstance(pad, sensor.TactilePad)
        assert mount.size[0] == pytest.approx(pad.cols * pad.pitch)
        assert mount.size[1] == pytest.approx(pad.rows * pad.pitch)


def test_allegro_urdf_and_meshes_come_from_installed_package():
    import os

    from tactile_grasp.hand.pads import find_data_package_file

    hand = Hand.load("allegro_right")
    assert "example-robot-data" in str(hand.urdf_path)
    geom = pin.buildGeomFromUrdf(
        hand.model,
        str(hand.urdf_path),
        pin.GeometryType.VISUAL,
        package_dirs=[str(p) for p in hand.package_dirs],
    )
    meshes = [o.meshPath for o in geom.geometryObjects]
    assert len(meshes) >= 16 and all(os.path.isfile(m) for m in meshes)
    with pytest.raises(HandFileError) as err:
        find_data_package_file("example-robot-data", "robots/no_such_robot/x.urdf")
    assert "no_such_robot" in str(err.value)
    # not copied into the project's robots/ folder
    from tactile_grasp.hand.pads import robots_dir

    assert robots_dir() not in hand.urdf_path.parents


def test_nan_torque_limit_and_out_of_range_home_are_refused(gripper):
    with pytest.raises(HandFileError, match="left_finger.*nan"):
        Hand.from_urdf(
            gripper.urdf_path,
            pads=[{"name": "left", "link": "left_finger", "preset": "fingertip_16x16"}],
            torque_limits={"left_finger": float("nan")},
        )
    model = pin.buildModelFromUrdf(str(gripper.urdf_path))
    pads = [PadMount("left", "left_finger")]
    with pytest.raises(InputError, match="home"):
        Hand(model, pads, name="g", home={"wrist_x": 5.0})
    with pytest.raises(InputError, match="home"):
        Hand(
            pin.buildModelFromUrdf(str(gripper.urdf_path)),
            pads,
            name="g",
            home={"wrist_x": float("nan")},
        )


# ---------------------------------------------------------------- hand-file validation
def _write_pads(tmp_path, gripper, mutate=None, name="my.pads.json"):
    """A copy of the gripper's hand file (its URDF by absolute path), after ``mutate``."""
    import json

    from tactile_grasp.hand.pads import hand_file_path

    data = json.loads(hand_file_path("pinch_gripper").read_text())
    data["urdf"] = {"file": str(gripper.urdf_path)}
    if mutate is not None:
        mutate(data)
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return path


def test_pad_preset_is_checked_when_the_file_is_read(tmp_path, gripper):
    def typo(d):
        d["pads"][1]["preset"] = "fingertip_8x8"

    path = _write_pads(tmp_path, gripper, typo)
    with pytest.raises(UnknownNameError) as err:
        Hand.from_urdf(gripper.urdf_path, path)
    msg = str(err.value)
    assert str(path) in msg and "pad 'right' preset='fingertip_8x8'" in msg
    assert "fingertip_16x16" in msg and "fingertip_32x32" in msg
    with pytest.raises(UnknownNameError, match="pad 'p' preset"):
        PadMount.from_dict({"name": "p", "link": "l", "preset": "fingertip_8x8"})
    with pytest.raises(UnknownNameError, match="preset='fingertip_8x8'"):
        PadMount("p", "l", preset="fingertip_8x8")


def test_pad_preset_is_required_and_a_name(tmp_path, gripper):
    path = _write_pads(tmp_path, gripper, lambda d: d["pads"][0].pop("preset"))
    with pytest.raises(HandFileError, match=r"pad 'left' has no 'preset'.*fingertip_16x16"):
        Hand.from_urdf(gripper.urdf_path, path)
    path = _write_pads(tmp_path, gripper, lambda d: d["pads"][0].update(preset=5))
    with pytest.raises(InputError, match=r"pad 'left' preset=5: expected a pad preset name"):
        Hand.from_urdf(gripper.urdf_path, path)
    with pytest.raises(HandFileError, match="has no 'preset'"):
        Hand.from_urdf(gripper.urdf_path, [{"name": "left", "link": "left_finger"}])
    assert PadMount("p", "l").preset == "fingertip_16x16"  # Python's documented default


@pytest.mark.parametrize(
    "key, value", [("x_axs", [0.0, 0.0, 1.0]), ("Size", [0.016, 0.016]), ("zaxis", [0, 1, 0])]
)
def test_unknown_pad_keys_are_refused_by_name(tmp_path, gripper, key, value):
    path = _write_pads(tmp_path, gripper, lambda d: d["pads"][0].update({key: value}))
    with pytest.raises(UnknownNameError) as err:
        Hand.from_urdf(gripper.urdf_path, path)
    msg = str(err.value)
    assert str(path) in msg and f"pad 'left' key={key!r}" in msg
    assert all(k in msg for k in ("x_axis", "z_axis", "xyz", "size", "preset"))


@pytest.mark.parametrize("key", ["pitch", "rows", "cols"])
def test_preset_fields_in_a_pad_entry_are_refused(tmp_path, gripper, key):
    path = _write_pads(tmp_path, gripper, lambda d: d["pads"][1].update({key: 8}))
    with pytest.raises(InputError, match=rf"pad 'right' {key}=8: expected no such key.*preset"):
        Hand.from_urdf(gripper.urdf_path, path)


def test_unknown_file_keys_are_refused_and_notes_kept(tmp_path, gripper):
    path = _write_pads(tmp_path, gripper, lambda d: d.update(hom={"wrist_x": 0.0}))
    with pytest.raises(UnknownNameError, match=r"my.pads.json: key='hom'.*home"):
        Hand.from_urdf(gripper.urdf_path, path)
    path = _write_pads(tmp_path, gripper, lambda d: d["urdf"].update(package="example-robot-data"))
    with pytest.raises(UnknownNameError, match="urdf key='package'"):
        Hand.from_urdf(gripper.urdf_path, path)

    def notes(d):
        d["pads"][0]["description"] = "left pad"
        d["pads"][0]["size_note"] = "16 mm"
        d["home_note"] = "none"

    assert Hand.from_urdf(gripper.urdf_path, _write_pads(tmp_path, gripper, notes)).pads


def test_pad_size_must_match_its_preset(tmp_path, gripper):
    # in mm: refused, with the conversion
    path = _write_pads(tmp_path, gripper, lambda d: d["pads"][0].update(size=[16, 16]))
    with pytest.raises(OutOfRangeError, match=r"pad 'left' size=\[16, 16\].*in mm\? 16 x 16 mm"):
        Hand.from_urdf(gripper.urdf_path, path)
    # another size than the preset's taxel grid: refused, naming the preset's
    path = _write_pads(tmp_path, gripper, lambda d: d["pads"][1].update(size=[0.03, 0.01]))
    with pytest.raises(OutOfRangeError, match=r"pad 'right' size=.*'fingertip_16x16': \[0.016"):
        Hand.from_urdf(gripper.urdf_path, path)
    for bad in (0.016, [0.016], "16 mm"):
        path = _write_pads(tmp_path, gripper, lambda d, b=bad: d["pads"][0].update(size=b))
        with pytest.raises(InputError, match=r"pad 'left' size="):
            Hand.from_urdf(gripper.urdf_path, path)
    # within SIZE_TOLERANCE the preset's own size is kept; left out, it is taken
    path = _write_pads(tmp_path, gripper, lambda d: d["pads"][0].update(size=[0.016004, 0.016]))
    assert Hand.from_urdf(gripper.urdf_path, path).pad("left").size == (0.016, 0.016)
    path = _write_pads(tmp_path, gripper, lambda d: d["pads"][0].pop("size"))
    assert Hand.from_urdf(gripper.urdf_path, path).pad("left").size == (0.016, 0.016)
    assert PadMount("p", "l", preset="uskin_4x4").size == pytest.approx((0.0188, 0.0188))
    with pytest.raises(OutOfRangeError, match="size"):
        PadMount("p", "l", preset="uskin_4x4", size=(0.016, 0.016))


def test_pad_origin_in_mm_is_refused(tmp_path, gripper):
    path = _write_pads(tmp_path, gripper, lambda d: d["pads"][0].update(xyz=[0, 0, 45]))
    with pytest.raises(OutOfRangeError, match=r"pad 'left' xyz=.*45 mm = 0.045 m"):
        Hand.from_urdf(gripper.urdf_path, path)
    with pytest.raises(OutOfRangeError, match="position_in_link"):
        PadMount("p", "l", position_in_link=[0.0, 0.0, 45.0])


def test_pad_x_axis_off_the_pad_plane_is_refused(tmp_path, gripper):
    # 26.6 deg out of the plane normal to z = -y: a wrong axis, not a rounding
    path = _write_pads(tmp_path, gripper, lambda d: d["pads"][0].update(x_axis=[0, -0.5, 1.0]))
    with pytest.raises(InputError, match=r"pad 'left' x_axis=.*26.6 deg off.*\[0.0, 0.0, 1.0\]"):
        Hand.from_urdf(gripper.urdf_path, path)
    path = _write_pads(tmp_path, gripper, lambda d: d["pads"][1].pop("x_axis"))
    with pytest.raises(HandFileError, match="pad 'right' gives 'z_axis' but no 'x_axis'"):
        Hand.from_urdf(gripper.urdf_path, path)
    with pytest.raises(InputError, match="45 deg off"):
        pad_rotation_from_axes([0, 0, 1], [1, 0, 1])
    rot = pad_rotation_from_axes([0, 0, 1], [1, 0, 1], max_tilt=np.pi / 2)  # asked for
    np.testing.assert_allclose(rot, np.eye(3), atol=1e-12)


@pytest.mark.parametrize(
    "mutate, match",
    [
        (
            lambda d: d.update(torque_limits={"*": "abc"}),
            r"torque_limits\['\*'\]='abc': expected a",
        ),
        (lambda d: d.update(torque_limits={"left_finger": [1]}), r"torque_limits\['left_finger'\]"),
        (lambda d: d.update(torque_limits=[1.0]), r"torque_limits=\[1.0\]: expected an object"),
        (
            lambda d: d.update(home={"wrist_x": "abc"}),
            r"home\['wrist_x'\]='abc': expected a number",
        ),
        (lambda d: d.update(home={"wrist_x": None}), r"home\['wrist_x'\]=None"),
        (lambda d: d.update(home={"wrist_q": 0.0}), r"home key='wrist_q'.*wrist_x"),
        (lambda d: d.update(home={"wrist_x": 5.0}), r"home\['wrist_x'\]=5.0: expected a number in"),
        (lambda d: d.update(torque_limits={"jx": 1.0}), r"torque_limits key='jx'"),
        (lambda d: d.update(pads={"left": 1}), r"pads=\{'left': 1\}: expected a list"),
        (lambda d: d.update(hand=5), r"hand=5: expected a non-empty hand name"),
        (lambda d: d.update(urdf=5), r"urdf=5: expected a file name"),
        (lambda d: d["pads"][0].update(link=3), r"pad 'left' link=3"),
    ],
)
def test_bad_file_values_are_the_projects_errors_naming_file_and_field(
    tmp_path, gripper, mutate, match
):
    path = _write_pads(tmp_path, gripper, mutate)
    with pytest.raises(InputError, match=match) as err:
        Hand.from_urdf(gripper.urdf_path, path)
    assert str(err.value).startswith(str(path))


def test_torque_limit_argument_that_is_no_number_is_named(gripper):
    pads = [{"name": "left", "link": "left_finger", "preset": "fingertip_16x16"}]
    with pytest.raises(InputError, match=r"torque_limits\['\*'\]='abc'"):
        Hand.from_urdf(gripper.urdf_path, pads, torque_limits={"*": "abc"})
    h = Hand.from_urdf(gripper.urdf_path, pads, torque_limits={"*": float("inf")})
    assert np.isinf(h.torque_limits).all()


def test_load_takes_the_path_of_a_hand_file_and_its_own_urdf(tmp_path, gripper, monkeypatch):
    import shutil

    folder = tmp_path / "mine"
    folder.mkdir()
    shutil.copy(gripper.urdf_path, folder / "my_gripper.urdf")

    def own(d):
        d["urdf"] = {"file": "my_gripper.urdf"}  # relative to the hand file
        d["hand"] = "my_gripper"

    path = _write_pads(folder, gripper, own)
    monkeypatch.chdir(tmp_path)  # not the file's folder
    for arg in (path, str(path), "mine/my.pads.json"):
        h = Hand.load(arg)
        assert h.name == "my_gripper" and h.urdf_path == (folder / "my_gripper.urdf").resolve()
        q = gripper.random_configuration(1)
        np.testing.assert_allclose(
            h.pad_pose("left", q).transform, gripper.pad_pose("left", q).transform, atol=1e-15
        )
    with pytest.raises(InputError, match=r"a URDF carries no pads: Hand.from_urdf"):
        Hand.load(folder / "my_gripper.urdf")
    monkeypatch.chdir(folder)  # a bare file name is a path too, not a hand name
    with pytest.raises(InputError, match=r"a URDF carries no pads: Hand.from_urdf"):
        Hand.load("my_gripper.urdf")
    with pytest.raises(InputError, match="an existing hand file"):
        Hand.load(folder / "none.pads.json")


def test_a_hand_files_mistakes_name_the_hand_file_and_a_missing_urdf_says_so(tmp_path, gripper):
    # a link typo, a pad name that is a URDF frame and no pads named the URDF (the file
    # without the mistake); a missing URDF was Pinocchio's parse error
    from tactile_grasp.hand.errors import HandFileError

    cases = {
        "typo": (lambda d: d["pads"][0].update(link="left_fingr"), "link 'left_fingr'"),
        "clash": (lambda d: d["pads"][0].update(name="left_finger"), "clashes"),
        "empty": (lambda d: d.update(pads=[]), "at least one pad"),
    }
    for key, (mutate, what) in cases.items():
        path = _write_pads(tmp_path, gripper, mutate, name=f"{key}.pads.json")
        with pytest.raises(HandFileError, match=what) as err:
            Hand.load(path)
        assert f"{key}.pads.json" in str(err.value)
    gone = _write_pads(tmp_path, gripper, lambda d: d.update(urdf={"file": "nope.urdf"}))
    with pytest.raises(HandFileError, match="nope.urdf: no such URDF file") as err:
        Hand.load(gone)
    # the hand file whose entry names it, not the URDF as a "hand file"
    assert str(err.value).startswith(f"hand file {gone}: its urdf entry names ")
    assert err.value.path == Path(gone)


def test_unknown_hand_name_says_how_else_to_load_one():
    with pytest.raises(UnknownNameError) as err:
        Hand.load("my_gripper")
    msg = str(err.value)
    assert "pinch_gripper" in msg and "TACTILE_GRASP_ROBOTS" in msg
    assert ".pads.json" in msg and "Hand.from_urdf" in msg


def test_the_hands_preset_table_is_the_sensors():
    # the hand (a floor below the sensor) checks presets against _pad_grids
    from dataclasses import fields

    from tactile_grasp._pad_grids import PAD_FIELDS, PAD_GRIDS, grid_size
    from tactile_grasp.sensor import PAD_PRESETS, TactilePad

    assert set(PAD_GRIDS) == set(PAD_PRESETS)
    for name, pad in PAD_PRESETS.items():
        assert PAD_GRIDS[name] == (pad.rows, pad.cols, pad.pitch)
        assert grid_size(name) == pad.size
    assert PAD_FIELDS == tuple(f.name for f in fields(TactilePad))


def _installed_layout(tmp_path, hands=("pinch_gripper",)):
    """A wheel installed under a prefix that is not ``sys.prefix`` (``pip install --user``):
    ``<prefix>/lib/site-packages/tactile_grasp-0.1.0.dist-info/RECORD`` names the hand
    files under ``<prefix>/share/tactile_grasp/robots``, as pip writes them."""
    import shutil
    from importlib import metadata
    from pathlib import Path

    prefix = tmp_path / "userbase"
    site_packages = prefix / "lib" / "site-packages"
    info = site_packages / "tactile_grasp-0.1.0.dist-info"
    info.mkdir(parents=True)
    share = prefix / "share" / "tactile_grasp" / "robots"
    share.mkdir(parents=True)
    record = ["tactile_grasp/__init__.py,,"]
    for hand in hands:
        for src in sorted((Path(__file__).resolve().parents[1] / "robots").glob(f"{hand}.*")):
            shutil.copy(src, share / src.name)
            record.append(f"../../share/tactile_grasp/robots/{src.name},,")
    (info / "RECORD").write_text("\n".join(record) + "\n")
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tactile_grasp\nVersion: 0.1.0\n")
    return metadata.PathDistribution(info), share


@pytest.fixture
def no_checkout(tmp_path, monkeypatch):
    """No repository robots/, no env override, nothing under sys.prefix or USER_BASE."""
    import site

    from tactile_grasp.hand import pads

    monkeypatch.delenv("TACTILE_GRASP_ROBOTS", raising=False)
    monkeypatch.setattr(pads, "_source_robots_dir", lambda: tmp_path / "checkout" / "robots")
    monkeypatch.setattr(pads.sys, "prefix", str(tmp_path / "sys_prefix"))
    monkeypatch.setattr(site, "USER_BASE", str(tmp_path / "user_base"))
    return pads


def test_installed_hand_files_are_found_through_the_distributions_file_list(
    tmp_path, monkeypatch, no_checkout
):
    pads = no_checkout
    dist, share = _installed_layout(tmp_path)
    monkeypatch.setattr(pads.metadata, "distribution", lambda name: dist)
    assert pads.robots_dir() == share
    assert pads.available_hands() == ["pinch_gripper"]
    hand = Hand.load("pinch_gripper")
    assert hand.urdf_path.parent == share and [p.name for p in hand.pads] == ["left", "right"]


def test_installed_hand_files_fall_back_to_user_base(tmp_path, monkeypatch, no_checkout):
    import site
    from importlib import metadata

    pads = no_checkout

    def missing(name):
        raise metadata.PackageNotFoundError(name)

    monkeypatch.setattr(pads.metadata, "distribution", missing)
    _, share = _installed_layout(tmp_path)
    monkeypatch.setattr(site, "USER_BASE", str(share.parents[2]))
    assert pads.robots_dir() == share
    assert pads.available_hands() == ["pinch_gripper"]


def test_no_hand_files_found_says_where_it_looked(tmp_path, monkeypatch, no_checkout):
    from importlib import metadata

    pads = no_checkout

    def missing(name):
        raise metadata.PackageNotFoundError(name)

    monkeypatch.setattr(pads.metadata, "distribution", missing)
    with pytest.raises(UnknownNameError) as err:
        Hand.load("pinch_gripper")
    msg = str(err.value)
    assert "one of  " not in msg and "none is available" in msg
    assert "no hand files" in msg and "TACTILE_GRASP_ROBOTS" in msg
    for folder in ("checkout", "sys_prefix", "user_base"):
        assert str(tmp_path / folder) in msg
    # an empty folder given by the override is named alone
    empty = tmp_path / "empty"
    empty.mkdir()
    monkeypatch.setenv("TACTILE_GRASP_ROBOTS", str(empty))
    with pytest.raises(UnknownNameError, match="no hand files") as err:
        Hand.load("pinch_gripper")
    assert f"looked in {empty};" in str(err.value)


def test_swapped_name_and_q_are_named_errors(gripper):
    # pad_pose(q, "left") raised numpy's "truth value of an array is ambiguous"
    q = gripper.home()
    with pytest.raises(UnknownNameError, match=r"^pad=array\(.*expected a name \(str\), not nd"):
        gripper.pad_pose(q, "left")
    with pytest.raises(UnknownNameError, match=r"^pad=.*expected a name \(str\)"):
        gripper.pad_jacobian(q, q)
    for call in (gripper.frame_pose, gripper.frame_jacobian):
        with pytest.raises(UnknownNameError, match=r"^frame=.*expected a name \(str\)"):
            call(q, q)
    with pytest.raises(InputError, match=r"^q='left': expected an array of 8 numbers"):
        gripper.frame_pose("left", "left")
    with pytest.raises(InputError, match=r"^q='left'"):
        gripper.pad_pose("left", "left")


@pytest.mark.parametrize(
    "key, value",
    [("z_axis", [True, 0, 0]), ("x_axis", [0, False, True]), ("xyz", [0.0, 0.0, True])],
)
def test_a_hand_files_vectors_of_booleans_are_refused(tmp_path, gripper, key, value):
    # JSON's true/false went through numpy as 1/0: [true, 0, 0] mounted the pad facing x
    def edit(d):
        pad = d["pads"][0]
        pad.update({"z_axis": [0, 0, 1], "x_axis": [1, 0, 0]})
        pad[key] = value

    path = _write_pads(tmp_path, gripper, edit)
    with pytest.raises(InputError, match=rf"{key}=.*expected numbers \(true/false"):
        Hand.from_urdf(gripper.urdf_path, path)


@pytest.mark.parametrize(
    "limits",
    [{"*": 0.7, "joint_0.0": 0.5}, {"joint_0.0": 0.5, "*": 0.7}],
    ids=["star first", "star last"],
)
def test_a_joints_own_torque_limit_wins_over_the_star(tmp_path, limits):
    """A hand file's ``"*"`` is every other joint's limit, whatever the key order of
    the JSON object (which carries no meaning): with ``"*"`` written last, the index
    abduction joint's 0.5 N m was overwritten by 0.7."""
    src = json.loads((Path(__file__).parents[1] / "robots" / "allegro_right.pads.json").read_text())
    src["torque_limits"] = limits
    path = tmp_path / "allegro_limits.pads.json"
    path.write_text(json.dumps(src))
    hand = Hand.load(path)
    k = hand.joint_names.index("joint_0.0")
    assert hand.torque_limits[k] == 0.5
    np.testing.assert_array_equal(np.delete(hand.torque_limits, k), 0.7)


def test_the_torque_limits_argument_overrides_a_hand_files(tmp_path):
    """``Hand.from_urdf(urdf, hand_file, torque_limits=...)``: the argument overrides
    the file. Its ``"*"`` sets every joint it does not name (the file's joint entry
    stayed at 0.5 N m under ``{"*": 0.3}``); a joint it names wins over both."""
    src = json.loads((Path(__file__).parents[1] / "robots" / "allegro_right.pads.json").read_text())
    src["torque_limits"] = {"*": 0.7, "joint_0.0": 0.5}
    path = tmp_path / "allegro_limits.pads.json"
    path.write_text(json.dumps(src))
    urdf = Hand.load(path).urdf_path
    k0, k1 = (Hand.load(path).joint_names.index(j) for j in ("joint_0.0", "joint_1.0"))
    hand = Hand.from_urdf(urdf, path, torque_limits={"*": 0.3})
    np.testing.assert_array_equal(hand.torque_limits, 0.3)
    hand = Hand.from_urdf(urdf, path, torque_limits={"*": 0.3, "joint_1.0": 0.2})
    assert hand.torque_limits[k1] == 0.2
    np.testing.assert_array_equal(np.delete(hand.torque_limits, k1), 0.3)
    hand = Hand.from_urdf(urdf, path, torque_limits={"joint_1.0": 0.2})  # no "*": the file's
    assert (hand.torque_limits[k0], hand.torque_limits[k1]) == (0.5, 0.2)
    np.testing.assert_array_equal(np.delete(hand.torque_limits, [k0, k1]), 0.7)
