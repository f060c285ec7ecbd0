"""Surface segmentation on analytic vector arrays (independent synthetic model)."""

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError, NonFiniteError, ShapeError
from tactile_grasp.perception.segment import segment_surfaces
from tactile_grasp.perception.synthetic import ridge_planes, synthetic_frame

PITCH = 1.25e-3


def _angle_deg(a, b):
    return np.degrees(np.arccos(np.clip(np.dot(a, b), -1.0, 1.0)))


def _best_iou(labels, face_id, n_faces, forces):
    """Mean over true faces of the best IoU with any predicted surface.

    Only taxels carrying at least 4 % of the peak normal force count as truth: a taxel
    grazed by a sliver of the contact holds no measurable force.
    """
    fn = forces[..., 2]
    detectable = fn > 0.04 * fn.max()
    ious = []
    for k in range(n_faces):
        t = (face_id == k) & detectable
        best = 0.0
        for j in range(labels.max() + 1):
            p = labels == j
            best = max(best, (t & p).sum() / max((t | p).sum(), 1))
        ious.append(best)
    return float(np.mean(ious))


def _ridge(angle_deg=20.0, tilt_a=25.0, tilt_b=25.0, offset=1e-3, **kw):
    planes = ridge_planes(np.deg2rad(angle_deg), np.deg2rad(tilt_a), np.deg2rad(tilt_b), offset)
    kw.setdefault("depth", 1.2e-3)
    kw.setdefault("stiffness", 2e8)
    return synthetic_frame(planes, pitch=PITCH, **kw)


def test_flat_patch_is_one_surface_along_the_pad_normal():
    sf = synthetic_frame(
        [[0.0, 0.0, 0.0]], pitch=PITCH, depth=0.2e-3, stiffness=2e8, footprint_radius=4e-3
    )
    seg = segment_surfaces(sf.forces, PITCH)
    assert seg.n_surfaces == 1
    s = seg.surfaces[0]
    assert _angle_deg(s.normal, [0, 0, 1]) < 1e-6
    # Dimensionality reduction: the scalar map is the normal force, it sums to the load.
    np.testing.assert_allclose(s.normal_force.sum(), sf.forces[..., 2].sum(), rtol=1e-12)
    np.testing.assert_allclose(s.pressure, s.normal_force / PITCH**2)
    np.testing.assert_allclose(s.tangential_residual, 0.0, atol=1e-15)
    truth = sf.face_id >= 0
    assert (s.mask & truth).sum() / (s.mask | truth).sum() > 0.9


@pytest.mark.parametrize("angle", [0.0, 20.0, 45.0, 73.0, 90.0, 135.0])
def test_ridge_gives_two_surfaces_with_true_normals(angle):
    sf = _ridge(angle)
    seg = segment_surfaces(sf.forces, PITCH)
    assert seg.n_surfaces == 2
    errs = sorted(min(_angle_deg(s.normal, n) for n in sf.normals) for s in seg.surfaces)
    assert max(errs) < 0.05  # cores hold pure face forces: the normals are exact
    assert _best_iou(seg.labels, sf.face_id, 2, sf.forces) > 0.9


def test_ridge_with_torsion_swirl_and_noise():
    # A torsion swirl about the pad centre has a net shear along the edge on each face
    # (opposite on the two faces, since their centroids lie on either side): it tilts
    # each estimated normal along the edge by ~ torsion_rate * distance (~2 deg here).
    sf = _ridge(30.0, torsion_rate=10.0, mu=0.6, noise=0.002, seed=3)
    seg = segment_surfaces(sf.forces, PITCH)
    assert seg.n_surfaces == 2
    for n in sf.normals:
        assert min(_angle_deg(s.normal, n) for s in seg.surfaces) < 3.0
    # Without torsion the same noise costs well under a degree.
    sf0 = _ridge(30.0, noise=0.002, seed=3)
    seg0 = segment_surfaces(sf0.forces, PITCH)
    for n in sf0.normals:
        assert min(_angle_deg(s.normal, n) for s in seg0.surfaces) < 0.7
    assert _best_iou(seg.labels, sf.face_id, 2, sf.forces) > 0.9


