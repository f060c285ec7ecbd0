"""Decomposition of a 3-axis tactile vector array (paper Eqs. 5 and 6).

Conventions (CONTRIBUTING.md): a frame's ``forces[r, c] = (fx, fy, fn)`` [N], with
``fx, fy`` the tangential traction the object applies to the pad in pad x/y axes and
``fn >= 0`` the compressive normal component. As a pad-frame vector, the force on the
pad is ``(fx, fy, -fn)``. A *contact normal* points into the object, so a flat face
pressed straight onto the pad has the contact normal ``(0, 0, 1)`` (the pad's outward
normal). Where the pad conforms to a face, the force on the pad is ``-p * n``
(``p >= 0`` the normal force, ``n`` the face's contact normal) plus a frictional shear
in the face's tangent plane.

Three decompositions are offered, all vectorised over any leading shape ``(..., 3)``:

* :func:`cartesian_decomposition` -- magnitude and direction angles to the pad axes,
  paper Eq. 5: ``F_x = F cos(theta_x)``, ``F_y = F cos(theta_y)``, ``F_z = F cos(theta_z)``
  with ``F_z = fn`` (so ``theta_z = 0`` for a straight press).
* :func:`polar_decomposition` -- paper Eq. 6, ``F = F_r r_hat + F_theta theta_hat``,
  relative to a chosen radial direction ``r_hat`` (one unit vector, or one per taxel):
  ``F_r`` is the component along ``r_hat`` and ``F_theta`` the magnitude of the rest,
  whose unit direction is ``theta_hat`` (perpendicular to ``r_hat``).
* :func:`normal_tangential` -- the same idea with ``r_hat`` the contact normal of a
  surface: the compressive normal force ``p = -(F_pad . n)`` and the tangential part.

Assumptions: forces are given in the pad frame; NaN marks an invalid taxel and stays NaN
in the outputs of these element-wise functions (segmentation masks such taxels).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import as_array
from ..exceptions import InputError, ShapeError

__all__ = [
    "CartesianDecomposition",
    "PolarDecomposition",
    "NormalTangential",
    "force_on_pad",
    "contact_direction",
    "cartesian_decomposition",
    "polar_decomposition",
    "normal_tangential",
]

_TINY = 1e-15


def _forces(name: str, forces) -> np.ndarray:
    arr = as_array(name, forces, allow_nan=True)
    if arr.ndim < 1 or arr.shape[-1] != 3:
        raise ShapeError(name, arr.shape, "(..., 3)")
    return arr


def force_on_pad(forces) -> np.ndarray:
    """Pad-frame force vectors ``(fx, fy, -fn)`` [N] from frame forces ``(fx, fy, fn)``."""
    f = _forces("forces", forces)
    out = f.copy()
    out[..., 2] = -out[..., 2]
    return out


def contact_direction(forces) -> np.ndarray:
    """Unit contact-normal direction ``(-fx, -fy, fn)/|F|`` per taxel (into the object).

    For a conforming taxel without shear this equals the face's contact normal. Zero
    forces give a zero vector; NaN stays NaN.
    """
    f = _forces("forces", forces)
    v = np.stack((-f[..., 0], -f[..., 1], f[..., 2]), axis=-1)
    norm = np.sqrt(np.einsum("...i,...i->...", v, v))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(norm[..., None] > _TINY, v / np.maximum(norm, _TINY)[..., None], 0.0)


@dataclass(frozen=True)
class CartesianDecomposition:
    """Paper Eq. 5 per taxel.

    Attributes:
        magnitude: ``F = |(fx, fy, fn)|`` [N], shape ``(...)``.
        theta_x, theta_y, theta_z: angles [rad] between the force and the pad x, y axes
            and the compressive normal (``F_z = fn = F cos(theta_z)``), in ``[0, pi]``;
            NaN where the force is zero.
        fx, fy, fz: the three components [N] (``fz = fn``).
    """

    magnitude: np.ndarray
    theta_x: np.ndarray
    theta_y: np.ndarray
    theta_z: np.ndarray
    fx: np.ndarray
    fy: np.ndarray
    fz: np.ndarray


def cartesian_decomposition(forces) -> CartesianDecomposition:
    """Magnitude and direction angles of each force (paper Eq. 5).

    Args:
        forces: ``(..., 3)`` frame forces ``(fx, fy, fn)`` [N].
    """
    f = _forces("forces", forces)
    mag = np.linalg.norm(f, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cosines = f / np.where(mag > _TINY, mag, np.nan)[..., None]
    angles = np.arccos(np.clip(cosines, -1.0, 1.0))
    return CartesianDecomposition(
        magnitude=mag,
        theta_x=angles[..., 0],
        theta_y=angles[..., 1],
        theta_z=angles[..., 2],
        fx=f[..., 0].copy(),
        fy=f[..., 1].copy(),
        fz=f[..., 2].copy(),
    )


@dataclass(frozen=True)
class PolarDecomposition:
    """Paper Eq. 6 per taxel: ``F = F_r r_hat + F_theta theta_hat`` (pad-frame vectors).

    Attributes:
        f_r: signed component [N] of the frame force ``(fx, fy, fn)`` along ``r_hat``.
        f_theta: magnitude [N] (>= 0) of the component perpendicular to ``r_hat``.
        r_hat: ``(..., 3)`` radial unit vectors used.
        theta_hat: ``(..., 3)`` unit vectors of the perpendicular part (zero where
            ``f_theta`` is zero).
        angle: angle [rad] between the force and ``r_hat``, ``atan2(f_theta, f_r)``.
    """

    f_r: np.ndarray
    f_theta: np.ndarray
    r_hat: np.ndarray
    theta_hat: np.ndarray
    angle: np.ndarray


def _unit_field(name: str, value, lead_shape: tuple[int, ...]) -> np.ndarray:
    arr = as_array(name, value)
    if arr.shape[-1:] != (3,):
        raise ShapeError(name, arr.shape, "(3,) or (..., 3) matching forces")
    try:
        arr = np.broadcast_to(arr, (*lead_shape, 3))
    except ValueError as exc:
        raise ShapeError(name, arr.shape, f"(3,) or {(*lead_shape, 3)}") from exc
    norm = np.linalg.norm(arr, axis=-1)
    if np.any(np.abs(norm - 1.0) > 1e-6):
        raise InputError(name, value, "unit vectors (norm 1 within 1e-6)")
    return arr


def polar_decomposition(forces, radial) -> PolarDecomposition:
    """Split each force into a radial and an angular part (paper Eq. 6).

    The decomposition is applied to the frame force vector ``(fx, fy, fn)``, i.e. the
    force on the pad with its normal axis flipped so that a straight press points along
    ``+z``. ``radial`` is expressed in those same flipped axes: for a surface's contact
    normal ``n`` (pad frame, into the object), ``radial = (-n_x, -n_y, n_z)`` makes
    ``f_r`` the compressive normal force on that surface and ``f_theta`` its shear (the
    paper's choice for edge recognition). Passing ``n`` itself is wrong on any tilted
    face (a face tilted by t reads ``f_r = p cos 2t`` without shear: half at 30 deg);
    :func:`normal_tangential` takes ``n`` directly.

    Args:
        forces: ``(..., 3)`` frame forces [N].
        radial: unit radial direction ``(3,)`` or one per taxel ``(..., 3)`` [-],
            expressed like the forces (pad x, y and compressive normal, so a contact
            normal's x and y change sign).
    """
    f = _forces("forces", forces)
    r_hat = _unit_field("radial", radial, f.shape[:-1])
    f_r = np.einsum("...i,...i->...", f, r_hat)
    perp = f - f_r[..., None] * r_hat
    f_theta = np.linalg.norm(perp, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        theta_hat = np.where(
            f_theta[..., None] > _TINY, perp / np.maximum(f_theta, _TINY)[..., None], 0.0
        )
    return PolarDecomposition(
        f_r=f_r,
        f_theta=f_theta,
        r_hat=np.array(r_hat),
        theta_hat=theta_hat,
        angle=np.arctan2(f_theta, f_r),
    )


@dataclass(frozen=True)
class NormalTangential:
    """Forces split relative to a surface's contact normal ``n`` (into the object).

    Attributes:
        normal_force: compressive normal force ``p = -(F_pad . n)`` [N] (>= 0 when the
            surface pushes on the pad).
        tangential: ``(..., 3)`` tangential part of the force on the pad,
            ``F_pad + p n`` [N], a pad-frame vector perpendicular to ``n``.
        tangential_magnitude: ``|tangential|`` [N].
    """

    normal_force: np.ndarray
    tangential: np.ndarray
    tangential_magnitude: np.ndarray


def normal_tangential(forces, normal) -> NormalTangential:
    """Normal and tangential components relative to a contact normal.

    With the force on the pad ``F_pad = (fx, fy, -fn)`` and a contact normal ``n``
    pointing into the object, ``F_pad = -p n + t`` with ``t . n = 0``.

    Args:
        forces: ``(..., 3)`` frame forces ``(fx, fy, fn)`` [N].
        normal: unit contact normal(s) ``(3,)`` or ``(..., 3)`` in the pad frame [-].
    """
    f_pad = force_on_pad(forces)
    n = _unit_field("normal", normal, f_pad.shape[:-1])
    p = -np.einsum("...i,...i->...", f_pad, n)
    t = f_pad + p[..., None] * n
    return NormalTangential(
        normal_force=p, tangential=t, tangential_magnitude=np.linalg.norm(t, axis=-1)
    )
