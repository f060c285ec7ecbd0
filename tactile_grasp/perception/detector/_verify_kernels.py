"""Compiled passes of the line-profile verifier (:mod:`.verify`).

The model, its assumptions and its units are those of :mod:`.verify`'s module
docstring. Conventions: a frame is ``(n, 3)`` rows ``(fx, fy, fn)`` [N] (NaN: invalid),
taxel ``i`` at ``(x[i], y[i])`` [m]; a line at angle ``th`` [rad] and lateral offset
``lat`` [m] is the set ``-sin(th) x + cos(th) y = lat``; ``s`` is the signed distance
across it and ``t`` the coordinate along it. Tables (float64, C order):

* ``g[h, it, il, k, c]``: the across-line profile of hypothesis ``h`` at angle bin
  ``it`` (angle folded into [0, 45 deg]), load bin ``il``, ``s`` bin ``k``; channel
  ``c`` = (fn, f_across, f_along) [N];
* ``cb[h, it, il, kd]``: the along-line rim factor at distance ``kd * dd`` from where
  the line leaves the pad [-];
* ``g2[h, it, il, k2, kd2, c]``: the profile of the taxels within ``nd2 * dd2`` of the
  rim, by ``(s, d)`` (NaN where the simulator gave no sample; ``has2[h]`` false: none).

``error_model="numpy"``. The distance indices are clamped before use; the angle and load
bins need at least two bins each, which :meth:`.verify.LineTable.problem` checks before a
table reaches these kernels (numba checks no bounds).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._segment_kernels import along_extent

__all__ = ["verify_pass", "line_end_inside", "line_elongation", "profile_contact"]

_QUARTER_PI = 0.25 * math.pi
_HALF_PI = 0.5 * math.pi


@njit(cache=True, error_model="numpy")
def _bins(theta_fold, dth, nt, load, loads):
    """Angle and load bins with their interpolation weights."""
    u = theta_fold / dth
    if u < 0.0:
        u = 0.0
    if u > nt - 1 - 1e-9:
        u = nt - 1 - 1e-9
    it = int(u)
    ft = u - it
    nl = loads.shape[0]
    il = 0
    while il < nl - 2 and loads[il + 1] < load:
        il += 1
    fl = (load - loads[il]) / (loads[il + 1] - loads[il])
    fl = min(max(fl, 0.0), 1.0)
    return it, ft, il, fl


@njit(cache=True, error_model="numpy")
def _cell(u, n):
    """``(k, f)``: the bin ``k`` in ``[0, n - 2]`` and the fraction ``f`` in ``[0, 1)`` of
    a position ``u`` [bins] on an ``n``-bin axis, clamped to its ends."""
    if u < 0.0:
        u = 0.0
    if u > n - 1.001:
        u = n - 1.001
    k = int(u)
    return k, u - k


@njit(cache=True, error_model="numpy")
def _chord(th, lat, half_x, half_y):
    """``(lo, hi)``: the along-line coordinates [m] where the line leaves the pad
    rectangle ``|x| <= half_x, |y| <= half_y``; its points are
    ``(-lat sin th + t cos th, lat cos th + t sin th)``."""
    c = math.cos(th)
    s = math.sin(th)
    lo = -1e9
    hi = 1e9
    if abs(c) > 1e-12:
        a = (-half_x + lat * s) / c
        b = (half_x + lat * s) / c
        lo = max(lo, min(a, b))
        hi = min(hi, max(a, b))
    if abs(s) > 1e-12:
        a = (-half_y - lat * c) / s
        b = (half_y - lat * c) / s
        lo = max(lo, min(a, b))
        hi = min(hi, max(a, b))
    return lo, hi


@njit(cache=True, error_model="numpy")
def _spd_solve(ata, b, m, L, x):
    """``x[:m]`` solving ``(A + 1e-9 I) x = b`` for the symmetric ``A`` whose upper
    triangle is ``ata[:m, :m]`` (positive semi-definite: normal equations), by a
    Cholesky factorisation into ``L`` (lower, scratch); all NaN when ``A + 1e-9 I`` is
    not positive definite (a NaN entry: a degenerate fit). Against the LAPACK LU solve used
    before: the same solutions to ~1e-14 relative, without its copies."""
    for j in range(m):
        d = ata[j, j] + 1e-9
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:
            x[:m] = math.nan
            return x[:m]
        d = math.sqrt(d)
        L[j, j] = d
        for i in range(j + 1, m):
            v = ata[j, i]
            for k in range(j):
                v -= L[i, k] * L[j, k]
            L[i, j] = v / d
    for i in range(m):  # L y = b
        v = b[i]
        for k in range(i):
            v -= L[i, k] * x[k]
        x[i] = v / L[i, i]
    for i in range(m - 1, -1, -1):  # L^T x = y
        v = x[i]
        for k in range(i + 1, m):
            v -= L[k, i] * x[k]
        x[i] = v / L[i, i]
    return x[:m]


@njit(cache=True, error_model="numpy")
def _acc_pose(ata, atb, r0, r4, r5, ob):
    """The pose-derivative entries of one weighted design row in the normal equations
    of :func:`_fit` (columns 4, 5: angle and lateral offset; ``r0`` the scale column,
    ``ob`` the weighted observation); each entry gets its own sum, so the order across
    rows is the dense accumulation's."""
    ata[0, 4] += r0 * r4
    ata[0, 5] += r0 * r5
    atb[4] += r4 * ob
    ata[4, 4] += r4 * r4
    ata[4, 5] += r4 * r5
    atb[5] += r5 * ob
    ata[5, 5] += r5 * r5


