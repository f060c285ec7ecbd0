"""The compiled edge passes (:mod:`tactile_grasp.perception._edge_kernels`) against a
plain numpy formulation of the models of :mod:`tactile_grasp.perception.edges`."""

import math

import numpy as np
import pytest

from tactile_grasp.perception import _edge_kernels as K
from tactile_grasp.perception._grid import grid
from tactile_grasp.perception.edges import _tables, find_edges
from tactile_grasp.perception.evaluate import generate_frames
from tactile_grasp.perception.segment import segment_surfaces


@pytest.fixture(scope="module")
def segs():
    out = []
    for frame, *_ in generate_frames(3, 8, 0.02):
        f = np.array(frame.forces, dtype=float)
        out.append(segment_surfaces(f, frame.pad.pitch))
    f[5, 5] = f[9, 2] = np.nan  # dead taxels
    out.append(segment_surfaces(f, frame.pad.pitch))
    out.append(segment_surfaces(np.zeros_like(f), frame.pad.pitch))
    return out


def _ref_boundary(seg):
    """Threshold crossings, outline angles and inside labels, pair by pair."""
    rows, cols = seg.labels.shape
    g = grid(rows, cols, seg.pitch)
    contact = seg.contact_mask.ravel()
    valid = np.ones(rows * cols, bool) if seg.valid_mask is None else seg.valid_mask.ravel()
    fn = seg.forces[..., 2].ravel()
    pts, ang, surf = [], [], []
    for i, j in zip(g.pair_i, g.pair_j):
        if contact[i] == contact[j] or not (valid[i] and valid[j]):
            continue
        ins, out = (i, j) if contact[i] else (j, i)
        t = np.clip((fn[ins] - seg.threshold) / max(fn[ins] - fn[out], 1e-300), 0.0, 1.0)
        pts.append(g.xy[:, ins] + t * (g.xy[:, out] - g.xy[:, ins]))
        gx = (fn[g.right[ins]] - fn[g.left[ins]]) * g.inv_dx[ins]
        gy = (fn[g.down[ins]] - fn[g.up[ins]]) * g.inv_dy[ins]
        ang.append((np.arctan2(-gx, gy) + np.pi / 2) % np.pi - np.pi / 2)
        surf.append(seg.labels.ravel()[ins])
    truncated = bool((contact & g.border).any())
    return truncated, np.reshape(pts, (-1, 2)), np.array(ang), np.array(surf, dtype=int)


def _ratio(f, na, nb):
    """Area-mixing ratio ``r = 1 - 2a`` of pad forces ``f`` (``(m, 3)``) between faces
    of contact normals ``na`` and ``nb`` (the pad-side force is ``(-p n_x, -p n_y,
    p n_z)``)."""
    flip = np.array([-1.0, -1.0, 1.0])
    c = na @ nb
    minus = f @ (flip * (na - nb)) / max(1.0 - c, 1e-12)
    plus = f @ (flip * (na + nb)) / (1.0 + c)
    return np.clip(minus / np.maximum(plus, 1e-300), -1.0, 1.0)


def _ref_lines(seg):
    """Per label pair: crossings and the principal-axis line of the weighted scatter."""
    rows, cols = seg.labels.shape
    g = grid(rows, cols, seg.pitch)
    lab = seg.labels.ravel()
    F = seg.forces.reshape(-1, 3)
    out = []
    for a in range(seg.n_surfaces):
        for b in range(a + 1, seg.n_surfaces):
            na, nb = seg.normals[a], seg.normals[b]
            li, lj = lab[g.pair_i], lab[g.pair_j]
            sel = ((li == a) & (lj == b)) | ((li == b) & (lj == a))
            if not sel.any():
                continue
            pi, pj = g.pair_i[sel], g.pair_j[sel]
            sign = np.where(lab[pi] == a, 0.5, -0.5)
            r = _ratio(F[pi], na, nb) + _ratio(F[pj], na, nb)
            t = np.clip(0.5 + sign * r, 0.0, 1.0)
            pts = (g.xy[:, pi] + t * (g.xy[:, pj] - g.xy[:, pi])).T
            w = np.minimum(F[pi, 2], F[pj, 2])
            if len(w) < 2 or w.sum() <= 0:
                continue
            centre = (pts * w[:, None]).sum(0) / w.sum()
            d = pts - centre
            cov = (d * w[:, None]).T @ d / w.sum()
            evals, evecs = np.linalg.eigh(cov)
            axis = evecs[:, 1] * np.sign(evecs[0, 1] or 1.0)
            along = d @ axis
            e = np.cross(na, nb)
            out.append(
                dict(
                    ab=(a, b), crossings=pts, point=centre, axis=axis,
                    length=along.max() - along.min(), rms=math.sqrt(max(evals[0], 0.0)),
                    has_axis=evals[1] > 2.0 * evals[0] + (1e-6 * seg.pitch) ** 2,
                    e_in=e[:2] / np.hypot(*e[:2]), dihedral=math.acos(np.clip(na @ nb, -1, 1)),
                )
            )  # fmt: skip
    return out


