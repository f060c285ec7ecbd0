"""The pad simulator against closed-form contact mechanics and its own contract."""

from dataclasses import replace

import numpy as np
import pytest

from tactile_grasp.contact.hertz import effective_modulus, hertz_cylinder, hertz_sphere
from tactile_grasp.exceptions import (
    InputError,
    NegativeValueError,
    NonFiniteError,
    OutOfRangeError,
    ShapeError,
    UnknownNameError,
)
from tactile_grasp.objects import get_object
from tactile_grasp.sensor import PadSimulator, get_pad, simulate
from tactile_grasp.sensor.indenters import flat_box_object, sphere_object, wedge_object
from tactile_grasp.sensor.simulator import INDENTATION_LIMIT, IndentationLimitError, pose_ranges


@pytest.fixture(scope="module")
def pad():
    return get_pad()


@pytest.mark.parametrize("force", [0.5, 2.0, 5.0])
def test_sphere_matches_hertz(pad, force):
    obj, T = sphere_object(10e-3)
    sim = PadSimulator(pad, tol=1e-7)
    fr = sim.simulate(obj, T, normal_force=force)
    E_star = effective_modulus(pad.E, pad.nu, obj.material.E, obj.material.nu)
    h = hertz_sphere(force, 10e-3, E_star)
    a_sim = np.sqrt(fr.truth.contact_area / np.pi)
    assert fr.total_force[2] == pytest.approx(force, rel=1e-6)
    assert a_sim == pytest.approx(h.contact_radius, rel=0.05)
    assert fr.truth.peak_pressure == pytest.approx(h.peak_pressure, rel=0.06)
    assert fr.truth.approach == pytest.approx(h.approach, rel=0.05)
    # perpendicular at the centre, tilted outward (away from the centre) off it
    c = pad.taxel_centers()
    sh = fr.shear
    assert np.all(np.sum(sh * c, axis=-1) >= -1e-12)
    np.testing.assert_allclose(sh.sum(axis=(0, 1)), 0.0, atol=1e-12)


def test_screwdriver_handle_gives_a_hertz_line_contact(pad):
    obj = get_object("screwdriver")
    T = obj.pose_on_pad()
    sim = PadSimulator(pad, tol=1e-7)
    fr = sim.simulate(obj, T, normal_force=4.0)
    field = sim.last_field
    # local radius of the land from the object's own surface
    y = np.linspace(-0.5e-3, 0.5e-3, 11)
    hgt = obj.shape.surface_below(np.zeros_like(y), y, T).height
    radius = 1.0 / (2.0 * np.polyfit(y, hgt, 2)[0])
    # central columns: load per unit length and the pressure profile across the axis
    k = pad.oversample
    cols = slice(7 * k, 9 * k)
    p = field.pressure[:, cols]
    load_per_length = p.sum(axis=0).mean() * pad.fine_spacing
    E_star = effective_modulus(pad.E, pad.nu, obj.material.E, obj.material.nu)
    h = hertz_cylinder(load_per_length, radius, E_star)
    prof = p.mean(axis=1)
    yy = field.y[:, 0]
    # second moment of an elliptical profile: <y²> = b²/4
    b_sim = 2.0 * np.sqrt(np.sum(prof * yy**2) / prof.sum())
    assert b_sim == pytest.approx(h.half_width, rel=0.05)
    half = np.sum(prof > 0) * pad.fine_spacing / 2
    assert half == pytest.approx(h.half_width, abs=pad.fine_spacing)
    assert prof.max() == pytest.approx(h.peak_pressure, rel=0.08)
    # the handle's axis along x: line contact spans the pad, centred on y = 0
    assert fr.truth.contact_mask[:, 8].sum() >= 2 and fr.truth.contact_mask[8].all()


