"""The recursive filter: fusion law, covariance shrinkage, re-grasp shift, rejections."""

import numpy as np
import pytest

from tactile_grasp.estimation import ObjectFilter, PinchEstimator, PoseObservation
from tactile_grasp.estimation.evaluate import build_scene
from tactile_grasp.estimation.measure import Tare
from tactile_grasp.exceptions import InputError
from tactile_grasp.sensor import PadSimulator, TactileSensor


def _obs(tilt, s, st, ss, t=0.0):
    return PoseObservation(
        tilt=tilt,
        cog_offset=s,
        covariance=np.diag([st**2, ss**2]),
        axis_angle=0.0,
        load=0.1,
        load_source="catalogue",
        gravity_source="pose",
        timestamp=t,
    )


def test_two_observations_fuse_to_the_inverse_variance_mean():
    f = ObjectFilter(prior_tilt_std=1e3, prior_offset_std=1e3, gate=0)
    f.update(_obs(0.10, 0.010, 0.01, 0.002))
    f.update(_obs(0.20, 0.016, 0.02, 0.001))
    e = f.estimate
    w1, w2 = 1 / 0.01**2, 1 / 0.02**2
    assert e.tilt == pytest.approx((0.10 * w1 + 0.20 * w2) / (w1 + w2), rel=1e-6)
    v1, v2 = 1 / 0.002**2, 1 / 0.001**2
    assert e.cog_offset == pytest.approx((0.010 * v1 + 0.016 * v2) / (v1 + v2), rel=1e-6)
    assert e.cog_offset_std == pytest.approx(1 / np.sqrt(v1 + v2), rel=1e-6)
    assert e.n_frames == 2


def test_shift_moves_the_offset_and_adds_its_variance():
    f = ObjectFilter(gate=0)
    f.update(_obs(0.0, 0.020, 0.01, 0.001))
    before = f.estimate
    f.shift(-0.015, 0.0005)
    after = f.estimate
    assert after.cog_offset == pytest.approx(before.cog_offset - 0.015)
    assert after.cog_offset_std**2 == pytest.approx(before.cog_offset_std**2 + 0.0005**2)
    assert after.tilt == before.tilt
    with pytest.raises(InputError, match="delta_std"):
        f.shift(0.01, -1.0)


def test_outlier_is_rejected_with_a_reason():
    f = ObjectFilter(min_frames=3)
    for k in range(5):
        f.update(_obs(0.05, 0.010, 0.002, 0.0005, t=k))
    assert not f.update(_obs(0.05, 0.030, 0.002, 0.0005, t=9.0))
    e = f.estimate
    assert e.n_rejected == 1
    assert e.rejections[-1].reason.startswith("outlier: innovation")
    assert e.cog_offset == pytest.approx(0.010, abs=1e-4)


@pytest.fixture(scope="module")
def hold():
    """A hex-key pinch, tared default sensors, 12 frames per pad."""
    sim = PadSimulator("fingertip_16x16", warm_start=True)
    scene = build_scene("hex_key", offset=-0.012, tilt=np.deg2rad(5.0), simulator=sim)
    sensors = [TactileSensor(f.pad, "default", seed=40 + k) for k, f in enumerate(scene.frames)]
    tares = []
    for s_, fr in zip(sensors, scene.frames):
        zero = fr.with_forces(np.zeros(fr.forces.shape), truth=None)
        tares.append(Tare.from_frames([s_.read(zero, timestamp=1e-3 * i) for i in range(100)]))
    frames = [
        [s_.read(fr, timestamp=0.2 + 0.01 * k) for s_, fr in zip(sensors, scene.frames)]
        for k in range(12)
    ]
    return scene, tares, frames


def _estimator(scene, tares):
    return PinchEstimator(scene.contexts, class_name="hex_key", tares=tares, crosstalk=0.01)


