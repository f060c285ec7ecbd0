"""The compiled summary pass gives the summaries of a plain numpy formulation.

Reference (written out here, per group, with boolean masks): the weights
``w = max(p, 0)``, the centre of pressure, the central second moments taken about it
(not about the pad origin, as the kernel does), their eigen-decomposition, the
centre-line orientation of elongated groups cut by the pad border (cross-section
sums by ``np.bincount``), the summed forces and the torsion as an explicit sum of
cross products. Frames: simulated contacts (edges, flats, a valley, a button press),
one with invalid taxels, and one with a surface carrying no weight.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tactile_grasp.perception import segment_surfaces
from tactile_grasp.perception._grid import grid
from tactile_grasp.perception._summary_kernels import summary_pass
from tactile_grasp.perception.evaluate import generate_frames


def _fold(t):
    t = (t + math.pi / 2) % math.pi - math.pi / 2
    return math.pi / 2 if t <= -math.pi / 2 + 1e-12 else t


def _centre_line(m, w, g, theta):
    """Weighted LSQ line through the centres of the whole cross-sections, or None."""
    along_x = abs(math.cos(theta)) >= abs(math.sin(theta))
    sl, pos, across, edge, n = (
        (g.col, g.x, g.y, g.edge_rows, g.cols)
        if along_x
        else (g.row, g.y, g.x, g.edge_cols, g.rows)
    )
    ww = np.where(m, w, 0.0)
    a = np.bincount(sl, ww, n)
    cut = np.bincount(sl, m & edge, n)
    ok = (a > 0) & (cut == 0)
    if ok.sum() < 3:
        return None
    a = a[ok]
    cp = np.bincount(sl, ww * pos, n)[ok] / a
    ca = np.bincount(sl, ww * across, n)[ok] / a
    dp = cp - np.average(cp, weights=a)
    den = (a * dp * dp).sum()
    if den <= 0:
        return None
    slope = (a * dp * (ca - np.average(ca, weights=a))).sum() / den
    return _fold(math.atan(slope) if along_x else math.atan2(1.0, slope))


def _reference(seg):
    """Per group (surfaces, then the whole contact): the kernel's outputs."""
    rows, cols = seg.labels.shape
    g = grid(rows, cols, seg.pitch)
    lab = seg.labels.ravel()
    w = np.maximum(seg.normal_force.ravel(), 0.0)
    f = seg.forces.reshape(-1, 3)
    k = seg.n_surfaces
    direction = f.sum(axis=0, where=(lab >= 0)[:, None]) * [-1.0, -1.0, 1.0]
    normals = np.vstack((seg.normals, direction / np.linalg.norm(direction)))
    out = []
    for j in range(k + 1):
        m = lab >= 0 if j == k else lab == j
        wm, total = w[m].sum(), f[m].sum(axis=0)
        r = {"count": m.sum(), "proj": m.sum() * seg.pitch**2, "normal": normals[j]}
        r["total"], r["wsum"] = total, wm
        if wm <= 0:
            out.append(r)
            continue
        c = np.array([np.dot(w[m], g.x[m]), np.dot(w[m], g.y[m])]) / wm
        d = np.stack((g.x[m] - c[0], g.y[m] - c[1]))
        cov = (w[m] * d) @ d.T / wm
        ev = np.linalg.eigvalsh(cov)[::-1]
        theta = _fold(0.5 * math.atan2(2 * cov[0, 1], cov[0, 0] - cov[1, 1]))
        elongated = ev[0] > 4 * max(ev[1], 1e-30) and (m & g.border).any()
        if elongated and (j == k or k == 1):
            theta = _centre_line(m, w, g, theta) or theta
        d3 = np.vstack((d, np.zeros(d.shape[1])))
        f_pad = f[m] * [1.0, 1.0, -1.0]
        r.update(
            centroid=c,
            moments=np.maximum(ev, 0.0),
            theta=theta,
            isotropic=ev[0] - ev[1] < 1e-6 * ev[0],
            area=r["proj"] / normals[j][2],
            torsion=np.cross(d3.T, f_pad).sum(axis=0) @ normals[j],
        )
        out.append(r)
    return out


def _segmentations():
    frames = [fr for fr, *_ in generate_frames(3, 8, 0.02)]
    frames += [fr for fr, *_ in generate_frames(5, 4, 0.0)]
    segs = [segment_surfaces(fr.forces, fr.pad.pitch) for fr in frames]
    f = np.array(frames[0].forces, dtype=float)
    f[3, 4] = f[8, 8] = np.nan
    segs.append(segment_surfaces(f, frames[0].pad.pitch))
    two = next(s for s in segs if s.n_surfaces >= 2)
    nf = np.where(two.labels == 1, 0.0, two.normal_force)
    segs.append(dataclasses.replace(two, normal_force=nf))
    return segs


@pytest.mark.parametrize("seg", _segmentations(), ids=lambda s: f"k{s.n_surfaces}")
def test_summary_pass_matches_numpy_reference(seg):
    g = grid(*seg.labels.shape, seg.pitch)
    geo, vec, sc = summary_pass(
        seg.labels, seg.normal_force, seg.forces, seg.normals, g.xy, seg.pitch
    )
    ref = _reference(seg)
    assert geo.shape == (len(ref), 4, 2) and vec.shape == (len(ref), 2, 3)
    scale_f = max(float(np.abs(seg.forces).sum()), 1e-300)  # [N]
    for j, r in enumerate(ref):
        count, proj, area, theta, wsum, torsion = sc[j]
        assert count == r["count"] and proj == pytest.approx(r["proj"], rel=1e-14)
        np.testing.assert_allclose(vec[j, 0], r["normal"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(vec[j, 1], r["total"], rtol=0, atol=1e-12 * scale_f)
        if r["wsum"] <= 0:
            assert np.isnan(geo[j]).all() and np.isnan([area, theta]).all()
            assert wsum == 0.0 and torsion == 0.0
            continue
        assert wsum == pytest.approx(r["wsum"], rel=1e-12)
        assert area == pytest.approx(r["area"], rel=1e-12)
        np.testing.assert_allclose(geo[j, 0], r["centroid"], rtol=0, atol=1e-12 * seg.pitch)
        np.testing.assert_allclose(
            geo[j, 1], r["moments"], rtol=0, atol=1e-9 * r["moments"][0] + 1e-24
        )
        assert torsion == pytest.approx(r["torsion"], abs=1e-12 * scale_f * seg.pitch)
        # The axes are the rotation by the orientation (columns major, minor).
        ca, sa = math.cos(theta), math.sin(theta)
        np.testing.assert_allclose(geo[j, 2:], [[ca, -sa], [sa, ca]], rtol=0, atol=1e-15)
        if not r["isotropic"]:  # (the angle of a round contact is ill-conditioned)
            err = (theta - r["theta"] + math.pi / 2) % math.pi - math.pi / 2
            assert abs(err) < 1e-7
