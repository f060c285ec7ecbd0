"""Metrics on hand-built cases with known AP, and agreement with pycocotools."""

import contextlib
import io
import json
import math

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError, ShapeError
from tactile_grasp.perception.metrics import (
    BoxSet,
    average_precision,
    confusion_matrix,
    evaluate_detections,
    pr_curves,
    precision_recall_f1,
    to_coco,
    write_coco,
)

NAMES = ["a", "b", "c"]


def _gt(boxes, labels):
    return BoxSet(np.array(boxes, float).reshape(-1, 4), np.array(labels, int))


def _det(boxes, labels, scores):
    return BoxSet(np.array(boxes, float).reshape(-1, 4), np.array(labels, int), np.array(scores))


def test_hand_built_ap():
    # frame 0: one gt, a TP (0.9) and a far FP (0.8); frame 1: one gt, a TP (0.7)
    truths = [_gt([[0, 0, 4, 4]], [0]), _gt([[2, 2, 6, 6]], [0])]
    dets = [
        _det([[0, 0, 4, 4], [10, 10, 12, 12]], [0, 0], [0.9, 0.8]),
        _det([[2, 2, 6, 6]], [0], [0.7]),
    ]
    r = average_precision(truths, dets, ["a"])
    # P/R after each det: (1, .5), (.5, .5), (2/3, 1) -> 51 points at 1 and 50 at 2/3
    expected = (51 * 1.0 + 50 * 2 / 3) / 101
    assert r.map50 == pytest.approx(expected)
    assert r.map50_95 == pytest.approx(expected)  # exact boxes: same at every IoU
    prf = precision_recall_f1(truths, dets, score_threshold=0.5)
    assert (prf.tp, prf.fp, prf.fn) == (2, 1, 0)
    assert prf.precision == pytest.approx(2 / 3) and prf.recall == 1.0
    assert prf.f1 == pytest.approx(0.8)
    # raising the score threshold drops the FP and the 0.7 TP
    prf = precision_recall_f1(truths, dets, score_threshold=0.75)
    assert (prf.tp, prf.fp, prf.fn) == (1, 1, 1)


def test_iou_threshold_dependence():
    # box shifted by 1 of 4 along x: IoU 3*4 / (16+16-12) = 0.6 -> TP for t <= 0.6 only
    truths = [_gt([[0, 0, 4, 4]], [0])]
    dets = [_det([[1, 0, 5, 4]], [0], [0.9])]
    r = average_precision(truths, dets, ["a"])
    np.testing.assert_allclose(r.ap[:, 0], [1, 1, 1, 0, 0, 0, 0, 0, 0, 0])
    assert r.map50_95 == pytest.approx(0.3)
    assert r.per_class() == {"a": {"ap50": pytest.approx(1.0), "ap50_95": pytest.approx(0.3)}}
    # without 0.5 among the thresholds there is no AP50 (per_class gave AP@0.75's 0)
    r75 = average_precision(truths, dets, ["a"], iou_thresholds=[0.75])
    assert math.isnan(r75.map50) and math.isnan(r75.per_class()["a"]["ap50"])


def test_missing_class_excluded_and_wrong_class_is_fp():
    truths = [_gt([[0, 0, 4, 4]], [0])]
    dets = [_det([[0, 0, 4, 4], [0, 0, 4, 4]], [0, 1], [0.9, 0.95])]
    r = average_precision(truths, dets, NAMES)
    assert r.map50 == pytest.approx(1.0)  # classes b and c have no ground truth: excluded
    assert r.ap[0, 1] == -1 and r.ap[0, 2] == -1
    prf = precision_recall_f1(truths, dets)
    assert prf.precision == 0.5 and prf.recall == 1.0
    cm = confusion_matrix(truths, dets, 3)
    # class-agnostic: the best-scored det (class b) takes the gt; the class-a det is unmatched
    assert cm[0, 1] == 1 and cm[3, 0] == 1 and cm.sum() == 2


