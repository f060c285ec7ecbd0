"""Detection metrics: IoU, P/R/F1 at a score threshold, PR curves, COCO-style AP and mAP.

Boxes are ``(x1, y1, x2, y2)`` in continuous taxel coordinates [taxel] (CONTRIBUTING.md);
the COCO export writes ``[x1, y1, x2 - x1, y2 - y1]`` [taxel] and ``area = w h``
[taxel^2].

Definitions (paper Eqs. 12, 16, 17; COCO evaluation protocol):

* IoU of two boxes = intersection area / union area (continuous convention, Eq. 12
  without the +1, which is the same for integer boxes written inclusively).
* Matching, per frame and class: detections by decreasing score; each takes the
  unmatched ground-truth box with the highest IoU ``>= t`` (exactly pycocotools'
  ``evaluateImg`` rule, no crowd boxes, area range "all", at most ``max_dets``
  detections per frame and class).
* Precision = TP / (TP + FP), recall = TP / (TP + FN), F1 = their harmonic mean, for
  the detections with score ``>= score_threshold`` at IoU ``>= 0.5``.
* AP per class and IoU threshold: detections of all frames sorted by decreasing score
  (stable merge sort, frames in order), precision made monotone from the right and
  sampled at the 101 recall points 0, 0.01, ..., 1 (first point with recall >= r;
  precision 0 beyond the highest recall). mAP@0.5 is the mean over classes that have
  ground truth; mAP@[.5:.95] is also averaged over the ten IoU thresholds 0.50:0.05:0.95.
  These reproduce ``pycocotools.cocoeval.COCOeval`` (tests compare the two).
* Confusion, class-agnostic: each detection with score ``>= score_threshold`` is
  matched (best IoU ``>= 0.5``, greedy by score) to any unmatched ground-truth box;
  the matrix counts (true class, predicted class), with a last "background" row
  (unmatched detections) and column (missed ground truth).

Reference: Lin et al., "Microsoft COCO: Common Objects in Context", ECCV 2014, and the
pycocotools implementation (cocoeval.py).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tactile_grasp._checks import as_array, check_flag, check_int, check_range, check_seed
from tactile_grasp.exceptions import InputError, ShapeError

from .._bootstrap import percentile_interval
from .nms import box_iou

__all__ = [
    "BoxSet",
    "PRF1",
    "PRCurve",
    "APResult",
    "DetectionMetrics",
    "IOU_THRESHOLDS",
    "RECALL_POINTS",
    "box_iou",
    "precision_recall_f1",
    "pr_curves",
    "average_precision",
    "confusion_matrix",
    "frame_confusion_matrices",
    "evaluate_detections",
    "bootstrap_intervals",
    "to_coco",
    "write_coco",
]

#: COCO IoU thresholds 0.50:0.05:0.95.
IOU_THRESHOLDS = np.linspace(0.5, 0.95, int(np.round((0.95 - 0.5) / 0.05)) + 1)
#: COCO's 101 recall points 0:0.01:1.
RECALL_POINTS = np.linspace(0.0, 1.0, int(np.round((1.0 - 0.0) / 0.01)) + 1)
#: detections kept per frame and class, as COCO's maxDets.
COCO_MAX_DETS = 100


@dataclass(frozen=True)
class BoxSet:
    """Boxes of one frame: ground truth (``scores=None``) or detections.

    Attributes:
        boxes: (k, 4) ``(x1, y1, x2, y2)`` [taxel].
        labels: (k,) integer class ids (indices into the class-name list).
        scores: (k,) confidences [dimensionless], or ``None`` for ground truth.
    """

    boxes: np.ndarray
    labels: np.ndarray
    scores: np.ndarray | None = None

    def __post_init__(self):
        b = as_array("boxes", self.boxes, dtype=float)
        if b.size == 0:
            b = b.reshape(0, 4)
        if b.ndim != 2 or b.shape[1] != 4:
            raise ShapeError("boxes", b.shape, "(k, 4)")
        flipped = (b[:, 2] < b[:, 0]) | (b[:, 3] < b[:, 1])
        if flipped.any():
            k = int(np.argmax(flipped))
            raise InputError(
                f"boxes[{k}]", b[k].tolist(), "(x1, y1, x2, y2) with x2 >= x1, y2 >= y1"
            )
        lab = np.asarray(self.labels)
        if lab.size == 0:
            lab = lab.reshape(0)
        if lab.shape != (b.shape[0],) or (lab.size and lab.dtype.kind not in "iu"):
            raise InputError("labels", self.labels, f"({b.shape[0]},) integer class ids")
        if lab.size and lab.min() < 0:
            raise InputError("labels", lab.tolist(), "class ids >= 0")
        object.__setattr__(self, "boxes", b)
        object.__setattr__(self, "labels", lab.astype(np.int64))
        if self.scores is not None:
            s = as_array("scores", self.scores, dtype=float)
            if s.size == 0:
                s = s.reshape(0)
            if s.shape != (b.shape[0],):
                raise ShapeError("scores", s.shape, f"({b.shape[0]},)")
            if s.size and not (s.min() >= 0.0 and s.max() <= 1.0):
                raise InputError("scores", s.tolist(), "confidences in [0, 1]")
            object.__setattr__(self, "scores", s)

    def __len__(self) -> int:
        return int(self.boxes.shape[0])

    def above(self, score_threshold: float) -> BoxSet:
        """The detections with score ``>= score_threshold``."""
        if self.scores is None:
            return self
        m = self.scores >= score_threshold
        return BoxSet(self.boxes[m], self.labels[m], self.scores[m])


@dataclass(frozen=True)
class PRF1:
    """Precision, recall and F1 at one score and IoU threshold (counts included)."""

    precision: float
    recall: float
    f1: float
    tp: int
    fp: int
    fn: int


@dataclass(frozen=True)
class PRCurve:
    """Raw precision-recall curve of one class at one IoU threshold.

    Attributes:
        class_name: the class.
        iou_threshold: IoU needed for a true positive [dimensionless].
        scores: (d,) detection scores, decreasing [dimensionless].
        precision: (d,) precision after each detection (not interpolated).
        recall: (d,) recall after each detection.
        interpolated: (101,) monotone precision at :data:`RECALL_POINTS` (COCO).
        ap: the mean of ``interpolated`` (-1 when the class has no ground truth).
    """

    class_name: str
    iou_threshold: float
    scores: np.ndarray
    precision: np.ndarray
    recall: np.ndarray
    interpolated: np.ndarray
    ap: float


@dataclass(frozen=True)
class APResult:
    """COCO-style average precision.

    Attributes:
        class_names: the K class names.
        iou_thresholds: (T,) IoU thresholds [dimensionless].
        ap: (T, K) AP per IoU threshold and class; -1 for classes without ground truth.
        precision: (T, 101, K) interpolated precision at :data:`RECALL_POINTS`
            (COCO's ``eval['precision'][:, :, :, 0, -1]``).
        max_recall: (T, K) recall reached with all detections (-1 without ground truth).
        map50: mean AP at IoU 0.5 over the classes with ground truth.
        map50_95: mean AP over the IoU thresholds and classes with ground truth.
    """

    class_names: tuple[str, ...]
    iou_thresholds: np.ndarray
    ap: np.ndarray
    precision: np.ndarray
    max_recall: np.ndarray
    map50: float
    map50_95: float

    def per_class(self) -> dict[str, dict[str, float]]:
        """``{name: {"ap50", "ap50_95"}}`` for the classes with ground truth; ``ap50`` is
        NaN when 0.5 is not among the IoU thresholds (as ``map50``), and ``ap50_95`` is
        the mean over the thresholds given (COCO's ten by default)."""
        out = {}
        i50 = np.flatnonzero(np.isclose(self.iou_thresholds, 0.5))
        for k, name in enumerate(self.class_names):
            col = self.ap[:, k]
            if col[0] < 0:
                continue
            ap50 = float(col[i50[0]]) if i50.size else float("nan")
            out[name] = {"ap50": ap50, "ap50_95": float(np.mean(col))}
        return out


@dataclass(frozen=True)
class DetectionMetrics:
    """Everything ``eval detector`` reports.

    Attributes:
        map50, map50_95: COCO mAP@0.5 and mAP@[.5:.95] [dimensionless].
        precision, recall, f1: at ``score_threshold`` and IoU 0.5 (class-aware).
        score_threshold: the score threshold used [dimensionless].
        per_class: ``{name: {"ap50", "ap50_95", "precision", "recall", "n_gt"}}``.
        confusion: ``{"labels": [...names, "background"], "matrix": (K+1)x(K+1)}``
            (rows: truth, columns: prediction).
        ap: the full :class:`APResult`.
    """

    map50: float
    map50_95: float
    precision: float
    recall: float
    f1: float
    score_threshold: float
    per_class: dict
    confusion: dict
    ap: APResult = field(repr=False)

    def as_dict(self) -> dict:
        """JSON-ready summary (no arrays)."""
        return {
            "map50": self.map50,
            "map50_95": self.map50_95,
            "precision": self.precision,
            "recall": self.recall,
            "f1": self.f1,
            "score_threshold": self.score_threshold,
            "per_class": self.per_class,
            "confusion": self.confusion,
        }


def _check_pairs(
    truths: Sequence[BoxSet], detections: Sequence[BoxSet], n_classes: int | None = None
) -> None:
    if len(truths) != len(detections):
        raise InputError(
            "detections",
            f"<{len(detections)} frames>",
            f"one BoxSet per ground-truth frame ({len(truths)})",
        )
    for i, d in enumerate(detections):
        if d.scores is None:
            raise InputError(f"detections[{i}].scores", None, "detection scores")
    if n_classes is not None:
        _check_labels("truths", truths, n_classes)
        _check_labels("detections", detections, n_classes)


def _check_labels(name: str, sets: Sequence[BoxSet], n_classes: int) -> None:
    """Every label of ``sets`` a class id in [0, n_classes) (one outside was counted as
    background or dropped)."""
    for i, b in enumerate(sets):
        if len(b) and int(b.labels.max()) >= n_classes:
            raise InputError(
                f"{name}[{i}].labels",
                b.labels.tolist(),
                f"class ids in [0, {n_classes}) ({n_classes} class names)",
            )


def _check_max_dets(max_dets) -> int:
    return check_int("max_dets", max_dets, 1, "detections kept per frame and class")


def _match(gt_boxes: np.ndarray, det_boxes: np.ndarray, thresholds: np.ndarray) -> np.ndarray:
    """COCO greedy matching of score-sorted detections; (T, D) matched gt index or -1."""
    t_n = thresholds.size
    d_n = det_boxes.shape[0]
    out = -np.ones((t_n, d_n), dtype=np.int64)
    if d_n == 0 or gt_boxes.shape[0] == 0:
        return out
    ious = box_iou(det_boxes, gt_boxes)
    for ti, t in enumerate(thresholds):
        taken = np.zeros(gt_boxes.shape[0], dtype=bool)
        for di in range(d_n):
            best = min(t, 1 - 1e-10)
            m = -1
            for gi in range(gt_boxes.shape[0]):
                if taken[gi] or ious[di, gi] < best:
                    continue
                best = ious[di, gi]
                m = gi
            if m >= 0:
                taken[m] = True
                out[ti, di] = m
    return out


def _per_class_frame(truth: BoxSet, det: BoxSet, k: int, max_dets: int):
    g = truth.boxes[truth.labels == k]
    sel = np.flatnonzero(det.labels == k)
    order = sel[np.argsort(-det.scores[sel], kind="mergesort")][:max_dets]
    return g, det.boxes[order], det.scores[order]


def _accumulate(scores_list, matched_list, n_gt, thresholds):
    """COCO accumulate for one class: (interp (T,101), max_recall (T,), raw curves)."""
    t_n = thresholds.size
    interp = -np.ones((t_n, RECALL_POINTS.size))
    max_rec = -np.ones(t_n)
    raw = [None] * t_n
    if n_gt == 0:
        return interp, max_rec, raw
    scores = np.concatenate(scores_list) if scores_list else np.zeros(0)
    matched = (
        np.concatenate(matched_list, axis=1) if matched_list else np.zeros((t_n, 0), dtype=bool)
    )
    order = np.argsort(-scores, kind="mergesort")
    scores = scores[order]
    matched = matched[:, order]
    for ti in range(t_n):
        tp = np.cumsum(matched[ti]).astype(float)
        fp = np.cumsum(~matched[ti]).astype(float)
        rc = tp / n_gt
        pr = tp / (fp + tp + np.spacing(1))
        max_rec[ti] = rc[-1] if rc.size else 0.0
        raw[ti] = (scores, pr.copy(), rc)
        interp[ti] = _interp101(pr, rc)
    return interp, max_rec, raw


def _interp101(pr: np.ndarray, rc: np.ndarray) -> np.ndarray:
    """COCO's 101-point interpolated precision of a score-sorted curve ``(pr, rc)``."""
    q = np.zeros(RECALL_POINTS.size)
    if pr.size:
        mono = np.maximum.accumulate(pr[::-1])[::-1]
        inds = np.searchsorted(rc, RECALL_POINTS, side="left")
        ok = inds < mono.size
        q[ok] = mono[inds[ok]]
    return q


def _prf(tp: float, fp: float, n_gt: float) -> tuple[float, float, float]:
    """Precision, recall and F1 of the counts (0 where undefined)."""
    precision = tp / (tp + fp) if tp + fp else 0.0
    recall = tp / n_gt if n_gt else 0.0
    f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
    return float(precision), float(recall), float(f1)


def _ap_core(truths, detections, n_classes, thresholds, max_dets):
    t_n = thresholds.size
    precision = -np.ones((t_n, RECALL_POINTS.size, n_classes))
    max_recall = -np.ones((t_n, n_classes))
    raws = []
    for k in range(n_classes):
        scores_list, matched_list, n_gt = [], [], 0
        for truth, det in zip(truths, detections):
            g, d, s = _per_class_frame(truth, det, k, max_dets)
            n_gt += g.shape[0]
            if d.shape[0]:
                scores_list.append(s)
                matched_list.append(_match(g, d, thresholds) >= 0)
        interp, mr, raw = _accumulate(scores_list, matched_list, n_gt, thresholds)
        precision[:, :, k] = interp
        max_recall[:, k] = mr
        raws.append(raw)
    return precision, max_recall, raws


def _class_names(class_names: Sequence[str]) -> tuple[str, ...]:
    names = tuple(str(c) for c in class_names)
    if not names:
        raise InputError("class_names", class_names, "at least one class name")
    if len(set(names)) != len(names):  # per_class would merge them into one entry
        twice = sorted({n for n in names if names.count(n) > 1})
        raise InputError("class_names", class_names, f"distinct names ({twice} twice)")
    return names


def average_precision(
    truths: Sequence[BoxSet],
    detections: Sequence[BoxSet],
    class_names: Sequence[str],
    *,
    iou_thresholds=None,
    max_dets: int = COCO_MAX_DETS,
) -> APResult:
    """COCO-style AP per class and IoU threshold, mAP@0.5 and mAP@[.5:.95].

    Args:
        truths: one :class:`BoxSet` (no scores) per frame.
        detections: one :class:`BoxSet` with scores per frame, same order.
        class_names: names of the label ids 0..K-1.
        iou_thresholds: (T,) IoU thresholds [dimensionless]; default
            :data:`IOU_THRESHOLDS` (must contain 0.5 for ``map50``).
        max_dets: detections kept per frame and class (by score), as COCO's maxDets.

    Returns:
        :class:`APResult`.
    """
    names = _class_names(class_names)
    _check_pairs(truths, detections, len(names))
    thr = IOU_THRESHOLDS if iou_thresholds is None else as_array("iou_thresholds", iou_thresholds)
    thr = np.atleast_1d(thr).astype(float)
    if thr.size == 0:
        raise InputError("iou_thresholds", [], "at least one IoU threshold")
    for t in thr:
        check_range("iou_thresholds", t, 0.0, 1.0)
    max_dets = _check_max_dets(max_dets)
    precision, max_recall, _ = _ap_core(truths, detections, len(names), thr, max_dets)
    ap = np.where(precision[:, 0, :] < 0, -1.0, precision.mean(axis=1))
    valid = ap[0] >= 0
    i50 = np.flatnonzero(np.isclose(thr, 0.5))
    map50 = float(np.mean(ap[i50[0], valid])) if (valid.any() and i50.size) else float("nan")
    map_all = float(np.mean(ap[:, valid])) if valid.any() else float("nan")
    return APResult(names, thr, ap, precision, max_recall, map50, map_all)


def pr_curves(
    truths: Sequence[BoxSet],
    detections: Sequence[BoxSet],
    class_names: Sequence[str],
    *,
    iou_threshold: float = 0.5,
    max_dets: int = COCO_MAX_DETS,
) -> list[PRCurve]:
    """Per-class precision-recall curves at one IoU threshold (classes with ground truth).

    Args:
        truths, detections: as in :func:`average_precision`.
        class_names: names of the label ids.
        iou_threshold: IoU needed for a true positive [dimensionless].
        max_dets: detections kept per frame and class.
    """
    names = _class_names(class_names)
    _check_pairs(truths, detections, len(names))
    thr = np.array([check_range("iou_threshold", iou_threshold, 0.0, 1.0)])
    precision, _, raws = _ap_core(truths, detections, len(names), thr, _check_max_dets(max_dets))
    out = []
    for k, name in enumerate(names):
        if raws[k][0] is None:
            continue
        s, p, r = raws[k][0]
        out.append(
            PRCurve(
                name, float(thr[0]), s, p, r, precision[0, :, k], float(precision[0, :, k].mean())
            )
        )
    return out


def precision_recall_f1(
    truths: Sequence[BoxSet],
    detections: Sequence[BoxSet],
    *,
    score_threshold: float = 0.5,
    iou_threshold: float = 0.5,
    class_aware: bool = True,
) -> PRF1:
    """Precision, recall and F1 of the detections with score ``>= score_threshold``.

    Args:
        truths, detections: one :class:`BoxSet` per frame.
        score_threshold: detections below it are ignored [dimensionless].
        iou_threshold: IoU needed for a true positive [dimensionless].
        class_aware: a detection must also have the right class to be a TP.
    """
    _check_pairs(truths, detections)
    class_aware = check_flag("class_aware", class_aware)
    s_thr = check_range("score_threshold", score_threshold, 0.0, 1.0)
    thr = np.array([check_range("iou_threshold", iou_threshold, 0.0, 1.0)])
    tp = fp = n_gt = 0
    for truth, det in zip(truths, detections):
        det = det.above(s_thr)
        n_gt += len(truth)
        groups = np.unique(np.concatenate([truth.labels, det.labels])) if class_aware else [None]
        for k in groups:
            gm = truth.labels == k if k is not None else np.ones(len(truth), bool)
            dm = np.flatnonzero(det.labels == k) if k is not None else np.arange(len(det))
            dm = dm[np.argsort(-det.scores[dm], kind="mergesort")]
            m = _match(truth.boxes[gm], det.boxes[dm], thr)[0]
            tp += int(np.count_nonzero(m >= 0))
            fp += int(np.count_nonzero(m < 0))
    fn = n_gt - tp
    return PRF1(*_prf(tp, fp, n_gt), tp, fp, fn)


def confusion_matrix(
    truths: Sequence[BoxSet],
    detections: Sequence[BoxSet],
    n_classes: int,
    *,
    score_threshold: float = 0.5,
    iou_threshold: float = 0.5,
) -> np.ndarray:
    """(K+1, K+1) counts: rows true class (+ background), columns predicted (+ missed).

    Detections with score ``>= score_threshold`` are matched class-agnostically (greedy
    by score, best IoU ``>= iou_threshold``). Row K counts unmatched detections by
    predicted class; column K counts unmatched ground truth by true class.
    """
    n = check_int("n_classes", n_classes, 1)
    _check_pairs(truths, detections, n)
    s_thr = check_range("score_threshold", score_threshold, 0.0, 1.0)
    thr = np.array([check_range("iou_threshold", iou_threshold, 0.0, 1.0)])
    cm = np.zeros((n + 1, n + 1), dtype=np.int64)
    for truth, det in zip(truths, detections):
        det = det.above(s_thr)
        order = np.argsort(-det.scores, kind="mergesort")
        m = _match(truth.boxes, det.boxes[order], thr)[0]
        hit = np.zeros(len(truth), dtype=bool)
        for di, gi in zip(order, m):
            if gi >= 0:
                cm[truth.labels[gi], det.labels[di]] += 1
                hit[gi] = True
            else:
                cm[n, det.labels[di]] += 1
        for gi in np.flatnonzero(~hit):
            cm[truth.labels[gi], n] += 1
    return cm


def evaluate_detections(
    truths: Sequence[BoxSet],
    detections: Sequence[BoxSet],
    class_names: Sequence[str],
    *,
    score_threshold: float = 0.5,
    iou_threshold: float = 0.5,
) -> DetectionMetrics:
    """mAP (COCO), P/R/F1 at ``score_threshold``, per-class figures and the confusion.

    Args:
        truths, detections: one :class:`BoxSet` per frame.
        class_names: names of the label ids 0..K-1.
        score_threshold: for P/R/F1 and the confusion matrix [dimensionless].
        iou_threshold: IoU for P/R/F1 and the confusion [dimensionless].
    """
    names = _class_names(class_names)
    ap = average_precision(truths, detections, names)
    prf = precision_recall_f1(
        truths, detections, score_threshold=score_threshold, iou_threshold=iou_threshold
    )
    per = ap.per_class()
    for k, name in enumerate(names):
        if name not in per:
            continue
        t_k = [BoxSet(t.boxes[t.labels == k], t.labels[t.labels == k]) for t in truths]
        d_k = [
            BoxSet(d.boxes[d.labels == k], d.labels[d.labels == k], d.scores[d.labels == k])
            for d in detections
        ]
        p_k = precision_recall_f1(
            t_k, d_k, score_threshold=score_threshold, iou_threshold=iou_threshold
        )
        per[name].update(
            precision=p_k.precision, recall=p_k.recall, n_gt=int(sum(len(t) for t in t_k))
        )
    cm = confusion_matrix(
        truths,
        detections,
        len(names),
        score_threshold=score_threshold,
        iou_threshold=iou_threshold,
    )
    confusion = {"labels": [*names, "background"], "matrix": cm.tolist()}
    return DetectionMetrics(
        ap.map50,
        ap.map50_95,
        prf.precision,
        prf.recall,
        prf.f1,
        float(score_threshold),
        per,
        confusion,
        ap,
    )


#: frame resamples behind :func:`bootstrap_intervals` [-]
BOOTSTRAP_RESAMPLES = 500


def frame_confusion_matrices(
    truths: Sequence[BoxSet],
    detections: Sequence[BoxSet],
    n_classes: int,
    *,
    score_threshold: float = 0.5,
    iou_threshold: float = 0.5,
) -> np.ndarray:
    """(F, K+1, K+1) :func:`confusion_matrix` of each frame (matching is per frame, so
    they sum to the whole set's)."""
    out = np.zeros((len(truths), n_classes + 1, n_classes + 1))
    for f, (t, d) in enumerate(zip(truths, detections)):
        out[f] = confusion_matrix(
            [t], [d], n_classes, score_threshold=score_threshold, iou_threshold=iou_threshold
        )
    return out


class _FrameTable:
    """What each frame contributes to the figures, matched once (at one IoU, one score
    threshold), so that a resample of the frames only re-weights sums.

    Attributes: ``tp``, ``fp``, ``n_gt`` (F,) per-frame counts at the score threshold;
    ``cm`` (F, K+1, K+1) per-frame confusion matrices; per class ``k``: ``scores[k]``,
    ``matched[k]``, ``frame[k]`` of every detection (all scores, for AP) sorted as
    :func:`_accumulate` sorts them, and ``gt[k]`` (F,) its ground-truth counts.
    """

    def __init__(self, truths, detections, n_classes, score_threshold, iou_threshold):
        thr = np.array([iou_threshold])
        F = len(truths)
        self.n_frames = F
        self.tp = np.zeros(F)
        self.fp = np.zeros(F)
        self.n_gt = np.zeros(F)
        self.cm = frame_confusion_matrices(
            truths,
            detections,
            n_classes,
            score_threshold=score_threshold,
            iou_threshold=iou_threshold,
        )
        for f, (t, d) in enumerate(zip(truths, detections)):
            r = precision_recall_f1(
                [t], [d], score_threshold=score_threshold, iou_threshold=iou_threshold
            )
            self.tp[f], self.fp[f], self.n_gt[f] = r.tp, r.fp, len(t)
        self.scores, self.matched, self.frame, self.gt = [], [], [], []
        for k in range(n_classes):
            sc, ma, fr = [], [], []
            gt = np.zeros(F)
            for f, (t, d) in enumerate(zip(truths, detections)):
                g, b, s_ = _per_class_frame(t, d, k, COCO_MAX_DETS)
                gt[f] = g.shape[0]
                if b.shape[0]:
                    sc.append(s_)
                    ma.append(_match(g, b, thr)[0] >= 0)
                    fr.append(np.full(b.shape[0], f))
            sc_a = np.concatenate(sc) if sc else np.zeros(0)
            order = np.argsort(-sc_a, kind="mergesort")  # as _accumulate
            self.scores.append(sc_a[order])
            self.matched.append((np.concatenate(ma) if ma else np.zeros(0, bool))[order])
            self.frame.append((np.concatenate(fr) if fr else np.zeros(0, np.int64))[order])
            self.gt.append(gt)

    def figures(self, w: np.ndarray, names: Sequence[str]) -> dict:
        """mAP@0.5, P, R, F1 and the confusion matrix with frame weights ``w`` (F,)
        (each frame counted ``w[f]`` times; all ones: the figures of the sample)."""
        precision, recall, f1 = _prf(float(w @ self.tp), float(w @ self.fp), float(w @ self.n_gt))
        aps = []
        for k in range(len(self.scores)):
            n_k = float(w @ self.gt[k])
            if n_k == 0:
                continue  # the class is absent from this resample, as in average_precision
            wk = w[self.frame[k]]
            m = self.matched[k]
            tpc = np.cumsum(wk * m)
            fpc = np.cumsum(wk * ~m)
            aps.append(_interp101(tpc / (fpc + tpc + np.spacing(1)), tpc / n_k).mean())
        cm = np.tensordot(w, self.cm, axes=1)
        return {
            "map50": float(np.mean(aps)) if aps else float("nan"),
            "precision": precision,
            "recall": recall,
            "f1": f1,
            "confusion": {"labels": [*names, "background"], "matrix": cm.tolist()},
        }


def bootstrap_intervals(
    truths: Sequence[BoxSet],
    detections: Sequence[BoxSet],
    class_names: Sequence[str],
    *,
    score_threshold: float = 0.5,
    iou_threshold: float = 0.5,
    n_resamples: int = BOOTSTRAP_RESAMPLES,
    seed: int = 0,
    extra: dict | None = None,
) -> dict:
    """95 % frame-bootstrap intervals ``[lo, hi]`` of mAP@0.5, precision, recall and F1.

    The frames are resampled with replacement (a frame's boxes share its pose and noise,
    so they go together); each frame is matched once and a resample re-weights its
    counts and detections (:class:`_FrameTable`), so ``n_resamples`` cost about one
    AP computation each in sums. ``extra``: ``{name: f(confusion dict) -> float}``,
    figures of the confusion matrix to give intervals too (the hex/Torx confusion).
    The seed is fixed by default: the interval is a reproducible property of the sample.
    """
    names = _class_names(class_names)
    _check_pairs(truths, detections, len(names))
    n_resamples = check_int("n_resamples", n_resamples, 1)
    seed = check_seed("seed", seed)
    table = _FrameTable(truths, detections, len(names), score_threshold, iou_threshold)
    F = table.n_frames
    keys = ("map50", "precision", "recall", "f1", *(extra or {}))
    if F == 0:
        return {k: [float("nan"), float("nan")] for k in keys}
    rng = np.random.default_rng(seed)
    draws = {k: [] for k in keys}
    for _ in range(n_resamples):
        w = np.bincount(rng.integers(0, F, F), minlength=F).astype(float)
        fig = table.figures(w, names)
        for k in ("map50", "precision", "recall", "f1"):
            draws[k].append(fig[k])
        for k, fn in (extra or {}).items():
            draws[k].append(fn(fig["confusion"]))
    return {k: percentile_interval(v) for k, v in draws.items()}


def to_coco(
    truths: Sequence[BoxSet],
    detections: Sequence[BoxSet] | None,
    class_names: Sequence[str],
    image_shape: tuple[int, int],
) -> tuple[dict, list[dict]]:
    """COCO ground-truth dict and detection list (boxes ``[x, y, w, h]`` [taxel]).

    Args:
        truths: one ground-truth :class:`BoxSet` per frame (image ids 1..N).
        detections: one detection :class:`BoxSet` per frame, or ``None``.
        class_names: names of the label ids 0..K-1 (category ids 1..K).
        image_shape: ``(rows, cols)`` of the pad [taxel] (COCO height, width).

    Returns:
        ``(gt, dets)``: ``gt`` with ``images``, ``annotations``, ``categories``; ``dets``
        the COCO results list.
    """
    names = _class_names(class_names)
    if (
        np.ndim(image_shape) != 1
        or len(image_shape) != 2
        or not all(
            isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v > 0
            for v in image_shape
        )
    ):
        raise InputError("image_shape", image_shape, "(rows, cols), two positive integers [taxel]")
    rows, cols = (int(v) for v in image_shape)
    _check_labels("truths", truths, len(names))
    if detections is not None:
        _check_labels("detections", detections, len(names))
    images, anns, dets = [], [], []
    aid = 1
    for i, truth in enumerate(truths):
        images.append({"id": i + 1, "width": cols, "height": rows, "file_name": f"frame_{i:06d}"})
        for b, lab in zip(truth.boxes, truth.labels):
            w, h = float(b[2] - b[0]), float(b[3] - b[1])
            anns.append(
                {
                    "id": aid,
                    "image_id": i + 1,
                    "category_id": int(lab) + 1,
                    "bbox": [float(b[0]), float(b[1]), w, h],
                    "area": w * h,
                    "iscrowd": 0,
                }
            )
            aid += 1
    if detections is not None:
        _check_pairs(truths, detections)
        for i, det in enumerate(detections):
            for b, lab, s in zip(det.boxes, det.labels, det.scores):
                dets.append(
                    {
                        "image_id": i + 1,
                        "category_id": int(lab) + 1,
                        "bbox": [float(b[0]), float(b[1]), float(b[2] - b[0]), float(b[3] - b[1])],
                        "score": float(s),
                    }
                )
    cats = [{"id": k + 1, "name": n, "supercategory": "object"} for k, n in enumerate(names)]
    gt = {
        "info": {"description": "tactile_grasp detector evaluation", "units": "taxel"},
        "images": images,
        "annotations": anns,
        "categories": cats,
    }
    return gt, dets


def write_coco(
    directory,
    truths: Sequence[BoxSet],
    detections: Sequence[BoxSet],
    class_names: Sequence[str],
    image_shape: tuple[int, int],
) -> tuple[Path, Path]:
    """Write ``gt.json`` and ``detections.json`` into ``directory`` (created).

    Returns:
        the two paths.
    """
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    gt, dets = to_coco(truths, detections, class_names, image_shape)
    gt_path, det_path = d / "gt.json", d / "detections.json"
    from .._io import write_atomically

    # each file whole or not at all (a stopped or full-disk write left a truncated
    # JSON that a COCO tool reads as corrupt)
    write_atomically(gt_path, lambda tmp: tmp.write_text(json.dumps(gt)))
    write_atomically(det_path, lambda tmp: tmp.write_text(json.dumps(dets)))
    return gt_path, det_path
