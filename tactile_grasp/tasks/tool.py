"""Tool pick-up: pinch a tool off-centre, lift, estimate the COG, re-grasp toward it, hold.

Task (issue 8): for ``screwdriver``, ``hex_key`` and ``star_key``, grasp at a random
10-40 mm from the centre of gravity with the tool tilted within ±20° in the pads'
plane, lift and estimate, re-grasp toward the COG until the grasp is within ~1 mm of
the *estimated* COG, then hold against gravity and a push. Success: final true offset
≤ 2 mm, no drop, grip within its limit, at most 3 re-grasps.

:class:`ToolTask` is the :class:`~tactile_grasp.tasks.base.Task`: its task wrench set
is the weight at the estimated COG plus a disturbance box (a push of up to
``disturbance_force`` [N] at the COG along the tool axis and along gravity, both
signs, and a torque of up to ``disturbance_torque`` [N m] about the pinch axis); its
graspable surface for the placement optimiser is the handle (a cylinder about the
estimated axis, through the grasp point, radius half the pinch width).

:func:`tactile_grasp.sim.tool_trial.run_trial` runs one seeded closed-loop trial in
the :class:`~tactile_grasp.sim.world.PinchWorld` with the
:class:`~tactile_grasp.planning.GraspPlanner`. Phases: close (support carries the
tool) → lift (support 75/50/25/0 %) → estimate (until the planner re-grasps or holds
a converged estimate, ≤ ``estimate_steps`` cycles) → re-grasp (world: put down, move
with execution error, close) → ... → hold test (a push of 0.5-1 N at the COG in a
random direction in the pads' plane for 5 cycles, then 5 quiet cycles).

Assumptions: see :mod:`tactile_grasp.sim.world` (quasi-static pinch, Coulomb friction
with torsion) and :mod:`tactile_grasp.planning.planner` (lever-arm COG estimate). The
robot knows the tool's catalogue mass as a prior (scaled by ``known_mass_scale`` in
the infeasible-task test); the world's true mass and friction may differ
(``mass_scale``, ``mu_scale``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._checks import MAX_OBJECT_DISTANCE, check_name, check_nonnegative, check_range
from .._constants import GRAVITY
from ..exceptions import InputError
from .base import Task

__all__ = ["TOOL_OBJECTS", "ToolTask"]

TOOL_OBJECTS = ("screwdriver", "hex_key", "star_key")


#: the most pads a hand holds a tool with (a five-finger hand), for ToolTask's check that
#: its mass can be held at all
MAX_PADS = 5


class ToolTask(Task):
    """Pick up and hold a tool in a two-pad pinch (module docstring).

    Args:
        object_name: ``screwdriver``, ``hex_key`` or ``star_key``.
        disturbance_force: largest push the hold must resist, at the COG [N] (>= 0).
        disturbance_torque: largest torque about the pinch axis it must resist [N m].
        grip_min: smallest normal force per pad [N].
        grip_max: largest normal force per pad (the grip limit of the success
            criterion) [N].
        mass: the tool's mass known to the robot [kg] (default: catalogue).
        mu: friction guess (default: catalogue).
        pads: the two pads of the hand that pinch (a hand of more pads, e.g. the
            Allegro's ``("thumb", "index")``; default: the hand's
            pads, which must then be two).
        cog_uncertainty: largest COG offset the grasp must tolerate before it is
            estimated [m], in (0, 1) (``MAX_OBJECT_DISTANCE``; the spec's 40 mm).
    """

    name = "tool"

    n_pads = 2

    def __init__(
        self,
        object_name: str,
        *,
        disturbance_force: float = 1.0,
        disturbance_torque: float = 0.0,
        grip_min: float = 1.0,
        grip_max: float = 15.0,
        mass: float | None = None,
        mu: float | None = None,
        cog_uncertainty: float = 0.04,
        pads: tuple[str, str] | None = None,
    ) -> None:
        check_name("object_name", object_name, TOOL_OBJECTS)
        super().__init__(
            object_name,
            pads,  # checked there against n_pads: the pinch's two
            mu=mu,
            mass=mass,
            grip_min=grip_min,
            grip_max=grip_max,
        )
        # a tool no hand can hold at grip_max: even five pads at grip_max carry
        # 5 mu grip_max of friction (mass=18 for an 18 g screwdriver planned 18 kg)
        need = self.mass * GRAVITY / (MAX_PADS * self.mu)
        if need > self.grip_max:
            from ..exceptions import OutOfRangeError

            raise OutOfRangeError(
                "mass",
                self.mass,
                f"a tool that {MAX_PADS} pads at grip_max={self.grip_max:g} N and mu="
                f"{self.mu:g} can hold (at most {MAX_PADS * self.mu * self.grip_max / GRAVITY:.3g} kg)",
                "given in g?",
            )
        self.disturbance_force = check_nonnegative("disturbance_force", disturbance_force, "N")
        self.disturbance_torque = check_nonnegative("disturbance_torque", disturbance_torque, "N m")
        # a hand-held tool's COG lies within a metre of the grasp: 40 (mm typed as m)
        # widened the task wrench by a 40 m lever arm
        self.cog_uncertainty = check_range(
            "cog_uncertainty", cog_uncertainty, 0.0, MAX_OBJECT_DISTANCE, inclusive=False, unit="m"
        )
        surf = self.object.contact_surfaces[0]
        lo, hi = surf.sweep_range
        #: half-length of the handle usable on either side of the COG [m] (the sign of
        #: the estimated axis is arbitrary, so the range is taken symmetric)
        self.handle_half_length = float(min(abs(lo), abs(hi)))

    def task_wrench_set(self, estimate: Any) -> np.ndarray:
        """Weight at the estimated COG plus the disturbance box, (k, 6) [N, N m].

        Rows: ``[m g; 0]``; once the estimate has converged also ``[m g ± F_d u; 0]``
        for ``u`` the tool axis and the gravity direction, and ``[m g; ± T_d e]`` about
        the pinch axis ``e``.
        """
        g = np.asarray(estimate.gravity_in_hand, float)
        w = float(estimate.mass) * g
        rows = [np.concatenate([w, np.zeros(3)])]
        axis = np.asarray(estimate.axis_in_hand, float)
        dirs = []
        if np.linalg.norm(axis) > 0.5:
            dirs.append(axis / np.linalg.norm(axis))
        dirs.append(g / np.linalg.norm(g))
        if not getattr(estimate, "converged", True):
            # while estimating, hold the weight only (with the planner's COG
            # uncertainty): a light tool's lever arm reads best at a moderate grip
            return np.array(rows)
        fd = self.disturbance_force
        if fd > 0:
            for u in dirs:
                for sgn in (1.0, -1.0):
                    rows.append(np.concatenate([w + sgn * fd * u, np.zeros(3)]))
        td = self.disturbance_torque
        e = np.asarray(estimate.pinch_axis_in_hand, float)
        if td > 0 and np.linalg.norm(e) > 0.5:
            for sgn in (1.0, -1.0):
                rows.append(np.concatenate([w, sgn * td * e]))
        return np.array(rows)

    def contacts_from_frames(self, perceptions, pad_poses, estimate):
        """Two antipodal soft contacts on the pinch line (see :class:`Task`).

        The two pads squeeze one rigid tool through opposite faces; their patch
        centroids are averaged into one point of the pinch line and the contacts sit
        on it, half the pinch width to either side (on a light key the sensor noise
        moves each centroid by ~1 mm at a low grip, which would otherwise read as a
        skewed, non-antipodal grasp). Normals: the pads' outward normals. Positions
        are relative to the estimated COG, or to the grasp point while that estimate
        lies more than ``MAX_OBJECT_DISTANCE`` (1 m) away (an unloaded pinch's lever
        arm, no hand-held object's).
        """
        from .base import contact_origin, patch_contact

        names = [n for n, p in perceptions.items() if p is not None and p.contact is not None]
        if len(names) != 2:
            return super().contacts_from_frames(perceptions, pad_poses, estimate)
        cog = np.asarray(estimate.cog_in_hand, float)
        pts = []
        for name in names:
            c = perceptions[name].contact
            pose = pad_poses[name]
            pts.append(
                pose.position + pose.rotation @ np.array([c.centroid[0], c.centroid[1], 0.0])
            )
        mid = 0.5 * (pts[0] + pts[1])
        cog = contact_origin(cog, mid)  # before the lift the lever arm is metres off
        out = []
        for name, p in zip(names, pts):
            n = np.asarray(pad_poses[name].normal, float)
            half = abs(float((p - mid) @ n))
            area = perceptions[name].contact.area
            out.append(patch_contact(mid - half * n - cog, n, self.mu, area))
        return tuple(out)

    def grasp_surface(self, estimate: Any):
        """The handle for the placement optimiser, in an estimated object frame.

        Frame: origin at the grasp point, z along the estimated tool axis, x along the
        pinch axis. Returns ``(CylinderSurface, transform_object_to_hand (4, 4),
        cog_in_object (3,))`` [m].
        """
        from ..planning import CylinderSurface

        z = np.asarray(estimate.axis_in_hand, float)
        x = np.asarray(estimate.pinch_axis_in_hand, float)
        x = x - (x @ z) * z
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        t = np.eye(4)
        t[:3, :3] = np.column_stack([x, y, z])
        t[:3, 3] = np.asarray(estimate.grasp_point_in_hand, float)
        width = float(estimate.pinch_width)
        if not math.isfinite(width) or width <= 0:
            raise InputError("estimate.pinch_width", width, "a measured pinch width > 0 m")
        s = float(estimate.cog_offset)
        half = self.handle_half_length
        surface = CylinderSurface(0.5 * width, s - half, s + half)
        return surface, t, np.array([0.0, 0.0, s])
