"""Quasi-static pinch world: a two-pad gripper holding a rigid tool against gravity.

The world owns the truth (the object's pose in the hand base frame, its mass and
friction, the applied grip) and produces what the robot measures: one tactile frame
per pad from the pad simulator (:mod:`tactile_grasp.sensor.simulate`), passed through a
seeded :class:`~tactile_grasp.sensor.TactileSensor` (faults) and occasionally dropped.
The planner never sees the truth.

Model (SI units, hand base frame, gravity ``g`` known in that frame):

* **Hand.** The Pinocchio ``pinch_gripper`` (6-DoF wrist + two prismatic fingers whose
  pads face each other). The fingers close until each pad just touches the object
  (the gap is measured on the object's surface over the pad footprint), then squeeze
  with the commanded normal force ``N`` [N] per pad. The grip actuator has a
  deadband (a new command within ``grip_deadband`` or 5 % of the applied force is
  ignored) and a limit ``grip_limit``.
* **Loads.** The object's external load is its weight, minus what the support still
  carries during a lift (fraction ``support`` of the weight), plus a disturbance
  (force at the COG and torque, hand frame). In equilibrium the pads carry it,
  shared equally: each pad gets half the tangential load (in its plane) and half the
  moment about the pinch axis ``e`` through the contact (the tool axis' point between
  the pads, :meth:`PinchWorld.contact_centre`) as torsion about its normal; the load along
  ``e`` changes the two normal forces by ``∓ W_e / 2``. Moments about axes in the pad
  plane are carried by the pressure distribution and not modelled.
* **Friction (Coulomb with torsion).** Each pad's frame comes from the brush stick-slip
  solution for that load (``truth.gross_slip`` when friction cannot hold it). On gross
  slip the world tests the load without torsion: if the contacts still slide, the
  **tangential** load exceeds ``mu N``; under the weight alone the object then slides
  out of the grasp and **drops** (contact lost); under a transient disturbance it
  slides by ``slide_step`` along the load per step. Otherwise the **torsion** exceeds
  the torsional friction and the tool **pivots** about the pinch axis, toward
  hanging, to the largest tilt change that friction can again hold (bisection on the
  pivot angle with the same stick-slip solution).
* **Re-grasp.** The object is put back on its support (it keeps its pose), the hand
  moves to the target configuration with a Gaussian execution error of
  ``execution_error`` [m] on each wrist translation, and the fingers close again.
* **Sensor.** Frames are simulated ideal (cached while the state does not change) and
  read by a seeded :class:`~tactile_grasp.sensor.TactileSensor` at the pad
  temperature (``temperature_offset`` [K] above the sensor's reference); each frame is
  dropped (``None``) with probability ``drop_probability``.

Assumptions: rigid object; quasi-static (no dynamics, one equilibrium per step);
equal load sharing between the two pads (symmetric soft contacts); the object's
cross-section is symmetric so opposite pads touch opposite faces (hex flats, Torx
lobes, fluted-handle lands); the support holds the object still during a re-grasp.
Seeded and deterministic: the same seed gives the same run.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checks import (
    as_array,
    as_finite_float,
    check_name,
    check_nonnegative,
    check_positive,
    check_range,
    check_seed,
    check_tilt,
)
from .._constants import GRAVITY, MAX_PAD_OVERHANG
from ..exceptions import InputError, OutOfRangeError
from ..sensor import get_pad

__all__ = [
    "FAULT_DROP_PROBABILITY",
    "PinchState",
    "WorldStep",
    "PinchWorld",
    "rotation_about",
]

#: Probability that a frame is dropped, per fault preset (issue 8: 1 in 20 for default).
FAULT_DROP_PROBABILITY = {"none": 0.0, "default": 0.05, "harsh": 0.10}
#: Pad temperature above the sensor's reference, per fault preset [K].
FAULT_TEMPERATURE_OFFSET = {"none": 0.0, "default": 10.0, "harsh": 20.0}


#: :meth:`PinchWorld.place` warns when the pads reach farther than this past the end of
#: the grasped surface [m] (``_constants.MAX_PAD_OVERHANG``, which the placement plans
#: within).
OVERHANG_WARN = MAX_PAD_OVERHANG


def rotation_about(axis: Any, angle: float) -> np.ndarray:
    """Rotation matrix of ``angle`` [rad] about the unit ``axis`` (Rodrigues)."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


