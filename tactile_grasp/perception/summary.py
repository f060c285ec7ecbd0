"""Contact summary per force-bearing surface: area, centroid, axes, normal, force, torsion.

Definitions (pad frame, SI units):

* weights ``w_i``: the normal-projected force ``p_i >= 0`` [N] of each taxel on its own
  surface (the whole contact uses the same weights over all its surfaces);
* ``centroid = sum(w_i r_i) / sum(w_i)`` [m] (centre of pressure on the pad plane);
* second central moments ``M = sum(w_i (r_i - c)(r_i - c)^T) / sum(w_i)`` [m^2]; the
  principal axes are its eigenvectors and the orientation is
  ``0.5 atan2(2 M_xy, M_xx - M_yy)`` [rad], folded to ``(-pi/2, pi/2]`` (a line angle);
  for elongated contacts cut by the pad border (moment ratio > 4; a tool crossing
  the pad) the orientation is refined from the
  contact's centre line (weighted centres of its cross-sections), which the pad
  border does not bias (a tool crossing the pad is cut by it), and
  ``principal_axes`` follow that orientation;
* ``projected_area = n_taxels * pitch^2`` [m^2] on the pad plane and
  ``area = projected_area / n_z`` [m^2] on the object face (a face tilted by ``t`` covers
  ``1/cos t`` more surface than its footprint);
* ``total_force = sum (fx, fy, fn)`` [N] in the frame convention;
* ``torsion = sum(((r_i - c) x F_pad_i) . n)`` [N m]: the moment about the surface's
  normal through its centroid of the forces the object applies to the pad
  (``F_pad = (fx, fy, -fn)``), positive counter-clockwise about ``n``.

Assumption: a taxel's force acts at its centre (taxel-level resolution for the moments;
the sub-taxel accuracy of orientation comes from the pressure weighting).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._grid import grid
from .segment import Segmentation

_FLIP = np.array([-1.0, -1.0, 1.0])

__all__ = [
    "ContactSummary",
    "summarize",
    "summarize_all",
    "summarize_surface",
    "summarize_contact",
]


@dataclass(frozen=True)
class ContactSummary:
    """Geometry and load of one surface (``label >= 0``) or the whole contact (``-1``).

    Attributes:
        label: surface label, or ``-1`` for the whole contact.
        n_taxels: number of taxels [-].
        projected_area: footprint on the pad plane [m^2].
        area: area on the object's face, ``projected_area / n_z`` [m^2].
        centroid: ``(2,)`` pressure-weighted centre [m], pad x/y.
        orientation: major-axis angle [rad] from the pad x axis, in ``(-pi/2, pi/2]``.
        principal_axes: ``(2, 2)`` columns: unit major and minor axes [-].
        principal_moments: ``(2,)`` weighted variances along them [m^2], major first.
        normal: ``(3,)`` unit contact normal [-] (into the object).
        total_force: ``(3,)`` summed ``(fx, fy, fn)`` [N].
        normal_force: summed normal-projected force [N].
        torsion: moment about the normal through the centroid [N m].
    """

    label: int
    n_taxels: int
    projected_area: float
    area: float
    centroid: np.ndarray
    orientation: float
    principal_axes: np.ndarray
    principal_moments: np.ndarray
    normal: np.ndarray
    total_force: np.ndarray
    normal_force: float
    torsion: float

    @property
    def elongation(self) -> float:
        """``sqrt(major / minor)`` moment ratio [-] (inf for a line)."""
        lo = self.principal_moments[1]
        return float(np.sqrt(self.principal_moments[0] / lo)) if lo > 0 else float("inf")


def _summaries(seg: Segmentation) -> list[ContactSummary]:
    """Summaries of every surface, then of the whole contact (label -1).

    All per-taxel sums come from one one-hot matrix product; the few per-surface
    scalars are then evaluated in plain Python floats (same IEEE operations as the
    array code; ``atan2`` and ``hypot`` stay numpy's).
    """
    k = seg.n_surfaces
    rows, cols = seg.labels.shape
    g = grid(rows, cols, seg.pitch)
    lab = seg.labels.ravel()
    w = np.maximum(seg.normal_force.ravel(), 0.0)
    # Per-taxel quantities (rows), summed per surface with one one-hot product:
    # w, w x, w y | w x x, w x y | w y y | fx, fy, fn | moments about the origin |
    # on the pad border, 1 (taxel counts).
    q = np.empty((14, lab.size))
    q[0] = w
    np.multiply(g.xy, w, out=q[1:3])
    np.multiply(g.xy, q[1], out=q[3:5])
    np.multiply(q[2], g.y, out=q[5])
    q[6:9] = seg.forces.reshape(-1, 3).T
    fx, fy, fn = q[6], q[7], q[8]
    np.multiply(g.y, fn, out=q[9])
    np.negative(q[9], out=q[9])
    np.multiply(g.x, fn, out=q[10])
    np.subtract(g.x * fy, g.y * fx, out=q[11])
    q[12:14] = g.border_one
    onehot = (lab == np.arange(k)[:, None]).astype(np.float64)
    raw = np.empty((14, k + 1))
    raw[:, :k] = q @ onehot.T
    raw[:, k] = raw[:, :k].sum(axis=1)
    rl = raw.tolist()
    wsum = rl[0]
    safe = [v if v > 0 else 1.0 for v in wsum]
    cx = [a / b for a, b in zip(rl[1], safe)]
    cy = [a / b for a, b in zip(rl[2], safe)]
    sxx = [a / b - c * c for a, b, c in zip(rl[3], safe, cx)]
    sxy = [a / b - c * d for a, b, c, d in zip(rl[4], safe, cx, cy)]
    syy = [a / b - c * c for a, b, c in zip(rl[5], safe, cy)]
    two = np.array((sxy, [a - b for a, b in zip(sxx, syy)]))  # 2 sxy / 2, sxx - syy
    theta = (0.5 * np.arctan2(2.0 * two[0], two[1])).tolist()
    theta = [np.pi / 2 if t <= -np.pi / 2 + 1e-15 else t for t in theta]
    half = np.hypot(0.5 * two[1], two[0]).tolist()
    mean = [0.5 * (a + b) for a, b in zip(sxx, syy)]
    # Only contacts cut by the pad border (a tool crossing the pad): for a contact
    # inside the pad the moments are unbiased, and the centres of an ellipse's chords
    # lie on a conjugate diameter rather than on its axis.
    elong = [
        (m + h) > 4.0 * max(m - h, 1e-30) and nb > 0 and (j == k or k == 1)
        for j, (m, h, nb) in enumerate(zip(mean, half, rl[12]))
    ]
    if any(elong):
        theta = _centre_line(seg, g, lab, w, k, theta, elong)
    tot = raw[6:9].T  # (k+1, 3) summed (fx, fy, fn)
    total_dir = tot[k] * _FLIP
    normals = np.empty((k + 1, 3))
    normals[:k] = seg.normals
    normals[k] = total_dir / max(float(np.sqrt(total_dir @ total_dir)), 1e-300)
    nl = normals.tolist()
    counts = [int(round(v)) for v in rl[13]]
    area_unit = seg.pitch * seg.pitch
    # The small per-summary arrays, built in one call each (rows are handed out).
    cos_sin = [(math.cos(t), math.sin(t)) for t in theta]
    cents = np.array((cx, cy)).T
    axes = np.array([[[c, -s_], [s_, c]] for c, s_ in cos_sin])
    moments = np.array([(m + h, max(m - h, 0.0)) for m, h in zip(mean, half)])
    totals = tot.copy()
    out = []
    for j in range(k + 1):
        proj = counts[j] * area_unit
        if wsum[j] <= 0:
            nan2 = np.full(2, np.nan)
            out.append(
                ContactSummary(
                    j if j < k else -1,
                    counts[j],
                    proj,
                    float("nan"),
                    nan2,
                    float("nan"),
                    np.full((2, 2), np.nan),
                    nan2,
                    normals[j],
                    tot[j],
                    0.0,
                    0.0,
                )  # fmt: skip
            )
            continue
        # Moments about the pad origin of F_pad = (fx, fy, -fn) at (x, y, 0), shifted
        # to the centroid c = (cx, cy, 0): M_c = M_o - c x F_pad.
        fx, fy, fz = rl[6][j], rl[7][j], rl[8][j]
        mcx = rl[9][j] + cy[j] * fz
        mcy = rl[10][j] - cx[j] * fz
        mcz = rl[11][j] - (cx[j] * fy - cy[j] * fx)
        n = nl[j]
        out.append(
            ContactSummary(
                label=j if j < k else -1,
                n_taxels=counts[j],
                projected_area=proj,
                area=proj / max(n[2], 1e-12),
                centroid=cents[j],
                orientation=float(theta[j]),
                principal_axes=axes[j],
                principal_moments=moments[j],
                normal=normals[j],
                total_force=totals[j],
                normal_force=wsum[j],
                torsion=mcx * n[0] + mcy * n[1] + mcz * n[2],
            )
        )
    return out


def _centre_line(seg, g, lab, w, k, theta, elong):
    """Orientation of elongated groups from their centre line (truncation-robust).

    A contact crossing the pad is cut by the pad border; its second moments then lean
    towards the cut. Its centre line is not affected: the pressure-weighted centre of
    each cross-section (taxel column for a contact running along x, row for one along
    y) lies on the axis, so a weighted least-squares line through these centres gives
    the orientation. Cross-sections touching the pad border across the axis (cut
    open) are left out. Used when the moment ratio exceeds 4 (elongation 2) and the
    contact reaches the pad border. ``theta`` and ``elong`` are lists (one per group).
    """
    rows, cols = seg.labels.shape
    out = list(theta)
    for j in [i for i, e in enumerate(elong) if e]:
        if j == k and k == 1 and elong[0]:
            out[k] = out[0]  # one surface: the whole contact is the same taxel set
            continue
        m = lab >= 0 if j == k else lab == j
        along_x = abs(math.cos(theta[j])) >= abs(math.sin(theta[j]))
        if along_x:
            sl, n_sl, pos, across, edge = g.col, cols, g.x, g.y, g.edge_rows
        else:
            sl, n_sl, pos, across, edge = g.row, rows, g.y, g.x, g.edge_cols
        ww = np.where(m, w, 0.0)
        wsl = np.bincount(sl, weights=ww, minlength=n_sl)
        cut = np.bincount(sl[m & edge], minlength=n_sl) > 0
        okm = (wsl > 0) & ~cut
        if np.count_nonzero(okm) < 3:
            continue
        ca = np.bincount(sl, weights=ww * across, minlength=n_sl)[okm] / wsl[okm]
        cp = np.bincount(sl, weights=ww * pos, minlength=n_sl)[okm] / wsl[okm]
        ws = wsl[okm]
        mp = float(ws @ cp) / float(ws.sum())
        ma = float(ws @ ca) / float(ws.sum())
        dp = cp - mp
        den = float(ws @ (dp * dp))
        if den <= 0:
            continue
        slope = float(ws @ (dp * (ca - ma))) / den
        t = math.atan(slope) if along_x else math.atan2(1.0, slope)
        t = (t + math.pi / 2) % math.pi - math.pi / 2
        out[j] = math.pi / 2 if t <= -math.pi / 2 + 1e-15 else t
    return out


def summarize_all(seg: Segmentation) -> tuple[tuple[ContactSummary, ...], ContactSummary | None]:
    """Per-surface summaries and the whole-contact summary (None without contact)."""
    if not seg.surfaces:
        return (), None
    out = _summaries(seg)
    return tuple(out[:-1]), out[-1]


def summarize(seg: Segmentation) -> tuple[ContactSummary, ...]:
    """Summaries of every surface of ``seg``, in label order."""
    return summarize_all(seg)[0]


def summarize_surface(seg: Segmentation, label: int) -> ContactSummary:
    """Summary of surface ``label`` of a segmentation."""
    return summarize(seg)[label]


def summarize_contact(seg: Segmentation) -> ContactSummary | None:
    """Summary of the whole contact (all surfaces); None without contact.

    Its normal is the unit vector of the summed contact-direction forces; its weights
    are each taxel's normal force on its own surface.
    """
    return summarize_all(seg)[1]
