"""Analytic vector arrays for testing and benchmarking the perception pipeline.

An independent, deliberately simple contact model (not the project's sensor simulator):

* The rigid object's lower surface above the pad is the upper envelope of planes
  ``z = a x + b y + c`` [m] (a convex piecewise-planar body: a flat face, a ridge, a
  pyramid...). Face ``k``'s contact normal (into the object) is ``(-a, -b, 1)/norm``.
* Pressed ``depth`` [m] into a Winkler foundation of stiffness ``stiffness`` [Pa/m]:
  pressure ``q = stiffness * max(0, depth - z)`` [Pa], optionally limited to a disc
  footprint (a button cap) of radius ``footprint_radius`` [m].
* The force on the pad per unit area is ``-q n_k`` plus a shear in the pad plane:
  ``q * (shear_ratio + torsion_rate * (z_hat x r)) + shear_traction``, capped at
  ``mu q`` (slip); the shear's direction is that of the traction the object applies to
  the pad.
  A pure torsion swirl about the pad origin sums to zero on a symmetric patch.
* Each taxel integrates ``supersample**2`` sub-points of its area; the face id of a
  taxel is the face covering most of its loaded sub-points.
* Optional Gaussian noise of standard deviation ``noise`` [N] on every component.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import as_array, check_nonnegative, check_pitch

__all__ = ["SyntheticFrame", "synthetic_frame", "ridge_planes"]


@dataclass(frozen=True)
class SyntheticFrame:
    """A synthetic frame with its ground truth.

    Attributes:
        forces: ``(rows, cols, 3)`` frame forces ``(fx, fy, fn)`` [N].
        face_id: ``(rows, cols)`` int, majority face per taxel, ``-1`` off-contact.
        normals: ``(n_faces, 3)`` unit contact normals [-] (pad frame, into the object).
        pitch: taxel pitch [m].
    """

    forces: np.ndarray
    face_id: np.ndarray
    normals: np.ndarray
    pitch: float


def ridge_planes(angle: float, tilt_a: float, tilt_b: float, offset: float = 0.0) -> np.ndarray:
    """Two planes meeting at a ridge line through the pad.

    Args:
        angle: in-plane direction of the ridge line [rad] from the pad x axis.
        tilt_a, tilt_b: tilts [rad] of the two faces' normals from the pad normal, in
            the plane perpendicular to the ridge (face ``a`` lies on the side of
            ``d = (-sin(angle), cos(angle))`` negative).
        offset: signed distance [m] of the ridge line from the pad origin along ``d``.

    Returns:
        ``(2, 3)`` plane coefficients ``(a, b, c)`` with ``z = a x + b y + c``.
    """
    d = np.array([-np.sin(angle), np.cos(angle)])
    # z = -tan(tilt_a) (s - offset) on s < offset, z = tan(tilt_b) (s - offset) beyond.
    ga, gb = -np.tan(tilt_a), np.tan(tilt_b)
    return np.array([[ga * d[0], ga * d[1], -ga * offset], [gb * d[0], gb * d[1], -gb * offset]])


def synthetic_frame(
    planes,
    *,
    rows: int = 16,
    cols: int = 16,
    pitch: float = 1.25e-3,
    depth: float = 0.3e-3,
    stiffness: float = 2.0e9,
    footprint_radius: float | None = None,
    footprint_centre=(0.0, 0.0),
    footprint_axes=None,
    footprint_angle: float = 0.0,
    shear_ratio=(0.0, 0.0),
    shear_traction=(0.0, 0.0),
    torsion_rate: float = 0.0,
    mu: float = 0.6,
    noise: float = 0.0,
    seed: int = 0,
    supersample: int = 6,
) -> SyntheticFrame:
    """Forces of a piecewise-planar rigid body pressed into a Winkler pad.

    Args:
        planes: ``(n_faces, 3)`` plane coefficients ``(a [-], b [-], c [m])``.
        rows, cols: taxel counts [-].
        pitch: taxel pitch [m].
        depth: indentation of the lowest point [m] (planes are shifted so that the
            envelope's minimum over the pad is 0).
        stiffness: Winkler foundation modulus [Pa/m].
        footprint_radius: radius [m] of a disc footprint limiting the contact, or None.
        footprint_centre: centre ``(x, y)`` [m] of the footprint.
        footprint_axes: semi-axes ``(a, b)`` [m] of an elliptical footprint instead of
            the disc (``a`` along ``footprint_angle``), or None.
        footprint_angle: direction [rad] of the ellipse's ``a`` axis from pad x.
        shear_ratio: uniform shear per unit pressure ``(sx, sy)`` [-] in pad axes.
        shear_traction: uniform stick traction ``(qx, qy)`` [Pa] on the loaded area (a
            brush model's response to a tangential load), capped at ``mu q``.
        torsion_rate: swirl shear per unit pressure and distance [1/m] about the origin.
        mu: friction coefficient [-] capping the shear at ``mu * q``.
        noise: standard deviation [N] of additive Gaussian noise per component.
        seed: seed of the noise.
        supersample: sub-points per taxel side [-].
    """
    pl = as_array("planes", planes, (None, 3))
    pitch = check_pitch("pitch", pitch)
    check_nonnegative("depth", depth, "m")
    check_nonnegative("noise", noise, "N")
    m = int(supersample)
    h = pitch / m
    xs = (np.arange(cols * m) + 0.5) * h - cols * pitch / 2
    ys = (np.arange(rows * m) + 0.5) * h - rows * pitch / 2
    x, y = np.meshgrid(xs, ys)
    z_all = pl[:, 0, None, None] * x + pl[:, 1, None, None] * y + pl[:, 2, None, None]
    face = np.argmax(z_all, axis=0)
    z = np.max(z_all, axis=0)
    z = z - z.min()
    q = stiffness * np.clip(depth - z, 0.0, None)
    if footprint_axes is not None:
        ca, sa = np.cos(footprint_angle), np.sin(footprint_angle)
        xr, yr = x - footprint_centre[0], y - footprint_centre[1]
        ua, ub = xr * ca + yr * sa, -xr * sa + yr * ca
        inside = (ua / footprint_axes[0]) ** 2 + (ub / footprint_axes[1]) ** 2 <= 1.0
        q = np.where(inside, q, 0.0)
    elif footprint_radius is not None:
        r2 = (x - footprint_centre[0]) ** 2 + (y - footprint_centre[1]) ** 2
        q = np.where(r2 <= footprint_radius**2, q, 0.0)
    normals = np.stack((-pl[:, 0], -pl[:, 1], np.ones(len(pl))), axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    n = normals[face]
    qinv = np.where(q > 0, 1.0 / np.maximum(q, 1e-300), 0.0)
    tx = shear_ratio[0] - torsion_rate * y + shear_traction[0] * qinv
    ty = shear_ratio[1] + torsion_rate * x + shear_traction[1] * qinv
    tmag = np.hypot(tx, ty)
    scale = np.where(tmag > mu, mu / np.maximum(tmag, 1e-300), 1.0)
    area = h * h
    f_pad = np.empty((*q.shape, 3))
    f_pad[..., 0] = (-n[..., 0] + tx * scale) * q * area
    f_pad[..., 1] = (-n[..., 1] + ty * scale) * q * area
    f_pad[..., 2] = -n[..., 2] * q * area
    f_tax = f_pad.reshape(rows, m, cols, m, 3).sum(axis=(1, 3))
    forces = np.stack((f_tax[..., 0], f_tax[..., 1], -f_tax[..., 2]), axis=-1)
    if noise > 0:
        forces = forces + np.random.default_rng(seed).normal(0.0, noise, forces.shape)
    loaded = (q > 0).reshape(rows, m, cols, m)
    face_sub = face.reshape(rows, m, cols, m)
    votes = np.stack([(loaded & (face_sub == k)).sum(axis=(1, 3)) for k in range(len(pl))], axis=0)
    face_id = np.where(votes.sum(axis=0) > 0, np.argmax(votes, axis=0), -1)
    return SyntheticFrame(forces=forces, face_id=face_id, normals=normals, pitch=pitch)
