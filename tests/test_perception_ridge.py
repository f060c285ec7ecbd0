"""The ridge test of the perception pipeline: an edge between two faces or one curved
face, told apart by a line fit, and the re-segmentation along the fitted line."""

import contextlib
import math

import numpy as np
import pytest

from tactile_grasp.perception import perceive, segment_ridge, segment_surfaces
from tactile_grasp.perception.detector.verify import DEFAULT_TABLE
from tactile_grasp.perception.evaluate import frame_truth_surfaces, generate_frames
from tactile_grasp.perception.segment import relabel_ridge
from tactile_grasp.perception.synthetic import ridge_planes, synthetic_frame

PITCH = 1e-3


def _angle_deg(a, b):
    return math.degrees(
        math.acos(np.clip(np.dot(a, b) / np.linalg.norm(a) / np.linalg.norm(b), -1, 1))
    )


def _miou(seg, truth):
    """Mean over truth surfaces of the best IoU with a predicted surface."""
    out = []
    for m, _ in truth:
        best = 0.0
        for j in range(seg.n_surfaces):
            p = seg.labels == j
            best = max(best, (m & p).sum() / max((m | p).sum(), 1))
        out.append(best)
    return float(np.mean(out))


def _synthetic(angle_deg, offset=0.3e-3, tilt=25.0):
    planes = ridge_planes(np.deg2rad(angle_deg), np.deg2rad(tilt), np.deg2rad(tilt), offset)
    return synthetic_frame(planes, pitch=PITCH, depth=1.2e-3, stiffness=2e8)


@pytest.mark.parametrize("angle", [0.0, 20.0, 45.0, 110.0])
def test_relabel_along_the_true_line_recovers_both_faces(angle):
    """An analytic two-face ridge split along its true line: the two faces' taxels and,
    from the taxels off the line (pure face forces), their normals to 0.5 deg."""
    sf = _synthetic(angle)
    seg = segment_surfaces(sf.forces, PITCH)
    two = relabel_ridge(seg, True, math.radians(angle), 0.3e-3)
    assert two.n_surfaces == 2
    # within the contact the split is the faces' (the truth also marks rim taxels
    # below the contact threshold)
    truth = [((sf.face_id == k) & (seg.labels >= 0), k) for k in (0, 1)]
    assert _miou(two, truth) > 0.97
    errs = sorted(min(_angle_deg(s.normal, n) for n in sf.normals) for s in two.surfaces)
    assert errs[-1] < 0.5, errs
    # the normal forces of the scalar map still sum to the frame's
    assert two.normal_force.sum() == pytest.approx(seg.normal_force.sum(), rel=0.02)
    one = relabel_ridge(seg, False, 0.0, 0.0)
    assert one.n_surfaces == 1
    np.testing.assert_array_equal(one.labels >= 0, seg.labels >= 0)
    # one surface: its normal lies between the two faces'
    a, b = sf.normals
    n = one.normals[0]
    assert _angle_deg(n, a) < _angle_deg(a, b) and _angle_deg(n, b) < _angle_deg(a, b)


def test_relabel_edge_cases():
    sf = _synthetic(30.0)
    seg = segment_surfaces(sf.forces, PITCH)
    # a line that misses the contact leaves one surface
    far = relabel_ridge(seg, True, math.radians(30.0), 20e-3)
    assert far.n_surfaces == 1
    # no contact: returned as it is
    empty = segment_surfaces(np.zeros((16, 16, 3)), PITCH)
    assert relabel_ridge(empty, True, 0.0, 0.0) is empty
    # an invalid taxel inside the contact gets a label from its neighbours, no NaN
    f = sf.forces.copy()
    r, c = np.argwhere(sf.face_id == 0)[3]
    f[r, c] = np.nan
    seg_nan = segment_surfaces(f, PITCH)
    two = relabel_ridge(seg_nan, True, math.radians(30.0), 0.3e-3)
    assert two.labels[r, c] >= 0 and np.isfinite(two.normals).all()


pytestmark_table = pytest.mark.skipif(not DEFAULT_TABLE.exists(), reason="no line table")


def _ideal(obj, surface, angle, lateral):
    from tactile_grasp.objects import get_object
    from tactile_grasp.sensor import simulate

    return simulate(
        "fingertip_16x16",
        get_object(obj),
        normal_force=3.0,
        surface=surface,
        offset=0.0,
        lateral=lateral,
        angle=angle,
    )


