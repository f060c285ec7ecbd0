"""The hand-frame estimate of a pinched bar: lever arm = torsion / load, from two pads.

:class:`LeverArmEstimator` is the estimator the closed loop uses
(:class:`~tactile_grasp.planning.GraspPlanner`): it takes every pad's perception
(:func:`~tactile_grasp.perception.perceive`) and the pads' poses from the hand's
kinematics, so it works in the hand base frame with gravity known there, and returns a
:class:`GraspEstimate` (mass, tool axis, grasp point, COG offset along the axis with its
standard error, pinch width). :class:`~tactile_grasp.estimation.PinchEstimator` is the
pad-frame counterpart for a sensor without a hand model (horizontal pad normals, the
reference pad's view); both read the same physics: gravity's moment about the grasp
point, carried by the pads' torsional friction, over the weight.

Assumptions: quasi-static hold (the pads' loads balance the weight); gravity known in
the hand base frame; a bar-like object whose COG lies on its axis (the offset across
the axis, along the pinch axis, has no lever arm about that axis and is not observed).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._arrays import BoundedCache
from .._arrays import cross3 as _cross3
from .._arrays import frozen as _frozen
from .._arrays import grow4 as _grow
from .._arrays import neighbour_sum as _neighbour_sum
from .._arrays import norm3 as _norm
from .._checks import check_gravity, check_positive, check_range
from .._constants import GRAVITY
from ..exceptions import InputError
from . import measure as _measure

__all__ = [
    "DEFAULT_GRAVITY_IN_HAND",
    "GraspEstimate",
    "LeverArmEstimator",
    "patch_load",
    "patch_load_with_fill",
    "fill_variance",
]

#: Gravity in the hand base frame when the gripper points down (fingers along +z of
#: the base, which faces the floor) [m/s^2].
DEFAULT_GRAVITY_IN_HAND = (0.0, 0.0, GRAVITY)


@dataclass(frozen=True)
class GraspEstimate:
    """The planner's belief about the grasped object (hand base frame, SI units).

    Attributes:
        t: time of the last fused frame [s].
        n_frames: frames fused since the last reset (re-grasp).
        in_contact: whether every needed pad touches the object.
        mass: estimated mass [kg] (from the measured load; the prior before lift).
        gravity_in_hand: gravity vector [m/s^2], (3,).
        load_in_hand: the estimated weight ``mass * g`` the fingers carry [N], (3,).
        grasp_point_in_hand: centre of the pads' contact centroids [m], (3,).
        pinch_axis_in_hand: unit vector from the second pad toward the first (from the
            pads' normals, hand kinematics).
        axis_in_hand: unit tool axis (principal axis of the patches) [-], (3,).
        cog_offset: signed COG position along ``axis_in_hand`` from the grasp point [m].
        cog_offset_std: standard error of ``cog_offset`` [m] (inf before 2 frames):
            the frames' noise, the dead taxels' fills and the mass together
            (:class:`LeverArmEstimator`).
        cog_in_hand: ``grasp_point + cog_offset * axis`` [m], (3,).
        tilt: angle of ``axis_in_hand`` below the horizontal, ``asin(a . g / |g|)``
            [rad]: positive where the axis points down (along gravity). The frames do not
            fix the axis' sign, so neither is the tilt's: a tool placed at -0.2 rad
            (:meth:`~tactile_grasp.sim.world.PinchWorld.place`) read +0.21 with the axis
            against its +x. Read it together with ``axis_in_hand``.
        object_name: the detector's object class, or None.
        mu: friction coefficient in use (dimensionless).
        lever_samples: number of frames whose lever arm was usable (load above noise).
        converged: ``n_frames >= min_frames`` and ``cog_offset_std`` at most
            ``max(tolerance, relative_tolerance * |cog_offset|)``.
        pinch_width: distance between the two pad planes [m].
        n_saturated: clipped (saturated) taxels in the pads' summed patches over the
            fused frames since the last reset (``Perception.saturated``) [-].
        saturated_load: the largest pad's mean share of its patch's normal force on
            those taxels over the fused frames, as read (a lower bound) [-]. Taken as
            read, not filled in (:class:`LeverArmEstimator`, Saturated taxels).
    """

    t: float
    n_frames: int
    in_contact: bool
    mass: float
    gravity_in_hand: np.ndarray
    load_in_hand: np.ndarray
    grasp_point_in_hand: np.ndarray
    pinch_axis_in_hand: np.ndarray
    axis_in_hand: np.ndarray
    cog_offset: float
    cog_offset_std: float
    cog_in_hand: np.ndarray
    tilt: float
    object_name: str | None
    mu: float
    lever_samples: int = 0
    converged: bool = False
    pinch_width: float = math.nan
    n_saturated: int = 0
    saturated_load: float = 0.0

    def as_dict(self) -> dict:
        """JSON-friendly summary (SI units)."""
        return {
            "t_s": self.t,
            "n_frames": self.n_frames,
            "in_contact": self.in_contact,
            "mass_kg": self.mass,
            "cog_offset_m": self.cog_offset,
            "cog_offset_std_m": self.cog_offset_std,
            "cog_in_hand_m": self.cog_in_hand.tolist(),
            "axis_in_hand": self.axis_in_hand.tolist(),
            "tilt_rad": self.tilt,
            "object_name": self.object_name,
            "mu": self.mu,
            "converged": self.converged,
            "n_saturated": self.n_saturated,
            "saturated_load": self.saturated_load,
        }


@functools.lru_cache(maxsize=8)
def _coordinates(rows: int, cols: int, pitch: float) -> np.ndarray:
    """(3, rows * cols) rows ``[1, x, y]`` of the taxel centres [m], pad frame."""
    ri, ci = np.divmod(np.arange(rows * cols), cols)
    out = np.stack(
        [np.ones(rows * cols), (ci - 0.5 * (cols - 1)) * pitch, (ri - 0.5 * (rows - 1)) * pitch]
    )
    out.setflags(write=False)
    return out


def patch_load(seg, dilate: int = 1, *, axis: tuple[float, float, float] | None = None):
    """Force and moment (about the pad origin) the object applies to a pad, pad frame.

    Sums ``F_pad = (fx, fy, -fn)`` over the contact taxels dilated by ``dilate`` taxels
    (the rim carries shear but little pressure). Invalid (dead) taxels of the contact
    are filled in (:func:`patch_load_with_fill`).

    Returns:
        ((3,) force [N], (3,) moment [N m]) in pad axes.
    """
    force, moment, _, _ = patch_load_with_fill(seg, dilate, axis=axis)
    return force, moment


def patch_load_with_fill(
    seg,
    dilate: int = 1,
    *,
    axis: tuple[float, float, float] | None = None,
    fills: BoundedCache | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`patch_load` with the variance its filled-in dead taxels leave.

    Filling. With ``axis = (angle [rad] from pad x, cx, cy [m])``, the axis line of a
    line contact (a bar pressed along its axis), an invalid taxel within a taxel of the
    dilated contact is filled from the valid ones at the same distance from the line,
    on both sides (the pad estimator's fill, :func:`tactile_grasp.estimation.measure`
    step 3: the pressure is even across the line, the conforming traction odd). That
    traction grows with the grip, cancels between the line's flanks, and is far larger
    than the weight's share: filled from its 4-neighbours instead, one dead taxel on a
    flank of a Torx key's lobe left a load that cancels no more, and the lever arm read
    at 7 N was off by 17 % (sd over 8 sensors; 1.5 % with this fill, 2.1 % without
    dead taxels). Without ``axis`` (a round patch), a dead taxel with at least two
    contact taxels among its 4-neighbours is filled with their mean; other invalid
    taxels count zero. ``fills``: a store of line-fill weights to reuse
    (:func:`tactile_grasp.estimation.measure.fill_cache`; an estimator keeps one); None:
    the result depends on this frame alone.

    Returns:
        ``(force, moment, fill_xy, fill_std)``: the force [N] and moment [N m] of
        :func:`patch_load`, and per filled-in taxel its centre ``(k, 2)`` [m] and the
        standard deviation of the error of its force on the pad ``(k, 3)`` [N]:
        ``FILL_REL`` (30 %; ``FILL_REL_RIM``, 100 %, on the pad's two outer rings,
        where a line ends) of each filled component, independent between taxels and
        components. That error is the same in every frame of a hold (the dead taxels
        do not move); a force and a moment take it with their own levers
        (:meth:`LeverArmEstimator.update`).
    """
    return _patch_load(seg, dilate, axis, fills)[:4]


def _patch_load(seg, dilate, axis, fills, clipped=None):
    """:func:`patch_load_with_fill`'s four results, and of the ``clipped`` taxels
    ((rows, cols) bool or None) in the summed patch their normal force as read [N]
    and their count (0 without any)."""
    contact = seg.contact_mask
    valid = seg.valid_mask
    f = np.asarray(seg.forces, dtype=float)
    rows, cols = contact.shape
    pitch = float(seg.pitch)
    xyz = _coordinates(rows, cols, pitch)
    fill_xy, fill_std = _NO_FILL
    mask = contact
    for _ in range(int(dilate)):
        mask = _grow(mask)
    if not valid.all():
        f = np.where(valid[..., None], f, 0.0)
        filled = None
        if axis is not None:
            g = _measure._grid(rows, cols, pitch)
            region = _grow(mask)
            vflat = valid.ravel()
            f3 = np.ascontiguousarray(f.reshape(-1, 3).T)
            mask_key = (rows, cols, pitch, vflat.tobytes(), region.tobytes())
            key = (mask_key, *map(float, axis), 0.0)
            fill = _measure._impute(f3, vflat, g, region.ravel(), pitch, key, cache=fills)
            if fill is not None:
                f = f3.T.reshape(rows, cols, 3)
                filled = np.zeros(rows * cols, dtype=bool)
                filled[fill.bad] = True
                filled = filled.reshape(rows, cols)
        if filled is None:
            cf = contact.astype(float)
            n_contact = _neighbour_sum(cf)
            filled = ~valid & (n_contact >= 2.0)
            if filled.any():
                mean = _neighbour_sum(f * cf[..., None]) / np.maximum(n_contact, 1.0)[..., None]
                f[filled] = mean[filled]
        if filled.any():
            mask = mask | filled
            at = filled.ravel()
            fill_xy = xyz[1:, at].T
            fill_std = np.abs(f.reshape(-1, 3)[at]) * _fill_rel(rows, cols).ravel()[at, None]
    # one product gives every sum: rows [1, x, y] of the taxel coordinates times the
    # masked forces -> S[0] = sum f, S[1] = sum x f, S[2] = sum y f
    s = xyz @ (f.reshape(-1, 3) * mask.reshape(-1, 1))
    # F = (fx, fy, fn) with fn = -fz; r x F with r = (x, y, 0)
    force = np.array([s[0, 0], s[0, 1], -s[0, 2]])
    moment = np.array([-s[2, 2], s[1, 2], s[1, 1] - s[2, 0]])
    sat_fn, n_sat = 0.0, 0
    if clipped is not None:
        on = np.asarray(clipped, dtype=bool) & mask & valid  # a clipped NaN is dead
        if on.any():
            fn = f[..., 2][on]
            sat_fn, n_sat = float(fn[fn > 0.0].sum()), int(np.count_nonzero(on))
    return force, moment, fill_xy, fill_std, sat_fn, n_sat


_NO_FILL = (np.zeros((0, 2)), np.zeros((0, 3)))


def fill_variance(fills, origins, centre, e, g_hat) -> tuple[float, float]:
    """Variances of the moment along ``e`` about ``centre`` [N^2 m^2] and of the load
    along ``g_hat`` [N^2] that the pads' filled-in taxels leave (hand frame).

    ``fills``: per pad ``(rotation (3, 3) pad -> hand, fill_xy (k, 2) [m], fill_std
    (k, 3) [N])`` of :func:`patch_load_with_fill`; ``origins``: the pads' origins [m]. A
    filled taxel at ``p`` from the centre with force error ``dF`` moves the moment by
    ``e . (p x dF) = dF . (e x p)`` and the load by ``dF . g_hat``; taxels and
    components independent.
    """
    var_m = var_w = 0.0
    for o, (rot, xy, sd) in zip(origins, fills):
        if sd.shape[0] == 0:
            continue
        p = (np.asarray(o) - centre) + xy @ rot[:, :2].T  # (k, 3), hand frame
        w = np.cross(e, p) @ rot  # (k, 3): e x p in pad axes
        var_m += float(((sd * w) ** 2).sum())
        var_w += float(((sd * (g_hat @ rot)) ** 2).sum())
    return var_m, var_w


#: Relative error of a filled-in dead taxel's value [-]: inside the pad, and on its two
#: outer rings (where a line contact ends and the field along it changes).
FILL_REL = 0.3
FILL_REL_RIM = 1.0


@functools.lru_cache(maxsize=8)
def _fill_rel(rows: int, cols: int) -> np.ndarray:
    rr, cc = np.divmod(np.arange(rows * cols), cols)
    ring = np.minimum(np.minimum(rr, rows - 1 - rr), np.minimum(cc, cols - 1 - cc))
    out = np.where(ring < 2, FILL_REL_RIM, FILL_REL).reshape(rows, cols)
    out.setflags(write=False)
    return out


class LeverArmEstimator:
    """Recursive COG estimate of a bar pinched between two pads.

    Model (quasi-static, per frame k): the pads carry the object's weight ``W = m g``,
    so the moment about the grasp point ``c`` (the centre of the two patches) of the
    loads the object applies to the pads, along the pinch axis ``e``, is
    ``M_k = sum_i ((o_i - c) x F_i + M_i) . e`` (pad origins ``o_i``, summed taxel
    forces ``F_i`` and their moments ``M_i`` about ``o_i``, hand frame). Gravity acts
    at ``c + s a`` on the bar axis ``a``, so ``M = s m ((a x g) . e)``: the lever arm
    is the torsion over the tangential load (DESIGN: lever arm = torsion / load).

    The state does not move while the object is held, so the estimator averages
    ``M_k`` over the frames since the last reset and divides by the weight term; the
    standard error of ``s`` is the frames' spread of ``M`` over sqrt(n) (the sensor
    noise), the static error of the dead taxels' fills (:func:`patch_load_with_fill`,
    :func:`fill_variance`: the same in every frame, so it does not average down) and the relative mass
    uncertainty together. Measured (default faults with the planner's ``crosstalk``
    taking the sensor's 1 % out, 8 sensor seeds, 36 / 15 / 4 mm off, 7 / 4 / 2 N, level
    and 18 deg tilted): the RMS of error over standard error is 0.70 / 0.87 / 1.21 for
    the Torx key, 0.43 / 0.72 / 0.75 for the hex key and 0.22 / 0.56 / 2.09 for the
    screwdriver (its 0.2-0.4 mm errors near the COG are a bias the standard error leaves
    out; ``DECISIVE_BIAS`` of the planner covers it). The mass fuses the prior
    (the catalogue mass, relative standard deviation ``mass_prior_std``) with the
    measured load along gravity, frame by frame (a scalar Kalman update whose frame
    variance is the measured spread). Noise on the light keys' summed load (tens of
    mN against a weight of 0.15-0.2 N) is why the weight, not the per-frame load,
    divides the moment. The axis ``a`` is the mean of the patches' principal axes
    (sign-aligned, projected into the pad plane), from elongated patches only
    (elongation > 1.3); without one it is the horizontal across the pinch.

    Saturated taxels: a pad's clipped taxels (``Perception.saturated``:
    :func:`~tactile_grasp.perception.perceive` takes them from a sensor's frame, or
    beside an array as the planner hands them on) are counted, with the share of the
    patch's normal force they read (``GraspEstimate.n_saturated``,
    ``saturated_load``), and summed as read. Unlike the pad-frame measurement
    (:func:`~tactile_grasp.estimation.measure_contact`), this estimator does not fill
    them in: the lever arm is the torsion over the weight, and the clipped taxels of a
    lobe (its crest, its flanks' conforming shear, clipped alike on both sides) keep
    that torsion's balance as read, while a fill from the lobe's other taxels breaks
    it. Torx key pinched on a lobe 10 and 30 mm off its COG at 8 and 12 N, default
    faults, 2 sensor seeds, 30 frames (9-28 % of a pad's normal force on clipped
    taxels, filled in): as read, the offset's magnitude came 0.2-5.0 mm off (at most
    1.8 standard errors); filled as dead taxels are (the line fill, 100 % fill
    error), 0.5-30 mm off. Noise-free at 12 N, 20 mm off: 20.01 mm as read, -10.2 mm
    filled. Nor is the estimate's convergence refused on them.

    Args:
        gravity_in_hand: gravity [m/s^2], (3,), of norm in [1.5, 30] m/s^2 (a unit
            direction is refused: the load, and the lever arm, scale with it).
        mass_prior: prior mass [kg] (> 0), e.g. the catalogue mass.
        mass_prior_std: relative standard deviation of the prior [-] (> 0).
        min_frames: frames before the estimate may converge (>= 2).
        tolerance: standard error at which it has converged [m] ...
        relative_tolerance: ... or this fraction of ``|cog_offset|`` when larger (a
            far-off grasp needs no sub-millimetre estimate to be re-planned) [-].
        min_load_fraction: frames whose load along gravity is below this fraction of
            the prior weight are not fused (0: off; the planner's ``begin_estimate``
            discards the lift's frames instead, since a light key's summed load can be
            biased by tens of percent where the pad wraps a lobe and taxels are dead).
        load_bias: systematic uncertainty of the measured load, as a fraction of the
            weight, kept in its variance however many frames are averaged [-].
        max_load_deviation: frames whose summed load (in the pad plane) differs from
            the mean of the frames fused so far by more than this fraction of the
            weight plus four frame standard deviations are not fused (a disturbance
            acts) [-].
        load_noise: smallest frame standard deviation assumed for that test [N].
        dilate: taxels added around each contact patch when summing the loads.
    """

    def __init__(
        self,
        gravity_in_hand: Any = DEFAULT_GRAVITY_IN_HAND,
        mass_prior: float = 0.05,
        *,
        mass_prior_std: float = 0.05,
        min_frames: int = 12,
        tolerance: float = 3e-4,
        relative_tolerance: float = 0.1,
        min_load_fraction: float = 0.0,
        load_bias: float = 0.1,
        max_load_deviation: float = 0.3,
        load_noise: float = 0.02,
        dilate: int = 1,
    ) -> None:
        self.gravity = check_gravity("gravity_in_hand", gravity_in_hand)
        self.mass_prior = check_positive("mass_prior", mass_prior, "kg")
        self.mass_prior_std = check_positive("mass_prior_std", mass_prior_std)
        if int(min_frames) != min_frames or min_frames < 2:
            raise InputError("min_frames", min_frames, "an integer >= 2")
        self.min_frames = int(min_frames)
        self.tolerance = check_positive("tolerance", tolerance, "m")
        self.relative_tolerance = check_range("relative_tolerance", relative_tolerance, 0.0, 1.0)
        self.max_load_deviation = check_positive("max_load_deviation", max_load_deviation)
        self.load_noise = check_positive("load_noise", load_noise, "N")
        self.load_bias = check_range("load_bias", load_bias, 0.0, 10.0)
        self.min_load_fraction = check_range("min_load_fraction", min_load_fraction, 0.0, 1.0)
        if int(dilate) != dilate or dilate < 0:
            raise InputError("dilate", dilate, "an integer >= 0")
        self.dilate = int(dilate)
        self.reset()

    def reset(self) -> None:
        """Forget the fused frames (after a re-grasp the grasp point has moved)."""
        self._n = 0
        self._sum_m = 0.0
        self._sum_mm = 0.0
        self._load_n = 0
        self._sum_f = np.zeros(3)
        self._sum_w = 0.0
        self._sum_ww = 0.0
        self._sum_fill_m = 0.0  # sums of the fills' static error std per frame [N m], [N]
        self._sum_fill_w = 0.0
        self._axis_sum = np.zeros(3)
        self._axis_ref: np.ndarray | None = None
        self._last: GraspEstimate | None = None
        # per pad: the shares of its patch normal force on clipped taxels, summed over
        # the fused frames; the clipped taxels of those frames' patches
        self._sat_share: dict[str, float] = {}
        self._n_sat = 0
        # its own line fills (their regions follow the contact, so they change often):
        # an estimate depends on this estimator's frames since reset() only
        self._fills = BoundedCache(32)

    def update(
        self,
        perceptions: Mapping[str, Any],
        pad_poses: Mapping[str, Any],
        t: float,
        *,
        stale: Mapping[str, bool] | None = None,
        object_name: str | None = None,
        mu: float = 0.5,
    ) -> GraspEstimate:
        """Fuse one cycle's patches.

        Args:
            perceptions: pad -> :class:`~tactile_grasp.perception.Perception` or None.
            pad_poses: pad -> :class:`~tactile_grasp.hand.Pose` (hand base frame).
            t: time [s].
            stale: pad -> True when its perception was reused (dropped frame); a
                cycle with a stale pad is not fused (neither its load nor its patches'
                axis).
            object_name: the detector's object class, if any.
            mu: friction coefficient in use.
        """
        names = [n for n, p in perceptions.items() if p is not None and p.contact is not None]
        if len(names) < 2:
            return self._estimate(t, False, object_name, mu, None, None)
        names = names[:2]
        self._width = None
        # a reused perception (dropped frame) adds nothing: not its load, nor its axis
        fresh = not (stale and any(stale.get(n, False) for n in names))
        centroids, forces, moments, origins, fills, sats = [], [], [], [], [], []
        for name in names:
            per = perceptions[name]
            c = per.contact
            pose = pad_poses[name]
            rot = pose.rotation
            centroids.append(pose.position + rot @ np.array([c.centroid[0], c.centroid[1], 0.0]))
            line = c.elongation > 1.3
            f_pad, m_pad, fill_xy, fill_std, sat_fn, n_sat = _patch_load(
                per.segmentation,
                self.dilate,
                (float(c.orientation), float(c.centroid[0]), float(c.centroid[1]))
                if line
                else None,
                self._fills,
                getattr(per, "saturated", None),
            )
            fn_pad = -float(f_pad[2])  # the patch's normal force [N]
            sats.append((sat_fn / fn_pad if fn_pad > 0.0 else 0.0, n_sat))
            forces.append(rot @ f_pad)
            moments.append(rot @ m_pad)
            fills.append((rot, fill_xy, fill_std))
            origins.append(pose.position)
            if fresh and line:
                ang = c.orientation
                self._add_axis(rot @ np.array([math.cos(ang), math.sin(ang), 0.0]), None)
        centre = 0.5 * (centroids[0] + centroids[1])
        # the pinch axis from the kinematics (the pads' normals), not from the noisy
        # centroids: 0.3 mm of centroid noise across a 5 mm key would tilt it by 3 deg
        n1, n2 = pad_poses[names[0]].normal, pad_poses[names[1]].normal
        e = n2 - n1
        e = e / max(_norm(e), 1e-12)
        self._width = abs(float((origins[0] - origins[1]) @ e))
        if self._axis_ref is not None:
            self._axis_sum -= (self._axis_sum @ e) * e
        if fresh:
            g = self.gravity
            gh = g / _norm(g)
            f_tot = forces[0] + forces[1]
            w_meas = float(f_tot @ gh)  # load along gravity [N]
            weight = self._mass()[0] * _norm(g)
            ok_load = self.min_load_fraction <= 0.0 or (
                w_meas >= self.min_load_fraction * self.mass_prior * _norm(g)
            )
            ok_dev = True
            if self._n >= 3:
                # a disturbance shows as a jump of the load from the frames fused so far
                d_load = f_tot - self._sum_f / self._n
                dev = _norm(d_load - (d_load @ e) * e)  # in the pad plane
                spread = max(self._load_spread(), self.load_noise)
                ok_dev = dev <= self.max_load_deviation * weight + 4.0 * spread
            if ok_load and ok_dev:
                m_tot = sum(_cross3(o - centre, f) + m for o, f, m in zip(origins, forces, moments))
                m_e = float(m_tot @ e)
                var_m, var_w = fill_variance(fills, origins, centre, e, gh)
                self._n += 1
                self._sum_m += m_e
                self._sum_mm += m_e * m_e
                self._sum_fill_m += math.sqrt(var_m)
                self._load_n += 1
                self._sum_f = self._sum_f + f_tot
                self._sum_w += w_meas
                self._sum_ww += w_meas * w_meas
                self._sum_fill_w += math.sqrt(var_w)
                for name, (share, n_sat) in zip(names, sats):
                    if n_sat:
                        self._sat_share[name] = self._sat_share.get(name, 0.0) + share
                        self._n_sat += n_sat
        return self._estimate(t, True, object_name, mu, centre, e)

    def _add_axis(self, a: np.ndarray, e: np.ndarray | None) -> None:
        na = _norm(a)
        if na < 1e-9:
            return
        a = a / na
        if self._axis_ref is None:
            self._axis_ref = a.copy()
        self._axis_sum += a if a @ self._axis_ref >= 0 else -a

    def _load_spread(self) -> float:
        """Frame standard deviation of the load along gravity [N] (0 before 3 frames)."""
        n = self._load_n
        if n < 3:
            return 0.0
        mean_w = self._sum_w / n
        return math.sqrt(max(self._sum_ww / n - mean_w**2, 0.0) * n / (n - 1))

    def _mass(self) -> tuple[float, float]:
        """Posterior mass and its standard deviation [kg]."""
        g = _norm(self.gravity)
        m0 = self.mass_prior
        v0 = (self.mass_prior_std * m0) ** 2
        n = self._load_n
        if n < 2:
            return m0, math.sqrt(v0)
        mean_w = self._sum_w / n
        var_w = max(self._sum_ww / n - mean_w**2, 1e-12) * n / (n - 1)
        # variance of the mean measured mass: noise over n frames plus the systematic
        # parts (a load bias, the dead taxels' fills: the same in every frame)
        fill_w = self._sum_fill_w / n
        v_meas = var_w / g**2 / n + (self.load_bias * mean_w / g) ** 2 + (fill_w / g) ** 2 + 1e-30
        m = (m0 / v0 + (mean_w / g) / v_meas) / (1.0 / v0 + 1.0 / v_meas)
        return m, math.sqrt(1.0 / (1.0 / v0 + 1.0 / v_meas))

    def _estimate(self, t, in_contact, object_name, mu, centre, e) -> GraspEstimate:
        g = self.gravity
        last = self._last
        if centre is None:
            if last is not None:
                from dataclasses import replace

                est = replace(
                    last,
                    t=float(t),
                    in_contact=False,
                    object_name=object_name or last.object_name,
                    mu=float(mu),
                    converged=False,
                )
            else:
                z = _frozen(np.zeros(3))
                est = GraspEstimate(
                    t=float(t),
                    n_frames=0,
                    in_contact=False,
                    mass=self.mass_prior,
                    gravity_in_hand=_frozen(g),
                    load_in_hand=z,
                    grasp_point_in_hand=z,
                    pinch_axis_in_hand=z,
                    axis_in_hand=z,
                    cog_offset=0.0,
                    cog_offset_std=math.inf,
                    cog_in_hand=z,
                    tilt=0.0,
                    object_name=object_name,
                    mu=float(mu),
                )
            self._last = est
            return est
        if self._axis_ref is not None and _norm(self._axis_sum) > 1e-9:
            a = self._axis_sum / _norm(self._axis_sum)
        else:  # no elongated patch yet: the horizontal direction across the pinch
            a = _cross3(e, g)
            a = a / max(_norm(a), 1e-12)
        mass, mass_std = self._mass()
        den = mass * float(_cross3(a, g) @ e)  # [N]: M = s * den
        n = self._n
        if n >= 1 and abs(den) > 1e-12:
            m_mean = self._sum_m / n
            s = m_mean / den
            if n >= 2:
                var_m = max(self._sum_mm / n - m_mean**2, 0.0) * n / (n - 1)
                fill_m = self._sum_fill_m / n  # static: does not average down
                std = math.sqrt((var_m / n + fill_m**2) / den**2 + (s * mass_std / mass) ** 2)
            else:
                std = math.inf
        else:
            s, std = 0.0, math.inf
        gh = g / _norm(g)
        tilt = math.asin(min(max(float(a @ gh), -1.0), 1.0))
        width = self._width if self._width is not None else math.nan
        sat_load = max(self._sat_share.values()) / n if n and self._sat_share else 0.0
        est = GraspEstimate(
            t=float(t),
            n_frames=n,
            in_contact=bool(in_contact),
            mass=float(mass),
            gravity_in_hand=_frozen(g),
            load_in_hand=_frozen(mass * g),
            grasp_point_in_hand=_frozen(centre),
            pinch_axis_in_hand=_frozen(e),
            axis_in_hand=_frozen(a),
            cog_offset=float(s),
            cog_offset_std=float(std),
            cog_in_hand=_frozen(centre + s * a),
            tilt=float(tilt),
            object_name=object_name,
            mu=float(mu),
            lever_samples=n,
            converged=bool(
                n >= self.min_frames
                and std <= max(self.tolerance, self.relative_tolerance * abs(s))
            ),
            pinch_width=float(width),
            n_saturated=self._n_sat,
            saturated_load=float(sat_load),
        )
        self._last = est
        return est