@njit(cache=True, error_model="numpy")
def _fit(
    h,
    th,
    lat,
    load,
    xs,
    ys,
    fo,
    cx,
    cy,
    g,
    cb,
    g2,
    has2,
    geo,
    loads,
    av,
    bv,
    passes,
    ws=None,
    use=None,
):
    """``(sse, th, lat)``: the weighted SSE of hypothesis ``h`` after ``passes``
    Gauss-Newton steps on the line's angle and lateral offset, and that line pose
    (module docstring of :mod:`.verify`). ``geo``: ``(s0, ds, dd, s2_0, ds2, dd2,
    theta_step, half_x, half_y, near_gn)``; the steps fit only the taxels within
    ``near_gn`` [m] of the current line, the final fit all of ``xs, ys``. ``ws`` (7, n)
    and ``use`` (n,) bool: scratch space (None: allocated here; ``verify_pass`` gives
    one for all its fits).

    The table lookups interpolate as :func:`_profile_at`, :func:`_rim_factor` and
    :func:`_rim_profile` do (the same operations in the same order, on views of the
    four angle-load cells), and the normal equations are accumulated entry by entry
    over the design rows' nonzero entries (channel fn: the scale and the two pose
    derivatives; fx, fy: also their uniform shear and the rotation), in the order of a
    dense accumulation: the same sums, a third less time; the 4- or 6-parameter
    solve is :func:`_spd_solve`'s Cholesky (``eval perception``: every
    figure the same).
    """
    s0, ds, dd, s20, ds2, dd2, dth, half_x, half_y = (
        geo[0],
        geo[1],
        geo[2],
        geo[3],
        geo[4],
        geo[5],
        geo[6],
        geo[7],
        geo[8],
    )
    near_gn = geo[9]
    n = xs.shape[0]
    ns = g.shape[3]
    nt = g.shape[1]
    nd = cb.shape[3]
    n2s = g2.shape[3]
    n2d = g2.shape[4]
    rim_d = n2d * dd2
    rim_s = -s20
    h2 = has2[h]
    if ws is None:
        ws = np.empty((7, n))
    if use is None:
        use = np.empty(n, np.bool_)
    gz = ws[0]
    px = ws[1]
    py = ws[2]
    dz = ws[3]
    dpx = ws[4]
    dpy = ws[5]
    tt = ws[6]
    v = np.zeros(3)
    dv = np.zeros(3)
    w2 = np.zeros(3)
    ata = np.zeros((6, 6))
    atb = np.zeros(6)
    chol = np.zeros((6, 6))
    beta_buf = np.zeros(6)
    for ig in range(passes + 1):
        final = ig == passes
        sn = math.sin(th)
        cs = math.cos(th)
        lo, hi = _chord(th, lat, half_x, half_y)  # where the line leaves the pad
        it, ft, il, fl = _bins(_fold(th), dth, nt, load, loads)
        gA = g[h, it, il]
        gB = g[h, it, il + 1]
        gC = g[h, it + 1, il]
        gD = g[h, it + 1, il + 1]
        cA = cb[h, it, il]
        cB = cb[h, it, il + 1]
        cC = cb[h, it + 1, il]
        cD = cb[h, it + 1, il + 1]
        sgz = 0.0
        for i in range(n):
            s = -sn * xs[i] + cs * ys[i] - lat
            tt[i] = cs * xs[i] + sn * ys[i]
            use[i] = final or abs(s) < near_gn
            if not use[i]:
                continue
            k, fk = _cell((s - s0) / ds, ns)
            for c in range(3):
                a0 = (1 - ft) * ((1 - fl) * gA[k, c] + fl * gB[k, c]) + ft * (
                    (1 - fl) * gC[k, c] + fl * gD[k, c]
                )
                a1 = (1 - ft) * ((1 - fl) * gA[k + 1, c] + fl * gB[k + 1, c]) + ft * (
                    (1 - fl) * gC[k + 1, c] + fl * gD[k + 1, c]
                )
                v[c] = a0 * (1 - fk) + a1 * fk
                dv[c] = (a1 - a0) / ds
            d = min(tt[i] - lo, hi - tt[i])  # along-line distance to the rim
            kd = int(d / dd) if d > 0.0 else 0
            if kd > nd - 1:
                kd = nd - 1
            rim = (1 - ft) * ((1 - fl) * cA[kd] + fl * cB[kd]) + ft * (
                (1 - fl) * cC[kd] + fl * cD[kd]
            )
            for c in range(3):
                v[c] *= rim
                dv[c] *= rim
            if h2 and d < rim_d and abs(s) < rim_s:
                j0, f2 = _cell((s - s20) / ds2, n2s)
                k2 = int(d / dd2) if d > 0.0 else 0
                if k2 > n2d - 1:
                    k2 = n2d - 1
                missing = False
                for c in range(3):
                    tot = _rim_cell(g2, h, it, ft, il, fl, j0, f2, k2, c)
                    w2[c] = tot
                    missing = missing or math.isnan(tot)
                if not missing:
                    for c in range(3):
                        v[c] = w2[c]
            gz[i] = v[0]
            px[i] = -sn * v[1] + cs * v[2]
            py[i] = cs * v[1] + sn * v[2]
            dz[i] = dv[0]
            dpx[i] = -sn * dv[1] + cs * dv[2]
            dpy[i] = cs * dv[1] + sn * dv[2]
            sgz += gz[i]
        if sgz < 1e-9:
            sgz = 1e-9
        m = 4 if final else 6
        ata[:, :] = 0.0
        atb[:] = 0.0
        btb = 0.0
        for i in range(n):
            if not use[i]:
                continue
            q = gz[i] / sgz
            t_i = tt[i]
            # channel 0 (fn): entries 0, 4, 5 of the design row
            pred = gz[i]
            iw = 1.0 / math.sqrt(av[2] + bv * pred * pred)
            ob = fo[i, 2] * iw
            btb += ob * ob
            r0 = pred * iw
            atb[0] += r0 * ob
            ata[0, 0] += r0 * r0
            if not final:
                slope = dz[i]
                _acc_pose(ata, atb, r0, -t_i * slope * iw, -slope * iw, ob)
            # channels 1, 2 (fx, fy): entries 0, 1 or 2, 3, 4, 5
            for ch in range(1, 3):
                if ch == 1:
                    pred = px[i]
                    obs = fo[i, 0]
                    var = av[0] + bv * pred * pred
                    rq = -q * (ys[i] - cy)
                    slope = dpx[i]
                else:
                    pred = py[i]
                    obs = fo[i, 1]
                    var = av[1] + bv * pred * pred
                    rq = q * (xs[i] - cx)
                    slope = dpy[i]
                iw = 1.0 / math.sqrt(var)
                ob = obs * iw
                btb += ob * ob
                r0 = pred * iw
                r1 = q * iw
                r3 = rq * iw
                atb[0] += r0 * ob
                atb[ch] += r1 * ob
                atb[3] += r3 * ob
                ata[0, 0] += r0 * r0
                ata[0, ch] += r0 * r1
                ata[0, 3] += r0 * r3
                ata[ch, ch] += r1 * r1
                ata[ch, 3] += r1 * r3
                ata[3, 3] += r3 * r3
                if not final:
                    r4 = -t_i * slope * iw
                    r5 = -slope * iw
                    ata[ch, 4] += r1 * r4
                    ata[ch, 5] += r1 * r5
                    ata[3, 4] += r3 * r4
                    ata[3, 5] += r3 * r5
                    _acc_pose(ata, atb, r0, r4, r5, ob)
        b = atb[:m]
        beta = _spd_solve(ata, b, m, chol, beta_buf)
        if not np.isfinite(beta).all():
            return math.nan, th, lat
        if final:
            return btb - np.dot(beta, b), th, lat
        scale = max(beta[0], 0.3)
        th += min(max(beta[4] / scale, -0.05), 0.05)
        lat += min(max(beta[5] / scale, -0.2e-3), 0.2e-3)
    return 0.0, th, lat


