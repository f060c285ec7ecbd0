"""Non-maximum suppression for tactile detections: hard, soft (linear, Gaussian), overlap count.

Boxes are ``(x1, y1, x2, y2)`` in continuous taxel coordinates (taxel ``(r, c)`` covers
``[c, c+1) x [r, r+1)``; see CONTRIBUTING.md), so a box's area is ``(x2-x1)(y2-y1)``
[taxel^2]. Scores are dimensionless confidences in [0, 1].

Variants
--------
* :func:`hard_nms` -- greedy NMS: keep the best box, delete every box whose IoU with it
  is ``>= iou_threshold``, repeat.
* :func:`soft_nms` with ``method="linear"`` -- paper Eq. 11 (Bodla et al. 2017): for the
  current best box ``M`` every remaining box ``b_i`` keeps ``s_i`` when
  ``IoU(M, b_i) < N_t`` and gets ``s_i (1 - IoU(M, b_i))`` otherwise; ``N_t`` in
  [0.3, 0.7]. With ``method="gaussian"``: ``s_i exp(-IoU^2 / sigma)`` for every box.
  Boxes whose decayed score falls below ``score_threshold`` are dropped.
* :func:`overlap_count_filter` -- paper Eqs. 12-14: boxes sorted by ascending score; a
  box ``p`` is discarded when the number of higher-scored boxes ``q > p`` with
  ``U(p, q) >= beta`` exceeds ``alpha``. The overlap ``U`` uses the paper's inclusive
  integer convention, ``area = (x2 - x1 + 1)(y2 - y1 + 1)``, on the inclusive box
  ``(cmin, rmin, cmax, rmax)``; the continuous box is converted with
  ``x2_incl = x2 - 1``, so integer boxes get exactly their continuous IoU.

Assumptions: box counts per frame are tiny (tens at most), so the greedy loops run in
numpy over an IoU matrix computed once (O(n^2) memory, n <= a few hundred). ``labels``
given -> suppression is done per class (boxes of different classes never suppress each
other); ``labels=None`` -> class-agnostic.

References: Bodla et al., "Soft-NMS -- Improving Object Detection With One Line of
Code", ICCV 2017; the paper, Eqs. 11-14.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tactile_grasp._checks import as_array, check_name, check_range
from tactile_grasp.exceptions import InputError, OutOfRangeError, ShapeError

__all__ = [
    "check_nms_threshold",
    "NMSResult",
    "NMS_METHODS",
    "box_iou",
    "box_iou_inclusive",
    "hard_nms",
    "soft_nms",
    "overlap_count_filter",
    "nms",
    "nms_core",
]

#: Names accepted by :func:`nms`.
NMS_METHODS = ("hard", "linear", "gaussian", "overlap_count", "none")


@dataclass(frozen=True)
class NMSResult:
    """Which boxes survive and with what score.

    Attributes:
        indices: (k,) int indices into the input arrays, by decreasing final score.
        scores: (k,) final scores (decayed ones for soft-NMS) [dimensionless].
    """

    indices: np.ndarray
    scores: np.ndarray

    def __len__(self) -> int:
        return int(self.indices.size)


def _check_boxes(name: str, boxes) -> np.ndarray:
    arr = as_array(name, boxes, dtype=float)
    if arr.ndim == 1 and arr.size == 0:
        arr = arr.reshape(0, 4)
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise ShapeError(name, arr.shape, "(N, 4)")
    if np.any(arr[:, 2] < arr[:, 0]) or np.any(arr[:, 3] < arr[:, 1]):
        raise InputError(name, "<boxes with x2 < x1 or y2 < y1>", "boxes (x1, y1, x2, y2)")
    return arr


def _check_scores(name: str, scores, n: int) -> np.ndarray:
    arr = as_array(name, scores, dtype=float)
    if arr.shape != (n,):
        raise ShapeError(name, arr.shape, f"({n},)")
    if n and not (arr.min() >= 0.0 and arr.max() <= 1.0):
        raise InputError(name, arr.tolist(), "confidences in [0, 1]")
    return arr


def _check_labels(labels, n: int) -> np.ndarray | None:
    if labels is None:
        return None
    arr = np.asarray(labels)
    if arr.shape != (n,):
        raise ShapeError("labels", arr.shape, f"({n},)")
    if n and arr.dtype.kind not in "iu":  # 0.5 or NaN labels suppressed nothing
        raise InputError("labels", arr.tolist(), "integer class ids")
    return arr


def check_nms_threshold(name: str, method: str, value) -> float:
    """``value`` as the detector's threshold for NMS ``method``: hard NMS's IoU in
    (0, 1] (at 0 a box deletes the disjoint ones, IoU 0 >= 0), linear soft-NMS's ``N_t``
    in [0.3, 0.7] (paper Eq. 11), the overlap-count ``beta`` in [0, 1], and anything in
    [0, 1] for ``"gaussian"`` (its decay is ``sigma``'s: :func:`nms_core` does not read
    the threshold) and ``"none"``."""
    if method == "hard":
        out = check_range(name, value, 0.0, 1.0)
        if out == 0.0:
            raise OutOfRangeError(name, value, "an IoU threshold in (0, 1] for hard NMS")
        return out
    if method == "linear":
        return check_range(name, value, 0.3, 0.7)
    return check_range(name, value, 0.0, 1.0)


def box_iou(a, b) -> np.ndarray:
    """IoU matrix of continuous boxes.

    Args:
        a: (n, 4) boxes ``(x1, y1, x2, y2)`` [taxel].
        b: (m, 4) boxes [taxel].

    Returns:
        (n, m) intersection over union [dimensionless]; 0 where the union is empty.
    """
    a = _check_boxes("a", a)
    b = _check_boxes("b", b)
    return _iou(a, b, 0.0)


def box_iou_inclusive(a, b) -> np.ndarray:
    """Paper Eqs. 12-14: IoU of inclusive integer boxes (``x2 - x1 + 1`` convention).

    Args:
        a: (n, 4) inclusive boxes ``(cmin, rmin, cmax, rmax)`` [taxel index].
        b: (m, 4) inclusive boxes [taxel index].

    Returns:
        (n, m) overlap ratio ``U = inter / (area_p + area_q - inter)`` [dimensionless].
    """
    a = _check_boxes("a", a)
    b = _check_boxes("b", b)
    return _iou(a, b, 1.0)


def _iou(a: np.ndarray, b: np.ndarray, plus: float) -> np.ndarray:
    iw = np.minimum(a[:, None, 2], b[None, :, 2]) - np.maximum(a[:, None, 0], b[None, :, 0])
    ih = np.minimum(a[:, None, 3], b[None, :, 3]) - np.maximum(a[:, None, 1], b[None, :, 1])
    inter = np.maximum(0.0, iw + plus) * np.maximum(0.0, ih + plus)
    area_a = (a[:, 2] - a[:, 0] + plus) * (a[:, 3] - a[:, 1] + plus)
    area_b = (b[:, 2] - b[:, 0] + plus) * (b[:, 3] - b[:, 1] + plus)
    union = area_a[:, None] + area_b[None, :] - inter
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(union > 0.0, inter / np.where(union > 0.0, union, 1.0), 0.0)
    return out


def _same_class(labels: np.ndarray | None, n: int) -> np.ndarray:
    if labels is None:
        return np.ones((n, n), dtype=bool)
    return labels[:, None] == labels[None, :]


def hard_nms(boxes, scores, iou_threshold: float = 0.5, labels=None) -> NMSResult:
    """Greedy hard NMS.

    Args:
        boxes: (n, 4) boxes ``(x1, y1, x2, y2)`` [taxel].
        scores: (n,) confidences [dimensionless].
        iou_threshold: a box whose IoU with a kept, higher-scored box is ``>=`` this is
            deleted [dimensionless, in (0, 1]].
        labels: optional (n,) class ids; suppression then acts within a class only.

    Returns:
        :class:`NMSResult` with the kept indices by decreasing score.
    """
    boxes = _check_boxes("boxes", boxes)
    n = boxes.shape[0]
    scores = _check_scores("scores", scores, n)
    labels = _check_labels(labels, n)
    thr = check_nms_threshold("iou_threshold", "hard", iou_threshold)
    if n == 0:
        return NMSResult(np.zeros(0, dtype=np.int64), np.zeros(0))
    order = np.argsort(-scores, kind="stable")
    suppress = (_iou(boxes, boxes, 0.0) >= thr) & _same_class(labels, n)
    alive = np.ones(n, dtype=bool)
    keep = []
    for i in order:
        if not alive[i]:
            continue
        keep.append(i)
        alive &= ~suppress[i]
    idx = np.asarray(keep, dtype=np.int64)
    return NMSResult(idx, scores[idx].copy())


def soft_nms(
    boxes,
    scores,
    method: str = "linear",
    *,
    nt: float = 0.5,
    sigma: float = 0.5,
    score_threshold: float = 1e-3,
    labels=None,
) -> NMSResult:
    """Soft-NMS: decay, rather than delete, the scores of overlapping boxes.

    Args:
        boxes: (n, 4) boxes ``(x1, y1, x2, y2)`` [taxel].
        scores: (n,) confidences [dimensionless].
        method: ``"linear"`` (paper Eq. 11) or ``"gaussian"``.
        nt: linear method's overlap threshold ``N_t`` [dimensionless, in [0.3, 0.7]].
        sigma: Gaussian method's width: decay ``exp(-IoU^2 / sigma)`` [dimensionless, > 0].
        score_threshold: boxes whose decayed score drops below this are removed
            [dimensionless, >= 0].
        labels: optional (n,) class ids; decay then acts within a class only.

    Returns:
        :class:`NMSResult`: surviving indices by decreasing final score and the decayed
        scores.
    """
    method = check_name("method", method, ("linear", "gaussian"))
    boxes = _check_boxes("boxes", boxes)
    n = boxes.shape[0]
    scores = _check_scores("scores", scores, n).copy()
    labels = _check_labels(labels, n)
    nt = check_range("nt", nt, 0.3, 0.7)
    sigma = check_range("sigma", sigma, 0.0, np.inf, inclusive=False)
    score_threshold = check_range("score_threshold", score_threshold, 0.0, 1.0)
    if n == 0:
        return NMSResult(np.zeros(0, dtype=np.int64), np.zeros(0))
    iou = _iou(boxes, boxes, 0.0)
    if labels is not None:
        iou = np.where(_same_class(labels, n), iou, 0.0)
    return _soft_core(iou, scores, method, nt, sigma, score_threshold)


def _soft_core(iou, scores, method, nt, sigma, score_threshold) -> NMSResult:
    """Soft-NMS loop on plain Python floats (fast for the few boxes of a frame)."""
    u = iou if isinstance(iou, list) else iou.tolist()
    s = [float(x) for x in scores]
    alive = [i for i in range(len(s)) if s[i] >= score_threshold]
    keep, kept = [], []
    linear = method == "linear"
    while alive:
        m = max(alive, key=s.__getitem__)
        keep.append(m)
        kept.append(s[m])
        alive.remove(m)
        row = u[m]
        nxt = []
        for i in alive:
            v = row[i]
            if linear:
                if v >= nt:
                    s[i] *= 1.0 - v
            else:
                s[i] *= math.exp(-v * v / sigma)
            if s[i] >= score_threshold:
                nxt.append(i)
        alive = nxt
    return NMSResult(np.asarray(keep, dtype=np.int64), np.asarray(kept, dtype=float))


def _hard_core(iou, scores, thr) -> NMSResult:
    order = np.argsort(-scores, kind="stable").tolist()
    u = iou if isinstance(iou, list) else iou.tolist()
    keep = []
    for i in order:
        if all(u[k][i] < thr for k in keep):
            keep.append(i)
    idx = np.asarray(keep, dtype=np.int64)
    return NMSResult(idx, scores[idx].copy())


def nms_core(
    boxes: np.ndarray,
    scores: np.ndarray,
    method: str,
    threshold: float,
    sigma: float = 0.5,
    score_threshold: float = 1e-3,
) -> NMSResult:
    """Class-agnostic hard / linear / Gaussian NMS without argument checks (hot loops).

    Same results as :func:`hard_nms` / :func:`soft_nms` for valid float arrays
    ``boxes`` (n, 4) [taxel] and ``scores`` (n,); ``method`` ``"hard"``, ``"linear"``,
    ``"gaussian"`` or ``"none"``; other methods go through :func:`nms`.
    """
    if boxes.shape[0] == 0:
        return NMSResult(np.zeros(0, dtype=np.int64), np.zeros(0))
    if boxes.shape[0] == 1:
        keep = scores >= score_threshold if method in ("linear", "gaussian") else scores == scores
        idx = np.flatnonzero(keep).astype(np.int64)
        return NMSResult(idx, scores[idx].copy())
    if method == "none":
        idx = np.argsort(-scores, kind="stable").astype(np.int64)
        return NMSResult(idx, scores[idx].copy())
    if method not in ("hard", "linear", "gaussian"):
        return nms(
            boxes,
            scores,
            method,
            iou_threshold=threshold,
            sigma=sigma,
            score_threshold=score_threshold,
        )
    if boxes.shape[0] <= _SMALL:
        iou = _iou_small(boxes.tolist())
    else:
        iou = _iou(boxes, boxes, 0.0)
    if method == "hard":
        return _hard_core(iou, scores, threshold)
    return _soft_core(iou, scores, method, threshold, sigma, score_threshold)


#: Box counts up to which :func:`nms_core` computes the IoU matrix in plain Python
#: (a dozen numpy calls cost more than the few pairs).
_SMALL = 8


def _iou_small(b: list) -> list:
    """IoU matrix (list of lists) of a few continuous boxes; same arithmetic as :func:`_iou`."""
    n = len(b)
    area = [(x2 - x1) * (y2 - y1) for x1, y1, x2, y2 in b]
    u = [[0.0] * n for _ in range(n)]
    for i in range(n):
        ax1, ay1, ax2, ay2 = b[i]
        row = u[i]
        for j in range(i, n):
            bx1, by1, bx2, by2 = b[j]
            iw = min(ax2, bx2) - max(ax1, bx1)
            ih = min(ay2, by2) - max(ay1, by1)
            inter = (iw if iw > 0.0 else 0.0) * (ih if ih > 0.0 else 0.0)
            union = area[i] + area[j] - inter
            v = inter / union if union > 0.0 else 0.0
            row[j] = v
            u[j][i] = v
    return u


def overlap_count_filter(
    boxes, scores, alpha: int = 0, beta: float = 0.5, labels=None, *, inclusive: bool = False
) -> NMSResult:
    """Paper Eqs. 12-14: discard a box overlapped by more than ``alpha`` better boxes.

    The boxes are sorted by ascending score (index 1 = lowest). For each box ``p`` the
    count ``Smu_p`` of boxes ``q`` later in that order (higher score) with
    ``U(p, q) >= beta`` is taken; ``p`` is discarded when ``Smu_p > alpha``. The
    ``alpha + 1`` best boxes can never be discarded (they have at most ``alpha`` better
    boxes), which is the paper's ``p in [1, n - alpha)``. Unlike greedy NMS, a discarded box still
    counts against lower boxes.

    Args:
        boxes: (n, 4) boxes; continuous ``(x1, y1, x2, y2)`` [taxel] by default, or the
            paper's inclusive integer ``(cmin, rmin, cmax, rmax)`` when ``inclusive``.
        scores: (n,) confidences [dimensionless].
        alpha: number of overlapping better boxes tolerated (integer >= 0).
        beta: overlap ratio at which a pair counts [dimensionless, in [0, 1]].
        labels: optional (n,) class ids; only boxes of one class count against each other.
        inclusive: the boxes are already inclusive integer boxes.

    Returns:
        :class:`NMSResult` with the kept indices by decreasing score (scores unchanged).
    """
    boxes = _check_boxes("boxes", boxes)
    n = boxes.shape[0]
    scores = _check_scores("scores", scores, n)
    labels = _check_labels(labels, n)
    if isinstance(alpha, bool) or not isinstance(alpha, (int, np.integer)) or alpha < 0:
        raise InputError("alpha", alpha, "an integer >= 0")
    beta = check_range("beta", beta, 0.0, 1.0)
    if n == 0:
        return NMSResult(np.zeros(0, dtype=np.int64), np.zeros(0))
    incl = boxes if inclusive else boxes - np.array([0.0, 0.0, 1.0, 1.0])
    u = _iou(incl, incl, 1.0)
    order = np.argsort(scores, kind="stable")  # ascending, as in the paper
    rank = np.empty(n, dtype=np.int64)
    rank[order] = np.arange(n)
    later = rank[None, :] > rank[:, None]  # q after p in ascending order
    counts = np.sum((u >= beta) & later & _same_class(labels, n), axis=1)
    kept = np.flatnonzero(counts <= alpha)
    kept = kept[np.argsort(-scores[kept], kind="stable")]
    return NMSResult(kept.astype(np.int64), scores[kept].copy())


def nms(
    boxes,
    scores,
    method: str = "linear",
    *,
    labels=None,
    iou_threshold: float = 0.5,
    sigma: float = 0.5,
    score_threshold: float = 1e-3,
    alpha: int = 0,
) -> NMSResult:
    """Dispatch to one NMS variant by name.

    Args:
        boxes: (n, 4) boxes ``(x1, y1, x2, y2)`` [taxel].
        scores: (n,) confidences [dimensionless].
        method: one of :data:`NMS_METHODS`.
        labels: optional (n,) class ids (per-class suppression).
        iou_threshold: hard NMS threshold, linear soft-NMS ``N_t``, or the overlap-count
            ``beta`` [dimensionless].
        sigma: Gaussian soft-NMS width [dimensionless].
        score_threshold: soft-NMS removal threshold [dimensionless].
        alpha: overlap-count tolerance (integer >= 0).

    ``iou_threshold`` is checked for the method (:func:`check_nms_threshold`) under its
    own name; the Gaussian method does not read it.
    """
    method = check_name("method", method, NMS_METHODS)
    iou_threshold = check_nms_threshold("iou_threshold", method, iou_threshold)
    if method == "hard":
        return hard_nms(boxes, scores, iou_threshold, labels=labels)
    if method in ("linear", "gaussian"):
        return soft_nms(
            boxes,
            scores,
            method,
            nt=iou_threshold if method == "linear" else 0.5,  # unread by the Gaussian decay
            sigma=sigma,
            score_threshold=score_threshold,
            labels=labels,
        )
    if method == "overlap_count":
        return overlap_count_filter(boxes, scores, alpha, iou_threshold, labels=labels)
    boxes = _check_boxes("boxes", boxes)
    scores = _check_scores("scores", scores, boxes.shape[0])
    _check_labels(labels, boxes.shape[0])  # unused without suppression, but checked
    idx = np.argsort(-scores, kind="stable").astype(np.int64)
    return NMSResult(idx, scores[idx].copy())
