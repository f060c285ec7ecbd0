"""Compiled per-frame pass of the contact summaries (:mod:`.summary`).

The summaries cost the per-call overhead of a few dozen small numpy operations and a
Python loop per surface (issue 5); this numba kernel does the same arithmetic in one
pass over the taxels plus one per elongated group, so a frame costs one call. The
model, its assumptions and its units are those of :mod:`.summary`'s module docstring;
the Python side keeps the grid cache and builds the result records.

Conventions: one frame of a ``rows x cols`` pad, row-major flat index
``i = r * cols + c``; taxel ``i`` at ``(xy[0, i], xy[1, i])`` [m]; ``labels`` the
surface index per taxel (``-1`` off-contact), ``k`` surfaces; group ``j < k`` is
surface ``j`` and group ``k`` the whole contact. The sums run over the taxels in flat
order and the scalar formulas are evaluated in the order of the former numpy/Python
code, so the results equal it up to the round-off of the summation order.
``error_model="numpy"``: a division by zero gives inf/nan as numpy would (the callers
of the divisions test the denominators first, as the Python code did).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._jit import fold_end, fold_line

__all__ = ["summary_pass"]


@njit(cache=True, error_model="numpy")
def _pmax(a, b):
    """Python's ``max(a, b)``: ``b`` only when ``b > a`` (so a NaN ``a`` is kept)."""
    return b if b > a else a


@njit(cache=True, error_model="numpy")
def _centre_line(lab, w, xy, rows, cols, j, k, theta):
    """``(found, angle [rad])``: the orientation of group ``j`` from its centre line.

    The pressure-weighted centre of each cross-section (taxel column when ``theta``
    runs along x, row otherwise) not touching the pad border across the axis; a
    weighted least-squares line through them (at least 3) gives the angle, folded to
    ``(-pi/2, pi/2]``. Not found (keep ``theta``) with fewer than 3 centres or when
    they do not spread along the axis.
    """
    along_x = abs(math.cos(theta)) >= abs(math.sin(theta))
    ns = cols if along_x else rows
    wsl = np.zeros(ns)  # per cross-section: weight [N],
    swa = np.zeros(ns)  # weighted position across the axis [N m],
    swp = np.zeros(ns)  # weighted position along it [N m],
    n_cut = np.zeros(ns, np.int64)  # taxels on the pad border across the axis
    for r in range(rows):
        for c in range(cols):
            i = r * cols + c
            li = lab[i]
            if (li < 0) if j == k else (li != j):
                continue
            wi = w[i]
            if along_x:
                s, pos, across, edge = c, xy[0, i], xy[1, i], r == 0 or r == rows - 1
            else:
                s, pos, across, edge = r, xy[1, i], xy[0, i], c == 0 or c == cols - 1
            wsl[s] += wi
            swa[s] += wi * across
            swp[s] += wi * pos
            if edge:
                n_cut[s] += 1
    n_pts = 0
    wt = mp = ma = 0.0
    for s in range(ns):
        a = wsl[s]
        if a > 0 and n_cut[s] == 0:
            n_pts += 1
            wt += a
            mp += a * (swp[s] / a)
            ma += a * (swa[s] / a)
    if n_pts < 3:
        return False, 0.0
    mp /= wt
    ma /= wt
    den = num = 0.0
    for s in range(ns):
        a = wsl[s]
        if a > 0 and n_cut[s] == 0:
            dp = swp[s] / a - mp
            den += a * dp * dp
            num += a * dp * (swa[s] / a - ma)
    if den <= 0:
        return False, 0.0
    slope = num / den
    t = math.atan(slope) if along_x else math.atan2(1.0, slope)
    return True, fold_line(t)


