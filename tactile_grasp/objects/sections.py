"""2D cross-sections of extruded parts (tool handles, key arms, knob rims).

A :class:`CrossSection` is a closed, simple, counter-clockwise polygon in the section
plane ``(u, v)`` [m] with, for every edge, a face id and the outward unit normals at
its two ends. Curved boundaries (circles, Torx lobes, flutes, rounded hex corners) are
densely sampled and carry their **analytic** normals at the vertices, so a normal
interpolated along an edge varies smoothly (the polygon is the geometry, the vertex
normals are the exact curve's normals; the chord error of a circle of radius R with n
vertices is R·(1 - cos(π/n)), e.g. 1.2 µm for R = 16 mm, n = 256).

The lower envelope of the section seen along a direction ``e`` (the first boundary
point met by lines parallel to ``e``) is precomputed exactly as a piecewise-linear
function of the line's lateral coordinate ``w = q·p`` (``p`` ⟂ ``e``): between
consecutive vertex projections the set of edges crossing a line is fixed and (the
polygon being simple) they never cross, so one edge is lowest on the whole interval.
Only edges facing -e can be entered first; each is assigned to the intervals it spans
and the lowest per interval wins (O(N·depth) for N vertices, depth = how many front
edges overlap in w: 1 for convex sections, a few for flutes and lobes).

References: ISO 2936 (hex keys), ISO 10664 (hexalobular "Torx" socket profile).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._checks import as_array, check_int, check_positive
from ..exceptions import InputError

__all__ = [
    "CrossSection",
    "Envelope",
    "polar_section",
    "circle_section",
    "rounded_polygon_section",
    "hex_section",
    "torx_section",
    "fluted_section",
]


@dataclass(frozen=True)
class Envelope:
    """Exact lower boundary of a section along direction ``direction`` (unit, (2,)).

    For a line ``{q : q·perp = w}`` the first boundary point met moving along
    ``direction`` has ``q·direction = h0[k] + t·dh[k]`` with
    ``t = (w - w0[k])·inv_dw[k]`` on interval ``k`` (``breaks[k] <= w < breaks[k+1]``);
    its normal interpolates ``n0[k]`` → ``n1[k]`` with the same ``t``.
    """

    direction: np.ndarray
    perp: np.ndarray
    breaks: np.ndarray
    w0: np.ndarray
    inv_dw: np.ndarray
    h0: np.ndarray
    dh: np.ndarray
    n0: np.ndarray
    n1: np.ndarray
    face: np.ndarray

    def __post_init__(self):
        # on interval k everything is linear in w: h = A + B·w, n = (C + D·w, E + F·w);
        # one packed (7, M) table -> one gather per query
        # (round-off slivers narrower than 1 pm are made constant: their huge slopes
        # would make A + B·w lose all digits)
        sliver = np.diff(self.breaks) < 1e-12
        # on a sliver take the edge at the sliver; if the edge itself runs along e (a
        # flat parallel to the line), the line meets its lower end first
        mid = 0.5 * (self.breaks[:-1] + self.breaks[1:])
        along = np.abs(self.inv_dw) > 1e12
        t_mid = np.where(
            along,
            np.where(self.dh < 0.0, 1.0, 0.0),
            np.clip((mid - self.w0) * self.inv_dw, 0.0, 1.0),
        )
        b = np.where(sliver, 0.0, self.inv_dw * self.dh)
        dn = np.where(sliver[:, None], 0.0, (self.n1 - self.n0) * self.inv_dw[:, None])
        n_mid = self.n0 + t_mid[:, None] * (self.n1 - self.n0)
        h_ref = np.where(sliver, self.h0 + t_mid * self.dh, self.h0 - self.w0 * b)
        n_ref = np.where(sliver[:, None], n_mid, self.n0 - self.w0[:, None] * dn)
        table = np.stack(
            [
                h_ref,
                b,
                n_ref[:, 0],
                dn[:, 0],
                n_ref[:, 1],
                dn[:, 1],
                self.face.astype(float),
            ]
        )
        # pad with copies of the end intervals so that searchsorted(..., "right") indexes
        # it directly (w < b0 -> column 0, w >= b_M -> column M + 1; both are masked by
        # ``inside`` except w == b_M, which takes the last interval's values)
        table = np.concatenate([table[:, :1], table, table[:, -1:]], axis=1)
        object.__setattr__(self, "_table", np.ascontiguousarray(table))

    def query(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Hit mask, height along ``direction`` [m], (2, N) unit normals (u, v), face ids."""
        b = self.breaks
        inside = (w >= b[0]) & (w <= b[-1])
        k = np.searchsorted(b, w, side="right")
        a, bb, c, d, e, f, face = self._table.take(k, axis=1)
        h = bb * w
        h += a
        n = np.empty((2, w.size))
        np.multiply(d, w, out=n[0])
        n[0] += c
        np.multiply(f, w, out=n[1])
        n[1] += e
        n /= np.sqrt(n[0] * n[0] + n[1] * n[1])
        return inside, h, n, face.astype(np.int64)


