"""The shipped detector weights on fresh simulated frames; the train/eval commands."""

import json
import math

import numpy as np
import pytest

from tactile_grasp.exceptions import CheckpointError, ShapeError
from tactile_grasp.perception.detector import DEFAULT_WEIGHTS, Detector

pytestmark = pytest.mark.skipif(not DEFAULT_WEIGHTS.exists(), reason="no shipped weights")


@pytest.fixture(scope="module")
def detector():
    return Detector.pretrained()


@pytest.fixture(scope="module")
def fresh():
    from tactile_grasp.perception.detector.data import simulate_frames

    # a test-split seed of its own (the eval command defaults to 1)
    return simulate_frames("test", seed=4242, n_frames=280)


def test_pretrained_matches_catalogue_and_pad(detector):
    from tactile_grasp.objects import OBJECT_NAMES
    from tactile_grasp.sensor import get_pad

    assert detector.class_names == tuple(OBJECT_NAMES)
    Detector.pretrained(pad=get_pad("fingertip_16x16"), class_names=OBJECT_NAMES)
    rec = detector.training
    assert rec["seed"] == 0 and "command" in rec and rec["data"]["source"] in ("simulator", "store")


def test_pretrained_for_another_pad_or_classes_fails():
    with pytest.raises(CheckpointError, match="uskin_4x4"):
        Detector.pretrained(pad="uskin_4x4")
    with pytest.raises(CheckpointError, match="classes"):
        Detector.pretrained(class_names=("button_rect", "hex_key"))


def test_wrong_frame_shape_is_clear(detector):
    with pytest.raises(ShapeError) as info:
        detector.detect(np.zeros((4, 4, 3)))
    assert "(16, 16, 3)" in str(info.value) and "fingertip_16x16" in str(info.value)


def test_a_frame_of_another_pad_geometry_is_refused(detector):
    # 16 x 16 taxels at 2 mm: the shape passes, but a hex key edge read at this pitch was
    # named the star key at 0.99 before
    from dataclasses import replace

    from tactile_grasp.exceptions import InputError
    from tactile_grasp.sensor import get_pad, simulate

    pad = get_pad("fingertip_16x16")
    wide = replace(pad, name="my16_2mm", pitch=2 * pad.pitch)
    fr = simulate(wide, "hex_key", surface="long_arm_edge", normal_force=3.0, angle=0.4, seed=1)
    with pytest.raises(InputError, match=r"frame\.pad=.*my16_2mm.*2 mm.*fingertip_16x16"):
        detector.detect(fr)
    ok = simulate(pad, "hex_key", surface="long_arm_edge", normal_force=3.0, angle=0.4, seed=1)
    with pytest.raises(InputError, match=r"frames\[1\]\.pad"):
        detector.detect_batch([ok, fr])
    assert detector.detect(ok).names[0] == "hex_key"
    assert detector.detect(fr.forces).names  # a bare array carries no pad: not checked


