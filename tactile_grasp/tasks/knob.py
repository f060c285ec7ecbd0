"""Knob turn: find an eccentric knob's true rotation axis from the shear field and turn it.

The task (issue 8): turn ``knob_eccentric`` by a seeded random target angle to within
±1° against its detent torque, with the pinch gripper, without slip. The planner sees
only tactile frames and its own joint positions (:mod:`tactile_grasp.sim.knob_world`
owns the truth).

How the axis shows up in the shear field (hand plane, knob angle θ about ``-z``,
``S v = (v_y, -v_x)``). The pads touch the rim at ``P_i = C ± R e_y`` (C: cap centre,
R: cap radius, e_y: pinch axis) with in-plane tangents ``t_L = -e_x``, ``t_R = +e_x``.
Let ``u_i`` be pad i's tangential stick displacement (pad relative to the rim, along
``t_i``; read from the measured shear force through the pad's stick law, see below),
and ``δs_i = t_i·(δW + δψ ẑ×(P_i - W))`` the tangential motion of the pad at its
contact for a known wrist motion (δW, δψ). A knob rotation δθ about its true axis A
moves the rim at ``P_i`` by ``δθ·S(P_i - A)``, so (no slip)

    δs_i - δu_i = δθ · t_i·S(P_i - A).                                      (1)

* Summing (1) over both pads: ``t_L·S(P_L - A) + t_R·S(P_R - A) = -2R`` for *any*
  A, so ``δθ = -(δs_L + δs_R - δu_L - δu_R) / (2R)``: the knob angle follows from the
  kinematics plus the current shear (the sum telescopes; no drift). For a finite
  step the pads' motions sum to ``δs_L + δs_R = 2R δψ`` exactly (δψ: the pinch's yaw
  change; the tangents stay opposite, so a translation cancels), which the estimator
  uses: ``δθ = -δψ + (δu_L + δu_R) / (2R)``.
* The difference of (1) is linear in A: the *common-mode* shear (equal shear in the
  hand frame on both pads, a constraint force taken by the bearing) that a rotation
  about a wrong centre produces measures the axis offset **along the pinch axis**.
* The offset **across** the pinch axis moves the cap centre along ``e_y``; the
  force-controlled fingers follow it, so the pinch midpoint
  ``m = W·e_y + (q_L - q_R)/2 = C·e_y`` (joint encoders) measures it:
  ``m' = (C + δθ S(C - A))·e_y'``, again linear in A.

The estimator stacks these equations from every step (a linear least-squares problem
in A with a weak prior at the first cap-centre estimate) and re-solves A each cycle.

Procedure: grasp at the (approximately known) cap position → **probe** (turn 3 × 2°
about the measured cap centre C) → **unload** (turn back until the pads carry no
torque, so the knob keeps its angle when released) → **re-place** the pinch about the
estimated axis (open, yaw so that the pinch axis is perpendicular to ``C - A``: both
pads at the same distance from the axis, equal lever arms, least grip; close) →
**turn** in increments of ≤ 4° about the estimated axis, each step also translating
the wrist to cancel the measured common-mode shear and re-centre the fingers, with
the grip force from the contact-force QP (two soft-finger contacts, the detent torque
about the estimated axis as the task wrench set, friction cones, safety factor) →
stop when the estimated angle is within 0.05° of the target.

A turn the wrist cannot finish in one grasp (its yaw spans ±π, and each yaw of the
symmetric pinch has a twin π away): the re-place picks the twin that leaves the most
range (:func:`regrasp_yaw`); before the wrist comes within :func:`regrasp_room` of
its limit (:func:`must_regrasp`), the hand **unloads** again, re-places at the
yaw that leaves the most range for the rest, and turns on. The axis estimate and the
angle carry over; the knob does not move while it is let go (the pads left it next
to no torque, and none braking it: :func:`unloaded`). A grasp that does not finish turns at least
π − :data:`REGRASP_MARGIN` − :func:`regrasp_room` − ``step_angle`` (2.7 rad on the
catalogue knob), so one turn takes at most two re-grasps after the first re-place.

Stick law: the planner models its pads' tangential stick on the rim (a cylinder of
the catalogue radius) with the brush model of :mod:`tactile_grasp.sensor` under pure
translation, ``F(u) = A_c Σ min(k u, μ p_j)``, from one elastic solve of the pad per
grip level (its own sensor model and the catalogue geometry, no world state), and
inverts it for ``u``.

Planner API: :class:`KnobPlanner` runs the loop's cycle (rim fast path
:func:`measure_rim` → :class:`KnobAxisEstimator` → warm-started
:class:`~tactile_grasp.grasp.ContactForceQP`; ~1 kHz on one core, measured per cycle
into ``TrialResult.metrics["loop_cycle_s"]``). The same estimator plugs into the
general :class:`~tactile_grasp.planning.planner.GraspPlanner` through
:class:`KnobGraspEstimator`, with :meth:`KnobTask.decide` choosing the ``"turn"``
targets (:func:`turn_target`), ``"regrasp"`` and ``"release"``; that path runs the
full perception pipeline per pad and is slower (about 1.8-2.2 ms a planner step on
one core, ~500 Hz, measured on a turning pinch; 7-8 ms before the planner reused its
closure / ε check for a grasp that only turned) and drifts more (about 0.1-0.3 % of the
angle turned under the default faults, against 0.04 % without faults and 0.05-0.16 %
under them), so :func:`run_trial` uses
:class:`KnobPlanner`.

Ablation (``run_trial(..., use_axis_estimate=False)``: no re-placement, turning about
the measured cap centre, no common-mode correction): the pads slip in most trials.

Assumptions: quasi-static; the pinch gripper keeps pitch = roll = 0 and the knob axis
parallel to the hand z axis (approach along the axis, known from the panel); the knob
rim radius R, the detent torque amplitude and the friction coefficient come from the
catalogue (the eccentricity, the axis position and the knob angle do not); the knob
rests inside its detent friction band when released with unloaded pads.
"""

from __future__ import annotations

import functools
import math
import time
from collections import deque
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .._checks import as_array, check_name, check_pitch, check_positive, check_range
from ..exceptions import InputError, ShapeError
from ..grasp import ContactForceQP
from ..sensor.frame import check_frame_type, check_reading, reading_noise
from .base import Task, patch_contact

__all__ = [
    "KNOB_OBJECTS",
    "KnobTask",
    "KnobEstimate",
    "KnobAxisEstimator",
    "KnobPlanner",
    "KnobGraspEstimator",
    "turn_target",
    "RimMeasurement",
    "measure_rim",
    "must_regrasp",
    "regrasp_yaw",
    "regrasp_pose",
    "wrist_yaw_range",
    "regrasp_room",
    "unload_angle",
    "unload_direction",
    "unloaded",
    "UNLOADED_TORQUE",
    "END_SLACK",
    "REGRASP_MARGIN",
]

