"""Detector loss, paper Eqs. 7-10 (YOLO sum-squared error), and target encoding.

With ``1^obj_ij`` = "ground-truth box g is assigned to predictor j of cell i",
``1^noobj_ij`` its complement and ``1^obj_i`` = "cell i holds a ground-truth centre":

* Eq. 8, coordinates: ``lambda_coord sum 1^obj_ij [(x - x^)^2 + (y - y^)^2]``
  ``+ lambda_coord sum 1^obj_ij [(sqrt w - sqrt w^)^2 + (sqrt h - sqrt h^)^2]``,
  with ``x, y`` the centre offset inside the cell [cell] and ``sqrt w, sqrt h`` the
  square roots of the size as a fraction of the pad (the paper's sqrt(w), sqrt(h) up to
  the constant ``1/sqrt(W)``, which makes small and large boxes equally sensitive).
* Eq. 9, objectness ("IoU error"): ``sum 1^obj_ij (c - c^)^2 + lambda_noobj sum
  1^noobj_ij (c - 0)^2``. The printed Eq. 9 repeats ``1^obj_ij`` in its second term; the
  no-object term must sum over ``1^noobj_ij`` (otherwise empty cells are never pushed
  to zero confidence), as in YOLOv1, which this implements. The target ``c^`` is the IoU
  of the predicted with the ground-truth box (``target="iou"``, YOLOv1) or 1
  (``target="one"``).
* Eq. 10, classes: ``sum 1^obj_i sum_c (p_i(c) - p^_i(c))^2`` on softmax probabilities.
* Eq. 7: loss = coord + iou + class; we average it over the frames of a batch.
* Added to Eq. 7 (``lambda_frame``, 0 switches it off): a cross-entropy on a frame-level
  class head (pooled context features; one object per frame). Eq. 10's squared error
  on softmax probabilities alone learns the fine hex/Torx key distinction slowly; the
  frame head also labels the boxes at inference (:class:`~.detector.Detector`).

Assignment (:func:`encode_targets`): a ground-truth box belongs to the cell containing
its centre, and also to the neighbouring cell(s) when its centre lies within a quarter
cell of their border (YOLOv5's neighbour assignment; the predicted centre may lie in
(-0.5, 1.5) cells, so a neighbour can reach it). Within a cell, boxes by decreasing area
take predictors 0, 1, ...: predictor j is "responsible" for the j-th largest box, a
fixed rule (YOLOv1 picks the predictor of highest IoU instead, which flips between
predictors of a tiny network and leaves both at middling confidence). A cell holds at
most B boxes; a further box centred in it is dropped (counted in
:attr:`EncodedTargets.dropped`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from tactile_grasp._checks import check_name, check_nonnegative

from .model import ModelConfig, TactileYOLO

__all__ = ["EncodedTargets", "LossTerms", "encode_targets", "yolo_loss", "torch_box_iou"]


@dataclass(frozen=True)
class EncodedTargets:
    """Ground truth on the output grid.

    Attributes:
        boxes: (N, S_r, S_c, B, 4) assigned boxes ``(x1, y1, x2, y2)`` [taxel].
        slot: (N, S_r, S_c, B) bool, slot holds a box.
        cls: (N, S_r, S_c) int64 class of the cell, -1 for empty cells.
        dropped: boxes that did not fit in their cell.
    """

    boxes: torch.Tensor
    slot: torch.Tensor
    cls: torch.Tensor
    dropped: int


@dataclass(frozen=True)
class LossTerms:
    """The loss and its parts (tensors; ``total`` carries the gradient)."""

    total: torch.Tensor
    coord: torch.Tensor
    obj: torch.Tensor
    noobj: torch.Tensor
    cls: torch.Tensor
    frame: torch.Tensor

    def as_floats(self) -> dict[str, float]:
        keys = ("total", "coord", "obj", "noobj", "cls", "frame")
        return {k: float(getattr(self, k).detach()) for k in keys}


def encode_targets(
    boxes: Sequence[np.ndarray],
    labels: Sequence[np.ndarray],
    config: ModelConfig,
    *,
    neighbour_margin: float = 0.25,
) -> EncodedTargets:
    """Place each frame's boxes [taxel] and class ids on the grid (largest box first).

    A box goes to the cell holding its centre and, when the centre lies within
    ``neighbour_margin`` [cell] of a cell border, also to the cell across that border
    (and the diagonal one near a corner), as in YOLOv5: near a border either cell may
    see the box, so both are trained to. In each cell, boxes take the predictor slots
    0, 1, ... by decreasing area, neighbour copies included: a larger box's copy can take
    the last slot of a cell and leave a smaller box centred there without one. A box
    whose own cell is full is counted in ``dropped`` (a full neighbour cell just gets no
    copy).

    Args:
        boxes: per frame a (k, 4) array ``(x1, y1, x2, y2)`` [taxel].
        labels: per frame a (k,) int array of class ids.
        config: the model's architecture (grid, B).
        neighbour_margin: border distance that also assigns the neighbour cell [cell].
    """
    n = len(boxes)
    sr, sc = config.grid
    nb = config.boxes_per_cell
    out_b = np.zeros((n, sr, sc, nb, 4), dtype=np.float32)
    slot = np.zeros((n, sr, sc, nb), dtype=bool)
    cls = -np.ones((n, sr, sc), dtype=np.int64)
    dropped = 0
    for f, (b, lab) in enumerate(zip(boxes, labels)):
        b = np.asarray(b, dtype=float).reshape(-1, 4)
        lab = np.asarray(lab).reshape(-1)
        if b.shape[0] == 0:
            continue
        area = (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])
        for g in np.argsort(-area, kind="stable"):
            cx = 0.5 * (b[g, 0] + b[g, 2]) / config.cell
            cy = 0.5 * (b[g, 1] + b[g, 3]) / config.cell
            i0 = min(max(int(np.floor(cy)), 0), sr - 1)
            j0 = min(max(int(np.floor(cx)), 0), sc - 1)
            fy, fx = cy - i0, cx - j0
            di = (
                [0]
                + ([-1] if fy < neighbour_margin else [])
                + ([1] if fy > 1 - neighbour_margin else [])
            )
            dj = (
                [0]
                + ([-1] if fx < neighbour_margin else [])
                + ([1] if fx > 1 - neighbour_margin else [])
            )
            for a_ in di:
                for b_ in dj:
                    i, j = i0 + a_, j0 + b_
                    if not (0 <= i < sr and 0 <= j < sc):
                        continue
                    free = np.flatnonzero(~slot[f, i, j])
                    if free.size == 0:
                        if a_ == 0 and b_ == 0:
                            dropped += 1
                        continue
                    k = free[0]
                    out_b[f, i, j, k] = b[g]
                    slot[f, i, j, k] = True
                    if cls[f, i, j] < 0:
                        cls[f, i, j] = int(lab[g])
    return EncodedTargets(
        torch.from_numpy(out_b), torch.from_numpy(slot), torch.from_numpy(cls), dropped
    )


def torch_box_iou(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Element-wise IoU of broadcastable box tensors ``(..., 4)`` [taxel]."""
    iw = (torch.minimum(a[..., 2], b[..., 2]) - torch.maximum(a[..., 0], b[..., 0])).clamp_min(0)
    ih = (torch.minimum(a[..., 3], b[..., 3]) - torch.maximum(a[..., 1], b[..., 1])).clamp_min(0)
    inter = iw * ih
    area_a = (a[..., 2] - a[..., 0]) * (a[..., 3] - a[..., 1])
    area_b = (b[..., 2] - b[..., 0]) * (b[..., 3] - b[..., 1])
    return inter / (area_a + area_b - inter).clamp_min(1e-9)


