"""Compiled per-frame passes of the contact measurement (:mod:`.measure`).

The measurement's cost was the per-call overhead of ~120 small numpy operations per
pad pair (``tactile-grasp bench --only estimation``); these numba kernels do the same
arithmetic in three passes over the taxels of one frame, so a frame costs a handful of
calls. The algorithm, its assumptions and its units are those of :mod:`.measure`'s
module docstring (steps 2, 4 and the sums of 4-5); the Python side keeps what needs
Python objects: the fill-weight cache, the rejections and the result records.

Conventions: ``F`` is one frame's (3, n) field, rows ``fx, fy, fn`` [N], taxel ``i``
at ``(x[i], y[i])`` [m], row-major on a ``rows × cols`` grid; ``valid`` marks readings
that are not filled in. ``error_model="numpy"``: a division by zero gives inf/nan as
numpy would (the callers test the denominators first).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._jit import fold_line

__all__ = [
    "rough_pass",
    "axis_pass",
    "sums_pass",
    "gradient_axis",
    "window",
    "fill_weights",
    "fill_residuals",
    "fill_apply",
    "filled_terms",
    "strip_change",
    "unmix_shear",
    "grip_sums",
    "add_scaled_shear",
]

_HALF_PI = 0.5 * math.pi


@njit(cache=True, error_model="numpy")
def window(x, y, cx, cy, R):
    """(n,) moment window ``max(1 - |r - c|²/R², 0)²``."""
    n = x.size
    out = np.empty(n)
    inv = 1.0 / (R * R)
    for i in range(n):
        dx = x[i] - cx
        dy = y[i] - cy
        v = 1.0 - (dx * dx + dy * dy) * inv
        out[i] = v * v if v > 0.0 else 0.0
    return out


@njit(cache=True, error_model="numpy")
def _moments(v, x, y):
    """``(Σv, cx, cy, σxx, σxy, σyy, θ)`` of a (n,) load ``v``: its centroid, central
    second moments and principal-axis angle ``½ atan2(2σxy, σxx - σyy)`` (zeros when
    ``Σv <= 0``)."""
    m0 = mx = my = mxx = mxy = myy = 0.0
    for i in range(v.size):
        a = v[i]
        m0 += a
        mx += a * x[i]
        my += a * y[i]
        mxx += a * x[i] * x[i]
        mxy += a * x[i] * y[i]
        myy += a * y[i] * y[i]
    if not m0 > 0.0:
        return m0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    cx = mx / m0
    cy = my / m0
    sxx = mxx / m0 - cx * cx
    sxy = mxy / m0 - cx * cy
    syy = myy / m0 - cy * cy
    return m0, cx, cy, sxx, sxy, syy, 0.5 * math.atan2(2.0 * sxy, sxx - syy)


@njit(cache=True, error_model="numpy")
def rough_pass(F, x, y, rows, cols, thr, margin, elongated):
    """Step 2: thresholded contact, rough axis, support and strip of one frame.

    Returns ``(n_above, angle, cx, cy, half, above, on, strip)``: taxels above ``thr``
    [N], the principal axis of their load (the major axis when the moment ratio
    exceeds ``elongated``, else the direction of least pressure variation), the
    supported contact (a 4-neighbour above too; all of it if none is), its half-width
    about the axis [m] and the strip within ``half + margin`` [m] of the line.
    """
    n = rows * cols
    fn = F[2]
    above = fn > thr
    count = int(np.count_nonzero(above))
    m0, cx, cy, sxx, sxy, syy, th = _moments(np.where(above, fn, 0.0), x, y)
    on = np.zeros(n, np.bool_)
    strip = np.zeros(n, np.bool_)
    if count < 3:
        return count, 0.0, 0.0, 0.0, 0.0, above, on, strip
    half_ = math.hypot(0.5 * (sxx - syy), sxy)
    mean = 0.5 * (sxx + syy)
    if mean - half_ > 0.0 and (mean + half_) > elongated * (mean - half_):
        ang = fold_line(th)
    else:
        exx = eyy = exy = 0.0
        for r in range(rows):
            for c in range(1, cols - 1):
                gx = fn[r * cols + c + 1] - fn[r * cols + c - 1]
                exx += gx * gx
        for r in range(1, rows - 1):
            for c in range(cols):
                gy = fn[(r + 1) * cols + c] - fn[(r - 1) * cols + c]
                eyy += gy * gy
        for r in range(1, rows - 1):
            for c in range(1, cols - 1):
                gx = fn[r * cols + c + 1] - fn[r * cols + c - 1]
                gy = fn[(r + 1) * cols + c] - fn[(r - 1) * cols + c]
                exy += gx * gy
        ca = math.cos(th)
        s_ = math.sin(th)
        e1 = ca * ca * exx + 2 * ca * s_ * exy + s_ * s_ * eyy
        e2 = s_ * s_ * exx - 2 * ca * s_ * exy + ca * ca * eyy
        ang = fold_line(th if e1 <= e2 else th + _HALF_PI)
    # supported contact: a 4-neighbour above too
    any_on = False
    for r in range(rows):
        for c in range(cols):
            i = r * cols + c
            if above[i] and (
                (r > 0 and above[i - cols])
                or (r < rows - 1 and above[i + cols])
                or (c > 0 and above[i - 1])
                or (c < cols - 1 and above[i + 1])
            ):
                on[i] = True
                any_on = True
    if not any_on:
        on[:] = above
    ca = math.cos(ang)
    sa = math.sin(ang)
    half = 0.0
    for i in range(n):
        if on[i]:
            e = abs(ca * (y[i] - cy) - sa * (x[i] - cx))
            if e > half:
                half = e
    lim = half + margin
    for i in range(n):
        strip[i] = abs(ca * (y[i] - cy) - sa * (x[i] - cx)) <= lim
    return count, ang, cx, cy, half, above, on, strip


@njit(cache=True, error_model="numpy")
def gradient_axis(w, win, valid, rows, cols):
    """Axis of a wide contact: the direction along which the pressure does not vary.

    Structure tensor ``J = Σ win·∇p ∇pᵀ`` of the windowed pressure ``w``, the
    gradient taken with the Sobel operator (central difference across, [1, 2, 1]
    smoothing along); the axis is J's eigenvector of the smaller eigenvalue (a prism's
    contact is invariant along its axis, so ``∇p ⟂ axis``). The smoothing matters:
    plain central differences of a taxel-sampled band edge bias the angle towards the
    pad diagonals (ideal fluted-handle frames, 5 mm window: up to 1.9°, 0.06° with
    Sobel; the measurement's 6 mm rim-free window: 0.04°). Gradients whose difference taps touch an
    invalid (filled) taxel are left out (``valid``).

    Returns ``(angle [rad], ∂θ/∂p (n,) [rad/N])``: the first-order response of the
    angle to each taxel's pressure, so ``σ_θ = σ_n·|∂θ/∂p|`` for white noise
    (``θ = ½ atan2(2 Jxy, Jxx - Jyy) + π/2`` differentiated through J and the Sobel
    operators' adjoints); all inf when J is isotropic.
    """
    n = rows * cols
    m = (rows - 2) * (cols - 2)
    gxs = np.empty(m)
    gys = np.empty(m)
    wts = np.empty(m)
    jxx = jyy = jxy = 0.0
    k = 0
    for r in range(1, rows - 1):
        for c in range(1, cols - 1):
            i = r * cols + c
            dxu = w[i - cols + 1] - w[i - cols - 1]
            dx0 = w[i + 1] - w[i - 1]
            dxd = w[i + cols + 1] - w[i + cols - 1]
            dyl = w[i + cols - 1] - w[i - cols - 1]
            dy0 = w[i + cols] - w[i - cols]
            dyr = w[i + cols + 1] - w[i - cols + 1]
            gx = dxu + dxd + 2.0 * dx0
            gy = dyl + dyr + 2.0 * dy0
            wt = win[i]
            if not (valid[i + 1] and valid[i - 1] and valid[i + cols] and valid[i - cols]):
                wt = 0.0
            gxs[k] = gx
            gys[k] = gy
            wts[k] = wt
            jxx += wt * gx * gx
            jyy += wt * gy * gy
            jxy += wt * gx * gy
            k += 1
    th = fold_line(0.5 * math.atan2(2.0 * jxy, jxx - jyy) + _HALF_PI)
    S = np.zeros(n)
    D = jxx - jyy
    Q = D * D + 4.0 * jxy * jxy
    if not Q > 0.0:
        S[:] = np.inf
        return th, S
    k = 0
    for r in range(1, rows - 1):
        for c in range(1, cols - 1):
            i = r * cols + c
            a = wts[k] * gxs[k]
            b = wts[k] * gys[k]
            u = (D * b - 2.0 * jxy * a) / Q
            v = (D * a + 2.0 * jxy * b) / Q
            # adjoint of gx: rows r-1, r, r+1 with weights 1, 2, 1 at columns c±1
            S[i - cols + 1] += u
            S[i - cols - 1] -= u
            S[i + 1] += 2.0 * u
            S[i - 1] -= 2.0 * u
            S[i + cols + 1] += u
            S[i + cols - 1] -= u
            # adjoint of gy: columns c-1, c, c+1 with weights 1, 2, 1 at rows r±1
            S[i + cols - 1] += v
            S[i - cols - 1] -= v
            S[i + cols] += 2.0 * v
            S[i - cols] -= 2.0 * v
            S[i + cols + 1] += v
            S[i - cols + 1] -= v
            k += 1
    return th, S


@njit(cache=True, error_model="numpy")
def axis_pass(F, x, y, rows, cols, strip, valid, cx0, cy0, R, guess, grad, win0, aniso_max):
    """Step 4: windowed moments of the strip's load, and the gradient axis if ``grad``.

    ``(cx0, cy0)``: the window centre [m], ``R`` its radius [m]; ``win0``: the window
    of the gradient axis (used if ``grad``). Returns ``(ok, angle, cx, cy, W, λ1 - λ2,
    grad, win, sens)``: ``ok`` False when no load is inside the window; ``grad`` is
    kept only while the moments are less anisotropic than ``aniso_max``.
    """
    n = rows * cols
    fn = F[2]
    w = np.zeros(n)
    for i in range(n):
        if strip[i] and fn[i] > 0.0:
            w[i] = fn[i]
    win = window(x, y, cx0, cy0, R)
    sens = np.zeros(0)
    ang_g = guess
    if grad:
        ang_g, sens = gradient_axis(w, win0, valid, rows, cols)
    W, cx, cy, sxx, sxy, syy, th = _moments(w * win, x, y)
    if not W > 0.0:
        return False, guess, cx0, cy0, 0.0, 0.0, grad, win, sens
    lam = max(2.0 * math.hypot(0.5 * (sxx - syy), sxy), 1e-30)
    if abs(math.cos(th - ang_g)) < abs(math.sin(th - ang_g)):
        th += _HALF_PI
    a_m = fold_line(th)
    aniso = lam / max(sxx + syy, 1e-30)
    if grad and aniso >= aniso_max:
        grad = False
    return True, (ang_g if grad else a_m), cx, cy, W, lam, grad, win, sens


@njit(cache=True, error_model="numpy")
def sums_pass(F, x, y, strip, above, on, thr, filled, ang, cx, cy, win, margin, hmax):
    """Final strip about the refined axis and the sums of steps 4-5 of one frame.

    Returns ``(strip, wxe, Σ wxe², shear (3,), torsion sums, normal sums (3,),
    strip moments (6,), torsion capacity, shear field (n, 2))``:

    * ``strip``: taxels within the (filled) thresholded contact's half-width plus
      ``margin`` [m] of the line, at most ``hmax`` [m] (taxels of ``on`` beyond
      ``hmax`` set no width; a subset of the given strip);
    * ``wxe``: the windowed ``w·ξ·η`` of the strip (axis-angle noise);
    * ``(Σ fx, Σ fy, Σ x·fy - y·fx)`` over the strip, ``(Σ fn⁺, Σ x fn⁺, Σ y fn⁺)``,
      ``(N, Σx, Σy, Σx², Σxy, Σy²)`` of the strip taxels, ``Σ fn⁺·|r - cop|``.
    """
    n = x.size
    fx = F[0]
    fy = F[1]
    fn = F[2]
    ca = math.cos(ang)
    sa = math.sin(ang)
    xi = np.empty(n)
    eta = np.empty(n)
    sel_any = False
    hm = 0.0
    for i in range(n):
        dx = x[i] - cx
        dy = y[i] - cy
        xi[i] = ca * dx + sa * dy
        e = ca * dy - sa * dx
        eta[i] = e
        a_i = abs(e)
        ab = above[i]
        sup = on[i]
        if filled and fn[i] > thr and not ab:
            sup = True  # a filled taxel above the threshold: a fit, not a spike
        if sup and strip[i] and a_i <= hmax:  # a taxel beyond hmax sets no width
            sel_any = True
            if a_i > hm:
                hm = a_i
    if not sel_any:
        for i in range(n):
            ab = above[i] or (filled and fn[i] > thr)
            if ab and strip[i]:
                a_i = abs(eta[i])
                if a_i > hm:
                    hm = a_i
    hm += margin
    if hm > hmax:
        hm = hmax
    out = np.zeros(n, np.bool_)
    wxe = np.zeros(n)
    field = np.zeros((n, 2))
    wxe2 = 0.0
    sfx = sfy = mo = 0.0
    pn0 = pnx = pny = 0.0
    s0 = sx = sy = sxx = sxy = syy = 0.0
    for i in range(n):
        if not (strip[i] and abs(eta[i]) <= hm):
            continue
        out[i] = True
        q = win[i] * xi[i] * eta[i]
        wxe[i] = q
        wxe2 += q * q
        a = fx[i]
        b = fy[i]
        field[i, 0] = a
        field[i, 1] = b
        sfx += a
        sfy += b
        mo += x[i] * b - y[i] * a
        v = fn[i] if fn[i] > 0.0 else 0.0
        pn0 += v
        pnx += v * x[i]
        pny += v * y[i]
        s0 += 1.0
        sx += x[i]
        sy += y[i]
        sxx += x[i] * x[i]
        sxy += x[i] * y[i]
        syy += y[i] * y[i]
    copx = pnx / pn0
    copy = pny / pn0
    cap = 0.0
    for i in range(n):
        if out[i] and fn[i] > 0.0:
            dx = x[i] - copx
            dy = y[i] - copy
            cap += fn[i] * math.sqrt(dx * dx + dy * dy)
    return (
        out,
        wxe,
        wxe2,
        np.array([sfx, sfy, mo]),
        np.array([pn0, pnx, pny]),
        np.array([s0, sx, sy, sxx, sxy, syy]),
        cap,
        field,
    )


@njit(cache=True, error_model="numpy")
def grip_sums(F, idx, ref):
    """``(Σ fn, Σ ref, count)`` over the taxels ``idx`` whose normal force in ``F`` is
    not NaN: a frame's normal force over a grip's contact and the grip's there."""
    a = 0.0
    b = 0.0
    k = 0
    for t in range(idx.size):
        v = F[2, idx[t]]
        if v == v:
            a += v
            b += ref[t]
            k += 1
    return a, b, k


@njit(cache=True, error_model="numpy")
def add_scaled_shear(F, conf, s):
    """``F[:2] += s·conf`` in place (NaN taxels stay NaN)."""
    for k in range(2):
        for i in range(F.shape[1]):
            F[k, i] += s * conf[k, i]


@njit(cache=True, error_model="numpy")
def unmix_shear(F, valid, rows, cols, c, sweeps):
    """Take the nearest-neighbour crosstalk out of the shear rows of ``F`` in place.

    Solves ``s + c·N(s) = m`` for the shear ``s`` of each axis (``N``: the sum of the
    4-neighbours, zero beyond the pad border) by ``sweeps`` Gauss-Seidel sweeps from
    ``s = m``, in place (error at most ``4c·(2c/(1 - 2c))^k`` of the largest shear
    after ``k`` sweeps: :func:`.measure._unmix_steps`). Invalid taxels (``valid``
    False, zero in ``F``) count as zero in their neighbours' sums and stay zero. The
    normal row is left as it is.
    """
    n = rows * cols
    m = np.empty((2, n))
    for k in range(2):
        for i in range(n):
            m[k, i] = F[k, i]
    for _ in range(sweeps):
        for k in range(2):
            s = F[k]
            for r in range(rows):
                for q in range(cols):
                    i = r * cols + q
                    if not valid[i]:
                        continue
                    acc = 0.0
                    if r > 0:
                        acc += s[i - cols]
                    if r < rows - 1:
                        acc += s[i + cols]
                    if q > 0:
                        acc += s[i - 1]
                    if q < cols - 1:
                        acc += s[i + 1]
                    s[i] = m[k, i] - c * acc


@njit(cache=True, error_model="numpy")
def fill_apply(F, bad, good, wmat):
    """Fill the ``bad`` taxels of the (3, n) field ``F`` in place: ``wmat @ F[:, good]``."""
    for t in range(bad.size):
        a = b = c = 0.0
        for i in range(good.size):
            wv = wmat[t, i]
            q = good[i]
            a += wv * F[0, q]
            b += wv * F[1, q]
            c += wv * F[2, q]
        F[0, bad[t]] = a
        F[1, bad[t]] = b
        F[2, bad[t]] = c


@njit(cache=True, error_model="numpy")
def filled_terms(
    bad,
    F,
    wxe,
    strip,
    xs,
    ys,
    rels,
    rels_shear,
    good,
    dmat,
    eta_scale,
    ca,
    sa,
    cx,
    cy,
    shrink_n,
    pivot_frames,
    resid,
    noise_var,
):
    """Uncertainty terms of one frame's filled-in taxels (:func:`.measure._filled_terms`).

    ``bad``: their indices, ``xs, ys``: their positions [m], ``rels`` and
    ``rels_shear`` the relative uncertainties of their normal force and shear;
    ``wxe``: the axis angle's per-taxel sensitivity (windowed ``w·ξ·η``
    or the gradient axis' ``∂θ/∂p``); ``dmat`` (k, m): the fill's slope smoother over
    the ``good`` taxels, ``eta_scale`` the line's lateral uncertainty in pitch;
    ``resid`` (k, 2) the residual variances of the fills' local fits along and across
    the axis (:func:`fill_residuals`) and ``noise_var`` the white noise's share of them:
    a filled shear component is uncertain by
    ``√(max((rel_shear·f)², resid - noise_var) + (|∂f/∂|η||·eta_scale)²)``. Returns
    ``(√Σ (wxe·rel·fn⁺)², Σ (y² var fx + x² var fy), ξ_p, pivot-torsion variance)``.
    """
    ax2 = 0.0
    var_b = 0.0
    sw = 0.0
    swx = 0.0
    c0 = ca * cx + sa * cy
    c1 = ca * cy - sa * cx
    k = bad.size
    r2s = np.empty(k)
    qxi = np.empty(k)
    qeta = np.empty(k)
    xis = np.empty(k)
    etas = np.empty(k)
    m = 0
    for t in range(k):
        i = bad[t]
        fx = F[0, i]
        fy = F[1, i]
        fz = F[2, i]
        x = xs[t]
        y = ys[t]
        rel = rels[t]
        r2 = rels_shear[t] * rels_shear[t]
        b = wxe[i] * rel * (fz if fz > 0.0 else 0.0)
        ax2 += b * b
        gx = 0.0  # the fit's slope in |η| of fx, fy at the filled taxel
        gy = 0.0
        for j in range(good.size):
            q = good[j]
            gx += dmat[t, j] * F[0, q]
            gy += dmat[t, j] * F[1, q]
        gx = abs(gx) * eta_scale
        gy = abs(gy) * eta_scale
        f_xi = ca * fx + sa * fy
        f_eta = ca * fy - sa * fx
        # the fill's own error: its relative floor or the scatter of its local fit
        # beyond white noise (sub-taxel structure the fit's model does not follow)
        e_xi = max(r2 * f_xi * f_xi, resid[t, 0] - noise_var)
        e_eta = max(r2 * f_eta * f_eta, resid[t, 1] - noise_var)
        v_fx = ca * ca * e_xi + sa * sa * e_eta
        v_fy = sa * sa * e_xi + ca * ca * e_eta
        var_b += (y * y) * (v_fx + gx * gx) + (x * x) * (v_fy + gy * gy)
        if strip[i]:
            xi = ca * x + sa * y - c0
            eta = ca * y - sa * x - c1
            v_xi = e_xi + ca * ca * gx * gx + sa * sa * gy * gy
            v_eta = e_eta + sa * sa * gx * gx + ca * ca * gy * gy
            wb = v_eta + 1e-30
            sw += wb
            swx += wb * xi
            r2s[m] = 1.0
            qxi[m] = v_xi
            qeta[m] = v_eta
            xis[m] = xi
            etas[m] = eta
            m += 1
    if m == 0:
        return math.sqrt(ax2), var_b, 0.0, 0.0
    xi_p = swx / (sw + shrink_n / pivot_frames)
    var_p = 0.0
    for t in range(m):
        d = xis[t] - xi_p
        var_p += r2s[t] * (d * d * qeta[t] + etas[t] * etas[t] * qxi[t])
    return math.sqrt(ax2), var_b, xi_p, var_p


@njit(cache=True, error_model="numpy")
def fill_weights(xi, eta, bad, good, pitch, h0, neff_min, ridge):
    """Linear smoother (k, m): filled values of ``bad`` from the values of ``good``.

    The local weighted least-squares fit of :func:`.measure._fill_weights` (basis
    ``1, s, Δ|η|, s·Δ|η|, Δξ`` in pitch units, weights ``exp(-(Δ|η|/h)²)`` with ``h``
    from ``h0`` pitch doubled up to five times until every row has ``neff_min``
    effective samples, a ridge ``ridge·Σw`` on the asymmetry terms), evaluated at
    the filled taxel (``1 + s`` at ``Δ = 0``): row ``t`` is ``w_i·(v·X_i)`` with
    ``A v = e₀ + e₁``, ``A = Σ w X Xᵀ + ridge``.
    """
    k = bad.size
    m = good.size
    de = np.empty((k, m))
    dx = np.empty((k, m))
    sg = np.empty((k, m))
    for t in range(k):
        b = bad[t]
        ab = abs(eta[b])
        side = 1.0 if eta[b] >= 0.0 else -1.0
        for i in range(m):
            q = good[i]
            de[t, i] = (abs(eta[q]) - ab) / pitch
            dx[t, i] = (xi[q] - xi[b]) / pitch
            sg[t, i] = 1.0 if eta[q] * side >= 0.0 else -1.0
    h = h0
    w = np.empty((k, m))
    for _ in range(6):
        worst = np.inf
        inv = 1.0 / (h * h)
        for t in range(k):
            s1 = 0.0
            s2 = 0.0
            for i in range(m):
                v = math.exp(-de[t, i] * de[t, i] * inv)
                w[t, i] = v
                s1 += v
                s2 += v * v
            neff = s1 * s1 / max(s2, 1e-300)
            if neff < worst:
                worst = neff
        if worst >= neff_min:
            break
        h *= 2.0
    out = np.empty((k, m))
    dout = np.empty((k, m))
    ainv = np.empty((k, 5, 5))
    A = np.empty((5, 5))
    X = np.empty(5)
    reg = np.array([1e-9, ridge, 1e-9, ridge, 1e-9])
    rhs = np.zeros((5, 2))
    rhs[0, 0] = rhs[1, 0] = 1.0  # value at the filled taxel: 1 + s
    rhs[2, 1] = rhs[3, 1] = 1.0  # its slope in |η|: Δ|η| + s·Δ|η|
    for t in range(k):
        A[:, :] = 0.0
        sw = 0.0
        for i in range(m):
            X[0] = 1.0
            X[1] = sg[t, i]
            X[2] = de[t, i]
            X[3] = sg[t, i] * de[t, i]
            X[4] = dx[t, i]
            wi = w[t, i]
            sw += wi
            for p in range(5):
                for q in range(p, 5):
                    A[p, q] += wi * X[p] * X[q]
        for p in range(5):
            for q in range(p):
                A[p, q] = A[q, p]
            A[p, p] += reg[p] * sw
        V = np.linalg.solve(A, rhs)
        for i in range(m):
            s = sg[t, i]
            d = de[t, i]
            wi = w[t, i]
            xd = dx[t, i]
            out[t, i] = wi * (V[0, 0] + V[1, 0] * s + V[2, 0] * d + V[3, 0] * s * d + V[4, 0] * xd)
            dout[t, i] = wi * (V[0, 1] + V[1, 1] * s + V[2, 1] * d + V[3, 1] * s * d + V[4, 1] * xd)
        ainv[t] = np.linalg.inv(A)
    design = np.empty((k, m, 4))
    design[:, :, 0] = w
    design[:, :, 1] = sg
    design[:, :, 2] = de
    design[:, :, 3] = dx
    return out, dout, design, ainv


@njit(cache=True, error_model="numpy")
def strip_change(field, ref_sum, inv_k, strip):
    """``Σ |field - ref_sum·inv_k|²`` over the ``strip`` taxels of (rows, cols, 2) fields
    (the slip detector's shear-field change, :class:`.slip.SlipDetector`) [N²]."""
    rows, cols = strip.shape
    out = 0.0
    for r in range(rows):
        for c in range(cols):
            if strip[r, c]:
                a = field[r, c, 0] - ref_sum[r, c, 0] * inv_k
                b = field[r, c, 1] - ref_sum[r, c, 1] * inv_k
                out += a * a + b * b
    return out


@njit(cache=True, error_model="numpy")
def fill_residuals(F, good, design, ainv, ca, sa):
    """(k, 2) weighted residual variance [N²] of each filled taxel's local fit, for the
    shear along (ξ) and across (η) the axis (:func:`.measure._filled_terms`).

    ``design`` (k, m, 4) holds the fit's weights and regressors ``(w, s, Δ|η|, Δξ)``
    over the ``good`` taxels and ``ainv`` (k, 5, 5) the inverse of its normal matrix
    (:func:`fill_weights`). Per filled taxel the fit's coefficients ``β = A⁻¹ Σ w X y``
    are formed for both components; the variance is ``Σ w r² / Σ w`` scaled by
    ``n_eff / (n_eff - 5)`` (``n_eff = (Σ w)² / Σ w²``, at least one degree of freedom).
    """
    k = design.shape[0]
    m = good.size
    out = np.zeros((k, 2))
    X = np.empty(5)
    bx = np.empty(5)
    by = np.empty(5)
    yx = np.empty(m)
    yy = np.empty(m)
    for i in range(m):
        q = good[i]
        yx[i] = ca * F[0, q] + sa * F[1, q]
        yy[i] = ca * F[1, q] - sa * F[0, q]
    for t in range(k):
        bx[:] = 0.0
        by[:] = 0.0
        for i in range(m):
            wi = design[t, i, 0]
            s = design[t, i, 1]
            d = design[t, i, 2]
            X[0] = 1.0
            X[1] = s
            X[2] = d
            X[3] = s * d
            X[4] = design[t, i, 3]
            for p in range(5):
                bx[p] += wi * X[p] * yx[i]
                by[p] += wi * X[p] * yy[i]
        cx = ainv[t] @ bx
        cy = ainv[t] @ by
        sw = 0.0
        sw2 = 0.0
        rx = 0.0
        ry = 0.0
        for i in range(m):
            wi = design[t, i, 0]
            s = design[t, i, 1]
            d = design[t, i, 2]
            xd = design[t, i, 3]
            px = cx[0] + cx[1] * s + cx[2] * d + cx[3] * s * d + cx[4] * xd
            py = cy[0] + cy[1] * s + cy[2] * d + cy[3] * s * d + cy[4] * xd
            ex = yx[i] - px
            ey = yy[i] - py
            sw += wi
            sw2 += wi * wi
            rx += wi * ex * ex
            ry += wi * ey * ey
        neff = sw * sw / max(sw2, 1e-300)
        dof = neff / max(neff - 5.0, 1.0)
        out[t, 0] = rx / max(sw, 1e-300) * dof
        out[t, 1] = ry / max(sw, 1e-300) * dof
    return out
