"""Coulomb friction cones for point and soft-finger contacts.

Model and assumptions
---------------------
* Isotropic Coulomb friction with coefficient ``mu`` (dimensionless, ``mu > 0``):
  a contact force ``f`` [N] is admissible when ``||f_t|| <= mu * f_n`` with
  ``f_n = n . f >= 0`` and ``f_t = f - f_n n``. ``n`` is the unit contact normal
  pointing **into the object** (the direction the finger pushes).
* The exact cone is a second-order cone. The linearised cone is the *inner* pyramid
  with ``m`` edges ``e_k = n + mu (cos th_k t1 + sin th_k t2)``, ``th_k = 2 pi k / m``:
  the edges lie on the true cone, so the pyramid is inside it, and its facets sit at
  ``mu cos(pi/m)`` from the axis (per unit normal force).
* Tangent basis (reproducible): ``t1 = unit(e x n)`` where ``e`` is the first
  coordinate axis (x, y, z order) with the smallest ``|n . e|``; ``t2 = n x t1``.
  Where the rule switches axes (``|n_x| = |n_y|``, ...) the pyramid turns about ``n``
  at once, so a force QP's normal forces can jump there by up to ``1/cos(pi/m) - 1``
  (8.2 % at ``m = 8``; an antipodal pinch along ``n = (0.3, 0.3 +/- 1e-9, 0.905)``
  with its load across the axis needs 2.072 or 2.000 N, 3.6 %). Smooth in the normal
  elsewhere; the error is on the safe side (the pyramid is inside the cone).
  In the plane (2-D normals), the tangent is ``t = (-n_y, n_x)`` and the "pyramid" is
  the exact 2-D cone with the two edges ``n +/- mu t``.
* Soft-finger contact: torsional friction about the normal, ``|M| <= gamma f_n``. For
  a Hertz patch of radius ``a`` [m] with uniform friction, integrating the Hertz
  pressure ``p(r) ~ sqrt(1 - r^2/a^2)`` times ``mu r`` over the patch gives
  ``gamma = (3 pi / 16) mu a`` [m] (Johnson, *Contact Mechanics*, 1985, Sec. 5.9).
  Tangential and torsional friction are limited independently (``||f_t|| <= mu
  f_n`` and ``|M| <= gamma f_n``: a "box" limit surface, the soft-finger model of
  Murray, Li & Sastry). It is not conservative where a contact slides and twists near
  both limits at once: the real limit surface of a pressure patch is close to the
  ellipsoid ``(||f_t|| / mu)^2 + (M / gamma)^2 <= f_n^2`` (Howe & Cutkosky 1996), which
  needs up to ``sqrt(2)`` times the normal force of the box at the corner (a soft pinch
  holding its weight with the torsion at 83 % of its limit: 2.57 N per pad against
  the box's 1.96 N). Grip safety factors must cover that.

References: Mason & Salisbury (1985); Murray, Li & Sastry, *A Mathematical
Introduction to Robotic Manipulation* (1994), Ch. 5.
"""

from __future__ import annotations

import math

import numpy as np

from tactile_grasp._checks import MAX_PATCH_RADIUS, as_array, check_patch_radius, check_positive
from tactile_grasp.exceptions import InputError, OutOfRangeError, ShapeError

__all__ = [
    "torsion_coefficient",
    "check_torsion_coefficient",
    "check_mu",
    "check_n_edges",
    "tangent_basis",
    "planar_tangent",
    "pyramid_edges",
    "pyramid_facets",
    "cone_margin",
    "pyramid_margin",
    "in_friction_cone",
    "in_friction_pyramid",
]

_UNIT_TOL = 1e-6


#: largest friction coefficient taken [-] (soft elastomers on smooth tools reach 1-2;
#: more is a percentage or another unit)
MAX_MU = 5.0


def check_mu(mu) -> float:
    """``mu`` as a float in (0, :data:`MAX_MU`] (dimensionless friction coefficient; a
    bool is refused, and so is a percentage: ``mu=50`` made a 50-fold cone)."""
    if isinstance(mu, (bool, np.bool_)):
        raise InputError("mu", mu, "a friction coefficient > 0 (a number, not a bool)")
    mu = check_positive("mu", mu)
    if mu > MAX_MU:
        raise OutOfRangeError(
            "mu", mu, f"a friction coefficient up to {MAX_MU:g} (a plain number)", "a percentage?"
        )
    return mu