@njit(cache=True, error_model="numpy")
def _line_moments(f, x, y, thr):
    """``(valid, w, cx, cy, th, cxx, cyy, cxy)``: the valid taxels, the weights
    ``max(fn - thr, 0)``, their centroid [m], principal-axis angle [rad] (NaN when no
    weight) and weighted second moments about the centroid [N m^2]."""
    nt = f.shape[0]
    sw = 0.0
    sx = 0.0
    sy = 0.0
    w = np.zeros(nt)
    ok = np.zeros(nt, np.bool_)
    for i in range(nt):
        ok[i] = not (math.isnan(f[i, 0]) or math.isnan(f[i, 1]) or math.isnan(f[i, 2]))
        if ok[i]:
            w[i] = max(f[i, 2] - thr, 0.0)
            sw += w[i]
            sx += w[i] * x[i]
            sy += w[i] * y[i]
    if sw <= 0.0:
        return ok, w, math.nan, math.nan, math.nan, 0.0, 0.0, 0.0
    cx = sx / sw
    cy = sy / sw
    cxx = 0.0
    cyy = 0.0
    cxy = 0.0
    for i in range(nt):
        dx = x[i] - cx
        dy = y[i] - cy
        cxx += w[i] * dx * dx
        cyy += w[i] * dy * dy
        cxy += w[i] * dx * dy
    return ok, w, cx, cy, 0.5 * math.atan2(2 * cxy, cxx - cyy), cxx, cyy, cxy