def test_contact_boundary_matches_pairwise_reference(segs):
    for seg in segs:
        xy, pairs, rldu, all_valid = _tables(*seg.labels.shape, seg.pitch)
        valid = all_valid if seg.valid_mask is None else seg.valid_mask
        got = K.contact_boundary(
            seg.forces, seg.contact_mask, valid, seg.labels, xy, pairs, rldu, seg.threshold
        )
        ref = _ref_boundary(seg)
        assert got[0] == ref[0]
        np.testing.assert_allclose(got[1], ref[1], rtol=1e-12, atol=1e-18)
        np.testing.assert_allclose(got[2], ref[2], rtol=0, atol=1e-13)
        np.testing.assert_array_equal(got[3], ref[3])


def test_surface_lines_match_principal_axis_reference(segs):
    n_lines = n_axis = 0
    for seg in segs:
        xy, pairs, _, _ = _tables(*seg.labels.shape, seg.pitch)
        values, crossings = K.surface_lines(
            seg.forces, seg.labels, seg.normals, xy, pairs, seg.n_surfaces, seg.pitch
        )
        ref = _ref_lines(seg)
        assert values.shape == (len(ref), len(K.LINE_FIELDS))
        col = {name: k for k, name in enumerate(K.LINE_FIELDS)}
        for v, r in zip(values, ref):
            n_lines += 1
            lo, hi = int(v[col["start"]]), int(v[col["stop"]])
            assert (int(v[col["a"]]), int(v[col["b"]])) == r["ab"]
            np.testing.assert_allclose(crossings[lo:hi], r["crossings"], rtol=1e-12)
            np.testing.assert_allclose(v[[col["cx"], col["cy"]]], r["point"], atol=1e-15)
            u = v[[col["ct"], col["st"]]]
            if r["has_axis"]:  # an elongated scatter (the axis is well defined)
                n_axis += 1
                assert abs(u @ r["axis"]) == pytest.approx(1.0, abs=1e-9)
                assert v[col["length"]] == pytest.approx(r["length"], rel=1e-9, abs=1e-15)
            # Closed form against eigh: equal up to round-off of the minor variance.
            assert v[col["rms_residual"]] == pytest.approx(r["rms"], rel=1e-6, abs=1e-11)
            assert abs(v[[col["ex"], col["ey"]]] @ r["e_in"]) == pytest.approx(1.0, abs=1e-12)
            # The normals are apart by tilt_a + tilt_b (symmetric-tilt rule).
            tilts = v[col["tilt_a"]] + v[col["tilt_b"]]
            assert abs(tilts) == pytest.approx(r["dihedral"], abs=1e-9)
            assert v[col["ridge_angle"]] == pytest.approx(math.pi - tilts, abs=1e-15)
    assert n_lines >= 2 and n_axis >= 1


def test_frame_edges_is_the_two_passes(segs):
    seg = max(segs, key=lambda s: s.n_surfaces)
    xy, pairs, rldu, all_valid = _tables(*seg.labels.shape, seg.pitch)
    valid = all_valid if seg.valid_mask is None else seg.valid_mask
    one = K.frame_edges(
        seg.forces, seg.labels, seg.normals, seg.contact_mask, valid, xy, pairs, rldu,
        seg.n_surfaces, seg.pitch, seg.threshold,
    )  # fmt: skip
    lines = K.surface_lines(
        seg.forces, seg.labels, seg.normals, xy, pairs, seg.n_surfaces, seg.pitch
    )
    bound = K.contact_boundary(
        seg.forces, seg.contact_mask, valid, seg.labels, xy, pairs, rldu, seg.threshold
    )
    for x, y in zip(one, lines + bound):
        np.testing.assert_array_equal(x, y)
    e = find_edges(seg)
    assert len(e.lines) == len(lines[0])


@pytest.mark.parametrize("n", [0, 1, 7, 8, 9, 127, 128, 129, 300, 1000, 4099])
def test_pairwise_sum_is_numpys(n):
    a = np.random.default_rng(n).random(n) * 10.0 ** np.random.default_rng(n + 1).integers(-8, 8, n)
    assert K._pairwise_sum(a) == a.sum()
