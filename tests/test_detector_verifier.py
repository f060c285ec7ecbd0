"""The line-profile verifier (hex-key edge vs Torx-key lobe) and its use in the detector."""

import math

import numpy as np
import pytest

from tactile_grasp.exceptions import CheckpointError, InputError, ShapeError
from tactile_grasp.perception.detector.verify import (
    DEFAULT_TABLE,
    SURFACES,
    LineTable,
    LineVerifier,
    build_line_table,
)

pytestmark = pytest.mark.skipif(not DEFAULT_TABLE.exists(), reason="no shipped line table")


@pytest.fixture(scope="module")
def verifier():
    return LineVerifier()


def _frame(obj, surface, rng, sensor=None, offset=None):
    """A held key's frame as the detector's data sweep renders it (gravity shear and
    torsion of half the weight), random pose and load."""
    from tactile_grasp.objects import OBJECT_NAMES
    from tactile_grasp.perception.detector.data import _render
    from tactile_grasp.sensor import get_pad

    s = {
        "object": obj,
        "surface": surface,
        "offset": float(rng.uniform(-0.02, 0.02)) if offset is None else offset,
        "lateral": float(rng.uniform(-0.5e-3, 0.5e-3)),
        "angle": float(rng.uniform(0.0, 2 * math.pi)),
        "load": float(rng.uniform(1.0, 4.5)),
        "seed": int(rng.integers(2**31)),
    }
    idx = {n: i for i, n in enumerate(OBJECT_NAMES)}
    return _render(s, get_pad("fingertip_16x16"), sensor, idx)[0]


def test_rebuilt_entries_equal_the_shipped_table():
    """The table is a deterministic function of the simulator: rebuilding one angle bin
    and two load bins reproduces the shipped entries (to its float16 storage)."""
    shipped = LineTable.load(DEFAULT_TABLE)
    assert shipped.surfaces == SURFACES and shipped.pad["name"] == "fingertip_16x16"
    it, loads = 7, (1.9, 4.0)  # 21 deg
    il = [int(np.flatnonzero(np.isclose(shipped.loads, v))[0]) for v in loads]
    part = build_line_table(thetas=[it * shipped.theta_step], loads=loads)
    tol = dict(rtol=2e-3, atol=2e-4)
    np.testing.assert_allclose(part.g[:, 0], shipped.g[:, it][:, il], **tol)
    np.testing.assert_allclose(
        part.border[:, 0], shipped.border[:, it][:, il], rtol=2e-3, atol=2e-3
    )
    a, b = part.g2[:, 0], shipped.g2[:, it][:, il]
    np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
    np.testing.assert_allclose(a[~np.isnan(a)], b[~np.isnan(b)], **tol)


def test_table_profiles_are_physical():
    """The profiles (taxel forces by the distance s of the taxel centre to the line):
    the normal force is even in s and flat-topped over one taxel width (a 1 mm taxel
    covers the whole narrow ridge), the across-line shear is odd and points outward
    (the pad's conforming traction), and one taxel-wide strip carries the load per
    millimetre of a 16 mm line."""
    t = LineTable.load(DEFAULT_TABLE)
    s = t.s0 + t.ds * np.arange(t.g.shape[3])
    for h in (0, 1):  # hex edge, Torx lobe: one ridge
        prof = t.g[h, 0, 3]  # 0 deg, 1.9 N
        np.testing.assert_allclose(prof[:, 0], prof[::-1, 0], atol=1e-6)
        np.testing.assert_allclose(prof[:, 1], -prof[::-1, 1], atol=1e-6)
        assert abs(s[int(np.argmax(prof[:, 0]))]) <= 0.5e-3
        assert np.all(prof[np.abs(s) > 1.3e-3, 0] < 1e-3)
        outward = np.sign(s) * prof[:, 1]
        assert outward.min() > -2e-3 and outward.max() > 0.015
        line_load = prof[:, 0].sum() * t.ds / 1e-3  # [N per mm of line]
        assert abs(line_load - 1.9 / 16) < 0.02, line_load
    # the hex edge's flats tilt the force more than the lobe's curvature
    assert np.abs(t.g[0, 0, 3, :, 1]).max() > 1.3 * np.abs(t.g[1, 0, 3, :, 1]).max()


