"""Ground truth of the perception evaluation: box-consistent and resolved surface labels,
and the narrow hex-key edge (roll 30 deg) that the direction clusters recover."""

import math

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError, ShapeError
from tactile_grasp.perception import perceive
from tactile_grasp.perception.evaluate import frame_truth_surfaces, score_frame
from tactile_grasp.sensor import FrameTruth, get_pad, simulate

PAD = "fingertip_16x16"


def _tight_box(mask):
    r, c = np.nonzero(mask)
    return (c.min(), r.min(), c.max() + 1, r.max() + 1)


@pytest.mark.parametrize(
    "obj, pose",
    [
        ("hex_key", {"surface": "long_arm_edge", "angle": 0.3}),
        ("hex_key", {"surface": "long_arm_flat", "angle": 0.7}),
        ("button_round", {"surface": "top"}),
        ("star_key", {"surface": "long_arm_valley", "angle": 0.2}),
    ],
)
def test_surface_label_is_the_boxes_label_map(obj, pose):
    frame = simulate(PAD, obj, normal_force=3.0, **pose)
    t = frame.truth
    assert t.surface_label.shape == (16, 16)
    assert t.surface_label.max() == len(t.boxes) - 1
    for k, box in enumerate(t.boxes):
        assert _tight_box(t.surface_label == k) == tuple(int(v) for v in box)
    # Every labelled taxel is in contact; the boxes' faces are the dominant faces.
    assert not (t.surface_label >= 0)[~t.contact_mask].any()
    fn = frame.forces[..., 2]
    for k, f in enumerate(t.box_face_ids):
        m = t.surface_label == k
        shares = {g: fn[m & (t.face_id == g)].sum() for g in np.unique(t.face_id[m])}
        assert max(shares, key=shares.get) == f


def test_resolved_surfaces_split_the_rounded_edge_between_the_flats():
    # The 0.3 mm rounded edge carries most of the load: the boxes' taxel rule chains
    # both flats through it into one surface; the resolved truth splits it between
    # them (two surfaces, the flats' normals 60 deg apart, each flat dominant).
    frame = simulate(PAD, "hex_key", surface="long_arm_edge", angle=0.3, normal_force=3.0)
    t = frame.truth
    assert len(t.boxes) == 1
    assert sorted(t.resolved_face_ids.tolist()) == [0, 5]
    n0, n5 = t.face_normals[0], t.face_normals[5]
    assert math.degrees(math.acos(n0 @ n5)) == pytest.approx(60.0, abs=0.5)
    lab = t.resolved_label
    assert set(np.unique(lab).tolist()) == {-1, 0, 1}
    # Both together cover exactly the contact taxels of the box surface.
    np.testing.assert_array_equal(lab >= 0, t.surface_label >= 0)
    # The split runs along the key (the axis), not across it: each surface's taxels
    # lie on one side of the ridge line through the contact's centre.
    rr, cc = np.nonzero(lab >= 0)
    x, y = cc - cc.mean(), rr - rr.mean()
    across = -x * math.sin(t.axis_angle) + y * math.cos(t.axis_angle)
    side = lab[rr, cc]
    assert abs(np.mean(np.sign(across[side == 0]))) > 0.6
    assert np.sign(across[side == 0].mean()) != np.sign(across[side == 1].mean())


def test_resolved_equals_boxes_without_blends():
    frame = simulate(PAD, "button_round", surface="top", normal_force=3.0)
    t = frame.truth
    np.testing.assert_array_equal(t.resolved_label, t.surface_label)
    np.testing.assert_array_equal(t.resolved_face_ids, t.box_face_ids)
    assert [f for _, f in frame_truth_surfaces(frame)] == t.box_face_ids.tolist()