@njit(cache=True, error_model="numpy")
def _fold(th):
    """The line angle ``th`` [rad] folded into [0, pi/4] (the taxel grid's symmetry: the
    table's angle axis)."""
    return abs(((th + _QUARTER_PI) % _HALF_PI) - _QUARTER_PI)


@njit(cache=True, error_model="numpy")
def _dead_corrected(g, geo, loads, h, th, lat, load, xs, ys, dead):
    """The line's load [N] with the dead taxels' share put back: ``load`` (the valid
    fitted taxels' normal-force sum) times ``(valid + dead) / valid`` of hypothesis
    ``h``'s interior profile at the line ``(th, lat)`` and ``load``, ``dead`` the signed
    distances [m] of the dead taxels within the band (none: ``load``). A dead taxel on
    the line takes up to a sixth of a light edge's load with it, and a load bin too low
    picks a narrower profile for every hypothesis."""
    if dead.size == 0:
        return load
    it, ft, il, fl = _bins(_fold(th), geo[6], g.shape[1], load, loads)
    sn = math.sin(th)
    cs = math.cos(th)
    valid = 0.0
    for j in range(xs.shape[0]):
        valid += _profile_value(g, h, it, ft, il, fl, -sn * xs[j] + cs * ys[j] - lat, geo)
    missing = 0.0
    for j in range(dead.shape[0]):
        missing += _profile_value(g, h, it, ft, il, fl, dead[j], geo)
    if not valid > 0.0:
        return load
    return load * (valid + missing) / valid