def test_ideal_frames_are_told_apart(verifier):
    """Ideal (noise-free) frames of held keys at random poses and loads: the hex edge
    is called hex, the Torx lobe Torx; flats and valleys are turned away by the gate."""
    rng = np.random.default_rng(5)
    calls = {}
    for obj, surf in SURFACES:
        calls[surf] = [verifier.hex_torx(_frame(obj, surf, rng)) for _ in range(24)]
    edge = [c for c in calls["long_arm_edge"] if c.applies]
    lobe = [c for c in calls["long_arm_lobe"] if c.applies]
    assert len(edge) >= 20 and len(lobe) >= 20
    assert all(c.log_ratio > 0 for c in edge)
    assert sum(c.log_ratio < 0 for c in lobe) >= 0.9 * len(lobe)
    for surf in ("long_arm_flat", "long_arm_valley"):
        assert sum(not c.applies for c in calls[surf]) >= 22, [c.reason for c in calls[surf]]
        assert all(c.reason in ("flat or valley", "line end") for c in calls[surf] if not c.applies)


def test_noisy_frames_beat_the_network(verifier):
    """At the default sensor faults, on fresh edge/lobe frames the verifier calls the
    key right far more often than chance (recorded: 0.87-0.90 on 211-213 decided test
    frames of 240, seeds 1, 5, 9)."""
    from tactile_grasp.sensor import TactileSensor, get_faults, get_pad

    rng = np.random.default_rng(11)
    pad = get_pad("fingertip_16x16")
    right = n = 0
    for k in range(60):
        obj, surf = SURFACES[k % 2]
        sensor = TactileSensor(pad, get_faults("default"), seed=int(rng.integers(2**31)))
        c = verifier.hex_torx(_frame(obj, surf, rng, sensor))
        if c.applies:
            n += 1
            right += (c.log_ratio > 0) == (obj == "hex_key")
    assert n >= 45
    assert right / n >= 0.75, (right, n)


def test_second_start_never_raises_a_score_and_rescues_side_minima(verifier):
    """The pair's second start (each of hex edge / Torx lobe refitted from the pose the
    other converged to) keeps the lower SSE: no score rises over the single-start fit,
    the gate hypotheses are untouched, and on some noisy frames a side minimum is left
    (a strictly lower SSE)."""
    from tactile_grasp.sensor import TactileSensor, get_faults, get_pad

    one = LineVerifier(cross_start=False)
    rng = np.random.default_rng(21)
    pad = get_pad("fingertip_16x16")
    lower = 0
    for k in range(40):
        obj, surf = SURFACES[k % 2]
        sensor = TactileSensor(pad, get_faults("default"), seed=int(rng.integers(2**31)))
        f = _frame(obj, surf, rng, sensor)
        a, b = verifier.sse(f), one.sse(f)
        if not np.isfinite(b).all():
            continue
        assert (a[:2] <= b[:2] + 1e-9 * np.abs(b[:2])).all(), (a, b)
        np.testing.assert_array_equal(a[2:], b[2:])
        lower += bool((a[:2] < b[:2] - 1e-6 * np.abs(b[:2])).any())
    assert lower >= 1
    with pytest.raises(InputError, match="cross_start"):
        LineVerifier(cross_start="yes")


def test_start_offsets_take_a_valley_fit_out_of_its_side_minima():
    """A Torx valley's two short lines give a moments' angle degrees off, and the
    Gauss-Newton steps from there stop in the side minimum next to it. Trying the lines
    at +-4 deg before the steps (the perception pipeline's ``VALLEY_STARTS``) leaves 1
    of 120 default-fault valley frames (seed 4) more than 1.5 deg off the truth axis,
    against 8 from the moments alone (max 2.0 against 3.4 deg). The start lines are
    fitted with every hypothesis; the best one's steps stand."""
    import math

    from tactile_grasp.perception.evaluate import generate_frames
    from tactile_grasp.perception.pipeline import VALLEY_GN_PASSES, VALLEY_NEAR, VALLEY_STARTS

    cases = (("star_key", "long_arm_valley", True, True),)
    frames = [f for f, *_ in generate_frames(4, 120, 0.02, cases)]
    far = {}
    for starts in (VALLEY_STARTS, ()):
        v = LineVerifier(
            near=VALLEY_NEAR, cross_start=False, valley_passes=VALLEY_GN_PASSES,
            start_offsets=starts,
        )  # fmt: skip
        err = []
        for fr in frames:
            _, pose = v.fit(fr.forces, [3])
            d = math.degrees(pose[3, 0] - fr.truth.axis_angle)
            err.append(abs((d + 90.0) % 180.0 - 90.0))
        far[len(starts)] = sum(e > 1.5 for e in err)
    assert far[2] <= 2 and far[0] >= 5, far
    with pytest.raises(InputError, match="start_offsets"):
        LineVerifier(start_offsets=(0.0, 1.0))  # 57 deg
    with pytest.raises(InputError, match="start_offsets"):
        LineVerifier(start_offsets=((0.1, 0.2),))