@pytestmark_table
def test_perceive_splits_a_hex_edge_and_keeps_a_torx_lobe_whole():
    """Ideal frames of held keys: the hex key's edge comes out as two surfaces and the
    Torx key's lobe as one, each close to the simulator's truth surfaces."""
    rng = np.random.default_rng(2)
    edge_ious, lobe_ious, edges_split, lobes_whole = [], [], 0, 0
    for _ in range(10):
        ang, lat = float(rng.uniform(0, np.pi)), float(rng.uniform(-0.5e-3, 0.5e-3))
        hex_frame = _ideal("hex_key", "long_arm_edge", ang, lat)
        p = perceive(hex_frame)
        assert p.ridge == ("two faces" if p.segmentation.n_surfaces == 2 else "one face")
        assert perceive(hex_frame, ridge=False).ridge == ""
        edges_split += p.segmentation.n_surfaces == 2
        edge_ious.append(_miou(p.segmentation, frame_truth_surfaces(hex_frame)))
        lobe = _ideal("star_key", "long_arm_lobe", ang, lat)
        q = perceive(lobe)
        lobes_whole += q.segmentation.n_surfaces == 1
        lobe_ious.append(_miou(q.segmentation, frame_truth_surfaces(lobe)))
    # the line fit calls about 9 in 10 ideal frames right (9 edges and 8 lobes here;
    # 23/23 and 22/24 of held keys in test_detector_verifier): the ideal lobe and edge
    # are most alike where the line runs along a taxel row
    assert edges_split >= 8 and lobes_whole >= 8, (edges_split, lobes_whole)
    assert np.median(edge_ious) > 0.7 and np.median(lobe_ious) > 0.85, (edge_ious, lobe_ious)
    # a button is no ridge: the same result with and without the test
    from tactile_grasp.objects import get_object
    from tactile_grasp.sensor import simulate

    b = simulate("fingertip_16x16", get_object("button_round"), normal_force=3.0)
    np.testing.assert_array_equal(
        perceive(b).segmentation.labels, perceive(b, ridge=False).segmentation.labels
    )
    assert perceive(b).ridge == ""
    # the ridge gate: moment ratio of the normal force above 30 % of its peak
    from tactile_grasp.perception.detector.verify import LineVerifier
    from tactile_grasp.perception.pipeline import RIDGE_ELONGATION, RIDGE_PEAK_SHARE

    v = LineVerifier()
    assert v.elongation(b, RIDGE_PEAK_SHARE) < 1.5
    assert v.elongation(hex_frame, RIDGE_PEAK_SHARE) > RIDGE_ELONGATION
    assert v.elongation(np.zeros((16, 16, 3))) == 0.0


@pytestmark_table
def test_ridge_test_lifts_the_noisy_multi_face_iou():
    """At the default sensor faults (a seed of its own), the hex-key edges' IoU against
    the truth rises well above the direction rules' (recorded, seeds 1, 3, 5, 11:
    0.35-0.40 -> 0.57-0.67), and the Torx lobes' does not fall."""
    from tactile_grasp.perception.evaluate import score_frame

    got = {"hex_key/long_arm_edge": [], "star_key/long_arm_lobe": []}
    for fr, case, multi, straight in generate_frames(13, 60, 0.02):
        if case in got:
            a = score_frame(perceive(fr), fr, case, straight, multi).iou
            b = score_frame(perceive(fr, ridge=False), fr, case, straight, multi).iou
            got[case].append((a, b))
    edge = np.array(got["hex_key/long_arm_edge"])
    lobe = np.array(got["star_key/long_arm_lobe"])
    assert len(edge) >= 10 and len(lobe) >= 5
    assert edge[:, 0].mean() >= edge[:, 1].mean() + 0.1, edge.mean(axis=0)
    assert lobe[:, 0].mean() >= lobe[:, 1].mean() - 0.02, lobe.mean(axis=0)


@pytest.mark.parametrize("two_faces", [True, False])
def test_segment_ridge_equals_relabelling_the_full_segmentation(two_faces):
    """The fast path (contact mask, then the ridge labels) gives what re-labelling the
    full direction-rule segmentation gives: same labels, normals and scalar map, NaN
    taxels included."""
    from tactile_grasp.perception import segment_ridge

    rng = np.random.default_rng(4)
    for angle in (0.0, 25.0, 60.0):
        sf = _synthetic(angle, tilt=20.0)
        f = sf.forces + rng.normal(0, 2e-3, sf.forces.shape)
        f[5, 7] = np.nan
        a = segment_ridge(f, PITCH, two_faces, math.radians(angle), 0.3e-3)
        b = relabel_ridge(segment_surfaces(f, PITCH), two_faces, math.radians(angle), 0.3e-3)
        np.testing.assert_array_equal(a.labels, b.labels)
        np.testing.assert_allclose(a.normals, b.normals, atol=1e-12)
        np.testing.assert_allclose(a.normal_force, b.normal_force, atol=1e-12)
    empty = segment_ridge(np.zeros((16, 16, 3)), PITCH, True, 0.0, 0.0)
    assert empty.n_surfaces == 0


def test_ridge_path_input_errors_match_segment_surfaces():
    """A ridge frame gets the errors every frame gets: unknown or bad segmentation
    options, and bad line parameters of the ridge functions."""
    from tactile_grasp.exceptions import InputError, NonFiniteError

    frame = _ideal("hex_key", "long_arm_edge", 0.4, 0.0)
    from tactile_grasp.exceptions import UnknownNameError

    with pytest.raises(UnknownNameError, match="segment_options='min_cores'.*min_core,"):
        perceive(frame, min_cores=3)  # a TypeError from segment_surfaces before
    with pytest.raises(InputError, match="valley_ratio"):
        perceive(frame, valley_ratio=5.0)
    seg = segment_surfaces(frame.forces, PITCH)
    with pytest.raises((InputError, NonFiniteError), match="angle"):
        relabel_ridge(seg, True, float("nan"), 0.0)
    with pytest.raises((InputError, NonFiniteError), match="lateral"):
        segment_ridge(frame.forces, PITCH, True, 0.0, "x")
    bad = frame.forces.copy()
    bad[8, 8, 0] = np.inf
    with pytest.raises(NonFiniteError):
        perceive(bad, PITCH)