@njit(cache=True, error_model="numpy")
def _profile_value(g, h, it, ft, il, fl, s, geo):
    """Hypothesis ``h``'s interior normal-force profile [N] at ``s`` [m] (the bins of
    :func:`_bins`, linear in ``s``)."""
    k, fk = _cell((s - geo[0]) / geo[1], g.shape[3])
    a0 = _profile_at(g, h, it, ft, il, fl, k, 0)
    return a0 * (1 - fk) + _profile_at(g, h, it, ft, il, fl, k + 1, 0) * fk


@njit(cache=True, error_model="numpy")
def verify_pass(
    f, x, y, g, cb, g2, has2, geo, loads, av, bv, passes, near, thr, gain, hyps, partner, starts,
    dead_share, out, pose,
):  # fmt: skip
    """SSE of the hypotheses ``hyps`` into ``out`` (H,) and their fitted line poses
    ``(th, lat)`` into ``pose`` (H, 2); returns the number of taxels fitted (0: no
    contact above ``thr`` or fewer than 6 taxels near the line, ``out`` left NaN; so
    are the hypotheses not in ``hyps``, and a hypothesis whose fit is degenerate).

    The line pose starts from the moments of ``max(fn - thr, 0)``; the taxels within
    ``near`` [m] of that line enter the fit, and their normal-force sum over ``gain``
    (the crosstalk's gain on a sum), with ``dead_share`` the share of the dead taxels
    within ``near`` put back per hypothesis (:func:`_dead_corrected`), is the load that
    picks the table's load bins.
    ``partner[h] >= 0`` (a hypothesis also in ``hyps``): ``h`` is fitted a second time
    from the pose ``partner[h]`` converged to, and the lower SSE stands (a second start:
    the Gauss-Newton steps from the moments' pose can stop in a side minimum a degree
    or two off, which the other hypothesis of the pair, fitted to the same line, does
    not share); ``-1``: one start. ``starts`` [rad]: angle offsets from the moments'
    line tried first for every hypothesis; the one whose line (through the same
    centroid) fits best before any step is where the steps start (empty: the moments'
    line alone).
    """
    nt = f.shape[0]
    ok, w, cx, cy, th, _, _, _ = _line_moments(f, x, y, thr)
    out[:] = np.nan
    pose[:, :] = np.nan
    if not math.isfinite(th):
        return 0
    lat = -math.sin(th) * cx + math.cos(th) * cy
    idx = np.empty(nt, np.int64)
    n = 0
    load = 0.0
    dead = np.empty(nt)  # the dead (NaN) taxels within near: their share is missing
    nd = 0
    for i in range(nt):
        s = -math.sin(th) * x[i] + math.cos(th) * y[i] - lat
        if abs(s) < near:
            if ok[i]:
                idx[n] = i
                n += 1
                load += f[i, 2]
            elif dead_share:
                dead[nd] = s
                nd += 1
    if n < 6:
        return 0
    load /= gain
    xs = np.empty(n)
    ys = np.empty(n)
    fo = np.empty((n, 3))
    for j in range(n):
        xs[j] = x[idx[j]]
        ys[j] = y[idx[j]]
        for c in range(3):
            fo[j, c] = f[idx[j], c]
    ws = np.empty((7, n))
    use = np.empty(n, np.bool_)
    hload = np.full(out.shape[0], load)  # per hypothesis
    for h in hyps:
        hload[h] = _dead_corrected(g, geo, loads, h, th, lat, load, xs, ys, dead[:nd])
    for h in hyps:
        lh = hload[h]
        t0, l0 = th, lat
        if starts.size:
            # the moments' angle of a short, wide contact (a valley's two lines) can be
            # degrees off, and the steps stop in the side minimum nearest to it
            best = _fit(
                h, th, lat, lh, xs, ys, fo, cx, cy, g, cb, g2, has2, geo, loads, av, bv, 0, ws, use
            )[0]  # fmt: skip
            for d in starts:
                t1 = th + d
                l1 = -math.sin(t1) * cx + math.cos(t1) * cy
                e = _fit(
                    h, t1, l1, lh, xs, ys, fo, cx, cy, g, cb, g2, has2, geo, loads, av, bv, 0, ws,
                    use,
                )[0]  # fmt: skip
                if e < best:
                    best, t0, l0 = e, t1, l1
        out[h], pose[h, 0], pose[h, 1] = _fit(
            h, t0, l0, lh, xs, ys, fo, cx, cy, g, cb, g2, has2, geo, loads, av, bv, passes[h], ws,
            use,
        )  # fmt: skip
    first = pose.copy()  # the second starts use the first fits' poses, in any order
    for h in hyps:
        o = partner[h]
        if o < 0 or not math.isfinite(first[o, 0]):
            continue
        e, t2, l2 = _fit(
            h, first[o, 0], first[o, 1], hload[h], xs, ys, fo, cx, cy, g, cb, g2, has2, geo,
            loads, av, bv, passes[h], ws, use,
        )  # fmt: skip
        if math.isfinite(e) and not e >= out[h]:  # also when the first fit was NaN
            out[h], pose[h, 0], pose[h, 1] = e, t2, l2
    return n