def test_swirl_on_a_flat_patch_stays_one_surface():
    # Torsion: shear grows with radius and slips (|q| = mu p) at the rim, rotating the
    # force direction smoothly around the patch; it is not an edge.
    sf = synthetic_frame(
        [[0.0, 0.0, 0.0]],
        pitch=PITCH,
        depth=0.2e-3,
        stiffness=2e8,
        footprint_radius=5e-3,
        torsion_rate=60.0,
        mu=0.4,
    )
    seg = segment_surfaces(sf.forces, PITCH)
    assert seg.n_surfaces == 1
    s = seg.surfaces[0]
    assert _angle_deg(s.normal, [0, 0, 1]) < 0.5
    # The residual holds the swirl: its moment about the normal is the frame's torsion.
    x = (np.arange(16) - 7.5) * PITCH
    xx, yy = np.meshgrid(x, x)
    r = s.tangential_residual
    m_resid = (xx * r[..., 1] - yy * r[..., 0]).sum()
    f = sf.forces
    m_frame = (xx * f[..., 1] - yy * f[..., 0]).sum()
    assert m_frame > 0
    assert m_resid == pytest.approx(m_frame, rel=0.02)


def test_three_faces():
    # A pyramid corner: three planes, tilted 25 deg towards 0, 120, 240 deg.
    t = np.tan(np.deg2rad(25.0))
    planes = [[t * np.cos(a), t * np.sin(a), 0.0] for a in np.deg2rad([0.0, 120.0, 240.0])]
    sf = synthetic_frame(planes, pitch=PITCH, depth=1.5e-3, stiffness=2e8)
    seg = segment_surfaces(sf.forces, PITCH)
    assert seg.n_surfaces == 3
    for n in sf.normals:
        assert min(_angle_deg(s.normal, n) for s in seg.surfaces) < 0.1
    assert _best_iou(seg.labels, sf.face_id, 3, sf.forces) > 0.9


def test_no_contact_gives_a_clean_empty_result():
    for forces in (np.zeros((16, 16, 3)), np.full((16, 16, 3), [0.01, 0.0, -0.02])):
        seg = segment_surfaces(forces, PITCH)
        assert seg.n_surfaces == 0
        assert (seg.labels == -1).all()
        assert not seg.contact_mask.any()
        assert seg.normals.shape == (0, 3)
        np.testing.assert_array_equal(seg.normal_force, 0.0)


def test_nan_and_dead_taxels_are_masked_not_propagated():
    sf = _ridge(20.0)
    f = sf.forces.copy()
    contact = np.argwhere(sf.face_id >= 0)
    bad = contact[[5, 20, 40, 60]]
    f[bad[:, 0], bad[:, 1]] = np.nan
    f[bad[0, 0], bad[0, 1], 2] = 0.0  # a partly-NaN taxel is invalid as a whole
    dead = contact[30]
    f[dead[0], dead[1]] = 0.0  # a dead taxel reads zero: excluded by the threshold
    seg = segment_surfaces(f, PITCH)
    assert seg.n_surfaces == 2
    for arr in (seg.normal_force, seg.tangential_residual, seg.normals, seg.direction):
        assert np.isfinite(arr).all()
    assert not seg.valid_mask[bad[:, 0], bad[:, 1]].any()
    ref = segment_surfaces(sf.forces, PITCH)
    for s, r in zip(seg.surfaces, ref.surfaces):
        assert _angle_deg(s.normal, r.normal) < 1.0
    # NaN taxels surrounded by one surface inherit its label.
    assert (seg.labels[bad[:, 0], bad[:, 1]] >= 0).sum() >= 3


def test_explicit_threshold_and_sorted_surfaces():
    sf = _ridge(10.0, tilt_a=20.0, tilt_b=35.0, offset=2e-3)
    seg = segment_surfaces(sf.forces, PITCH, contact_threshold=1e-3)
    assert seg.threshold == 1e-3
    totals = [s.total_normal_force for s in seg.surfaces]
    assert totals == sorted(totals, reverse=True)
    assert sum(s.n_taxels for s in seg.surfaces) == int((seg.labels >= 0).sum())


def test_bad_input():
    with pytest.raises(ShapeError, match="forces"):
        segment_surfaces(np.ones((4, 4)), PITCH)
    with pytest.raises(NonFiniteError, match="forces"):
        f = np.ones((4, 4, 3))
        f[1, 1, 0] = np.inf
        segment_surfaces(f, PITCH)
    with pytest.raises(InputError, match="pitch"):
        segment_surfaces(np.ones((4, 4, 3)), -1.0)
    with pytest.raises(InputError, match="edge_angle"):
        segment_surfaces(np.ones((4, 4, 3)), PITCH, edge_angle=2.0)
    with pytest.raises(InputError, match="contact_threshold"):
        segment_surfaces(np.ones((4, 4, 3)), PITCH, contact_threshold=-1.0)
    with pytest.raises(InputError, match="min_core"):
        segment_surfaces(np.ones((4, 4, 3)), PITCH, min_core=0)
    for bad in (-0.1, 1.0, float("nan")):
        with pytest.raises(InputError, match="valley_ratio"):
            segment_surfaces(np.ones((4, 4, 3)), PITCH, valley_ratio=bad)


