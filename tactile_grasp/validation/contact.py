"""Validation of the elastic pad solver against closed-form contact mechanics.

Cases (all SI):

* ``hertz_sphere`` (loads 0.5, 2 and 5 N): a steel sphere (R = 10 mm, E = 210 GPa,
  ν = 0.3) on a silicone pad (E = 0.5 MPa, ν = 0.49). The gap is Hertz's paraboloid
  ``r²/(2R)`` on an 81 × 81 grid of 10 mm side (≥ 14 cells across the smallest contact
  radius). Compared with Hertz (paper Eq. 1): total force (0.5 %), contact radius
  (3 %), peak pressure (5 %), approach δ = a²/R (3 %) and the RMS deviation of the
  pressure profile from ``p0 sqrt(1 - r²/a²)``, relative to p0 (3 %).
  The simulated contact radius is ``a = sqrt(A/π)`` with ``A`` the total area of the
  cells that carry pressure; the peak pressure is the largest cell pressure (the grid
  has a cell centred on the axis).
* ``flat_punch``: a rigid circular punch (a = 4 mm) pressed 0.1 mm into the same pad;
  gap 0 on cells whose centre lies inside the punch, +inf outside; 41 × 41 cells over
  the punch diameter. Force within 3 % of Boussinesq ``F = 2 a E* δ``.
* ``thin_layer_winkler``: the finite-thickness option — a sphere (R = 10 mm) pressed
  0.1 mm into a thin compressible layer (E = 0.5 MPa, ν = 0.3, H = 0.2 mm, bonded to a
  rigid base; contact radius ≈ 7 H). In this limit the layer acts as a Winkler
  foundation of modulus ``E_oed / H``, ``E_oed = E (1-ν)/((1+ν)(1-2ν))``, so
  ``F = π E_oed R δ² / H``; force within 1 % (the O(H/a) edge effect is ~0.4 %).
"""

from __future__ import annotations

import math

import numpy as np

from tactile_grasp.contact.elastic import ElasticHalfSpace
from tactile_grasp.contact.hertz import effective_modulus, flat_punch, hertz_sphere

__all__ = [
    "cases",
    "hertz_sphere_case",
    "flat_punch_case",
    "thin_layer_case",
    "PAD_E",
    "PAD_NU",
    "STEEL_E",
    "STEEL_NU",
]

PAD_E = 0.5e6  #: silicone pad Young's modulus [Pa]
PAD_NU = 0.49  #: silicone pad Poisson's ratio [-]
STEEL_E = 210e9  #: steel Young's modulus [Pa]
STEEL_NU = 0.3  #: steel Poisson's ratio [-]

_SPHERE_TOL = {
    "total_normal_force_N": 0.005,
    "contact_radius_m": 0.03,
    "peak_pressure_Pa": 0.05,
    "approach_m": 0.03,
    "pressure_profile_rms": 0.03,
}


