"""Tilt and centre-of-gravity offset of a pinched tool from one pad's measurement.

Physics (a tool held in a two-pad pinch, quasi-static):

* The tool's principal axis lies in the pad plane; the pad normals are horizontal, so
  gravity ``g = 9.80665 m/s²`` acts in the pad plane. Each of the ``n`` pads carries
  ``1/n`` of the weight as tangential load, ``f = (m·g/n)·ĝ`` [N] (``ĝ`` the unit
  gravity direction in the pad plane, the direction of the translational shear), and
  ``1/n`` of gravity's torque about the pinch axis as torsion about its normal:
  ``M = ((p_cog - p) × f)·ẑ`` about a point ``p``; about the grasp point on the axis
  this is ``|M| = m·g·d·cos(tilt)/n`` with ``d`` the axial distance to the COG.
* Lever arm: with ``â`` the unit axis direction in the pad plane and ``b̂ = ẑ × â``, the
  COG is ``p_cog = G - s·â`` where ``G = (cop·b̂)·b̂`` is the pad centre's projection
  on the axis line and ``s`` the signed offset (grasp point − COG along ``â``, the
  convention of ``FrameTruth.cog_offset``). The torsion about the pad origin
  ``M_o = (p_cog × f)·ẑ`` then gives
  ``s = (-(cop·b̂)(â·f) - M_o) / ((â × f)·ẑ)``: lever arm = torsion / tangential load.
  The along-axis position of the centre of pressure drops out. With a known load
  vector ``f`` the torsion is taken about the measurement's pivot ``p`` on the axis
  (:mod:`.measure`, step 6): ``M_o = M_p + (p × f)·ẑ``, which takes the lever away
  from the filled-in dead taxels' across-axis shear (the part of the shear the
  conforming traction dominates); its variances are the pivot torsion's.
* The tangential load is the catalogue weight share ``m·g/n`` when the object class is
  known (detector or caller), else the measured shear magnitude.
* **Tilt** (angle of the axis to the horizontal plane): ``û = -ĝ`` is "up" in the pad
  plane and ``ĥ = û × ẑ`` the horizontal. The view is the one looking at the pad
  with its outward normal ``ẑ`` towards the viewer (from the object's side), ``ĥ``
  pointing right and ``û`` up. The axis direction is taken pointing right
  (``â·ĥ >= 0``) and the tilt is **clockwise positive** in that view:
  ``tilt = -atan2(â·û, â·ĥ)`` in [-π/2, π/2). A tool rising to the right has a negative
  tilt. ``s`` is reported along that right-pointing axis.
* A pinch's pads see the tool from opposite sides: a pad whose normal is opposite to
  the reference pad's sees the mirror image, so its tilt and offset are multiplied by
  ``view_sign = -1`` to be expressed in the reference view (:class:`PadContext`).
* Without a pad pose, ``ĝ`` is the measured shear direction (gravity is the only
  tangential load), which is noisy for light tools.
* Limitation: the torsion locates the COG perpendicular to gravity only; a COG off the
  axis line by ``l`` within the pad plane (an L-key's short arm when the key is pressed
  on an edge, roll ≠ 0) adds ``l·tan(tilt)`` to ``s`` (≤ 0.65 mm for the catalogue keys
  at 30° tilt; ideal-frame holds on the keys' edge/valley surfaces, roll 30°, give
  ``(1.1 ± 0.1 mm)·tan(tilt)``, i.e. ``l = z_cog·sin 30°``). The sign of ``l`` (which
  way the short arm points) is not observable from one hold: the section looks the same
  at ±30°. Every pad of the pinch reads that error alike, so it is no per-pad floor:
  for a catalogue tool the filter adds ``(l·tan(tilt))²`` to the fused offset's
  variance (:func:`cog_off_axis`, ``ObjectFilter.cog_off_axis``), and each pad's static
  part holds ``MODEL_OFFSET_STD_KNOWN`` (``MODEL_OFFSET_STD`` when the object is not
  known). Loads are assumed shared equally by the pads.
* Simulation convention (for the world model): pad ``i`` gets the tangential load
  ``f_i = (m·g/n)·ĝ_i`` and the torsion ``M_i = ((p_cog - cop_i) × f_i)·ẑ`` about its
  centre of pressure ``cop_i`` (``sensor.simulate``'s ``torsion`` reference point).

References: the paper's Fig. 16/21 (pose recognition: angle to the horizontal,
clockwise positive, and distance from the COG); soft-finger contact, Johnson (1985).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import as_array, check_nonnegative, check_positive
from .._constants import GRAVITY
from ..exceptions import InputError
from .errors import FrameRejectedError
from .measure import ContactMeasurement, fast_new

__all__ = [
    "GRAVITY",
    "MODEL_TILT_STD",
    "MODEL_OFFSET_STD",
    "MODEL_OFFSET_STD_KNOWN",
    "PadContext",
    "cog_off_axis",
    "PoseObservation",
    "observe_pad",
    "tilt_from_axis",
]

#: model-error floor of the tilt (taxel sampling of narrow lines, rim effects) [rad];
#: filled-in taxels add ``ContactMeasurement.axis_bias_std``
MODEL_TILT_STD = float(np.deg2rad(0.2))
#: model-error floor of the offset of an object whose geometry is not known (no class,
#: or ``model_offset_std`` not given): it covers the off-axis COG of an L-key ×
#: tan(tilt) too, which for a catalogue tool the filter carries instead as an error
#: common to the pads (``ObjectFilter.cog_off_axis``, :func:`cog_off_axis`) [m]
MODEL_OFFSET_STD = 0.3e-3
#: model-error floor of the offset of a catalogue tool, each pad's own [m]: the
#: estimator's error on noise-free frames of the contacts whose COG lies on the
#: contact line (the screwdriver, the keys' flats and lobes: below 0.1 mm,
#: ``tests/test_estimation_pose.py``); the old 0.3 mm floor on top of the measured
#: noise made the screwdriver's error bars twice too wide (``eval pose`` seeds 1-3, the
#: std of error/σ 0.53-0.70)
MODEL_OFFSET_STD_KNOWN = 0.1e-3


@dataclass(frozen=True, eq=False)
class PadContext:
    """Where a pad is, as far as the estimator needs it.

    Attributes:
        gravity_in_pad: (2,) unit gravity direction in the pad plane (pad x, y), or
            None: use the measured shear direction.
        view_sign: +1 if the pad's outward normal points like the reference pad's
            (same view), -1 if opposite (mirror view, the other pad of a pinch).
    """

    gravity_in_pad: np.ndarray | None = None
    view_sign: int = 1

    def __post_init__(self) -> None:
        if self.gravity_in_pad is not None:
            gdir = as_array("gravity_in_pad", self.gravity_in_pad, (2,))
            n = float(np.hypot(gdir[0], gdir[1]))
            if n < 1e-9:
                raise InputError("gravity_in_pad", self.gravity_in_pad, "a non-zero 2-vector")
            gdir = gdir / n
            gdir.setflags(write=False)
            object.__setattr__(self, "gravity_in_pad", gdir)
        vs = self.view_sign  # +-1, np.sign(n1 @ n2) too; a bool is no sign
        ok = isinstance(vs, (int, float, np.integer, np.floating))
        if isinstance(vs, (bool, np.bool_)) or not ok or vs not in (1, -1):
            raise InputError("view_sign", vs, "+1 or -1")
        object.__setattr__(self, "view_sign", int(vs))

    @classmethod
    def from_transform(
        cls,
        transform_pad_to_world: Any,
        reference_normal_in_world: Any = None,
        gravity_in_world: Any = (0.0, 0.0, -1.0),
    ) -> PadContext:
        """Context from the pad pose (e.g. from ``tactile_grasp.hand`` FK).

        Args:
            transform_pad_to_world: (4, 4) pose of the pad frame in the world [m].
            reference_normal_in_world: (3,) outward normal of the reference pad in the
                world; None: this pad is the reference.
            gravity_in_world: (3,) gravity direction in the world (any length).
        """
        T = as_array("transform_pad_to_world", transform_pad_to_world, (4, 4))
        gw = as_array("gravity_in_world", gravity_in_world, (3,))
        R = T[:3, :3]
        g_pad = R.T @ gw
        if float(np.hypot(g_pad[0], g_pad[1])) < 1e-6 * max(float(np.linalg.norm(gw)), 1e-300):
            raise InputError(
                "transform_pad_to_world", "<pose>", "a pad whose plane is not horizontal"
            )
        sign = 1
        if reference_normal_in_world is not None:
            ref = as_array("reference_normal_in_world", reference_normal_in_world, (3,))
            sign = 1 if float(R[:, 2] @ ref) >= 0.0 else -1
        return cls(gravity_in_pad=g_pad[:2], view_sign=sign)


@dataclass(frozen=True, eq=False)
class PoseObservation:
    """Tilt and COG offset from one pad and one frame, in the reference view.

    Attributes:
        tilt: angle of the axis to the horizontal [rad], clockwise positive (reference
            view), in [-π/2, π/2).
        cog_offset: grasp point − COG along the right-pointing axis (reference view) [m].
        covariance: (2, 2) covariance of (tilt [rad], cog_offset [m]) of this
            observation (white noise plus the static part, used for weighting).
        bias_covariance: (2, 2) the static part alone (errors shared by every frame
            of the hold from this pad: tare noise, filled-in taxels, model floor).
        axis_angle: direction angle of the right-pointing axis in this pad [rad].
        load: tangential gravity load used [N].
        load_source: ``"catalogue"`` (m·g/n) or ``"measured"``.
        gravity_source: ``"pose"`` or ``"shear"``.
        timestamp: frame time [s].
        n_saturated: the measurement's saturated (clipped, filled-in) taxels [-]
            (``ContactMeasurement.n_saturated``).
        saturated_load: the share of the contact's normal force on them [-]
            (``ContactMeasurement.saturated_load``): the filter does not trust an
            estimate whose frames rest on them (:mod:`.filter`, "Trust").
    """

    tilt: float
    cog_offset: float
    covariance: np.ndarray
    axis_angle: float
    load: float
    load_source: str
    gravity_source: str
    timestamp: float = 0.0
    bias_covariance: np.ndarray | None = None
    n_saturated: int = 0
    saturated_load: float = 0.0

    @property
    def vector(self) -> np.ndarray:
        """(2,) ``(tilt, cog_offset)`` [rad, m]."""
        return np.array([self.tilt, self.cog_offset])


_DEFAULT_CONTEXT = PadContext()


def tilt_from_axis(axis_angle: float, gravity_in_pad: Any) -> tuple[float, np.ndarray]:
    """Tilt to the horizontal (clockwise positive) of an axis line in a pad.

    Args:
        axis_angle: angle of the axis line from pad x [rad] (either direction).
        gravity_in_pad: (2,) gravity direction in the pad plane.

    Returns:
        ``(tilt [rad] in [-π/2, π/2), (2,) right-pointing unit axis)``.
    """
    gd = as_array("gravity_in_pad", gravity_in_pad, (2,))
    tilt, ax, ay = _tilt_xy(float(axis_angle), float(gd[0]), float(gd[1]))
    return tilt, np.array([ax, ay])


def _tilt_xy(axis_angle: float, gx: float, gy: float) -> tuple[float, float, float]:
    """``(tilt, âx, ây)`` of :func:`tilt_from_axis` in plain floats."""
    n = math.hypot(gx, gy)
    ux, uy = -gx / n, -gy / n  # up
    hx, hy = uy, -ux  # û × ẑ
    ax, ay = math.cos(axis_angle), math.sin(axis_angle)
    if ax * hx + ay * hy < 0.0:
        ax, ay = -ax, -ay
    tilt = -math.atan2(ax * ux + ay * uy, ax * hx + ay * hy)
    if tilt >= 0.5 * math.pi:
        tilt -= math.pi
        ax, ay = -ax, -ay
    return tilt, ax, ay


def cog_off_axis(obj: Any) -> float:
    """Largest distance of a tool's COG from its contact line in the pad plane [m].

    A pad pressed on contact surface ``k`` (roll ``ρ_k`` about the tool's axis, x) sees
    the COG's section offset ``(y, z)`` turned by the roll, ``y·cos ρ - z·sin ρ``
    across the line in its plane (the sections are symmetric about the line a pad
    touches); the frames tell neither the surface nor the sign (the section looks the
    same at ±ρ), so the largest over the surfaces is the standard deviation of an
    error ``l·tan(tilt)`` of the offset (module docstring, Limitation), conservative for
    the contacts where it is smaller (an L-key's flats and lobes: 0). Catalogue:
    screwdriver 0, hex key 1.14 mm, Torx key 1.11 mm (their COG 2.27 / 2.23 mm off the
    long arm's axis, the edges and valleys at 30°).
    """
    _, y, z = (float(v) for v in np.asarray(obj.cog_in_object, dtype=float))
    return max(
        (
            abs(y * math.cos(cs.roll) + sg * z * math.sin(cs.roll))
            for cs in obj.contact_surfaces
            for sg in (1.0, -1.0)
        ),
        default=math.hypot(y, z),
    )


def observe_pad(
    measurement: ContactMeasurement,
    context: PadContext | None = None,
    *,
    mass: float | None = None,
    n_pads: int = 2,
    load: float | None = None,
    pivot: bool = True,
    model_offset_std: float = MODEL_OFFSET_STD,
) -> PoseObservation:
    """Tilt and COG offset from one pad's contact measurement (module docstring).

    Args:
        measurement: from :func:`~tactile_grasp.estimation.measure.measure_contact`.
        context: gravity direction and view of the pad (default: gravity from shear).
        mass: object mass [kg] (catalogue); sets the load ``m·g/n_pads``.
        n_pads: pads sharing the weight [-].
        load: tangential gravity load on this pad [N] (overrides ``mass``); neither:
            the measured shear magnitude.
        pivot: with a known load (``mass`` or ``load``), take the torsion about the
            origin as ``pivot_torsion + pivot × f`` with the known load vector ``f``
            instead of the strip's sum (module docstring); False: the strip's sum.
        model_offset_std: this pad's model-error floor of the offset [m], in the
            static part (``MODEL_OFFSET_STD`` for an object of unknown geometry,
            ``MODEL_OFFSET_STD_KNOWN`` for a catalogue tool, whose off-axis COG the
            filter carries: :func:`cog_off_axis`).

    Raises:
        FrameRejectedError: no gravity direction (shear below noise and no pose), or
            the axis is vertical (no torque from gravity).
        InputError: ``model_offset_std`` is not a finite number >= 0 [m].
    """
    ctx = _DEFAULT_CONTEXT if context is None else context
    if not (type(model_offset_std) is float and 0.0 <= model_offset_std < math.inf):
        model_offset_std = check_nonnegative("model_offset_std", model_offset_std, "m")
    if type(n_pads) is not int and (
        isinstance(n_pads, bool) or not isinstance(n_pads, (int, np.integer))
    ):
        raise InputError("n_pads", n_pads, "a positive integer")
    if n_pads < 1:
        raise InputError("n_pads", n_pads, "a positive integer")
    m = measurement
    sfx, sfy = m.shear_force.tolist()
    F_meas = math.hypot(sfx, sfy)
    if load is not None:
        F = check_positive("load", load, "N")
        load_source = "given"
    elif mass is not None:
        if not (type(mass) is float and mass > 0.0 and mass < math.inf):
            mass = check_positive("mass", mass, "kg")
        F = mass * GRAVITY / n_pads
        load_source = "catalogue"
    else:
        F = F_meas
        load_source = "measured"
        if F <= 2.0 * m.shear_force_std:
            raise FrameRejectedError(
                f"no load: shear {F:.3g} N within 2σ ({m.shear_force_std:.3g} N) of noise"
            )
    if ctx.gravity_in_pad is not None:
        gx, gy = ctx.gravity_in_pad.tolist()
        gravity_source = "pose"
        var_g = 0.0
    else:
        if F_meas <= 2.0 * m.shear_force_std:
            raise FrameRejectedError(
                f"no gravity direction: shear {F_meas:.3g} N within 2σ "
                f"({m.shear_force_std:.3g} N) of noise and no pad pose"
            )
        gx, gy = sfx / F_meas, sfy / F_meas
        gravity_source = "shear"
        var_g = (m.shear_force_std / F_meas) ** 2
    tilt, ax, ay = _tilt_xy(m.axis_angle, gx, gy)
    fx, fy = F * gx, F * gy
    c = ax * fy - ay * fx  # (â × f)·ẑ = ∓F·cos(tilt)
    if abs(c) < 1e-3 * F:
        raise FrameRejectedError("axis along gravity: no gravity torque about the pad normal")
    copx, copy = m.centre_of_pressure.tolist()
    cop_b = -ay * copx + ax * copy  # cop·b̂, b̂ = ẑ × â
    Mo = m.torsion_origin
    sig_m, sig_mb = m.torsion_std, m.torsion_bias_std
    if pivot and load_source != "measured" and m.pivot is not None:
        # torsion about the origin from the pivot torsion and the known load vector:
        # the filled taxels' across-axis shear has no lever about the pivot
        px, py = m.pivot.tolist()
        Mo = m.pivot_torsion + (px * fy - py * fx)
        sig_m, sig_mb = m.pivot_torsion_std, m.pivot_torsion_bias_std
    a_f = ax * fx + ay * fy  # â·f
    s = (-cop_b * a_f - Mo) / c
    var_tilt = m.axis_std**2 + var_g
    # an axis-angle error turns the line about the centre of pressure: G and b̂ move
    # with it, ds/dθ = ((s + cop·â)(â·f) - (cop·b̂)(b̂·f)) / c (= s·tan(tilt) only for
    # a centre of pressure at the pad origin); the lever is the COG's distance along
    # the axis from the centre of pressure, not from G
    cop_a = ax * copx + ay * copy
    b_f = -ay * fx + ax * fy  # b̂·f
    ds_dtilt = ((s + cop_a) * a_f - cop_b * b_f) / c
    var_s = (sig_m / c) ** 2 + ds_dtilt * ds_dtilt * var_tilt
    if load_source == "measured":
        var_s += (s * m.shear_force_std / F) ** 2
    # static part: tare noise and filled-in taxels, plus the model floor
    bias_tilt = MODEL_TILT_STD**2 + m.axis_bias_std**2
    bias_s = (sig_mb / c) ** 2 + model_offset_std * model_offset_std
    sign = ctx.view_sign
    cov = np.array([[var_tilt + bias_tilt, 0.0], [0.0, var_s + bias_s]])
    return fast_new(
        PoseObservation,
        {
            "tilt": sign * tilt,
            "cog_offset": sign * float(s),
            "covariance": cov,
            "axis_angle": math.atan2(ay, ax),
            "load": F,
            "load_source": load_source,
            "gravity_source": gravity_source,
            "timestamp": m.timestamp,
            "bias_covariance": np.array([[bias_tilt, 0.0], [0.0, bias_s]]),
            "n_saturated": m.n_saturated,
            "saturated_load": m.saturated_load,
        },
    )
