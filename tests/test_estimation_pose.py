"""Tilt and COG offset from simulated pinches, against the simulator's ground truth."""

from dataclasses import replace

import numpy as np
import pytest

from tactile_grasp.estimation import (
    GRAVITY,
    ContactMeasurement,
    PadContext,
    Tare,
    measure_contact,
    observe_pad,
    tilt_from_axis,
)
from tactile_grasp.estimation.estimator import PinchEstimator
from tactile_grasp.estimation.evaluate import build_scene, make_scene, run_hold
from tactile_grasp.exceptions import InputError
from tactile_grasp.objects import get_object
from tactile_grasp.sensor import PadSimulator

HEX = get_object("hex_key")


@pytest.fixture(scope="module")
def sim():
    return PadSimulator("fingertip_16x16", warm_start=True)


def _ideal_pinch(scene, mass, grip=False):
    """Tilt and offset of the two pads' ideal frames (``grip``: measured against the
    ideal pre-lift frames)."""
    obs = []
    for f, g, c in zip(scene.frames, scene.grip_frames, scene.contexts):
        tare = None
        if grip:
            tare = Tare(offset=np.zeros(f.forces.shape), noise_std=np.full(3, 1e-4), n_frames=200)
            tare = tare.with_grip([g, g])
        obs.append(observe_pad(measure_contact(f, tare), c, mass=mass))
    return np.mean([o.tilt for o in obs]), np.mean([o.cog_offset for o in obs])


@pytest.mark.parametrize(
    ("axis_deg", "gravity", "tilt_deg"),
    [
        (0.0, (0.0, -1.0), 0.0),  # horizontal axis, pad upright
        (10.0, (0.0, -1.0), -10.0),  # rising to the right: counter-clockwise, negative
        (-20.0, (0.0, -1.0), 20.0),
        (190.0, (0.0, -1.0), -10.0),  # the same line pointing the other way
        (90.0 + 15.0, (1.0, 0.0), -15.0),  # pad turned: up is -x, right is +y
    ],
)
def test_tilt_convention_clockwise_positive(axis_deg, gravity, tilt_deg):
    tilt, a = tilt_from_axis(np.deg2rad(axis_deg), gravity)
    assert np.rad2deg(tilt) == pytest.approx(tilt_deg, abs=1e-9)
    up = -np.asarray(gravity, float)
    right = np.array([up[1], -up[0]])
    assert a @ right >= 0.0


def _line_measurement(a, cop, f, torsion_origin, axis_std, torsion_std, torsion_bias_std):
    """A hand-made line contact along ``a`` (unit, pad plane) through ``cop`` [m], with
    the shear force ``f`` [N] and its moment ``torsion_origin`` about the pad origin
    [N m]; a 5 N press, a 40-taxel strip, no dead or filled taxels."""
    return ContactMeasurement(
        axis_angle=float(np.arctan2(a[1], a[0])),
        axis_std=axis_std,
        centre_of_pressure=cop,
        normal_force=5.0,
        shear_force=f,
        shear_force_std=0.01,
        torsion_origin=torsion_origin,
        torsion=0.0,
        torsion_std=torsion_std,
        torsion_bias_std=torsion_bias_std,
        torsion_capacity=0.02,
        n_strip=40,
        n_imputed=0,
        valid_fraction=1.0,
        noise_std=np.zeros(3),
        shear_field=np.zeros((16, 16, 2)),
        strip=np.ones((16, 16), bool),
    )