@njit(cache=True, error_model="numpy")
def line_span(f, x, y, half_x, half_y, thr, on_thr):
    """``(th, lat, tmin, tmax, lo, hi)`` of the contact line: its pose from the moments
    of ``max(fn - thr, 0)`` (angle [rad], lateral offset [m]; NaN when nothing is
    loaded), the along-line extent ``[tmin, tmax]`` [m] of the taxels within 1 mm of it
    with ``fn > on_thr`` [N] (``tmax < tmin`` when there are none) and where the line
    leaves the pad, ``[lo, hi]`` [m] (:func:`_chord`)."""
    nt = f.shape[0]
    ok, w, cx, cy, th, _, _, _ = _line_moments(f, x, y, thr)
    if not math.isfinite(th):
        return th, math.nan, 1e9, -1e9, math.nan, math.nan
    c = math.cos(th)
    s = math.sin(th)
    lat = -s * cx + c * cy
    tmin = 1e9
    tmax = -1e9
    for i in range(nt):
        if w[i] > 0.0 and f[i, 2] > on_thr and abs(-s * x[i] + c * y[i] - lat) < 1.0e-3:
            t = c * x[i] + s * y[i]
            tmin = min(tmin, t)
            tmax = max(tmax, t)
    lo, hi = _chord(th, lat, half_x, half_y)
    return th, lat, tmin, tmax, lo, hi


@njit(cache=True, error_model="numpy")
def line_end_inside(f, x, y, half_x, half_y, thr, on_thr, gap):
    """Does the contact line stop inside the pad (a key's end on the pad)?

    The line and its loaded stretch from :func:`line_span`; True when that stretch
    stops more than ``gap`` [m] short of either point where the line leaves the pad (or
    when nothing is loaded: the infinite-line model has nothing to fit).
    """
    th, _, tmin, tmax, lo, hi = line_span(f, x, y, half_x, half_y, thr, on_thr)
    if not math.isfinite(th) or tmax < tmin:
        return True
    return tmin > lo + gap or tmax < hi - gap