def test_small_round_contacts_skip_the_ridge_test():
    """Gaussian blobs of 0.4-0.8 taxel: no ridge, the direction rules' result."""
    rng = np.random.default_rng(9)
    x, y = np.meshgrid(np.arange(16.0), np.arange(16.0))
    for _ in range(40):
        cx, cy, sig = rng.uniform(4, 11), rng.uniform(4, 11), rng.uniform(0.4, 0.8)
        f = np.zeros((16, 16, 3))
        f[..., 2] = 0.5 * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * sig**2))
        f += rng.normal(0, 2e-3, f.shape)
        a, b = perceive(f, PITCH), perceive(f, PITCH, ridge=False)
        np.testing.assert_array_equal(a.segmentation.labels, b.segmentation.labels)


def _model_ridge(angle, lateral, a, tan_phi, q, pitch=PITCH, n=16, fine=40):
    """A frame rendered from the ridge model of ``segment._ridge_normals`` itself: the
    parabola pressure of half-width ``a`` across the line, conforming traction
    ``p·tan_phi`` away from the line, and a friction ``q`` [Pa] across the line, uniform
    over the contact; each taxel integrates its footprint (``fine`` x ``fine`` cells)."""
    c = (np.arange(n) - 0.5 * (n - 1)) * pitch
    u = ((np.arange(fine) + 0.5) / fine - 0.5) * pitch
    X = c[None, :, None, None] + u[None, None, None, :]
    Y = c[:, None, None, None] + u[None, None, :, None]
    b = np.array([-math.sin(angle), math.cos(angle)])
    s = b[0] * X + b[1] * Y - lateral
    p = 1e5 * np.clip(1.0 - (s / a) ** 2, 0.0, None)
    shear = (p * tan_phi * np.sign(s) + q * (np.abs(s) < a)).sum(axis=(2, 3))
    dA = (pitch / fine) ** 2
    f = np.zeros((n, n, 3))
    f[..., 0], f[..., 1] = shear * b[0] * dA, shear * b[1] * dA
    f[..., 2] = p.sum(axis=(2, 3)) * dA
    return f


@pytest.mark.parametrize(
    "angle, lateral, a", [(0.0, 0.3e-3, 0.5e-3), (0.35, -0.2e-3, 0.7e-3), (0.79, 0.1e-3, 0.4e-3)]
)
def test_ridge_tilt_recovers_the_model_it_assumes(angle, lateral, a):
    """The compiled fit of the ridge model returns the tilt and half-width of a frame
    rendered from that model (numerical footprint integrals against its closed forms),
    the friction across the line removed; its footprint convolutions match a numerical
    quadrature."""
    from tactile_grasp.perception import _segment_kernels as K
    from tactile_grasp.perception.segment import grid

    tan_phi = math.tan(math.radians(30.0))
    f = _model_ridge(angle, lateral, a, tan_phi, q=3e3)
    ft = f.reshape(-1, 3).T.copy()
    g = grid(16, 16, PITCH)
    t, a_fit, pure = K.ridge_tilt(
        ft,
        ft[2] > 1e-9,
        np.ones(256, bool),
        g.x,
        g.y,
        angle,
        lateral,
        PITCH,
        2.5e-3,
        0.05e-3,
        2e-3,
    )
    assert t == pytest.approx(tan_phi, rel=2e-3)
    assert a_fit == pytest.approx(a, rel=1e-2)
    assert 0.0 <= pure < 0.4  # a narrow ridge: the fit, not the core taxels
    # the closed-form footprint convolutions against a numerical quadrature
    w1, w2 = sorted((abs(math.cos(angle)), abs(math.sin(angle))), reverse=True)
    grid_u = np.linspace(-0.5, 0.5, 801)
    for x in (-0.9, -0.2, 0.0, 0.4, 1.1):
        uu, vv = np.meshgrid(grid_u, grid_u)
        sx = x + uu * math.cos(angle) + vv * math.sin(angle)  # across-line positions
        k = np.clip(1.0 - (sx / (a / PITCH)) ** 2, 0.0, None)
        for kind, vals in ((0, k), (1, k * np.sign(sx)), (2, np.abs(sx) < a / PITCH)):
            assert K._trap(kind, x, a / PITCH, w1, w2) == pytest.approx(
                float(np.mean(vals)), abs=3e-3
            )


def test_ridge_tilt_fits_every_valid_taxel_not_only_the_thresholded_ones():
    """A frame of the ridge model with white noise (10 mN, the default preset's) and the
    contact mask a threshold of 3 sigma: fitting only the taxels above it sees the
    low-force taxels that noise lifted over it, a wider profile (mean over 30 noise draws:
    half-width 10 % too large, tilt 28.6 deg for 30); the kernel fits every valid taxel
    within the contact's along-line extent (30.4 deg, half-width 0.5 % off)."""
    from tactile_grasp.perception import _segment_kernels as K
    from tactile_grasp.perception.segment import grid

    angle, lateral, a = 0.35, 0.15e-3, 0.45e-3
    tan_phi = math.tan(math.radians(30.0))
    clean = _model_ridge(angle, lateral, a, tan_phi, q=3e3)
    clean[..., :] *= 2.4 / clean[..., 2].sum()  # a 2.4 N contact
    g = grid(16, 16, PITCH)
    rng = np.random.default_rng(5)
    fit, thresholded = [], []
    for _ in range(30):
        f = clean + rng.normal(0.0, 0.01, clean.shape)
        ft = f.reshape(-1, 3).T.copy()
        inside = ft[2] > 0.03
        args = (g.x, g.y, angle, lateral, PITCH, 2.5e-3, 0.05e-3, 2e-3)
        fit.append(K.ridge_tilt(ft, inside, np.ones(256, bool), *args)[:2])
        thresholded.append(K.ridge_tilt(ft, inside, inside, *args)[:2])
    tilt = np.degrees(np.arctan(np.array(fit)[:, 0]))
    tilt_thr = np.degrees(np.arctan(np.array(thresholded)[:, 0]))
    assert abs(tilt.mean() - 30.0) < 0.5 and np.array(fit)[:, 1].mean() == pytest.approx(
        a, rel=0.05
    )
    assert tilt_thr.mean() < 29.0 and np.array(thresholded)[:, 1].mean() > 1.05 * a


