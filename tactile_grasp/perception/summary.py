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
from functools import lru_cache

import numpy as np

from ._grid import grid
from .segment import Segmentation, _new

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


@lru_cache(maxsize=16)
def _tables(rows: int, cols: int, pitch: float):
    """Per-shape constants: ``(6, N)`` rows 1, x, y, xx, xy, yy; ``(3, N)`` rows 1, x, y;
    a ``(17, N)`` template whose last rows are border (0/1) and 1."""
    g = grid(rows, cols, pitch)
    x, y = g.x, g.y
    g6 = np.array((np.ones_like(x), x, y, x * x, x * y, y * y))
    g3 = np.ascontiguousarray(g6[:3])
    tpl = np.zeros((17, rows * cols))
    tpl[15:17] = g.border_one
    for a in (g6, g3, tpl):
        a.setflags(write=False)
    return g, g6, g3, tpl


@lru_cache(maxsize=32)
def _onehot_rows(k: int) -> np.ndarray:
    """``(k + 1, k + 1)``: row ``l + 1`` selects column ``l`` (surface ``l``) and column
    ``k`` (the whole contact); row 0 (label -1, off-contact) selects nothing."""
    m = np.zeros((k + 1, k + 1))
    m[1:, k] = 1.0
    m[np.arange(1, k + 1), np.arange(k)] = 1.0
    m.setflags(write=False)
    return m


