"""Geometry of the object shapes against analytic profiles and brute-force ray marching."""

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError, NonFiniteError, ShapeError
from tactile_grasp.objects import get_object
from tactile_grasp.objects.cap import ButtonCap
from tactile_grasp.objects.outlines import (
    CircleOutline,
    RoundedPolygonOutline,
    irregular_outline,
    rectangle_outline,
)
from tactile_grasp.objects.prism import ExtrudedPrism
from tactile_grasp.objects.sections import (
    circle_section,
    fluted_section,
    hex_section,
    torx_section,
)
from tactile_grasp.objects.shapes import homogeneous, rotation_x, rotation_y, rotation_z


def _trapezoid(y, x):
    """The trapezoid rule (numpy's is trapz before 2.0, trapezoid since; pyproject
    allows numpy >= 1.24)."""
    return float(0.5 * np.sum((y[1:] + y[:-1]) * np.diff(x)))


R = 0.016
NAMES = {0: "side", 1: "lo", 2: "hi"}


def _cyl(n=720):
    return ExtrudedPrism(circle_section(R, n), -0.05, 0.05, (1, 2), NAMES)


def _first_hit(inside_fn, px, py, tf, z_lo=-0.1, z_hi=0.2, n=20001):
    """Reference: march the vertical line, then bisect the first inside crossing."""
    zs = np.linspace(z_lo, z_hi, n)
    pts = np.stack([np.full(n, px), np.full(n, py), zs], axis=1)
    p_obj = (pts - tf[:3, 3]) @ tf[:3, :3]
    ins = inside_fn(p_obj)
    if not ins.any():
        return np.inf
    i = int(np.argmax(ins))
    if i == 0:
        return zs[0]
    lo, hi = zs[i - 1], zs[i]
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        p = (np.array([[px, py, mid]]) - tf[:3, 3]) @ tf[:3, :3]
        if inside_fn(p)[0]:
            hi = mid
        else:
            lo = mid
    return hi


def test_cylinder_matches_circle_profile():
    shape = _cyl()
    tf = homogeneous(np.eye(3), [0.0, 0.0, R])
    y = np.linspace(-0.99 * R, 0.99 * R, 41)
    s = shape.surface_below(np.zeros_like(y), y, tf)
    expected = R - np.sqrt(R * R - y * y)
    # chord error of a 720-gon, amplified by the slope at |y| = 0.99 R
    np.testing.assert_allclose(s.height, expected, atol=2e-6)
    n_expected = np.stack([np.zeros_like(y), y / R, -np.sqrt(R * R - y * y) / R], axis=1)
    np.testing.assert_allclose(s.normal_in_pad, n_expected, atol=1e-4)  # 0.006° at 720 vertices
    assert np.all(s.face_id == 0)
    miss = shape.surface_below(np.array([0.0, 0.06]), np.array([1.01 * R, 0.0]), tf)
    assert np.all(np.isinf(miss.height)) and np.all(miss.face_id == -1)
    assert np.all(np.isnan(miss.normal_in_pad))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tilted_cylinder_against_ray_marching(seed):
    rng = np.random.default_rng(seed)
    shape = _cyl()
    rot = rotation_z(rng.uniform(-np.pi, np.pi)) @ rotation_y(rng.uniform(-0.6, 0.6))
    rot = rot @ rotation_x(rng.uniform(-np.pi, np.pi))
    tf = homogeneous(rot, [0.0, 0.0, 0.04])
    px, py = rng.uniform(-0.05, 0.05, 25), rng.uniform(-0.03, 0.03, 25)
    s = shape.surface_below(px, py, tf)

    def inside(p):
        return (np.abs(p[:, 0]) <= 0.05) & (p[:, 1] ** 2 + p[:, 2] ** 2 <= R * R)

    ref = np.array([_first_hit(inside, a, b, tf) for a, b in zip(px, py)])
    assert np.array_equal(np.isfinite(ref), s.hit)
    np.testing.assert_allclose(s.height[s.hit], ref[s.hit], atol=1e-5)
    # normals are unit, face the pad, and on the caps equal ∓ the axis
    n = s.normal_in_pad[s.hit]
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-9)
    assert np.all(n[:, 2] <= 1e-9)
    caps = s.face_id[s.hit] > 0
    axis = rot[:, 0]
    for nn, f in zip(n[caps], s.face_id[s.hit][caps]):
        np.testing.assert_allclose(nn, -axis if f == 1 else axis, atol=1e-12)


