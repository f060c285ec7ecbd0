"""Plan-view outlines of button caps with exact 2D signed distances.

An outline is a convex region of the plane [m]. ``sdf(u, v)`` returns the signed
distance ``d`` [m] (negative inside) and the unit outward gradient ``(gu, gv)`` of
``d`` (the direction of the nearest boundary point, outward). Supported outlines:
circle, and convex polygons grown by a rounding radius (a rectangle is the polygon
with rounding 0). Inside a convex polygon the signed distance is exactly
``max_i (n_i·p - c_i)`` over the edge half-planes; outside it is the distance to the
nearest edge segment. For a rounded polygon the distance is computed exactly inside the
outline; outside it the returned value is a positive lower bound of the distance (the
sign and the inside test stay exact; caps never use it).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from .._checks import as_array, check_nonnegative, check_positive
from ..exceptions import InputError

__all__ = [
    "Outline",
    "CircleOutline",
    "RoundedPolygonOutline",
    "RectOutline",
    "rectangle_outline",
    "irregular_outline",
]


class Outline(ABC):
    """A convex plan-view outline (see module doc)."""

    @abstractmethod
    def sdf(
        self, u: np.ndarray, v: np.ndarray, exact_within: float | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Signed distance [m] and unit outward gradient (gu, gv) at points [m].

        ``exact_within`` [m]: the caller needs exact values only for
        ``-exact_within <= d <= 0`` (implementations may return any ``d <=
        -exact_within`` deeper inside; the sign is always exact)."""

    @property
    @abstractmethod
    def area(self) -> float:
        """Enclosed area [m²]."""

    @property
    @abstractmethod
    def perimeter(self) -> float:
        """Boundary length [m]."""

    @abstractmethod
    def boundary(self, n: int = 256) -> tuple[np.ndarray, np.ndarray]:
        """(n, 2) boundary points [m] and (n, 2) outward unit normals, CCW."""

    def contains(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """True where ``(u, v)`` [m] is inside or on the outline."""
        return self.sdf(u, v)[0] <= 0.0

    def max_radius(self) -> float:
        """Largest distance [m] of the boundary from the origin."""
        b, _ = self.boundary(512)
        return float(np.max(np.hypot(b[:, 0], b[:, 1])))


class CircleOutline(Outline):
    """Circle of ``radius`` [m] about the origin."""

    def __init__(self, radius: float):
        self.radius = check_positive("radius", radius, "m")

    def sdf(self, u, v, exact_within=None):
        r = np.hypot(u, v)
        inv = 1.0 / np.maximum(r, 1e-300)
        gu = u * inv
        gv = v * inv
        if np.ndim(r) and not np.all(r > 0.0):  # the centre: any unit direction
            gu = np.where(r > 0.0, gu, 1.0)
        r -= self.radius
        return r, gu, gv

    @property
    def area(self) -> float:
        return float(np.pi * self.radius**2)

    @property
    def perimeter(self) -> float:
        return float(2.0 * np.pi * self.radius)

    def boundary(self, n: int = 256):
        a = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
        nrm = np.stack([np.cos(a), np.sin(a)], axis=1)
        return self.radius * nrm, nrm


class RoundedPolygonOutline(Outline):
    """Convex polygon ``inner`` (K, 2) [m, CCW] grown by ``rounding`` [m] (>= 0).

    Area = A + P·ρ + π·ρ², perimeter = P + 2πρ (A, P of the inner polygon).
    """

    def __init__(self, inner: np.ndarray, rounding: float = 0.0):
        q = as_array("inner", inner, (None, 2))
        if q.shape[0] < 3:
            raise InputError("inner", q.shape, "at least 3 vertices")
        self.inner = q
        self.rounding = check_nonnegative("rounding", rounding, "m")
        e = np.roll(q, -1, axis=0) - q
        cross = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
        if np.any(cross <= 0.0):
            raise InputError("inner", "<polygon>", "a strictly convex counter-clockwise polygon")
        self._edge = e
        self._len = np.hypot(e[:, 0], e[:, 1])
        n = np.stack([e[:, 1], -e[:, 0]], axis=1) / self._len[:, None]
        self._n = n
        self._c = np.sum(n * q, axis=1)
        ext = np.arccos(np.clip(np.sum(n * np.roll(n, -1, axis=0), axis=1), -1.0, 1.0))
        self._vertex_gain = 1.0 / np.cos(0.5 * float(ext.max()))

    @property
    def inner_area(self) -> float:
        x, y = self.inner[:, 0], self.inner[:, 1]
        return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))

    @property
    def area(self) -> float:
        r = self.rounding
        return self.inner_area + float(self._len.sum()) * r + float(np.pi) * r * r

    @property
    def perimeter(self) -> float:
        return float(self._len.sum()) + 2.0 * float(np.pi) * self.rounding

    def sdf(self, u, v, exact_within: float | None = None):
        """Signed distance [m] and outward gradient; see the class doc.

        Args:
            u, v: points [m].
            exact_within: if given [m], exactness is only required where
                ``-exact_within <= d <= 0``; elsewhere inside, ``d`` may be any value
                ``<= -exact_within`` (faster: skips the corner distance work there).
        """
        shape = np.shape(u)
        u, v = np.ravel(u), np.ravel(v)
        n, c = self._n, self._c
        hp = n @ np.stack((u, v))  # (K, N) half-plane distances
        hp -= c[:, None]
        d = hp[0].copy()
        i_max = np.zeros(u.size, dtype=np.intp)
        for k in range(1, hp.shape[0]):
            better = hp[k] > d
            np.maximum(d, hp[k], out=d)
            i_max[better] = k
        gu, gv = n[:, 0].take(i_max), n[:, 1].take(i_max)
        # outside the inner polygon the distance is >= max half-plane distance; only the
        # rounded band (0 < d <= rounding, i.e. inside the outline) needs the exact
        # segment distance; within the inner polygon's vertex regions the distance is at
        # most d / cos(half the largest exterior angle)
        sel = (d > 0.0) & (d <= self.rounding)
        if exact_within is not None:
            sel &= d * self._vertex_gain >= self.rounding - exact_within
        band = np.flatnonzero(sel)
        if band.size:
            db, gub, gvb = self._outside(u[band], v[band])
            d[band] = db
            gu[band] = gub
            gv[band] = gvb
        return (d - self.rounding).reshape(shape), gu.reshape(shape), gv.reshape(shape)

    def _outside(self, u, v):
        """Exact distance to the inner polygon and its gradient, points outside it."""
        q, e, ln2 = self.inner, self._edge, self._len**2
        pu = u[:, None] - q[:, 0]
        pv = v[:, None] - q[:, 1]
        t = np.clip((pu * e[:, 0] + pv * e[:, 1]) / ln2, 0.0, 1.0)
        du, dv = pu - t * e[:, 0], pv - t * e[:, 1]
        dist2 = du * du + dv * dv
        j = np.argmin(dist2, axis=1)
        rows = np.arange(u.size)
        dist = np.sqrt(dist2[rows, j])
        safe = np.where(dist > 0.0, dist, 1.0)
        return dist, du[rows, j] / safe, dv[rows, j] / safe

    def boundary(self, n: int = 256):
        # arcs of `rounding` about each corner joined by flats; sample by arc length
        q, nr = self.inner, self._n
        pts, nrms = [], []
        per_corner = max(2, n // (2 * len(q)))
        for i in range(len(q)):
            a0 = np.arctan2(nr[i - 1, 1], nr[i - 1, 0])
            da = (np.arctan2(nr[i, 1], nr[i, 0]) - a0) % (2.0 * np.pi)
            a = a0 + da * np.linspace(0.0, 1.0, per_corner, endpoint=False)
            m = np.stack([np.cos(a), np.sin(a)], axis=1)
            pts.append(q[i] + self.rounding * m)
            nrms.append(m)
            t = np.linspace(0.0, 1.0, per_corner, endpoint=False)[:, None]
            start = q[i] + self.rounding * nr[i]
            pts.append(start + t * self._edge[i])
            nrms.append(np.repeat(nr[i][None, :], per_corner, axis=0))
        return np.concatenate(pts), np.concatenate(nrms)


class RectOutline(Outline):
    """Rectangle of half-sizes (``half_u``, ``half_v``) [m] about the origin with plan
    corners rounded by ``corner_radius`` [m]; analytic box signed distance."""

    def __init__(self, half_u: float, half_v: float, corner_radius: float = 0.0):
        self.half_u = check_positive("half_u", half_u, "m")
        self.half_v = check_positive("half_v", half_v, "m")
        self.corner_radius = check_nonnegative("corner_radius", corner_radius, "m")
        if self.corner_radius >= min(self.half_u, self.half_v):
            raise InputError("corner_radius", corner_radius, f"less than {min(half_u, half_v):g} m")
        rc = self.corner_radius
        self._poly = RoundedPolygonOutline(
            np.array(
                [
                    [-half_u + rc, -half_v + rc],
                    [half_u - rc, -half_v + rc],
                    [half_u - rc, half_v - rc],
                    [-half_u + rc, half_v - rc],
                ]
            ),
            rc,
        )

    def sdf(self, u, v, exact_within=None):
        rc = self.corner_radius
        au, av = np.abs(u), np.abs(v)
        qu = au - (self.half_u - rc)
        qv = av - (self.half_v - rc)
        mu, mv = np.maximum(qu, 0.0), np.maximum(qv, 0.0)
        dout = np.sqrt(mu * mu + mv * mv)
        out = dout > 0.0
        safe = np.where(out, dout, 1.0)
        su = np.where(u < 0.0, -1.0, 1.0)
        sv = np.where(v < 0.0, -1.0, 1.0)
        side_u = qu >= qv
        gu = np.where(out, mu / safe, side_u) * su
        gv = np.where(out, mv / safe, ~side_u) * sv
        d = np.where(out, dout, np.maximum(qu, qv))
        return d - rc, gu, gv

    @property
    def area(self) -> float:
        return self._poly.area

    @property
    def perimeter(self) -> float:
        return self._poly.perimeter

    def boundary(self, n: int = 256):
        return self._poly.boundary(n)


def rectangle_outline(width: float, length: float, corner_radius: float = 0.0) -> Outline:
    """Rectangle ``width`` (u) × ``length`` (v) [m] about the origin, plan corners rounded
    by ``corner_radius`` [m] (0: sharp, area exactly width·length)."""
    w = check_positive("width", width, "m")
    ln = check_positive("length", length, "m")
    rc = check_nonnegative("corner_radius", corner_radius, "m")
    if 2.0 * rc >= min(w, ln):
        raise InputError("corner_radius", rc, f"less than {min(w, ln) / 2:g} m")
    return RectOutline(0.5 * w, 0.5 * ln, rc)


# unit asymmetric pentagon (CCW), the seed of the irregular cap
_IRREGULAR_SEED = np.array([[0.0, 0.0], [1.0, -0.18], [1.42, 0.55], [0.78, 1.18], [-0.12, 0.82]])


def irregular_outline(area: float = 300e-6, rounding: float = 2.0e-3) -> RoundedPolygonOutline:
    """A rounded asymmetric pentagon of exactly ``area`` [m²], origin at the pentagon centroid.

    The seed pentagon is scaled by k solving k²·A₀ + k·P₀·ρ + πρ² = area (A₀, P₀ its
    area and perimeter, ρ = ``rounding`` [m]), so the rounded outline's area is exact.
    The result (default 300 mm², ρ = 2 mm) spans about 22 × 18 mm.
    """
    a = check_positive("area", area, "m²")
    rho = check_nonnegative("rounding", rounding, "m")
    seed = RoundedPolygonOutline(_IRREGULAR_SEED, 0.0)
    a0, p0 = seed.inner_area, seed.perimeter
    rest = a - np.pi * rho * rho
    if rest <= 0.0:
        raise InputError("rounding", rho, f"a radius with π·ρ² < area = {a:g} m²")
    k = (-p0 * rho + np.sqrt((p0 * rho) ** 2 + 4.0 * a0 * rest)) / (2.0 * a0)
    q = k * _IRREGULAR_SEED
    x, y = q[:, 0], q[:, 1]
    # centroid of the rounded region: polygon + flats + corner discs (approximately the
    # polygon centroid; exact centring is not needed, only a fixed reference point)
    cr = x * np.roll(y, -1) - np.roll(x, -1) * y
    ca = 0.5 * cr.sum()
    cen = np.array([((x + np.roll(x, -1)) * cr).sum(), ((y + np.roll(y, -1)) * cr).sum()])
    cen /= 6.0 * ca
    return RoundedPolygonOutline(q - cen, rho)