def test_ridge_starts_take_the_edge_fit_out_of_its_side_minima():
    """On a hex-key edge the Gauss-Newton steps from the moments' line can stop in a
    side minimum degrees off, and the Torx-lobe hypothesis then fits better. The edge's
    fit again from the lines at ``RIDGE_STARTS`` (+-2 deg), the lower SSE kept, leaves
    none of 400 default-fault hex-key edges (seed 4) more than 1 deg off the truth axis
    and calls 362 of them edges, against 5 (worst 3.8 deg) and 357 from the moments
    alone. The perception pipeline's ridge test refits only where the lobe fits better
    (where a refit can change the call)."""
    import math

    import tactile_grasp.perception.pipeline as P
    from tactile_grasp.perception import perceive
    from tactile_grasp.perception.evaluate import generate_frames
    from tactile_grasp.perception.pipeline import (
        RIDGE_GN_PASSES,
        RIDGE_NEAR,
        RIDGE_STARTS,
        remove_crosstalk,
    )

    cases = (("hex_key", "long_arm_edge", True, True),)
    frames = [f for f, *_ in generate_frames(4, 400, 0.02, cases)]
    kw = dict(gn_passes=RIDGE_GN_PASSES, near=RIDGE_NEAR, cross_start=False)
    plain, starts = LineVerifier(**kw), LineVerifier(start_offsets=RIDGE_STARTS, **kw)
    far, edges = {True: 0, False: 0}, {True: 0, False: 0}
    for fr in frames:
        f = remove_crosstalk(fr.forces, 0.01)
        sse, pose = plain.fit(f, [0, 1])
        s2, p2 = starts.fit(f, [0])
        for refit in (True, False):
            e, th = (s2[0], p2[0, 0]) if refit and s2[0] < sse[0] else (sse[0], pose[0, 0])
            d = math.degrees(th - fr.truth.axis_angle)
            far[refit] += abs((d + 90.0) % 180.0 - 90.0) > 1.0
            edges[refit] += bool(e < sse[1])
    assert far[True] == 0 and far[False] >= 3, far
    assert edges[True] >= edges[False] + 3, edges
    # perceive refits the edge only where the lobe fits better: no frame called two
    # faces loses that call, and 369 of the 400 are called two faces (365 without the
    # starts; its verifiers also put the dead taxels' load back)
    calls = {}
    try:
        for starts in (RIDGE_STARTS, ()):
            P.RIDGE_STARTS = starts
            P._ridge_verifier.cache_clear()
            calls[len(starts)] = [perceive(fr, crosstalk=0.01).ridge for fr in frames]
    finally:
        P.RIDGE_STARTS = RIDGE_STARTS
        P._ridge_verifier.cache_clear()
    pairs = list(zip(calls[0], calls[2], strict=True))
    assert not any(a == "two faces" and b != "two faces" for a, b in pairs)
    gained = sum(a == "one face" and b == "two faces" for a, b in pairs)
    assert gained >= 3 and calls[2].count("two faces") >= 366, (gained, calls[2].count("two faces"))


def test_gates_key_end_and_empty_frame(verifier):
    from tactile_grasp.objects import get_object

    lo = get_object("hex_key").contact_surface("long_arm_edge").sweep_range[0]
    rng = np.random.default_rng(3)
    f = _frame("hex_key", "long_arm_edge", rng, offset=float(lo) + 1e-3)  # end on the pad
    assert verifier.line_end_inside(f)
    assert verifier.hex_torx(f).reason == "line end"
    empty = verifier.hex_torx(np.zeros((16, 16, 3)))
    assert empty.reason == "no line" and math.isnan(empty.log_ratio)
    assert np.isnan(empty.sse).all()