def test_vertical_axis_hits_end_cap():
    shape = _cyl()
    tf = homogeneous(rotation_y(-np.pi / 2), [0.0, 0.0, 0.05])  # object x -> pad +z
    s = shape.surface_below(np.array([0.0, 0.01, 0.02]), np.array([0.0, 0.0, 0.0]), tf)
    np.testing.assert_allclose(s.height[:2], 0.0, atol=1e-12)
    assert np.isinf(s.height[2])
    np.testing.assert_allclose(s.normal_in_pad[0], [0.0, 0.0, -1.0], atol=1e-12)
    assert list(s.face_id) == [1, 1, -1]


def test_hex_flat_face_width_and_edge_roll():
    s_af, rc = 5e-3, 0.3e-3
    shape = ExtrudedPrism(
        hex_section(s_af, rc), 0.0, 0.09, (12, 13), {k: str(k) for k in range(14)}
    )
    tf = homogeneous(np.eye(3), [-0.045, 0.0, 0.5 * s_af])
    y = np.linspace(-3e-3, 3e-3, 6001)
    out = shape.surface_below(np.zeros_like(y), y, tf)
    flat = np.abs(out.height) < 1e-12
    width = y[flat].max() - y[flat].min()
    assert width == pytest.approx((s_af - 2 * rc) / np.sqrt(3.0), abs=2e-6)
    assert np.all(out.face_id[flat] == 0)
    # roll 30°: a rounded corner is lowest, at height s/2·(1/cos30 - ...) below the axis
    tf_e = homogeneous(rotation_x(np.pi / 6), [-0.045, 0.0, 0.0])
    e = shape.surface_below(np.zeros_like(y), y, tf_e)
    i = np.argmin(e.height)
    r_corner = (0.5 * s_af - rc) / np.cos(np.pi / 6) + rc
    assert e.height[i] == pytest.approx(-r_corner, abs=1e-7)
    assert 6 <= e.face_id[i] <= 11
    np.testing.assert_allclose(e.normal_in_pad[i], [0.0, 0.0, -1.0], atol=2e-3)


@pytest.mark.parametrize("kind", ["torx", "fluted"])
def test_polar_sections_against_analytic_radius(kind):
    if kind == "torx":
        sec = torx_section(5.5e-3, 3.95e-3, 360)
        ra, rb = 2.75e-3, 1.975e-3

        def rad(phi):
            return rb + 0.5 * (ra - rb) * (1 + np.cos(6 * (phi + np.pi / 2)))
    else:
        sec = fluted_section(0.016, 1.2e-3, 6, 480)

        def rad(phi):
            return 0.016 - 0.6e-3 * (1 - np.cos(6 * (phi + np.pi / 2)))

    names = {int(k): str(k) for k in np.unique(sec.edge_faces)}
    names.update({100: "a", 101: "b"})
    shape = ExtrudedPrism(sec, -0.05, 0.05, (100, 101), names)
    rng = np.random.default_rng(7)
    roll = rng.uniform(0, 2 * np.pi)
    tf = homogeneous(rotation_x(roll), [0.0, 0.0, 0.03])
    rmax = ra if kind == "torx" else 0.016
    py = rng.uniform(-rmax, rmax, 30)
    s = shape.surface_below(np.zeros_like(py), py, tf)

    def inside(p):
        phi = np.arctan2(p[:, 2], p[:, 1])
        return np.hypot(p[:, 1], p[:, 2]) <= rad(phi)

    ref = np.array([_first_hit(inside, 0.0, b, tf, 0.0, 0.06) for b in py])
    assert np.array_equal(np.isfinite(ref), s.hit)
    np.testing.assert_allclose(s.height[s.hit], ref[s.hit], atol=5e-6)
    assert sec.area > 0
    # polar area ∫ r²/2 dφ equals the polygon's area
    phi = np.linspace(0, 2 * np.pi, 200001)
    assert sec.area == pytest.approx(_trapezoid(0.5 * rad(phi) ** 2, phi), rel=2e-4)


