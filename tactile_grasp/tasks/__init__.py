"""Closed-loop tasks: the task base API and the tool, button and knob tasks.

:mod:`.base` holds :class:`Task` (task wrench sets, contacts from the perceived
patches, the ``decide`` hook), :class:`Decision` and :class:`DecisionContext`. Each task
module (``tool``, ``button``, ``knob``) provides a ``Task`` subclass; the seeded trials
that run them in a simulated world live in :mod:`tactile_grasp.sim`
(``sim.<task>_trial.run_trial(object_name, seed, faults="none", recorder=None) ->
TrialResult``, run by :func:`tactile_grasp.sim.trial.run_trials`).
"""

from .base import ACTIONS, GRAVITY, Decision, DecisionContext, Task, patch_contact

__all__ = ["ACTIONS", "GRAVITY", "Decision", "DecisionContext", "Task", "patch_contact"]
