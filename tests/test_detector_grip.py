"""The pick-up protocol: a grasp's pre-lift grip reference decides hex key against Torx
key (``Detector.detect(frame, grip=)``), key ends fitted, and its frames and eval."""

import json
import math

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError
from tactile_grasp.perception.detector.verify import DEFAULT_TABLE, LineVerifier

pytestmark = pytest.mark.skipif(not DEFAULT_TABLE.exists(), reason="no shipped line table")

PAD = "fingertip_16x16"
FAULTS_KEY = {"hex_key": "long_arm_edge", "star_key": "long_arm_lobe"}


@pytest.fixture(scope="module")
def verifier():
    return LineVerifier()


@pytest.fixture(scope="module")
def detector():
    from tactile_grasp.perception.detector import DEFAULT_WEIGHTS, Detector

    if not DEFAULT_WEIGHTS.exists():
        pytest.skip("no shipped weights")
    return Detector.pretrained()


def _sample(obj, surface, offset, angle, load, seed=5):
    return {
        "object": obj,
        "surface": surface,
        "offset": float(offset),
        "lateral": 0.0,
        "angle": float(angle),
        "load": float(load),
        "seed": int(seed),
    }


def _pickup(smp, grip_frames=20, tare_frames=100):
    from tactile_grasp.objects import OBJECT_NAMES
    from tactile_grasp.perception.detector.data import _render_pickup
    from tactile_grasp.sensor import get_faults, get_pad

    idx = {n: i for i, n in enumerate(OBJECT_NAMES)}
    return _render_pickup(smp, get_pad(PAD), get_faults("default"), idx, grip_frames, tare_frames)


def _ideal(smp, mass=None):
    from tactile_grasp.objects import OBJECT_NAMES
    from tactile_grasp.perception.detector.data import _render
    from tactile_grasp.sensor import get_pad

    idx = {n: i for i, n in enumerate(OBJECT_NAMES)}
    return _render(smp, get_pad(PAD), None, idx, mass=mass)[0].astype(float)


def _end_offset(obj):
    from tactile_grasp.objects import get_object

    lo = get_object(obj).contact_surface(FAULTS_KEY[obj]).sweep_range[0]
    return float(lo) + 2e-3  # the key's end lies on the pad


def test_pickup_frames_are_one_sensors_tare_grip_and_hold():
    """The grip reference's tared mean is the ideal frame without the weight's load (no
    gravity share, no torsion) to within its noise and the sensor's gains; the frame
    itself carries the load."""
    smp = _sample("hex_key", "long_arm_edge", -0.01, 0.4, 2.5)
    forces, boxes, labels, ref = _pickup(smp)
    assert ref.grip_frames == 20 and ref.tare_frames == 100
    mean = ref.forces
    ideal = _ideal(smp, mass=0.0)
    ok = np.isfinite(mean).all(-1)
    assert 0.8 * ok.size < ok.sum() < ok.size  # the preset's dead taxels stay NaN
    err = (mean - ideal)[ok]
    # white noise of a 20-frame mean minus a 100-frame tare, gains 3 %, 1 % crosstalk
    full = np.array([0.25, 0.25, 0.5])
    sd = 0.02 * full * math.sqrt(1 / 20 + 1 / 100)
    bound = 5 * sd + 0.06 * np.abs(ideal[ok]) + 0.04 * np.abs(ideal).max(axis=(0, 1))
    assert np.all(np.abs(err) < bound), np.abs(err).max(axis=0)
    # the grip carries no weight, the held frame the weight's share ("down" across the
    # key's axis): summed over the contact, the grip's mean is the unloaded ideal's and
    # not the loaded one's, and the held frame the loaded one's
    from tactile_grasp.objects import get_object

    w = get_object("hex_key").mass * 9.80665 / 2
    loaded = _ideal(smp)
    contact = ok & (ideal[..., 2] > 0.01)
    assert contact.sum() >= 10

    def shear_sum(a):
        return np.nansum(a[contact][:, :2], axis=0)

    assert np.hypot(*shear_sum(mean - ideal)) < 0.35 * w
    assert np.hypot(*shear_sum(mean - loaded)) > 0.6 * w
    # the held frame is raw (offsets in), one frame's noise: it reads the loaded ideal
    # only to about 0.05 N over the contact
    assert np.hypot(*shear_sum(forces - loaded)) < 1.5 * w
    # one sensor: the held frame's dead taxels are the tare's and the grip's
    np.testing.assert_array_equal(np.isnan(forces).any(-1), ~ok)
    np.testing.assert_allclose(
        shear_sum(loaded - ideal),
        [w * np.sin(smp["angle"]), -w * np.cos(smp["angle"])],
        atol=0.2 * w,
    )  # fmt: skip (the dead taxels on the contact hold their share of it)
    assert len(boxes) == len(labels) >= 1


