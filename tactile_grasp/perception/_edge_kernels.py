"""Compiled per-frame passes of the edge recognition (:mod:`.edges`).

``find_edges`` cost ~30-45 us a frame (~75 us with an edge between surfaces) in the
overhead of some fifty small numpy calls; these kernels do the same arithmetic in one
pass over the neighbour pairs for the lines between surfaces and one for the contact
outline, in one call a frame (:func:`frame_edges`; :func:`contact_boundary` alone
for a frame with at most one surface). The models, their assumptions and units are those of
:mod:`.edges`'s module docstring; the Python side keeps the per-shape cache and the
result records.

Conventions: one frame on a ``rows x cols`` grid, taxels row-major (flat index
``k = r * cols + c``), ``xy`` the ``(2, N)`` taxel centres [m] (rows ``x, y``), ``F``
the ``(rows, cols, 3)`` forces [N] (``fx, fy, fn``), ``labels`` the ``(rows, cols)``
surface labels (-1 off every surface), ``grid_pairs`` the ``(P, 2)`` 4-neighbour
pairs of :mod:`._grid` in its order (the horizontal pairs ``(k, k + 1)`` row by row,
then the vertical pairs ``(k, k + cols)``). Bit for bit with the numpy formulation:
sums of many terms use numpy's pairwise order, ``min``/``max`` propagate NaN as
``np.minimum``/``np.maximum`` do, and the small matrix products of the line fit whose
round-off the minor principal variance amplifies are numba's ``@``, which calls the
same BLAS kernels (numpy's and scipy's OpenBLAS builds); what remains is ~1 ulp of
libm's ``hypot``/``atan2`` against CPython's and numpy's and of the extent along a
line (a plain loop).
``error_model="numpy"``: a division by zero gives inf/nan as numpy would.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._jit import fold_line

__all__ = ["LINE_FIELDS", "surface_lines", "contact_boundary", "frame_edges"]

#: Columns of the ``(L, 17)`` per-line output of :func:`surface_lines`: the labels
#: ``a < b`` and the line's rows ``start:stop`` in the crossings (integers stored as
#: floats), the centroid ``cx, cy`` [m], direction ``ct, st`` and its folded
#: ``angle`` [rad], the in-plane unit ``n_a x n_b`` ``ex, ey``, then the scalar
#: fields of ``SurfaceEdge`` [m, rad].
LINE_FIELDS = (
    "a",
    "b",
    "start",
    "stop",
    "cx",
    "cy",
    "ct",
    "st",
    "angle",
    "ex",
    "ey",
    "length",
    "rms_residual",
    "angle_std",
    "tilt_a",
    "tilt_b",
    "ridge_angle",
)

_HALF_PI = 0.5 * math.pi


@njit(cache=True, error_model="numpy")
def _nmin(a, b):
    """``np.minimum`` of two floats (NaN if either is NaN)."""
    return a if a <= b or a != a else b


@njit(cache=True, error_model="numpy")
def _nmax(a, b):
    """``np.maximum`` of two floats (NaN if either is NaN)."""
    return a if a >= b or a != a else b


@njit(cache=True, error_model="numpy")
def _block_sum(a, lo, n):
    """``a[lo:lo + n].sum()`` for ``n <= 128`` in numpy's order: sequential below 8
    terms, else 8 interleaved partial sums combined pairwise, then the remainder."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[lo + i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - n % 8:
        k = lo + i
        r0 += a[k]
        r1 += a[k + 1]
        r2 += a[k + 2]
        r3 += a[k + 3]
        r4 += a[k + 4]
        r5 += a[k + 5]
        r6 += a[k + 6]
        r7 += a[k + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit(cache=True, error_model="numpy")
def _pairwise_sum(a):
    """``a.sum()`` of a ``(n,)`` array in numpy's pairwise order, bit for bit: blocks
    of up to 128 terms (:func:`_block_sum`), longer runs split in two halves (the first
    a multiple of 8 terms) summed separately. The halving runs on an explicit stack
    (numba's cache does not keep recursive functions)."""
    n = a.size
    if n <= 128:
        return _block_sum(a, 0, n)
    node_lo = np.empty(128, np.int64)  # pending runs: start, length, halves summed
    node_n = np.empty(128, np.int64)
    node_done = np.empty(128, np.bool_)
    sums = np.empty(128)
    top, n_sums = 1, 0
    node_lo[0], node_n[0], node_done[0] = 0, n, False
    while top:
        top -= 1
        lo, m, done = node_lo[top], node_n[top], node_done[top]
        if m <= 128:
            sums[n_sums] = _block_sum(a, lo, m)
            n_sums += 1
        elif done:
            n_sums -= 1
            sums[n_sums - 1] += sums[n_sums]
        else:
            h = m // 2
            h -= h % 8
            node_lo[top], node_n[top], node_done[top] = lo, m, True
            node_lo[top + 1], node_n[top + 1], node_done[top + 1] = lo + h, m - h, False
            node_lo[top + 2], node_n[top + 2], node_done[top + 2] = lo, h, False
            top += 3
    return sums[0]


@njit(cache=True, error_model="numpy")
def _fit_line(F, labels, xy, normals, a, b, pairs, cents, pitch, out, crossings):
    """Line between surfaces ``a`` and ``b`` from the neighbour pairs ``pairs``
    (``(m, 2)`` taxels ``i, j``): the sub-taxel zero crossings of the area-mixing
    ratio ``r`` and their weighted total-least-squares line (see :mod:`.edges`).

    Writes the crossings [m] into ``crossings`` (``(m, 2)``) and the line's
    :data:`LINE_FIELDS` from ``cx`` on into ``out`` (``(13,)``); returns False when
    the pairs carry no weight (fewer than two, or ``sum(w) <= 0``) and nothing was
    fitted.
    """
    m = pairs.shape[0]
    fl = F.reshape(-1, 3)
    lab = labels.ravel()
    na0, na1, na2 = normals[a, 0], normals[a, 1], normals[a, 2]
    nb0, nb1, nb2 = normals[b, 0], normals[b, 1], normals[b, 2]
    c = na0 * nb0 + na1 * nb1 + na2 * nb2
    im = 1.0 / max(1.0 - c, 1e-12)
    ip = 1.0 / (1.0 + c)
    dmp = np.empty((2, 3))  # rows d_minus, d_plus: r = (F.d_minus) / (F.d_plus)
    dmp[0, 0], dmp[0, 1], dmp[0, 2] = (nb0 - na0) * im, (nb1 - na1) * im, (na2 - nb2) * im
    dmp[1, 0], dmp[1, 1], dmp[1, 2] = -(na0 + nb0) * ip, -(na1 + nb1) * ip, (na2 + nb2) * ip
    fij = np.empty((2 * m, 3))  # forces of the pairs' taxels i, then of their taxels j
    for q in range(m):
        for e in range(3):
            fij[q, e] = fl[pairs[q, 0], e]
            fij[m + q, e] = fl[pairs[q, 1], e]
    pm = dmp @ fij.T
    pts = np.empty((2, m))
    w = np.empty(m)
    for q in range(m):
        i, j = pairs[q, 0], pairs[q, 1]
        ri = _nmin(_nmax(pm[0, q] / _nmax(pm[1, q], 1e-300), -1.0), 1.0)
        rj = _nmin(_nmax(pm[0, m + q] / _nmax(pm[1, m + q], 1e-300), -1.0), 1.0)
        sign = 0.5 if lab[i] == a else -0.5
        t = _nmin(_nmax(0.5 + sign * (ri + rj), 0.0), 1.0)
        pts[0, q] = xy[0, i] + t * (xy[0, j] - xy[0, i])
        pts[1, q] = xy[1, i] + t * (xy[1, j] - xy[1, i])
        w[q] = _nmin(fij[q, 2], fij[m + q, 2])
    wsum = _pairwise_sum(w)
    if m < 2 or wsum <= 0.0:
        return False
    crossings[:] = pts.T
    centre = pts @ w
    cx, cy = centre[0] / wsum, centre[1] / wsum
    d = np.empty((2, m))
    for q in range(m):
        d[0, q] = pts[0, q] - cx
        d[1, q] = pts[1, q] - cy
    cov = (d * w) @ d.T
    sxx, sxy, syy = cov[0, 0] / wsum, cov[0, 1] / wsum, cov[1, 1] / wsum
    theta = 0.5 * math.atan2(2.0 * sxy, sxx - syy)
    half = math.hypot(0.5 * (sxx - syy), sxy)
    minor = max(0.5 * (sxx + syy) - half, 0.0)
    major = 0.5 * (sxx + syy) + half
    floor = (0.1 * pitch) ** 2  # crossing position uncertainty, at least 0.1 pitch
    # A scatter without extent (round-off only: one weighted crossing) has no direction.
    tiny = (1e-6 * pitch) ** 2
    angle_std = math.inf
    if m > 2 and major > tiny:
        angle_std = math.sqrt((minor + floor) / ((m - 2) * major))
    ct, st = math.cos(theta), math.sin(theta)
    lo, hi = math.inf, -math.inf  # extent along the line
    for q in range(m):
        along = ct * d[0, q] + st * d[1, q]
        lo, hi = _nmin(lo, along), _nmax(hi, along)
    # In-plane unit vector from a's side towards b's side.
    side = (cents[b, 0] - cents[a, 0]) * -st + (cents[b, 1] - cents[a, 1]) * ct
    dab0, dab1 = (-st, ct) if side >= 0 else (st, -ct)
    e0 = na1 * nb2 - na2 * nb1
    e1 = na2 * nb0 - na0 * nb2
    e2 = na0 * nb1 - na1 * nb0
    en = math.sqrt(e0**2 + e1**2 + e2**2)
    ex_in = ey_in = np.nan
    tilt_a = tilt_b = 0.0
    if en > 1e-12:
        sgn = 1.0 if e0 * ct + e1 * st >= 0 else -1.0
        ex, ey, ez = sgn * e0 / en, sgn * e1 / en, sgn * e2 / en
        eh = math.hypot(ex, ey)
        if eh > 1e-300:
            ex_in, ey_in = ex / eh, ey / eh
        # w = unit(z - (z.e) e), d = e x w, oriented towards b.
        wx, wy, wz = -ez * ex, -ez * ey, 1.0 - ez * ez
        wn = math.sqrt(wx * wx + wy * wy + wz * wz)
        wx, wy, wz = wx / wn, wy / wn, wz / wn
        dx, dy, dz = ey * wz - ez * wy, ez * wx - ex * wz, ex * wy - ey * wx
        if dx * dab0 + dy * dab1 < 0:
            dx, dy, dz = -dx, -dy, -dz
        tilt_a = math.atan2(na0 * dx + na1 * dy + na2 * dz, na0 * wx + na1 * wy + na2 * wz)
        tilt_b = math.atan2(-(nb0 * dx + nb1 * dy + nb2 * dz), nb0 * wx + nb1 * wy + nb2 * wz)
    out[0], out[1], out[2], out[3] = cx, cy, ct, st
    out[4] = fold_line(theta)
    out[5], out[6] = ex_in, ey_in
    out[7] = hi - lo
    out[8] = math.sqrt(minor)
    out[9] = angle_std
    out[10], out[11] = tilt_a, tilt_b
    out[12] = math.pi - (tilt_a + tilt_b)
    return True


@njit(cache=True, error_model="numpy")
def surface_lines(F, labels, normals, xy, grid_pairs, n_surfaces, pitch):
    """Lines between the surfaces of one frame (:mod:`.edges`: area-mixing crossings
    and their weighted total-least-squares line).

    The neighbour pairs whose two taxels lie on different surfaces are grouped by
    label pair ``(a, b)``, ``a < b``, in increasing order of ``a * n_surfaces + b``,
    the pairs of a group in grid order; a group whose pairs carry no weight gives no
    line. ``normals``: ``(n_surfaces, 3)`` unit contact normals; ``pitch`` [m].

    Returns ``(values, crossings)``: ``(L, 17)`` :data:`LINE_FIELDS` of the ``L``
    lines and the ``(M, 2)`` crossings [m] of all lines, line by line.
    """
    rows, cols = labels.shape
    k = n_surfaces
    lab = labels.ravel()
    # The straddling pairs, counting-sorted by label-pair code (stable: grid order).
    sel = np.empty(grid_pairs.shape[0], np.int64)
    codes = np.empty(grid_pairs.shape[0], np.int64)
    count = np.zeros(k * k + 1, np.int64)
    n_sel = 0
    for p in range(grid_pairs.shape[0]):
        li, lj = lab[grid_pairs[p, 0]], lab[grid_pairs[p, 1]]
        if li != lj and li >= 0 and lj >= 0:
            sel[n_sel] = p
            codes[n_sel] = min(li, lj) * k + max(li, lj)
            count[codes[n_sel] + 1] += 1
            n_sel += 1
    for c in range(k * k):
        count[c + 1] += count[c]
    pairs = np.empty((n_sel, 2), np.int64)
    fill = count[:-1].copy()
    for q in range(n_sel):
        pairs[fill[codes[q]]] = grid_pairs[sel[q]]
        fill[codes[q]] += 1
    # Unweighted label centroids [m] orient the tilt directions.
    cents = np.zeros((k, 3))
    for q in range(rows * cols):
        if 0 <= lab[q] < k:
            cents[lab[q], 0] += xy[0, q]
            cents[lab[q], 1] += xy[1, q]
            cents[lab[q], 2] += 1.0
    for s in range(k):
        n = max(cents[s, 2], 1.0)
        cents[s, 0] /= n
        cents[s, 1] /= n
    n_groups = 0
    for c in range(k * k):
        n_groups += count[c + 1] > count[c]
    values = np.empty((n_groups, len(LINE_FIELDS)))
    crossings = np.empty((n_sel, 2))
    n_lines = n_rows = 0
    for c in range(k * k):
        lo, hi = count[c], count[c + 1]
        if hi == lo:
            continue
        a, b = divmod(c, k)
        row = values[n_lines]
        if _fit_line(
            F, labels, xy, normals, a, b, pairs[lo:hi], cents, pitch,
            row[4:], crossings[n_rows : n_rows + hi - lo],
        ):  # fmt: skip
            row[0], row[1], row[2], row[3] = a, b, n_rows, n_rows + hi - lo
            n_rows += hi - lo
            n_lines += 1
    return values[:n_lines], crossings[:n_rows]


@njit(cache=True, error_model="numpy")
def contact_boundary(F, contact, valid, labels, xy, grid_pairs, rldu, level):
    """Sub-taxel outer outline of the contact (:mod:`.edges`).

    For each neighbour pair (grid order) with one contact and one non-contact taxel,
    both ``valid``: the point [m] where ``fn`` crosses ``level`` [N] by linear
    interpolation from the inside taxel, the outline direction [rad] at the inside
    taxel, perpendicular to the central-difference ``fn`` gradient (``rldu``: the
    ``(4, N)`` right, left, down and up neighbours, clamped at the pad border),
    ``atan2(-gx, gy)`` folded as ``(a + pi/2) mod pi - pi/2``, and the inside taxel's
    label.

    Returns ``(truncated, points, tangent_angle, surface)``: whether a contact taxel
    lies on the pad border, ``(m, 2)``, ``(m,)`` and ``(m,)`` labels (their dtype).
    """
    rows, cols = contact.shape
    fn = F.reshape(-1, 3)[:, 2]
    ct = contact.ravel()
    ok = valid.ravel()
    lab = labels.ravel()
    truncated = False
    for c in range(cols):
        truncated |= ct[c] | ct[(rows - 1) * cols + c]
    for r in range(rows):
        truncated |= ct[r * cols] | ct[r * cols + cols - 1]
    # The outline's pairs (branch-free compaction: the test is unpredictable).
    hits = np.empty(grid_pairs.shape[0], np.int64)
    m = 0
    for p in range(grid_pairs.shape[0]):
        i, j = grid_pairs[p, 0], grid_pairs[p, 1]
        hits[m] = p
        m += (ct[i] ^ ct[j]) & ok[i] & ok[j]
    points = np.empty((m, 2))
    angle = np.empty(m)
    surface = np.empty(m, lab.dtype)
    for q in range(m):
        i, o = grid_pairs[hits[q], 0], grid_pairs[hits[q], 1]
        if ct[o]:
            i, o = o, i
        fi, fo = fn[i], fn[o]
        t = _nmin(_nmax((fi - level) / _nmax(fi - fo, 1e-300), 0.0), 1.0)
        points[q, 0] = xy[0, i] + t * (xy[0, o] - xy[0, i])
        points[q, 1] = xy[1, i] + t * (xy[1, o] - xy[1, i])
        right, left, down, up = rldu[0, i], rldu[1, i], rldu[2, i], rldu[3, i]
        # 1 fr - 1 fl + 0 fd + 0 fu: the matrix product of the numpy formulation
        # (a non-finite unused neighbour makes the gradient NaN there too).
        gx = fn[right] - fn[left] + 0.0 * fn[down] + 0.0 * fn[up]
        gy = 0.0 * fn[right] + 0.0 * fn[left] + fn[down] - fn[up]
        sx, sy = xy[0, right] - xy[0, left], xy[1, down] - xy[1, up]
        gx *= 1.0 / sx if sx > 0 else 0.0
        gy *= 1.0 / sy if sy > 0 else 0.0
        # x % pi (numpy's and Python's) for x in [-pi/2, 3pi/2]: x + pi below 0,
        # x - pi from pi on (exact, as fmod's), x otherwise.
        x = math.atan2(-gx, gy) + _HALF_PI
        if x < 0.0:
            x += math.pi
        elif x >= math.pi:
            x -= math.pi
        angle[q] = x - _HALF_PI
        surface[q] = lab[i]
    return truncated, points, angle, surface


@njit(cache=True, error_model="numpy")
def frame_edges(F, labels, normals, contact, valid, xy, grid_pairs, rldu, n_surfaces, pitch, level):
    """:func:`surface_lines` and :func:`contact_boundary` of one frame in one call:
    ``(values, crossings, truncated, points, tangent_angle, surface)``."""
    values, crossings = surface_lines(F, labels, normals, xy, grid_pairs, n_surfaces, pitch)
    truncated, points, angle, surface = contact_boundary(
        F, contact, valid, labels, xy, grid_pairs, rldu, level
    )
    return values, crossings, truncated, points, angle, surface
