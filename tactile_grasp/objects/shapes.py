"""Shape interface: what a soft pad can touch of a rigid object.

A :class:`Shape` answers one question for the tactile pad simulator: for a grid of
points ``(x, y)`` on the pad plane [m], where is the object's surface that the pad
pushes into? The answer (:class:`SurfaceSample`) is, for each vertical line through
``(x, y)`` (pad frame, z = pad outward normal, towards the object), the **lowest**
intersection with the object (smallest pad z, the first surface the rising pad meets),
the outward unit normal of the object there in the pad frame (pointing towards the
pad, so ``normal_in_pad[..., 2] <= 0``) and the id of the face it lies on.

Assumptions: objects are rigid; the surface is what the vertical line meets first,
so overhangs (surfaces hidden behind other surfaces) never show; a line that misses
the object gives ``height = +inf``, ``normal = NaN``, ``face_id = -1``.

Frames: ``transform_object_to_pad`` is a 4x4 homogeneous matrix mapping object-frame
points [m] to pad-frame points [m] (rotation must be orthonormal, det +1).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._checks import as_array
from ..exceptions import InputError, ShapeError

__all__ = [
    "SurfaceSample",
    "Shape",
    "CompositeShape",
    "TransformedShape",
    "check_transform",
    "check_xy",
    "rotation_x",
    "rotation_y",
    "rotation_z",
    "homogeneous",
]

MISSING_FACE = -1


@dataclass(frozen=True, eq=False)
class SurfaceSample:
    """The object's surface over a set of pad-plane points.

    Attributes:
        height: (...,) [m] pad-frame z of the lowest intersection of the vertical line
            through (x, y) with the object; ``+inf`` where the line misses.
        normal_in_pad: (..., 3) unit outward surface normal of the object there, pad
            frame (z <= 0 on the surface the pad touches); NaN where missing.
        face_id: (...,) int, id of the face hit (see ``Shape.face_names``); -1 missing.
    """

    height: np.ndarray
    normal_in_pad: np.ndarray
    face_id: np.ndarray

    @property
    def hit(self) -> np.ndarray:
        """(...,) bool, True where the line meets the object."""
        return np.isfinite(self.height)


def rotation_x(angle: float) -> np.ndarray:
    """3x3 rotation by ``angle`` [rad] about x."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rotation_y(angle: float) -> np.ndarray:
    """3x3 rotation by ``angle`` [rad] about y."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rotation_z(angle: float) -> np.ndarray:
    """3x3 rotation by ``angle`` [rad] about z."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def homogeneous(rotation: np.ndarray, translation: Sequence[float] | np.ndarray) -> np.ndarray:
    """4x4 homogeneous transform from a 3x3 rotation and a (3,) translation [m]."""
    out = np.eye(4)
    out[:3, :3] = rotation
    out[:3, 3] = translation
    return out


_LAST_VALID: list[bytes] = [b""]


def check_transform(name: str, value, tol: float = 1e-6) -> np.ndarray:
    """A finite 4x4 rigid transform (orthonormal rotation, det +1, last row 0 0 0 1)."""
    if isinstance(value, np.ndarray) and value.shape == (4, 4) and value.dtype == np.float64:
        key = value.tobytes()
        if key == _LAST_VALID[0]:  # the same pose as the last call (one per frame)
            return value
    arr = as_array(name, value, (4, 4))
    rot = arr[:3, :3]
    err = float(np.max(np.abs(rot.T @ rot - np.eye(3))))
    if err > tol or np.linalg.det(rot) < 0.0:
        raise InputError(
            name,
            value,
            "a rigid transform (orthonormal rotation with det +1)",
            f"|RᵀR-I|={err:.3g}",
        )
    if np.max(np.abs(arr[3] - [0.0, 0.0, 0.0, 1.0])) > tol:
        raise InputError(name, value, "a homogeneous transform with last row [0, 0, 0, 1]")
    _LAST_VALID[0] = arr.tobytes()
    return arr


def check_xy(x, y) -> tuple[np.ndarray, np.ndarray]:
    """Finite float arrays ``x``, ``y`` [m] of equal shape."""
    xa = as_array("x", x)
    ya = as_array("y", y)
    if xa.shape != ya.shape:
        raise ShapeError("y", ya.shape, f"equal to x's shape {xa.shape}")
    return xa, ya