def test_frame_truth_fields_are_checked_and_optional():
    frame = simulate(PAD, "button_round", surface="top", normal_force=2.0)
    t = frame.truth
    kw = {f: getattr(t, f) for f in t.__dataclass_fields__}
    kw.update(surface_label=None, resolved_label=None, resolved_face_ids=())
    old = FrameTruth(**kw)  # an older truth without labels
    assert old.surface_label is None and old.resolved_label is None
    assert len(frame_truth_surfaces(frame.with_forces(frame.forces, truth=old))) >= 1
    with pytest.raises(ShapeError, match="surface_label"):
        FrameTruth(**{**kw, "surface_label": np.zeros((3, 3), int)})
    with pytest.raises(InputError, match="surface_label"):
        FrameTruth(**{**kw, "surface_label": np.full((16, 16), len(t.boxes))})
    with pytest.raises(InputError, match="kind"):
        frame_truth_surfaces(frame, "faces")


def test_hex_key_rolled_onto_its_edge_gives_the_flats_and_the_ridge():
    # A hex key on its edge at 15 deg: the contact is a strip two to three taxels wide
    # running diagonally; each flat shows as isolated taxels along a staircase (no
    # 4-connected core), the rounded edge as vertical taxels. The flats' direction
    # clusters are cores, the rounded edge dissolves between them (its bisector).
    frame = simulate(get_pad(), "hex_key", normal_force=3.0, roll=np.deg2rad(30),
                     angle=np.deg2rad(15), seed=0)  # fmt: skip
    p = perceive(frame)
    seg = p.segmentation
    assert seg.n_surfaces == 2
    t = frame.truth
    for n in seg.normals:
        tilt = math.degrees(math.acos(n[2]))
        assert tilt == pytest.approx(30.0, abs=2.5)
        err = min(math.degrees(math.acos(-t.face_normals[f] @ n)) for f in (0, 5))
        assert err < 2.5
    assert len(p.edges.lines) == 1
    e = p.edges.lines[0]
    assert math.degrees(e.ridge_angle) == pytest.approx(120.0, abs=5.0)
    d = (e.angle - t.axis_angle) % math.pi
    assert math.degrees(min(d, math.pi - d)) < 1.0
    # Every taxel of a strip this narrow is mixed (part flat, part rounded edge): the
    # truth takes the side with more pressure, the force direction leans to the side
    # with the larger tilt, so a third of the taxels differ (about 0.56 here).
    score = score_frame(p, frame, "hex_key/roll30", True, True)
    assert score.n_truth == 2 and score.iou > 0.5


def test_noisy_edge_strips_keep_the_flat_normals():
    # A hex-key edge along a taxel row: each flat is a strip one row wide, every taxel
    # touching the other face, with a torsion shearing it along the edge. Its normal is
    # the mean over the whole strip (not a small noisy core), within a few degrees.
    # The direction rules (ridge=False): the ridge test's faces take their normals from
    # the taxels wholly on one side instead (4.1 deg at worst on these frames).
    for seed in range(6):
        frame = simulate(PAD, "hex_key", surface="long_arm_edge", angle=0.0, normal_force=4.0,
                         tangential_force=(0.05, 0.03), torsion=4e-4, sensor="default",
                         seed=seed)  # fmt: skip
        seg = perceive(frame, ridge=False).segmentation
        t = frame.truth
        assert seg.n_surfaces >= 2
        for n in seg.normals[:2]:
            err = min(math.degrees(math.acos(min(1.0, -t.face_normals[f] @ n))) for f in (0, 5))
            assert err < 4.0


def test_resolved_share_and_taxel_forces():
    # The share is 1 inside a face and falls towards 0.5 on taxels straddling the hex
    # key's edge; the shares of the two surfaces on a taxel, recomputed here from the
    # per-face forces of the flats, agree where the taxel holds only the two flats.
    frame = simulate(PAD, "hex_key", surface="long_arm_edge", angle=0.3, normal_force=3.0,
                     sensor="default", seed=3)  # fmt: skip
    t = frame.truth
    lab, share = t.resolved_label, t.resolved_share
    assert share.shape == (16, 16)
    np.testing.assert_array_equal(share[lab < 0], 0.0)
    inside = share[lab >= 0]
    assert inside.min() >= 0.5 - 1e-12 and inside.max() <= 1.0 + 1e-12
    assert np.any(inside < 2.0 / 3.0) and np.any(inside > 0.99)
    # The noise-free forces are those of the ideal frame of the same pose.
    ideal = simulate(PAD, "hex_key", surface="long_arm_edge", angle=0.3, normal_force=3.0)
    np.testing.assert_allclose(t.taxel_forces, ideal.forces, atol=1e-12)
    assert not np.allclose(frame.forces[np.isfinite(frame.forces)],
                           ideal.forces[np.isfinite(frame.forces)])  # fmt: skip
    # A button's top: no straddling taxel.
    b = simulate(PAD, "button_round", surface="top", normal_force=3.0).truth
    assert np.all(b.resolved_share[b.resolved_label >= 0] > 0.99)
    kw = {f: getattr(t, f) for f in t.__dataclass_fields__}
    with pytest.raises(InputError, match="resolved_share"):
        FrameTruth(**{**kw, "resolved_share": np.full((16, 16), 1.5)})
    with pytest.raises(ShapeError, match="taxel_forces"):
        FrameTruth(**{**kw, "taxel_forces": np.zeros((16, 16))})