def test_nan_taxels_are_left_out(verifier):
    """Dead (NaN) taxels never enter the fit: a frame with a dead row still gives
    finite scores and the same call, for each key."""
    rng = np.random.default_rng(8)
    for obj, surf in SURFACES[:2]:
        for _ in range(4):
            f = _frame(obj, surf, rng).copy()
            ref = verifier.hex_torx(f)
            f[int(rng.integers(4, 12)), :, :] = np.nan  # a dead row across the line
            got = verifier.hex_torx(f)
            assert np.isfinite(got.sse).all()
            if ref.applies and got.applies:
                assert (got.log_ratio > 0) == (ref.log_ratio > 0) == (obj == "hex_key")


def test_bad_input(verifier, tmp_path):
    with pytest.raises(ShapeError, match="frame"):
        verifier.sse(np.zeros((4, 4, 3)))
    with pytest.raises(CheckpointError, match="uskin_4x4"):
        LineVerifier(pad="uskin_4x4")
    with pytest.raises(CheckpointError, match="does not exist"):
        LineTable.load(tmp_path / "none.npz")
    bad = tmp_path / "bad.npz"
    np.savez(
        bad, head=np.array('{"format": "other"}'), g=np.zeros(1), border=np.zeros(1), g2=np.zeros(1)
    )
    with pytest.raises(CheckpointError, match="not a line table"):
        LineTable.load(bad)
    from tactile_grasp.perception.detector import Detector

    det = Detector.pretrained()
    with pytest.raises(InputError, match="verify_weight"):
        Detector(det.model, det.class_names, det.pad, verify_weight=-1.0)
    with pytest.raises(InputError, match="verifier"):
        Detector(det.model, det.class_names, det.pad, verifier="yes")


def test_save_load_round_trip(tmp_path):
    t = LineTable.load(DEFAULT_TABLE)
    path = t.save(tmp_path / "t.npz")
    u = LineTable.load(path)
    np.testing.assert_array_equal(u.g, t.g)
    np.testing.assert_array_equal(u.border, t.border)
    np.testing.assert_array_equal(u.g2, t.g2)  # NaN in the same places (equal_nan)
    assert (u.theta_step, u.s0, u.ds, u.dd, u.s2_0, u.ds2, u.dd2) == (
        t.theta_step, t.s0, t.ds, t.dd, t.s2_0, t.ds2, t.dd2,
    )  # fmt: skip
    assert u.pad == t.pad and u.surfaces == t.surfaces and np.allclose(u.loads, t.loads)


def test_unusable_tables_are_refused(tmp_path):
    """The compiled fit checks no bounds: a table with one angle or load bin, shapes
    that disagree, or angle bins not from 0 is refused before it reaches it."""
    from dataclasses import replace

    t = LineTable.load(DEFAULT_TABLE)
    assert t.problem() == ""
    bad = {
        "one angle bin": replace(t, g=t.g[:, :1], border=t.border[:, :1], g2=t.g2[:, :1]),
        "one load bin": replace(
            t, g=t.g[:, :, :1], border=t.border[:, :, :1], g2=t.g2[:, :, :1], loads=t.loads[:1]
        ),
        "border shape": replace(t, border=t.border[:, :, :-1]),
        "loads": replace(t, loads=t.loads[::-1].copy()),
        "angles from 6 deg": replace(
            t, meta={**t.meta, "thetas_deg": [d + 6.0 for d in t.meta["thetas_deg"]]}
        ),
    }
    for name, table in bad.items():
        assert table.problem(), name
        with pytest.raises(CheckpointError, match="line table"):
            LineVerifier(table)
    # a file with the format tag but a field missing
    head = '{"format": "tactile_grasp.line_table/1"}'
    np.savez(tmp_path / "half.npz", head=np.array(head), g=t.g, border=t.border, g2=t.g2)
    with pytest.raises(CheckpointError, match="field"):
        LineTable.load(tmp_path / "half.npz")


