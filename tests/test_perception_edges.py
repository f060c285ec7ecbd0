"""Edge recognition on analytic vector arrays: sub-taxel lines, ridge angle, outline."""

import math

import numpy as np
import pytest

from tactile_grasp.perception.edges import find_edges
from tactile_grasp.perception.segment import segment_surfaces
from tactile_grasp.perception.synthetic import ridge_planes, synthetic_frame

PITCH = 1.25e-3


def _line_err_deg(a, b):
    d = (a - b) % math.pi
    return math.degrees(min(d, math.pi - d))


def _edges(angle_deg, tilt_a=25.0, tilt_b=25.0, offset=0.6e-3, **kw):
    ang = math.radians(angle_deg)
    planes = ridge_planes(ang, math.radians(tilt_a), math.radians(tilt_b), offset)
    kw.setdefault("depth", 1.2e-3)
    sf = synthetic_frame(planes, pitch=PITCH, stiffness=2e8, **kw)
    seg = segment_surfaces(sf.forces, PITCH)
    return sf, seg, find_edges(seg)


@pytest.mark.parametrize("angle", [0.0, 12.0, 33.0, 45.0, 61.0, 90.0, 118.0, 160.0])
def test_ridge_line_position_and_orientation(angle):
    # offset 0.3 mm: the line never runs inside a taxel row or column (see below).
    _, seg, edges = _edges(angle, offset=0.3e-3)
    assert seg.n_surfaces == 2 and len(edges.lines) == 1
    e = edges.lines[0]
    assert _line_err_deg(e.angle, math.radians(angle)) < 0.5
    # The fitted line passes within a tenth of a taxel of the true ridge line.
    d = np.array([-math.sin(math.radians(angle)), math.cos(math.radians(angle))])
    assert abs(e.point @ d - 0.3e-3) < 0.1 * PITCH
    # The normals give the same direction independently (n_a x n_b).
    dn = math.atan2(e.direction_from_normals[1], e.direction_from_normals[0])
    assert _line_err_deg(dn, math.radians(angle)) < 0.05
    assert e.length > 8 * PITCH
    assert e.rms_residual < 0.1 * PITCH


@pytest.mark.parametrize(("ta", "tb"), [(25.0, 25.0), (30.0, 30.0), (20.0, 35.0), (15.0, 35.0)])
def test_symmetric_tilt_rule_gives_the_ridge_angle(ta, tb):
    _, seg, edges = _edges(20.0, ta, tb, offset=0.3e-3, depth=2.0e-3)
    e = edges.lines[0]
    tilts = sorted([math.degrees(e.tilt_a), math.degrees(e.tilt_b)])
    assert tilts == pytest.approx(sorted([ta, tb]), abs=0.3)
    # ridge angle = pi - (t_a + t_b); e.g. a hexagonal key's 120 deg edge for 30/30.
    assert math.degrees(e.ridge_angle) == pytest.approx(180.0 - ta - tb, abs=0.5)
    assert e.convex


@pytest.mark.parametrize("dissolve", [True, False])
def test_edge_along_a_taxel_row(dissolve):
    # A ridge running inside one taxel row (48 % / 52 %): every taxel of that row carries
    # both faces' forces, one direction between the two normals, and forms a
    # one-taxel-wide strip. It is dissolved into the two faces (default); without that
    # it stays a third surface. Either way the faces' normals are exact and the line
    # from the area-mixing model sits on the ridge.
    sf = synthetic_frame(
        ridge_planes(0.0, math.radians(25.0), math.radians(25.0), 0.6e-3),
        pitch=PITCH,
        stiffness=2e8,
        depth=1.2e-3,
    )
    seg = segment_surfaces(sf.forces, PITCH, dissolve_mixed=dissolve)
    edges = find_edges(seg)
    assert seg.n_surfaces == (2 if dissolve else 3)
    for n in sf.normals:
        assert min(math.degrees(math.acos(min(1.0, f.normal @ n))) for f in seg.surfaces) < 0.05
    for e in edges.lines:
        assert _line_err_deg(e.angle, 0.0) < 0.5
    if dissolve:
        assert abs(edges.lines[0].point[1] - 0.6e-3) < 0.05 * PITCH


def test_outer_boundary_of_a_disc_is_sub_taxel():
    r0 = 4.3e-3
    sf = synthetic_frame(
        [[0.0, 0.0, 0.0]], pitch=PITCH, depth=0.2e-3, stiffness=2e8, footprint_radius=r0
    )
    seg = segment_surfaces(sf.forces, PITCH, contact_threshold=0.5 * sf.forces[..., 2].max())
    b = find_edges(seg).boundary
    assert not b.truncated
    assert len(b.points) >= 16
    radius = np.hypot(b.points[:, 0], b.points[:, 1])
    # A uniform-pressure disc: a taxel's fn is proportional to its covered area, so the
    # half-peak crossing lies on the outline up to the taxel-scale curvature of the edge.
    assert abs(radius.mean() - r0) < 0.15 * PITCH
    assert radius.std() < 0.25 * PITCH
    # The outline direction is tangential (perpendicular to the radius).
    radial = np.arctan2(b.points[:, 1], b.points[:, 0])
    err = [_line_err_deg(t, r + math.pi / 2) for t, r in zip(b.tangent_angle, radial)]
    assert np.median(err) < 10.0
    assert (b.surface == 0).all()


def test_truncated_contact_and_no_contact():
    _, seg, edges = _edges(10.0)
    assert edges.boundary.truncated
    empty = find_edges(segment_surfaces(np.zeros((16, 16, 3)), PITCH))
    assert empty.lines == () and len(empty.boundary.points) == 0