def test_uniform_stick_shear_is_separated_from_the_normals():
    # Stick friction of a tangential load is uniform per unit area (brush model), the
    # conforming traction proportional to the pressure, which falls off away from the
    # ridge: the regression (fx, fy) = fn g + q tells them apart.
    kw = dict(angle_deg=25.0, depth=2.0e-3, shear_traction=(1.0e4, -5.0e3), mu=2.0)
    sf = _ridge(**kw)
    plain = segment_surfaces(sf.forces, PITCH, shear_sigmas=0.0)
    split = segment_surfaces(sf.forces, PITCH)
    assert plain.n_surfaces == split.n_surfaces == 2
    err_plain = max(min(_angle_deg(s.normal, n) for s in plain.surfaces) for n in sf.normals)
    err_split = max(min(_angle_deg(s.normal, n) for s in split.surfaces) for n in sf.normals)
    assert err_plain > 2.0
    assert err_split < 0.3 * err_plain
    # The residual now carries the shear: its sum is the applied tangential force.
    resid = split.tangential_residual[split.labels >= 0].sum(axis=0)
    total = sf.forces[split.labels >= 0].sum(axis=0)
    assert np.hypot(*(resid[:2] - total[:2])) < 0.3 * np.hypot(*total[:2])


def _two_lines(gap_fn: float, seed: int = 0, angle: float = 0.0):
    """Two parallel line loads 3 taxels apart, force straight along the pad normal
    (the directions cannot separate them), over a valley of ``gap_fn`` [N]."""
    rng = np.random.default_rng(seed)
    rows = cols = 16
    y, x = np.mgrid[0:rows, 0:cols].astype(float)
    c, s = np.cos(angle), np.sin(angle)
    d = -(x - 7.5) * s + (y - 7.5) * c  # across the lines [taxel]
    along = (x - 7.5) * c + (y - 7.5) * s
    fn = np.zeros((rows, cols))
    inside = np.abs(along) <= 6.0
    for centre in (-1.5, 1.5):
        fn += 0.15 * np.exp(-0.5 * ((d - centre) / 0.5) ** 2)
    fn += gap_fn * (np.abs(d) < 1.0)
    fn = np.where(inside, fn, 0.0)
    f = np.zeros((rows, cols, 3))
    f[..., 2] = fn + 0.003 * rng.standard_normal((rows, cols))
    f[..., :2] = 0.003 * rng.standard_normal((rows, cols, 2))
    return f, d, fn


@pytest.mark.parametrize("angle", [0.0, 0.6, np.pi / 4])
def test_two_line_contacts_are_split_at_the_pressure_valley(angle):
    # star key: two lobes astride a valley, a taxel or two apart, touch on the grid and
    # have nearly parallel force directions; the split follows the valley (d = 0)
    f, d, fn = _two_lines(0.0, angle=angle)
    seg = segment_surfaces(f, PITCH)
    assert seg.n_surfaces == 2
    loaded = fn > 0.05
    for side in (d < 0, d > 0):
        labs = seg.labels[loaded & side]
        assert (labs >= 0).all()
        assert np.mean(labs == np.bincount(labs).argmax()) > 0.97  # one label per side
    assert seg.labels[loaded & (d < 0)][0] != seg.labels[loaded & (d > 0)][0]
    for n in seg.normals:
        assert _angle_deg(n, [0.0, 0.0, 1.0]) < 3.0
    # without the valley rule the direction cores see one surface
    assert segment_surfaces(f, PITCH, valley_ratio=0.0).n_surfaces == 1