def test_one_verifier_serves_several_threads():
    """The fit's outputs are per call: two threads fitting different frames get the
    results each frame gives alone."""
    import sys
    import threading

    rng = np.random.default_rng(21)
    frames = [_frame(*SURFACES[k % 2], rng) for k in range(6)]
    v = LineVerifier()
    alone = [v.fit(f) for f in frames]
    errors = []

    def work(k):
        for _ in range(300):
            sse, pose = v.fit(frames[k])
            if not (np.array_equal(sse, alone[k][0]) and np.array_equal(pose, alone[k][1])):
                errors.append(k)
                return

    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        threads = [threading.Thread(target=work, args=(k,)) for k in range(len(frames))]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
    finally:
        sys.setswitchinterval(old)
    assert not errors


def test_noise_free_fault_model_and_point_contacts(verifier):
    """A noise-free fault model ("none") gets a variance floor instead of infinite
    weights; a point contact is no line for the elongation gate."""
    rng = np.random.default_rng(6)
    quiet = LineVerifier(faults="none")
    for obj, surf in SURFACES[:2]:
        c = quiet.hex_torx(_frame(obj, surf, rng))
        assert np.isfinite(c.sse[:2]).all()
        if c.applies:
            assert (c.log_ratio > 0) == (obj == "hex_key")
    point = np.zeros((16, 16, 3))
    point[7, 8, 2] = 1.0
    assert verifier.elongation(point) == 0.0
    point[7, 9, 2] = 0.8  # two taxels: still a point
    assert verifier.elongation(point, 0.3) == 0.0
    blob = np.zeros((16, 16, 3))
    blob[6:9, 6:9, 2] = 0.5  # a 3 x 3 patch: round
    assert verifier.elongation(blob) < 1.5
    # the hypotheses argument
    f = _frame("hex_key", "long_arm_edge", rng)
    sse0, _ = verifier.fit(f, 0)
    assert np.isfinite(sse0[0]) and np.isnan(sse0[1:]).all()
    with pytest.raises(InputError, match="hypotheses"):
        verifier.fit(f, [0.7])
    with pytest.raises(InputError, match="hypotheses"):
        verifier.fit(f, [4])


def test_a_saved_detector_keeps_its_verifier_setting(tmp_path):
    from tactile_grasp.perception.detector import Detector

    det = Detector.pretrained()
    off = det.with_nms(det.nms_method, verify=False)
    assert Detector.load(off.save(tmp_path / "off.pt")).verifier is None
    assert Detector.load(det.save(tmp_path / "on.pt")).verifier is not None


def test_detector_uses_the_verifier_only_on_key_frames():
    """The verifier moves probability between the two keys only: frames of other
    objects give identical detections with and without it, and on key frames the
    sum of the two keys' frame-class probabilities is unchanged."""
    from tactile_grasp.perception.detector import Detector
    from tactile_grasp.perception.detector.data import simulate_frames

    det = Detector.pretrained()
    assert det.verifier is not None and det.verify_weight == 1.0
    plain = det.with_nms(det.nms_method, verify=False)
    assert plain.verifier is None
    fs = simulate_frames("test", seed=4343, n_frames=60)
    h, s = det.class_names.index("hex_key"), det.class_names.index("star_key")
    changed = 0
    for f in fs.forces:
        a, b = det.detect(f), plain.detect(f)
        if len(b) == 0 or b.labels[0] not in (h, s):  # the network names no key
            np.testing.assert_array_equal(a.labels, b.labels)
            np.testing.assert_allclose(a.scores, b.scores)
            np.testing.assert_allclose(a.boxes, b.boxes)
        elif len(a) and len(b):
            # a frame's scores are conf * p_k: the verifier rescales them all alike, so
            # the best box stays the same (fewer or more may pass min_score)
            np.testing.assert_allclose(a.boxes[0], b.boxes[0])
            changed += int(a.labels[0] != b.labels[0])
    # on the frame class: the two keys' shares move, their sum and the rest do not
    p = np.full(len(det.class_names), 0.02)
    p[h], p[s] = 0.5, 0.5 - 0.02 * (len(p) - 2)
    for f, obj in zip(fs.forces, fs.objects):
        if obj in ("hex_key", "star_key") and det.verifier.hex_torx(f).applies:
            q = det._verified(p, f)
            assert abs(q.sum() - 1.0) < 1e-12 and q[h] + q[s] == pytest.approx(p[h] + p[s])
            others = [i for i in range(len(p)) if i not in (h, s)]
            np.testing.assert_array_equal(q[others], p[others])
            assert q[h] != p[h]
            # a network already sure of one key is left alone (VERIFY_SKIP)
            sure = p.copy()
            m = p[h] + p[s]
            sure[h], sure[s] = 0.9995 * m, 0.0005 * m
            np.testing.assert_array_equal(det._verified(sure, f), sure)
    # batch and one-frame paths agree with the verifier on
    for one, many in zip([det.detect(f) for f in fs.forces[:20]], det.detect_batch(fs.forces[:20])):
        np.testing.assert_array_equal(one.labels, many.labels)
        np.testing.assert_allclose(one.scores, many.scores, rtol=1e-4, atol=1e-6)
    assert changed >= 1  # some key frame changes its call (else the test is vacuous)