def test_a_button_has_no_grip():
    from tactile_grasp.objects import get_object

    name = "button_round"
    cs = get_object(name).contact_surfaces[0]
    smp = _sample(name, cs.name, 0.0, 0.0, 2.0)
    *_, ref = _pickup(smp)
    assert ref is None


def test_key_ends_are_fitted_on_a_grip_mean(verifier):
    """A key whose end lies on the pad is gated on single frames; fitted on a grip's
    quiet mean with the end's taxels left out, each key's ideal grip frame is named
    right, at several angles."""
    for obj in ("hex_key", "star_key"):
        for angle in (0.2, 0.9, 2.0):
            smp = _sample(obj, FAULTS_KEY[obj], _end_offset(obj), angle, 2.5)
            g = _ideal(smp, mass=0.0)
            assert verifier.hex_torx(g).reason == "line end"
            quiet = verifier.with_noise([0.001, 0.001, 0.002])
            call = quiet.hex_torx(g, ends=True)
            assert call.applies, (obj, angle, call.reason)
            assert (call.log_ratio > 0) == (obj == "hex_key"), (obj, angle, call.log_ratio)
    with pytest.raises(InputError, match="ends"):
        verifier.hex_torx(g, ends="yes")


def _crosstalked(g):
    """An ideal frame as the sensor's crosstalk mixes it (the preset's, no noise)."""
    from tactile_grasp._arrays import neighbour_sum
    from tactile_grasp.sensor import get_faults

    c = get_faults("default").crosstalk
    return g + c * np.stack([neighbour_sum(g[..., k]) for k in range(3)], -1)


def _grip_weights(verifier, grip_frames=200, tare_frames=100):
    """``verifier`` weighted for a tared mean of ``grip_frames`` frames."""
    from tactile_grasp.sensor import get_faults, get_pad

    pad, fc = get_pad(PAD), get_faults("default")
    full = np.array([pad.shear_range, pad.shear_range, pad.normal_range])
    return verifier.with_noise(
        fc.additive_std * full * math.sqrt(1 / grip_frames + 1 / tare_frames)
    )


#: Noise-free grip frames that the table's profiles call wrong at a 200-frame mean's
#: weights (from the validation split, seed 1001): object, offset [m], angle [rad],
#: load [N].
TABLE_MISFITS = (("hex_key", -0.0073, 0.637, 2.703), ("star_key", 0.0161, 5.418, 3.139))


