"""The task base API: what a closed-loop task tells the :class:`GraspPlanner`.

A task (tool pick-up, button press, knob turn) is a small object that the planner asks,
once per loop cycle, three questions:

1. **Which wrenches must the grasp resist?** :meth:`Task.task_wrench_set` returns a
   ``(k, 6)`` array of external wrenches ``[force; torque]`` [N, N m] on the object
   about its *estimated* centre of gravity, in the planner's grasp frame (below). The
   planner solves the contact-force QP for each row and commands the largest grip.
2. **Where are the contacts?** :meth:`Task.contacts_from_frames` turns the perceived
   contact patches into :class:`~tactile_grasp.grasp.Contact` objects (positions
   relative to the estimated COG, unit normals into the object, soft-finger torsion
   coefficient ``gamma = (3 pi / 16) mu a`` from the measured patch radius
   ``a = sqrt(A / pi)``). The default implementation does exactly that for every pad
   in contact; tasks rarely override it.
3. **What should happen now?** :meth:`Task.decide` sees a :class:`DecisionContext`
   (the estimate, the force solution, the stability checks, the step count, ...)
   and returns a :class:`Decision` (an action such as ``"press"`` or ``"turn"``, a
   grip-force command, optional targets) or ``None`` to let the planner apply its
   default policy (hold / squeeze / regrasp toward the COG / abort).

Optional hook: ``grasp_surface(estimate) -> (CylinderSurface, transform_object_to_hand,
cog_in_object)`` gives the placement optimiser the graspable surface in an estimated
object frame; with it the planner's ``regrasp`` targets come from
:class:`~tactile_grasp.planning.placement.PlacementOptimizer`, without it from IK
(the pads shifted by the estimated COG offset along the estimated axis).

Grasp frame. Contacts and wrenches are expressed in the **hand base frame's axes**
with the origin at the estimated COG (a translated copy of the base frame). The
grasp analysis (grasp matrix, friction cones, ε) is invariant under this choice, and
gravity, which the robot knows in its base frame, needs no rotation. A task that
prefers an object-fixed frame may use it as long as contacts and wrenches agree.

How the other tasks plug in (each as a ``Task`` subclass in its own module):

* **Button** (``tasks/button.py``): a single pad; ``task_wrench_set`` is the press
  force along the pad normal, ``F = P A`` (paper Eq. 4) growing step by step from the
  pre-travel to the trigger; ``decide`` returns ``"recentre"`` (with a pad target
  over the cap centre found from the edge/wrapping forces), then ``"press"`` with the
  force command, and ``"release"`` once the switch snaps, never commanding more than
  the damage force. One contact cannot be in force closure: the button task sets
  ``requires_closure = False``.
* **Knob** (``tasks/knob.py``): two pads around the cap; ``task_wrench_set`` holds the
  detent torque about the *estimated* rotation axis (a pure torque plus the axial
  press), ``decide`` returns ``"turn"`` with joint targets that rotate the pads about
  that axis, and ``"release"`` at the target angle.
* **Tool** (``tasks/tool.py``): two pads pinching a handle; gravity at the estimated
  COG plus a disturbance box; the default policy re-grasps toward the COG.

Assumptions: quasi-static grasps; the object's weight is known from the estimate (or
the catalogue once the detector names the object); Coulomb friction with a single
coefficient per object.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from .._checks import (
    MAX_OBJECT_DISTANCE,
    MAX_PATCH_RADIUS,
    as_array,
    check_grip_force,
    check_name,
    check_nonnegative,
    check_positive,
)
from .._constants import GRAVITY
from ..contact.friction import check_mu
from ..exceptions import InputError, OutOfRangeError
from ..grasp import Contact
from ..planning.planner import ACTIONS, Decision, DecisionContext

__all__ = [
    "ACTIONS",
    "GRAVITY",
    "Decision",
    "DecisionContext",
    "Task",
    "patch_contact",
]


def contact_origin(cog: np.ndarray, mid: np.ndarray) -> np.ndarray:
    """The origin of a task's contact positions [m]: the estimated COG, or the contacts'
    mean point ``mid`` while the estimate lies more than ``MAX_OBJECT_DISTANCE`` (1 m)
    from it (no hand-held object's COG: an unloaded pinch's lever arm, a moment over a
    load near zero; the QP then takes the negligible weight at the contacts)."""
    return cog if np.linalg.norm(cog - mid) <= MAX_OBJECT_DISTANCE else mid


def patch_contact(
    position: np.ndarray, normal: np.ndarray, mu: float, area: float, min_radius: float = 2e-4
) -> Contact:
    """A soft-finger contact from a measured patch.

    Args:
        position: contact point relative to the (estimated) COG [m], (3,).
        normal: normal into the object, (3,), non-zero (normalised here).
        mu: friction coefficient (dimensionless).
        area: contact patch area [m^2] (>= 0; its radius is ``sqrt(area / pi)``).
        min_radius: smallest patch radius used [m] (> 0; a one-taxel patch still
            twists).

    Returns:
        :class:`~tactile_grasp.grasp.Contact` with ``model="soft"`` and
        ``gamma = (3 pi / 16) mu a`` [m] (Hertz patch, Johnson 1985 §7.2).
    """
    # a negative or NaN area is no measurement (it was clipped to min_radius, or named
    # as a NaN torsion_coefficient)
    area = check_nonnegative("area", area, "m^2")
    a = max(math.sqrt(area / math.pi), check_positive("min_radius", min_radius, "m"))
    if a > MAX_PATCH_RADIUS:  # as Contact.soft_from_patch's radius
        raise OutOfRangeError(
            "area",
            area,
            f"a patch area in m^2, of radius at most {MAX_PATCH_RADIUS:g} m (a fingertip's)",
            f"radius {a:.3g} m; an area in mm^2 typed as m^2?",
        )
    n = as_array("normal", normal, (3,))
    norm = float(np.linalg.norm(n))
    if not norm > 0.0:
        raise InputError("normal", n.tolist(), "a non-zero direction into the object")
    n = n / norm
    return Contact(np.asarray(position, float), n, float(mu), "soft", 3.0 * math.pi / 16.0 * mu * a)


class Task:
    """Base class of a closed-loop task.

    Subclasses set ``name`` (``"tool"``, ``"button"``, ``"knob"``) and may override
    :meth:`task_wrench_set`, :meth:`contacts_from_frames` and :meth:`decide`.

    Args:
        object_name: catalogue object the task handles.
        pads: names of the hand's pads that take part (default: all).
        mu: friction coefficient guess (dimensionless); ``None``: the catalogue value.
        mass: the object's mass known to the robot [kg]; ``None``: the catalogue mass
            (the planner's prior; its estimator refines it from the measured load).
        grip_min: smallest normal force per pad that keeps contact [N] (>= 0).
        grip_max: largest normal force per pad (actuator/damage limit) [N] (> 0).
        requires_closure: whether the grasp must be in force closure (False for a
            single pushing pad).

    Attributes:
        name: task family name.
    """

    name: str = "task"

    #: the number of pads the task's model takes (None: any; the tool task's pinch: 2)
    n_pads: int | None = None

    def __init__(
        self,
        object_name: str,
        pads: tuple[str, ...] | None = None,
        *,
        mu: float | None = None,
        mass: float | None = None,
        grip_min: float = 0.3,
        grip_max: float = 15.0,
        requires_closure: bool = True,
    ) -> None:
        from ..objects import OBJECT_NAMES, get_object

        # named as the task's argument (get_object's error named it "name")
        check_name("object_name", object_name, OBJECT_NAMES)
        self.object_name = str(object_name)
        self.object = get_object(self.object_name)
        self.pads = None if pads is None else self._check_pads(pads)
        from .._checks import check_nonnegative

        # a plain coefficient (a percentage, mu=60, planned a 60-fold friction) and
        # grips in N (mN planned 1,000-fold forces)
        self.mu = float(self.object.material.mu) if mu is None else check_mu(mu)
        self.mass = float(self.object.mass) if mass is None else check_positive("mass", mass, "kg")
        self.grip_min = check_nonnegative("grip_min", grip_min, "N")
        self.grip_max = check_grip_force("grip_max", grip_max)
        if self.grip_min > self.grip_max:
            from ..exceptions import InputError

            raise InputError("grip_max", grip_max, f"a force >= grip_min ({self.grip_min:g} N)")
        self.requires_closure = bool(requires_closure)

    def _check_pads(self, pads: Any) -> tuple[str, ...]:
        """``pads`` as a tuple of distinct pad names, ``n_pads`` of them when the
        task's model fixes the number (the hand checks the names: the planner)."""
        n = self.n_pads
        want = f"{n} distinct pad names" if n else "distinct pad names"
        if isinstance(pads, str) or not isinstance(pads, (tuple, list)):
            raise InputError("pads", pads, f"{want} (a tuple)")
        out = tuple(pads)
        if (
            not out
            or len(set(out)) != len(out)
            or not all(isinstance(p, str) and p for p in out)
            or (n is not None and len(out) != n)
        ):
            raise InputError("pads", pads, want + (" (the pinch)" if n == 2 else ""))
        return out

    # ------------------------------------------------------------------ wrenches
    def task_wrench_set(self, estimate: Any) -> np.ndarray:
        """External wrenches on the object about the estimated COG, grasp frame.

        Args:
            estimate: the planner's object estimate (``mass`` [kg] and
                ``gravity_in_hand`` [m/s^2] are used by the default).

        Returns:
            (k, 6) array of ``[force [N]; torque [N m]]`` rows. Default: the weight
            only, ``m g``.
        """
        g = np.asarray(getattr(estimate, "gravity_in_hand", (0.0, 0.0, GRAVITY)), float)
        m = float(getattr(estimate, "mass", self.mass))
        return np.concatenate([m * g, np.zeros(3)])[None, :]

    # ------------------------------------------------------------------ contacts
    def contacts_from_frames(
        self, perceptions: Mapping[str, Any], pad_poses: Mapping[str, Any], estimate: Any
    ) -> tuple[Contact, ...]:
        """Contacts from the perceived patches (default: one soft contact per pad).

        Args:
            perceptions: pad name -> :class:`~tactile_grasp.perception.Perception` (or
                None for a pad without a usable frame).
            pad_poses: pad name -> :class:`~tactile_grasp.hand.Pose` (hand base frame).
            estimate: the object estimate; ``cog_in_hand`` (3,) [m] is the origin.

        Returns:
            Contacts in pad order, skipping pads without contact. Position: the
            patch centroid mapped to the hand frame, minus the estimated COG [m] (the
            contacts' mean point while the estimate lies more than
            ``MAX_OBJECT_DISTANCE``, 1 m, away);
            normal: the pad's outward normal (a flat pad touching a rigid object
            shares its tangent plane), which points into the object.
        """
        cog = np.asarray(getattr(estimate, "cog_in_hand", np.zeros(3)), float)
        found = []
        for name, per in perceptions.items():
            if per is None or per.contact is None:
                continue
            c = per.contact
            pose = pad_poses[name]
            p_pad = np.array([c.centroid[0], c.centroid[1], 0.0])
            found.append((pose.position + pose.rotation @ p_pad, pose.normal, c.area))
        if found:
            cog = contact_origin(cog, np.mean([f[0] for f in found], axis=0))
        # a flat pad on a rigid object: the common tangent plane is the pad plane, so
        # the contact normal is the pad's outward normal (the patch's force direction
        # would include the friction shear)
        return tuple(patch_contact(p - cog, n, self.mu, area) for p, n, area in found)

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Start a new trial: :meth:`GraspPlanner.reset
        <tactile_grasp.planning.planner.GraspPlanner.reset>` calls it. A task that
        keeps state between steps (a phase, a command) forgets it here; the default
        has none."""

    # ------------------------------------------------------------------ policy
    def decide(self, context: DecisionContext) -> Decision | None:
        """Task-specific action for this step, or ``None`` for the planner's default.

        Args:
            context: :class:`DecisionContext`.
        """
        return None

    def __repr__(self) -> str:
        return f"{type(self).__name__}(object_name={self.object_name!r})"
