"""Closed-form elastic contact: Hertz sphere and cylinder, Boussinesq flat punch, yield onset.

These formulas are the *checks* of the elastic pad solver
(:mod:`tactile_grasp.contact.elastic`), not the pad model itself.

Assumptions (all functions):

* Linear elasticity, small strains, both bodies treated as elastic half-spaces
  (contact size small compared with body size and radius of curvature; for the soft
  pad this means ``a << R`` and ``a << pad thickness``).
* Frictionless contact: only normal pressure acts on the interface.
* Hertz profiles: the gap is approximated by its paraboloid ``r**2 / (2 R)``.
* Effective modulus (paper Eq. 2), written as
  ``1/E* = (1 - nu1**2)/E1 + (1 - nu2**2)/E2``; a rigid body has ``E = inf``.

Units: SI throughout — forces in N, lengths in m, moduli and pressures in Pa,
force per unit length in N/m.

References:
    K. L. Johnson, *Contact Mechanics*, Cambridge University Press, 1985,
    §3.4 (flat punch), §4.2 (Hertz), §6.2 (onset of yield).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from tactile_grasp._checks import as_array, check_nonnegative, check_positive, check_range
from tactile_grasp.exceptions import InputError

__all__ = [
    "effective_modulus",
    "HertzSphereResult",
    "hertz_sphere",
    "hertz_sphere_at_approach",
    "HertzCylinderResult",
    "hertz_cylinder",
    "FlatPunchResult",
    "flat_punch",
    "YieldOnsetResult",
    "yield_onset",
    "YIELD_PRESSURE_FACTOR",
]

#: Peak Hertz pressure at first yield divided by the yield strength, ``p0 = 1.60 σy``
#: (Tresca or von Mises, sphere, ν ≈ 0.3; Johnson 1985, §6.2).
YIELD_PRESSURE_FACTOR = 1.6


def _check_nu(name: str, value: Any) -> float:
    return check_range(name, value, -1.0, 0.5, inclusive=True)


def _compliance(name_e: str, e: Any, name_nu: str, nu: Any) -> float:
    nu_f = _check_nu(name_nu, nu)
    if e is None or (isinstance(e, float | int) and math.isinf(e) and e > 0):
        return 0.0  # rigid body
    e_f = check_positive(name_e, e, "Pa")
    return (1.0 - nu_f * nu_f) / e_f


def effective_modulus(E1: float, nu1: float, E2: float | None = None, nu2: float = 0.0) -> float:
    """Effective (contact) modulus ``E*`` [Pa] of two elastic bodies (paper Eq. 2).

    ``1/E* = (1 - nu1**2)/E1 + (1 - nu2**2)/E2``, identical to the paper's
    ``E* = E1 E2 / (E1 (1 - nu2**2) + E2 (1 - nu1**2))``.

    Args:
        E1: Young's modulus of body 1 [Pa] (> 0; ``inf`` for rigid).
        nu1: Poisson's ratio of body 1 [-], in [-1, 0.5].
        E2: Young's modulus of body 2 [Pa]; ``None`` or ``inf`` for a rigid body.
        nu2: Poisson's ratio of body 2 [-], in [-1, 0.5] (ignored if rigid).

    Returns:
        ``E*`` [Pa].

    Raises:
        InputError: non-positive or NaN moduli, Poisson ratio out of range, or both
            bodies rigid.
    """
    c = _compliance("E1", E1, "nu1", nu1) + _compliance("E2", E2, "nu2", nu2)
    if c <= 0.0:
        raise InputError("E1", E1, "at least one deformable body (finite modulus)")
    return 1.0 / c


def _check_estar(E_star: Any) -> float:
    return check_positive("E_star", E_star, "Pa")


@dataclass(frozen=True)
class HertzSphereResult:
    """Hertz contact of a sphere (radius ``radius``) on a flat half-space.

    Attributes:
        force: normal load F [N].
        radius: sphere radius R [m] (relative radius of curvature for two spheres).
        E_star: effective modulus [Pa].
        contact_radius: a = (3 F R / (4 E*))**(1/3) [m] (paper Eq. 1).
        peak_pressure: p0 = 3 F / (2 π a²) [Pa].
        mean_pressure: F / (π a²) = 2 p0 / 3 [Pa].
        approach: rigid-body approach δ = a² / R [m].
        contact_area: π a² [m²].
        stiffness: normal contact stiffness dF/dδ = 2 E* a [N/m].
    """

    force: float
    radius: float
    E_star: float
    contact_radius: float
    peak_pressure: float
    mean_pressure: float
    approach: float
    contact_area: float
    stiffness: float

    def pressure(self, r: Any) -> np.ndarray:
        """Pressure p(r) = p0 sqrt(1 - r²/a²) [Pa] at radial distance ``r`` [m] (0 outside)."""
        rr = np.abs(as_array("r", r))
        a = self.contact_radius
        if a == 0.0:
            return np.zeros_like(rr)
        s = 1.0 - (rr / a) ** 2
        return self.peak_pressure * np.sqrt(np.clip(s, 0.0, None))


def _sphere_from_a(force: float, radius: float, E_star: float, a: float) -> HertzSphereResult:
    area = math.pi * a * a
    p0 = 1.5 * force / area if a > 0.0 else 0.0
    return HertzSphereResult(
        force=force,
        radius=radius,
        E_star=E_star,
        contact_radius=a,
        peak_pressure=p0,
        mean_pressure=force / area if a > 0.0 else 0.0,
        approach=a * a / radius,
        contact_area=area,
        stiffness=2.0 * E_star * a,
    )


def hertz_sphere(force: float, radius: float, E_star: float) -> HertzSphereResult:
    """Hertz sphere-on-flat contact under a normal load.

    Args:
        force: normal load F [N], >= 0.
        radius: sphere radius R [m], > 0.
        E_star: effective modulus E* [Pa], > 0 (see :func:`effective_modulus`).

    Returns:
        :class:`HertzSphereResult` with a = (3FR/4E*)^(1/3), p0 = 3F/(2πa²), δ = a²/R.
    """
    f = check_nonnegative("force", force, "N")
    r = check_positive("radius", radius, "m")
    e = _check_estar(E_star)
    a = (3.0 * f * r / (4.0 * e)) ** (1.0 / 3.0)
    return _sphere_from_a(f, r, e, a)


def hertz_sphere_at_approach(approach: float, radius: float, E_star: float) -> HertzSphereResult:
    """Hertz sphere contact at a given approach δ [m] (displacement control).

    ``a = sqrt(R δ)``, ``F = (4/3) E* sqrt(R) δ^(3/2)``.

    Args:
        approach: rigid-body approach δ [m], >= 0.
        radius: sphere radius R [m], > 0.
        E_star: effective modulus E* [Pa], > 0.
    """
    d = check_nonnegative("approach", approach, "m")
    r = check_positive("radius", radius, "m")
    e = _check_estar(E_star)
    a = math.sqrt(r * d)
    force = 4.0 / 3.0 * e * math.sqrt(r) * d**1.5
    return _sphere_from_a(force, r, e, a)


@dataclass(frozen=True)
class HertzCylinderResult:
    """Hertz line contact of a cylinder (axis parallel to the surface) on a half-space.

    Attributes:
        force_per_length: normal load per unit length F' [N/m].
        radius: cylinder radius R [m].
        E_star: effective modulus [Pa].
        half_width: contact half-width a = sqrt(4 F' R / (π E*)) [m].
        peak_pressure: p0 = 2 F' / (π a) [Pa].
        mean_pressure: F' / (2 a) = π p0 / 4 [Pa].
    """

    force_per_length: float
    radius: float
    E_star: float
    half_width: float
    peak_pressure: float
    mean_pressure: float

    def pressure(self, x: Any) -> np.ndarray:
        """Pressure p(x) = p0 sqrt(1 - x²/a²) [Pa] at distance ``x`` [m] from the axis line."""
        xx = np.abs(as_array("x", x))
        a = self.half_width
        if a == 0.0:
            return np.zeros_like(xx)
        return self.peak_pressure * np.sqrt(np.clip(1.0 - (xx / a) ** 2, 0.0, None))


def hertz_cylinder(force_per_length: float, radius: float, E_star: float) -> HertzCylinderResult:
    """Hertz 2D (plane-strain) line contact of a cylinder on a flat half-space.

    The approach of a line contact depends on where the datum is taken (it has no
    half-space limit), so it is not returned.

    Args:
        force_per_length: load per unit cylinder length F' [N/m], >= 0.
        radius: cylinder radius R [m], > 0.
        E_star: effective modulus E* [Pa], > 0.
    """
    f = check_nonnegative("force_per_length", force_per_length, "N/m")
    r = check_positive("radius", radius, "m")
    e = _check_estar(E_star)
    a = math.sqrt(4.0 * f * r / (math.pi * e))
    p0 = 2.0 * f / (math.pi * a) if a > 0.0 else 0.0
    return HertzCylinderResult(
        force_per_length=f,
        radius=r,
        E_star=e,
        half_width=a,
        peak_pressure=p0,
        mean_pressure=f / (2.0 * a) if a > 0.0 else 0.0,
    )


@dataclass(frozen=True)
class FlatPunchResult:
    """Rigid circular flat punch pressed into an elastic half-space (Boussinesq).

    Attributes:
        radius: punch radius a [m].
        E_star: effective modulus [Pa].
        depth: indentation depth δ [m].
        force: F = 2 a E* δ [N].
        stiffness: dF/dδ = 2 a E* [N/m].
        mean_pressure: F / (π a²) [Pa].
    """

    radius: float
    E_star: float
    depth: float
    force: float
    stiffness: float
    mean_pressure: float

    def pressure(self, r: Any) -> np.ndarray:
        """p(r) = F / (2 π a sqrt(a² - r²)) [Pa] for r < a; inf at r = a; 0 outside."""
        rr = np.abs(as_array("r", r))
        a = self.radius
        out = np.zeros_like(rr)
        inside = rr < a
        out[inside] = self.force / (2.0 * math.pi * a * np.sqrt(a * a - rr[inside] ** 2))
        out[rr == a] = np.inf if self.force > 0.0 else 0.0
        return out


def flat_punch(
    radius: float, E_star: float, *, depth: float | None = None, force: float | None = None
) -> FlatPunchResult:
    """Boussinesq flat punch: give exactly one of ``depth`` [m] or ``force`` [N].

    ``F = 2 a E* δ``; pressure ``p(r) = F / (2 π a sqrt(a² - r²))`` (singular at the rim).

    Args:
        radius: punch radius a [m], > 0.
        E_star: effective modulus E* [Pa], > 0.
        depth: indentation depth δ [m], >= 0.
        force: normal load F [N], >= 0.
    """
    a = check_positive("radius", radius, "m")
    e = _check_estar(E_star)
    if (depth is None) == (force is None):
        raise InputError("depth/force", (depth, force), "exactly one of depth or force")
    k = 2.0 * a * e
    if depth is not None:
        d = check_nonnegative("depth", depth, "m")
        f = k * d
    else:
        f = check_nonnegative("force", force, "N")
        d = f / k
    return FlatPunchResult(
        radius=a, E_star=e, depth=d, force=f, stiffness=k, mean_pressure=f / (math.pi * a * a)
    )


@dataclass(frozen=True)
class YieldOnsetResult:
    """First yield beneath a Hertz sphere contact.

    Attributes:
        yield_strength: σy of the softer (yielding) body [Pa].
        peak_pressure: p0 at first yield = factor · σy [Pa].
        force: load at first yield F_y [N].
        contact_radius: contact radius at first yield a_y = π R p0 / (2 E*) [m].
        approach: approach at first yield δ_y = a_y² / R [m].
    """

    yield_strength: float
    peak_pressure: float
    force: float
    contact_radius: float
    approach: float


def yield_onset(
    radius: float, E_star: float, yield_strength: float, *, factor: float = YIELD_PRESSURE_FACTOR
) -> YieldOnsetResult:
    """Load and contact radius at the onset of plastic yield under a sphere.

    The paper's Eq. 3 (``a_ec = sqrt(3 σy R / (4 E*))``) is not dimensionally
    consistent (it gives m^(1/2)), so the textbook onset is used instead (Johnson,
    *Contact Mechanics*, 1985, §6.2): first yield occurs below the surface when the
    peak Hertz pressure reaches ``p0 = 1.6 σy`` (ν ≈ 0.3). With
    ``p0 = (6 F E*² / (π³ R²))^(1/3)`` this gives

        F_y = π³ R² (1.6 σy)³ / (6 E*²),    a_y = π R (1.6 σy) / (2 E*).

    Args:
        radius: sphere radius R [m], > 0.
        E_star: effective modulus E* [Pa], > 0.
        yield_strength: yield strength σy [Pa], > 0.
        factor: p0/σy at first yield [-] (1.6 for a sphere with ν ≈ 0.3; other
            geometries and Poisson ratios need their own value).
    """
    r = check_positive("radius", radius, "m")
    e = _check_estar(E_star)
    sy = check_positive("yield_strength", yield_strength, "Pa")
    k = check_positive("factor", factor)
    p0 = k * sy
    force = math.pi**3 * r * r * p0**3 / (6.0 * e * e)
    a = math.pi * r * p0 / (2.0 * e)
    return YieldOnsetResult(
        yield_strength=sy, peak_pressure=p0, force=force, contact_radius=a, approach=a * a / r
    )