def test_unloaded_and_invalid_frames_give_no_detections(detector, fresh, tmp_path):
    """The no-contact gate: frames of an unloaded pad read through the default preset
    (noise, offsets, dead taxels) and frames without valid taxels reach no network and
    get no boxes, with the reason; every fresh test frame (loads from 0.7 N) passes it
    and is detected as without the gate; a tensile (sign-flipped) frame is an error.
    Without the gate, the network boxes most unloaded frames (why the gate exists)."""
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.sensor import TactileSensor, get_faults, get_pad, simulate

    pad = get_pad("fingertip_16x16")
    assert detector.contact_gate
    assert detector.contact_noise == pytest.approx(math.hypot(0.02, 0.01) * pad.normal_range)
    from tactile_grasp.sensor import TactileFrame

    zero = TactileFrame(np.zeros((16, 16, 3)), pad)
    unloaded = [
        TactileSensor(pad, get_faults("default"), seed=s).read(zero).forces for s in range(40)
    ]
    for f in unloaded:
        d = detector.detect(f)
        assert len(d) == 0 and d.reason.startswith("no contact"), d.reason
    assert detector.detect(np.full((16, 16, 3), np.nan)).reason == "no valid taxels"
    off = detector.with_nms(detector.nms_method)
    off.contact_noise = None
    assert sum(len(off.detect(f).above(0.5)) > 0 for f in unloaded) >= 20
    # nothing of the fresh test split is gated, and the batch path gates alike
    assert not any(detector.no_contact(f) for f in fresh.forces)
    batch = np.stack([fresh.forces[0], unloaded[0].astype(np.float32)])
    got = detector.detect_batch(batch)
    assert len(got[0]) > 0 and got[0].reason == "" and len(got[1]) == 0
    assert got[1].reason.startswith("no contact")
    # the lightest press of the catalogue's widest contact still gets through
    light = simulate(pad, "button_irregular", normal_force=1.0, sensor="default", seed=3)
    assert detector.no_contact(light) == "" and "button_irregular" in detector.detect(light).names
    with pytest.raises(InputError, match="compressive"):
        detector.detect(light.forces * np.array([1.0, 1.0, -1.0]))
    with pytest.raises(InputError, match="a frame in mN"):  # was three button_irregular boxes
        detector.detect(light.forces * 1000.0)
    with pytest.raises(InputError, match="contact_gate"):
        Detector(detector.model, detector.class_names, detector.pad, contact_gate="yes")
    # the setting travels with a saved checkpoint
    plain = Detector(detector.model, detector.class_names, detector.pad, contact_gate=False)
    assert not Detector.load(plain.save(tmp_path / "d.pt")).contact_gate


def test_shipped_weights_on_fresh_frames(detector, fresh):
    from tactile_grasp.perception.detector.evaluate import evaluate_detector
    from tactile_grasp.perception.metrics import precision_recall_f1

    rep, truths, dets = evaluate_detector(detector, fresh, fps_frames=0, study_nms=False)
    # every class the 1 mm pad resolves reaches the 0.97 AP target
    for name in (
        "button_rect",
        "button_round",
        "button_irregular",
        "screwdriver",
        "knob_eccentric",
    ):
        assert rep["per_class"][name]["ap50"] >= 0.97, (name, rep["per_class"][name])
    # localisation, whatever the class: recall and precision at score 0.5
    agnostic = precision_recall_f1(truths, dets, class_aware=False)
    assert agnostic.recall >= 0.97 and agnostic.precision >= 0.97, agnostic
    # the known limit: the hex-key edge and the Torx-key lobe (line contacts). The
    # network alone confuses them on about 20 % of the key detections (mAP@0.5 0.933
    # on this set); the line-profile verifier brings that to 7.6 % and the mAP to
    # 0.961 (recorded), short of the 2 % and 0.97 targets
    assert rep["map50"] >= 0.95, rep["map50"]
    assert rep["hex_star_confusion"] <= 0.12, rep["hex_star_confusion"]
    plain = detector.with_nms(detector.nms_method, verify=False)
    rep0, _, _ = evaluate_detector(plain, fresh, fps_frames=0, study_nms=False)
    assert rep["map50"] >= rep0["map50"] + 0.015, (rep["map50"], rep0["map50"])
    assert rep["hex_star_confusion"] <= rep0["hex_star_confusion"] - 0.05
    vs = rep["verifier"]
    assert vs["decided"] >= 0.3 * vs["key_frames"] and vs["accuracy_decided"] >= 0.75, vs
    # YOLOv5's multi-label convention (the runner-up class as a second hypothesis)
    # lets the ambiguous line contacts count for both keys at their own confidence
    assert rep["multi_label"]["map50"] >= max(rep["map50"], 0.95), rep["multi_label"]


