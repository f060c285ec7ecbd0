"""Tactile frames: :class:`TactileFrame` (what the pad reads) and :class:`FrameTruth`.

Force convention (CONTRIBUTING.md): ``forces[r, c] = (fx, fy, fn)`` [N]; ``fx, fy``
are the tangential traction the object applies to the pad, integrated over the taxel,
in pad x/y axes; ``fn >= 0`` is the compressive normal component (the force on the
pad, as a pad-frame vector, is ``(fx, fy, -fn)``). NaN marks an invalid (dead,
driver-flagged) taxel; consumers must mask it (``frame.valid``). Inf is never allowed.

Torsion is the moment of the tangential taxel forces about the pad normal (+z, right
handed), ``M = Σ (x - px)·fy - (y - py)·fx`` with taxel centres (x, y) [m].
:attr:`TactileFrame.torsion` takes the reference point ``p`` at the frame's centre of
pressure (the normal-force-weighted mean of the taxel centres); this is the soft-finger
torsion about the contact normal, and with it the lever arm of a tangential load is
``torsion / |tangential force|``. The simulator's applied torsion is defined the same
way: ``simulate(..., torsion=M)`` gives a frame with ``frame.torsion == M`` (unless
friction cannot hold it); see :mod:`tactile_grasp.sensor.simulator`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._arrays import frozen as _frozen
from .._checks import as_array, as_finite_float, check_range
from ..exceptions import InputError, ShapeError
from .pad import TactilePad

__all__ = [
    "TactileFrame",
    "FrameTruth",
    "TEMPERATURE_RANGE",
    "RANGE_FACTOR",
    "check_reading",
    "check_frame_type",
    "reading_noise",
    "clipped_taxels",
    "ReadingLog",
]

#: Accepted pad temperatures [K] (-73 to 127 °C): a generous operating range of a
#: silicone-skin tactile sensor; the sensor model's temperature terms are linear
#: around ``FaultConfig.reference_temperature`` (293.15 K) and calibrated over
#: -10..+30 K of it, and mean nothing at cryogenic or kiln temperatures. Frames, the
#: simulator and the sensor model (``TactileSensor.read``) refuse pad temperatures
#: outside it.
TEMPERATURE_RANGE = (200.0, 400.0)


#: A reading beyond this many times the pad's per-axis range is no reading of the pad
#: in newtons (a frame in mN, or of another sensor): :func:`check_reading` [-].
RANGE_FACTOR = 10.0
#: A frame whose normal forces fall below their median by more than 2 noise levels,
#: summed, by at least this many noise levels, with under a tenth of that above it, is
#: a contact read with the wrong sign (tensile; fn > 0 presses the pad):
#: :func:`check_reading` [-].
TENSILE_SIGMAS = 10.0


def clipped_taxels(frame: Any) -> np.ndarray | None:
    """(rows, cols) bool: the taxels of ``frame`` whose reading is no value of the force
    but a lower bound of it (clipped at the pad's range), or None when there is none.

    Those are the ``saturated`` taxels of a measured frame (``frame.measured``: read
    by a sensor, or loaded from a recording), unless the sensor model that read it
    does not clip (``meta["faults"]["saturation"]`` False: a reading beyond the range
    is the model's value). An ideal frame's ``saturated`` taxels read the true force
    (beyond the range), and a force array records no saturation: None.
    """
    sat = getattr(frame, "saturated", None)
    if sat is None or not getattr(frame, "measured", False) or not sat.any():
        return None
    faults = getattr(frame, "meta", {}).get("faults")
    if isinstance(faults, dict) and faults.get("saturation") is False:
        return None
    return sat


def reading_noise(pad: TactilePad) -> float:
    """The normal-force noise of one untared ``default``-preset reading of ``pad`` [N]:
    ``FaultConfig.additive_std`` (white noise and offset spread) times the pad's normal
    range (the detector's no-contact gate and the loops' :func:`check_reading`)."""
    from .faults import get_faults

    return float(get_faults("default").additive_std * pad.normal_range)


def check_frame_type(name: str, frame: Any) -> None:
    """``frame`` must be a ``TactileFrame`` (its ``forces`` and ``pad``), or an
    :class:`InputError` naming ``name`` (a bare force array has no pad, pitch or time)."""
    if not (hasattr(frame, "forces") and hasattr(frame, "pad")):
        raise InputError(
            name,
            f"<{type(frame).__name__}>",
            "a TactileFrame or None (a force array needs its pad and time: "
            "tactile_grasp.sensor.TactileFrame)",
        )


def check_reading(
    name: str, forces: Any, pad: TactilePad, noise_std: float, *, sign: bool = True
) -> None:
    """Raise an :class:`InputError` naming ``name`` when a frame's forces [N] cannot be a
    reading of ``pad`` in this package's convention: a finite value beyond
    ``RANGE_FACTOR`` times the pad's per-axis range (a frame in mN), or a contact read
    with its sign flipped (tensile: the normal forces fall more than 2 noise levels
    below their median by ``TENSILE_SIGMAS`` noise levels or more in sum, and rise
    above it by under a tenth of that). The noise level is the larger of ``noise_std``
    [N] and the spread of the readings *above* the median (a half-normal median), the
    side a flipped contact leaves alone, so a light noisy contact is not hidden in its
    own spread. The test looks at the shape of the frame, not its sum: a coherent
    offset (a raw or badly compensated frame of a warm pad whose every taxel reads a
    little low: -2.6 N over a 16 x 16 pad under the harsh faults) moves the median
    with it and passes; so does a flipped contact that covers most of the pad (its
    median lies inside it), which only the sum tells (the detector's gate also tests
    the sum of raw frames, and with it refuses a coherent offset below -5 noise levels
    times sqrt(taxels)). NaN taxels are ignored.

    Args:
        name: what to call the frame in the error (e.g. ``"frames['left']"``).
        forces: (rows, cols, 3) forces ``(fx, fy, fn)`` [N].
        pad: the pad the frame is of (its ``shear_range``, ``normal_range``).
        noise_std: the normal-force noise of one reading [N] (> 0).
        sign: also test for a contact read with its sign flipped (False: the range
            test alone, about a microsecond, for a caller that rejects such a frame
            itself).
    """
    f = np.asarray(forces, dtype=float)
    flat = f.reshape(-1)
    # the largest |value| (fmax/fmin ignore NaN): about a microsecond, every frame
    big = max(float(np.fmax.reduce(flat)), -float(np.fmin.reduce(flat)))
    limits = (pad.shear_range, pad.shear_range, pad.normal_range)
    if big > RANGE_FACTOR * min(limits):  # then per axis
        peak = np.fmax.reduce(np.abs(f.reshape(-1, 3)), axis=0)
        for axis in (2, 0, 1):
            if peak[axis] > RANGE_FACTOR * limits[axis]:
                raise InputError(
                    name,
                    f"<{('fx', 'fy', 'fn')[axis]} up to {float(peak[axis]):.4g}>",
                    f"forces in N within the pad's range ({pad.normal_range:g} N normal, "
                    f"{pad.shear_range:g} N shear per taxel; {RANGE_FACTOR:g} x that is no "
                    "reading: a frame in mN?)",
                )
    if not sign:
        return
    fn = f[..., 2].ravel()
    if not np.fmin.reduce(fn) < -3.0 * noise_std:
        return  # no taxel reads below the noise: no flipped contact (also: all NaN)
    v = fn[fn == fn]
    k = v.size // 2  # the (upper) median: a partition, not a sort
    med = float(np.partition(v, k)[k])
    # the noise from the side of the median a flipped contact leaves alone (above it;
    # a compressive contact inflates it, so that one is never called flipped)
    up = v[v > med] - med
    sd = noise_std
    if up.size >= 8:
        j = up.size // 2
        sd = max(sd, float(np.partition(up, j)[j]) / 0.6745)  # half-normal median
    low = float(np.maximum(med - v - 2.0 * sd, 0.0).sum())
    if low >= TENSILE_SIGMAS * sd:
        high = float(np.maximum(v - med - 2.0 * sd, 0.0).sum())
        if high < 0.1 * low:
            raise InputError(
                name,
                f"<normal forces {low:.3g} N below their median {med:.3g} N, {high:.3g} N above>",
                "compressive normal forces (fn >= 0 in the pad frame: a contact presses "
                "its taxels up, not down)",
            )


def _centres(pad: TactilePad) -> np.ndarray:
    from .pad import _taxel_centers

    return _taxel_centers(pad.rows, pad.cols, pad.pitch)


@dataclass(frozen=True, eq=False)
class FrameTruth:
    """Ground truth of a simulated frame (pad frame, SI units).

    Attributes:
        object_name: catalogue name of the object.
        transform_object_to_pad: (4, 4) pose of the object in the pad frame.
        contact_mask: (rows, cols) bool, taxels holding at least one fine cell in
            contact (positive pressure).
        face_id: (rows, cols) int, the object face carrying most of the taxel's normal
            force; -1 where the taxel has no contact.
        boxes: (k, 4) float boxes ``(x1, y1, x2, y2)`` in continuous taxel coordinates
            (CONTRIBUTING.md), one per force-bearing surface, largest force first. A
            surface starts as an 8-connected component of taxels of one ``face_id``;
            smallest first, a component is merged into its largest 8-neighbouring
            component if it carries less than ``merge_threshold`` (10 %) of the total
            normal force or if the two faces' mean normals differ by less than 45°
            (tangent-continuous blends: a button's rim fillet belongs to its top, a
            key's rounded corner to a flat, flutes to the handle; the two flats of a
            hex key's edge, 60° apart, stay two surfaces). What still carries less
            than ``region_threshold`` (2 %) gets no box.
        box_labels: k class names (the object name).
        box_face_ids: (k,) int, the face carrying most of each box's force.
        surface_label: (rows, cols) int, per taxel the index into ``boxes`` of the
            force-bearing surface it belongs to (the same merged surfaces the boxes
            are the tight boxes of); -1 off-contact and on surfaces without a box
            (below ``region_threshold``). None when not given (older truths).
        resolved_label: (rows, cols) int, the force-bearing surfaces as the force
            directions resolve them (the perception ground truth): the merge rule of
            ``boxes`` after each sub-taxel blend (a face within 45 deg of two faces
            more than 45 deg apart, e.g. a hex key's rounded edge between its flats)
            is split between the two faces it joins, cell by cell by the closer
            normal; a fine cell on the boundary between two surfaces is shared out
            between them by sub-points (``BOUNDARY_SUBSAMPLE``² per cell, uniform
            pressure within the cell) instead of going whole to the face at its centre.
            Equals ``surface_label`` when no face is such a blend. -1
            off-contact / below ``region_threshold``; None when not given.
        resolved_face_ids: (k,) int, the face carrying most of each resolved surface's
            force (indexes ``face_normals``); empty when not given.
        resolved_share: (rows, cols) float, the fraction [-] of each taxel's normal
            force carried by its ``resolved_label`` surface: 1 inside a face, near 0.5
            on a taxel straddling the edge between two surfaces; 0 where the label is
            -1. None when not given.
        taxel_forces: (rows, cols, 3) the noise-free taxel forces (fx, fy, fn) [N] of
            the ideal frame (a measured frame keeps its ideal forces here). None when
            not given.
        region_boxes: (m, 4) boxes of the whole 8-connected contact regions (any
            faces) carrying at least ``region_threshold`` of the normal force.
        face_normals: face id -> pressure-weighted mean unit outward normal of that
            face's contact, in the pad frame (points towards the pad, z < 0).
        axis_angle: in-plane angle [rad] of the object's principal axis from pad x
            (``atan2`` of its pad-frame x, y components).
        cog_offset: signed distance [m] from the COG to the grasp point (the pad
            centre's projection on the principal axis through the COG), along the
            principal axis.
        cog_in_pad: (3,) COG position in the pad frame [m].
        cog_offset_in_pad: (3,) vector from the grasp point to the COG [m], pad frame.
        applied_force: (3,) requested load (fx, fy, fn) [N] on the pad.
        applied_torsion: requested torsion about the pad normal through the centre of
            pressure [N·m].
        held_force: (3,) load actually transmitted (equals ``applied_force`` unless
            ``gross_slip``) [N].
        held_torsion: torsion the frame's taxels carry about their centre of pressure
            (equals ``applied_torsion`` unless ``gross_slip``) [N·m].
        contact_torsion: physical moment of the fine-grid shear about the fine-grid
            centre of pressure [N·m]; it exceeds ``held_torsion`` by the part the shear
            carries within each taxel, which a 3-axis taxel cannot report.
        approach: rigid approach (indentation depth) of the object [m].
        contact_area: area in contact [m²].
        peak_pressure: largest contact pressure [Pa].
        centre_of_pressure: (2,) (x, y) of the normal pressure [m].
        slip_fraction: fraction of the contact area that slips [-].
        gross_slip: True when friction could not hold the applied tangential load and
            torsion (the whole contact slides).
        displacement: (2,) tangential rigid displacement of the object relative to the
            finger from the brush model [m].
        rotation: in-plane rigid rotation about the centre of pressure [rad].
        friction_coefficient: μ used.
        region_threshold: fraction of total normal force below which a region is
            dropped from ``boxes``.
        solver_iterations: iterations of the elastic solve.
        solver_converged: whether the elastic solve met its tolerance.
    """

    object_name: str
    transform_object_to_pad: np.ndarray
    contact_mask: np.ndarray
    face_id: np.ndarray
    boxes: np.ndarray
    box_labels: tuple[str, ...]
    box_face_ids: np.ndarray
    face_normals: dict[int, np.ndarray]
    axis_angle: float
    cog_offset: float
    cog_in_pad: np.ndarray
    cog_offset_in_pad: np.ndarray
    applied_force: np.ndarray
    applied_torsion: float
    held_force: np.ndarray
    held_torsion: float
    contact_torsion: float
    approach: float
    contact_area: float
    peak_pressure: float
    centre_of_pressure: np.ndarray
    slip_fraction: float
    gross_slip: bool
    displacement: np.ndarray
    rotation: float
    friction_coefficient: float
    region_boxes: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    region_threshold: float = 0.02
    merge_threshold: float = 0.10
    surface_label: np.ndarray | None = None
    resolved_label: np.ndarray | None = None
    resolved_face_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    resolved_share: np.ndarray | None = None
    taxel_forces: np.ndarray | None = None
    solver_iterations: int = 0
    solver_converged: bool = True

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        T = as_array("transform_object_to_pad", self.transform_object_to_pad, (4, 4))
        set_(self, "transform_object_to_pad", _frozen(T, None))
        mask = np.asarray(self.contact_mask, dtype=bool)
        if mask.ndim != 2:
            raise ShapeError("contact_mask", mask.shape, "(rows, cols)")
        set_(self, "contact_mask", _frozen(mask, None))
        fid = np.asarray(self.face_id, dtype=int)
        if fid.shape != mask.shape:
            raise ShapeError("face_id", fid.shape, str(mask.shape))
        set_(self, "face_id", _frozen(fid, None))
        boxes = as_array("boxes", np.reshape(self.boxes, (-1, 4)), (None, 4))
        set_(self, "boxes", _frozen(boxes, None))
        labels = tuple(str(s) for s in self.box_labels)
        if len(labels) != len(boxes):
            raise InputError("box_labels", labels, f"{len(boxes)} labels (one per box)")
        set_(self, "box_labels", labels)
        bfid = np.asarray(self.box_face_ids, dtype=int).reshape(-1)
        if len(bfid) != len(boxes):
            raise InputError("box_face_ids", bfid, f"{len(boxes)} ids (one per box)")
        set_(self, "box_face_ids", _frozen(bfid, None))
        if self.surface_label is not None:
            sl = np.asarray(self.surface_label, dtype=int)
            if sl.shape != mask.shape:
                raise ShapeError("surface_label", sl.shape, str(mask.shape))
            if sl.size and (sl.min() < -1 or sl.max() >= len(boxes)):
                raise InputError("surface_label", sl, f"labels in [-1, {len(boxes) - 1}]")
            set_(self, "surface_label", _frozen(sl, None))
        rfid = np.asarray(self.resolved_face_ids, dtype=int).reshape(-1)
        set_(self, "resolved_face_ids", _frozen(rfid, None))
        if self.resolved_label is not None:
            rl = np.asarray(self.resolved_label, dtype=int)
            if rl.shape != mask.shape:
                raise ShapeError("resolved_label", rl.shape, str(mask.shape))
            if rl.size and (rl.min() < -1 or rl.max() >= len(rfid)):
                raise InputError("resolved_label", rl, f"labels in [-1, {len(rfid) - 1}]")
            set_(self, "resolved_label", _frozen(rl, None))
        if self.resolved_share is not None:
            rs = as_array("resolved_share", self.resolved_share, mask.shape)
            if rs.size and (rs.min() < 0.0 or rs.max() > 1.0 + 1e-12):
                raise InputError("resolved_share", rs, "fractions in [0, 1]")
            set_(self, "resolved_share", _frozen(rs, None))
        if self.taxel_forces is not None:
            tf = as_array("taxel_forces", self.taxel_forces, (*mask.shape, 3))
            set_(self, "taxel_forces", _frozen(tf, None))
        rb = as_array("region_boxes", np.reshape(self.region_boxes, (-1, 4)), (None, 4))
        set_(self, "region_boxes", _frozen(rb, None))
        set_(
            self,
            "face_normals",
            {
                int(k): _frozen(as_array("face_normals", v, (3,)), None)
                for k, v in self.face_normals.items()
            },
        )
        for name in ("applied_force", "held_force", "cog_in_pad", "cog_offset_in_pad"):
            set_(self, name, _frozen(as_array(name, getattr(self, name), (3,)), None))
        for name in ("centre_of_pressure", "displacement"):
            set_(self, name, _frozen(as_array(name, getattr(self, name), (2,)), None))

    @property
    def n_boxes(self) -> int:
        """Number of force-bearing regions."""
        return len(self.boxes)

    def to_dict(self) -> dict:
        """JSON-friendly summary (SI units; numpy arrays become lists)."""
        return {
            "object": self.object_name,
            "transform_object_to_pad": self.transform_object_to_pad.tolist(),
            "boxes": self.boxes.tolist(),
            "box_labels": list(self.box_labels),
            "box_face_ids": self.box_face_ids.tolist(),
            "region_boxes": self.region_boxes.tolist(),
            "face_normals": {str(k): v.tolist() for k, v in self.face_normals.items()},
            "axis_angle_rad": self.axis_angle,
            "cog_offset_m": self.cog_offset,
            "cog_in_pad_m": self.cog_in_pad.tolist(),
            "cog_offset_in_pad_m": self.cog_offset_in_pad.tolist(),
            "applied_force_N": self.applied_force.tolist(),
            "applied_torsion_Nm": self.applied_torsion,
            "held_force_N": self.held_force.tolist(),
            "held_torsion_Nm": self.held_torsion,
            "contact_torsion_Nm": self.contact_torsion,
            "approach_m": self.approach,
            "contact_area_m2": self.contact_area,
            "peak_pressure_Pa": self.peak_pressure,
            "centre_of_pressure_m": self.centre_of_pressure.tolist(),
            "slip_fraction": self.slip_fraction,
            "gross_slip": self.gross_slip,
            "displacement_m": self.displacement.tolist(),
            "rotation_rad": self.rotation,
            "friction_coefficient": self.friction_coefficient,
            "contact_taxels": int(self.contact_mask.sum()),
        }


@dataclass(frozen=True, eq=False)
class TactileFrame:
    """One reading of a tactile pad.

    Attributes:
        forces: (rows, cols, 3) taxel forces (fx, fy, fn) [N]; NaN = invalid taxel.
        pad: the :class:`TactilePad` that produced it.
        timestamp: time of the reading [s].
        temperature: pad temperature [K] in ``TEMPERATURE_RANGE``.
        truth: simulator ground truth, or None for measured data.
        saturated: (rows, cols) bool, taxels whose force exceeds (ideal frame) or was
            clipped at (measured frame) the per-taxel range on any axis.
        measured: True when the frame went through a sensor model (faults applied).
    """

    forces: np.ndarray
    pad: TactilePad
    timestamp: float = 0.0
    temperature: float = 293.15
    truth: FrameTruth | None = None
    saturated: np.ndarray | None = None
    measured: bool = False
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.pad, TactilePad):
            raise InputError("pad", self.pad, "a TactilePad")
        f = as_array("forces", self.forces, (self.pad.rows, self.pad.cols, 3), allow_nan=True)
        set_ = object.__setattr__
        set_(self, "forces", _frozen(f, None))
        set_(self, "timestamp", as_finite_float("timestamp", self.timestamp))
        set_(
            self,
            "temperature",
            check_range("temperature", self.temperature, *TEMPERATURE_RANGE, unit="K"),
        )
        if self.saturated is None:
            sat = self.exceeds_range(f)
        else:
            sat = np.asarray(self.saturated, dtype=bool)
            if sat.shape != self.pad.shape:
                raise ShapeError("saturated", sat.shape, str(self.pad.shape))
        set_(self, "saturated", _frozen(sat, None))
        if self.truth is not None and not isinstance(self.truth, FrameTruth):
            raise InputError("truth", self.truth, "a FrameTruth or None")

    def exceeds_range(self, forces: np.ndarray | None = None) -> np.ndarray:
        """(rows, cols) bool: taxels whose |fx|, |fy| > shear range or fn > normal range."""
        f = self.forces if forces is None else forces
        with np.errstate(invalid="ignore"):
            return (np.abs(f[..., :2]) > self.pad.shear_range).any(axis=-1) | (
                np.abs(f[..., 2]) > self.pad.normal_range
            )

    # --- views ----------------------------------------------------------------------
    @property
    def normal(self) -> np.ndarray:
        """(rows, cols) compressive normal force fn [N]."""
        return self.forces[..., 2]

    @property
    def shear(self) -> np.ndarray:
        """(rows, cols, 2) tangential force (fx, fy) [N]."""
        return self.forces[..., :2]

    @property
    def valid(self) -> np.ndarray:
        """(rows, cols) bool, taxels with finite readings."""
        return np.isfinite(self.forces).all(axis=-1)

    @property
    def total_force(self) -> np.ndarray:
        """(3,) sum (fx, fy, fn) over valid taxels [N]."""
        return np.nansum(np.where(self.valid[..., None], self.forces, 0.0), axis=(0, 1))

    @property
    def centre_of_pressure(self) -> np.ndarray:
        """(2,) normal-force-weighted mean taxel centre (x, y) [m] (pad centre if no load)."""
        fn = np.where(self.valid, self.forces[..., 2], 0.0)
        fn = np.clip(fn, 0.0, None)
        total = fn.sum()
        if total <= 0.0:
            return np.zeros(2)
        c = _centres(self.pad)
        return (c * fn[..., None]).sum(axis=(0, 1)) / total

    def torsion_about(self, point_xy: Any) -> float:
        """Moment of the tangential taxel forces about the pad normal through ``point_xy``.

        Args:
            point_xy: (2,) reference point (x, y) in the pad frame [m].

        Returns:
            ``Σ (x - px)·fy - (y - py)·fx`` over valid taxels [N·m] (right-handed about +z).
        """
        p = as_array("point_xy", point_xy, (2,))
        c = _centres(self.pad) - p
        ok = self.valid
        f = np.where(ok[..., None], self.forces, 0.0)
        return float(np.sum(c[..., 0] * f[..., 1] - c[..., 1] * f[..., 0]))

    @property
    def torsion(self) -> float:
        """Torsion about the pad normal through the centre of pressure [N·m]."""
        return self.torsion_about(self.centre_of_pressure)

    def with_forces(self, forces: np.ndarray, **changes: Any) -> TactileFrame:
        """A copy with new forces (and other fields changed); truth is kept."""
        kw = {
            "pad": self.pad,
            "timestamp": self.timestamp,
            "temperature": self.temperature,
            "truth": self.truth,
            "saturated": None,
            "measured": self.measured,
            "meta": dict(self.meta),
        }
        kw.update(changes)
        return TactileFrame(forces=forces, **kw)


class ReadingLog:
    """Which frames are new readings, per pad, for a consumer that fuses them (the
    planner, the pose estimator).

    A frame with its pad's previous timestamp is that reading again (a loop faster than
    the sensor, a driver re-sending its last sample); one before it raises. Timestamp 0,
    the default, counts as none: neither compared nor kept, but a frame without one
    that repeats its pad's previous forces is warned about once per pad (it will be
    fused again). :meth:`sort` reads; the caller :meth:`keep` s a frame's timestamp
    once its step has consumed it, so a step that raises consumes nothing.

    Args:
        owner: who warns (``"GraspPlanner"``).
        hint: how that owner starts anew, for the error (``" (reset() starts anew)"``).
    """

    def __init__(self, owner: str, hint: str = "") -> None:
        self.owner, self.hint = owner, hint
        self._stamp: dict[Any, float] = {}
        self._forces: dict[Any, Any] = {}  # of frames without a timestamp
        self._warned: set = set()

    def sort(self, name: str, pad: Any, frame: Any, stacklevel: int = 2) -> tuple[bool, float]:
        """``(repeated, timestamp)`` of ``frame`` of ``pad`` (called ``name`` in the error
        and the warning; ``stacklevel`` counts from the caller of ``sort``)."""
        ts, last = float(frame.timestamp), self._stamp.get(pad)
        if ts == 0.0:
            if pad not in self._warned:
                prev = self._forces.get(pad)
                if prev is not None and (
                    prev is frame.forces or np.array_equal(prev, frame.forces, equal_nan=True)
                ):
                    self._warned.add(pad)
                    warnings.warn(
                        f"{self.owner}: {name} repeats its previous frame's forces and has no "
                        "timestamp (0): it is fused again as a new reading; give each reading "
                        "its timestamp (TactileFrame(timestamp=...)) so a repeat is fused once",
                        RuntimeWarning,
                        stacklevel=stacklevel + 1,
                    )
                self._forces[pad] = frame.forces
            return False, ts
        if last is not None and ts < last:
            raise InputError(
                f"{name}.timestamp",
                ts,
                f"a time >= the pad's previous frame's {last:g} s{self.hint}",
            )
        return ts == last, ts

    def keep(self, pad: Any, timestamp: float) -> None:
        """The reading of ``pad`` at ``timestamp`` was consumed (0: none kept)."""
        if timestamp != 0.0:
            self._stamp[pad] = timestamp

    def forget(self) -> None:
        """Forget the timestamps (a replayed stream starts over; warnings stay said)."""
        self._stamp.clear()
        self._forces.clear()