PADS = ("left", "right")
#: The knobs this task turns (catalogue names).
KNOB_OBJECTS = ("knob_eccentric",)

#: cycle times :class:`KnobPlanner` keeps (the newest; 100 s at 100 Hz, more than a
#: trial's cycles): a planner run for hours kept every one, 32 bytes a cycle [-]
CYCLE_TIMES_KEPT = 10_000


def _s(v: np.ndarray) -> np.ndarray:
    return np.array([v[1], -v[0]])


_ST = np.array([[0.0, -1.0], [1.0, 0.0]])  # S^T: t·S(A) = (S^T t)·A


def _signed_angle(a: np.ndarray, b: np.ndarray) -> float:
    """The angle from planar vector ``a`` to ``b``, counter-clockwise [rad]."""
    return math.atan2(float(a[0] * b[1] - a[1] * b[0]), float(a @ b))


@dataclass(frozen=True)
class KnobEstimate:
    """The planner's belief (hand frame, SI units).

    Attributes:
        t: time [s].
        n_frames: cycles fused.
        axis_in_hand: estimated rotation axis point (x, y, z_rim_mid) [m], (3,).
        axis_std: standard error of the axis position, (2,) [m].
        cap_centre_in_hand: estimated cap centre (x, y) [m], (2,).
        turned: estimated knob rotation since the start [rad].
        pad_torque: torque the pads apply about the estimated axis [N m].
        common_mode: half the difference of the stick displacements, (u_L - u_R)/2 [m].
        cog_in_hand: the grasp-frame origin used for the QP (= ``axis_in_hand``).
        cog_offset, cog_offset_std: 0 (no COG re-grasp for a pinned knob) [m].
        mass: knob mass from the catalogue [kg].
        converged: the axis standard error is below 0.1 mm.
        fused: this step's frames were fused into the estimate. False on a step
            :class:`KnobGraspEstimator` does not fuse (a dropped or repeated frame,
            a pad read at another tick waiting for its pair): the estimate is then
            the last fused one, from before the last move, and
            :meth:`KnobTask.decide` holds instead of turning again from it. Right
            after a re-grasp this also keeps the turn from starting before the new
            grasp's first frame pair, from which it is measured.
    """

    t: float
    n_frames: int
    axis_in_hand: np.ndarray
    axis_std: np.ndarray
    cap_centre_in_hand: np.ndarray
    turned: float
    pad_torque: float
    common_mode: float
    cog_in_hand: np.ndarray
    cog_offset: float = 0.0
    cog_offset_std: float = 0.0
    mass: float = 0.0
    converged: bool = False
    fused: bool = True


class _StickLaw:
    """The planner's stick law F(u) of its pad on the rim at one grip (module doc)."""

    def __init__(self, pad: Any, obj: Any, normal_force: float):
        from ..sensor import PadSimulator

        sim = PadSimulator(pad)
        fr = sim.simulate(obj, obj.pose_on_pad("rim", offset=0.0), normal_force=normal_force)
        self.approach = float(fr.truth.approach)  # the pad model's indentation [m]
        p = np.sort(sim.last_field.pressure[sim.last_field.pressure > 0.0])
        self.k = pad.tangential_stiffness
        self.mu = float(obj.material.mu)
        self.a = sim.last_field.cell_area
        u_max = self.mu * float(p[-1]) / self.k
        self.u = np.linspace(0.0, u_max, 200)
        lim = self.k * self.u[:, None]
        self.f = self.a * np.minimum(lim, self.mu * p[None, :]).sum(axis=1)

    def displacement(self, force: float) -> float:
        """u [m] for a tangential force [N] (clipped at the sliding force)."""
        return math.copysign(float(np.interp(abs(force), self.f, self.u)), force)


class KnobAxisEstimator:
    """Least-squares estimate of the knob axis and angle (module doc, Eq. 1).

    Args:
        cap_radius: R [m].
        sigma_shear: standard deviation of a stick-displacement increment [m].
        sigma_midpoint: standard deviation of a pinch-midpoint increment [m].
        prior_std: prior standard deviation of the axis around the first cap centre [m].
    """

    def __init__(
        self,
        cap_radius: float,
        *,
        sigma_shear: float = 10e-6,
        sigma_midpoint: float = 3e-6,
        prior_std: float = 5e-3,
    ):
        self.radius = check_positive("cap_radius", cap_radius, "m")
        self.sigma_shear = check_positive("sigma_shear", sigma_shear, "m")
        self.sigma_midpoint = check_positive("sigma_midpoint", sigma_midpoint, "m")
        self.prior_std = check_positive("prior_std", prior_std, "m")
        self.reset()

    def reset(self) -> None:
        """Forget everything (a new trial)."""
        self.info = np.zeros((2, 2))
        self.vec = np.zeros(2)
        self.axis: np.ndarray | None = None
        self.turned = 0.0
        self.n = 0
        self.release()

    def release(self) -> None:
        """The fingers opened: the next contact starts a new stick segment."""
        self._prev: dict | None = None

    def update(
        self,
        pad_transforms: dict[str, np.ndarray],
        cops: dict[str, np.ndarray],
        u: dict[str, float],
        approach: float,
    ) -> dict:
        """Fuse one cycle.

        Args:
            pad_transforms: pad -> 4x4 pad-to-hand pose (``Pose.transform``) [m].
            cops: pad -> (2,) centre of pressure on the pad [m].
            u: pad -> stick displacement along the pad y axis [m] (pad relative to the
                rim, from the shear through the stick law).
            approach: pad indentation [m]: the pad is pressed in, so the rim contact
                point lies this far behind the undeformed pad surface (-z of the pad).

        Returns:
            The hand-plane geometry of this cycle: ``P`` (pad -> rim contact point),
            ``t`` (pad -> tangent), ``C`` (cap centre), ``ey`` (pinch axis) [m].
        """
        loc, pts, tang = {}, {}, {}
        for p in PADS:
            tf = np.asarray(pad_transforms[p], float)
            c = cops[p]
            loc[p] = np.array([float(c[0]), float(c[1]), -float(approach), 1.0])
            pts[p] = (tf @ loc[p])[:2]
            tt = tf[:2, 1]
            tang[p] = tt / np.linalg.norm(tt)
        d = pts["left"] - pts["right"]
        ey = d / np.linalg.norm(d)
        cap = 0.5 * (pts["left"] + pts["right"])
        obs = {"T": pad_transforms, "loc": loc, "P": pts, "t": tang, "u": dict(u), "C": cap}
        obs["ey"] = ey
        obs["m"] = float(cap @ ey)
        self.n += 1
        prev = self._prev
        self._prev = obs
        if self.axis is None:
            self.axis = np.array(cap, float)
            self.info = np.eye(2) / self.prior_std**2
            self.vec = self.info @ self.axis
        if prev is None:
            return obs
        ds, du = {}, {}
        for p in PADS:
            # motion of the pad material at the previous contact point (finger slide
            # along the pad normal has no tangential part)
            moved = (np.asarray(pad_transforms[p], float) @ prev["loc"][p])[:2]
            ds[p] = float(prev["t"][p] @ (moved - prev["P"][p]))
            du[p] = obs["u"][p] - prev["u"][p]
        # the pads' tangential motions sum to 2R δψ for any finite motion of the pinch
        # (δψ its yaw change; their tangents stay opposite, the translation cancels):
        # the first-order sum of ds (2R sin δψ, a chord) lost δψ³/6 a step, 0.026 deg
        # at 8 deg, 1.2 deg over a whole turn, and 0.3 deg at the default 4 deg
        dpsi = float(np.mean([_signed_angle(prev["t"][p], tang[p]) for p in PADS]))
        dth = -dpsi + (du["left"] + du["right"]) / (2.0 * self.radius)
        self.turned += dth
        if abs(dth) < 1e-5:
            return obs
        ws = 1.0 / self.sigma_shear**2
        for p in PADS:
            t = prev["t"][p]
            z = dth * float(t @ _s(prev["P"][p])) - (ds[p] - du[p])
            h = dth * (_ST @ t)
            self.info += ws * np.outer(h, h)
            self.vec += ws * h * z
        c_old = prev["C"]
        z = obs["m"] - float(c_old @ ey) - dth * float(_s(c_old) @ ey)
        h = -dth * (_ST @ ey)
        wm = 1.0 / self.sigma_midpoint**2
        self.info += wm * np.outer(h, h)
        self.vec += wm * h * z
        self.axis = np.linalg.solve(self.info, self.vec)
        return obs

    @property
    def axis_std(self) -> np.ndarray:
        """(2,) standard errors [m]."""
        if self.axis is None:
            return np.full(2, np.inf)
        return np.sqrt(np.diag(np.linalg.inv(self.info)))