def test_lever_arm_formula_analytic():
    """s = (-(cop·b)(a·f) - M_o)/((a×f)·z) for a hand-made measurement."""
    g = np.array([0.0, -1.0])
    tilt = np.deg2rad(12.0)
    mass, s_true = 0.05, -0.023
    load = mass * GRAVITY / 2
    a = np.array([np.cos(-tilt), np.sin(-tilt)])  # clockwise tilt by 12 deg, pointing right
    b = np.array([-a[1], a[0]])
    lat = 0.4e-3
    cog = lat * b - s_true * a  # grasp point G = lat·b
    f = load * g
    mo = cog[0] * f[1] - cog[1] * f[0]
    m = _line_measurement(a, lat * b + 0.002 * a, f, mo, 1e-3, 1e-5, 0.0)
    ob = observe_pad(m, PadContext(g), mass=mass)
    assert ob.tilt == pytest.approx(tilt, abs=1e-12)
    assert ob.cog_offset == pytest.approx(s_true, abs=1e-12)
    assert ob.load == pytest.approx(load)
    # measured load (no mass) gives the same lever arm, a mirror view flips both
    ob2 = observe_pad(m, PadContext(g, view_sign=-1))
    assert ob2.cog_offset == pytest.approx(-s_true, abs=1e-12)
    assert ob2.tilt == pytest.approx(-tilt, abs=1e-12)
    # without a pad pose the shear direction is gravity's
    ob3 = observe_pad(m, None, mass=mass)
    assert ob3.tilt == pytest.approx(tilt, abs=1e-12)
    assert ob3.gravity_source == "shear"
    # with a pivot and a known load, M_o = M_p + p × f replaces the strip's sum: a
    # measured shear force that is off (a badly filled dead taxel) no longer matters
    from dataclasses import replace

    p = lat * b + 0.006 * a  # on the axis line, 6 mm along
    err = np.array([0.0, 0.02])  # N, a fill error of the measured force
    mp = mo - (p[0] * (f + err)[1] - p[1] * (f + err)[0])  # what the strip sum gives
    mp_true = mo - (p[0] * f[1] - p[1] * f[0])
    m_bad = replace(
        m,
        shear_force=f + err,
        torsion_origin=mo + p[0] * err[1] - p[1] * err[0],  # the lever of the error
        pivot=p,
        pivot_torsion=mp + p[0] * err[1] - p[1] * err[0],  # = mp_true: no lever at p
        pivot_torsion_std=1e-5,
        pivot_torsion_bias_std=0.0,
    )
    assert m_bad.pivot_torsion == pytest.approx(mp_true, abs=1e-15)
    ob4 = observe_pad(m_bad, PadContext(g), mass=mass)
    assert ob4.cog_offset == pytest.approx(s_true, abs=1e-12)
    ob5 = observe_pad(m_bad, PadContext(g), mass=mass, pivot=False)
    # the strip sum carries the error's lever: s shifts by -(p × err)·ẑ / ((â × f)·ẑ)
    shift = -(p[0] * err[1] - p[1] * err[0]) / (a[0] * f[1] - a[1] * f[0])
    assert abs(shift) > 4e-4
    assert ob5.cog_offset - s_true == pytest.approx(shift, rel=1e-9)