def test_dead_share_puts_the_dead_taxels_load_back():
    """Two dead taxels on an ideal hex-key edge (3 N, the line at 0.3 rad through the pad
    centre) take 12 % of the band's normal force with them; the profile's share of their
    places puts it back to within 1.5 % of the whole band's sum (0.5 % measured), the
    load that picks the table's bins. No dead taxel: the sum as it is.
    ``LineVerifier(dead_share=)`` takes it for every hypothesis's fit."""
    import math

    from tactile_grasp.perception.detector import _verify_kernels as K
    from tactile_grasp.sensor import simulate

    frame = simulate("fingertip_16x16", "hex_key", surface="long_arm_edge", angle=0.3,
                     normal_force=3.0)  # fmt: skip
    v = LineVerifier(dead_share=True)
    t = v.table
    _, pose = v.fit(frame.forces, [0])
    th, lat = float(pose[0, 0]), float(pose[0, 1])
    f = frame.forces.reshape(-1, 3)
    s = -math.sin(th) * v._x + math.cos(th) * v._y - lat
    band = np.abs(s) < 3.5e-3
    whole = f[band, 2].sum()
    on_line = np.argsort(np.where(band, -f[:, 2], 0.0))[[0, 5]]  # two of the most loaded
    valid = band.copy()
    valid[on_line] = False
    load = f[valid, 2].sum()
    assert load < 0.9 * whole
    got = K._dead_corrected(
        t.g, v._geo, t.loads, 0, th, lat, load, v._x[valid].copy(), v._y[valid].copy(),
        s[on_line].copy(),
    )  # fmt: skip
    assert got == pytest.approx(whole, rel=0.015)
    # dead taxels beyond the profile's reach (3 mm off the line) take no load away
    same = K._dead_corrected(
        t.g, v._geo, t.loads, 0, th, lat, load, v._x[valid].copy(), v._y[valid].copy(),
        np.array([3.0e-3, -3.2e-3]),
    )  # fmt: skip
    assert same == pytest.approx(load, rel=1e-9)
    bad = frame.forces.copy()
    bad.reshape(-1, 3)[on_line] = np.nan
    a, _ = v.fit(bad, [0, 1])
    b, _ = LineVerifier().fit(bad, [0, 1])
    assert a[0] != b[0] and a[1] != b[1], (a, b)  # each hypothesis fitted at its load
    with pytest.raises(InputError, match="dead_share"):
        LineVerifier(dead_share=1)