def test_crosstalk_outside_the_sensor_range_is_rejected(hold):
    scene, tares, _ = hold
    with pytest.raises(InputError, match=r"crosstalk=5: expected a number in \[0.0, 0.2\]"):
        PinchEstimator(scene.contexts, tares=tares, crosstalk=5)
    with pytest.raises(InputError, match="crosstalk"):
        PinchEstimator(scene.contexts, tares=tares, crosstalk=-0.01)
    assert PinchEstimator(scene.contexts, tares=tares, crosstalk=0.2).crosstalk == 0.2


def test_covariance_shrinks_as_frames_accumulate(hold):
    scene, tares, frames = hold
    est = _estimator(scene, tares)
    stds, white = [], []
    for fr in frames:
        rep = est.step(fr)
        assert all(rep.accepted), rep.reasons
        stds.append(rep.estimate.cog_offset_std)
        white.append(np.sqrt(est.filter.P[1, 1]))
    # the white part shrinks with every fused frame (two per step), ~1/sqrt(n)
    assert np.all(np.diff(white) < 0)
    assert white[-1] == pytest.approx(white[0] / np.sqrt(12), rel=0.35)
    # the reported std (white + the static floor, which does not average) shrinks
    # overall and levels off at the floor
    assert stds[-1] < 0.75 * stds[0]
    floor = np.sqrt(est.filter.covariance[1, 1] - est.filter.P[1, 1])
    assert stds[-1] == pytest.approx(np.hypot(white[-1], floor), rel=1e-9)
    e = est.estimate
    assert e.n_frames == 24
    assert abs(e.cog_offset - scene.offset_ref) < max(4 * e.cog_offset_std, 1.5e-3)
    # trust needs the offset std below 1 mm: the first frame is not trusted
    est2 = _estimator(scene, tares)
    assert not est2.step(frames[0]).estimate.trusted


def test_a_repeated_frame_is_fused_once_and_time_cannot_go_back(hold):
    # the same frames fed again were fused again: 30 copies of one step reported a
    # converged estimate with the error bar of 60 independent frames
    scene, tares, frames = hold
    est = _estimator(scene, tares)
    assert all(est.step(frames[0]).accepted)
    for _ in range(5):
        rep = est.step(frames[0])
        assert rep.accepted == (False, False)
        assert rep.reasons[0] == "repeated frame: the timestamp of the pad's previous frame"
    assert est.estimate.n_frames == 2  # one frame per pad
    assert all(est.step(frames[1]).accepted)
    with pytest.raises(InputError, match=r"frames\[0\]\.timestamp=0\.2: expected a time >="):
        est.step(frames[0])
    # timestamp 0 (the default) is no timestamp: each such frame is a reading, also
    # after stamped ones (it raised as going back in time), but a repeat is warned of
    unset = _estimator(scene, tares)
    for fr in frames[:3]:
        rep = unset.step([f.with_forces(f.forces, timestamp=0.0) for f in fr])
        assert all(rep.accepted), rep.reasons
    zero = [f.with_forces(f.forces, timestamp=0.0) for f in frames[2]]
    with pytest.warns(RuntimeWarning, match=r"frames\[[01]\] repeats its previous.*no timestamp"):
        unset.step(zero)
    assert all(est.step([f.with_forces(f.forces, timestamp=0.0) for f in frames[3]]).accepted)
    # a frame without valid taxels is no reading of its time: the valid data of that
    # time is fused, not called a repeat
    nan = _estimator(scene, tares)
    dead = [f.with_forces(np.full_like(f.forces, np.nan)) for f in frames[0]]
    assert nan.step(dead).accepted == (False, False)
    assert all(nan.step(frames[0]).accepted)
    # a step that raises consumes no reading: the corrected retry is fused
    fresh = _estimator(scene, tares)
    in_mn = [frames[0][0], frames[0][1].with_forces(frames[0][1].forces * 1000)]
    with pytest.raises(InputError, match="mN"):
        fresh.step(in_mn)
    assert all(fresh.step(frames[0]).accepted)