def check_n_edges(n_edges) -> int:
    """``n_edges`` as an int >= 3 (number of pyramid edges)."""
    if isinstance(n_edges, bool) or not isinstance(n_edges, (int, np.integer)):
        raise InputError("n_edges", n_edges, "an integer >= 3")
    if n_edges < 3:
        raise InputError("n_edges", n_edges, "an integer >= 3", "a pyramid needs 3 edges")
    return int(n_edges)


def _unit_normal(normal, name: str = "normal") -> np.ndarray:
    n = as_array(name, normal)
    if n.ndim != 1 or n.shape[0] not in (2, 3):
        raise ShapeError(name, n.shape, "(3,) or (2,)")
    norm = float(np.linalg.norm(n))
    if abs(norm - 1.0) > _UNIT_TOL:
        raise InputError(
            name, normal, f"a unit vector (norm 1 within {_UNIT_TOL:g})", f"norm is {norm:.6g}"
        )
    return n / norm


def torsion_coefficient(mu, patch_radius) -> float:
    """Soft-finger torsion coefficient ``gamma = (3 pi / 16) mu a`` [m].

    Args:
        mu: friction coefficient (dimensionless, > 0).
        patch_radius: contact patch radius ``a`` [m] in [0, ``MAX_PATCH_RADIUS`` =
            0.05 m], e.g. the Hertz radius or the radius measured from the taxels (a
            fingertip's patch is a few mm; 5 for 5 mm is refused).

    Returns:
        ``gamma`` [m] such that the largest torsional friction moment is
        ``gamma * f_n`` [N m].
    """
    mu = check_mu(mu)
    a = check_patch_radius("patch_radius", patch_radius, allow_zero=True)
    return 3.0 * math.pi / 16.0 * mu * a


def check_torsion_coefficient(gamma, mu: float, name: str = "torsion_coefficient") -> float:
    """A soft-finger torsion coefficient ``gamma`` [m] in (0, ``mu * MAX_PATCH_RADIUS``].

    The torsional moment of a patch of radius ``a`` is ``int mu p r dA <= mu a int p dA``
    (equality when the whole load sits on the rim), so ``gamma <= mu a`` for any
    pressure distribution (Hertz: ``(3 pi/16) mu a``, uniform: ``(2/3) mu a``); with the
    fingertip bound ``a <= MAX_PATCH_RADIUS`` (0.05 m) that is ``gamma <= 0.05 mu`` m.
    A larger ``gamma`` is a length in mm (2 for 2 mm), and would let the force QP hold
    a torsion with a fraction of the grip it needs.

    Args:
        gamma: the torsion coefficient [m].
        mu: the contact's friction coefficient (> 0, checked).
        name: argument name in the error.
    """
    mu = check_mu(mu)
    out = check_positive(name, gamma, "m")
    bound = mu * MAX_PATCH_RADIUS
    if out > bound:
        raise OutOfRangeError(
            name,
            gamma,
            f"a torsion coefficient in m of at most mu * {MAX_PATCH_RADIUS:g} m = {bound:.3g} m "
            f"(mu = {mu:g}; a fingertip patch of radius <= {MAX_PATCH_RADIUS:g} m)",
            "a length in mm typed as m?",
        )
    return out


def tangent_basis(normal) -> tuple[np.ndarray, np.ndarray]:
    """Reproducible tangent basis ``(t1, t2)`` of a unit 3-D normal.

    ``t1 = unit(e x n)`` with ``e`` the first coordinate axis (x, y, z order) with the
    smallest ``|n . e|``; ``t2 = n x t1``. ``(t1, t2, n)`` is right-handed.

    Args:
        normal: unit normal (3,) (dimensionless).
    """
    n = _unit_normal(normal)
    if n.shape != (3,):
        raise ShapeError("normal", n.shape, "(3,)")
    e = np.zeros(3)
    e[int(np.argmin(np.abs(n)))] = 1.0
    t1 = np.cross(e, n)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n, t1)
    return t1, t2


def planar_tangent(normal) -> np.ndarray:
    """Tangent ``t = (-n_y, n_x)`` of a unit 2-D normal (``n`` rotated by +90 deg)."""
    n = _unit_normal(normal)
    if n.shape != (2,):
        raise ShapeError("normal", n.shape, "(2,)")
    return np.array([-n[1], n[0]])