def test_exact_refit_reproduces_the_simulators_frame_where_the_table_misfits(verifier):
    """On noise-free grip frames (the simulator's ideal frame as the sensor's crosstalk
    mixes it) that the table fit calls wrong, with weighted SSEs in the thousands, the
    exact refit started from the table's pose reproduces the true key's frame (SSE
    below 0.01: the refit's model is the simulator itself) and calls both right; the
    ratio is the exact fits'; a call does not depend on the one before it."""
    quiet = _grip_weights(verifier)
    first = None
    for obj, offset, angle, load in TABLE_MISFITS:
        h = 0 if obj == "hex_key" else 1
        g = _crosstalked(_ideal(_sample(obj, FAULTS_KEY[obj], offset, angle, load), mass=0.0))
        table = quiet.hex_torx(g, ends=True)
        assert table.applies and table.exact is None
        assert (table.log_ratio > 0) != (obj == "hex_key"), table.log_ratio  # a misfit
        assert table.sse[h] > 1000.0
        call = quiet.hex_torx(g, ends=True, exact=True)
        assert call.applies and call.exact[h] < 0.01, call.exact
        assert call.exact[1 - h] > 100.0
        assert call.log_ratio == pytest.approx(0.5 * (call.exact[1] - call.exact[0]))
        assert (call.log_ratio > 0) == (obj == "hex_key"), call.log_ratio
        np.testing.assert_array_equal(call.sse, table.sse)  # the gate's table fits
        if first is None:
            first = (g, call)
    again = quiet.hex_torx(first[0], ends=True, exact=True)  # after the other frame
    np.testing.assert_array_equal(again.exact, first[1].exact)
    import pickle

    copied = pickle.loads(pickle.dumps(quiet))
    from tactile_grasp.perception.detector.verify import _refit_simulator

    assert _refit_simulator(copied.pad) is _refit_simulator(quiet.pad)  # one per pad
    np.testing.assert_array_equal(
        copied.hex_torx(first[0], ends=True, exact=True).exact, again.exact
    )
    with pytest.raises(InputError, match="exact"):
        quiet.hex_torx(first[0], exact=1)


def test_exact_refit_names_key_ends_and_leaves_the_gates_alone(verifier):
    """A key end on the pad: the exact refit fits the taxels the end fit keeps, and
    names each key's ideal grip frame right; a flat stays gated, and a single frame's
    key end stays gated without ``ends``."""
    quiet = _grip_weights(verifier)
    for obj in ("hex_key", "star_key"):
        for angle in (0.2, 2.0):
            smp = _sample(obj, FAULTS_KEY[obj], _end_offset(obj), angle, 2.5)
            g = _crosstalked(_ideal(smp, mass=0.0))
            call = quiet.hex_torx(g, ends=True, exact=True)
            assert call.applies and call.exact is not None, (obj, angle, call.reason)
            assert (call.log_ratio > 0) == (obj == "hex_key"), (obj, angle, call.log_ratio)
            assert quiet.hex_torx(g, exact=True).reason == "line end"
    flat = _crosstalked(_ideal(_sample("hex_key", "long_arm_flat", -0.01, 0.5, 2.5), mass=0.0))
    gated = quiet.hex_torx(flat, ends=True, exact=True)
    assert gated.reason == "flat or valley" and gated.exact is None


def test_end_fit_scales_the_load_and_refuses_a_short_stretch(verifier):
    """The table's profiles are for a line across the pad: the stretch left by an end
    fit carries only its share of that line's load, and scaling its load up to the
    whole chord's is what makes the true key's ideal frame fit (a lower SSE than
    without the scaling); a contact that is all end is not fitted."""
    for obj, h in (("hex_key", 0), ("star_key", 1)):
        for angle in (0.3, 1.2):
            smp = _sample(obj, FAULTS_KEY[obj], _end_offset(obj), angle, 2.5)
            f = verifier._rows(_ideal(smp, mass=0.0))
            scaled = verifier._end_fit(f)[0][h]
            assert scaled < verifier._end_fit(f, scale_load=False)[0][h], (obj, angle)
    stub = np.zeros((16, 16, 3))
    stub[7:9, 5:9, 2] = 0.3
    assert not verifier.hex_torx(stub, ends=True).applies


def test_with_noise_reweights_the_fit(verifier):
    """The preset's own noise gives the same scores; a 4x quieter noise model gives
    larger weighted SSEs, up to 16x where the additive noise rules; bad input raises."""
    from tactile_grasp.sensor import get_faults, get_pad

    pad, fc = get_pad(PAD), get_faults("default")
    full = np.array([pad.shear_range, pad.shear_range, pad.normal_range])
    smp = _sample("star_key", "long_arm_lobe", -0.01, 0.7, 2.0)
    rng = np.random.default_rng(0)
    f = _ideal(smp) + rng.normal(0.0, 0.02, (16, 16, 3)) * full
    same = verifier.with_noise(fc.additive_std * full)
    np.testing.assert_allclose(same.sse(f), verifier.sse(f), rtol=1e-12)
    quiet = verifier.with_noise(fc.additive_std * full / 4)
    ratio = quiet.sse(f) / verifier.sse(f)
    assert np.all((ratio > 1.5) & (ratio <= 16.0 + 1e-9)), ratio
    assert verifier._av is not quiet._av  # the original is untouched
    for bad in ([-1.0, 0.0, 0.0], [1.0, 2.0]):
        with pytest.raises(InputError, match="noise_std"):
            verifier.with_noise(bad)


