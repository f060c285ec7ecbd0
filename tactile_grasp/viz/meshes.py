"""Triangle meshes of catalogue shapes, for the viewer.

The physics never uses these: the simulator ray-casts the exact shapes. The meshes are
built from the same geometry (prism cross-sections, cap outlines), so what you see is
what the pad presses.
"""

from __future__ import annotations

import numpy as np

__all__ = ["shape_mesh"]


def _extrude(poly_uv: np.ndarray, a0: float, a1: float) -> tuple[np.ndarray, np.ndarray]:
    """Prism along object x from a0 to a1 over a (u, v) = (y, z) polygon (star-shaped)."""
    n = len(poly_uv)
    c = poly_uv.mean(axis=0)
    ring0 = np.column_stack([np.full(n, a0), poly_uv])
    ring1 = np.column_stack([np.full(n, a1), poly_uv])
    verts = np.vstack([ring0, ring1, [[a0, *c], [a1, *c]]])
    i = np.arange(n)
    j = (i + 1) % n
    side = np.vstack([np.column_stack([i, j, n + j]), np.column_stack([i, n + j, n + i])])
    cap0 = np.column_stack([np.full(n, 2 * n), j, i])
    cap1 = np.column_stack([np.full(n, 2 * n + 1), n + i, n + j])
    return verts, np.vstack([side, cap0, cap1]).astype(np.uint32)


def _cap(shape) -> tuple[np.ndarray, np.ndarray]:
    b, _ = shape.outline.boundary(128)
    n = len(b)
    top = np.column_stack([b, np.zeros(n)])
    bottom = np.column_stack([b, np.full(n, -shape.height)])
    c = b.mean(axis=0)
    verts = np.vstack([top, bottom, [[*c, 0.0], [*c, -shape.height]]])
    i = np.arange(n)
    j = (i + 1) % n
    side = np.vstack([np.column_stack([i, j, n + j]), np.column_stack([i, n + j, n + i])])
    f_top = np.column_stack([np.full(n, 2 * n), i, j])
    f_bot = np.column_stack([np.full(n, 2 * n + 1), n + j, n + i])
    return verts, np.vstack([side, f_top, f_bot]).astype(np.uint32)


def shape_mesh(shape) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (n, 3) [m] in the object frame, faces (m, 3) uint32) of a shape."""
    from tactile_grasp.objects import shapes as sh

    name = type(shape).__name__
    if name == "ExtrudedPrism":
        return _extrude(np.asarray(shape.section.vertices, float), shape.a0, shape.a1)
    if name == "ButtonCap":
        return _cap(shape)
    if isinstance(shape, sh.TransformedShape):
        v, f = shape_mesh(shape.shape)
        T = np.asarray(shape.transform, float)
        return v @ T[:3, :3].T + T[:3, 3], f
    if isinstance(shape, sh.CompositeShape):
        vs, fs, off = [], [], 0
        for part in shape.parts:
            v, f = shape_mesh(part)
            vs.append(v)
            fs.append(f + off)
            off += len(v)
        return np.vstack(vs), np.vstack(fs).astype(np.uint32)
    hull_pts = getattr(shape, "_hull_points", None)
    if hull_pts is not None:  # pragma: no cover - fallback for new shape kinds
        from scipy.spatial import ConvexHull

        h = ConvexHull(hull_pts)
        return h.points, h.simplices.astype(np.uint32)
    raise TypeError(f"no mesh for shape type {name}")