def test_one_line_or_a_shallow_valley_stays_one_surface():
    # a filled valley (the profile dips by less than 40 %) is one broad contact
    f, _, _ = _two_lines(0.12)
    assert segment_surfaces(f, PITCH).n_surfaces == 1
    rng = np.random.default_rng(3)
    y, x = np.mgrid[0:16, 0:16].astype(float)
    one = np.zeros((16, 16, 3))
    one[..., 2] = 0.2 * np.exp(-0.5 * ((y - 7.5) / 0.8) ** 2) * (np.abs(x - 7.5) <= 6)
    one[..., 2] += 0.003 * rng.standard_normal((16, 16))
    assert segment_surfaces(one, PITCH).n_surfaces == 1


def test_a_flat_punchs_rim_peaks_are_no_valley():
    """A flat profile that rises to two rim peaks over a plateau (the soft pad's edge
    rise under a flat face, resolved at a fine pitch) stays one surface: nothing lies
    beyond its peaks, unlike two line contacts, which keep their own outer flanks (the
    split above) or lie apart; a simulated hex-key flat on the 0.5 mm pad was split into
    two 19 deg faces before, its Torx valley stays two lobes."""
    import math

    from tactile_grasp.perception import perceive
    from tactile_grasp.sensor import simulate

    rng = np.random.default_rng(4)
    y, x = np.mgrid[0:16, 0:16].astype(float)
    punch = np.zeros((16, 16, 3))
    inside = np.abs(y - 7.5) <= 2.6  # across the whole pad: an elongated contact
    edge_rise = np.where(np.abs(np.abs(y - 7.5) - 2.5) < 0.1, 0.21, 0.10)
    punch[..., 2] = np.where(inside, edge_rise, 0.0) + 0.002 * rng.standard_normal((16, 16))
    assert segment_surfaces(punch, PITCH).n_surfaces == 1
    # the same rim peaks with a gap between them are two lines
    apart = punch.copy()
    apart[np.abs(y - 7.5) < 2, 2] = 0.0
    assert segment_surfaces(apart, PITCH).n_surfaces == 2
    for surface, n in (("long_arm_flat", 1), ("long_arm_valley", 2)):
        fr = simulate("fingertip_32x32", "hex_key" if "flat" in surface else "star_key",
                      normal_force=3.0, surface=surface)  # fmt: skip
        seg = perceive(fr).segmentation
        assert seg.n_surfaces == n, (surface, seg.n_surfaces)
    flat = perceive(simulate("fingertip_32x32", "hex_key", normal_force=3.0)).segmentation
    assert math.degrees(math.acos(abs(flat.normals[0][2]))) < 1.0


def test_noise_merge_joins_the_fragments_of_a_lightly_loaded_face():
    """A flat face over most of the pad, lightly loaded (about 1.5 noise sigma per
    taxel, generator seeds 0-11): the direction rules alone break it into 3.75
    fragments on average; with the noise merge (touching surfaces whose directions agree
    within 5 standard errors: the fragments are chosen by direction, so they differ by
    more than their own noise suggests) 2.0. A ridge of two faces 50 deg apart keeps
    the same surfaces."""
    import tactile_grasp.perception.segment as S
    from tactile_grasp.perception.synthetic import ridge_planes, synthetic_frame

    keep = S.NOISE_MERGE_SIGMAS
    flat_n = {0.0: [], keep: []}
    ridge = {0.0: [], keep: []}
    try:
        for seed in range(12):
            flat = synthetic_frame(np.array([[0.0, 0.0, 0.0]]), pitch=1e-3, depth=0.08e-3,
                                   stiffness=2.0e8, noise=0.012, seed=seed,
                                   footprint_radius=7e-3)  # fmt: skip
            edge = synthetic_frame(ridge_planes(0.4, np.deg2rad(25), np.deg2rad(25), 0.0),
                                   pitch=1e-3, depth=1.0e-3, stiffness=2.0e8, noise=0.012,
                                   seed=seed)  # fmt: skip
            for sig in flat_n:
                S.NOISE_MERGE_SIGMAS = sig
                flat_n[sig].append(S.segment_surfaces(flat.forces, 1e-3).n_surfaces)
                ridge[sig].append(S.segment_surfaces(edge.forces, 1e-3).labels)
    finally:
        S.NOISE_MERGE_SIGMAS = keep
    assert np.mean(flat_n[0.0]) > 3.0 and np.mean(flat_n[keep]) < 2.5, flat_n
    assert all(np.array_equal(a, b) for a, b in zip(ridge[0.0], ridge[keep]))