def test_nan_and_missing_frames_are_rejected_with_reasons(hold):
    scene, tares, frames = hold
    est = _estimator(scene, tares)
    est.step(frames[0])
    dead = frames[1][0].with_forces(np.full(frames[1][0].forces.shape, np.nan))
    rep = est.step([dead, None])
    assert rep.accepted == (False, False)
    assert rep.reasons[0].startswith("dropped frame: 256 of 256 taxels NaN")
    assert rep.reasons[1] == "dropped frame: no frame received"
    e = rep.estimate
    assert e.n_rejected == 2 and e.n_frames == 2
    assert [r.pad for r in e.rejections] == [0, 1]


def test_regrasp_shift_then_new_contact(hold):
    """Fuse a hold, shift by the commanded displacement, fuse the new contact."""
    scene, tares, frames = hold
    sim = PadSimulator("fingertip_16x16", warm_start=True)
    est = _estimator(scene, tares)
    for fr in frames[:6]:
        est.step(fr)
    delta = 0.008  # grasp point moved 8 mm along the right-pointing axis
    est.regrasp(delta, 0.2e-3)
    assert est.estimate.cog_offset == pytest.approx(
        est.filter.x[1], abs=1e-12
    )  # the shift is in the state
    moved = build_scene(
        "hex_key",
        offset=scene.cog_offset + delta * np.sign(scene.offset_ref * scene.cog_offset),
        tilt=np.deg2rad(5.0),
        simulator=sim,
    )
    assert moved.offset_ref == pytest.approx(scene.offset_ref + delta, abs=1e-9)
    sensors = [TactileSensor(f.pad, "default", seed=60 + k) for k, f in enumerate(moved.frames)]
    for k in range(6):
        est.step([s_.read(fr, timestamp=1.0 + 0.01 * k) for s_, fr in zip(sensors, moved.frames)])
    e = est.estimate
    assert e.n_rejected == 0
    assert abs(e.cog_offset - moved.offset_ref) < max(4 * e.cog_offset_std, 1.5e-3)


def test_static_errors_weigh_pads_and_floor_the_covariance():
    """Two pads: equal white noise, pad 0 with a 4 mm static error std, pad 1 with 0.5 mm.

    After n frames each, the combination weighs them by 1/(σ_w²/n + B): the clean pad
    dominates, and the reported std levels off at the combined static floor."""
    f = ObjectFilter(gate=0)
    sw, b0, b1 = 3e-3, 4e-3, 0.5e-3
    for _k in range(200):
        for pad, (z, b) in enumerate(((0.010, b0), (0.002, b1))):
            ob = PoseObservation(
                tilt=0.0,
                cog_offset=z,
                covariance=np.diag([1e-6, sw**2 + b**2]),
                axis_angle=0.0,
                load=0.1,
                load_source="catalogue",
                gravity_source="pose",
                bias_covariance=np.diag([0.0, b**2]),
            )
            f.update(ob, pad=pad)
    w0 = 1.0 / (sw**2 / 200 + b0**2)
    w1 = 1.0 / (sw**2 / 200 + b1**2)
    e = f.estimate
    assert e.cog_offset == pytest.approx((0.010 * w0 + 0.002 * w1) / (w0 + w1), rel=1e-3)
    assert e.cog_offset_std == pytest.approx(1.0 / np.sqrt(w0 + w1), rel=1e-3)
    assert e.cog_offset_std > 1.0 / np.sqrt(1 / b0**2 + 1 / b1**2)  # never below the floor