def test_rigid_motion_rotates_normals():
    obj = get_object("star_key")
    tf0 = obj.pose_on_pad("long_arm_lobe", offset=0.0)
    rng = np.random.default_rng(3)
    x, y = rng.uniform(-6e-3, 6e-3, 200), rng.uniform(-6e-3, 6e-3, 200)
    a = 0.7
    rz = homogeneous(rotation_z(a), [0.002, -0.001, 0.0])
    s0 = obj.shape.surface_below(x, y, tf0)
    # the same material points seen after moving the object by rz
    xy1 = rz[:2, :2] @ np.stack([x, y]) + rz[:2, 3:4]
    s1 = obj.shape.surface_below(xy1[0], xy1[1], rz @ tf0)
    np.testing.assert_allclose(s1.height, s0.height, atol=1e-12)
    np.testing.assert_allclose(
        s1.normal_in_pad[s0.hit], s0.normal_in_pad[s0.hit] @ rz[:3, :3].T, atol=1e-9
    )
    assert np.array_equal(s1.face_id, s0.face_id)


def test_round_cap_fillet_normal():
    rf = 0.4e-3
    cap = ButtonCap(CircleOutline(4e-3), rf, 3e-3)
    tf = homogeneous(rotation_x(np.pi), [0.0, 0.0, 0.0])
    # point half-way into the fillet band: d = -rf/2 -> xi = rf/2, tilt 30°
    r = 4e-3 - 0.5 * rf
    s = cap.surface_below(np.array([0.0, r, 1e-3]), np.array([0.0, 0.0, 0.0]), tf)
    np.testing.assert_allclose(s.height[[0, 2]], 0.0, atol=1e-15)
    assert s.height[1] == pytest.approx(rf - np.sqrt(rf**2 - (0.5 * rf) ** 2), rel=1e-9)
    np.testing.assert_allclose(s.normal_in_pad[1], [0.5, 0.0, -np.sqrt(0.75)], atol=1e-12)
    np.testing.assert_allclose(s.normal_in_pad[0], [0.0, 0.0, -1.0], atol=1e-12)
    assert s.face_id[1] == 1 and s.face_id[0] == 0


def test_tilted_cap_against_ray_marching():
    rf = 0.4e-3
    cap = ButtonCap(rectangle_outline(4e-3, 6e-3), rf, 3e-3)
    tf = homogeneous(rotation_x(np.pi) @ rotation_y(0.2), [0.0, 0.0, 0.0])
    tf[2, 3] = -cap.lowest_z(tf)
    rng = np.random.default_rng(11)
    px, py = rng.uniform(-1.7e-3, 1.7e-3, 20), rng.uniform(-2.6e-3, 2.6e-3, 20)
    s = cap.surface_below(px, py, tf)

    def inside(p):
        d, _, _ = cap.outline.sdf(p[:, 0], p[:, 1])
        xi = np.clip(d + rf, 0, rf)
        f = np.sqrt(rf * rf - xi * xi) - rf
        return (d <= 0) & (p[:, 2] <= f) & (p[:, 2] >= -3e-3)

    ref = np.array([_first_hit(inside, a, b, tf, -0.001, 0.004) for a, b in zip(px, py)])
    ok = np.isfinite(ref)
    np.testing.assert_allclose(s.height[ok], ref[ok], atol=2e-7)
    assert cap.lowest_z(tf) == pytest.approx(0.0, abs=1e-12)