def test_wedge_faces_carry_symmetric_tilts_equal_to_the_face_angle(pad):
    angle = np.deg2rad(30.0)
    obj, T = wedge_object(angle)
    fr = simulate(pad, obj, T, normal_force=3.0)
    # edge along x at y = 0, the boundary between taxel rows 7 and 8
    fn, fy = fr.normal, fr.shear[..., 1]
    on0 = fn[8:] > 0  # face 0 (+y side)
    on1 = fn[:8] > 0
    assert on0.any() and on1.any()
    np.testing.assert_allclose(fy[8:][on0] / fn[8:][on0], np.tan(angle), rtol=1e-9)
    np.testing.assert_allclose(fy[:8][on1] / fn[:8][on1], -np.tan(angle), rtol=1e-9)
    np.testing.assert_allclose(fr.shear[..., 0], 0.0, atol=1e-12)
    assert set(fr.truth.box_face_ids.tolist()) == {0, 1}
    np.testing.assert_allclose(fr.truth.face_normals[0], [0, np.sin(angle), -np.cos(angle)])


def test_conforming_tilt_is_capped_at_max_tilt(pad):
    # a 70 deg wedge: beyond MAX_TILT (60 deg) the small-slope model means nothing, and
    # the conforming traction keeps the capped ratio |f_t| / f_n = tan(60 deg)
    from tactile_grasp.sensor.simulator import MAX_TILT

    obj, T = wedge_object(np.deg2rad(70.0))
    fr = simulate(pad, obj, T, normal_force=1.0)
    fn, fy = fr.normal, fr.shear[..., 1]
    on = fn > 0
    assert on.any()
    np.testing.assert_allclose(np.abs(fy[on]) / fn[on], np.tan(MAX_TILT), rtol=1e-9)


def test_hex_key_edge_tilts_are_symmetric(pad):
    obj = get_object("hex_key")
    fr = simulate(pad, obj, normal_force=3.0, roll=np.pi / 6)
    fn, fy = fr.normal, fr.shear[..., 1]
    tilt = np.degrees(np.arctan2(fy, fn))
    # the two flats either side of the edge (rows 7 and 8) tilt by ± the same angle
    np.testing.assert_allclose(tilt[8, 2:14], -tilt[7, 2:14], atol=1e-6)
    assert np.all((tilt[8, 2:14] > 5.0) & (tilt[8, 2:14] <= 30.0 + 1e-9))
    # outward at a convex edge: the object pushes the pad away from the edge line
    assert np.all(fy[8, 2:14] > 0) and np.all(fy[7, 2:14] < 0)
    n = fr.truth.face_normals
    faces = fr.truth.box_face_ids
    assert len(faces) == 2
    np.testing.assert_allclose(n[faces[0]][1], -n[faces[1]][1], atol=1e-9)
    assert abs(n[faces[0]][1]) == pytest.approx(0.5, abs=1e-6)


def test_flat_face_force_is_perpendicular(pad):
    obj, T = flat_box_object(6e-3, 4e-3)
    fr = simulate(pad, obj, T, normal_force=2.0)
    np.testing.assert_allclose(fr.shear, 0.0, atol=1e-15)
    # pressure is highest at the punch rim (Boussinesq), lowest inside
    fn = fr.normal
    assert fn[8, 5] > fn[8, 7] and fn[6, 8] > fn[7, 8]
    np.testing.assert_array_equal(fr.truth.boxes, [[5, 6, 11, 10]])


def test_button_rim_wraps_and_tilts_outward(pad):
    fr = simulate(pad, "button_round", normal_force=2.0, offset=2e-3)
    cx = 2e-3
    c = pad.taxel_centers() - [cx, 0.0]
    sh = fr.shear
    fn = fr.normal
    mag = np.hypot(*np.moveaxis(sh, -1, 0))
    rim = (mag > 0.1 * mag.max()) & (fn > 0)
    assert rim.sum() >= 8
    radial = np.sum(sh * c, axis=-1)[rim] / (mag[rim] * np.linalg.norm(c[rim], axis=-1))
    assert np.all(radial > 0.5)  # pushes the pad outward, i.e. squeezes the cap inward
    r = np.linalg.norm(c, axis=-1)
    assert np.all(mag[r < 2e-3] < 1e-9)  # flat top: perpendicular
    assert len(fr.truth.boxes) == 1


