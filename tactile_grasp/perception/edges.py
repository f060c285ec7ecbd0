"""Edge recognition on a segmented vector array: surface boundaries and contact outline.

Models and assumptions:

* **Edge between two surfaces** ``a`` and ``b`` with contact normals ``n_a, n_b``
  (``c = n_a . n_b``): a taxel straddling the edge carries the area-weighted mix of both
  faces' forces, ``F = p ((1 - a) n_a + a n_b)`` (``a`` its area share on face ``b``,
  pressure locally uniform), so ``r = [F.(n_a - n_b)/(1 - c)] / [F.(n_a + n_b)/(1 + c)]
  = 1 - 2a`` exactly, whatever ``p``. For a 4-neighbour pair across the boundary (``i``
  on ``a``, ``j`` on ``b``, centres at 0 and 1 along the pair axis) the edge crosses
  the axis at ``t = 1/2 + (r_i + r_j)/2`` (exact when the edge is perpendicular to the
  axis; a close approximation otherwise). A straight line is fitted to these sub-taxel
  crossings by weighted total least squares (principal axis of the weighted scatter;
  weights: the smaller normal force of the pair). The edge is assumed straight over
  the pad (prism tools); ``rms_residual`` says how well that holds.
* The 3-D edge direction also follows from the normals alone, ``e = n_a x n_b``; its
  in-plane part is reported as ``direction_from_normals`` (independent of the fit).
* **Symmetric-tilt rule / ridge angle.** In the plane perpendicular to ``e``, with
  ``w`` the pad normal's projection and ``d`` the in-plane unit vector from ``a``
  towards ``b``, write ``n_a = (sin t_a) d + (cos t_a) w`` and
  ``n_b = -(sin t_b) d + (cos t_b) w``: ``t_a, t_b`` are the faces' tilts towards the
  edge. Then ``n_a . n_b = cos(t_a + t_b)``, so the angle between the normals is
  ``t_a + t_b`` and the interior (dihedral) angle of the ridge is
  ``ridge_angle = pi - (t_a + t_b)``; a convex ridge pressed into the pad has
  ``t_a + t_b > 0``. When the pad presses symmetrically (the paper's "symmetrical
  angles"), ``t_a = t_b = t`` and ``ridge_angle = pi - 2 t``; e.g. a hexagonal key on an
  edge: ``t = 30 deg``, ``ridge_angle = 120 deg``. ``(t_a - t_b)/2`` is the roll of the
  ridge's bisector away from the pad normal.
* **Outer contact boundary**: where the normal force crosses the contact threshold
  between a contact taxel and a valid non-contact 4-neighbour, located by linear
  interpolation of ``fn`` (sub-taxel). Its local orientation is perpendicular to the
  normal-force gradient at the inside taxel. A contact reaching the pad border is
  flagged ``truncated`` (its outline lies partly off the pad).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ._grid import grid
from .segment import Segmentation, _new

__all__ = ["SurfaceEdge", "ContactBoundary", "Edges", "find_edges"]


@dataclass(frozen=True)
class SurfaceEdge:
    """A straight boundary line between two surfaces.

    Attributes:
        surfaces: ``(a, b)`` surface labels, ``a < b``.
        point: ``(2,)`` a point on the line (weighted centroid of crossings) [m], pad x/y.
        direction: ``(2,)`` unit in-plane direction of the fitted line [-].
        angle: direction angle [rad] from the pad x axis, in ``(-pi/2, pi/2]``.
        direction_from_normals: ``(2,)`` unit in-plane part of ``n_a x n_b`` [-]
            (sign aligned with ``direction``), NaN if the normals are parallel.
        crossings: ``(m, 2)`` sub-taxel zero crossings [m] the line was fitted to.
        length: extent of the crossings along the line [m].
        rms_residual: weighted RMS distance of the crossings from the line [m].
        angle_std: standard error [rad] of ``angle`` from the scatter,
            ``sqrt((minor + (0.1 pitch)^2) / ((n - 2) major))`` (n crossings,
            weighted principal variances, a floor for the crossings' own
            uncertainty); inf with fewer than 3 crossings.
        tilt_a, tilt_b: tilts [rad] of the two normals towards the edge (see module).
        ridge_angle: interior angle [rad] between the faces, ``pi - (tilt_a + tilt_b)``.
        convex: True for a ridge (``tilt_a + tilt_b > 0``).
    """

    surfaces: tuple[int, int]
    point: np.ndarray
    direction: np.ndarray
    angle: float
    direction_from_normals: np.ndarray
    crossings: np.ndarray
    length: float
    rms_residual: float
    angle_std: float
    tilt_a: float
    tilt_b: float
    ridge_angle: float
    convex: bool


@dataclass(frozen=True)
class ContactBoundary:
    """Sub-taxel outline of the contact.

    Attributes:
        points: ``(m, 2)`` threshold crossings [m], pad x/y.
        tangent_angle: ``(m,)`` local outline direction [rad] in ``(-pi/2, pi/2]``.
        surface: ``(m,)`` int, label of the surface on the inside of each point.
        truncated: the contact reaches the pad border (outline partly off the pad).
        level: the normal-force level [N] of the outline.
    """

    points: np.ndarray
    tangent_angle: np.ndarray
    surface: np.ndarray
    truncated: bool
    level: float


@dataclass(frozen=True)
class Edges:
    """Edges of a frame: lines between surfaces and the outer boundary."""

    lines: tuple[SurfaceEdge, ...]
    boundary: ContactBoundary


def _fold(angle: float) -> float:
    """Line angle folded to ``(-pi/2, pi/2]``."""
    a = (angle + np.pi / 2) % np.pi - np.pi / 2
    return float(np.pi / 2 if a <= -np.pi / 2 + 1e-15 else a)


_Z = np.array([0.0, 0.0, 1.0])
_FLIP = np.array([-1.0, -1.0, 1.0])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (np.cross has ~15 us of overhead)."""
    return np.array(
        (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    )


_EMPTY2 = np.zeros((0, 2))


def _clip(a: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """``np.clip`` without its Python-level overhead (same values, NaN propagates)."""
    return np.minimum(np.maximum(a, lo), hi)


@lru_cache(maxsize=16)
def _tables(rows: int, cols: int, pitch: float):
    """Per-shape constants: the grid, ``(2, P)`` pair steps ``(dx, dy)`` [m], ``(3, N)``
    rows ``x, y, 1``, ``(2, N)`` inverse central-difference spans and a ``(2, 4)``
    matrix turning the right, left, down, up values into central differences."""
    g = grid(rows, cols, pitch)
    dxy = np.array((g.pair_dx, g.pair_dy))
    xy1 = np.array((g.x, g.y, np.ones_like(g.x)))
    inv_d = np.array((g.inv_dx, g.inv_dy))
    diff = np.array(((1.0, -1.0, 0.0, 0.0), (0.0, 0.0, 1.0, -1.0)))
    for a in (dxy, xy1, inv_d, diff):
        a.setflags(write=False)
    return g, dxy, xy1, inv_d, diff


def _surface_edge(seg: Segmentation, tb, a: int, b: int, sel: np.ndarray, cents):
    """Line between surfaces ``a`` and ``b`` from the neighbour pairs ``sel`` (indices)."""
    g, dxy = tb[0], tb[1]
    na = seg.normals[a].tolist()
    nb = seg.normals[b].tolist()
    # Area-mixing model: a taxel straddling the edge carries F = p((1-a) n_a + a n_b)
    # (a: its area share on face b), so r = [F.(n_a-n_b)/(1-c)] / [F.(n_a+n_b)/(1+c)]
    # = 1 - 2a exactly, c = n_a.n_b. For a neighbour pair (i on face a, j on face b) at
    # centres 0 and 1 along the pair axis, the edge lies at t = 1/2 + (r_i + r_j)/2.
    c = na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2]
    im, ip = 1.0 / max(1.0 - c, 1e-12), 1.0 / (1.0 + c)
    dmp = np.array(
        (
            ((nb[0] - na[0]) * im, (nb[1] - na[1]) * im, (na[2] - nb[2]) * im),
            (-(na[0] + nb[0]) * ip, -(na[1] + nb[1]) * ip, (na[2] + nb[2]) * ip),
        )
    )  # (2, 3) rows: d_minus, d_plus
    pi, pj = g.pair_i[sel], g.pair_j[sel]
    m = pi.size
    ft = seg.forces.reshape(-1, 3)
    fij = ft.take(np.concatenate((pi, pj)), axis=0)  # (2m, 3): pair_i, then pair_j
    pm = dmp @ fij.T  # (2, 2m)
    r = np.minimum(np.maximum(pm[0] / np.maximum(pm[1], 1e-300), -1.0), 1.0)
    sign = np.where(seg.labels.ravel()[pi] == a, 0.5, -0.5)
    t = np.minimum(np.maximum(0.5 + sign * (r[:m] + r[m:]), 0.0), 1.0)
    pts_t = g.xy.take(pi, axis=1) + t * dxy.take(sel, axis=1)  # (2, m) crossings
    fn = fij[:, 2]
    w = np.minimum(fn[:m], fn[m:])
    wsum = float(w.sum())
    if m < 2 or wsum <= 0.0:
        return None
    cx, cy = (pts_t @ w / wsum).tolist()
    d = pts_t - ((cx,), (cy,))
    (sxx, sxy), (_, syy) = ((d * w) @ d.T / wsum).tolist()
    theta = 0.5 * math.atan2(2.0 * sxy, sxx - syy)
    half = math.hypot(0.5 * (sxx - syy), sxy)
    minor = max(0.5 * (sxx + syy) - half, 0.0)
    major = 0.5 * (sxx + syy) + half
    floor = (0.1 * seg.pitch) ** 2  # crossing position uncertainty, at least 0.1 pitch
    # A scatter without extent (round-off only: one weighted crossing) has no direction.
    tiny = (1e-6 * seg.pitch) ** 2
    angle_std = (
        math.sqrt((minor + floor) / ((m - 2) * major)) if m > 2 and major > tiny else math.inf
    )
    ct, st = math.cos(theta), math.sin(theta)
    # In-plane unit vector from a's side towards b's side.
    side = (cents[b][0] - cents[a][0]) * -st + (cents[b][1] - cents[a][1]) * ct
    dab = (-st, ct) if side >= 0 else (st, -ct)
    e3 = (
        na[1] * nb[2] - na[2] * nb[1],
        na[2] * nb[0] - na[0] * nb[2],
        na[0] * nb[1] - na[1] * nb[0],
    )
    e3n = math.sqrt(e3[0] ** 2 + e3[1] ** 2 + e3[2] ** 2)
    if e3n > 1e-12:
        sgn = 1.0 if e3[0] * ct + e3[1] * st >= 0 else -1.0
        ex, ey, ez = (sgn * e3[0] / e3n, sgn * e3[1] / e3n, sgn * e3[2] / e3n)
        eh = math.hypot(ex, ey)
        e_in = np.array((ex / eh, ey / eh)) if eh > 1e-300 else np.full(2, np.nan)
        # w = unit(z - (z.e) e), d = e x w, oriented towards b.
        wx_, wy_, wz_ = -ez * ex, -ez * ey, 1.0 - ez * ez
        wn = math.sqrt(wx_ * wx_ + wy_ * wy_ + wz_ * wz_)
        wx_, wy_, wz_ = wx_ / wn, wy_ / wn, wz_ / wn
        dx_, dy_, dz_ = ey * wz_ - ez * wy_, ez * wx_ - ex * wz_, ex * wy_ - ey * wx_
        if dx_ * dab[0] + dy_ * dab[1] < 0:
            dx_, dy_, dz_ = -dx_, -dy_, -dz_
        tilt_a = math.atan2(
            na[0] * dx_ + na[1] * dy_ + na[2] * dz_, na[0] * wx_ + na[1] * wy_ + na[2] * wz_
        )
        tilt_b = math.atan2(
            -(nb[0] * dx_ + nb[1] * dy_ + nb[2] * dz_), nb[0] * wx_ + nb[1] * wy_ + nb[2] * wz_
        )
    else:
        e_in = np.full(2, np.nan)
        tilt_a = tilt_b = 0.0
    along = np.array((ct, st)) @ d
    return _new(
        SurfaceEdge,
        surfaces=(a, b),
        point=np.array((cx, cy)),
        direction=np.array((ct, st)),
        angle=_fold(theta),
        direction_from_normals=e_in,
        crossings=pts_t.T.copy(),
        length=float(along.max() - along.min()),
        rms_residual=math.sqrt(minor),
        angle_std=angle_std,
        tilt_a=tilt_a,
        tilt_b=tilt_b,
        ridge_angle=math.pi - (tilt_a + tilt_b),
        convex=tilt_a + tilt_b > 0,
    )


def _boundary(seg: Segmentation, tb) -> ContactBoundary:
    g, inv_d, diff = tb[0], tb[3], tb[4]
    contact = seg.contact_mask.ravel()
    level = seg.threshold
    fn = seg.forces.reshape(-1, 3)[:, 2]
    truncated = bool(np.count_nonzero(contact & g.border))
    ci = contact[g.pair_i]
    hit = ci != contact[g.pair_j]
    if seg.valid_mask is not None and not seg.valid_mask.all():
        valid = seg.valid_mask.ravel()
        hit &= valid[g.pair_i] & valid[g.pair_j]
    idx = hit.nonzero()[0]
    if not idx.size:
        return ContactBoundary(_EMPTY2, np.zeros(0), np.zeros(0, dtype=int), truncated, level)
    pi, pj = g.pair_i[idx], g.pair_j[idx]
    inside_i = ci[idx]
    ins = np.where(inside_i, pi, pj)
    out = np.where(inside_i, pj, pi)
    fi, fo = fn[ins], fn[out]
    t = np.minimum(np.maximum((fi - level) / np.maximum(fi - fo, 1e-300), 0.0), 1.0)
    xy_in = g.xy.take(ins, axis=1)  # (2, m) rows x, y
    pts = xy_in + t * (g.xy.take(out, axis=1) - xy_in)
    # Outline direction: perpendicular to the fn gradient (central differences).
    gxy = (diff @ fn[g.rldu.take(ins, axis=1)]) * inv_d.take(ins, axis=1)  # rows gx, gy
    ang = np.arctan2(-gxy[0], gxy[1])  # direction (-gy, gx) rotated; folded below
    ang = (ang + np.pi / 2) % np.pi - np.pi / 2
    return _new(
        ContactBoundary,
        points=pts.T.copy(),
        tangent_angle=ang,
        surface=seg.labels.ravel()[ins],
        truncated=truncated,
        level=level,
    )


def find_edges(seg: Segmentation) -> Edges:
    """Boundary lines between adjacent surfaces and the outer contact boundary.

    Args:
        seg: a :class:`~tactile_grasp.perception.segment.Segmentation`.

    Returns:
        :class:`Edges`; positions in pad-frame metres, angles in radians.
    """
    rows, cols = seg.labels.shape
    tb = _tables(rows, cols, seg.pitch)
    g = tb[0]
    lines: list[SurfaceEdge] = []
    k = seg.n_surfaces
    if k > 1:
        lab = seg.labels.ravel()
        li, lj = lab[g.pair_i], lab[g.pair_j]
        lo = np.minimum(li, lj)
        sel = ((li != lj) & (lo >= 0)).nonzero()[0]
        if sel.size:
            # Unweighted label centroids orient the tilt directions.
            s = tb[2] @ (lab == np.arange(k)[:, None]).T  # (3, k) sums of x, y, 1
            cents = (s[:2] / np.maximum(s[2], 1.0)).T.tolist()
            if k == 2:  # one possible pair of labels
                groups = [(0, 1, sel)]
            else:
                code = (lo * k + np.maximum(li, lj))[sel]
                groups = [
                    (*divmod(c, k), sel[code == c]) for c in sorted(set(code.tolist()))
                ]  # the few label pairs, in order
            for a, b, pairs in groups:
                edge = _surface_edge(seg, tb, a, b, pairs, cents)
                if edge is not None:
                    lines.append(edge)
    return Edges(lines=tuple(lines), boundary=_boundary(seg, tb))
