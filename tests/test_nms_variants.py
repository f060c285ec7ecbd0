"""NMS variants on hand-built box sets with known outcomes."""

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError, OutOfRangeError, ShapeError, UnknownNameError
from tactile_grasp.perception.nms import (
    box_iou,
    box_iou_inclusive,
    hard_nms,
    nms,
    overlap_count_filter,
    soft_nms,
)

# Three boxes: A and B overlap with IoU 0.6 (B is A shifted by 1 along x: 8/12... see below),
# C is far away.
A = [0.0, 0.0, 4.0, 4.0]
B = [1.0, 0.0, 5.0, 4.0]  # inter 3*4=12, union 16+16-12=20 -> IoU 0.6
C = [10.0, 10.0, 12.0, 12.0]
BOXES = np.array([A, B, C])
SCORES = np.array([0.9, 0.8, 0.7])


def test_box_iou_analytic():
    iou = box_iou(BOXES, BOXES)
    assert iou[0, 1] == pytest.approx(0.6)
    assert iou[0, 2] == 0.0
    np.testing.assert_allclose(np.diag(iou), 1.0)
    # half-overlap along both axes: inter 1, union 4+4-1=7
    assert box_iou([[0, 0, 2, 2]], [[1, 1, 3, 3]])[0, 0] == pytest.approx(1 / 7)


def test_inclusive_iou_matches_continuous_on_integer_boxes():
    rng = np.random.default_rng(0)
    x1 = rng.integers(0, 10, (30, 2))
    wh = rng.integers(1, 6, (30, 2))
    cont = np.hstack([x1, x1 + wh]).astype(float)
    incl = np.hstack([x1, x1 + wh - 1]).astype(float)
    np.testing.assert_allclose(box_iou_inclusive(incl, incl), box_iou(cont, cont), atol=1e-12)
    # paper Eq. 13/14 by hand: (0,0,1,1) and (1,1,2,2) inclusive share one taxel of 4+4-1
    assert box_iou_inclusive([[0, 0, 1, 1]], [[1, 1, 2, 2]])[0, 0] == pytest.approx(1 / 7)


def test_hard_nms_removes_overlap_above_threshold():
    r = hard_nms(BOXES, SCORES, iou_threshold=0.5)
    assert r.indices.tolist() == [0, 2]
    np.testing.assert_allclose(r.scores, [0.9, 0.7])
    # threshold above the pair's IoU keeps all three
    assert hard_nms(BOXES, SCORES, iou_threshold=0.65).indices.tolist() == [0, 1, 2]


def test_hard_nms_is_sequential():
    # chain: A suppresses B; B would suppress D, but B is gone, so D survives
    D = [2.0, 0.0, 6.0, 4.0]  # IoU(A, D) = 8/24 = 1/3; IoU(B, D) = 0.6
    r = hard_nms(np.array([A, B, D]), np.array([0.9, 0.8, 0.7]), 0.5)
    assert r.indices.tolist() == [0, 2]


def test_hard_nms_per_class():
    r = hard_nms(BOXES, SCORES, 0.5, labels=[0, 1, 0])
    assert r.indices.tolist() == [0, 1, 2]


def test_soft_nms_linear_eq11():
    r = soft_nms(BOXES, SCORES, "linear", nt=0.5, score_threshold=0.0)
    assert r.indices.tolist() == [0, 2, 1]
    # B decays to 0.8 (1 - 0.6) = 0.32; C untouched (IoU 0 < N_t)
    np.testing.assert_allclose(r.scores, [0.9, 0.7, 0.32])
    # N_t above the IoU: no decay at all
    r2 = soft_nms(BOXES, SCORES, "linear", nt=0.7, score_threshold=0.0)
    np.testing.assert_allclose(r2.scores, [0.9, 0.8, 0.7])


def test_soft_nms_gaussian():
    r = soft_nms(BOXES, SCORES, "gaussian", sigma=0.5, score_threshold=0.0)
    expected_b = 0.8 * np.exp(-(0.6**2) / 0.5)
    assert r.indices.tolist() == [0, 2, 1]
    np.testing.assert_allclose(r.scores, [0.9, 0.7, expected_b])


def test_soft_nms_decay_compounds_and_threshold_drops():
    # three identical boxes: second decays by (1-1)=0 under linear -> removed
    boxes = np.array([A, A, C])
    r = soft_nms(boxes, [0.9, 0.8, 0.7], "linear", nt=0.5, score_threshold=1e-3)
    assert r.indices.tolist() == [0, 2]
    # gaussian on identical boxes: exp(-1/sigma) per step, compounded
    r = soft_nms(np.array([A, A, A]), [0.9, 0.8, 0.7], "gaussian", sigma=1.0, score_threshold=0)
    f = np.exp(-1.0)
    np.testing.assert_allclose(r.scores, [0.9, 0.8 * f, 0.7 * f * f])


def test_soft_nms_keeps_a_true_neighbour_that_hard_nms_deletes():
    # two true, overlapping contact boxes (IoU 0.6): hard NMS at 0.5 loses one,
    # Gaussian soft-NMS keeps it with a lowered score
    hard = hard_nms(BOXES[:2], SCORES[:2], 0.5)
    soft = soft_nms(BOXES[:2], SCORES[:2], "gaussian", sigma=0.5)
    assert len(hard) == 1 and len(soft) == 2