@dataclass(frozen=True)
class PinchState:
    """The true state (hand base frame).

    Attributes:
        t: time [s].
        q: hand configuration [rad or m].
        transform_object_to_hand: (4, 4) object pose.
        grip: applied normal force per pad [N].
        support: fraction of the weight the support carries [-].
        in_grasp: both pads touch the object.
        dropped: the object slid out of the grasp.
    """

    t: float
    q: np.ndarray
    transform_object_to_hand: np.ndarray
    grip: float
    support: float
    in_grasp: bool
    dropped: bool


@dataclass(frozen=True)
class WorldStep:
    """What one world step produced.

    Attributes:
        t: time [s].
        frames: pad -> measured frame, or None when dropped (or no contact).
        contact_forces: pad -> force the pad applies to the object, hand frame [N].
        slipped: a translational slip happened (disturbance beyond ``mu N``).
        pivoted: the tool pivoted in the grasp; pivot_angle: by how much [rad].
        dropped: the object was lost on this step.
        cog_offset: true signed COG offset from the grasp point along the tool axis [m].
        cog_in_hand: true COG [m], (3,).
        normal_forces: pad -> applied normal force [N].
        truth: pad -> :class:`~tactile_grasp.sensor.FrameTruth` of the ideal frame.
    """

    t: float
    frames: dict
    contact_forces: dict
    slipped: bool
    pivoted: bool
    pivot_angle: float
    dropped: bool
    cog_offset: float
    cog_in_hand: np.ndarray
    normal_forces: dict = field(default_factory=dict)
    truth: dict = field(default_factory=dict)