def test_alternatives_repeat_each_box_with_the_runner_up_class(detector, fresh):
    alt = detector.with_nms(detector.nms_method, alternatives=True)
    forces = fresh.forces  # all 280: hex/Torx frames are the ambiguous ones
    n_extra = 0
    for one, two in zip(detector.detect_batch(forces), alt.detect_batch(forces)):
        n = len(one)
        np.testing.assert_array_equal(two.boxes[:n], one.boxes)
        np.testing.assert_array_equal(two.labels[:n], one.labels)
        extra = len(two) - n
        assert 0 <= extra <= n
        n_extra += extra
        if extra:
            assert len(set(two.labels[n:].tolist())) == 1
            assert two.labels[n] != one.labels[0]  # a different class
            ratio = two.scores[n:] / one.scores[:extra]
            assert np.all(ratio <= 1.0 + 1e-12) and np.ptp(ratio) < 1e-9  # one p2/p1
    assert n_extra > 0  # some runner-up hypotheses reach min_score (else vacuous)
    # the one-frame path gives the same as the batch path
    a = alt.detect(forces[0])
    b = alt.detect_batch(forces[:1])[0]
    np.testing.assert_allclose(a.scores, b.scores)


def test_soft_nms_keeps_more_true_boxes_on_multi_contact_frames(detector, fresh):
    from tactile_grasp.perception.detector.evaluate import nms_study

    rep = nms_study(detector, fresh)
    assert rep["n_frames"] >= 1
    for soft in ("linear_0.5", "gaussian"):
        assert rep[soft]["recall_all_kept"] >= rep["hard_0.5"]["recall_all_kept"]
        assert rep[soft]["ap50"] >= rep["hard_0.5"]["ap50"] - 1e-9


def _key_line(name, surf, lateral):
    from tactile_grasp.objects import get_object
    from tactile_grasp.sensor import simulate

    o = get_object(name)
    off = float(np.mean(o.contact_surface(surf).sweep_range))
    return simulate(
        "fingertip_16x16", o, normal_force=2.0, surface=surf, offset=off, lateral=lateral
    ).forces


PAIR = (("hex_key", "long_arm_edge"), ("star_key", "long_arm_lobe"))


def test_hex_edge_and_torx_lobe_same_normal_row_when_centred_on_a_taxel_row():
    """Centred on a taxel row, both keys give one row of equal normal forces and no
    shear across it (ideal frames, same pose and load): no cue in that pose."""
    rows = [_key_line(n, s, 0.3e-3)[:, 8] for n, s in PAIR]  # cross-sections
    np.testing.assert_allclose(rows[0][:, 2], rows[1][:, 2], atol=2e-3)
    assert np.abs(rows[0][:, 1]).max() < 2e-3 and np.abs(rows[1][:, 1]).max() < 2e-3


def test_hex_edge_and_torx_lobe_differ_in_shear_across_a_taxel_boundary():
    """On a taxel boundary the two taxel rows carry the same normal forces for both
    keys, but the outward shear differs: the hex key's flats are inclined by 30 deg
    (|fy| / fn = tan 30 deg), the Torx lobe's flanks less (about 0.37 at 2 N)."""
    ratio, fn = [], []
    for n, s in PAIR:
        f = _key_line(n, s, 0.0)
        # the line runs along x (taxel columns) on the boundary of rows 7 and 8
        fn.append(f[7:9, :, 2].sum(axis=1))
        ratio.append(np.abs(f[7:9, :, 1].sum(axis=1)) / f[7:9, :, 2].sum(axis=1))
    np.testing.assert_allclose(fn[0], fn[1], rtol=1e-3)
    np.testing.assert_allclose(fn[0], [1.0, 1.0], rtol=1e-2)
    np.testing.assert_allclose(ratio[0], np.tan(np.deg2rad(30.0)), rtol=1e-2)
    assert np.all((ratio[1] > 0.3) & (ratio[1] < 0.45)), ratio[1]


def test_pose_known_oracle_separates_hex_edge_from_torx_lobe():
    """The information is in the noisy frames: knowing the pose, a likelihood-ratio
    test tells the hex edge from the Torx lobe far better than chance (0.5), on the
    shear alone too (recorded: 0.99 on all 240 samples of seed 1)."""
    from tactile_grasp.perception.detector.evaluate import hex_torx_oracle

    rep = hex_torx_oracle(seed=1, n=30)
    assert rep["n"] == 30
    assert rep["accuracy"]["all"] >= 0.9, rep
    assert rep["accuracy"]["shear"] >= 0.85, rep
    assert rep["accuracy"]["same_mass"] >= 0.85, rep