class KnobTask(Task):
    """Knob turn (module doc).

    Args:
        object_name: ``"knob_eccentric"``.
        target: knob rotation to achieve from the start [rad] (sign = direction), in
            [-2π, 2π] (a value in degrees is refused).
        knob: the :class:`~tactile_grasp.objects.EccentricKnob` model the planner
            assumes (default: the catalogue knob); only R, τ_d and τ_f are used.
        tolerance: angle tolerance of success [rad], in (0, π/4).
        torque_margin: factor on the catalogue torque τ_d + τ_f in the task wrench set.
        grip_min, grip_max: normal force bounds per pad [N].
        step_angle: largest turning increment of :meth:`decide` [rad], in (0, π/2).
        stop_tolerance: :meth:`decide` releases within this of the target [rad], in
            (0, π/4) (the GraspPlanner path;
            :func:`~tactile_grasp.sim.knob_trial.run_trial`'s KnobPlanner loop stops
            within 0.05 deg, module docstring).

    Raises:
        InputError: a bad argument, or (named ``knob``) a turn the pinch's wrist cannot
            make: one that may re-grasp at the yaw limit on a knob whose re-grasp room
            (:func:`regrasp_room`, half a detent pitch) leaves a grasp nothing to turn
            with this ``step_angle`` (a knob with 1 detent a turn).
    """

    name = "knob"

    def __init__(
        self,
        object_name: str = "knob_eccentric",
        target: float = 0.5,
        *,
        knob: Any = None,
        tolerance: float = math.radians(1.0),
        torque_margin: float = 1.2,
        grip_min: float = 2.0,
        grip_max: float = 15.0,
        step_angle: float = math.radians(4.0),
        stop_tolerance: float = math.radians(0.2),
    ):
        check_name("object_name", object_name, KNOB_OBJECTS)
        super().__init__(object_name, PADS, grip_min=grip_min, grip_max=grip_max)
        from ..objects import EccentricKnob

        if knob is not None and not isinstance(knob, EccentricKnob):
            raise InputError("knob", knob, "an EccentricKnob (tactile_grasp.objects) or None")
        self.knob = EccentricKnob() if knob is None else knob
        # angles in rad: a value in degrees (target=90, step_angle=4) is refused
        self.target = check_range(
            "target",
            target,
            -2.0 * math.pi - 1e-9,  # a whole turn of detents, n x pitch, rounds past
            2.0 * math.pi + 1e-9,
            unit="rad, at most one turn (in degrees?)",
        )
        self.tolerance = check_range(
            "tolerance", tolerance, 0.0, math.pi / 4, inclusive=False, unit="rad (in degrees?)"
        )
        self.torque_margin = check_positive("torque_margin", torque_margin)
        self.step_angle = check_range(
            "step_angle", step_angle, 0.0, math.pi / 2, inclusive=False, unit="rad (in degrees?)"
        )
        self.stop_tolerance = check_range(
            "stop_tolerance",
            stop_tolerance,
            0.0,
            math.pi / 4,
            inclusive=False,
            unit="rad (in degrees?)",
        )
        self._check_turnable()

    def _check_turnable(self) -> None:
        """Refuse a turn the pinch's wrist cannot make: past ``one`` it may re-grasp at
        the yaw limit, and a grasp that does not finish turns at least ``gain`` (module
        doc: the yaw range less π, :data:`REGRASP_MARGIN`, :func:`regrasp_room` and a
        step). With 1 detent a turn, half a pitch of room left no gain: a whole turn
        re-grasped without end (the step limit) or ran the wrist out of its range."""
        lo, hi = _pinch_yaw_range()
        room = regrasp_room(self.knob)
        one = (hi - lo) - math.pi - 2.0 * REGRASP_MARGIN
        gain = (hi - lo) - math.pi - REGRASP_MARGIN - room - self.step_angle
        if abs(self.target) > one and gain <= 0.0:
            raise InputError(
                "knob",
                f"EccentricKnob(detents_per_rev={self.knob.detents_per_rev})",
                f"a knob the pinch can turn by target={self.target:.3f} rad: past "
                f"{one:.3f} rad it re-grasps before its wrist's yaw limit, and unloading "
                f"the pads may turn them on by half a detent pitch "
                f"({0.5 * self.knob.detent_pitch:.3f} rad), which leaves a grasp "
                f"{gain:.3f} rad to turn (yaw range {hi - lo:.3f} rad - pi - margin "
                f"{REGRASP_MARGIN} - regrasp_room {room:.3f} - step_angle "
                f"{self.step_angle:.3f}); more detents a turn, a smaller step_angle or "
                f"|target| <= {one:.3f} rad",
            )

    @property
    def max_torque(self) -> float:
        """Largest torque the grasp must hold: margin × (τ_d + τ_f) [N m]."""
        return self.torque_margin * self.knob.max_turning_torque

    def decide(self, context: Any) -> Any:
        """Turning policy for :class:`~tactile_grasp.planning.planner.GraspPlanner`.

        With a :class:`KnobEstimate` (from :class:`KnobGraspEstimator`): ``"release"``
        once the estimated rotation is within :attr:`stop_tolerance` of :attr:`target`, otherwise
        ``"turn"`` by at most :attr:`step_angle` about the estimated axis
        (:func:`turn_target`), keeping the planner's grip command. The probe / unload /
        re-place sequence before the turn is run by :func:`run_trial`.

        A turn the pinch gripper's wrist cannot finish in this grasp (:func:`must_regrasp`)
        gets ``"regrasp"`` before the wrist reaches its limit, its ``q_target`` the
        re-grasp pose: the wrist over the estimated cap centre, the yaw of
        :func:`regrasp_yaw`. The caller unloads the pads first
        (:meth:`KnobGraspEstimator.unload_target` until
        :meth:`KnobGraspEstimator.unloaded`, as :func:`run_trial` does), opens, moves there,
        closes and calls the planner's ``regrasp_done()``; the estimate carries over
        (:meth:`KnobGraspEstimator.keep_on_regrasp`). On a step whose frames were not
        fused (``estimate.fused`` False: a dropped or repeated frame, or a pad read at
        another tick than the other) the decision is ``"hold"`` without a target: the
        estimate is then the last one, from before the last turn, and a step from it
        would turn the same remainder again; right after a re-grasp, a turn before the
        new grasp's first fused pair would go unmeasured.
        """
        est = context.estimate
        if not isinstance(est, KnobEstimate) or not all(context.in_contact.values()):
            return None
        try:  # the planner's own Decision class (its isinstance check)
            from ..planning.planner import Decision as PlannerDecision
        except ImportError:  # pragma: no cover - planner absent
            from .base import Decision as PlannerDecision
        remaining = self.target - est.turned
        if not est.fused:
            # the last fused estimate, from before the last step's turn: a turn from it
            # turned that remainder twice (pads read at alternate ticks overshot a
            # 20 deg target by 6 deg and rocked about it for 32 steps), and right after
            # a re-grasp went unmeasured (a dropped frame there lost 2.75 deg)
            return PlannerDecision(
                "hold",
                "no frame pair fused on this step (the estimate predates the last turn)",
                data={"remaining": remaining},
            )
        if abs(remaining) <= self.stop_tolerance:
            return PlannerDecision("release", "target angle reached", data={"remaining": remaining})
        dth = math.copysign(min(abs(remaining), self.step_angle), remaining)
        q_next = turn_target(context.q, est, dth)
        hand = getattr(context, "hand", None)
        yaw_range = _pinch_yaw_range() if hand is None else wrist_yaw_range(hand)
        if must_regrasp(q_next[3], remaining, dth, yaw_range, regrasp_room(self.knob)):
            q_grasp = regrasp_pose(context.q, est, remaining, yaw_range)
            return PlannerDecision(
                "regrasp",
                f"the wrist nears its yaw limit with {math.degrees(remaining):.1f} deg to "
                "turn: unload, let go and grasp again at this yaw",
                q_target=q_grasp,
                data={"remaining": remaining, "yaw": float(q_grasp[3])},
            )
        return PlannerDecision(
            "turn",
            f"turn {math.degrees(dth):.2f} deg about the estimated axis",
            q_target=q_next,
            data={"dtheta": dth, "remaining": remaining},
        )

    def task_wrench_set(self, estimate: Any) -> np.ndarray:
        """±max_torque about the knob axis (-z of the hand) at the estimated axis.

        Returns:
            (2, 6) wrenches ``[force [N]; torque [N m]]`` on the knob about
            ``estimate.cog_in_hand`` (the estimated axis point).
        """
        tq = self.max_torque
        return np.array([[0, 0, 0, 0, 0, -tq], [0, 0, 0, 0, 0, tq]], float)