@pytestmark_table
def test_contact_of_the_line_models():
    """Held Allen and Torx keys (``eval perception``'s generator, default faults,
    generator seed 13): the simulator's contact taxels against the contact masks
    (mean IoU): the thresholded mask (it misses the taxels a contact edge barely
    enters, whose force is below the noise, and takes the spill-over ones), the
    fitted parabola's (taxels whose footprint reaches ``|s| < a``: ``segment_ridge``
    alone, two-face ridges) and the fitted line-profile model's (``perceive``).
    Measured: hex-key edges (20 frames) 0.75 / 0.89 / 0.91, Torx-key valleys (20)
    0.75 / - / 0.95, Torx-key lobes (10) 0.77 / - / 0.95; the surfaces' mean IoU
    0.64 / 0.76 / 0.77 (the straddling taxels decide the hex edges' rest), 0.78 / - /
    0.96, 0.81 / - / 0.95."""
    import tactile_grasp.perception.pipeline as P
    import tactile_grasp.perception.segment as S

    cases = ("hex_key/long_arm_edge", "star_key/long_arm_valley", "star_key/long_arm_lobe")
    rules = {"threshold": (False, False), "parabola": (True, False), "profile": (True, True)}
    contact = {(c, r): [] for c in cases for r in rules}
    iou = {k: [] for k in contact}
    keep = S.RIDGE_MODEL_CONTACT, P.LINE_MODEL_CONTACT
    try:
        for frame, case, _, _ in generate_frames(13, 96, 0.02):
            if case not in cases:
                continue
            truth = np.asarray(frame.truth.contact_mask)
            for rule, flags in rules.items():
                S.RIDGE_MODEL_CONTACT, P.LINE_MODEL_CONTACT = flags
                p = perceive(frame, crosstalk=0.01)
                m = p.segmentation.contact_mask
                contact[case, rule].append((m & truth).sum() / (m | truth).sum())
                iou[case, rule].append(_miou(p.segmentation, frame_truth_surfaces(frame)))
    finally:
        S.RIDGE_MODEL_CONTACT, P.LINE_MODEL_CONTACT = keep
    c = {k: float(np.mean(v)) for k, v in contact.items()}
    m = {k: float(np.mean(v)) for k, v in iou.items()}
    edge, valley, lobe = cases
    assert c[edge, "threshold"] + 0.1 < c[edge, "parabola"] < c[edge, "profile"], c
    assert m[edge, "threshold"] + 0.07 < min(m[edge, "parabola"], m[edge, "profile"]), m
    for case in (valley, lobe):
        assert c[case, "profile"] > max(0.9, c[case, "threshold"] + 0.15), (case, c)
        assert m[case, "profile"] > max(0.88, m[case, "threshold"] + 0.1), (case, m)


def test_line_model_contact_widens_where_the_line_meets_the_rim():
    """Where a line contact runs off the pad, the pad's free border changes its profile
    (the pressure rises, the contact widens); the line model's contact takes the table's
    rim factor and 2-D rim profile there, as the fit does. On ideal hex-edge and
    Torx-lobe frames (12, seed 3) it holds 0.986 of the truth contact taxels within one
    taxel of the border (0.958 with the interior profile alone) and every interior one,
    with 0.8 taxels per frame outside the truth contact."""
    cases = (("hex_key", "long_arm_edge", True, True), ("star_key", "long_arm_lobe", False, True))
    rim_recall, inner_recall, extra = [], [], []
    for frame, _, _, _ in generate_frames(3, 12, 0.0, cases):
        lab = perceive(frame).segmentation.labels
        truth = np.asarray(frame.truth.contact_mask)
        r, c = np.indices(lab.shape)
        rim = np.minimum.reduce([r, lab.shape[0] - 1 - r, c, lab.shape[1] - 1 - c]) <= 1
        rim_recall.append(np.sum(truth & rim & (lab >= 0)) / max(np.sum(truth & rim), 1))
        inner_recall.append(np.sum(truth & ~rim & (lab >= 0)) / max(np.sum(truth & ~rim), 1))
        extra.append(np.sum(~truth & (lab >= 0)))
    assert np.mean(rim_recall) >= 0.975, rim_recall
    assert np.mean(inner_recall) >= 0.995, inner_recall
    assert np.mean(extra) <= 1.5, extra


