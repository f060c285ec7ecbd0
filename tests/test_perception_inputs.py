"""Bad input to the detection metrics, the NMS variants and the detector's settings:
refused with the argument named, not counted, dropped or sliced in silence (found by an
exploratory review)."""

from __future__ import annotations

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError
from tactile_grasp.perception.detector import Detector
from tactile_grasp.perception.metrics import (
    BoxSet,
    average_precision,
    bootstrap_intervals,
    confusion_matrix,
    evaluate_detections,
    pr_curves,
    precision_recall_f1,
    to_coco,
)
from tactile_grasp.perception.nms import hard_nms, nms, soft_nms

BOX = [[0.0, 0.0, 4.0, 4.0]]


def test_labels_outside_the_class_list_are_refused():
    gt = [BoxSet(BOX, [1])]
    det = [BoxSet(BOX, [1], [0.9])]
    # with one class name, label 1 was counted as background (map50 nan, P = R = 1)
    with pytest.raises(InputError, match=r"truths\[0\].labels.*\[0, 1\)"):
        evaluate_detections(gt, det, ["a"])
    with pytest.raises(InputError, match=r"labels"):
        confusion_matrix(gt, det, 1)
    with pytest.raises(InputError, match=r"detections\[0\].labels"):
        average_precision([BoxSet(BOX, [0])], det, ["a"])
    with pytest.raises(InputError, match=r"labels"):
        to_coco(gt, det, ["a"], (16, 16))  # wrote category 2 of 1
    with pytest.raises(InputError, match="labels.*>= 0"):
        BoxSet(BOX, [-1])
    m = evaluate_detections(gt, det, ["a", "b"])
    assert m.map50 == pytest.approx(1.0) and m.precision == 1.0


def test_box_sets_check_their_boxes_and_scores():
    with pytest.raises(InputError, match=r"boxes\[0\]"):
        BoxSet([[4.0, 4.0, 0.0, 0.0]], [0])
    for bad in (1.5, -0.5):
        with pytest.raises(InputError, match="scores"):
            BoxSet(BOX, [0], [bad])


def test_detection_caps_and_thresholds_are_checked():
    gt = [BoxSet(BOX * 2, [0, 0])]
    det = [BoxSet(BOX * 2, [0, 0], [0.9, 0.8])]
    for bad in (-1, 0, 2.5):
        with pytest.raises(InputError, match="max_dets"):
            pr_curves(gt, det, ["a"], max_dets=bad)  # -1 dropped the last detection
        with pytest.raises(InputError, match="max_dets"):
            average_precision(gt, det, ["a"], max_dets=bad)
    with pytest.raises(InputError, match="iou_thresholds"):
        average_precision(gt, det, ["a"], iou_thresholds=[])
    with pytest.raises(InputError, match="class_aware"):
        precision_recall_f1(gt, det, class_aware="no")
    for shape in ((16,), (16, -2), (16.0, 16.0), (True, True)):
        with pytest.raises(InputError, match="image_shape"):
            to_coco(gt, det, ["a"], shape)
    for kw in ({"seed": -1}, {"seed": 1.5}, {"n_resamples": 3.7}):
        with pytest.raises(InputError, match=next(iter(kw))):
            bootstrap_intervals(gt, det, ["a"], **kw)


def test_nms_inputs_are_checked():
    boxes = np.array([[0.0, 0.0, 2.0, 2.0], [5.0, 5.0, 7.0, 7.0]])
    for scores in ([1.7, 0.5], [0.5, -3.0]):
        with pytest.raises(InputError, match="scores"):
            hard_nms(boxes, scores)
    for labels in ([0.5, 1.0], [np.nan, 0.0]):
        with pytest.raises(InputError, match="labels"):
            hard_nms(boxes, [0.9, 0.8], labels=labels)
    # at 0, a box deleted the disjoint ones (IoU 0 >= 0)
    with pytest.raises(InputError, match="iou_threshold"):
        hard_nms(boxes, [0.9, 0.8], 0.0)
    assert len(hard_nms(boxes, [0.9, 0.8], 1e-6).indices) == 2
    with pytest.raises(InputError, match="score_threshold"):
        soft_nms(boxes, [0.9, 0.8], score_threshold=2.0)
    with pytest.raises(InputError, match="iou_threshold"):
        nms(boxes, [0.9, 0.8], "hard", iou_threshold=0.0)


def test_detector_settings_are_checked():
    det = Detector.pretrained()
    for kw, name in (
        ({"method": "linear", "threshold": 0.05}, "threshold"),  # no N_t in [0.3, 0.7]
        ({"method": "linear", "threshold": 0.0}, "threshold"),
        ({"method": "hard", "threshold": 0.0}, "threshold"),
        ({"frame_class": "no"}, "frame_class"),
        ({"alternatives": "no"}, "alternatives"),
        ({"verify": "no"}, "verify"),
    ):
        with pytest.raises(InputError, match=name):
            det.with_nms(**kw)
    hard = det.with_nms("hard", 0.2)
    with pytest.raises(InputError, match="threshold=.*0.2 of hard NMS.*with_nms"):
        hard.with_nms("linear")  # 0.2 is no soft-NMS N_t; the caller passed none
    assert hard.with_nms("gaussian").nms_threshold == 0.2  # sigma decays: no N_t read
    assert hard.with_nms("linear", 0.4).nms_threshold == 0.4
    model = det.model
    kw = {"class_names": det.class_names, "pad": det.pad}
    for opt, name in (
        ({"nms_threshold": 0.05}, "nms_threshold"),
        ({"max_detections": -1}, "max_detections"),
        ({"max_detections": 2.7}, "max_detections"),
        ({"max_detections": "3"}, "max_detections"),
        ({"frame_class": "no"}, "frame_class"),
    ):
        with pytest.raises(InputError, match=name):
            Detector(model, **kw, **opt)


def test_detect_batch_takes_a_list_of_frames_and_names_the_bad_one():
    from tactile_grasp.sensor import simulate

    det = Detector.pretrained()
    f = simulate("fingertip_16x16", "hex_key", normal_force=2.0)
    stacked = det.detect_batch(np.stack([f.forces, f.forces]))
    for frames in ([f, f], [f.forces, f.forces]):
        got = det.detect_batch(frames)
        assert [d.names for d in got] == [d.names for d in stacked]
    bad = np.stack([f.forces, f.forces])
    bad[1, 2, 2, 2] = np.inf
    with pytest.raises(InputError, match=r"frames\[1\]"):
        det.detect_batch(bad)
