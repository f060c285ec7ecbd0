"""Contact mechanics: closed-form Hertz/punch formulas and the elastic pad solver.

* :mod:`.hertz` — effective modulus (paper Eq. 2), Hertz sphere (paper Eq. 1) and
  cylinder, Boussinesq flat punch, onset of yield.
* :mod:`.elastic` — FFT-accelerated elastic half-space with a Polonsky–Keer
  conjugate-gradient normal contact solver (load or displacement control).
* :mod:`.layer` — optional finite-thickness correction (pad bonded to a rigid finger).
* :mod:`.friction` — friction cones (point, soft-finger) and their linearisation.

All quantities in SI units (m, N, Pa).
"""

from .elastic import ElasticHalfSpace, NormalContactSolution, influence_kernel, solve_normal_contact
from .friction import *  # noqa: F403  (friction cones: names in friction.__all__)
from .friction import __all__ as _friction_all
from .hertz import (
    YIELD_PRESSURE_FACTOR,
    FlatPunchResult,
    HertzCylinderResult,
    HertzSphereResult,
    YieldOnsetResult,
    effective_modulus,
    flat_punch,
    hertz_cylinder,
    hertz_sphere,
    hertz_sphere_at_approach,
    yield_onset,
)
from .layer import layer_compliance_factor

__all__ = [
    "ElasticHalfSpace",
    "NormalContactSolution",
    "solve_normal_contact",
    "influence_kernel",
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
    "layer_compliance_factor",
    *_friction_all,
]
