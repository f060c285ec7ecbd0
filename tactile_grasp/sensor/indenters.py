"""Analytic indenters for validating the pad simulator against closed-form contact.

These are not catalogue objects: a :class:`SphereShape` (Hertz's sphere), a
:class:`ConvexPolytopeShape` (intersection of half-spaces: flat punches, wedges, the
edge of a prism) and :class:`AnalyticObject`, a minimal object record that
:func:`tactile_grasp.sensor.simulate` accepts in place of a catalogue object (name,
shape, material, COG, principal axis; poses are given explicitly). Shapes follow the
:class:`tactile_grasp.objects.shapes.Shape` contract (lowest surface over pad-plane
points, outward normals pointing towards the pad, face ids).

Assumptions: exact geometry (no facets); a polytope is unbounded above (only the
faces whose outward normals point down, ``n_z < 0``, can be touched; vertical faces
bound the footprint).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._checks import as_array, check_nonnegative, check_positive
from ..contact.friction import MAX_MU
from ..exceptions import InputError, OutOfRangeError
from ..objects.shapes import Shape

__all__ = [
    "IndenterMaterial",
    "SphereShape",
    "ConvexPolytopeShape",
    "AnalyticObject",
    "sphere_object",
    "wedge_object",
    "flat_box_object",
]


@dataclass(frozen=True)
class IndenterMaterial:
    """Elastic and friction properties: E [Pa] (inf = rigid; at least 1 kPa, softer
    than any elastomer: a modulus in MPa or GPa typed as Pa is refused), ν [-], μ [-]
    in [0, 5] (0: frictionless; a percentage is refused)."""

    E: float = 200e9
    nu: float = 0.3
    mu: float = 0.5

    def __post_init__(self) -> None:
        e = check_positive("E", self.E, "Pa")
        if e < 1e3:
            raise OutOfRangeError(
                "E",
                self.E,
                "a Young's modulus >= 1000 Pa",
                f"given in MPa or GPa? {e:g} MPa = {e * 1e6:g} Pa",
            )
        mu = check_nonnegative("mu", self.mu)
        if mu > MAX_MU:
            raise OutOfRangeError(
                "mu", self.mu, f"a friction coefficient in [0, {MAX_MU:g}]", "a percentage?"
            )


class SphereShape(Shape):
    """A sphere of radius ``radius`` [m] centred at the object-frame origin (face 0)."""

    def __init__(self, radius: float):
        self.radius = check_positive("radius", radius, "m")
        self.face_names = {0: "sphere"}

    def _surface(self, x, y, tf):
        c = tf[:3, 3]
        R = self.radius
        d2 = (x - c[0]) ** 2 + (y - c[1]) ** 2
        hit = d2 < R * R
        s = np.sqrt(np.where(hit, R * R - d2, 0.0))
        h = np.where(hit, c[2] - s, np.inf)
        n = np.stack([(x - c[0]) / R, (y - c[1]) / R, -s / R], axis=-1)
        n[~hit] = np.nan
        return h, n, np.where(hit, 0, -1)

    def _lowest_z(self, tf):
        return float(tf[2, 3] - self.radius)

    def volume(self) -> float:
        return 4.0 / 3.0 * np.pi * self.radius**3

    def centroid(self) -> np.ndarray:
        return np.zeros(3)


class ConvexPolytopeShape(Shape):
    """Intersection of half-spaces ``n_i·(p - p_i) <= 0`` (object frame), unbounded above.

    Args:
        normals: (k, 3) outward unit normals (object frame).
        points: (k, 3) a point on each plane [m] (object frame).
        face_ids: (k,) ids; default 0..k-1.
    """

    def __init__(self, normals, points, face_ids=None):
        n = as_array("normals", normals, (None, 3))
        n = n / np.linalg.norm(n, axis=1, keepdims=True)
        self.normals = n
        self.points = as_array("points", points, (len(n), 3))
        ids = np.arange(len(n)) if face_ids is None else np.asarray(face_ids, dtype=int)
        if ids.shape != (len(n),):
            raise InputError("face_ids", face_ids, f"{len(n)} integer ids")
        self.face_ids = ids
        self.face_names = {int(i): f"face_{int(i)}" for i in ids}

    def _surface(self, x, y, tf):
        R, t = tf[:3, :3], tf[:3, 3]
        n = self.normals @ R.T  # (k, 3) pad frame
        p0 = self.points @ R.T + t
        off = np.einsum("kd,kd->k", n, p0)  # n·p0
        h = np.full(x.shape, -np.inf)
        face = np.full(x.shape, -1)
        ok = np.ones(x.shape, bool)
        for i in range(len(n)):
            nx, ny, nz = n[i]
            if nz < -1e-12:
                zi = (off[i] - nx * x - ny * y) / nz
                better = zi > h
                h = np.where(better, zi, h)
                face = np.where(better, i, face)
            elif abs(nz) <= 1e-12:
                ok &= nx * x + ny * y <= off[i]
            # planes facing up bound the object from above: never touched from below
        hit = ok & np.isfinite(h)
        h = np.where(hit, h, np.inf)
        normal = np.where(hit[:, None], n[np.clip(face, 0, None)], np.nan)
        fid = np.where(hit, self.face_ids[np.clip(face, 0, None)], -1)
        return h, normal, fid

    def _lowest_z(self, tf):
        raise NotImplementedError("unbounded polytope")

    def volume(self) -> float:
        return float("inf")

    def centroid(self) -> np.ndarray:
        return np.zeros(3)


@dataclass(frozen=True, eq=False)
class AnalyticObject:
    """A minimal object record accepted by :func:`tactile_grasp.sensor.simulate`.

    Attributes:
        name: class name used in the truth boxes.
        shape: a :class:`tactile_grasp.objects.shapes.Shape`.
        material: :class:`IndenterMaterial` (or any object with E, nu, mu).
        cog_in_object: (3,) [m].
        principal_axis_in_object: (3,) unit vector.
    """

    name: str
    shape: Shape
    material: IndenterMaterial = field(default_factory=IndenterMaterial)
    cog_in_object: np.ndarray = field(default_factory=lambda: np.zeros(3))
    principal_axis_in_object: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))


def _pose(position, rotation=None) -> np.ndarray:
    T = np.eye(4)
    if rotation is not None:
        T[:3, :3] = rotation
    T[:3, 3] = position
    return T


def sphere_object(
    radius: float, material: IndenterMaterial | None = None, center_xy=(0.0, 0.0)
) -> tuple[AnalyticObject, np.ndarray]:
    """A sphere touching the pad at ``center_xy`` [m]: (object, transform_object_to_pad)."""
    shape = SphereShape(radius)
    obj = AnalyticObject("sphere", shape, material or IndenterMaterial())
    return obj, _pose([center_xy[0], center_xy[1], radius])


def wedge_object(
    face_angle: float,
    material: IndenterMaterial | None = None,
    edge_angle: float = 0.0,
    center_xy=(0.0, 0.0),
) -> tuple[AnalyticObject, np.ndarray]:
    """A straight edge (wedge) whose two faces make ``face_angle`` [rad] with the pad.

    The edge runs along the pad direction at ``edge_angle`` [rad] from x, through
    ``center_xy`` [m], touching z = 0. Face 0 lies on the edge's left (+perp) side,
    face 1 on its right. Returns (object, transform_object_to_pad).
    """
    a = check_positive("face_angle", face_angle, "rad")
    if a >= np.pi / 2:
        raise InputError("face_angle", face_angle, "an angle in (0, π/2) rad")
    n0 = [0.0, np.sin(a), -np.cos(a)]
    n1 = [0.0, -np.sin(a), -np.cos(a)]
    shape = ConvexPolytopeShape([n0, n1], np.zeros((2, 3)))
    obj = AnalyticObject("wedge", shape, material or IndenterMaterial())
    c, s = np.cos(edge_angle), np.sin(edge_angle)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return obj, _pose([center_xy[0], center_xy[1], 0.0], Rz)


def flat_box_object(
    size_x: float, size_y: float, material: IndenterMaterial | None = None, center_xy=(0.0, 0.0)
) -> tuple[AnalyticObject, np.ndarray]:
    """A flat-bottomed rectangular punch ``size_x × size_y`` [m] (face 0 the bottom)."""
    sx = check_positive("size_x", size_x, "m") / 2
    sy = check_positive("size_y", size_y, "m") / 2
    normals = [[0, 0, -1], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]]
    points = [[0, 0, 0], [sx, 0, 0], [-sx, 0, 0], [0, sy, 0], [0, -sy, 0]]
    shape = ConvexPolytopeShape(normals, points)
    obj = AnalyticObject("flat_box", shape, material or IndenterMaterial())
    return obj, _pose([center_xy[0], center_xy[1], 0.0])
