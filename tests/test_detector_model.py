"""Detector network, loss (paper Eqs. 7-10), augmentation, checkpoints, bad input."""

import os

import numpy as np
import pytest
import torch

from tactile_grasp.exceptions import CheckpointError, InputError, ShapeError
from tactile_grasp.perception.detector import (
    Detector,
    ModelConfig,
    TactileYOLO,
    encode_targets,
    yolo_loss,
)
from tactile_grasp.perception.detector.loss import torch_box_iou
from tactile_grasp.perception.detector.train import (
    TrainConfig,
    rotate90,
    train_detector,
)


def synthetic_set(n, seed, rows=16, cols=16):
    """n frames of 3 classes: 0 one square patch, 1 two bars, 2 one wide bar.

    Pressure is a flat patch of 0.05 N per taxel with a slight outward tilt of the
    force at the patch rim; boxes are the tight boxes of each patch.
    """
    rng = np.random.default_rng(seed)
    forces = np.zeros((n, rows, cols, 3), np.float32)
    boxes, labels = [], []
    for i in range(n):
        k = int(rng.integers(3))
        patches = []
        if k == 0:
            s = int(rng.integers(3, 6))
            r, c = rng.integers(0, rows - s), rng.integers(0, cols - s)
            patches.append((r, c, s, s))
        elif k == 1:
            r, c = rng.integers(0, rows - 6), rng.integers(0, cols - 6)
            patches += [(r, c, 6, 2), (r, c + 4, 6, 2)]
        else:
            r, c = rng.integers(0, rows - 2), rng.integers(0, cols - 10)
            patches.append((r, c, 2, 10))
        b = []
        for r, c, h, w in patches:
            forces[i, r : r + h, c : c + w, 2] = 0.05 * (1 + 0.1 * rng.random())
            forces[i, r : r + h, c, 0] = -0.01
            forces[i, r : r + h, c + w - 1, 0] = 0.01
            b.append([c, r, c + w, r + h])
        forces[i] += rng.normal(0, 1e-4, forces[i].shape).astype(np.float32)
        forces[i, ..., 2] = np.maximum(forces[i, ..., 2], 0)
        boxes.append(np.array(b, float))
        labels.append(np.full(len(b), k))
    return forces, boxes, labels


PAD = {"name": "synthetic_16x16", "rows": 16, "cols": 16, "pitch_m": 1e-3}
# the synthetic pad is no TactilePad: trained on it, the weights say they have no gate
pytestmark = pytest.mark.filterwarnings(
    "ignore:train_detector. the weights do not know the whole pad 'synthetic_16x16'"
)
NAMES = ("square", "two_bars", "wide_bar")


CFG = ModelConfig(n_classes=3, normal_range=0.1)


def _model(seed=0):
    torch.manual_seed(seed)
    return TactileYOLO(CFG)


def test_encode_targets_cells_neighbours_and_overflow():
    boxes = [
        np.array([[1.0, 5.0, 5.0, 9.0]]),  # centre (3, 7): mid-cell (3, 1)
        np.array([[2.0, 4.0, 6.0, 8.0]]),  # centre (4, 6): corner of cells (2..3, 1..2)
        np.array([[0, 0, 2, 2], [0.2, 0, 1.8, 2], [0.5, 0.5, 1.5, 1.5]]),  # all in cell (0, 0)
    ]
    labels = [np.array([1]), np.array([2]), np.array([0, 0, 0])]
    t = encode_targets(boxes, labels, CFG)
    assert t.slot[0, 3, 1, 0] and t.slot[0].sum() == 1
    assert t.cls[0, 3, 1] == 1 and (t.cls[0] >= 0).sum() == 1
    np.testing.assert_allclose(t.boxes[0, 3, 1, 0].numpy(), [1, 5, 5, 9])
    # a centre on a cell corner goes to the four cells around it
    cells = {tuple(x) for x in np.argwhere(t.slot[1, ..., 0].numpy())}
    assert cells == {(2, 1), (2, 2), (3, 1), (3, 2)}
    assert (t.cls[1] == 2).sum() == 4
    # three boxes centred in cell (0, 0) with B = 2: the smallest is dropped
    assert t.slot[2, 0, 0].all() and t.dropped == 1
    np.testing.assert_allclose(t.boxes[2, 0, 0, 0].numpy(), [0, 0, 2, 2])
    # a larger box's neighbour copy goes first: the big box centred at x = 3.9 (cell
    # column 1, 0.95 across) also takes a slot in column 2, so of the two small boxes
    # centred in cell (2, 2) only the larger gets a slot
    big_first = encode_targets(
        [np.array([[0.0, 2.0, 7.8, 8.0], [4.5, 4.5, 5.5, 5.5], [4.8, 4.8, 5.2, 5.2]])],
        [np.array([0, 1, 2])],
        CFG,
    )
    assert big_first.dropped == 1
    np.testing.assert_allclose(big_first.boxes[0, 2, 2, 0].numpy(), [0.0, 2.0, 7.8, 8.0])
    np.testing.assert_allclose(big_first.boxes[0, 2, 2, 1].numpy(), [4.5, 4.5, 5.5, 5.5])