def test_offset_unknown_bound_is_below_the_oracle_and_exact_without_noise():
    """The Bayes test with the grasp offset integrated out: at zero white noise (the
    1 % offsets still in the frames) it names every sampled frame; at the default noise
    it is not right more often than the same test told the offset (recorded, 240 frames
    of seed 1: 0.954 against 0.983)."""
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.perception.detector.evaluate import hex_torx_bound

    quiet = hex_torx_bound(seed=1, n=4, noise=0.0)
    assert quiet["n"] == 4
    assert quiet["accuracy"]["offset_unknown"] == 1.0, quiet["accuracy"]
    rep = hex_torx_bound(seed=1, n=8)
    acc = rep["accuracy"]
    assert acc["offset_unknown"] <= acc["offset_known"], acc
    assert acc["offset_unknown"] >= 0.75, acc
    assert rep["confusion_floor"] == pytest.approx(0.5 * (1.0 - acc["offset_unknown"]))
    with pytest.raises(InputError, match="n"):
        hex_torx_bound(n=0)


@pytest.mark.parametrize(
    "centre, width", [(-0.0197, 3e-5), (-0.01925, 3e-5), (0.0004, 1e-4), (-0.01, 3e-3)]
)
def test_bound_integral_matches_a_gaussian_likelihood(centre, width):
    """The offset integral on a Gaussian log-likelihood in the offset, as narrow as a
    key end's (30 um) and as wide as a mid-arm one's (3 mm): the prior-averaged
    likelihood is the Gaussian's mass within the bins over their total width,
    analytically (erf)."""
    from scipy.special import erf

    from tactile_grasp.perception.detector.evaluate import _bound_log_like, offset_prior_bins

    bins = offset_prior_bins("hex_key", "long_arm_edge")
    assert bins.shape[1] == 2 and np.allclose(bins[:, 1] - bins[:, 0], 1e-3)
    k0 = 1e3  # an arbitrary peak log-likelihood: the integral must carry it

    def log_like(d):
        return k0 - 0.5 * ((d - centre) / width) ** 2

    z = (bins - centre) / (width * math.sqrt(2.0))
    mass = 0.5 * (erf(z[:, 1]) - erf(z[:, 0])).sum() * width * math.sqrt(2 * math.pi)
    want = k0 + math.log(mass / (1e-3 * len(bins)))
    got, best, peak = _bound_log_like(log_like, bins)
    assert got == pytest.approx(want, abs=0.05)
    assert got <= peak  # a mean never exceeds the largest value
    inside = ((bins[:, 0] <= centre) & (centre <= bins[:, 1])).any()
    if inside:
        assert abs(best - centre) < 1.5 * max(width, 1e-3 / 41)


def test_bound_integral_refines_every_bin_near_the_best():
    """Four equal narrow peaks in four bins, off their bins' centres: the three best
    centres alone would miss the fourth (its centre 18 below the best), so every bin
    whose centre lies within BOUND_REFINE_WITHIN of the best is refined. (A narrow peak
    whose centre value lies further below is missed: the screen's documented limit.)"""
    from scipy.special import logsumexp

    from tactile_grasp.perception.detector.evaluate import _bound_log_like, offset_prior_bins

    bins = offset_prior_bins("star_key", "long_arm_lobe")
    width = 5e-5
    peaks = bins[[5, 12, 20, 31]].mean(axis=1) + [0.2e-3, -0.3e-3, 0.1e-3, 0.25e-3]

    def log_like(d):
        return float(logsumexp(-0.5 * ((d - peaks) / width) ** 2))

    want = math.log(4 * width * math.sqrt(2 * math.pi) / (1e-3 * len(bins)))
    got = _bound_log_like(log_like, bins)[0]
    assert got == pytest.approx(want, abs=0.05)


