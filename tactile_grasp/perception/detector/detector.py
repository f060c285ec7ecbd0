"""The tactile contact detector: network + decoding + NMS, checkpoints, shipped weights.

:class:`Detector` wraps a trained :class:`~.model.TactileYOLO` with its class names
(catalogue object names) and the pad it was trained for. ``detect(frame)`` returns
:class:`Detections`: boxes ``(x1, y1, x2, y2)`` in continuous taxel coordinates
[taxel], scores ``conf * p(class)`` [dimensionless], and class ids.

Decoding. Class: a frame holds one object, so by default (``frame_class=True``) the
cells' class probabilities are averaged, weighted by each cell's best objectness, and
that average is averaged with the frame head's softmax into one frame distribution
``p``; every box gets the class ``k = argmax p`` and the score
``conf * p_k`` (``frame_class=False``: each box its cell's ``max p(c)``, as in YOLO).
Every predictor with score ``>= min_score`` is a candidate (the 32 best at
most); candidates go
through NMS (default: linear soft-NMS, paper Eq. 11, ``N_t = 0.5``, class-agnostic,
since one frame holds one object); at most ``max_detections`` are returned.

Verifier (:mod:`.verify`): when the frame class is the hex key or the Torx key, a
second stage (unless the network is already sure of one key: ``VERIFY_SKIP``) fits
the frame's contact line with both keys' ideal line profiles and adds
``verify_weight`` times their log-likelihood ratio to the logit of the hex share of
``p_hex + p_star`` (the sum, and so every other class, is unchanged); frames its gates
turn away (a key end on the pad, a flat or valley fitting best) keep the network's
``p``. On by default when the shipped line table is for this detector's pad.

Grip evidence (``detect(frame, grip=)``, :mod:`.grip`). A pick-up closes the pads on
the tool while its support still carries the weight, and reads those grip frames
anyway (the pose estimator's grip reference,
:meth:`tactile_grasp.estimation.Tare.with_grip`, which ``grip=`` also takes). Their
tared mean (:class:`~.grip.GripMean`) is quiet (the white noise over ``sqrt`` of the frames, no static
offsets) and carries no weight or torsion shear, so the verifier's call on it is far
surer than on one frame: with 200 grip frames it is right on 0.99 / 1.00 / 0.99 / 0.99 /
0.99 of the key frames it decides on test seeds 1 / 2 / 3 / 5 / 9 (0.99 / 0.98 on seeds 1
/ 5 with 20), against 0.85-0.90 on single frames (``detector_default.md``). With
``grip=`` the hex/Torx ratio comes from that mean instead of the frame (the boxes and the
network's ``p`` still from the frame), its weights take the mean's noise
(:meth:`~.verify.LineVerifier.with_noise`: the tare's measured white noise times
``sqrt(1 / grip_frames + 1 / tare_frames)``), a key end on the pad is fitted too
(``hex_torx(ends=True)``), a frame the gates let through is refitted with the
simulator's own frames (``exact=True``: once the noise has averaged out, the table's
misfit is what is left; 40-55 ms a decided grip) and ``VERIFY_SKIP`` does not
apply. Assumption: the grip
frames are of the same grasp as the frame, before the lift (after it the weight's
shear and torsion return as nuisances, and a re-grasp changes the contact).

Exact single-frame calls (``Detector.pretrained().with_nms(verify_exact=True)``,
``eval detector --exact-verifier``; off by default). On one held frame the table fit's nuisance (a
uniform shear and a rotation distributed like the normal force) stands in for the
held key's friction, and the shape evidence that tells the keys apart drowns in the
noise. The exact refit models that friction as the data's pinch does: each pad carries
half the key's weight across its axis and the torsion of the grasp's offset from the
COG, the offset fitted (:meth:`~.verify.LineVerifier.hex_torx` with ``exact=True,
held=True``). On test seeds 1 / 5 / 9 the verifier's own call on the frames it decides
rises from 0.85-0.90 to 0.93 / 0.96 / 0.94 and the hex/Torx confusion falls from 7.8 /
7.2 / 4.5 % to 5.7 / 5.7 / 4.0 %, at about 0.2 s a decided frame (the mean-time
frames/s fall to about 65; ``detector_default.md``). Assumption: the key is held as the
data holds it, pinched between two pads, its axis horizontal; a tilted or unequally
shared key gets a wrong weight model. Key ends on the pad stay with the network.

No-contact gate. The network was trained on frames that hold a contact, and an
unloaded pad's noise looks to it like a light press of the irregular button (75 of 100
unloaded ``default``-preset frames gave a box scored >= 0.5 before the gate). So a
frame goes to the network only when its normal force shows a contact: the sum of the
valid taxels' normal forces at least ``GATE_SUM_SIGMAS`` of its noise (``σ_n·√n``,
``σ_n`` the white noise and offset spread of the ``default`` preset the detector was
trained for, times the pad's normal full scale; the frame's own level when its
negative readings show more, as a raw frame away from its calibration temperature
does), or their force above ``2 σ_n`` summing to at least ``GATE_EXCESS`` ``σ_n`` per
valid taxel (a light line contact whose sum is small). Otherwise the frame gets no
detections, with the reason in ``Detections.reason`` (also for a frame without valid
taxels). Of 2,000 unloaded frames at the reference temperature 1 passes the gate, of
600 at +10 to +30 K none, of 57 open-finger frames of the pinch world 1; of the 4,200
frames of test seeds 1, 5, 9 and validation seeds 1000-1002 (loads from 0.7 N) none is
stopped. A frame that is no reading of the pad in this package's units and signs raises
:class:`InputError` (:func:`tactile_grasp.sensor.frame.check_reading`): a contact read
with its sign flipped (normal forces ``GATE_NEGATIVE_SIGMAS`` robust noise levels below
their median in sum, ``fn >= 0`` is compressive), and a value beyond 10 times the
pad's range (a frame in mN got three "button_irregular" boxes before); so does one
whose normal forces sum to ``-GATE_NEGATIVE_SUM_SIGMAS`` robust noise levels or less (a
flipped contact over most of the pad, which the shape test misses; a raw frame whose
every taxel reads low by a coherent offset that large is refused by it too, as before).
``Detector(contact_gate=False)`` turns the gate off. A :class:`TactileFrame` of another
pad geometry than the checkpoint's (the same taxel count at another pitch) raises
:class:`InputError`; a bare force array carries no pad and is read as the checkpoint's.

Inference paths: ``detect_batch`` runs the traced, batch-norm-folded torch graph;
``detect`` (batch 1) runs the same network as :class:`~.single.SingleFrameNet` (numpy
with ``torch.mm``, no graph dispatch) and a one-frame decoder; both give the same boxes,
scores and labels up to float32 rounding.

Checkpoints (``torch.save`` of a dict of plain data and tensors, loaded with
``weights_only=True``) record the architecture, the class list, the pad geometry
(name, rows, cols, pitch) and how the weights were trained. Loading one for another pad
or class list raises :class:`~tactile_grasp.exceptions.CheckpointError`.
"""

