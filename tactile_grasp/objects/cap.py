"""Button cap: a flat-topped extruded outline with a filleted top edge.

Object frame of a cap: the top face is the plane z = 0 with outward normal +z (the
face the finger presses); the cap body occupies ``-height <= z <= f(u, v)`` over the
outline, where with ``d`` the outline's signed distance [m] and ``r`` the fillet
radius [m]:

* ``d <= -r``: ``f = 0`` (flat top, face ``top``);
* ``-r < d <= 0``: ``f = -r + sqrt(r² - (d + r)²)`` (quarter-round fillet, face
  ``fillet``), outward normal ``((d + r)·∇d, sqrt(r² - (d + r)²)) / r``;
* ``d > 0``: outside the cap (vertical side wall, face ``side``, hidden from a pad
  facing the top).

A pad pressing over the edge wraps the fillet, so the contact normal tilts outward
there (paper Fig. 4: the deformed area follows the button outline, with non-vertical
forces at the edge). Ray casting solves ``z(s) = f(u(s), v(s))`` along the pad line by
fixed-point iteration from the top plane; this is exact in one step when the top faces
the pad squarely and converges for tilts well below the fillet slope. Assumptions:
tilts up to 30°; under tilt the side wall is not reported (a sliver of the contact);
the panel around the cap is not part of the cap (see ``ButtonPanel``).
"""

from __future__ import annotations

import numpy as np

from .._checks import check_positive
from ..exceptions import InputError
from .outlines import Outline
from .shapes import Shape

__all__ = ["ButtonCap"]

_MAX_TILT_COS = np.cos(np.deg2rad(30.0))


class ButtonCap(Shape):
    """Filleted flat-top cap over ``outline`` (see module doc).

    Args:
        outline: plan-view outline [m] (origin = cap centre).
        fillet_radius: top-edge fillet radius [m].
        height: cap height above its base [m] (z from -height to 0).
        face_base: id of the top face; fillet and side are ``face_base + 1, + 2``.
        name: prefix of the face names.
    """

    def __init__(
        self,
        outline: Outline,
        fillet_radius: float = 0.4e-3,
        height: float = 3.0e-3,
        face_base: int = 0,
        name: str = "",
    ):
        self.outline = outline
        self.fillet_radius = check_positive("fillet_radius", fillet_radius, "m")
        self.height = check_positive("height", height, "m")
        if self.fillet_radius >= self.height:
            raise InputError("fillet_radius", fillet_radius, f"less than height = {height:g} m")
        self.face_base = int(face_base)
        pre = f"{name}." if name else ""
        self.face_names = {
            self.face_base: pre + "top",
            self.face_base + 1: pre + "fillet",
            self.face_base + 2: pre + "side",
        }
        b, nb = outline.boundary(256)
        rf = self.fillet_radius
        alpha = np.linspace(0.0, 0.5 * np.pi, 9)
        rings = [
            np.column_stack(
                [b + nb * (-rf + rf * np.sin(a)), np.full(len(b), -rf + rf * np.cos(a))]
            )
            for a in alpha
        ]
        rings.append(np.column_stack([b, np.full(len(b), -self.height)]))
        self._hull_points = np.concatenate(rings)

    def volume(self) -> float:
        """Solid volume [m³]: area·height - (1 - π/4)·r²·perimeter (fillet loss along the
        outline; exact for straight edges, within O(r³) at convex corners)."""
        rf = self.fillet_radius
        return (
            self.outline.area * self.height - (1.0 - np.pi / 4.0) * rf * rf * self.outline.perimeter
        )

    def centroid(self) -> np.ndarray:
        """(3,) centroid [m]: the outline's area centroid at mid-height (fillet ignored)."""
        b, _ = self.outline.boundary(1024)
        x, y = b[:, 0], b[:, 1]
        cr = x * np.roll(y, -1) - np.roll(x, -1) * y
        a = 0.5 * cr.sum()
        cx = ((x + np.roll(x, -1)) * cr).sum() / (6.0 * a)
        cy = ((y + np.roll(y, -1)) * cr).sum() / (6.0 * a)
        return np.array([cx, cy, -0.5 * self.height])

    def _bounds_xy(self, tf):
        pts = self._hull_points @ tf[:2, :3].T + tf[:2, 3]
        return pts.min(axis=0), pts.max(axis=0)

    def _lowest_z(self, tf):
        return float(np.min(self._hull_points @ tf[2, :3]) + tf[2, 3])

    def _profile(self, u, v):
        """Signed distance, top height f [m], and xi, root [m] of the fillet normal."""
        rf = self.fillet_radius
        d, gu, gv = self.outline.sdf(u, v, exact_within=rf)
        xi = d + rf
        np.clip(xi, 0.0, rf, out=xi)
        root = xi * xi
        np.subtract(rf * rf, root, out=root)
        np.maximum(root, 0.0, out=root)
        np.sqrt(root, out=root)
        return d, root - rf, xi, gu, gv, root

    def _surface(self, x, y, tf):
        r = tf[:3, :3]
        t = tf[:3, 3]
        d = r[2]
        if d[2] > -_MAX_TILT_COS:
            raise InputError(
                "transform_object_to_pad",
                "<pose>",
                "a cap whose top face (+z) faces the pad within 30°",
                f"object z·pad z = {-d[2]:.3f}",
            )
        coef = np.empty((3, 3))
        coef[:, :2] = r[:2, :].T
        coef[:, 2] = -(r.T @ t)
        pu, pv, pz = coef @ np.stack((x, y, np.ones(x.size)))
        tilted = abs(d[0]) > 1e-12 or abs(d[1]) > 1e-12
        if tilted:
            s = -pz / d[2]
            for _ in range(8):
                sd, f, xi, gu, gv, root = self._profile(pu + s * d[0], pv + s * d[1])
                s = (f - pz) / d[2]
        else:
            sd, f, xi, gu, gv, root = self._profile(pu, pv)
            s = (f - pz) / d[2]
        hit = sd <= 0.0
        gu *= xi
        gv *= xi
        normal = np.stack((gu, gv, root)).T @ (r.T / self.fillet_radius)
        face = np.where(sd > -self.fillet_radius, self.face_base + 1, self.face_base)
        s += np.where(hit, 0.0, np.inf)
        normal *= np.where(hit, 1.0, np.nan)[:, None]
        return s, normal, np.where(hit, face, -1)