def test_eval_command_json_and_coco(tmp_path, capsys):
    from tactile_grasp.cli import main

    rc = main(
        [
            "eval",
            "detector",
            "--n",
            "40",
            "--seed",
            "7",
            "--coco-out",
            str(tmp_path),
            "--json",
            "--no-progress",
            "--multi-n",
            "0",
        ]
    )
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("map50", "map50_95", "precision", "recall", "f1", "fps", "per_class", "confusion"):
        assert key in out
    for key in ("map50", "precision", "recall", "f1", "hex_star_confusion"):
        lo, hi = out[f"{key}_ci95"]  # frame-bootstrap interval around the figure
        assert lo <= out[key] <= hi
    gt = json.loads((tmp_path / "gt.json").read_text())
    dets = json.loads((tmp_path / "detections.json").read_text())
    assert len(gt["images"]) == 40 and gt["categories"][0]["name"] == "button_rect"
    assert all(len(d["bbox"]) == 4 for d in dets)
    # the exported files give the same mAP through pycocotools
    pytest.importorskip("pycocotools")
    import contextlib
    import io

    from pycocotools.coco import COCO
    from pycocotools.cocoeval import COCOeval

    with contextlib.redirect_stdout(io.StringIO()):
        cg = COCO(str(tmp_path / "gt.json"))
        ev = COCOeval(cg, cg.loadRes(str(tmp_path / "detections.json")), "bbox")
        ev.evaluate()
        ev.accumulate()
        ev.summarize()
    assert ev.stats[1] == pytest.approx(out["map50"], abs=1e-9)
    assert ev.stats[0] == pytest.approx(out["map50_95"], abs=1e-9)


def test_a_boolean_frame_is_no_reading(detector):
    # True read as 1 N gave a button_rect at 0.99999
    from tactile_grasp.exceptions import InputError

    fr = np.zeros((16, 16, 3), bool)
    fr[5:9, 5:9, 2] = True
    with pytest.raises(InputError, match="frame=(.|\n)*an array of numbers"):
        detector.detect(fr)
    with pytest.raises(InputError, match="frames=(.|\n)*an array of numbers"):
        detector.detect_batch(fr[None])


def test_a_list_batch_empty_or_with_a_bad_frame(detector, fresh):
    # an empty list was a ShapeError "(0,)" while an empty (0, 16, 16, 3) array gave [];
    # a None or a wrong-shaped frame in a list was "frames=[array(...)]: an array of
    # numbers" for the whole list
    from tactile_grasp.exceptions import InputError

    assert detector.detect_batch([]) == [] and detector.detect_batch(()) == []
    assert detector.detect_batch([], grips=[]) == []
    assert detector.detect_batch(np.zeros((0, 16, 16, 3))) == []
    f = fresh.forces[0]
    with pytest.raises(InputError, match=r"frames\[1\]=None"):
        detector.detect_batch([f, None])
    with pytest.raises(ShapeError, match=r"frames\[1\]=.*\(8, 16, 3\).*\(16, 16, 3\)"):
        detector.detect_batch([f, f[:8]])
    got = detector.detect_batch([f, f.tolist()])  # nested lists are frames too
    np.testing.assert_array_equal(got[0].boxes, got[1].boxes)
    np.testing.assert_allclose(got[1].boxes, detector.detect_batch(f[None])[0].boxes, atol=1e-4)


def test_detecting_leaves_the_threads_float_flags_as_they_were(detector, fresh):
    # the constructor used to flush subnormals for the whole thread, numpy included
    import torch

    from tactile_grasp.perception.detector.detector import _denormals_flushed

    assert not _denormals_flushed()
    Detector.pretrained().detect(fresh.forces[0])
    detector.detect_batch(fresh.forces[:2])
    assert not _denormals_flushed()
    assert np.float32(1e-40) * np.float32(1.0) > 0.0
    torch.set_flush_denormal(True)
    try:
        a = detector.detect(fresh.forces[0])
        assert _denormals_flushed()  # a caller's own setting stays too
    finally:
        torch.set_flush_denormal(False)
    b = detector.detect(fresh.forces[0])
    np.testing.assert_array_equal(a.boxes, b.boxes)
    np.testing.assert_array_equal(a.labels, b.labels)