@njit(cache=True, error_model="numpy")
def line_elongation(f, x, y, thr, peak_share, min_length):
    """``sqrt(major / minor)`` of the second moments of ``max(fn - t, 0)`` over the
    valid taxels, ``t = max(thr, peak_share * max(fn))`` [-]: how line-like the contact
    is. 0 (not a line) when fewer than three taxels carry weight or the weighted
    standard deviation along the major axis is below ``min_length`` [m] (a point
    contact, whose minor moment can vanish); inf for a perfectly thin line."""
    nt = f.shape[0]
    peak = 0.0
    for i in range(nt):
        if f[i, 2] > peak:  # NaN compares False
            peak = f[i, 2]
    ok, w, cx, cy, th, cxx, cyy, cxy = _line_moments(f, x, y, max(thr, peak_share * peak))
    if not math.isfinite(th):
        return 0.0
    count = 0
    sw = 0.0
    for i in range(nt):
        if w[i] > 0.0:
            count += 1
            sw += w[i]
    if count < 3:
        return 0.0
    mean = 0.5 * (cxx + cyy)
    half = math.sqrt(0.25 * (cxx - cyy) ** 2 + cxy * cxy)
    lo = mean - half
    if (mean + half) / sw < min_length * min_length:
        return 0.0
    if lo <= 0.0:
        return math.inf
    return math.sqrt((mean + half) / lo)


@njit(cache=True, error_model="numpy")
def profile_contact(
    f, x, y, g, cb, g2, has2, geo, loads, h, th, lat, near, thr, gain, rel, reach, dead_share,
    inside,
):  # fmt: skip
    """The contact of hypothesis ``h``'s profile at the fitted line ``(th, lat)``: the
    taxels whose predicted normal force (the across-line profile ``g[h]`` at the line's
    angle and load, with the rim factor ``cb`` and, where the table has it, the 2-D rim
    profile ``g2``, interpolated as :func:`_fit` does: :func:`_rim_fn`) exceeds ``rel``
    times the largest interior prediction, within the along-line extent of the
    ``inside`` taxels (the line's contact widens where it meets the pad's rim); an end
    of that extent within ``reach`` [m] of where the line leaves the pad is the rim (the
    line runs off the pad: its last taxels there can lie below the threshold). The
    load is the normal-force sum over ``gain`` of the valid taxels above ``thr`` within
    ``near`` of the line (``verify_pass`` sums every valid taxel there), with
    ``dead_share`` the share of the taxels with no normal force there put back
    (:func:`_dead_corrected`, as ``verify_pass`` does). Returns
    ``(contact (n,) bool, s (n,) [m])``, ``s`` the signed distance across the line;
    no contact when the load or the prediction is zero."""
    n = f.shape[0]
    dth = geo[6]
    sn = math.sin(th)
    cs = math.cos(th)
    s = np.empty(n)
    load = 0.0
    xs = np.empty(n)
    ys = np.empty(n)
    dead = np.empty(n)
    nv = 0
    nd = 0
    for i in range(n):
        s[i] = -sn * x[i] + cs * y[i] - lat
        fn = f[i, 2]
        if abs(s[i]) < near:
            if math.isnan(fn):
                if dead_share:
                    dead[nd] = s[i]
                    nd += 1
            elif fn > thr:
                load += fn
                xs[nv] = x[i]
                ys[nv] = y[i]
                nv += 1
    lo, hi = along_extent(inside, x, y, th)
    load /= gain
    if load > 0.0:  # the dead taxels' share, as verify_pass takes it
        load = _dead_corrected(g, geo, loads, h, th, lat, load, xs[:nv], ys[:nv], dead[:nd])
    out = np.zeros(n, np.bool_)
    if not load > 0.0 or not lo <= hi:
        return out, s
    it, ft, il, fl = _bins(_fold(th), dth, g.shape[1], load, loads)
    pred = np.zeros(n)
    peak = 0.0
    for i in range(n):
        pred[i] = _profile_value(g, h, it, ft, il, fl, s[i], geo)
        peak = max(peak, pred[i])
    if not peak > 0.0:
        return out, s
    tol = 1e-9  # [m]: taxel centres on the extent's ends
    cl, ch = _chord(th, lat, geo[7], geo[8])  # where the line leaves the pad
    if lo - cl < reach:
        lo = -math.inf
    if ch - hi < reach:
        hi = math.inf
    for i in range(n):
        t = cs * x[i] + sn * y[i]
        if not (pred[i] > 0.0 and lo - tol <= t <= hi + tol):
            continue
        # near the rim the profile changes (the pad's free border): the rim factor,
        # or the 2-D rim profile where the table has it
        d = min(t - cl, ch - t)
        out[i] = _rim_fn(h, it, ft, il, fl, s[i], d, pred[i], cb, g2, has2, geo) > rel * peak
    return out, s