def test_pads_that_disagree_beyond_their_errors_are_not_trusted():
    """Two pads, 5 frames each of white std 0.01 rad: each pad's state has variance
    ``P = 1 / (1 / p0 + 5 / σ²)`` and their difference ``Δ`` the χ² ``Δ² / (2 P)``
    (``Δ`` times the prior's shrinkage ``5 P / σ²``, 1 - 8e-6)
    (tilt and offset independent): 62.5 for a 0.05 rad disagreement (untrusted,
    though the combined std is 0.18°), 2.5 for 0.01 rad (trusted)."""
    import re

    sig_t, sig_s = 0.01, 0.5e-3
    for delta, want in ((0.05, False), (0.01, True)):
        f = ObjectFilter()
        for k in range(5):
            for pad, tilt in enumerate((0.10, 0.10 + delta)):
                assert f.update(_obs(tilt, 0.012, sig_t, sig_s, t=k), pad=pad)
        e = f.estimate
        p = 1.0 / (1.0 / (np.pi / 2) ** 2 + 5 / sig_t**2)
        assert e.tilt_std == pytest.approx(np.sqrt(p / 2), rel=1e-6)
        assert e.tilt_std < np.deg2rad(0.5) and e.cog_offset_std < 1e-3
        assert e.trusted is want, e.trust_reason
        chi2, n = f._pads_chi2(e.tilt, e.cog_offset)
        assert n == 2
        k = 5 / sig_t**2 * p  # the prior's pull toward 0 shrinks each pad's mean
        assert chi2 == pytest.approx((k * delta) ** 2 / (2 * p), rel=1e-6)
        if not want:
            got = re.search(r"the pads disagree: χ² = ([0-9.]+) > 25.0", e.trust_reason)
            assert got and float(got.group(1)) == pytest.approx(62.5, abs=0.1)
    # gate 0 disables the test, as it disables the outlier gate
    f = ObjectFilter(gate=0)
    for k in range(5):
        for pad, tilt in enumerate((0.10, 0.15)):
            f.update(_obs(tilt, 0.012, sig_t, sig_s, t=k), pad=pad)
    assert f.estimate.trusted


def test_a_pinch_over_the_hex_keys_bend_is_not_trusted():
    # 35 mm from the COG the second pad presses the key's bend: on ideal frames the
    # pads read -15.8 and -43.4 deg (truth -15 deg), each to 0.2 deg, and their fusion
    # -29.6 +- 0.14 deg was trusted
    scene = build_scene("hex_key", offset=0.035, tilt=np.deg2rad(-15.0))
    est = PinchEstimator(scene.contexts, class_name="hex_key")
    for k in range(10):
        rep = est.step([f.with_forces(f.forces, timestamp=0.01 * (k + 1)) for f in scene.frames])
    tilts = [np.rad2deg(o.tilt) for o in rep.observations]
    assert tilts[0] == pytest.approx(-15.8, abs=0.2)
    assert tilts[1] == pytest.approx(-43.4, abs=0.2)
    e = rep.estimate
    assert np.rad2deg(e.tilt) == pytest.approx(-29.6, abs=0.2)
    assert np.rad2deg(e.tilt_std) < 0.5 and e.cog_offset_std < 1e-3  # precise, and wrong
    assert not e.trusted
    assert e.trust_reason.startswith("the pads disagree: χ² = ")


@pytest.mark.filterwarnings("ignore:PinchEstimator.*no timestamp")  # one frame, fed 30 x
def test_noise_free_frames_fuse_and_become_trusted():
    # ideal frames: the white covariance is zero; without a floor every frame after the
    # first was rejected as a singular innovation covariance and the estimate never
    # became trusted
    from tactile_grasp.estimation import PinchEstimator
    from tactile_grasp.estimation.evaluate import build_scene

    scene = build_scene("hex_key", offset=-0.012, tilt=np.deg2rad(7.0))
    est = PinchEstimator(scene.contexts, class_name="hex_key")
    for _ in range(30):
        rep = est.step(list(scene.frames))
    e = rep.estimate
    assert e.trusted, e.trust_reason
    assert e.cog_offset == pytest.approx(-0.012, abs=0.5e-3)
    assert e.tilt == pytest.approx(np.deg2rad(7.0), abs=np.deg2rad(0.5))


def test_grip_reference_needs_tares_and_a_regrasp_drops_it(hold):
    scene, tares, frames = hold
    est = _estimator(scene, tares)
    assert not est.grip_referenced
    grip = [[g.forces + 0.0 for _ in range(3)] for g in scene.grip_frames]
    with pytest.raises(InputError, match="2 frame sequences"):
        est.set_grip_reference(grip[:1])
    bare = PinchEstimator(scene.contexts, class_name="hex_key")
    with pytest.raises(InputError, match=r"tares\[0\]"):
        bare.set_grip_reference(grip)
    est.set_grip_reference(grip)
    assert est.grip_referenced
    assert all(t.grip_frames == 3 for t in est.tares)
    rep = est.step(frames[0])
    assert all(rep.accepted), rep.reasons
    est.regrasp(0.002)
    assert not est.grip_referenced
    assert all(t.grip is None and t.offset is t0.offset for t, t0 in zip(est.tares, tares))