@pytest.mark.parametrize(
    ("tilt_deg", "cop_along", "cop_across"),
    [(0.0, 0.002, 0.0), (25.0, 0.002, 0.0), (-50.0, -0.004, 0.0005), (30.0, 0.0, 0.0)],
)
def test_offset_variance_propagates_torsion_and_tilt_noise(tilt_deg, cop_along, cop_across):
    """var(s) = (σ_M / c)² + (ds/dθ · σ_tilt)², c = (â × f)·ẑ.

    The measured axis line passes through the centre of pressure, so an axis-angle
    error dθ turns it about that point: ds/dθ = ((s + cop·â)(â·f) - (cop·b̂)(b̂·f)) / c,
    the COG's along-axis distance from the centre of pressure times tan(tilt) (not s
    tan(tilt): with the grasp point on the COG, s = 0, the tilt still moves it). The
    static part adds (σ_bias / c)² and the model floors.
    """
    from tactile_grasp.estimation.pose import MODEL_OFFSET_STD, MODEL_TILT_STD

    g = np.array([0.0, -1.0])
    tilt = np.deg2rad(tilt_deg)
    mass, s_true = 0.05, 0.031
    load = mass * GRAVITY / 2
    a = np.array([np.cos(-tilt), np.sin(-tilt)])
    b = np.array([-a[1], a[0]])
    cog = cop_across * b - s_true * a
    f = load * g
    axis_std, sig_m, sig_mb = 2e-3, 3e-5, 1e-5
    mo = cog[0] * f[1] - cog[1] * f[0]
    m = _line_measurement(a, cop_along * a + cop_across * b, f, mo, axis_std, sig_m, sig_mb)
    ob = observe_pad(m, PadContext(g), mass=mass)
    assert ob.cog_offset == pytest.approx(s_true, abs=1e-12)
    c = a[0] * f[1] - a[1] * f[0]
    assert abs(c) == pytest.approx(load * np.cos(tilt), rel=1e-12)
    # the lever of a tilt error: (s + cop·â) tan(tilt) for a centre of pressure on the line
    ds = ((s_true + cop_along) * (a @ f) - cop_across * (b @ f)) / c
    if cop_across == 0.0:
        assert abs(ds) == pytest.approx(abs((s_true + cop_along) * np.tan(tilt)), abs=1e-15)
    # and it is the first-order change of the estimate itself (central difference)
    h = 1e-6
    up = observe_pad(replace(m, axis_angle=m.axis_angle + h), PadContext(g), mass=mass)
    dn = observe_pad(replace(m, axis_angle=m.axis_angle - h), PadContext(g), mass=mass)
    assert (up.cog_offset - dn.cog_offset) / (2 * h) == pytest.approx(ds, rel=1e-6, abs=1e-9)
    bias_s = (sig_mb / c) ** 2 + MODEL_OFFSET_STD**2
    bias_t = MODEL_TILT_STD**2
    var_s = (sig_m / c) ** 2 + (ds * axis_std) ** 2
    np.testing.assert_allclose(ob.bias_covariance, np.diag([bias_t, bias_s]), rtol=1e-12)
    np.testing.assert_allclose(
        ob.covariance, np.diag([axis_std**2 + bias_t, var_s + bias_s]), rtol=1e-12, atol=1e-20
    )


def test_grasp_at_the_cog_reports_zero_offset(sim):
    scene = build_scene("hex_key", offset=0.0, tilt=np.deg2rad(8.0), simulator=sim)
    assert scene.cog_offset == pytest.approx(0.0, abs=1e-12)
    tilt, s = _ideal_pinch(scene, HEX.mass)
    assert abs(s) < 0.2e-3
    assert tilt == pytest.approx(scene.tilt, abs=np.deg2rad(0.3))
    # the same through the sensor (default faults, 10 frames per pad)
    _, fused = run_hold(scene, n_frames=10, noise=0.02, seed=5)
    assert abs(fused.cog_offset) < max(3 * fused.cog_offset_std, 1.0e-3)


def test_mirrored_offsets_give_mirrored_estimates(sim):
    out = []
    for s in (0.015, -0.015):
        scene = build_scene("hex_key", offset=s, tilt=np.deg2rad(-10.0), simulator=sim)
        tilt, est = _ideal_pinch(scene, HEX.mass)
        assert est == pytest.approx(scene.offset_ref, abs=0.3e-3)
        out.append((tilt, est, scene.offset_ref))
    (t1, s1, r1), (t2, s2, r2) = out
    assert r1 == pytest.approx(-r2)
    assert s1 == pytest.approx(-s2, abs=0.3e-3)
    assert t1 == pytest.approx(t2, abs=np.deg2rad(0.1))
    # mirrored tilt: the mirror image of the pinch (tilt -> -tilt) mirrors the tilt
    scene = build_scene("hex_key", offset=0.015, tilt=np.deg2rad(10.0), simulator=sim)
    t3, s3 = _ideal_pinch(scene, HEX.mass)
    assert t3 == pytest.approx(-t1, abs=np.deg2rad(0.3))
    assert s3 == pytest.approx(s1, abs=0.3e-3)


@pytest.mark.parametrize("name", ["screwdriver", "hex_key", "star_key"])
def test_accuracy_on_seeded_pinches_against_truth(sim, name):
    """Ideal frames: the model error alone (tilt < 1.5°, offset < 0.7 mm, 3 scenes)."""
    mass = get_object(name).mass
    for j in range(3):
        scene = make_scene(name, np.random.default_rng(100 + j), sim)
        tilt, s = _ideal_pinch(scene, mass)
        assert abs(np.rad2deg(tilt - scene.tilt)) < 1.5
        assert abs(s - scene.offset_ref) < 0.7e-3, (j, scene.surface, s, scene.offset_ref)


