"""GraspPlanner: the Python planning API of the closed loop.

One call, :meth:`GraspPlanner.step`, runs a whole perceive → estimate → QP cycle on
the latest tactile frames and returns a frozen :class:`PlanStep`:

1. **detect** — the tactile detector (``Detector.pretrained()``, loaded lazily) names
   the object on the first contact and after each re-grasp, and names it again once
   the object is lifted (:meth:`~GraspPlanner.begin_estimate`), from the detections
   of the first ``name_frames`` steps that hold a contact, their scores summed per
   class; once lifted, each step's detector frame is the mean of the pad's latest
   ``k`` frames since the lift, ``k`` the count that brings the pad's calibrated white
   noise down to the detector's training noise (1 at the ``default`` preset: the frame
   itself; 6 at the ``harsh`` preset's 5 %, where single frames named the hex key the
   screwdriver; :meth:`GraspPlanner._lifted_mean`). The detector was trained on frames of a
   loaded contact, a pinched tool hanging in the grasp with its weight's shear and torsion on the pads; the frames
   read while a support still carries the weight lack them, so the lifted name
   replaces the contact's (:attr:`~GraspPlanner.name_source`). In 20 tool trials per
   tool with the ``default`` sensor faults (``run_trials(seed=0)``'s seeds) the
   contact frames named the screwdriver the knob in 41 of 43 grasps and none right,
   one lifted step 43 of 43 right; over the three tools 85 against 133 of 137 grasps.
   The re-grasps near the COG, where the torsion is small, are the hard ones: one
   lifted step named 91 of 103 Torx-key grasps right in the first 40 of those trials
   (default faults), the vote of 5 steps 101 (10 steps: 101; hex key and screwdriver
   93 / 93 and 83 / 83 with 5).
   The friction coefficient is the task's while the name agrees with the task's
   object; a name that disagrees (a wrong guess by either) takes the smaller of the
   task's and the named object's catalogue value, the side that does not let the grip
   fall short. The vector-array pipeline
   (:func:`~tactile_grasp.perception.perceive`) summarises every pad's contact patch
   (centroid, principal axis, area, normal, force, torsion) on every cycle. Frames
   are first temperature-compensated with the pads' calibrations when given. A
   dropped frame (``None``) reuses that pad's last perception, marked stale; so does
   a frame without a single valid (finite) taxel, a sensor or driver fault (all NaN)
   that says nothing about the contact, and the step's reason names it.
2. **estimate** — the estimation package's hand-frame
   :class:`~tactile_grasp.estimation.hand_frame.LeverArmEstimator` (or any object with
   ``update`` and ``reset``) fuses the patches into a
   :class:`~tactile_grasp.estimation.hand_frame.GraspEstimate`: the mass (the task's
   prior fused with the measured load), the tool axis from the patches' principal
   axes, and the COG offset along that axis from the lever arm ``torsion / load``.
3. **QP** — the task's contacts (soft fingers, ``gamma = (3 pi/16) mu a``) and its task
   wrench set go through the warm-started :class:`~tactile_grasp.grasp.ContactForceQP`
   (friction pyramids, torsion limits, normal-force bounds); the worst wrench sets the
   grip force needed, which is multiplied by a safety factor; the contact wrenches
   map to joint torques ``tau = sum J_i^T w_i`` (the map of :meth:`Hand.joint_torques`,
   at the contact points, with the Jacobians kept while ``q`` does not change).
4. **check** — force closure and Ferrari–Canny ε (recomputed when the contacts move,
   cached otherwise), friction and torsion margins, torque-limit ratio.
5. **decide** — the task may choose the action (:meth:`~tactile_grasp.tasks.base.Task.decide`);
   otherwise the default policy: ``abort`` when the contact is lost (drop) or no
   admissible grip exists and no re-grasp can help; ``squeeze`` on slip (grip x
   ``slip_squeeze``) or while the QP has no admissible forces yet (grip doubled per
   cycle up to the limit: the patch, hence the torsion limit, grows with it); ``regrasp``
   (fingertip placement toward the estimated COG with the casadi/IPOPT
   :class:`~tactile_grasp.planning.placement.PlacementOptimizer`, IK as a fallback)
   when the estimate puts the grasp farther than ``recentre_tolerance`` from the COG
   (converged, or decisive: ``regrasp_confidence`` errors beyond the tolerance, the
   error being the standard error and ``DECISIVE_BIAS`` together, and at most half the
   offset) or the grip it needs exceeds the limit; ``hold`` otherwise.

Frames: everything is in the hand base frame; the grasp analysis uses the base
frame's axes with the origin at the estimated COG (:mod:`tactile_grasp.tasks.base`).

Assumptions: quasi-static grasps (the load on the fingers balances gravity and the
external disturbance); the hand knows gravity in its base frame; two-pad pinch of a
bar-like object for the built-in estimator (the COG lies on the bar axis; its
offset across the axis along the pinch axis has no lever arm about that axis and is
not observed); one Coulomb friction coefficient per object.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from .._arrays import cross3 as _cross3
from .._arrays import frozen as _frozen
from .._checks import (
    MAX_OBJECT_DISTANCE,
    as_array,
    as_finite_float,
    check_gravity,
    check_int,
    check_name,
    check_nonnegative,
    check_positive,
    check_range,
)
from ..contact.friction import check_n_edges
from ..estimation.hand_frame import DEFAULT_GRAVITY_IN_HAND, GraspEstimate, LeverArmEstimator
from ..exceptions import (
    CheckpointError,
    InputError,
    NegativeValueError,
    OptionalDependencyError,
    ShapeError,
    SolverError,
    UnknownNameError,
)
from ..sensor.frame import (
    ReadingLog,
    check_frame_type,
    check_reading,
    clipped_taxels,
    reading_noise,
)

__all__ = [
    "ACTIONS",
    "Decision",
    "DecisionContext",
    "GraspEstimate",
    "LeverArmEstimator",
    "StabilityCheck",
    "PlanTargets",
    "PlanStep",
    "GraspPlanner",
    "DEFAULT_GRAVITY_IN_HAND",
]

#: The hand-frame estimate's error that no number of frames of one grasp removes and
#: its standard error leaves out [m] (calibration residue and crosstalk, the grip
#: changing, an L-key's off-axis COG; the dead taxels' fills are in the standard error
#: now): near the COG the hex and Torx keys' estimates sat 0.4-0.8 mm off on average
#: whatever the frame count (default faults), the screwdriver's 0.25 mm. A decisive
#: estimate (:meth:`GraspPlanner._decisive`) counts it with its standard error.
DECISIVE_BIAS = 0.5e-3

#: Frames a custom estimator without a ``min_frames`` attribute is taken to need before
#: its estimate may settle an abort or decide a re-grasp [-].
DEFAULT_MIN_FRAMES = 10

#: A decisive estimate's error (standard error and ``DECISIVE_BIAS``) is at most this
#: share of its offset [-]: the move it asks for is expected to at least halve the
#: offset (an estimate -60 +- 35 mm waits for more frames).
DECISIVE_MAX_RELATIVE = 0.5

#: pad preset -> (the shipped detector, "") or (None, why it could not be loaded)
_PRETRAINED: dict[str, tuple[Any, str]] = {}


#: Every action a planner step can return.
ACTIONS = (
    "hold",  # keep the grasp, grip force from the QP
    "squeeze",  # raise the grip force (slip or too little margin)
    "regrasp",  # move the fingertips to new targets (placement toward the COG)
    "recentre",  # move a single pad over the target (button)
    "press",  # push along the pad normal (button)
    "turn",  # rotate the grasp about an axis (knob)
    "lift",  # lift the object (tool, after the first squeeze)
    "release",  # open: the task is done
    "abort",  # give up with a reason (infeasible, dropped, out of re-grasps)
)


# ============================================================================ task hooks


@dataclass(frozen=True)
class DecisionContext:
    """What :meth:`Task.decide` sees on one planner step (all SI, grasp frame).

    Attributes:
        t: time [s].
        step: index of this planner step (0 first).
        q: current hand configuration [rad or m].
        estimate: the planner's current object estimate (:class:`GraspEstimate`).
        contacts: contacts used in the QP (may be empty without contact).
        forces: the :class:`~tactile_grasp.grasp.ForceSolution` of the worst task
            wrench (None without contacts).
        grip_required: normal force per pad the QP needs [N] (NaN when infeasible).
        grip_command: the grip force the default policy would command [N].
        quality: the planner's :class:`StabilityCheck`
            checks (closure, ε, margins, torque limits).
        regrasps: re-grasps already executed.
        slipping: the planner detected slip on this step.
        in_contact: pad name -> whether that pad touches the object.
        default_action: the action the default policy chose.
        default_reason: its reason.
        hand: the planner's :class:`~tactile_grasp.hand.Hand` (its joint limits).
    """

    t: float
    step: int
    q: np.ndarray
    estimate: Any
    contacts: tuple
    forces: Any
    grip_required: float
    grip_command: float
    quality: Any
    regrasps: int
    slipping: bool
    in_contact: Mapping[str, bool]
    default_action: str
    default_reason: str
    hand: Any = None


@dataclass(frozen=True)
class Decision:
    """A task's answer to :meth:`Task.decide`.

    Attributes:
        action: one of :data:`ACTIONS`.
        reason: a short human-readable reason (shown in the trial log).
        grip_force: grip/press force command per pad [N], >= 0 and at most the
            task's ``grip_max`` (the planner refuses more) (None: keep the default).
        q_target: joint target [rad or m], (nq,) of the planner's hand (None: none).
        pad_targets: pad name (of the planner's hand) -> target position of the pad
            origin, hand base frame [m], (3,) (None: none).
        data: task-specific numbers (kept in ``PlanStep.targets.data``).
    """

    action: str
    reason: str = ""
    grip_force: float | None = None
    q_target: np.ndarray | None = None
    pad_targets: Mapping[str, np.ndarray] | None = None
    data: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_name("action", self.action, ACTIONS)
        if self.grip_force is not None:  # a number in N (its upper bound: the planner's)
            object.__setattr__(
                self, "grip_force", check_nonnegative("Decision.grip_force", self.grip_force, "N")
            )


# ============================================================================ estimate


def _same_contacts(old, new, tol: float) -> bool:
    """Whether two contact tuples agree within ``tol`` [m] (and 1 % on gamma)."""
    if len(old) != len(new):
        return False
    for a, b in zip(old, new):
        if a.model != b.model or abs(a.mu - b.mu) > 1e-12:
            return False
        if (
            np.max(np.abs(a.position - b.position)) > tol
            or np.max(np.abs(a.normal - b.normal)) > 1e-3
        ):
            return False
        ga, gb = a.torsion_coefficient or 0.0, b.torsion_coefficient or 0.0
        if abs(ga - gb) > 0.01 * max(ga, gb):
            return False
    return True


#: The force-closure / epsilon check is kept while each contact's torsion coefficient
#: stays within this fraction of the checked one [-]: the patch follows the grip, and a
#: pinch's epsilon, bound by its torsion, with it (a knob pinch checked at the 12 N it
#: closed with read 23-38 % high at the 3 N the planner then commanded); the patch's
#: own noise on a small key's contact, a taxel more or less, stays mostly below it.
_QUALITY_GAMMA_TOLERANCE = 0.1


class _QualityCheck(NamedTuple):
    """The last force-closure / epsilon check and what it was made for."""

    key: np.ndarray  # contact positions about the origin, then scaled normals
    closure: bool
    epsilon: float
    step: int  # the planner step it was made on
    gamma: np.ndarray  # the contacts' torsion coefficients [m]
    mus: tuple  # the contacts' friction coefficients


def _grasp_residual(old: np.ndarray, new: np.ndarray) -> float:
    """Largest coordinate difference [m] between two grasp keys (rows: contact
    positions about the torque origin, then scaled normals), as they are or after the
    proper rotation about the origin that best maps ``new`` onto ``old`` (Kabsch: least
    squares over all rows), whichever is smaller (a grasp that does not turn is
    compared as before).

    Force closure and the Ferrari-Canny ε are those of the wrench set, and a rotation R
    of every contact about the torque origin maps each primitive wrench (f, τ) to
    (R f, R τ), an isometry of wrench space: neither changes. The planner checks the
    grasp again when this residual, not the raw difference, passes its refresh
    distance, so a pinch turning a knob reuses the check it made a few degrees back.
    """
    h = new.T @ old
    u, _, vt = np.linalg.svd(h)
    d = 1.0 if np.linalg.det(vt.T @ u.T) >= 0.0 else -1.0
    r = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    return float(min(np.max(np.abs(new - old)), np.max(np.abs(new @ r.T - old))))


# ============================================================================ results


@dataclass(frozen=True)
class StabilityCheck:
    """Stability of the current grasp (step 4).

    Attributes:
        qp_ok: the contact-force QP found admissible forces for every task wrench
            within the normal-force limits.
        force_closure: the contacts are in force closure (soft fingers).
        epsilon: Ferrari–Canny ε (dimensionless, torques over ``torque_scale``) of
            the normal-bound primitive set (soft torsion needs normal force: the force
            QP's contact model), 0 out of closure.
        min_friction_margin: smallest pyramid margin over contacts and wrenches [N].
        min_torsion_margin: smallest ``gamma f_n - |M|`` [N m].
        torque_ratio: largest ``|tau_j| / tau_max,j`` over the joints [-].
        torque_ok: ``torque_ratio <= 1``.
        grip_required: largest normal force per pad of the QP's solution [N] (NaN if
            none): the least grip with ``objective="min_norm"``, the budget's
            ``grip_max`` with ``"max_margin"``.
        binding: the binding constraints when the QP is infeasible.
    """

    qp_ok: bool
    force_closure: bool
    epsilon: float
    min_friction_margin: float
    min_torsion_margin: float
    torque_ratio: float
    torque_ok: bool
    grip_required: float
    binding: tuple[str, ...] = ()

    @property
    def stable(self) -> bool:
        """QP feasible, force closure and torques within limits."""
        return self.qp_ok and self.force_closure and self.torque_ok


@dataclass(frozen=True)
class PlanTargets:
    """Where the hand should go (step 5).

    Attributes:
        q: joint target [rad or m], (nq,), or None.
        pad_targets: pad -> target of the pad origin in the hand base frame [m].
        method: ``"placement"`` (casadi/IPOPT), ``"ik"`` (fallback), or the task's.
        shift_in_hand: planned motion of the grasp centre [m], (3,).
        placement: the :class:`~tactile_grasp.planning.placement.PlacementResult`.
        data: task-specific numbers.
    """

    q: np.ndarray | None
    pad_targets: Mapping[str, np.ndarray]
    method: str
    shift_in_hand: np.ndarray = field(default_factory=lambda: np.zeros(3))
    placement: Any = None
    data: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class PlanStep:
    """The outcome of one :meth:`GraspPlanner.step`.

    Attributes:
        t: time [s].
        action: one of :data:`ACTIONS`.
        reason: why (human readable).
        grip_force: commanded normal force per pad [N].
        detections: pad -> detector output (``Detections``) when the detector ran.
        perceptions: pad -> :class:`~tactile_grasp.perception.Perception` or None.
        stale: pad -> True when its frame was dropped and the last one reused.
        estimate: the :class:`GraspEstimate` (or the task estimator's estimate).
        contacts: the QP's contacts (grasp frame: base axes at the estimated COG).
        forces: the :class:`~tactile_grasp.grasp.ForceSolution` of the worst wrench.
        torques: joint efforts for those forces [N m or N], (nv,), or None.
        quality: :class:`StabilityCheck`.
        targets: :class:`PlanTargets` for ``regrasp``/``recentre``/..., else None.
        slipping: slip was detected on this step.
        timings: seconds per stage: ``detect``, ``perceive``, ``estimate``, ``qp``,
            ``check``, ``replan``, ``total``; ``cycle`` = total minus replan and
            detection (the perceive → estimate → QP loop).
    """

    t: float
    action: str
    reason: str
    grip_force: float
    detections: Mapping[str, Any]
    perceptions: Mapping[str, Any]
    stale: Mapping[str, bool]
    estimate: Any
    contacts: tuple
    forces: Any
    torques: np.ndarray | None
    quality: StabilityCheck
    targets: PlanTargets | None
    slipping: bool
    timings: Mapping[str, float]


# ============================================================================ planner


#: what the planner uses of a task (:class:`tactile_grasp.tasks.base.Task` has them all)
_TASK_MEMBERS = (
    "pads", "mu", "grip_min", "grip_max", "requires_closure", "object_name",
    "task_wrench_set", "contacts_from_frames", "decide",
)  # fmt: skip


class GraspPlanner:
    """Closed-loop grasp planner (module docstring).

    Args:
        hand: the :class:`~tactile_grasp.hand.Hand`.
        task: a :class:`~tactile_grasp.tasks.base.Task`.
        detector: a ``Detector``; ``None`` loads ``Detector.pretrained()`` on first use
            (the planner runs without it when no weights are shipped).
        use_detector: run the detector at all.
        estimator: object with ``update(perceptions, pad_poses, t, *, stale,
            object_name, mu)`` and ``reset()`` (``stale`` is pad -> bool, all False
            exactly on the cycles to fuse, once every pad has a reading not fused yet;
            an estimator fuses a cycle only when no pad is stale, as
            :class:`LeverArmEstimator` does), and optionally ``min_frames`` (an
            integer >= 1, the frames its estimate needs; ``DEFAULT_MIN_FRAMES`` when
            absent) and ``keep_on_regrasp()`` (called by :meth:`regrasp_done` instead
            of ``reset()``, for an estimate a re-grasp leaves true: the knob's axis and
            angle, :class:`~tactile_grasp.tasks.knob.KnobGraspEstimator`); default: the
            task's own ``task.estimator`` when it has one (``ButtonTask``'s
            :class:`~tactile_grasp.tasks.button.ButtonEstimator`), else
            :class:`LeverArmEstimator` with the task's mass as prior.
        calibrations: pad -> :class:`~tactile_grasp.sensor.Calibration` for
            temperature/offset compensation of the measured frames.
        gravity_in_hand: gravity in the hand base frame [m/s^2], (3,), of norm in
            [1.5, 30] m/s^2 (a unit direction is refused: the weight scales with it).
        objective: QP objective, ``"min_norm"`` (the least squeeze: the grip follows
            what the task needs) or ``"max_margin"``. The latter spends its whole
            budget, ``grip_max`` per pad (:mod:`tactile_grasp.grasp.qp`), so the planner
            then commands ``grip_max`` on every step and ``grip_required`` reads it (a
            300 g screwdriver at mu 0.4: 15 N against min_norm's 3.68 N = m g / 2 mu).
        n_edges: friction-pyramid edges.
        safety_factor: grip command over the QP's required grip (>= 1).
        slip_squeeze: grip multiplier on a detected slip (>= 1).
        recentre_tolerance: |estimated COG offset| that triggers a re-grasp [m].
        regrasp_confidence: an estimate not converged yet also triggers a re-grasp once
            its offset lies this many errors beyond ``recentre_tolerance``, the error
            being its standard error and ``DECISIVE_BIAS`` (0.5 mm) together and at
            most half the offset, after twice the estimator's ``min_frames`` frames,
            for any re-grasp but the last allowed [-] (0: converged estimates only).
            Near the COG the standard error falls slowly against the fixed 0.3 mm of
            convergence: a hex key left 2.19 mm off read -1.62 +- 0.35 mm after the
            trial's 80 steps, did not converge, and was held there, a failure. 1 (an
            84 % one-sided confidence that the COG lies beyond the tolerance; the last
            re-grasp still waits for convergence) against 2: hex key 30 / 30 trials
            with 37 re-grasps against 29 / 30 with 32, Torx key 30 / 30 with 31 against
            30 / 30 with 30 (seed 1, default faults). It trusts the estimate's error: a
            mass prior 50 times the truth (a 0.4 g key told 18.7 g) holds the estimate
            near zero with a small error, and at 1 error it asks for a 1.8 mm re-grasp
            there (at 2 it holds).
        max_regrasps: re-grasps allowed before the planner holds or aborts.
        uncertainty_sigmas: the task wrench set is widened by the COG moved by this
            many standard errors along the axis.
        torque_scale: length dividing torques in ε [m], in (0, 1] (``MAX_OBJECT_DISTANCE``).
        slip_index: a patch is taken as slipping when its load index
            ``|f_t| / (mu f_n) + |M| / (gamma f_n)`` reaches this value [-] (the
            linear interaction of the friction and torsion limits is 1; the brush
            model of the pad holds up to about 2, so 1.5 flags incipient slip).
        quality_refresh_steps: force closure and ε (a qhull hull, ~7 ms) are
            recomputed at least every this many steps (an integer >= 1) ...
        crosstalk: the sensors' nearest-neighbour crosstalk fraction [-] in [0, 0.2]
            (a datasheet or calibration value, :class:`tactile_grasp.sensor.FaultConfig`
            ``crosstalk``), taken out of every frame before perception
            (:func:`~tactile_grasp.perception.remove_crosstalk`). Left in, 1 % added
            4 % to the summed torsion while the mass leans on its catalogue prior: the
            keys' lever arms read 4 % long (1 % with it out, no dead taxels).
        perceive_edges: run the perception's edge finder in every cycle (otherwise it
            runs only when a task reads ``perception.edges``; the pinch never does,
            which saves ~15 % of perception).
        contact_tolerance: the QP keeps its contacts while none moves by more than
            this [m], in (0, 0.01) (and no normal turns or patch changes by ~1 %), which
            saves the solver's matrix update on a held grasp.
        qp_wrenches: the QP is solved for this many task wrenches per cycle, the
            hardest by the load index ``|f| / mu + |tau| / gamma`` (torque about the
            contacts' centre); the grip follows the worst of them.
        slip_distance: both patches moving this far the same way between frames is a
            slip [m].
        slip_angle: both patches turning this far about the pinch axis is a pivot
            [rad].
        max_stale_steps: consecutive steps a pad may go without a usable frame (dropped,
            or no valid taxel) on its last perception before the planner aborts: a
            sensor or link that stays down is no grasp to hold on to (50: half a second
            at the 100 Hz of the simulated loops).
        max_pair_age: a cycle is fused once every pad has a reading not fused yet
            (pads read at different loop ticks are fused together); a pad's reading
            older than this [s] (by the step times ``t``) waits for a new one instead
            of being paired with the other pads' (default 0.05 s: five 100 Hz ticks;
            the contact may have moved in between).
        infeasible_patience: consecutive infeasible QPs at the grip limit before the
            planner aborts (a single noisy frame must not end a trial).
        quality_refresh_distance: ... or when a contact moves by more than this
            relative to the torque origin (the estimated COG, which moves them too)
            [m], in (0, 0.05) (or its normal turns by ~0.05 rad), after the rotation
            of the whole grasp about the origin that best matches the last checked
            one (:func:`_grasp_residual`: closure and ε do not change when all
            contacts turn together about it, as a knob's pinch does about its axis),
            or when a contact's torsion coefficient changes by more than 10 % (its
            patch follows the grip), and at once when the contacts' friction changes
            (a name that disagrees).
        placement_normal_tolerance: largest angle between a pad's normal and the inward
            surface normal in the re-grasp placement [rad], in (0, π/2)
            (:class:`~tactile_grasp.planning.placement.PlacementOptimizer`
            ``normal_tolerance``; 2° by default: the flat pads' contact model holds for
            pads face to face on the surface). A hand whose pads cannot meet face to
            face needs more: the Allegro's index and thumb pads come at best 23° from
            face to face at a 12 mm pinch (16° at 20 mm, 0° only at about 50 mm), and
            its re-plan of the hex key finds no placement up to 15° and one from 20°
            (the screwdriver from 30°). Beyond a few degrees a flat pad touches the
            surface off its centre, which the point-pad placement model neglects.
        name_frames: once lifted (:meth:`begin_estimate`), the object is named from the
            detections of this many steps whose frames give boxes (each step's the
            mean of the pad's latest frames since the lift, as many as match the
            detector's training noise: :meth:`_lifted_mean`), their scores summed
            per class (module docstring, step 1); while the best sum stays below 0.3 a
            step, the next steps are added until it does.
    """

    def __init__(
        self,
        hand,
        task,
        *,
        detector: Any = None,
        use_detector: bool = True,
        estimator: Any = None,
        calibrations: Mapping[str, Any] | None = None,
        gravity_in_hand: Any = DEFAULT_GRAVITY_IN_HAND,
        objective: str = "min_norm",
        n_edges: int = 8,
        safety_factor: float = 1.5,
        slip_squeeze: float = 1.3,
        recentre_tolerance: float = 1e-3,
        max_regrasps: int = 3,
        uncertainty_sigmas: float = 2.0,
        torque_scale: float = 0.01,
        slip_index: float = 1.5,
        quality_refresh_steps: int = 25,
        quality_refresh_distance: float = 2e-3,
        qp_wrenches: int = 1,
        perceive_edges: bool = True,
        contact_tolerance: float = 1e-4,
        slip_distance: float = 6e-4,
        slip_angle: float = np.deg2rad(3.0),
        infeasible_patience: int = 5,
        max_stale_steps: int = 50,
        max_pair_age: float = 0.05,
        name_frames: int = 5,
        regrasp_confidence: float = 1.0,
        crosstalk: float = 0.0,
        placement_normal_tolerance: float = math.radians(2.0),
    ) -> None:
        from ..grasp import OBJECTIVES
        from ..hand import Hand

        # a hand name or a task's object name in their place failed deep in the
        # constructor ("'str' object has no attribute 'pad_names'")
        if not isinstance(hand, Hand):
            raise InputError(
                "hand",
                hand if isinstance(hand, str) else f"<{type(hand).__name__}>",
                "a tactile_grasp.hand.Hand (Hand.load(name) or Hand.load('my.pads.json'))",
            )
        # by what the planner uses of a task (tasks is a floor above planning: no
        # isinstance against tasks.base.Task here)
        if isinstance(task, str) or not all(hasattr(task, a) for a in _TASK_MEMBERS):
            raise InputError(
                "task",
                task if isinstance(task, str) else f"<{type(task).__name__}>",
                "a tactile_grasp.tasks.base.Task (ToolTask(name), ButtonTask(...), "
                "KnobTask(...), or a Task subclass of your own)",
            )
        self.hand = hand
        self.task = task
        self.pads = tuple(task.pads or hand.pad_names)
        for p in self.pads:
            check_name("pads", p, hand.pad_names)
        n_pads = getattr(task, "n_pads", None)
        if n_pads is not None and len(self.pads) != n_pads:
            # a pinch task on a hand of four pads planned with all four, waiting for
            # every one to touch; the hint opposes the thumb where the hand has one (a
            # pinch of two parallel fingers holds nothing)
            names = list(hand.pad_names)
            if "thumb" in names and n_pads >= 2:
                names = ["thumb"] + [p for p in names if p != "thumb"]
            raise InputError(
                "task.pads",
                task.pads,
                f"{n_pads} of the hand's pads {list(hand.pad_names)} "
                f"({type(task).__name__} models {n_pads}: e.g. "
                f"{type(task).__name__}(..., pads={tuple(names[:n_pads])!r}))",
            )
        from ..sensor import get_pad

        # each pad's preset (shape and range of its frames), for the checks of step()
        # (a mount's preset is a registered pad: PadMount refuses any other name)
        self._pad_presets = {p: get_pad(hand.pad(p).preset) for p in self.pads}
        self._reading_noise = {p: reading_noise(pp) for p, pp in self._pad_presets.items()}
        self.objective = check_name("objective", objective, OBJECTIVES)
        self.n_edges = check_n_edges(n_edges)
        self.safety_factor = check_range("safety_factor", safety_factor, 1.0, 100.0)
        self.slip_squeeze = check_range("slip_squeeze", slip_squeeze, 1.0, 10.0)
        # an offset tolerance, a slip distance or a pivot angle past these is no test (a
        # value in mm or degrees read as m or rad)
        self.recentre_tolerance = check_range(
            "recentre_tolerance", recentre_tolerance, 0.0, 0.05, inclusive=False, unit="m"
        )
        self.regrasp_confidence = check_range("regrasp_confidence", regrasp_confidence, 0.0, 10.0)
        if int(max_regrasps) != max_regrasps or max_regrasps < 0:
            raise InputError("max_regrasps", max_regrasps, "an integer >= 0")
        self.max_regrasps = int(max_regrasps)
        self.uncertainty_sigmas = check_range("uncertainty_sigmas", uncertainty_sigmas, 0.0, 10.0)
        # a hand-held object's length: torque_scale=10 (mm typed as m) divided the
        # torques in epsilon by 10 m, and a refresh distance of 2 (mm) kept a qhull
        # result while the contacts moved by up to 2 m
        self.torque_scale = check_range(
            "torque_scale", torque_scale, 0.0, MAX_OBJECT_DISTANCE, unit="m (in mm?)"
        )
        if not self.torque_scale > 0.0:
            raise NegativeValueError("torque_scale", torque_scale, "a positive length in m")
        self.slip_index = check_positive("slip_index", slip_index)
        self.quality_refresh_steps = check_int("quality_refresh_steps", quality_refresh_steps, 1)
        if int(qp_wrenches) != qp_wrenches or qp_wrenches < 1:
            raise InputError("qp_wrenches", qp_wrenches, "an integer >= 1")
        self.qp_wrenches = int(qp_wrenches)
        self.perceive_edges = bool(perceive_edges)
        self.crosstalk = check_range("crosstalk", crosstalk, 0.0, 0.2)
        self.placement_normal_tolerance = check_range(
            "placement_normal_tolerance",
            placement_normal_tolerance,
            0.0,
            0.5 * math.pi,
            inclusive=False,
            unit="rad (in degrees?)",
        )
        self.contact_tolerance = check_range(
            "contact_tolerance", contact_tolerance, 0.0, 0.01, inclusive=False, unit="m"
        )
        self._kin_cache: tuple | None = None
        self._comp_cache: dict[str, tuple] = {}
        self._raw_warned: set[str] = set()  # pads warned of uncompensated sensor frames
        self._qp_contacts: tuple | None = None
        self.slip_distance = check_range(
            "slip_distance", slip_distance, 0.0, 0.01, inclusive=False, unit="m"
        )
        self.slip_angle = check_range(
            "slip_angle", slip_angle, 0.0, 0.5 * math.pi, inclusive=False, unit="rad (in degrees?)"
        )
        if int(infeasible_patience) != infeasible_patience or infeasible_patience < 1:
            raise InputError("infeasible_patience", infeasible_patience, "an integer >= 1")
        self.infeasible_patience = int(infeasible_patience)
        self.max_stale_steps = check_int("max_stale_steps", max_stale_steps, 1)
        self.max_pair_age = check_range("max_pair_age", max_pair_age, 0.0, 10.0)
        self.name_frames = check_int("name_frames", name_frames, 1, "lifted steps")
        self.quality_refresh_distance = check_range(
            "quality_refresh_distance",
            quality_refresh_distance,
            0.0,
            0.05,
            inclusive=False,
            unit="m (in mm?)",
        )
        # normals compare at 0.05 rad per quality_refresh_distance
        self._normal_scale = self.quality_refresh_distance / 0.05
        self.gravity_in_hand = check_gravity("gravity_in_hand", gravity_in_hand)
        self.calibrations = self._check_calibrations(calibrations)
        for p, cal in self.calibrations.items():
            # a noisier sensor than the default preset (harsh: 0.026 N a reading against
            # 0.011) read its no-contact frames as flipped contacts: the reading checks
            # take the calibration's normal-force residual when it is the larger
            rms = getattr(cal, "residual_rms", None)
            if p in self._reading_noise and rms is not None:
                self._reading_noise[p] = max(self._reading_noise[p], float(np.asarray(rms)[2]))
        self.use_detector = bool(use_detector)
        if detector is not None and not callable(getattr(detector, "detect", None)):
            raise InputError(
                "detector",
                f"<{type(detector).__name__}>",
                "a Detector (an object with detect(frame) -> Detections) or None",
            )
        self._detector = detector
        #: calls of the detector that raised (the loop goes on without their names)
        self.detector_failures = 0
        self._detector_failed = False
        if estimator is None:
            # a task of its own estimator (ButtonTask's ButtonEstimator): the lever-arm
            # estimator's pinch estimate has no button fields, and the button task then
            # pressed blind to its 8 mm abort (no touch seen: 13.8 N on the cap, three
            # neighbours triggered)
            estimator = getattr(task, "estimator", None)
        if estimator is not None and not (
            callable(getattr(estimator, "update", None))
            and callable(getattr(estimator, "reset", None))
        ):
            raise InputError(
                "estimator",
                f"<{type(estimator).__name__}>",
                "an object with update(perceptions, pad_poses, t, *, stale, object_name, "
                "mu) and reset() (e.g. LeverArmEstimator), or None",
            )
        self.estimator = estimator or LeverArmEstimator(
            self.gravity_in_hand, mass_prior=float(getattr(task, "mass", task.object.mass))
        )
        self._min_frames  # noqa: B018 (checks the estimator's min_frames now)
        # an estimator that models the pads (KnobGraspEstimator's stick law) must model
        # these: the default 16 x 16 pad's law on a hand of other pads went unnoticed
        est_pad = getattr(self.estimator, "pad", None)
        if est_pad is not None and hasattr(est_pad, "differences"):
            for p, pp in self._pad_presets.items():
                if est_pad.differences(pp, skip=("oversample",)):
                    raise InputError(
                        "estimator",
                        f"<{type(self.estimator).__name__} of pad {est_pad.name!r}>",
                        f"an estimator of the hand's pads ({p!r} is a {pp.name!r}: e.g. "
                        f"{type(self.estimator).__name__}(task, pad={pp.name!r}))",
                    )
        self._placement = None
        self._qp = None
        self._qp_key = None
        self._reset_grasp()

    def _check_calibrations(self, calibrations: Any) -> dict[str, Any]:
        """``calibrations`` as a dict pad -> :class:`~tactile_grasp.sensor.Calibration`
        of that pad's preset grid, or an error naming the entry: a list, a pad the hand
        lacks (its calibration was never applied and the pads named went uncompensated
        without a word) or the calibration of another pad (numpy's broadcast error in
        ``step``). A ``None`` value is no calibration (the entry is left out)."""
        from ..sensor import Calibration

        if calibrations is None:
            return {}
        if not isinstance(calibrations, Mapping):
            raise InputError(
                "calibrations",
                f"<{type(calibrations).__name__}>",
                "a mapping pad name -> Calibration (tactile_grasp.sensor.calibrate), or None",
            )
        out = {}
        for p, cal in calibrations.items():
            check_name("calibrations key", p, self.hand.pad_names)
            if cal is None:
                continue
            if not isinstance(cal, Calibration):
                raise InputError(
                    f"calibrations[{p!r}]",
                    f"<{type(cal).__name__}>",
                    "a Calibration (tactile_grasp.sensor.calibrate) or None",
                )
            preset = self._pad_presets.get(p)
            if preset is not None and (
                cal.pad.shape != preset.shape
                or not math.isclose(cal.pad.pitch, preset.pitch, rel_tol=1e-6)
            ):
                raise InputError(
                    f"calibrations[{p!r}]",
                    f"<Calibration of pad {cal.pad.name}, {cal.pad.rows}x{cal.pad.cols} "
                    f"at {cal.pad.pitch * 1e3:g} mm>",
                    f"a calibration of the hand's pad preset {preset.name!r} for {p!r} "
                    f"({preset.rows}x{preset.cols} at {preset.pitch * 1e3:g} mm)",
                )
            out[p] = cal
        return out

    @property
    def _min_frames(self) -> int:
        """The estimator's ``min_frames`` (``DEFAULT_MIN_FRAMES`` when it has none): the
        frame count behind the settle, decide and hold rules [-]."""
        n = getattr(self.estimator, "min_frames", DEFAULT_MIN_FRAMES)
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise InputError("estimator.min_frames", n, "an integer >= 1")
        return int(n)

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget everything about the current grasp (a new trial), the solvers' warm
        starts included: a planner reused through ``reset()`` gives a fresh one's
        results, bit for bit. A task with state of its own gets its ``reset()`` called
        too (:meth:`ButtonTask.reset <tactile_grasp.tasks.button.ButtonTask.reset>`:
        its phase; a button pressed once held on ``"done"`` in the next trial)."""
        task_reset = getattr(self.task, "reset", None)
        if callable(task_reset):
            task_reset()
        self._reset_grasp()

    def _reset_grasp(self) -> None:
        """The planner's own state of :meth:`reset` (the task's is left alone: a new
        planner takes its task as given)."""
        self.estimator.reset()
        self._qp = None  # the QP's OSQP workspace (rebuilt on the next solve)
        self._qp_key = None
        if self._placement is not None:
            self._placement.reset_warm_start()
        self.regrasps = 0
        self.slips = 0
        self.steps = 0
        self._last_perception: dict[str, Any] = {}
        self._was_in_contact = False
        self._need_detect = True
        self._new_vote(lifted=False)
        self._name_source: str | None = None
        self._last_t: float | None = None
        self._readings = ReadingLog("GraspPlanner", " (reset() starts anew)")
        self._unfused: dict[str, float] = {}  # pad -> time [s] of its reading not fused yet
        self._stale_run: dict[str, int] = {}
        self._object_name: str | None = None
        self._mu = float(self.task.mu)
        self._grip = float(self.task.grip_min)
        self._quality_cache: _QualityCheck | None = None
        self._last_centroids: dict[str, tuple] = {}
        self._infeasible_count = 0
        self._last_estimate = None
        self._cog_prior: float | None = None
        self._hopeless = ""

    def begin_estimate(self) -> None:
        """Discard the frames fused so far: call once the object is fully lifted (the
        frames taken while the support still carried part of it bias the lever arm).

        The next frames are also sent to the detector, and the object's name from them
        replaces the one from the first contact (module docstring, step 1)."""
        self.estimator.reset()
        self._unfused.clear()
        self._new_vote(lifted=True)
        self._need_detect = True

    def regrasp_done(self) -> None:
        """Tell the planner that its re-grasp targets were executed (new contacts).

        The new grasp starts from the smallest grip, and until the estimator has
        re-converged the COG is taken within ``2 sigma + 8 % of the move + 1 mm`` of
        the grasp (the previous estimate's standard error, its relative bias on the
        light keys, the execution error) instead of the task's full uncertainty.
        """
        last = self._last_estimate
        cap = float(getattr(self.task, "cog_uncertainty", 0.04))
        if last is not None and math.isfinite(last.cog_offset_std):
            prior = 2.0 * last.cog_offset_std + 0.08 * abs(last.cog_offset) + 1e-3
            self._cog_prior = min(cap, prior)
        else:
            self._cog_prior = None
        self._grip = float(self.task.grip_min)
        self.regrasps += 1
        # (not "regrasp": PinchEstimator.regrasp(delta) shifts its estimate by a move)
        keep = getattr(self.estimator, "keep_on_regrasp", None)
        if callable(keep):  # what it estimates does not change with the grasp
            keep()
        else:
            self.estimator.reset()
        self._unfused.clear()
        self._need_detect = True
        self._new_vote(lifted=False)
        self._quality_cache = None
        self._last_centroids = {}

    @property
    def object_name(self) -> str | None:
        """Object class named by the detector (None until detected)."""
        return self._object_name

    def _new_vote(self, lifted: bool) -> None:
        """Start a grasp's naming afresh: from its first contact, or once lifted (the
        summed votes of ``name_frames`` steps, module docstring step 1)."""
        self._lifted = bool(lifted)
        self._lift_votes: dict[str, float] = {}
        self._lift_steps = 0
        # pad -> its latest lifted frames' (forces, saturated), and how many the
        # detector's frame averages (_lifted_mean)
        self._lift_frames: dict[str, list] = {}
        self._lift_window: dict[str, int] = {}

    @property
    def name_source(self) -> str | None:
        """Which frames named the object: ``"contact"`` (a grasp's first frames, the
        weight maybe still on a support), ``"lifted"`` (the frames after
        :meth:`begin_estimate`), or None while it is unnamed."""
        return self._name_source

    @property
    def mu(self) -> float:
        """Friction coefficient in use (dimensionless)."""
        return self._mu

    # ------------------------------------------------------------------ detector
    def detector(self):
        """The detector (loaded on first use), or None when unavailable."""
        if not self.use_detector or self._detector_failed:
            return None
        if self._detector is None:
            pad = self.hand.pad(self.pads[0]).preset
            if pad not in _PRETRAINED:  # loaded once per process and pad preset
                try:
                    from ..perception.detector import Detector

                    _PRETRAINED[pad] = (Detector.pretrained(pad=pad), "")
                except (CheckpointError, OptionalDependencyError, FileNotFoundError, OSError) as e:
                    _PRETRAINED[pad] = (None, str(e))
            self._detector, why = _PRETRAINED[pad]
            if self._detector is None:
                self._detector_failed = True
                # the loop goes on with the task's object (no class from the frames):
                # say so once, with the cause, instead of planning on in silence
                warnings.warn(
                    f"GraspPlanner: no detector for pad preset {pad!r}, the object is not "
                    f"named from the frames ({why}); "
                    "use_detector=False silences this",
                    RuntimeWarning,
                    stacklevel=4,  # the caller of step() (step -> _detect -> detector)
                )
                return None
        return self._detector

    def _check_frame(self, pad: str, frame) -> None:
        """A frame of ``pad`` must be None or a ``TactileFrame`` of the pad's shape."""
        if frame is None:
            return
        check_frame_type(f"frames[{pad!r}]", frame)
        preset = self._pad_presets[pad]
        want = preset.shape + (3,)
        if tuple(np.shape(frame.forces)) != want:
            raise ShapeError(
                f"frames[{pad!r}].forces", np.shape(frame.forces), f"{want} (pad {pad!r})"
            )
        # the same taxel count at another pitch is another pad: its perception, the
        # detector and the reading checks would all use the mount's geometry
        if not math.isclose(frame.pad.pitch, preset.pitch, rel_tol=1e-6):
            raise InputError(
                f"frames[{pad!r}].pad.pitch",
                frame.pad.pitch,
                f"{preset.pitch:g} m, the pitch of the hand's pad preset {preset.name!r} "
                f"for {pad!r} (frames of another pad need a hand file that mounts it)",
            )

    def _repeated_frames(self, frames: Mapping[str, Any]) -> tuple[list[str], dict]:
        """Pads whose frame is their previous reading again, and the frames' timestamps,
        kept by ``step`` once the estimator has them (:class:`~..sensor.frame.ReadingLog`)."""
        out, stamps = [], {}
        for p, f in frames.items():
            if f is not None:
                again, stamps[p] = self._readings.sort(f"frames[{p!r}]", p, f, stacklevel=3)
                if again:
                    out.append(p)
        return out, stamps

    def _warn_raw(self, pad: str, frame) -> None:
        """Warn once per pad when its frame comes from a simulated sensor with per-taxel
        offsets or gains (``frame.meta["faults"]``), not compensated, and the planner has
        no calibration for it: the offsets then read as contact forces (an uncalibrated
        hex-key pick-up with the ``default`` faults held on "grasp stable" while the
        tool pivoted 20-34 degrees in the pads)."""
        self._raw_warned.add(pad)
        meta = getattr(frame, "meta", None) or {}
        faults = meta.get("faults")
        if not isinstance(faults, Mapping) or meta.get("compensated"):
            return
        if faults.get("offset_std", 0.0) or faults.get("gain_std", 0.0):
            warnings.warn(
                f"GraspPlanner: frames[{pad!r}] come from a sensor with per-taxel offsets "
                "and gains and are not compensated, and there is no calibration for the "
                "pad: pass calibrations={pad: Calibration} (sensor.calibrate), or "
                "compensate the frames first",
                RuntimeWarning,
                stacklevel=3,
            )

    def _compensated(self, pad: str, frame) -> np.ndarray:
        """The frame's forces compensated with the pad's calibration [N], (rows, cols, 3).

        Same model as :meth:`~tactile_grasp.sensor.Calibration.compensate`
        (``(m - o - o_T dT) / (g + g_T dT)``, NaN on unusable taxels), with the
        temperature terms kept while the pad temperature does not change.
        """
        cal = self.calibrations.get(pad)
        if cal is None:
            return frame.forces
        meta = getattr(frame, "meta", None)
        if meta and meta.get("compensated"):  # twice would divide the gains in again
            raise InputError(
                f"frames[{pad!r}]",
                "<a compensated frame>",
                "a raw frame when the planner has the pad's calibration (or no calibrations=)",
            )
        dT = frame.temperature - cal.reference_temperature
        hit = self._comp_cache.get(pad)
        if hit is None or hit[0] != dT:
            off_t = cal.offset_tc * dT
            gain = cal.gain + cal.gain_tc * dT
            hit = self._comp_cache[pad] = (dT, off_t, gain, ~cal.usable)
        _, off_t, gain, bad = hit
        with np.errstate(invalid="ignore", divide="ignore"):
            f = (frame.forces - cal.offset - off_t) / gain
        f[bad] = np.nan
        return f

    def _detect(self, frames: Mapping[str, Any]) -> tuple[dict[str, Any], bool]:
        """The detector's output per pad, and whether the frames named the object
        (their boxes' scores summed per class, the best at least 0.3)."""
        det = self.detector()
        if det is None:
            return {}, False
        out = {}
        votes: dict[str, float] = {}
        for name, fr in frames.items():
            if fr is None:
                continue
            if self._lifted:
                fr = self._lifted_mean(name, fr, det)
            try:
                d = det.detect(fr)
            except Exception as exc:  # noqa: BLE001 - a detector failure must not stop the loop
                self.detector_failures += 1
                if self.detector_failures == 1:  # said once, counted always
                    what = "refused" if isinstance(exc, InputError) else "failed on"
                    warnings.warn(
                        f"GraspPlanner: the detector {what} frames[{name!r}] ({exc}); the "
                        "object is not named from such frames (detector_failures counts "
                        "them; a compensated frame of a pad far from its calibration "
                        "temperature reads a coherent offset the detector's gate refuses)",
                        RuntimeWarning,
                        stacklevel=3,  # the caller of step() (step -> _detect)
                    )
                continue
            out[name] = d
            for lab, sc in zip(d.names, d.scores):  # none when the frame held no contact
                votes[lab] = votes.get(lab, 0.0) + float(sc)
        steps = 1
        if self._lifted and votes:
            # once lifted: the votes of the first name_frames steps whose frames held a
            # contact, summed (the detector's single-frame errors are partly noise)
            for lab, v in votes.items():
                self._lift_votes[lab] = self._lift_votes.get(lab, 0.0) + v
            self._lift_steps += 1
            if self._lift_steps < self.name_frames:
                return out, False
            votes, steps = self._lift_votes, self._lift_steps
        if votes:
            best = max(votes, key=votes.get)
            if votes[best] >= 0.3 * steps:
                self._name(best)
                return out, True
        return out, False

    def _lifted_mean(self, pad: str, frame, det):
        """The frame the detector names the lifted object from: the mean of ``pad``'s
        latest ``k`` new frames since the lift (:meth:`begin_estimate`), ``frame`` the
        newest, with ``k`` the number that brings the pad's white noise closest to the
        one ``det`` was trained at, ``round((σ_pad / σ_trained)^2)``: ``σ_pad`` the
        normal-force residual of the pad's calibration (a reading's white noise),
        ``σ_trained`` the detector's training noise times the normal range
        (``trained_faults().noise``). Without a calibration, or where the sensor is no
        noisier than that (the ``default`` preset: 0.0099 against 0.010 N), ``k`` is 1:
        the frame itself.

        The lifted hold is static, so the mean keeps its contact and lowers the white
        noise by ``sqrt(k)``; a taxel saturated in any of the frames is recorded
        saturated in the mean. A mean quieter than the training frames is outside
        what the weights saw, as an ideal frame is (the running mean of every lifted
        frame on the ``default`` preset named 18 of 20 hex keys right, seed 1, against
        20 of 20 single frames). At the ``harsh`` preset's 5 % (``k`` = 6; the tool
        trials' placements, calibrations and lift, seeds 0-7) the vote of 5 single
        frames called the lifted hex key the screwdriver in 6 holds and the Torx key
        in 2; with the noise at 2 % and every other harsh fault kept it named all 8
        right, and with the crosstalk at 1 %, the dead taxels at 5 % or the default
        offsets and gains none (the noise decides); the vote of these means (2.2 % at
        the fifth step) names 7 of 8 right.
        """
        k = self._lift_window.get(pad)
        if k is None:
            k = 1
            cal = self.calibrations.get(pad)
            rms = getattr(cal, "residual_rms", None)
            trained = getattr(det, "trained_faults", None)
            if rms is not None and callable(trained):
                sd_pad = float(np.asarray(rms)[2])
                sd_trained = float(trained().noise) * self._pad_presets[pad].normal_range
                if math.isfinite(sd_pad) and sd_trained > 0.0:
                    k = max(1, round((sd_pad / sd_trained) ** 2))
            self._lift_window[pad] = k
        if k == 1:
            return frame
        recent = self._lift_frames.setdefault(pad, [])
        recent.append((np.asarray(frame.forces, dtype=float), np.asarray(frame.saturated)))
        del recent[:-k]
        if len(recent) == 1:
            return frame
        forces = np.mean([f for f, _ in recent], axis=0)
        saturated = np.any([sat for _, sat in recent], axis=0)
        return frame.with_forces(forces, saturated=saturated)

    def _name(self, name: str) -> None:
        """Take ``name`` as the object's, with the friction of the module docstring
        (step 1): the task's when it agrees, else the smaller of the two."""
        from ..objects import OBJECT_NAMES, get_object

        self._object_name = name
        self._name_source = "lifted" if self._lifted else "contact"
        mu = float(self.task.mu)
        if name != self.task.object_name and name in OBJECT_NAMES:
            mu = min(mu, float(get_object(name).material.mu))
        self._mu = mu

    # ------------------------------------------------------------------ the step
    def step(self, frames: Mapping[str, Any], q: Any, t: float) -> PlanStep:
        """One perceive → estimate → QP → check → decide cycle.

        Args:
            frames: pad name -> measured :class:`~tactile_grasp.sensor.TactileFrame`,
                or None for a dropped frame, for every pad of the task. Every key must
                be a pad of the hand (frames of hand pads the task does not use are
                ignored). A frame
                without one finite taxel (all NaN: a sensor or driver fault) is
                handled as a dropped frame: the pad's last perception is reused,
                marked stale, and the reason names the fault (it is no evidence
                that the object was lost). A frame whose ``timestamp`` equals its
                pad's previous frame's is that reading again (a loop faster than the
                sensor, a driver re-sending its last sample; 0, the default, counts
                as no timestamp): its last perception is reused and marked stale, and
                the estimator does not fuse it a second time; repeats count towards
                ``max_stale_steps`` (a driver that froze). A frame's clipped taxels
                (``saturated`` of a frame with ``measured=True``: a real sensor's
                frame states them so, :func:`~tactile_grasp.sensor.frame.clipped_taxels`)
                reach the perception (``Perception.saturated``) and the estimator,
                which counts them (``GraspEstimate.n_saturated``; it takes them as
                read, :class:`LeverArmEstimator`).
            q: current hand configuration [rad or m], (nq,).
            t: time [s], finite, not before the previous step's (``reset`` starts a
                new grasp and its clock).

        Returns:
            :class:`PlanStep`.

        Raises:
            UnknownNameError: a key of ``frames`` is not a pad of the hand.
            InputError: a pad of the task has no key in ``frames`` (give None for a
                dropped frame).
            NonFiniteError: ``t`` is NaN or infinite.
            InputError: ``t`` lies before the previous step's, or a frame's
                ``timestamp`` before its pad's previous frame's; a joint of ``q`` lies
                outside its limits (a configuration in mm or degrees); a frame is not a
                ``TactileFrame``, or its compensated forces are no reading of the pad
                in N (beyond 10 times its range: mN) or show a contact pressed with
                its sign flipped (normal forces far below the frame's median, little
                above it: :func:`tactile_grasp.sensor.frame.check_reading`; a flipped
                contact over most of the pad is not caught, nor, often, a light one
                on a pad of few taxels: on an 8 x 8 pad 19-21 of 30 flipped frames
                passed). A pad of your own (``sensor.register_pad``) is checked with its
                own ranges. A frame compensated already
                (``frame.meta["compensated"]``) of a pad the planner has a calibration
                for.
            ShapeError: a frame's forces do not have its pad's shape.
        """
        from ..perception import perceive

        t_start = time.perf_counter()
        q = self.hand.check_q_limits(q)
        t = as_finite_float("t", t)
        if self._last_t is not None and t < self._last_t:
            raise InputError(
                "t", t, f"a time >= the previous step's {self._last_t:g} s (reset() starts anew)"
            )
        timings = dict.fromkeys(("detect", "perceive", "estimate", "qp", "check", "replan"), 0.0)
        if not isinstance(frames, Mapping):
            raise InputError("frames", frames, "a mapping pad name -> TactileFrame or None")
        for name in frames:
            if name not in self.hand.pad_names:
                raise UnknownNameError("frames", name, self.hand.pad_names)
        # a pad left out is no dropped frame (that is None): {} or a misspelt set of
        # keys read as every pad dropped, "closing on the object", without a word
        missing = [p for p in self.pads if p not in frames]
        if missing:
            raise InputError(
                "frames",
                f"<keys {', '.join(map(str, frames)) or 'none'}>",
                f"a frame or None (a dropped frame) for every pad of the task "
                f"({', '.join(self.pads)})",
                f"missing: {', '.join(missing)}",
            )
        # -- 1. detect / perceive
        frames = {p: frames.get(p) for p in self.pads}
        for p, f in frames.items():
            self._check_frame(p, f)
        # compensated force arrays (the calibration's model, without building frames)
        for p, f in frames.items():
            if f is not None and p not in self.calibrations and p not in self._raw_warned:
                self._warn_raw(p, f)
        arrays = {p: (None if f is None else self._compensated(p, f)) for p, f in frames.items()}
        for p, a in arrays.items():
            if a is not None:  # mN or a flipped sign
                check_reading(f"frames[{p!r}]", a, self._pad_presets[p], self._reading_noise[p])
        # a frame without a valid taxel is a sensor fault: handled as a dropped frame
        faulty = [
            p for p, a in arrays.items() if a is not None and not np.isfinite(a).all(axis=-1).any()
        ]
        for p in faulty:
            frames[p] = arrays[p] = None
        # a frame with its pad's previous timestamp is that reading again (a loop
        # faster than the sensor, a driver re-sending its last sample): its perception
        # is the last one, and the estimator does not fuse it twice
        repeated, stamps = self._repeated_frames(frames)
        t0 = time.perf_counter()
        detections: dict[str, Any] = {}
        # a repeated frame was detected (and voted with) when it was new
        if self._need_detect and any(
            f is not None and p not in repeated for p, f in frames.items()
        ):
            if self.calibrations:
                frames = {
                    p: (f if f is None else f.with_forces(arrays[p], saturated=f.saturated))
                    for p, f in frames.items()
                }
            detections, named = self._detect(
                {p: (None if p in repeated else f) for p, f in frames.items()}
            )
            # done once the boxes name the object (a frame before contact gives none:
            # the detector's no-contact gate), or when there is no detector
            self._need_detect = not named and not self._detector_failed and self.use_detector
        t1 = time.perf_counter()
        timings["detect"] = t1 - t0
        perceptions: dict[str, Any] = {}
        stale: dict[str, bool] = {}
        for p, fr in frames.items():
            if fr is None or (p in repeated and p in self._last_perception):
                perceptions[p] = self._last_perception.get(p)
                stale[p] = True
            else:
                pitch = fr.pad.pitch
                # edges are computed when first read; the planner and the tasks read
                # whole-contact quantities only, so the valley split of the surfaces
                # (perception.segment._split_valleys) and the ridge re-segmentation
                # (perception.pipeline, its line fit) are skipped in the loop; the
                # frame's clipped taxels go with its compensated forces (counted, as
                # perceive(frame) counts them; the estimator reports them)
                per = perceive(
                    arrays[p],
                    pitch,
                    ridge=False,
                    valley_ratio=0.0,
                    crosstalk=self.crosstalk,
                    saturated=clipped_taxels(fr),
                )
                if self.perceive_edges:
                    per.edges  # noqa: B018  (computed eagerly, inside the timed stage)
                perceptions[p] = per
                self._last_perception[p] = per
                stale[p] = False
        t2 = time.perf_counter()
        timings["perceive"] = t2 - t1
        for p in self.pads:  # steps in a row each pad went without a new usable frame
            # (a repeat counts: a loop faster than the sensor sees a new one every few
            # steps, a frozen driver never)
            self._stale_run[p] = self._stale_run.get(p, 0) + 1 if stale[p] else 0
        down = [p for p in self.pads if self._stale_run[p] > self.max_stale_steps]
        # -- 2. estimate: a cycle is fused once every pad has a reading it has not
        # fused yet (its newest; a pad read a tick after the other, or a frame dropped
        # on one pad, waits for the other instead of never being fused)
        for p in self.pads:
            if not stale[p]:
                self._unfused[p] = t
        for p, t_read in list(self._unfused.items()):  # too old to pair with a new one
            if t - t_read > self.max_pair_age:
                del self._unfused[p]
        ready = len(self._unfused) == len(self.pads)
        est_stale = stale if not ready else dict.fromkeys(self.pads, False)
        poses = self._kinematics(q).poses
        est = self.estimator.update(
            perceptions, poses, t, stale=est_stale, object_name=self._object_name, mu=self._mu
        )
        # the readings are consumed once the estimator has them: a later error must
        # not let a retry fuse them again
        if ready:
            self._unfused.clear()
        for p, ts in stamps.items():
            self._readings.keep(p, ts)
        t3 = time.perf_counter()
        timings["estimate"] = t3 - t2
        in_contact = {
            p: perceptions[p] is not None and perceptions[p].contact is not None for p in self.pads
        }
        slipping = self._slip(perceptions, stale, poses)
        # -- 3. QP
        contacts = self._at_planner_mu(self.task.contacts_from_frames(perceptions, poses, est))
        sol, grip_req, binding = None, math.nan, ()
        torques = None
        qp_ok = False
        self._hopeless = ""
        if contacts:
            sol, grip_req, binding = self._solve(contacts, est)
            qp_ok = sol is not None and sol.ok
            if qp_ok:
                torques = self._torques(contacts, sol, perceptions, q, est)
            else:
                self._hopeless = self._best_case(contacts, est)
        t4 = time.perf_counter()
        timings["qp"] = t4 - t3
        # -- 4. check
        quality = self._quality(contacts, sol, grip_req, binding, torques, qp_ok, perceptions)
        t5 = time.perf_counter()
        timings["check"] = t5 - t4
        # -- 5. decide
        action, reason, grip = self._default(est, quality, in_contact, slipping, grip_req)
        targets = None
        if down:  # a sensor that stays down ends the grasp: no task decision, no re-plan
            action = "abort"
            reason = (
                f"sensor fault: no usable frame from {', '.join(down)} for "
                f"{max(self._stale_run[p] for p in down)} steps (max_stale_steps "
                f"{self.max_stale_steps})"
            )
        else:
            ctx = DecisionContext(
                t=float(t),
                step=self.steps,
                q=q,
                estimate=est,
                contacts=contacts,
                forces=sol,
                grip_required=grip_req,
                grip_command=grip,
                quality=quality,
                regrasps=self.regrasps,
                slipping=slipping,
                in_contact=in_contact,
                default_action=action,
                default_reason=reason,
                hand=self.hand,
            )
            decision = self.task.decide(ctx)
            if isinstance(decision, Decision):
                self._check_decision(decision)
                action, reason = decision.action, decision.reason or reason
                if decision.grip_force is not None:
                    grip = float(decision.grip_force)
                if decision.q_target is not None or decision.pad_targets:
                    targets = PlanTargets(
                        q=None if decision.q_target is None else _frozen(decision.q_target),
                        pad_targets={
                            k: _frozen(v) for k, v in (decision.pad_targets or {}).items()
                        },
                        method="task",
                        data=dict(decision.data),
                    )
            if action == "regrasp" and targets is None:
                t6 = time.perf_counter()
                targets = self._replan(est, q, grip)
                timings["replan"] = time.perf_counter() - t6
                if targets is None:
                    action, reason = "hold", reason + "; re-plan failed, holding"
        if faulty:
            reason += (
                f"; frame fault on {', '.join(faulty)}: no valid taxel, handled as a dropped "
                "frame (last perception reused)"
            )
        if repeated:
            reason += (
                f"; repeated frame on {', '.join(repeated)}: the timestamp of the pad's "
                "previous frame (last perception reused, not fused again)"
            )
        if action == "squeeze" and slipping:
            self.slips += 1
        self._grip = grip
        self._last_estimate = est
        self._was_in_contact = self._was_in_contact or all(in_contact.values())
        self.steps += 1
        self._last_t = t
        total = time.perf_counter() - t_start
        timings["total"] = total
        timings["cycle"] = total - timings["replan"] - timings["detect"]
        return PlanStep(
            t=float(t),
            action=action,
            reason=reason,
            grip_force=float(grip),
            detections=detections,
            perceptions=perceptions,
            stale=stale,
            estimate=est,
            contacts=contacts,
            forces=sol,
            torques=torques,
            quality=quality,
            targets=targets,
            slipping=slipping,
            timings=timings,
        )

    # ------------------------------------------------------------------ internals
    def _check_decision(self, decision: Decision) -> None:
        """A task's :class:`Decision` within what the planner may command: a grip up to
        the task's ``grip_max`` (the actuator or damage limit), a joint target of the
        hand's ``nq`` finite values, pad targets of the hand's pads as (3,) points [m]
        (a grip of 20 N past a 15 N limit, a NaN grip or a target of another hand went
        to the robot unchecked)."""
        where = f"{type(self.task).__name__}.decide(...)"
        gmax = float(self.task.grip_max)
        if decision.grip_force is not None and decision.grip_force > gmax:
            raise InputError(
                f"{where}.grip_force",
                decision.grip_force,
                f"a grip force in N up to the task's grip_max {gmax:g} N",
            )
        if decision.q_target is not None:
            as_array(f"{where}.q_target", decision.q_target, (self.hand.nq,))
        for p, x in (decision.pad_targets or {}).items():
            check_name(f"{where}.pad_targets key", p, self.hand.pad_names)
            as_array(f"{where}.pad_targets[{p!r}]", x, (3,))

    def _slip(self, perceptions, stale, poses) -> bool:
        """Slip: a patch at its friction/torsion limit, or the object moving on the pads.

        * load index ``|f_t| / (mu f_n) + |M| / (gamma f_n) >= slip_index`` on a pad;
        * both patch centroids moved by more than ``slip_distance`` since the last
          fresh frame, the same way in the hand frame (noise moves them independently);
        * both patches' principal axes turned by more than ``slip_angle`` the same way
          about the pinch axis (the tool pivots in the grasp).
        """
        mu = self._mu
        slip = False
        moves, turns = [], []
        for p, per in perceptions.items():
            if per is None or per.contact is None or stale.get(p, False):
                continue
            c = per.contact
            fn = max(float(c.normal_force), 1e-9)
            ft = math.hypot(c.total_force[0], c.total_force[1])
            a = math.sqrt(max(c.area, 1e-12) / math.pi)
            gamma = 3.0 * math.pi / 16.0 * mu * a
            # combined load index: the linear interaction of the two limits
            index = ft / (mu * fn) + abs(c.torsion) / (gamma * fn)
            if index >= self.slip_index:
                slip = True
            rot = poses[p].rotation
            cen = rot @ np.array([c.centroid[0], c.centroid[1], 0.0])
            ang = float(c.orientation)
            prev = self._last_centroids.get(p)
            if prev is not None:
                moves.append(cen - prev[0])
                d = (ang - prev[1] + np.pi / 2) % np.pi - np.pi / 2  # line angles
                # the pads face each other: a turn of the object about the pinch axis
                # shows with opposite signs about their normals
                turns.append(d if p == self.pads[0] else -d)
            self._last_centroids[p] = (cen, ang)
        if len(moves) == 2:
            m1, m2 = moves
            n1, n2 = float(np.linalg.norm(m1)), float(np.linalg.norm(m2))
            if min(n1, n2) > self.slip_distance and float(m1 @ m2) > 0.7 * n1 * n2:
                slip = True
        if (
            len(turns) == 2
            and turns[0] * turns[1] > 0
            and min(abs(turns[0]), abs(turns[1])) > self.slip_angle
        ):
            slip = True
        return slip

    def _at_planner_mu(self, contacts: tuple) -> tuple:
        """The task's contacts at the planner's friction (module docstring, step 1): a
        contact built with a larger ``mu`` than :attr:`mu` (the task's, when the named
        object's catalogue friction is the smaller) gets :attr:`mu`, its soft-finger
        ``gamma = (3 pi / 16) mu a`` scaled with it. (The tasks build their contacts
        with their own ``mu``: a screwdriver named the knob planned at the steel's
        0.7, not the smaller 0.5 the planner reported.)"""
        mu = self._mu
        if not any(c.mu > mu for c in contacts):
            return contacts
        from dataclasses import replace

        return tuple(
            c
            if c.mu <= mu
            else replace(
                c,
                mu=mu,
                torsion_coefficient=(
                    None if c.torsion_coefficient is None else c.torsion_coefficient * mu / c.mu
                ),
            )
            for c in contacts
        )

    def _solve(self, contacts, est):
        from ..grasp import ContactForceQP

        wrenches = np.atleast_2d(np.asarray(self.task.task_wrench_set(est), float))
        # widen by the COG uncertainty along the axis (torque of the weight moved by ds)
        std = est.cog_offset_std
        cap = float(getattr(self.task, "cog_uncertainty", 0.04))
        if self._cog_prior is not None:
            cap = min(cap, self._cog_prior)
        ds = cap if not math.isfinite(std) else min(self.uncertainty_sigmas * std, cap)
        if ds > 0:
            # the persistent load (the first row: the weight) with the COG moved by ds
            # along the axis; transient rows (disturbances) stay at the estimate
            a = np.asarray(est.axis_in_hand, float)
            w0 = wrenches[0]
            extra = []
            for sgn in (1.0, -1.0):
                w2 = w0.copy()
                w2[3:] += _cross3(sgn * ds * a, w0[:3])
                extra.append(w2)
            wrenches = np.vstack([wrenches, extra])
        if len(wrenches) > self.qp_wrenches:
            # solve only the hardest rows: load index |f| / mu + |tau_c| / gamma, with the
            # torque taken about the contacts' centre (what the torsion must carry)
            pos = np.array([c.position for c in contacts])
            c_rel = pos.mean(axis=0)
            gam = [c.torsion_coefficient for c in contacts if c.torsion_coefficient]
            gamma = (
                sum(gam) / len(gam)
                if gam
                else 0.5 * float((pos.max(axis=0) - pos.min(axis=0)).max() or 1e-3)
            )
            f = wrenches[:, :3]
            tau_c = wrenches[:, 3:] - np.stack(
                [
                    c_rel[1] * f[:, 2] - c_rel[2] * f[:, 1],
                    c_rel[2] * f[:, 0] - c_rel[0] * f[:, 2],
                    c_rel[0] * f[:, 1] - c_rel[1] * f[:, 0],
                ],
                axis=1,
            )
            index = np.sqrt((f * f).sum(axis=1)) / self._mu + np.sqrt(
                (tau_c * tau_c).sum(axis=1)
            ) / max(gamma, 1e-6)
            wrenches = wrenches[np.argsort(-index)[: self.qp_wrenches]]
        key = (len(contacts), tuple(c.model for c in contacts))
        fmax = float(self.task.grip_max)
        if self._qp is None or self._qp_key != key:
            self._qp = ContactForceQP(
                contacts,
                f_min=self.task.grip_min,
                f_max=fmax,
                objective=self.objective,
                n_edges=self.n_edges,
                grip_budget=fmax * len(contacts) if self.objective == "max_margin" else None,
            )
            self._qp_key = key
            self._qp_contacts = contacts
        elif self._qp_contacts is not None and _same_contacts(
            self._qp_contacts, contacts, self.contact_tolerance
        ):
            pass  # a held grasp: keep the solver's matrices
        else:
            self._qp.update_contacts(contacts)
            self._qp_contacts = contacts
        worst, req, binding = None, -math.inf, ()
        for w in wrenches:
            try:
                s = self._qp.solve(w)
            except SolverError:
                return None, math.nan, ("solver",)
            if not s.ok:
                return s, math.nan, s.binding
            r = float(np.max(s.normal_forces))
            if r > req:
                worst, req = s, r
        return worst, req, binding

    def _best_case(self, contacts, est) -> str:
        """Reason to abort at once, or "": can no grasp here ever hold the weight?

        Solves the QP for the first task wrench (the persistent load) with its moment
        about the contacts' centre removed (the COG as if between the pads): if even
        that needs more than ``grip_max``, no re-grasp can help (too heavy for the
        friction available).
        """
        w = np.atleast_2d(np.asarray(self.task.task_wrench_set(est), float))[0].copy()
        c_rel = np.mean([c.position for c in contacts], axis=0)
        w[3:] = _cross3(c_rel, w[:3])
        try:
            sol = self._qp.solve(w)
        except SolverError:
            return ""
        if sol.ok:
            return ""
        weight = float(np.linalg.norm(w[:3]))
        return (
            f"infeasible: the load {weight:.2f} N exceeds what friction can hold at the grip "
            f"limit even with the COG between the pads ({len(contacts)} pads x "
            f"{float(self.task.grip_max):.1f} N, mu {self._mu:.2f}; binding: "
            f"{', '.join(sol.binding) or 'friction'})"
        )

    def _torques(self, contacts, sol, perceptions, q, est):
        """tau = sum_i J_i^T [f_i; (p_i - o_i) x f_i + M_i n_i] [N m or N], (nv,).

        ``J_i``: the pad's Jacobian at its origin ``o_i`` (base axes); ``p_i`` the
        contact point (hand frame); the forces are those the pads apply to the object.
        Same map as :meth:`Hand.joint_torques`, with the Jacobians kept per ``q``.
        """
        names = [p for p in self.pads if perceptions.get(p) is not None and perceptions[p].contact]
        kin = self._kinematics(q)
        cog = np.asarray(getattr(est, "cog_in_hand", np.zeros(3)), float)
        tau = np.zeros(self.hand.nv)
        for name, c, f, m in zip(names, contacts, sol.forces, sol.torsions):
            r = c.position + cog - kin.poses[name].position
            w = np.concatenate([f, _cross3(r, f) + m * c.normal])
            tau += kin.jacobians[name].T @ w
        return tau

    def _kinematics(self, q):
        """Pad poses and Jacobians at ``q`` (kept while ``q`` does not change)."""
        qkey = q.tobytes()
        if self._kin_cache is None or self._kin_cache[0] != qkey:
            self._kin_cache = (qkey, self.hand.pad_kinematics(q))
        return self._kin_cache[1]

    def _quality(self, contacts, sol, grip_req, binding, torques, qp_ok, perceptions):
        closure, eps = False, 0.0
        if contacts and len(contacts) >= 2:
            # the contact geometry about the torque origin (the estimated COG): epsilon
            # is that of the wrenches about it (taken about the contacts' own centre,
            # a hex key's COG estimate moving 25 mm on begin_estimate kept the check
            # of the first grip, epsilon 0.128 against a fresh 0.050); and the
            # contacts' torsion coefficients (_QUALITY_GAMMA_TOLERANCE)
            key = np.array(
                [c.position for c in contacts] + [c.normal * self._normal_scale for c in contacts]
            )
            gamma = np.array([c.torsion_coefficient or 0.0 for c in contacts])
            # closure and epsilon depend on the friction too: a name that disagrees
            # lowers the contacts' mu (_at_planner_mu), and the check made at the
            # task's larger mu was reused for up to quality_refresh_steps steps
            mus = tuple(c.mu for c in contacts)
            cache = self._quality_cache
            if (
                cache is not None
                and cache.key.shape == key.shape
                and cache.mus == mus
                and self.steps - cache.step < self.quality_refresh_steps
                and np.all(
                    np.abs(gamma - cache.gamma)
                    <= _QUALITY_GAMMA_TOLERANCE * np.maximum(gamma, cache.gamma)
                )
                and _grasp_residual(cache.key, key) < self.quality_refresh_distance
            ):
                closure, eps = cache.closure, cache.epsilon
            else:
                from ..grasp import ferrari_canny, is_force_closure

                try:
                    # both on the forces the contacts can apply (soft torsion needs
                    # normal force): epsilon > 0 exactly when in closure
                    closure = bool(is_force_closure(contacts, n_edges=self.n_edges))
                    eps = (
                        float(
                            ferrari_canny(contacts, self.n_edges, self.torque_scale, "normal_bound")
                        )
                        if closure
                        else 0.0
                    )
                except Exception:  # noqa: BLE001 - qhull degeneracy: no closure
                    closure, eps = False, 0.0
                self._quality_cache = _QualityCheck(key, closure, eps, self.steps, gamma, mus)
        if torques is not None:
            ratio = float(np.max(np.abs(torques) / self.hand.torque_limits))
        else:
            ratio = math.nan
        fm = float(np.min(sol.friction_margins)) if qp_ok else math.nan
        tm_arr = sol.torsion_margins[np.isfinite(sol.torsion_margins)] if qp_ok else np.zeros(0)
        tm = float(np.min(tm_arr)) if tm_arr.size else math.nan
        return StabilityCheck(
            qp_ok=bool(qp_ok),
            force_closure=bool(closure) or not self.task.requires_closure,
            epsilon=float(eps),
            min_friction_margin=fm,
            min_torsion_margin=tm,
            torque_ratio=ratio,
            torque_ok=bool(math.isfinite(ratio) and ratio <= 1.0),
            grip_required=float(grip_req),
            binding=tuple(binding),
        )

    def _default(self, est, quality, in_contact, slipping, grip_req):
        task = self.task
        gmax, gmin = float(task.grip_max), float(task.grip_min)
        all_contact = all(in_contact.values())
        if not all_contact:
            if self._was_in_contact:
                lost = [p for p, c in in_contact.items() if not c]
                return "abort", f"contact lost on {', '.join(lost)}: object dropped", gmin
            return "squeeze", "closing on the object", max(self._grip, gmin)
        can_regrasp = self.regrasps < self.max_regrasps
        decided = self._decisive(est)
        off = abs(est.cog_offset) if decided else math.nan
        if not quality.qp_ok and self._hopeless:
            return "abort", self._hopeless, gmax
        if not quality.qp_ok:
            why = ", ".join(quality.binding) or "no admissible forces"
            if decided and off > self.recentre_tolerance and can_regrasp:
                return (
                    "regrasp",
                    f"grip needed exceeds {gmax:.1f} N ({why}); re-grasp toward the COG",
                    gmax,
                )
            self._infeasible_count += 1
            settled = est.n_frames >= 2 * self._min_frames or est.converged
            if settled and self._infeasible_count >= self.infeasible_patience:
                return (
                    "abort",
                    f"infeasible: no grip up to {gmax:.1f} N per pad holds the task wrenches "
                    f"(binding: {why}; weight {est.mass * np.linalg.norm(self.gravity_in_hand):.2f} N, "
                    f"mu {self._mu:.2f})",
                    gmax,
                )
            # the patch (hence the torsion a soft finger can carry) grows with the
            # grip: double it, re-checking each cycle, rather than jump to the limit
            grip = min(gmax, max(2.0 * self._grip, gmin))
            return "squeeze", f"no admissible forces yet ({why}): squeezing to {grip:.1f} N", grip
        self._infeasible_count = 0
        grip = min(gmax, max(gmin, self.safety_factor * grip_req))
        if grip < self._grip:  # relax slowly, tighten at once
            grip = self._grip + 0.3 * (grip - self._grip)
        if slipping:
            return "squeeze", "slip detected", min(gmax, max(grip, self.slip_squeeze * self._grip))
        if decided and off > self.recentre_tolerance and can_regrasp:
            return (
                "regrasp",
                f"grasp {off * 1e3:.2f} mm from the estimated COG (> {self.recentre_tolerance * 1e3:.1f} mm)",
                grip,
            )
        if not quality.torque_ok and math.isfinite(quality.torque_ratio):
            return "hold", f"torque ratio {quality.torque_ratio:.2f} > 1", grip
        if not decided and est.n_frames >= 4 * self._min_frames:
            # say why the hold does not re-centre: an object too light for the sensor
            # (a 0.4 g key: its weight within the pads' noise) never converges
            return (
                "hold",
                f"grasp stable; COG estimate not converged after {est.n_frames} frames "
                f"(+-{est.cog_offset_std * 1e3:.3g} mm)",
                grip,
            )
        return "hold", "grasp stable", grip

    def _decisive(self, est) -> bool:
        """Whether ``est`` may decide a re-grasp: converged, or (module docstring, step 5)
        ``regrasp_confidence`` errors beyond ``recentre_tolerance``, the error being
        the standard error and ``DECISIVE_BIAS`` together and at most
        ``DECISIVE_MAX_RELATIVE`` of the offset, over twice the estimator's
        ``min_frames`` frames, and not for the last re-grasp allowed (which waits for
        convergence). An error beyond the tolerance does not stop it: a Torx key read
        -23.3 +- 6.2 mm (true -22.4 mm, dead taxels' fills counted in the error), never
        converged to 10 % and was held there, a failure."""
        if est.converged:
            return True
        z, tol = self.regrasp_confidence, self.recentre_tolerance
        if z <= 0.0 or self.regrasps + 1 >= self.max_regrasps:
            return False
        if est.n_frames < 2 * self._min_frames:
            return False
        err = math.hypot(float(est.cog_offset_std), DECISIVE_BIAS)
        off = abs(est.cog_offset)
        return bool(off - z * err > tol and err <= DECISIVE_MAX_RELATIVE * off)

    def _replan(self, est, q, grip) -> PlanTargets | None:
        """Placement toward the estimated COG (casadi/IPOPT), IK as a fallback."""
        surf_fn = getattr(self.task, "grasp_surface", None)
        shift = est.cog_offset * np.asarray(est.axis_in_hand, float)
        poses = self.hand.pad_poses(q)
        pad_targets = {p: poses[p].position + shift for p in self.pads}
        if surf_fn is not None:
            try:
                surface, t_obj, cog_obj = surf_fn(est)
                from .placement import PlacementOptimizer, PlacementProblem

                if self._placement is None:
                    self._placement = PlacementOptimizer(
                        self.hand, self.pads, normal_tolerance=self.placement_normal_tolerance
                    )
                prob = PlacementProblem(surface, t_obj, cog_obj, grip_force=max(grip, 0.1))
                res = self._placement.solve(prob, q)
                if res.success:
                    return PlanTargets(
                        q=_frozen(res.q),
                        pad_targets={
                            p: _frozen(x) for p, x in zip(res.pads, res.pad_positions_in_hand)
                        },
                        method="placement",
                        shift_in_hand=_frozen(shift),
                        placement=res,
                    )
            except (SolverError, InputError):
                pass
        from ..hand import IKTarget

        try:
            ik = self.hand.solve_ik(
                [IKTarget(p, pad_targets[p], poses[p].normal) for p in self.pads], q
            )
        except (SolverError, InputError):
            return None
        if not ik.converged:
            return None
        return PlanTargets(
            q=_frozen(ik.q),
            pad_targets={p: _frozen(x) for p, x in pad_targets.items()},
            method="ik",
            shift_in_hand=_frozen(shift),
        )