def test_resolvable_iou_leaves_out_weak_and_straddling_taxels():
    from tactile_grasp.perception.evaluate import resolvable_void

    frame = simulate(PAD, "hex_key", surface="long_arm_edge", angle=0.3, normal_force=3.0,
                     sensor="default", seed=3)  # fmt: skip
    t = frame.truth
    void = resolvable_void(frame, 0.01)
    lab = t.resolved_label
    weak = t.taxel_forces[..., 2] < 0.02
    np.testing.assert_array_equal(void, (lab >= 0) & (weak | (t.resolved_share < 2.0 / 3.0)))
    # A perfect prediction of the resolvable taxels only scores 1 there and less on
    # the strict IoU (the void taxels count as missed).
    pred = np.where(void, -1, lab)

    class P:
        pass

    p = perceive(frame)
    seg = P()
    seg.labels, seg.n_surfaces = pred, int(pred.max()) + 1
    seg.normals = np.tile([0.0, 0.0, 1.0], (seg.n_surfaces, 1))
    perception = P()
    perception.segmentation, perception.contact = seg, None
    perception.edges = type("E", (), {"lines": ()})()
    s = score_frame(perception, frame, "hex_key/long_arm_edge", False, True, 0.01)
    assert s.iou_resolvable == pytest.approx(1.0)
    assert s.iou < 0.95
    n_truth = np.count_nonzero(lab >= 0)
    assert s.resolvable_fraction == pytest.approx(1.0 - np.count_nonzero(void) / n_truth)
    # Without the noise level there is no resolvable figure.
    assert math.isnan(score_frame(p, frame, "x", False, True).iou_resolvable)


def _two_faces_on_a_line(sampler_on: bool):
    """The resolved truth of two faces 60 deg apart meeting on the line
    ``y = y0 + x tan(10 deg)``, uniform pressure on a 3 mm band about it (fine-cell
    face ids from the cell centres, the sub-points from the same exact geometry), and
    the exact share of the upper face on every labelled taxel (an area fraction:
    400 x 400 points per taxel)."""
    from tactile_grasp.sensor.simulator import _resolved_surfaces

    pad = get_pad(PAD)
    X, Y = pad.fine_centers()
    t, y0 = math.tan(math.radians(10.0)), 0.123e-3
    band = 1.5e-3

    def face_at(x, y):
        return np.where(y > y0 + x * t, 1, 2)

    n1 = np.array([0.0, math.sin(math.radians(30)), -math.cos(math.radians(30))])
    n2 = np.array([0.0, -n1[1], n1[2]])

    def sampler(x, y):
        f = face_at(x, y)
        return f, np.where((f == 1)[..., None], n1, n2)

    d = (Y - y0 - X * t) * math.cos(math.radians(10.0))
    contact = np.abs(d) < band
    p = np.where(contact, 1.0, 0.0)
    fid = np.where(contact, face_at(X, Y), -1)
    normals = np.where((fid == 1)[..., None], n1, n2)
    taxel_contact = pad.bin_to_taxels(contact.astype(float)) > 0
    lab, faces, share = _resolved_surfaces(
        pad, fid, normals, p, contact, np.array([1, 2]), {1: n1, 2: n2}, taxel_contact,
        sampler if sampler_on else None,
    )  # fmt: skip
    up = faces.index(1)
    got = np.where(lab == up, share, 1.0 - share)
    k = 400
    u = (np.arange(k) + 0.5) / k
    exact = np.full(lab.shape, np.nan)
    for r, c in zip(*np.nonzero(lab >= 0), strict=True):
        x = (c + u[None, :]) * pad.pitch - pad.size[0] / 2
        y = (r + u[:, None]) * pad.pitch - pad.size[1] / 2
        inb = np.abs((y - y0 - x * t) * math.cos(math.radians(10.0))) < band
        exact[r, c] = np.sum(inb & (face_at(x, y) == 1)) / np.sum(inb)
    m = lab >= 0
    return got[m], exact[m]