from __future__ import annotations

import math
import warnings
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from tactile_grasp._checks import (
    as_array,
    check_flag,
    check_int,
    check_name,
    check_pitch,
    check_range,
)
from tactile_grasp.exceptions import CheckpointError, InputError, NonFiniteError, ShapeError
from tactile_grasp.sensor.frame import TENSILE_SIGMAS, check_reading

from ..metrics import BoxSet
from ..nms import NMS_METHODS, check_nms_threshold, nms_core
from .grip import GripMean
from .model import SIZE_GAIN, ModelConfig, TactileYOLO
from .single import SingleFrameNet
from .verify import LineTable, LineVerifier, check_weight

__all__ = [
    "Detections",
    "Detector",
    "DEFAULT_WEIGHTS",
    "PRETRAINED",
    "CHECKPOINT_FORMAT",
    "pad_record",
    "no_contact_reason",
]

#: Path of the shipped weights.
DEFAULT_WEIGHTS = Path(__file__).resolve().parents[2] / "data" / "detector_default.pt"
#: The shipped weights by variant (:meth:`Detector.pretrained`): ``"default"`` trained
#: on the held protocol (tools level in vertical pads, the default sensor), the one the
#: eval's targets are set on; ``"robust"`` on half of those and half random hand
#: orientations (any in-plane gravity share and direction), each frame read through the
#: ideal, default or harsh sensor (1/5, 3/5, 1/5): it names a tool pressed without its
#: weight's shear and reads an ideal or a harsh sensor's frames, where the default
#: weights fail (``tactile_grasp/data/detector_robust.md``).
PRETRAINED = {
    "default": DEFAULT_WEIGHTS,
    "robust": DEFAULT_WEIGHTS.with_name("detector_robust.pt"),
}
#: Candidates (best scores) that enter NMS at most, per frame.
_MAX_CANDIDATES = 32
#: Format tag written into every checkpoint.
CHECKPOINT_FORMAT = "tactile_grasp.detector/1"
#: Weight of the verifier's log-likelihood ratio on the hex/Torx logit [-]: picked on
#: the validation split (``tactile_grasp/data/detector_default.md``).
VERIFY_WEIGHT = 1.0
#: The verifier is not run when the network gives either key at least ``1 - VERIFY_SKIP``
#: of ``p_hex + p_star`` [-]: on val seeds 1000-1002 that skips half its calls (630 ->
#: 322 of 2,100 frames, mostly flats and valleys, which its gate turns away anyway)
#: with the same mAP, P, R and confusion to the last digit.
VERIFY_SKIP = 0.01
#: No-contact gate (module docstring): a frame whose normal forces sum to at least this
#: many standard deviations of their noise holds a contact [-] ...
GATE_SUM_SIGMAS = 3.5
#: ... as does one whose taxels' normal force above 2 σ_n sums to at least this many σ_n
#: per valid taxel (12 σ_n on a 16 x 16 pad) [-] ...
GATE_EXCESS = 12.0 / 256.0
#: ... and one whose normal forces fall below their median by this many standard
#: deviations in sum (beyond 2 each), with little above it, is a contact read with its
#: sign flipped (tensile), an InputError [-] (``sensor.frame.TENSILE_SIGMAS``).
GATE_NEGATIVE_SIGMAS = TENSILE_SIGMAS
#: ... as is one whose normal forces sum to this many robust standard deviations below
#: zero (a flipped contact over most of the pad) [-].
GATE_NEGATIVE_SUM_SIGMAS = 5.0


@dataclass(frozen=True)
class Detections:
    """Detected contact regions of one frame.

    Attributes:
        boxes: (k, 4) ``(x1, y1, x2, y2)`` [taxel], by decreasing score.
        scores: (k,) confidences ``conf * p(class)`` [dimensionless].
        labels: (k,) class ids into ``class_names``.
        class_names: the detector's classes.
        reason: why the network did not look at the frame (then there are no boxes):
            ``"no valid taxels"`` or ``"no contact: ..."`` (the no-contact gate of the
            module docstring); ``""`` when it did.
    """

    boxes: np.ndarray
    scores: np.ndarray
    labels: np.ndarray
    class_names: tuple[str, ...]
    reason: str = ""

    def __len__(self) -> int:
        return int(self.scores.size)

    @property
    def names(self) -> list[str]:
        """Class name of each box."""
        return [self.class_names[i] for i in self.labels]

    def above(self, score_threshold: float) -> Detections:
        """The detections with score ``>= score_threshold``."""
        m = self.scores >= score_threshold
        return Detections(
            self.boxes[m], self.scores[m], self.labels[m], self.class_names, self.reason
        )

    def to_boxset(self) -> BoxSet:
        """As a :class:`~tactile_grasp.perception.metrics.BoxSet` for the metrics."""
        return BoxSet(self.boxes, self.labels, self.scores)


def pad_record(pad: Any) -> dict:
    """``{"name", "rows", "cols", "pitch_m"}`` of a pad (a ``TactilePad``, a preset name
    or such a record, checked)."""
    if isinstance(pad, str):
        from tactile_grasp.sensor import get_pad

        pad = get_pad(pad)
    if isinstance(pad, dict):
        want = "a pad record {'rows', 'cols', 'pitch_m' [m], optional 'name'}"
        missing = [k for k in ("rows", "cols", "pitch_m") if k not in pad]
        if missing:
            raise InputError("pad", pad, f"{want} (missing {', '.join(missing)})")
        return {
            "name": str(pad.get("name", "?")),
            "rows": check_int("pad['rows']", pad["rows"], 1, "taxel rows"),
            "cols": check_int("pad['cols']", pad["cols"], 1, "taxel columns"),
            "pitch_m": check_pitch("pad['pitch_m']", pad["pitch_m"]),
        }
    try:
        return {
            "name": str(pad.name),
            "rows": int(pad.rows),
            "cols": int(pad.cols),
            "pitch_m": float(pad.pitch),
        }
    except AttributeError as exc:
        raise InputError("pad", pad, "a TactilePad or a pad preset name") from exc


def _denormals_flushed() -> bool:
    """Whether this thread flushes subnormal floats to zero (the CPU's FTZ/DAZ flags,
    which numpy's arithmetic follows too)."""
    return bool(np.float32(1e-40) * np.float32(1.0) == 0.0)