@pytestmark_table
def test_line_model_contact_runs_off_the_pad_when_its_extent_reaches_the_rim():
    """The measured contact's along-line extent bounds a line model's contact, except
    where it ends within ``RIM_REACH`` of where the line leaves the pad: there the line
    runs off the pad (its last taxels before the rim can lie below the threshold), and
    the contact goes on to the rim. An ideal hex-key edge, the measured contact cut
    1.5 mm (reaches the rim) and 3 mm (stops) short of where the line leaves the pad."""
    from tactile_grasp.perception.detector import _verify_kernels as K
    from tactile_grasp.perception.detector.verify import RIM_REACH, LineVerifier
    from tactile_grasp.sensor import simulate

    frame = simulate("fingertip_16x16", "hex_key", surface="long_arm_edge", angle=0.3,
                     normal_force=3.0)  # fmt: skip
    v = LineVerifier()
    _, pose = v.fit(frame.forces, [0])
    th, lat = float(pose[0, 0]), float(pose[0, 1])
    lo, hi = K._chord(th, lat, *v._half)
    fn = frame.forces[..., 2].ravel()
    full, _ = v.model_contact(frame.forces, 0, pose[0], fn > 0.03)
    assert 1.5e-3 < RIM_REACH < 3.0e-3
    for sign, rim in ((1.0, hi), (-1.0, -lo)):  # either end of the line
        t = sign * (math.cos(th) * v._x + math.sin(th) * v._y)  # along the line [m]
        assert np.any(full & (t > rim - 1.0e-3))  # the whole line's contact reaches it
        for short, reaches in ((1.5e-3, True), (3.0e-3, False)):
            inside = (fn > 0.03) & (t <= rim - short)
            got, _ = v.model_contact(frame.forces, 0, pose[0], inside)
            end = t[inside].max()
            beyond = t > end + 1e-9
            if reaches:
                np.testing.assert_array_equal(got & beyond, full & beyond)
                assert (got & beyond).any()
            else:
                assert not (got & beyond).any()
            # short of the extent's end the contact is the whole line's
            np.testing.assert_array_equal(got & ~beyond, full & ~beyond)


@contextlib.contextmanager
def _core_directions():
    """Every ridge counts as wide: the faces' normals are their core taxels' mean
    directions (the fallback of ``segment._ridge_normals``)."""
    import tactile_grasp.perception.segment as S

    keep = S.RIDGE_PURE_SHARE
    S.RIDGE_PURE_SHARE = -1.0
    try:
        yield
    finally:
        S.RIDGE_PURE_SHARE = keep


def test_narrow_wedge_faces_from_the_ridge_fit():
    """A narrow analytic wedge (30 deg faces, 0.25 mm deep, its line 0.3 mm off the
    taxel centres): the ridge fit gives both faces' normals within 1.5 deg, where the
    core taxels' mean directions (the fallback) are 4-18 deg off."""
    for angle in (20.0, 45.0, 110.0):
        planes = ridge_planes(np.deg2rad(angle), np.deg2rad(30), np.deg2rad(30), 0.3e-3)
        sf = synthetic_frame(planes, pitch=PITCH, depth=0.25e-3, stiffness=2e8)
        seg = segment_surfaces(sf.forces, PITCH)
        two = relabel_ridge(seg, True, math.radians(angle), 0.3e-3)
        errs = [min(_angle_deg(s.normal, n) for n in sf.normals) for s in two.surfaces]
        assert two.n_surfaces == 2 and max(errs) < 1.5, (angle, errs)
        with _core_directions():
            core = relabel_ridge(seg, True, math.radians(angle), 0.3e-3)
        core_errs = [min(_angle_deg(s.normal, n) for n in sf.normals) for s in core.surfaces]
        assert max(core_errs) > 3.0 * max(errs), (angle, errs, core_errs)


@pytestmark_table
def test_hex_edge_face_normals_of_held_keys():
    """Noisy frames of held hex keys pressed on an edge (``eval perception``'s
    generator, default noise, the key's weight as shear, the crosstalk not removed):
    the ridge fit's face normals have a median error under 3 deg (2.2 measured) and
    under 0.6 of the core taxels' mean directions' (6.4; those see few taxels, each
    holding both faces and the friction).
    On ideal frames without load the core directions are good (0.6 deg median
    against the fit's 1.2 deg: the parabola and the rounded corner); noise and load
    are what the fit is for."""
    fit, core = [], []
    for frame, case, _, _ in generate_frames(11, 48, 0.02):
        if case != "hex_key/long_arm_edge":
            continue
        faces = [n for n in frame.truth.face_normals.values() if abs(n[2]) < 0.99]
        for out in (fit, core):
            with _core_directions() if out is core else contextlib.nullcontext():
                p = perceive(frame)
            if p.ridge != "two faces":
                continue
            # the pipeline's normals point along the force (into the object): -n_face
            out.extend(min(_angle_deg(s.normal, -np.asarray(n)) for n in faces)
                       for s in p.segmentation.surfaces)  # fmt: skip
    assert len(fit) >= 12
    assert np.median(fit) < 3.0 and np.median(fit) < 0.6 * np.median(core), (fit, core)


@pytestmark_table
def test_valley_test_takes_the_valleys_and_nothing_else():
    """``eval perception``'s generator (default faults, generator seed 17): the valley
    test splits the Torx keys' valleys along the fitted valley line into the two
    flanks, each predicted flank lying in a different truth flank (its contact taxels
    that the truth counts in contact all in one truth surface: measured on every frame,
    asserted >= 90 % per frame); it takes no other case (hex flats and screwdriver lands
    reach its moment ratio, buttons do not)."""
    import math as m

    from tactile_grasp.exceptions import InputError
    from tactile_grasp.perception import segment_valley

    verdicts, purity = {}, []
    for frame, case, _, _ in generate_frames(17, 96, 0.02):
        p = perceive(frame, crosstalk=0.01)
        verdicts.setdefault(case, []).append(p.ridge)
        if p.ridge == "valley":
            seg = p.segmentation
            assert seg.n_surfaces == 2
            # each flank is one truth flank: its taxels in contact lie (nearly) all in
            # one truth surface, a different one for each
            truth = frame_truth_surfaces(frame)
            owner = []
            for k in range(2):
                mine = seg.labels == k
                share = [np.count_nonzero(mine & t) for t, _ in truth]
                inside = max(np.count_nonzero(mine & (sum(t for t, _ in truth) > 0)), 1)
                owner.append(int(np.argmax(share)))
                purity.append(max(share) / inside)
            assert owner[0] != owner[1]
    valley = verdicts.pop("star_key/long_arm_valley")
    assert valley.count("valley") >= 0.9 * len(valley), valley
    assert np.median(purity) > 0.98 and np.min(purity) > 0.9, purity
    for case, v in verdicts.items():
        assert "valley" not in v, case
    with pytest.raises(InputError, match="angle"):
        segment_valley(np.zeros((16, 16, 3)), PITCH, m.nan, 0.0)