class Shape(ABC):
    """A rigid body's surface, queried along vertical pad-frame lines.

    Attributes:
        face_names: face id -> readable name (ids are unique within one object).
    """

    face_names: dict[int, str]

    def surface_below(
        self, x: np.ndarray, y: np.ndarray, transform_object_to_pad: np.ndarray
    ) -> SurfaceSample:
        """Lowest surface point over pad-plane points ``(x, y)``.

        Args:
            x, y: pad-frame coordinates [m], any equal shapes.
            transform_object_to_pad: 4x4 homogeneous transform (object -> pad) [m].

        Returns:
            :class:`SurfaceSample` with arrays of the shape of ``x``.
        """
        xa, ya = check_xy(x, y)
        tf = check_transform("transform_object_to_pad", transform_object_to_pad)
        shape = xa.shape
        h, n, f = self._surface(xa.reshape(-1), ya.reshape(-1), tf)
        return SurfaceSample(h.reshape(shape), n.reshape(shape + (3,)), f.reshape(shape))

    def lowest_z(self, transform_object_to_pad: np.ndarray) -> float:
        """Smallest pad-frame z [m] of any point of the object under the transform."""
        tf = check_transform("transform_object_to_pad", transform_object_to_pad)
        return self._lowest_z(tf)

    @abstractmethod
    def _surface(
        self, x: np.ndarray, y: np.ndarray, tf: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unchecked flat (N,) version of :meth:`surface_below`: height, normal, face."""

    @abstractmethod
    def _lowest_z(self, tf: np.ndarray) -> float:
        """Unchecked :meth:`lowest_z`."""

    def _bounds_xy(self, tf: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Pad-plane (x, y) bounding box [m] of the object's footprint, or None."""
        return None

    @abstractmethod
    def volume(self) -> float:
        """Solid volume [m³]."""

    @abstractmethod
    def centroid(self) -> np.ndarray:
        """(3,) centroid of the solid [m], object frame (uniform density)."""


def _empty(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return (
        np.full(n, np.inf),
        np.full((n, 3), np.nan),
        np.full(n, MISSING_FACE, dtype=np.int64),
    )


class TransformedShape(Shape):
    """A shape placed in a parent frame by a fixed rigid transform (part -> parent)."""

    def __init__(self, shape: Shape, transform_part_to_parent: np.ndarray):
        self.shape = shape
        self.transform = check_transform("transform_part_to_parent", transform_part_to_parent)
        self.face_names = dict(shape.face_names)

    def _surface(self, x, y, tf):
        return self.shape._surface(x, y, tf @ self.transform)

    def _lowest_z(self, tf):
        return self.shape._lowest_z(tf @ self.transform)

    def _bounds_xy(self, tf):
        return self.shape._bounds_xy(tf @ self.transform)

    def volume(self) -> float:
        return self.shape.volume()

    def centroid(self) -> np.ndarray:
        c = self.shape.centroid()
        return self.transform[:3, :3] @ c + self.transform[:3, 3]


class CompositeShape(Shape):
    """Union of disjoint (or barely touching) parts; the lowest surface wins.

    Assumption: parts do not overlap, so volume and centroid are sums over parts.
    Face ids of the parts must not collide.
    """

    def __init__(self, parts: Sequence[Shape]):
        if len(parts) == 0:
            raise InputError("parts", parts, "at least one shape")
        self.parts = tuple(parts)
        names: dict[int, str] = {}
        for p in self.parts:
            for k, v in p.face_names.items():
                if k in names:
                    raise InputError("parts", k, "unique face ids across parts", f"id {k} repeats")
                names[k] = v
        self.face_names = names

    def _surface(self, x, y, tf):
        h = n = f = None
        qx0, qx1, qy0, qy1 = x.min(), x.max(), y.min(), y.max()
        for p in self.parts:
            box = p._bounds_xy(tf)
            idx = None
            if box is not None:
                (x0, y0), (x1, y1) = box
                if x0 > qx1 or x1 < qx0 or y0 > qy1 or y1 < qy0:
                    continue  # footprint misses every query point
                if not (x0 <= qx0 and x1 >= qx1 and y0 <= qy0 and y1 >= qy1):
                    idx = np.flatnonzero((x >= x0) & (x <= x1) & (y >= y0) & (y <= y1))
                    if idx.size == 0:
                        continue
            if idx is None:
                h2, n2, f2 = p._surface(x, y, tf)
                if h is None:
                    h, n, f = h2, n2, f2
                    continue
                closer = h2 < h
                np.copyto(h, h2, where=closer)
                np.copyto(n, n2, where=closer[:, None])
                np.copyto(f, f2, where=closer)
            else:
                if h is None:
                    h, n, f = _empty(x.size)
                h2, n2, f2 = p._surface(x[idx], y[idx], tf)
                closer = h2 < h[idx]
                j = idx[closer]
                h[j] = h2[closer]
                n[j] = n2[closer]
                f[j] = f2[closer]
        if h is None:
            return _empty(x.size)
        return h, n, f

    def _bounds_xy(self, tf):
        boxes = [p._bounds_xy(tf) for p in self.parts]
        if any(b is None for b in boxes):
            return None
        lo = np.min([b[0] for b in boxes], axis=0)
        hi = np.max([b[1] for b in boxes], axis=0)
        return lo, hi

    def _lowest_z(self, tf):
        return min(p._lowest_z(tf) for p in self.parts)

    def volume(self) -> float:
        return float(sum(p.volume() for p in self.parts))

    def centroid(self) -> np.ndarray:
        v = np.array([p.volume() for p in self.parts])
        c = np.array([p.centroid() for p in self.parts])
        return (v[:, None] * c).sum(axis=0) / v.sum()
