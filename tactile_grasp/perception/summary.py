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
    """Summaries of every surface, then of the whole contact (label -1)."""
    k = seg.n_surfaces
    rows, cols = seg.labels.shape
    g = grid(rows, cols, seg.pitch)
    lab = seg.labels.ravel()
    f = seg.forces.reshape(-1, 3)
    w = np.maximum(seg.normal_force.ravel(), 0.0)
    # Per-taxel quantities (columns), summed per surface with one one-hot product:
    # w, w x, w y | w x x, w x y | w y y | fx, fy, fn | moments about the origin.
    q = np.empty((lab.size, 12))
    q[:, 0:3] = g.ones_xy * w[:, None]
    q[:, 3:5] = g.ones_xy[:, 1:] * q[:, 1:2]
    q[:, 5] = q[:, 2] * g.y
    q[:, 6:9] = f
    q[:, 9:11] = g.ones_xy[:, 2:0:-1] * f[:, 2:3]
    q[:, 9] = -q[:, 9]
    q[:, 11] = g.x * f[:, 1] - g.y * f[:, 0]
    onehot = (lab == np.arange(k)[:, None]).astype(np.float64)
    raw = np.empty((12, k + 1))
    raw[:, :k] = (onehot @ q).T
    raw[:, k] = raw[:, :k].sum(axis=1)
    wsum = raw[0]
    safe = np.where(wsum > 0, wsum, 1.0)
    cx, cy = raw[1] / safe, raw[2] / safe
    sxx = raw[3] / safe - cx * cx
    sxy = raw[4] / safe - cx * cy
    syy = raw[5] / safe - cy * cy
    theta = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    theta = np.where(theta <= -np.pi / 2 + 1e-15, np.pi / 2, theta)
    half = np.hypot(0.5 * (sxx - syy), sxy)
    mean = 0.5 * (sxx + syy)
    elong = (mean + half) > 4.0 * np.maximum(mean - half, 1e-30)
    # Only contacts cut by the pad border (a tool crossing the pad): for a contact
    # inside the pad the moments are unbiased, and the centres of an ellipse's chords
    # lie on a conjugate diameter rather than on its axis.
    at_border = np.zeros(k + 1, dtype=bool)
    on_border = (lab >= 0) & g.border
    if on_border.any():
        at_border[:k] = np.bincount(lab[on_border], minlength=k)[:k] > 0
        at_border[k] = True
    elong &= at_border
    elong[:k] &= k == 1  # per surface only for a single surface (it is the contact)
    if elong.any():
        theta = _centre_line(seg, g, lab, w, k, theta, elong)
    tot = raw[6:9].T  # (k+1, 3) summed (fx, fy, fn)
    total_dir = tot[k] * _FLIP
    normals = np.empty((k + 1, 3))
    normals[:k] = seg.normals
    normals[k] = total_dir / max(float(np.sqrt(total_dir @ total_dir)), 1e-300)
    # Moments about the pad origin of F_pad = (fx, fy, -fn) at (x, y, 0), shifted to the
    # centroid c = (cx, cy, 0): M_c = M_o - c x F_pad.
    mcx = raw[9] + cy * tot[:, 2]
    mcy = raw[10] - cx * tot[:, 2]
    mcz = raw[11] - (cx * tot[:, 1] - cy * tot[:, 0])
    torsion = mcx * normals[:, 0] + mcy * normals[:, 1] + mcz * normals[:, 2]
    counts = [s.n_taxels for s in seg.surfaces]
    counts.append(int(np.count_nonzero(seg.labels >= 0)))
    area_unit = seg.pitch * seg.pitch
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
        th = float(theta[j])
        c, s_ = math.cos(th), math.sin(th)
        out.append(
            ContactSummary(
                label=j if j < k else -1,
                n_taxels=counts[j],
                projected_area=proj,
                area=proj / max(float(normals[j, 2]), 1e-12),
                centroid=np.array([cx[j], cy[j]]),
                orientation=th,
                principal_axes=np.array([[c, -s_], [s_, c]]),
                principal_moments=np.array([mean[j] + half[j], max(mean[j] - half[j], 0.0)]),
                normal=normals[j],
                total_force=tot[j].copy(),
                normal_force=float(wsum[j]),
                torsion=float(torsion[j]),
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
    contact reaches the pad border.
    """
    rows, cols = seg.labels.shape
    r_idx, c_idx = np.divmod(np.arange(rows * cols), cols)
    out = theta.copy()
    on = lab >= 0
    for j in np.flatnonzero(elong).tolist():
        if j == k and k == 1 and elong[0]:
            out[k] = out[0]  # one surface: the whole contact is the same taxel set
            continue
        m = on if j == k else lab == j
        along_x = abs(math.cos(theta[j])) >= abs(math.sin(theta[j]))
        sl, n_sl, pos, across = (c_idx, cols, g.x, g.y) if along_x else (r_idx, rows, g.y, g.x)
        edge = (r_idx == 0) | (r_idx == rows - 1) if along_x else (c_idx == 0) | (c_idx == cols - 1)
        ww = np.where(m, w, 0.0)
        wsl = np.bincount(sl, weights=ww, minlength=n_sl)
        cut = np.bincount(sl, weights=(m & edge).astype(float), minlength=n_sl) > 0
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