def test_noobj_and_class_terms_analytic():
    model = _model()
    nb, sr, sc, k = CFG.boxes_per_cell, *CFG.grid, CFG.n_classes
    raw = torch.zeros(1, sr, sc, 5 * nb + 2 * k)
    raw[..., 4::5][..., :nb] = -2.0  # objectness logits of every predictor
    empty = encode_targets([np.zeros((0, 4))], [np.zeros(0, int)], CFG)
    terms = yolo_loss(model, raw, empty, lambda_noobj=0.5)
    s = 1 / (1 + np.exp(2.0))
    # Eq. 9's second term over the no-object predictors (every one here)
    assert terms.noobj.item() == pytest.approx(0.5 * sr * sc * nb * s**2, rel=1e-5)
    assert terms.coord.item() == 0 and terms.obj.item() == 0 and terms.cls.item() == 0
    # one object: uniform class probabilities give (K-1)/K^2 + (1 - 1/K)^2 (Eq. 10)
    one = encode_targets([np.array([[1.0, 1.0, 5.0, 5.0]])], [np.array([0])], CFG)
    terms = yolo_loss(model, raw, one, lambda_noobj=0.5, target="one")
    assert terms.cls.item() == pytest.approx((k - 1) / k**2 + (1 - 1 / k) ** 2, rel=1e-5)
    # the responsible predictor leaves the no-object sum and enters Eq. 9's first term
    assert terms.noobj.item() == pytest.approx(0.5 * (sr * sc * nb - 1) * s**2, rel=1e-5)
    assert terms.obj.item() == pytest.approx((1 - s) ** 2, rel=1e-5)
    # auxiliary frame-class cross-entropy with uniform frame logits: log K
    assert terms.frame.item() == pytest.approx(np.log(k), rel=1e-5)


def test_coord_term_vanishes_for_exact_box():
    model = _model()
    nb, k = CFG.boxes_per_cell, CFG.n_classes
    sr, sc = CFG.grid
    raw = torch.zeros(1, sr, sc, 5 * nb + 2 * k)
    # logits 0: centre offset 0.5 cell, sqrt(w/W) = 1.25 * 0.5 -> w = 0.390625 * 16 = 6.25
    half = 3.125
    t = encode_targets([np.array([[3 - half, 3 - half, 3 + half, 3 + half]])], [np.array([0])], CFG)
    terms = yolo_loss(model, raw, t)
    assert terms.coord.item() == pytest.approx(0.0, abs=1e-10)
    # shifting the true box by 0.5 taxel in x: centre offset error 0.25 cell
    t = encode_targets(
        [np.array([[3.5 - half, 3 - half, 3.5 + half, 3 + half]])], [np.array([0])], CFG
    )
    assert yolo_loss(model, raw, t).coord.item() == pytest.approx(5.0 * 0.25**2, rel=1e-5)
    # a 9-taxel wide box: (sqrt(9/16) - 0.625)^2 on the width term (Eq. 8)
    t = encode_targets([np.array([[-1.5, 3 - half, 7.5, 3 + half]])], [np.array([0])], CFG)
    assert yolo_loss(model, raw, t).coord.item() == pytest.approx(
        5.0 * (0.75 - 0.625) ** 2, rel=1e-5
    )


def test_torch_iou_matches_numpy():
    from tactile_grasp.perception.nms import box_iou

    rng = np.random.default_rng(0)
    a = np.hstack([rng.uniform(0, 8, (20, 2)), rng.uniform(9, 16, (20, 2))])
    b = np.hstack([rng.uniform(0, 8, (20, 2)), rng.uniform(9, 16, (20, 2))])
    got = torch_box_iou(torch.tensor(a), torch.tensor(b)).numpy()
    np.testing.assert_allclose(got, np.diag(box_iou(a, b)), atol=1e-12)


def test_rotate90_maps_forces_and_boxes():
    f = np.zeros((1, 16, 16, 3), np.float32)
    f[0, 2, 5] = [0.3, 0.1, 1.0]  # taxel row 2, col 5
    box = [np.array([[5.0, 2.0, 6.0, 3.0]])]
    g, gb = rotate90(f, box, 1)
    r, c = np.argwhere(g[0, ..., 2] > 0)[0]
    # +90 deg: (x, y) -> (-y, x): column 5 -> row 5, row 2 -> column 16-1-2 = 13
    assert (r, c) == (5, 13)
    np.testing.assert_allclose(g[0, r, c], [-0.1, 0.3, 1.0])
    np.testing.assert_allclose(gb[0], [[13, 5, 14, 6]])
    # four quarter turns are the identity
    g4, gb4 = rotate90(f, box, 4)
    np.testing.assert_array_equal(g4, f)
    np.testing.assert_allclose(gb4[0], box[0])


def test_loss_decreases_on_tiny_set():
    f, b, lab = synthetic_set(96, seed=3)
    losses = []
    train_detector(
        f,
        b,
        lab,
        NAMES,
        PAD,
        TrainConfig(epochs=6, batch_size=32, threads=1, seed=0, augment=False),
        normal_range=0.1,
        progress=lambda e: losses.append(e["loss"]),
    )
    assert len(losses) == 6
    assert losses[-1] < 0.5 * losses[0]


@pytest.fixture(scope="module")
def small_detector():
    f, b, lab = synthetic_set(400, seed=1)
    res = train_detector(
        f, b, lab, NAMES, PAD, TrainConfig(epochs=10, threads=1, seed=0), normal_range=0.1
    )
    return res.detector


def test_trained_on_synthetic_finds_the_patches(small_detector):
    from tactile_grasp.perception.metrics import BoxSet, evaluate_detections

    f, b, lab = synthetic_set(100, seed=77)
    dets = [d.to_boxset() for d in small_detector.detect_batch(f)]
    m = evaluate_detections([BoxSet(x, y) for x, y in zip(b, lab)], dets, NAMES)
    assert m.map50 > 0.8


def test_single_and_batch_agree_and_traced_matches_eager(small_detector):
    f, _, _ = synthetic_set(5, seed=5)
    batch = small_detector.detect_batch(f)
    for i in range(5):
        one = small_detector.detect(f[i])
        np.testing.assert_allclose(one.boxes, batch[i].boxes, atol=1e-5)
        np.testing.assert_array_equal(one.labels, batch[i].labels)
    with torch.inference_mode():
        eager = small_detector.model(torch.from_numpy(f)).numpy()
    np.testing.assert_allclose(small_detector.raw(f), eager, atol=1e-4)