def _summaries(seg: Segmentation) -> list[ContactSummary]:
    """Summaries of every surface, then of the whole contact (label -1).

    All per-taxel sums come from one one-hot matrix product (moments about the pad
    origin, shifted to the centroids afterwards); the few per-surface scalars are
    then evaluated in plain Python floats.
    """
    k = seg.n_surfaces
    rows, cols = seg.labels.shape
    g, g6, g3, tpl = _tables(rows, cols, seg.pitch)
    lab = seg.labels.ravel()
    w = np.maximum(seg.normal_force.ravel(), 0.0)
    n_tax = lab.size
    # Per-taxel rows, summed per surface and over the contact with one product:
    # w (1, x, y, xx, xy, yy) | (fx, fy, fn) x (1, x, y) | on the border, 1.
    q = tpl.copy()
    np.multiply(g6, w, out=q[:6])
    ft = seg.forces.reshape(n_tax, 3).T
    np.multiply(ft[:, None, :], g3, out=q[6:15].reshape(3, 3, n_tax))
    raw = q @ _onehot_rows(k).take(lab + 1, axis=0)  # (17, k + 1)
    (wsum, swx, swy, swxx, swxy, swyy, fxs, xfx, yfx, fys, xfy, yfy, fns, xfn, yfn,
     n_border, n_tax_j) = raw.tolist()  # fmt: skip
    cx, cy, theta, mean, half, elong = [], [], [], [], [], []
    for j in range(k + 1):
        s = wsum[j] if wsum[j] > 0 else 1.0
        x_, y_ = swx[j] / s, swy[j] / s
        sxx = swxx[j] / s - x_ * x_
        sxy = swxy[j] / s - x_ * y_
        syy = swyy[j] / s - y_ * y_
        t = 0.5 * math.atan2(2.0 * sxy, sxx - syy)
        h = math.hypot(0.5 * (sxx - syy), sxy)
        m = 0.5 * (sxx + syy)
        cx.append(x_)
        cy.append(y_)
        theta.append(math.pi / 2 if t <= -math.pi / 2 + 1e-15 else t)
        mean.append(m)
        half.append(h)
        # Only contacts cut by the pad border (a tool crossing the pad): for a contact
        # inside the pad the moments are unbiased, and the centres of an ellipse's
        # chords lie on a conjugate diameter rather than on its axis.
        elong.append((m + h) > 4.0 * max(m - h, 1e-30) and n_border[j] > 0 and (j == k or k == 1))
    if any(elong):
        theta = _centre_line(seg, g, lab, w, k, theta, elong)
    tx, ty, tz = -fxs[k], -fys[k], fns[k]  # the whole contact's direction
    tn = max(math.sqrt(tx * tx + ty * ty + tz * tz), 1e-300)
    nl = seg.normals.tolist()
    nl.append([tx / tn, ty / tn, tz / tn])
    normals = np.array(nl).reshape(k + 1, 3)
    totals = np.array((fxs, fys, fns)).T
    area_unit = seg.pitch * seg.pitch
    # The small per-summary arrays, built in one call each (rows are handed out).
    cos_sin = [(math.cos(t), math.sin(t)) for t in theta]
    cents = np.array((cx, cy)).T
    axes = np.array([((c, -s_), (s_, c)) for c, s_ in cos_sin])
    moments = np.array([(m + h, max(m - h, 0.0)) for m, h in zip(mean, half)])
    out = []
    for j in range(k + 1):
        count = int(round(n_tax_j[j]))
        proj = count * area_unit
        if wsum[j] <= 0:
            nan2 = np.full(2, np.nan)
            out.append(
                ContactSummary(
                    j if j < k else -1,
                    count,
                    proj,
                    float("nan"),
                    nan2,
                    float("nan"),
                    np.full((2, 2), np.nan),
                    nan2,
                    normals[j],
                    totals[j],
                    0.0,
                    0.0,
                )  # fmt: skip
            )
            continue
        # Moments about the pad origin of F_pad = (fx, fy, -fn) at (x, y, 0), shifted
        # to the centroid c = (cx, cy, 0): M_c = M_o - c x F_pad.
        fx, fy, fz = fxs[j], fys[j], fns[j]
        mcx = -yfn[j] + cy[j] * fz
        mcy = xfn[j] - cx[j] * fz
        mcz = (xfy[j] - yfx[j]) - (cx[j] * fy - cy[j] * fx)
        n = nl[j]
        out.append(
            _new(
                ContactSummary,
                label=j if j < k else -1,
                n_taxels=count,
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


@lru_cache(maxsize=16)
def _slices(rows: int, cols: int) -> tuple[np.ndarray, np.ndarray]:
    """One-hot ``(N, cols)`` of each taxel's column and ``(N, rows)`` of its row."""
    n = rows * cols
    by_col = np.zeros((n, cols))
    by_col[np.arange(n), np.arange(n) % cols] = 1.0
    by_row = np.zeros((n, rows))
    by_row[np.arange(n), np.arange(n) // cols] = 1.0
    by_col.setflags(write=False)
    by_row.setflags(write=False)
    return by_col, by_row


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
    by_col, by_row = _slices(rows, cols)
    out = list(theta)
    for j in [i for i, e in enumerate(elong) if e]:
        if j == k and k == 1 and elong[0]:
            out[k] = out[0]  # one surface: the whole contact is the same taxel set
            continue
        m = lab >= 0 if j == k else lab == j
        along_x = abs(math.cos(theta[j])) >= abs(math.sin(theta[j]))
        if along_x:
            onehot, pos, across, edge = by_col, g.x, g.y, g.edge_rows
        else:
            onehot, pos, across, edge = by_row, g.y, g.x, g.edge_cols
        ww = np.where(m, w, 0.0)
        # Per cross-section: weight, weighted across and along positions, cut taxels.
        wsl, swa, swp, n_cut = (np.array((ww, ww * across, ww * pos, m & edge)) @ onehot).tolist()
        # Weighted centres (position along, across) of the cross-sections left whole.
        pts = []
        wt = mp = ma = 0.0
        for a, c, sa, sp in zip(wsl, n_cut, swa, swp):
            if a > 0 and c == 0:
                ca, cp = sa / a, sp / a
                pts.append((a, cp, ca))
                wt += a
                mp += a * cp
                ma += a * ca
        if len(pts) < 3:
            continue
        mp /= wt
        ma /= wt
        den = num = 0.0
        for a, cp, ca in pts:
            dp = cp - mp
            den += a * dp * dp
            num += a * dp * (ca - ma)
        if den <= 0:
            continue
        slope = num / den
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