def test_outline_sdf_against_brute_force():
    rng = np.random.default_rng(5)
    for outline in (rectangle_outline(4e-3, 6e-3), irregular_outline()):
        b, _ = outline.boundary(20000)
        lim = outline.max_radius() + 1e-3
        u, v = rng.uniform(-lim, lim, 400), rng.uniform(-lim, lim, 400)
        d, gu, gv = outline.sdf(u, v)
        dist = np.min(np.hypot(u[:, None] - b[:, 0], v[:, None] - b[:, 1]), axis=1)
        inside = outline.contains(u, v)
        assert inside.sum() > 20 and (~inside).sum() > 20
        np.testing.assert_allclose(-d[inside], dist[inside], atol=5e-6)
        near = (d > 0) & (d < 1e-3)
        assert np.all(d[~inside] > 0) and np.all(d[~inside] <= dist[~inside] + 5e-6)
        if not isinstance(outline, RoundedPolygonOutline):  # analytic rectangle: exact
            np.testing.assert_allclose(d[near], dist[near], atol=5e-6)
        np.testing.assert_allclose(np.hypot(gu[inside], gv[inside]), 1.0, atol=1e-9)


def test_irregular_area_is_300_mm2():
    out = irregular_outline()
    assert out.area == pytest.approx(300e-6, rel=1e-12)
    # independent check: polygon area of a dense boundary sampling
    b, _ = out.boundary(40000)
    x, y = b[:, 0], b[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert area == pytest.approx(300e-6, rel=5e-3)
    assert isinstance(out, RoundedPolygonOutline)


def test_bad_inputs_raise():
    shape = _cyl()
    tf = np.eye(4)
    with pytest.raises(ShapeError):
        shape.surface_below(np.zeros(3), np.zeros(4), tf)
    with pytest.raises(NonFiniteError):
        shape.surface_below(np.array([np.nan]), np.array([0.0]), tf)
    with pytest.raises(ShapeError):
        shape.surface_below(np.zeros(3), np.zeros(3), np.eye(3))
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with pytest.raises(InputError, match="rigid transform"):
        shape.surface_below(np.zeros(3), np.zeros(3), bad)
    with pytest.raises(InputError):
        ButtonCap(CircleOutline(4e-3), 0.4e-3, 3e-3).surface_below(
            np.zeros(2), np.zeros(2), np.eye(4)
        )
    with pytest.raises(InputError):
        hex_section(5e-3, 3e-3)


@pytest.mark.parametrize("deg", [0.0, 30.0, 90.0, 17.3])
def test_envelope_at_breakpoints_against_all_edges(deg):
    """Queries exactly at vertex projections (incl. round-off slivers) stay exact."""
    for sec in (hex_section(5e-3, 0.3e-3), torx_section(5.5e-3, 3.95e-3, 360)):
        a = np.deg2rad(deg)
        e = np.array([np.cos(a), np.sin(a)])
        env = sec.envelope(e)
        w = np.concatenate([env.breaks, 0.5 * (env.breaks[1:] + env.breaks[:-1])])
        inside, h, n, f = env.query(w)
        assert inside.all()
        v = sec.vertices
        vw, vh = v @ env.perp, v @ e
        w0, w1 = vw, np.roll(vw, -1)
        h0, h1 = vh, np.roll(vh, -1)
        lo, hi = np.minimum(w0, w1), np.maximum(w0, w1)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[:, None] - w0) / (w1 - w0)
            hh = np.where((w[:, None] >= lo) & (w[:, None] <= hi), h0 + t * (h1 - h0), np.inf)
        hh = np.where(np.isfinite(hh), hh, np.inf)
        # an edge (nearly) parallel to e met by the line: its lower end is met first
        par = np.abs(w1 - w0) < 1e-12
        on = (w[:, None] >= lo - 1e-12) & (w[:, None] <= hi + 1e-12)
        hh = np.where(par & on, np.minimum(h0, h1), np.where(par, np.inf, hh))
        ref = np.min(hh, axis=1)
        nb = env.breaks.size
        # interval midpoints (round-off slivers < 1 pm wide are flats along e, where the
        # lowest intersection is the flat's lower end: checked via the breaks below)
        wide = np.diff(env.breaks) >= 1e-12
        np.testing.assert_allclose(h[nb:][wide], ref[nb:][wide], atol=1e-12)
        # exactly at a vertex projection the envelope of a non-convex section may jump
        # (a lobe's silhouette vertex): the answer is then the one-sided limit, never
        # below the grazing point; for the convex hex it is exact everywhere
        assert np.all(h[:nb] >= ref[:nb] - 1e-12)
        if sec.edge_faces.max() < 12 and len(sec.vertices) < 100:
            np.testing.assert_allclose(h[:nb], ref[:nb], atol=1e-12)
        else:
            assert np.mean(np.abs(h[:nb] - ref[:nb]) > 1e-12) < 0.01
        np.testing.assert_allclose(np.hypot(n[0], n[1]), 1.0, atol=1e-12)