def test_prism_rule_removes_a_common_friction_shear():
    """An analytic wide ridge (25 deg faces, pressed 1.2 mm: the core taxels hold pure
    face forces) with a friction shear of 7 % of the pressure in a fixed direction (4
    deg of tilt on every face): split along its line, the two faces' normals by the
    prism rule (no along-line part, the across-line part split by the symmetric-tilt
    rule) are within 0.3 deg of the faces'. A single face of an elongated contact
    (10 deg across its axis) loses the along-line part of the shear exactly; the
    across-line part stays (a single face cannot tell it from its tilt)."""
    from tactile_grasp.perception import prism_normals

    angle, offset = 0.35, 0.3e-3
    shear = (0.06, -0.04)
    planes = ridge_planes(angle, np.deg2rad(25), np.deg2rad(25), offset)
    sf = synthetic_frame(planes, pitch=PITCH, depth=1.2e-3, stiffness=2e8, shear_ratio=shear)
    two = relabel_ridge(segment_surfaces(sf.forces, PITCH), True, angle, offset)
    errs = [min(_angle_deg(s.normal, n) for n in sf.normals) for s in two.surfaces]
    assert two.n_surfaces == 2 and max(errs) < 0.3, errs
    # one face, tilted across the axis, the shear along it then across it
    ax = np.array([math.cos(angle), math.sin(angle)])
    ac = np.array([-ax[1], ax[0]])
    plane = np.array([[*(np.tan(np.deg2rad(10)) * ac), 0.0]])
    for along, across, expect in ((0.05, 0.0, 0.0), (0.0, 0.05, math.degrees(math.atan(0.05)))):
        sh = along * ax + across * ac
        sf = synthetic_frame(plane, pitch=PITCH, depth=2.5e-3, stiffness=2e7, shear_ratio=sh,
                             footprint_axes=(6e-3, 2e-3), footprint_angle=angle)  # fmt: skip
        seg = segment_surfaces(sf.forces, PITCH)
        assert seg.n_surfaces == 1
        before = _angle_deg(seg.surfaces[0].normal, sf.normals[0])
        after = _angle_deg(prism_normals(seg, angle).surfaces[0].normal, sf.normals[0])
        assert after == pytest.approx(expect, abs=0.3), (along, across, before, after)
        if along:
            assert before > 2.0  # the along-line shear had tilted it


def test_line_model_splits_checked_and_stable():
    """A model contact with no valid taxel gives no surface; a contact callable that
    returns the wrong thing and bad arguments of ``LineVerifier.model_contact`` and of
    ``perceive(crosstalk=)`` raise errors naming them; ``prism_normals`` keeps the
    labels (a NaN block on the contact's edge: the same labels, twice)."""
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.perception import prism_normals
    from tactile_grasp.perception.detector.verify import LineVerifier

    sf = _synthetic(20.0)
    seg = segment_surfaces(sf.forces, PITCH)
    none = relabel_ridge(seg, True, math.radians(20), 0.3e-3, contact=np.zeros((16, 16), bool))
    assert none.n_surfaces == 0 and not (none.labels >= 0).any()
    with pytest.raises(InputError, match="contact"):
        relabel_ridge(seg, True, 0.35, 0.0, contact=lambda inside: np.ones((16, 16), bool))
    with pytest.raises(InputError, match="contact"):
        relabel_ridge(seg, True, 0.35, 0.0, contact=np.ones((15, 16), bool))
    v = LineVerifier()
    with pytest.raises(InputError, match="inside"):
        v.model_contact(sf.forces, 0, (0.35, 0.0), np.ones(10, bool))
    with pytest.raises(InputError, match="pose"):
        v.model_contact(sf.forces, 0, (0.35,), np.ones(256, bool))
    with pytest.raises(InputError, match="pose"):
        v.model_contact(sf.forces, 0, (math.nan, 0.0), np.ones(256, bool))
    with pytest.raises(InputError, match="h"):
        v.model_contact(sf.forces, 7, (0.35, 0.0), np.ones(256, bool))
    for bad in (None, np.array([0.01, 0.02]), 0.5):
        with pytest.raises(InputError, match="crosstalk"):
            perceive(sf.forces, PITCH, crosstalk=bad)
    # prism_normals on a one-surface elongated contact with a NaN block on its edge
    f = sf.forces.copy()
    rows, cols = np.nonzero(seg.labels >= 0)
    r0, c0 = rows.max() - 1, cols[np.argmax(rows)]
    f[r0 : r0 + 2, max(c0 - 1, 0) : c0 + 2] = np.nan
    one = relabel_ridge(segment_surfaces(f, PITCH), False, math.radians(20), 0.3e-3)
    once = prism_normals(one, math.radians(20))
    twice = prism_normals(once, math.radians(20))
    np.testing.assert_array_equal(once.labels, one.labels)
    np.testing.assert_array_equal(twice.labels, one.labels)
    assert once.surfaces[0].n_taxels == one.surfaces[0].n_taxels


