"""Finite-thickness correction: an elastic pad layer bonded to a rigid finger.

A pad of thickness ``H`` bonded to a rigid core is stiffer than a half-space. For a
normal surface load with Fourier transform ``p̂(k)`` on a layer with frictionless top
and bonded base, the surface displacement is

    û(k) = 2 / (E* k) · f(kH) · p̂(k),
    f(t) = (κ sinh 2t - 2t) / (κ cosh 2t + 2t² + (1 + κ²)/2),   κ = 3 - 4ν,

(f → 1 for a thick layer: the half-space; f ≈ t (1-2ν)/(2(1-ν)²) for a thin one,
i.e. ``u = p H / E_oed``, the oedometer/Winkler limit with
``E_oed = E (1-ν) / ((1+ν)(1-2ν))``). ``f`` is checked in the tests against an
independent numerical solution of the Navier equations across the layer.

In space, the point-load response is ``u(r) = (1/(π E*)) ∫ f(kH) J0(kr) dk``. Writing
``1 - f(t) ≈ Σ c_m exp(-b_m t)`` (least-squares fit, ``Σ c_m = 1`` so that the far
field cancels; max error ~2e-4), each term transforms exactly
(``∫ e^{-b k H} J0(kr) dk = 1 / sqrt(r² + (b H)²)``):

    u(r) = (1/(π E*)) [1/r - Σ c_m / sqrt(r² + (b_m H)²)],

and the response to a uniformly loaded square cell follows in closed form from the
potential of a uniform rectangle at height ``d = b_m H``.

Assumptions: linear elasticity; rigid indenter (``E*`` is the pad's
``E / (1 - ν²)``), frictionless top surface, perfectly bonded rigid base; lateral
extent of the pad much larger than the contact (no side walls).

References:
    K. L. Johnson, *Contact Mechanics*, 1985, §5.9 (layered solids).
    W. T. Chen, P. A. Engel, "Impact and contact stress analysis in multilayer media",
    Int. J. Solids Struct. 8 (1972) 1257–1281.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from tactile_grasp._checks import as_array, check_positive, check_range
from tactile_grasp.exceptions import NegativeValueError

__all__ = [
    "layer_compliance_factor",
    "layer_exponential_fit",
    "rectangle_potential",
    "layer_correction_kernel",
]


def layer_compliance_factor(t: np.ndarray | float, nu: float) -> np.ndarray:
    """``f(kH)`` [-]: layer surface compliance over half-space compliance at wavenumber
    ``k`` [1/m] for thickness ``H`` [m] (``t = kH``) and Poisson ratio ``nu`` [-]."""
    nu = check_range("nu", nu, 0.0, 0.5)
    kap = 3.0 - 4.0 * nu
    t = as_array("t", t)
    if np.any(t < 0.0):
        raise NegativeValueError("t", f"<min {float(t.min()):g}>", "wavenumber x thickness >= 0")
    out = np.ones_like(t)
    small = t < 30.0  # beyond, f = 1 to machine precision
    ts = t[small]
    out[small] = (kap * np.sinh(2 * ts) - 2 * ts) / (
        kap * np.cosh(2 * ts) + 2 * ts**2 + 0.5 * (1 + kap * kap)
    )
    return out


@lru_cache(maxsize=32)
def layer_exponential_fit(nu: float, terms: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """Rates ``b`` and weights ``c`` with ``1 - f(t) ≈ Σ c exp(-b t)``, ``Σ c = 1``.

    Args:
        nu: Poisson ratio of the layer [-], in [0, 0.5].
        terms: number of exponentials (rates geometric in [0.2, 30]).
    """
    b = np.geomspace(0.2, 30.0, terms)
    t = np.concatenate([np.linspace(0.0, 2.0, 400), np.geomspace(2.0, 30.0, 300)[1:]])
    a = np.exp(-np.outer(t, b))
    y = 1.0 - layer_compliance_factor(t, nu)
    w = np.ones_like(t)
    w[0] = 1e3  # t = 0: Σ c = 1 (the layer's far field vanishes)
    aw = a * w[:, None]
    c = np.linalg.solve(aw.T @ aw + 1e-9 * np.eye(terms), aw.T @ (y * w))
    b.setflags(write=False)
    c.setflags(write=False)
    return b, c


def _antiderivative(x: np.ndarray, y: np.ndarray, d: float) -> np.ndarray:
    # ∂²/∂x∂y of this is 1/sqrt(x² + y² + d²) (d > 0); terms in x or y alone dropped
    return (
        x * np.arcsinh(y / np.hypot(x, d))
        + y * np.arcsinh(x / np.hypot(y, d))
        - d * np.arctan(x * y / (d * np.sqrt(x * x + y * y + d * d)))
    )


def rectangle_potential(x: np.ndarray, y: np.ndarray, d: float) -> np.ndarray:
    """``∫∫ dξ dη / sqrt((x-ξ)² + (y-η)² + d²)`` over the unit square centred at 0.

    Args:
        x, y: field points in cell units [-].
        d: height above the plane in cell units [-], > 0.
    """
    d = check_positive("d", d)
    return (
        _antiderivative(x + 0.5, y + 0.5, d)
        - _antiderivative(x - 0.5, y + 0.5, d)
        - _antiderivative(x + 0.5, y - 0.5, d)
        + _antiderivative(x - 0.5, y - 0.5, d)
    )


def layer_correction_kernel(
    x: np.ndarray, y: np.ndarray, spacing: float, E_star: float, thickness: float, nu: float
) -> np.ndarray:
    """What to subtract from the half-space cell influence coefficients [m/Pa].

    Args:
        x, y: cell offsets in cell units [-] (integers).
        spacing: cell side [m].
        E_star: pad effective modulus [Pa].
        thickness: layer thickness H [m].
        nu: Poisson ratio of the layer [-].
    """
    h = check_positive("thickness", thickness, "m") / spacing
    b, c = layer_exponential_fit(float(nu))
    out = np.zeros(np.broadcast(x, y).shape)
    for bm, cm in zip(b.tolist(), c.tolist()):
        out += cm * rectangle_potential(x, y, bm * h)
    return out * (spacing / (math.pi * E_star))