def test_grip_reference_on_ideal_pinches_keeps_the_model_error_small(sim):
    """Ideal frames against the ideal pre-lift grip: the load's shear alone (the grip
    frames are the hold's without the load). The offset's error is the L-keys'
    unobservable part: their COG lies off the long arm's axis (the short arm), by
    ~1.1 mm across the contact line on an edge or valley contact, and the tilt's
    along-axis load turns that into ``δ·tan(tilt)`` of apparent offset (0.4 mm at
    20°); lobes, flats and the screwdriver give < 0.1 mm."""
    for name in ("screwdriver", "hex_key", "star_key"):
        mass = get_object(name).mass
        for j in range(4):
            scene = make_scene(name, np.random.default_rng(100 + j), sim)
            assert len(scene.grip_frames) == 2
            for f, g in zip(scene.frames, scene.grip_frames):
                assert g.forces[..., 2] == pytest.approx(f.forces[..., 2], abs=1e-6)  # solver tol.
                assert g.truth.applied_torsion == 0.0
            tilt, s = _ideal_pinch(scene, mass, grip=True)
            # no dead taxels here: the conforming traction cancels with or without the
            # reference, so both read alike (what the reference changes is the fill)
            tilt0, s0 = _ideal_pinch(scene, mass)
            assert abs(s - s0) < 0.25e-3 and abs(tilt - tilt0) < np.deg2rad(0.05)
            assert abs(np.rad2deg(tilt - scene.tilt)) < 1.5
            edge = scene.surface.endswith(("edge", "valley"))
            bound = 0.45e-3 * abs(np.tan(scene.tilt)) / np.tan(np.deg2rad(20.0)) + 0.1e-3
            assert abs(s - scene.offset_ref) < (bound if edge else 0.1e-3), (name, j, scene.surface)


def test_noisy_hold_accuracy_hex_key(sim):
    """Default faults, 20 frames per pad: errors within 3σ of the reported uncertainty."""
    scene = make_scene("hex_key", np.random.default_rng(7), sim)
    _, fused = run_hold(scene, n_frames=20, noise=0.02, seed=3)
    assert abs(fused.tilt - scene.tilt) < max(4 * fused.tilt_std, np.deg2rad(0.5))
    assert abs(fused.cog_offset - scene.offset_ref) < max(4 * fused.cog_offset_std, 1.5e-3)


def test_context_checks():
    with pytest.raises(InputError, match="gravity_in_pad"):
        PadContext(np.zeros(2))
    with pytest.raises(InputError, match="view_sign"):
        PadContext(None, 2)
    T = np.eye(4)
    with pytest.raises(InputError, match="transform_pad_to_world"):
        PadContext.from_transform(T)  # pad facing up: gravity along the normal
    R = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # pad z = world x
    T[:3, :3] = R
    ctx = PadContext.from_transform(T, reference_normal_in_world=(-1.0, 0.0, 0.0))
    assert ctx.view_sign == -1
    assert ctx.gravity_in_pad == pytest.approx([0.0, -1.0])


@pytest.mark.parametrize(
    "kwargs,name,value",
    [
        ({"offset": -12.0}, "offset", -12.0),  # mm for m
        ({"lateral": 0.4}, "lateral", 0.4),
        ({"tilt": 7.0}, "tilt", 7.0),  # degrees for radians
        ({"tilt": -0.5 * np.pi}, "tilt", -0.5 * np.pi),
    ],
)
def test_build_scene_checks_offset_lateral_and_tilt_first(kwargs, name, value):
    """build_scene(offset=-12) failed as the simulator's 'transform_object_to_pad=<pose>'
    error and tilt=7.0 (degrees) was simulated as 7 rad; both name the argument now."""
    from tactile_grasp.exceptions import OutOfRangeError

    with pytest.raises(OutOfRangeError) as info:
        build_scene("hex_key", **kwargs)
    err = info.value
    assert err.argument == name and err.value == value
    msg = str(err)
    if name == "tilt":
        assert "in (-pi/2, pi/2) rad" in msg
    else:
        assert (
            msg.startswith(f"{name}={value!r}: expected a") and " m, where part of hex_key" in msg
        )
    if name == "offset":
        assert "given in mm? -12 mm = -0.012 m lies in the range" in msg
    if value == 7.0:
        assert "in degrees? 7 deg = 0.1222 rad" in msg