def test_single_frame_net_matches_eager_network(small_detector):
    """The numpy batch-1 network gives the eager torch head (NaN taxels included)."""
    f, _, _ = synthetic_set(6, seed=11)
    f[2, 4, 5] = np.nan
    f[3, 0, :, 1] = np.nan
    with torch.inference_mode():
        eager = small_detector.model(torch.from_numpy(f)).numpy()
    nb5 = 5 * CFG.boxes_per_cell + CFG.n_classes
    for i in range(len(f)):
        cells, frame = small_detector._single(f[i])
        np.testing.assert_allclose(cells, eager[i, ..., :nb5].reshape(-1, nb5), atol=1e-4)
        np.testing.assert_allclose(frame, eager[i, 0, 0, nb5:], atol=1e-4)


@pytest.mark.parametrize("method,frame_class", [("hard", False), ("gaussian", True)])
def test_single_and_batch_agree_for_other_decoders(small_detector, method, frame_class):
    det = small_detector.with_nms(method, 0.5, frame_class=frame_class)
    f, _, _ = synthetic_set(8, seed=12)
    batch = det.detect_batch(f)
    for i in range(len(f)):
        one = det.detect(f[i])
        assert len(one) == len(batch[i])
        np.testing.assert_allclose(one.boxes, batch[i].boxes, atol=1e-5)
        np.testing.assert_allclose(one.scores, batch[i].scores, atol=1e-5)
        np.testing.assert_array_equal(one.labels, batch[i].labels)


def test_nan_taxels_accepted(small_detector):
    f, _, _ = synthetic_set(1, seed=9)
    f[0, 3, 3] = np.nan
    d = small_detector.detect(f[0])
    assert np.all(np.isfinite(d.boxes))


def test_checkpoint_roundtrip_and_mismatch(small_detector, tmp_path):
    p = small_detector.save(tmp_path / "d.pt")
    d2 = Detector.load(p, pad=PAD, class_names=NAMES)
    f, _, _ = synthetic_set(3, seed=11)
    for x in f:
        np.testing.assert_allclose(d2.detect(x).boxes, small_detector.detect(x).boxes, atol=1e-6)
    other_pad = {**PAD, "name": "other", "rows": 32, "cols": 32, "pitch_m": 0.5e-3}
    with pytest.raises(CheckpointError, match="pad"):
        Detector.load(p, pad=other_pad)
    with pytest.raises(CheckpointError, match="classes"):
        Detector.load(p, class_names=("a", "b", "c"))
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError):
        Detector.load(bad)
    torch.save({"format": "something/else"}, tmp_path / "other.pt")
    with pytest.raises(CheckpointError, match="format"):
        Detector.load(tmp_path / "other.pt")
    with pytest.raises(CheckpointError, match="does not exist"):
        Detector.load(tmp_path / "missing.pt")
    # every with_nms setting survives the round trip (alternatives was lost)
    alt = small_detector.with_nms(alternatives=True).save(tmp_path / "alt.pt")
    assert Detector.load(alt).alternatives is True
    # a pad record the caller gives is checked, not a KeyError / ValueError
    with pytest.raises(InputError, match=r"pad=.*missing pitch_m"):
        Detector.load(p, pad={"rows": 16, "cols": 16})
    with pytest.raises(InputError, match=r"pad\['pitch_m'\]='abc'"):
        Detector.load(p, pad={**PAD, "pitch_m": "abc"})
    with pytest.raises(InputError, match=r"pad\['pitch_m'\]=1"):
        Detector.load(p, pad={**PAD, "pitch_m": 1.0})  # mm typed as m
    # a checkpoint whose records disagree with its own network names the file
    ck = torch.load(p, weights_only=True)
    torch.save({**ck, "class_names": ["a", "b"]}, tmp_path / "few.pt")
    with pytest.raises(CheckpointError, match=r"few\.pt is inconsistent.*class_names"):
        Detector.load(tmp_path / "few.pt")


def test_a_checkpoint_without_its_records_is_a_checkpoint_error(small_detector, tmp_path):
    # a file with the format tag but without "pad" / "class_names" raised a bare KeyError
    ck = torch.load(small_detector.save(tmp_path / "d.pt"), weights_only=True)
    for key in ("pad", "class_names", "model_config", "state_dict"):
        torch.save({k: v for k, v in ck.items() if k != key}, tmp_path / "cut.pt")
        with pytest.raises(CheckpointError, match=rf"cut\.pt is incomplete: no {key}"):
            Detector.load(tmp_path / "cut.pt")
    nameless = {k: v for k, v in ck["pad"].items() if k != "name"}  # a bare KeyError 'name'
    for pad in ({"name": "x", "rows": 8}, "fingertip_16x16", nameless):
        torch.save({**ck, "pad": pad}, tmp_path / "pad.pt")
        with pytest.raises(CheckpointError, match=r"pad\.pt is inconsistent: pad="):
            Detector.load(tmp_path / "pad.pt")
    assert Detector.load(tmp_path / "d.pt").pad == small_detector.pad  # kept whole


def test_wrong_frame_shape(small_detector):
    with pytest.raises(ShapeError, match="frame") as info:
        small_detector.detect(np.zeros((8, 8, 3)))
    assert "(16, 16, 3)" in str(info.value)
    with pytest.raises(ShapeError, match="frame"):
        small_detector.detect(np.zeros((16, 16)))
    with pytest.raises(ShapeError, match="frames"):
        small_detector.detect_batch(np.zeros((16, 16, 3)))
    with pytest.raises(InputError):
        small_detector.detect(np.full((16, 16, 3), np.inf))