@dataclass(frozen=True)
class RimMeasurement:
    """What one frame says about a rim (line) contact (pad frame, SI units).

    Attributes:
        shear_force: (2,) summed tangential force the rim applies to the pad [N].
        normal_force: summed compressive normal force [N].
        centre_of_pressure: (2,) normal-force-weighted taxel centre [m].
        n_contact: taxels in the contact region [-].
        n_filled: invalid (NaN) taxels of the region filled from neighbours [-].
    """

    shear_force: np.ndarray
    normal_force: float
    centre_of_pressure: np.ndarray
    n_contact: int
    n_filled: int


def measure_rim(
    forces: np.ndarray,
    pitch: float,
    offset: np.ndarray | None = None,
    *,
    noise_std: float = 0.0,
    crosstalk: float = 0.0,
    min_valid_fraction: float = 0.5,
) -> RimMeasurement | None:
    """Shear, normal force and centre of pressure of a contact (fast path, ~50 µs).

    Steps: subtract the tare ``offset``; fill each invalid taxel with the mean of its
    valid 4-neighbours (unbiased for a linear field); the contact is the taxels with
    ``fn > max(3 noise_std, 0.05 max fn)``, grown by one taxel (crosstalk spill-over);
    sums over it are divided by ``1 + 4·crosstalk`` (linear nearest-neighbour
    crosstalk, exact away from the border).

    Args:
        forces: (rows, cols, 3) compensated frame forces [N] (NaN = invalid).
        pitch: taxel pitch [m].
        offset: (rows, cols, 3) tare offset [N] or None.
        noise_std: normal-force noise per taxel [N].
        crosstalk: crosstalk fraction [-].
        min_valid_fraction: fewer valid taxels: the frame is unusable (None).

    Returns:
        :class:`RimMeasurement`, or None without contact or with too few valid taxels.

    Raises:
        ShapeError: ``forces`` is no (rows, cols, 3) array, or ``offset`` has another
            shape.
        InputError: ``pitch`` is not a positive length.
    """
    if np.ndim(forces) != 3 or np.shape(forces)[-1] != 3:
        raise ShapeError("forces", np.shape(forces), "(rows, cols, 3)")
    if offset is not None and np.shape(offset) != np.shape(forces):
        raise ShapeError("offset", np.shape(offset), f"forces' shape {np.shape(forces)}")
    check_pitch("pitch", pitch)
    f = forces if offset is None else forces - offset
    bad = np.isnan(f).any(axis=-1)
    n_bad = int(bad.sum())
    if n_bad > (1.0 - min_valid_fraction) * bad.size:
        return None
    if n_bad:
        f = np.where(bad[..., None], 0.0, f)
        ok = (~bad).astype(float)
        acc = np.zeros_like(f)
        cnt = np.zeros(bad.shape)
        acc[1:] += f[:-1]
        acc[:-1] += f[1:]
        acc[:, 1:] += f[:, :-1]
        acc[:, :-1] += f[:, 1:]
        cnt[1:] += ok[:-1]
        cnt[:-1] += ok[1:]
        cnt[:, 1:] += ok[:, :-1]
        cnt[:, :-1] += ok[:, 1:]
        fill = acc / np.maximum(cnt, 1.0)[..., None]
        f = np.where(bad[..., None], fill, f)
    fn = f[..., 2]
    peak = float(fn.max())
    if peak <= 3.0 * noise_std or peak <= 0.0:
        return None
    core = fn > max(3.0 * noise_std, 0.05 * peak)
    region = core.copy()
    region[1:] |= core[:-1]
    region[:-1] |= core[1:]
    region[:, 1:] |= core[:, :-1]
    region[:, :-1] |= core[:, 1:]
    scale = 1.0 / (1.0 + 4.0 * crosstalk)
    sel = f[region]
    shear = sel[:, :2].sum(axis=0) * scale
    rows, cols = fn.shape
    w = np.where(core, fn, 0.0)
    tot = float(w.sum())
    xs = (np.arange(cols) - 0.5 * (cols - 1)) * pitch
    ys = (np.arange(rows) - 0.5 * (rows - 1)) * pitch
    cop = np.array([float(w.sum(axis=0) @ xs), float(w.sum(axis=1) @ ys)]) / tot
    return RimMeasurement(
        shear, float(sel[:, 2].sum()) * scale, cop, int(region.sum()), int((bad & region).sum())
    )