CASES = [
    ("button_round", {}, 2.0, (0.3, -0.2), 4e-4),
    ("button_rect", {"angle": 0.4}, 1.5, (0.2, 0.1), 5e-4),
    ("button_irregular", {"offset": 1e-3}, 3.0, (-0.5, 0.0), -6e-4),
    ("screwdriver", {"offset": -0.04}, 6.0, (0.0, 0.68), 0.012),
    (
        "screwdriver",
        {"offset": -0.02, "angle": 0.5, "surface": "handle_flute"},
        4.0,
        (0.3, 0.3),
        -0.004,
    ),
    ("hex_key", {"roll": np.pi / 6, "angle": -0.3}, 3.0, (0.4, 0.2), 2e-3),
    ("hex_key", {}, 2.0, (0.0, -0.3), 1e-3),
    ("star_key", {"lateral": 1e-3}, 2.5, (0.2, 0.0), 1e-3),
    ("knob_eccentric", {"surface": "rim_far"}, 3.0, (0.5, 0.4), 2e-3),
]


@pytest.mark.parametrize("name,pose,fn,ft,mz", CASES)
def test_taxel_forces_sum_to_the_applied_load(pad, name, pose, fn, ft, mz):
    fr = simulate(pad, name, normal_force=fn, tangential_force=ft, torsion=mz, **pose)
    tr = fr.truth
    assert not fr.saturated.any() and not tr.gross_slip
    applied = np.array([ft[0], ft[1], fn])
    np.testing.assert_allclose(fr.total_force, applied, atol=0.01 * np.linalg.norm(applied))
    assert fr.torsion == pytest.approx(mz, rel=0.02)
    np.testing.assert_allclose(tr.applied_force, applied)
    assert tr.held_torsion == pytest.approx(fr.torsion)


def test_small_pad_sums_too():
    pad = get_pad("uskin_4x4")
    fr = simulate(
        pad,
        "button_round",
        normal_force=4.0,
        tangential_force=(0.5, 0.5),
        torsion=2e-3,
        offset=1e-3,
    )
    np.testing.assert_allclose(fr.total_force, [0.5, 0.5, 4.0], rtol=1e-3)
    assert fr.torsion == pytest.approx(2e-3, rel=0.02)


def test_stick_slip_grows_with_tangential_load_and_gross_slip_beyond_mu_n(pad):
    obj = get_object("button_round")
    mu, fn = obj.material.mu, 2.0
    fracs = []
    for f in (0.1, 0.4, 0.7, 0.9, 0.99):
        fr = simulate(pad, obj, normal_force=fn, tangential_force=(f * mu * fn, 0.0))
        assert not fr.truth.gross_slip
        assert fr.total_force[0] == pytest.approx(f * mu * fn, rel=1e-6)
        fracs.append(fr.truth.slip_fraction)
    assert all(b > a for a, b in zip(fracs, fracs[1:]))
    assert fracs[-1] > 0.5
    fr = simulate(pad, obj, normal_force=fn, tangential_force=(0.0, 1.2 * mu * fn))
    assert fr.truth.gross_slip and fr.truth.slip_fraction == 1.0
    assert fr.total_force[1] == pytest.approx(mu * fn, rel=1e-3)  # all friction can give
    assert fr.truth.held_force[1] == pytest.approx(mu * fn, rel=1e-3)
    assert fr.truth.applied_force[1] == pytest.approx(1.2 * mu * fn)
    # torsion alone beyond the soft-finger limit also slips
    big = simulate(pad, obj, normal_force=fn, torsion=mu * fn * 4e-3)
    assert big.truth.gross_slip