def test_grip_evidence_is_the_tared_mean_with_its_noise(detector):
    """What the detector fits from a grip: the grip frames' mean less the tare's, and
    their white noise scaled to that difference, on synthetic readings with known
    offsets and signal; the estimator's grip reference gives the same record."""
    from tactile_grasp.estimation import Tare
    from tactile_grasp.perception.detector import GripMean

    rng = np.random.default_rng(2)
    sigma = np.array([0.005, 0.005, 0.01])
    offset = rng.normal(0.0, 0.01, (16, 16, 3))
    signal = np.zeros((16, 16, 3))
    signal[6:10, 3:13] = [0.01, -0.02, 0.2]
    k0, k = 50, 30
    tare = [offset + sigma * rng.standard_normal((16, 16, 3)) for _ in range(k0)]
    grip = [offset + signal + sigma * rng.standard_normal((16, 16, 3)) for _ in range(k)]
    tare[3][2, 2, 0] = np.nan  # a dropout in the tare: that taxel is invalid
    grip[5][4, 4, 1] = np.nan  # one in a grip frame: the taxel's other frames count
    for i in range(15):  # half the grip frames: still valid; one more: invalid
        grip[i][9, 9] = np.nan
        grip[i][9, 10] = np.nan
    grip[15][9, 10] = np.nan
    gm = GripMean.from_frames(tare, grip)
    checked = detector._checked_grip(gm)
    mean, std = checked.forces, checked.noise_std
    sd = sigma * math.sqrt(1 / k + 1 / k0)
    ok = np.isfinite(mean).all(-1)
    assert np.isnan(mean[2, 2, 0]) and ok[9, 9] and not ok[9, 10] and ok.sum() == 254
    assert np.all(np.abs(mean - signal)[ok] < 5 * sd), np.abs(mean - signal)[ok].max(axis=0)
    np.testing.assert_allclose(std, gm.noise_std)
    np.testing.assert_allclose(gm.noise_std / math.sqrt(1 / k + 1 / k0), sigma, rtol=0.1)
    ref = Tare.from_frames(tare).with_grip(grip)
    from_ref = detector._checked_grip(ref)
    mean2, std2 = from_ref.forces, from_ref.noise_std
    np.testing.assert_allclose(mean2, mean, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(std2, std, rtol=1e-12)
    with pytest.raises(InputError, match="tare_frames"):
        GripMean.from_frames(tare[:1], grip)
    with pytest.raises(InputError, match="grip_frames"):
        GripMean.from_frames(tare, [g[:8] for g in grip])
    with pytest.raises(InputError, match=r"grip_frames\[1\]"):
        GripMean.from_frames(tare, [grip[0], "frame", grip[2]])
    with pytest.raises(InputError, match="gripping the object"):
        GripMean.from_frames(tare, tare[:10])  # no contact: unloaded frames again
    with pytest.raises(InputError, match="noise_std"):
        GripMean(mean, [0.1, -1.0, 0.0], 3, 3)
    with pytest.raises(InputError, match="grip_frames"):
        GripMean(mean, std, 0, 3)
    assert not gm.forces.flags.writeable
    from types import SimpleNamespace

    half = SimpleNamespace(
        offset=ref.offset, noise_std=ref.noise_std, n_frames=k0, grip=ref.grip, grip_load=None,
        grip_frames=k,
    )  # fmt: skip
    with pytest.raises(InputError, match="grip"):
        detector._checked_grip(half)


def test_the_detector_takes_its_hex_torx_call_from_the_grip(detector, monkeypatch):
    """A Torx lobe frame the verifier cannot call (its end on the pad) is named from
    the grip; a grip of a hex edge swapped in turns the call (the grip, not the frame,
    decides, even where the network alone would be sure enough to skip the verifier);
    bad grips are refused by name, also on a frame without a contact."""
    import tactile_grasp.perception.detector.detector as det_mod

    rows = []
    for obj in ("hex_key", "star_key"):
        smp = _sample(obj, FAULTS_KEY[obj], _end_offset(obj), 0.9, 2.5, seed=11)
        forces, _, _, ref = _pickup(smp)
        rows.append((forces, ref))
    (f_hex, g_hex), (f_star, g_star) = rows
    for f, g, want in ((f_hex, g_hex, "hex_key"), (f_star, g_star, "star_key")):
        d = detector.detect(f, grip=g)
        assert d.names[0] == want
        assert detector._grip_call(detector._checked_grip(g)).exact is not None  # refitted
    swapped = detector.detect(f_star, grip=g_hex)
    assert swapped.names[0] == "hex_key"
    monkeypatch.setattr(det_mod, "VERIFY_SKIP", 0.6)  # the network alone: always sure
    assert (
        detector.detect(f_star).names[0]
        == detector.with_nms(detector.nms_method, verify=False).detect(f_star).names[0]
    )
    assert detector.detect(f_star, grip=g_hex).names[0] == "hex_key"
    monkeypatch.undo()
    batch = detector.detect_batch(np.stack([f_hex, f_star]), grips=[g_hex, g_star])
    assert [b.names[0] for b in batch] == ["hex_key", "star_key"]
    plain = detector.detect_batch(np.stack([f_hex, f_star]), grips=[None, None])
    without = detector.detect_batch(np.stack([f_hex, f_star]))
    for x, y in zip(plain, without):
        np.testing.assert_array_equal(x.scores, y.scores)

    from tactile_grasp.estimation import Tare

    no_grip = Tare.from_frames([np.zeros((16, 16, 3)), np.full((16, 16, 3), 1e-3)])
    with pytest.raises(InputError, match="grip.*GripMean"):
        detector.detect(f_hex, grip=np.zeros((16, 16, 3)))
    with pytest.raises(InputError, match="grip.*Tare without a grip"):
        detector.detect(f_hex, grip=no_grip)
    with pytest.raises(InputError, match="grips"):
        detector.detect_batch(np.stack([f_hex, f_star]), grips=[g_hex])
    with pytest.raises(InputError, match=r"grips\[1\].*Tare without a grip"):
        detector.detect_batch(np.stack([f_hex, f_star]), grips=[g_hex, no_grip])
    with pytest.raises(InputError, match="grip"):  # checked before the no-contact gate
        detector.detect(np.zeros((16, 16, 3)), grip="tare")


def test_evaluation_uses_the_grips_and_a_saved_set_drops_them(detector, tmp_path, monkeypatch):
    from dataclasses import replace

    from tactile_grasp.perception.detector.data import FrameSet, simulate_frames
    from tactile_grasp.perception.detector.evaluate import evaluate_detector

    fs = simulate_frames(
        "test", seed=8, n_frames=6, objects=("hex_key", "star_key"), grip_frames=4, tare_frames=10
    )
    seen = []
    real = detector.detect_batch

    def spy(frames, *, grips=None):
        seen.append(grips)
        return real(frames, grips=grips)

    monkeypatch.setattr(detector, "detect_batch", spy)
    rep, _, _ = evaluate_detector(detector, fs, fps_frames=0, study_nms=False)
    assert rep["pickup"]["grip_frames"] == 4
    assert seen and all(g is not None and list(g) == list(fs.grips) for g in seen)
    seen.clear()
    rep, _, _ = evaluate_detector(detector, replace(fs, grips=None), fps_frames=0, study_nms=False)
    assert rep["pickup"] is None and seen and all(g is None for g in seen)
    back = FrameSet.load(fs.save(tmp_path / "set.npz"))
    assert back.grips is None and "pickup" not in back.meta


def test_simulated_pickup_set_and_eval_command(capsys):
    from tactile_grasp.cli import main
    from tactile_grasp.perception.detector import GripMean
    from tactile_grasp.perception.detector.data import simulate_frames

    fs = simulate_frames("test", seed=4, n_frames=12, grip_frames=4, tare_frames=10)
    assert len(fs.grips) == 12
    for obj, g in zip(fs.objects, fs.grips):
        assert (g is None) == obj.startswith("button"), obj
        assert g is None or (isinstance(g, GripMean) and g.grip_frames == 4)
    assert fs.meta["pickup"] == {"grip_frames": 4, "tare_frames": 10, "rate_Hz": 1000.0}
    sub = fs.subset(np.arange(3))
    assert sub.grips == fs.grips[:3]
    assert simulate_frames("test", seed=4, n_frames=2).grips is None
    for bad in ({"grip_frames": 1}, {"grip_frames": -2}, {"tare_frames": 1}):
        with pytest.raises(InputError, match=next(iter(bad))):
            simulate_frames("test", seed=4, n_frames=2, **bad)

    rc = main(
        ["eval", "detector", "--n", "30", "--seed", "6", "--grip-frames", "5", "--json"]
        + ["--no-progress", "--multi-n", "0"]
    )
    assert rc == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["pickup"]["grip_frames"] == 5
    assert rep["n_frames"] == 30
    assert main(["eval", "detector", "--grip-frames", "1", "--no-progress"]) == 2
    assert "--grip-frames" in capsys.readouterr().err
    assert main(["eval", "detector", "--grip-frames", "5", "--no-verify", "--no-progress"]) == 2
    assert "--no-verify" in capsys.readouterr().err
    assert main(["eval", "detector", "--tare-frames", "5", "--no-progress"]) == 2
    assert "--tare-frames=5: expected --grip-frames K with it" in capsys.readouterr().err
    for flags in (["--no-verify"], ["--grip-frames", "5"]):
        assert main(["eval", "detector", "--exact-verifier", *flags, "--no-progress"]) == 2
        assert "--exact-verifier" in capsys.readouterr().err
    import tactile_grasp.perception.detector.verify as verify_mod

    held_calls = []
    real = verify_mod.LineVerifier._exact_sse

    def counting(self, *args, held=False, **kw):
        held_calls.append(held)
        return real(self, *args, held=held, **kw)

    verify_mod.LineVerifier._exact_sse = counting
    try:
        rc = main(
            ["eval", "detector", "--n", "30", "--seed", "6", "--exact-verifier", "--json"]
            + ["--no-progress", "--multi-n", "0"]
        )
    finally:
        verify_mod.LineVerifier._exact_sse = real
    assert rc == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["exact_verifier"] is True and rep["n_frames"] == 30
    assert held_calls and all(held_calls)  # the single frames went through the held refit


# -- the held-key refit of single frames (Detector(verify_exact=True)) -----------------

#: Single frames of the validation split (seed 1000, edge/lobe samples 85 and 214) at
#: the default preset that the table fit calls wrong and the held-key refit right.
HELD_CASES = (
    {
        "object": "hex_key",
        "surface": "long_arm_edge",
        "offset": -0.03923165487961733,
        "lateral": 0.0,
        "angle": 2.2935840884043612,
        "load": 2.8883277219212253,
        "seed": 8832653104561814735,
    },
    {
        "object": "star_key",
        "surface": "long_arm_lobe",
        "offset": -0.02127077759749068,
        "lateral": 0.0,
        "angle": 4.186343751892968,
        "load": 3.6289611728316538,
        "seed": 2391406035000103177,
    },
)


def _measured(smp):
    from tactile_grasp.objects import OBJECT_NAMES
    from tactile_grasp.perception.detector.data import _render
    from tactile_grasp.sensor import get_faults, get_pad

    idx = {n: i for i, n in enumerate(OBJECT_NAMES)}
    return _render(smp, get_pad(PAD), get_faults("default"), idx)[0].astype(float)


def test_held_refit_reproduces_the_simulators_friction(verifier):
    """A held key's noise-free frame (its weight's share across the line and the
    torsion of its grasp offset, as the sensor's crosstalk mixes it): the held-key refit
    of the true key reproduces it (weighted SSE below 1e-3, the grasp offset found from
    a scan over the arm), where the frictionless refit and the table fit, which must
    fit the friction with a uniform shear and a rotation, leave 100 times more; both
    keys are named right."""
    cases = (
        ("hex_key", -0.012, 0.637, 2.0),
        ("star_key", 0.016, 5.418, 1.5),
        ("hex_key", 0.02, 2.2, 1.2),  # found on the reversed line (angle + pi)
        ("star_key", -0.04, 1.0, 3.0),  # an offset whose mirror image is off the arm
    )
    for obj, offset, angle, load in cases:
        h = 0 if obj == "hex_key" else 1
        g = _crosstalked(_ideal(_sample(obj, FAULTS_KEY[obj], offset, angle, load)))
        held = verifier.hex_torx(g, exact=True, held=True)
        assert held.applies and held.exact[h] < 1e-3, held.exact
        assert (held.log_ratio > 0) == (obj == "hex_key"), held.log_ratio
        plain = verifier.hex_torx(g, exact=True)
        assert plain.exact[h] > 100 * max(held.exact[h], 1e-4)
        assert held.sse[h] > 100 * max(held.exact[h], 1e-4)
    # a key end on the pad pins which way is down (across the whole pad the reversed
    # line with the opposite weight share gives the same frame)
    obj = "star_key"
    g = _crosstalked(_ideal(_sample(obj, FAULTS_KEY[obj], _end_offset(obj), 0.9, 2.5)))
    end = verifier.hex_torx(g, ends=True, exact=True, held=True)
    assert end.applies and end.exact[1] < 10.0 and end.log_ratio < 0, end  # flipped: ~200
    with pytest.raises(InputError, match="held"):
        verifier.hex_torx(g, exact=True, held="yes")
    with pytest.raises(InputError, match="held.*exact=True"):
        verifier.hex_torx(g, held=True)


def test_detector_with_the_exact_verifier_names_frames_the_table_misses(detector, tmp_path):
    """Two measured single frames that the table fit calls wrong: the held-key refit
    calls them right, and so does ``Detector(verify_exact=True)``; the setting survives
    a checkpoint and is checked."""
    from tactile_grasp.perception.detector import Detector

    exact = detector.with_nms(detector.nms_method, verify_exact=True)
    assert not detector.verify_exact and exact.verify_exact
    for smp in HELD_CASES:
        f = _measured(smp)
        is_hex = smp["object"] == "hex_key"
        table = detector.verifier.hex_torx(f)
        assert table.applies and (table.log_ratio > 0) != is_hex, table.log_ratio
        held = detector.verifier.hex_torx(f, exact=True, held=True)
        assert (held.log_ratio > 0) == is_hex and abs(held.log_ratio) > 10, held.log_ratio
        assert exact.detect(f).names[0] == smp["object"]
        np.testing.assert_array_equal(exact._frame_call(f).exact, held.exact)
        assert detector._frame_call(f).exact is None
    from types import SimpleNamespace

    from tactile_grasp.perception.detector.evaluate import verifier_summary

    fs = SimpleNamespace(
        forces=[_measured(smp) for smp in HELD_CASES],
        objects=tuple(smp["object"] for smp in HELD_CASES),
    )
    plain_summary, exact_summary = verifier_summary(detector, fs), verifier_summary(exact, fs)
    assert plain_summary["accuracy_decided"] == 0.0 and exact_summary["accuracy_decided"] == 1.0
    assert plain_summary["refit_fallbacks"] == exact_summary["refit_fallbacks"] == 0
    back = Detector.load(exact.save(tmp_path / "exact.pt"))
    assert back.verify_exact
    with pytest.raises(InputError, match="verify_exact"):
        detector.with_nms(detector.nms_method, verify_exact="yes")