@dataclass
class _Meas:
    shear_y: float  # pad-frame y shear (object on pad) [N]
    normal: float  # [N]
    cop: np.ndarray  # (2,) [m]


def _check_estimate(estimate: Any) -> None:
    """``estimate`` is a :class:`KnobEstimate` (a planner step's, ``step.estimate``)."""
    if not isinstance(estimate, KnobEstimate):
        raise InputError(
            "estimate",
            f"<{type(estimate).__name__}>",
            "a KnobEstimate (the planner step's estimate, step.estimate)",
        )


def _rim_of(perception: Any) -> RimMeasurement | None:
    """:func:`measure_rim` on the forces a :class:`~tactile_grasp.perception.Perception`
    segmented (crosstalk taken out by :func:`~tactile_grasp.perception.perceive`;
    invalid taxels NaN again, to be filled), its contact threshold as 3 noise levels."""
    seg = perception.segmentation
    f = np.where(seg.valid_mask[..., None], seg.forces, np.nan)
    return measure_rim(f, seg.pitch, noise_std=float(seg.threshold) / 3.0)


def _fuse(estimator, task, shear_y, cops, poses, law, t):
    """Stick displacements from the shear, the estimator update, the estimate."""
    u = {p: law.displacement(-shear_y[p]) for p in PADS}
    geo = estimator.update(
        {p: poses[p].transform for p in PADS}, {p: cops[p] for p in PADS}, u, law.approach
    )
    a = estimator.axis
    torque = sum((-shear_y[p]) * float(geo["t"][p] @ _s(geo["P"][p] - a)) for p in PADS)
    z_mid = float(np.mean([poses[p].position[2] for p in PADS]))
    axis3 = np.array([a[0], a[1], z_mid])
    std = estimator.axis_std
    est = KnobEstimate(
        t=float(t),
        n_frames=estimator.n,
        axis_in_hand=axis3,
        axis_std=std,
        cap_centre_in_hand=geo["C"],
        turned=estimator.turned,
        pad_torque=float(torque),
        common_mode=0.5 * (u["left"] - u["right"]),
        cog_in_hand=axis3,
        mass=float(task.object.mass),
        converged=bool(np.max(std) < 1e-4),
    )
    return est, geo