def test_depth_control_agrees_with_load_control(pad):
    a = simulate(pad, "button_rect", normal_force=2.0)
    b = simulate(pad, "button_rect", depth=a.truth.approach)
    assert b.truth.approach == pytest.approx(a.truth.approach)
    assert b.total_force[2] == pytest.approx(2.0, rel=0.01)
    assert b.truth.applied_force[2] == pytest.approx(b.total_force[2])


def test_ground_truth_pose_and_cog(pad):
    obj = get_object("screwdriver")
    fr = simulate(pad, obj, normal_force=2.0, offset=-0.03, angle=0.25)
    tr = fr.truth
    assert tr.cog_offset == pytest.approx(-0.03, abs=1e-9)
    assert tr.axis_angle == pytest.approx(0.25, abs=1e-9)
    axis = np.array([np.cos(0.25), np.sin(0.25), 0.0])
    np.testing.assert_allclose(tr.cog_offset_in_pad, 0.03 * axis, atol=1e-9)
    T = tr.transform_object_to_pad
    np.testing.assert_allclose(tr.cog_in_pad, T[:3, :3] @ obj.cog_in_object + T[:3, 3])
    np.testing.assert_allclose(T, obj.pose_on_pad(offset=-0.03, angle=0.25))
    # every taxel in contact lies inside a box; boxes are in taxel coordinates
    assert tr.contact_mask.any()
    rr, cc = np.nonzero(tr.contact_mask)
    x1, y1, x2, y2 = tr.region_boxes[0]
    assert x1 <= cc.min() and y1 <= rr.min() and x2 == cc.max() + 1 and y2 == rr.max() + 1
    assert tr.box_labels == ("screwdriver",) * len(tr.boxes)
    assert np.all(tr.face_id[~tr.contact_mask] == -1)


def test_saturation_is_recorded_not_hidden(pad):
    # a low-range pad: saturating the default pad (0.5 N per taxel) needs ~10 N, an
    # indentation near its 3 mm elastomer thickness (40 N would need 6.4 mm)
    pad = replace(pad, name="low_range_16x16", normal_range=0.1)
    fr = simulate(pad, "hex_key", normal_force=4.0, roll=np.pi / 6)
    assert fr.saturated.any()
    over = np.abs(fr.forces) / pad.full_scale
    assert over.max() > 1.0  # the ideal frame keeps the true value
    meas = simulate(pad, "hex_key", normal_force=4.0, roll=np.pi / 6, sensor="none")
    np.testing.assert_array_equal(meas.saturated, fr.saturated)
    assert np.abs(meas.forces / pad.full_scale).max() == pytest.approx(1.0)


def test_deterministic_for_a_seed(pad):
    kw = dict(normal_force=2.0, tangential_force=(0.2, 0.1), torsion=3e-4, offset=1e-3)
    a = simulate(pad, "button_rect", sensor="default", seed=4, **kw)
    b = simulate(pad, "button_rect", sensor="default", seed=4, **kw)
    c = simulate(pad, "button_rect", sensor="default", seed=5, **kw)
    np.testing.assert_array_equal(a.forces, b.forces)
    assert not np.array_equal(np.nan_to_num(a.forces), np.nan_to_num(c.forces))
    ideal = simulate(pad, "button_rect", **kw)
    np.testing.assert_array_equal(ideal.forces, simulate(pad, "button_rect", **kw).forces)
    assert a.measured and not ideal.measured
    assert np.isnan(a.forces).any()  # 5 % dead taxels read NaN in "default"


def test_warm_start_gives_the_same_physics(pad):
    obj = get_object("button_round")
    cold = PadSimulator(pad, tol=1e-8)
    warm = PadSimulator(pad, tol=1e-8, warm_start=True)
    for x in (0.0, 1e-3, 2e-3):
        a = cold.simulate(obj, normal_force=2.0, offset=x)
        b = warm.simulate(obj, normal_force=2.0, offset=x)
        np.testing.assert_allclose(a.forces, b.forces, atol=1e-6)


