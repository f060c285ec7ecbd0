"""Normal contact of a rigid indenter of arbitrary shape on an elastic half-space.

The soft pad is modelled as a linear-elastic half-space (effective modulus ``E*``)
discretised into a regular grid of square cells of side ``spacing``; each cell carries
a uniform pressure. The surface normal displacement at cell centres is

    u = K * p,        K(x, y) = 1/(π E*) ∫∫_cell dξ dη / sqrt((x-ξ)² + (y-η)²)

(Love's 1929 closed form for a uniformly loaded rectangle, written with ``asinh``),
evaluated as a linear (non-periodic) convolution by a zero-padded FFT (the DC-FFT
method of Liu, Wang & Liu 2000): each axis of ``n`` cells is padded to the next fast
FFT length ``>= 2n - 1`` (at most ``2n`` for the usual sizes), which rules out
periodic wrap-around. The kernel spectrum is computed once per
``(shape, spacing, E*)`` and reused.

The contact problem (frictionless, rigid indenter, small strain) is the linear
complementarity problem

    g = h + u - α >= 0,   p >= 0,   g · p = 0,

with ``h`` the undeformed gap, ``α`` the rigid-body approach and ``g`` the deformed
gap. It is solved by the constrained conjugate-gradient method of Polonsky & Keer
(1999): load control (given ``F = spacing² Σ p``, find ``p`` and ``α``) or
displacement control (given ``α``, find ``p``; the same iteration without the load
constraint). Two accelerations, neither of which changes the solution:

* the search direction is preconditioned with the FFT inverse of the kernel,
  restricted to the contact set (Vollebregt 2014) — about 7–10 iterations to
  ``tol = 1e-6`` on 32² to 64² grids instead of 16–26;
* ``u >= -b Σp`` for ``p >= 0`` (``b = 0`` for the half-space; a small bulge bound
  for a bonded layer), so cells with ``h >= α + b Σp`` can never touch: the
  iteration runs on the bounding box of the cells that can, and afterwards checks
  that no left-out cell could have touched (else it enlarges the box and re-solves,
  warm-started), so the result is that of the full grid.

Assumptions:

* Linear elasticity, small slopes of the indenter; by default a half-space (pad
  thickness and lateral size >> contact size — a pad thinner than ~3 contact radii
  is stiffer than that). With ``thickness=H`` the pad is a layer bonded to a rigid
  finger (:mod:`tactile_grasp.contact.layer`, rigid indenter).
* Frictionless normal contact; tangential/normal coupling ignored (exact for an
  incompressible pad, ν = 0.5, or identical materials).
* Pressure uniform over each cell; displacement sampled at cell centres.
* Nothing outside the grid carries pressure (the grid must contain the contact:
  :meth:`ElasticHalfSpace.solve` warns, or raises, when the contact reaches its border).

Units: SI — lengths and gaps in m, pressures and moduli in Pa, forces in N.

References:
    I. A. Polonsky, L. M. Keer, "A numerical method for solving rough contact problems
    based on the multi-level multi-summation and conjugate gradient techniques",
    Wear 231 (1999) 206–219.
    S. Liu, Q. Wang, G. Liu, "A versatile method of discrete convolution and FFT
    (DC-FFT) for contact analyses", Wear 243 (2000) 101–111.
    E. A. H. Vollebregt, "A new solver for the elastic normal contact problem using
    conjugate gradients, deflation, and an FFT-based preconditioner", J. Comput. Phys.
    257 (2014) 333–351.
    K. L. Johnson, *Contact Mechanics*, 1985, §3.2 (Love's rectangle solution).

Example::

    hs = ElasticHalfSpace((32, 32), 0.25e-3, effective_modulus(0.5e6, 0.49, 210e9, 0.3))
    x, y = hs.cell_centres()
    gap = (x**2 + y**2) / (2 * 0.01)            # sphere R = 10 mm (paraboloid)
    sol = hs.solve(gap, load=2.0)               # 2 N
    nxt = hs.solve(gap, load=2.1, initial_pressure=sol.pressure)   # next frame
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import scipy.fft as sfft

from tactile_grasp._checks import (
    as_array,
    as_finite_float,
    check_name,
    check_nonnegative,
    check_positive,
    check_range,
)
from tactile_grasp.exceptions import InputError, NonFiniteError, ShapeError

from .layer import layer_correction_kernel

__all__ = [
    "ElasticHalfSpace",
    "NormalContactSolution",
    "solve_normal_contact",
    "influence_kernel",
]


@dataclass(frozen=True)
class NormalContactSolution:
    """Result of a normal contact solve.

    Attributes:
        pressure: (ny, nx) contact pressure [Pa], >= 0.
        approach: rigid-body approach α [m]: the deformed gap is ``gap + u - α``.
        total_force: normal force [N] = ``sum(pressure) * spacing**2``.
        contact: (ny, nx) bool, cells carrying pressure.
        iterations: conjugate-gradient iterations used.
        converged: whether ``residual <= tol`` was reached within ``max_iter``.
        residual: last relative pressure change ``Σ|p_k - p_{k-1}| / Σ p_k`` [-]
            (Polonsky–Keer criterion; 0 for a solve that finds no contact).
        displacement: (ny, nx) surface normal displacement u [m] of ``pressure``
            (positive into the pad).
        at_edge: cells on the grid's border carry pressure: the grid cut the contact
            off, and the result is that of a pad of the grid's size (no material
            beyond it), not the half-space's (a 32 x 32 grid of 0.25 mm under a
            10 mm sphere at 20 N gave an approach 9 % and a peak pressure 2.5 times
            the Hertz values).
    """

    pressure: np.ndarray
    approach: float
    total_force: float
    contact: np.ndarray
    iterations: int
    converged: bool
    residual: float
    displacement: np.ndarray | None = None
    at_edge: bool = False


def _corner(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    # Antiderivative of 1/r (∂²/∂x∂y), dropping terms that depend on x or y alone:
    # x ln(y + r) + y ln(x + r) = x asinh(y/|x|) + y asinh(x/|y|) + f(x) + g(y).
    return x * np.arcsinh(y / np.abs(x)) + y * np.arcsinh(x / np.abs(y))


def influence_kernel(
    shape: tuple[int, int],
    spacing: float,
    E_star: float,
    *,
    thickness: float | None = None,
    nu: float = 0.5,
) -> np.ndarray:
    """Wrapped influence coefficients of size ``(2 ny, 2 nx)`` [m/Pa].

    Entry ``[i, j]`` is the centre displacement of a cell offset by ``(i', j')`` cells
    (``i' = i`` for ``i < ny`` else ``i - 2 ny``; likewise ``j'``) from a cell with
    unit uniform pressure, for a half-space of effective modulus ``E_star`` [Pa]
    discretised with square cells of side ``spacing`` [m] — or, with ``thickness``
    [m], for a layer of that thickness and Poisson ratio ``nu`` [-] bonded to a rigid
    base (:mod:`tactile_grasp.contact.layer`).
    """
    ny, nx = _check_shape(shape)
    d = check_positive("spacing", spacing, "m")
    e = check_positive("E_star", E_star, "Pa")
    if thickness is not None:
        check_positive("thickness", thickness, "m")
        check_range("nu", nu, 0.0, 0.5)
    iy = np.arange(2 * ny, dtype=float)
    iy[iy >= ny] -= 2 * ny
    ix = np.arange(2 * nx, dtype=float)
    ix[ix >= nx] -= 2 * nx
    x = ix[None, :]
    y = iy[:, None]
    k = (
        _corner(x + 0.5, y + 0.5)
        - _corner(x - 0.5, y + 0.5)
        - _corner(x + 0.5, y - 0.5)
        + _corner(x - 0.5, y - 0.5)
    )
    k = k * (d / (math.pi * e))
    if thickness is not None:
        k = k - layer_correction_kernel(x, y, d, e, thickness, nu)
    return k


def _check_shape(shape: Any) -> tuple[int, int]:
    try:
        ny, nx = (int(s) for s in shape)
        ok = ny >= 1 and nx >= 1 and (ny, nx) == tuple(shape)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InputError("shape", shape, "a pair of positive integers (ny, nx)")
    return ny, nx


def _apply_scipy(field: np.ndarray, fft_shape: tuple[int, int], factor: np.ndarray) -> np.ndarray:
    """``irfft2(rfft2(zero-padded field) * factor)`` cropped, unnormalised inverse."""
    spec = sfft.rfft2(field, s=fft_shape)
    spec *= factor
    out = sfft.irfft2(spec, s=fft_shape, norm="forward")
    return out[: field.shape[0], : field.shape[1]]


def _make_apply():
    """The spectral multiply used by :class:`_Convolver`.

    When scipy's pocketfft binding has the expected interface it is called directly,
    with a pruned transform (rows of zero padding are never transformed, rows outside
    the output are never inverse-transformed): ~30 % less time on small grids. The
    result is checked against :mod:`scipy.fft` once; otherwise that is used.
    """
    try:
        from scipy.fft._pocketfft import pypocketfft as _pp

        r2c, c2r, c2c = _pp.r2c, _pp.c2r, _pp.c2c

        def apply(field: np.ndarray, fft_shape: tuple[int, int], factor: np.ndarray):
            my, mx = field.shape
            ly, lx = fft_shape
            buf = np.zeros((my, lx))
            buf[:, :mx] = field
            rows = r2c(buf, (1,), True, 0, None, 1)
            spec = np.zeros((ly, lx // 2 + 1), dtype=complex)
            spec[:my] = rows
            c2c(spec, (0,), True, 0, spec, 1)
            spec *= factor
            c2c(spec, (0,), False, 0, spec, 1)
            return c2r(spec[:my], (1,), lx, False, 0, None, 1)[:, :mx]

        rng = np.random.default_rng(0)
        probe, factor = rng.random((5, 7)), rng.random((12, 8))
        if not np.allclose(
            apply(probe, (12, 14), factor),
            _apply_scipy(probe, (12, 14), factor),
            rtol=1e-12,
            atol=1e-12,
        ):
            raise ValueError("unexpected pocketfft behaviour")
        return apply
    except Exception:  # pragma: no cover - depends on the scipy build
        return _apply_scipy


_apply_spectral = _make_apply()


class _Convolver:
    """Linear convolution with the influence kernel on a ``(my, mx)`` block (internal).

    Also applies the FFT preconditioner ``M ≈ K⁻¹`` (the inverse of the padded kernel
    spectrum where that is positive, else the continuum half-space stiffness
    ``E* |k| / 2``).
    """

    __slots__ = ("shape", "fft_shape", "kernel_hat", "inverse_hat", "offset_kernel", "origin")

    def __init__(
        self,
        offset_kernel: np.ndarray,
        full_shape: tuple[int, int],
        shape: tuple[int, int],
        spacing: float,
        E_star: float,
    ):
        ny, nx = full_shape
        my, mx = shape
        self.shape = shape
        self.offset_kernel = offset_kernel
        self.origin = (ny - 1, nx - 1)
        # padded length >= 2m - 1 suffices for a non-periodic (linear) convolution
        ly = sfft.next_fast_len(2 * my - 1, real=True)
        lx = sfft.next_fast_len(2 * mx - 1, real=True)
        self.fft_shape = (ly, lx)
        block = offset_kernel[ny - my : ny + my - 1, nx - mx : nx + mx - 1]
        wrapped = np.zeros(self.fft_shape)
        wrapped[: 2 * my - 1, : 2 * mx - 1] = block
        wrapped = np.roll(wrapped, (-(my - 1), -(mx - 1)), axis=(0, 1))
        spectrum = sfft.rfft2(wrapped).real  # even kernel: real spectrum
        if spectrum.min() > 1e-6 * spectrum.max():
            inverse = 1.0 / spectrum
        else:  # circulant embedding not positive: continuum E*|k|/2 (always SPD)
            ky = 2.0 * np.sin(np.pi * np.fft.fftfreq(ly)) / spacing
            kx = 2.0 * np.sin(np.pi * np.fft.rfftfreq(lx)) / spacing
            k = np.hypot(ky[:, None], kx[None, :])
            inverse = 0.5 * E_star * np.maximum(k, 2.0 * np.pi / (max(ly, lx) * spacing))
        norm = 1.0 / (ly * lx)  # the inverse FFT is unnormalised
        self.kernel_hat = spectrum * norm
        self.inverse_hat = inverse * norm
        self.kernel_hat.setflags(write=False)
        self.inverse_hat.setflags(write=False)

    def __call__(self, field: np.ndarray) -> np.ndarray:
        """``K p`` [m] for a pressure block ``p`` [Pa]."""
        return _apply_spectral(field, self.fft_shape, self.kernel_hat)

    def precondition(self, field: np.ndarray) -> np.ndarray:
        """``M g`` [Pa] for a gap block ``g`` [m] (approximate inverse of ``K``)."""
        return _apply_spectral(field, self.fft_shape, self.inverse_hat)

    def add_point_loads(self, u: np.ndarray, index: np.ndarray, values: np.ndarray) -> None:
        """``u += K c`` in place for a sparse pressure block ``c`` (flat ``index``)."""
        my, mx = self.shape
        oy, ox = self.origin
        for flat, val in zip(index.tolist(), values.tolist()):
            i, j = divmod(flat, mx)
            u += val * self.offset_kernel[oy - i : oy - i + my, ox - j : ox - j + mx]


class ElasticHalfSpace:
    """FFT-accelerated elastic half-space on a regular grid, with a contact solver.

    Args:
        shape: grid ``(ny, nx)`` (rows along pad y, columns along pad x).
        spacing: cell side [m].
        E_star: effective modulus of the pad/indenter pair [Pa]
            (:func:`tactile_grasp.contact.hertz.effective_modulus`).
        thickness: optional pad thickness H [m]: the pad is then a layer bonded to a
            rigid finger (:mod:`tactile_grasp.contact.layer`; rigid indenter, so
            ``E_star`` is the pad's ``E/(1-ν²)``; use ``spacing <= H/2``). ``None``
            (default): half-space.
        nu: Poisson ratio of the pad layer [-], in [0, 0.5]; only used with
            ``thickness``.

    The kernel spectrum is computed here once and reused by every call. Because the
    displacement is non-negative under a non-negative pressure, cells whose gap
    exceeds the approach can never touch; :meth:`solve` therefore iterates on the
    bounding box of the cells that can (spectra of such sub-blocks are cached too)
    and checks that bound afterwards, so the result is that of the full grid.
    Not thread-safe while a new sub-block spectrum is being cached (use one instance
    per thread).
    """

    _MAX_CACHED_BLOCKS = 64

    def __init__(
        self,
        shape: tuple[int, int],
        spacing: float,
        E_star: float,
        *,
        thickness: float | None = None,
        nu: float = 0.5,
    ):
        self.shape = _check_shape(shape)
        self.spacing = check_positive("spacing", spacing, "m")
        self.E_star = check_positive("E_star", E_star, "Pa")
        self.thickness = None if thickness is None else check_positive("thickness", thickness, "m")
        self.nu = check_range("nu", nu, 0.0, 0.5)
        ny, nx = self.shape
        wrapped = influence_kernel(
            self.shape, self.spacing, self.E_star, thickness=self.thickness, nu=self.nu
        )
        # u_i >= -bulge · Σp for p >= 0: cells with h >= α + bulge·Σp never touch.
        # bulge = 0 for the half-space; > 0 for a bonded near-incompressible layer,
        # whose free surface rises beside a load. [m/Pa]
        self._bulge = max(0.0, -float(wrapped.min()))
        self._monotone = self._bulge == 0.0
        # offsets -(n-1)..(n-1) in natural order: index [oy + ny - 1, ox + nx - 1]
        self._offset_kernel = np.roll(wrapped, (ny - 1, nx - 1), axis=(0, 1))[
            : 2 * ny - 1, : 2 * nx - 1
        ].copy()
        self._offset_kernel.setflags(write=False)
        self._blocks: dict[tuple[int, int], _Convolver] = {}
        self._full = self._block(self.shape)
        #: displacement of a cell under its own unit pressure [m/Pa]
        self.self_compliance = float(wrapped[0, 0])
        #: cell area [m²]
        self.cell_area = self.spacing * self.spacing

    def __repr__(self) -> str:
        layer = "" if self.thickness is None else f", thickness={self.thickness:g}, nu={self.nu:g}"
        return (
            f"ElasticHalfSpace(shape={self.shape}, spacing={self.spacing:g}, "
            f"E_star={self.E_star:g}{layer})"
        )

    def _block(self, shape: tuple[int, int]) -> _Convolver:
        conv = self._blocks.get(shape)
        if conv is None:
            if len(self._blocks) >= self._MAX_CACHED_BLOCKS:
                self._blocks = {self.shape: self._blocks[self.shape]}
            conv = _Convolver(self._offset_kernel, self.shape, shape, self.spacing, self.E_star)
            self._blocks[shape] = conv
        return conv

    # ------------------------------------------------------------------ elasticity
    def displacement(self, pressure: np.ndarray) -> np.ndarray:
        """Surface normal displacement [m] (positive into the pad) of ``pressure`` [Pa].

        Args:
            pressure: (ny, nx) cell pressures [Pa] (any sign; linear operator).
        """
        p = as_array("pressure", pressure, self.shape)
        return self._full(p)

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Pad-frame coordinates ``(x, y)`` [m] of the cell centres, each (ny, nx).

        Grid centred on the pad origin: column ``c`` at ``x = (c - (nx-1)/2)·spacing``,
        row ``r`` at ``y = (r - (ny-1)/2)·spacing`` (the taxel convention).
        """
        ny, nx = self.shape
        x = (np.arange(nx) - (nx - 1) / 2.0) * self.spacing
        y = (np.arange(ny) - (ny - 1) / 2.0) * self.spacing
        xx, yy = np.meshgrid(x, y)
        return xx, yy

    def contact_area(self, solution: NormalContactSolution) -> float:
        """Area of the cells in contact [m²]."""
        return float(np.count_nonzero(solution.contact)) * self.cell_area

    # ---------------------------------------------------------------------- solver
    def _check_gap(self, gap: Any) -> np.ndarray:
        try:
            h = np.asarray(gap, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InputError("gap", gap, "an array of numbers [m]") from exc
        if h.shape != self.shape:
            raise ShapeError("gap", h.shape, str(self.shape))
        n_nan = int(np.count_nonzero(np.isnan(h)))
        if n_nan:
            raise NonFiniteError("gap", n_nan, h.size, "NaN")
        if np.any(h == -np.inf):
            raise InputError("gap", "<array with -inf>", "finite values or +inf [m]")
        return h

    def solve(
        self,
        gap: np.ndarray,
        *,
        load: float | None = None,
        approach: float | None = None,
        tol: float = 1e-6,
        max_iter: int = 200,
        initial_pressure: np.ndarray | None = None,
        edge: str = "warn",
    ) -> NormalContactSolution:
        """Solve the frictionless normal contact of a rigid indenter.

        Args:
            gap: (ny, nx) undeformed separation h [m] between indenter and pad surface
                (``+inf`` where the indenter is absent; these cells never touch).
            load: total normal force F [N] >= 0 (load control), or
            approach: rigid-body approach α [m] (displacement control; contact where
                ``h < α``); give exactly one of the two.
            tol: convergence tolerance on ``Σ|Δp| / Σ p`` [-], > 0.
            max_iter: iteration limit (>= 1); if reached, ``converged`` is False.
            initial_pressure: (ny, nx) pressure [Pa] to warm-start from (e.g. the
                previous frame's solution); negative values and cells with infinite
                gap are zeroed; under load control it is rescaled to the load.
            edge: what a contact that reaches the grid's border does
                (``NormalContactSolution.at_edge``): ``"warn"`` (a RuntimeWarning),
                ``"raise"`` (an :class:`InputError`: enlarge the grid) or ``"ignore"``
                (the grid is the pad's whole surface, as in the pad simulator).

        Returns:
            :class:`NormalContactSolution`. Under load control with zero load,
            ``approach`` is ``min(gap)`` (first touch).
        """
        h = self._check_gap(gap)
        if (load is None) == (approach is None):
            raise InputError(
                "load/approach", (load, approach), "exactly one of load [N] or approach [m]"
            )
        tol = check_positive("tol", tol)
        if isinstance(max_iter, bool) or not isinstance(max_iter, int | np.integer):
            raise InputError("max_iter", max_iter, "a positive integer")
        if max_iter < 1:
            raise InputError("max_iter", max_iter, "a positive integer")
        max_iter = int(max_iter)
        active = np.isfinite(h)
        p0 = None
        if initial_pressure is not None:
            p0 = as_array("initial_pressure", initial_pressure, self.shape)
            p0 = np.where(active & (p0 > 0.0), p0, 0.0)
            if not p0.any():
                p0 = None
        check_name("edge", edge, ("warn", "raise", "ignore"))
        if load is not None:
            w = check_nonnegative("load", load, "N")
            sol = self._solve_load(h, active, w, tol, max_iter, p0)
        else:
            alpha = as_finite_float("approach", approach)
            sol = self._solve_approach(h, active, alpha, tol, max_iter, p0)
        if sol.at_edge and edge == "raise":
            raise InputError(
                "gap",
                f"<a contact on the border of the {self.shape[0]} x {self.shape[1]} grid>",
                "a grid that contains the contact (enlarge it)",
            )
        if sol.at_edge and edge == "warn":
            self._warn_edge("ElasticHalfSpace.solve", stacklevel=3)
        return sol

    def _warn_edge(self, caller: str, stacklevel: int) -> None:
        """Warn that a solution reaches the grid's border (``stacklevel``: the user's call)."""
        warnings.warn(
            f"{caller}: a contact reaching the border of the {self.shape[0]} x "
            f"{self.shape[1]} grid of {self.spacing:g} m cells (the grid cut it off: not the "
            "half-space's solution); enlarge the grid, or pass edge='ignore' when the grid "
            "is the pad's whole surface",
            RuntimeWarning,
            stacklevel=stacklevel,
        )

    def _box(self, candidates: np.ndarray) -> tuple[slice, slice]:
        """Bounding box of ``candidates`` (rounded up to multiples of 4 cells)."""
        out = []
        for axis, n in ((1, self.shape[0]), (0, self.shape[1])):
            idx = np.flatnonzero(candidates.any(axis=axis))
            lo, hi = int(idx[0]), int(idx[-1]) + 1
            m = min(n, -(-(hi - lo) // 4) * 4)
            lo = max(0, min(lo - (m - (hi - lo)) // 2, n - m))
            out.append(slice(lo, lo + m))
        return out[0], out[1]

    def _result(
        self,
        p: np.ndarray,
        approach: float,
        iterations: int,
        converged: bool,
        residual: float,
        displacement: np.ndarray | None = None,
    ) -> NormalContactSolution:
        if displacement is None:
            displacement = self._full(p) if p.any() else np.zeros(self.shape)
        return NormalContactSolution(
            pressure=p,
            approach=float(approach),
            total_force=float(p.sum()) * self.cell_area,
            contact=p > 0.0,
            iterations=iterations,
            converged=converged,
            residual=float(residual),
            displacement=displacement,
            at_edge=bool(p[0].any() or p[-1].any() or p[:, 0].any() or p[:, -1].any()),
        )

    def _solve_load(
        self,
        h: np.ndarray,
        active: np.ndarray,
        w: float,
        tol: float,
        max_iter: int,
        p0: np.ndarray | None,
    ) -> NormalContactSolution:
        if not active.any():
            if w > 0.0:
                raise InputError("gap", "<all +inf>", "at least one finite cell to carry the load")
            return self._result(np.zeros(self.shape), 0.0, 0, True, 0.0)
        h_act = h[active]
        hmin = float(h_act.min())
        if w == 0.0:
            return self._result(np.zeros(self.shape), hmin, 0, True, 0.0)
        p_sum = w / self.cell_area  # required Σ p [Pa]
        alpha0 = self._approach_estimate(h_act - hmin, w) + hmin
        margin = self._bulge * p_sum  # [m], largest possible upward bulge
        cut = hmin + 2.2 * (alpha0 - hmin) + margin  # α/α0 ≈ 1.65 (sphere), 1.8 (cone)
        p = np.zeros(self.shape)
        iterations = 0
        while True:
            cand = active & (h <= cut)
            if p0 is not None:
                cand |= p0 > 0.0
            rows, cols = self._box(cand)
            hb, ab = h[rows, cols], active[rows, cols]
            if p0 is not None:
                pb = p0[rows, cols]
            else:
                pb = np.where(ab & (hb <= alpha0), alpha0 - np.where(ab, hb, 0.0), 0.0)
            if pb.sum() <= 0.0:
                pb = np.where(ab & (hb <= cut), 1.0, 0.0)
            pb = pb * (p_sum / pb.sum())
            conv = self._block(pb.shape)
            pb, ub, alpha, it, residual = _iterate(
                conv, np.where(ab, hb, 0.0), ab, pb, p_sum, tol, max_iter - iterations,
                self.self_compliance,
            )  # fmt: skip
            iterations += it
            p[:] = 0.0
            p[rows, cols] = pb
            full_box = pb.shape == self.shape or not np.any(
                active & (h < alpha + margin) & ~_mask(rows, cols, self.shape)
            )
            if full_box or iterations >= max_iter:
                break
            # some cell outside the box could touch: enlarge and warm-start
            cut = hmin + 2.0 * (alpha - hmin) + margin
            p0 = p.copy()
        u = ub if pb.shape == self.shape else None
        return self._result(p, alpha, iterations, residual <= tol, residual, u)

    def _approach_estimate(self, hs: np.ndarray, w: float) -> float:
        """Approach [m] above first touch at which the cells with ``h < α`` carry ``w``
        [N] as a flat punch of the same area (``F = 2 a E* α``, ``a = sqrt(n Δ²/π)``);
        an underestimate for convex indenters (≈ 0.6 of Hertz)."""
        hs = np.sort(hs, axis=None)
        n = np.arange(1, hs.size + 1)
        force_at = 2.0 * np.sqrt(n * (self.cell_area / math.pi)) * self.E_star * hs
        k = int(np.searchsorted(force_at, w))
        if k >= hs.size:  # every cell in contact: add a punch approach of the grid area
            a_grid = math.sqrt(hs.size * self.cell_area / math.pi)
            return float(hs[-1]) + w / (2.0 * a_grid * self.E_star)
        return float(hs[k])

    def _solve_approach(
        self,
        h: np.ndarray,
        active: np.ndarray,
        alpha: float,
        tol: float,
        max_iter: int,
        p0: np.ndarray | None,
    ) -> NormalContactSolution:
        if not np.any(active & (h < alpha)):  # p = 0 leaves g = h - α >= 0: the solution
            return self._result(np.zeros(self.shape), alpha, 0, True, 0.0)
        margin = 0.0  # [m] cells with h >= α + margin are left out (they cannot touch)
        p = np.zeros(self.shape)
        iterations = 0
        while True:
            cand = active & (h < alpha + margin)
            rows, cols = self._box(cand)
            hb, ab = h[rows, cols], cand[rows, cols]
            hg = np.where(ab, hb - alpha, 0.0)  # -penetration on candidate cells
            conv = self._block(hg.shape)
            pb = p0[rows, cols] * ab if p0 is not None else None
            if pb is None or not pb.any():
                # Jacobi start p = penetration / K00, rescaled by the least-squares
                # factor that makes u = K p match the penetration where it is > 0.
                pb = np.maximum(-hg, 0.0) / self.self_compliance
                u = conv(pb)
                sel = pb > 0.0
                pb *= float(-hg[sel] @ u[sel]) / float(u[sel] @ u[sel])
            pb, ub, _, it, residual = _iterate(
                conv, hg, ab, pb, None, tol, max_iter - iterations, self.self_compliance
            )
            iterations += it
            p[:] = 0.0
            p[rows, cols] = pb
            needed = self._bulge * float(p.sum())
            if needed <= margin or iterations >= max_iter:
                break
            left_out = active & (h < alpha + needed) & ~_scatter(ab, rows, cols, self.shape)
            if not left_out.any():
                break
            margin = 1.5 * needed  # a bulging layer may lift more cells into contact
            p0 = p.copy()
        u = ub if pb.shape == self.shape else None
        return self._result(p, alpha, iterations, residual <= tol, residual, u)


def _scatter(block: np.ndarray, rows: slice, cols: slice, shape: tuple[int, int]) -> np.ndarray:
    out = np.zeros(shape, dtype=block.dtype)
    out[rows, cols] = block
    return out


def _mask(rows: slice, cols: slice, shape: tuple[int, int]) -> np.ndarray:
    m = np.zeros(shape, dtype=bool)
    m[rows, cols] = True
    return m


def _iterate(
    conv: _Convolver,
    hg: np.ndarray,
    active: np.ndarray,
    p: np.ndarray,
    p_sum: float | None,
    tol: float,
    max_iter: int,
    self_compliance: float,
) -> tuple[np.ndarray, np.ndarray, float, int, float]:
    """Preconditioned Polonsky–Keer constrained conjugate gradient (internal).

    Minimises ``½ pᵀKp + pᵀhg`` over ``p >= 0`` (on ``active`` cells), with
    ``Σ p = p_sum`` under load control (``p_sum`` given; the multiplier is the
    approach α = mean gap over the contact) or without (displacement control, ``hg``
    already contains ``-α``). The search direction is preconditioned with the FFT
    inverse of the kernel restricted to the contact set (and projected on ``Σ t = 0``
    under load control), as in Vollebregt (2014); CG restarts whenever the contact set
    changes. ``u = K p`` is carried along: ``u - τ K t`` plus the direct influence of
    the few cells clipped or added in a step (one convolution fewer per step).
    Returns ``(p, u, α, iterations, residual)``; α is NaN under displacement control.
    """
    load_control = p_sum is not None
    jacobi = 1.0 / self_compliance  # [Pa/m]: pressure that closes a lone cell's gap
    max_sparse = 12  # cells changed directly before a full convolution is cheaper
    t = np.zeros_like(p)
    rz_old = 1.0
    restart = True
    residual = math.inf
    it = 0
    u = conv(p)
    for it in range(1, max_iter + 1):  # noqa: B007 - used after the loop
        ic = p > 0.0
        n_c = int(np.count_nonzero(ic))
        if n_c == 0:  # everything separated (displacement control only)
            residual = 0.0
            break
        g = hg + u
        if load_control:
            g -= g[ic].sum() / n_c  # ḡ: the mean gap over the contact is α
        gm = np.where(ic, g, 0.0)
        z = conv.precondition(gm)
        z[~ic] = 0.0
        if load_control:
            z[ic] -= z[ic].sum() / n_c
        rz = float(np.vdot(gm, z))
        if rz <= 0.0:  # exact on the contact set (or a degenerate preconditioner)
            z = gm
            rz = float(np.vdot(gm, gm))
            restart = True
        if restart or rz_old <= 0.0:
            t = z
        else:
            t = z + (rz / rz_old) * t
        rz_old = rz
        p_old = p
        q = p
        if rz > 0.0:
            r = conv(t)
            denom = float(np.vdot(r, t))
            if denom > 0.0:
                tau = float(np.vdot(gm, t)) / denom
                q = p - tau * t
        if q is p:  # no step possible: only the overlap update below
            q = p.copy()
            r = None
        clipped = q < 0.0
        p = np.where(clipped, 0.0, q)
        overlap = (p == 0.0) & (g < 0.0) & active
        has_overlap = bool(overlap.any())
        if has_overlap:
            p[overlap] = -jacobi * g[overlap]
        restart = has_overlap or bool(clipped.any())
        s = float(p.sum())
        if s == 0.0:
            residual = 0.0
            u = np.zeros_like(p)
            break
        # displacement of the new pressure
        if r is not None:
            changed = np.flatnonzero(clipped | overlap)
            if changed.size <= max_sparse:
                u = u - tau * r
                flat_q = q.ravel()
                conv.add_point_loads(u, changed, p.ravel()[changed] - flat_q[changed])
            else:
                u = conv(p)
        else:
            u = conv(p)
        if load_control:
            scale = p_sum / s
            p *= scale
            u *= scale
            s = p_sum
        residual = float(np.abs(p - p_old).sum()) / s
        if residual <= tol:
            break
    alpha = math.nan
    if load_control:
        ic = p > 0.0
        alpha = float((hg + u)[ic].mean())
    return p, u, alpha, it, residual


@lru_cache(maxsize=16)
def _cached_solver(
    shape: tuple[int, int], spacing: float, E_star: float, thickness: float | None, nu: float
) -> ElasticHalfSpace:
    return ElasticHalfSpace(shape, spacing, E_star, thickness=thickness, nu=nu)


def solve_normal_contact(
    gap: np.ndarray,
    spacing: float,
    E_star: float,
    *,
    load: float | None = None,
    approach: float | None = None,
    thickness: float | None = None,
    nu: float = 0.5,
    **kw: Any,
) -> NormalContactSolution:
    """Solve a normal contact with a cached :class:`ElasticHalfSpace` (one verb).

    Args:
        gap: (ny, nx) undeformed separation [m] (``+inf`` where there is no indenter).
        spacing: cell side [m].
        E_star: effective modulus [Pa].
        load: total normal force [N] (load control), or
        approach: rigid-body approach [m] (displacement control); exactly one.
        thickness: pad layer thickness [m] (``None``: half-space); see
            :class:`ElasticHalfSpace`.
        nu: pad Poisson ratio [-] (with ``thickness`` only).
        **kw: ``tol``, ``max_iter``, ``initial_pressure``, ``edge`` of
            :meth:`ElasticHalfSpace.solve`.
    """
    try:
        h = np.asarray(gap, dtype=float)
    except (TypeError, ValueError) as exc:  # text or ragged: named as the solver does
        raise InputError("gap", gap, "an array of numbers [m]") from exc
    if h.ndim != 2:
        raise ShapeError("gap", h.shape, "(ny, nx)")
    solver = _cached_solver(
        (int(h.shape[0]), int(h.shape[1])),
        check_positive("spacing", spacing, "m"),
        check_positive("E_star", E_star, "Pa"),
        None if thickness is None else check_positive("thickness", thickness, "m"),
        check_range("nu", nu, 0.0, 0.5),
    )
    edge = check_name("edge", kw.pop("edge", "warn"), ("warn", "raise", "ignore"))
    sol = solver.solve(
        h, load=load, approach=approach, edge="ignore" if edge == "warn" else edge, **kw
    )
    if sol.at_edge and edge == "warn":
        solver._warn_edge("solve_normal_contact", stacklevel=3)
    return sol