class KnobGraspEstimator:
    """The knob axis estimator behind :class:`~tactile_grasp.planning.planner.GraspPlanner`'s
    estimator interface (``update(perceptions, pad_poses, t, *, stale, object_name,
    mu)`` and ``reset()``), so that ``GraspPlanner(hand, KnobTask(...),
    estimator=KnobGraspEstimator(task))`` runs the knob task's turning steps.

    It measures each pad's rim contact with :func:`measure_rim` on the forces its
    perception segmented (the sensor's crosstalk already taken out; invalid taxels
    filled; the pad-frame y shear, the normal force and the centre of pressure over
    the contact grown by one taxel), as :class:`KnobPlanner` does, and uses the stick
    law at the measured normal force (0.5 N bins, prepared on first use). The
    perception's contact summary sums the taxels above its contact threshold only: on
    the rim it read the normal force 4-5 % and the shear 9-10 % low, and the turn
    estimate drifted by 1 % of the turn under the default faults (4-5 deg over a whole
    turn). A cycle with a stale (dropped) frame is not fused; the last estimate is
    returned, ``fused`` False: :meth:`KnobTask.decide` holds on it and :meth:`unload_target` keeps
    ``q``, since its angle and torque predate the last move.

    Model: a two-finger pinch, its pads named ``"left"`` and ``"right"`` (the pinch
    gripper's), across the knob's rim; the stick law is that of the pads' elastomer.

    Args:
        task: the :class:`KnobTask` (rim radius, object).
        pad: the pads' preset or :class:`~tactile_grasp.sensor.TactilePad` (the stick
            law's layer; default the pinch gripper's ``fingertip_16x16``).
    """

    def __init__(self, task: KnobTask, pad: Any = "fingertip_16x16"):
        from ..objects import make_knob
        from ..sensor import get_pad

        if not isinstance(task, KnobTask):
            raise InputError("task", task, "a KnobTask")
        self.task = task
        self.pad = get_pad(pad)
        self.obj = make_knob(task.knob, 0.0)
        self.estimator = KnobAxisEstimator(task.knob.cap_radius)
        self._laws: dict[float, _StickLaw] = {}
        self.last: KnobEstimate | None = None
        self._normal_force = float(task.grip_min)
        #: the direction the pads unload the knob in, set by the first unloading step
        #: of a grasp (:meth:`unload_target`), None before it
        self._unload_dir: float | None = None

    def reset(self) -> None:
        """Forget everything (a new grasp sequence), the last fused normal force too."""
        self.estimator.reset()
        self.last = None
        self._normal_force = float(self.task.grip_min)
        self._unload_dir = None

    def release(self) -> None:
        """The fingers opened (the next contact starts a new stick segment)."""
        self.estimator.release()
        self._unload_dir = None

    def _unload_direction(self, estimate: KnobEstimate) -> float:
        """The direction the pads unload the knob in [rad, its sign]: the one set by
        this grasp's first unloading step, else the turn's (the sign of the task's
        target less ``estimate.turned``) or, when the pads still push the knob the
        way of the turn, back: it follows them down its detent, and let go with a
        small torque the way of the turn it settled back by it, unseen (0.09-0.11 deg
        a let-go on the catalogue knob: the same as the trial loop,
        :func:`~tactile_grasp.sim.knob_trial.run_trial`)."""
        if self._unload_dir is not None:
            return self._unload_dir
        return unload_direction(estimate.pad_torque, self.task.target - estimate.turned)

    def keep_on_regrasp(self) -> None:
        """A re-grasp (:meth:`GraspPlanner.regrasp_done
        <tactile_grasp.planning.planner.GraspPlanner.regrasp_done>`): the knob's axis
        and angle stay true, so they carry over; the next contact starts a new stick
        segment (:meth:`release`). ``reset()`` would forget the angle turned so far
        and turn the whole target again."""
        self.release()

    def unload_target(self, q: np.ndarray, estimate: KnobEstimate) -> np.ndarray:
        """Joint target of one unloading step before a re-grasp: the pinch turned
        about the estimated axis by :func:`unload_angle` (the stick law at the last
        fused normal force; the unloading's direction, set by the grasp's first such
        step: the turn's, the sign of the task's target less ``estimate.turned``, or
        back where the pads push the knob the way of the turn, :meth:`_unload_direction`).
        Repeat until :meth:`unloaded` (a few steps), then let
        go. An estimate of a step without fused frames (``estimate.fused`` False)
        gives ``q`` itself: its torque predates the last unloading step, and that
        step taken again overshot (pads read at alternate ticks rocked the torque
        between +-20 mN m for 20 steps and let go loaded)."""
        _check_estimate(estimate)
        # the pinch gripper's joints: wrist x, y, z, yaw, pitch, roll, two fingers
        q = as_array("q", q, (8,))
        if not estimate.fused:
            return np.array(q, float)
        law = self._law(self._normal_force)
        self._unload_dir = self._unload_direction(estimate)
        dth = unload_angle(
            estimate.pad_torque, law, self.task.knob.cap_radius, self.task.knob, self._unload_dir
        )
        return _rotate_about(np.asarray(q, float), estimate.axis_in_hand[:2], dth)

    def unloaded(self, estimate: KnobEstimate) -> bool:
        """Whether the pads may let go (:func:`unloaded` with the unloading's
        direction: the turn's, the sign of the task's target less
        ``estimate.turned``, or back where the pads unload the knob by turning back,
        as the first :meth:`unload_target` of the grasp set it)."""
        _check_estimate(estimate)
        return unloaded(estimate.pad_torque, self._unload_direction(estimate))

    def _law(self, normal_force: float) -> _StickLaw:
        key = max(round(normal_force / 0.5) * 0.5, 0.5)
        if key not in self._laws:
            self._laws[key] = _StickLaw(self.pad, self.obj, key)
        return self._laws[key]

    def update(self, perceptions, pad_poses, t, *, stale=None, object_name=None, mu=None):
        """Fuse one planner step; returns a :class:`KnobEstimate`.

        Raises:
            InputError: ``perceptions`` without the pinch's pads (a hand whose pads
                have other names: the estimate would never start, without a word).
        """
        missing = [p for p in PADS if p not in perceptions]
        if missing:
            raise InputError(
                "perceptions",
                sorted(perceptions),
                f"the knob pinch's pads {list(PADS)} (KnobGraspEstimator models a "
                f"two-finger pinch; no {missing})",
            )
        stale = stale or {}
        ok = all(
            perceptions.get(p) is not None and perceptions[p].contact is not None for p in PADS
        )
        if not ok or any(stale.get(p, False) for p in PADS):
            return self._held(t)
        ms = {p: _rim_of(perceptions[p]) for p in PADS}
        if any(m is None for m in ms.values()):  # too few valid taxels: not fused
            return self._held(t)
        self._normal_force = float(np.mean([m.normal_force for m in ms.values()]))
        law = self._law(self._normal_force)
        est, _ = _fuse(
            self.estimator,
            self.task,
            {p: float(ms[p].shear_force[1]) for p in PADS},
            {p: ms[p].centre_of_pressure for p in PADS},
            pad_poses,
            law,
            t,
        )
        self.last = est
        return est

    def _held(self, t: float) -> KnobEstimate:
        """The estimate of a cycle that is not fused: the last one, or an empty one
        before any; ``fused`` False."""
        if self.last is None:
            z = np.zeros(3)
            return KnobEstimate(
                float(t),
                0,
                z,
                np.full(2, np.inf),
                z[:2],
                0.0,
                0.0,
                0.0,
                z,
                mass=float(self.task.object.mass),
                fused=False,
            )
        return replace(self.last, fused=False)


def turn_target(q: np.ndarray, estimate: KnobEstimate, dtheta: float, correct: bool = True):
    """Joint target turning the pinch by knob angle ``dtheta`` [rad] about the estimated axis.

    With ``correct``, the wrist also moves along the palm x axis by the measured
    common-mode stick displacement (cancelling the constraint force a wrong centre
    builds up) and along the pinch axis by half the finger asymmetry (re-centring).

    Args:
        q: current pinch-gripper configuration (8,) [m, rad].
        estimate: the :class:`KnobEstimate`.
        dtheta: knob angle increment [rad] (about the knob axis, -z of the hand).
        correct: apply the two corrections.
    """
    qt = _rotate_about(np.asarray(q, float), estimate.axis_in_hand[:2], dtheta)
    if correct:
        ex = np.array([math.cos(qt[3]), math.sin(qt[3])])
        ey = np.array([-math.sin(qt[3]), math.cos(qt[3])])
        qt[:2] += estimate.common_mode * ex
        qt[:2] += 0.5 * (float(q[6]) - float(q[7])) * ey
    return qt


#: The pads' stick lets the wrist lead the knob by a few degrees [rad]: a grasp whose
#: turn would end within this of the wrist's yaw limit cannot finish it.
END_SLACK = 0.03
#: A re-grasp's yaw keeps this far inside the wrist's limits [rad].
REGRASP_MARGIN = 0.05


#: The pads count as unloaded below this torque about the axis [N m], pushing the
#: way the knob last turned (:func:`unloaded`): the knob then keeps its angle when let
#: go (the catalogue knob's friction torque is 0.02 N m).
UNLOADED_TORQUE = 2.5e-3