def test_outline_exact_within_matches_exact_in_band():
    out = irregular_outline()
    rng = np.random.default_rng(9)
    lim = out.max_radius()
    u, v = rng.uniform(-lim, lim, 5000), rng.uniform(-lim, lim, 5000)
    d, gu, gv = out.sdf(u, v)
    d2, gu2, gv2 = out.sdf(u, v, exact_within=0.4e-3)
    band = (d >= -0.4e-3) & (d <= 0.0)
    assert band.sum() > 50
    np.testing.assert_array_equal(d2[band], d[band])
    np.testing.assert_array_equal(gu2[band], gu[band])
    deep = d < -0.4e-3
    assert np.all(d2[deep] <= -0.4e-3 + 1e-15)
    assert np.array_equal(d2 <= 0, d <= 0)


def test_section_centroid_follows_a_shift():
    # the shoelace centroid sum((x_i + x_j) c_ij) / (6 A): a circle section shifted off
    # the origin has its centroid at the shift (every catalogue section is centred, so
    # only an off-centre one tells a wrong factor apart)
    shift = np.array([3e-3, -2e-3])
    sec = circle_section(R, 720).transformed(rotation=0.3, shift=tuple(shift))
    np.testing.assert_allclose(sec.centroid(), shift, atol=1e-15)
    prism = ExtrudedPrism(sec, 0.01, 0.04, (1, 2), NAMES)
    np.testing.assert_allclose(prism.centroid(), [0.025, *shift], atol=1e-15)


def test_composite_centroid_is_volume_weighted():
    from tactile_grasp.objects.shapes import CompositeShape

    # a thick and a thin rod end to end: the centroid is the volume-weighted mean of the
    # parts' centroids, not their plain mean
    big = ExtrudedPrism(circle_section(10e-3, 360, 0), 0.0, 0.10, (1, 2), NAMES)
    small = ExtrudedPrism(
        circle_section(5e-3, 360, 10), 0.10, 0.15, (11, 12), {10: "s", 11: "s0", 12: "s1"}
    )
    v_big, v_small = big.volume(), small.volume()
    assert v_big / v_small == pytest.approx(8.0, rel=1e-12)  # (2 r)^2 x (2 l) / (r^2 l)
    both = CompositeShape([big, small])
    assert both.volume() == pytest.approx(v_big + v_small, rel=1e-12)
    x = (v_big * 0.05 + v_small * 0.125) / (v_big + v_small)
    np.testing.assert_allclose(both.centroid(), [x, 0.0, 0.0], atol=1e-15)


def test_round_cap_volume_against_pappus():
    # exact volume of a round cap (radius a, height h) with a quarter-round top fillet r:
    # the fillet removes the spandrel, area (1 - pi/4) r^2, whose centroid lies
    # 2 r / (3 (4 - pi)) in from the fillet's centre line; Pappus turns it about the axis
    a, rf, h = 4e-3, 0.4e-3, 3e-3
    cap = ButtonCap(CircleOutline(a), rf, h)
    spandrel = (1.0 - np.pi / 4.0) * rf**2
    x_bar = a - rf + 2.0 * rf / (3.0 * (4.0 - np.pi))
    exact = np.pi * a * a * h - 2.0 * np.pi * x_bar * spandrel
    # the perimeter rule takes the spandrel at the rim radius a: too much by the O(r^3)
    # term 2 pi (a - x_bar) (1 - pi/4) r^2 (2 % of the fillet loss here)
    gap = 2.0 * np.pi * (a - x_bar) * spandrel
    assert cap.volume() == pytest.approx(exact - gap, rel=1e-12)
    assert abs(cap.volume() - exact) < 2e-4 * exact