class PinchWorld:
    """Quasi-static two-pad pinch world (module docstring).

    Args:
        hand: :class:`~tactile_grasp.hand.Hand` with two pads (``pinch_gripper``).
        object_name: catalogue tool (``screwdriver``, ``hex_key``, ``star_key``;
            another name raises an ``UnknownNameError`` listing them).
        faults: sensor fault preset (``none``, ``default``, ``harsh``).
        seed: seed of the sensors' fault realisation, noise, frame drops and the
            execution error.
        mass_scale: true mass over the catalogue mass [-] (> 0).
        mu_scale: true friction over the catalogue friction [-] (> 0).
        gravity_in_hand: gravity [m/s^2], (3,).
        dt: time step [s].
        execution_error: standard deviation of each wrist translation error on a
            re-grasp [m].
        grip_limit: largest grip the actuator applies [N].
        grip_deadband: smallest grip change the actuator executes [N].
        slide_step: slide per step of a translational slip [m].
        surface: the catalogue contact surface the pads touch (default: the first).
    """

    def __init__(
        self,
        hand,
        object_name: str,
        *,
        faults: str = "none",
        seed: int = 0,
        mass_scale: float = 1.0,
        mu_scale: float = 1.0,
        gravity_in_hand: Any = (0.0, 0.0, GRAVITY),
        dt: float = 0.01,
        execution_error: float = 2e-4,
        grip_limit: float = 20.0,
        grip_deadband: float = 0.05,
        slide_step: float = 5e-4,
        surface: str | None = None,
    ) -> None:
        from dataclasses import replace

        from ..objects import get_object
        from ..sensor import FAULT_PRESETS, TactileSensor
        from ..tasks.tool import TOOL_OBJECTS

        # the geometry below (pinch across the tool's axis, sweep of its contact
        # surface) holds for the catalogue tools only: a button's pose fails deep in
        # the cap geometry, so the name is checked first
        check_name("object_name", object_name, TOOL_OBJECTS)
        self.hand = hand
        if len(hand.pad_names) != 2:
            raise InputError("hand", hand, "a hand with exactly two pads (a pinch gripper)")
        self.pads = tuple(hand.pad_names)
        self.faults = check_name("faults", faults, FAULT_PRESETS)
        self.seed = check_seed("seed", seed)
        base = get_object(object_name)
        self.catalogue_object = base
        mass_scale = check_positive("mass_scale", mass_scale)
        mu_scale = check_positive("mu_scale", mu_scale)
        mat = base.material
        if mu_scale != 1.0:
            mat = replace(mat, mu=mat.mu * mu_scale)
        self.object = replace(base, mass=base.mass * mass_scale, material=mat)
        self.surface = base.contact_surface(surface).name
        self.roll = float(base.contact_surface(surface).roll)
        self.gravity = as_array("gravity_in_hand", gravity_in_hand, (3,))
        self.dt = check_positive("dt", dt, "s")
        self.execution_error = check_nonnegative("execution_error", execution_error, "m")
        self.grip_limit = check_positive("grip_limit", grip_limit, "N")
        self.grip_deadband = check_nonnegative("grip_deadband", grip_deadband, "N")
        self.slide_step = check_nonnegative("slide_step", slide_step, "m")
        ss = np.random.SeedSequence([self.seed, 8])
        s_sensor, s_drop, s_exec = ss.spawn(3)
        sensor_seeds = s_sensor.generate_state(len(self.pads))
        self.tactile_pads = {p: get_pad(hand.pad(p).preset) for p in self.pads}
        self.sensors = {
            p: TactileSensor(self.tactile_pads[p], self.faults, seed=int(s))
            for p, s in zip(self.pads, sensor_seeds)
        }
        self._drop_rng = np.random.default_rng(s_drop)
        self._exec_rng = np.random.default_rng(s_exec)
        self.drop_probability = FAULT_DROP_PROBABILITY[self.faults]
        ref = self.sensors[self.pads[0]].faults.reference_temperature
        self.temperature = ref + FAULT_TEMPERATURE_OFFSET[self.faults]
        self._cache: dict = {}
        self._gaps: dict = {}
        self.t = 0.0
        self.q = hand.home()
        self.transform_object_to_hand = np.eye(4)
        self.grip = 0.0
        self.support = 1.0
        self.in_grasp = False
        self.dropped = False
        self.pivots = 0
        self.slides = 0

    # ------------------------------------------------------------------ geometry
    @property
    def mass(self) -> float:
        """True mass [kg]."""
        return float(self.object.mass)

    @property
    def mu(self) -> float:
        """True friction coefficient [-]."""
        return float(self.object.material.mu)

    @property
    def crosstalk(self) -> float:
        """The pads' sensor crosstalk fraction [-] (one fault preset for both): the
        datasheet value a planner is told (``GraspPlanner(crosstalk=)``)."""
        return float(self.sensors[self.pads[0]].faults.crosstalk)

    def axis_in_hand(self) -> np.ndarray:
        """True tool axis (object +x) in the hand frame, (3,)."""
        return self.transform_object_to_hand[:3, :3] @ self.object.principal_axis_in_object

    def cog_in_hand(self) -> np.ndarray:
        """True COG in the hand frame [m], (3,)."""
        t = self.transform_object_to_hand
        return t[:3, :3] @ self.object.cog_in_object + t[:3, 3]

    def pinch_axis(self) -> np.ndarray:
        """Unit vector from the second pad to the first (hand frame)."""
        poses = self.hand.pad_poses(self.q)
        e = poses[self.pads[0]].position - poses[self.pads[1]].position
        return e / np.linalg.norm(e)

    def grasp_centre(self) -> np.ndarray:
        """Midpoint of the two pad origins [m], hand frame."""
        poses = self.hand.pad_poses(self.q)
        return 0.5 * (poses[self.pads[0]].position + poses[self.pads[1]].position)

    def contact_centre(self, poses: Mapping[str, Any] | None = None) -> np.ndarray:
        """Where the pads touch the tool [m], hand frame: the mean over the pads of the
        middle of the tool axis' chord across the pad's footprint (a symmetric
        cross-section puts each patch along that chord; what lies past the contact
        surface's ends, a handle's end, an L-key's bend, touches too). The pads' torsion
        balances gravity's moment about the pinch axis through this point: the pad
        centres lie off the axis after a re-grasp (its execution error, 0.3-0.7 mm), and
        where the fingers are turned square to a tilted tool that offset has a lever arm
        about the pinch axis (the lever arm read 0.3-0.6 mm off, the screwdriver at
        31-38 deg, an ideal sensor). ``poses``: the hand's pad poses at ``q`` when the
        caller has them (otherwise computed)."""
        a = self.axis_in_hand()
        p0 = self.transform_object_to_hand[:3, 3]  # the axis passes through the origin
        out = np.zeros(3)
        poses = self.hand.pad_poses(self.q) if poses is None else poses  # (the caller's FK)
        for pad in self.pads:
            pose = poses[pad]
            tp = self.tactile_pads[pad]
            half = (0.5 * tp.cols * tp.pitch, 0.5 * tp.rows * tp.pitch)
            # the axis p0 + l a across the footprint |x| <= hx, |y| <= hy (pad axes)
            d = pose.rotation[:, :2].T @ a
            r = pose.rotation[:, :2].T @ (p0 - pose.position)
            l0, l1 = -math.inf, math.inf
            for k in range(2):
                if abs(d[k]) > 1e-12:
                    ends = sorted(((-half[k] - r[k]) / d[k], (half[k] - r[k]) / d[k]))
                    l0, l1 = max(l0, ends[0]), min(l1, ends[1])
            lam = 0.5 * (l0 + l1) if l1 >= l0 else float((pose.position - p0) @ a)
            out += p0 + lam * a
        return out / len(self.pads)

    def cog_offset(self) -> float:
        """Signed COG position along the tool axis from the grasp centre's projection [m]."""
        return float((self.cog_in_hand() - self.grasp_centre()) @ self.axis_in_hand())

    def _pad_transform(self, pad: str) -> np.ndarray:
        """Object pose in the pad frame, (4, 4)."""
        pose = self.hand.pad_poses(self.q)[pad]
        t_pad = np.eye(4)
        t_pad[:3, :3] = pose.rotation
        t_pad[:3, 3] = pose.position
        return np.linalg.solve(t_pad, self.transform_object_to_hand)

    def _gap(self, pad: str, t_obj_pad: np.ndarray) -> float:
        """Smallest object height over the pad footprint [m] (inf: nothing over it)."""
        tp = self.tactile_pads[pad]
        hx, hy = 0.5 * tp.cols * tp.pitch, 0.5 * tp.rows * tp.pitch
        xx, yy = np.meshgrid(np.linspace(-hx, hx, 49), np.linspace(-hy, hy, 49))
        h = self.object.shape.surface_below(xx, yy, t_obj_pad).height
        return float(np.min(h)) if np.any(np.isfinite(h)) else math.inf

    def close_fingers(self) -> bool:
        """Move each finger along its pad normal until its pad touches the object.

        Returns:
            True when both pads touch (the object lies between them within the stroke).
        """
        q = self.q.copy()
        lo, hi = self.hand.lower_limits, self.hand.upper_limits
        ok = True
        for i, pad in enumerate(self.pads):
            j = 6 + i
            for _ in range(3):  # the finger joint moves the pad along its normal
                self.q = q
                gap = self._gap(pad, self._pad_transform(pad))
                if not math.isfinite(gap):
                    ok = False
                    break
                n = self.hand.pad_poses(q)[pad].normal
                axis = self.hand.pad_jacobian(pad, q)[:3, j]
                rate = float(axis @ n)  # pad motion along its normal per unit joint motion
                if abs(rate) < 1e-9:
                    ok = False
                    break
                q[j] = q[j] + gap / rate
                if abs(gap) < 1e-7:
                    break
            if not (lo[j] - 1e-9 <= q[j] <= hi[j] + 1e-9):
                ok = False
        self.q = q
        self.in_grasp = ok
        self._cache.clear()
        return ok

    # ------------------------------------------------------------------ set-up
    def place(self, offset: float, tilt: float, q: Any | None = None) -> None:
        """Put the tool between the open pads, ``offset`` [m] from its COG, tilted.

        The tool axis lies in the pads' plane, across the fingers, tilted by ``tilt``
        [rad] about the pinch axis; the grasp centre (midpoint of the pad centres)
        lies on the axis at signed distance ``offset`` from the COG's projection on
        the axis. The support carries the tool; the fingers then close on it.

        Args:
            offset: grasp point minus COG along the axis [m], within the contact
                surface's ``sweep_range`` (the grasp centre must lie on the tool:
                hex key about -51..+29 mm; beyond it neither pad touches the tool);
                pads reaching more than ``OVERHANG_WARN`` (2 mm) past its ends get a
                RuntimeWarning: they also touch what lies beyond (a key's bend).
            tilt: rotation of the axis about the pinch axis from the horizontal [rad],
                in (-pi/2, pi/2) (a value in degrees, tilt=20, is refused).
            q: hand configuration within the joint limits (default: the home pose);
                the fingers open.

        Raises:
            OutOfRangeError: ``offset`` puts the grasp off the tool, or ``tilt`` is
                at or beyond pi/2.
        """
        from ..objects import rotation_x

        offset = as_finite_float("offset", offset)
        tilt = check_tilt(
            "tilt", tilt, "a tilt of the tool axis from the horizontal, about the pinch axis,"
        )
        lo, hi = self.catalogue_object.contact_surface(self.surface).sweep_range
        if not lo <= offset <= hi:
            raise OutOfRangeError(
                "offset",
                offset,
                f"an offset in [{lo:.4g}, {hi:.4g}] m (the grasp point on the "
                f"{self.surface} surface of {self.object.name})",
            )
        half = 0.5 * max(max(self.hand.pad(p).size) for p in self.pads)
        if not lo + half - OVERHANG_WARN <= offset <= hi - half + OVERHANG_WARN:
            # the pads reach past the surface's end: an L-key's bend (its short arm
            # pressed into one pad), a handle's end; the estimate then reads a contact
            # the lever-arm model does not hold (the hex key at +25 mm: the tool axis
            # 42 deg off from the first frame)
            end = hi if offset > hi - half else lo
            warnings.warn(
                f"PinchWorld.place: offset {offset * 1e3:.1f} mm puts the pads within their "
                f"half-width ({half * 1e3:.0f} mm) of the {self.surface} surface's end at "
                f"{end * 1e3:.1f} mm, more than {OVERHANG_WARN * 1e3:g} mm past it: they "
                "also touch what lies beyond (the trials keep offsets in "
                f"[{(lo + half) * 1e3:.1f}, {(hi - half) * 1e3:.1f}] mm)",
                RuntimeWarning,
                stacklevel=2,
            )

        q0 = self.hand.home() if q is None else self.hand.check_q_limits(q)
        q0 = q0.copy()
        q0[6:8] = self.hand.upper_limits[6:8]
        self.q = q0
        poses = self.hand.pad_poses(q0)
        p1, p2 = poses[self.pads[0]], poses[self.pads[1]]
        e = p1.position - p2.position
        e = e / np.linalg.norm(e)
        centre = 0.5 * (p1.position + p2.position)
        finger = p1.rotation[:, 0]  # pad x: along the finger
        horizontal = np.cross(e, finger)
        horizontal /= np.linalg.norm(horizontal)
        x_axis = rotation_about(e, tilt) @ horizontal
        # roll 0: the object's -z face toward the first pad (z_obj = -e, pose_on_pad's
        # convention seen from that pad); the surface's roll turns it about its axis
        z_axis = -e
        y_axis = np.cross(z_axis, x_axis)
        rot = np.column_stack([x_axis, y_axis, z_axis]) @ rotation_x(self.roll)
        ax = self.object.principal_axis_in_object
        s_grasp = float(self.object.cog_in_object @ ax) + float(offset)
        t = np.eye(4)
        t[:3, :3] = rot
        t[:3, 3] = centre - s_grasp * (t[:3, :3] @ ax)
        self.transform_object_to_hand = t
        self.support = 1.0
        self.dropped = False
        self.grip = 0.0
        self._cache.clear()
        self.close_fingers()

    # ------------------------------------------------------------------ loads
    def _loads(self, disturbance_force, disturbance_torque):
        """(tangential (2,), torsion, normal) per pad for the current state."""
        g = self.gravity
        weight = self.mass * g * (1.0 - self.support)
        f_ext = weight + disturbance_force
        poses = self.hand.pad_poses(self.q)
        # the moment about the contact, where the pads' loads act (contact_centre)
        r = self.cog_in_hand() - self.contact_centre(poses)
        m_ext = np.cross(r, f_ext) + disturbance_torque
        e = self.pinch_axis()
        out = {}
        for i, pad in enumerate(self.pads):
            rot = poses[pad].rotation
            f_pad = rot.T @ (0.5 * f_ext)
            m_pad = 0.5 * float(m_ext @ e) * float(e @ rot[:, 2])
            sign = 1.0 if i == 0 else -1.0  # load along e presses the first pad
            n = self.grip + sign * 0.5 * float(f_ext @ e)
            out[pad] = (f_pad[:2], m_pad, max(n, 0.0))
        return out

    def _ideal(self, pad: str, tangential, torsion: float, normal: float):
        from ..sensor import simulate

        t_raw = self._pad_transform(pad)
        key = (
            pad,
            np.round(t_raw, 9).tobytes(),
            round(float(normal), 6),
            round(float(tangential[0]), 6),
            round(float(tangential[1]), 6),
            round(float(torsion), 8),
            round(self.mu, 6),
        )
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        gkey = (pad, key[1])
        gap = self._gaps.get(gkey)
        if gap is None:
            gap = self._gaps[gkey] = self._gap(pad, t_raw)
        t_obj = t_raw.copy()
        t_obj[2, 3] -= gap
        fr = simulate(
            self.tactile_pads[pad],
            self.object,
            t_obj,
            normal_force=float(normal),
            tangential_force=(float(tangential[0]), float(tangential[1])),
            torsion=float(torsion),
            temperature=self.temperature,
            sensor=None,
        )
        if len(self._cache) > 256:
            self._cache.clear()
            self._gaps.clear()
        self._cache[key] = fr
        return fr

    def _slips(self, loads, torsion_scale: float = 1.0) -> bool:
        for pad, (ft, m, n) in loads.items():
            if n <= 0.0:
                return True
            if self._ideal(pad, ft, torsion_scale * m, n).truth.gross_slip:
                return True
        return False

    def _rotate_about_pinch(self, angle: float) -> None:
        e = self.pinch_axis()
        c = self.contact_centre()  # the tool turns about its contact with the pads
        r = rotation_about(e, angle)
        t = self.transform_object_to_hand.copy()
        t[:3, :3] = r @ t[:3, :3]
        t[:3, 3] = r @ (t[:3, 3] - c) + c
        self.transform_object_to_hand = t

    def _pivot(self, dist_f, dist_t) -> float:
        """Pivot toward hanging until friction holds; returns the angle [rad]."""
        g = self.gravity
        e = self.pinch_axis()
        r = self.cog_in_hand() - self.contact_centre()
        m_e = float(np.cross(r, self.mass * g * (1 - self.support) + dist_f) @ e + dist_t @ e)
        # turn with the moment (d(r.g)/dangle = e.(r x g) = m_e / m: the COG goes down);
        # against it, the COG rose above the grasp point (34 mm for a screwdriver)
        sign = 1.0 if m_e > 0 else -1.0
        # hanging angle: the COG straight below the grasp point (moment zero)
        r_perp = r - (r @ e) * e
        gh = g / np.linalg.norm(g)
        cur = math.atan2(float(np.cross(gh, r_perp) @ e), float(gh @ r_perp))
        limit = abs(cur) if abs(cur) > 1e-6 else math.pi / 2
        t0 = self.transform_object_to_hand.copy()
        lo, hi = 0.0, limit
        for _ in range(7):
            mid = 0.5 * (lo + hi)
            self.transform_object_to_hand = t0
            self._rotate_about_pinch(sign * mid)
            if self._slips(self._loads(dist_f, dist_t)):
                lo = mid
            else:
                hi = mid
        self.transform_object_to_hand = t0
        self._rotate_about_pinch(sign * hi)
        self.pivots += 1
        return sign * hi

    # ------------------------------------------------------------------ stepping
    def step(
        self,
        grip_command: float,
        *,
        disturbance_force: Any = (0.0, 0.0, 0.0),
        disturbance_torque: Any = (0.0, 0.0, 0.0),
        support: float | None = None,
    ) -> WorldStep:
        """Advance one quasi-static step and read the pads.

        Args:
            grip_command: commanded normal force per pad [N] (>= 0).
            disturbance_force: external force at the COG [N], hand frame, (3,).
            disturbance_torque: external torque [N m], hand frame, (3,).
            support: new support fraction of the weight [-] (None keeps it).
        """
        cmd = min(check_nonnegative("grip_command", grip_command, "N"), self.grip_limit)
        if abs(cmd - self.grip) > max(self.grip_deadband, 0.05 * self.grip) or cmd == 0.0:
            self.grip = cmd
        d_f = as_array("disturbance_force", disturbance_force, (3,))
        d_t = as_array("disturbance_torque", disturbance_torque, (3,))
        if support is not None:
            self.support = check_range("support", support, 0.0, 1.0)
        self.t += self.dt
        slipped = pivoted = dropped = False
        angle = 0.0
        if self.in_grasp and not self.dropped:
            loads = self._loads(d_f, d_t)
            if self._slips(loads):
                if self._slips(loads, torsion_scale=0.0):
                    w_only = self._loads(np.zeros(3), np.zeros(3))
                    if self.support < 1.0 and self._slips(w_only, torsion_scale=0.0):
                        dropped = True
                    else:
                        slipped = True
                        self.slides += 1
                        f = self.mass * self.gravity * (1 - self.support) + d_f
                        e = self.pinch_axis()
                        f_t = f - (f @ e) * e
                        self.transform_object_to_hand = self.transform_object_to_hand.copy()
                        self.transform_object_to_hand[:3, 3] += (
                            self.slide_step * f_t / max(np.linalg.norm(f_t), 1e-12)
                        )
                        self._cache.clear()
                else:
                    angle = self._pivot(d_f, d_t)
                    pivoted = True
            if dropped:
                self.dropped = True
                self.in_grasp = False
        frames: dict = {}
        forces: dict = {}
        normals: dict = {}
        truth: dict = {}
        poses = self.hand.pad_poses(self.q)
        if self.in_grasp:
            loads = self._loads(d_f, d_t)
            for pad in self.pads:
                ft, m, n = loads[pad]
                ideal = self._ideal(pad, ft, m, n)
                truth[pad] = ideal.truth
                normals[pad] = n
                rot = poses[pad].rotation
                fx, fy, fn = ideal.truth.held_force
                forces[pad] = rot @ np.array([-fx, -fy, fn])
                if self._drop_rng.random() < self.drop_probability:
                    frames[pad] = None
                    self.sensors[pad].measure(ideal.forces, self.temperature, self.t)
                else:
                    frames[pad] = self.sensors[pad].read(
                        ideal, temperature=self.temperature, timestamp=self.t
                    )
        else:
            for pad in self.pads:
                frames[pad] = self._empty_frame(pad)
                forces[pad] = np.zeros(3)
                normals[pad] = 0.0
        return WorldStep(
            t=self.t,
            frames=frames,
            contact_forces=forces,
            slipped=slipped,
            pivoted=pivoted,
            pivot_angle=angle,
            dropped=dropped,
            cog_offset=self.cog_offset(),
            cog_in_hand=self.cog_in_hand(),
            normal_forces=normals,
            truth=truth,
        )

    def _empty_frame(self, pad: str):
        """A no-contact frame read through the sensor (the object is gone)."""
        from ..sensor import TactileFrame

        tp = self.tactile_pads[pad]
        zero = np.zeros((tp.rows, tp.cols, 3))
        fr = TactileFrame(zero, tp, timestamp=self.t, temperature=self.temperature)
        return self.sensors[pad].read(fr, temperature=self.temperature, timestamp=self.t)

    def regrasp(self, q_target: Any) -> dict:
        """Put the tool on its support, move to ``q_target`` (with execution error), close.

        Args:
            q_target: planned configuration [rad or m], (nq,), within the joint limits
                (the wrist's execution error added to it is clipped to them: the arm
                stops at its limits).

        Returns:
            ``{"execution_error": (3,) wrist error [m], "closed": bool}``.

        Raises:
            InputError: ``q_target`` outside the joint limits (a configuration in mm or
                degrees), of the wrong shape or not finite.
        """
        q = self.hand.check_q_limits(q_target, "q_target").copy()
        err = (
            self._exec_rng.normal(0.0, self.execution_error, 3)
            if self.execution_error
            else np.zeros(3)
        )
        q[:3] += err
        q[6:8] = self.hand.upper_limits[6:8]  # open, move, then close
        self.q = np.clip(q, self.hand.lower_limits, self.hand.upper_limits)
        self.support = 1.0
        self.grip = 0.0
        self._cache.clear()
        closed = self.close_fingers()
        return {"execution_error": err, "closed": closed}

    def calibrate(self, seed: int = 0) -> dict:
        """Calibrate every pad's sensor on the (simulated) rig, before the trial.

        Runs :func:`tactile_grasp.sensor.calibrate` on each sensor (its drift state
        advances) and moves the world clock past the calibration readings.

        Args:
            seed: seed of the calibration loads.

        Returns:
            pad -> :class:`~tactile_grasp.sensor.Calibration`, for the planner's
            temperature compensation.
        """
        from ..sensor import calibrate

        seed = check_seed("seed", seed)
        out = {}
        for i, pad in enumerate(self.pads):
            out[pad] = calibrate(self.sensors[pad], seed=int(seed) + i, start_time=self.t)
            self.t = max(self.t, float(self.sensors[pad].last_timestamp or 0.0)) + self.dt
        return out

    def state(self) -> PinchState:
        """The true state (copies)."""
        return PinchState(
            t=self.t,
            q=self.q.copy(),
            transform_object_to_hand=self.transform_object_to_hand.copy(),
            grip=self.grip,
            support=self.support,
            in_grasp=self.in_grasp,
            dropped=self.dropped,
        )
