"""One call for the whole vector-array pipeline: segment -> line models -> edges -> summaries.

``perceive(frame)`` runs :func:`~tactile_grasp.perception.segment.segment_surfaces`
and the contact summaries on one frame, and
:func:`~tactile_grasp.perception.edges.find_edges` on the first access of
``Perception.edges`` (lazy: the result is the same as computing it eagerly, the
segmentation being immutable, and a control loop that only needs the summaries does
not pay for it); see those modules for the models and their assumptions. A narrow
ridge contact (a hex key's edge, a Torx key's lobe) is fitted with the line-profile
models of :mod:`tactile_grasp.perception.detector.verify` and re-segmented along the
fitted line (two faces) or as one curved face: the direction rules alone cannot tell
the two at a 1 mm pitch. A contact that the valley profile fits better than the flat
one (a Torx key's valley) is split along the fitted valley line
(:func:`~tactile_grasp.perception.segment.segment_valley`). Both paths take the fitted
model's contact and replace the direction rules' passes on those frames; a single
elongated surface gets the prism rule's normal
(:func:`~tactile_grasp.perception.segment.prism_normals`). They cost ~+92 us on the
hex-edge bench frame (``tactile-grasp bench --only perception``,
``perceive_edge_all`` 174 us against ``perceive_edge_all_noridge`` 82 us in the same
run; the valley frame 191 us) and a few us elsewhere (the moment test);
``perceive(..., ridge=False)`` skips them (the planner's loop, which reads
whole-contact quantities only). The
decomposition of paper Eqs. 5-6 is in :mod:`tactile_grasp.perception.decompose`; the
segmentation applies Eq. 6 with the radial direction set to each surface's normal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from .._checks import check_pitch, check_range
from ..exceptions import InputError, NonFiniteError, ShapeError, UnknownNameError
from ..sensor.frame import clipped_taxels
from . import _segment_kernels as _sk
from .edges import Edges, find_edges
from .segment import (
    Segmentation,
    _check_inset,
    _option_defaults,
    prism_normals,
    segment_ridge,
    segment_surfaces,
    segment_valley,
)
from .segment import _forces as _frame_forces
from .summary import ContactSummary, summarize_all

__all__ = ["Perception", "perceive", "remove_crosstalk", "rim_inset_of", "RIM_SIDE_INSET"]


@dataclass(frozen=True)
class Perception:
    """Everything the pipeline extracts from one frame.

    Attributes:
        segmentation: surfaces, labels and masks.
        edges: lines between surfaces and the outer contact boundary (from
            :func:`perceive`: computed on first access, then kept).
        surfaces: one :class:`ContactSummary` per surface, in label order.
        contact: summary of the whole contact, or None without contact.
        ridge: the line models' verdict (:func:`perceive`): ``"two faces"`` or
            ``"one face"`` when the frame was segmented as a narrow ridge, ``"valley"``
            when it was split as a valley between two lobes, ``""`` when the direction
            rules segmented it.
        n_saturated: the frame's saturated taxels, clipped at the pad's range
            (:func:`tactile_grasp.sensor.frame.clipped_taxels`: a measured
            ``TactileFrame``'s ``saturated``, or the ``saturated`` given beside an
            array) [-]; 0 for a force array without it. Their readings are lower
            bounds of the force: the summaries take them as read (the pad-frame
            estimators' measurement fills them in,
            :mod:`tactile_grasp.estimation.measure`).
        n_saturated_contact: those of them in the contact (``labels >= 0``) [-].
        saturated: (rows, cols) bool, those taxels (read-only), or None without any
            (the hand-frame estimator counts them,
            :class:`~tactile_grasp.estimation.LeverArmEstimator`).
    """

    segmentation: Segmentation
    edges: Edges
    surfaces: tuple[ContactSummary, ...]
    contact: ContactSummary | None
    ridge: str = ""
    n_saturated: int = 0
    n_saturated_contact: int = 0
    saturated: np.ndarray | None = None

    @property
    def in_contact(self) -> bool:
        return self.contact is not None

    def __getattr__(self, name: str):
        # Only reached when ``edges`` was left unset by :func:`perceive` (lazy edges).
        if name == "edges":
            edges = find_edges(object.__getattribute__(self, "segmentation"))
            object.__setattr__(self, "edges", edges)
            return edges
        raise AttributeError(name)


def _lazy(
    seg: Segmentation, surfaces, contact, ridge: str = "", sat: np.ndarray | None = None
) -> Perception:
    """A :class:`Perception` whose ``edges`` are found on first access (``sat``: the
    frame's clipped taxels or None)."""
    out = object.__new__(Perception)
    object.__setattr__(out, "segmentation", seg)
    object.__setattr__(out, "surfaces", surfaces)
    object.__setattr__(out, "contact", contact)
    object.__setattr__(out, "ridge", ridge)
    n = n_on = 0
    if sat is not None:
        n = int(np.count_nonzero(sat))
        n_on = int(np.count_nonzero(sat & (seg.labels >= 0)))
    if not n:
        sat = None
    elif sat.flags.writeable:
        sat = sat.copy()
        sat.setflags(write=False)
    object.__setattr__(out, "n_saturated", n)
    object.__setattr__(out, "n_saturated_contact", n_on)
    object.__setattr__(out, "saturated", sat)
    return out


#: A contact whose moment ratio ``sqrt(major / minor)`` of the normal force above
#: ``RIDGE_PEAK_SHARE`` of its peak reaches this is a narrow ridge [-]. ``eval
#: perception`` seeds 1, 3 and 7, smallest ratio: hex-key edges 9.4, Torx-key lobes
#: 15.4; largest: hex-key flats 8.5, star-key valleys 5.8, a screwdriver's land 11.8
#: (5 % of them above 5.0). Without the peak share (0.03 N) the edges reach down to
#: 7.2 and the lobes to 6.7.
RIDGE_ELONGATION = 9.0
#: ... the share of the peak normal force below which taxels do not count [-]
RIDGE_PEAK_SHARE = 0.3


#: Gauss-Newton steps of the ridge test's line fit [-], one start (the detector's
#: verifier takes 3 steps and a second start per hypothesis; here, with the line
#: models' contact, the second start gave tuning seeds 7 / 11 a mIoU of 0.830 / 0.822
#: against 0.845 / 0.821 and cost ~50 us more). Hex-edge IoU with the line models'
#: contact, seeds 7 / 11: 0.696 / 0.733 with 2 steps (20 % / 5 % of the hex edges called
#: one face), 0.784 / 0.743 with 3 (5 % / 0 %); the fit of both hypotheses costs 36 /
#: 46 us on the hex-edge bench frame (``RIDGE_NEAR`` 1.5 mm). (Before the line models' contact, over seeds 1,
#: 3, 5, 11: hex-edge / Torx-lobe IoU 0.556 / 0.711 with 0 steps, 0.595 / 0.743 with
#: 1, 0.611 / 0.758 with 2.)
RIDGE_GN_PASSES = 3
#: The ridge test fits the taxels within this distance of the line [m]: the edge and
#: lobe profiles vanish beyond 1.3 mm (2 mm gave the same IoUs on seeds 7, 11 to 0.004,
#: 2 us slower; the detector's 3.5 mm band the same to 0.003 before, 22 us slower).
RIDGE_NEAR = 1.5e-3
#: ... and, where the edge fits worse than the lobe (one curved face), the edge's fit
#: again from the best-fitting of the moments' line and that line turned by these
#: angles [rad] (as the valley test's ``VALLEY_STARTS``; the lower SSE stands): the
#: steps from the moments' line can stop in a side minimum degrees off. Tuning seeds 7
#: / 11 / 13, hex-key edges and Torx lobes of 300 frames each: the ridge call right on
#: 0.912 of them -> 0.921 (hex edges called one face 8.8 -> 7.5 %; both hypotheses from
#: the starts on every frame: 0.923, 0.922 / 0.920 with +-1.5 / +-1 deg; two steps
#: instead of three: 0.914); ``eval perception --n 192``: mIoU 0.918 / 0.899 / 0.890 ->
#: 0.918 / 0.903 / 0.894. The refit costs ~50 us on a frame called one face (the
#: Torx lobes: 183 us for the whole bench-style lobe frame), none on one called two
#: faces.
RIDGE_STARTS = (math.radians(-2.0), math.radians(2.0))
#: The line tests' verifiers put the dead (NaN) taxels' share of the profile back into
#: the line's load (``LineVerifier(dead_share=)``): a dead taxel on a light edge takes up
#: to a sixth of its load away, and a load bin too low picks a narrower profile for
#: every hypothesis. Ridge calls right, seeds 31-35 (1,993 hex-edge and Torx-lobe
#: frames): 0.916 -> 0.925; with dead taxels the only fault (600 frames): 0.962 ->
#: 0.973. ``eval perception --n 192``, tuning seeds 7 / 11 / 13: mIoU 0.918 / 0.903 /
#: 0.894 -> 0.922 / 0.906 / 0.909. The detector's verifier keeps the plain sum: with the
#: correction ``eval detector`` seeds 1 / 5 / 9 gave a hex/Torx confusion of 9.3 / 7.2 /
#: 6.0 % against 8.3 / 7.2 / 5.0 % (its second starts and the network's logit decide
#: those frames with it).
DEAD_SHARE = True


@lru_cache(maxsize=8)
def _ridge_verifier(rows: int, cols: int, pitch: float, test: str = "ridge"):
    """The line-profile verifier for this pad geometry, or None (no table for it):
    ``test`` "ridge" (the ridge test's), "ridge starts" (its edge refit from
    ``RIDGE_STARTS``), "valley gate" (the valley test's first fit, at the moments' pose)
    or "valley" (its refined fit: ``VALLEY_STARTS`` and ``VALLEY_GN_PASSES`` steps on the
    line); both valley fits take ``VALLEY_NEAR``, which the valley's two lobes need."""
    from tactile_grasp.exceptions import CheckpointError

    from .detector.verify import LineVerifier, _table_of

    try:  # fingertip_16x16's is the one the detector's verifier reads
        table = _table_of(rows, cols, pitch)
    except CheckpointError:
        return None
    # Both keep the default preset's fault model, crosstalk included, also after
    # perceive(crosstalk=) took it out: built crosstalk-free they gave tuning seeds
    # 7 / 11 / 13 a mIoU of 0.841 / 0.843 / 0.830 against 0.855 / 0.843 / 0.826.
    if test in ("ridge", "ridge starts"):
        starts = RIDGE_STARTS if test == "ridge starts" else ()
        return LineVerifier(
            table, gn_passes=RIDGE_GN_PASSES, near=RIDGE_NEAR, cross_start=False,
            start_offsets=starts, dead_share=DEAD_SHARE, crosstalk=0.0,
        )  # fmt: skip
    refine = test == "valley"
    return LineVerifier(
        table, near=VALLEY_NEAR, cross_start=False,
        valley_passes=VALLEY_GN_PASSES if refine else 0,
        start_offsets=VALLEY_STARTS if refine else (), dead_share=DEAD_SHARE, crosstalk=0.0,
    )  # fmt: skip


#: The line splits' border-taxel inset [pitch] on a pad whose rounded rim spans its
#: border taxels (``TactilePad.edge_radius >= pitch``): each border taxel's side of the
#: fitted line is taken at its centre moved this far into the pad
#: (:func:`~tactile_grasp.perception.segment.relabel_ridge`, ``rim_inset``; the rim
#: leaves the taxel's outer part unloaded). Hex-key edge IoU, tuning seeds 7 / 11 / 13
#: (``eval perception --n 480`` frames, 288 edges): 0.855 without, 0.860 / 0.864 /
#: 0.865 / 0.863 / 0.857 with 0.2 / 0.3 / 0.4 / 0.5 / 0.7; on the noise-free frames
#: 0.896 -> 0.909 at 0.4 (best there too), so the rim is no noise effect. Held-out
#: seeds 1 / 2 / 3 (n 480): mIoU 0.884 / 0.882 / 0.910 -> 0.892 / 0.887 / 0.918, the
#: Torx valleys within 0.0001; the 32x32 pad (rim two rings wide, the inset on the
#: outer one) seeds 1 / 7: 0.882 / 0.887 -> 0.884 / 0.887.
RIM_SIDE_INSET = 0.4


def rim_inset_of(pad) -> float:
    """The line splits' border-taxel inset [m] for a pad preset name or ``TactilePad``
    (``RIM_SIDE_INSET`` pitches when its rounded rim spans the border taxels, else 0;
    0 for a pad record that states no ``edge_radius``)."""
    if isinstance(pad, str):
        from ..sensor import get_pad

        pad = get_pad(pad)
    pitch = getattr(pad, "pitch", None)
    if not isinstance(pitch, (int, float)) or not pitch > 0.0:
        raise InputError(
            "pad", pad, "a TactilePad (or a pad record with its pitch) or a pad preset name"
        )
    edge = getattr(pad, "edge_radius", 0.0)
    return RIM_SIDE_INSET * pitch if edge >= pitch else 0.0


#: A line model's contact replaces the thresholded one on the frames the line models
#: segment (ridges and valleys; :meth:`LineVerifier.model_contact`): the taxels where
#: the fitted model predicts normal force, within the measured contact's extent along
#: the line (to the rim where that extent ends near it: ``verify.RIM_REACH``). The
#: threshold misses the taxels a contact's edge barely enters (their force is below
#: the noise) and takes those that noise or crosstalk lift over it.
#: ``eval perception``, tuning seeds 7 and 11: hex-key edge IoU 0.69 -> 0.81, Torx-key
#: valley 0.74 -> 0.93 (test seeds in the README; the profile's threshold
#: ``PROFILE_CONTACT_REL`` 0.0005-0.004 gave mIoU 0.842-0.865 on seeds 7, 11, 13).
#: Where the line meets the pad's rim the model's profile is the fit's rim-aware one
#: (the contact widens there): tuning seeds 7 / 11 / 13 mIoU 0.873 / 0.869 / 0.848 ->
#: 0.882 / 0.872 / 0.857 (hex-key edges 0.817 / 0.792 / 0.740 -> 0.834 / 0.800 / 0.758;
#: missed truth taxels in the border row 53 -> 39, in the next row 35 -> 18).
LINE_MODEL_CONTACT = True
#: The valley test: a contact with a moment ratio from this up to ``RIDGE_ELONGATION``
#: [-] (``eval perception`` seeds 7, 11: Torx-key valleys 2.9-5.8, hex-key flats
#: 4.9-7.1, screwdriver lands 5.1-11.8, buttons below 2.2) is a valley between two lobes
#: when the valley profile fits it better than the flat one (every valley frame of those
#: seeds, no hex flat or screwdriver land; 2 of 54 buttons, below this ratio) and its
#: split along the fitted line leaves two surfaces (:func:`segment_valley`).
VALLEY_ELONGATION = 2.5
#: ... a first fit of both profiles at the pose from the moments goes on to the refined
#: valley fit when the valley's SSE is below this times the flat's [-] (the same seeds
#: and seed 1: valleys 0.38-1.09, hex flats 1.21-2.48, screwdriver lands 1.28-2.44)
VALLEY_GATE_RATIO = 1.15
#: A single surface of a contact with at least this moment ratio [-] is a prism's face
#: pressed along its axis (a hex key's flat: 4.9-8.4, a screwdriver's land: 5-11.8 on
#: ``eval perception`` seeds 1, 7, 11; buttons below 2.2): its normal loses its
#: along-line part (:func:`~tactile_grasp.perception.segment.prism_normals`), as the
#: ridge and valley splits' normals do.
PRISM_ELONGATION = 2.5
#: Gauss-Newton steps on the valley's line (the two surfaces are its two sides) ...
VALLEY_GN_PASSES = 3
#: ... and the band of taxels its fit takes [m] (tuning seeds 7, 11: valley IoU
#: 0.915 / 0.910 for 3.0 and 3.5 mm, 0.906-0.908 with 2 steps on 2.5-3 mm).
VALLEY_NEAR = 3.0e-3
#: ... and the angle offsets [rad] from the moments' line tried before those steps (the
#: best-fitting start is stepped from). A valley's two short lines give a moments' angle
#: up to ~4 deg off and the steps stop in the side minimum next to it (one tuning frame:
#: SSE 706 at 2.9 deg off against 263 at the truth). Tuning seeds 7 / 11 / 13: valley IoU
#: 0.928 / 0.943 / 0.955 -> 0.951 / 0.956 / 0.954 with +-4 deg (+-2 and +-4: 0.952 /
#: 0.957 / 0.952, ~30 us more; +-2..6 the same; +-3: 0.950 / 0.956 / 0.947; +-2: 0.933 /
#: 0.955 / 0.952; two steps instead of three: -0.005 to +0.001). The two starts cost
#: 11 us on the bench's valley frame (175 -> 186 us).
VALLEY_STARTS = (math.radians(-4.0), math.radians(4.0))


#: the two ridge models: an edge between two faces (the hex key's) and one curved face
#: (the Torx key's lobe)
_RIDGE_HYPOTHESES = np.array([0, 1], dtype=np.int64)
_EDGE = np.array([0], dtype=np.int64)
_RIDGE_AND_FLAT = np.array([0, 1, 2], dtype=np.int64)
#: A ridge with a moment ratio below this [-] is tested against the flat profile (the
#: hex key's flat) too, and one that it fits better than both is no ridge: a fluted
#: screwdriver land long enough to reach the ridge ratio (lands 5-11.8 on tuning seeds
#: 7, 11, 13; hex edges from 9.4, median 22; Torx lobes from 15.6). Land IoU 0.75 /
#: 0.61 / 0.66 -> 0.81 / 0.68 / 0.66 on those seeds (the 1-2 lands of 9 that were split
#: as two faces); no hex edge or Torx lobe changed its verdict.
RIDGE_FLAT_GATE = 12.0
#: the valley test's: a flat face (the hex key's) against a Torx key's valley
_VALLEY_HYPOTHESES = np.array([2, 3], dtype=np.int64)
_VALLEY_ONLY = np.array([3], dtype=np.int64)


def _line_context(forces, pitch: float):
    """``(verifier, rows, elongation)`` of a frame for the line tests, or None (no
    table for this pad, or input that segment_surfaces is to reject with its own clear
    error)."""
    try:
        f = _frame_forces(forces)
        pitch = check_pitch("pitch", pitch)
    except (InputError, ShapeError):
        return None  # segment_surfaces raises the same error
    if np.isinf(f).any():
        return None  # segment_surfaces raises a NonFiniteError
    v = _ridge_verifier(f.shape[0], f.shape[1], float(pitch))
    if v is None:
        return None
    rows = f.reshape(-1, 3)
    return v, rows, float(v._elongation(rows, RIDGE_PEAK_SHARE))


def _axis_angle(ctx) -> float:
    """The contact's principal-axis angle [rad] (the line verifier's moments)."""
    from .detector._verify_kernels import _line_moments

    v, rows, _ = ctx
    return float(_line_moments(rows, v._x, v._y, v._moment_thr)[4])


def _model_contact(v, rows, h: int, pose):
    """The ``contact`` callable of :func:`segment_ridge` for hypothesis ``h`` at ``pose``
    (None when ``LINE_MODEL_CONTACT`` is off)."""
    if not LINE_MODEL_CONTACT:
        return None
    return lambda inside: v._model_contact(rows, h, pose, inside)[0]


def _ridge(forces, pitch: float, segment_options: dict, ctx, inset: float = 0.0):
    """``(segmentation, verdict)`` of a narrow ridge frame by the ridge test
    (:func:`perceive`), or None (not a ridge)."""
    v, rows, elongation = ctx
    if not elongation >= RIDGE_ELONGATION:
        return None
    gate = elongation < RIDGE_FLAT_GATE
    sse, pose = v._fit(rows, _RIDGE_AND_FLAT if gate else _RIDGE_HYPOTHESES)
    if not (math.isfinite(sse[0]) and math.isfinite(sse[1])):
        return None  # nothing to fit
    if sse[0] > sse[1]:
        # one curved face, unless the edge's steps stopped in a side minimum: its fit
        # again from the lines at RIDGE_STARTS (a frame called two faces keeps its call)
        s2, p2 = _ridge_verifier(*v.pad.shape, float(pitch), "ridge starts")._fit(rows, _EDGE)
        if s2[0] < sse[0]:
            sse[0], pose[0] = s2[0], p2[0]
    if gate and sse[2] < min(sse[0], sse[1]):
        return None  # a flat face fits it better (a screwdriver's land): not a ridge
    two = bool(sse[0] < sse[1])
    h = 0 if two else 1  # the winner's line: its split, its contact, its prism axis
    # segment_ridge checks every option as segment_surfaces does
    seg = segment_ridge(
        forces, pitch, two, float(pose[h, 0]), float(pose[h, 1]),
        contact=_model_contact(v, rows, h, pose[h]), rim_inset=inset, **segment_options,
    )  # fmt: skip
    return seg, "two faces" if two else "one face"


def _valley(forces, pitch: float, segment_options: dict, ctx, inset: float = 0.0):
    """``(segmentation, "valley")`` of a two-lobe valley frame by the valley test
    (``VALLEY_ELONGATION``), or None."""
    _, rows, elongation = ctx
    if not VALLEY_ELONGATION <= elongation < RIDGE_ELONGATION:
        return None
    shape = ctx[0].pad.shape
    # both profiles at the moments' pose first (a flat, a fluted land: stop here), then
    # the valley's line refined
    sse0, _ = _ridge_verifier(*shape, float(pitch), "valley gate")._fit(rows, _VALLEY_HYPOTHESES)
    if not sse0[3] < VALLEY_GATE_RATIO * sse0[2]:
        return None
    v = _ridge_verifier(*shape, float(pitch), "valley")
    sse, pose = v._fit(rows, _VALLEY_ONLY)
    if not (math.isfinite(sse[3]) and sse[3] < sse0[2]):
        return None
    seg = segment_valley(
        forces, pitch, float(pose[3, 0]), float(pose[3, 1]),
        contact=_model_contact(v, rows, 3, pose[3]), rim_inset=inset, **segment_options,
    )  # fmt: skip
    if seg.n_surfaces != 2:
        return None  # not two flanks: the direction rules decide
    return seg, "valley"


#: relative error [-] to which :func:`remove_crosstalk` inverts the crosstalk
CROSSTALK_TOL = 1e-4


def remove_crosstalk(forces, crosstalk: float) -> np.ndarray:
    """Taxel forces with the sensor's nearest-neighbour crosstalk taken out.

    The sensor model (:class:`tactile_grasp.sensor.FaultConfig`, before gain, offset
    and noise) adds ``crosstalk`` times each 4-neighbour's force to a taxel, on every
    axis: ``m = (I + c·N) f``, ``N`` the 4-neighbour sum (zero beyond the pad border).
    This solves that system (Jacobi steps from ``m``: the error after ``k`` of them is
    at most ``(4c)^(k+1)`` of the solution, ``4c < 1``; ``k`` is the least that brings
    that to ``CROSSTALK_TOL``). Invalid (NaN) taxels stay NaN and count as zero in
    their neighbours' sums, so the ``c`` share of their true force stays in their
    neighbours. The inverse's gain lies in ``[1/(1 + 4c), 1/(1 - 4c)]`` (the smooth and
    the checkerboard patterns): at the default preset's 1 % the noise changes by at
    most 4 %, at the 20 % limit a checkerboard noise grows 5x. The spill matters most
    on narrow contacts: on a hex key's edge, 1 % crosstalk widens the across-line
    profile enough to lower the fitted face tilt by about 1-1.5 deg
    (``eval perception``).

    Args:
        forces: (rows, cols, 3) measured forces [N], NaN for invalid taxels.
        crosstalk: the sensor's crosstalk fraction ``c`` [-] in [0, 0.2] (its
            calibration or datasheet value; 0 returns a float copy of ``forces``).
    """
    f = _frame_forces(forces)
    c = crosstalk
    if not (type(c) is float and 0.0 <= c <= 0.2):  # fast path: a float in range
        c = check_range("crosstalk", crosstalk, 0.0, 0.2)
    if c == 0.0:
        if np.isinf(f).any():
            raise NonFiniteError("forces", int(np.isinf(f).sum()), f.size, "inf")
        return f.astype(float, copy=True)
    out, n_inf = _sk.unmix_crosstalk(f, c, _crosstalk_steps(c))
    if n_inf:
        raise NonFiniteError("forces", n_inf, f.size, "inf")
    return out


@lru_cache(maxsize=16)
def _crosstalk_steps(c: float) -> int:
    """Jacobi steps of :func:`remove_crosstalk` for crosstalk ``c`` (> 0)."""
    return max(1, math.ceil(math.log(CROSSTALK_TOL) / math.log(4.0 * c)) - 1)


def _check_saturated(saturated: Any, shape: tuple) -> np.ndarray:
    """``saturated`` as a (rows, cols) bool mask of an array of ``shape``."""
    sat = np.asarray(saturated)
    if sat.dtype != bool:
        raise InputError("saturated", f"<{sat.dtype} array>", "a bool mask of the clipped taxels")
    if len(shape) == 3 and sat.shape != tuple(shape[:2]):  # (a bad frame: its own error)
        raise ShapeError("saturated", sat.shape, f"{tuple(shape[:2])} (the frame's taxels)")
    return sat


def perceive(
    frame: Any,
    pitch: float | None = None,
    *,
    ridge: bool = True,
    crosstalk: float = 0.0,
    rim_inset: float | None = None,
    saturated: Any = None,
    **segment_options,
) -> Perception:
    """Run the perception pipeline on a frame.

    Args:
        frame: a ``TactileFrame`` (uses ``frame.forces`` and ``frame.pad.pitch``) or a
            ``(rows, cols, 3)`` array of frame forces ``(fx, fy, fn)`` [N].
        pitch: taxel pitch [m]; required for an array, ignored for a frame.
        ridge: use the line-profile models
            (:class:`~tactile_grasp.perception.detector.verify.LineVerifier`, where its
            table is for this pad): test a narrow ridge contact (moment ratio >=
            ``RIDGE_ELONGATION``) for an edge between two faces or one curved face and
            segment it accordingly
            (:func:`~tactile_grasp.perception.segment.segment_ridge`); test a contact
            of moment ratio in [``VALLEY_ELONGATION``, ``RIDGE_ELONGATION``) for a
            valley between two lobes
            (:func:`~tactile_grasp.perception.segment.segment_valley`); both with the
            fitted model's contact (``LINE_MODEL_CONTACT``) instead of the direction
            rules; a single surface of a contact of moment ratio >=
            ``PRISM_ELONGATION`` gets the prism rule's normal
            (:func:`~tactile_grasp.perception.segment.prism_normals`). False: the
            direction rules alone.
        crosstalk: the sensor's nearest-neighbour crosstalk fraction [-] (its
            calibration value; :class:`tactile_grasp.sensor.FaultConfig` ``crosstalk``):
            when positive, :func:`remove_crosstalk` is applied to the forces first.
        rim_inset: the line splits' border-taxel inset [m]
            (:func:`~tactile_grasp.perception.segment.relabel_ridge`); None: that of
            the frame's pad (:func:`rim_inset_of`), 0 for an array.
        saturated: for an array, its clipped taxels, (rows, cols) bool (a sensor's
            frame's :func:`~tactile_grasp.sensor.frame.clipped_taxels`, which a loop
            that reads the frame's forces hands on beside them), or None (none
            recorded); a ``TactileFrame`` records its own (give None).
        **segment_options: passed to :func:`segment_surfaces` (thresholds, angles).

    Returns:
        A :class:`Perception`; its ``edges`` are computed on first access; a
        ``TactileFrame``'s saturated (clipped) taxels, or an array's ``saturated``,
        are counted (``Perception.n_saturated``) and kept
        (``Perception.saturated``), not filled in.

    Raises:
        UnknownNameError: a ``segment_options`` name :func:`segment_surfaces` lacks.

    The reading's sign and units are not checked here (about 6 µs a frame, 3 % of this
    call; the detector, the estimators and the planner run
    :func:`tactile_grasp.sensor.frame.check_reading` on their frames): a frame with
    its sign flipped reads as no contact, one in mN as a contact 1000 times too hard.
    """
    if segment_options:
        known = _option_defaults()[0]
        for k in segment_options:
            if k not in known:  # a TypeError from deep inside before
                raise UnknownNameError("segment_options", k, list(known))
    forces = getattr(frame, "forces", None)
    sat = None
    if forces is not None:
        if saturated is not None:
            raise InputError(
                "saturated",
                "<a mask>",
                "None with a TactileFrame (its clipped taxels are read from the frame)",
            )
        sat = clipped_taxels(frame)
        pitch = frame.pad.pitch
        if rim_inset is None:
            rim_inset = rim_inset_of(frame.pad)
    else:
        forces = frame
        if pitch is None:
            raise InputError("pitch", pitch, "the taxel pitch in m when frame is an array")
        if saturated is not None:
            sat = _check_saturated(saturated, np.shape(forces))
    rim_inset = 0.0 if rim_inset is None else _check_inset(rim_inset, pitch)
    if not (type(crosstalk) is float and 0.0 <= crosstalk <= 0.2):  # fast path: a float
        crosstalk = check_range("crosstalk", crosstalk, 0.0, 0.2)
    if crosstalk:
        forces = remove_crosstalk(forces, crosstalk)
    ctx = _line_context(forces, pitch) if ridge else None
    got = None
    if ctx is not None:
        got = _ridge(forces, pitch, segment_options, ctx, rim_inset)
        if got is None:
            got = _valley(forces, pitch, segment_options, ctx, rim_inset)
    if got is not None:
        seg, verdict = got
    else:
        seg, verdict = segment_surfaces(forces, pitch, **segment_options), ""
        if ctx is not None and seg.n_surfaces == 1 and ctx[2] >= PRISM_ELONGATION:
            seg = prism_normals(seg, _axis_angle(ctx))
    surfaces, contact = summarize_all(seg)
    return _lazy(seg, surfaces, contact, verdict, sat)
