"""Extruded prism: a :class:`~.sections.CrossSection` swept along the object x axis.

Object frame of a prism: the extrusion axis is x, the section plane is ``(u, v) =
(y, z)``; the solid is ``{(a, u, v) : a0 <= a <= a1, (u, v) in section}`` with flat end
caps at ``a = a0`` (normal -x) and ``a = a1`` (normal +x).

Ray casting (exact for the polygonal geometry): a vertical pad line maps to the object
line ``p0 + s·d`` (``s`` = pad z, ``d = Rᵀ e_z``). Its projection on the section plane
is the line through ``p0_uv`` along ``d_uv``; the first section-boundary point along it
comes from the precomputed lower :class:`~.sections.Envelope` for the direction
``d_uv/|d_uv|`` (cached per direction, so the frequent case of a fixed roll costs a
``searchsorted`` per point). The axial bounds clip the chord ``[s_in, s_out]`` of the
infinite prism; when ``a0``/``a1`` clips its start the line enters through an end cap.

Assumption: for a tilted axis (``d_a != 0``) the chord between the first entry and
the last exit of the infinite prism is treated as solid, which is exact for convex
sections and for lines whose first hit is on the lateral surface; for non-convex
sections (flutes, Torx valleys) a cap hit inside a valley gap may be reported a little
early. A vertical axis (``d_uv = 0``) is handled by point-in-polygon on the cap.
"""

from __future__ import annotations

import numpy as np

from .._checks import as_finite_float
from ..exceptions import InputError
from .sections import CrossSection, Envelope
from .shapes import Shape, _empty

__all__ = ["ExtrudedPrism"]

_CACHE_SIZE = 512


