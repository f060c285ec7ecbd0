"""Contact summaries (area, centroid, axes, normal, force, torsion) and the pipeline."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError
from tactile_grasp.perception import perceive, segment_surfaces, summarize_all
from tactile_grasp.perception.synthetic import ridge_planes, synthetic_frame

PITCH = 1.25e-3


def _xy(rows=16, cols=16, pitch=PITCH):
    x = (np.arange(cols) - (cols - 1) / 2) * pitch
    y = (np.arange(rows) - (rows - 1) / 2) * pitch
    return np.meshgrid(x, y)


@pytest.mark.parametrize("angle_deg", [0.0, 17.0, 38.0, 90.0, 123.0])
def test_elongated_patch_orientation_centroid_area(angle_deg):
    sf = synthetic_frame(
        [[0.0, 0.0, 0.0]],
        pitch=PITCH,
        depth=0.2e-3,
        stiffness=2e8,
        footprint_axes=(6.5e-3, 2.0e-3),
        footprint_angle=math.radians(angle_deg),
        footprint_centre=(0.7e-3, -0.4e-3),
        supersample=12,
    )
    seg = segment_surfaces(sf.forces, PITCH, contact_threshold=1e-6)
    surfaces, contact = summarize_all(seg)
    s = surfaces[0]
    err = (s.orientation - math.radians(angle_deg)) % math.pi
    assert math.degrees(min(err, math.pi - err)) < 0.5
    # Uniform pressure: the centre of pressure is the ellipse centre (sub-taxel).
    np.testing.assert_allclose(s.centroid, [0.7e-3, -0.4e-3], atol=0.03 * PITCH)
    # Second moments of a uniform ellipse: a^2/4 and b^2/4 (taxel-centre sampling adds
    # up to ~ pitch^2/12 per axis: Sheppard's correction).
    np.testing.assert_allclose(
        s.principal_moments, [6.5e-3**2 / 4, 2.0e-3**2 / 4], atol=PITCH**2 / 8
    )
    assert s.elongation == pytest.approx(6.5 / 2.0, rel=0.08)
    # Area: taxels touched (at most one taxel ring more than the ellipse's area).
    ellipse = math.pi * 6.5e-3 * 2.0e-3
    assert ellipse < s.area < ellipse + 2 * math.pi * 6.5e-3 * PITCH
    assert s.area == pytest.approx(s.n_taxels * PITCH**2)
    assert contact.label == -1 and contact.n_taxels == s.n_taxels


def test_force_total_and_torsion_of_a_swirl():
    # Frame forces built by hand: uniform fn plus a rigid swirl (fx, fy) = w (-y, x)
    # about (cx, cy); the torsion about the normal through the centroid is
    # w * sum(r^2) and the total tangential force is zero.
    xx, yy = _xy()
    cx, cy, w = 1.0e-3, -2.0e-3, 3.0
    mask = (xx - cx) ** 2 + (yy - cy) ** 2 < (5e-3) ** 2
    f = np.zeros((16, 16, 3))
    f[..., 2] = np.where(mask, 0.05, 0.0)
    f[..., 0] = np.where(mask, -w * (yy - cy), 0.0)
    f[..., 1] = np.where(mask, w * (xx - cx), 0.0)
    seg = segment_surfaces(f, PITCH, contact_threshold=1e-3, edge_angle=math.radians(40))
    surfaces, contact = summarize_all(seg)
    assert len(surfaces) == 1
    s = surfaces[0]
    # Nearly uniform weights: the centroid is the mean of the disc's taxel centres.
    c = s.centroid
    np.testing.assert_allclose(c, [xx[mask].mean(), yy[mask].mean()], atol=0.01 * PITCH)
    expected = ((xx - c[0]) * f[..., 1] - (yy - c[1]) * f[..., 0])[mask].sum()
    assert expected == pytest.approx(w * (((xx - cx) ** 2 + (yy - cy) ** 2)[mask]).sum(), rel=0.02)
    # (about the estimated normal, which the disc's discretisation tilts by ~1e-3 rad)
    assert s.torsion == pytest.approx(expected, rel=1e-5)
    assert contact.torsion == pytest.approx(expected, rel=1e-5)
    np.testing.assert_allclose(s.total_force, f.sum(axis=(0, 1)), atol=1e-12)


def test_tilted_faces_area_and_normal_force():
    sf = synthetic_frame(
        ridge_planes(0.4, math.radians(30.0), math.radians(30.0), 0.3e-3),
        pitch=PITCH,
        depth=1.5e-3,
        stiffness=2e8,
    )
    seg = segment_surfaces(sf.forces, PITCH)
    surfaces, contact = summarize_all(seg)
    assert len(surfaces) == 2
    for s in surfaces:
        # A face tilted by 30 deg covers 1/cos(30 deg) more surface than its footprint.
        assert s.area == pytest.approx(s.projected_area / math.cos(math.radians(30.0)), rel=1e-3)
    # The normal-projected forces of both faces add up to the forces' magnitudes, less
    # the part of the straddling taxels' forces that lies off their surface's normal.
    mag = np.linalg.norm(sf.forces, axis=-1)[seg.labels >= 0].sum()
    assert 0.97 * mag < sum(s.normal_force for s in surfaces) <= mag
    on = seg.labels >= 0
    np.testing.assert_allclose(contact.total_force, sf.forces[on].sum(axis=0), rtol=1e-9)
    assert contact.normal[2] == pytest.approx(1.0, abs=1e-3)


def test_perceive_accepts_frames_and_arrays():
    sf = synthetic_frame([[0.0, 0.0, 0.0]], pitch=PITCH, depth=0.2e-3, footprint_radius=3e-3)
    frame = SimpleNamespace(forces=sf.forces, pad=SimpleNamespace(pitch=PITCH))
    a, b = perceive(frame), perceive(sf.forces, PITCH)
    assert a.in_contact and b.in_contact
    np.testing.assert_array_equal(a.segmentation.labels, b.segmentation.labels)
    assert a.contact.normal_force == pytest.approx(b.contact.normal_force)
    with pytest.raises(InputError, match="pitch"):
        perceive(sf.forces)


def test_no_contact_pipeline_is_empty():
    p = perceive(np.zeros((16, 16, 3)), PITCH)
    assert not p.in_contact
    assert p.surfaces == () and p.contact is None
    assert p.edges.lines == () and len(p.edges.boundary.points) == 0
    nan = np.full((16, 16, 3), np.nan)
    p = perceive(nan, PITCH)
    assert not p.in_contact and not p.segmentation.valid_mask.any()