def test_bad_config():
    with pytest.raises(InputError, match="rows"):
        ModelConfig(rows=15)
    with pytest.raises(InputError, match="epochs"):
        TrainConfig(epochs=0)
    with pytest.raises(InputError):
        yolo_loss(
            _model(),
            torch.zeros(1, 8, 8, 13),
            encode_targets([np.zeros((0, 4))], [np.zeros(0, int)], CFG),
            target="bogus",
        )


def test_train_command_on_cached_frames(tmp_path, capsys):
    import json

    from tactile_grasp.cli import main
    from tactile_grasp.perception.detector.data import FrameSet

    f, b, lab = synthetic_set(64, seed=2)
    cache = FrameSet(f, tuple(b), tuple(lab), NAMES, {**PAD, "normal_range_N": 0.1}, ("x",) * 64)
    cache.save(tmp_path / "frames.npz")
    out = tmp_path / "det.pt"
    rc = main(
        [
            "train",
            "detector",
            "--cache",
            str(tmp_path / "frames.npz"),
            "--epochs",
            "2",
            "--val-n",
            "0",
            "--threads",
            "1",
            "--out",
            str(out),
            "--no-progress",
            "--json",
        ]
    )
    assert rc == 0
    data = json.loads(capsys.readouterr().out)
    assert data["n_frames"] == 64 and data["epochs"] == 2
    rec = json.loads(out.with_suffix(".json").read_text())
    assert rec["seed"] == 0 and len(rec["history"]) == 2
    assert Detector.load(out, class_names=NAMES).shape == (16, 16)


def test_training_jitter_stays_in_the_angle_bins_and_on_the_offset_grid():
    from tactile_grasp.perception.detector.data import (
        DEFAULT_ANGLES,
        JITTER_LATERAL,
        sweep_samples,
    )

    objs = ("hex_key", "button_round")
    plain = sweep_samples("train", seed=3, objects=objs)
    jit = sweep_samples("train", seed=3, objects=objs, jitter=True)
    again = sweep_samples("train", seed=3, objects=objs, jitter=True)
    assert len(plain) == len(jit) and jit == again  # same list, seeded draws
    half = 0.5 * (DEFAULT_ANGLES[1] - DEFAULT_ANGLES[0])
    d_ang = np.array([j["angle"] - p["angle"] for p, j in zip(plain, jit)])
    assert np.all(np.abs(d_ang) <= half + 1e-12) and np.std(d_ang) > 0.3 * half
    for p, j in zip(plain, jit):
        assert j["offset"] == p["offset"] and j["load"] == p["load"]
        if p["object"] == "hex_key":
            assert abs(j["lateral"]) <= JITTER_LATERAL
        else:  # buttons keep their 2-D grid
            assert j["lateral"] == p["lateral"]
    assert np.std([j["lateral"] for j in jit if j["object"] == "hex_key"]) > 0.2e-3


def test_hex_star_confusion_counts_swaps_over_key_detections():
    from tactile_grasp.perception.detector.evaluate import hex_star_confusion

    labels = ["hex_key", "star_key", "knob", "background"]
    # rows: truth, columns: detected (the last: missed); 1 swap each way in 10 + 10
    cm = [[9, 1, 0, 3], [1, 9, 0, 0], [0, 0, 5, 0], [0, 0, 0, 0]]
    assert hex_star_confusion({"labels": labels, "matrix": cm}) == pytest.approx(0.1)
    # nothing matched a key box: no figure (not a 0 % that meets the target)
    cm = [[0, 0, 0, 4], [0, 0, 0, 4], [0, 0, 5, 0], [0, 0, 0, 0]]
    assert np.isnan(hex_star_confusion({"labels": labels, "matrix": cm}))


def test_wilson_interval_matches_hand_values():
    from tactile_grasp._bootstrap import wilson_interval

    # (k, n) -> interval from the closed form by hand: centre (k + z^2/2)/(n + z^2),
    # half-width z sqrt(k (n - k)/n + z^2/4)/(n + z^2)
    z = 1.959963984540054
    for k, n in ((0, 200), (13, 992), (5, 20), (20, 20)):
        c = (k + z * z / 2) / (n + z * z)
        h = z * np.sqrt(k * (n - k) / n + z * z / 4) / (n + z * z)
        assert wilson_interval(k / n, n) == pytest.approx([max(c - h, 0), min(c + h, 1)], abs=1e-12)
    assert wilson_interval(0.0, 200) == pytest.approx([0.0, 0.018845], abs=1e-6)  # z^2/(n + z^2)
    assert wilson_interval(13 / 992, 992) == pytest.approx(
        [0.0077, 0.0223], abs=5e-5
    )  # as in detector_default.md
    assert np.isnan(wilson_interval(0.0, 0)).all()


def test_hex_star_interval_counts_frames_and_is_not_zero_width_at_no_swaps():
    """The confusion's interval: the same rate as :func:`hex_star_confusion` on the
    summed matrix, a Wilson interval on the frames' Kish effective size (a frame's boxes
    fully correlated), and a non-zero upper end when nothing was swapped."""
    from tactile_grasp._bootstrap import wilson_interval
    from tactile_grasp.perception.detector.evaluate import hex_star_confusion_interval
    from tactile_grasp.perception.metrics import BoxSet

    names = ["hex_key", "star_key", "knob"]
    a, b = [1.0, 1.0, 5.0, 5.0], [8.0, 8.0, 12.0, 12.0]

    def frame(truth, said):
        t = BoxSet(np.array([a, b][: len(truth)]), np.array(truth))
        d = BoxSet(np.array([a, b][: len(said)]), np.array(said), np.full(len(said), 0.9))
        return t, d

    # 40 frames with two hex boxes (one with both swapped), 60 with one star box, 20 knob
    pairs = [frame([0, 0], [1, 1])] + [frame([0, 0], [0, 0])] * 39
    pairs += [frame([1], [1])] * 60 + [frame([2], [2])] * 20
    truths, dets = zip(*pairs)
    got = hex_star_confusion_interval(truths, dets, names)
    # Kish: (40 x 2 + 60)^2 / (40 x 4 + 60) = 89.1 frames' worth, not 100
    assert got == pytest.approx(wilson_interval(2 / 140, 140**2 / 220), abs=1e-15)
    clean = [frame([0, 0], [0, 0])] * 40 + [frame([1], [1])] * 60
    lo, hi = hex_star_confusion_interval(*zip(*clean), names)
    assert lo == 0.0 and hi == pytest.approx(wilson_interval(0.0, 140**2 / 220)[1]) and hi > 0.03
    assert np.isnan(hex_star_confusion_interval(*zip(*[frame([2], [2])] * 5), names)).all()
    assert np.isnan(hex_star_confusion_interval(truths, dets, ["a", "b", "c"])).all()


