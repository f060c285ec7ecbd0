"""Closed-loop tasks: the task base API and the tool, button and knob tasks.

:mod:`.base` holds :class:`Task` (task wrench sets, contacts from the perceived
patches, the ``decide`` hook), :class:`Decision` and :class:`DecisionContext`. Each task
module (``tool``, ``button``, ``knob``) provides a ``Task`` subclass and
``run_trial(object_name, seed, faults="none", recorder=None) -> TrialResult`` (imported
by :func:`tactile_grasp.sim.trial.run_trials`); they are imported on demand, not here,
because they build on the simulated world.
"""

from .base import ACTIONS, GRAVITY, Decision, DecisionContext, Task, patch_contact

__all__ = ["ACTIONS", "GRAVITY", "Decision", "DecisionContext", "Task", "patch_contact"]
