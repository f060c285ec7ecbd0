"""Grasp quality: Ferrari-Canny L1 epsilon and the grasp wrench space volume.

Model
-----
* The L1 grasp wrench space (GWS) is ``conv{0, w_j}`` of the primitive wrenches
  (:func:`tactile_grasp.grasp.primitive_wrenches`): every wrench the contacts can apply
  with a total normal force of at most 1 N, torques divided by ``torque_scale`` [m].
* Ferrari-Canny epsilon (Ferrari & Canny, ICRA 1992) is the radius of the largest
  origin-centred ball inside that hull, i.e. the smallest distance from the origin to a
  hull facet: ``eps = min_facets b_f`` for facets ``a_f . w <= b_f``, ``|a_f| = 1``.
  Units: N of wrench per N of total normal force (dimensionless). ``eps = 0`` when the
  origin is not strictly inside the hull; with the default ``"pure_torque"`` primitives
  of soft contacts that can still be a grasp no admissible forces hold
  (:mod:`~tactile_grasp.grasp.closure`), so :attr:`GraspQuality.in_force_closure` is
  judged on the ``"normal_bound"`` hull.
* The hull comes from qhull (``scipy.spatial.ConvexHull``). Degenerate point sets
  (fewer than ``d + 1`` affinely independent wrenches, e.g. two point contacts, whose
  wrenches span 5 of 6 dimensions) give ``eps = 0``, ``volume = 0`` and
  ``degenerate=True``; no qhull error escapes.
* Invariance: a rotation of the whole grasp about the COG rotates the GWS by the
  isometry ``diag(R, R)``, so eps and the volume do not change, up to the orientation
  of the pyramids in the tangent plane, which follows the reproducible tangent basis
  (exact when the basis turns with the grasp, e.g. normals in the xy plane rotated
  about z; otherwise within the pyramid's discretisation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from tactile_grasp.contact.friction import check_n_edges

from .contact import check_contacts
from .matrix import check_torque_scale, primitive_wrenches, wrench_dim

__all__ = [
    "GraspQuality",
    "WrenchHull",
    "wrench_hull",
    "grasp_quality",
    "ferrari_canny",
    "wrench_space_volume",
]

_RANK_RTOL = 1e-9
_INTERIOR_TOL = 1e-12


@dataclass(frozen=True, eq=False)
class WrenchHull:
    """Facets of the L1 grasp wrench space ``conv{0, w_j}``.

    Attributes:
        primitives: (n, d) primitive wrenches (torques / torque_scale).
        normals: (n_facets, d) unit outward facet normals ``a_f`` (empty if degenerate).
        offsets: (n_facets,) ``b_f`` with ``a_f . w <= b_f`` inside (>= 0).
        volume: hull volume in scaled wrench units ``N^d`` per ``N^d`` (0 if degenerate).
        degenerate: the primitives span fewer than ``d`` dimensions.
        torque_scale: ``s`` [m] used for the torques.
    """

    primitives: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray
    volume: float
    degenerate: bool
    torque_scale: float

    @property
    def epsilon(self) -> float:
        """Ferrari-Canny epsilon: ``min b_f`` when the origin is strictly inside, else 0."""
        if self.degenerate or self.offsets.size == 0:
            return 0.0
        b = float(np.min(self.offsets))
        return b if b > _INTERIOR_TOL else 0.0


@dataclass(frozen=True, eq=False)
class GraspQuality:
    """Quality of a grasp.

    Attributes:
        epsilon: Ferrari-Canny L1 epsilon (dimensionless; N per N of normal force).
        volume: GWS volume (scaled wrench units; 0 if degenerate).
        in_force_closure: whether the grasp is in force closure: the origin strictly
            inside the ``"normal_bound"`` GWS, whatever ``soft_primitives`` the epsilon
            and volume use, so it agrees with :func:`~tactile_grasp.grasp.force_closure`
            (a ``"pure_torque"`` epsilon can be positive for three or more soft
            contacts that no admissible forces hold: :mod:`~tactile_grasp.grasp.closure`).
        degenerate: the primitive wrenches span fewer than ``d`` dimensions.
        weakest_direction: unit direction (d,) in scaled wrench space of the nearest
            facet, along which the grasp applies the least wrench (None if degenerate).
        n_edges: pyramid edges per contact.
        torque_scale: ``s`` [m].
    """

    epsilon: float
    volume: float
    in_force_closure: bool
    degenerate: bool
    weakest_direction: np.ndarray | None
    n_edges: int
    torque_scale: float


def wrench_hull(
    contacts,
    n_edges: int = 8,
    torque_scale: float = 1.0,
    soft_primitives: str = "pure_torque",
) -> WrenchHull:
    """Facets of the L1 grasp wrench space (see the module docstring).

    Args:
        contacts: sequence of :class:`~tactile_grasp.grasp.Contact`.
        n_edges: pyramid edges per contact (>= 3).
        torque_scale: length dividing the torques [m], in (0, 1].
        soft_primitives: ``"normal_bound"`` or ``"pure_torque"``.
    """
    cs = check_contacts(contacts)
    m = check_n_edges(n_edges)
    s = check_torque_scale(torque_scale)
    d = wrench_dim(cs)
    w = primitive_wrenches(cs, m, s, soft_primitives)
    pts = np.vstack([np.zeros((1, d)), w])
    empty = WrenchHull(w, np.zeros((0, d)), np.zeros(0), 0.0, True, s)
    centred = pts - pts.mean(axis=0)
    sv = np.linalg.svd(centred, compute_uv=False)
    if sv.size < d or np.sum(sv > _RANK_RTOL * max(sv[0], 1e-300)) < d:
        return empty
    try:
        hull = ConvexHull(pts)
    except (QhullError, ValueError):
        return empty
    eq = hull.equations
    return WrenchHull(w, eq[:, :-1].copy(), -eq[:, -1].copy(), float(hull.volume), False, s)


def grasp_quality(
    contacts,
    n_edges: int = 8,
    torque_scale: float = 1.0,
    soft_primitives: str = "pure_torque",
) -> GraspQuality:
    """Ferrari-Canny epsilon, GWS volume and closure (one qhull call; a second, on the
    normal-bound primitives, for soft contacts with a pure-torque epsilon > 0).

    Args:
        contacts: sequence of :class:`~tactile_grasp.grasp.Contact`.
        n_edges: pyramid edges per contact (>= 3; planar cones are exact).
        torque_scale: length dividing the torques [m], in (0, 1], e.g. the object's radius.
        soft_primitives: ``"normal_bound"`` or ``"pure_torque"``: the primitives of
            the epsilon and the volume (``in_force_closure`` is the normal-bound test).
    """
    h = wrench_hull(contacts, n_edges, torque_scale, soft_primitives)
    eps = h.epsilon
    closed = eps > 0.0
    if closed and soft_primitives == "pure_torque":
        # the pure-torque set adds torsion without normal force: closure is judged
        # on the forces the contacts can apply (one more hull, soft contacts only)
        cs = check_contacts(contacts)
        if any(c.model == "soft" for c in cs):
            closed = wrench_hull(cs, n_edges, torque_scale, "normal_bound").epsilon > 0.0
    direction = None
    if not h.degenerate and h.offsets.size:
        direction = h.normals[int(np.argmin(h.offsets))].copy()
    return GraspQuality(
        epsilon=eps,
        volume=h.volume,
        in_force_closure=bool(closed),
        degenerate=h.degenerate,
        weakest_direction=direction,
        n_edges=int(n_edges),
        torque_scale=h.torque_scale,
    )


def ferrari_canny(
    contacts,
    n_edges: int = 8,
    torque_scale: float = 1.0,
    soft_primitives: str = "pure_torque",
) -> float:
    """Ferrari-Canny L1 quality epsilon (0 when the hull of the primitive wrenches does
    not hold the origin inside, or is degenerate).

    Args:
        contacts: sequence of :class:`~tactile_grasp.grasp.Contact`.
        n_edges: pyramid edges per contact (>= 3; planar cones are exact).
        torque_scale: length dividing the torques [m], in (0, 1].
        soft_primitives: ``"pure_torque"`` (default: the quality convention of
            Ferrari-Canny and Dex-Net, a soft contact's torsion its own unit of
            effort) or ``"normal_bound"`` (torsion needs normal force, as in the force
            QP and :func:`~tactile_grasp.grasp.force_closure`). With three or more soft
            contacts the pure-torque epsilon can be positive for a grasp that is not in
            force closure (:mod:`tactile_grasp.grasp.closure`); the normal-bound one is
            positive exactly when the grasp is.

    Returns:
        epsilon, N of wrench per N of total normal force (dimensionless).
    """
    return grasp_quality(contacts, n_edges, torque_scale, soft_primitives).epsilon


def wrench_space_volume(
    contacts,
    n_edges: int = 8,
    torque_scale: float = 1.0,
    soft_primitives: str = "pure_torque",
) -> float:
    """Volume of the L1 grasp wrench space ``conv{0, w_j}`` (0 when degenerate).

    Args:
        contacts: sequence of :class:`~tactile_grasp.grasp.Contact`.
        n_edges: pyramid edges per contact (>= 3).
        torque_scale: length dividing the torques [m], in (0, 1].
        soft_primitives: ``"normal_bound"`` or ``"pure_torque"``.

    Returns:
        volume in scaled wrench units (N^d per N^d of normal force, dimensionless).
    """
    return wrench_hull(contacts, n_edges, torque_scale, soft_primitives).volume