def test_a_file_that_is_no_checkpoint_and_a_missing_frame_are_said(tmp_path):
    bad = tmp_path / "fake.pt"
    bad.write_text("hello")
    with pytest.raises(CheckpointError, match="not a torch.save file"):
        Detector.load(bad)
    for path in (5, None, ["a.pt"]):  # was Path()'s TypeError, naming no argument
        with pytest.raises(InputError, match="path=.*: expected a checkpoint file path"):
            Detector.load(path)
    with pytest.raises(InputError, match="frame=None: expected a TactileFrame"):
        Detector.pretrained().detect(None)


def test_with_nms_without_a_method_keeps_the_nms():
    det = Detector.pretrained().with_nms("hard", 0.4)
    other = det.with_nms(verify_exact=True)
    assert (other.nms_method, other.nms_threshold, other.verify_exact) == ("hard", 0.4, True)
    assert det.verify_exact is False  # a copy


def test_train_on_a_store_validates_on_its_val_split_or_says_why_not(tmp_path, capsys):
    # an unreadable val split used to be skipped in silence ("validation": null, no
    # PR curve, rc 0), --val-n 0 validated on the whole split and -3 on all but 3 frames
    import json
    from pathlib import Path

    from tactile_grasp.cli import main
    from tactile_grasp.perception.detector.data import load_store

    data = tmp_path / "ds"
    flags = ["--objects", "button_round", "--step-mm", "8", "--loads", "2", "--angles-deg", "0"]
    assert main(["dataset", "--out", str(data), *flags, "--no-progress"]) == 0
    capsys.readouterr()
    train = ["train", "detector", "--data", str(data), "--epochs", "1", "--threads", "1"]
    train += ["--no-progress", "--json"]
    assert main([*train, "--out", str(tmp_path / "a.pt")]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert set(rec["validation"]) >= {"map50", "precision"} and Path(rec["pr_png"]).is_file()
    assert json.loads((tmp_path / "a.json").read_text())["validation"]["data"]["n_frames"] == 2
    # the store's val split lies on the training grid (other noise seeds): "off-grid"
    # was said of it
    summary = (tmp_path / "a.md").read_text()
    assert "off-grid" not in summary and "the training grid, other noise seeds" in summary
    assert main([*train, "--out", str(tmp_path / "b.pt"), "--val-n", "0"]) == 0
    assert json.loads(capsys.readouterr().out)["validation"] is None
    assert main([*train, "--out", str(tmp_path / "c.pt"), "--val-n", "-3"]) == 2
    assert "--val-n=-3" in capsys.readouterr().err
    for bad in (0, -5, 2.5):
        with pytest.raises(InputError, match="limit"):
            load_store(data, "val", limit=bad)
    assert len(load_store(data, "val", limit=1)) == 1
    (data / "val-00000.h5").unlink()
    assert main([*train, "--out", str(tmp_path / "d.pt")]) == 2
    assert "val-00000.h5: file is missing" in capsys.readouterr().err


def test_a_limited_store_split_spreads_over_its_objects(tmp_path, capsys):
    # a split is stored object by object: limit=30 of the 60 val frames (hex_key 56,
    # then button_round 4) read the first 30, all hex_key, so train detector --data's
    # --val-n validated on the first objects of the catalogue alone (the default data
    # set's --val-n 400: screwdriver 344, no star key, no knob)
    from collections import Counter

    from tactile_grasp.cli import main
    from tactile_grasp.perception.detector.data import load_store

    data = tmp_path / "ds"
    flags = ["--objects", "hex_key", "button_round", "--step-mm", "6", "--no-progress"]
    assert main(["dataset", "--out", str(data), *flags]) == 0
    capsys.readouterr()
    full = load_store(data, "val")
    assert Counter(full.objects) == {"hex_key": 56, "button_round": 4}
    part = load_store(data, "val", limit=30)
    want = np.arange(30) * 60 // 30  # every second frame
    assert Counter(part.objects) == {"hex_key": 28, "button_round": 2}
    np.testing.assert_array_equal(part.forces, full.forces[want])
    assert part.objects == tuple(full.objects[i] for i in want)
    for i, k in enumerate(want):
        np.testing.assert_array_equal(part.boxes[i], full.boxes[k])
        np.testing.assert_array_equal(part.labels[i], full.labels[k])
    assert part.meta["n_frames"] == 30 and part.meta["split_frames"] == 60
    assert len(load_store(data, "val", limit=60)) == 60  # all of it, as it is
    assert "split_frames" not in load_store(data, "val", limit=99).meta


def test_a_frame_cache_reads_back_whole_and_a_damaged_one_is_a_data_error(tmp_path, capsys):
    # a truncated cache was zipfile.BadZipFile's traceback out of train detector
    # --cache (exit 1), a bad CRC the same, an .npy under the name a TypeError
    import zipfile

    from tactile_grasp.cli import main
    from tactile_grasp.exceptions import DataError
    from tactile_grasp.perception.detector.data import FrameSet

    rng = np.random.default_rng(3)
    forces = rng.normal(size=(6, 16, 16, 3)).astype(np.float32)
    forces[2, 3, 4] = np.nan  # a dead taxel
    boxes = tuple(np.array([[1.0, 2.0, 5.0, 7.5]] * (i % 3)).reshape(-1, 4) for i in range(6))
    labels = tuple(np.full(len(b), i % 7, np.int64) for i, b in enumerate(boxes))
    pad = {"name": "fingertip_16x16", "rows": 16, "cols": 16, "pitch_m": 1e-3}
    fs = FrameSet(forces, boxes, labels, ("a", "b"), pad, tuple("abcdef"), {"seed": 3})
    path = fs.save(tmp_path / "set.npz")
    back = FrameSet.load(path)
    np.testing.assert_array_equal(back.forces, forces)  # NaN where it was
    assert [b.tolist() for b in back.boxes] == [b.tolist() for b in boxes]
    assert [x.tolist() for x in back.labels] == [x.tolist() for x in labels]
    assert (back.class_names, back.pad, back.objects, back.meta) == (
        fs.class_names,
        pad,
        fs.objects,
        {"seed": 3},
    )
    raw = path.read_bytes()
    (tmp_path / "cut.npz").write_bytes(raw[: len(raw) // 2])
    flipped = bytearray(raw)
    with zipfile.ZipFile(path) as z:
        info = z.getinfo("forces.npy")
    at = info.header_offset + 30 + len(info.filename) + len(info.extra) + 100
    flipped[at : at + 4] = bytes(255 - b for b in flipped[at : at + 4])
    (tmp_path / "crc.npz").write_bytes(bytes(flipped))
    np.save(tmp_path / "one.npy", forces)
    (tmp_path / "one.npz").write_bytes((tmp_path / "one.npy").read_bytes())
    with np.load(path) as z:
        parts = {k: z[k] for k in z.files}
    np.savez(tmp_path / "short.npz", **{**parts, "counts": parts["counts"][:-1]})
    for name in ("cut.npz", "crc.npz", "one.npz", "short.npz"):
        with pytest.raises(DataError, match=f"cannot read frame cache .*{name}"):
            FrameSet.load(tmp_path / name)
    out = str(tmp_path / "m.pt")
    args = ["train", "detector", "--epochs", "1", "--no-progress", "--out", out]
    assert main([*args, "--cache", str(tmp_path / "cut.npz")]) == 2
    assert "cannot read frame cache" in capsys.readouterr().err


def test_train_detector_refuses_outputs_that_would_write_over_one_another(
    tmp_path, capsys, monkeypatch
):
    # --out det.json wrote the checkpoint, then its record over it: "checkpoint:
    # det.json   record: det.json", exit 0, and no weights left to load
    import json

    from tactile_grasp.cli import main
    from tactile_grasp.perception.detector import Detector

    monkeypatch.chdir(tmp_path)  # short paths: the messages shorten long ones
    flags = ["--objects", "button_round", "--step-mm", "8", "--loads", "2", "--no-progress"]
    assert main(["dataset", "--out", "ds", *flags]) == 0
    capsys.readouterr()
    train = ["train", "detector", "--data", "ds", "--epochs", "1", "--no-progress"]
    for name in ("det.json", "det.MD"):
        assert main([*train, "--out", name]) == 2
        err = capsys.readouterr().err
        assert f"--out='{name}'" in err and "not ending in .json or .md" in err
        assert not (tmp_path / name).exists()
    # --pr-png ends in .png: a checkpoint of that name
    assert main([*train, "--out", "det.png", "--pr-png", "det.png"]) == 2
    assert "--pr-png='det.png'" in capsys.readouterr().err
    assert not (tmp_path / "det.png").exists()
    assert main([*train, "--out", "det.pt", "--cache", "det.md"]) == 2
    assert "--cache='det.md'" in capsys.readouterr().err
    assert not (tmp_path / "det.pt").exists()
    assert main([*train, "--out", "det.pt", "--val-n", "0"]) == 0  # the three of them
    assert Detector.load(tmp_path / "det.pt").class_names  # the weights, not their record
    assert json.loads((tmp_path / "det.json").read_text())["data"]["source"] == "store"


def test_train_detector_names_init_and_oversample_flags_checked_against_the_frames(
    tmp_path, capsys, monkeypatch
):
    # an --init checkpoint of another pad was a CheckpointError without the flag (and
    # without --data only after the minutes of simulated frames); --oversample foo=2
    # with --data said "oversample='foo'", not the flag
    import json

    from tactile_grasp.cli import main
    from tactile_grasp.perception.detector import data as data_mod

    monkeypatch.chdir(tmp_path)
    pad = {"name": "my12", "rows": 12, "cols": 12, "pitch_m": 1.25e-3, "E_Pa": 5e5}
    pad.update(nu=0.49, thickness_m=3e-3, normal_range_N=0.5, shear_range_N=0.25)
    pad.update(oversample=3, edge_radius_m=1e-3)
    (tmp_path / "my12.json").write_text(json.dumps(pad))
    flags = ["--objects", "button_round", "--step-mm", "8", "--loads", "2", "--no-progress"]
    assert main(["dataset", "--out", "ds", *flags]) == 0
    assert main(["dataset", "--out", "ds12", "--pad", "my12.json", *flags]) == 0
    capsys.readouterr()
    train = ["train", "detector", "--epochs", "1", "--val-n", "0", "--no-progress"]
    assert main([*train, "--data", "ds12", "--out", "m12.pt"]) == 0
    capsys.readouterr()
    assert main([*train, "--data", "ds", "--out", "a.pt", "--init", "m12.pt"]) == 2
    err = capsys.readouterr().err
    assert "--init='m12.pt'" in err and "'my12'" in err and "fingertip_16x16" in err

    def no_frames(*a, **k):
        raise AssertionError("frames simulated before --init was checked")

    monkeypatch.setattr(data_mod, "simulate_frames", no_frames)
    assert main([*train, "--out", "b.pt", "--init", "m12.pt"]) == 2
    err = capsys.readouterr().err
    assert "--init='m12.pt'" in err and "'my12'" in err
    assert main([*train, "--data", "ds", "--out", "c.pt", "--oversample", "foo=2"]) == 2
    err = capsys.readouterr().err
    assert "--oversample='foo'" in err and "button_round" in err
    assert not any((tmp_path / n).exists() for n in ("a.pt", "b.pt", "c.pt"))


def test_train_detector_names_data_that_is_no_data_set(tmp_path, capsys, monkeypatch):
    # was "nosuch/manifest.json not found: ...", without the flag
    from tactile_grasp.cli import main

    monkeypatch.chdir(tmp_path)
    (tmp_path / "empty").mkdir()
    (tmp_path / "a_file").write_text("x")
    train = ["train", "detector", "--epochs", "1", "--no-progress", "--out", "d.pt"]
    for data, why in (("empty", "no manifest.json"), ("nosuch", "does not exist")):
        assert main([*train, "--data", data]) == 2
        err = capsys.readouterr().err
        assert f"--data='{data}': expected a data set directory" in err and why in err
    assert main([*train, "--data", "a_file"]) == 2
    assert "--data='a_file'" in capsys.readouterr().err


def test_simulate_frames_refuses_counts_and_seeds_it_cannot_honour(capsys):
    # n_frames beyond the split was cut to its size in silence (1636 for 10**6; the eval
    # command printed "on 1636 fresh frames" for --n 5000), 2.7 became 2, and seed -1
    # was numpy's unnamed ValueError
    from tactile_grasp.cli import main
    from tactile_grasp.perception.detector.data import simulate_frames, sweep_samples

    n = len(sweep_samples("test", seed=1))
    with pytest.raises(InputError, match=rf"n_frames=1000000: expected at most {n}"):
        simulate_frames("test", seed=1, n_frames=10**6)
    with pytest.raises(InputError, match="n_frames=2.7"):
        simulate_frames("test", seed=1, n_frames=2.7)
    with pytest.raises(InputError, match="seed=-1"):
        simulate_frames("test", seed=-1, n_frames=3)
    assert main(["eval", "detector", "--n", str(n + 1), "--no-progress"]) == 2
    assert f"--n={n + 1}: expected at most {n}" in capsys.readouterr().err


def test_gravity_modes_change_the_gravity_share_and_nothing_else():
    from tactile_grasp.perception.detector.data import sweep_samples

    objs = ("screwdriver", "button_round")
    held = sweep_samples("test", seed=4, objects=objs)
    for mode in ("none", "any", "mixed"):
        other = sweep_samples("test", seed=4, objects=objs, gravity=mode)
        # the gravity draws come from a stream of their own: poses, loads, seeds stay
        strip = [{k: v for k, v in s.items() if k != "gravity"} for s in other]
        assert strip == [{k: v for k, v in s.items() if k != "gravity"} for s in held]
    assert {s["gravity"] for s in held} == {(1.0, 0.0)}
    assert {s["gravity"] for s in sweep_samples("test", seed=4, objects=objs, gravity="none")} == {
        (0.0, 0.0)
    }
    g = np.array(
        [s["gravity"] for s in sweep_samples("train", seed=4, objects=objs, gravity="any")]
    )
    assert g[:, 0].min() >= 0.0 and g[:, 0].max() <= 1.0 and np.ptp(g[:, 1]) > 5.0
    mixed = [s["gravity"] for s in sweep_samples("train", seed=4, objects=objs, gravity="mixed")]
    share = np.mean([m == (1.0, 0.0) for m in mixed])
    assert 0.4 < share < 0.6  # half held, half any
    with pytest.raises(InputError, match="gravity='up'"):
        sweep_samples("test", seed=4, objects=objs, gravity="up")


@pytest.mark.parametrize("share, phi", [(1.0, 0.0), (0.5, np.pi / 2), (0.8, 2.0), (0.0, 0.0)])
def test_the_gravity_share_is_the_frames_shear_and_torsion(share, phi):
    # a level tool held by two pads: each carries half its in-plane weight s m g / 2 as
    # shear in the drawn direction, and the across-axis part's moment about the grasp
    from tactile_grasp.objects import get_object
    from tactile_grasp.perception.detector.data import GRAVITY, _render, render_setup

    pad, _, _, index = render_setup("fingertip_16x16", None)
    obj = get_object("screwdriver")
    a, d = 0.4, 0.003  # near the COG at a firm grip: the pad sticks (no gross slip)
    sample = {
        "object": "screwdriver",
        "surface": obj.contact_surfaces[0].name,
        "offset": d,
        "lateral": 0.0,
        "angle": a,
        "load": 4.0,
        "seed": 1,
        "gravity": (share, phi),
    }
    f = _render(sample, pad, None, index)[0].astype(float)  # the ideal frame: no clipping
    from tactile_grasp.sensor import TactileFrame

    frame = TactileFrame(forces=f, pad=pad)
    w = share * obj.mass * GRAVITY / 2.0
    across, along = np.array([np.sin(a), -np.cos(a)]), np.array([np.cos(a), np.sin(a)])
    want = w * (np.cos(phi) * across + np.sin(phi) * along)
    np.testing.assert_allclose(frame.total_force[:2], want, atol=2e-3)
    assert frame.torsion == pytest.approx(w * np.cos(phi) * d, abs=2e-5)


def test_a_sample_the_pad_cannot_carry_is_listed_not_rendered(monkeypatch, capsys):
    # a screwdriver's shaft end at the pad's corner: 2 N on that sliver needs more than
    # the simulator's indentation limit (it ended the shipped recipe's training run)
    from tactile_grasp.perception.detector import data

    bad = {
        "object": "screwdriver",
        "surface": "shaft",
        "offset": 0.020778518859178807,
        "lateral": -0.00043668718482973344,
        "angle": 1.2300110816106218,
        "load": 2.0,
        "seed": 6944137307243512483,
        "gravity": (1.0, 0.0),
    }
    good = dict(bad, offset=0.0, lateral=0.0, angle=0.3)
    monkeypatch.setattr(data, "sweep_samples", lambda *a, **k: [dict(good), dict(bad)])
    fs = data.simulate_frames("train", seed=0)
    assert len(fs) == 1 and list(fs.objects) == ["screwdriver"]
    (skip,) = fs.meta["skipped"]
    assert skip["index"] == 1 and skip["offset"] == pytest.approx(bad["offset"], abs=1e-6)
    assert "indent" in skip["reason"] and fs.meta["n_frames"] == 1
    assert "1 of 2 train samples skipped" in capsys.readouterr().err


def test_mixed_faults_draw_each_samples_preset_by_its_weight(monkeypatch):
    from tactile_grasp.perception.detector import data
    from tactile_grasp.sensor import get_faults

    seen = []

    def fake(sample, pad, config, index, mass=None):
        seen.append(config)
        return np.zeros((pad.rows, pad.cols, 3), np.float32), np.zeros((0, 4)), np.zeros(0)

    monkeypatch.setattr(data, "_render", fake)
    fs = data.simulate_frames("train", seed=2, objects=("hex_key",), faults="mixed")
    assert fs.meta["faults"] == "mixed" and len(seen) == len(fs) > 300
    assert fs.meta["fault_mix"] == data.FAULT_MIX  # the record says which mix
    for name, w in data.FAULT_MIX.items():
        share = np.mean([c == get_faults(name) for c in seen])
        assert abs(share - w) < 4.0 * np.sqrt(w * (1 - w) / len(seen)), (name, share)
    first, seen[:] = list(seen), []
    data.simulate_frames("train", seed=2, objects=("hex_key",), faults="mixed")
    assert seen == first  # seeded
    with pytest.raises(InputError, match="faults='mixed'"):
        data.simulate_frames("test", seed=2, n_frames=2, faults="mixed", grip_frames=2)


@pytest.mark.parametrize("phi", [0.0, np.pi / 2, 2.0, -0.7])
def test_the_gravity_torsion_is_the_weights_moment_at_the_cog(monkeypatch, phi):
    # the torsion handed to the simulator is (c x F)_z of the share F at the COG c (pad
    # frame, about the grasp line), on every pinched surface: the rolled keys' COG lies
    # off their edge's line, where the along-axis part of the weight has a lever arm
    from tactile_grasp.objects import get_object
    from tactile_grasp.perception.detector import data

    got = {}

    def fake(pad, obj, *, tangential_force, torsion, **kw):
        got["F"], got["M"] = np.asarray(tangential_force), torsion
        raise RuntimeError("captured")

    monkeypatch.setattr("tactile_grasp.sensor.simulate", fake)
    pad, _, _, index = data.render_setup("fingertip_16x16", None)
    for name in ("screwdriver", "hex_key", "star_key", "knob_eccentric"):
        obj = get_object(name)
        for cs in obj.contact_surfaces:
            d, a = 0.004, 0.5
            sample = {"object": name, "surface": cs.name, "offset": d, "angle": a,
                      "load": 2.0, "seed": 0, "gravity": (0.7, phi)}  # fmt: skip
            with pytest.raises(RuntimeError, match="captured"):
                data._render(sample, pad, None, index)
            kw = {"pad_size": pad.size} if getattr(cs, "needs_pad_size", False) else {}
            T = obj.pose_on_pad(surface=cs.name, offset=d, angle=a, **kw)
            c = (T @ np.append(obj.cog_in_object, 1.0))[:2]
            F = got["F"]
            w = 0.7 * obj.mass * data.GRAVITY / 2.0
            assert np.hypot(*F) == pytest.approx(w)
            assert got["M"] == pytest.approx(c[0] * F[1] - c[1] * F[0], abs=1e-9), (name, cs.name)


def test_a_frame_cache_is_written_whole_under_the_name_given(tmp_path, monkeypatch):
    """``--cache frames.cache`` was written as ``frames.cache.npz`` (numpy adds the
    suffix to a name), never read back; and a run stopped while it wrote the cache left
    a truncated one under the name, refused by the next run."""
    from tactile_grasp.perception.detector.data import FrameSet

    f, b, lab = synthetic_set(4, seed=2)
    cache = FrameSet(f, tuple(b), tuple(lab), NAMES, {**PAD, "normal_range_N": 0.1}, ("x",) * 4)
    path = cache.save(tmp_path / "frames.cache")
    assert path == tmp_path / "frames.cache" and os.listdir(tmp_path) == ["frames.cache"]
    np.testing.assert_array_equal(FrameSet.load(path).forces, f.astype(np.float32))

    def stopped(fh, **arrays):  # Ctrl-C halfway through the archive
        fh.write(b"PK\x03\x04 half an archive")
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez_compressed", stopped)
    with pytest.raises(KeyboardInterrupt):
        cache.save(tmp_path / "new.npz")
    assert os.listdir(tmp_path) == ["frames.cache"]  # no new.npz, no temporary