@pytestmark_table
def test_flat_gate_keeps_screwdriver_lands_off_the_ridge_path():
    """Fluted screwdriver lands long enough to reach the ridge's moment ratio
    (``eval perception``'s generator, seed 11): without the flat-profile gate 3 of the
    9 are split by the ridge test (2 of them as two faces of an edge they do not have);
    with it 1; a hex edge or a Torx lobe keeps its verdict."""
    import tactile_grasp.perception.pipeline as P

    keep = P.RIDGE_FLAT_GATE
    got = {}
    try:
        for gate in (0.0, keep):
            P.RIDGE_FLAT_GATE = gate
            got[gate] = [(c, perceive(f, crosstalk=0.01).ridge)
                         for f, c, _, _ in generate_frames(11, 96, 0.02)]  # fmt: skip
    finally:
        P.RIDGE_FLAT_GATE = keep

    def lands(v):
        return sum(1 for c, r in v if c == "screwdriver/handle_land" and r)

    assert lands(got[0.0]) >= 3 and lands(got[keep]) <= 1, got
    keys = [(a, b) for a, b in zip(got[0.0], got[keep]) if a[0].startswith(("hex", "star"))]
    assert all(a == b for a, b in keys)


def test_the_line_models_on_the_fine_pad():
    """``fingertip_32x32`` (0.5 mm pitch) has its own shipped line table, and the
    verifier's per-taxel force thresholds scale with the taxel area: a Torx lobe is one
    curved face there and a hex edge two faces (without the table the direction rules
    split the lobe into two 22 deg faces; ``eval perception`` on that pad, seeds 7 / 11,
    160 frames: mIoU 0.653 / 0.650 -> 0.886 / 0.887). A pad with no table is refused
    by name."""
    import math

    from tactile_grasp.exceptions import CheckpointError
    from tactile_grasp.perception import perceive
    from tactile_grasp.perception.detector.verify import (
        END_ON,
        MOMENT_THRESHOLD,
        LineVerifier,
        default_table,
        table_for,
    )
    from tactile_grasp.sensor import simulate

    fine = table_for("fingertip_32x32")
    assert fine.pad["name"] == "fingertip_32x32" and table_for("fingertip_16x16") is default_table()
    v = LineVerifier(pad="fingertip_32x32")
    assert v.table is fine
    assert v._moment_thr == pytest.approx(MOMENT_THRESHOLD / 4) and v._end_on == pytest.approx(
        END_ON / 4
    )
    assert LineVerifier()._moment_thr == MOMENT_THRESHOLD
    with pytest.raises(CheckpointError, match="uskin_4x4"):
        table_for("uskin_4x4")
    calls = {}
    for obj, surface in (("star_key", "long_arm_lobe"), ("hex_key", "long_arm_edge")):
        for seed in range(3):
            fr = simulate("fingertip_32x32", obj, surface=surface, normal_force=3.0, angle=0.3 + seed,
                          sensor="default", seed=seed)  # fmt: skip
            per = perceive(fr, crosstalk=0.01)
            calls.setdefault(surface, []).append(per.ridge)
            if surface == "long_arm_edge":
                assert per.segmentation.n_surfaces == 2
                tilts = [math.degrees(math.acos(abs(n[2]))) for n in per.segmentation.normals]
                assert all(18.0 < t < 36.0 for t in tilts), tilts
            else:
                assert per.segmentation.n_surfaces == 1
    assert calls == {"long_arm_lobe": ["one face"] * 3, "long_arm_edge": ["two faces"] * 3}


def test_border_taxels_take_their_side_at_the_inset_centre():
    """rim_inset moves the border taxels' side test (and nothing else) into the pad: a
    line 0.2 mm beside the centre of a border column flips that column's taxels, the
    corners move both ways, interior taxels and 0 keep the geometric centres; bad
    insets are named."""
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.perception.segment import _side_positions

    x0, y0 = _side_positions(16, 16, PITCH, 0.0)
    x, y = _side_positions(16, 16, PITCH, 0.4e-3)
    col, row = np.arange(256) % 16, np.arange(256) // 16
    np.testing.assert_allclose(x - x0, np.where(col == 0, 0.4e-3, np.where(col == 15, -0.4e-3, 0)))
    np.testing.assert_allclose(y - y0, np.where(row == 0, 0.4e-3, np.where(row == 15, -0.4e-3, 0)))
    assert not x.flags.writeable
    # a vertical line (angle pi/2: -x = lateral) between column 0 (x = -7.5 mm) and its
    # inset centre (-7.1 mm): at the centres column 0 lies on one side, inset on the other
    sf = _synthetic(90.0, tilt=20.0)
    f = sf.forces.copy()
    f[..., 2] = 1.0  # every taxel in contact
    lat = 7.3e-3  # the line x = -7.3 mm
    a = segment_ridge(f, PITCH, True, math.pi / 2, lat)
    b = segment_ridge(f, PITCH, True, math.pi / 2, lat, rim_inset=0.4e-3)
    assert a.n_surfaces == 2 and b.n_surfaces == 1  # column 0 joined its neighbours' side
    c = segment_ridge(f, PITCH, True, math.pi / 2, 7.0e-3, rim_inset=0.4e-3)
    d = segment_ridge(f, PITCH, True, math.pi / 2, 7.0e-3)
    np.testing.assert_array_equal(c.labels, d.labels)  # 0.5 mm off: no border taxel moves
    from types import SimpleNamespace

    from tactile_grasp.perception.pipeline import rim_inset_of
    from tactile_grasp.perception.segment import segment_valley

    empty = np.zeros((16, 16, 3))
    flat = SimpleNamespace(forces=empty, pad=SimpleNamespace(pitch=PITCH))
    for bad in (-1e-4, 0.5e-3, math.nan, "0.4"):
        # named on every frame, with a contact or without one
        calls = (
            lambda b: segment_ridge(f, PITCH, True, 0.0, 0.0, rim_inset=b),
            lambda b: segment_ridge(empty, PITCH, True, 0.0, 0.0, rim_inset=b),
            lambda b: segment_valley(empty, PITCH, 0.0, 0.0, rim_inset=b),
            lambda b: relabel_ridge(segment_surfaces(empty, PITCH), True, 0.0, 0.0, rim_inset=b),
            lambda b: perceive(flat, rim_inset=b),
            lambda b: perceive(empty, PITCH, ridge=False, rim_inset=b),
        )
        for call in calls:
            with pytest.raises(InputError, match="rim_inset"):
                call(bad)
    with pytest.raises(InputError, match="pad"):
        rim_inset_of({"pitch_m": 1e-3})  # a detector's pad record, not a pad