def test_the_sensors_crosstalk_is_taken_out_before_the_fit(verifier):
    """The detector's verifier takes the fault preset's 1 % crosstalk out of a frame
    before it fits it, and models what is left (none): so it scores a crosstalk-mixed
    frame exactly as a crosstalk-free model scores the unmixed frame, and the mix of
    ``(I + c·N)`` then inverted gives back the ideal frame's fit."""
    from dataclasses import replace

    from tactile_grasp.perception import remove_crosstalk
    from tactile_grasp.sensor import get_faults

    assert verifier.crosstalk == pytest.approx(get_faults("default").crosstalk)
    rng = np.random.default_rng(3)
    ideal = _frame("hex_key", "long_arm_edge", rng)
    c = 0.05
    mixed = ideal.copy()
    pad = np.pad(ideal, ((1, 1), (1, 1), (0, 0)))
    mixed += c * (pad[:-2, 1:-1] + pad[2:, 1:-1] + pad[1:-1, :-2] + pad[1:-1, 2:])
    faults = replace(get_faults("default"), crosstalk=c)
    takes_out = LineVerifier(faults=faults)  # crosstalk: the preset's c
    assert takes_out.crosstalk == c
    clean_model = LineVerifier(faults=replace(faults, crosstalk=0.0), crosstalk=0.0)
    np.testing.assert_allclose(
        takes_out.sse(mixed), clean_model.sse(remove_crosstalk(mixed, c)), rtol=1e-12
    )
    np.testing.assert_allclose(takes_out.sse(mixed), clean_model.sse(ideal), rtol=1e-3)
    # fitted as given (crosstalk=0, the perception pipeline's setting), the same frame
    # is another fit: the spill widens the line
    as_given = LineVerifier(faults=faults, crosstalk=0.0)
    spill = as_given.sse(mixed)[:2] / takes_out.sse(mixed)[:2]
    assert np.all(spill > 1.05), spill
    for bad in (-0.01, 0.3, float("nan"), True, "0.01"):
        with pytest.raises(InputError, match="crosstalk"):
            LineVerifier(crosstalk=bad)


def _fit_reference(v, h, th, lat, load, xs, ys, fo, cx, cy, passes):
    """The Gauss-Newton fit of ``_verify_kernels._fit`` written densely in Python: each
    taxel's profile from the kernels' interpolation helpers, its three design rows in
    full, the normal equations by ``numpy.linalg.solve``."""
    from tactile_grasp.perception.detector import _verify_kernels as k

    t = v.table
    g, cb, g2, geo = t.g, t.border, v._g2, v._geo
    s0, ds, dd, s20, ds2, dd2, dth, half_x, half_y, near_gn = geo
    for ig in range(passes + 1):
        final = ig == passes
        sn, cs = math.sin(th), math.cos(th)
        lo, hi = k._chord(th, lat, half_x, half_y)
        it, ft, il, fl = k._bins(k._fold(th), dth, g.shape[1], load, t.loads)
        rows, obs, use = [], [], []
        for i in range(xs.size):
            s = -sn * xs[i] + cs * ys[i] - lat
            if not (final or abs(s) < near_gn):
                continue
            kk, fk = k._cell((s - s0) / ds, g.shape[3])
            a0 = np.array([k._profile_at(g, h, it, ft, il, fl, kk, c) for c in range(3)])
            a1 = np.array([k._profile_at(g, h, it, ft, il, fl, kk + 1, c) for c in range(3)])
            val, dv = a0 * (1 - fk) + a1 * fk, (a1 - a0) / ds
            tt = cs * xs[i] + sn * ys[i]
            d = min(tt - lo, hi - tt)
            rim = k._rim_factor(cb, h, it, ft, il, fl, d, dd)
            val, dv = val * rim, dv * rim
            if k._in_rim_table(v._has2, h, g2, d, s, geo):
                w = np.array(
                    [
                        k._rim_profile(g2, h, it, ft, il, fl, s, d, s20, ds2, dd2, c)
                        for c in range(3)
                    ]
                )
                if not np.isnan(w).any():
                    val = w
            use.append((i, tt, val, dv))
        sgz = max(sum(u[2][0] for u in use), 1e-9)
        m = 4 if final else 6
        for i, tt, val, dv in use:
            q = val[0] / sgz
            pred = (val[0], -sn * val[1] + cs * val[2], cs * val[1] + sn * val[2])
            slope = (dv[0], -sn * dv[1] + cs * dv[2], cs * dv[1] + sn * dv[2])
            for ch, o in ((0, fo[i, 2]), (1, fo[i, 0]), (2, fo[i, 1])):
                row = np.zeros(6)
                row[0] = pred[ch]
                if ch == 1:
                    row[1], row[3] = q, -q * (ys[i] - cy)
                elif ch == 2:
                    row[2], row[3] = q, q * (xs[i] - cx)
                row[4], row[5] = -tt * slope[ch], -slope[ch]
                var = v._av[(2, 0, 1)[ch]] + v._bv * pred[ch] ** 2
                rows.append(row[:m] / math.sqrt(var))
                obs.append(o / math.sqrt(var))
        a, b = np.array(rows), np.array(obs)
        ata = a.T @ a + 1e-9 * np.eye(m)
        beta = np.linalg.solve(ata, a.T @ b)
        if final:
            return b @ b - beta @ (a.T @ b), th, lat
        scale = max(beta[0], 0.3)
        th += min(max(beta[4] / scale, -0.05), 0.05)
        lat += min(max(beta[5] / scale, -0.2e-3), 0.2e-3)