def _grid(n: int, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    x = (np.arange(n) - (n - 1) / 2.0) * spacing
    return np.meshgrid(x, x)


def _rel(sim: float, ref: float) -> float:
    return abs(sim - ref) / abs(ref)


def hertz_sphere_case(
    force_N: float = 2.0,
    radius_m: float = 0.01,
    *,
    n_cells: int = 81,
    side_m: float = 0.01,
) -> dict:
    """One Hertz sphere case: load ``force_N`` [N], sphere radius ``radius_m`` [m] on a
    grid of ``n_cells``² square cells covering ``side_m`` [m]."""
    e_star = effective_modulus(PAD_E, PAD_NU, STEEL_E, STEEL_NU)
    spacing = side_m / n_cells
    xx, yy = _grid(n_cells, spacing)
    r = np.hypot(xx, yy)
    gap = r * r / (2.0 * radius_m)
    sol = ElasticHalfSpace((n_cells, n_cells), spacing, e_star).solve(gap, load=force_N)
    ref = hertz_sphere(force_N, radius_m, e_star)
    area = float(np.count_nonzero(sol.contact)) * spacing * spacing
    simulated = {
        "contact_radius_m": math.sqrt(area / math.pi),
        "peak_pressure_Pa": float(sol.pressure.max()),
        "total_normal_force_N": sol.total_force,
        "approach_m": sol.approach,
    }
    reference = {
        "contact_radius_m": ref.contact_radius,
        "peak_pressure_Pa": ref.peak_pressure,
        "total_normal_force_N": force_N,
        "approach_m": ref.approach,
    }
    errors = {k: _rel(simulated[k], reference[k]) for k in simulated}
    # RMS over the cells inside 1.2 a (the rest of the grid is trivially zero)
    inside = r <= 1.2 * ref.contact_radius
    errors["pressure_profile_rms"] = float(
        np.sqrt(np.mean((sol.pressure[inside] - ref.pressure(r[inside])) ** 2)) / ref.peak_pressure
    )
    tolerances = dict(_SPHERE_TOL)
    return {
        "name": "hertz_sphere",
        "inputs": {
            "radius_m": radius_m,
            "force_N": force_N,
            "E_pad_Pa": PAD_E,
            "nu_pad": PAD_NU,
            "E_object_Pa": STEEL_E,
            "nu_object": STEEL_NU,
            "grid_cells": n_cells,
            "spacing_m": spacing,
        },
        "simulated": simulated,
        "reference": reference,
        "errors": errors,
        "tolerances": tolerances,
        "passed": bool(sol.converged and all(errors[k] <= tolerances[k] for k in tolerances)),
    }


def flat_punch_case(
    punch_radius_m: float = 4e-3, depth_m: float = 1e-4, *, cells_across: int = 41
) -> dict:
    """Rigid flat punch of radius ``punch_radius_m`` [m] pressed ``depth_m`` [m] into the
    pad (rigid punch: E* from the pad alone), ``cells_across`` cells over its diameter."""
    e_star = effective_modulus(PAD_E, PAD_NU)
    spacing = 2.0 * punch_radius_m / cells_across
    xx, yy = _grid(cells_across, spacing)
    gap = np.where(np.hypot(xx, yy) <= punch_radius_m, 0.0, np.inf)
    # the grid is the punch's bounding box: its rim cells touch the border, and
    # nothing lies beyond it (edge="ignore")
    sol = ElasticHalfSpace((cells_across, cells_across), spacing, e_star).solve(
        gap, approach=depth_m, edge="ignore"
    )
    ref = flat_punch(punch_radius_m, e_star, depth=depth_m)
    errors = {"force_N": _rel(sol.total_force, ref.force)}
    tolerances = {"force_N": 0.03}
    return {
        "name": "flat_punch",
        "inputs": {
            "punch_radius_m": punch_radius_m,
            "depth_m": depth_m,
            "E_pad_Pa": PAD_E,
            "nu_pad": PAD_NU,
            "grid_cells": cells_across,
            "spacing_m": spacing,
        },
        "simulated": {"force_N": sol.total_force},
        "reference": {"force_N": ref.force},
        "errors": errors,
        "tolerances": tolerances,
        "passed": bool(sol.converged and errors["force_N"] <= tolerances["force_N"]),
    }


def thin_layer_case(
    thickness_m: float = 2e-4,
    depth_m: float = 1e-4,
    radius_m: float = 0.01,
    E_pad_Pa: float = 0.5e6,
    nu_pad: float = 0.3,
) -> dict:
    """Sphere (``radius_m`` [m]) pressed ``depth_m`` [m] into a bonded layer of
    ``thickness_m`` [m] against the Winkler (thin-layer) limit; cells of H/3."""
    e_star = effective_modulus(E_pad_Pa, nu_pad)
    e_oed = E_pad_Pa * (1 - nu_pad) / ((1 + nu_pad) * (1 - 2 * nu_pad))
    spacing = thickness_m / 3.0
    n = int(2.6 * math.sqrt(2.0 * radius_m * depth_m) / spacing) | 1
    xx, yy = _grid(n, spacing)
    hs = ElasticHalfSpace((n, n), spacing, e_star, thickness=thickness_m, nu=nu_pad)
    sol = hs.solve((xx**2 + yy**2) / (2.0 * radius_m), approach=depth_m)
    ref = math.pi * e_oed * radius_m * depth_m**2 / thickness_m
    errors = {"force_N": _rel(sol.total_force, ref)}
    tolerances = {"force_N": 0.01}
    return {
        "name": "thin_layer_winkler",
        "inputs": {
            "thickness_m": thickness_m,
            "depth_m": depth_m,
            "radius_m": radius_m,
            "E_pad_Pa": E_pad_Pa,
            "nu_pad": nu_pad,
            "grid_cells": n,
            "spacing_m": spacing,
        },
        "simulated": {"force_N": sol.total_force},
        "reference": {"force_N": ref},
        "errors": errors,
        "tolerances": tolerances,
        "passed": bool(sol.converged and errors["force_N"] <= tolerances["force_N"]),
    }


def cases() -> list[dict]:
    """All contact validation cases (Hertz sphere at 0.5, 2 and 5 N; flat punch; thin
    layer)."""
    return [hertz_sphere_case(f) for f in (0.5, 2.0, 5.0)] + [flat_punch_case(), thin_layer_case()]
