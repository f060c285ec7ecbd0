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
* **A line split's edge.** A segmentation split along a fitted line
  (``Segmentation.line``: the pipeline's ridge and valley splits, fitted by the
  line-profile models to every taxel near the line) reports that line for the edge
  between its two surfaces: its angle, direction and the crossings' centroid projected
  onto it; ``crossings``, ``length``, ``rms_residual`` (about the crossings' own line)
  and ``angle_std`` stay the crossings'. Hex-key edges of ``eval perception``
  (seeds 1 / 2 / 3, 260 frames): line angle error 0.065 deg median (p95 0.24) against
  0.32 deg (p95 1.15) for the crossings' fit, whose border pairs see the rounded rim.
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

Implementation (speed, issue 5): the passes over the neighbour pairs are the numba
kernels of :mod:`._edge_kernels` (the lines between surfaces and the outline, one call
a frame); Python keeps the per-shape tables and builds the result records (the
arrays of a line are views of the kernel's per-frame outputs). The results equal those
of the former numpy formulation bit for bit but for ~1 ulp where libm's
``hypot``/``atan2`` differ from CPython's and numpy's and in the extent along a line
(a plain loop for numpy's 2-vector product); after the cancellation in the minor
principal variance that is at most ~1e-13 relative in ``rms_residual`` and
``angle_std``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .._jit import fold_line
from . import _edge_kernels as _k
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
        tangent_angle: ``(m,)`` local outline direction [rad] in ``[-pi/2, pi/2)`` (a line angle).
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


@lru_cache(maxsize=16)
def _tables(rows: int, cols: int, pitch: float):
    """Per-shape constants: the ``(2, N)`` taxel centres [m], the ``(P, 2)``
    4-neighbour pairs (grid order), the ``(4, N)`` clamped right, left, down and up
    neighbours and an all-valid mask."""
    g = grid(rows, cols, pitch)
    pairs = np.stack((g.pair_i, g.pair_j), axis=1)
    valid = np.ones((rows, cols), dtype=bool)
    for a in (pairs, valid):
        a.setflags(write=False)
    return g.xy, pairs, g.rldu, valid


def _lines(values: np.ndarray, crossings: np.ndarray, line=None) -> tuple[SurfaceEdge, ...]:
    """The :class:`SurfaceEdge` records of :func:`._edge_kernels.surface_lines`'s rows
    (columns :data:`._edge_kernels.LINE_FIELDS`); their arrays are views of ``values``
    and ``crossings``. ``line``: a line split's ``(angle, lateral)``, reported for the
    edge between surfaces 0 and 1 (module docstring)."""
    if not len(values):
        return ()
    lines = []
    for i, fields in enumerate(values.tolist()):
        a, b, lo, hi, _, _, _, _, angle, _, _, length, rms, angle_std, tilt_a, tilt_b, ridge = (
            fields
        )
        v = values[i]
        point, direction = v[4:6], v[6:8]
        if line is not None and (a, b) == (0.0, 1.0):
            point, direction, angle = _split_line(line, point, direction)
        lines.append(
            _new(
                SurfaceEdge,
                surfaces=(int(a), int(b)),
                point=point,
                direction=direction,
                angle=angle,
                direction_from_normals=v[9:11],
                crossings=crossings[int(lo) : int(hi)],
                length=length,
                rms_residual=rms,
                angle_std=angle_std,
                tilt_a=tilt_a,
                tilt_b=tilt_b,
                ridge_angle=ridge,
                convex=tilt_a + tilt_b > 0,
            )
        )
    return tuple(lines)


def _split_line(line, point, direction):
    """``(point, direction, angle)`` of a line split's line ``(angle, lateral)``: the
    crossings' centroid ``point`` projected onto it, its unit direction turned to agree
    with the crossings' ``direction`` (so ``direction_from_normals`` stays aligned), and
    its angle in ``(-pi/2, pi/2]``."""
    th, lat = line
    c, s = math.cos(th), math.sin(th)
    px, py = float(point[0]), float(point[1])
    off = -s * px + c * py - lat  # signed distance of the centroid from the line
    p = np.array([px + s * off, py - c * off])
    if c * float(direction[0]) + s * float(direction[1]) < 0.0:
        c, s = -c, -s
    return p, np.array([c, s]), fold_line(th)


def find_edges(seg: Segmentation) -> Edges:
    """Boundary lines between adjacent surfaces and the outer contact boundary.

    Args:
        seg: a :class:`~tactile_grasp.perception.segment.Segmentation`.

    Returns:
        :class:`Edges`; positions in pad-frame metres, angles in radians.
    """
    labels, forces, level = seg.labels, seg.forces, seg.threshold
    xy, pairs, rldu, all_valid = _tables(*labels.shape, seg.pitch)
    valid = all_valid if seg.valid_mask is None else seg.valid_mask
    contact = seg.contact_mask
    if seg.n_surfaces > 1:
        values, crossings, truncated, points, angle, surface = _k.frame_edges(
            forces, labels, seg.normals, contact, valid, xy, pairs,
            rldu, seg.n_surfaces, seg.pitch, level,
        )  # fmt: skip
        lines = _lines(values, crossings, seg.line)
    else:
        lines = ()
        truncated, points, angle, surface = _k.contact_boundary(
            forces, contact, valid, labels, xy, pairs, rldu, level
        )
    boundary = _new(
        ContactBoundary,
        points=points,
        tangent_angle=angle,
        surface=surface,
        truncated=truncated,
        level=level,
    )
    return _new(Edges, lines=lines, boundary=boundary)