def test_overlap_count_filter_eqs_12_14():
    # stack of 4 boxes, all mutually overlapping above beta, scores ascending by index
    boxes = np.array([A, A, A, C], dtype=float)
    scores = np.array([0.1, 0.2, 0.3, 0.9])
    # alpha = 0: any better overlapping box discards -> only the best of the stack and C
    r = overlap_count_filter(boxes, scores, alpha=0, beta=0.5)
    assert sorted(r.indices.tolist()) == [2, 3]
    # alpha = 1: box 0 has 2 better overlapping boxes (>1) -> discarded; box 1 has 1 -> kept
    r = overlap_count_filter(boxes, scores, alpha=1, beta=0.5)
    assert sorted(r.indices.tolist()) == [1, 2, 3]
    # beta above the overlap keeps everything
    boxes2 = np.array([A, B, C])
    r = overlap_count_filter(boxes2, [0.9, 0.8, 0.7], alpha=0, beta=0.61)
    assert sorted(r.indices.tolist()) == [0, 1, 2]
    r = overlap_count_filter(boxes2, [0.9, 0.8, 0.7], alpha=0, beta=0.6)
    assert sorted(r.indices.tolist()) == [0, 2]


def test_overlap_count_uses_plus_one_convention():
    # inclusive boxes (0,0,0,0) and (0,0,1,0): one taxel vs two -> U = 1/2 exactly
    r = overlap_count_filter(
        np.array([[0, 0, 0, 0], [0, 0, 1, 0]], float), [0.4, 0.9], 0, 0.5, inclusive=True
    )
    assert r.indices.tolist() == [1]
    r = overlap_count_filter(
        np.array([[0, 0, 0, 0], [0, 0, 1, 0]], float), [0.4, 0.9], 0, 0.51, inclusive=True
    )
    assert r.indices.tolist() == [1, 0]


def test_dispatch_and_empty():
    assert nms(BOXES, SCORES, "hard").indices.tolist() == [0, 2]
    assert nms(BOXES, SCORES, "none").indices.tolist() == [0, 1, 2]
    with pytest.raises((InputError, ShapeError), match="labels"):  # checked like the others'
        nms(BOXES, SCORES, "none", labels=[0, 1])
    assert len(nms(np.zeros((0, 4)), np.zeros(0), "linear")) == 0
    assert len(hard_nms(np.zeros((0, 4)), np.zeros(0))) == 0


def test_bad_inputs():
    with pytest.raises(ShapeError, match="boxes"):
        hard_nms(np.zeros((3, 3)), np.zeros(3))
    with pytest.raises(ShapeError, match="scores"):
        hard_nms(BOXES, np.zeros(2))
    with pytest.raises(InputError, match="x2 < x1"):
        hard_nms([[2, 0, 1, 1]], [0.5])
    with pytest.raises(OutOfRangeError, match="nt"):
        soft_nms(BOXES, SCORES, nt=0.9)
    with pytest.raises(UnknownNameError, match="method"):
        nms(BOXES, SCORES, "fancy")
    with pytest.raises(InputError, match="alpha"):
        overlap_count_filter(BOXES, SCORES, alpha=-1)


def test_nms_dispatch_checks_its_own_threshold_argument():
    # nms() named soft_nms's "nt" / the filter's "beta" for its iou_threshold, and the
    # Gaussian decay, which reads no threshold, refused one outside N_t's [0.3, 0.7]
    for method, bad in (("linear", 0.2), ("overlap_count", 1.5), ("hard", 0.0)):
        with pytest.raises(OutOfRangeError, match=r"^iou_threshold="):
            nms(BOXES, SCORES, method, iou_threshold=bad)
    with pytest.raises(OutOfRangeError, match=r"^iou_threshold="):
        nms(BOXES, SCORES, "none", iou_threshold=1.5)
    # Gaussian: the same decay at any threshold, exp(-IoU^2 / sigma) by hand for box 1
    ref = soft_nms(BOXES, SCORES, "gaussian", sigma=0.5)
    for thr in (0.0, 0.2, 0.9):
        got = nms(BOXES, SCORES, "gaussian", iou_threshold=thr, sigma=0.5)
        assert got.indices.tolist() == ref.indices.tolist()
        np.testing.assert_allclose(got.scores, ref.scores, rtol=0, atol=0)
    u = box_iou(BOXES[:1], BOXES[1:2])[0, 0]
    k = ref.indices.tolist().index(1)
    assert ref.scores[k] == pytest.approx(SCORES[1] * np.exp(-(u**2) / 0.5), rel=1e-12)


@pytest.mark.parametrize("method", ["hard", "linear", "gaussian"])
def test_nms_core_matches_checked_functions(method):
    from tactile_grasp.perception.nms import nms_core

    rng = np.random.default_rng(4)
    for _ in range(20):
        n = int(rng.integers(1, 12))
        xy = rng.uniform(0, 10, (n, 2))
        boxes = np.hstack([xy, xy + rng.uniform(1, 6, (n, 2))])
        scores = rng.random(n)
        ref = nms(boxes, scores, method, iou_threshold=0.5)
        got = nms_core(boxes, scores, method, 0.5)
        assert got.indices.tolist() == ref.indices.tolist()
        np.testing.assert_allclose(got.scores, ref.scores)