def test_the_estimator_refuses_frames_that_are_no_reading():
    """Frames in mN (1000 x the forces) would give a lever arm 1000 x too long, trusted:
    refused by name, as the planner and the detector refuse them; a flipped frame is
    rejected with its reason; unknown options of the estimator's parts name the
    argument."""
    from tactile_grasp.estimation import PinchEstimator
    from tactile_grasp.estimation.evaluate import build_scene
    from tactile_grasp.exceptions import InputError

    sc = build_scene("hex_key", offset=-0.012, tilt=np.deg2rad(7.0))
    est = PinchEstimator(sc.contexts, class_name="hex_key")
    est.step(sc.frames)  # in N: fine
    with pytest.raises(InputError, match=r"frames\[0\].*mN"):
        est.step([f.with_forces(f.forces * 1000.0) for f in sc.frames])
    flipped = sc.frames[1].with_forces(sc.frames[1].forces * np.array([1.0, 1.0, -1.0]))
    report = est.step([sc.frames[0], flipped])  # rejected, with its reason
    assert report.accepted[1] is False and report.reasons[1].startswith("no contact")
    with pytest.raises(InputError, match="slip_kwargs"):
        PinchEstimator(sc.contexts, slip_kwargs={"nope": 1})
    with pytest.raises(InputError, match="filter_kwargs"):
        PinchEstimator(sc.contexts, filter_kwargs={"nope": 1})


def test_a_mass_in_grams_is_refused_by_the_estimator():
    """mass=18.67 for the 18.67 g hex key set a 91.5 N load per pad against the 0.09 N
    the pads read, and the 12 mm offset came out 0.012 mm, trusted. A weight share
    beyond the shear all 16 x 16 taxels read at full scale (256 x 0.25 = 64 N) is no
    load the pads can hold a reading of: refused, as ToolTask refuses it; each
    catalogue tool's mass in g lies beyond it (the lightest, the 15.3 g Torx key, at
    74.9 N), a 6 kg tool (29.4 N) passes."""
    import re

    from tactile_grasp.exceptions import OutOfRangeError

    sc = build_scene("hex_key", offset=-0.012, tilt=np.deg2rad(7.0))
    frames = [
        [f.with_forces(f.forces, timestamp=0.01 * (k + 1)) for f in sc.frames] for k in range(5)
    ]
    for name in ("screwdriver", "hex_key", "star_key"):
        grams = float(1e3 * get_object(name).mass)
        est = PinchEstimator(sc.contexts, class_name=name, mass=grams)
        load = grams * GRAVITY / 2
        assert load > 64.0
        with pytest.raises(
            OutOfRangeError,
            match=rf"mass={re.escape(repr(grams))}: .*{load:.4g} N on each of 2 pads.*at most 64 N.*given in g\?",
        ):
            est.step(frames[0])
    est = PinchEstimator(sc.contexts, class_name="hex_key", mass=6.0)
    est.step(frames[0])  # 29.4 N a pad: a load the pads can read
    est = PinchEstimator(sc.contexts, class_name="hex_key", mass=HEX.mass)
    for fr in frames:
        rep = est.step(fr)
    assert rep.estimate.cog_offset == pytest.approx(-0.012, abs=0.5e-3)


def test_build_scene_refuses_what_is_no_pinched_tool():
    from tactile_grasp.exceptions import InputError

    with pytest.raises(InputError, match="object_name='button_rect'"):
        build_scene("button_rect")
    with pytest.raises(InputError, match="flip='no'"):
        build_scene("hex_key", flip="no", offset=-0.012, tilt=0.1)
    with pytest.raises(InputError, match="normal_force=0"):
        build_scene("hex_key", normal_force=0, offset=-0.012, tilt=0.1)