def test_a_frame_without_its_truth_has_the_same_forces(pad):
    """``with_truth=False`` skips the ground truth only: the same forces, to the bit,
    with and without a sensor; a flag that is not a bool is refused by name."""
    sim = PadSimulator(pad)
    kw = dict(normal_force=2.5, surface="long_arm_edge", angle=0.4, tangential_force=(0.05, 0))
    full = sim.simulate("hex_key", **kw)
    bare = sim.simulate("hex_key", with_truth=False, **kw)
    assert full.truth is not None and bare.truth is None
    np.testing.assert_array_equal(full.forces, bare.forces)
    read = sim.simulate("hex_key", with_truth=False, sensor="default", seed=3, **kw)
    np.testing.assert_array_equal(
        read.forces, sim.simulate("hex_key", sensor="default", seed=3, **kw).forces
    )
    with pytest.raises(InputError, match="with_truth"):
        sim.simulate("hex_key", with_truth="no", **kw)


def test_bad_inputs_raise_clear_errors(pad):
    with pytest.raises(UnknownNameError) as info:
        simulate(pad, "spanner")
    assert "hex_key" in str(info.value)
    with pytest.raises(UnknownNameError):
        simulate("no_such_pad", "hex_key")
    with pytest.raises(NegativeValueError) as info:
        simulate(pad, "hex_key", normal_force=-1.0)
    assert "normal_force" in str(info.value)
    with pytest.raises(NonFiniteError):
        simulate(pad, "hex_key", tangential_force=(np.nan, 0.0))
    with pytest.raises(ShapeError):
        simulate(pad, "hex_key", tangential_force=(1.0, 0.0, 0.0))
    with pytest.raises(ShapeError):
        simulate(pad, "hex_key", np.eye(3))
    with pytest.raises(InputError):
        simulate(pad, "hex_key", normal_force=1.0, depth=1e-4)
    with pytest.raises(InputError):
        simulate(pad, "hex_key", np.eye(4), offset=1e-3)
    with pytest.raises(InputError):
        simulate(pad, "hex_key", torsion=float("inf"))
    with pytest.raises(NegativeValueError):
        simulate(pad, "hex_key", depth=-1e-4)
    with pytest.raises(NegativeValueError, match="seed=-1: expected a non-negative integer"):
        simulate(pad, "hex_key", sensor="default", seed=-1)


def test_unknown_keyword_names_it_and_lists_the_pose_arguments(pad):
    with pytest.raises(InputError) as info:
        simulate(pad, "hex_key", force=2.0)  # a typo of normal_force
    msg = str(info.value)
    assert msg.startswith("force=2.0: ") and "unknown keyword 'force'" in msg
    assert "angle, lateral, offset, pad_size, roll, surface" in msg and "normal_force" in msg
    assert not isinstance(info.value, TypeError)


def test_indentation_beyond_the_elastomer_thickness_is_rejected(pad):
    assert pad.thickness == pytest.approx(3e-3)
    with pytest.raises(OutOfRangeError, match=r"depth=0\.05: .*thickness 0\.003 m"):
        simulate(pad, "hex_key", depth=50e-3)
    with pytest.raises(OutOfRangeError, match="depth"):
        simulate(pad, "hex_key", depth=3 * pad.thickness)  # at the limit: rejected too
    assert simulate(pad, "hex_key", depth=0.9 * pad.thickness).total_force[2] > 0
    # past one thickness the half-space extrapolates (a button pressed past its travel)
    assert simulate(pad, "hex_key", depth=1.5 * pad.thickness).total_force[2] > 0
    # load control: the approach the load needs is checked after the solve
    with pytest.raises(OutOfRangeError) as info:
        simulate(pad, "hex_key", normal_force=1e9)
    msg = str(info.value)
    assert "normal_force=1000000000.0" in msg and "indentation of" in msg and "0.003 m" in msg
    # between 1 and INDENTATION_LIMIT thicknesses the half-space extrapolates (a
    # closed loop that squeezes must not stop): 40 N needs 6.4 mm, 2.1 thicknesses
    deep = simulate(pad, "hex_key", normal_force=40.0, roll=np.pi / 6)
    assert deep.truth.approach > 2.0 * pad.thickness
    assert deep.total_force[2] == pytest.approx(40.0, rel=1e-3)
    with pytest.raises(OutOfRangeError, match="normal_force=200.0.*3 x its elastomer"):
        simulate(pad, "hex_key", normal_force=200.0, roll=np.pi / 6)
    # a pose above the pad: the indentation is the approach minus the first-touch gap
    T = get_object("hex_key").pose_on_pad()
    T[2, 3] += 1e-3
    assert simulate(pad, "hex_key", T, depth=3.5e-3).total_force[2] > 0
    with pytest.raises(OutOfRangeError, match="first-touch gap"):
        simulate(pad, "hex_key", T, depth=10.5e-3)