def _without_denormals(fn, *args):
    """``fn(*args)`` with subnormal floats flushed to zero, the thread's own setting
    restored after. Subnormals in the trained activations slow the CPU convolutions
    down several-fold; flushing them changes results by < 1e-38. Set around each call
    (about 1 us), not once for the process: the flags also change every other float
    computation of the caller's thread."""
    if _denormals_flushed():
        return fn(*args)
    torch.set_flush_denormal(True)
    try:
        return fn(*args)
    finally:
        torch.set_flush_denormal(False)


def _compile(model: TactileYOLO):
    """Batch norms folded, traced and frozen (about 2x faster at batch 1 on a CPU)."""
    fused = model.fused().eval()
    for p in fused.parameters():
        p.requires_grad_(False)
    example = torch.zeros(2, model.config.rows, model.config.cols, 3)
    with torch.inference_mode(), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # torch.jit deprecation notices
        traced = torch.jit.trace(fused, example, check_trace=False)
        return torch.jit.freeze(traced.eval())


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-x))


def no_contact_reason(
    forces: np.ndarray, noise_std: float, *, pad: Any = None, where: str = "frame"
) -> str:
    """Why a frame holds no contact, or ``""`` when it does: the detector's no-contact
    gate (module docstring), for any pad.

    Args:
        forces: ``(rows, cols, 3)`` forces ``(fx, fy, fn)`` [N], NaN an invalid taxel.
        noise_std: the normal-force noise of one untared reading [N] (the frame's own
            spread is taken where it shows more).
        pad: the frame's ``TactilePad``: then a frame that is no reading of it in N (a
            frame in mN, a flipped sign) is an :class:`InputError` naming ``where``.
        where: what to call the frame in errors.
    """
    sn = float(noise_std)
    fn = forces[..., 2]
    valid = fn == fn  # not NaN
    n = int(np.count_nonzero(valid))
    if n == 0:
        return "no valid taxels"
    v = fn[valid]
    total = float(v.sum(dtype=float))
    root_n = math.sqrt(n)
    # a frame that is no reading of the pad in N (mN, a flipped sign: tensile)
    # raises (tactile_grasp.sensor.frame.check_reading); the noise is the preset's
    # unless the frame shows more (a raw frame away from the calibration
    # temperature): from the negative readings, which a contact does not raise
    if pad is not None:
        check_reading(where, forces, pad, sn)
    # a wide contact with its sign flipped (its median inside it) shows in the sum
    if total <= -GATE_NEGATIVE_SUM_SIGMAS * sn * root_n:  # the median only when it may be
        robust = max(sn, 1.4826 * float(np.median(np.abs(v - np.median(v)))))
        if total <= -GATE_NEGATIVE_SUM_SIGMAS * robust * root_n:
            raise InputError(
                where,
                f"<normal forces summing to {total:.3g} N>",
                "compressive normal forces (fn >= 0 in the pad frame; "
                f"noise alone sums to about ±{robust * root_n:.2g} N)",
            )
    neg = np.minimum(v, 0.0)
    sn = max(sn, math.sqrt(2.0 * float(np.dot(neg, neg)) / n))
    z = total / (sn * root_n)
    if z >= GATE_SUM_SIGMAS:
        return ""
    excess = float(np.maximum(v - 2.0 * sn, 0.0).sum())
    if excess >= GATE_EXCESS * n * sn:
        return ""
    return (
        f"no contact: normal force {total:.3g} N ({z:.1f} noise sd, needs "
        f"{GATE_SUM_SIGMAS:g}), {excess:.3g} N above 2 sd (needs "
        f"{GATE_EXCESS * n * sn:.3g} N)"
    )


#: (pad name, differences) already warned of by ``Detector._warn_other_pad``, once a process
_PADS_WARNED: set[tuple[str, tuple[str, ...]]] = set()


