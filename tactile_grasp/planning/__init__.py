"""Planning: fingertip placement on the object (casadi/IPOPT) and the GraspPlanner."""

from .placement import (
    CylinderSurface,
    PlacementOptimizer,
    PlacementProblem,
    PlacementResult,
    PlacementWeights,
    plan_placement,
)
from .planner import (
    ACTIONS,
    DEFAULT_GRAVITY_IN_HAND,
    Decision,
    DecisionContext,
    GraspEstimate,
    GraspPlanner,
    LeverArmEstimator,
    PlanStep,
    PlanTargets,
    StabilityCheck,
)

__all__ = [
    "ACTIONS",
    "DEFAULT_GRAVITY_IN_HAND",
    "Decision",
    "DecisionContext",
    "GraspEstimate",
    "GraspPlanner",
    "LeverArmEstimator",
    "PlanStep",
    "PlanTargets",
    "StabilityCheck",
    "CylinderSurface",
    "PlacementOptimizer",
    "PlacementProblem",
    "PlacementResult",
    "PlacementWeights",
    "plan_placement",
]
