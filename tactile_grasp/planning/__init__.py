"""Planning: fingertip placement on the object (casadi/IPOPT) and, later, the planner."""

from .placement import (
    CylinderSurface,
    PlacementOptimizer,
    PlacementProblem,
    PlacementResult,
    PlacementWeights,
    plan_placement,
)

__all__ = [
    "CylinderSurface",
    "PlacementOptimizer",
    "PlacementProblem",
    "PlacementResult",
    "PlacementWeights",
    "plan_placement",
]
