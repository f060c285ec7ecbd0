"""The running object estimate: :class:`ObjectEstimate` and its Kalman filter.

Model: the state ``x = (tilt [rad], cog_offset [m])`` of a held tool is static
between re-grasps (a random constant), so the Kalman filter reduces to recursive
weighted least squares. Two levels, because each pad's error has a white part (noise
of this frame) and a static part (the same in every frame of the hold: tare noise,
filled-in dead taxels, model floor; ``PoseObservation.bias_covariance`` ``B``):

* per pad ``p``, every accepted observation ``z`` with white covariance
  ``R = covariance - B`` updates that pad's state: ``K = P_p (P_p + R)⁻¹``,
  ``x_p ← x_p + K (z - x_p)``, ``P_p ← K R`` (``H = I``, optimal gain);
* the pads' states are combined by generalised least squares with independent static
  errors: ``W_p = (P_p + B̄_p)⁻¹``, ``x = (Σ W_p)⁻¹ Σ W_p x_p``, covariance
  ``(Σ W_p)⁻¹`` (``B̄_p`` the mean static covariance of pad ``p``). So a pad whose
  static error is large (a dead taxel where the contact line ends) weighs less and
  less against a clean one as frames accumulate, and the covariance levels off at the
  static floor instead of shrinking as ``1/n`` for ever.

An error common to every pad is not averaged down by the combination: the COG of an
L-key lies off the contact line by up to ``l`` (:func:`~.pose.cog_off_axis`, the
short arm; its sign not observable), which the along-axis part of the load turns into
an offset error ``l·tan(tilt)`` that every pad of the pinch reads alike. The reported
covariance adds ``(l·tan(tilt))²`` to the offset's variance after the combination
(``cog_off_axis``; a common error leaves the generalised least-squares weights and the
pads' disagreement as they are). Measured (``eval pose``, default faults, seeds 1 / 2 /
3, 40 pinches per tool; ``per_object.<tool>.calibration``): the standard deviation of
z = error/σ of the COG offset is 0.89 / 1.17 / 0.99 for the screwdriver, 0.82 / 0.95 /
0.94 for the hex key and 0.98 / 0.86 / 0.88 for the Torx key, none of the 360 beyond
3σ; with a 0.3 mm floor on every pad standing in for that term
(``pose.MODEL_OFFSET_STD``, still the floor of an object of unknown geometry) it was
0.53 / 0.70 / 0.60, 0.93 / 1.07 / 1.05 and 1.09 / 1.01 / 0.98 (the screwdriver's σ
about twice its error's spread). The keys' error bars stay a little wide: the term
takes the edge / valley contacts' ``l`` for the flats and lobes too, whose COG lies on
the contact line (the frames do not tell them apart).

Between re-grasps nothing moves, so there is no process noise; a re-grasp moves the
grasp point by a known commanded displacement ``δ`` along the axis
(:meth:`ObjectFilter.shift`: ``s ← s + δ``, ``P_ss ← P_ss + σ_δ²`` for every pad), and
may change the tilt by a known amount.

Outliers: a frame is rejected (not fused) with a reason when the measurement fails
(dropped/NaN frame, no contact, see :class:`~.errors.FrameRejectedError`), when the
slip detector flags it, or when its normalised innovation against its pad's state
``ν = (z - x_p)ᵀ (P_p + R)⁻¹ (z - x_p)`` exceeds the χ²(2) gate (default 25, a 5σ event:
the per-frame noise model is approximate, so only gross outliers are cut) once
``min_frames`` frames are fused.

Trust: the estimate is trusted when at least ``min_frames`` frames are fused, its
standard deviations are below ``trust_tilt_std`` and ``trust_offset_std``, the
last ``slip_quarantine`` frames held no slip, and the pads agree: the residual
``χ² = Σ_p (x_p - x)ᵀ C_p⁻¹ (x_p - x)`` of the pads' states about the combined one
(``C_p`` with its static part; for two pads ``dᵀ (C_1 + C_2)⁻¹ d`` of their
difference ``d``) is at most the gate per pad beyond the first. Pads that see one
pose stay inside it (``eval pose``, default faults: seed 4, 120 pinches, median 0.3,
max 13; seed 2, 320 per tool, max 24.6 / 7.4 / 4.3 for the screwdriver / hex key /
Torx key, the fluted handle's per-pad tilt having the heaviest tail: none of those
estimates lost its trust), while a contact the pose model does not explain can give
two precise, contradictory readings whose mean the covariance alone calls trusted: a pinch of the
hex key 35 mm from its COG, its bend in the second pad, read -15.8° and -43.4° on
ideal frames (truth -15°), fused -29.6° ± 0.14°.

Saturated taxels: a reading clipped at the pad's range (0.5 N normal, 0.25 N shear
per taxel on ``fingertip_16x16``) is filled in from the contact's symmetry as a dead
taxel is (:mod:`.measure`, step 3), but the fill's error is not honest in the
covariance when much of the contact rests on it: with 2 % noise, taxels near full
scale clip in some frames only, whole bands at one distance from the line are blanked
and the fill extrapolates. So the estimate is not trusted ("saturated taxels: ...")
while, for any pad, the mean over its fused frames (since :meth:`ObjectFilter.reset`;
a re-grasp's :meth:`~ObjectFilter.shift` keeps them, as it keeps their state) of the
share of its contact's normal force on saturated taxels
(``PoseObservation.saturated_load``) exceeds ``trust_saturated_load``
(``SATURATED_LOAD_MAX`` = 15 %). The frames are fused (a pinch at 12 N clips every
frame: rejecting them leaves no estimate). Measured on a Torx-key lobe pinch 10 to
30 mm off its COG, default faults: at 12 N the pads' shares are 17-27 % and the COG
offset errors +5.2, -6.8, -2.2, -0.7 mm (z +5.6, -3.9, -2.5, -0.8; three of them were
trusted), at 11 N a share of 18 % read +4.1 mm (z 4.1); the Torx pinches of ``eval
pose`` whose noise clips a few taxels (seeds 1-3) carry at most 9 %, within their
standard deviations, and stay trusted. A hold that clips no taxel is untouched.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import as_finite_float, check_nonnegative, check_positive
from ..exceptions import InputError, OutOfRangeError
from .measure import fast_new
from .pose import PoseObservation

__all__ = ["Rejection", "ObjectEstimate", "ObjectFilter", "WHITE_FLOOR", "SATURATED_LOAD_MAX"]

#: Largest mean share of a pad's contact normal force on saturated (clipped, filled-in)
#: taxels over its fused frames with which the estimate can be trusted [-] (module
#: docstring, Trust)
SATURATED_LOAD_MAX = 0.15

#: Floor on the white (per-frame) standard deviations ``(tilt [rad], offset [m])``: 1
#: µrad and 0.1 µm, the numerics of one frame. Without it noise-free frames (a
#: simulation study) give ``R = 0``, the first update makes ``P = 0`` and every later
#: frame is rejected as a "singular innovation covariance" (the estimate never became
#: trusted).
WHITE_FLOOR = (1e-6, 1e-7)


@dataclass(frozen=True)
class Rejection:
    """A frame the filter did not fuse.

    Attributes:
        index: frame counter of the filter (every offered frame counts) [-].
        timestamp: frame time [s].
        pad: pad index within the pinch (-1 if not known).
        reason: why (``"slip: ..."``, ``"dropped frame: ..."``, ``"outlier: ..."``).
    """

    index: int
    timestamp: float
    pad: int
    reason: str


@dataclass(frozen=True, eq=False)
class ObjectEstimate:
    """What the estimator believes about the held object.

    Attributes:
        class_name: object class (from the detector or the caller), or None.
        tilt: angle of the principal axis to the horizontal plane [rad], clockwise
            positive in the reference pad's view (:mod:`.pose`).
        axis_angle: direction angle of the (right-pointing) principal axis in the
            reference pad's plane [rad], NaN before the first frame.
        cog_offset: grasp point − COG along that axis [m] (negative: the COG lies
            ahead along the axis).
        covariance: (2, 2) covariance of (tilt [rad], cog_offset [m]).
        n_frames: fused observations since the start [-].
        n_rejected: rejected frames since the start [-].
        trusted: whether the estimate can be acted on (module docstring).
        trust_reason: why it is (not) trusted.
        rejections: the most recent rejections (at most 16).
        slipping: whether the last offered frame was flagged as slipping.
    """

    class_name: str | None
    tilt: float
    axis_angle: float
    cog_offset: float
    covariance: np.ndarray
    n_frames: int
    n_rejected: int
    trusted: bool
    trust_reason: str
    rejections: tuple[Rejection, ...] = ()
    slipping: bool = False

    @property
    def tilt_std(self) -> float:
        """Standard deviation of the tilt [rad]."""
        return float(np.sqrt(self.covariance[0, 0]))

    @property
    def cog_offset_std(self) -> float:
        """Standard deviation of the COG offset [m]."""
        return float(np.sqrt(self.covariance[1, 1]))

    @property
    def grasp_to_cog_in_pad(self) -> np.ndarray:
        """(2,) vector from the grasp point to the COG in the reference pad plane [m]."""
        a = np.array([np.cos(self.axis_angle), np.sin(self.axis_angle)])
        return -self.cog_offset * a

    def to_dict(self) -> dict:
        """JSON-friendly summary (SI units, plus degrees and mm for reading)."""
        return {
            "class_name": self.class_name,
            "tilt_rad": self.tilt,
            "tilt_deg": float(np.rad2deg(self.tilt)),
            "axis_angle_rad": self.axis_angle,
            "cog_offset_m": self.cog_offset,
            "cog_offset_mm": 1e3 * self.cog_offset,
            "tilt_std_deg": float(np.rad2deg(self.tilt_std)),
            "cog_offset_std_mm": 1e3 * self.cog_offset_std,
            "covariance": self.covariance.tolist(),
            "n_frames": self.n_frames,
            "n_rejected": self.n_rejected,
            "trusted": self.trusted,
            "trust_reason": self.trust_reason,
            "slipping": self.slipping,
            "rejections": [r.__dict__ for r in self.rejections],
        }


class ObjectFilter:
    """Kalman filter on the static (tilt, COG offset) of a held tool.

    Args:
        class_name: object class, carried into the estimate.
        prior_tilt_std: prior standard deviation of the tilt [rad].
        prior_offset_std: prior standard deviation of the COG offset [m].
        gate: χ²(2) innovation gate for outlier rejection, and per pad beyond the
            first the bound of the pads' disagreement for trust (0 disables both) [-].
        min_frames: frames fused before the gate applies and trust is possible [-].
        trust_tilt_std: largest tilt standard deviation for trust [rad].
        trust_offset_std: largest offset standard deviation for trust [m].
        slip_quarantine: frames after a slip during which the estimate is not
            trusted [-].
        max_offset: largest COG offset that can be trusted [m] (the object's length:
            :meth:`~.estimator.PinchEstimator.set_class` sets it from the catalogue;
            a pad over the end of a screwdriver's handle gave 0.49 m of a 0.255 m
            tool, tilted 89 deg instead of 10, with a standard error of 0.2 mm).
        trust_saturated_load: largest mean share of a pad's contact normal force on
            saturated (clipped, filled-in) taxels over its fused frames for trust [-]
            (module docstring, Trust; ``SATURATED_LOAD_MAX``).
        cog_off_axis: largest distance of the COG from the contact line in the pad
            plane [m], an error ``cog_off_axis·tan(tilt)`` of the offset common to the
            pads (module docstring; :meth:`~.estimator.PinchEstimator.set_class` sets
            it from the catalogue, :func:`~.pose.cog_off_axis`).
    """

    def __init__(
        self,
        class_name: str | None = None,
        *,
        prior_tilt_std: float = np.pi / 2,
        prior_offset_std: float = 0.1,
        gate: float = 25.0,
        min_frames: int = 3,
        trust_tilt_std: float = np.deg2rad(0.5),
        trust_offset_std: float = 1e-3,
        slip_quarantine: int = 3,
        max_offset: float = math.inf,
        trust_saturated_load: float = SATURATED_LOAD_MAX,
        cog_off_axis: float = 0.0,
    ):
        self.class_name = class_name
        self.cog_off_axis = check_nonnegative("cog_off_axis", cog_off_axis, "m")
        self.max_offset = (
            math.inf if max_offset == math.inf else check_positive("max_offset", max_offset, "m")
        )
        self._p0 = np.diag(
            [
                check_positive("prior_tilt_std", prior_tilt_std, "rad") ** 2,
                check_positive("prior_offset_std", prior_offset_std, "m") ** 2,
            ]
        )
        self.gate = check_nonnegative("gate", gate)
        self.min_frames = int(min_frames)
        if self.min_frames < 1:
            raise InputError("min_frames", min_frames, "an integer >= 1")
        self.trust_tilt_std = check_positive("trust_tilt_std", trust_tilt_std, "rad")
        self.trust_offset_std = check_positive("trust_offset_std", trust_offset_std, "m")
        self.slip_quarantine = int(slip_quarantine)
        self.trust_saturated_load = check_nonnegative("trust_saturated_load", trust_saturated_load)
        self.reset()

    def reset(self) -> None:
        """Forget everything (a new object)."""
        self.n_frames = 0
        self.n_rejected = 0
        self.index = 0
        self.axis_angle = float("nan")
        self._rejections: list[Rejection] = []
        self._since_slip = 10**9
        self._slipping = False
        # pad -> [x0, x1, P00, P01, P11, n fused, B̄00, B̄01, B̄11, s̄, k̄] (B̄ the mean
        # static covariance, s̄ the mean saturated load share, k̄ the mean count of
        # saturated taxels; plain floats: the update is scalar arithmetic)
        self._pads: dict[int, list] = {}

    # ------------------------------------------------------------------------------
    def reject(self, reason: str, *, timestamp: float = 0.0, pad: int = -1) -> None:
        """Record a frame that is not fused (counts as an offered frame)."""
        self.n_rejected += 1
        self._rejections.append(Rejection(self.index, float(timestamp), int(pad), str(reason)))
        del self._rejections[:-16]
        if reason.startswith("slip"):
            self._since_slip = 0
            self._slipping = True
        self.index += 1

    def update(self, observation: PoseObservation, *, pad: int = -1) -> bool:
        """Fuse one observation of pad ``pad``; False (and the reason recorded) if rejected."""
        if not isinstance(observation, PoseObservation):
            raise InputError("observation", observation, "a PoseObservation")
        z0, z1 = float(observation.tilt), float(observation.cog_offset)
        (c00, c01), (c10, c11) = np.asarray(observation.covariance, dtype=float).tolist()
        B = observation.bias_covariance
        if not (
            math.isfinite(z0)
            and math.isfinite(z1)
            and math.isfinite(c00)
            and math.isfinite(c01)
            and math.isfinite(c10)
            and math.isfinite(c11)
        ):
            self.reject("non-finite observation", timestamp=observation.timestamp, pad=pad)
            return False
        if B is None:
            b00 = b01 = b11 = 0.0
        else:
            (b00, b01), (_, b11) = np.asarray(B, dtype=float).tolist()
        # white part R = C - B, with a numerical floor (WHITE_FLOOR)
        r00, r01, r11 = c00 - b00, c01 - b01, c11 - b11
        r00 = max(r00, WHITE_FLOOR[0] ** 2)
        r11 = max(r11, WHITE_FLOOR[1] ** 2)
        lim = 0.999 * math.sqrt(r00 * r11)  # and positive definite
        r01 = min(max(r01, -lim), lim)
        key = int(pad)
        st = self._pads.get(key)
        if st is None:
            st = self._new_pad()
        x0, x1, p00, p01, p11, n = st[0], st[1], st[2], st[3], st[4], st[5]
        # S = P + R and its inverse (2 x 2, symmetric, closed form)
        s00, s01, s11 = p00 + r00, p01 + r01, p11 + r11
        det = s00 * s11 - s01 * s01
        if not det > 0.0:
            self.reject("singular innovation covariance", timestamp=observation.timestamp, pad=pad)
            return False
        i00, i01, i11 = s11 / det, -s01 / det, s00 / det
        n0 = z0 - x0
        n1 = z1 - x1
        d2 = n0 * (i00 * n0 + i01 * n1) + n1 * (i01 * n0 + i11 * n1)
        if self.gate > 0 and n >= self.min_frames and d2 > self.gate:
            self.reject(
                f"outlier: innovation χ² = {d2:.1f} > {self.gate:.1f} "
                f"(tilt {math.degrees(n0):+.2f}°, offset {1e3 * n1:+.2f} mm)",
                timestamp=observation.timestamp,
                pad=pad,
            )
            return False
        # K = P S⁻¹; x += K ν; P ← P - P S⁻¹ P = P S⁻¹ R = K R (no cancellation)
        k00 = p00 * i00 + p01 * i01
        k01 = p00 * i01 + p01 * i11
        k10 = p01 * i00 + p11 * i01
        k11 = p01 * i01 + p11 * i11
        st[0] = x0 + k00 * n0 + k01 * n1
        st[1] = x1 + k10 * n0 + k11 * n1
        st[2] = k00 * r00 + k01 * r01
        st[3] = 0.5 * (k00 * r01 + k01 * r11 + k10 * r00 + k11 * r01)
        st[4] = k10 * r01 + k11 * r11
        n += 1
        st[5] = n
        if B is not None:
            # running mean of the static covariance B̄
            st[6] += (b00 - st[6]) / n
            st[7] += (b01 - st[7]) / n
            st[8] += (b11 - st[8]) / n
        # running means of the frames' saturated load share and taxel count (Trust)
        st[9] += (observation.saturated_load - st[9]) / n
        st[10] += (observation.n_saturated - st[10]) / n
        self._pads[key] = st
        if self.n_frames == 0 or not math.isfinite(self.axis_angle):
            self.axis_angle = observation.axis_angle
        self.n_frames += 1
        self.index += 1
        self._since_slip += 1
        self._slipping = False
        return True

    def _new_pad(self) -> list:
        """State of a pad without observations:
        ``[x0, x1, P00, P01, P11, n, B̄00, B̄01, B̄11, s̄, k̄]``."""
        p = self._p0
        return [
            0.0,
            0.0,
            float(p[0, 0]),
            float(p[0, 1]),
            float(p[1, 1]),
            0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ]

    def mark_stable(self) -> None:
        """Count a slip-free frame towards the quarantine without fusing it."""
        self._since_slip += 1
        self._slipping = False

    def update_tilt(self, tilt: float, variance: float, *, pad: int = -1) -> None:
        """Fuse a tilt-only observation of pad ``pad`` (the COG offset unobserved).

        A scalar Kalman update of the pad's state with ``H = (1, 0)`` and white
        variance ``variance`` [rad²]: the tilt and, through their covariance, the
        offset move; it is not a frame (the frame counts and the static covariance
        ``B̄`` stay). :meth:`PinchEstimator.set_grip_reference` feeds it the axis of the
        grip frames' mean, the contact the hold will have. The pads' states combine
        into the estimate once the pad has a fused frame, so a pad that never gets one
        does not contribute its tilt.

        Raises:
            InputError: a non-finite tilt or a variance that is not positive.
        """
        z = as_finite_float("tilt", tilt)
        r = max(check_positive("variance", variance, "rad^2"), WHITE_FLOOR[0] ** 2)
        key = int(pad)
        st = self._pads.get(key)
        if st is None:
            st = self._new_pad()
        x0, x1, p00, p01, p11 = st[0], st[1], st[2], st[3], st[4]
        s00 = p00 + r
        k0, k1 = p00 / s00, p01 / s00
        nu = z - x0
        st[0] = x0 + k0 * nu
        st[1] = x1 + k1 * nu
        st[2] = p00 - k0 * p00
        st[3] = p01 - k0 * p01
        st[4] = p11 - k1 * p01
        self._pads[key] = st

    def shift(
        self,
        delta: float,
        delta_std: float = 0.0,
        *,
        tilt_change: float = 0.0,
        tilt_change_std: float = 0.0,
    ) -> None:
        """Prediction step of a re-grasp.

        Args:
            delta: commanded displacement of the grasp point along the estimate's
                axis (the right-pointing axis of :attr:`ObjectEstimate.axis_angle`) [m],
                at most the object's length (``max_offset``) and 1 m.
            delta_std: its standard deviation (execution error) [m].
            tilt_change: known change of the tilt [rad].
            tilt_change_std: its standard deviation [rad].
        """
        d = as_finite_float("delta", delta)
        reach = min(self.max_offset, 1.0)  # a move along the object, in m (not mm)
        if not abs(d) <= reach:
            raise OutOfRangeError("delta", d, f"a move of at most {reach:g} m along the object")
        ds = check_nonnegative("delta_std", delta_std, "m")
        dt = as_finite_float("tilt_change", tilt_change)
        dts = check_nonnegative("tilt_change_std", tilt_change_std, "rad")
        for st in self._pads.values():
            st[0] += dt
            st[1] += d
            st[2] += dts * dts
            st[4] += ds * ds

    predict = shift

    # ------------------------------------------------------------------------------
    def _pads_chi2(self, x0: float, x1: float) -> tuple[float, int]:
        """``(χ², pads)``: the residual of the fused pads' states about the combined
        state ``(x0, x1)``, each weighed by its covariance with its static part
        (module docstring, Trust), and the number of pads in it."""
        chi2, used = 0.0, 0
        for st in self._pads.values():
            if st[5] <= 0:
                continue
            c00, c01, c11 = st[2] + st[6], st[3] + st[7], st[4] + st[8]
            det = c00 * c11 - c01 * c01
            d0, d1 = st[0] - x0, st[1] - x1
            chi2 += (c11 * d0 * d0 - 2.0 * c01 * d0 * d1 + c00 * d1 * d1) / det
            used += 1
        return chi2, used

    def _trust(self, c00: float, c11: float, x0: float, x1: float) -> tuple[bool, str]:
        if self.n_frames < self.min_frames:
            return False, f"{self.n_frames} of {self.min_frames} frames fused"
        if self._since_slip < self.slip_quarantine:
            return False, f"slip {self._since_slip} frame(s) ago"
        worst = max(((st[9], pad) for pad, st in self._pads.items() if st[5] > 0), default=(0.0, 0))
        if not worst[0] <= self.trust_saturated_load:
            st = self._pads[worst[1]]
            return False, (
                f"saturated taxels: {100 * st[9]:.0f} % of pad {worst[1]}'s normal force on "
                f"clipped (filled-in) taxels, {st[10]:.1f} a frame over its {st[5]} fused "
                f"frames (> {100 * self.trust_saturated_load:.0f} %: the fills' error is "
                "not in the covariance)"
            )
        ts = math.sqrt(c00)
        os_ = math.sqrt(c11)
        if ts > self.trust_tilt_std:
            return False, (
                f"tilt std {math.degrees(ts):.2f}° > {math.degrees(self.trust_tilt_std):.2f}°"
            )
        if os_ > self.trust_offset_std:
            return False, f"offset std {1e3 * os_:.2f} mm > {1e3 * self.trust_offset_std:.2f} mm"
        if not abs(x1) <= self.max_offset:  # no COG lies that far from the grasp
            return False, (
                f"offset {1e3 * x1:.1f} mm beyond the object's length "
                f"{1e3 * self.max_offset:.1f} mm (a contact the pose model does not explain)"
            )
        if self.gate > 0:
            chi2, used = self._pads_chi2(x0, x1)
            limit = self.gate * (used - 1)
            if used > 1 and not chi2 <= limit:
                return False, (
                    f"the pads disagree: χ² = {chi2:.1f} > {limit:.1f} of their estimates "
                    "about the combined one (a contact the pose model does not explain)"
                )
        return True, (
            f"{self.n_frames} frames, tilt ±{math.degrees(ts):.2f}°, offset ±{1e3 * os_:.2f} mm"
        )

    def _combine_floats(self, with_bias: bool) -> tuple[float, float, float, float, float]:
        """``(x0, x1, C00, C01, C11)`` of :meth:`_combine` in plain floats."""
        used = [st for st in self._pads.values() if st[5] > 0]
        if not used:
            p = self._p0
            return 0.0, 0.0, float(p[0, 0]), float(p[0, 1]), float(p[1, 1])
        if len(used) == 1:
            st = used[0]
            if with_bias:
                return st[0], st[1], st[2] + st[6], st[3] + st[7], st[4] + st[8]
            return st[0], st[1], st[2], st[3], st[4]
        w00 = w01 = w11 = b0 = b1 = 0.0
        for st in used:
            if with_bias:
                c00, c01, c11 = st[2] + st[6], st[3] + st[7], st[4] + st[8]
            else:
                c00, c01, c11 = st[2], st[3], st[4]
            det = c00 * c11 - c01 * c01
            i00, i01, i11 = c11 / det, -c01 / det, c00 / det  # W = C⁻¹ (2 x 2)
            x0, x1 = st[0], st[1]
            w00 += i00
            w01 += i01
            w11 += i11
            b0 += i00 * x0 + i01 * x1
            b1 += i01 * x0 + i11 * x1
        det = w00 * w11 - w01 * w01
        v00, v01, v11 = w11 / det, -w01 / det, w00 / det
        return v00 * b0 + v01 * b1, v01 * b0 + v11 * b1, v00, v01, v11

    def _combined_with_common(self) -> tuple[float, float, float, float, float]:
        """:meth:`_combine_floats` with the static parts and the pads' common error
        ``(cog_off_axis·tan(tilt))²`` of the offset (module docstring)."""
        x0, x1, c00, c01, c11 = self._combine_floats(True)
        if self.cog_off_axis > 0.0 and self.n_frames > 0:
            e = self.cog_off_axis * math.tan(x0)
            c11 += e * e
        return x0, x1, c00, c01, c11

    def _combine(self, with_bias: bool) -> tuple[np.ndarray, np.ndarray]:
        """Generalised least-squares combination of the pads' states (module docstring)."""
        x0, x1, c00, c01, c11 = self._combine_floats(with_bias)
        return np.array([x0, x1]), np.array([[c00, c01], [c01, c11]])

    @property
    def x(self) -> np.ndarray:
        """(2,) combined state (tilt [rad], cog_offset [m])."""
        return self._combine(True)[0]

    @property
    def P(self) -> np.ndarray:
        """(2, 2) combined covariance of the white part alone (optimistic)."""
        return self._combine(False)[1]

    @property
    def covariance(self) -> np.ndarray:
        """(2, 2) reported covariance: white and static parts of every pad combined,
        and the pads' common error (``cog_off_axis``)."""
        _, _, c00, c01, c11 = self._combined_with_common()
        return np.array([[c00, c01], [c01, c11]])

    @property
    def estimate(self) -> ObjectEstimate:
        """The current :class:`ObjectEstimate`."""
        x0, x1, c00, c01, c11 = self._combined_with_common()
        trusted, why = self._trust(c00, c11, x0, x1)
        return fast_new(
            ObjectEstimate,
            {
                "class_name": self.class_name,
                "tilt": x0,
                "axis_angle": float(self.axis_angle),
                "cog_offset": x1,
                "covariance": np.array([[c00, c01], [c01, c11]]),
                "n_frames": self.n_frames,
                "n_rejected": self.n_rejected,
                "trusted": trusted,
                "trust_reason": why,
                "rejections": tuple(self._rejections),
                "slipping": self._slipping,
            },
        )

    def state_dict(self) -> dict[str, Any]:
        """Plain-data snapshot (for logs)."""
        return self.estimate.to_dict()