@dataclass(frozen=True)
class CrossSection:
    """A closed CCW polygon with per-edge face ids and end normals.

    Attributes:
        vertices: (N, 2) [m], CCW, edge i runs from vertex i to vertex i+1 (mod N).
        edge_normals: (N, 2, 2) outward unit normals at the start and end of each edge.
        edge_faces: (N,) int face id of each edge.
    """

    vertices: np.ndarray
    edge_normals: np.ndarray
    edge_faces: np.ndarray

    def __post_init__(self):
        v = as_array("vertices", self.vertices, (None, 2))
        if v.shape[0] < 3:
            raise InputError("vertices", v.shape, "at least 3 vertices")
        as_array("edge_normals", self.edge_normals, (v.shape[0], 2, 2))
        as_array("edge_faces", self.edge_faces, (v.shape[0],), dtype=np.int64)
        if self.signed_area() <= 0.0:
            raise InputError("vertices", "<clockwise polygon>", "counter-clockwise vertices")

    def signed_area(self) -> float:
        """Shoelace area [m²] (positive for CCW)."""
        x, y = self.vertices[:, 0], self.vertices[:, 1]
        return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))

    @property
    def area(self) -> float:
        """Enclosed area [m²]."""
        return self.signed_area()

    def centroid(self) -> np.ndarray:
        """(2,) area centroid [m]."""
        x, y = self.vertices[:, 0], self.vertices[:, 1]
        xn, yn = np.roll(x, -1), np.roll(y, -1)
        c = x * yn - xn * y
        a = 0.5 * c.sum()
        return np.array([((x + xn) * c).sum(), ((y + yn) * c).sum()]) / (6.0 * a)

    def transformed(self, rotation: float = 0.0, shift=(0.0, 0.0)) -> CrossSection:
        """The section rotated by ``rotation`` [rad] then shifted by ``shift`` [m]."""
        c, s = np.cos(rotation), np.sin(rotation)
        rot = np.array([[c, -s], [s, c]])
        v = self.vertices @ rot.T + np.asarray(shift, dtype=float)
        n = self.edge_normals @ rot.T
        return CrossSection(v, n, self.edge_faces.copy())

    def envelope(self, direction: np.ndarray) -> Envelope:
        """Exact lower envelope along unit ``direction`` (2,) (see module doc)."""
        e = np.asarray(direction, dtype=float)
        p = np.array([-e[1], e[0]])
        v = self.vertices
        w = v @ p
        h = v @ e
        wn, hn = np.roll(w, -1), np.roll(h, -1)
        dw = wn - w
        breaks = np.unique(w)
        m = breaks.size - 1
        # a line entering the polygon along +e first crosses an edge facing -e; for a CCW
        # polygon the outward normal's e-component equals dw, so front edges have dw < 0
        front = np.flatnonzero(dw < 0.0)
        i0 = np.searchsorted(breaks, wn[front])
        i1 = np.searchsorted(breaks, w[front])
        counts = i1 - i0
        pair_edge = np.repeat(front, counts)
        starts = np.repeat(i0 - np.concatenate(([0], np.cumsum(counts)[:-1])), counts)
        pair_int = starts + np.arange(pair_edge.size)
        mids = 0.5 * (breaks[:-1] + breaks[1:])
        t = (mids[pair_int] - w[pair_edge]) / dw[pair_edge]
        hm = h[pair_edge] + t * (hn - h)[pair_edge]
        order = np.lexsort((hm, pair_int))
        ints, first = np.unique(pair_int[order], return_index=True)
        e_idx = np.empty(m, dtype=np.int64)
        e_idx[ints] = pair_edge[order[first]]
        if ints.size != m:  # only round-off slivers: borrow the nearest covered interval
            near = np.clip(np.searchsorted(ints, np.arange(m)), 0, ints.size - 1)
            e_idx = e_idx[ints[near]]
        return Envelope(
            direction=e,
            perp=p,
            breaks=breaks,
            w0=w[e_idx],
            inv_dw=1.0 / dw[e_idx],
            h0=h[e_idx],
            dh=(hn - h)[e_idx],
            n0=self.edge_normals[e_idx, 0],
            n1=self.edge_normals[e_idx, 1],
            face=self.edge_faces[e_idx],
        )

    def contains(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Point-in-polygon (crossing number) for (N,) points [m]."""
        x0, y0 = self.vertices[:, 0], self.vertices[:, 1]
        x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
        uu, vv = u[:, None], v[:, None]
        straddle = (y0[None, :] > vv) != (y1[None, :] > vv)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = x0 + (vv - y0) * (x1 - x0) / (y1 - y0)
        crossings = np.count_nonzero(straddle & (uu < xc), axis=1)
        return (crossings % 2) == 1

    def support(self, direction: np.ndarray) -> float:
        """max over the section of q·direction [m]."""
        return float(np.max(self.vertices @ np.asarray(direction, dtype=float)))


def polar_section(
    radius: Callable[[np.ndarray], np.ndarray],
    dradius: Callable[[np.ndarray], np.ndarray],
    n: int,
    face_of_angle: Callable[[np.ndarray], np.ndarray],
) -> CrossSection:
    """A star-shaped section r(φ) about the origin, sampled at ``n`` angles.

    Args:
        radius: r(φ) [m] for angles φ [rad].
        dradius: dr/dφ [m/rad].
        n: number of vertices.
        face_of_angle: face id for angles φ (evaluated at edge mid-angles).
    """
    phi = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    r, dr = radius(phi), dradius(phi)
    c, s = np.cos(phi), np.sin(phi)
    verts = np.stack([r * c, r * s], axis=1)
    tan = np.stack([dr * c - r * s, dr * s + r * c], axis=1)
    nrm = np.stack([tan[:, 1], -tan[:, 0]], axis=1)
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    normals = np.stack([nrm, np.roll(nrm, -1, axis=0)], axis=1)
    faces = np.asarray(face_of_angle(phi + np.pi / n), dtype=np.int64)
    return CrossSection(verts, normals, faces)


def circle_section(radius: float, n: int = 720, face_id: int = 0) -> CrossSection:
    """Circle of ``radius`` [m] centred at the origin, one face."""
    r = check_positive("radius", radius, "m")
    return polar_section(
        lambda p: np.full_like(p, r),
        lambda p: np.zeros_like(p),
        n,
        lambda p: np.full(p.shape, face_id),
    )


def rounded_polygon_section(
    inner: np.ndarray,
    corner_radius: float,
    flat_faces: np.ndarray,
    corner_faces: np.ndarray,
    n_arc: int = 12,
) -> CrossSection:
    """Convex polygon ``inner`` (K, 2) [m, CCW] grown by a disc of ``corner_radius`` [m].

    The boundary is K straight flats (flat k joins corner k to corner k+1, face
    ``flat_faces[k]``, normal of the inner edge) and K circular arcs of
    ``corner_radius`` about the inner corners (face ``corner_faces[k]``, radial normals).
    """
    q = as_array("inner", inner, (None, 2))
    rc = check_positive("corner_radius", corner_radius, "m")
    k = q.shape[0]
    edges = np.roll(q, -1, axis=0) - q
    en = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    en /= np.linalg.norm(en, axis=1)[:, None]
    ang = np.arctan2(en[:, 1], en[:, 0])
    verts, normals, faces = [], [], []
    for i in range(k):
        a0 = ang[i - 1]
        a1 = ang[i]
        da = (a1 - a0) % (2.0 * np.pi)
        arc = a0 + da * np.linspace(0.0, 1.0, n_arc + 1)
        nr = np.stack([np.cos(arc), np.sin(arc)], axis=1)
        pts = q[i] + rc * nr
        for j in range(n_arc):
            verts.append(pts[j])
            normals.append([nr[j], nr[j + 1]])
            faces.append(corner_faces[i])
        verts.append(pts[-1])
        normals.append([en[i], en[i]])
        faces.append(flat_faces[i])
    return CrossSection(np.array(verts), np.array(normals), np.array(faces, dtype=np.int64))


def hex_section(
    across_flats: float, corner_radius: float, n_arc: int = 12, face_base: int = 0
) -> CrossSection:
    """Regular hexagon with rounded corners, a flat face (id ``face_base``) facing -v.

    Flats ``face_base + k`` have outward normals at angles -90° + 60°·k; the rounded
    corner between flat k-1 and flat k has id ``face_base + 6 + k``. The straight part
    of each flat is ``(across_flats - 2·corner_radius)/√3`` wide.
    """
    s = check_positive("across_flats", across_flats, "m")
    rc = check_positive("corner_radius", corner_radius, "m")
    if 2.0 * rc >= s:
        raise InputError("corner_radius", rc, f"less than across_flats/2 = {s / 2:g} m")
    rin = (0.5 * s - rc) / np.cos(np.pi / 6.0)
    a = np.deg2rad(-120.0 + 60.0 * np.arange(6))
    inner = rin * np.stack([np.cos(a), np.sin(a)], axis=1)
    # inner corner i sits at -120°+60°i; flat i joins corner i to i+1 (normal -90°+60°i)
    return rounded_polygon_section(
        inner,
        rc,
        flat_faces=face_base + np.arange(6),
        corner_faces=face_base + 6 + np.arange(6),
        n_arc=n_arc,
    )


def torx_section(
    lobe_diameter: float, inner_diameter: float, n: int = 360, face_base: int = 0
) -> CrossSection:
    """Six-lobed ("Torx", ISO 10664 hexalobular) profile, a lobe tip facing -v.

    Model: r(φ) = r_B + (r_A - r_B)·(1 + cos 6(φ - φ0))/2 with r_A, r_B the lobe and
    inner radii [m] and φ0 = -90°: smooth rounded lobes and concave valleys that match
    the standard's A (across lobes) and B (across valleys) dimensions; the exact arc
    construction of ISO 10664 differs by a few tens of µm. Lobe k (id ``face_base+k``)
    is where cos 6(φ-φ0) >= 0 around φ0 + 60°k; valley k (id ``face_base+6+k``) follows.
    """
    ra = 0.5 * check_positive("lobe_diameter", lobe_diameter, "m")
    rb = 0.5 * check_positive("inner_diameter", inner_diameter, "m")
    if rb >= ra:
        raise InputError("inner_diameter", inner_diameter, f"less than lobe_diameter {2 * ra:g} m")
    phi0 = -0.5 * np.pi
    amp = 0.5 * (ra - rb)

    def face(p):
        rel = (p - phi0) % (2.0 * np.pi)
        k = np.floor((rel + np.pi / 6.0) / (np.pi / 3.0)).astype(np.int64) % 6
        lobe = np.cos(6.0 * (p - phi0)) >= 0.0
        valley_k = np.floor(rel / (np.pi / 3.0)).astype(np.int64) % 6
        return np.where(lobe, face_base + k, face_base + 6 + valley_k)

    return polar_section(
        lambda p: rb + amp * (1.0 + np.cos(6.0 * (p - phi0))),
        lambda p: -6.0 * amp * np.sin(6.0 * (p - phi0)),
        n,
        face,
    )


def fluted_section(
    radius: float, flute_depth: float, n_flutes: int = 6, n: int = 480, face_base: int = 0
) -> CrossSection:
    """Fluted handle: r(φ) = R - δ·(1 - cos N(φ - φ0))/2, a land crest facing -v.

    Lands (ids ``face_base + k``) are where cos N(φ-φ0) >= 0, flutes
    (``face_base + N + k``) the rest; φ0 = -90°.
    """
    r0 = check_positive("radius", radius, "m")
    d = check_positive("flute_depth", flute_depth, "m")
    if not d < r0:  # the flute bottom r = R - depth must stay outside the axis
        raise InputError("flute_depth", d, f"less than the radius {r0:g} m")
    m = check_int("n_flutes", n_flutes, 2)
    phi0 = -0.5 * np.pi
    pitch = 2.0 * np.pi / m

    def face(p):
        rel = (p - phi0) % (2.0 * np.pi)
        k = np.floor((rel + 0.5 * pitch) / pitch).astype(np.int64) % m
        land = np.cos(m * (p - phi0)) >= 0.0
        flute_k = np.floor(rel / pitch).astype(np.int64) % m
        return np.where(land, face_base + k, face_base + m + flute_k)

    return polar_section(
        lambda p: r0 - 0.5 * d * (1.0 - np.cos(m * (p - phi0))),
        lambda p: -0.5 * d * m * np.sin(m * (p - phi0)),
        n,
        face,
    )