def test_automatic_threshold_is_three_robust_sigmas_of_gaussian_noise():
    # 1.4826 MAD is the standard deviation of Gaussian noise: on a mostly unloaded
    # 48 x 48 pad with 10 mN normal noise the threshold is the median + 3 x 10 mN, and
    # the unloaded taxels' shear RMS per axis is the 20 mN shear noise
    from tactile_grasp.perception import _segment_kernels as sk
    from tactile_grasp.perception.segment import _tables

    n, sigma, sigma_t = 48, 0.01, 0.02
    rng = np.random.default_rng(0)
    f = np.zeros((n, n, 3))
    f[..., :2] = sigma_t * rng.standard_normal((n, n, 2))
    f[..., 2] = sigma * rng.standard_normal((n, n))
    yy, xx = np.mgrid[0:n, 0:n]
    r2 = (xx - 20.3) ** 2 + (yy - 25.1) ** 2
    f[..., 2] += np.where(r2 < 16, 0.5 * (1 - r2 / 16), 0.0)
    seg = segment_surfaces(f, 1e-3)
    med = np.sort(f[..., 2].ravel())[n * n // 2]
    assert (seg.threshold - med) / 3.0 == pytest.approx(sigma, rel=0.05)
    ft = np.ascontiguousarray(f.reshape(-1, 3).T)
    got = sk.contact_pass(ft, _tables(n, n).nbr4t, 0.04, 3.0, -1.0)[6]
    assert got == pytest.approx(sigma_t, rel=0.02)


def test_a_uniform_load_over_the_whole_pad_is_one_surface_with_no_edge():
    # A flat face over the whole 16 x 16 pad, 39 mN a taxel, 5 mN white noise on each
    # axis: no unloaded taxel gives the shear noise, so the contact's own second
    # differences give it (unbiased, 5 % spread from frame to frame); without it the
    # noise allowance of the links was off and 6 of these 20 frames read as 2-3
    # surfaces with edges between them.
    from tactile_grasp.perception import _segment_kernels as sk
    from tactile_grasp.perception.edges import find_edges
    from tactile_grasp.perception.segment import _tables

    load, noise = 10.0 / 256, 0.005
    levels = []
    for seed in range(20):
        f = np.random.default_rng(seed).normal(0.0, noise, (16, 16, 3))
        f[..., 2] += load
        seg = segment_surfaces(f, 1e-3)
        assert seg.n_surfaces == 1, seed
        assert seg.contact_mask.all()
        assert find_edges(seg).lines == ()
        # the normal is the force-weighted tilt: its noise is 5 mN x 16 / 10 N = 0.46 deg
        # a component (1.5 deg at most here); the scalar map sums to the load read
        assert _angle_deg(seg.surfaces[0].normal, [0, 0, 1]) < 2.0
        assert seg.surfaces[0].normal_force.sum() == pytest.approx(f[..., 2].sum(), rel=1e-3)
        ft = np.ascontiguousarray(f.reshape(-1, 3).T)
        levels.append(sk.contact_pass(ft, _tables(16, 16).nbr4t, 0.04, 3.0, -1.0)[6])
        assert levels[-1] == pytest.approx(noise, rel=0.2), seed
    assert np.mean(levels) == pytest.approx(noise, rel=0.03)
    # noise-free: no noise, whole pad or not (the pressure, p / pitch**2, is F / area)
    f = np.zeros((16, 16, 3))
    f[..., 2] = load
    seg = segment_surfaces(f, 1e-3)
    assert seg.n_surfaces == 1
    np.testing.assert_allclose(seg.pressure, load / 1e-6)
    ft = np.ascontiguousarray(f.reshape(-1, 3).T)
    assert sk.contact_pass(ft, _tables(16, 16).nbr4t, 0.04, 3.0, -1.0)[6] == 0.0


def test_the_hysteresis_grows_the_contact_by_one_4_neighbour_step():
    # a row of taxels between median + 1 sigma and the threshold, off a strong patch:
    # the first joins the contact, the next ones do not (one step, as documented)
    rng = np.random.default_rng(0)
    f = np.zeros((16, 16, 3))
    f[..., 2] = rng.normal(0.0, 0.01, (16, 16))
    f[6:10, 6:10, 2] = 0.3
    base = segment_surfaces(f, 1e-3)
    med = np.median(f[..., 2])
    low = med + 1.4826 * np.median(np.abs(f[..., 2] - med))
    f[7, 10:13, 2] = 0.5 * (low + base.threshold)
    seg = segment_surfaces(f, 1e-3)
    assert low < f[7, 10, 2] < seg.threshold
    assert seg.contact_mask[7, 10] and not seg.contact_mask[7, 11:13].any()
    assert not seg.contact_mask[6, 11] and (seg.labels[7, 10:13] == [0, -1, -1]).all()


def test_an_invalid_taxel_takes_a_label_from_two_neighbours_not_one():
    f = np.zeros((16, 16, 3))
    f[5:11, 5:11, 2] = 0.2
    f[7, 7] = np.nan  # inside: four neighbours on the surface
    f[4, 5] = np.nan  # outside the corner: one neighbour on it
    seg = segment_surfaces(f, 1e-3)
    assert seg.n_surfaces == 1
    assert seg.labels[7, 7] == 0 and seg.labels[4, 5] == -1
    assert seg.contact_mask.sum() == 35 and (seg.labels == 0).sum() == 36


def _oblique(angle_deg, tilt_deg, offset=0.2e-3):
    planes = ridge_planes(np.deg2rad(angle_deg), np.deg2rad(tilt_deg), np.deg2rad(tilt_deg), offset)
    return synthetic_frame(planes, pitch=1e-3, depth=1.0e-3, stiffness=2e8)


@pytest.mark.parametrize("angle, tilt", [(5.0, 15.0), (10.0, 20.0), (10.0, 25.0)])
def test_oblique_shallow_ridge_is_two_faces(angle, tilt):
    """A ridge line a few degrees off the taxel rows, faces 15-25 deg: along the edge
    the straddling taxels' area share changes by tan(angle) of a taxel per taxel, so
    their directions differ by less than ``edge_angle`` from one taxel to the next and
    linked both faces into one component (one surface at 0 deg before). Cut at its
    direction steps: the two faces, their normals exact (pure face forces), the edge
    along the ridge line."""
    from tactile_grasp.perception.edges import find_edges

    sf = _oblique(angle, tilt)
    seg = segment_surfaces(sf.forces, 1e-3)
    assert seg.n_surfaces == 2
    errs = [min(_angle_deg(s.normal, n) for s in seg.surfaces) for n in sf.normals]
    assert max(errs) < 0.05, errs
    assert _best_iou(seg.labels, sf.face_id, 2, sf.forces) > 0.9
    (line,) = find_edges(seg).lines
    assert abs(np.degrees(line.angle) - angle) < 0.5


def test_oblique_shallow_ridge_through_the_default_sensor():
    """15 deg off the rows, faces 20 deg, read through the default sensor preset (2 %
    noise, dead taxels, crosstalk; seeds 0-5): one surface at 0 deg before on every
    seed; now the two strongest surfaces are the two faces, within 3 deg (recorded: the
    worse face 0.85-2.26 deg), and 5 of 6 frames have exactly two."""
    from tactile_grasp.sensor import TactileSensor

    sf = _oblique(15.0, 20.0)
    n_two = 0
    for seed in range(6):
        sensor = TactileSensor("fingertip_16x16", "default", seed=seed)
        f, _ = sensor.measure(sf.forces, 293.15, 0.0)
        seg = segment_surfaces(f, 1e-3)
        assert seg.n_surfaces >= 2, seed
        n_two += seg.n_surfaces == 2
        a, b = seg.surfaces[0].normal, seg.surfaces[1].normal
        err = min(
            max(_angle_deg(a, sf.normals[0]), _angle_deg(b, sf.normals[1])),
            max(_angle_deg(a, sf.normals[1]), _angle_deg(b, sf.normals[0])),
        )
        assert err < 3.0, (seed, err)
    assert n_two >= 5


def test_torsion_swirl_over_an_elongated_land_stays_one_surface():
    """A flat land under a torsion at the slip limit: the shear turns the force
    direction along the land's length, by more than ``merge_angle`` end to end, with
    direction steps at the rim. No straight edge separates its two ends (the edge of
    two faces would run along their cross product, here along the land), so it is not
    cut: one surface (the cut without that test called it two)."""
    sf = synthetic_frame(np.array([[0.0, 0.0, 0.0]]), pitch=1e-3, depth=0.1e-3, stiffness=2e8,
                         footprint_axes=(7.5e-3, 1.8e-3), footprint_angle=1.0,
                         torsion_rate=200.0, mu=0.8)  # fmt: skip
    seg = segment_surfaces(sf.forces, 1e-3)
    assert seg.n_surfaces == 1
    assert _angle_deg(seg.normals[0], [0.0, 0.0, 1.0]) < 1.0