def test_indentation_limit_error_reads_clearly_and_carries_the_numbers(pad):
    """The limit error says what depth is accepted and how deep the given one indents
    (it read 'an indentation depth minus the first-touch gap ... below 3 x ...'), and
    carries the numbers a closed loop ends its trial with."""
    T = get_object("hex_key").pose_on_pad()
    T[2, 3] += 1e-3
    with pytest.raises(IndentationLimitError) as info:
        simulate(pad, "hex_key", T, depth=10.5e-3)
    err = info.value
    assert isinstance(err, OutOfRangeError) and err.argument == "depth"
    assert str(err) == (
        "depth=0.0105: expected a depth that indents pad 'fingertip_16x16' less than "
        "0.009 m, 3 x its elastomer thickness 0.003 m (it indents 0.0095 m: the depth "
        "minus the first-touch gap 0.001 m)"
    )
    assert err.indentation == pytest.approx(9.5e-3, abs=1e-6)
    assert err.limit == pytest.approx(INDENTATION_LIMIT * pad.thickness)
    assert err.first_touch == pytest.approx(1e-3, abs=1e-6)
    assert err.reason == (
        "pressed too deep: the pad would indent 9.5 mm, beyond the simulator's 9 mm "
        "limit (3 x the 3 mm elastomer of pad 'fingertip_16x16')"
    )
    with pytest.raises(IndentationLimitError) as info:
        simulate(pad, "hex_key", depth=50e-3)  # touching pose: no gap to mention
    assert str(info.value).endswith("(it indents 0.05 m)")
    with pytest.raises(IndentationLimitError) as info:
        simulate(pad, "hex_key", normal_force=200.0, roll=np.pi / 6)
    err = info.value
    assert err.argument == "normal_force" and err.indentation > err.limit
    assert str(err).startswith(
        "normal_force=200.0: expected a load that indents pad 'fingertip_16x16' less "
        "than 0.009 m, 3 x its elastomer thickness 0.003 m (it needs an indentation of "
    )


@pytest.mark.parametrize("temperature", [20.0, 199.0, 401.0, 1e6])
def test_temperature_outside_the_operating_range_is_rejected(pad, temperature):
    with pytest.raises(OutOfRangeError, match=r"temperature=.*\[200.0, 400.0\] K"):
        simulate(pad, "hex_key", temperature=temperature)