def test_resolved_share_splits_boundary_cells_by_their_area():
    """A fine cell straddling the line between two faces is shared out by sub-points:
    every taxel's share of the upper face comes within 0.01 of the exact area fraction
    (uniform pressure; 0.002 measured), and each taxel goes to the face with the larger
    exact share. Given whole to the face at its centre, the cells put the shares up to
    0.10 off."""
    got, exact = _two_faces_on_a_line(True)
    assert np.max(np.abs(got - exact)) <= 0.01
    clear = np.abs(exact - 0.5) > 0.01
    assert np.all((got[clear] > 0.5) == (exact[clear] > 0.5))
    old, exact = _two_faces_on_a_line(False)
    assert np.max(np.abs(old - exact)) >= 0.08


def test_a_face_cut_along_a_thin_contact_stays_one_surface():
    """A contact strip four fine cells wide between two faces 60 deg apart, where for a
    stretch of 8 cells along it one face has no cell (a light hex-key edge, thinner
    than a cell, whose line wanders across the cell grid): that face's cells form two
    8-connected pieces, each over 10 % of the load, in one connected contact. They are
    one plane's, so the resolved truth has two surfaces, not three, and its labels are
    each taxel's face. (From the 8-connected pieces of each face's cells, the rule
    before, the face's two pieces stayed apart: 6 of 288 hex-key edges of ``eval
    perception``'s generator, seeds 7 / 11 / 13, had four truth surfaces.)"""
    from tactile_grasp.sensor.simulator import _resolved_surfaces

    pad = get_pad(PAD)
    ny, nx = pad.fine_shape
    n1 = np.array([-math.sin(math.radians(30)), 0.0, -math.cos(math.radians(30))])
    n2 = np.array([-n1[0], 0.0, n1[2]])
    cols = np.arange(nx)[None, :].repeat(ny, 0)
    rows = np.arange(ny)[:, None].repeat(nx, 1)
    contact = (cols >= 22) & (cols <= 25)
    fid = np.where(contact, np.where(cols <= 23, 1, 2), -1)
    fid[contact & (rows >= 20) & (rows < 28)] = 2  # face 1 has no cell here
    normals = np.where((fid == 1)[..., None], n1, n2)
    p = np.where(contact, 1.0, 0.0)
    taxel_contact = pad.bin_to_taxels(contact.astype(float)) > 0
    lab, faces, share = _resolved_surfaces(
        pad, fid, normals, p, contact, np.array([1, 2]), {1: n1, 2: n2}, taxel_contact
    )
    assert sorted(faces) == [1, 2], faces
    assert set(np.unique(lab).tolist()) == {-1, 0, 1}
    # each labelled taxel carries its dominant face's label
    per_face = {f: pad.bin_to_taxels(np.where(fid == f, p, 0.0)) for f in (1, 2)}
    dominant = np.where(per_face[1] > per_face[2], 1, 2)
    m = lab >= 0
    np.testing.assert_array_equal(np.asarray(faces)[lab[m]], dominant[m])
    # a taxel's share is its own face's part of its load (1 inside a face, below 1 on
    # the taxels the two faces share)
    both = per_face[1] + per_face[2]
    np.testing.assert_allclose(share[m], np.maximum(per_face[1], per_face[2])[m] / both[m])
    assert (share[m] < 1.0).any() and (share[m] == 1.0).any()