def test_grip_frames_in_mn_are_refused_as_the_hold_frames_are(hold):
    # the hold's frames in mN are refused by step(); the grip's were taken, and the
    # reference (1000 x the grip's normal load) was dropped on the hold's first frames
    scene, tares, frames = hold
    est = _estimator(scene, tares)
    mn = [[g.with_forces(g.forces * 1000.0) for _ in range(3)] for g in scene.grip_frames]
    with pytest.raises(InputError, match=r"frames\[0\]\[0\]=.*fn up to .*a frame in mN\?"):
        est.set_grip_reference(mn)
    assert not est.grip_referenced
    with pytest.raises(InputError, match=r"frames\[0\].*mN"):
        est.step([f.with_forces(f.forces * 1000.0) for f in frames[0]])
    est.set_grip_reference([[g for _ in range(3)] for g in scene.grip_frames])  # in N
    assert est.grip_referenced


def test_a_slip_or_a_changed_grip_force_drops_the_grip_reference(hold, monkeypatch):
    from types import SimpleNamespace

    from tactile_grasp.estimation import estimator as E

    scene, tares, frames = hold
    grip = [[g.forces + 0.0 for _ in range(3)] for g in scene.grip_frames]
    est = _estimator(scene, tares)
    est.set_grip_reference(grip)
    monkeypatch.setattr(
        est.detectors[1], "update", lambda m: SimpleNamespace(slipping=True, reason="test")
    )
    rep = est.step(frames[0])
    assert rep.reasons[1].startswith("slip")
    assert est.tares[0].grip is not None and est.tares[1].grip is None
    # a grip 30 % harder than the reference: measured without it, then dropped
    est = _estimator(scene, tares)
    est.set_grip_reference(grip)
    for k in range(E.GRIP_STALE_FRAMES):
        assert est.grip_referenced
        est.step(
            [
                f.with_forces(t.offset + 1.3 * (f.forces - t.offset))
                for f, t in zip(frames[k], tares)
            ]
        )
    assert not est.grip_referenced


def test_tilt_only_update_is_a_scalar_kalman_step():
    f = ObjectFilter(prior_tilt_std=1e3, prior_offset_std=1e3, gate=0)
    # a correlated observation first, so the tilt update also moves the offset
    cov = np.array([[0.02**2, 0.5 * 0.02 * 0.003], [0.5 * 0.02 * 0.003, 0.003**2]])
    ob = _obs(0.10, 0.010, 0.02, 0.003)
    f.update(PoseObservation(**{**ob.__dict__, "covariance": cov}))
    x0, x1, p00, p01, p11 = f._pads[-1][:5]
    r = 0.01**2
    f.update_tilt(0.16, r)
    y0, y1, q00, q01, q11 = f._pads[-1][:5]
    k0, k1 = p00 / (p00 + r), p01 / (p00 + r)
    assert y0 == pytest.approx(x0 + k0 * (0.16 - x0), rel=1e-12)
    assert y1 == pytest.approx(x1 + k1 * (0.16 - x0), rel=1e-12)
    assert q00 == pytest.approx(p00 * r / (p00 + r), rel=1e-12)
    assert q01 == pytest.approx(p01 * r / (p00 + r), rel=1e-12)
    assert q11 == pytest.approx(p11 - p01**2 / (p00 + r), rel=1e-12)
    assert f.estimate.n_frames == 1  # not a frame
    with pytest.raises(InputError, match="variance"):
        f.update_tilt(0.1, 0.0)
    with pytest.raises(InputError, match="tilt"):
        f.update_tilt(float("nan"), 1e-4)


