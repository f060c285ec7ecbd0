"""Quasi-static world of the button-press task: a crowned fingertip pad on a button panel.

What the world owns (the planner never sees it): the true pose of the
:class:`~tactile_grasp.objects.ButtonPanel` in the hand base frame, the travel of every
cap, the switch states, the sensor's fault realisation, and the execution error of
every commanded fingertip motion.

Model and assumptions (SI units):

* **Hand.** The Allegro right hand (Pinocchio, :class:`~tactile_grasp.hand.Hand`)
  presses with its index fingertip pad (``fingertip_16x16``). The panel faces the pad:
  its outward normal (+z of the panel frame) is the opposite of the pad normal at the
  hover pose. Every commanded pad position is tracked by IK (position + normal;
  outside the finger's workspace, the nearest pose it reaches); the joint
  configuration gives the true pad pose by forward kinematics and the static joint
  torques ``tau = J^T f`` of the contact force. The contact model below assumes
  the pad faces the panel squarely (the IK holds the normal to < 0.1 deg over the
  default-fault trials); a command the hand can only reach with the pad tilted more
  than ``MAX_PAD_TILT`` from the press normal (a position outside the finger's
  workspace, where the joint limits bend the pad away) is not simulated:
  :meth:`ButtonWorld.move_pad` raises :class:`PadTiltError` and the trial ends on it.
* **Fingertip crown.** A real fingertip is crowned: its surface lies
  ``r^2 / (2 R_f)`` behind the pad plane at a distance ``r`` from the pad centre
  (``R_f = crown_radius``, 20 mm by default, the low end of fingertip crowns of 20-30 mm). For an elastic half-space the contact
  between a curved pad and a rigid body equals the contact between a flat pad and the
  body with the gap increased by the crown, so :class:`CrownedPanel` adds
  ``r^2 / (2 R_f)`` to the undeformed gap of every cap (normals unchanged; small
  slopes, as in Hertz theory).
* **Contact.** The sensor simulator (:class:`~tactile_grasp.sensor.PadSimulator`) solves
  the elastic contact of the pad with all caps at once under displacement control
  (the finger's depth into the panel), giving the frame and the pressure on each cap.
* **Switches.** Each cap moves only along the panel normal. Its travel ``delta_i``
  satisfies the quasi-static equilibrium ``F_i(delta) = S_i(delta_i)`` of its own
  micro-switch (:class:`~tactile_grasp.objects.MicroSwitch`: preload, pre-travel gap,
  effective travel, over-travel, hard stop), where ``F_i`` is the contact pressure
  integrated over cap ``i`` (below the preload a cap stays on its top stop); the caps
  are coupled through the pad. The undeformed gap is sampled once per step (a cap's
  travel raises its part of the gap by the travel), then a damped Newton iteration
  per cap, ``delta_i += 0.9 (F_i - S_i) / (k_i + S_i')`` with the contact stiffness
  ``k_i`` of the last secant (start: a flat punch of the contact's area, ``2 E* a``)
  and steps of at most 0.25 mm, runs elastic solves until the force residual is below
  5 mN. A switch has *triggered* once its cap travel reaches the trigger travel at
  any time of the trial, and is *damaged* once its force reaches the damage force.
* **Friction.** The finger presses along its normal and moves laterally only when lifted
  off, so no tangential load is applied (the shear in the frames is the wrapping
  force of the fillets).
* **Sensor faults.** ``faults="none"``: ideal frames at the reference temperature.
  ``"default"``/``"harsh"``: the :class:`~tactile_grasp.sensor.TactileSensor` preset,
  the pad at ``+10 K`` (``+20 K`` harsh) with a calibration run before the trial
  (temperature compensation is applied by the planner), and 1 frame in 20 (1 in 10)
  dropped at random.
* **Execution error.** A commanded lateral move of length ``s`` lands with a Gaussian
  error of standard deviation ``execution_error + execution_error_rel * s`` per
  in-plane axis; moves along the normal are exact (the finger's position control
  repeats well on one axis).

References: Johnson, *Contact Mechanics* (1985) §4 (equivalent gap of curved bodies);
paper Eq. 4 (F = P A).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import (
    as_array,
    check_int,
    check_name,
    check_nonnegative,
    check_positive,
    check_range,
    check_seed,
)
from ..exceptions import InputError, OutOfRangeError
from ..objects import ButtonCap, ButtonPanel, SwitchState, get_object, homogeneous, rotation_z
from ..objects.shapes import CompositeShape, Shape, TransformedShape
from ..sensor import get_pad

__all__ = [
    "MAX_PAD_TILT",
    "PadTiltError",
    "ButtonWorldConfig",
    "ButtonObservation",
    "ButtonWorld",
    "CrownedPanel",
    "PanelContactObject",
    "FAULT_TEMPERATURE_RISE",
    "FAULT_DROP_RATE",
]

#: The largest angle [rad] between the achieved pad normal and the press normal that
#: the world simulates: its contact and switch model take the pad facing the panel
#: (the travel's gap change is exact for a square press). The index finger has 4
#: joints for the 5 constraints of a position and a normal, so its IK trades them
#: (``_IK_ANGLE_WEIGHT``): over 6 trials of each button at faults none / default the
#: pad stayed within 0.1 deg. A position outside the finger's workspace ends at the
#: nearest pose it reaches, mostly square (20 mm beside the hover pose in the weak
#: direction: 0.14 deg, 11.5 mm short), which the world simulates; pressed far past the
#: panel as well, the finger bends the pad (10 mm beside and 30 mm deep: 16.5 deg),
#: which it refuses. Harsh trials (phantom contacts, cap fits 5 mm off) refused 1 of 18
#: (before: 3 of 18 with a fixed count of damped IK steps, 9 of 18 bent 5-83 deg and
#: simulated as they were with the undamped steps, one of them ending the run with
#: the irregular cap's surface refusing its 33 deg pose).
MAX_PAD_TILT = math.radians(2.0)
#: damping [m] of the world's IK steps (:meth:`ButtonWorld._track`; without it the
#: steps at the joint limits overshot and diverged on targets out of reach)
_IK_DAMPING = 1e-4
#: [m/rad]: weight of the pad normal's residual against the position's in those steps
_IK_ANGLE_WEIGHT = 0.02
#: the largest joint step [rad] of one IK step
_IK_MAX_STEP = 0.2
#: the IK stops when no joint moves more than this [rad] in a step ...
_IK_STEP_TOL = 1e-9
#: ... or after this many steps (a small move takes a few; ~0.5 ms median per move)
_IK_MAX_ITER = 200


class PadTiltError(OutOfRangeError):
    """A commanded pad position that the hand reaches only with the pad tilted more
    than :data:`MAX_PAD_TILT` from the press normal (outside the finger's workspace).

    :meth:`ButtonWorld.move_pad` raises it before moving: the world stays at its last
    pose. A closed loop that commands it ends its trial on it (a failure with
    :attr:`reason`), as on an :class:`~tactile_grasp.sensor.simulator.IndentationLimitError`.

    Attributes:
        tilt: the angle between the pad normal the IK reaches and the press normal [rad].
        limit: :data:`MAX_PAD_TILT` [rad].
        miss: distance from the position the motion aimed at (the command plus its
            lateral execution error) to the one the IK reaches [m].
    """

    def __init__(self, target, tilt: float, miss: float):
        self.tilt = float(tilt)
        self.limit = MAX_PAD_TILT
        self.miss = float(miss)
        super().__init__(
            "position_in_hand",
            np.round(np.asarray(target, float), 6).tolist(),
            f"a pad position the hand reaches with the pad within {self.limit:.4g} rad of "
            "the press normal",
            f"the IK tilts it {self.tilt:.4g} rad and misses the position by {self.miss:.3g} m",
        )

    @property
    def reason(self) -> str:
        """A trial's failure reason, in degrees and mm: ``"out of reach: ..."``."""
        return (
            f"out of reach: the hand gets to the commanded pad position only with the pad "
            f"bent {math.degrees(self.tilt):.1f} deg off the press normal (limit "
            f"{math.degrees(self.limit):.1f} deg), {self.miss * 1e3:.1f} mm short of it"
        )


#: Pad temperature above the sensor's reference per fault preset [K].
FAULT_TEMPERATURE_RISE = {"none": 0.0, "default": 10.0, "harsh": 20.0}
#: Probability that a frame is dropped per fault preset [-].
FAULT_DROP_RATE = {"none": 0.0, "default": 1.0 / 20.0, "harsh": 1.0 / 10.0}


class CrownedPanel(Shape):
    """All panel caps, each lowered by its travel, seen by a crowned fingertip.

    Panel frame: x, y in the panel plane, z out of the panel (towards the finger),
    unpressed cap tops at z = 0. Cap ``i`` sits at ``z = -travel[i]``. The crown adds
    ``(x^2 + y^2) / (2 R_f)`` [m] to the height over every pad point (x, y) [m] (pad
    frame, origin at the pad centre), see the module doc.

    Args:
        panel: the button panel.
        travel: (n_buttons,) cap travels [m] (>= 0).
        crown_radius: fingertip crown radius R_f [m] (``inf``: a flat pad).
    """

    def __init__(self, panel: ButtonPanel, travel: np.ndarray, crown_radius: float):
        self.panel = panel
        r = float(crown_radius)
        if not r > 0.0:  # inf (a flat pad) is allowed
            raise InputError("crown_radius", crown_radius, "a radius > 0 m (inf: flat)")
        self.crown_radius = r
        self._parts = []
        for i, b in enumerate(panel.buttons):
            c = b.cap
            cap = ButtonCap(c.outline, c.fillet_radius, c.height, face_base=10 * i, name=b.name)
            place = homogeneous(
                rotation_z(b.angle), [b.centre_in_panel[0], b.centre_in_panel[1], 0.0]
            )
            self._parts.append(TransformedShape(cap, place))
        self.inner = CompositeShape(self._parts)
        self.face_names = self.inner.face_names
        self.travel = np.zeros(len(panel.buttons))
        self.set_travel(travel)

    def set_travel(self, travel: np.ndarray) -> None:
        """Move the caps to the travels ``travel`` (n_buttons,) [m] (>= 0)."""
        travel = np.asarray(travel, float)
        if travel.shape != (len(self.panel.buttons),) or np.any(travel < 0):
            raise InputError("travel", travel, f"({len(self.panel.buttons)},) travels >= 0 m")
        self.travel = travel.copy()
        for part, d in zip(self._parts, self.travel):
            part.transform = part.transform.copy()
            part.transform[2, 3] = -d

    def _surface(self, x, y, tf):
        h, n, f = self.inner._surface(x, y, tf)
        if np.isfinite(self.crown_radius):
            h = h + (x * x + y * y) / (2.0 * self.crown_radius)
        return h, n, f

    def _lowest_z(self, tf):
        return self.inner._lowest_z(tf)

    def _bounds_xy(self, tf):
        return self.inner._bounds_xy(tf)

    def volume(self) -> float:
        return self.inner.volume()

    def centroid(self) -> np.ndarray:
        return self.inner.centroid()


@dataclass(frozen=True, eq=False)
class PanelContactObject:
    """The panel as an object for :func:`~tactile_grasp.sensor.simulate` (duck-typed
    catalogue object: name, shape, material, COG and axis).

    Attributes:
        name: the target button's name (labels of the truth boxes).
        shape: a :class:`CrownedPanel`.
        material: cap material (ABS).
        cog_in_object: (3,) the target cap's centre [m], panel frame.
        principal_axis_in_object: (3,) the target cap's long axis [-], panel frame.
    """

    name: str
    shape: Shape
    material: Any
    cog_in_object: np.ndarray
    principal_axis_in_object: np.ndarray


@dataclass(frozen=True)
class ButtonWorldConfig:
    """Parameters of the button world (SI units).

    Attributes:
        hand: hand name (``"allegro_right"``).
        pad: pad that presses (``"index"``).
        crown_radius: fingertip crown radius R_f [m].
        max_offset: the approach misses the cap centre by up to this per panel axis [m]
            (uniform).
        angle_error: the panel's true in-plane angle differs from the nominal one by up
            to this [rad] (uniform).
        hover: stand-off of the pad above the cap tops at the hover pose [m].
        execution_error: lateral execution error, constant part (std per axis) [m].
        execution_error_rel: lateral execution error per metre moved [-].
        dt: time per loop cycle [s].
        equilibrium_tol: equilibrium tolerance [m] of travel, applied as a force residual
            of 1 N/mm times it (5 mN by default).
        max_equilibrium_iter: Newton iterations per step at most.
        offset: a fixed approach offset (true minus nominal cap centre, panel axes)
            [m] instead of the random one (tests and demonstrations).
    """

    hand: str = "allegro_right"
    pad: str = "index"
    crown_radius: float = 20e-3
    max_offset: float = 3e-3
    angle_error: float = np.deg2rad(3.0)
    hover: float = 1.0e-3
    execution_error: float = 0.08e-3
    execution_error_rel: float = 0.05
    dt: float = 0.01
    equilibrium_tol: float = 5e-6
    max_equilibrium_iter: int = 30
    offset: tuple[float, float] | None = None

    def __post_init__(self):
        check_positive("crown_radius", self.crown_radius, "m")
        # an approach miss beyond 50 mm leaves the panel (a miss in mm typed as m)
        check_range("max_offset", self.max_offset, 0.0, 0.05, unit="m")
        check_nonnegative("angle_error", self.angle_error, "rad")
        check_nonnegative("hover", self.hover, "m")
        check_nonnegative("execution_error", self.execution_error, "m")
        check_nonnegative("execution_error_rel", self.execution_error_rel)
        check_positive("dt", self.dt, "s")
        check_positive("equilibrium_tol", self.equilibrium_tol, "m")
        check_int("max_equilibrium_iter", self.max_equilibrium_iter, 1, "Newton iterations")
        if self.offset is not None:
            off = as_array("offset", self.offset, (2,))
            if not np.all(np.abs(off) <= 0.05):
                raise InputError("offset", off.tolist(), "a miss of at most 0.05 m per panel axis")
            object.__setattr__(self, "offset", (float(off[0]), float(off[1])))


@dataclass(frozen=True, eq=False)
class ButtonObservation:
    """What one world step produced.

    Attributes:
        t: time [s].
        q: hand configuration [rad].
        frame: the measured frame (None when dropped).
        ideal_frame: the noise-free frame (truth, for tests and the viewer).
        depth: true depth of the pad centre below the unpressed cap-top plane [m].
        cap_forces: button name -> normal force on its cap [N].
        travels: button name -> cap travel [m].
        states: button name -> :class:`~tactile_grasp.objects.SwitchState` now.
        contact_force_in_hand: (3,) force the pad applies to the panel [N], hand frame.
        joint_torques: (nv,) static joint torques of that force [N m].
        transform_panel_to_pad: (4, 4) true panel pose in the pad frame.
        equilibrium_iterations: elastic solves used by the equilibrium.
    """

    t: float
    q: np.ndarray
    frame: Any
    ideal_frame: Any
    depth: float
    cap_forces: dict[str, float]
    travels: dict[str, float]
    states: dict[str, SwitchState]
    contact_force_in_hand: np.ndarray
    joint_torques: np.ndarray
    transform_panel_to_pad: np.ndarray
    equilibrium_iterations: int = 0


class ButtonWorld:
    """The button panel, the hand and the pad sensor for one seeded trial.

    Args:
        target: the button to press (``button_rect``, ``button_round``,
            ``button_irregular``).
        seed: trial seed (offset, angle, sensor faults, drops, execution error).
        faults: ``"none"``, ``"default"`` or ``"harsh"``.
        config: :class:`ButtonWorldConfig`.
        panel: the panel (default :meth:`ButtonPanel.default`, 9 mm pitch).
        hand: a loaded :class:`~tactile_grasp.hand.Hand` to reuse (else loaded).

    Attributes:
        nominal_transform_panel_to_hand: the panel pose the planner is given (its map:
            target cap centre under the hover pose, nominal angle).
        transform_panel_to_hand: the true pose (offset and angle error applied).
        calibration: the sensor calibration (None for ``faults="none"``).
        hover_q: configuration of the hover pose.
    """

    def __init__(
        self,
        target: str,
        seed: int,
        faults: str = "none",
        config: ButtonWorldConfig | None = None,
        panel: ButtonPanel | None = None,
        hand: Any = None,
    ):
        from ..hand import Hand
        from ..sensor import PadSimulator, TactileSensor, calibrate
        from .trial import FAULT_PRESETS, TASKS

        check_name("target", target, TASKS["button"])
        check_name("faults", faults, FAULT_PRESETS)
        self.config = config or ButtonWorldConfig()
        cfg = self.config
        self.panel = panel or ButtonPanel.default()
        check_name("target", target, self.panel.names)
        self.target = target
        self.target_index = self.panel.names.index(target)
        self.seed = check_seed("seed", seed)
        self.faults = faults
        ss = np.random.SeedSequence([self.seed, 0xB077])
        s_pose, s_sensor, s_drop, s_exec, s_calib = ss.spawn(5)
        rng = np.random.default_rng(s_pose)
        self._drop_rng = np.random.default_rng(s_drop)
        self._exec_rng = np.random.default_rng(s_exec)
        self.hand = hand if hand is not None else Hand.load(cfg.hand)
        check_name("pad", cfg.pad, self.hand.pad_names)
        self.pad_name = cfg.pad
        self.pad = get_pad(self.hand.pad(cfg.pad).preset)
        self.simulator = PadSimulator(self.pad, warm_start=True)
        self._shape = CrownedPanel(self.panel, np.zeros(len(self.panel.buttons)), cfg.crown_radius)
        self.material = get_object(target).material
        # -- the hover pose: the index finger flexed, its pad facing the panel
        q0 = self.hand.home().copy()
        names = self.hand.joint_names
        for j, v in (("joint_1.0", 0.6), ("joint_2.0", 0.6), ("joint_3.0", 0.4)):
            if j in names:
                q0[names.index(j)] = v
        pose = self.hand.pad_pose(cfg.pad, q0)
        self.hover_q = q0
        self._press_normal = np.asarray(pose.normal, float).copy()  # hand frame
        # nominal panel: target cap centre under the pad, cap tops `hover` below the pad,
        # panel +z against the pad normal, nominal in-plane angle random
        nominal_angle = float(rng.uniform(-np.pi, np.pi))
        b = self.panel.button(target)
        top_centre = pose.position + cfg.hover * self._press_normal
        self._align = _align_z(-self._press_normal)
        self.nominal_transform_panel_to_hand = _panel_pose(
            self._align, b.centre_in_panel, nominal_angle, top_centre
        )
        # truth: offset (panel axes, up to max_offset each) and an angle error
        offset = rng.uniform(-cfg.max_offset, cfg.max_offset, 2)
        if cfg.offset is not None:
            offset = np.asarray(cfg.offset, float).reshape(2)
        d_angle = float(rng.uniform(-cfg.angle_error, cfg.angle_error))
        self.true_offset = offset  # target centre - nominal centre, panel axes [m]
        self.true_angle_error = d_angle
        R_nom = self.nominal_transform_panel_to_hand[:3, :3]
        shift = R_nom @ np.array([offset[0], offset[1], 0.0])
        self.transform_panel_to_hand = _panel_pose(
            self._align, b.centre_in_panel, nominal_angle + d_angle, top_centre + shift
        )
        # -- sensor
        self.temperature = 293.15 + FAULT_TEMPERATURE_RISE[faults]
        self.drop_rate = FAULT_DROP_RATE[faults]
        self.calibration = None
        self.sensor = None
        if faults != "none":
            sensor_seed = int(s_sensor.generate_state(1)[0])
            self.sensor = TactileSensor(self.pad, faults, seed=sensor_seed)
            self.temperature = (
                self.sensor.faults.reference_temperature + FAULT_TEMPERATURE_RISE[faults]
            )
            self.calibration = calibrate(
                self.sensor, seed=int(s_calib.generate_state(1)[0]), start_time=-100.0
            )
        # -- state
        n = len(self.panel.buttons)
        self.travel = np.zeros(n)
        self.t = 0.0
        self.q = self.hover_q.copy()
        self.ever_triggered = np.zeros(n, bool)
        self.ever_damaged = np.zeros(n, bool)
        self.max_force = np.zeros(n)
        self.peak_force = 0.0
        self.solves = 0
        self.converged = True
        self.unconverged_steps = 0
        self.last: ButtonObservation | None = None

    # ------------------------------------------------------------------ geometry
    @property
    def press_normal_in_hand(self) -> np.ndarray:
        """Direction the pad presses along (its normal at the hover pose), hand frame."""
        return self._press_normal.copy()

    def task(self, start: np.ndarray | None = None, **options: Any):
        """The :class:`~tactile_grasp.tasks.button.ButtonTask` a planner gets for this
        world: what it may know (the target, the hand and pad, the panel's nominal pose,
        the press normal), starting at ``start`` (default: the hover pose's pad
        position, hand frame [m]); ``options`` go to the task."""
        from ..tasks.button import ButtonTask

        return ButtonTask(
            self.target,
            self.hand,
            self.pad_name,
            self.panel,
            self.nominal_transform_panel_to_hand,
            self.press_normal_in_hand,
            self.pad_pose(self.hover_q).position if start is None else start,
            **options,
        )

    def pad_pose(self, q: np.ndarray | None = None):
        """Pad pose in the hand frame for ``q`` (default: the current configuration)."""
        return self.hand.pad_pose(self.pad_name, self.q if q is None else q)

    def transform_panel_to_pad(self, q: np.ndarray | None = None) -> np.ndarray:
        """True 4x4 panel pose in the pad frame."""
        return np.linalg.inv(self.pad_pose(q).transform) @ self.transform_panel_to_hand

    def true_cap_centre_in_hand(self, name: str | None = None) -> np.ndarray:
        """True centre of a cap's top face (unpressed) in the hand frame [m]."""
        b = self.panel.button(name or self.target)
        p = np.array([b.centre_in_panel[0], b.centre_in_panel[1], 0.0, 1.0])
        return (self.transform_panel_to_hand @ p)[:3]

    # ------------------------------------------------------------------ motion
    def move_pad(self, position_in_hand: np.ndarray, lateral: bool | None = None):
        """Execute a pad motion and settle the world; returns a :class:`ButtonObservation`.

        Args:
            position_in_hand: commanded pad-origin position [m], hand frame (the pad
                keeps pointing along :attr:`press_normal_in_hand`).
            lateral: apply the lateral execution error (default: when the command moves
                the pad by more than 50 um in the panel plane).

        Raises:
            IndentationLimitError: the pad would indent the panel
                ``INDENTATION_LIMIT`` elastomer thicknesses or more
                (:mod:`tactile_grasp.sensor.simulator`); the world has moved and cannot
                give a frame there: a trial ends on it (``error.reason``).
            PadTiltError: the hand reaches the position only with the pad tilted more
                than :data:`MAX_PAD_TILT` from the press normal; the world stays at
                its last pose (that one is not simulated): a trial ends on it.
        """
        cfg = self.config
        target = as_array("position_in_hand", position_in_hand, (3,)).copy()
        current = self.pad_pose().position
        n = self._press_normal
        move = target - current
        move_lat = move - (move @ n) * n
        s = float(np.linalg.norm(move_lat))
        if lateral is None:
            lateral = s > 5e-5
        if lateral:
            sigma = cfg.execution_error + cfg.execution_error_rel * s
            e = self._exec_rng.normal(0.0, sigma, 3)
            target = target + (e - (e @ n) * n)
        q = self._track(target, n)
        pose = self.pad_pose(q)
        tilt = math.acos(float(np.clip(pose.rotation[:, 2] @ n, -1.0, 1.0)))
        if tilt > MAX_PAD_TILT:
            miss = float(np.linalg.norm(target - pose.position))
            raise PadTiltError(position_in_hand, tilt, miss)
        self.q = q
        return self.settle()

    def _track(self, position: np.ndarray, normal: np.ndarray) -> np.ndarray:
        """Differential IK from the current q: pad origin to ``position`` [m] with its
        normal along ``normal``, by damped least squares on position and normal (damping
        ``_IK_DAMPING``, steps of at most ``_IK_MAX_STEP`` rad per joint, joint limits by
        clipping) until the step falls below ``_IK_STEP_TOL`` (at most ``_IK_MAX_ITER``
        steps; small moves take a few). The 4-joint finger cannot hold both exactly: the
        result is the weighted least-squares compromise (``_IK_ANGLE_WEIGHT``), and for a
        position outside the finger's workspace the nearest pose it reaches. Undamped
        Gauss-Newton steps (before) overshot at the joint limits and bent the pad 16-83
        deg off the normal on such commands; a fixed count of damped steps judged poses
        it had not reached yet."""
        q = self.q.copy()
        lo, hi = self.hand.lower_limits, self.hand.upper_limits
        w_ang = _IK_ANGLE_WEIGHT
        damp = np.eye(6) * _IK_DAMPING**2
        for _ in range(_IK_MAX_ITER):
            kin = self.hand.pad_kinematics(q)
            pose = kin.poses[self.pad_name]
            jac = kin.jacobians[self.pad_name]
            z = pose.rotation[:, 2]
            e_p = position - pose.position
            e_n = np.cross(z, normal)
            if np.linalg.norm(e_p) < 1e-8 and np.linalg.norm(e_n) < 1e-6:
                break
            proj = np.eye(3) - np.outer(z, z)
            J = np.vstack([jac[:3], w_ang * proj @ jac[3:]])
            r = np.concatenate([e_p, w_ang * e_n])
            dq = J.T @ np.linalg.solve(J @ J.T + damp, r)
            big = float(np.max(np.abs(dq)))
            if big > _IK_MAX_STEP:
                dq *= _IK_MAX_STEP / big
            q_new = np.clip(q + dq, lo, hi)
            moved = float(np.max(np.abs(q_new - q)))
            q = q_new
            if moved < _IK_STEP_TOL:
                break
        return q

    def settle(self) -> ButtonObservation:
        """Advance time by one cycle at the current configuration and return the frame."""
        self.t += self.config.dt
        obs = self._observe()
        self.last = obs
        return obs

    # ------------------------------------------------------------------ physics
    def _object(self) -> PanelContactObject:
        b = self.panel.buttons[self.target_index]
        return PanelContactObject(
            name=self.target,
            shape=self._shape,
            material=self.material,
            cog_in_object=np.array([b.centre_in_panel[0], b.centre_in_panel[1], 0.0]),
            principal_axis_in_object=np.array([np.cos(b.angle), np.sin(b.angle), 0.0]),
        )

    def _equilibrium(self, T_geom: np.ndarray, depth: float) -> int:
        """Cap travels in equilibrium with the pad at ``depth`` [m]; returns the number of
        elastic solves. The undeformed gap is sampled once: a cap's travel along the
        panel normal raises its gap by the travel divided by the normal's pad-z
        component (exact for a translation of the cap when the panel faces the pad
        squarely; the pad's tilt stays below ``MAX_PAD_TILT``, 2°: a pose bent more is
        refused as out of reach)."""
        cfg = self.config
        sim = self.simulator
        self._shape.set_travel(np.zeros_like(self.travel))
        sample = self._shape.surface_below(sim.x, sim.y, T_geom)
        cos_t = max(abs(float(T_geom[2, 2])), 1e-6)
        fid = np.asarray(sample.face_id)
        owner = np.where(fid >= 0, fid // 10, -1)
        h0 = np.asarray(sample.height, float) + sim.drop
        nb = len(self.panel.buttons)
        idx = np.where(owner >= 0, owner, nb).ravel()
        E_star = sim.pad.E / (1.0 - sim.pad.nu**2)
        solver = sim.solver(E_star)
        sw = [b.switch for b in self.panel.buttons]
        p0 = None
        solves = 0
        k_sec = None
        prev = None
        self.converged = False
        for _ in range(cfg.max_equilibrium_iter):
            lift = np.concatenate([self.travel, [0.0]])[idx].reshape(h0.shape) / cos_t
            sol = solver.solve(  # the grid is the pad: a press may reach its edge
                h0 + lift, approach=depth, tol=sim.tol, initial_pressure=p0, edge="ignore"
            )
            solves += 1
            p = sol.pressure
            p0 = p if p.sum() > 0 else None
            forces = np.bincount(idx, weights=p.ravel(), minlength=nb + 1)[:nb] * solver.cell_area
            areas = np.bincount(idx, weights=(p > 0).ravel(), minlength=nb + 1)[:nb]
            areas = areas * solver.cell_area
            # force residual: contact force minus the switch force at the travel
            # (below the preload a cap at zero travel holds any force up to it)
            s_force = np.array([float(s_.force_at(d)) for s_, d in zip(sw, self.travel)])
            r = forces - s_force
            r = np.where((self.travel <= 0.0) & (r < 0.0), 0.0, r)
            r = np.where((self.travel <= 0.0) & (forces <= s_force), 0.0, r)
            if np.max(np.abs(r)) <= cfg.equilibrium_tol * 1e3:  # [N]: 1 mN per um
                self.converged = True
                break
            # stiffness of each cap's contact (flat punch of its area, refined by the
            # secant of the last iteration) in parallel with its switch's stiffness
            k_fp = 2.0 * E_star * np.sqrt(np.maximum(areas, 1e-8) / np.pi)
            k = k_fp if k_sec is None else k_sec
            if prev is not None:
                dd = self.travel - prev[0]
                df = forces - prev[1]
                ok = np.abs(dd) > 1e-7
                sec = np.where(ok, -df / np.where(ok, dd, 1.0), k)
                k = np.where(ok & (sec > 0.2 * k_fp), np.minimum(sec, 5.0 * k_fp), k_fp)
            k_sec = k
            s_k = np.array(
                [
                    (float(s_.force_at(d + 1e-6)) - f0) / 1e-6
                    for s_, d, f0 in zip(sw, self.travel, s_force)
                ]
            )
            step = np.clip(0.9 * r / (k + s_k), -0.25e-3, 0.25e-3)
            prev = (self.travel.copy(), forces.copy())
            self.travel = np.maximum(0.0, self.travel + step)
        sim._last_pressure = p0
        return solves

    def _observe(self) -> ButtonObservation:
        T = self.transform_panel_to_pad()
        # plane of the unpressed cap tops in the pad frame: put it through the pad origin
        n_p = T[:3, 2]
        o = T[:3, 3]
        z0 = float(n_p @ o / n_p[2]) if abs(n_p[2]) > 1e-9 else 0.0
        depth = max(-z0, 0.0)
        T_geom = T.copy()
        T_geom[2, 3] -= z0
        iters = 0
        if depth <= 0.0:
            self.travel[:] = 0.0
        else:
            iters = self._equilibrium(T_geom, depth)
            if not self.converged:
                self.unconverged_steps += 1
        # the frame of the settled state (the sensor simulator, warm-started)
        self._shape.set_travel(self.travel)
        frame = self.simulator.simulate(
            self._object(), T_geom, depth=depth, temperature=self.temperature, timestamp=self.t
        )
        self.solves += iters + 1
        fl = self.simulator.last_field
        fidf = fl.face_id
        own = np.where(fidf >= 0, fidf // 10, -1)
        nbt = len(self.panel.buttons)
        forces = (
            np.bincount(
                np.where(own >= 0, own, nbt).ravel(), weights=fl.pressure.ravel(), minlength=nbt + 1
            )[:nbt]
            * fl.cell_area
        )
        # switch states and bookkeeping
        states = {}
        for i, (b, f) in enumerate(zip(self.panel.buttons, forces)):
            st = b.switch.state(travel=float(self.travel[i]))
            if f >= b.switch.damage_force:
                st = SwitchState.DAMAGED
            states[b.name] = st
            if st is not SwitchState.UNTRIGGERED:
                self.ever_triggered[i] = True
            if st is SwitchState.DAMAGED:
                self.ever_damaged[i] = True
            self.max_force[i] = max(self.max_force[i], float(f))
        total = float(np.sum(forces))
        self.peak_force = max(self.peak_force, total)
        # the measured frame
        measured = frame
        if self.sensor is not None:
            measured = self.sensor.read(frame, temperature=self.temperature, timestamp=self.t)
        if self.drop_rate > 0.0 and self._drop_rng.random() < self.drop_rate:
            measured = None
        # contact force on the panel, hand frame, and the joint torques
        pose = self.pad_pose()
        f_pad = frame.forces.reshape(-1, 3).sum(axis=0)  # (fx, fy, fn) on the pad
        f_on_pad_hand = pose.rotation @ np.array([f_pad[0], f_pad[1], -f_pad[2]])
        f_on_panel = -f_on_pad_hand
        tau = self.hand.joint_torques({self.pad_name: f_on_panel}, self.q)
        return ButtonObservation(
            t=self.t,
            q=self.q.copy(),
            frame=measured,
            ideal_frame=frame,
            depth=depth,
            cap_forces={b.name: float(f) for b, f in zip(self.panel.buttons, forces)},
            travels={b.name: float(d) for b, d in zip(self.panel.buttons, self.travel)},
            states=states,
            contact_force_in_hand=f_on_panel,
            joint_torques=tau,
            transform_panel_to_pad=T,
            equilibrium_iterations=iters,
        )

    def viewer_object(self) -> PanelContactObject:
        """The panel as one object for viewers (all caps unpressed, panel frame)."""
        b = self.panel.button(self.target)
        return PanelContactObject(
            name=self.target,
            shape=self.panel.shape(),
            material=self.material,
            cog_in_object=np.array([b.centre_in_panel[0], b.centre_in_panel[1], 0.0]),
            principal_axis_in_object=np.array([np.cos(b.angle), np.sin(b.angle), 0.0]),
        )

    # ------------------------------------------------------------------ outcome
    @property
    def triggered(self) -> tuple[str, ...]:
        """Buttons that triggered at any time so far."""
        return tuple(n for n, t in zip(self.panel.names, self.ever_triggered) if t)

    @property
    def damaged(self) -> tuple[str, ...]:
        """Buttons that reached their damage force at any time so far."""
        return tuple(n for n, t in zip(self.panel.names, self.ever_damaged) if t)


def _align_z(z_axis: np.ndarray) -> np.ndarray:
    """A rotation whose third column is the unit vector ``z_axis``."""
    z = np.asarray(z_axis, float) / np.linalg.norm(z_axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = helper - (helper @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _panel_pose(
    align: np.ndarray, centre_in_panel: np.ndarray, angle: float, top_centre_in_hand: np.ndarray
) -> np.ndarray:
    """transform_panel_to_hand: panel z along ``align``'s z, rotated by ``angle`` [rad]
    about it, and the point ``(centre_in_panel, 0)`` at ``top_centre_in_hand`` [m]."""
    R = align @ rotation_z(angle)
    c = np.array([centre_in_panel[0], centre_in_panel[1], 0.0])
    return homogeneous(R, np.asarray(top_centre_in_hand, float) - R @ c)