def unloaded(pad_torque: float, direction: float) -> bool:
    """Whether the pads may let go: the knob then keeps its angle.

    ``0 <= sign(direction) pad_torque < UNLOADED_TORQUE`` [N m], ``direction`` the
    sign of the knob's last turn [rad]. While the knob turns, the pads' torque is
    ``τ_d sin(nθ) + sign τ_f`` (detent and bearing friction); a knob past a detent's
    crest that the detent pulls on is held back by the pads, and there their torque
    passes through 0 at the edge of the friction band: let go with a braking torque
    (``sign(direction) pad_torque < 0``, however small), the knob falls into the
    next detent, unseen (13 deg of a 30 deg pitch). A torque the way of the turn
    leaves the knob within its friction band (``|τ_d sin(nθ)| <= τ_f``).
    """
    s = 1.0 if direction >= 0.0 else -1.0
    return 0.0 <= s * float(pad_torque) < UNLOADED_TORQUE


def unload_direction(pad_torque: float, turn_direction: float) -> float:
    """The direction the pads unload the knob in, ±1, at the first unloading step.

    The turn's (the sign of ``turn_direction`` [rad]), unless the pads still push the
    knob that way (their torque ``pad_torque`` [N m] beyond :func:`unloaded`'s band):
    then back, as unloading turns the pinch back and the knob follows it down its
    detent. Let go with a small torque the way of the turn there, the knob settled back
    by it, unseen (0.09-0.12 deg a let-go on the catalogue knob); with a small one the
    way it last moved it keeps its angle. Kept for the rest of the unloading.
    """
    d = 1.0 if turn_direction >= 0.0 else -1.0
    if not unloaded(pad_torque, d) and pad_torque * d > 0.0:
        return -d
    return d


def unload_angle(
    pad_torque: float, law: Any, radius: float, knob: Any, direction: float = 0.0
) -> float:
    """The knob-angle step that takes most of the pads' torque off the knob [rad].

    The knob follows the fingers back, so the pads' torsional stick stiffness
    ``k_rot = 2 (F/u) R^2`` (both pads' initial stick stiffness ``F/u`` of the stick
    law, lever arm R) acts in series with the detent's ``τ_d n`` (with ``τ_d > τ_f``;
    a weaker detent leaves the knob where it is, the pads alone); 0.6 of the step
    that would take ``pad_torque`` [N m] to ``sign(direction) UNLOADED_TORQUE / 2``
    (the middle of :func:`unloaded`'s band; 0 for ``direction = 0``), so that it does
    not overshoot.

    Args:
        pad_torque: the estimate's ``pad_torque`` [N m].
        law: the pads' stick law at the grip (``KnobPlanner.law(grip)``).
        radius: the cap radius R [m].
        knob: the :class:`~tactile_grasp.objects.EccentricKnob` model.
        direction: the sign of the knob's last turn [rad] (0: unload to 0).
    """
    k_rot = 2.0 * law.f[1] / law.u[1] * radius**2
    comp = 1.0 / k_rot
    if knob.detent_torque > knob.friction_torque:
        # a detent no stronger than the bearing friction never pulls the knob after
        # the fingers: only the pads give (a 1e-6 N m/rad floor sent the wrist of a
        # knob without detents 12,000 rad away)
        comp += 1.0 / (knob.detent_torque * knob.detents_per_rev)
    aim = math.copysign(0.5 * UNLOADED_TORQUE, direction) if direction != 0.0 else 0.0
    return -0.6 * (pad_torque - aim) * comp


def regrasp_room(knob: Any) -> float:
    """How far before the wrist's yaw limit a grasp that cannot finish its turn lets go
    [rad]: unloading the pads may turn them on by up to half a detent pitch (where the
    detent pulls the knob on), and :data:`REGRASP_MARGIN` more."""
    return 0.5 * float(knob.detent_pitch) + REGRASP_MARGIN


def must_regrasp(
    yaw_next: float, remaining: float, dtheta: float, yaw_range: tuple[float, float], room: float
) -> bool:
    """Whether a turn has to let go and grasp again before its next step.

    True when the rest of the turn would take the wrist's yaw past the limit ahead
    of it (the yaw falls by the knob angle, :func:`_rotate_about`; within
    :data:`END_SLACK`) and the next step, to yaw ``yaw_next`` [rad], would come
    within ``room`` [rad] (:func:`regrasp_room`) of that limit. A turn that fits its
    grasp never lets go, and the limit behind a turn does not count (a re-grasp may
    start next to it).

    Args:
        yaw_next: the wrist yaw of the next step's target [rad].
        remaining: knob angle still to turn before that step [rad].
        dtheta: that step's knob angle [rad].
        yaw_range: the wrist yaw's (lower, upper) limits [rad].
        room: see above [rad].
    """
    lo, hi = yaw_range
    end_yaw = yaw_next - (remaining - dtheta)
    if remaining > 0.0:  # the yaw falls: only the lower limit is ahead
        return yaw_next < lo + room and end_yaw < lo + END_SLACK
    return yaw_next > hi - room and end_yaw > hi - END_SLACK


def regrasp_yaw(psi: float, remaining: float, yaw_range: tuple[float, float]) -> float:
    """The yaw of a re-grasp for a turn of ``remaining`` [rad] still to go.

    ``psi`` [rad] is the yaw that puts the pinch axis across ``C - A`` (equal lever
    arms); the pinch is symmetric, so ``psi + k π`` are as good. The first of
    ``psi, psi - π, psi + π, ...`` with which the whole rest fits within the range
    (:data:`REGRASP_MARGIN` inside it); when none does, the one that leaves the most
    of the range for the turn (the wrist's yaw falls as the knob angle rises), and
    the turn goes on with another re-grasp.
    """
    lo, hi = yaw_range[0] + REGRASP_MARGIN, yaw_range[1] - REGRASP_MARGIN
    for k in (0, -1, 1, -2, 2):
        v = psi + k * math.pi
        if lo + max(0.0, remaining) <= v <= hi - max(0.0, -remaining):
            return v
    vs = [psi + k * math.pi for k in range(-3, 4) if lo <= psi + k * math.pi <= hi]
    return max(vs) if remaining > 0.0 else min(vs)


def regrasp_pose(
    q: np.ndarray, estimate: KnobEstimate, remaining: float, yaw_range: tuple[float, float]
) -> np.ndarray:
    """Joint target of a re-grasp: the wrist over the estimated cap centre C, its yaw
    the :func:`regrasp_yaw` of the one that puts the pinch axis across ``C - A``
    (equal lever arms about the estimated axis A); the other joints as in ``q``."""
    d = estimate.cap_centre_in_hand - estimate.axis_in_hand[:2]
    out = np.array(q, float)
    out[:2] = estimate.cap_centre_in_hand
    out[3] = regrasp_yaw(math.atan2(d[1], d[0]), remaining, yaw_range)
    return out