def test_the_pads_rounded_rim_unloads_the_outer_part_of_its_border_taxels():
    """The model behind the inset, against the simulator's fine pressure field: hex-key
    edges at 1.5-5 N on the 16x16 pad (rim radius 1 mm = one pitch) put the pressure
    centroid of every loaded border taxel 0.1-0.35 mm inside its centre; the pipeline
    uses the inset on pads whose rim spans the border taxels only."""
    from tactile_grasp.objects import get_object
    from tactile_grasp.perception.pipeline import RIM_SIDE_INSET, rim_inset_of
    from tactile_grasp.sensor import PadSimulator, get_pad

    pad = get_pad("fingertip_16x16")
    sim = PadSimulator(pad)
    half, p = 0.5 * pad.cols * pad.pitch, pad.pitch
    insets = []
    for load, angle in ((1.5, 0.3), (3.0, 1.1), (5.0, 2.0)):
        sim.simulate(get_object("hex_key"), surface="long_arm_edge", normal_force=load, angle=angle)
        fl = sim.last_field
        for u, along in (
            (fl.x + half, fl.y),
            (half - fl.x, fl.y),
            (fl.y + half, fl.x),
            (half - fl.y, fl.x),
        ):
            m = (u < p) & (np.abs(along) < half - p)  # a border column / row, no corners
            for k in range(1, pad.rows - 1):  # each border taxel of that column / row
                t = m & (np.floor((along + half) / p) == k)
                w = fl.pressure * t
                if w.sum() > 0.0:
                    insets.append(float((w * u).sum() / w.sum()) - 0.5 * p)
    insets = np.array(insets)
    assert insets.size >= 12
    assert np.all(insets > 0.1e-3) and np.all(insets < 0.35e-3), insets
    assert rim_inset_of(pad) == pytest.approx(RIM_SIDE_INSET * p)
    assert rim_inset_of("uskin_4x4") == 0.0  # its 2 mm rim within a 4.7 mm taxel


def test_a_line_split_reports_its_fitted_line_as_the_edge():
    """The edge between a line split's two surfaces is the line it was split along
    (Segmentation.line): its angle, a point on it, a direction along it; the direction
    rules' segmentation has no line and keeps the crossings' fit; a single surface has
    neither."""
    from tactile_grasp.perception import find_edges
    from tactile_grasp.perception.segment import segment_valley

    sf = _synthetic(30.0, tilt=25.0)
    th, lat = math.radians(30.0), 0.3e-3
    seg = segment_ridge(sf.forces, PITCH, True, th, lat)
    assert seg.line == (th, lat)
    (edge,) = find_edges(seg).lines
    assert edge.angle == pytest.approx(th, abs=1e-15)
    assert -math.sin(th) * edge.point[0] + math.cos(th) * edge.point[1] == pytest.approx(lat)
    assert abs(edge.direction @ [math.cos(th), math.sin(th)]) == pytest.approx(1.0)
    assert edge.direction_from_normals @ edge.direction > 0.9
    # the same split with the line a tenth of a degree off: the edge follows the line
    seg2 = segment_ridge(sf.forces, PITCH, True, th + 1.7e-3, lat)
    assert find_edges(seg2).lines[0].angle == pytest.approx(th + 1.7e-3, abs=1e-15)
    # a line at -pi/2 reports the folded angle +pi/2
    vert = segment_ridge(_synthetic(90.0).forces, PITCH, True, -math.pi / 2, -0.3e-3)
    assert vert.n_surfaces == 2
    assert find_edges(vert).lines[0].angle == pytest.approx(math.pi / 2)
    rules = segment_surfaces(sf.forces, PITCH)
    assert rules.line is None
    one = segment_ridge(sf.forces, PITCH, False, th, lat)
    assert one.n_surfaces == 1 and one.line is None and not find_edges(one).lines
    rel = relabel_ridge(rules, True, th, lat)
    assert rel.line == (th, lat)
    val = segment_valley(sf.forces, PITCH, th, lat)
    assert val.n_surfaces == 2 and val.line == (th, lat)