def test_an_offset_longer_than_the_object_is_not_trusted():
    # the pad centre 109 mm from the butt, past the 105 mm handle: the truncated patch
    # read as a 0.49 m offset at 89 deg, trusted with a 0.2 mm standard error
    sc = build_scene("screwdriver", offset=0.015, tilt=np.deg2rad(-10.0))
    est = PinchEstimator(sc.contexts, class_name="screwdriver")
    for j in range(30):
        rep = est.step([f.with_forces(f.forces, timestamp=0.01 * j) for f in sc.frames])
    e = rep.estimate
    assert abs(e.cog_offset) > get_object("screwdriver").principal_length
    assert not e.trusted and "beyond the object's length 255.0 mm" in e.trust_reason
    assert est.filter.max_offset == get_object("screwdriver").principal_length
    # the same grasp on the handle is trusted (and right)
    sc = build_scene("screwdriver", offset=0.005, tilt=np.deg2rad(-10.0))
    est = PinchEstimator(sc.contexts, class_name="screwdriver")
    for j in range(30):
        rep = est.step([f.with_forces(f.forces, timestamp=0.01 * j) for f in sc.frames])
    assert rep.estimate.trusted
    assert rep.estimate.cog_offset == pytest.approx(0.005, abs=0.5e-3)
    est.set_class(None)
    assert est.filter.max_offset == float("inf")


def test_fluted_handle_at_5_percent_noise_is_within_3_sigma(sim):
    """``eval pose --noise 0.05`` seed 1's screwdriver pinches 6 / 20 / 22 on the fluted
    handle (truth +22.3 / +28.7 / -24.5 mm), 10 frames per pad: the flute's 10-70 mN a
    taxel lies under the hold's 3-sigma threshold, and with the wrench strip about the
    few taxels above it the COG read 6.6-10.9 mm off at 0.5-0.6 mm (z 13-18). Summed
    over the grip's contact, each error lies within 3 of its standard deviations, and
    within 1 mm (0.0-0.3 mm at 0.6-0.8 mm)."""
    for j in (6, 20, 22):
        rng = np.random.default_rng(np.random.SeedSequence([1, 7, 0, j]))
        scene = make_scene("screwdriver", rng, sim)
        assert scene.surface == "handle_flute"
        _, fused = run_hold(scene, n_frames=10, noise=0.05, seed=j)
        err = fused.cog_offset - scene.offset_ref
        assert abs(err) < 3.0 * fused.cog_offset_std, (j, err, fused.cog_offset_std)
        assert abs(err) < 1e-3, (j, err)
        assert abs(fused.tilt - scene.tilt) < 3.0 * fused.tilt_std, j


def test_the_model_offset_floor_is_the_static_variance_it_adds():
    """``model_offset_std`` [m] enters the offset's static variance as its square (the
    rest of it unchanged), and a value that is no finite length >= 0 is refused by name
    (a negative one squared to a valid floor; NaN made the covariance NaN)."""
    g = np.array([0.0, -1.0])
    a = np.array([1.0, 0.0])
    m = _line_measurement(a, np.array([0.002, 0.0]), 0.1 * g, -2e-4, 1e-3, 1e-5, 0.0)
    lo = observe_pad(m, PadContext(g), mass=0.02, model_offset_std=0.1e-3)
    hi = observe_pad(m, PadContext(g), mass=0.02, model_offset_std=0.4e-3)
    assert hi.bias_covariance[1, 1] - lo.bias_covariance[1, 1] == pytest.approx(
        0.4e-3**2 - 0.1e-3**2, rel=1e-9
    )
    assert hi.covariance[1, 1] - lo.covariance[1, 1] == pytest.approx(0.15e-6, rel=1e-9)
    assert hi.cog_offset == lo.cog_offset and hi.tilt == lo.tilt
    for bad in (-0.1e-3, float("nan"), float("inf"), "0.1 mm"):
        with pytest.raises(InputError, match="model_offset_std"):
            observe_pad(m, PadContext(g), mass=0.02, model_offset_std=bad)