def wrist_yaw_range(hand: Any) -> tuple[float, float]:
    """The pinch wrist's yaw limits (joint 3) of ``hand`` [rad]."""
    return float(hand.lower_limits[3]), float(hand.upper_limits[3])


@functools.lru_cache(maxsize=1)
def _pinch_yaw_range() -> tuple[float, float]:
    """The pinch gripper's wrist yaw limits [rad] (its URDF; loaded once: 46 ms)."""
    from ..hand import Hand

    return wrist_yaw_range(Hand.load("pinch_gripper"))


@dataclass
class KnobPlanner:
    """One perceive → estimate → QP cycle per call of :meth:`cycle` (module doc).

    Args:
        task: the :class:`KnobTask`.
        calibrations: pad -> sensor calibration (temperature/offset compensation).
        safety_factor: grip command over the QP's required normal force.
        crosstalk: sensor crosstalk fraction divided out of the shear sums.

    ``cycle_times`` holds the wall time of the last :data:`CYCLE_TIMES_KEPT` cycles [s].
    """

    task: KnobTask
    calibrations: dict = field(default_factory=dict)
    safety_factor: float = 1.4
    crosstalk: float = 0.0

    def __post_init__(self) -> None:
        from ..hand import Hand
        from ..objects import make_knob

        self.hand = Hand.load("pinch_gripper")
        self.pad = self.hand.pad(PADS[0]).preset
        from ..sensor import get_pad

        self.pad = get_pad(self.pad)
        #: normal-force noise of one default-preset reading [N] (the frame checks)
        self._reading_sd = reading_noise(self.pad)
        self.obj = make_knob(self.task.knob, 0.0)
        self.radius = self.task.knob.cap_radius
        self.estimator = KnobAxisEstimator(self.radius)
        self._laws: dict[float, _StickLaw] = {}
        self._qp: ContactForceQP | None = None
        self.tares: dict[str, Any] = {}
        self._last: dict[str, _Meas] = {}
        self.cycle_times: deque[float] = deque(maxlen=CYCLE_TIMES_KEPT)
        self.grip = 6.0

    def set_grip(self, grip: float) -> None:
        """Command a grip force per pad [N] (its stick law is prepared here)."""
        self.grip = check_positive("grip", grip, "N")
        self.law(self.grip)

    def law(self, grip: float) -> _StickLaw:
        key = round(grip / 0.1) * 0.1
        if key not in self._laws:
            self._laws[key] = _StickLaw(self.pad, self.obj, key)
        return self._laws[key]

    def set_tare(self, frames: list[dict]) -> None:
        """Tare the pads from unloaded frames (list of pad -> frame)."""
        from ..estimation.measure import Tare

        for p in PADS:
            fr = [self._comp(p, f[p]) for f in frames if f.get(p) is not None]
            if len(fr) >= 2:
                self.tares[p] = Tare.from_frames(fr)

    def _comp(self, p: str, frame: Any) -> Any:
        cal = self.calibrations.get(p)
        return cal.compensate(frame) if cal is not None else frame

    # ------------------------------------------------------------------ cycle
    def cycle(self, frames: dict, q: np.ndarray, t: float) -> tuple[KnobEstimate, Any, float]:
        """Perceive both pads, update the estimate, solve the QP.

        Returns:
            (estimate, force solution or None, required normal force per pad [N]).
        """
        t0 = time.perf_counter()
        q = self.hand.check_q_limits(q)
        meas: dict[str, _Meas] = {}
        lost = []
        self.stale = False
        for p in PADS:
            fr = frames.get(p)
            if fr is None:  # dropped frame: nothing is fused this cycle (the loop holds)
                self.stale = True
                continue
            check_frame_type(f"frames[{p!r}]", fr)
            comp = self._comp(p, fr).forces
            # as GraspPlanner.step: a frame in mN or with fn's sign flipped is an error
            check_reading(f"frames[{p!r}]", comp, self.pad, self._reading_sd)
            tare = self.tares.get(p)
            m = measure_rim(
                comp,
                self.pad.pitch,
                None if tare is None else tare.offset,
                noise_std=0.0 if tare is None else float(tare.noise_std[2]),
                crosstalk=self.crosstalk,
            )
            if m is None or m.normal_force < 0.3 * self.task.grip_min:
                lost.append(p)
                continue
            meas[p] = _Meas(float(m.shear_force[1]), float(m.normal_force), m.centre_of_pressure)
        self._last.update(meas)
        if lost or self.stale:
            self.cycle_times.append(time.perf_counter() - t0)
            return None, None, math.nan
        law = self.law(self.grip)  # built by set_grip, outside the timed cycle
        poses = self.hand.pad_poses(q)
        est, geo = _fuse(
            self.estimator,
            self.task,
            {p: meas[p].shear_y for p in PADS},
            {p: meas[p].cop for p in PADS},
            poses,
            law,
            t,
        )
        pts, ey, axis3, z_mid = geo["P"], geo["ey"], est.axis_in_hand, float(est.axis_in_hand[2])
        # QP: two soft contacts about the estimated axis
        contacts = []
        for p, sgn in (("left", 1.0), ("right", -1.0)):
            pos = np.array([pts[p][0], pts[p][1], z_mid]) - axis3
            n = np.array([-sgn * ey[0], -sgn * ey[1], 0.0])
            contacts.append(patch_contact(pos, n, self.task.mu, 1.2e-4))
        if self._qp is None:
            self._qp = ContactForceQP(
                contacts, f_min=self.task.grip_min, f_max=self.task.grip_max, n_edges=8
            )
        else:
            self._qp.update_contacts(contacts)
        worst, req = None, -math.inf
        for wr in self.task.task_wrench_set(est):
            sol = self._qp.solve(wr)
            if not sol.ok:
                worst, req = sol, math.nan
                break
            r = float(np.max(sol.normal_forces))
            if r > req:
                worst, req = sol, r
        self.cycle_times.append(time.perf_counter() - t0)
        return est, worst, req


# ============================================================================== trial


def _rotate_about(q: np.ndarray, centre: np.ndarray, dtheta: float) -> np.ndarray:
    """Wrist target turning the hand by knob angle ``dtheta`` (about -z) about ``centre``."""
    out = q.copy()
    dpsi = -dtheta
    c, s = math.cos(dpsi), math.sin(dpsi)
    r = q[:2] - centre
    out[:2] = centre + np.array([c * r[0] - s * r[1], s * r[0] + c * r[1]])
    out[3] = q[3] + dpsi
    return out