class ExtrudedPrism(Shape):
    """A prism along object x from ``a0`` to ``a1`` [m] with section ``section``.

    Args:
        section: the cross-section (u, v) = (object y, object z) [m].
        a0, a1: axial extent [m], ``a0 < a1``.
        cap_faces: face ids of the end caps at ``a0`` and ``a1``.
        face_names: id -> name for every face id used by the section and the caps.
    """

    def __init__(
        self,
        section: CrossSection,
        a0: float,
        a1: float,
        cap_faces: tuple[int, int],
        face_names: dict[int, str],
    ):
        self.section = section
        self.a0 = as_finite_float("a0", a0)
        self.a1 = as_finite_float("a1", a1)
        if not self.a1 > self.a0:
            raise InputError("a1", a1, f"greater than a0 = {a0:g} m")
        self.cap_faces = (int(cap_faces[0]), int(cap_faces[1]))
        used = set(np.unique(section.edge_faces).tolist()) | set(self.cap_faces)
        missing = used - set(face_names)
        if missing:
            raise InputError("face_names", sorted(face_names), f"names for ids {sorted(missing)}")
        self.face_names = {k: face_names[k] for k in sorted(used)}
        self._cache: dict[tuple[float, float], Envelope] = {}
        self._radius2 = float(np.max(np.sum(section.vertices**2, axis=1)))
        lo, hi = section.vertices.min(axis=0), section.vertices.max(axis=0)
        # the 8 corners of the object-frame bounding box (footprint culling)
        self._box = np.array(
            [[a, u, v] for a in (self.a0, self.a1) for u in (lo[0], hi[0]) for v in (lo[1], hi[1])]
        )

    @property
    def length(self) -> float:
        """Axial length [m]."""
        return self.a1 - self.a0

    def volume(self) -> float:
        return self.section.area * self.length

    def centroid(self) -> np.ndarray:
        c = self.section.centroid()
        return np.array([0.5 * (self.a0 + self.a1), c[0], c[1]])

    def _envelope(self, e: np.ndarray) -> Envelope:
        key = (round(float(e[0]), 12), round(float(e[1]), 12))
        env = self._cache.get(key)
        if env is None:
            if len(self._cache) >= _CACHE_SIZE:
                self._cache.clear()
            env = self.section.envelope(np.array(key) / np.hypot(*key))
            self._cache[key] = env
        return env

    def _bounds_xy(self, tf):
        pts = self._box @ tf[:2, :3].T + tf[:2, 3]
        return pts.min(axis=0), pts.max(axis=0)

    def _lowest_z(self, tf):
        v = self.section.vertices
        r = tf[2, :3]
        base = v[:, 0] * r[1] + v[:, 1] * r[2] + tf[2, 3]
        return float(min(np.min(base + r[0] * self.a0), np.min(base + r[0] * self.a1)))

    def _surface(self, x, y, tf):
        n_pts = x.size
        r = tf[:3, :3]
        t = tf[:3, 3]
        d = r[2]  # object-frame direction of pad +z
        rho = float(np.hypot(d[1], d[2]))
        if rho < 1e-9:
            dx, dy, tz = x - t[0], y - t[1], -t[2]
            p_a = r[0, 0] * dx + r[1, 0] * dy + r[2, 0] * tz
            return self._surface_axial(dx, dy, tz, r, d, p_a, *_empty(n_pts))
        e = np.array([d[1], d[2]]) / rho
        env = self._envelope(e)
        p = env.perp
        cu = r[:, 1]
        cv = r[:, 2]
        # object-frame coordinates of the line's foot (pad z = 0) are linear in (x, y):
        # axial a, lateral w = p0_uv·perp and e0 = p0_uv·e, one 3x3 product for all
        cols = np.stack((r[:, 0], cu * p[0] + cv * p[1], cu * e[0] + cv * e[1]))
        coef = np.column_stack((cols[:, :2], -(cols @ t)))
        p_a, w, e0 = coef @ np.stack((x, y, np.ones(n_pts)))
        inside, h_env, n2, f_env = env.query(w)
        s_in = h_env - e0
        s_in /= rho
        n_side = n2.T @ np.stack((cu, cv))
        da = float(d[0])
        if abs(da) < 1e-12:
            hit = inside & (p_a >= self.a0) & (p_a <= self.a1)
            return _finish(hit, s_in, n_side, f_env)
        env_up = self._envelope(-e)
        h_up = env_up.query(-w)[1]
        s_out = (-h_up - e0) / rho
        s_a0 = (self.a0 - p_a) / da
        s_a1 = (self.a1 - p_a) / da
        s_alo = np.minimum(s_a0, s_a1)
        s_ahi = np.maximum(s_a0, s_a1)
        s_lo = np.maximum(s_in, s_alo)
        hit = inside & (s_lo <= np.minimum(s_out, s_ahi))
        cap = s_alo > s_in
        # entering through the cap reached first: a0 if a grows with s, else a1
        cap_normal = (-1.0 if da > 0 else 1.0) * r[:, 0]
        cap_face = self.cap_faces[0] if da > 0 else self.cap_faces[1]
        np.copyto(n_side, cap_normal[None, :], where=cap[:, None])
        np.copyto(f_env, cap_face, where=cap)
        return _finish(hit, s_lo, n_side, f_env)

    def _surface_axial(self, dx, dy, tz, r, d, p_a, height, normal, face):
        pu = r[0, 1] * dx + r[1, 1] * dy + r[2, 1] * tz
        pv = r[0, 2] * dx + r[1, 2] * dy + r[2, 2] * tz
        inside = np.zeros(pu.shape, bool)
        near = np.flatnonzero(pu * pu + pv * pv <= self._radius2)
        if near.size:
            inside[near] = self.section.contains(pu[near], pv[near])
        da = float(d[0])
        a_first = self.a0 if da > 0 else self.a1
        height[inside] = (a_first - p_a[inside]) / da
        normal[inside] = (-1.0 if da > 0 else 1.0) * r[:, 0]
        face[inside] = self.cap_faces[0] if da > 0 else self.cap_faces[1]
        return height, normal, face


def _finish(hit, height, normal, face):
    """Apply the miss convention (+inf, NaN, -1) outside ``hit``."""
    height += np.where(hit, 0.0, np.inf)
    normal *= np.where(hit, 1.0, np.nan)[:, None]
    return height, normal, np.where(hit, face, -1)
