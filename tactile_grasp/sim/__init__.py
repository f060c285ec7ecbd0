"""Closed-loop simulation: the quasi-static world and the trial runner."""

from .trial import FAULT_PRESETS, TASKS, RunSummary, TrialResult, run_trials, trial_seed

__all__ = ["FAULT_PRESETS", "TASKS", "RunSummary", "TrialResult", "run_trials", "trial_seed"]
from .world import PinchState, PinchWorld, WorldStep  # noqa: E402,F401  (tool task's pinch world)