def test_the_compiled_fit_matches_a_dense_reference(verifier):
    """The compiled fit (views of the table cells, normal equations accumulated over the
    design rows' nonzero entries, a Cholesky solve) gives the SSE and the line pose of
    the dense formulation, for every hypothesis, on noisy edge, lobe, flat and valley
    frames, at the rim and inside."""
    from tactile_grasp.perception.detector import _verify_kernels as k
    from tactile_grasp.sensor import TactileSensor, get_faults, get_pad

    rng = np.random.default_rng(5)
    pad = get_pad("fingertip_16x16")
    v = verifier
    checked = 0
    for j in range(8):
        obj, surf = SURFACES[j % 4]
        sensor = TactileSensor(pad, get_faults("default"), seed=int(rng.integers(2**31)))
        f = v._rows(_frame(obj, surf, rng, sensor))
        ok, _, cx, cy, th, *_ = k._line_moments(f, v._x, v._y, v._moment_thr)
        lat = -math.sin(th) * cx + math.cos(th) * cy
        s = -math.sin(th) * v._x + math.cos(th) * v._y - lat
        sel = ok & (np.abs(s) < v._near)
        xs, ys, fo = v._x[sel].copy(), v._y[sel].copy(), np.ascontiguousarray(f[sel])
        load = float(fo[:, 2].sum())
        for h in range(4):
            t = v.table
            got = k._fit(
                h, th, lat, load, xs, ys, fo, cx, cy, t.g, t.border, v._g2, v._has2, v._geo,
                t.loads, v._av, v._bv, 3,
            )  # fmt: skip
            want = _fit_reference(v, h, th, lat, load, xs, ys, fo, cx, cy, 3)
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)
            checked += 1
        # one scratch space through all four hypotheses, in both orders (verify_pass
        # shares one between its fits): the results of fresh scratch every time
        ws, use = np.full((7, xs.size), np.nan), np.zeros(xs.size, bool)
        fresh = [k._fit(h, th, lat, load, xs, ys, fo, cx, cy, t.g, t.border, v._g2, v._has2,
                        v._geo, t.loads, v._av, v._bv, 3) for h in range(4)]  # fmt: skip
        for order in ((0, 1, 2, 3), (3, 2, 1, 0)):
            for h in order:
                again = k._fit(h, th, lat, load, xs, ys, fo, cx, cy, t.g, t.border, v._g2,
                               v._has2, v._geo, t.loads, v._av, v._bv, 3, ws, use)  # fmt: skip
                assert again == fresh[h] or np.isnan(again[0]) and np.isnan(fresh[h][0])
    assert checked == 32


def test_spd_solve_matches_numpy_and_refuses_indefinite_systems():
    from tactile_grasp.perception.detector._verify_kernels import _spd_solve

    rng = np.random.default_rng(3)
    for m in (4, 6):
        a = rng.normal(size=(9, m))
        a[:, -1] *= 1e3  # badly scaled columns, as the pose derivatives are
        ata, b = a.T @ a, rng.normal(size=m)
        up = np.zeros((6, 6))
        up[:m, :m] = np.triu(ata)  # the solver reads the upper triangle only
        x = _spd_solve(up, b, m, np.zeros((6, 6)), np.zeros(6))
        np.testing.assert_allclose(x, np.linalg.solve(ata + 1e-9 * np.eye(m), b), rtol=1e-8)
    bad = np.zeros((6, 6))
    bad[0, 0] = -1.0
    assert np.isnan(_spd_solve(bad, np.ones(4), 4, np.zeros((6, 6)), np.zeros(6))).all()
    late = np.diag([2.0, 1.0, 3.0, 1.0, 1.0, 1.0])
    late[2, 3] = 2.0  # pivot 4 is 1 - 4/3 < 0: indefinite at the fourth column
    assert np.isnan(_spd_solve(late, np.ones(6), 6, np.zeros((6, 6)), np.zeros(6))).all()
