"""Button-press task: find the cap from the wrapping forces, re-centre, press to the trigger.

The closed loop (one :class:`~tactile_grasp.planning.planner.GraspPlanner` step per
cycle, :class:`ButtonTask` deciding, :class:`~tactile_grasp.sim.button_world.ButtonWorld`
executing):

0. **Tare.** With sensor faults on, a few no-load frames at the hover pose re-zero the
   calibration's offsets (the drift since calibration; the calibration fits the
   crosstalk, which left out biased the offsets by about a newton over a 16 x 16 pad).
1. **Touch.** From the hover pose (the nominal cap position, which misses the true
   centre by up to 3 mm per panel axis) the fingertip advances along its normal until the pad
   carries the probe force (:data:`PROBE_FORCE`, 1.3 N: the cap moves about 1 mm of
   the 2.3 mm to its trigger) on two frames in a row, summed over the whole pad (dead
   taxels in-painted): the calibrated and tared noise is zero-mean there (at the
   harsh preset's 5 % noise a standard deviation of 0.4-0.5 N over the 256 taxels,
   plus a per-trial tare bias of up to 0.5 N), where a contact-masked sum of an
   untouched pad keeps the noise above its threshold (0.9-1.9 N at harsh noise: a
   touch at the hover pose on most harsh trials). False touches are rarer, not gone.
2. **Locate.** A crowned fingertip pressed on a flat-topped cap touches it over the
   part of its Hertz disc that lies on the cap; where the disc reaches the cap's rim
   the patch is cut off and the pad wraps the fillet, so the force tilts outward
   (paper Fig. 4). :func:`fit_cap_centre` fits the rigid panel layout (the target's
   outline and its neighbours', types and nominal angle from the panel map) to the
   frame: **contact taxels** lie on some cap, **missing taxels** (inside the expected
   Hertz disc, no contact) lie on none, and **edge taxels** (shear pointing outward,
   ``|f_t| / f_n`` above a threshold) lie on a rim with the outline's normal along
   the shear; contact patches lighter than :data:`PATCH_FORCE` are dropped as sensor
   noise and a truncated loss keeps unmodelled contacts from pulling. Without the rim
   in the patch the fit keeps the prior (the pad centre). The pad holds still while
   it confirms the touch, so the fit takes the mean of the last :data:`FIT_FRAMES`
   frames read at that pose (the locate waits for them) and the segmentation's
   contact mask of that mean: at the harsh preset a single frame's fit landed
   farther from the cap centre than the pad itself (median 3.5 mm against 3.1 mm
   of approach error over six seeds; 1.3 mm from five frames).
3. **Re-centre.** The pad lifts, moves by the estimated offset (the world adds an
   execution error) and touches again; up to three rounds, until the estimated
   offset is below 0.4 mm. Once the press passes 2 N (the disc now spans the cap) the
   fit is refined around the current estimate; more than 1 mm off re-centres again.
   The map's guard (:meth:`ButtonTask.nearer_neighbour`: the approach error is less
   than half the cap pitch): a press point nearer a neighbour's place on the map than
   the target's (the found centre it would re-centre on, or the pad's place when it
   presses where it is) aborts instead of pressing a neighbour (at the harsh preset,
   fits that wandered 11 mm over five rounds pressed one); a fit or refined fit there
   that the task does not move to is a fit astray and the last centre estimate stays.
4. **Press.** The trigger force follows paper Eq. 4, ``F = P A``: the switch behind
   every cap is the same, so the required contact pressure ``P`` of a button type
   (its datasheet value, :attr:`~tactile_grasp.objects.Button.required_pressure`)
   times the cap area ``A`` gives the force; the planner presses until the force on
   the **target cap** (every valid taxel inside the fitted outline, dilated by half a
   taxel; dead taxels in-painted from their neighbours) reaches
   ``press_margin * P A`` on two consecutive frames (or 1.1 times that once), in depth
   steps that shrink as the force nears it. The switch's force-travel curve is
   monotonic, so the force implies the travel past the trigger point; a second cue is
   the bottoming-out of the cap (the series stiffness force/depth, a least-squares
   slope over the last samples, jumps from the switch's ~1 N/mm to the pad's ~4 N/mm
   at the hard stop, i.e. past the trigger travel). The press stops there.
5. **Guards.** Force on one neighbour cap (off-target contact taxels go to the nearest
   neighbour of the map) above ``neighbour_limit`` times its trigger force: back off
   and shift the press point 0.6 mm away from it (twice at most, then abort). A
   press force that would reach the damage guard (half the damage force) aborts at
   once as infeasible; a total force above the guard or a depth far past the
   expected travel aborts with the reason.

The QP step of the planner holds the single soft-finger contact against the switch's
reaction ``-F n`` (no force closure needed: ``requires_closure=False``) and maps the
contact force to the joint torques.

Assumptions: the planner knows the panel layout (button types, switch datasheet,
nominal pose) but not the exact cap position (offset up to 3 mm per panel axis, angle error up to
3 degrees); it knows its fingertip (crown radius, elastomer modulus); the pad presses
along its normal only; quasi-static steps. A dropped frame holds the state for a
cycle.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._arrays import grow4
from .._checks import (
    MAX_OBJECT_DISTANCE,
    as_array,
    as_finite_float,
    check_int,
    check_length,
    check_name,
    check_point_within,
    check_range,
)
from ..exceptions import InputError, OutOfRangeError
from ..objects.shapes import check_transform
from ..perception.segment import segment_surfaces
from ..sensor import get_pad
from .base import Decision, DecisionContext, Task

__all__ = [
    "BUTTON_OBJECTS",
    "ButtonEstimate",
    "ButtonEstimator",
    "CapFit",
    "ButtonTask",
    "fit_cap_centre",
    "hertz_radius",
    "PROBE_FORCE",
    "PATCH_FORCE",
    "TARE_FRAMES",
    "FIT_FRAMES",
]

#: The panel's buttons this task presses (catalogue names).
BUTTON_OBJECTS = ("button_rect", "button_round", "button_irregular")
#: Contact force of the locating touch [N] (the cap moves about 1 mm of its 2.3 mm to
#: the trigger; the Hertz patch of the crowned pad, ~3 mm in radius, reaches the rim).
PROBE_FORCE = 1.3
#: Contact patches lighter than this are sensor noise for the cap fit [N].
PATCH_FORCE = 0.12
#: No-load frames averaged for the tare at the hover pose (faults on).
TARE_FRAMES = 5
#: Frames at most, read at one pad pose (the touch's confirming holds and the fit's
#: own), whose mean the cap fit takes.
FIT_FRAMES = 5


# ============================================================================ the cap fit


@dataclass(frozen=True)
class CapFit:
    """Cap centre fitted to one frame (pad frame).

    Attributes:
        centre: (2,) estimated cap centre [m], pad x/y.
        n_edge: edge taxels used (wrapping shear).
        n_contact: contact taxels used.
        cost: final cost (dimensionless).
    """

    centre: np.ndarray
    n_edge: int
    n_contact: int
    cost: float


def _edge_taxels(forces: np.ndarray, contact: np.ndarray, min_fn: float, min_ratio: float):
    fn = forces[..., 2]
    ft = forces[..., :2]
    ratio = np.hypot(ft[..., 0], ft[..., 1]) / np.maximum(fn, 1e-12)
    return contact & (fn >= min_fn) & (ratio >= min_ratio)


def hertz_radius(force: float, crown_radius: float, modulus: float) -> float:
    """Hertz contact radius ``a = (3 F R / (4 E*))^(1/3)`` [m] of a crowned pad.

    Args:
        force: normal force [N]; crown_radius: R_f [m]; modulus: E* [Pa].
    """
    return float((3.0 * max(force, 0.0) * crown_radius / (4.0 * modulus)) ** (1.0 / 3.0))


def fit_cap_centre(
    forces: np.ndarray,
    contact: np.ndarray,
    centres: np.ndarray,
    outline: Any,
    rotation: np.ndarray,
    fillet_radius: float,
    *,
    disc_radius: float = 0.0,
    prior: np.ndarray | None = None,
    search: float = 4.5e-3,
    min_fn: float = 0.04,
    min_ratio: float = 0.3,
    outlier: float = 1.0e-3,
    others: Any = (),
    peak_taxel_force: float = float("inf"),
    contact_threshold: float = 0.0,
    min_patch_force: float = 0.0,
) -> CapFit:
    """Fit the centre of a cap of known outline to a frame of a crowned pad.

    A crowned pad pressed on a flat cap touches it over the part of its Hertz disc
    (radius ``a`` about the pad centre) that lies on the cap. So, with ``d(.)`` the
    outline's signed distance in the cap frame (``rotation`` maps it to the pad) and ``s`` half a
    taxel pitch (the quantisation of a taxel centre), a centre ``c`` [m] costs::

        sum_contact  max(0, d - s)^2 / s^2            (contact taxels lie on the cap)
      + sum_missing  max(0, -d - s)^2 / s^2           (taxels of the disc without
                                                       contact lie off the cap)
      + sum_edges    w_e [((d + r_f/2)/s)^2 + 2 (1 - g . u)] / 4   (wrapping shear)
      + |c - prior|^2 / (3 mm)^2

    (the contact and edge terms are truncated at ``(outlier / s)^2``: taxels of a
    neighbouring cap do not pull the fit). ``missing`` are valid taxels closer than ``disc_radius - s`` to the pad centre
    without contact; ``edges`` are contact taxels whose in-plane shear ``u`` (the
    object pushes the pad outward at a convex rim) exceeds ``min_ratio`` of the normal
    force, ``g`` the outline's outward normal. A 0.2 mm grid search over
    ``prior ± search`` is refined on a 0.04 mm grid.

    Args:
        forces: (rows, cols, 3) frame forces [N] (NaN: invalid, ignored).
        contact: (rows, cols) bool contact mask.
        centres: (rows, cols, 2) taxel centres [m].
        outline: the cap's :class:`~tactile_grasp.objects.Outline`.
        rotation: (2, 2) orthogonal map of cap-frame (u, v) to pad (x, y) directions
            (a reflection when the cap is seen from the pad: det -1 is allowed).
        fillet_radius: cap rim fillet radius [m].
        disc_radius: radius of the pad's contact disc [m] (0: no missing-taxel term);
            a conservative (small) value, e.g. the Hertz radius of the force.
        prior: (2,) prior centre [m] (default: the pad centre).
        search: half-width of the search box [m].
        min_fn: smallest normal force of an edge taxel [N].
        min_ratio: smallest shear-to-normal ratio of an edge taxel [-].
        outlier: contact or edge taxels farther than this outside the outline [m]
            cost a constant: a truncated loss (robust to unmodelled contacts).
        others: the rest of the panel map, ``(outline, offset, rotation)`` per cap
            (``offset`` (2,) [m] from the target centre in the pad frame): the caps
            are one rigid layout, so ``d`` above is the distance to the union of all
            caps (contact taxels lie on *some* cap, missing taxels on none), and the
            neighbours' patches locate the target too.
        peak_taxel_force: Hertz peak pressure times the taxel area [N]; with
            ``contact_threshold`` [N] (the contact mask's threshold) it shrinks the
            disc of ``missing`` taxels to where the expected force
            ``peak sqrt(1 - r^2/a^2)`` is at least 1.3 times the threshold (a noisy
            frame does not show the faint rim of the patch).
        min_patch_force: contact patches (4-connected) carrying less than this [N]
            are noise and are dropped from the contact taxels.
    """
    valid = np.isfinite(forces).all(axis=-1)
    f = np.where(valid[..., None], forces, 0.0)
    contact = np.asarray(contact, bool) & valid
    if min_patch_force > 0.0 and contact.any():
        from scipy import ndimage

        lab, k = ndimage.label(contact)
        patch = ndimage.sum(f[..., 2], lab, index=np.arange(1, k + 1))
        keep = np.concatenate([[False], np.asarray(patch) >= min_patch_force])
        contact = keep[lab]
    prior = np.zeros(2) if prior is None else np.asarray(prior, float)
    edge = _edge_taxels(f, contact, min_fn, min_ratio)
    pitch = float(np.linalg.norm(centres[0, 1] - centres[0, 0])) if centres.shape[1] > 1 else 1e-3
    s = 0.5 * pitch
    rad = np.hypot(centres[..., 0], centres[..., 1])
    ratio = 1.3 * contact_threshold / max(peak_taxel_force, 1e-12)
    r_miss = disc_radius * math.sqrt(max(0.0, 1.0 - ratio * ratio)) if ratio < 1.0 else 0.0
    missing = valid & ~contact & (rad <= r_miss - s)
    pe = centres[edge]
    ue = f[edge][:, :2]
    ue = ue / np.maximum(np.linalg.norm(ue, axis=1, keepdims=True), 1e-12)
    wmean = max(float(np.mean(f[contact][:, 2])) if contact.any() else 1.0, 1e-9)
    we = 0.25 * f[edge][:, 2] / wmean
    pc = centres[contact]
    pm = centres[missing]
    rot = np.asarray(rotation, float).reshape(2, 2)
    trunc = (outlier / s) ** 2  # robust: taxels this far off the outline stop pulling

    caps = [(outline, np.zeros(2), rot)] + [
        (o, np.asarray(off, float), np.asarray(r, float).reshape(2, 2)) for o, off, r in others
    ]

    def sdf(pts, cands):
        best = None
        for o, off, r in caps:
            dx = pts[None, :, 0] - cands[:, None, 0] - off[0]
            dy = pts[None, :, 1] - cands[:, None, 1] - off[1]
            d, gu, gv = o.sdf(r[0, 0] * dx + r[1, 0] * dy, r[0, 1] * dx + r[1, 1] * dy)
            gx, gy = r[0, 0] * gu + r[0, 1] * gv, r[1, 0] * gu + r[1, 1] * gv
            if best is None:
                best = [d, gx, gy]
            else:
                closer = d < best[0]
                best[0] = np.where(closer, d, best[0])
                best[1] = np.where(closer, gx, best[1])
                best[2] = np.where(closer, gy, best[2])
        return best[0], best[1], best[2]

    def costs(cands: np.ndarray) -> np.ndarray:
        out = np.sum((cands - prior) ** 2, axis=1) / (3e-3) ** 2
        if len(pc):
            d = sdf(pc, cands)[0]
            out += np.sum(np.minimum(np.maximum(0.0, d - s) ** 2 / (s * s), trunc), axis=1)
        if len(pm):
            d = sdf(pm, cands)[0]
            out += np.sum(np.maximum(0.0, -d - s) ** 2, axis=1) / (s * s)
        if len(pe):
            d, gx, gy = sdf(pe, cands)
            dot = gx * ue[None, :, 0] + gy * ue[None, :, 1]
            term = ((d + 0.5 * fillet_radius) / s) ** 2 + 2.0 * (1.0 - dot)
            out += np.sum(we[None, :] * np.minimum(term, trunc), axis=1)
        return out

    g = np.arange(-search, search + 1e-12, 3e-4 if search > 2e-3 else 1.5e-4)
    gx, gy = np.meshgrid(g, g)
    cands = prior + np.column_stack([gx.ravel(), gy.ravel()])
    c = costs(cands)
    best = cands[int(np.argmin(c))]
    g2 = np.arange(-3e-4, 3e-4 + 1e-12, 5e-5)
    gx, gy = np.meshgrid(g2, g2)
    cands = best + np.column_stack([gx.ravel(), gy.ravel()])
    c = costs(cands)
    i = int(np.argmin(c))
    return CapFit(cands[i].copy(), int(edge.sum()), int(contact.sum()), float(c[i]))


# ============================================================================ estimate


@dataclass(frozen=True)
class ButtonEstimate:
    """The planner's belief in the button task (hand frame, SI units).

    Planner-facing fields (see :class:`~tactile_grasp.estimation.hand_frame.GraspEstimate`):
    ``t, n_frames, in_contact, mass, gravity_in_hand, cog_in_hand`` (the contact point:
    the origin of the grasp frame), ``axis_in_hand``, ``cog_offset`` (0),
    ``cog_offset_std`` (0: the contact point is the origin, no COG to estimate), ``object_name``, ``mu``,
    ``converged``.

    Button fields:
        pad_position_in_hand: (3,) pad origin [m]; pad_normal_in_hand: (3,) [-].
        normal_force: total normal force on the pad [N]: every taxel (dead ones
            in-painted), contact or not; zero-mean noise without contact (it can be
            negative).
        target_force: normal force on the taxels of the target cap [N].
        target_force_std: its standard error from the frame's noise [N]: the robust
            noise level of one taxel (:func:`_noise_level`) times the square root of
            the number of taxels summed (0 on a noise-free frame).
        off_target_force: largest normal force on one neighbour cap [N].
        off_target_centroid: (2,) pad-frame centroid of that force [m] (NaN without).
        neighbour_forces: neighbour name -> normal force assigned to it [N].
        contact_area: contact area [m^2].
        cap_fit: the last :class:`CapFit` (None before one ran).
        stale: this cycle's frame was dropped (the estimate is the last one).
    """

    t: float
    n_frames: int
    in_contact: bool
    mass: float
    gravity_in_hand: np.ndarray
    cog_in_hand: np.ndarray
    axis_in_hand: np.ndarray
    object_name: str | None
    mu: float
    pad_position_in_hand: np.ndarray
    pad_normal_in_hand: np.ndarray
    normal_force: float = 0.0
    target_force: float = 0.0
    target_force_std: float = 0.0
    off_target_force: float = 0.0
    off_target_centroid: np.ndarray = field(default_factory=lambda: np.full(2, np.nan))
    neighbour_forces: dict = field(default_factory=dict)
    contact_area: float = 0.0
    cap_fit: CapFit | None = None
    stale: bool = False
    cog_offset: float = 0.0
    cog_offset_std: float = 0.0
    converged: bool = True


def _lateral(v: np.ndarray, n: np.ndarray) -> np.ndarray:
    """``v`` without its component along the unit vector ``n``."""
    return v - (v @ n) * n


def _inpaint(forces: np.ndarray) -> np.ndarray:
    """Invalid (NaN) taxels get the mean of their valid 4-neighbours (0 without)."""
    f = np.array(forces, float)
    bad = ~np.isfinite(f).all(axis=-1)
    if not bad.any():
        return f
    z = np.where(bad[..., None], 0.0, f)
    ok = (~bad).astype(float)
    acc = np.zeros_like(z)
    cnt = np.zeros(bad.shape)
    acc[1:] += z[:-1]
    cnt[1:] += ok[:-1]
    acc[:-1] += z[1:]
    cnt[:-1] += ok[1:]
    acc[:, 1:] += z[:, :-1]
    cnt[:, 1:] += ok[:, :-1]
    acc[:, :-1] += z[:, 1:]
    cnt[:, :-1] += ok[:, 1:]
    fill = acc / np.maximum(cnt, 1.0)[..., None]
    return np.where(bad[..., None], fill, z)


def _noise_level(fz: np.ndarray, valid: np.ndarray) -> tuple[float, float]:
    """``(median, sigma)`` [N] of the normal forces ``fz`` of the ``valid`` taxels:
    sigma is 1.4826 times their median absolute deviation (a robust noise level while
    a contact covers less than half the pad; more, and it only grows)."""
    v = fz[np.asarray(valid, bool)]
    if v.size == 0:
        return 0.0, 0.0
    med = float(np.median(v))
    return med, 1.4826 * float(np.median(np.abs(v - med)))


def _above_noise(
    fz: np.ndarray, contact: np.ndarray, valid: np.ndarray, min_patch: float, level=None
):
    """The contact taxels of normal forces ``fz`` [N] (rows, cols) above the frame's
    noise: above the median of the ``valid`` taxels plus one robust sigma
    (:func:`_noise_level`, or ``level``, its ``(median, sigma)`` when known), in
    4-connected patches carrying at least ``min_patch`` [N]."""
    from scipy import ndimage

    med, sigma = _noise_level(fz, valid) if level is None else level
    m = np.asarray(contact, bool) & np.asarray(valid, bool) & (fz > med + sigma)
    if not m.any():
        return m
    lab, k = ndimage.label(m)
    patch = ndimage.sum(fz, lab, index=np.arange(1, k + 1))
    return np.concatenate([[False], np.asarray(patch) >= min_patch])[lab]


class ButtonEstimator:
    """Force split and cap location for :class:`ButtonTask` (the planner's estimator).

    Each cycle: the normal force on the target cap (every valid taxel whose centre
    lies inside the current outline estimate dilated by half a pitch; NaN taxels
    in-painted from their neighbours), on each neighbour (its contact taxels: the
    off-target contact taxels nearest to its outline in the panel map), the total
    (every valid taxel of the pad), and, when the task asks for it
    (``task.fit_request``), :func:`fit_cap_centre` on the mean of the frames read at
    the current pad pose (at most :data:`FIT_FRAMES`; a ``"locate"`` fit waits until
    it has that many). A dropped frame returns the last estimate marked ``stale``.

    Args:
        task: the owning :class:`ButtonTask`.
    """

    def __init__(self, task: ButtonTask):
        self.task = task
        self.reset()

    def reset(self) -> None:
        """Forget the fused frames."""
        self._n = 0
        self._last: ButtonEstimate | None = None
        self.fit_time = 0.0
        self._owner_key: np.ndarray | None = None
        self._owner_cache: tuple[np.ndarray, np.ndarray] | None = None
        #: the fused frames read at the current pad pose, newest last (forces with
        #: NaN for invalid taxels): the cap fit averages them (see :meth:`update`)
        self._still: list[np.ndarray] = []
        self._still_key: np.ndarray | None = None

    def _owners(self, pose) -> tuple[np.ndarray, np.ndarray]:
        """Per taxel: index into the task's layout of the cap it lies on (0: target,
        nearest neighbour otherwise) and the target mask; cached while the believed
        centre and the pad orientation stay (within 10 um / 1e-4)."""
        task = self.task
        centre = task.target_centre_in_pad(pose)
        rot = task.cap_rotation_in_pad(pose)
        key = np.concatenate([np.round(centre / 1e-5), np.round(rot.ravel() / 1e-4)])
        if self._owner_key is not None and np.array_equal(key, self._owner_key):
            return self._owner_cache
        centres = task.taxel_centres
        dist = []
        for k, (outline, offset) in enumerate(task.layout(rot)):
            dx = centres[..., 0] - centre[0] - offset[0]
            dy = centres[..., 1] - centre[1] - offset[1]
            rk = task.layout_rotations[k](rot)
            dist.append(
                outline.sdf(rk[0, 0] * dx + rk[1, 0] * dy, rk[0, 1] * dx + rk[1, 1] * dy)[0]
            )
        dist = np.stack(dist)  # (n_buttons, rows, cols), target first
        on_target = dist[0] <= 0.5 * task.pitch
        if len(dist) > 1:
            owner = np.where(on_target, 0, 1 + np.argmin(dist[1:], axis=0))
        else:
            owner = np.zeros(on_target.shape, int)
        self._owner_key = key
        self._owner_cache = (owner, on_target)
        return self._owner_cache

    def update(self, perceptions, pad_poses, t, *, stale=None, object_name=None, mu=0.5):
        """Fuse one cycle (see the class doc); arguments as the planner's estimator."""
        task = self.task
        pad = task.pad
        pose = pad_poses[pad]
        self.fit_time = 0.0
        if stale and stale.get(pad, False) and self._last is not None:
            from dataclasses import replace

            self._last = replace(self._last, stale=True, t=float(t))
            return self._last
        per = perceptions.get(pad)
        base = dict(
            t=float(t),
            mass=0.0,
            gravity_in_hand=np.zeros(3),
            axis_in_hand=np.asarray(pose.rotation[:, 0], float),
            object_name=object_name or task.object_name,
            mu=float(mu),
            pad_position_in_hand=np.asarray(pose.position, float),
            pad_normal_in_hand=np.asarray(pose.rotation[:, 2], float),
        )
        fit = self._last.cap_fit if self._last is not None else None
        if per is None or per.contact is None:
            est = ButtonEstimate(
                n_frames=self._n,
                in_contact=False,
                cog_in_hand=np.asarray(pose.position, float),
                cap_fit=fit,
                **base,
            )
            self._last = est
            return est
        self._n += 1
        seg = per.segmentation
        contact = np.asarray(seg.contact_mask, bool) | (np.asarray(seg.labels) >= 0)
        raw = seg.forces.copy()
        raw[~seg.valid_mask] = np.nan
        f = _inpaint(raw)
        centres = task.taxel_centres
        key = np.concatenate([np.asarray(pose.position, float), np.ravel(pose.rotation)])
        if self._still_key is None or not np.allclose(key, self._still_key, rtol=0, atol=1e-9):
            self._still = []
            self._still_key = key
        self._still = [*self._still, raw][-FIT_FRAMES:]
        req = task.fit_request
        if req == "locate" and len(self._still) < FIT_FRAMES:
            req = None  # the locating touch holds still: wait for its frames
        if req is not None:
            t0 = time.perf_counter()
            rot = task.cap_rotation_in_pad(pose)
            fit_raw, fit_contact, fit_thr = raw, contact, float(seg.threshold)
            if len(self._still) > 1:
                # the pad has not moved since these frames (the touch's confirming
                # holds): their mean has the noise over sqrt(k); the contact mask is
                # the segmentation's of that mean (its threshold, capped at a quarter
                # of the peak, sat at 0.8 sigma of one harsh frame's noise on a light
                # touch and put a fifth of the untouched taxels in contact)
                fit_raw = np.mean(self._still, axis=0)
                s2 = segment_surfaces(fit_raw, task.pitch, valley_ratio=0.0)
                fit_contact = np.asarray(s2.contact_mask, bool) | (np.asarray(s2.labels) >= 0)
                fit_thr = float(s2.threshold)
            fn_fit = np.where(fit_contact, _inpaint(fit_raw)[..., 2], 0.0)
            f_c = float(np.sum(fn_fit))
            a = 0.9 * hertz_radius(f_c, task.crown_radius, task.modulus)
            peak = 3.0 * f_c / (2.0 * math.pi * max(a / 0.9, 1e-6) ** 2) * task.pitch**2
            prior = task.target_centre_in_pad(pose) if req == "refine" else np.zeros(2)
            fit = fit_cap_centre(
                fit_raw,
                fit_contact,
                centres,
                task.cap.outline,
                rot,
                task.cap.fillet_radius,
                disc_radius=a,
                prior=prior,
                others=task.neighbour_map(rot, pose, prior),
                peak_taxel_force=peak,
                contact_threshold=fit_thr,
                min_fn=max(0.04, 0.15 * float(np.max(fn_fit))),
                min_patch_force=PATCH_FORCE,
                search=1.5e-3 if req == "refine" else 4.5e-3,
            )
            self.fit_time = time.perf_counter() - t0
            task.fit_request = None
            task.fit_ready = True
            if req == "refine":  # the split below uses the refined centre
                task.centre_before_refine = task.centre_in_hand.copy()
                task.centre_in_hand = pose.position + _lateral(
                    pose.rotation @ np.array([fit.centre[0], fit.centre[1], 0.0]), task.normal
                )
        # force on the target cap (taxels inside its outline, dilated by half a pitch)
        # and on each neighbour (off-target taxels go to the nearest neighbour outline)
        owner, on_target = self._owners(pose)
        # The target force and the whole pad's sum every taxel (dead ones in-painted),
        # contact or not: the noise is zero-mean after calibration and the tare, while
        # a contact mask drops the faint rim of a patch (an under-read) and, on a frame
        # without contact, keeps the noise above its threshold (an over-read: that
        # threshold is capped at a quarter of the frame's peak, so at the harsh
        # preset's 5 % noise the masked sum of the untouched pad read 0.9-1.9 N and the
        # touch test fired at the hover pose; the whole pad's sum spreads by 0.4-0.5 N
        # there, plus a tare bias of up to 0.5 N per trial). A neighbour's force sums its
        # contact taxels that stand out of the frame's noise (above its median plus one
        # robust sigma, in 4-connected patches of at least PATCH_FORCE, the cap fit's
        # noise rule): that errs on the safe side of the neighbour guard (summing its
        # whole region, harsh trials triggered a neighbour), while the bare contact
        # mask read the harsh preset's noise (its threshold at 0.8-2 sigma) as 0.3 N
        # on an untouched neighbour on average, 1.9 N at its 99th percentile, and the
        # guard (2.1 N) backed off and aborted presses that had triggered the target.
        # Those patches grown by one taxel are summed: the threshold (about 2 noise
        # sigmas in a pressed frame, whose contact widens the robust sigma) cuts a
        # real patch's rim, and at the harsh preset a neighbour carrying its guard
        # force (2.1 N) read 1.5-1.9 N without the rim (half the presses straddling two
        # caps triggered the neighbour before the guard fired), 2.0-2.2 N with it;
        # the rim's noise is zero-mean (an untouched neighbour: 0.01-0.04 N on average).
        fz = f[..., 2]
        f_tgt = float(np.sum(fz[on_target]))
        f_all = float(np.sum(fz))
        level = _noise_level(fz, seg.valid_mask)
        sd_tgt = level[1] * math.sqrt(float(np.count_nonzero(on_target)))
        nb_contact = grow4(_above_noise(fz, contact, seg.valid_mask, PATCH_FORCE, level))
        nb_forces = {}
        f_off, cen_off = 0.0, np.full(2, np.nan)
        for k, name in enumerate(task.layout_names[1:], start=1):
            m = (owner == k) & nb_contact & ~on_target
            w = fz[m]
            fk = float(np.sum(w))
            nb_forces[name] = fk
            if fk > f_off:
                f_off = fk
                cen_off = np.array([w @ centres[m][:, 0], w @ centres[m][:, 1]]) / fk
        c = per.contact
        p_hand = pose.position + pose.rotation @ np.array([c.centroid[0], c.centroid[1], 0.0])
        est = ButtonEstimate(
            n_frames=self._n,
            in_contact=True,
            cog_in_hand=p_hand,
            normal_force=f_all,
            target_force=f_tgt,
            target_force_std=sd_tgt,
            off_target_force=f_off,
            off_target_centroid=cen_off,
            neighbour_forces=nb_forces,
            contact_area=float(c.area),
            cap_fit=fit,
            **base,
        )
        self._last = est
        return est


# ============================================================================ the task


class ButtonTask(Task):
    """Press one button of a panel without triggering its neighbours (module doc).

    Args:
        object_name: the target button (``button_rect``, ``button_round``,
            ``button_irregular``).
        hand: the :class:`~tactile_grasp.hand.Hand`.
        pad: the pressing pad.
        panel: the panel layout (the planner's map).
        nominal_transform_panel_to_hand: the panel pose the planner believes [m].
        press_normal_in_hand: direction the pad presses along (unit, hand frame).
        hover_position_in_hand: pad position of the hover pose [m].
        press_margin: stop when the target force reaches this times ``P A`` [-] (> 1).
        neighbour_limit: back off when the force on other caps reaches this fraction
            of their trigger force [-], in (0, 1] (a neighbour would trigger before a
            larger one acts), or ``math.inf``: never back off.
        recentre_tolerance: accept the cap position when the estimated offset is
            below this [m], in (0, 0.05) m (a value in mm is refused), or
            ``math.inf``: press where the approach landed.
        max_locate_rounds: touch-fit-move rounds at most.
        max_shifts: neighbour back-off shifts at most.
        crown_radius: the fingertip's crown radius the planner assumes [m], at
            most 1 m (a flat tip; 20 typed for 20 mm is refused).
    """

    name = "button"
    #: no COG uncertainty widens the press wrench (the origin is the contact point) [m]
    cog_uncertainty = 0.0

    def __init__(
        self,
        object_name: str,
        hand: Any,
        pad: str,
        panel: Any,
        nominal_transform_panel_to_hand: np.ndarray,
        press_normal_in_hand: np.ndarray,
        hover_position_in_hand: np.ndarray,
        *,
        press_margin: float = 1.15,
        neighbour_limit: float = 0.85,
        recentre_tolerance: float = 0.4e-3,
        max_locate_rounds: int = 3,
        max_shifts: int = 2,
        crown_radius: float = 20e-3,
    ) -> None:
        from ..hand import Hand
        from ..objects import ButtonPanel

        check_name("object_name", object_name, BUTTON_OBJECTS)
        # a hand name or a panel left out failed deep inside ("'str' object has no
        # attribute 'pad'")
        if not isinstance(hand, Hand):
            raise InputError(
                "hand",
                hand if isinstance(hand, str) else f"<{type(hand).__name__}>",
                "a tactile_grasp.hand.Hand (Hand.load(name))",
            )
        if not isinstance(panel, ButtonPanel):
            raise InputError(
                "panel",
                f"<{type(panel).__name__}>",
                "a tactile_grasp.objects.ButtonPanel (ButtonPanel.default())",
            )
        b = panel.button(object_name)
        super().__init__(
            object_name,
            pads=(pad,),
            grip_min=0.0,
            grip_max=0.5 * b.switch.damage_force,
            requires_closure=False,
        )
        self.hand = hand
        self.pad = pad
        self.panel = panel
        self.button = b
        self.cap = b.cap
        tpad = get_pad(hand.pad(pad).preset)
        self.pitch = float(tpad.pitch)
        self.taxel_centres = tpad.taxel_centers()
        self.pad_size = tpad.size
        #: the planner's model of its fingertip: crown radius [m], elastomer E* [Pa]
        self.crown_radius = check_length(
            "crown_radius", crown_radius, 1.0, "a fingertip crown radius in m"
        )
        self.modulus = float(tpad.E / (1.0 - tpad.nu**2))
        # the map's pose and the hover point are where the pad is sent: a rotation that
        # is none, or a translation in mm (the hover 133 m away), went to the hand
        self.nominal = np.array(
            check_transform("nominal_transform_panel_to_hand", nominal_transform_panel_to_hand)
        )
        for what, x in (
            ("nominal_transform_panel_to_hand", self.nominal[:3, 3]),
            ("hover_position_in_hand", hover_position_in_hand),
        ):
            check_point_within(what, x, MAX_OBJECT_DISTANCE, "the hand base", (3,))
        n = as_array("press_normal_in_hand", press_normal_in_hand, (3,))
        if not np.linalg.norm(n) > 1e-9:
            raise InputError("press_normal_in_hand", n.tolist(), "a non-zero direction")
        self.normal = n / np.linalg.norm(n)
        self.hover = as_array("hover_position_in_hand", hover_position_in_hand, (3,)).copy()
        press_margin = as_finite_float("press_margin", press_margin)
        if not press_margin > 1.0:
            raise InputError("press_margin", press_margin, "a factor > 1")
        self.press_margin = press_margin
        # math.inf switches a guard off; a finite value past its range is a slip (a
        # neighbour limit of 1.5 let the neighbour trigger first; 0.4 typed for 0.4 mm
        # never re-centred)
        # one expectation for both ends: 1.5 was told "[0.0, 1.0]", whose 0 is refused
        self.neighbour_limit = (
            math.inf
            if neighbour_limit == math.inf
            else as_finite_float("neighbour_limit", neighbour_limit)
        )
        if not 0.0 < self.neighbour_limit <= 1.0 and self.neighbour_limit != math.inf:
            raise OutOfRangeError(
                "neighbour_limit", neighbour_limit, "a fraction in (0, 1], or inf (off)"
            )
        self.recentre_tolerance = (
            math.inf
            if recentre_tolerance == math.inf
            else check_range(
                "recentre_tolerance",
                recentre_tolerance,
                0.0,
                0.05,
                inclusive=False,
                unit="m (or inf: off; in mm?)",
            )
        )
        self.max_locate_rounds = check_int("max_locate_rounds", max_locate_rounds, 1)
        self.max_shifts = check_int("max_shifts", max_shifts, 0)
        #: paper Eq. 4: required contact pressure of this button type [Pa] times the
        #: cap area [m^2] gives the press force [N]
        self.required_pressure = float(b.required_pressure)
        self.cap_area = float(b.cap_area)
        self.press_force = self.required_pressure * self.cap_area
        self.stop_force = self.press_margin * self.press_force
        self.damage_limit = 0.5 * float(b.switch.damage_force)
        # a panel of one button has no neighbour to keep below its trigger force
        self.neighbour_force_limit = self.neighbour_limit * min(
            (bb.switch.trigger_force for bb in panel.buttons if bb.name != object_name),
            default=math.inf,
        )
        self.estimator = ButtonEstimator(self)
        self.reset()

    # ------------------------------------------------------------------ layout
    def layout(self, rotation: np.ndarray) -> list[tuple[Any, np.ndarray]]:
        """The panel map around the target in the pad frame: ``(outline, offset)`` per
        button, target first; ``offset`` [m] is the cap centre relative to the target's
        (``rotation``: :meth:`cap_rotation_in_pad` of the target)."""
        c0 = self.button.centre_in_panel
        R = rotation @ _rot2(-self.button.angle)  # panel (x, y) -> pad (x, y)
        return [(b.cap.outline, R @ (b.centre_in_panel - c0)) for b in self._layout]

    def neighbour_map(self, rotation: np.ndarray, pose: Any, prior: np.ndarray) -> list:
        """``(outline, offset, rotation)`` of the neighbours that can reach the pad when
        the target is near ``prior`` [m] (pad frame), for :func:`fit_cap_centre`."""
        out = []
        reach = 0.5 * float(np.hypot(*self.pad_size)) + 4.5e-3
        for (o, off), rf in zip(self.layout(rotation)[1:], self.layout_rotations[1:]):
            if np.linalg.norm(prior + off) - o.max_radius() < reach:
                out.append((o, off, rf(rotation)))
        return out

    @property
    def layout_names(self) -> tuple[str, ...]:
        """Button names in :meth:`layout` order (target first)."""
        return tuple(b.name for b in self._layout)

    @property
    def layout_rotations(self):
        """Per button of :meth:`layout`: a function of the target's cap rotation giving
        that cap's (u, v) -> pad (x, y) map."""
        a0 = self.button.angle
        return [(lambda rot, da=b.angle - a0: rot @ _rot2(da)) for b in self._layout]

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Start a new trial (phase ``touch`` at the hover pose)."""
        self._layout = [self.button] + [b for b in self.panel.buttons if b.name != self.object_name]
        self.phase = "touch"
        self.fit_request: str | None = None  # "locate" or "refine": the estimator fits
        self.fit_ready = False
        self.refined = False
        self.command = self.hover.copy()  # commanded pad position [m], hand frame
        self.lateral = self.hover.copy()  # hover point above the current press point
        self.locate_rounds = 0
        self.shifts = 0
        self.touch_depth: float | None = None
        self.trigger_cue = ""
        self._above = 0  # consecutive frames with the target force above the stop force
        self._touching = 0  # consecutive frames at the probe force (touch phase)
        #: the centre estimate before the estimator's last refine fit replaced it
        #: (restored when that fit lands nearer a neighbour's place on the map)
        self.centre_before_refine: np.ndarray | None = None
        self.history: list[tuple[float, float]] = []  # (depth [m], target force [N])
        self.fits: list[CapFit] = []
        self.centre_in_hand = self._nominal_centre_in_hand()

    def _nominal_centre_in_hand(self) -> np.ndarray:
        return self._mapped_centre_in_hand(self.button)

    def _mapped_centre_in_hand(self, button) -> np.ndarray:
        """A cap's centre in the hand frame through the map (the nominal panel pose)."""
        c = button.centre_in_panel
        return (self.nominal @ np.array([c[0], c[1], 0.0, 1.0]))[:3]

    def nearer_neighbour(self, centre_in_hand: np.ndarray) -> str | None:
        """The neighbour whose mapped cap centre lies nearer ``centre_in_hand`` [m]
        (in the panel plane) than the target's mapped centre, or None. A located cap
        there is a neighbour, or a fit gone astray: the map's approach error (the
        world's: up to 3 mm per panel axis) is less than half the 9 mm cap pitch."""
        c = np.asarray(centre_in_hand, float)
        d0 = float(np.linalg.norm(_lateral(c - self._nominal_centre_in_hand(), self.normal)))
        best, name = d0, None
        for b in self.panel.buttons:
            if b.name == self.object_name:
                continue
            d = float(np.linalg.norm(_lateral(c - self._mapped_centre_in_hand(b), self.normal)))
            if d < best:
                best, name = d, b.name
        return name

    def depth(self) -> float:
        """Commanded depth of the pad below the hover pose along the normal [m]."""
        return float((self.command - self.lateral) @ self.normal)

    def cap_rotation_in_pad(self, pose) -> np.ndarray:
        """(2, 2) map of the target cap's (u, v) axes to pad (x, y), nominal panel pose
        (a reflection: the pad looks at the cap from above its top face)."""
        R = pose.rotation.T @ self.nominal[:3, :3]
        return R[:2, :2] @ _rot2(self.button.angle)

    def target_centre_in_pad(self, pose) -> np.ndarray:
        """Believed target cap centre in the frame of a pad at ``pose`` [m], (2,)."""
        d = pose.rotation.T @ (self.centre_in_hand - pose.position)
        return d[:2].copy()

    # ------------------------------------------------------------------ wrenches
    def task_wrench_set(self, estimate: Any) -> np.ndarray:
        """The switch's reaction on the cap, ``-F n`` [N] (F: the measured target force,
        at least 0.05 N), about the contact point (the grasp frame's origin)."""
        f = max(float(getattr(estimate, "target_force", 0.0)), 0.05)
        n = np.asarray(getattr(estimate, "pad_normal_in_hand", self.normal), float)
        return np.concatenate([-f * n, np.zeros(3)])[None, :]

    # ------------------------------------------------------------------ policy
    def _move(self, action: str, reason: str, target: np.ndarray, **data) -> Decision:
        self.command = np.asarray(target, float).copy()
        return Decision(action, reason, pad_targets={self.pad: self.command.copy()}, data=data)

    def _relocate(self, shift_hand: np.ndarray, reason: str, **data) -> Decision:
        """Lift, move the press point by ``shift_hand`` [m] and touch again."""
        self.lateral = self.lateral + _lateral(shift_hand, self.normal)
        self.phase = "touch"
        self._touching = 0
        self.touch_depth = None
        self.refined = False
        return self._move("recentre", reason, self.lateral, **data)

    def decide(self, context: DecisionContext) -> Decision | None:
        """The state machine of the module doc."""
        est = context.estimate
        q = np.asarray(context.q, float)
        if getattr(est, "stale", False):
            return Decision("hold", "frame dropped: waiting for the next one")
        n = self.normal
        f_all = float(est.normal_force) if est.in_contact else 0.0
        if self.stop_force >= self.damage_limit:
            self.phase = "done"
            return self._move(
                "abort",
                f"infeasible: F = P A = {self.press_force:.1f} N (x{self.press_margin:.2f}) "
                f"reaches the damage guard {self.damage_limit:.1f} N",
                self.lateral,
            )
        if self.phase == "touch":
            self._touching = self._touching + 1 if f_all >= PROBE_FORCE else 0
            if self._touching == 1:  # one frame can be noise: hold and read again
                return Decision("hold", f"{f_all:.2f} N: confirming the touch")
            if self._touching >= 2:
                self.phase = "locate"
                self.fit_request = "locate"
                self.fit_ready = False
                return Decision("hold", f"touching at {f_all:.2f} N: locating the cap")
            if self.depth() > 8e-3:
                return self._move("abort", "no contact within 8 mm of the hover pose", self.lateral)
            step = 0.3e-3 if f_all < 0.05 else 0.08e-3
            return self._move("press", "touching", self.command + step * n)
        if self.phase == "locate":
            if not self.fit_ready:  # the frame of the fit was dropped
                self.fit_request = "locate"
                return Decision("hold", "waiting for a frame to fit the cap")
            fit = est.cap_fit
            self.fits.append(fit)
            self.locate_rounds += 1
            pose = self.hand.pad_pose(self.pad, q)
            shift = _lateral(pose.rotation @ np.array([fit.centre[0], fit.centre[1], 0.0]), n)
            found = pose.position + shift
            off = float(np.linalg.norm(fit.centre))
            move = off > self.recentre_tolerance and self.locate_rounds < self.max_locate_rounds
            # the map's guard on the point the task presses next: the found centre when
            # it re-centres, the pad's place when it presses here
            other = self.nearer_neighbour(found if move else pose.position)
            if other is not None:
                self.phase = "done"
                what = "cap located" if move else "press point"
                return self._move(
                    "abort",
                    f"{what} nearer {other}'s place on the map than the target's: "
                    "not pressing a neighbour",
                    self.lateral,
                )
            if move or (
                off <= max(1.0e-3, self.recentre_tolerance) and self.nearer_neighbour(found) is None
            ):
                # else a fit astray, or one farther off than the refine would re-centre
                # on while the task presses here: the split keeps the last estimate
                # (taking it split the press's force onto a neighbour's cap: at the
                # harsh preset a last round's fit 5.5 mm off put the target's 1.1 N on
                # a neighbour and the guard backed off the target twice, then aborted)
                self.centre_in_hand = found
            if move:
                return self._relocate(
                    shift,
                    f"cap found {off * 1e3:.2f} mm off ({fit.n_edge} edge taxels): re-centring",
                    offset_m=off,
                    n_edge=fit.n_edge,
                )
            self.phase = "press"
            if self.touch_depth is None:
                self.touch_depth = self.depth()
            self.history = []
            return self._move(
                "press",
                f"cap located ({off * 1e3:.2f} mm, {fit.n_edge} edge taxels): pressing to "
                f"F = P A = {self.press_force:.2f} N",
                self.command + 0.1e-3 * n,
            )
        if self.phase == "press":
            return self._press(est, q, f_all)
        return Decision("hold", "done")

    def _stiffness(self, force_std: float = 0.0) -> float:
        """Series stiffness d(target force)/d(depth) [N/m]: least-squares slope over the
        last samples spanning at least 0.2 mm (0 without enough of them), less its
        standard error for samples of standard error ``force_std`` [N] (over the
        press's last steps, 0.05-0.12 mm apart, 1-2 N/mm at the harsh preset's 0.45 N
        on the irregular cap: two of its presses "bottomed out" at 4.2-4.3 N/mm
        without a trigger)."""
        h = self.history[-6:]
        if len(h) < 4 or h[-1][0] - h[0][0] < 0.2e-3:
            return 0.0
        d = np.array([x[0] for x in h])
        f = np.array([x[1] for x in h])
        d = d - d.mean()
        dd = max(float(d @ d), 1e-18)
        return float((d @ (f - f.mean())) / dd) - force_std / math.sqrt(dd)

    def _press(self, est, q, f_all: float) -> Decision:
        n = self.normal
        if self.fit_ready and self.refined and est.cap_fit is not None and self.fit_request is None:
            # the refine fit of the last frame: far off -> re-centre from the top
            self.fit_ready = False
            pose = self.hand.pad_pose(self.pad, q)
            off = float(np.linalg.norm(est.cap_fit.centre))
            limit = max(1.0e-3, self.recentre_tolerance)
            if off > limit and self.locate_rounds < self.max_locate_rounds + 1:
                self.locate_rounds += 1
                shift = _lateral(
                    pose.rotation @ np.array([est.cap_fit.centre[0], est.cap_fit.centre[1], 0.0]),
                    n,
                )
                other = self.nearer_neighbour(pose.position + shift)
                if other is not None:
                    self.phase = "done"
                    return self._move(
                        "abort",
                        f"refined fit nearer {other}'s place on the map than the target's: "
                        "not pressing a neighbour",
                        self.lateral,
                    )
                return self._relocate(shift, f"refined fit {off * 1e3:.2f} mm off: re-centring")
            back = self.centre_before_refine
            if back is not None and (
                off > limit or self.nearer_neighbour(self.centre_in_hand) is not None
            ):
                # a refined fit astray, or one too far off that the task does not
                # re-centre on (its rounds used up): the split keeps the last estimate
                self.centre_in_hand = back
        f_t = float(est.target_force)
        f_off = float(est.off_target_force)
        depth = self.depth()
        self.history.append((depth, f_t))
        if f_all >= self.damage_limit:
            return self._move(
                "abort",
                f"force {f_all:.1f} N reached the damage guard {self.damage_limit:.1f} N",
                self.lateral,
            )
        # the force cue takes the target force one standard error down (its noise: a
        # sum over the cap's taxels, most of them unloaded on a large cap; at the
        # harsh preset 0.2 N on the rectangular cap, 0.45 N on the irregular one;
        # presses released on noise 0.5-0.9 N over the truth, short of the trigger)
        f_low = f_t - float(getattr(est, "target_force_std", 0.0))
        self._above = self._above + 1 if f_low >= self.stop_force else 0
        if self._above >= 2 or f_low >= 1.1 * self.stop_force:
            self.trigger_cue = "force"
            self.phase = "done"
            return self._move(
                "release",
                f"trigger: target force {f_t:.2f} N >= {self.stop_force:.2f} N (F = P A)",
                self.lateral,
                cue="force",
            )
        k = self._stiffness(f_t - f_low)
        if f_low > self.press_force and k > 4000.0:
            self.trigger_cue = "bottomed"
            self.phase = "done"
            return self._move(
                "release",
                f"trigger: cap bottomed out (stiffness {k / 1e3:.1f} N/mm)",
                self.lateral,
                cue="bottomed",
            )
        if f_off >= self.neighbour_force_limit:
            if self.shifts >= self.max_shifts:
                return self._move(
                    "abort", f"neighbour at risk: {f_off:.2f} N on a neighbour cap", self.lateral
                )
            self.shifts += 1
            away = -np.asarray(est.off_target_centroid, float)
            na = float(np.linalg.norm(away))
            u = away / na if na > 1e-9 else np.zeros(2)
            pose = self.hand.pad_pose(self.pad, q)
            shift = pose.rotation @ np.array([u[0], u[1], 0.0]) * 0.6e-3
            return self._relocate(
                shift, f"{f_off:.2f} N on a neighbour: backing off and shifting 0.6 mm away"
            )
        if not self.refined and f_all >= 2.0:
            self.refined = True
            self.fit_request = "refine"
            self.fit_ready = False
            return Decision("hold", f"{f_all:.2f} N: refining the cap fit")
        if self.touch_depth is not None and depth - self.touch_depth > 6e-3:
            return self._move("abort", "no trigger within 6 mm of travel", self.lateral)
        ratio = f_t / self.press_force
        step = 0.3e-3 if ratio < 0.5 else (0.12e-3 if ratio < 0.85 else 0.05e-3)
        return self._move("press", f"pressing: {f_t:.2f} N on the cap", self.command + step * n)


def _rot2(a: float) -> np.ndarray:
    """2x2 rotation by ``a`` [rad]."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s], [s, c]])