@njit(cache=True, error_model="numpy")
def _rim_fn(h, it, ft, il, fl, s, d, v, cb, g2, has2, geo):
    """The normal force [N] that :func:`_fit` predicts for a taxel at ``(s, d)`` (``d``
    the along-line distance to the rim) from the interior profile's ``v``."""
    dd, s20, ds2, dd2 = geo[2], geo[3], geo[4], geo[5]
    v = v * _rim_factor(cb, h, it, ft, il, fl, d, dd)
    if _in_rim_table(has2, h, g2, d, s, geo):
        w = _rim_profile(g2, h, it, ft, il, fl, s, d, s20, ds2, dd2, 0)
        if not math.isnan(w):
            return w
    return v


@njit(cache=True, error_model="numpy")
def _in_rim_table(has2, h, g2, d, s, geo):
    """Does the 2-D rim profile ``g2`` cover hypothesis ``h`` at ``(s, d)`` (``d`` the
    along-line distance to the rim [m])?"""
    return has2[h] and d < g2.shape[4] * geo[5] and abs(s) < -geo[3]


@njit(cache=True, error_model="numpy")
def _profile_at(g, h, it, ft, il, fl, k, c):
    """Channel ``c`` of the across-line profile ``g[h]`` in ``s`` bin ``k``, interpolated
    in angle and load (the weights of :func:`_bins`) [N]."""
    return (1 - ft) * ((1 - fl) * g[h, it, il, k, c] + fl * g[h, it, il + 1, k, c]) + ft * (
        (1 - fl) * g[h, it + 1, il, k, c] + fl * g[h, it + 1, il + 1, k, c]
    )


@njit(cache=True, error_model="numpy")
def _rim_factor(cb, h, it, ft, il, fl, d, dd):
    """The along-line rim factor ``cb`` at distance ``d`` [m] from the rim (bins of
    ``dd``, clamped), interpolated in angle and load [-]."""
    nd = cb.shape[3]
    kd = int(d / dd) if d > 0.0 else 0
    if kd > nd - 1:
        kd = nd - 1
    return (1 - ft) * ((1 - fl) * cb[h, it, il, kd] + fl * cb[h, it, il + 1, kd]) + ft * (
        (1 - fl) * cb[h, it + 1, il, kd] + fl * cb[h, it + 1, il + 1, kd]
    )


@njit(cache=True, error_model="numpy")
def _rim_profile(g2, h, it, ft, il, fl, s, d, s20, ds2, dd2, c):
    """Channel ``c`` of the 2-D rim profile ``g2`` at ``(s, d)``, interpolated in ``s``,
    angle and load; NaN where the table has no sample."""
    j0, f2 = _cell((s - s20) / ds2, g2.shape[3])
    k2 = int(d / dd2) if d > 0.0 else 0
    if k2 > g2.shape[4] - 1:
        k2 = g2.shape[4] - 1
    return _rim_cell(g2, h, it, ft, il, fl, j0, f2, k2, c)


@njit(cache=True, error_model="numpy")
def _rim_cell(g2, h, it, ft, il, fl, j0, f2, k2, c):
    """Channel ``c`` of ``g2`` interpolated between ``s`` bins ``j0, j0 + 1`` (weight
    ``f2`` on the second), angle and load, at distance bin ``k2``."""
    tot = 0.0
    for jj in range(2):
        wj = f2 if jj else 1 - f2
        for ti in range(2):
            wt = ft if ti else 1 - ft
            for lj in range(2):
                wl = fl if lj else 1 - fl
                tot += wj * wt * wl * g2[h, it + ti, il + lj, j0 + jj, k2, c]
    return tot