def test_pr_curve_values():
    truths = [_gt([[0, 0, 4, 4]], [0]), _gt([[2, 2, 6, 6]], [0])]
    dets = [
        _det([[0, 0, 4, 4], [10, 10, 12, 12]], [0, 0], [0.9, 0.8]),
        _det([[2, 2, 6, 6]], [0], [0.7]),
    ]
    (c,) = pr_curves(truths, dets, ["a"])
    np.testing.assert_allclose(c.precision, [1, 0.5, 2 / 3], atol=1e-12)
    np.testing.assert_allclose(c.recall, [0.5, 0.5, 1])
    np.testing.assert_allclose(c.scores, [0.9, 0.8, 0.7])


def _random_case(seed, n_frames=40):
    rng = np.random.default_rng(seed)
    truths, dets = [], []
    for _ in range(n_frames):
        k = rng.integers(0, 4)
        xy = rng.uniform(0, 12, (k, 2))
        wh = rng.uniform(1, 5, (k, 2))
        gb = np.hstack([xy, xy + wh])
        gl = rng.integers(0, 3, k)
        truths.append(BoxSet(gb, gl))
        db, dl, ds = [], [], []
        for b, lab in zip(gb, gl):
            for _ in range(rng.integers(0, 3)):  # 0-2 detections per gt: misses, duplicates
                jit = rng.normal(0, 0.4, 4)
                bb = b + jit
                bb[2:] = np.maximum(bb[2:], bb[:2] + 0.2)
                db.append(bb)
                dl.append(lab if rng.random() > 0.15 else rng.integers(0, 3))
                ds.append(rng.random())
        for _ in range(rng.integers(0, 2)):  # background false positives
            xy = rng.uniform(0, 12, 2)
            db.append(np.r_[xy, xy + rng.uniform(1, 4, 2)])
            dl.append(rng.integers(0, 3))
            ds.append(rng.random() * 0.6)
        dets.append(BoxSet(np.array(db).reshape(-1, 4), np.array(dl, int), np.array(ds)))
    return truths, dets


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_agrees_with_pycocotools(seed, tmp_path):
    pytest.importorskip("pycocotools")
    from pycocotools.coco import COCO
    from pycocotools.cocoeval import COCOeval

    truths, dets = _random_case(seed)
    ours = average_precision(truths, dets, NAMES)
    gt_path, det_path = write_coco(tmp_path, truths, dets, NAMES, (16, 16))
    with contextlib.redirect_stdout(io.StringIO()):
        coco_gt = COCO(str(gt_path))
        coco_dt = coco_gt.loadRes(str(det_path))
        ev = COCOeval(coco_gt, coco_dt, "bbox")
        ev.evaluate()
        ev.accumulate()
        ev.summarize()
    assert ours.map50_95 == pytest.approx(ev.stats[0], abs=1e-12)
    assert ours.map50 == pytest.approx(ev.stats[1], abs=1e-12)
    theirs = ev.eval["precision"][:, :, :, 0, -1]  # (T, R, K), area all, maxDets 100
    np.testing.assert_allclose(ours.precision, theirs, atol=1e-12)
    # recall with all detections (COCO AR@100 is its mean over T and K)
    assert np.mean(ours.max_recall[ours.max_recall > -1]) == pytest.approx(ev.stats[8])


def test_coco_export_format(tmp_path):
    truths = [_gt([[1, 2, 4, 6]], [2])]
    dets = [_det([[1, 2, 4, 7]], [1], [0.5])]
    gt, dl = to_coco(truths, dets, NAMES, (16, 12))
    assert gt["images"] == [{"id": 1, "width": 12, "height": 16, "file_name": "frame_000000"}]
    (ann,) = gt["annotations"]
    assert ann["bbox"] == [1.0, 2.0, 3.0, 4.0] and ann["area"] == 12.0
    assert ann["category_id"] == 3
    assert dl == [{"image_id": 1, "category_id": 2, "bbox": [1.0, 2.0, 3.0, 5.0], "score": 0.5}]
    gp, dp = write_coco(tmp_path / "out", truths, dets, NAMES, (16, 12))
    assert json.loads(gp.read_text())["categories"][0]["name"] == "a"
    assert json.loads(dp.read_text())[0]["score"] == 0.5


