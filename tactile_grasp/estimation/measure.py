"""One tactile frame -> one contact measurement: axis line, centre of pressure, shear wrench.

This is the per-frame fast path of the estimator (~0.1–0.2 ms for a 16 × 16 pad, numpy on
precomputed taxel grids; ``tactile-grasp bench --only estimation``). Pad frame and force convention of CONTRIBUTING.md:
``forces[r, c] = (fx, fy, fn)`` [N], ``(fx, fy)`` the traction the object applies to
the pad, ``fn >= 0`` compressive; taxel centres at ``x = (c - (cols-1)/2)·pitch``,
``y = (r - (rows-1)/2)·pitch``.

Steps and their assumptions:

1. **Tare** (:class:`Tare`): the mean of unloaded frames read just before the grasp is
   subtracted (static offsets, and the offset at the current temperature); its
   per-axis scatter is the white-noise level. Without a tare the noise is estimated
   from the frame (negative normal readings are noise only; MAD of the off-contact
   shear), and offsets stay as error. Per-taxel gains are the calibration's job
   (:mod:`tactile_grasp.sensor.calibration`).
2. **Axis line, first pass**: principal axes of the normal force above a threshold
   (``max(3σ_n, 0.15·max fn)``). The tool is a prism pressed along its principal axis,
   so its contact is mirror-symmetric about the axis line and invariant along it; a
   clearly elongated contact lies along its major axis, otherwise (a double line
   across a flute or valley can be wider than long) the axis is the eigenvector along
   which the pressure varies least (smaller directional-gradient energy). The
   **contact strip** is every taxel within the thresholded contact's half-width plus
   ``STRIP_MARGIN`` pitch (which also collects the crosstalk spill-over) of the line.
3. **Invalid taxels** (NaN, flagged dead) inside the strip are filled from valid strip
   taxels of both sides of the line at the same distance ``|η|`` from it
   (:func:`_impute`, :func:`_fill_weights`: the field is invariant along the axis up
   to the linear torsion part, the pressure is even in ``η`` and the conforming
   traction odd); they are filled again about the refined axis of step 4 (the rough
   axis can be far off for a wide contact) and the axis refined once more. A frame
   with fewer than ``min_valid_fraction`` valid taxels is a dropped frame
   (:class:`~tactile_grasp.estimation.errors.FrameRejectedError`). Limitation: where a
   line contact ends on the pad's rim the field is not invariant, and a dead taxel
   there is filled poorly; step 6 takes its lever away, step 5 says what is left.
4. **Axis line, second pass**: second moments of every strip taxel's normal force (no
   threshold: thresholding a taxel-sampled line biases its angle) under the smooth
   window ``(1 - r²/R²)²`` centred on the contact. The windowed field is symmetric
   about the line whatever the pad's square border clips off, so the line is an
   eigenvector (the one closest to the first pass; for a contact wider than
   ``AXIS_GRADIENT_HALF`` pitch, whose two moments are nearly equal, the one closest to
   the direction of least pressure variation, :func:`_gradient_axis`, computed from
   valid taxels only). ``R`` adapts to the contact's
   half-width (7 mm for narrow lines, 5 mm for contacts wider than 5 mm, which reach
   the pad's rim, whose compliance breaks the along-axis invariance). Accuracy:
   sub-taxel; on ideal frames ~0.05° median, ≤ ~1° for a wide fluted handle.
   The shear wrench is summed over the strip: force ``F = Σ (fx, fy)`` [N] and the
   torsion about the pad origin ``M_o = Σ x·fy - y·fx`` [N·m]. A linear
   nearest-neighbour crosstalk ``c`` scales every sum by ``1 + 4c`` (exact away from
   the pad border), which is divided out when ``crosstalk`` is given.
5. **Uncertainty** (white noise ``σ`` per taxel and axis, independent): ``σ_F = σ·√N``
   (inflated by ``√(1 + 1/n_tare)``), ``σ_M = σ·√(Σ |r_i|²)`` per frame; the static
   part, the same in every frame of a hold, is ``σ_M/√n_tare`` (the tare's own noise)
   plus ``IMPUTE_REL·|r × f|`` per filled-in taxel (its shear, mostly the conforming
   traction on curved or edge faces, is only known to ~30 %; 100 % on the pad's rim,
   where a line contact ends and its unpaired conforming traction has the longest
   lever), so a pad with a badly placed dead taxel weighs little in the fusion;
   the axis-angle standard deviation propagates the normal-force noise through the
   windowed moments, ``σ_α = σ_n·√(Σ (w ξ η)²)/(W·(λ1 - λ2))`` (ξ, η along and across
   the axis, w the window, W the windowed load, λ the windowed moments); its static
   part from filled taxels uses ``IMPUTE_REL·fn`` per filled taxel in place of ``σ_n``.
6. **Pivot** (dead-taxel-robust torsion). The conforming traction of a prism points
   across the axis and is odd in ``η``: it carries no net force and no torsion, but a
   filled taxel's error ``e`` (mostly across the axis) adds ``r_b × e`` to ``M_o``.
   About a point ``p`` on the axis at the filled taxel's ``ξ`` that error has no
   lever, and ``M_o = M_p + p × F``. So ``p`` is the ξ-centroid of the filled taxels
   weighted by their fill variance (shrunk towards the contact centre by the white
   noise ``σ²·N·ξ_p²/PIVOT_FRAMES`` a far pivot adds over a hold), and with a known
   load vector ``F`` (catalogue weight share and pad pose, :mod:`.pose`) the torsion
   about the origin is ``M_p + p × F``: exact for one filled taxel up to its small
   along-axis error × ``η``. Without filled taxels ``p`` is the contact centre.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import as_array, check_nonnegative, check_positive, check_range
from ..exceptions import InputError
from .errors import FrameRejectedError

__all__ = ["Tare", "ContactMeasurement", "measure_contact", "forces_of"]

_MAD = 1.4826  # MAD -> standard deviation for Gaussian noise
_ONES3 = np.ones(3)
#: relative uncertainty of a filled-in (dead) taxel's shear and normal force [-]
IMPUTE_REL = 0.3
#: the same within two taxels of the pad border (the rim) [-]
IMPUTE_REL_RIM = 1.0
#: margin of the contact strip beyond the thresholded contact [pitch]
STRIP_MARGIN = 1.0
#: half-width [pitch] from which the pressure gradients pick the principal axis
AXIS_GRADIENT_HALF = 3.0
#: fill dead taxels again about the refined axis (1) or not (0) [-]
REFILL = 1.0
#: frames of a hold the torsion pivot is chosen for [-]
PIVOT_FRAMES = 30.0


@dataclass(frozen=True, eq=False)
class Tare:
    """Unloaded reading of a sensor, subtracted before estimation.

    Attributes:
        offset: (rows, cols, 3) mean unloaded reading [N] (NaN where a taxel read NaN).
        noise_std: (3,) white-noise standard deviation per axis (fx, fy, fn) [N].
        n_frames: frames averaged [-].
    """

    offset: np.ndarray
    noise_std: np.ndarray
    n_frames: int

    @classmethod
    def from_frames(cls, frames: Iterable[Any]) -> Tare:
        """Tare from unloaded frames (``TactileFrame`` or (rows, cols, 3) arrays [N]).

        At least two frames are needed for the noise estimate.
        """
        arrs = [forces_of(f) for f in frames]
        if len(arrs) < 2:
            raise InputError("frames", len(arrs), "at least 2 unloaded frames")
        stack = np.stack(arrs)
        if not np.all(np.isfinite(stack) | np.isnan(stack)):
            raise InputError("frames", "<inf values>", "finite readings or NaN")
        with np.errstate(invalid="ignore"):
            offset = stack.mean(axis=0)
            ok = np.isfinite(offset).all(axis=-1)
            if not ok.any():
                raise InputError("frames", "<all NaN>", "frames with valid taxels")
            var = stack[:, ok].var(axis=0, ddof=1)  # (n_ok, 3)
        noise = np.sqrt(np.median(var, axis=0))
        offset.setflags(write=False)
        noise.setflags(write=False)
        return cls(offset=offset, noise_std=noise, n_frames=len(arrs))


@dataclass(frozen=True, eq=False)
class ContactMeasurement:
    """What one frame says about one contact (pad frame, SI units).

    Attributes:
        axis_angle: line angle of the contact's axis from pad x [rad], in (-π/2, π/2].
        axis_std: its standard deviation [rad].
        centre_of_pressure: (2,) normal-force-weighted centre of the strip [m].
        normal_force: summed compressive normal force over the strip [N].
        shear_force: (2,) summed tangential force (fx, fy) over the strip [N].
        shear_force_std: standard deviation of each component [N].
        torsion_origin: torsion of the shear about the pad origin, ``Σ x·fy - y·fx`` [N·m].
        torsion: torsion about the centre of pressure [N·m].
        torsion_std: standard deviation of either torsion from this frame's white
            noise [N·m].
        torsion_bias_std: standard deviation of the part of the torsion error that
            is the same in every frame of a hold (the tare's own noise, filled-in dead
            taxels) [N·m].
        torsion_capacity: ``Σ fn_i·|r_i - cop|`` over the strip [N·m]: the torsion of a
            fully sliding pure rotation per unit friction coefficient.
        n_strip: taxels in the strip [-].
        n_imputed: invalid taxels filled from neighbours [-].
        valid_fraction: valid taxels / all taxels [-].
        noise_std: (3,) white-noise standard deviation used (fx, fy, fn) [N].
        shear_field: (rows, cols, 2) cleaned shear, zero outside the strip [N] (for the
            slip detector's shear-change test).
        strip: (rows, cols) bool strip mask.
        timestamp: frame time [s].
        axis_bias_std: standard deviation of the static part of the axis-angle error
            from filled-in taxels (the same in every frame of a hold) [rad].
        pivot: (2,) point on the axis line about which the filled-in taxels'
            across-axis shear has (on average) no lever [m]: the contact's centre on
            the axis without filled taxels, else their ξ-centroid weighted by the
            variance of their fill (module docstring, step 6).
        pivot_torsion: torsion of the strip's shear about ``pivot``,
            ``Σ (r_i - pivot) × f_i`` [N·m]; ``torsion_origin = pivot_torsion +
            pivot × shear_force``.
        pivot_torsion_std: its white-noise standard deviation per frame [N·m].
        pivot_torsion_bias_std: its static part (tare noise, filled taxels) [N·m].
    """

    axis_angle: float
    axis_std: float
    centre_of_pressure: np.ndarray
    normal_force: float
    shear_force: np.ndarray
    shear_force_std: float
    torsion_origin: float
    torsion: float
    torsion_std: float
    torsion_bias_std: float
    torsion_capacity: float
    n_strip: int
    n_imputed: int
    valid_fraction: float
    noise_std: np.ndarray
    shear_field: np.ndarray
    strip: np.ndarray
    timestamp: float = 0.0
    axis_bias_std: float = 0.0
    pivot: np.ndarray | None = None
    pivot_torsion: float = float("nan")
    pivot_torsion_std: float = float("nan")
    pivot_torsion_bias_std: float = float("nan")

    @property
    def axis(self) -> np.ndarray:
        """(2,) unit vector along the axis line (the angle's direction) [-]."""
        return np.array([np.cos(self.axis_angle), np.sin(self.axis_angle)])


class _Grid:
    """Taxel coordinates of one pad geometry (cached)."""

    def __init__(self, rows: int, cols: int, pitch: float):
        self.rows, self.cols, self.pitch = rows, cols, pitch
        x = (np.arange(cols) - 0.5 * (cols - 1)) * pitch
        y = (np.arange(rows) - 0.5 * (rows - 1)) * pitch
        self.X, self.Y = np.meshgrid(x, y)
        self.x = self.X.ravel().copy()
        self.y = self.Y.ravel().copy()
        self.r2 = self.x * self.x + self.y * self.y
        self.xy = np.stack([self.x, self.y])  # (2, n)
        # monomials 1, x, y, x², xy, y² (one matrix product gives all raw moments)
        self.mono = np.stack(
            [
                np.ones(rows * cols),
                self.x,
                self.y,
                self.x * self.x,
                self.x * self.y,
                self.y * self.y,
            ]
        )
        rr, cc = np.divmod(np.arange(rows * cols), cols)
        # 4-neighbour indices of every taxel, rows*cols where there is none
        n_all = rows * cols
        idx = np.arange(n_all)
        self.nbr = np.stack(
            [
                np.where(rr > 0, idx - cols, n_all),
                np.where(rr < rows - 1, idx + cols, n_all),
                np.where(cc > 0, idx - 1, n_all),
                np.where(cc < cols - 1, idx + 1, n_all),
            ],
            axis=1,
        )
        ring = np.minimum(np.minimum(rr, rows - 1 - rr), np.minimum(cc, cols - 1 - cc))
        # relative uncertainty of a filled-in taxel: the rim (outer two rings) breaks the
        # along-axis invariance the filling relies on
        self.impute_rel = np.where(ring < 2, IMPUTE_REL_RIM, IMPUTE_REL)
        self.n = rows * cols
        side = min(rows, cols) * pitch
        self.r_max = 0.44 * side  # 7 mm on a 16 mm pad
        self.r_min = 0.31 * side  # 5 mm
        self.w_lo = 0.19 * side  # 3 mm
        self.w_hi = 0.31 * side  # 5 mm

    def radius_for(self, half_width: float) -> float:
        """Window radius [m] for a contact of half-width ``half_width`` [m]."""
        t = min(max((half_width - self.w_lo) / (self.w_hi - self.w_lo), 0.0), 1.0)
        return self.r_max + t * (self.r_min - self.r_max)


_GRIDS: dict[tuple[int, int, float], _Grid] = {}


def _grid(rows: int, cols: int, pitch: float) -> _Grid:
    key = (rows, cols, float(pitch))
    g = _GRIDS.get(key)
    if g is None:
        if len(_GRIDS) > 16:
            _GRIDS.clear()
        g = _GRIDS[key] = _Grid(rows, cols, pitch)
    return g


def forces_of(frame: Any) -> np.ndarray:
    """(rows, cols, 3) force array [N] of a ``TactileFrame`` or an array-like."""
    f = getattr(frame, "forces", None)
    if f is None:
        f = as_array("frame", frame, (None, None, 3), allow_nan=True)
    return f


_IMPUTE_CACHE: dict[bytes, tuple] = {}
#: kernel width of the fill in |η| [pitch] (start; doubled while too few samples)
IMPUTE_H = 0.16
#: effective samples the fill asks for before it stops widening its kernel [-]
IMPUTE_NEFF = 8.0
#: ridge on the asymmetry terms of the fill, relative to the summed weight [-]
IMPUTE_RIDGE = 0.05


def _fill_weights(xi, eta, bad, good, pitch):
    """Linear smoother (k, m): filled values of ``bad`` from the values of ``good``.

    Model (a prism pressed along its axis; see :func:`_impute`): each force component
    at ``(ξ, η)`` is ``even(|η|) + sign(η)·odd(|η|) + ξ·lin(|η|)``: the normal pressure
    and the stick area are even in ``η``, the conforming traction across the axis is
    odd, and the torsional stick shear is linear along the axis. Each invalid taxel
    gets the local weighted least-squares fit, over valid taxels of both sides of the
    line, with basis ``1, s, Δ|η|, s·Δ|η|, Δξ`` (``s = ±1``: same side / mirror side)
    and weights ``exp(-(Δ|η|/h)²)``, evaluated at its own position (``1 + s`` at
    ``Δ = 0``). A small ridge on the asymmetry terms ``s`` and ``s·Δ|η|`` makes the fit
    fall back to the mirror image when one side has no samples.
    """
    ab = np.abs(eta[bad])[:, None]
    ag = np.abs(eta[good])[None, :]
    side = np.where(eta[bad] >= 0.0, 1.0, -1.0)[:, None]
    sg = np.where(eta[good][None, :] * side >= 0.0, 1.0, -1.0)
    de = (ag - ab) / pitch  # (k, m)
    dx = (xi[good][None, :] - xi[bad][:, None]) / pitch
    h = IMPUTE_H
    for _ in range(6):
        w = np.exp(-((de / h) ** 2))
        sw = w.sum(axis=1)
        neff = sw * sw / np.maximum((w * w).sum(axis=1), 1e-300)
        if neff.min() >= IMPUTE_NEFF:
            break
        h *= 2.0
    X = np.stack([np.ones_like(de), sg, de, sg * de, dx], axis=-1)  # (k, m, 5)
    Xw = X * w[..., None]
    A = np.einsum("kmp,kmq->kpq", Xw, X)
    reg = np.array([1e-9, IMPUTE_RIDGE, 1e-9, IMPUTE_RIDGE, 1e-9])
    A += reg[None, :, None] * np.eye(5)[None] * sw[:, None, None]
    sol = np.linalg.solve(A, np.swapaxes(Xw, 1, 2))  # (k, 5, m)
    return sol[:, 0, :] + sol[:, 1, :]


def _impute(
    f: np.ndarray,
    valid: np.ndarray,
    g: _Grid,
    region: np.ndarray,
    pitch: float,
    key: tuple,
    loose: float = 1.0,
) -> np.ndarray | None:
    """Fill invalid taxels of ``region`` in place from taxels at the same distance η.

    A prism's contact field is invariant along the axis up to the linear torsion part,
    and two taxels whose centres lie at the same distance ``|η|`` from the axis line
    (on either side: mirror symmetry) intersect the contact alike; an oblique line
    samples ``|η|`` densely along its length. Each invalid taxel gets the local
    weighted least-squares fit of :func:`_fill_weights` (kernel ``h = IMPUTE_H``
    pitch, doubled up to five times while fewer than ``IMPUTE_NEFF`` effective
    samples carry weight). The fit is linear in the data, so its weights depend only
    on the geometry; they are cached per dead-taxel mask (``key = (mask bytes, angle,
    cx, cy, half-width)``) and reused while the axis pose stays within 1.5° and half
    a pitch (``loose`` times that: the first, provisional fill before the refill about
    the refined axis reuses weights of a nearby pose).
    ``f`` is the flattened (n, 3) field with zeros at invalid taxels; ``g`` the taxel
    grid. Returns the filled taxel indices (None if none).
    """
    mask_key, angle, cx, cy, half = key
    hit = _IMPUTE_CACHE.get(mask_key)
    if hit is not None:
        a0, cx0, cy0, h0 = hit[0]
        da = abs((angle - a0 + 0.5 * math.pi) % math.pi - 0.5 * math.pi)
        if (
            da > 0.026 * loose
            or abs(cx - cx0) + abs(cy - cy0) > 0.5 * pitch * loose
            or abs(half - h0) > 2.0 * pitch
        ):
            hit = None
    if hit is None:
        bad = np.flatnonzero(~valid & region)
        good = np.flatnonzero(valid & region)
        if bad.size == 0 or good.size < 3:
            hit = ((angle, cx, cy, half), bad[:0], good[:0], np.zeros((0, 0)))
        else:
            xi, eta = _xi_eta(angle, cx, cy, g)
            wmat = _fill_weights(xi, eta, bad, good, pitch)
            hit = ((angle, cx, cy, half), bad, good, wmat)
        if len(_IMPUTE_CACHE) > 64:
            _IMPUTE_CACHE.clear()
        _IMPUTE_CACHE[mask_key] = hit
    _, bad, good, wmat = hit
    if bad.size == 0:
        return None
    f[bad] = wmat @ f[good]
    return bad


def _moments(w: np.ndarray, g: _Grid):
    """Total, centroid and central second moments of the weights ``w`` (one product)."""
    m0, mx, my, mxx, mxy, myy = g.mono @ w
    cx, cy = mx / m0, my / m0
    return m0, cx, cy, mxx / m0 - cx * cx, mxy / m0 - cx * cy, myy / m0 - cy * cy


def _fold(angle: float) -> float:
    """A line angle folded to (-π/2, π/2]."""
    a = (angle + 0.5 * math.pi) % math.pi - 0.5 * math.pi
    return 0.5 * math.pi if a <= -0.5 * math.pi + 1e-15 else a


def _rough_axis(w0: np.ndarray, F2: np.ndarray, g: _Grid):
    """First pass: unwindowed principal axes of the thresholded load + disambiguation.

    A clearly elongated contact (moment ratio > 4) lies along its major axis;
    otherwise (a double line across a flute or valley can be wider than long) the axis
    is the eigenvector along which the pressure varies least (smaller
    directional-gradient energy, central differences).
    """
    W, cx, cy, sxx, sxy, syy = _moments(w0, g)
    th = 0.5 * math.atan2(2.0 * sxy, sxx - syy)
    half = math.hypot(0.5 * (sxx - syy), sxy)
    mean = 0.5 * (sxx + syy)
    if mean - half > 0.0 and (mean + half) > 4.0 * (mean - half):
        return _fold(th), cx, cy  # clearly elongated: a single line contact
    gx = F2[:, 2:] - F2[:, :-2]
    gy = F2[2:, :] - F2[:-2, :]
    exx = float(np.vdot(gx, gx))
    eyy = float(np.vdot(gy, gy))
    exy = float(np.vdot(gx[1:-1, :], gy[:, 1:-1]))
    c, s_ = math.cos(th), math.sin(th)
    e1 = c * c * exx + 2 * c * s_ * exy + s_ * s_ * eyy
    e2 = s_ * s_ * exx - 2 * c * s_ * exy + c * c * eyy
    return _fold(th if e1 <= e2 else th + 0.5 * math.pi), cx, cy


def _strip(angle: float, cx: float, cy: float, w0: np.ndarray, g: _Grid):
    """Taxels within the thresholded contact's half-width + a margin of the axis line.

    Only thresholded taxels with a thresholded 4-neighbour count for the half-width
    (an isolated taxel above the threshold is a noise spike, not contact).
    Returns ``(strip mask, |η|, half-width)`` with ``η`` the signed distance from the
    axis line through ``(cx, cy)`` [m].
    """
    ca, sa = math.cos(angle), math.sin(angle)
    ae = np.abs(ca * g.y - sa * g.x - (ca * cy - sa * cx))
    on = _supported(w0 > 0, g)
    half = float(ae[on].max())
    return ae <= half + STRIP_MARGIN * g.pitch, ae, half


def _supported(mask: np.ndarray, g: _Grid) -> np.ndarray:
    """Taxels of ``mask`` (flat) with at least one 4-neighbour in it (all if none)."""
    ext = np.append(mask, False)  # index n: "no neighbour"
    on = mask & ext[g.nbr].any(axis=1)
    return on if on.any() else mask


def _xi_eta(angle: float, cx: float, cy: float, g: _Grid):
    """Taxel coordinates along (ξ) and across (η) the axis line through (cx, cy) [m]."""
    ca, sa = math.cos(angle), math.sin(angle)
    xi = ca * g.x + sa * g.y - (ca * cx + sa * cy)
    eta = ca * g.y - sa * g.x - (ca * cy - sa * cx)
    return xi, eta


def _gradient_axis(w, win, valid, rows, cols):
    """Axis of a wide contact: the direction along which the pressure does not vary.

    Structure tensor ``J = Σ win·∇p ∇pᵀ`` of the windowed pressure (central
    differences between valid taxels); the axis is its eigenvector of the smaller
    eigenvalue (a prism's contact is invariant along its axis, so ``∇p ⟂ axis``).
    """
    P = w.reshape(rows, cols)
    Wn = win.reshape(rows, cols)[1:-1, 1:-1]
    gx = P[1:-1, 2:] - P[1:-1, :-2]
    gy = P[2:, 1:-1] - P[:-2, 1:-1]
    if valid is not None:
        V = valid.reshape(rows, cols)
        ok = V[1:-1, 2:] & V[1:-1, :-2] & V[2:, 1:-1] & V[:-2, 1:-1]
        Wn = Wn * ok
    jxx = float(np.vdot(Wn * gx, gx))
    jyy = float(np.vdot(Wn * gy, gy))
    jxy = float(np.vdot(Wn * gx, gy))
    th = 0.5 * math.atan2(2.0 * jxy, jxx - jyy) + 0.5 * math.pi
    return _fold(th)


def _windowed_axis(w: np.ndarray, g: _Grid, cx: float, cy: float, R: float, guess: float):
    """Second pass: moments under the window ``(1 - r²/R²)²`` centred on the contact.

    The window is centred on the first-pass centroid, which lies on the axis line up
    to the clipping asymmetry. Returns ``(angle, cx, cy, window, W, λ1 - λ2)``.
    """
    inv_r2 = 1.0 / (R * R)
    win = 1.0 - (g.r2 - 2.0 * cx * g.x - 2.0 * cy * g.y + (cx * cx + cy * cy)) * inv_r2
    np.maximum(win, 0.0, out=win)
    win *= win
    W, cx, cy, sxx, sxy, syy = _moments(w * win, g)
    if not W > 0.0:
        raise FrameRejectedError("no contact inside the moment window")
    th = 0.5 * math.atan2(2.0 * sxy, sxx - syy)
    lam = max(2.0 * math.hypot(0.5 * (sxx - syy), sxy), 1e-30)
    if abs(math.cos(th - guess)) < abs(math.sin(th - guess)):
        th += 0.5 * math.pi
    return _fold(th), cx, cy, win, W, lam


def measure_contact(
    frame: Any,
    tare: Tare | None = None,
    *,
    pitch: float | None = None,
    noise_std: Any = None,
    crosstalk: float = 0.0,
    threshold: float | None = None,
    window_radius: float | None = None,
    min_valid_fraction: float = 0.5,
) -> ContactMeasurement:
    """Measure the contact axis, centre of pressure and shear wrench of one frame.

    Args:
        frame: a ``TactileFrame`` or a (rows, cols, 3) force array [N] (then ``pitch``).
        tare: unloaded reading to subtract (also gives the noise level).
        pitch: taxel pitch [m], only for an array ``frame``.
        noise_std: (3,) or scalar white-noise std per axis [N]; default from ``tare``,
            else estimated from the frame (negative normal readings, off-contact shear).
        crosstalk: nearest-neighbour crosstalk fraction of the sensor [-] (divided
            out of the shear sums).
        threshold: normal force [N] above which a taxel is in contact for the first
            (rough) axis fit and the strip width; default ``max(3σ_n, 0.15·max fn)``.
        window_radius: radius of the moment window [m]; default adapts to the
            contact's half-width ``w``: 0.44 × the pad's smaller side (7 mm on the
            16 mm pad) for ``w <= 3 mm``, 0.31 × (5 mm) for ``w >= 5 mm``, linear
            between (a wide contact reaches the pad's rim, whose compliance breaks
            the along-axis invariance).
        min_valid_fraction: below this fraction of valid taxels the frame is dropped.

    Returns:
        :class:`ContactMeasurement`.

    Raises:
        FrameRejectedError: dropped/mostly-NaN frame, or no contact.
    """
    forces = forces_of(frame)
    pad = getattr(frame, "pad", None)
    if pad is not None:
        pitch = pad.pitch
    elif pitch is None:
        raise InputError("pitch", pitch, "the taxel pitch in m when frame is an array")
    else:
        pitch = check_positive("pitch", pitch, "m")
    rows, cols, _ = forces.shape
    g = _grid(rows, cols, pitch)
    if crosstalk:
        crosstalk = check_range("crosstalk", crosstalk, 0.0, 0.2)
    f = forces
    if tare is not None:
        if tare.offset.shape != forces.shape:
            raise InputError("tare", tare.offset.shape, f"a tare of shape {forces.shape}")
        f = f - tare.offset
    f = f.reshape(-1, 3)
    nan_rows = np.isnan(f @ _ONES3)  # NaN propagates through the sum of the axes
    n_imputed = 0
    if nan_rows.any():
        valid = ~nan_rows
        n_valid = int(valid.sum())
        if n_valid < min_valid_fraction * g.n:
            raise FrameRejectedError(
                f"dropped frame: {g.n - n_valid} of {g.n} taxels NaN "
                f"(needs >= {min_valid_fraction:.0%} valid)"
            )
        n_imputed = g.n - n_valid
        f = np.where(valid[:, None], f, 0.0)
    else:
        valid = None
        n_valid = g.n
    if not np.isfinite(f).all():
        raise InputError("frame", "<inf values>", "finite readings or NaN")
    fx = f[:, 0]
    fy = f[:, 1]
    fn = f[:, 2]
    # noise level
    if noise_std is not None:
        sig = np.broadcast_to(as_array("noise_std", noise_std), (3,)).astype(float)
        if np.any(sig < 0):
            raise InputError("noise_std", noise_std, "standard deviations >= 0 in N")
    elif tare is not None:
        sig = tare.noise_std
    else:
        # pure-noise taxels read fn symmetric about 0; contact taxels read fn > 0, so
        # the negative readings are noise only: E[fn² | fn < 0] = σ_n²
        neg = fn[fn < 0.0]
        sn = float(np.sqrt(np.mean(neg * neg))) if neg.size >= 8 else 0.0
        off = fn < 3.0 * sn
        if np.count_nonzero(off) >= 8 and sn > 0.0:
            st = _MAD * float(np.median(np.abs(np.concatenate([fx[off], fy[off]]))))
        else:
            st = sn
        sig = np.array([st, st, sn])
    sig_t = math.sqrt(0.5 * (sig[0] ** 2 + sig[1] ** 2))
    sig_n = float(sig[2])
    if threshold is None:
        thr = max(3.0 * sig_n, 0.15 * float(fn.max()))
    else:
        thr = check_nonnegative("threshold", threshold, "N")
    if window_radius is not None:
        window_radius = check_positive("window_radius", window_radius, "m")
    w0 = np.where(fn > thr, fn, 0.0)
    if np.count_nonzero(w0) < 3:
        raise FrameRejectedError(
            f"no contact: fewer than 3 taxels above {thr:.3g} N (max {float(fn.max()):.3g} N)"
        )
    # pass 1: rough axis, strip, dead-taxel filling
    angle, cx, cy = _rough_axis(w0, fn.reshape(rows, cols), g)
    strip, _, half = _strip(angle, cx, cy, w0, g)
    filled = None
    if n_imputed:
        # the filling weights depend on the geometry only: cached per dead-taxel mask
        # and reused while the axis pose stays within 1.5° and 0.5 mm (a hold)
        key = (valid.tobytes(), angle, cx, cy, half)
        filled = _impute(f, valid, g, strip, pitch, key, loose=4.0 if REFILL else 1.0)
        w0 = np.where(fn > thr, fn, 0.0)
    # pass 2: windowed moments of every strip taxel (no threshold)
    R = g.radius_for(half) if window_radius is None else window_radius
    w = np.where(strip, np.maximum(fn, 0.0), 0.0)
    if half >= AXIS_GRADIENT_HALF * pitch:
        # a wide contact (a double line across a flute) has nearly equal moments:
        # the pressure gradients pick which principal axis is the tool's
        R0 = g.radius_for(half)
        win0 = np.maximum(1.0 - ((g.x - cx) ** 2 + (g.y - cy) ** 2) / (R0 * R0), 0.0) ** 2
        angle = _gradient_axis(w, win0, valid, rows, cols)
    angle, cx, cy, win, W, lam = _windowed_axis(w, g, cx, cy, R, angle)
    if filled is not None and REFILL:
        # fill again about the refined axis (the rough one can be off, even by 90° for
        # a wide contact) and refine the axis once more
        f[filled] = 0.0
        key = (valid.tobytes() + b"2", angle, cx, cy, half)
        filled = _impute(f, valid, g, strip, pitch, key)
        w0 = np.where(fn > thr, fn, 0.0)
        w = np.where(strip, np.maximum(fn, 0.0), 0.0)
        angle, cx, cy, win, W, lam = _windowed_axis(w, g, cx, cy, R, angle)
    xi, eta = _xi_eta(angle, cx, cy, g)
    ae = np.abs(eta)
    sel = _supported(w0 > 0, g) & strip
    if not sel.any():
        sel = (w0 > 0) & strip
    strip &= ae <= float(ae[sel].max(initial=0.0)) + STRIP_MARGIN * pitch
    # axis-angle noise through the windowed moments
    wxe = win * xi * eta * strip
    axis_std = sig_n * math.sqrt(float(wxe @ wxe)) / (W * lam)
    axis_bias_std = 0.0
    if filled is not None:
        # a filled taxel's normal force is uncertain by IMPUTE_REL (its rim value 100 %)
        fb = wxe[filled] * g.impute_rel[filled] * np.maximum(f[filled, 2], 0.0)
        axis_bias_std = math.sqrt(float(fb @ fb)) / (W * lam)
    # shear wrench over the strip
    scale = 1.0 / (1.0 + 4.0 * crosstalk)
    st = strip[:, None] * f  # (n, 3) strip forces
    sx = st[:, 0]
    sy = st[:, 1]
    Fx, Fy = st[:, :2].sum(axis=0) * scale
    Mo = float(g.x @ sy - g.y @ sx) * scale
    fn_s = np.maximum(st[:, 2], 0.0)
    Fn = float(fn_s.sum())
    copx, copy = (g.xy @ fn_s) / Fn
    Mc = Mo - (copx * Fy - copy * Fx)
    n_strip = int(np.count_nonzero(strip))
    r2_strip = float(g.r2 @ strip)
    var_M = sig_t * sig_t * r2_strip
    var_B = 0.0 if tare is None else var_M / tare.n_frames
    if filled is not None:
        # a filled taxel is uncertain by IMPUTE_REL of its (large, conforming) shear
        fb = f[filled]
        var_B += float(
            np.sum(
                g.impute_rel[filled] ** 2
                * ((g.x[filled] * fb[:, 1]) ** 2 + (g.y[filled] * fb[:, 0]) ** 2)
            )
        )
    sig_M = math.sqrt(var_M) * scale
    sig_B = math.sqrt(var_B) * scale
    inflate = 1.0 if tare is None else math.sqrt(1.0 + 1.0 / tare.n_frames)
    sig_F = sig_t * math.sqrt(n_strip) * inflate * scale
    cap = float(fn_s @ np.hypot(g.x - copx, g.y - copy))
    # pivot on the axis line where the filled taxels' across-axis shear has no lever
    ca, sa = math.cos(angle), math.sin(angle)
    xi_p = 0.0
    var_P = 0.0
    if filled is not None:
        fi = filled[strip[filled]]
        if fi.size:
            fb = f[fi]
            f_xi = ca * fb[:, 0] + sa * fb[:, 1]
            f_eta = ca * fb[:, 1] - sa * fb[:, 0]
            rel2 = g.impute_rel[fi] ** 2
            wb = rel2 * f_eta * f_eta + 1e-30
            # shrunk towards the centre by the white noise a far pivot adds over a
            # hold of PIVOT_FRAMES frames (σ²·N·ξ̄² per frame)
            shrink = sig_t * sig_t * int(np.count_nonzero(strip)) / PIVOT_FRAMES
            xi_p = float(wb @ xi[fi]) / (float(wb.sum()) + shrink)
            var_P = float(np.sum(rel2 * (((xi[fi] - xi_p) * f_eta) ** 2 + (eta[fi] * f_xi) ** 2)))
    px, py = cx + xi_p * ca, cy + xi_p * sa
    Mp = Mo - (px * Fy - py * Fx)
    # white noise of Σ (r - p) × f over the strip: σ²·Σ |r_i - p|²
    sx_strip = g.xy @ strip
    rp2 = r2_strip - 2.0 * (px * sx_strip[0] + py * sx_strip[1]) + n_strip * (px * px + py * py)
    var_Mp = sig_t * sig_t * max(rp2, 0.0)
    var_P += 0.0 if tare is None else var_Mp / tare.n_frames
    return ContactMeasurement(
        axis_angle=angle,
        axis_std=axis_std,
        centre_of_pressure=np.array([copx, copy]),
        normal_force=Fn,
        shear_force=np.array([Fx, Fy]),
        shear_force_std=sig_F,
        torsion_origin=Mo,
        torsion=float(Mc),
        torsion_std=sig_M,
        torsion_bias_std=sig_B,
        torsion_capacity=cap,
        n_strip=n_strip,
        n_imputed=n_imputed,
        valid_fraction=n_valid / g.n,
        noise_std=sig,
        shear_field=st[:, :2].reshape(rows, cols, 2),
        strip=strip.reshape(rows, cols),
        timestamp=float(getattr(frame, "timestamp", 0.0)),
        axis_bias_std=axis_bias_std,
        pivot=np.array([px, py]),
        pivot_torsion=float(Mp),
        pivot_torsion_std=math.sqrt(var_Mp) * scale,
        pivot_torsion_bias_std=math.sqrt(var_P) * scale,
    )
