"""Compiled per-frame passes of :mod:`tactile_grasp.perception.segment` (numba).

Each kernel computes exactly what the numpy formulation it replaced did (see the
docstrings in ``segment.py`` for the model); the inputs are the frame's contiguous
``(3, N)`` rows ``fx, fy, fn`` [N] and the pad shape's cached neighbour tables. Sums run
in taxel order, as :func:`numpy.bincount` does, so the per-component sums are the same
numbers; the connected components are numbered in raster order of their first taxel,
as :func:`scipy.ndimage.label` numbers them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def frame_rows(f):
    """``(ft, f0, nan, n_inf)`` of a (rows, cols, 3) frame: its (3, N) rows ``fx, fy,
    fn`` and a copy of the frame, both with the invalid taxels (any NaN component)
    zeroed, the (N,) invalid mask and the number of inf values (the caller raises)."""
    rows, cols, nc = f.shape
    n = rows * cols
    ft = np.empty((nc, n))
    f0 = np.empty((rows, cols, nc))
    nan = np.zeros(n, np.bool_)
    n_inf = 0
    for r in range(rows):
        for q in range(cols):
            i = r * cols + q
            bad = False
            for k in range(nc):
                v = f[r, q, k]
                if np.isnan(v):
                    bad = True
                elif np.isinf(v):
                    n_inf += 1
            nan[i] = bad
            for k in range(nc):
                v = 0.0 if bad else f[r, q, k]
                ft[k, i] = v
                f0[r, q, k] = v
    return ft, f0, nan, n_inf


@njit(cache=True, error_model="numpy")
def _find(parent, i):
    """Root of ``i`` in the union-find forest ``parent`` (with path halving)."""
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@njit(cache=True, error_model="numpy")
def _select(values, rank):
    """The element of ``values`` at ``rank`` in sorted order (as
    ``np.partition(values, rank)[rank]``), by quickselect on a copy."""
    a = values.copy()
    lo, hi = 0, a.size - 1
    while lo < hi:
        pivot = a[(lo + hi) // 2]
        i, j = lo, hi
        while i <= j:
            while a[i] < pivot:
                i += 1
            while a[j] > pivot:
                j -= 1
            if i <= j:
                a[i], a[j] = a[j], a[i]
                i += 1
                j -= 1
        if rank <= j:
            hi = j
        elif rank >= i:
            lo = i
        else:
            return a[rank]
    return a[rank]


@njit(cache=True, error_model="numpy")
def _components(nodes, pair_i, pair_j, linked, out):
    """Connected components of the graph on ``nodes`` (N,) bool whose edges are the
    pairs ``(pair_i[k], pair_j[k])`` with ``linked[k]``; ``out`` (N,) gets labels
    ``1..n`` numbered by each component's first taxel (raster order), 0 off ``nodes``.
    Returns ``n``."""
    n_tax = nodes.size
    parent = np.arange(n_tax)
    for k in range(pair_i.size):
        if linked[k]:
            a, b = pair_i[k], pair_j[k]
            if nodes[a] and nodes[b]:
                ra, rb = _find(parent, a), _find(parent, b)
                if ra != rb:
                    if ra < rb:
                        parent[rb] = ra
                    else:
                        parent[ra] = rb
    n = 0
    root_label = np.zeros(n_tax, dtype=np.intp)
    for i in range(n_tax):
        if not nodes[i]:
            out[i] = 0
            continue
        r = _find(parent, i)
        if root_label[r] == 0:
            n += 1
            root_label[r] = n
        out[i] = root_label[r]
    return n


#: fewest unloaded taxels whose shear gives the tangential noise level [-]; on a pad
#: with fewer (a contact over nearly all of it) the contact's own shear gives it
#: (:func:`contact_shear_noise`)
MIN_UNLOADED = 8
#: ``median |a - 2b + c| / SECOND_DIFF_MAD`` is the standard deviation of white noise
#: (the second difference of three taxels has ``sqrt(6)`` times its spread) [-]
SECOND_DIFF_MAD = 0.6744897501960817 * math.sqrt(6.0)


@njit(cache=True, error_model="numpy")
def contact_pass(ft, nbr4t, relative_threshold, noise_sigmas, contact_threshold):
    """The contact part of :func:`front`: ``(cf, thr, peak, ut, mag, inv_mag, sigma_t,
    n_cf)``, the contact taxels (N,) bool, threshold [N], peak ``fn`` [N], unit forces
    (3, N) and ``|F|`` (N,) as :func:`front` returns them, ``1/|F|`` on the contact (0
    off it), the tangential noise level [N] and the number of contact taxels (before
    the low threshold's growth; 0, or a peak ``fn <= 0``: ``ut``, ``inv_mag`` and
    ``sigma_t`` zero). The line splits (:func:`segment.segment_ridge`,
    :func:`segment.segment_valley`) need only this."""
    n = ft.shape[1]
    fn = ft[2]
    peak = -np.inf
    for i in range(n):
        if fn[i] > peak:
            peak = fn[i]
    low = -1.0
    use_low = False
    if contact_threshold < 0.0:
        thr = relative_threshold * peak
        if noise_sigmas > 0.0:
            half = n // 2
            med = _select(fn, half)
            sigma = 1.4826 * _select(np.abs(fn - med), half)
            if sigma > 0.0:
                low = max(thr, min(med + sigma, 0.25 * peak))
                thr = max(thr, min(noise_sigmas * sigma + med, 0.25 * peak))
                use_low = True
    else:
        thr = contact_threshold
    cf = fn > thr
    ut = np.zeros((3, n))
    mag = np.zeros(n)
    n_cf = 0
    for i in range(n):
        if cf[i]:
            n_cf += 1
    if peak <= 0.0 or n_cf == 0:
        return cf, thr, peak, ut, mag, np.zeros(n), 0.0, n_cf
    if use_low and low < thr:
        grown = cf.copy()
        for i in range(n):
            if not cf[i] and fn[i] > low:
                for k in range(4):
                    j = nbr4t[k, i]
                    if j >= 0 and cf[j]:
                        grown[i] = True
                        break
        cf = grown
    inv_mag = np.zeros(n)
    off_sum = 0.0
    n_off = 0
    for i in range(n):
        s2 = ft[0, i] * ft[0, i] + ft[1, i] * ft[1, i]
        m = math.sqrt(s2 + ft[2, i] * ft[2, i])
        mag[i] = m
        if cf[i]:
            inv_mag[i] = 1.0 / m
            ut[0, i] = ft[0, i] * inv_mag[i]
            ut[1, i] = ft[1, i] * inv_mag[i]
            ut[2, i] = ft[2, i] * inv_mag[i]
        else:
            off_sum += s2
            n_off += 1
    sigma_t = 0.0
    if noise_sigmas > 0.0 and n_off >= MIN_UNLOADED:
        sigma_t = math.sqrt(off_sum / (2 * n_off))
    elif noise_sigmas > 0.0:  # a contact over (nearly) the whole pad
        sigma_t = contact_shear_noise(ft, cf, nbr4t)
    return cf, thr, peak, ut, mag, inv_mag, sigma_t, n_cf


@njit(cache=True, error_model="numpy")
def contact_shear_noise(ft, cf, nbr4t):
    """Tangential noise level [N] (per component) from the contact's own shear: the
    median absolute second difference of ``fx`` and ``fy`` over every three contact
    taxels in a row or a column, over ``SECOND_DIFF_MAD``. A smooth shear field (a
    uniform or linearly varying stick shear, a face's pressure gradient times its
    tilt) has none; an edge's step gives the few largest, which the median ignores.
    0 with fewer than ``MIN_UNLOADED`` such differences. ``nbr4t`` (4, N): the
    up, down, left and right neighbours (-1 off the pad)."""
    n = ft.shape[1]
    d = np.empty(4 * n)
    m = 0
    for i in range(n):
        if not cf[i]:
            continue
        for a in (0, 2):  # up and down, left and right
            j, k = nbr4t[a, i], nbr4t[a + 1, i]
            if j < 0 or k < 0 or not cf[j] or not cf[k]:
                continue
            for c in range(2):
                d[m] = abs(ft[c, j] - 2.0 * ft[c, i] + ft[c, k])
                m += 1
    if m < MIN_UNLOADED:
        return 0.0
    return _select(d[:m], m // 2) / SECOND_DIFF_MAD


@njit(cache=True, error_model="numpy")
def front(
    ft, nan_flat, pair_i, pair_j, nbr4t, relative_threshold, noise_sigmas,
    contact_threshold, edge_angle, max_extra,
):  # fmt: skip
    """Contact mask, unit forces, direction links and both component labellings.

    Args:
        ft: (3, N) rows ``fx, fy, fn`` [N] (invalid taxels zeroed).
        nan_flat: (N,) bool invalid taxels (all False when none).
        pair_i, pair_j: (P,) the 4-neighbour pairs; ``nbr4t`` (4, N) the
            4-neighbours (-1 off the pad).
        relative_threshold, noise_sigmas: the automatic threshold's parameters.
        contact_threshold: the given threshold [N], or a negative number for the
            automatic one.
        edge_angle, max_extra: link angle and its largest noise allowance [rad].

    Returns:
        ``(cf, thr, peak, ut, mag, sigma_t, comp, n_comp, reg, n_reg, linked)``:
        contact taxels (N,) bool, threshold [N], peak ``fn`` [N], unit forces (3, N) (0
        off-contact), ``|F|`` (N,), tangential noise level [N],
        linked-graph labels (N,) and count, contact-region labels (N,) (4-connected
        ``cf | nan``) and count, the direction links (P,) bool of the pairs (empty
        without contact).
    """
    n = ft.shape[1]
    cf, thr, peak, ut, mag, inv_mag, sigma_t, n_cf = contact_pass(
        ft, nbr4t, relative_threshold, noise_sigmas, contact_threshold
    )
    comp = np.zeros(n, dtype=np.intp)
    reg = np.zeros(n, dtype=np.intp)
    if peak <= 0.0 or n_cf == 0:
        return cf, thr, peak, ut, mag, 0.0, comp, 0, reg, 0, np.zeros(0, dtype=np.bool_)
    n_p = pair_i.size
    linked = np.zeros(n_p, dtype=np.bool_)
    cos_edge = math.cos(edge_angle)
    cap = edge_angle + max_extra
    for k in range(n_p):
        a, b = pair_i[k], pair_j[k]
        dot = ut[0, a] * ut[0, b] + ut[1, a] * ut[1, b] + ut[2, a] * ut[2, b]
        if sigma_t > 0.0:
            tol = edge_angle + 2.0 * sigma_t * math.sqrt(
                inv_mag[a] * inv_mag[a] + inv_mag[b] * inv_mag[b]
            )
            linked[k] = dot > math.cos(min(tol, cap))
        else:
            linked[k] = dot > cos_edge
    n_comp = _components(cf, pair_i, pair_j, linked, comp)
    region = cf | nan_flat
    all_pairs = np.ones(n_p, dtype=np.bool_)
    n_reg = _components(region, pair_i, pair_j, all_pairs, reg)
    return cf, thr, peak, ut, mag, sigma_t, comp, n_comp, reg, n_reg, linked


@njit(cache=True, error_model="numpy")
def comp_sums(comp, n_bins, ft):
    """Taxel counts and summed ``fx, fy, fn`` per component label ``0..n_bins-1``."""
    counts = np.zeros(n_bins, dtype=np.intp)
    sx = np.zeros(n_bins)
    sy = np.zeros(n_bins)
    sz = np.zeros(n_bins)
    for i in range(comp.size):
        c = comp[i]
        counts[c] += 1
        sx[c] += ft[0, i]
        sy[c] += ft[1, i]
        sz[c] += ft[2, i]
    return counts, sx, sy, sz


@njit(cache=True, error_model="numpy")
def fill_invalid(flat, bad, nbr4t):
    """Labels of the invalid taxels ``bad`` from their 4-neighbours' majority.

    A bad taxel takes the label held by the most of its 4-neighbours (up, down, left,
    right; off-pad reads -1) when at least two hold it, ties to the first in that
    order; otherwise it keeps its label. Reads the labels before any fill.
    """
    out = flat.copy()
    lv = np.empty(4, dtype=np.intp)
    for t in range(bad.size):
        i = bad[t]
        for k in range(4):
            j = nbr4t[k, i]
            lv[k] = flat[j] if j >= 0 else -1
        best, best_v = -1, 0
        for a in range(4):
            v = 0
            for b in range(4):
                if lv[b] >= 0 and lv[b] == lv[a]:
                    v += 1
            if v > best_v:
                best, best_v = a, v
        if best_v >= 2:
            out[i] = lv[best]
    return out


@njit(cache=True, error_model="numpy")
def finish_pass(ft, lab, nf, bad, nbr4t):
    """The per-taxel part of :func:`segment._finish` in one pass: the normal-projected
    forces ``p = f . n`` of the labelled taxels (0 off-contact), the surfaces' totals,
    their order by decreasing total (stable), the labels renumbered in that order and
    the invalid taxels ``bad`` filled (:func:`fill_invalid`), and the taxel count per
    surface. Returns ``(labels, p, totals (sorted), perm, counts)``."""
    n = lab.size
    k = nf.shape[0]
    p = np.zeros(n)
    totals = np.zeros(k)
    for i in range(n):
        j = lab[i]
        if j >= 0:
            v = ft[0, i] * nf[j, 0] + ft[1, i] * nf[j, 1] + ft[2, i] * nf[j, 2]
            p[i] = v
            totals[j] += v
    perm = np.argsort(-totals, kind="mergesort")
    inv = np.empty(k, np.int64)
    for r in range(k):
        inv[perm[r]] = r
    out = lab.copy()
    for i in range(n):
        if lab[i] >= 0:
            out[i] = inv[lab[i]]
    if bad.size:
        out = fill_invalid(out, bad, nbr4t)
    counts = np.zeros(k, np.int64)
    for i in range(n):
        if out[i] >= 0:
            counts[out[i]] += 1
    return out, p, totals[perm], perm, counts


@njit(cache=True, error_model="numpy")
def split_valleys(ft, cf, xs, ys, kernel, step, ratio, share, min_taxels, outer, gap):
    """The pressure-valley split of :func:`segment._split_valleys`.

    Args:
        ft: (3, N) rows ``fx, fy, fn`` [N]; ``cf`` (N,) contact taxels.
        xs, ys: (N,) taxel column and row indices (as floats).
        kernel: the profile's Gaussian smoothing kernel (odd length).
        step: profile bin [taxel]; ``ratio`` the valley depth; ``share`` and
            ``min_taxels`` the smallest force share and taxel count per side;
            ``outer`` the smallest share of each side's force on the taxels more than
            half a taxel beyond its peak, away from the valley, unless the valley falls
            below ``gap`` times the lower peak (each side is a line contact with its
            own outer flank, not the rim of one wide contact, or the two are apart).

    Returns:
        ``(split, side, dirs)``: whether the contact was split, (N,) bool the taxels
        of the second side (contact taxels only), (2, 3) the sides' unit summed forces.
    """
    n = cf.size
    side = np.zeros(n, dtype=np.bool_)
    dirs = np.zeros((2, 3))
    m0 = m1x = m1y = m2x = m2y = mxy = 0.0
    n_c = 0
    for i in range(n):
        if cf[i]:
            n_c += 1
            w = max(ft[2, i], 0.0)
            x, y = xs[i], ys[i]
            m0 += w
            m1x += w * x
            m1y += w * y
            m2x += w * x * x
            m2y += w * y * y
            mxy += w * x * y
    if m0 <= 0.0:
        return False, side, dirs
    mx, my = m1x / m0, m1y / m0
    sxx, syy, sxy = m2x / m0 - mx * mx, m2y / m0 - my * my, mxy / m0 - mx * my
    half = 0.5 * (sxx + syy)
    disc = math.sqrt(max(half * half - (sxx * syy - sxy * sxy), 0.0))
    big, small = half + disc, max(half - disc, 0.0)
    if big < 4.0 * max(small, 1e-12):
        return False, side, dirs
    if abs(sxy) > 1e-12:
        px, py = small - syy, sxy
        norm = math.hypot(px, py)
        px, py = px / norm, py / norm
    elif sxx <= syy:
        px, py = 1.0, 0.0
    else:
        px, py = 0.0, 1.0
    if n_c < 6:
        return False, side, dirs
    idx = np.empty(n_c, dtype=np.intp)
    d = np.empty(n_c)
    c = 0
    for i in range(n):
        if cf[i]:
            idx[c] = i
            d[c] = xs[i] * px + ys[i] * py
            c += 1
    lo = d.min() - 1.0
    bins = np.empty(n_c, dtype=np.intp)
    for c in range(n_c):
        bins[c] = int((d[c] - lo) * (1.0 / step))
    n_bins = bins.max() + 1
    hist = np.zeros(n_bins)
    for c in range(n_c):
        hist[bins[c]] += max(ft[2, idx[c]], 0.0)
    nk = kernel.size
    prof = np.zeros(n_bins + nk - 1)  # full convolution: offset by nk // 2
    for a in range(n_bins):
        if hist[a] != 0.0:
            for b in range(nk):
                prof[a + b] += hist[a] * kernel[b]
    # The two highest local maxima (ties: the lower index first).
    p1 = p2 = -1
    for t in range(1, prof.size - 1):
        if prof[t] >= prof[t - 1] and prof[t] > prof[t + 1]:
            if p1 < 0 or prof[t] > prof[p1]:
                p2 = p1
                p1 = t
            elif p2 < 0 or prof[t] > prof[p2]:
                p2 = t
    if p2 < 0:
        return False, side, dirs
    a, b = min(p1, p2), max(p1, p2)
    j = a
    for t in range(a, b + 1):
        if prof[t] < prof[j]:
            j = t
    if not prof[j] < ratio * min(prof[a], prof[b]):
        return False, side, dirs
    cut = j - nk // 2
    wa = 0.0
    na = 0
    for c in range(n_c):
        if bins[c] > cut:
            wa += max(ft[2, idx[c]], 0.0)
            na += 1
    if min(wa, m0 - wa) < share * m0 or min(na, n_c - na) < min_taxels:
        return False, side, dirs
    # each peak's outer flank: a flat face pressed by a soft pad peaks at its rims (the
    # pressure rises toward the edges of a flat punch), which a fine pitch resolves as
    # two peaks with nothing beyond them
    if prof[j] >= gap * min(prof[a], prof[b]):
        da = lo + (a - nk // 2) * step  # the peaks' positions across the axis [taxel]
        db = lo + (b - nk // 2) * step
        fa = fb = 0.0
        for c in range(n_c):
            w = max(ft[2, idx[c]], 0.0)
            if d[c] < da - 0.5:
                fa += w
            elif d[c] > db + 0.5:
                fb += w
        if fa < outer * (m0 - wa) or fb < outer * wa:
            return False, side, dirs
    v = np.zeros((2, 3))
    for c in range(n_c):
        s = 1 if bins[c] > cut else 0
        i = idx[c]
        side[i] = s == 1
        v[s, 0] += ft[0, i]
        v[s, 1] += ft[1, i]
        v[s, 2] += ft[2, i]
    for s in range(2):
        norm = max(math.sqrt(v[s, 0] ** 2 + v[s, 1] ** 2 + v[s, 2] ** 2), 1e-300)
        dirs[s, 0] = v[s, 0] / norm
        dirs[s, 1] = v[s, 1] / norm
        dirs[s, 2] = v[s, 2] / norm
    return True, side, dirs


@njit(cache=True, error_model="numpy")
def refine_normals(lab, core, ft, nf, nbr4t, shear_sigmas, mixed):
    """The final surface normals of :func:`segment._refine_normals` (same model).

    ``lab`` (N,) surface labels (-1 off), ``core`` (N,) core taxels, ``ft`` the (3, N)
    force rows, ``nf`` (k, 3) the current unit force directions, ``mixed`` (N,)
    taxels dissolved from a mixed strip. Returns the (k, 3) unit force directions.
    """
    k = nf.shape[0]
    n = lab.size
    # Sums per surface of fx, fy, fn, fn fx, fn fy, fn^2, fx^2, fy^2, count over the
    # kept taxels (0) and over all taxels but the dissolved ones (1).
    s = np.zeros((2, k, 9))
    n_all = np.zeros(k)
    for i in range(n):
        j = lab[i]
        if j < 0:
            continue
        n_all[j] += 1.0
        keep = core[i]
        if keep and k > 1:
            for t in range(4):
                m = nbr4t[t, i]
                if m >= 0 and lab[m] >= 0 and lab[m] != j:
                    keep = False
                    break
        fx, fy, fz = ft[0, i], ft[1, i], ft[2, i]
        for which in range(2):
            if which == 0 and not keep:
                continue
            if which == 1 and mixed[i]:
                continue
            r = s[which, j]
            r[0] += fx
            r[1] += fy
            r[2] += fz
            r[3] += fx * fz
            r[4] += fy * fz
            r[5] += fz * fz
            r[6] += fx * fx
            r[7] += fy * fy
            r[8] += 1.0
    out = nf.copy()
    for j in range(k):
        thin = s[0, j, 8] < max(3.0, 0.3 * n_all[j])
        r = s[1, j] if thin else s[0, j]
        sfx, sfy, sfn, sfnfx, sfnfy, sfn2, sfx2, sfy2, n0 = (
            r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8],
        )  # fmt: skip
        if n0 < 1 or sfn <= 0:
            continue
        gx, gy = sfx / sfn, sfy / sfn
        if shear_sigmas > 0 and n0 >= 6 and not thin:
            mfn, mfx, mfy = sfn / n0, sfx / n0, sfy / n0
            var = sfn2 / n0 - mfn * mfn
            if var > (0.1 * mfn) ** 2:
                rx, ry = sfnfx / n0 - mfn * mfx, sfnfy / n0 - mfn * mfy
                bx, by = rx / var, ry / var
                qx, qy = mfx - bx * mfn, mfy - by * mfn
                ssr = (sfx2 / n0 - mfx * mfx - bx * rx) + (sfy2 / n0 - mfy * mfy - by * ry)
                s2 = max(ssr, 0.0) * n0 / max(2.0 * (n0 - 2.0), 1.0)
                se2 = s2 * (1.0 / n0 + mfn * mfn / (n0 * var))
                if qx * qx + qy * qy > shear_sigmas**2 * 2.0 * se2:
                    gx, gy = bx, by
        nrm = math.sqrt(gx * gx + gy * gy + 1.0)
        out[j, 0] = gx / nrm
        out[j, 1] = gy / nrm
        out[j, 2] = 1.0 / nrm
    return out


@njit(cache=True, error_model="numpy")
def adjacency(lab, rows, cols, k, diagonal):
    """(k, k) counts of neighbour pairs between different labels (symmetric): the
    4-neighbour pairs, and the two diagonals when ``diagonal``; ``lab`` (N,)."""
    adj = np.zeros((k, k))
    for r in range(rows):
        for c in range(cols):
            a = lab[r * cols + c]
            if a < 0:
                continue
            for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
                if dr == 1 and dc != 0 and not diagonal:
                    continue
                r2, c2 = r + dr, c + dc
                if r2 >= rows or c2 < 0 or c2 >= cols:
                    continue
                b = lab[r2 * cols + c2]
                if b >= 0 and b != a:
                    adj[a, b] += 1.0
                    adj[b, a] += 1.0
    return adj


@njit(cache=True, error_model="numpy")
def _renumber(lab, target, alive):
    """Labels through ``target`` (merged label of each old one), renumbered over the
    ``alive`` ones in order; returns ``(labels, kept old labels)``."""
    k = alive.size
    renum = np.full(k, -1, dtype=np.intp)
    keep = np.empty(k, dtype=np.intp)
    m = 0
    for i in range(k):
        if alive[i]:
            renum[i] = m
            keep[m] = i
            m += 1
    out = np.full(lab.size, -1, dtype=np.intp)
    for i in range(lab.size):
        if lab[i] >= 0:
            out[i] = renum[target[lab[i]]]
    return out, keep[:m]


@njit(cache=True, error_model="numpy")
def merge_noise(lab, ft, rows, cols, k, sigma_t, sigmas):
    """Touching surfaces whose mean force directions differ by less than ``sigmas``
    standard errors of that difference are one surface (:func:`segment._merge_noise`).

    The standard error of a surface's mean direction is ``sigma_t * sqrt(n) / |F|``
    (``n`` taxels, ``F`` their force sum, ``sigma_t`` [N] the tangential noise per
    taxel and axis); pairs merge greedily, the most alike first. Returns ``(labels,
    kept old labels, merged, force sums)``: ``merged[j]`` true where kept surface ``j``
    took another one in, ``force sums`` (kept, 3) their summed forces.
    """
    F = np.zeros((k, 3))
    cnt = np.zeros(k)
    for i in range(lab.size):
        j = lab[i]
        if j >= 0:
            cnt[j] += 1.0
            for c in range(3):
                F[j, c] += ft[c, i]
    adj = adjacency(lab, rows, cols, k, True)
    target = np.arange(k)
    alive = np.ones(k, dtype=np.bool_)
    took = np.zeros(k, dtype=np.bool_)
    while True:
        best = -1.0
        ba = -1
        bb = -1
        for a in range(k):
            if not alive[a]:
                continue
            na = math.sqrt(F[a, 0] ** 2 + F[a, 1] ** 2 + F[a, 2] ** 2)
            if not na > 0.0:
                continue
            for b in range(a + 1, k):
                if not alive[b] or adj[a, b] <= 0.0:
                    continue
                nb = math.sqrt(F[b, 0] ** 2 + F[b, 1] ** 2 + F[b, 2] ** 2)
                if not nb > 0.0:
                    continue
                dot = (F[a, 0] * F[b, 0] + F[a, 1] * F[b, 1] + F[a, 2] * F[b, 2]) / (na * nb)
                ang = math.acos(min(1.0, max(-1.0, dot)))
                se = sigma_t * math.sqrt(cnt[a] / (na * na) + cnt[b] / (nb * nb))
                if not se > 0.0:
                    continue
                r = ang / se
                if r < sigmas and (ba < 0 or r < best):
                    best, ba, bb = r, a, b
        if ba < 0:
            break
        # b joins a
        for c in range(3):
            F[ba, c] += F[bb, c]
        cnt[ba] += cnt[bb]
        _absorb(adj, target, alive, ba, bb)
        took[ba] = True
    out, keep = _renumber(lab, target, alive)
    return out, keep, took[keep], F[keep]


@njit(cache=True, error_model="numpy")
def merge_small(lab, fn, rows, cols, k, fraction):
    """Surfaces below ``fraction`` of the normal force join their strongest 8-neighbour.

    Smallest first; ``fn`` (N,) the normal forces summed per surface. Returns
    ``(labels, kept old labels)`` (all kept when nothing is merged).
    """
    tot = np.zeros(k)
    for i in range(lab.size):
        if lab[i] >= 0:
            tot[lab[i]] += fn[i]
    limit = fraction * tot.sum()
    target = np.arange(k)
    alive = np.ones(k, dtype=np.bool_)
    small = False
    for i in range(k):
        if tot[i] < limit:
            small = True
    if not small:
        return lab.copy(), target
    adj = adjacency(lab, rows, cols, k, True)
    while True:
        best = -1
        for i in range(k):
            if alive[i] and tot[i] < limit:
                touches = False
                for j in range(k):
                    if adj[i, j] != 0.0:
                        touches = True
                        break
                if touches and (best < 0 or tot[i] < tot[best]):
                    best = i
        if best < 0:
            break
        i = best
        j = -1
        for t in range(k):
            if adj[i, t] > 0 and (j < 0 or tot[t] > tot[j]):
                j = t
        tot[j] += tot[i]
        _absorb(adj, target, alive, j, i)
    return _renumber(lab, target, alive)


@njit(cache=True, error_model="numpy")
def _absorb(adj, target, alive, into, gone):
    """Surface ``gone`` joins ``into`` in a merge's bookkeeping, in place: its
    adjacency row and column fold into ``into``'s (no self-adjacency), it is no longer
    alive, and every label that pointed to it points to ``into``."""
    k = alive.size
    for t in range(k):
        adj[into, t] += adj[gone, t]
    for t in range(k):
        adj[t, into] += adj[t, gone]
    adj[into, into] = 0.0
    for t in range(k):
        adj[gone, t] = 0.0
        adj[t, gone] = 0.0
    alive[gone] = False
    for t in range(k):
        if target[t] == gone:
            target[t] = into


@njit(cache=True, error_model="numpy")
def dissolve_mixed(lab, nf, u, rows, cols, sin_tol):
    """The mixed-strip dissolution of :func:`segment._dissolve_mixed` (same rule).

    ``lab`` (N,) labels, ``nf`` (k, 3) unit force directions, ``u`` (N, 3) unit
    forces. Returns ``(labels, kept old labels, mixed (N,) bool, changed)``.
    """
    k = nf.shape[0]
    n = lab.size
    lab = lab.copy()
    mixed = np.zeros(n, dtype=np.bool_)
    adj = adjacency(lab, rows, cols, k, False)
    changed = False
    near = np.zeros(n, dtype=np.bool_)
    for s_ in range(k - 1, -1, -1):
        ns = nf[s_]
        # Candidate pairs (cos between them, a, b), tried widest first.
        pc = []
        pa = []
        pb = []
        for a_ in range(k):
            if adj[s_, a_] <= 0:
                continue
            for b_ in range(a_ + 1, k):
                if adj[s_, b_] <= 0:
                    continue
                na, nb = nf[a_], nf[b_]
                cab = na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2]
                ex = na[1] * nb[2] - na[2] * nb[1]
                ey = na[2] * nb[0] - na[0] * nb[2]
                ez = na[0] * nb[1] - na[1] * nb[0]
                en = math.sqrt(ex * ex + ey * ey + ez * ez)
                if en < 1e-9:
                    continue
                off = abs(ns[0] * ex + ns[1] * ey + ns[2] * ez) / en
                sa = ns[0] * na[0] + ns[1] * na[1] + ns[2] * na[2]
                sb = ns[0] * nb[0] + ns[1] * nb[1] + ns[2] * nb[2]
                if off < sin_tol and sa > cab and sb > cab:
                    pc.append(cab)
                    pa.append(a_)
                    pb.append(b_)
        if len(pc) == 0:
            continue
        n_m = 0
        for i in range(n):
            if lab[i] == s_:
                n_m += 1
        used = np.zeros(len(pc), dtype=np.bool_)
        for _ in range(len(pc)):
            # the next pair in (cos, a, b) order
            q = -1
            for t in range(len(pc)):
                if not used[t]:
                    if q < 0 or (pc[t], pa[t], pb[t]) < (pc[q], pa[q], pb[q]):
                        q = t
            used[q] = True
            a_, b_ = pa[q], pb[q]
            # 8-neighbourhood of surfaces a_ and b_
            for i in range(n):
                near[i] = False
            for r in range(rows):
                for c in range(cols):
                    t_ = lab[r * cols + c]
                    if t_ == a_ or t_ == b_:
                        for dr in range(-1, 2):
                            for dc in range(-1, 2):
                                r2, c2 = r + dr, c + dc
                                if 0 <= r2 < rows and 0 <= c2 < cols:
                                    near[r2 * cols + c2] = True
            hit = 0
            for i in range(n):
                if lab[i] == s_ and near[i]:
                    hit += 1
            if hit < 0.9 * n_m:
                continue
            na, nb = nf[a_], nf[b_]
            for i in range(n):
                if lab[i] == s_:
                    mixed[i] = True
                    da = u[i, 0] * na[0] + u[i, 1] * na[1] + u[i, 2] * na[2]
                    db = u[i, 0] * nb[0] + u[i, 1] * nb[1] + u[i, 2] * nb[2]
                    lab[i] = a_ if da >= db else b_
            adj = adjacency(lab, rows, cols, k, False)
            changed = True
            break
    if not changed:
        return lab, np.arange(k), mixed, False
    alive = np.zeros(k, dtype=np.bool_)
    for i in range(n):
        if lab[i] >= 0:
            alive[lab[i]] = True
    new, keep = _renumber(lab, np.arange(k), alive)
    return new, keep, mixed, True


@njit(cache=True, error_model="numpy")
def _core_flags(counts, sz, min_core, min_core_fraction):
    """Components that are cores: ``min_core`` taxels and ``min_core_fraction`` of the
    normal force of all components (label 0, off-contact, never)."""
    total = 0.0
    for c in range(1, sz.size):
        total += sz[c]
    ok = np.zeros(sz.size, dtype=np.bool_)
    for c in range(1, sz.size):
        ok[c] = counts[c] >= min_core and sz[c] >= min_core_fraction * total
    return ok


@njit(cache=True, error_model="numpy")
def _direction_cores(
    comp, n_bins, ok, sx, sy, sz, ut, ft, cf, mag, reg, sigma_t, edge_angle, min_core,
    min_core_fraction,
):  # fmt: skip
    """The direction-cluster cores of :func:`segment._direction_cores` (same rule).

    Returns ``(comp, n_bins)``, unchanged when no new core forms.
    """
    n = comp.size
    m = 0
    for i in range(n):
        if cf[i] and not ok[comp[i]]:
            m += 1
    if m < min_core:
        return comp, n_bins
    idx = np.empty(m, dtype=np.intp)
    t = 0
    for i in range(n):
        if cf[i] and not ok[comp[i]]:
            idx[t] = i
            t += 1
    noise = np.zeros(m)
    if sigma_t > 0:
        for t in range(m):
            noise[t] = sigma_t / max(mag[idx[t]], 1e-300)
    n_core = 0
    for c in range(ok.size):
        if ok[c]:
            n_core += 1
    cand = np.ones(m, dtype=np.bool_)
    if n_core:
        dirs = np.empty((n_core, 3))
        q = 0
        for c in range(ok.size):
            if ok[c]:
                nrm = math.sqrt(sx[c] * sx[c] + sy[c] * sy[c] + sz[c] * sz[c])
                dirs[q, 0], dirs[q, 1], dirs[q, 2] = sx[c] / nrm, sy[c] / nrm, sz[c] / nrm
                q += 1
        for t in range(m):
            i = idx[t]
            best = -np.inf
            for q in range(n_core):
                v = dirs[q, 0] * ut[0, i] + dirs[q, 1] * ut[1, i] + dirs[q, 2] * ut[2, i]
                if v > best:
                    best = v
            cand[t] = best < math.cos(min(edge_angle + 3.0 * noise[t], np.pi))
    total = 0.0
    for c in range(1, sz.size):
        total += sz[c]
    limit = min_core_fraction * total
    got = 0.0
    for t in range(m):
        if cand[t]:
            got += ft[2, idx[t]]
    if got < limit:
        return comp, n_bins
    comp = comp.copy()
    tol = np.empty(m)
    for t in range(m):
        tol[t] = math.cos(min(edge_angle + 2.0 * noise[t], np.pi / 2))
    mem = np.zeros(m, dtype=np.bool_)
    n_new = 0
    for _ in range(4):
        n_cand = 0
        for t in range(m):
            if cand[t]:
                n_cand += 1
        if n_cand < min_core:
            break
        seed = -1
        for t in range(m):
            if cand[t] and (seed < 0 or ft[2, idx[t]] > ft[2, idx[seed]]):
                seed = t
        d0, d1, d2 = ut[0, idx[seed]], ut[1, idx[seed]], ut[2, idx[seed]]
        r_seed = reg[idx[seed]]
        for _refine in range(2):
            anym = False
            v0 = v1 = v2 = 0.0
            for t in range(m):
                i = idx[t]
                mem[t] = (
                    cand[t]
                    and reg[i] == r_seed
                    and ut[0, i] * d0 + ut[1, i] * d1 + ut[2, i] * d2 > tol[t]
                )
                if mem[t]:
                    anym = True
                    v0 += ft[0, i]
                    v1 += ft[1, i]
                    v2 += ft[2, i]
            if not anym:
                break
            nv = max(math.sqrt(v0 * v0 + v1 * v1 + v2 * v2), 1e-300)
            d0, d1, d2 = v0 / nv, v1 / nv, v2 / nv
        cand[seed] = False
        n_mem = 0
        f_mem = 0.0
        for t in range(m):
            if mem[t]:
                n_mem += 1
                f_mem += ft[2, idx[t]]
        if n_mem < min_core or f_mem < limit:
            continue
        for t in range(m):
            if mem[t]:
                cand[t] = False
                comp[idx[t]] = n_bins + n_new
        n_new += 1
    return comp, n_bins + n_new


#: :func:`split_chains` tests a component's spread on the taxels whose direction noise
#: ``sigma_t / |F|`` [rad] is below this share of ``merge_angle`` [-] (noisy rim taxels
#: differ by that much by chance: a cut tried on most noisy frames, about 4 us each)
CHAIN_NOISE_SHARE = 1.0 / 6.0
#: :func:`_edge_consistent`: how far [taxels] two faces' taxels may reach past the
#: line between them (the edge's direction estimated from noisy normals)
CHAIN_EDGE_OVERLAP = 1.0


@njit(cache=True, error_model="numpy")
def _distinct_groups(pc, px, py, pz, s2, merge_angle):
    """Greedy grouping of pieces (strongest ``pz`` first) by the angle test of
    :func:`group_cores`' merge: a piece joins the group closest in direction among
    those within ``merge_angle`` plus three standard errors, or starts one. Unlike that
    merge, a group's direction is the sum of its pieces' (not its first one's) and no
    touching or region test applies. Returns the group per piece (-1 for ``pc`` 0, not
    a piece) and the number of groups."""
    m = pc.size
    grp = np.full(m, -1, dtype=np.intp)
    order = np.argsort(-pz, kind="mergesort")
    gx = np.zeros(m)
    gy = np.zeros(m)
    gz = np.zeros(m)
    gc = np.zeros(m)
    n_g = 0
    for q in range(m):
        p = order[q]
        if pc[p] == 0:
            continue
        nrm = math.sqrt(px[p] * px[p] + py[p] * py[p] + pz[p] * pz[p])
        var_p = s2 * pc[p] / (pz[p] * pz[p])
        best_angle = np.inf
        for g in range(n_g):
            gn = math.sqrt(gx[g] * gx[g] + gy[g] * gy[g] + gz[g] * gz[g])
            dot = (gx[g] * px[p] + gy[g] * py[p] + gz[g] * pz[p]) / (gn * nrm)
            ang = math.acos(max(-1.0, min(1.0, dot)))
            var_g = s2 * gc[g] / (gz[g] * gz[g])
            if ang < merge_angle + 3.0 * math.sqrt(var_p + var_g) and ang < best_angle:
                grp[p], best_angle = g, ang
        if grp[p] < 0:
            grp[p] = n_g
            n_g += 1
        g = grp[p]
        gx[g] += px[p]
        gy[g] += py[p]
        gz[g] += pz[p]
        gc[g] += pc[p]
    return grp, n_g


@njit(cache=True, error_model="numpy")
def _edge_consistent(grp, n_g, piece, nodes, ft, cols):
    """Join the groups of :func:`split_chains` that no straight edge between two flat
    faces explains: the edge of two faces runs along ``e = n_a x n_b``, so a line
    along ``e`` separates their taxels (to ``CHAIN_EDGE_OVERLAP``); two groups that
    overlap more across ``e`` are one face whose direction turns along it (a torsion
    swirl over an elongated land). Returns the renumbered ``(grp, n_g)``."""
    gx = np.zeros(n_g)
    gy = np.zeros(n_g)
    gz = np.zeros(n_g)
    for i in range(nodes.size):
        if nodes[i] and grp[piece[i]] >= 0:
            g = grp[piece[i]]
            gx[g] += ft[0, i]
            gy[g] += ft[1, i]
            gz[g] += ft[2, i]
    root = np.arange(n_g)
    for g in range(n_g):
        for h in range(g + 1, n_g):
            # contact directions (-fx, -fy, fn); the in-plane part of their cross product
            ax, ay, az = -gx[g], -gy[g], gz[g]
            bx, by, bz = -gx[h], -gy[h], gz[h]
            ex, ey = ay * bz - az * by, az * bx - ax * bz
            ne = math.hypot(ex, ey)
            if ne <= 0.0:
                continue
            px, py = -ey / ne, ex / ne  # across the edge
            lo_g = lo_h = np.inf
            hi_g = hi_h = -np.inf
            for i in range(nodes.size):
                if not nodes[i] or grp[piece[i]] < 0:
                    continue
                k = grp[piece[i]]
                if k != g and k != h:
                    continue
                t = px * (i % cols) + py * (i // cols)
                if k == g:
                    lo_g, hi_g = min(lo_g, t), max(hi_g, t)
                else:
                    lo_h, hi_h = min(lo_h, t), max(hi_h, t)
            gap = max(lo_h - hi_g, lo_g - hi_h)
            if gap < -CHAIN_EDGE_OVERLAP:
                rg, rh = _find(root, g), _find(root, h)
                root[max(rg, rh)] = min(rg, rh)
    out = np.full(n_g, -1, dtype=np.intp)
    k = 0
    for g in range(n_g):
        r = _find(root, g)
        if out[r] < 0:
            out[r] = k
            k += 1
        out[g] = out[r]
    new = grp.copy()
    for p in range(grp.size):
        if grp[p] >= 0:
            new[p] = out[grp[p]]
    return new, k


@njit(cache=True, error_model="numpy")
def split_chains(
    comp, n_comp, counts, sx, sy, sz, ok, cf, ut, ft, mag, linked, pair_i, pair_j, sigma_t,
    merge_angle, min_core, min_core_fraction, cols,
):  # fmt: skip
    """Cut the linked components that chain two faces through an oblique edge's
    straddling taxels (:func:`segment.segment_surfaces`, *Chains*).

    Along an edge at a small angle to the grid the area share of the straddling taxels
    changes by about ``tan(angle)`` of a taxel per taxel, so neighbours along the edge
    differ by that fraction of the faces' angle and are linked, and one linked
    component holds both faces. A core component (``ok``; ``counts``, ``sx, sy, sz``
    its :func:`comp_sums`) of at least ``2 min_core`` taxels whose directions span
    more than ``merge_angle`` (the taxel farthest from its mean direction against the
    taxel farthest from that one, among the taxels whose direction noise
    ``sigma_t / |F|`` is below ``CHAIN_NOISE_SHARE`` of ``merge_angle``) is cut:
    without its taxels that have an unlinked contact 4-neighbour (a direction step:
    the edge), its linked pieces of ``min_core`` taxels and ``min_core_fraction`` of
    the force are grouped by the merge rule of :func:`group_cores`
    (:func:`_distinct_groups`), and groups that no straight edge separates are joined
    (:func:`_edge_consistent`); two or more groups replace the component (new labels
    after ``n_comp``; the cut taxels and the smaller pieces 0, no component: they are
    assigned later by direction). Otherwise it stays whole: a face under a torsion
    swirl, whose direction turns smoothly, has no step to cut, and an elongated land
    whose direction turns along it has no edge between its ends.

    Returns ``(comp, n_comp)``; ``comp`` is a new array when a component was cut.
    """
    n = comp.size
    n_bins = n_comp + 1
    cos_m = math.cos(merge_angle)
    quiet = CHAIN_NOISE_SHARE * merge_angle
    # farthest member from the mean, then the member farthest from it
    far_a = np.full(n_bins, -1, dtype=np.intp)
    best = np.full(n_bins, np.inf)
    for i in range(n):
        c = comp[i]
        if c == 0 or not ok[c] or counts[c] < 2 * min_core or sigma_t > quiet * mag[i]:
            continue
        nrm = math.sqrt(sx[c] * sx[c] + sy[c] * sy[c] + sz[c] * sz[c])
        d = (ut[0, i] * sx[c] + ut[1, i] * sy[c] + ut[2, i] * sz[c]) / nrm
        if d < best[c]:
            best[c], far_a[c] = d, i
    spread = np.zeros(n_bins, dtype=np.bool_)
    any_spread = False
    for i in range(n):
        c = comp[i]
        if c == 0 or far_a[c] < 0 or spread[c] or sigma_t > quiet * mag[i]:
            continue
        a = far_a[c]
        if ut[0, i] * ut[0, a] + ut[1, i] * ut[1, a] + ut[2, i] * ut[2, a] < cos_m:
            spread[c] = True
            any_spread = True
    if not any_spread:
        return comp, n_comp
    total = 0.0
    for c in range(1, n_bins):
        total += sz[c]
    limit = min_core_fraction * total
    step = np.zeros(n, dtype=np.bool_)
    for k in range(pair_i.size):
        a, b = pair_i[k], pair_j[k]
        if not linked[k] and cf[a] and cf[b]:
            step[a] = True
            step[b] = True
    out = comp
    s2 = sigma_t * sigma_t
    piece = np.zeros(n, dtype=np.intp)
    nodes = np.zeros(n, dtype=np.bool_)
    for c in range(1, n_bins):
        if not spread[c]:
            continue
        n_nodes = 0
        for i in range(n):
            nodes[i] = comp[i] == c and not step[i]
            n_nodes += nodes[i]
        if n_nodes < 2 * min_core:
            continue
        n_p = _components(nodes, pair_i, pair_j, linked, piece)
        if n_p < 2:
            continue
        pc, px, py, pz = comp_sums(piece, n_p + 1, ft)
        pc[0] = 0
        for p in range(1, n_p + 1):
            if pc[p] < min_core or pz[p] < limit:
                pc[p] = 0
        grp, n_g = _distinct_groups(pc, px, py, pz, s2, merge_angle)
        if n_g < 2:
            continue
        grp, n_g = _edge_consistent(grp, n_g, piece, nodes, ft, cols)
        if n_g < 2:
            continue
        if out is comp:
            out = comp.copy()
        for i in range(n):
            if comp[i] == c:
                g = grp[piece[i]] if nodes[i] else -1
                out[i] = n_comp + 1 + g if g >= 0 else 0
        n_comp += n_g
    return out, n_comp


@njit(cache=True, error_model="numpy")
def touching(comp, n_bins, pair_i, pair_j):
    """(n_bins, n_bins) bool: components (labels > 0) holding 4-neighbour taxels
    (symmetric). Labels >= ``n_bins`` are ignored (``n_bins`` 1: an empty matrix)."""
    touch = np.zeros((n_bins, n_bins), dtype=np.bool_)
    for k in range(pair_i.size):
        a, b = comp[pair_i[k]], comp[pair_j[k]]
        if a != b and a > 0 and b > 0 and a < n_bins and b < n_bins:
            touch[a, b] = True
            touch[b, a] = True
    return touch


@njit(cache=True, error_model="numpy")
def reaches(touch, ok, c, d):
    """Components ``c`` and ``d`` touch directly or through one component that is not
    a core (``ok`` False)."""
    if touch[c, d]:
        return True
    for x in range(1, touch.shape[0]):
        if not ok[x] and touch[c, x] and touch[x, d]:
            return True
    return False


@njit(cache=True, error_model="numpy")
def group_cores(
    comp, n_comp, cf, ut, ft, mag, reg, n_reg, sigma_t, edge_angle, merge_angle,
    min_core, min_core_fraction, extra_cores, touching_only, pair_i, pair_j, linked, cols,
):  # fmt: skip
    """Cores, their merging into surfaces and the assignment of the other taxels.

    The steps of :func:`segment.segment_surfaces` between the direction links and the
    mixed-strip dissolution (its docstring: cores, direction cores, merging, assignment):
    the cores of the linked components (those chaining two faces cut:
    :func:`split_chains`), the direction-cluster cores, one core per
    contact region without one, the greedy merge of cores (strongest first) whose
    normals agree within ``merge_angle`` plus three standard errors and that touch
    (directly or through one non-core component, when ``touching_only``), and the
    assignment of the non-core contact taxels to the surface of their region closest
    in direction.

    Returns:
        ``(lab, core, nf)``: per-taxel surface labels (N,) (-1 off-contact), the core
        taxels (N,) and the surfaces' unit force directions (k, 3).
    """
    n = comp.size
    n_bins = n_comp + 1
    counts, sx, sy, sz = comp_sums(comp, n_bins, ft)
    ok = _core_flags(counts, sz, min_core, min_core_fraction)
    comp2, n2 = split_chains(
        comp, n_comp, counts, sx, sy, sz, ok, cf, ut, ft, mag, linked, pair_i, pair_j,
        sigma_t, merge_angle, min_core, min_core_fraction, cols,
    )  # fmt: skip
    if n2 > n_comp:
        comp, n_bins = comp2, n2 + 1
        counts, sx, sy, sz = comp_sums(comp, n_bins, ft)
        ok = _core_flags(counts, sz, min_core, min_core_fraction)
    if extra_cores:
        comp2, n2 = _direction_cores(
            comp, n_bins, ok, sx, sy, sz, ut, ft, cf, mag, reg, sigma_t, edge_angle,
            min_core, min_core_fraction,
        )  # fmt: skip
        if n2 > n_bins:
            comp, n_bins = comp2, n2
            counts, sx, sy, sz = comp_sums(comp, n_bins, ft)
            ok = _core_flags(counts, sz, min_core, min_core_fraction)
    comp_region = np.zeros(n_bins, dtype=np.intp)
    for i in range(n):
        comp_region[comp[i]] = reg[i]
    has_core = np.zeros(n_reg + 1, dtype=np.bool_)
    for c in range(n_bins):
        if ok[c]:
            has_core[comp_region[c]] = True
    n_has = 0
    for r in range(n_reg + 1):
        if has_core[r]:
            n_has += 1
    if n_has < n_reg:
        reg_size = np.zeros(n_reg + 1, dtype=np.intp)
        for i in range(n):
            if cf[i]:
                reg_size[reg[i]] += 1
        orphan = np.zeros(n_reg + 1, dtype=np.bool_)
        any_orphan = False
        for r in range(1, n_reg + 1):
            orphan[r] = not has_core[r] and reg_size[r] >= min_core
            any_orphan |= orphan[r]
        if any_orphan:
            comp = comp.copy()
            for i in range(n):
                if cf[i] and orphan[reg[i]]:
                    comp[i] = n_bins + reg[i]
            n_bins += n_reg + 1
            counts, sx, sy, sz = comp_sums(comp, n_bins, ft)
            ok = _core_flags(counts, sz, min_core, min_core_fraction)
            comp_region = np.zeros(n_bins, dtype=np.intp)
            for i in range(n):
                comp_region[comp[i]] = reg[i]
    n_cores = 0
    for c in range(n_bins):
        if ok[c]:
            n_cores += 1
    if n_cores == 0:  # only tiny regions: one surface of all contact taxels
        comp = np.zeros(n, dtype=np.intp)
        for i in range(n):
            if cf[i]:
                comp[i] = 1
        n_bins = 2
        counts, sx, sy, sz = comp_sums(comp, n_bins, ft)
        ok = np.zeros(2, dtype=np.bool_)
        ok[1] = True
        n_cores = 1
        comp_region = np.zeros(n_bins, dtype=np.intp)
        for i in range(n):
            comp_region[comp[i]] = reg[i]
    cores = np.empty(n_cores, dtype=np.intp)
    q = 0
    for c in range(n_bins):
        if ok[c]:
            cores[q] = c
            q += 1
    order = cores[np.argsort(-sz[cores], kind="mergesort")]  # stable, decreasing force
    # Touching test needed when two cores share a contact region.
    need_reach = False
    if touching_only:
        for a in range(n_cores):
            for b in range(a + 1, n_cores):
                if comp_region[order[a]] == comp_region[order[b]]:
                    need_reach = True
    touch = touching(comp, n_bins if need_reach else 1, pair_i, pair_j)
    # Greedy merge, strongest first.
    group = np.full(n_bins, -1, dtype=np.intp)
    lead = np.zeros((n_cores, 3))
    lead_reg = np.zeros(n_cores, dtype=np.intp)
    acc = np.zeros((n_cores, 4))
    n_lead = 0
    s2 = sigma_t * sigma_t
    for pos in range(n_cores):
        c = order[pos]
        xc, yc, zc = sx[c], sy[c], sz[c]
        norm = math.sqrt(xc * xc + yc * yc + zc * zc)
        ncx, ncy, ncz = xc / norm, yc / norm, zc / norm
        var_c = (s2 * counts[c] / (zc * zc)) if sigma_t > 0 else 0.0
        best, best_angle = -1, np.inf
        rc = comp_region[c]
        for j in range(n_lead):
            if lead_reg[j] != rc:
                continue
            dot = lead[j, 0] * ncx + lead[j, 1] * ncy + lead[j, 2] * ncz
            ang = math.acos(max(-1.0, min(1.0, dot)))
            var_l = s2 * acc[j, 3] / (acc[j, 2] * acc[j, 2]) if sigma_t > 0 else 0.0
            if not (ang < merge_angle + 3.0 * math.sqrt(var_c + var_l) and ang < best_angle):
                continue
            if need_reach:
                # a core of leader j touches c directly or through one non-core component
                reached = False
                for p2 in range(pos):
                    d = order[p2]
                    if group[d] == j and reaches(touch, ok, c, d):
                        reached = True
                        break
                if not reached:
                    continue
            best, best_angle = j, ang
        if best < 0:
            best = n_lead
            lead[best, 0], lead[best, 1], lead[best, 2] = ncx, ncy, ncz
            lead_reg[best] = rc
            n_lead += 1
        group[c] = best
        acc[best, 0] += xc
        acc[best, 1] += yc
        acc[best, 2] += zc
        acc[best, 3] += counts[c]
    nf = np.empty((n_lead, 3))
    for j in range(n_lead):
        nrm = math.sqrt(acc[j, 0] ** 2 + acc[j, 1] ** 2 + acc[j, 2] ** 2)
        nf[j, 0], nf[j, 1], nf[j, 2] = acc[j, 0] / nrm, acc[j, 1] / nrm, acc[j, 2] / nrm
    lab = np.empty(n, dtype=np.intp)
    core = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        lab[i] = group[comp[i]]
        core[i] = lab[i] >= 0
    # Non-core contact taxels join the closest surface of their region (none: -1).
    for i in range(n):
        if not cf[i] or core[i]:
            continue
        best, best_s = -1, -np.inf
        for j in range(n_lead):
            s = nf[j, 0] * ut[0, i] + nf[j, 1] * ut[1, i] + nf[j, 2] * ut[2, i]
            if n_reg != 1 and lead_reg[j] != reg[i]:
                s = -3.0
            if s > best_s:
                best, best_s = j, s
        if n_reg == 1:
            lab[i] = best if n_lead > 1 else 0
        else:
            lab[i] = best if best_s > -3.0 else -1
    return lab, core, nf


@njit(cache=True, error_model="numpy")
def ridge_labels(ft, inside, extra, xs, ys, angle, lateral, two_faces, core_dist):
    """Labels, cores and unit force directions of :func:`segment.relabel_ridge`.

    ``inside`` (N,) the valid contact taxels; with ``two_faces`` the taxels with
    ``-sin(angle) x + cos(angle) y > lateral`` are surface 1, the others 0, and the core
    of each is its taxels farther than ``core_dist`` [m] from the line (a face without
    such taxels, or a line that misses one side: its direction from all its taxels;
    a line that leaves one side empty gives one surface); else every taxel is
    surface 0 and the core. ``extra`` (N,): taxels labelled by the same rule that
    count nowhere else (a model's contact taxels without a valid reading). Returns
    ``(lab (N,), core (N,), nf (k, 3))``, ``nf`` the normalised force sums of the
    ``inside`` taxels (the force-weighted mean direction).
    """
    n = inside.size
    lab = np.full(n, -1, np.int64)
    core = np.zeros(n, np.bool_)
    sn = math.sin(angle)
    cs = math.cos(angle)
    count = np.zeros(2, np.int64)
    for i in range(n):
        if inside[i] or extra[i]:
            if two_faces:
                d = -sn * xs[i] + cs * ys[i] - lateral
                lab[i] = 1 if d > 0.0 else 0
                core[i] = abs(d) > core_dist and inside[i]
            else:
                lab[i] = 0
                core[i] = inside[i]
            if inside[i]:
                count[lab[i]] += 1
    if two_faces and (count[0] == 0 or count[1] == 0):
        for i in range(n):
            if inside[i] or extra[i]:
                lab[i] = 0
                core[i] = inside[i]
    k = 2 if lab.max() == 1 else 1
    all_sum = np.zeros((k, 3))
    core_sum = np.zeros((k, 3))
    for i in range(n):
        j = lab[i]
        if j < 0 or not inside[i]:
            continue
        for c in range(3):
            all_sum[j, c] += ft[c, i]
            if core[i]:
                core_sum[j, c] += ft[c, i]
    nf = np.zeros((k, 3))
    for j in range(k):
        v = core_sum[j] if core_sum[j, 2] > 0.0 else all_sum[j]
        norm = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        if norm > 0.0:
            for c in range(3):
                nf[j, c] = v[c] / norm
    return lab, core, nf


# --- the ridge's face tilt (segment._ridge_normals) ---------------------------------
# Pressure across a ridge line: the parabola k(s) = max(0, 1 - s²/a²) (half-width a);
# a taxel at across-line offset x sees it through its footprint's cross-section, the
# trapezoid box(w1) * box(w2) of unit area (w1 = |cos|, w2 = |sin| of the line's angle,
# pitch units). Those convolutions are differences of the once- and twice-integrated
# functions (closed forms below) of the pressure (k), the pressure signed by the side
# of the line (k·sign s) and the contact indicator (|s| < a).


@njit(cache=True, error_model="numpy")
def _k2(x, a):
    """``(I0, I1)``: the parabola k integrated once and twice from -a, at ``x``."""
    if x <= -a:
        return 0.0, 0.0
    a2 = a * a
    if x <= a:
        i0 = (x + a) - (x * x * x + a2 * a) / (3.0 * a2)
        i1 = 0.5 * (x + a) ** 2 - (0.25 * x**4 + a2 * a * x + 0.75 * a2 * a2) / (3.0 * a2)
        return i0, i1
    t0 = 4.0 * a / 3.0  # I0(a), the whole parabola
    return t0, t0 * a + t0 * (x - a)  # I1(a) = 4a²/3


@njit(cache=True, error_model="numpy")
def _ks2(x, a):
    """The same for the side-signed pressure ``k(s)·sign(s)``."""
    i0, i1 = _k2(x, a)
    if x <= 0.0:
        return -i0, -i1
    z0, z1 = 2.0 * a / 3.0, 0.25 * a * a  # I0(0), I1(0)
    return i0 - 2.0 * z0, i1 - 2.0 * z1 - 2.0 * z0 * x


@njit(cache=True, error_model="numpy")
def _m2(x, a):
    """The same for the contact indicator ``|s| < a``."""
    if x <= -a:
        return 0.0, 0.0
    if x <= a:
        u = x + a
        return u, 0.5 * u * u
    w = 2.0 * a
    return w, 0.5 * w * w + w * (x - a)


@njit(cache=True, error_model="numpy")
def _trap(kind, x, a, w1, w2):
    """The convolution at ``x`` of function ``kind`` (0: k, 1: k·sign, 2: indicator)
    with the unit-area trapezoid box(w1) * box(w2), w1 >= w2 (pitch units)."""
    if w2 < 1e-6:  # axis-aligned: one box, first difference of the first integral
        h = 0.5 * w1
        if kind == 0:
            return (_k2(x + h, a)[0] - _k2(x - h, a)[0]) / w1
        if kind == 1:
            return (_ks2(x + h, a)[0] - _ks2(x - h, a)[0]) / w1
        return (_m2(x + h, a)[0] - _m2(x - h, a)[0]) / w1
    c1 = 0.5 * (w1 + w2)
    c2 = 0.5 * (w1 - w2)
    tot = 0.0
    for off, sg in ((c1, 1.0), (c2, -1.0), (-c2, -1.0), (-c1, 1.0)):
        if kind == 0:
            v = _k2(x + off, a)[1]
        elif kind == 1:
            v = _ks2(x + off, a)[1]
        else:
            v = _m2(x + off, a)[1]
        tot += sg * v
    return tot / (w1 * w2)


@njit(cache=True, error_model="numpy")
def _ridge_sums(s, fn, a, w1, w2):
    """``(Σ fn K, Σ K²)`` of the taxels' pressure regressors ``K`` for half-width ``a``."""
    sk = 0.0
    kk = 0.0
    for i in range(s.size):
        k = _trap(0, s[i], a, w1, w2)
        sk += fn[i] * k
        kk += k * k
    return sk, kk


@njit(cache=True, error_model="numpy")
def _ridge_fit_score(s, fn, a, w1, w2):
    """``(Σ fn K)² / Σ K²`` for half-width ``a``: the explained part of ``Σ fn²``."""
    sk, kk = _ridge_sums(s, fn, a, w1, w2)
    return sk * sk / kk if kk > 0.0 else 0.0


_TILT_SCAN = 8  # half-widths scanned on [a_lo, a_hi] before the golden section ...
_TILT_GOLDEN = 12  # ... and its steps


@njit(cache=True, error_model="numpy")
def ridge_tilt(ft, inside, valid, xs, ys, angle, lateral, pitch, band, a_lo, a_hi):
    """``(tan φ, a [m], pure)``: the face tilt of a symmetric ridge along the line
    ``-sin(angle) x + cos(angle) y = lateral``, its contact half-width, and the smaller
    of the two sides' shares of normal force on taxels that lie wholly on that side
    (the ``inside`` taxels, the contact; 0 when a side is empty). The fit takes the
    ``valid`` taxels within ``band`` [m] of the line and within the along-line extent
    of the ``inside`` ones, whether or not they passed the contact threshold: a fit on
    the thresholded taxels alone sees only the low-force taxels that noise lifted above
    it, a wider profile than the true one. NaNs when fewer than 6 or a degenerate fit
    (module note above, :func:`segment._ridge_normals`).

    The half-width maximises the normal-force fit (golden-section steps on [a_lo,
    a_hi] [m] after a scan; ``_TILT_SCAN`` points, ``_TILT_GOLDEN`` steps); the
    across-line shear is then regressed on the side-signed pressure (slope: tan φ) and
    the contact area (a uniform friction per area).
    """
    sn = math.sin(angle)
    cs = math.cos(angle)
    w1 = abs(cs)
    w2 = abs(sn)
    if w2 > w1:
        w1, w2 = w2, w1
    n = inside.size
    s = np.empty(n)
    fn = np.empty(n)
    fa = np.empty(n)
    m = 0
    half = 0.5 * (w1 + w2) * pitch  # a taxel farther than this lies on one side
    side_all = np.zeros(2)
    side_pure = np.zeros(2)
    for i in range(n):
        if not inside[i]:
            continue
        d = -sn * xs[i] + cs * ys[i] - lateral
        load = max(ft[2, i], 0.0)
        k = 1 if d > 0.0 else 0
        side_all[k] += load
        if abs(d) > half:
            side_pure[k] += load
    lo_al, hi_al = along_extent(inside, xs, ys, angle)
    tol = 1e-9 * pitch
    for i in range(n):
        if not valid[i]:
            continue
        d = -sn * xs[i] + cs * ys[i] - lateral
        al = cs * xs[i] + sn * ys[i]
        if abs(d) >= band or al < lo_al - tol or al > hi_al + tol:
            continue
        s[m] = d / pitch
        fn[m] = ft[2, i]
        fa[m] = -sn * ft[0, i] + cs * ft[1, i]
        m += 1
    pure = 0.0
    if side_all[0] > 0.0 and side_all[1] > 0.0:
        pure = min(side_pure[0] / side_all[0], side_pure[1] / side_all[1])
    if m < 6:
        return math.nan, math.nan, pure
    s = s[:m]
    fn = fn[:m]
    fa = fa[:m]
    lo = a_lo / pitch
    hi = a_hi / pitch
    best_a = lo
    best = -1.0
    for j in range(_TILT_SCAN):
        a = lo + (hi - lo) * j / (_TILT_SCAN - 1.0)
        v = _ridge_fit_score(s, fn, a, w1, w2)
        if v > best:
            best, best_a = v, a
    step = (hi - lo) / (_TILT_SCAN - 1.0)
    x0 = max(lo, best_a - step)
    x3 = min(hi, best_a + step)
    gr = 0.5 * (math.sqrt(5.0) - 1.0)
    x1 = x3 - gr * (x3 - x0)
    x2 = x0 + gr * (x3 - x0)
    f1 = _ridge_fit_score(s, fn, x1, w1, w2)
    f2 = _ridge_fit_score(s, fn, x2, w1, w2)
    for _ in range(_TILT_GOLDEN):  # the bracket: 2 scan steps x 0.618^12, ~1.7 um
        if f1 > f2:
            x3, x2, f2 = x2, x1, f1
            x1 = x3 - gr * (x3 - x0)
            f1 = _ridge_fit_score(s, fn, x1, w1, w2)
        else:
            x0, x1, f1 = x1, x2, f2
            x2 = x0 + gr * (x3 - x0)
            f2 = _ridge_fit_score(s, fn, x2, w1, w2)
    a = 0.5 * (x0 + x3)
    sk, kk = _ridge_sums(s, fn, a, w1, w2)
    if kk <= 0.0 or sk <= 0.0:
        return math.nan, a * pitch, pure
    p = sk / kk
    # across shear = tan(phi) * p * K_sign + q * A: 2 x 2 normal equations
    s11 = s12 = s22 = b1 = b2 = 0.0
    for i in range(m):
        x1_ = p * _trap(1, s[i], a, w1, w2)
        x2_ = _trap(2, s[i], a, w1, w2)
        s11 += x1_ * x1_
        s12 += x1_ * x2_
        s22 += x2_ * x2_
        b1 += x1_ * fa[i]
        b2 += x2_ * fa[i]
    det = s11 * s22 - s12 * s12
    if not det > 1e-12 * s11 * s22:
        return math.nan, a * pitch, pure
    return (s22 * b1 - s12 * b2) / det, a * pitch, pure


@njit(cache=True, error_model="numpy")
def along_extent(inside, xs, ys, angle):
    """``(lo, hi)`` [m]: the extent along the line direction ``angle`` [rad] of the
    ``inside`` taxels' centres (``(inf, -inf)`` when there are none)."""
    sn = math.sin(angle)
    cs = math.cos(angle)
    lo = math.inf
    hi = -math.inf
    for i in range(inside.size):
        if inside[i]:
            t = cs * xs[i] + sn * ys[i]
            lo = min(lo, t)
            hi = max(hi, t)
    return lo, hi


@njit(cache=True, error_model="numpy")
def ridge_contact(inside, xs, ys, angle, lateral, pitch, a):
    """The contact mask (N,) of a fitted ridge (:func:`segment._ridge_segmentation`):
    the taxels whose footprint (side ``pitch``) reaches the line contact ``|s| < a``
    [m] about ``-sin(angle) x + cos(angle) y = lateral``, within the along-line extent
    of the ``inside`` taxels."""
    sn = math.sin(angle)
    cs = math.cos(angle)
    half = 0.5 * (abs(cs) + abs(sn)) * pitch  # the footprint's half-extent across
    n = inside.size
    lo, hi = along_extent(inside, xs, ys, angle)
    tol = 1e-9 * pitch
    out = np.zeros(n, np.bool_)
    for i in range(n):
        d = -sn * xs[i] + cs * ys[i] - lateral
        al = cs * xs[i] + sn * ys[i]
        out[i] = abs(d) < a + half and lo - tol <= al <= hi + tol
    return out


# --- sensor crosstalk (pipeline.remove_crosstalk) ------------------------------------


@njit(cache=True, error_model="numpy")
def unmix_crosstalk(f, c, iterations):
    """``x`` with ``x + c·N(x) = f`` (``N``: the sum of the 4-neighbours, zero beyond the
    border) by ``iterations`` Jacobi steps from ``x = f`` (error at most ``(4c)^(k+1)``
    of the solution after ``k`` steps); ``f`` (rows, cols, 3) with NaN for invalid taxels, which stay NaN and count
    as zero force in their neighbours' sums. Returns ``(x, number of inf values)``
    (``x`` is not computed when that is not 0)."""
    rows, cols, nc = f.shape
    n_inf = 0
    # component-major, with a ring of zeros: the neighbour sums need no branches
    f0 = np.zeros((nc, rows + 2, cols + 2))
    for r in range(rows):
        for q in range(cols):
            for k in range(nc):
                v = f[r, q, k]
                if np.isinf(v):
                    n_inf += 1
                elif not np.isnan(v):
                    f0[k, r + 1, q + 1] = v
    if n_inf:
        return np.empty((0, 0, nc)), n_inf
    x = f0.copy()
    y = f0.copy()
    for _ in range(iterations):
        for k in range(nc):
            for r in range(1, rows + 1):
                for q in range(1, cols + 1):
                    s = x[k, r - 1, q] + x[k, r + 1, q] + x[k, r, q - 1] + x[k, r, q + 1]
                    y[k, r, q] = f0[k, r, q] - c * s
        x, y = y, x
    out = np.empty((rows, cols, nc))
    for r in range(rows):
        for q in range(cols):
            for k in range(nc):
                out[r, q, k] = np.nan if np.isnan(f[r, q, k]) else x[k, r + 1, q + 1]
    return out, 0