def test_evaluate_detections_summary():
    truths, dets = _random_case(7)
    m = evaluate_detections(truths, dets, NAMES)
    d = m.as_dict()
    json.dumps(d)
    assert set(d["per_class"]) <= set(NAMES)
    assert 0 <= m.map50_95 <= m.map50 <= 1
    assert sum(v["n_gt"] for v in d["per_class"].values()) == sum(len(t) for t in truths)
    cm = np.array(d["confusion"]["matrix"])
    # every gt is either matched or missed: row sums over true classes = gt count
    assert cm[:3].sum() == sum(len(t) for t in truths)


def test_bad_inputs():
    with pytest.raises(ShapeError, match="boxes"):
        BoxSet(np.zeros((2, 3)), np.zeros(2, int))
    with pytest.raises(InputError, match="labels"):
        BoxSet(np.zeros((2, 4)), np.zeros(3, int))
    with pytest.raises(InputError, match="detections"):
        average_precision([_gt([[0, 0, 1, 1]], [0])], [], NAMES)
    with pytest.raises(InputError, match="scores"):
        average_precision([_gt([[0, 0, 1, 1]], [0])], [_gt([[0, 0, 1, 1]], [0])], NAMES)
    # two classes of one name would be merged into one per_class entry
    with pytest.raises(InputError, match=r"class_names=.*distinct names \(\['a'\] twice\)"):
        average_precision(
            [_gt([[0, 0, 1, 1]], [0])], [_det([[0, 0, 1, 1]], [0], [0.9])], ["a", "a"]
        )


@pytest.mark.parametrize("seed", [1, 2])
def test_bootstrap_table_reproduces_the_figures_and_duplicated_frames(seed):
    # the resampling re-weights per-frame sums; with unit weights it must give exactly
    # the sample's figures, and weight 2 on a frame the figures of the list with that
    # frame twice (the COCO accumulation of an explicit resample)
    from tactile_grasp.perception.metrics import _FrameTable

    truths, dets = _random_case(seed)
    m = evaluate_detections(truths, dets, NAMES)
    table = _FrameTable(truths, dets, len(NAMES), 0.5, 0.5)
    fig = table.figures(np.ones(len(truths)), NAMES)
    assert fig["map50"] == pytest.approx(m.map50, abs=1e-12)
    assert (fig["precision"], fig["recall"], fig["f1"]) == pytest.approx(
        (m.precision, m.recall, m.f1), abs=1e-12
    )
    np.testing.assert_array_equal(fig["confusion"]["matrix"], m.confusion["matrix"])
    w = np.zeros(len(truths))
    pick = np.random.default_rng(seed).integers(0, len(truths), len(truths))
    np.add.at(w, pick, 1.0)
    explicit = evaluate_detections([truths[i] for i in np.sort(pick)],
                                   [dets[i] for i in np.sort(pick)], NAMES)  # fmt: skip
    got = table.figures(w, NAMES)
    assert (got["precision"], got["recall"]) == pytest.approx(
        (explicit.precision, explicit.recall), abs=1e-12
    )
    # AP: equal up to the order of tied scores among copies of one frame
    assert got["map50"] == pytest.approx(explicit.map50, abs=1e-9)
    np.testing.assert_array_equal(got["confusion"]["matrix"], explicit.confusion["matrix"])


def test_bootstrap_intervals_bracket_the_figures_and_narrow_with_more_frames():
    from tactile_grasp.perception.metrics import bootstrap_intervals

    truths, dets = _random_case(4, n_frames=400)
    m = evaluate_detections(truths, dets, NAMES)
    ci = bootstrap_intervals(truths, dets, NAMES, n_resamples=300)
    for key in ("map50", "precision", "recall", "f1"):
        lo, hi = ci[key]
        assert lo <= getattr(m, key) <= hi and hi - lo < 0.2
    few = bootstrap_intervals(truths[:40], dets[:40], NAMES, n_resamples=300)
    w = lambda c: c[1] - c[0]  # noqa: E731
    assert w(few["precision"]) > 1.8 * w(ci["precision"])  # 10x the frames: ~3x narrower
    assert bootstrap_intervals(truths, dets, NAMES, n_resamples=300) == ci  # reproducible
    extra = bootstrap_intervals(
        truths, dets, NAMES, n_resamples=50, extra={"cm00": lambda c: c["matrix"][0][0]}
    )
    assert extra["cm00"][0] <= extra["cm00"][1]
    empty = bootstrap_intervals([], [], NAMES)
    assert all(np.isnan(v).all() for v in empty.values())