class Detector:
    """A trained tactile detector (see the module docstring).

    Args:
        model: the network (its batch norms are folded for inference).
        class_names: the K class names, in the network's class order.
        pad: ``{"name", "rows", "cols", "pitch_m"}`` of the pad it was trained for.
        nms_method: one of :data:`~tactile_grasp.perception.nms.NMS_METHODS`.
        nms_threshold: hard-NMS IoU threshold or soft-NMS ``N_t`` [dimensionless].
        min_score: candidates below this score are dropped before NMS [dimensionless].
        max_detections: boxes kept per frame.
        frame_class: label every box with one frame class (see the module docstring)
            instead of its own cell's most likely class.
        alternatives: with ``frame_class``, also return every kept box once more with
            the frame's runner-up class and the score ``score * p_2 / p_1`` (when it
            reaches ``min_score``): the multi-label output that YOLOv5's validation uses
            for mAP, which lets an ambiguous contact (a hex-key edge or a Torx lobe)
            count for both candidate classes at their own confidence. Off by default
            (precision and recall at a score threshold are for single labels).
        training: free-form record of how the weights were trained.
        verifier: ``"auto"`` (the shipped :class:`~.verify.LineVerifier` when its table
            is for this pad and both keys are classes, else none), a
            :class:`~.verify.LineVerifier`, or ``None`` (the network's class alone).
        verify_weight: weight of the verifier's log-likelihood ratio [-] (>= 0).
        verify_exact: on single frames, refit the key frames the verifier decides with
            the simulator's frames of a held key (its weight's share and a fitted
            grasp offset's torsion: ``hex_torx(exact=True, held=True)``; module
            docstring, "Exact single-frame calls"); about 0.2 s a decided frame, so off
            by default. A grip's call is always refitted (without friction).
        contact_gate: send only frames that show a contact to the network (module
            docstring); its noise level comes from the pad trained on
            (:meth:`trained_pad`: the whole pad ``training`` records, else the preset
            named in ``pad``; neither known: no gate).
    """

    def __init__(
        self,
        model: TactileYOLO,
        class_names: Sequence[str],
        pad: dict,
        *,
        nms_method: str = "linear",
        nms_threshold: float = 0.5,
        min_score: float = 0.05,
        max_detections: int = 20,
        frame_class: bool = True,
        alternatives: bool = False,
        training: dict | None = None,
        verifier: Any = "auto",
        verify_weight: float = VERIFY_WEIGHT,
        contact_gate: bool = True,
        verify_exact: bool = False,
    ):
        self.class_names = tuple(str(c) for c in class_names)
        if len(self.class_names) != model.config.n_classes:
            raise InputError(
                "class_names",
                class_names,
                f"{model.config.n_classes} names (the network's class count)",
            )
        self.pad = dict(pad)
        if (self.pad["rows"], self.pad["cols"]) != (model.config.rows, model.config.cols):
            raise InputError("pad", pad, f"a {model.config.rows}x{model.config.cols} pad")
        self.nms_method = check_name("nms_method", nms_method, NMS_METHODS)
        self.nms_threshold = check_nms_threshold("nms_threshold", self.nms_method, nms_threshold)
        self.min_score = check_range("min_score", min_score, 0.0, 1.0)
        self.max_detections = check_int("max_detections", max_detections, 1, "boxes per frame")
        self.frame_class = check_flag("frame_class", frame_class)
        self.alternatives = check_flag("alternatives", alternatives)
        self.training = dict(training or {})
        self.model = model.eval()
        self._upper = np.array([model.config.cols, model.config.rows] * 2, dtype=float)
        self._fast = _compile(model)
        self._single = SingleFrameNet(model)
        self._empty = Detections(
            np.zeros((0, 4)), np.zeros(0), np.zeros(0, dtype=np.int64), self.class_names
        )
        self.verify_weight = check_weight(verify_weight)
        self._pair = (
            (self.class_names.index("hex_key"), self.class_names.index("star_key"))
            if {"hex_key", "star_key"} <= set(self.class_names)
            else None
        )
        self.verifier = self._make_verifier(verifier)
        # whether a verifier is wanted, recorded in the checkpoint: "auto" weights trained
        # before their pad had a line table get the verifier once a table is registered
        self._verify_wanted = verifier is not None
        self.verify_exact = check_flag("verify_exact", verify_exact)
        check_flag("contact_gate", contact_gate)
        # wanted, as for the verifier: weights of a pad neither recorded nor a preset run
        # without a gate, but their checkpoint keeps it wanted
        self._gate_wanted = bool(contact_gate)
        # the gate's pad and its noise σ_n [N] (the training sensor's white noise and
        # offset spread times the normal full scale: the default preset's, at the
        # white noise the weights were trained at); None: no gate
        self._trained = self._trained_pad_or_none()
        self._gate_pad = self._trained if contact_gate else None
        self._pad_seen: Any = None  # the last frame pad checked against the trained one
        self.contact_noise = (
            None
            if self._gate_pad is None
            else self.trained_faults().additive_std * self._gate_pad.normal_range
        )

    @property
    def trained_noise(self) -> float | None:
        """The white noise [full scale] the training frames were read with when the
        weights record one (``training["data"]["noise_fs"]``, ``train detector
        --noise``), else None (the ``default`` preset's)."""
        data = self.training.get("data")
        noise = data.get("noise_fs") if isinstance(data, dict) else None
        if noise is None:
            return None
        try:
            return check_range("noise_fs", noise, 0.0, 1.0)
        except InputError as exc:
            raise CheckpointError(f"the detector's recorded noise is unreadable: {exc}") from exc

    def trained_faults(self):
        """The sensor model the weights were trained for: the ``default`` fault preset,
        at :attr:`trained_noise` when they record one. Its noise sets the no-contact
        gate and the verifier's weights."""
        from dataclasses import replace as _replace

        from tactile_grasp.sensor import get_faults

        faults, noise = get_faults("default"), self.trained_noise
        return faults if noise is None else _replace(faults, noise=noise)

    def _trained_pad_or_none(self):
        """The pad the checkpoint was trained on (:meth:`trained_pad`: a pad of one's
        own too, whose range sets the gate's noise), else None (the gate is off)."""
        try:
            return self.trained_pad()
        except CheckpointError:
            return None

    @property
    def contact_gate(self) -> bool:
        """Whether frames pass the no-contact gate before the network."""
        return self.contact_noise is not None

    def no_contact(self, frame: Any) -> str:
        """Why the no-contact gate keeps ``frame`` (a ``TactileFrame`` or its forces)
        from the network, or ``""`` when it lets it through (module docstring)."""
        return self._gate(self._forces(frame, batched=False))

    def _gate(self, forces: np.ndarray, index: int | None = None) -> str:
        if self.contact_noise is None:
            return ""
        where = "frame" if index is None else f"frames[{index}]"
        return no_contact_reason(forces, self.contact_noise, pad=self._gate_pad, where=where)

    def _make_verifier(self, verifier: Any) -> LineVerifier | None:
        if verifier is None or self._pair is None:
            return None
        if isinstance(verifier, LineVerifier):
            v = verifier
            if (v.pad.rows, v.pad.cols) != self.shape or abs(
                v.pad.pitch - float(self.pad["pitch_m"])
            ) > 1e-12:
                raise InputError(
                    "verifier", verifier, f"a LineVerifier for this detector's pad {self.pad}"
                )
            return v
        if verifier != "auto":
            raise InputError("verifier", verifier, "'auto', a LineVerifier or None")
        from tactile_grasp.exceptions import CheckpointError

        try:  # the pad trained on (a pad of one's own too), its table registered or shipped
            return LineVerifier(pad=self.trained_pad(), faults=self.trained_faults())
        except (CheckpointError, InputError, KeyError):
            return None  # no table for this pad: the network's class alone

    def _checked_grip(self, grip: Any, name: str = "grip") -> GripMean:
        """``grip`` as a :class:`~.grip.GripMean` of this detector's pad
        (:meth:`.grip.GripMean.of`: a ``GripMean`` or an estimator's grip reference),
        or InputError naming the argument ``name``."""
        g = GripMean.of(grip, name)
        want = (self.pad["rows"], self.pad["cols"], 3)
        if g.forces.shape != want:
            raise InputError(name, g.forces.shape, f"a grip of this pad {want}")
        return g

    def _grip_call(self, grip: GripMean):
        """The verifier's hex/Torx call on a checked grip's tared mean: its weights
        take the mean's noise and a key end on the pad is fitted (module docstring)."""
        v = self.verifier.with_noise(grip.noise_std)
        return v.hex_torx(grip.forces, ends=True, exact=True)

    def _frame_call(self, forces: np.ndarray):
        """The verifier's hex/Torx call on one frame (no grip): the table fit, or with
        ``verify_exact`` the held-key refit (module docstring)."""
        return self.verifier.hex_torx(forces, exact=self.verify_exact, held=self.verify_exact)

    def _verified(self, p: np.ndarray, forces: np.ndarray, grip: Any = None) -> np.ndarray:
        """The frame class distribution ``p`` (K,) after the verifier (module
        docstring), its ratio from the checked grip ``grip`` when given."""
        if self.verifier is None or self.verify_weight == 0.0:
            return p
        h, s = self._pair
        if int(p.argmax()) not in (h, s):
            return p
        m = p[h] + p[s]
        q0 = min(max(p[h] / m, 1e-9), 1.0 - 1e-9)
        if grip is not None:
            call = self._grip_call(grip)
        elif min(q0, 1.0 - q0) < VERIFY_SKIP:
            return p
        else:
            call = self._frame_call(forces)
        if not call.applies:
            return p
        z = math.log(q0 / (1.0 - q0)) + self.verify_weight * call.log_ratio
        q = 1.0 / (1.0 + math.exp(-min(max(z, -50.0), 50.0)))
        p = p.copy()
        p[h], p[s] = m * q, m * (1.0 - q)
        return p

    @property
    def config(self) -> ModelConfig:
        return self.model.config

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols) of the frames it accepts."""
        return (self.config.rows, self.config.cols)

    # --- inference ----------------------------------------------------------------
    def _forces(self, frames: Any, batched: bool) -> np.ndarray:
        name = "frames" if batched else "frame"
        forces = getattr(frames, "forces", frames)
        if forces is None:
            raise InputError(name, None, "a TactileFrame or a (rows, cols, 3) array of forces [N]")
        if batched and isinstance(forces, (list, tuple)):  # a list of frames or arrays
            if not forces:  # an empty batch, as an (0, rows, cols, 3) array
                return np.zeros((0, *self.shape, 3), dtype=np.float32)
            for i, f in enumerate(forces):
                self._check_frame_pad(f"frames[{i}]", f)
            forces = [getattr(f, "forces", f) for f in forces]
            want = f"({self.shape[0]}, {self.shape[1]}, 3) (the pad '{self.pad['name']}' this detector was trained for)"
            for i, f in enumerate(forces):  # name the frame that is no frame of this pad
                if f is None:
                    raise InputError(f"frames[{i}]", None, f"a TactileFrame or forces {want}")
                try:
                    shape = np.shape(f)
                except ValueError:  # ragged: as_array below says so
                    continue
                if shape != (*self.shape, 3):
                    raise ShapeError(f"frames[{i}]", shape, want)
        elif not batched:
            self._check_frame_pad(name, frames)
        try:
            arr = as_array(name, forces, allow_nan=True, dtype=np.float32)
        except NonFiniteError:
            if not batched:
                raise
            inf = np.isinf(np.asarray(forces, dtype=np.float32))  # name the frame
            i = int(np.argmax(inf.reshape(len(inf), -1).any(axis=1)))
            raise NonFiniteError(f"frames[{i}]", int(inf[i].sum()), inf[i].size, "inf") from None
        want = (*self.shape, 3)
        if batched:
            if arr.ndim != 4 or arr.shape[1:] != want:
                raise ShapeError("frames", arr.shape, f"(N, {want[0]}, {want[1]}, 3)")
        elif arr.shape != want:
            raise ShapeError(
                "frame",
                arr.shape,
                f"({want[0]}, {want[1]}, 3) (the pad '{self.pad['name']}' this detector "
                "was trained for)",
            )
        return arr

    def fits(self, pad: Any) -> bool:
        """Whether this detector was trained for frames of ``pad``'s geometry (a
        ``TactilePad``: the same rows, columns and pitch), the frames it accepts."""
        mine = self.pad
        return (int(pad.rows), int(pad.cols)) == (mine["rows"], mine["cols"]) and math.isclose(
            float(pad.pitch), float(mine["pitch_m"]), rel_tol=1e-6
        )

    def trained_pad(self):
        """The :class:`~tactile_grasp.sensor.TactilePad` these weights were trained on,
        to simulate frames of it (``eval detector``): the whole pad its training data
        recorded (``training["data"]["pad_properties"]``, written since pads of one's
        own could be trained for), else the preset of its name.

        Raises:
            CheckpointError: neither is known (older weights of a pad registered in
                another process): name the pad (``eval detector --pad FILE.json``).
        """
        from tactile_grasp.sensor.pad import TactilePad, known_pad

        data = self.training.get("data")
        props = data.get("pad_properties") if isinstance(data, dict) else None
        if props is not None:
            try:
                pad = TactilePad.from_dict(props, name="training['data']['pad_properties']")
            except InputError as exc:
                raise CheckpointError(f"the detector's recorded pad is unreadable: {exc}") from exc
        else:
            try:  # a preset, a registered pad or a hand file's pad file
                pad = known_pad(self.pad["name"])
            except InputError as exc:  # a pad file that changed since it was read
                raise CheckpointError(f"the detector's pad: {exc}") from exc
        if pad is None or not self.fits(pad):
            raise CheckpointError(
                f"the pad these weights were trained on, '{self.pad['name']}' "
                f"({self.pad['rows']}x{self.pad['cols']} at {self.pad['pitch_m'] * 1e3:g} mm), "
                "is neither recorded in them nor a preset of that geometry: name it "
                "(a TactilePad; on the command line --pad FILE.json)"
            )
        return pad

    def _check_frame_pad(self, name: str, frame: Any) -> None:
        """A :class:`TactileFrame` of another pad geometry than the one trained for (the
        same taxel count at another pitch reads other shapes: a 2 mm pad's hex key edge
        looked like a Torx lobe) is refused; plain arrays carry no pad and pass."""
        pad = getattr(frame, "pad", None)
        if pad is None or not hasattr(pad, "pitch"):
            return
        mine = self.pad
        if not self.fits(pad):
            raise InputError(
                f"{name}.pad",
                f"{pad.name} ({pad.rows}x{pad.cols} at {pad.pitch * 1e3:g} mm)",
                f"a frame of the pad this detector was trained for, '{mine['name']}' "
                f"({mine['rows']}x{mine['cols']} at {mine['pitch_m'] * 1e3:g} mm); "
                "train one for this pad (tactile-grasp train detector --pad FILE.json; for a "
                "pad registered "
                "in Python, tactile_grasp.perception.detector.train.train_detector)",
            )
        if pad is not self._pad_seen:
            self._pad_seen = pad
            self._warn_other_pad(name, pad)

    def _warn_other_pad(self, name: str, pad: Any) -> None:
        """Warn (once a pad) when a frame's pad has the trained geometry but another
        elastomer, layer or range: the network and its verifier table read the
        force distribution of the pad trained on (the shipped weights on a 16 x 16 pad
        of twice the modulus: mAP@0.5 0.89 instead of 0.97, ``eval detector --pad``)."""
        trained = self._trained
        if trained is None or not hasattr(pad, "to_dict"):
            return
        diff = trained.differences(pad, skip=("oversample",))
        if not diff or (pad.name, tuple(diff)) in _PADS_WARNED:
            return
        _PADS_WARNED.add((pad.name, tuple(diff)))
        warnings.warn(
            f"{name}.pad: '{pad.name}' has the geometry of the pad this detector was "
            f"trained on, '{trained.name}', but not its properties ({'; '.join(diff)}): "
            "its detections there are unmeasured (tactile-grasp eval detector --pad "
            "FILE.json measures them; train detector --pad FILE.json and train verifier "
            "--pad FILE.json make weights and a line table for it)",
            UserWarning,
            stacklevel=5,  # the caller of detect / detect_batch
        )

    def raw(self, forces: np.ndarray) -> np.ndarray:
        """Head output (N, S_r, S_c, 5B + K) of frames (N, rows, cols, 3) [N]."""
        x = torch.from_numpy(np.ascontiguousarray(forces))
        with torch.inference_mode():
            return _without_denormals(self._fast, x).numpy()

    def _net_one(self, forces: np.ndarray):
        """The network on one frame (rows, cols, 3): (cells, frame logits)."""
        return _without_denormals(self._single, forces)

    def _decode(
        self, raw: np.ndarray, forces: np.ndarray | None = None, grips: Sequence | None = None
    ) -> list[Detections]:
        """Detections of every frame of a raw head batch (N, S_r, S_c, 5B + 2K);
        ``forces`` (N, rows, cols, 3): the frames, for the verifier; ``grips``: a grip
        reference or None per frame (module docstring)."""
        cfg = self.config
        nb, k_n = cfg.boxes_per_cell, cfg.n_classes
        n, sr, sc, _ = raw.shape
        box = raw[..., : 5 * nb].reshape(n, sr, sc, nb, 5)
        conf = _sigmoid(box[..., 4])  # (N, S_r, S_c, B)
        logits = raw[..., 5 * nb : 5 * nb + k_n]
        e = np.exp(logits - logits.max(axis=-1, keepdims=True))
        probs = e / e.sum(axis=-1, keepdims=True)  # (N, S_r, S_c, K)
        if self.frame_class:
            # one object per frame: pool the cells' class probabilities, weighted by
            # their best objectness, with the frame head's, into one frame class
            w = conf.max(axis=-1)
            p = (w[..., None] * probs).sum(axis=(1, 2))
            p /= np.maximum(w.sum(axis=(1, 2)), 1e-12)[:, None]
            fl = raw[:, 0, 0, 5 * nb + k_n :]
            pf = np.exp(fl - fl.max(axis=-1, keepdims=True))
            p = 0.5 * (p + pf / pf.sum(axis=-1, keepdims=True))
            if forces is not None:
                for f in range(n):
                    p[f] = self._verified(p[f], forces[f], None if grips is None else grips[f])
            k = p.argmax(axis=-1)
            score = conf * p[np.arange(n), k][:, None, None, None]
            label = np.broadcast_to(k[:, None, None], (n, sr, sc))
            if self.alternatives:
                # the runner-up class of each frame and its probability over the best's
                p2 = p.copy()
                p2[np.arange(n), k] = -1.0
                k2 = p2.argmax(axis=-1)
                ratio2 = p2[np.arange(n), k2] / np.maximum(p[np.arange(n), k], 1e-12)
        else:
            score = conf * probs.max(axis=-1)[..., None]
            label = probs.argmax(axis=-1)
        keep = score >= self.min_score
        out = []
        for f in range(n):
            ii, jj, kk = np.nonzero(keep[f])
            if ii.size == 0:
                out.append(
                    Detections(
                        np.zeros((0, 4)), np.zeros(0), np.zeros(0, dtype=np.int64), self.class_names
                    )
                )
                continue
            sf = score[f, ii, jj, kk]
            if ii.size > _MAX_CANDIDATES:  # bound the NMS work: best candidates only
                top = np.argpartition(-sf, _MAX_CANDIDATES)[:_MAX_CANDIDATES]
                ii, jj, kk, sf = ii[top], jj[top], kk[top], sf[top]
            t = _sigmoid(box[f, ii, jj, kk, :4])
            cx = (jj + 2.0 * t[:, 0] - 0.5) * cfg.cell
            cy = (ii + 2.0 * t[:, 1] - 0.5) * cfg.cell
            w = (SIZE_GAIN * t[:, 2]) ** 2 * cfg.cols
            h = (SIZE_GAIN * t[:, 3]) ** 2 * cfg.rows
            boxes = np.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], axis=1)
            np.clip(boxes, 0.0, self._upper, out=boxes)
            lab = label[f, ii, jj].astype(np.int64)
            res = nms_core(boxes, sf, self.nms_method, self.nms_threshold, 0.5, self.min_score)
            idx = res.indices[: self.max_detections]
            kept_boxes, kept_scores, kept_lab = (
                boxes[idx],
                res.scores[: self.max_detections],
                lab[idx],
            )
            if self.alternatives and self.frame_class:
                alt = kept_scores * ratio2[f]
                ok = alt >= self.min_score
                kept_boxes = np.concatenate([kept_boxes, kept_boxes[ok]])
                kept_scores = np.concatenate([kept_scores, alt[ok]])
                kept_lab = np.concatenate([kept_lab, np.full(int(ok.sum()), k2[f], np.int64)])
            out.append(Detections(kept_boxes, kept_scores, kept_lab, self.class_names))
        return out

    def _decode_one(
        self,
        cells: np.ndarray,
        frame: np.ndarray,
        forces: np.ndarray | None = None,
        grip: Any = None,
    ) -> Detections:
        """:meth:`_decode` of one frame from :class:`~.single.SingleFrameNet` outputs:
        ``cells`` (S_r * S_c, 5B + K), the frame logits ``frame`` (K,) and the frame's
        ``forces`` (rows, cols, 3) and grip reference, for the verifier."""
        cfg = self.config
        nb, k_n = cfg.boxes_per_cell, cfg.n_classes
        box = cells[:, : 5 * nb].reshape(-1, nb, 5)
        conf = 1.0 / (1.0 + np.exp(-box[..., 4]))  # (S, B)
        logits = cells[:, 5 * nb : 5 * nb + k_n]
        e = np.exp(logits - logits.max(axis=1, keepdims=True))
        if self.frame_class:
            probs = e / e.sum(axis=1, keepdims=True)
            w = conf.max(axis=1)
            p = (w @ probs) / max(float(w.sum()), 1e-12)
            pf = np.exp(frame - frame.max())
            p = 0.5 * (p + pf / pf.sum())
            if forces is not None:
                p = self._verified(p, forces, grip)
            k = int(p.argmax())
            score = conf * p[k]
            label = None
        else:
            score = conf * (e.max(axis=1) / e.sum(axis=1))[:, None]
            label = e.argmax(axis=1)
        flat = np.flatnonzero(score >= self.min_score)
        if flat.size == 0:
            return self._empty
        sf = score.ravel()[flat]
        if flat.size > _MAX_CANDIDATES:  # bound the NMS work: best candidates only
            top = np.argpartition(-sf, _MAX_CANDIDATES)[:_MAX_CANDIDATES]
            flat, sf = flat[top], sf[top]
        cell, j = np.divmod(flat, nb)
        ii, jj = np.divmod(cell, cfg.grid[1])
        t = 1.0 / (1.0 + np.exp(-box[cell, j, :4]))
        half_w = 0.5 * cfg.cols * (SIZE_GAIN * t[:, 2]) ** 2
        half_h = 0.5 * cfg.rows * (SIZE_GAIN * t[:, 3]) ** 2
        cx = (jj + 2.0 * t[:, 0] - 0.5) * cfg.cell
        cy = (ii + 2.0 * t[:, 1] - 0.5) * cfg.cell
        boxes = np.stack([cx - half_w, cy - half_h, cx + half_w, cy + half_h], axis=1)
        np.clip(boxes, 0.0, self._upper, out=boxes)
        res = nms_core(boxes, sf, self.nms_method, self.nms_threshold, 0.5, self.min_score)
        idx = res.indices[: self.max_detections]
        if label is None:
            lab = np.full(idx.size, k, dtype=np.int64)
        else:
            lab = label[cell[idx]].astype(np.int64)
        return Detections(boxes[idx], res.scores[: self.max_detections], lab, self.class_names)

    def detect(self, frame: Any, *, grip: Any = None) -> Detections:
        """Detect contact regions in one frame.

        Runs the network as :class:`~.single.SingleFrameNet` (numpy and ``torch.mm``;
        the same outputs as :meth:`detect_batch` to float32 rounding, several times
        faster than the traced graph at batch 1).

        Args:
            frame: a ``TactileFrame`` or its (rows, cols, 3) forces ``(fx, fy, fn)`` [N]
                (NaN = invalid taxel).
            grip: the grasp's pre-lift grip, a :class:`~.grip.GripMean` or the pose
                estimator's grip reference (a :class:`tactile_grasp.estimation.Tare`
                from ``with_grip``): its mean decides a hex key against a Torx key
                (module docstring). None: the frame alone.
        """
        forces = self._forces(frame, batched=False)
        if grip is not None:
            grip = self._checked_grip(grip)  # before the gate can return
        why = self._gate(forces)
        if why:
            return replace(self._empty, reason=why)
        if self.alternatives:
            return self._decode(self.raw(forces[None]), forces[None], [grip])[0]
        cells, logits = self._net_one(forces)
        return self._decode_one(cells, logits, forces, grip)

    def detect_batch(self, frames: Any, *, grips: Sequence | None = None) -> list[Detections]:
        """Detect in a batch of frames (N, rows, cols, 3) [N]; one result per frame.

        Frames the no-contact gate keeps from the network get no boxes and their
        reason, as in :meth:`detect`; a tensile frame (a sign error) raises for the
        batch, naming ``frames[i]``. ``grips``: a grip reference or None per frame
        (:meth:`detect`)."""
        forces = self._forces(frames, batched=True)
        if grips is not None:
            grips = list(grips)
            if len(grips) != len(forces):
                raise InputError(
                    "grips", len(grips), f"one grip reference or None per frame ({len(forces)})"
                )
            grips = [
                None if g is None else self._checked_grip(g, f"grips[{i}]")
                for i, g in enumerate(grips)
            ]
        gated = [self._gate(f, i) for i, f in enumerate(forces)]
        out = [replace(self._empty, reason=why) if why else None for why in gated]
        # only the frames the gate passes go on (the verifier and a grip's refit, 40-55
        # ms, ran on the others too, their results thrown away)
        keep = [i for i, why in enumerate(gated) if not why]
        if keep:
            sub = forces if len(keep) == len(forces) else forces[keep]
            found = self._decode(
                self.raw(sub), sub, None if grips is None else [grips[i] for i in keep]
            )
            for i, d in zip(keep, found):
                out[i] = d
        return out

    # --- checkpoints --------------------------------------------------------------
    def state(self) -> dict:
        """The checkpoint dict (see the module docstring)."""
        return {
            "format": CHECKPOINT_FORMAT,
            "model_config": self.config.to_dict(),
            "class_names": list(self.class_names),
            "pad": dict(self.pad),
            "nms": {
                "method": self.nms_method,
                "threshold": self.nms_threshold,
                "min_score": self.min_score,
                "max_detections": self.max_detections,
                "frame_class": self.frame_class,
                "verify_weight": self.verify_weight,
                # wanted, not made: "auto" without a table yet is still "auto"
                "verify": self._verify_wanted,
                "verify_exact": self.verify_exact,
                "contact_gate": self._gate_wanted,
                "alternatives": self.alternatives,
            },
            "training": self.training,
            "state_dict": {k: v.detach().clone() for k, v in self.model.state_dict().items()},
        }

    def save(self, path) -> Path:
        """Write the checkpoint to ``path`` (whole or not at all: a stopped or
        full-disk write leaves no truncated checkpoint under the name); returns it."""
        from ..._io import write_atomically

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        state = self.state()
        return write_atomically(path, lambda tmp: torch.save(state, tmp))

    @classmethod
    def load(cls, path, *, pad: Any = None, class_names: Sequence[str] | None = None) -> Detector:
        """Load a checkpoint, optionally checking it against a pad and class list.

        Args:
            path: checkpoint file.
            pad: ``TactilePad``, preset name or pad record the caller will feed; a
                different geometry raises :class:`CheckpointError`.
            class_names: the class list the caller expects (same order), or ``None``.

        Raises:
            CheckpointError: unreadable file, wrong format, or a pad / class mismatch.
            InputError: ``path`` is no file path (a str or path-like).
        """
        if not isinstance(path, (str, Path)) and not hasattr(path, "__fspath__"):
            raise InputError("path", path, "a checkpoint file path (str or path-like)")
        path = Path(path)
        if path.is_file() and not zipfile.is_zipfile(path):  # e.g. a pad's JSON file
            # (torch's own message for it is many lines of weights_only advice)
            raise CheckpointError(
                f"cannot read detector checkpoint {path}: not a torch.save file of "
                "tactile_grasp.Detector.save (no zip archive)"
            )
        try:
            ck = torch.load(path, map_location="cpu", weights_only=True)
        except FileNotFoundError as exc:
            raise CheckpointError(f"detector checkpoint {path} does not exist") from exc
        except Exception as exc:  # torch raises many kinds here (a KeyError of a byte)
            first = (str(exc).strip().splitlines() or [""])[0]  # one line
            raise CheckpointError(
                f"cannot read detector checkpoint {path}: not a torch.save file of "
                f"tactile_grasp.Detector.save ({type(exc).__name__}: {first})"
            ) from exc
        if not isinstance(ck, dict) or ck.get("format") != CHECKPOINT_FORMAT:
            raise CheckpointError(
                f"{path} is not a tactile_grasp detector checkpoint (format "
                f"{ck.get('format') if isinstance(ck, dict) else type(ck).__name__!r}, "
                f"expected {CHECKPOINT_FORMAT!r})"
            )
        missing = [k for k in ("model_config", "class_names", "pad", "state_dict") if k not in ck]
        if missing:  # (a bare KeyError before)
            raise CheckpointError(
                f"checkpoint {path.name} is incomplete: no {', '.join(missing)} "
                "(Detector.save writes them all)"
            )
        try:  # the pad record's fields that the checks below read
            want = "a pad record {'name', 'rows', 'cols', 'pitch_m'} (Detector.save writes it)"
            if not isinstance(ck["pad"], dict):
                raise InputError("pad", ck["pad"], want)
            pad_record(ck["pad"])
            if "name" not in ck["pad"]:  # read by the gate's pad and the messages
                # (pad_record's name is optional: a bare KeyError 'name' before)
                raise InputError("pad", ck["pad"], f"{want} (missing name)")
        except InputError as exc:
            raise CheckpointError(f"checkpoint {path.name} is inconsistent: {exc}") from exc
        names = tuple(ck["class_names"])
        if class_names is not None and tuple(class_names) != names:
            raise CheckpointError(
                f"checkpoint {path.name} was trained for the classes {list(names)}, "
                f"not {list(class_names)}"
            )
        if pad is not None:
            want = pad_record(pad)
            have = ck["pad"]
            same = (
                int(want["rows"]) == have["rows"]
                and int(want["cols"]) == have["cols"]
                and abs(float(want["pitch_m"]) - have["pitch_m"]) <= 1e-9
            )
            if not same:
                raise CheckpointError(
                    f"checkpoint {path.name} was trained for the pad '{have['name']}' "
                    f"({have['rows']}x{have['cols']} taxels at {have['pitch_m'] * 1e3:g} mm), "
                    f"not '{want.get('name', '?')}' ({want['rows']}x{want['cols']} at "
                    f"{float(want['pitch_m']) * 1e3:g} mm): train weights for that pad "
                    "(`tactile-grasp train detector --pad NAME|FILE.json`, FILE.json its "
                    "TactilePad.to_dict(); or render a dataset for it, `tactile-grasp "
                    f"dataset --pad {want.get('name', 'NAME')} --out DIR`, and train on it, "
                    "`--data DIR`; in Python, "
                    "tactile_grasp.perception.detector.train.train_detector)"
                )
        try:
            # the layers' random initial weights are overwritten at once: drawn from a
            # forked generator, so loading leaves the caller's torch RNG as it was
            with torch.random.fork_rng(devices=[]):
                model = TactileYOLO(ModelConfig(**ck["model_config"]))
            model.load_state_dict(ck["state_dict"])
        except (TypeError, RuntimeError, KeyError) as exc:
            raise CheckpointError(
                f"checkpoint {path.name} does not fit the network: {exc}"
            ) from exc
        n = ck.get("nms", {})
        try:  # the checkpoint's own records must agree with its network
            return cls(
                model,
                names,
                ck["pad"],
                nms_method=n.get("method", "linear"),
                nms_threshold=n.get("threshold", 0.5),
                min_score=n.get("min_score", 0.05),
                max_detections=n.get("max_detections", 20),
                frame_class=n.get("frame_class", True),
                alternatives=n.get("alternatives", False),
                training=ck.get("training", {}),
                verify_weight=n.get("verify_weight", VERIFY_WEIGHT),
                verifier="auto" if n.get("verify", True) else None,
                contact_gate=bool(n.get("contact_gate", True)),
                verify_exact=bool(n.get("verify_exact", False)),
            )
        except InputError as exc:
            raise CheckpointError(f"checkpoint {path.name} is inconsistent: {exc}") from exc

    @classmethod
    def pretrained(
        cls,
        variant: str = "default",
        *,
        pad: Any = None,
        class_names: Sequence[str] | None = None,
    ) -> Detector:
        """Shipped weights (``PRETRAINED``: ``"default"``,
        ``tactile_grasp/data/detector_default.pt``, or ``"robust"``), checked as in
        :meth:`load`."""
        check_name("variant", variant, PRETRAINED)
        return cls.load(PRETRAINED[variant], pad=pad, class_names=class_names)

    def with_verifier(self, verifier: LineVerifier | LineTable | None) -> Detector:
        """A detector sharing this network with another hex/Torx verifier: a
        :class:`~.verify.LineVerifier` of this detector's pad geometry, a
        :class:`~.verify.LineTable` (the table of a pad of one's own: its verifier for
        the pad the table records, with the noise these weights were trained at), or
        None for the network's class alone. :meth:`with_nms` ``(verify=True)`` keeps
        the one it has.

        Raises:
            InputError: a verifier of another pad geometry, or neither of those.
            CheckpointError: a table that records no pad of its own and names no preset.
        """
        if isinstance(verifier, LineTable):
            verifier = LineVerifier(
                table=verifier, pad=verifier.pad_model(), faults=self.trained_faults()
            )
        if verifier is not None and not isinstance(verifier, LineVerifier):
            raise InputError("verifier", verifier, "a LineVerifier, a LineTable or None")
        other = object.__new__(Detector)
        other.__dict__.update(self.__dict__)
        other.verifier = self._make_verifier(verifier)
        other._verify_wanted = verifier is not None
        return other

    def with_nms(
        self,
        method: str | None = None,
        threshold: float | None = None,
        *,
        frame_class: bool | None = None,
        alternatives: bool | None = None,
        verify: bool | None = None,
        verify_exact: bool | None = None,
    ) -> Detector:
        """A detector sharing this network with another NMS (or class pooling) setting;
        ``verify=False`` drops the verifier, ``True`` keeps (or makes) the shipped one
        (none when this detector has no hex and Torx classes or the table is for
        another pad); ``verify_exact`` sets the exact single-frame refit. ``method``
        None keeps this detector's NMS (``with_nms(verify_exact=True)``)."""
        other = object.__new__(Detector)
        other.__dict__.update(self.__dict__)
        if verify is not None:
            verify = check_flag("verify", verify)
            other.verifier = (self.verifier or self._make_verifier("auto")) if verify else None
            other._verify_wanted = verify
        if frame_class is not None:
            other.frame_class = check_flag("frame_class", frame_class)
        if alternatives is not None:
            other.alternatives = check_flag("alternatives", alternatives)
        if verify_exact is not None:
            other.verify_exact = check_flag("verify_exact", verify_exact)
        if method is not None:
            other.nms_method = check_name("method", method, NMS_METHODS)
        # the threshold must suit the method (a hard NMS's 0.2 is no soft-NMS N_t)
        if threshold is not None:
            other.nms_threshold = check_nms_threshold("threshold", other.nms_method, threshold)
        elif method is not None:
            try:
                check_nms_threshold("threshold", other.nms_method, other.nms_threshold)
            except InputError:
                raise InputError(
                    "threshold",
                    f"<none given: this detector's {other.nms_threshold:g} of {self.nms_method} NMS>",
                    f"a threshold for {other.nms_method} NMS: with_nms({other.nms_method!r}, "
                    "threshold=...)",
                ) from None
        return other