def test_grip_frames_tilt_shrinks_the_tilt_uncertainty(hold):
    """The grip frames' mean (50 frames) adds the white weight of ~50 frames to each
    pad's tilt; the static part (tare, filled taxels, model floor) stays."""
    scene, tares, frames = hold
    sensors = [TactileSensor(f.pad, "default", seed=40 + k) for k, f in enumerate(scene.frames)]
    grip = [
        [s_.read(g, timestamp=0.1 + 1e-3 * i) for i in range(50)]
        for s_, g in zip(sensors, scene.grip_frames)
    ]
    white, total = [], []
    for tilt in (False, True):
        est = _estimator(scene, tares)
        est.set_grip_reference(grip, tilt=tilt)
        for fr in frames[:4]:
            est.step(fr)
        white.append([est.filter._pads[k][2] for k in range(2)])  # per-pad white P00
        total.append(est.estimate.tilt_std)
        err = abs(est.estimate.tilt - scene.tilt)
        assert err < max(4 * est.estimate.tilt_std, np.deg2rad(0.3))
    assert all(w1 < 0.2 * w0 for w0, w1 in zip(*white)), white
    assert total[1] < total[0]


def test_one_frame_off_the_grip_force_is_not_a_slip_and_keeps_the_reference(hold):
    """A frame whose grip force leaves the tolerance is measured against the unloaded
    tare: its shear field jumps by the conforming traction, which the slip detector
    must not read as a slip (it reset the reference)."""
    scene, tares, frames = hold
    sensors = [TactileSensor(f.pad, "default", seed=40 + k) for k, f in enumerate(scene.frames)]
    grip = [
        [s_.read(g, timestamp=0.1 + 1e-3 * i) for i in range(50)]
        for s_, g in zip(sensors, scene.grip_frames)
    ]
    est = _estimator(scene, tares)
    est.set_grip_reference(grip)
    for k, fr in enumerate(frames):
        if k == 6:
            fr = [f.with_forces(t.offset + 1.07 * (f.forces - t.offset)) for f, t in zip(fr, tares)]
        rep = est.step(fr)
        assert all(rep.accepted), (k, rep.reasons)
    assert est.grip_referenced


def test_no_tilt_from_the_grip_without_a_pad_pose(hold):
    from tactile_grasp.estimation import PadContext

    scene, tares, frames = hold
    grip = [[g.forces + 0.0 for _ in range(3)] for g in scene.grip_frames]
    sensors = [TactileSensor(f.pad, "default", seed=40 + k) for k, f in enumerate(scene.frames)]
    grip = [
        [s_.read(g, timestamp=0.1 + 1e-3 * i) for i in range(50)]
        for s_, g in zip(sensors, scene.grip_frames)
    ]
    blind = [PadContext(None, c.view_sign) for c in scene.contexts]
    est = PinchEstimator(blind, class_name="hex_key", tares=tares, crosstalk=0.01)
    est.set_grip_reference(grip)
    assert est.filter._pads == {}  # nothing fused: the grip's shear is not gravity's


def test_an_unknown_class_and_a_bare_force_array_are_named_as_the_callers():
    """An unknown class_name was reported as ``name=`` (get_object's argument), and a
    bare force array given to step() failed on ``pitch=None``, an argument step() does
    not have."""
    from tactile_grasp.exceptions import UnknownNameError

    scene = build_scene("hex_key", offset=-0.012, tilt=0.1)
    with pytest.raises(UnknownNameError, match="class_name='hexkey': expected one of button"):
        PinchEstimator(scene.contexts, class_name="hexkey")
    est = PinchEstimator(scene.contexts, class_name="hex_key")
    with pytest.raises(UnknownNameError, match="class_name='Hex key'"):
        est.set_class("Hex key")
    with pytest.raises(
        InputError, match=r"frames\[0\]='<ndarray>': expected a TactileFrame or None"
    ):
        est.step([f.forces for f in scene.frames])
    rep = est.step([scene.frames[0], None])  # a frame and a missing one still fuse
    assert rep.accepted[0] and not rep.accepted[1]
    assert rep.estimate.cog_offset == pytest.approx(-0.012, abs=1e-3)