@pytest.mark.parametrize(
    "kwargs,name",
    [({"offset": 5}, "offset"), ({"offset": -0.07}, "offset"), ({"lateral": 2.0}, "lateral")],
)
def test_offset_and_lateral_off_the_pad_name_the_argument(pad, kwargs, name):
    """simulate(pad, obj, offset=5) (mm for m) failed as 'transform_object_to_pad=<pose>:
    expected a pose with the object over the pad footprint', naming neither."""
    with pytest.raises(OutOfRangeError) as info:
        simulate(pad, "hex_key", normal_force=2.0, **kwargs)
    err = info.value
    assert err.argument == name and err.value == kwargs[name]
    lo, hi = pose_ranges(get_object("hex_key"), pad)[name]
    msg = str(err)
    assert msg.startswith(f"{name}={kwargs[name]!r}: expected a")
    assert f"[{lo:.4g}, {hi:.4g}] m, where part of hex_key can lie over the 16 x 16 mm" in msg
    if kwargs.get("offset") == 5:
        assert msg.endswith("(5 m; given in mm? 5 mm = 0.005 m lies in the range)")


@pytest.mark.parametrize("name", ["hex_key", "star_key", "screwdriver", "knob_eccentric"])
def test_pose_ranges_are_where_the_object_can_lie_over_the_pad(pad, name):
    """Every sweep lies inside the ranges (no pose the catalogue uses is refused) and a
    pose just beyond them has nothing over the footprint (the check refuses only poses
    the simulator could not press)."""
    obj = get_object(name)
    x, y = PadSimulator(pad).x, PadSimulator(pad).y
    for angle in (0.0, 0.4, 0.5 * np.pi):
        ranges = pose_ranges(obj, pad, angle=angle)
        for cs in obj.contact_surfaces:
            lo, hi = ranges["offset"]
            assert lo < cs.sweep_range[0] and cs.sweep_range[1] < hi
            for off in (lo - 1e-4, hi + 1e-4):
                T = obj.pose_on_pad(cs.name, offset=off, angle=angle)
                assert not np.isfinite(obj.shape.surface_below(x, y, T).height).any()
            lo, hi = ranges["lateral"]
            for lat in (lo - 1e-4, hi + 1e-4):
                T = obj.pose_on_pad(cs.name, offset=0.0, angle=angle, lateral=lat)
                assert not np.isfinite(obj.shape.surface_below(x, y, T).height).any()
    for button in ("button_round", "button_rect", "button_irregular"):
        obj = get_object(button)
        r = pose_ranges(obj, pad)
        for key in ("offset", "lateral"):
            lo, hi = r[key]
            T = obj.pose_on_pad(**{key: hi + 1e-4})
            assert not np.isfinite(obj.shape.surface_below(x, y, T).height).any()


def test_truth_centre_of_pressure_of_an_off_centre_sphere(pad):
    # a sphere wholly inside the pad: its pressure is symmetric about the sphere's
    # centre, so the centre of pressure is that centre (to the fine grid's round-off)
    obj, T = sphere_object(10e-3, center_xy=(1.3e-3, -0.7e-3))
    fr = PadSimulator(pad, tol=1e-8).simulate(
        obj, T, normal_force=1.0, tangential_force=(0.05, -0.03), torsion=2e-4
    )
    np.testing.assert_allclose(fr.truth.centre_of_pressure, [1.3e-3, -0.7e-3], atol=2e-6)
    np.testing.assert_allclose(fr.centre_of_pressure, [1.3e-3, -0.7e-3], atol=5e-6)
    assert fr.torsion == pytest.approx(2e-4, rel=1e-3)


def test_held_force_counts_the_conforming_traction(pad):
    # one face tilted by 5 deg over the pad (the wedge's edge lies beyond the border):
    # the conforming traction alone sums to -tan(5 deg) N along y, and friction holds
    # the rest, so the held load is the applied one (zero shear) and the frame's sum
    obj, T = wedge_object(np.deg2rad(5.0), center_xy=(0.0, 9e-3))
    sim = PadSimulator(pad)
    fr = sim.simulate(obj, T, normal_force=1.0)
    field = sim.last_field
    conf = field.conforming.sum(axis=(0, 1)) * field.cell_area
    assert conf[1] == pytest.approx(-np.tan(np.deg2rad(5.0)), rel=1e-9)
    assert not fr.truth.gross_slip
    np.testing.assert_allclose(fr.truth.held_force, fr.truth.applied_force, atol=1e-9)
    np.testing.assert_allclose(fr.truth.held_force, fr.total_force, atol=1e-9)