@njit(cache=True, error_model="numpy")
def summary_pass(labels, normal_force, forces, normals, xy, pitch):
    """Summaries of the ``k`` surfaces and of the whole contact (group ``k``).

    Args:
        labels: ``(rows, cols)`` int surface labels, ``-1`` off-contact.
        normal_force: ``(rows, cols)`` normal-projected force ``p`` [N]; the weights
            are ``w = max(p, 0)``.
        forces: ``(rows, cols, 3)`` frame forces ``(fx, fy, fn)`` [N].
        normals: ``(k, 3)`` unit surface normals [-].
        xy: ``(2, rows * cols)`` taxel centres [m].
        pitch: taxel pitch [m].

    Returns ``(geo, vec, scalars)``, one entry per group: ``geo`` ``(k + 1, 4, 2)``
    rows centre of pressure [m], principal moments [m^2] (major first) and the
    ``(2, 2)`` principal axes (columns major, minor) [-]; ``vec`` ``(k + 1, 2, 3)``
    rows normal [-] (the surfaces', then the unit summed contact direction
    ``(-fx, -fy, fn)``) and summed ``(fx, fy, fn)`` [N]; ``scalars`` ``(k + 1, 6)``
    columns taxel count [-], projected area [m^2], area [m^2], orientation [rad],
    normal force [N], torsion [N m]. A group without weight (``sum w <= 0``) has NaN
    centroid, moments, axes, area and orientation and zero normal force and torsion.
    """
    rows, cols = labels.shape
    k = normals.shape[0]
    lab = labels.ravel()
    nf = normal_force.ravel()
    f = forces.reshape(rows * cols, 3)
    w = np.empty(rows * cols)
    # Per group: w (1, x, y, xx, xy, yy) | (fx, fy, fn) x (1, x, y) | border taxels, taxels.
    acc = np.zeros((k + 1, 17))
    for r in range(rows):
        for c in range(cols):
            i = r * cols + c
            wi = _pmax(nf[i], 0.0)
            w[i] = wi
            li = lab[i]
            if li < 0:
                continue
            if li >= k:
                raise IndexError("surface label out of range")
            x = xy[0, i]
            y = xy[1, i]
            fx = f[i, 0]
            fy = f[i, 1]
            fn = f[i, 2]
            on_border = r == 0 or r == rows - 1 or c == 0 or c == cols - 1
            for g in (li, k):
                a = acc[g]
                a[0] += wi
                a[1] += x * wi
                a[2] += y * wi
                a[3] += (x * x) * wi
                a[4] += (x * y) * wi
                a[5] += (y * y) * wi
                a[6] += fx
                a[7] += fx * x
                a[8] += fx * y
                a[9] += fy
                a[10] += fy * x
                a[11] += fy * y
                a[12] += fn
                a[13] += fn * x
                a[14] += fn * y
                if on_border:
                    a[15] += 1.0
                a[16] += 1.0
    geo = np.empty((k + 1, 4, 2))
    vec = np.empty((k + 1, 2, 3))
    scalars = np.empty((k + 1, 6))
    centroid, moments, axes = geo[:, 0], geo[:, 1], geo[:, 2:]
    normal, total = vec[:, 0], vec[:, 1]
    normal[:k] = normals
    tx, ty, tz = -acc[k, 6], -acc[k, 9], acc[k, 12]  # the whole contact's direction
    tn = _pmax(math.sqrt(tx * tx + ty * ty + tz * tz), 1e-300)
    normal[k, 0] = tx / tn
    normal[k, 1] = ty / tn
    normal[k, 2] = tz / tn
    theta = np.empty(k + 1)
    elong = np.zeros(k + 1, np.bool_)
    for j in range(k + 1):
        a = acc[j]
        s = a[0] if a[0] > 0 else 1.0
        cx = a[1] / s
        cy = a[2] / s
        sxx = a[3] / s - cx * cx
        sxy = a[4] / s - cx * cy
        syy = a[5] / s - cy * cy
        h = math.hypot(0.5 * (sxx - syy), sxy)
        m = 0.5 * (sxx + syy)
        theta[j] = fold_end(0.5 * math.atan2(2.0 * sxy, sxx - syy))
        centroid[j, 0] = cx
        centroid[j, 1] = cy
        moments[j, 0] = m + h
        moments[j, 1] = _pmax(m - h, 0.0)
        # Only contacts cut by the pad border (a tool crossing the pad): for a contact
        # inside the pad the moments are unbiased, and the centres of an ellipse's
        # chords lie on a conjugate diameter rather than on its axis.
        elong[j] = (m + h) > 4.0 * _pmax(m - h, 1e-30) and a[15] > 0 and (j == k or k == 1)
    orient = theta.copy()  # refined by the centre lines below
    for j in range(k + 1):
        if not elong[j]:
            continue
        if j == k and k == 1 and elong[0]:
            orient[k] = orient[0]  # one surface: the whole contact is the same taxel set
            continue
        ok, t = _centre_line(lab, w, xy, rows, cols, j, k, theta[j])
        if ok:
            orient[j] = t
    area_unit = pitch * pitch
    for j in range(k + 1):
        a = acc[j]
        total[j, 0] = a[6]
        total[j, 1] = a[9]
        total[j, 2] = a[12]
        count = a[16]
        proj = count * area_unit
        sc = scalars[j]
        sc[0] = count
        sc[1] = proj
        if a[0] <= 0:
            centroid[j] = np.nan
            axes[j] = np.nan
            moments[j] = np.nan
            sc[2] = np.nan
            sc[3] = np.nan
            sc[4] = 0.0
            sc[5] = 0.0
            continue
        ca = math.cos(orient[j])
        sa = math.sin(orient[j])
        axes[j, 0, 0] = ca
        axes[j, 0, 1] = -sa
        axes[j, 1, 0] = sa
        axes[j, 1, 1] = ca
        # Moments about the pad origin of F_pad = (fx, fy, -fn) at (x, y, 0), shifted
        # to the centroid c = (cx, cy, 0): M_c = M_o - c x F_pad.
        cx = centroid[j, 0]
        cy = centroid[j, 1]
        fx, fy, fz = a[6], a[9], a[12]
        mcx = -a[14] + cy * fz
        mcy = a[13] - cx * fz
        mcz = (a[10] - a[8]) - (cx * fy - cy * fx)
        n = normal[j]
        sc[2] = proj / _pmax(n[2], 1e-12)
        sc[3] = orient[j]
        sc[4] = a[0]
        sc[5] = mcx * n[0] + mcy * n[1] + mcz * n[2]
    return geo, vec, scalars
