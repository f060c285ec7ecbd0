"""One tactile frame -> one contact measurement: axis line, centre of pressure, shear wrench.

This is the per-frame fast path of the estimator. The passes over the taxels run as
numba kernels (:mod:`._kernels`: rough axis and strip, windowed axis, sums); Python
keeps the tare, the dead-taxel masks and fill weights (cached per mask and axis pose),
the rejections and the result records. The pads of a pinch are measured in one call
(:func:`measure_contacts`; frames held component-major, (3, n) fields per frame);
``tactile-grasp bench --only estimation`` times it. Pad frame and force
convention of CONTRIBUTING.md:
``forces[r, c] = (fx, fy, fn)`` [N], ``(fx, fy)`` the traction the object applies to
the pad, ``fn >= 0`` compressive; taxel centres at ``x = (c - (cols-1)/2)·pitch``,
``y = (r - (rows-1)/2)·pitch``.

Steps and their assumptions:

1. **Tare** (:class:`Tare`): the mean of unloaded frames read just before the grasp is
   subtracted (static offsets, and the offset at the current temperature); its
   per-axis scatter is the white-noise level. Without a tare the noise is estimated
   from the frame (negative normal readings are noise only; MAD of the off-contact
   shear), and offsets stay as error. Per-taxel gains are the calibration's job
   (:mod:`tactile_grasp.sensor.calibration`).
2. **Axis line, first pass**: principal axes of the normal force above a threshold
   (``max(3σ_n, 0.15·max fn)``). The tool is a prism pressed along its principal axis,
   so its contact is mirror-symmetric about the axis line and invariant along it; a
   clearly elongated contact lies along its major axis, otherwise (a double line
   across a flute or valley can be wider than long) the axis is the eigenvector along
   which the pressure varies least (smaller directional-gradient energy). The
   **contact strip** is every taxel within the thresholded contact's half-width plus
   ``STRIP_MARGIN`` pitch (which also collects the crosstalk spill-over) of the line.
3. **Invalid taxels** (NaN, flagged dead; and the taxels a ``TactileFrame`` records as
   saturated, ``frame.saturated``: a reading clipped at the pad's range is a lower
   bound of the force, no value of it, and read as NaN; ``ContactMeasurement``
   counts them, ``n_saturated``) inside the strip are filled from valid strip
   taxels of both sides of the line at the same distance ``|η|`` from it
   (:func:`_impute`, :func:`_fill_weights`: the field is invariant along the axis up
   to the linear torsion part, the pressure is even in ``η`` and the conforming
   traction odd); they are filled again about the refined axis of step 4 (the rough
   axis can be far off for a wide contact) and the axis refined once more. A frame
   with fewer than ``min_valid_fraction`` valid taxels is a dropped frame
   (:class:`~tactile_grasp.estimation.errors.FrameRejectedError`). Limitation: where a
   line contact ends on the pad's rim the field is not invariant, and a dead taxel
   there is filled poorly; step 6 takes its lever away, step 5 says what is left.
4. **Axis line, second pass**: second moments of every strip taxel's normal force (no
   threshold: thresholding a taxel-sampled line biases its angle) under the smooth
   window ``(1 - r²/R²)²`` centred on the contact. The windowed field is symmetric
   about the line whatever the pad's square border clips off, so the line is an
   eigenvector (the one closest to the first pass; for a contact wider than
   ``AXIS_GRADIENT_HALF`` pitch, the one closest to the direction of least pressure
   variation, :func:`._kernels.gradient_axis`, computed from valid taxels only). Where such a
   wide contact's windowed moments are also nearly isotropic (anisotropy below
   ``GRADIENT_MAX_ANISOTROPY``: a fluted handle spanning the pad) their eigenvectors
   are ill-conditioned and the gradient axis itself is the angle, its noise
   propagated through the structure tensor (its window: ``GRADIENT_WINDOW`` of the pad
   side, off the outer ``GRADIENT_RIM_RINGS`` rings, whose compliance bends the
   pressure where the contact meets the border). ``R`` adapts to the contact's
   half-width: for narrow lines it is the pad's inscribed circle (8 mm on the 16 mm
   pad), since a line thinner than the pitch is aliased by the taxel grid and only a
   long stretch of it averages that out (``eval pose``, seeds 1-12, against the
   7 mm window of before: the star key's tilt p95 at most 0.98° on any seed instead
   of 1.50°, its mean over seeds 0.67 -> 0.50°; median tilt errors 11-38 % lower for
   every tool; COG figures unchanged within their seed-to-seed noise; 9 mm gave a
   similar tilt, 10 mm broke the screwdriver's, median 0.28°); 5 mm for contacts wider than
   5 mm, which reach the pad's rim, whose compliance breaks the along-axis
   invariance. Accuracy: sub-taxel; on ideal frames ~0.05° median for lines and the
   fluted handle.
   The shear wrench is summed over the strip: force ``F = Σ (fx, fy)`` [N] and the
   torsion about the pad origin ``M_o = Σ x·fy - y·fx`` [N·m]. A linear
   nearest-neighbour crosstalk ``c`` (when ``crosstalk`` is given) is taken out of the
   shear taxel by taxel before the sums (:func:`._kernels.unmix_shear`):
   scaling the sums by ``1/(1 + 4c)`` is exact only where the strip holds all the
   spill, and the strip of a line contact does not (at 1 % crosstalk the COG offset
   read 0.3-0.6 % short, noise-free ``eval pose`` seed 7; 0.05-0.2 % unmixed).
5. **Uncertainty** (white noise ``σ`` per taxel and axis, independent): ``σ_F = σ·√N``
   (inflated by ``√(1 + 1/n_tare)``), ``σ_M = σ·√(Σ |r_i|²)`` per frame; the static
   part, the same in every frame of a hold, is ``σ_M/√n_tare`` (the tare's own noise)
   plus the lever ``r ×`` the fill error of each filled-in taxel. A filled shear
   component (along and across the axis) is uncertain by the larger of two terms: a
   floor of ``IMPUTE_REL`` of its value (~30 %; 100 % on the pad's rim, where a line
   contact ends and its unpaired conforming traction has the longest lever), and the
   scatter of its own local fit's residuals beyond the white noise
   (:func:`._kernels.fill_residuals`: the taxel sampling of a line thinner than the
   pitch makes taxels at the same ``|η|`` read differently, a sub-taxel roughness
   the fill's model cannot follow and that a smooth stretch of line does not have);
   in quadrature, the fit's slope in ``|η|`` times ``IMPUTE_ETA_STD`` (a thin line's
   conforming traction changes sign within a fraction of a pitch of the line the fill
   mirrors about). So a pad with a badly placed dead taxel weighs little in the
   fusion. Against the floor alone, on ``eval pose`` (seeds 7/11/13, 40 pinches
   each): hex-key COG median 0.57/0.44/0.51 -> 0.45/0.41/0.45 mm, star key
   0.51/0.48/0.78 -> 0.52/0.54/0.72 mm; with dead taxels alone and no noise (seed 1)
   the star key's 0.40 -> 0.29 mm (0.25 mm if the better pad were always known);
   the axis-angle standard deviation propagates the normal-force noise through the
   windowed moments, ``σ_α = σ_n·√(Σ (w ξ η)²)/(W·(λ1 - λ2))`` (ξ, η along and across
   the axis, w the window, W the windowed load, λ the windowed moments); its static
   part from filled taxels uses ``IMPUTE_REL·fn`` per filled taxel in place of ``σ_n``.
6. **Pivot** (dead-taxel-robust torsion). The conforming traction of a prism points
   across the axis and is odd in ``η``: it carries no net force and no torsion, but a
   filled taxel's error ``e`` (mostly across the axis) adds ``r_b × e`` to ``M_o``.
   About a point ``p`` on the axis at the filled taxel's ``ξ`` that error has no
   lever, and ``M_o = M_p + p × F``. So ``p`` is the ξ-centroid of the filled taxels
   weighted by their fill variance (shrunk towards the contact centre by the white
   noise ``σ²·N·ξ_p²/PIVOT_FRAMES`` a far pivot adds over a hold), and with a known
   load vector ``F`` (catalogue weight share and pad pose, :mod:`.pose`) the torsion
   about the origin is ``M_p + p × F``: exact for one filled taxel up to its small
   along-axis error × ``η``. Without filled taxels ``p`` is the contact centre.
   Limitation: no one pivot removes the levers of several filled taxels spread along
   the axis. That decides the star key's worst pinches: a Torx valley's flanks carry
   40-60 mN of across-axis conforming shear per taxel, which the fill misses by up to
   25 mN per dead taxel against a 75 mN weight share per pad (``eval pose`` seed 5,
   star key pinch 34: the pads' offsets -6.69 / -13.69 mm with dead taxels the only
   fault, -10.27 mm on both without faults, truth -9.67 mm). Over 40 star-key pinches
   (seeds 3 / 5) the default faults give a COG median of 0.65 / 0.71 mm and a p95 of
   2.86 / 3.43 mm; the same faults without dead taxels give 0.39 / 0.40 mm and
   1.15 / 1.21 mm. Better interpolation does not remove it (eleventh session, a
   noise-free per-pad study on tuning seeds 7 / 11 / 13): a penalised spline in ``η``
   with a linear ``ξ`` term, a pressure-concentration factor per rim ring, anisotropic
   Gaussian-process kriging or lattice-line bracketing lower the pad-level p95 from
   3.5 to ~2.6 mm at best and none of them lowers the fused median with noise (the
   spline: 0.51-0.83 mm against 0.41-0.72 on six seeds). The simulator's field is not
   invariant along the axis for several mm at both line ends (the finite footprint's
   end effect widens the contact), and even the nearest bracketing taxels leave 2-6 mN
   rms (oversampling the elastic solve 3 / 6 / 9 x: 9.0 / 6.5 / 6.4 mN, so it is not
   aliasing); the pads' fusion is within ~0.2 mm (p95) of an oracle picking the better
   pad. What would help is information the frame lacks (a re-grasp that moves the dead
   taxels along the line, a load ramp whose change holds no conforming shear).
7. **Grip reference** (:meth:`Tare.with_grip`): that load ramp is the lift itself. A
   pick-up closes the pads on the tool while its support (a table, a holder) still
   carries the weight; the mean shear of those pre-lift frames replaces the tare's
   shear offset, so a hold's shear is the shear the load adds: the rigid stick field
   of the weight and its torsion, without the conforming traction of the pads
   wrapping the tool (the same before and after the lift: normal and tangential
   problems uncoupled, the contact not moved by the load; a re-grasp or a changed
   grip force needs a new reference: a frame whose normal force over the grip's
   contact differs from the grip's by more than ``GRIP_FORCE_TOL``, and by more than
   ``GRIP_FORCE_SIGMA`` standard deviations of that ratio's white noise, is measured
   against the unloaded tare, within it the reference's conforming part is scaled by
   the ratio). A dead taxel's fill then misses a fraction of a few-mN stick shear instead
   of up to 25 mN of conforming traction (its relative uncertainty
   ``IMPUTE_REL_GRIP``), and a line contact's wrench is summed over the grip's contact
   united with the hold's thresholded one (``Tare.grip_contact``: averaged over the
   pre-lift frames it holds the low-pressure fringe a single frame's noise hides,
   where a high grip's slipping rim carries up to 7 % of the torsion) plus
   ``WRENCH_MARGIN``, at most ``GRIP_FRINGE_MAX`` beyond the thresholded contact. A
   grip contact that is itself wide (``Tare.grip_half_width`` from
   ``AXIS_GRADIENT_HALF`` pitch: the fluted screwdriver handle) sums the wrench over
   all of it united with the hold's, whatever the hold's own thresholded contact: at
   5 % white noise (25 mN a taxel) the flute's 10-70 mN a taxel lies under the
   ``3σ_n`` threshold, which keeps a few ridge taxels and noise peaks, and the strip
   about them lost up to 90 % of the torsion (``eval pose`` seed 1, the 18 flute
   pinches of 40: COG median 4.3 mm, 16 beyond 3σ; 0.48 mm and none with it).
   ``eval pose`` (40 pinches per tool, default faults), seeds 7 / 11 / 13 / 1 / 3 / 5:
   star-key COG median 0.36 / 0.27 / 0.30 / 0.43 / 0.36 / 0.28 mm, p95 1.32 / 1.05 /
   0.83 / 1.38 / 1.01 / 0.76 mm (without it 0.52 / 0.54 / 0.72 / 0.42 / 0.65 / 0.71
   mm, p95 up to 3.4 mm); hex key 0.32 / 0.29 / 0.26 / 0.32 / 0.39 / 0.33 mm (without
   it 0.45 / 0.41 / 0.45 / 0.47 / 0.33 / 0.45). What remains on the L-keys' edge and valley
   contacts is not in the frames: their COG lies ~1.1 mm across the contact line (the
   short arm), and the along-axis part of the load at a tilt turns that into
   ``δ·tan(tilt)`` of apparent offset (0.4 mm at 20°), which one hold cannot tell from
   an offset along the axis.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._arrays import BoundedCache, unloaded_mean, valid_mean
from .._checks import as_array, check_nonnegative, check_pitch, check_positive, check_range
from ..exceptions import InputError
from ..sensor.frame import check_reading, clipped_taxels
from . import _kernels as _k
from .errors import FrameRejectedError

__all__ = ["Tare", "ContactMeasurement", "measure_contact", "measure_contacts", "forces_of"]

_MAD = 1.4826  # MAD -> standard deviation for Gaussian noise
_ONES3 = np.ones(3)
#: relative uncertainty of a filled-in (dead) taxel's shear and normal force [-]
IMPUTE_REL = 0.3
#: the same within two taxels of the pad border (the rim) [-]
IMPUTE_REL_RIM = 1.0
#: the same two for the shear a load adds, measured against a grip reference (no
#: conforming traction to fill in; chosen on ``eval pose`` tuning seeds 7 / 11 / 13:
#: 0.1 / 0.3 against 0.3 / 1.0 lowered the star key's COG median 0.33 -> 0.31 mm and
#: its p95 1.22 -> 1.18 mm, the hex key's p95 0.98 -> 0.87 mm, on 40 pinches each)
IMPUTE_REL_GRIP = 0.1
IMPUTE_REL_RIM_GRIP = 0.3
#: the same for a clipped (saturated) taxel's fill, with or without a grip reference
#: [-]: clipping takes the contact's most loaded taxels (a lobe's crest, its flanks'
#: peak conforming shear), often every taxel at their distance from the line, so the
#: fill extrapolates across the line (module docstring, step 3)
IMPUTE_REL_SAT = 1.0
#: margin of the contact strip beyond the thresholded contact [pitch]
STRIP_MARGIN = 1.0
#: a taxel is in the grip's contact (``Tare.grip_contact``) when the grip frames'
#: mean normal load exceeds this many standard deviations of its noise [-] and this
#: fraction of the peak [-], connected to the taxels above ``GRIP_CORE`` of the peak
GRIP_CONTACT_SIGMA = 4.0
GRIP_CONTACT_FLOOR = 0.001
GRIP_CORE = 0.15
#: ... or in a patch apart from the core whose summed load exceeds this many standard
#: deviations of that sum [-]
GRIP_PATCH_SIGMA = 10.0
#: the wrench strip reaches at most this far beyond the hold's thresholded contact
#: [pitch]: a high grip's lobe fringe lies 2-3 mm off the line, the thresholded
#: contact's half-width ~1 mm (1 pitch instead: COG error -2.1 mm against -0.01 mm on
#: an ideal 8.4 N star-key lobe pinch). Limitation: dead taxels are filled within the
#: ``STRIP_MARGIN`` strip only, so one in the outer pitch counts zero (~0.3 % of the
#: torsion each; one or two such taxels on 2 of 8 hex-key pads). Filling out to here
#: cost 9 µs a frame (larger fits), beyond the per-frame budget.
GRIP_FRINGE_MAX = 2.0
#: a hold whose normal force over the grip's contact differs from the grip's by more
#: than this fraction is measured without the grip reference (a changed grip force
#: changes the conforming traction the reference holds); within it the reference's
#: conforming part is scaled by the force ratio (first order) [-]
GRIP_FORCE_TOL = 0.05
#: ... or by more than this many standard deviations of the ratio's white noise
#: (``σ_n·√k / Σ grip load`` over the grip contact's ``k`` taxels), the larger of the
#: two: a noisier sensor cannot tell a 5 % change from its noise. On the fluted
#: screwdriver handle (120-185 contact taxels at 5-6 N) that noise is 2.4-2.8 % of the
#: force at 2 % white noise (1 % on a key's line) and 5.8-6.8 % at 5 %, where a fixed
#: 5 % dropped the reference on noise (three frames in a row,
#: ``estimator.GRIP_STALE_FRAMES``) [-]
GRIP_FORCE_SIGMA = 3.0
#: ... and the scaling applies only to a change beyond this many standard deviations
#: of the summed normal force's white noise (a noisy ratio would add noise) [-]
GRIP_SCALE_SIGMA = 3.0
#: margin [pitch] beyond the grip's contact (``Tare.grip_contact``) of the strip the
#: wrench of a line contact (half-width below ``AXIS_GRADIENT_HALF``, or any contact
#: whose grip contact is wider) is summed over when it is measured against a grip
#: reference. The load's shear lies where the grip
#: touched, a high grip's low-pressure fringe included: on a lobe of the star key at
#: 7.9 N, the taxels 2-3 mm off the line carry 0.5 % of the normal force but 7 % of
#: the load's torsion, below a frame's noise and outside the thresholded contact's
#: strip (which lost 4-10 % of that torsion, a COG error of 0.8-2.2 mm at a 22 mm
#: offset). ``eval pose`` seeds 7 / 11 / 13 / 1 / 3 / 5, 40 pinches each, star-key
#: COG median / p95 averaged over the seeds: 0.32 / 1.06 mm with 0 pitch beyond the
#: grip's contact, 0.35 / 1.08 with 0.25, 0.39 / 1.15 with 0.5; the thresholded
#: contact's strip with 0.5 pitch: 0.34 / 1.29 (1.0 pitch: 0.40 / 1.20). Without a grip
#: reference the strip of ``STRIP_MARGIN`` stays.
WRENCH_MARGIN = 0.0
#: relative error to which the shear's crosstalk is inverted [-]
UNMIX_TOL = 1e-4
#: half-width [pitch] from which the pressure gradients pick the principal axis
AXIS_GRADIENT_HALF = 3.0
#: second-moment ratio above which the thresholded contact is a single line [-]
ELONGATED_RATIO = 4.0
#: ... and whose windowed moments are this close to isotropic, (λ1 - λ2)/(λ1 + λ2)
#: below it, take the angle from the gradients (a fluted handle across the pad: 0.26;
#: the hex edge's and Torx valley's double lines: >= 0.45, held by their moments) [-]
GRADIENT_MAX_ANISOTROPY = 0.4
#: the gradient axis' window: radius as a fraction of the pad side (6 mm on 16 mm) [-],
#: with the outer rings left out (the rim's compliance raises the pressure where a
#: wide contact meets the border, a gradient along the axis) [-]
GRADIENT_WINDOW = 0.375
GRADIENT_RIM_RINGS = 3
#: fill dead taxels again about the refined axis (1) or not (0) [-]
REFILL = 1.0
#: frames of a hold the torsion pivot is chosen for [-]
PIVOT_FRAMES = 30.0
#: A tare frame set is rejected as loaded when a taxel's mean normal reading exceeds
#: this fraction of the pad's normal full scale. Unloaded readings of the fault
#: presets stay below it: compensated, <= 0.10 (harsh) and <= 0.05 (default); raw
#: (uncompensated) readings carry the offset temperature terms, up to 0.47 (harsh)
#: / 0.22 (default) at the worlds' T_ref + 20 K and 0.65 / 0.31 at T_ref + 30 K, the
#: top of the calibration range (the largest taxel of 40 sensors, 2-frame tares,
#: fingertip_16x16; uskin_4x4 lower). Only clearly loaded frames are caught: the
#: peak taxel of a button_rect press reaches 0.68 at 5 N and 1.37 at 10 N, but the
#: hex-key edge only 0.38 at 5 N and 0.68 at 10 N; lighter presses cannot be told
#: from the harsh preset's raw offsets by one taxel. Callers whose tare frames are
#: compensated may pass ``max_normal_fraction=0.2`` (compensated offsets <= 0.10).
TARE_MAX_NORMAL_FRACTION = 0.8


@dataclass(frozen=True, eq=False)
class Tare:
    """Unloaded reading of a sensor, subtracted before estimation.

    With a **grip reference** (:meth:`with_grip`) the shear subtracted is instead the
    mean shear the pad read while it gripped the object before the lift, the support
    still carrying the weight: what is left is the shear the load adds (module
    docstring, step 7).

    Attributes:
        offset: (rows, cols, 3) mean unloaded reading [N] (NaN where a taxel read NaN).
        noise_std: (3,) white-noise standard deviation per axis (fx, fy, fn) [N].
        n_frames: frames averaged [-].
        grip: (rows, cols, 2) mean shear (fx, fy) of the grip frames [N], or None
            (no grip reference).
        grip_frames: grip frames averaged (0 without a grip reference) [-].
        grip_contact: (rows, cols) bool, the taxels in contact during the grip, or
            None: where the load's shear can lie, down to the low-pressure fringe a
            single frame's noise hides (:meth:`with_grip`).
        grip_load: (rows, cols) the grip frames' mean normal force above the tare [N]
            (NaN where invalid): a hold whose normal force over ``grip_contact``
            differs from it by more than ``GRIP_FORCE_TOL`` (and ``GRIP_FORCE_SIGMA``
            times the ratio's noise) is measured without the grip reference, within it
            with the conforming part scaled by the ratio.
    """

    offset: np.ndarray
    noise_std: np.ndarray
    n_frames: int
    grip: np.ndarray | None = None
    grip_frames: int = 0
    grip_contact: np.ndarray | None = None
    grip_load: np.ndarray | None = None

    def __post_init__(self) -> None:
        rows_cols = tuple(np.shape(self.offset)[:2])
        if self.grip is None:
            for name in ("grip_frames", "grip_contact", "grip_load"):
                v = getattr(self, name)
                if v is not None and not (name == "grip_frames" and v == 0):
                    raise InputError(
                        name, f"<{type(v).__name__}>", "no grip field without a grip shear (grip)"
                    )
            return
        want = (*rows_cols, 2)
        if np.shape(self.grip) != want:
            raise InputError(
                "grip", np.shape(self.grip), f"a (rows, cols, 2) shear of shape {want}"
            )
        n = self.grip_frames
        if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 1:
            raise InputError(
                "grip_frames", n, "the number of grip frames averaged, an integer >= 1"
            )
        gc = self.grip_contact
        if gc is not None and (
            not isinstance(gc, np.ndarray) or gc.dtype != np.bool_ or gc.shape != rows_cols
        ):
            raise InputError(
                "grip_contact",
                f"<{type(gc).__name__} {np.shape(gc)}>",
                f"a boolean array of shape {rows_cols}",
            )
        gl = self.grip_load
        if gl is not None and (gc is None or np.shape(gl) != rows_cols):
            raise InputError(
                "grip_load",
                f"<{type(gl).__name__} {np.shape(gl)}>",
                f"a normal load of shape {rows_cols}, given with grip_contact",
            )

    @property
    def subtracted(self) -> np.ndarray:
        """(rows, cols, 3) what the measurement subtracts from a frame [N]: the
        unloaded offset, its shear replaced by the grip reference when there is one."""
        sub = self.__dict__.get("_subtracted")
        if sub is None:
            sub = self.offset
            if self.grip is not None:
                sub = np.concatenate([self.grip, self.offset[..., 2:]], axis=-1)
                sub.setflags(write=False)
            object.__setattr__(self, "_subtracted", sub)
        return sub

    @property
    def grip_half_width(self) -> float:
        """Half-width [taxel pitches] of the narrowest band holding ``grip_contact``
        (over directions in 1° steps; cached; NaN without one, or with no taxel in
        it): from
        ``AXIS_GRADIENT_HALF`` on, the grip's contact is wide and a hold's wrench is
        summed over all of it (module docstring, step 7)."""
        h = self.__dict__.get("_grip_half_width")
        if h is None:
            h = math.nan
            if self.grip_contact is not None and self.grip_contact.any():
                r, c = np.nonzero(self.grip_contact)
                a = np.deg2rad(np.arange(180.0))[:, None]
                e = np.cos(a) * r - np.sin(a) * c  # across a line at each angle
                h = float(0.5 * np.min(e.max(axis=1) - e.min(axis=1)))
            object.__setattr__(self, "_grip_half_width", h)
        return h

    @property
    def grip_tables(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(indices, loads, conforming)`` of the grip reference (cached): the flat
        indices of ``grip_contact``, the grip's mean normal load there [N], and the
        (2, n) shear it subtracts beyond the unloaded offset [N] (zero where invalid),
        for the per-frame force check and its scaling."""
        tab = self.__dict__.get("_grip_tables")
        if tab is None:
            idx = np.flatnonzero(self.grip_contact).astype(np.int64)
            ref = np.ascontiguousarray(self.grip_load.reshape(-1)[idx], dtype=float)
            n = self.grip.shape[0] * self.grip.shape[1]
            conf = np.nan_to_num(self.grip - self.offset[..., :2]).reshape(n, 2).T
            tab = (idx, ref, np.ascontiguousarray(conf))
            object.__setattr__(self, "_grip_tables", tab)
        return tab

    @property
    def shear_frames(self) -> int:
        """Frames behind the subtracted shear (the grip's, else the tare's) [-]: its
        own noise is the part of the shear error that is the same in every frame."""
        return self.grip_frames if self.grip is not None else self.n_frames

    def with_grip(self, frames: Iterable[Any], *, min_load: float = 10.0) -> Tare:
        """This tare with a grip reference: the mean shear of ``frames``.

        ``frames`` (``TactileFrame`` s or (rows, cols, 3) arrays [N], raw like the
        tare's) are what the pad reads while it grips the object before the lift:
        fingers closed at the grip force the hold will use, the weight still on the
        support (a table, a holder). Their shear is the pad's conforming traction (the
        elastomer wrapping the object's shape) plus the offsets; subtracting it leaves
        the shear the load adds when the support lets go, which has no conforming part
        (module docstring, step 7). It is valid while the contact stays as it was: a
        re-grasp, a changed grip force or a slip needs a new one
        (:meth:`without_grip`). A taxel a ``TactileFrame`` of them records as
        saturated (``frame.saturated``) has no reference (NaN): the hold's frames fill
        it in as a dead taxel.

        Args:
            frames: at least two grip frames of this tare's shape.
            min_load: the grip frames must show a contact: their mean normal force
                above the tare, summed over the valid taxels, must exceed ``min_load``
                standard deviations of that sum's white noise (unloaded frames passed
                by mistake are refused) [-].

        Raises:
            InputError: fewer than two frames, a shape other than the tare's, inf
                readings, or no contact in the frames.
        """
        frames = list(frames)
        arrs = [forces_of(f) for f in frames]
        if len(arrs) < 2:
            raise InputError("frames", len(arrs), "at least 2 grip frames")
        shape = self.offset.shape
        for a in arrs:
            if a.shape != shape:
                raise InputError("frames", a.shape, f"grip frames of the tare's shape {shape}")
        stack = np.stack(arrs)
        if np.isinf(stack).any():
            raise InputError("frames", "<inf values>", "finite readings or NaN")
        # a taxel saturated (clipped) in any grip frame has no reference: its mean
        # over the other frames would be a censored, low one. NaN: the hold's frames
        # fill it in, as a dead taxel (the module docstring, step 3)
        for f in frames:
            sat = clipped_taxels(f)
            if sat is not None:
                stack[:, sat] = np.nan
        check_positive("min_load", min_load)
        # a taxel's grip value is the mean of the frames it read (a dropout in one frame
        # does not kill it for the hold); a taxel valid in fewer than half is invalid
        mean = valid_mean(stack, 0.5)
        with np.errstate(invalid="ignore"):
            load = mean[..., 2] - self.offset[..., 2]
        ok = np.isfinite(load)
        total = float(load[ok].sum())
        sd = float(self.noise_std[2]) * math.sqrt(np.count_nonzero(ok) / len(arrs))
        if not total > float(min_load) * sd:
            raise InputError(
                "frames",
                f"<normal force {total:.3g} N above the tare>",
                f"frames of the pad gripping the object: more than {min_load:g} x the "
                f"{sd:.3g} N noise of their summed normal force",
            )
        grip = np.ascontiguousarray(mean[..., :2])
        grip.setflags(write=False)
        contact = _grip_contact(np.where(ok, load, 0.0), ok, self, len(arrs))
        if not contact.any():  # pragma: no cover - the load test above implies a contact
            raise InputError(
                "frames", "<no taxel in contact>", "frames of the pad gripping the object"
            )
        contact.setflags(write=False)
        return Tare(
            offset=self.offset, noise_std=self.noise_std, n_frames=self.n_frames,
            grip=grip, grip_frames=len(arrs), grip_contact=contact,
            grip_load=_frozen_copy(load),
        )  # fmt: skip

    def without_grip(self) -> Tare:
        """This tare without its grip reference (itself when it has none)."""
        if self.grip is None:
            return self
        return Tare(offset=self.offset, noise_std=self.noise_std, n_frames=self.n_frames)

    @classmethod
    def from_frames(
        cls,
        frames: Iterable[Any],
        *,
        normal_range: float | None = None,
        max_normal_fraction: float = TARE_MAX_NORMAL_FRACTION,
    ) -> Tare:
        """Tare from unloaded frames (``TactileFrame`` or (rows, cols, 3) arrays [N]).

        At least two frames are needed for the noise estimate. Loaded frames are
        rejected: no taxel's mean normal reading may exceed ``max_normal_fraction``
        of the per-taxel normal full scale (``TARE_MAX_NORMAL_FRACTION``, 0.8: above
        every fault preset's unloaded offsets, raw or compensated, up to T_ref + 30 K).
        The full scale is ``normal_range`` [N] or, by default, the first frame's
        ``pad.normal_range``; raw arrays without ``normal_range`` have no full scale
        and are not checked. A taxel a ``TactileFrame`` records as saturated
        (``frame.saturated``) counts as invalid (NaN), as in a frame read NaN.

        Raises:
            InputError: fewer than two frames, inf readings, no valid taxel, or a
                taxel loaded beyond the limit (the message names it).
        """
        frames = list(frames)
        arrs = [unsaturated_forces(f)[0] for f in frames]
        if len(arrs) < 2:
            raise InputError("frames", len(arrs), "at least 2 unloaded frames")
        stack = np.stack(arrs)
        if not np.all(np.isfinite(stack) | np.isnan(stack)):
            raise InputError("frames", "<inf values>", "finite readings or NaN")
        offset, ok, noise = unloaded_mean(stack)
        if noise is None:
            raise InputError("frames", "<all NaN>", "frames with valid taxels")
        frac = check_range("max_normal_fraction", max_normal_fraction, 0.0, 1.0)
        if normal_range is None:
            pad = next((f.pad for f in frames if getattr(f, "pad", None) is not None), None)
            normal_range = None if pad is None else pad.normal_range
        if normal_range is not None:
            fs = check_positive("normal_range", normal_range, "N")
            fn = np.where(ok, offset[..., 2], -np.inf)
            loaded = fn > frac * fs
            if loaded.any():
                r, c = np.unravel_index(int(np.argmax(fn)), fn.shape)
                raise InputError(
                    "frames",
                    f"<{int(loaded.sum())} of {fn.size} taxels loaded>",
                    f"unloaded frames: every taxel's mean normal reading <= "
                    f"{frac:g} x the {fs:g} N full scale",
                    f"taxel ({r}, {c}) reads {fn[r, c]:.4g} N on average",
                )
        offset.setflags(write=False)
        noise.setflags(write=False)
        return cls(offset=offset, noise_std=noise, n_frames=len(arrs))


@dataclass(frozen=True, eq=False)
class ContactMeasurement:
    """What one frame says about one contact (pad frame, SI units).

    Attributes:
        axis_angle: line angle of the contact's axis from pad x [rad], in (-π/2, π/2].
        axis_std: its standard deviation [rad].
        centre_of_pressure: (2,) normal-force-weighted centre of the strip [m].
        normal_force: summed compressive normal force over the strip [N].
        shear_force: (2,) summed tangential force (fx, fy) over the strip [N].
        shear_force_std: standard deviation of each component [N].
        torsion_origin: torsion of the shear about the pad origin, ``Σ x·fy - y·fx`` [N·m].
        torsion: torsion about the centre of pressure [N·m].
        torsion_std: standard deviation of either torsion from this frame's white
            noise [N·m].
        torsion_bias_std: standard deviation of the part of the torsion error that
            is the same in every frame of a hold (the tare's or the grip reference's
            own noise, filled-in dead taxels) [N·m].
        torsion_capacity: ``Σ fn_i·|r_i - cop|`` over the strip [N·m]: the torsion of a
            fully sliding pure rotation per unit friction coefficient.
        n_strip: taxels in the strip [-].
        n_imputed: invalid taxels (dead or saturated) filled from neighbours [-].
        valid_fraction: valid taxels / all taxels [-].
        noise_std: (3,) white-noise standard deviation used (fx, fy, fn) [N].
        shear_field: (rows, cols, 2) cleaned shear, zero outside the strip [N] (for the
            slip detector's shear-change test).
        strip: (rows, cols) bool strip mask.
        timestamp: frame time [s].
        axis_bias_std: standard deviation of the static part of the axis-angle error
            from filled-in taxels (the same in every frame of a hold) [rad].
        pivot: (2,) point on the axis line about which the filled-in taxels'
            across-axis shear has (on average) no lever [m]: the contact's centre on
            the axis without filled taxels, else their ξ-centroid weighted by the
            variance of their fill (module docstring, step 6).
        pivot_torsion: torsion of the strip's shear about ``pivot``,
            ``Σ (r_i - pivot) × f_i`` [N·m]; ``torsion_origin = pivot_torsion +
            pivot × shear_force``.
        pivot_torsion_std: its white-noise standard deviation per frame [N·m].
        pivot_torsion_bias_std: its static part (tare or grip noise, filled taxels)
            [N·m].
        grip_referenced: the shear is the load's, measured against the tare's grip
            reference (False without one, or when the frame's normal force over the
            grip's contact left ``GRIP_FORCE_TOL`` of it, beyond ``GRIP_FORCE_SIGMA``
            times the ratio's noise: the unloaded tare's shear).
        n_saturated: taxels the frame records as saturated (``frame.saturated``:
            clipped at the pad's range), measured as invalid (filled in, their fill
            error in the static uncertainty; counted in ``n_imputed`` and
            ``valid_fraction`` too) [-]. A force array records none.
        saturated_load: the share of the strip's normal force ``normal_force`` that
            its saturated taxels carry, as filled in [-] (0 without any): how much of
            the contact rests on values that were not read. The estimate's trust
            depends on it (:mod:`.filter`, "Trust").
    """

    axis_angle: float
    axis_std: float
    centre_of_pressure: np.ndarray
    normal_force: float
    shear_force: np.ndarray
    shear_force_std: float
    torsion_origin: float
    torsion: float
    torsion_std: float
    torsion_bias_std: float
    torsion_capacity: float
    n_strip: int
    n_imputed: int
    valid_fraction: float
    noise_std: np.ndarray
    shear_field: np.ndarray
    strip: np.ndarray
    timestamp: float = 0.0
    axis_bias_std: float = 0.0
    pivot: np.ndarray | None = None
    pivot_torsion: float = float("nan")
    pivot_torsion_std: float = float("nan")
    pivot_torsion_bias_std: float = float("nan")
    grip_referenced: bool = False
    n_saturated: int = 0
    saturated_load: float = 0.0

    @property
    def axis(self) -> np.ndarray:
        """(2,) unit vector along the axis line (the angle's direction) [-]."""
        return np.array([np.cos(self.axis_angle), np.sin(self.axis_angle)])


class _Grid:
    """Taxel coordinates and per-shape tables of one pad geometry (cached)."""

    def __init__(self, rows: int, cols: int, pitch: float):
        self.rows, self.cols, self.pitch = rows, cols, pitch
        n = rows * cols
        x = (np.arange(cols) - 0.5 * (cols - 1)) * pitch
        y = (np.arange(rows) - 0.5 * (rows - 1)) * pitch
        X, Y = np.meshgrid(x, y)
        self.x = X.ravel().copy()
        self.y = Y.ravel().copy()
        rr, cc = np.divmod(np.arange(n), cols)
        ring = np.minimum(np.minimum(rr, rows - 1 - rr), np.minimum(cc, cols - 1 - cc))
        # relative uncertainty of a filled-in taxel: the rim (outer two rings) breaks the
        # along-axis invariance the filling relies on
        self.impute_rel = np.where(ring < 2, IMPUTE_REL_RIM, IMPUTE_REL)
        # ... of the shear a load adds (a grip reference subtracted): no conforming part
        self.impute_rel_grip = np.where(ring < 2, IMPUTE_REL_RIM_GRIP, IMPUTE_REL_GRIP)
        # taxels the gradient axis may use: off the outer GRADIENT_RIM_RINGS rings
        self.inner = (ring >= GRADIENT_RIM_RINGS).astype(float)
        self.n = n
        self.all_valid = np.ones(n, dtype=bool)  # the valid mask of a frame without NaN
        self.no_window = np.zeros(0)
        side = min(rows, cols) * pitch
        self.r_max = 0.5 * side  # 8 mm on a 16 mm pad: the inscribed circle
        self.r_min = 0.31 * side  # 5 mm
        self.w_lo = 0.19 * side  # 3 mm
        self.w_hi = 0.31 * side  # 5 mm
        self.r_grad = GRADIENT_WINDOW * side  # 6 mm

    def radius_for(self, half_width: float) -> float:
        """Window radius [m] for a contact of half-width ``half_width`` [m]."""
        t = min(max((half_width - self.w_lo) / (self.w_hi - self.w_lo), 0.0), 1.0)
        return self.r_max + t * (self.r_min - self.r_max)


_GRIDS = BoundedCache(16)  # (rows, cols, pitch) -> _Grid


def _grid(rows: int, cols: int, pitch: float) -> _Grid:
    return _GRIDS.fetch((rows, cols, pitch), _Grid, rows, cols, float(pitch))


def forces_of(frame: Any) -> np.ndarray:
    """(rows, cols, 3) force array [N] of a ``TactileFrame`` or an array-like."""
    f = getattr(frame, "forces", None)
    if f is None:
        f = as_array("frame", frame, (None, None, 3), allow_nan=True)
    return f


def unsaturated_forces(frame: Any) -> tuple[np.ndarray, np.ndarray | None]:
    """``(forces, saturated)``: the frame's (rows, cols, 3) forces [N] with its
    clipped taxels (:func:`~tactile_grasp.sensor.frame.clipped_taxels`: the saturated
    ones of a measured frame) set to NaN on every axis, as a dead taxel reads, and that mask (None: none). A
    clipped reading is a lower bound of the force, no value of it: the measurement
    fills it in from the contact's symmetry as it fills a dead taxel, and counts its
    fill's uncertainty (module docstring, step 3)."""
    f = forces_of(frame)
    sat = clipped_taxels(frame)
    if sat is None:
        return f, None
    f = np.array(f, dtype=float, copy=True)
    f[sat] = np.nan
    return f, sat


def _frozen_copy(a: np.ndarray) -> np.ndarray:
    out = np.array(a, dtype=float, copy=True)
    out.setflags(write=False)
    return out


def _grip_contact(load: np.ndarray, ok: np.ndarray, tare: Tare, n_grip: int) -> np.ndarray:
    """(rows, cols) bool: the grip's contact, from its mean normal load above the tare.

    A taxel is in contact when its load exceeds ``GRIP_CONTACT_SIGMA`` times the load's
    noise (the larger of the white noise of the two means, ``σ·√(1/n_grip +
    1/n_tare)``, and the MAD scatter of the taxels away from the contact, which holds
    the offsets' drift since the tare) and ``GRIP_CONTACT_FLOOR`` of the peak, and when
    it lies in the peak's 4-connected patch (with the taxels above ``GRIP_CORE`` of the
    peak) or in a patch whose summed load is ``GRIP_PATCH_SIGMA`` standard deviations
    of that sum: a far taxel or pair that noise or drift lifts does not join it, a
    valley's second line or a second feature touching the pad does.
    """
    from scipy import ndimage

    peak = float(load.max())
    core = load >= GRIP_CORE * peak
    away = ok & ~ndimage.binary_dilation(core, iterations=3)
    s_white = float(tare.noise_std[2]) * math.sqrt(1.0 / n_grip + 1.0 / tare.n_frames)
    s_emp = _MAD * float(np.median(np.abs(load[away]))) if np.count_nonzero(away) >= 16 else 0.0
    lo = max(GRIP_CONTACT_SIGMA * max(s_white, s_emp), GRIP_CONTACT_FLOOR * peak)
    on = ok & (load > lo)
    lab, n_lab = ndimage.label(on | core)
    if n_lab == 0:
        return on
    keep = np.zeros(n_lab + 1, bool)
    keep[lab.flat[int(np.argmax(load))]] = True  # the peak's patch
    # another patch (the second line of a valley, a second feature touching the pad)
    # stays when its summed load is significant; a taxel or pair that noise or drift
    # lifts is not, even above GRIP_CORE of a light grip's peak
    idx = np.arange(1, n_lab + 1)
    size = ndimage.sum_labels(on, lab, idx)
    total = ndimage.sum_labels(np.where(on, load, 0.0), lab, idx)
    s = max(s_white, s_emp, GRIP_CONTACT_FLOOR * peak / GRIP_CONTACT_SIGMA)
    keep[1:] |= total > GRIP_PATCH_SIGMA * s * np.sqrt(np.maximum(size, 1.0))
    keep[0] = False
    return on & keep[lab]


def fast_new(cls: type, fields: dict[str, Any]) -> Any:
    """An instance of the frozen dataclass ``cls`` from the dict of *all* its fields.

    Skips the generated ``__init__`` (one ``object.__setattr__`` per field, ~4 µs for
    :class:`ContactMeasurement`) on the per-frame hot path; the caller passes every
    field (tests check the field sets).
    """
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj


class _DeadMask:
    """One sensor's dead-taxel (NaN) mask and what is derived from it (cached)."""

    __slots__ = ("valid", "n_valid", "dead3", "key")

    def __init__(self, nan_rows: np.ndarray):
        n = nan_rows.size
        self.valid = ~nan_rows
        self.valid.setflags(write=False)
        self.n_valid = int(np.count_nonzero(self.valid))
        dead = np.flatnonzero(nan_rows)
        self.dead3 = np.concatenate([dead, dead + n, dead + 2 * n])  # in a (3, n) field
        self.key = self.valid.tobytes()


_DEAD_MASKS = BoundedCache(64)  # NaN-row bytes -> _DeadMask


def _dead_mask(nan_rows: np.ndarray) -> _DeadMask:
    return _DEAD_MASKS.fetch(nan_rows.tobytes(), _DeadMask, nan_rows)


def fill_cache() -> BoundedCache:
    """A store of dead-taxel fill weights for :func:`measure_contacts` (``fills=``):
    dead-mask key -> the fills of up to :data:`IMPUTE_POSES` axis poses. A fill is
    reused for a later frame whose axis pose lies within its tolerance, so what a frame
    gets depends on the frames measured with the same store before it: an estimator
    keeps its own (emptied by its ``reset()``); without one a call keeps its fills to
    itself and its result depends on its frames alone."""
    return BoundedCache(64)


#: axis poses whose fill weights are kept per dead-taxel mask [-]
IMPUTE_POSES = 8
#: kernel width of the fill in |η| [pitch] (start; doubled while too few samples)
IMPUTE_H = 0.16
#: effective samples the fill asks for before it stops widening its kernel [-]
IMPUTE_NEFF = 8.0
#: ridge on the asymmetry terms of the fill, relative to the summed weight [-]
IMPUTE_RIDGE = 0.05
#: lateral uncertainty [m] of the line a fill mirrors about: the conforming traction of
#: a thin line contact changes sign within ±0.3 mm of it and its pressure centroid can
#: sit ~0.1 mm off that traction's centre, so a filled shear is also uncertain by its
#: slope in |η| times this (calibrated on held-out pinches: the COG z-scores of the
#: fused hex- and star-key estimates become Gaussian-like, median |z| 0.56-0.80)
IMPUTE_ETA_STD = 0.3e-3


def _fill_weights(xi, eta, bad, good, pitch):
    """Linear smoothers ``(wmat, dmat)``, each (k, m): the filled values of ``bad`` from
    the values of ``good``, and the fit's slope in ``|η|`` there [1/pitch].

    Model (a prism pressed along its axis; see :func:`_impute`): each force component
    at ``(ξ, η)`` is ``even(|η|) + sign(η)·odd(|η|) + ξ·lin(|η|)``: the normal pressure
    and the stick area are even in ``η``, the conforming traction across the axis is
    odd, and the torsional stick shear is linear along the axis. Each invalid taxel
    gets the local weighted least-squares fit, over valid taxels of both sides of the
    line, with basis ``1, s, Δ|η|, s·Δ|η|, Δξ`` (``s = ±1``: same side / mirror side)
    and weights ``exp(-(Δ|η|/h)²)``, evaluated at its own position (``1 + s`` at
    ``Δ = 0``). A small ridge on the asymmetry terms ``s`` and ``s·Δ|η|`` makes the fit
    fall back to the mirror image when one side has no samples. Compiled:
    :func:`._kernels.fill_weights`.
    """
    return _k.fill_weights(xi, eta, bad, good, pitch, IMPUTE_H, IMPUTE_NEFF, IMPUTE_RIDGE)


class _Fill:
    """Cached filling of one dead-taxel mask about one axis pose (:func:`_impute`).

    Attributes: ``pose`` (angle, cx, cy, half-width) it was built for; ``bad``/``good``
    taxel indices; ``wmat`` (k, m) the linear smoother (filled values from the ``good``
    values), ``dmat`` (k, m) the same for the fit's slope in ``|η|`` [1/pitch] (zeros
    when not given); per filled taxel: ``rel`` its relative uncertainty and ``xy``
    (2, k) its position (rows x, y) [m].
    """

    __slots__ = ("pose", "bad", "good", "wmat", "dmat", "design", "ainv", "rel", "rel_grip", "xy")

    def __init__(self, pose, bad, good, wmat, g: _Grid, dmat=None, design=None, ainv=None):
        self.pose = pose
        self.bad = bad
        self.good = good
        self.wmat = np.ascontiguousarray(wmat, dtype=float)
        self.dmat = np.zeros_like(self.wmat) if dmat is None else np.ascontiguousarray(dmat)
        k, m = self.wmat.shape
        # the local fits themselves (weights, regressors, inverse normal matrices), for
        # their residual scatter; without them the scatter counts as zero
        self.design = np.zeros((k, m, 4)) if design is None else design
        self.ainv = np.zeros((k, 5, 5)) if ainv is None else ainv
        self.rel = g.impute_rel[bad]
        self.rel_grip = g.impute_rel_grip[bad]
        self.xy = np.stack([g.x[bad], g.y[bad]])  # (2, k)


def _pose_close(pose, angle, cx, cy, half, pitch, loose: float = 1.0) -> bool:
    """Is the axis pose ``(angle, cx, cy, half)`` within the fill weights' tolerance of
    ``pose`` (1.5° and half a pitch, times ``loose``; half-width within 2 pitch)?"""
    a0, cx0, cy0, h0 = pose
    da = abs((angle - a0 + 0.5 * math.pi) % math.pi - 0.5 * math.pi)
    return (
        da <= 0.026 * loose
        and abs(cx - cx0) + abs(cy - cy0) <= 0.5 * pitch * loose
        and abs(half - h0) <= 2.0 * pitch
    )


def _impute(
    f: np.ndarray,
    valid: np.ndarray,
    g: _Grid,
    region: np.ndarray,
    pitch: float,
    key: tuple,
    loose: float = 1.0,
    cache: BoundedCache | None = None,
    clipped: np.ndarray | None = None,
) -> _Fill | None:
    """Fill invalid taxels of ``region`` in place from taxels at the same distance η.

    A prism's contact field is invariant along the axis up to the linear torsion part,
    and two taxels whose centres lie at the same distance ``|η|`` from the axis line
    (on either side: mirror symmetry) intersect the contact alike; an oblique line
    samples ``|η|`` densely along its length. Each invalid taxel gets the local
    weighted least-squares fit of :func:`_fill_weights` (kernel ``h = IMPUTE_H``
    pitch, doubled up to five times while fewer than ``IMPUTE_NEFF`` effective
    samples carry weight). The fit is linear in the data, so its weights depend only
    on the geometry; they are cached per dead-taxel mask (``key = (mask bytes, angle,
    cx, cy, half-width)``), up to ``IMPUTE_POSES`` poses per mask (a noisy axis, as a
    wide contact's, wanders over a few), and reused while the axis pose stays within
    1.5° and half a pitch (``loose`` times that: the first, provisional fill before the refill about
    the refined axis reuses weights of a nearby pose).
    ``f`` is the (3, n) field (rows fx, fy, fn) with zeros at invalid taxels; ``g``
    the taxel grid; ``clipped`` the (n,) bool mask of the invalid taxels that are
    clipped (saturated), not dead, or None (their fills' relative uncertainty is
    ``IMPUTE_REL_SAT``; ``key`` must tell the masks apart). Returns the
    :class:`_Fill` used (None if nothing was filled).
    """
    mask_key, angle, cx, cy, half = key
    fills = (fill_cache() if cache is None else cache).fetch(mask_key, list)
    hit = None
    for k, fl in enumerate(fills):
        if _pose_close(fl.pose, angle, cx, cy, half, pitch, loose):
            hit = fl
            if k:  # most recently used first
                fills.insert(0, fills.pop(k))
            break
    if hit is None:
        bad = np.flatnonzero(~valid & region)
        good = np.flatnonzero(valid & region)
        if bad.size == 0 or good.size < 3:
            hit = _Fill((angle, cx, cy, half), bad[:0], good[:0], np.zeros((0, 0)), g)
        else:
            xi, eta = _xi_eta(angle, cx, cy, g)
            wmat, dmat, design, ainv = _fill_weights(xi, eta, bad, good, pitch)
            hit = _Fill((angle, cx, cy, half), bad, good, wmat, g, dmat, design, ainv)
            if clipped is not None:
                at = clipped[bad]
                hit.rel = np.where(at, np.maximum(hit.rel, IMPUTE_REL_SAT), hit.rel)
                hit.rel_grip = np.where(at, np.maximum(hit.rel_grip, IMPUTE_REL_SAT), hit.rel_grip)
        fills.insert(0, hit)
        del fills[IMPUTE_POSES:]
    if hit.bad.size == 0:
        return None
    _k.fill_apply(f, hit.bad, hit.good, hit.wmat)
    return hit


@functools.lru_cache(maxsize=16)
def _unmix_steps(c: float) -> int:
    """Gauss-Seidel sweeps that invert crosstalk ``c`` in (0, 0.2] to ``UNMIX_TOL`` of
    the largest shear: after ``k`` sweeps from ``s = m`` the error is at most
    ``4c·(2c/(1 - 2c))^k`` of it in the max norm (each sweep's update of a taxel sees
    two updated and two old neighbours; :func:`._kernels.unmix_shear`)."""
    rate = 2.0 * c / (1.0 - 2.0 * c)
    return max(1, math.ceil(math.log(UNMIX_TOL / (4.0 * c)) / math.log(rate)))


def _xi_eta(angle: float, cx: float, cy: float, g: _Grid):
    """Taxel coordinates along (ξ) and across (η) the axis line through (cx, cy) [m]."""
    ca, sa = math.cos(angle), math.sin(angle)
    xi = ca * g.x + sa * g.y - (ca * cx + sa * cy)
    eta = ca * g.y - sa * g.x - (ca * cy - sa * cx)
    return xi, eta


def _noise_from_frame(fx, fy, fn) -> np.ndarray:
    """(3,) white-noise std (fx, fy, fn) [N] estimated from one frame (no tare).

    Pure-noise taxels read fn symmetric about 0; contact taxels read fn > 0, so the
    negative readings are noise only: ``E[fn² | fn < 0] = σ_n²``; the shear noise is
    the MAD of the off-contact shear.
    """
    neg = fn[fn < 0.0]
    sn = float(np.sqrt(np.mean(neg * neg))) if neg.size >= 8 else 0.0
    off = fn < 3.0 * sn
    if np.count_nonzero(off) >= 8 and sn > 0.0:
        st = _MAD * float(np.median(np.abs(np.concatenate([fx[off], fy[off]]))))
    else:
        st = sn
    return np.array([st, st, sn])


def measure_contact(
    frame: Any,
    tare: Tare | None = None,
    *,
    pitch: float | None = None,
    noise_std: Any = None,
    crosstalk: float = 0.0,
    threshold: float | None = None,
    window_radius: float | None = None,
    min_valid_fraction: float = 0.5,
    fills: BoundedCache | None = None,
) -> ContactMeasurement:
    """Measure the contact axis, centre of pressure and shear wrench of one frame.

    Args:
        frame: a ``TactileFrame`` or a (rows, cols, 3) force array [N] (then ``pitch``).
        tare: unloaded reading to subtract (also gives the noise level).
        pitch: taxel pitch [m], only for an array ``frame``.
        noise_std: (3,) or scalar white-noise std per axis [N]; default from ``tare``,
            else estimated from the frame (negative normal readings, off-contact shear).
        crosstalk: nearest-neighbour crosstalk fraction of the sensor [-] (taken out
            of the shear taxel by taxel, module docstring step 4).
        threshold: normal force [N] above which a taxel is in contact for the first
            (rough) axis fit and the strip width; default ``max(3σ_n, 0.15·max fn)``.
        window_radius: radius of the moment window [m]; default adapts to the
            contact's half-width ``w``: 0.5 × the pad's smaller side (8 mm on the
            16 mm pad) for ``w <= 3 mm``, 0.31 × (5 mm) for ``w >= 5 mm``, linear
            between (a wide contact reaches the pad's rim, whose compliance breaks
            the along-axis invariance).
        min_valid_fraction: below this fraction of valid taxels the frame is dropped.
        fills: a :func:`fill_cache` to reuse dead-taxel fill weights from and keep this
            frame's in (a loop over frames of one sensor: a fill costs about as much
            as the rest of the measurement); None: the result depends on this frame
            alone, not on what was measured before it.

    Returns:
        :class:`ContactMeasurement`.

    Raises:
        FrameRejectedError: dropped/mostly-NaN frame, or no contact.
    """
    out = measure_contacts(
        [frame],
        [tare],
        pitch=pitch,
        noise_std=noise_std,
        crosstalk=crosstalk,
        threshold=threshold,
        window_radius=window_radius,
        min_valid_fraction=min_valid_fraction,
        fills=fills,
    )[0]
    if isinstance(out, FrameRejectedError):
        raise out
    return out


def measure_contacts(
    frames: Sequence[Any],
    tares: Sequence[Tare | None] | None = None,
    *,
    pitch: float | None = None,
    noise_std: Any = None,
    crosstalk: float = 0.0,
    threshold: float | None = None,
    window_radius: float | None = None,
    min_valid_fraction: float = 0.5,
    check_range: bool = True,
    fills: BoundedCache | None = None,
) -> list[ContactMeasurement | FrameRejectedError]:
    """:func:`measure_contact` of several frames at once (the pads of a pinch).

    Frames of one pad geometry (and all tared or none) are processed together, each
    numpy operation acting on all of them (the per-frame cost on a 16 × 16 pad is
    dominated by the per-call overhead of numpy); each result equals
    :func:`measure_contact` of that frame alone (up to floating-point rounding).

    Args:
        frames: ``TactileFrame`` s or (rows, cols, 3) force arrays [N] (then ``pitch``).
        tares: one :class:`Tare` or None per frame (None: no tares).
        pitch, noise_std, crosstalk, threshold, window_radius, min_valid_fraction,
            fills: as for :func:`measure_contact`, shared by all frames (without
            ``fills`` the frames of this call share one store).
        check_range: refuse a ``TactileFrame`` beyond 10 x its pad's range (a frame in
            mN; :func:`~tactile_grasp.sensor.frame.check_reading`, 2-3 us a frame);
            False for a caller that has checked its frames so.

    Returns:
        One entry per frame: its :class:`ContactMeasurement`, or the
        :class:`~tactile_grasp.estimation.errors.FrameRejectedError` that rejects it.
    """
    frames = list(frames)
    P = len(frames)
    if tares is None:
        tares = [None] * P
    else:
        tares = list(tares)
        if len(tares) != P:
            raise InputError("tares", len(tares), f"{P} tares (one per frame) or None")
    if P == 0:
        return []
    forces_l = []
    sats = []  # per frame: its clipped taxels (read as NaN, dead, below) or None
    pitches = []
    p_arg = None
    for i, fr in enumerate(frames):
        fo, sat = unsaturated_forces(fr)
        forces_l.append(fo)
        sats.append(None if sat is None else sat.reshape(-1))
        pad = getattr(fr, "pad", None)
        if pad is not None:
            # a frame of a known pad in mN reads 1000 x too strong, and its COG offset
            # with it (the range test: 2-3 us)
            if check_range:
                name = "frame" if P == 1 else f"frames[{i}]"
                check_reading(name, forces_l[-1], pad, 1.0, sign=False)
            pitches.append(pad.pitch)
        elif pitch is None:
            raise InputError("pitch", pitch, "the taxel pitch in m when frame is an array")
        else:
            if p_arg is None:
                p_arg = check_pitch("pitch", pitch)
            pitches.append(p_arg)
    kw = {
        "noise_std": noise_std,
        "crosstalk": crosstalk,
        "threshold": threshold,
        "window_radius": window_radius,
        "min_valid_fraction": min_valid_fraction,
        "fills": fill_cache() if fills is None else fills,
    }
    shape = forces_l[0].shape
    tared = tares[0] is not None
    if P > 1 and not all(
        fo.shape == shape and p_ == pitches[0] and (t is not None) == tared
        for fo, p_, t in zip(forces_l, pitches, tares)
    ):
        # mixed geometries: one by one
        out = []
        for fo, p_, t, fr, ns in zip(forces_l, pitches, tares, frames, sats):
            out += _measure_batch([fo], [t], [getattr(fr, "timestamp", 0.0)], p_, [ns], **kw)
        return out
    stamps = [getattr(fr, "timestamp", 0.0) for fr in frames]
    return _measure_batch(forces_l, tares, stamps, pitches[0], sats, **kw)


def _measure_batch(
    forces_l: list,
    tares: list,
    stamps: list,
    pitch: float,
    sats: list,
    *,
    noise_std: Any,
    crosstalk: float,
    threshold: float | None,
    window_radius: float | None,
    min_valid_fraction: float,
    fills: BoundedCache,
) -> list[ContactMeasurement | FrameRejectedError]:
    """The steps of the module docstring for frames of one geometry, all tared or none.

    The forces are held component-major, ``F[j] = (fx, fy, fn)`` as (3, n) rows, and
    every per-taxel operation acts on the (A, n) arrays of the A frames of the batch;
    the per-frame scalars are Python lists. A frame rejected on the way is taken out
    by measuring the remaining ones again (a frame's result does not depend on the
    others; fill weights computed meanwhile stay cached).
    """
    P = len(forces_l)
    shape = forces_l[0].shape
    rows, cols, _ = shape
    g = _grid(rows, cols, pitch)
    n = g.n
    if crosstalk and not (type(crosstalk) is float and 0.0 <= crosstalk <= 0.2):
        crosstalk = check_range("crosstalk", crosstalk, 0.0, 0.2)
    tared = tares[0] is not None
    F = np.empty((P, 3, n))
    eff_tares = list(tares)  # per frame: the tare applied (its grip dropped if stale)
    for j in range(P):
        fo = forces_l[j]
        if fo.shape != shape:  # pragma: no cover - measure_contacts groups by shape
            raise InputError("frames", fo.shape, f"frames of one shape {shape}")
        if tared:
            t = tares[j]
            off = t.subtracted
            if off.shape != shape:
                raise InputError("tare", off.shape, f"a tare of shape {shape}")
            np.subtract(fo.reshape(n, 3).T, off.reshape(n, 3).T, out=F[j])
            if t.grip is not None and t.grip_load is not None:  # (grip_contact with it)
                idx, ref, conf = t.grip_tables
                fsum, rsum, k = _k.grip_sums(F[j], idx, ref)
                ratio = fsum / rsum if rsum > 0.0 else math.nan
                # the ratio's white noise (relative) [-]
                sd_ratio = float(t.noise_std[2]) * math.sqrt(k) / rsum if rsum > 0.0 else 0.0
                if not abs(ratio - 1.0) <= max(GRIP_FORCE_TOL, GRIP_FORCE_SIGMA * sd_ratio):
                    # the grip force changed beyond the tolerance: the unloaded tare's
                    t = t.without_grip()
                    np.subtract(fo.reshape(n, 3).T, t.offset.reshape(n, 3).T, out=F[j])
                elif abs(ratio - 1.0) > GRIP_SCALE_SIGMA * sd_ratio:
                    # a change beyond the sum's noise: the conforming traction scales
                    # with the pressure, subtract offset + ratio·(grip - offset)
                    _k.add_scaled_shear(F[j], conf, 1.0 - ratio)
            eff_tares[j] = t
        else:
            F[j] = fo.reshape(n, 3).T
    if noise_std is not None:
        sig_given = np.broadcast_to(as_array("noise_std", noise_std), (3,)).astype(float)
        if np.any(sig_given < 0):
            raise InputError("noise_std", noise_std, "standard deviations >= 0 in N")
    else:
        sig_given = None
    if threshold is not None:
        threshold = check_nonnegative("threshold", threshold, "N")
    if window_radius is not None:
        window_radius = check_positive("window_radius", window_radius, "m")

    def again(rejected: dict) -> list:
        """Results with the frames ``rejected`` (index -> error) taken out."""
        keep = [i for i in range(P) if i not in rejected]
        rest = []
        if keep:
            rest = _measure_batch(
                [forces_l[i] for i in keep],
                [tares[i] for i in keep],
                [stamps[i] for i in keep],
                pitch,
                [sats[i] for i in keep],
                noise_std=noise_std,
                crosstalk=crosstalk,
                threshold=threshold,
                window_radius=window_radius,
                min_valid_fraction=min_valid_fraction,
                fills=fills,
            )
        res = [rejected.get(i) for i in range(P)]
        for i, r in zip(keep, rest):
            res[i] = r
        return res

    # dead (NaN) taxels: zeroed now, filled from the contact's symmetry below
    valid_l: list = [None] * P
    vkey_l: list = [b""] * P
    n_valid_l = [n] * P
    rejected: dict = {}
    S = np.add.reduce(F, axis=1)  # (A, n) fx + fy + fn: NaN where any axis is
    if not math.isfinite(float(np.add.reduce(S, None))):
        nan_rows = np.isnan(S)
        for j, any_nan in enumerate(nan_rows.any(axis=1).tolist()):
            if not any_nan:
                continue
            mk = _dead_mask(nan_rows[j])
            if mk.n_valid < min_valid_fraction * n:
                rejected[j] = FrameRejectedError(
                    f"dropped frame: {n - mk.n_valid} of {n} taxels NaN "
                    f"(needs >= {min_valid_fraction:.0%} valid)"
                )
                F[j] = 0.0
                continue
            F[j].reshape(-1).put(mk.dead3, 0.0)
            valid_l[j], n_valid_l[j], vkey_l[j] = mk.valid, mk.n_valid, mk.key
            if sats[j] is not None:  # which of them are clipped: their fills' errors
                vkey_l[j] += b"s" + sats[j].tobytes()
        if not math.isfinite(float(np.add.reduce(F, None))) and not np.isfinite(F).all():
            raise InputError("frame", "<inf values>", "finite readings or NaN")
    if rejected:
        return again(rejected)
    fn = F[:, 2]
    # noise level
    sig_l, sig_t_l, sig_n_l = [], [], []
    for j in range(P):
        if sig_given is not None:
            sg = sig_given
        elif tared:
            sg = tares[j].noise_std
        else:
            sg = _noise_from_frame(F[j, 0], F[j, 1], F[j, 2])
        s_x, s_y, s_n = sg.tolist()
        sig_l.append(sg)
        sig_t_l.append(math.sqrt(0.5 * (s_x * s_x + s_y * s_y)))
        sig_n_l.append(s_n)
    fmax_l = np.maximum.reduce(fn, axis=1).tolist()
    if threshold is None:
        thr_l = [max(3.0 * sn, 0.15 * fm) for sn, fm in zip(sig_n_l, fmax_l)]
    else:
        thr_l = [threshold] * P
    x, y = g.x, g.y
    margin = STRIP_MARGIN * pitch
    wmargin = WRENCH_MARGIN * pitch
    grip_l = [tared and eff_tares[j].grip is not None for j in range(P)]
    # the shear is unmixed taxel by taxel; the noise of a sum over a region passes the
    # crosstalk's inverse with gain ~1/(1 + 4c), which scales the standard deviations
    scale = 1.0 / (1.0 + 4.0 * crosstalk)
    unmix = bool(crosstalk)
    steps = _unmix_steps(crosstalk) if unmix else 0
    res: list = []
    for j in range(P):
        Fj = F[j]
        valid = valid_l[j]
        vmask = g.all_valid if valid is None else valid
        thr = thr_l[j]
        # pass 1: rough axis, strip (thresholded half-width + margin), dead-taxel filling
        count, ang, cx, cy, half, above, on, strip = _k.rough_pass(
            Fj, x, y, rows, cols, thr, margin, ELONGATED_RATIO
        )
        if count < 3:
            res.append(
                FrameRejectedError(
                    f"no contact: fewer than 3 taxels above {thr:.3g} N (max {fmax_l[j]:.3g} N)"
                )
            )
            continue
        filled = None
        # a line contact against a grip reference sums its wrench up to GRIP_FRINGE_MAX
        # beyond the thresholded contact (its dead taxels are filled within the strip);
        # any contact whose grip contact is wide over all of that (the hold's own
        # thresholded contact, a few ridge taxels and noise peaks at high noise, does
        # not set its reach)
        gc = eff_tares[j].grip_contact if grip_l[j] else None
        gwide = gc is not None and eff_tares[j].grip_half_width >= AXIS_GRADIENT_HALF
        gline = gc is not None and (half < AXIS_GRADIENT_HALF * pitch or gwide)
        if valid is not None:
            # the filling weights depend on the geometry only: cached per dead-taxel
            # mask and reused while the axis pose stays within 1.5° and 0.5 mm (a hold)
            filled = _impute(
                Fj, valid, g, strip, pitch, (vkey_l[j], ang, cx, cy, half), 4.0, fills, sats[j]
            )
        # pass 2: windowed moments of every strip taxel (no threshold); a wide contact
        # (a double line across a flute) whose moments are nearly isotropic takes its
        # angle from the pressure gradients (the moments still give its centre)
        R = g.radius_for(half) if window_radius is None else window_radius
        wide = half >= AXIS_GRADIENT_HALF * pitch
        if wide:  # the gradient axis' window: clear of the pad's compliant rim
            win0 = _k.window(x, y, cx, cy, g.r_grad)
            win0 *= g.inner
        else:
            win0 = g.no_window
        ok, ang, cx, cy, W, lam, wide, win, sens = _k.axis_pass(
            Fj, x, y, rows, cols, strip, vmask, cx, cy, R, ang, wide, win0, GRADIENT_MAX_ANISOTROPY
        )
        if ok and filled is not None and REFILL:
            # fill again about the refined axis (the rough one can be off, even by 90°
            # for a wide contact) and refine the axis once more
            Fj[:, filled.bad] = 0.0
            filled = _impute(
                Fj,
                valid,
                g,
                strip,
                pitch,
                (vkey_l[j] + b"2", ang, cx, cy, half),
                1.0,
                fills,
                sats[j],
            )
            ok, ang, cx, cy, W, lam, wide, win, sens = _k.axis_pass(
                Fj,
                x,
                y,
                rows,
                cols,
                strip,
                vmask,
                cx,
                cy,
                R,
                ang,
                wide,
                win0,
                GRADIENT_MAX_ANISOTROPY,
            )
        if not ok:
            res.append(FrameRejectedError("no contact inside the moment window"))
            continue
        # the strip about the refined axis (half-width of the filled thresholded
        # contact) and its sums: shear force, torsion, normal load, torsion capacity
        if unmix:
            # after the fills: the sensor spills a dead taxel's force before it flags
            # it, so its filled value's share comes out of its neighbours too
            uv = vmask
            if filled is not None:
                uv = vmask.copy()
                uv[filled.bad] = True
            _k.unmix_shear(Fj, uv, rows, cols, crosstalk, steps)
        hmax = math.inf
        if gline:
            # a line contact against a grip reference: the load's shear lies where the
            # grip touched (its low-pressure fringe included) or the hold does, at most
            # GRIP_FRINGE_MAX beyond the hold's thresholded contact (a wide grip
            # contact: all of it)
            strip_in, m_w = g.all_valid, wmargin
            on_w = gc.reshape(-1) | on
            hmax = math.inf if gwide else half + GRIP_FRINGE_MAX * pitch
        else:
            strip_in, on_w, m_w = strip, on, margin
        strip, wxe, wxe2, sh, pn, sm, cap, field = _k.sums_pass(
            Fj, x, y, strip_in, above, on_w, thr, filled is not None, ang, cx, cy, win, m_w, hmax
        )
        noise = (sig_l[j], sig_t_l[j], sig_n_l[j])
        axis = (ang, cx, cy, W, lam, sens if wide else None)
        sums = (wxe, wxe2, sh, pn, sm, cap, field, strip)
        res.append(
            _result(
                Fj,
                filled,
                eff_tares[j],
                stamps[j],
                noise,
                n_valid_l[j],
                g,
                scale,
                axis,
                sums,
                sats[j],
            )  # fmt: skip
        )
    return res


def _result(
    Fj, filled, t, stamp, noise, n_valid, g, scale, axis, sums, sat=None
) -> ContactMeasurement:
    """The :class:`ContactMeasurement` of one frame from its sums (steps 4-6).

    ``noise``: ``(σ (3,), σ_t, σ_n)``; ``axis``: ``(angle, cx, cy, W, λ1 - λ2, ∂θ/∂p or
    None)``; ``sums``: what :func:`._kernels.sums_pass` returned.
    """
    sig, sig_t, sig_n = noise
    ang, cx, cy, W, lam, sens = axis
    wxe, wxe2, sh, pn, sm, cap, field, strip = sums
    ca, sa = math.cos(ang), math.sin(ang)
    if sens is None:  # windowed moments
        inv_wl = 1.0 / (W * lam)
        axis_std = sig_n * math.sqrt(wxe2) * inv_wl
    else:  # gradient axis of a wide contact
        inv_wl = 1.0
        axis_std = sig_n * math.sqrt(float(np.vdot(sens, sens)))
    axis_bias_std = 0.0
    Fx, Fy, Mo = sh.tolist()
    Fn, pnx, pny = pn.tolist()
    copx, copy = pnx / Fn, pny / Fn
    Mc = Mo - (copx * Fy - copy * Fx)
    n_s, sx_s, sy_s, sxx_s, _, syy_s = sm.tolist()
    n_strip = int(n_s)
    r2_strip = sxx_s + syy_s
    var_M = sig_t * sig_t * r2_strip
    var_B = 0.0 if t is None else var_M / t.shear_frames
    xi_p = 0.0
    var_P = 0.0
    if filled is not None:
        axis_bias_std, var_B_f, xi_p, var_P = _filled_terms(
            filled,
            Fj,
            wxe if sens is None else sens,
            strip,
            ca,
            sa,
            cx,
            cy,
            sig_t * sig_t * n_strip,
            g,
            sig_t * sig_t,
            t is not None and t.grip is not None,
        )
        axis_bias_std *= inv_wl
        var_B += var_B_f
    sig_M = math.sqrt(var_M) * scale
    sig_B = math.sqrt(var_B) * scale
    inflate = 1.0 if t is None else math.sqrt(1.0 + 1.0 / t.shear_frames)
    sig_F = sig_t * math.sqrt(n_strip) * inflate * scale
    px, py = cx + xi_p * ca, cy + xi_p * sa
    Mp = Mo - (px * Fy - py * Fx)
    # white noise of Σ (r - p) × f over the strip: σ²·Σ |r_i - p|²
    rp2 = r2_strip - 2.0 * (px * sx_s + py * sy_s) + n_strip * (px * px + py * py)
    var_Mp = sig_t * sig_t * max(rp2, 0.0)
    var_P += 0.0 if t is None else var_Mp / t.shear_frames
    rows, cols = g.rows, g.cols
    n_saturated, sat_load = 0, 0.0
    if sat is not None:
        # the share of the strip's normal force that its saturated taxels carry, as
        # filled in (the fills' own share: what the measurement did not read)
        n_saturated = int(np.count_nonzero(sat))
        on = sat & strip
        if Fn > 0.0 and on.any():
            fn = Fj[2][on]
            sat_load = float(fn[fn > 0.0].sum()) / Fn
    return fast_new(
        ContactMeasurement,
        {
            "axis_angle": ang,
            "axis_std": axis_std,
            "centre_of_pressure": np.array([copx, copy]),
            "normal_force": Fn,
            "shear_force": np.array([Fx, Fy]),
            "shear_force_std": sig_F,
            "torsion_origin": Mo,
            "torsion": Mc,
            "torsion_std": sig_M,
            "torsion_bias_std": sig_B,
            "torsion_capacity": cap,
            "n_strip": n_strip,
            "n_imputed": g.n - n_valid,
            "valid_fraction": n_valid / g.n,
            "noise_std": sig,
            "shear_field": field.reshape(rows, cols, 2),
            "strip": strip.reshape(rows, cols),
            "timestamp": float(stamp),
            "axis_bias_std": axis_bias_std,
            "pivot": np.array([px, py]),
            "pivot_torsion": Mp,
            "pivot_torsion_std": math.sqrt(var_Mp) * scale,
            "pivot_torsion_bias_std": math.sqrt(var_P) * scale,
            "grip_referenced": t is not None and t.grip is not None,
            "n_saturated": n_saturated,
            "saturated_load": sat_load,
        },
    )


def _filled_terms(
    filled: _Fill,
    F,
    wxe,
    strip,
    ca,
    sa,
    cx,
    cy,
    shrink_n,
    g: _Grid,
    noise_var: float = 0.0,
    grip: bool = False,
):
    """Uncertainty terms of the filled-in taxels of one frame (module docstring 5, 6).

    ``F`` is the frame's (3, n) field, ``wxe`` the axis angle's per-taxel sensitivity
    (the windowed ``w·ξ·η`` of its strip, or the gradient axis' ``∂θ/∂p``). Returns
    ``(√Σ (wxe · rel · fn)²`` (times ``1/(W λ)`` for the moments: the static axis
    error), the static torsion variance ``Σ rel²·((x fy)² + (y fx)²)``, the pivot's
    ``ξ_p``, the pivot torsion's static variance from the filled taxels). The pivot lies
    on the axis line where the filled taxels' across-axis shear has no lever (only
    filled taxels in the refined strip count), shrunk towards the centre by the white
    noise a far pivot adds over a hold of ``PIVOT_FRAMES`` frames (``shrink_n`` is
    ``σ²·N``). ``grip``: the shear is measured against a grip reference (its fills'
    relative uncertainty ``IMPUTE_REL_GRIP``). Compiled: :func:`._kernels.filled_terms`.
    """
    return _k.filled_terms(
        filled.bad,
        F,
        wxe,
        strip,
        filled.xy[0],
        filled.xy[1],
        filled.rel,
        filled.rel_grip if grip else filled.rel,
        filled.good,
        filled.dmat,
        IMPUTE_ETA_STD / g.pitch,
        ca,
        sa,
        cx,
        cy,
        shrink_n,
        PIVOT_FRAMES,
        _k.fill_residuals(F, filled.good, filled.design, filled.ainv, ca, sa),
        noise_var,
    )