def test_contact_torsion_is_the_moment_of_the_whole_traction_field(pad):
    # a screwdriver shaft across the pad at 0.5 rad: its conforming traction alone
    # carries about a third of the torsion (3e-4 of 1e-3 N m); truth.contact_torsion
    # is the moment of the fine-grid traction (conforming + friction) about the centre
    # of pressure, the frame's taxel torsion the requested one
    sim = PadSimulator(pad)
    fr = sim.simulate(get_object("screwdriver"), normal_force=3.0, torsion=1e-3, angle=0.5)
    f = sim.last_field
    cx, cy = fr.truth.centre_of_pressure
    rx, ry = f.x - cx, f.y - cy

    def moment(q):
        return f.cell_area * float(np.sum(rx * q[..., 1] - ry * q[..., 0]))

    assert moment(f.conforming) > 2e-4
    assert fr.truth.contact_torsion == pytest.approx(moment(f.traction), rel=1e-9)
    assert fr.torsion == pytest.approx(1e-3, rel=1e-3)


def test_friction_coefficient_of_a_percentage_is_refused(pad):
    """mu=60.5 (a percentage typed for 0.605) made a contact no load could slide: a tangential
    load of 1.5 mu_true N held in stick. It is refused naming obj.material.mu (the
    friction cones' MAX_MU, 5); 0, a frictionless indenter, and 0.5 keep their physics:
    at 0.5 a load of 1.5 N on a 2 N press slides, carrying mu N = 1.0 N."""
    from tactile_grasp.sensor.indenters import IndenterMaterial

    for mu in (60.5, 5.01):
        with pytest.raises(OutOfRangeError, match=rf"mu={mu!r}: .*percentage"):
            IndenterMaterial(mu=mu)  # refused where it is made, too
        obj, T = sphere_object(10e-3, IndenterMaterial(mu=0.5))
        object.__setattr__(obj.material, "mu", mu)  # a material made some other way
        with pytest.raises(OutOfRangeError, match=rf"obj.material.mu={mu!r}: .*percentage"):
            simulate(pad, obj, T, normal_force=2.0)
    obj, T = sphere_object(10e-3, IndenterMaterial(mu=0.5))
    fr = simulate(pad, obj, T, normal_force=2.0, tangential_force=(1.5, 0.0))
    assert fr.truth.gross_slip and fr.total_force[0] == pytest.approx(1.0, rel=1e-3)
    obj, T = sphere_object(10e-3, IndenterMaterial(mu=0.0))
    fr = simulate(pad, obj, T, normal_force=2.0)
    assert fr.total_force[2] == pytest.approx(2.0) and fr.truth.friction_coefficient == 0.0


def test_pad_simulator_options_are_a_flag_and_a_count(pad):
    """warm_start="no" was bool("no") = True and max_iter=2.7 silently 2; both are
    refused naming the argument. Valid options solve the same physics: a 10 mm sphere
    under 2 N, warm or cold, carries 2 N with Hertz's approach within 1 %."""
    for kw, name in (({"warm_start": "no"}, "warm_start"), ({"max_iter": 2.7}, "max_iter")):
        with pytest.raises(InputError, match=name):
            PadSimulator(pad, **kw)
    with pytest.raises(InputError, match="max_iter=0"):
        PadSimulator(pad, max_iter=0)
    obj, T = sphere_object(10e-3)
    ref = hertz_sphere(2.0, 10e-3, effective_modulus(pad.E, pad.nu, 200e9, 0.3))
    for warm in (False, True):
        fr = PadSimulator(pad, warm_start=warm, max_iter=np.int64(300)).simulate(
            obj, T, normal_force=2.0
        )
        assert fr.total_force[2] == pytest.approx(2.0)
        assert fr.truth.approach == pytest.approx(ref.approach, rel=0.01)