def test_loading_weights_leaves_the_callers_torch_rng_alone():
    import torch

    """A checkpoint's network is built (random init) and overwritten: the caller's next
    ``torch.rand`` is the one its own seed gives."""
    torch.manual_seed(123)
    want = torch.rand(3)
    torch.manual_seed(123)
    Detector.load(DEFAULT_WEIGHTS)
    assert torch.equal(torch.rand(3), want)


@pytest.mark.parametrize(
    "condition, margin",
    [({"gravity": "none"}, 0.05), ({"faults": "harsh"}, 0.4), ({"faults": "none"}, 0.0)],
)
def test_the_robust_weights_hold_where_the_default_ones_fail(detector, condition, margin):
    # the default weights lean on the held protocol's gravity shear and the default
    # sensor's noise: a tool pressed without its weight's shear (0.88 vs 0.97 mAP@0.5
    # on this set, the screwdriver 0.45 vs 0.96) and a harsh sensor's raw frames (0.06
    # vs 0.75) are where the robust weights, trained on any orientation and sensor, hold
    from tactile_grasp.perception.detector.data import simulate_frames
    from tactile_grasp.perception.detector.evaluate import evaluate_detector

    robust = Detector.pretrained("robust")
    fs = simulate_frames("test", seed=4243, n_frames=150, **condition)
    rep, _, _ = evaluate_detector(robust, fs, fps_frames=0, study_nms=False)
    rep0, _, _ = evaluate_detector(detector, fs, fps_frames=0, study_nms=False)
    assert rep["map50"] >= rep0["map50"] + margin, (rep["map50"], rep0["map50"])
    assert rep["map50"] >= (0.7 if condition.get("faults") == "harsh" else 0.95), rep["map50"]


def test_the_robust_weights_on_the_held_protocol(fresh):
    from tactile_grasp.perception.detector.evaluate import evaluate_detector

    robust = Detector.pretrained("robust")
    assert robust.class_names == Detector.pretrained().class_names
    assert robust.pad == Detector.pretrained().pad
    assert robust.training["data"]["gravity"] == "mixed"
    assert robust.training["data"]["faults"] == "mixed"
    rep, _, _ = evaluate_detector(robust, fresh, fps_frames=0, study_nms=False)
    assert rep["map50"] >= 0.95 and rep["hex_star_confusion"] <= 0.12, rep["map50"]
    with pytest.raises(Exception, match="variant='fast'"):
        Detector.pretrained("fast")


def test_a_batch_decodes_only_the_frames_its_gate_passes(detector, fresh, monkeypatch):
    """detect_batch ran the network's decoding, the verifier and a grip's refit (40-55
    ms a grip) on the frames its no-contact gate then emptied; now only the passed ones
    go on, and each result is still detect()'s."""
    from tactile_grasp.sensor import TactileFrame, TactileSensor, get_pad

    pad = get_pad("fingertip_16x16")
    ideal = TactileFrame(np.zeros(pad.shape + (3,)), pad, 0.1, 300.0, None)
    unloaded = TactileSensor(pad, "default", seed=7).read(ideal).forces
    frames = np.stack([unloaded, fresh.forces[0], unloaded, fresh.forces[1]])
    decoded = []
    real = detector._decode

    def counting(raw, forces=None, grips=None):
        decoded.append(len(raw))
        return real(raw, forces, grips)

    monkeypatch.setattr(detector, "_decode", counting)
    got = detector.detect_batch(frames)
    assert decoded == [2]
    assert got[0].reason and got[2].reason and len(got[0].boxes) == len(got[2].boxes) == 0
    for i in (1, 3):
        one = detector.detect(frames[i])
        assert got[i].names == one.names
        np.testing.assert_allclose(got[i].boxes, one.boxes, atol=1e-4)
        np.testing.assert_allclose(got[i].scores, one.scores, atol=1e-5)
