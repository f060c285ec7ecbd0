"""Quasi-static world of the knob-turn task: a pinch gripper turning an eccentric knob.

The world owns the truth (the knob's rotation axis in the hand frame and its angle)
and answers the planner only with tactile frames (from the pad simulator, with sensor
faults) and the hand's joint positions. It never tells the planner where the axis is.

Geometry (hand base frame = the pinch gripper's ``mount``, SI units):

* the knob's rotation axis is parallel to the hand's z axis, through the point
  ``axis_in_hand = (a_x, a_y)``; the knob's object frame (``tactile_grasp.objects.knob``:
  x = rotation axis, cap spanning ``0 <= x <= h``) has ``x_obj = -z``,
  ``y_obj = +x``, ``z_obj = -y``; its back face lies at ``z = panel_z`` and the cap
  spans ``panel_z - h <= z <= panel_z`` (the panel sits behind a shaft collar, so the
  fingertips clear it). The knob angle θ turns the cap about ``x_obj`` (i.e. about
  ``-z``): the cap centre is at ``C = A + e·(cos θ, -sin θ)``.
* the gripper keeps ``wrist_z``, pitch and roll fixed (0): the palm closes along its
  y axis ``e_y = (-sin ψ, cos ψ)``, ψ = ``wrist_yaw``; the pads (16 mm, centred on the
  rim's mid-height) touch the rim where its normal is ``±e_y``: ``P = C ± R·e_y``. Their
  in-plane tangent (pad y) is ``t_left = -e_x``, ``t_right = +e_x``.

Mechanics (assumptions):

* **Fingers are force-controlled** along the pinch axis: each pad presses the rim with
  the commanded normal force ``N`` (quantised to 0.1 N, the gripper's force
  resolution); the finger joints follow the rim (``q = ±(C - W)·e_y + R - δ(N)``, with
  the elastic indentation δ from the pad's elastic solve). Motion of the knob normal
  to a pad therefore changes no force.
* **Tangential stick** per pad is the pad simulator's brush model under pure
  translation: for a rigid tangential displacement ``u`` of the pad relative to the
  rim, ``F(u) = A_cell·Σ_j min(k·|u|, μ·p_j)·sign(u)`` over the fine cells of the
  contact pressure ``p_j`` (``k`` = pad tangential stiffness per area, G/thickness).
  ``u`` integrates the relative tangential motion of the pad and the rim material at
  the contact; when ``k·|u|`` would exceed ``μ·max p`` the pad slides (gross slip:
  ``|F| = μN``, the anchor moves, the knob does not follow the fingers) and a slip
  event is recorded. No torsion about the pad normal arises (the turn is about an
  axis in the pad plane).
* **Knob**: rigid, pinned on its true axis; quasi-static rotation with the detent
  holding torque ``τ_d·sin(nθ)`` and Coulomb bearing friction ``τ_f``: the knob stays
  while ``|Σ F_i λ_i - τ_d sin nθ| <= τ_f`` and otherwise turns to where the
  driving torque equals ``±τ_f`` (``λ_i = t_i·S(P_i - A)``, ``S v = (v_y, -v_x)``, is
  the tangential velocity of the rim material at pad i per unit θ). The bearing takes
  any net force. Hand motions are applied in small sub-steps (≤ 0.25°, ≤ 0.1 mm).
* **Sensing**: each observation simulates both pads' frames with the rim pose, the
  normal force and the tangential force ``(0, -F)`` the rim applies to the pad (pad
  frame), through a seeded :class:`~tactile_grasp.sensor.TactileSensor` with the
  trial's fault preset; with faults on, the pads run 10 K above the calibration
  temperature (compensation is the planner's job, with :attr:`calibrations`) and one
  frame in 20 is dropped (``None``).

References: Johnson, *Contact Mechanics* (1985) §7 (brush/Winkler friction); the knob
model in :mod:`tactile_grasp.objects.knob`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checks import (
    as_array,
    as_finite_float,
    check_int,
    check_name,
    check_positive,
    check_seed,
)
from ..exceptions import InputError

__all__ = ["KnobWorld", "KnobObservation", "PADS", "PANEL_Z", "HOME_Q"]

PADS = ("left", "right")
#: z of the knob's back face (panel side) in the hand frame [m]: the rim is centred on
#: the pads (pad centres at z = 0.105 m with wrist_z = 0).
PANEL_Z = 0.1125
#: the pinch gripper's joints: wrist_x, wrist_y, wrist_z, yaw, pitch, roll, left, right.
HOME_Q = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.03, 0.03])
_FORCE_RES = 0.1  # [N] gripper force resolution
_MAX_SUB_ANGLE = math.radians(0.25)
_MAX_SUB_SHIFT = 0.1e-3
#: knob object axes in the hand frame (columns: x_obj = -z, y_obj = +x, z_obj = -y)
_R_BASE = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _s(v: np.ndarray) -> np.ndarray:
    """S v = (-z) x v for planar v: (v_y, -v_x)."""
    return np.array([v[1], -v[0]])


@dataclass(frozen=True)
class KnobObservation:
    """What the planner receives after a world step.

    Attributes:
        t: time [s].
        q: hand joint positions [m, rad], (8,).
        frames: pad -> measured :class:`~tactile_grasp.sensor.TactileFrame`, or None
            (dropped frame or no contact).
        in_contact: pad -> whether the pad touches the rim.
    """

    t: float
    q: np.ndarray
    frames: dict[str, Any]
    in_contact: dict[str, bool]


@dataclass
class _BrushLaw:
    """F(u) of one pad at one normal force (see module doc)."""

    p_sorted: np.ndarray  # [Pa], ascending
    cum: np.ndarray  # cumulative sums of p_sorted [Pa]
    cell_area: float  # [m^2]
    k: float  # [Pa/m]
    mu: float
    approach: float  # [m]
    normal_force: float  # [N]

    @property
    def u_slip(self) -> float:
        """Displacement at which the whole contact slides [m]."""
        return self.mu * float(self.p_sorted[-1]) / self.k if self.p_sorted.size else 0.0

    @property
    def f_max(self) -> float:
        """Sliding force μN [N]."""
        return self.mu * float(self.cum[-1]) * self.cell_area if self.cum.size else 0.0

    def force(self, u: float) -> float:
        """F(u) [N] for a displacement u [m]."""
        if not self.p_sorted.size:
            return 0.0
        a = abs(u)
        lim = self.k * a / self.mu
        i = int(np.searchsorted(self.p_sorted, lim))
        sat = self.cum[i - 1] if i > 0 else 0.0
        f = self.cell_area * (self.mu * sat + self.k * a * (self.p_sorted.size - i))
        return math.copysign(float(f), u)


@dataclass
class _PadState:
    u: float = 0.0  # tangential stick displacement along t [m]
    force: float = 0.0  # tangential force on the knob along t [N]
    slipping: bool = False
    slips: int = 0


@dataclass
class KnobWorld:
    """The knob-turn world (module doc).

    Args:
        knob: the :class:`~tactile_grasp.objects.EccentricKnob` model.
        axis_in_hand: true rotation axis (x, y) in the hand frame [m].
        angle: initial knob angle θ [rad].
        faults: sensor fault preset ``"none"``, ``"default"`` or ``"harsh"``.
        seed: seed of the sensors' fault realisations, noise and frame drops.
        drop_every: with faults on, one frame in ``drop_every`` is dropped (mean).
        frame_interval: time per world step [s].
    """

    knob: Any
    axis_in_hand: Any
    angle: float = 0.0
    faults: str = "none"
    seed: int = 0
    drop_every: int = 20
    frame_interval: float = 0.02
    obj: Any = field(init=False, repr=False)

    def __post_init__(self) -> None:
        from ..hand import Hand
        from ..objects import make_knob
        from ..sensor import PadSimulator, TactileSensor, calibrate

        check_name("faults", self.faults, ("none", "default", "harsh"))
        self.seed = check_seed("seed", self.seed)
        for attr in ("cap_radius", "eccentricity", "height", "detent_torque", "friction_torque"):
            if not hasattr(self.knob, attr):
                raise InputError("knob", self.knob, "an EccentricKnob", f"no {attr!r}")
        self.axis_in_hand = np.array(as_array("axis_in_hand", self.axis_in_hand, (2,)))
        self.angle = as_finite_float("angle", self.angle)  # [rad]
        self.frame_interval = check_positive("frame_interval", self.frame_interval, "s")
        self.drop_every = check_int("drop_every", self.drop_every, 1, "frames")
        self.hand = Hand.load("pinch_gripper")
        self.obj = make_knob(self.knob, 0.0)
        self.mu = float(self.obj.material.mu)
        ss = np.random.SeedSequence([self.seed, 8])
        s_sens, s_drop = ss.spawn(2)
        seeds = s_sens.generate_state(len(PADS))
        self._sims = {p: PadSimulator(self.hand.pad(p).preset) for p in PADS}
        self.pad = self._sims[PADS[0]].pad
        self.sensors = {
            p: TactileSensor(self.pad, self.faults, seed=int(s)) for p, s in zip(PADS, seeds)
        }
        faulty = self.faults != "none"
        #: factory calibrations of the pads (the robot's own data, not world truth)
        self.calibrations = (
            {p: calibrate(self.sensors[p], seed=int(s)) for p, s in zip(PADS, seeds)}
            if faulty
            else {}
        )
        ref = self.sensors[PADS[0]].faults.reference_temperature
        self.temperature = ref + (10.0 if faulty else 0.0)
        self._drop_rng = np.random.default_rng(s_drop)
        self._drop_p = (1.0 / self.drop_every) if faulty else 0.0
        self._laws: dict[float, _BrushLaw] = {}
        self.q = HOME_Q.copy()
        # the calibration readings (1.95 s at 10 ms) come first on the sensors' clocks
        self.t = 2.0 if faulty else 0.0
        self.grip = 0.0
        self.closed = False
        self.state = {p: _PadState() for p in PADS}
        self.history: list[dict] = []
        self.peak_force = 0.0

    # ------------------------------------------------------------------ geometry
    @property
    def cap_centre(self) -> np.ndarray:
        """True cap centre in the hand plane [m], (2,)."""
        e = self.knob.eccentricity
        return self.axis_in_hand + e * np.array([math.cos(self.angle), -math.sin(self.angle)])

    def _axes(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        psi = float(q[3])
        return np.array([math.cos(psi), math.sin(psi)]), np.array([-math.sin(psi), math.cos(psi)])

    def _contacts(self, q: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """pad -> (contact point P, tangent t) in the hand plane."""
        ex, ey = self._axes(q)
        c = self.cap_centre
        r = self.knob.cap_radius
        return {"left": (c + r * ey, -ex), "right": (c - r * ey, ex)}

    def transform_object_to_hand(self) -> np.ndarray:
        """4x4 pose of the knob's object frame (catalogue knob at angle 0) [m]."""
        t = np.eye(4)
        t[:3, :3] = _R_BASE @ _rx(self.angle)
        t[:3, 3] = [self.axis_in_hand[0], self.axis_in_hand[1], PANEL_Z]
        return t

    def _wrist_q(self, q: Any, name: str) -> np.ndarray:
        """``q`` checked, its wrist joints within their limits (the finger entries
        6 and 7 are the world's to set: force control, and a finger out of travel
        leaves them beyond the limits on purpose)."""
        q = self.hand.check_q(q, name)
        wrist = q.copy()
        wrist[6:8] = np.clip(wrist[6:8], self.hand.lower_limits[6:8], self.hand.upper_limits[6:8])
        self.hand.check_q_limits(wrist, name)
        return q

    def _finger_q(self, q: np.ndarray, approach: float) -> np.ndarray:
        ex, ey = self._axes(q)
        d = float((self.cap_centre - q[:2]) @ ey)
        r = self.knob.cap_radius
        out = q.copy()
        out[6] = d + r - approach
        out[7] = -d + r - approach
        return out

    # ------------------------------------------------------------------ friction law
    def _law(self, normal_force: float) -> _BrushLaw:
        key = round(normal_force / _FORCE_RES) * _FORCE_RES
        law = self._laws.get(key)
        if law is None:
            sim = self._sims[PADS[0]]
            tf = self.obj.pose_on_pad("rim", offset=0.0)
            fr = sim.simulate(self.obj, tf, normal_force=key)
            p = np.sort(sim.last_field.pressure[sim.last_field.pressure > 0.0])
            law = _BrushLaw(
                p,
                np.cumsum(p),
                sim.last_field.cell_area,
                self.pad.tangential_stiffness,
                self.mu,
                float(fr.truth.approach),
                key,
            )
            self._laws[key] = law
        return law

    # ------------------------------------------------------------------ actions
    def close(self, q: Any, grip_force: float) -> KnobObservation:
        """Move the open hand to ``q`` (wrist part) and close with ``grip_force`` [N]."""
        q = self._wrist_q(q, "q")
        self.q = q.copy()
        self.grip = round(check_positive("grip_force", grip_force, "N") / _FORCE_RES) * _FORCE_RES
        law = self._law(self.grip)
        self.q = self._finger_q(self.q, law.approach)
        if not self.hand.within_limits(self.q, tol=1e-6):
            self.closed = False
            return self._observe()
        self.closed = True
        for st in self.state.values():
            st.u, st.force, st.slipping = 0.0, 0.0, False
        self.peak_force = max(self.peak_force, self.grip)
        return self._observe()

    def open(self) -> KnobObservation:
        """Open the fingers (the knob keeps its angle if the pads left no torque)."""
        self.closed = False
        for st in self.state.values():
            st.u, st.force, st.slipping = 0.0, 0.0, False
        self.q = self.q.copy()
        self.q[6] = self.q[7] = 0.03
        self._settle_free()
        return self._observe()

    def move(self, q_target: Any, grip_force: float | None = None) -> KnobObservation:
        """Move the wrist (x, y, yaw) quasi-statically to ``q_target``; fingers keep force.

        Args:
            q_target: joint target (8,) [m, rad], its wrist joints within their limits;
                its finger entries are ignored while the hand is closed (force control).
            grip_force: new normal force per pad [N] (None: keep).
        """
        qt = self._wrist_q(q_target, "q_target")
        if grip_force is not None:
            self.grip = (
                round(check_positive("grip_force", grip_force, "N") / _FORCE_RES) * _FORCE_RES
            )
            self.peak_force = max(self.peak_force, self.grip)
        for st in self.state.values():
            st.slipping = False
        if not self.closed:
            self.q = qt.copy()
            self._settle_free()
            return self._observe()
        law = self._law(self.grip)
        for st in self.state.values():  # a lower grip may no longer hold the stick load
            self._clip(st, law)
        q0 = self.q.copy()
        dpsi = float(qt[3] - q0[3])
        dw = qt[:2] - q0[:2]
        n = max(
            1,
            math.ceil(abs(dpsi) / _MAX_SUB_ANGLE),
            math.ceil(float(np.linalg.norm(dw)) / _MAX_SUB_SHIFT),
        )
        for k in range(n):
            q_prev = self.q.copy()
            q_new = q_prev.copy()
            q_new[:6] = q0[:6] + (qt[:6] - q0[:6]) * (k + 1) / n
            self._substep(q_prev, q_new, law)
        self.q = self._finger_q(self.q, law.approach)
        if not self.hand.within_limits(self.q, tol=1e-6):
            self.closed = False  # a finger ran out of travel: contact lost
        return self._observe()

    # ------------------------------------------------------------------ mechanics
    def _clip(self, st: _PadState, law: _BrushLaw) -> None:
        lim = law.u_slip
        if abs(st.u) > lim:
            st.u = math.copysign(lim, st.u)
            st.slipping = True
            st.slips += 1
        st.force = law.force(st.u)

    def _substep(self, q_prev: np.ndarray, q_new: np.ndarray, law: _BrushLaw) -> None:
        contacts = self._contacts(q_prev)
        w_prev = q_prev[:2]
        dw = q_new[:2] - w_prev
        dpsi = float(q_new[3] - q_prev[3])
        for p in PADS:
            pt, t = contacts[p]
            r = pt - w_prev
            disp = dw + dpsi * np.array([-r[1], r[0]])  # z x r
            self.state[p].u += float(t @ disp)
        self.q = q_new
        contacts = self._contacts(q_new)
        a = self.axis_in_hand
        lam = {p: float(contacts[p][1] @ _s(contacts[p][0] - a)) for p in PADS}
        self._solve_knob(lam, law)

    def _driving(self, dth: float, lam: dict[str, float], law: _BrushLaw | None) -> float:
        k = self.knob
        tau = 0.0
        if law is not None:
            for p in PADS:
                tau += law.force(self.state[p].u - dth * lam[p]) * lam[p]
        return tau - float(k.detent_torque * math.sin(k.detents_per_rev * (self.angle + dth)))

    def _solve_knob(self, lam: dict[str, float], law: _BrushLaw | None) -> None:
        """Quasi-static knob rotation with bearing friction (module doc)."""
        tf = self.knob.friction_torque
        g0 = self._driving(0.0, lam, law)
        if abs(g0) <= tf:
            dth = 0.0
        else:
            sgn = 1.0 if g0 > 0 else -1.0
            target = sgn * tf

            def h(x: float) -> float:
                return sgn * (self._driving(sgn * x, lam, law) - target)

            step = math.radians(0.05)
            lo, hi = 0.0, step
            found = False
            while hi < math.radians(60.0):
                if h(hi) <= 0.0:
                    found = True
                    break
                lo, hi = hi, hi + step
            if not found:
                hi = math.radians(60.0)
            else:
                for _ in range(40):
                    mid = 0.5 * (lo + hi)
                    if h(mid) > 0.0:
                        lo = mid
                    else:
                        hi = mid
            dth = sgn * hi
        self.angle += dth
        if law is not None:
            for p in PADS:
                st = self.state[p]
                st.u -= dth * lam[p]
                self._clip(st, law)

    def _settle_free(self) -> None:
        """Knob without fingers: it turns to the friction band of the detent torque."""
        self._solve_knob({p: 0.0 for p in PADS}, None)

    # ------------------------------------------------------------------ sensing
    def pad_transform(self, pad: str, q: np.ndarray | None = None) -> np.ndarray:
        """4x4 pad -> hand pose at the touching (undeformed) finger position."""
        q = self._finger_q(self.q if q is None else q, 0.0)
        return self.hand.pad_pose(pad, q).transform

    def contact_forces_in_hand(self) -> dict[str, np.ndarray]:
        """pad -> force the pad applies to the knob, hand frame [N], (3,)."""
        out = {}
        ex, ey = self._axes(self.q)
        for p, (_, t) in self._contacts(self.q).items():
            if not self.closed:
                out[p] = np.zeros(3)
                continue
            n_in = -ey if p == "left" else ey
            f2 = self.grip * n_in + self.state[p].force * t
            out[p] = np.array([f2[0], f2[1], 0.0])
        return out

    def _observe(self) -> KnobObservation:
        self.t += self.frame_interval
        frames: dict[str, Any] = {}
        contact = {p: bool(self.closed) for p in PADS}
        t_obj = self.transform_object_to_hand()
        for p in PADS:
            sensor = self.sensors[p]
            if not self.closed:
                frames[p] = sensor.read(self._empty_frame(), self.temperature, self.t)
                continue
            t_pad = self.pad_transform(p)
            t_op = np.linalg.inv(t_pad) @ t_obj
            fr = self._sims[p].simulate(
                self.obj,
                t_op,
                normal_force=self.grip,
                tangential_force=(0.0, -self.state[p].force),
                temperature=self.temperature,
                timestamp=self.t,
                sensor=sensor,
            )
            if self._drop_p and self._drop_rng.random() < self._drop_p:
                fr = None
            frames[p] = fr
        self.history.append(
            {
                "t": self.t,
                "angle": self.angle,
                "grip": self.grip if self.closed else 0.0,
                "shear": [self.state[p].force for p in PADS],
            }
        )
        return KnobObservation(self.t, self.q.copy(), frames, contact)

    def _empty_frame(self):
        from ..sensor import TactileFrame

        return TactileFrame(
            np.zeros(self.pad.shape + (3,)), self.pad, self.t, self.temperature, None
        )

    @property
    def slips(self) -> int:
        """Gross-slip events of both pads so far."""
        return sum(st.slips for st in self.state.values())