def yolo_loss(
    model: TactileYOLO,
    raw: torch.Tensor,
    targets: EncodedTargets,
    *,
    lambda_coord: float = 5.0,
    lambda_noobj: float = 0.5,
    lambda_class: float = 1.0,
    lambda_frame: float = 1.0,
    target: str = "one",
) -> LossTerms:
    """Paper Eqs. 7-10 (see the module docstring), averaged over the batch.

    Args:
        model: the network (for decoding and the configuration).
        raw: (N, S_r, S_c, 5B + K) head output of ``model``.
        targets: from :func:`encode_targets`, same N.
        lambda_coord: weight of the coordinate terms (YOLOv1: 5) [-].
        lambda_noobj: weight of the no-object confidence term (YOLOv1: 0.5) [-].
        lambda_class: weight of the class term (the paper: 1) [-].
        lambda_frame: weight of the auxiliary frame-class cross-entropy [-] (0: the
            paper's loss alone).
        target: objectness target, ``"iou"`` (IoU of prediction and truth) or ``"one"``.
    """
    check_nonnegative("lambda_coord", lambda_coord)
    check_nonnegative("lambda_noobj", lambda_noobj)
    check_nonnegative("lambda_class", lambda_class)
    check_nonnegative("lambda_frame", lambda_frame)
    check_name("target", target, ("iou", "one"))
    cfg = model.config
    d = model.decode(raw)
    pred_b = d["boxes"]  # (N, Sr, Sc, B, 4)
    n = raw.shape[0]
    gt_b, slot = targets.boxes, targets.slot

    # predictor j of a cell is responsible for the cell's slot j (boxes by area)
    resp = slot
    gt_for_pred = gt_b

    cell = cfg.cell
    gx = (gt_for_pred[..., 0] + gt_for_pred[..., 2]) / 2
    gy = (gt_for_pred[..., 1] + gt_for_pred[..., 3]) / 2
    gw = (gt_for_pred[..., 2] - gt_for_pred[..., 0]).clamp_min(0) / cfg.cols
    gh = (gt_for_pred[..., 3] - gt_for_pred[..., 1]).clamp_min(0) / cfg.rows
    ox = gx / cell - model.grid_x
    oy = gy / cell - model.grid_y
    pxy = d["xy"] / cell - torch.stack([model.grid_x, model.grid_y], dim=-1)  # in (-0.5, 1.5)
    m = resp.float()
    coord = lambda_coord * (
        (m * ((pxy[..., 0] - ox) ** 2 + (pxy[..., 1] - oy) ** 2)).sum()
        + (
            m * ((d["sqrt_wh"][..., 0] - gw.sqrt()) ** 2 + (d["sqrt_wh"][..., 1] - gh.sqrt()) ** 2)
        ).sum()
    )
    conf = d["conf"]
    if target == "iou":
        c_hat = torch_box_iou(pred_b, gt_for_pred).detach()
    else:
        c_hat = torch.ones_like(conf)
    obj = (m * (conf - c_hat) ** 2).sum()
    noobj = lambda_noobj * ((1.0 - m) * conf**2).sum()
    has_cls = targets.cls >= 0
    onehot = torch.nn.functional.one_hot(targets.cls.clamp_min(0), cfg.n_classes).float()
    cls = lambda_class * (has_cls.float().unsqueeze(-1) * (d["probs"] - onehot) ** 2).sum()
    frame_label = targets.cls.flatten(1).max(dim=1).values  # one object per frame
    has = frame_label >= 0
    if bool(has.any()) and lambda_frame > 0:
        frame = lambda_frame * torch.nn.functional.cross_entropy(
            d["frame_logits"][has], frame_label[has], reduction="sum"
        )
    else:
        frame = raw.new_zeros(())
    total = (coord + obj + noobj + cls + frame) / n
    return LossTerms(total, coord / n, obj / n, noobj / n, cls / n, frame / n)