def pyramid_edges(normal, mu, n_edges: int = 8) -> np.ndarray:
    """Edges of the inner friction pyramid, per unit normal force.

    Args:
        normal: unit normal into the object, (3,) or (2,).
        mu: friction coefficient (> 0).
        n_edges: number of edges ``m`` (>= 3); not used in 2-D (two exact
            edges), but checked there too.

    Returns:
        (m, 3) array ``e_k = n + mu (cos th_k t1 + sin th_k t2)``, ``th_k = 2 pi k/m``
        (normal component 1, norm ``sqrt(1 + mu^2)``); in 2-D a (2, 2) array
        ``[n + mu t, n - mu t]``.
    """
    n = _unit_normal(normal)
    mu = check_mu(mu)
    m = check_n_edges(n_edges)
    if n.shape == (2,):
        t = planar_tangent(n)
        return np.stack([n + mu * t, n - mu * t])
    t1, t2 = tangent_basis(n)
    th = 2.0 * np.pi * np.arange(m) / m
    return n[None, :] + mu * (np.cos(th)[:, None] * t1[None, :] + np.sin(th)[:, None] * t2)


def pyramid_facets(normal, mu, n_edges: int = 8) -> np.ndarray:
    """Inward facet normals ``a_k`` of the inner pyramid: ``f`` inside iff ``a_k . f >= 0``.

    ``a_k = mu cos(pi/m) n - (cos ph_k t1 + sin ph_k t2)`` with ``ph_k = th_k + pi/m``
    (the facet between edges ``k`` and ``k+1``); ``a_k . f`` [N] is the tangential
    force the contact can still take along ``+(cos ph_k t1 + sin ph_k t2)`` before
    it reaches that facet (pushing that way lowers it). In 2-D the two rows are ``mu n -/+ t``.

    Args:
        normal: unit normal into the object, (3,) or (2,).
        mu: friction coefficient (> 0).
        n_edges: number of edges (>= 3); not used in 2-D (checked there too).

    Returns:
        (m, 3) array (3-D) or (2, 2) array (2-D).
    """
    n = _unit_normal(normal)
    mu = check_mu(mu)
    m = check_n_edges(n_edges)
    if n.shape == (2,):
        t = planar_tangent(n)
        return np.stack([mu * n - t, mu * n + t])
    t1, t2 = tangent_basis(n)
    ph = 2.0 * np.pi * np.arange(m) / m + np.pi / m
    c = np.cos(ph)[:, None] * t1[None, :] + np.sin(ph)[:, None] * t2[None, :]
    return mu * math.cos(math.pi / m) * n[None, :] - c


def _split(force, normal) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n = _unit_normal(normal)
    f = as_array("force", force)
    if f.shape[-1:] != n.shape:
        raise ShapeError("force", f.shape, f"(..., {n.shape[0]})")
    fn = f @ n
    ft = f - fn[..., None] * n
    return n, fn, ft


def cone_margin(force, normal, mu) -> np.ndarray | float:
    """Exact-cone friction margin ``mu f_n - ||f_t||`` [N] (>= 0 inside the cone).

    Args:
        force: contact force(s) on the object [N], (..., 3) or (..., 2).
        normal: unit normal into the object.
        mu: friction coefficient (> 0).
    """
    mu = check_mu(mu)
    _, fn, ft = _split(force, normal)
    out = mu * fn - np.linalg.norm(ft, axis=-1)
    return float(out) if np.ndim(out) == 0 else out


def pyramid_margin(force, normal, mu, n_edges: int = 8) -> np.ndarray | float:
    """Smallest facet margin ``min_k a_k . f`` [N] of the inner pyramid (>= 0 inside).

    Args:
        force: contact force(s) on the object [N], (..., 3) or (..., 2).
        normal: unit normal into the object.
        mu: friction coefficient (> 0).
        n_edges: number of pyramid edges (>= 3).
    """
    a = pyramid_facets(normal, mu, n_edges)
    f = as_array("force", force)
    if f.shape[-1:] != a.shape[1:]:
        raise ShapeError("force", f.shape, f"(..., {a.shape[1]})")
    out = np.min(f @ a.T, axis=-1)
    return float(out) if np.ndim(out) == 0 else out


def in_friction_cone(force, normal, mu, tol: float = 1e-9) -> bool | np.ndarray:
    """Whether ``force`` [N] lies in the exact cone (margin >= -tol [N])."""
    out = np.asarray(cone_margin(force, normal, mu)) >= -tol
    return bool(out) if out.ndim == 0 else out


def in_friction_pyramid(force, normal, mu, n_edges: int = 8, tol: float = 1e-9):
    """Whether ``force`` [N] lies in the inner pyramid (facet margin >= -tol [N])."""
    out = np.asarray(pyramid_margin(force, normal, mu, n_edges)) >= -tol
    return bool(out) if out.ndim == 0 else out
