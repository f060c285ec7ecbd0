"""Saturated (clipped) taxels in the contact measurement: read as invalid and filled,
not taken for values (a clipped reading is a lower bound of the force)."""

import math

import numpy as np
import pytest

from tactile_grasp.estimation import ObjectFilter, PoseObservation, Tare, measure_contact
from tactile_grasp.estimation.evaluate import run_hold
from tactile_grasp.estimation.filter import SATURATED_LOAD_MAX
from tactile_grasp.estimation.pose import observe_pad
from tactile_grasp.objects import get_object
from tactile_grasp.sensor import FAULT_PRESETS, FaultConfig, TactileSensor
from tactile_grasp.sensor.frame import clipped_taxels


def _pad_cog(scene, saturation: bool, as_array: bool = False):
    """COG offset [m], its standard deviation [m] and the measurement of pad 0, read
    noise-free through a sensor that clips (or not), with a tare and a grip
    reference as a pick-up takes them; ``as_array``: the hold frame passed as its
    force array (which records no saturation: what the measurement did before)."""
    fr, grip = scene.frames[0], scene.grip_frames[0]
    s = TactileSensor(fr.pad, FaultConfig(saturation=saturation), seed=1)
    zero = fr.with_forces(np.zeros(fr.forces.shape), truth=None)
    tare = Tare.from_frames([s.read(zero, timestamp=0.001 * (i + 1)) for i in range(2)])
    tare = Tare(offset=tare.offset, noise_std=np.full(3, 1e-4), n_frames=200)
    grips = [s.read(grip, timestamp=0.01 + 0.001 * i) for i in range(3)]
    ref = tare.with_grip(grips, min_load=1.0)
    hold = s.read(fr, timestamp=1.0)
    if as_array:
        m = measure_contact(hold.forces, _array_grip(ref, grips), pitch=fr.pad.pitch)
    else:
        m = measure_contact(hold, ref)
    mass = get_object("star_key").mass
    ob = observe_pad(m, scene.contexts[0], mass=mass, n_pads=2)
    return ob.cog_offset, math.sqrt(float(ob.covariance[1, 1])), m, hold


def _array_grip(tare, grips):
    """The grip reference of ``grips`` taken from their force arrays (no saturation)."""
    return tare.without_grip().with_grip([g.forces for g in grips], min_load=1.0)


def test_clipped_taxels_are_filled_not_read_as_values(lobe_pinch):
    truth = lobe_pinch.offset_ref
    assert truth == pytest.approx(-0.02, abs=1e-9)
    # the clipped readings taken for values (the arrays record no saturation, as the
    # measurement read frames before): the load's shear on the clipped taxels is
    # lost, the COG offset reads 3.0 mm short, ten standard deviations
    old, old_sd, m_old, hold = _pad_cog(lobe_pinch, True, as_array=True)
    assert int(hold.saturated.sum()) == 8
    assert m_old.n_saturated == 0 and m_old.n_imputed == 0
    assert old - truth == pytest.approx(3.0e-3, abs=0.2e-3)
    assert abs(old - truth) > 5.0 * old_sd
    # read as invalid and filled from the contact's symmetry: within its (larger)
    # standard deviation of the truth
    new, new_sd, m_new, _ = _pad_cog(lobe_pinch, True)
    assert m_new.n_saturated == 8 and m_new.n_imputed == 8
    assert m_new.valid_fraction == pytest.approx(1.0 - 8 / 256)
    assert abs(new - truth) < 0.3e-3
    assert abs(new - truth) < new_sd
    assert new_sd > old_sd  # the fills' uncertainty is counted


def test_a_sensor_that_does_not_clip_is_measured_as_before(lobe_pinch):
    # FaultConfig(saturation=False) records the taxels beyond the range but does not
    # clip them: their readings are values, and the measurement is the array's
    got, got_sd, m, hold = _pad_cog(lobe_pinch, False)
    assert int(hold.saturated.sum()) == 8 and clipped_taxels(hold) is None
    assert m.n_saturated == 0 and m.n_imputed == 0
    ref, ref_sd, _, _ = _pad_cog(lobe_pinch, False, as_array=True)
    assert got == ref and got_sd == ref_sd
    assert got == pytest.approx(lobe_pinch.offset_ref, abs=1e-5)


def test_clipped_taxels_of_measured_frames_only(lobe_pinch):
    fr = lobe_pinch.frames[0]
    # an ideal frame's saturated taxels read the true force (beyond the range)
    assert int(fr.saturated.sum()) == 8 and clipped_taxels(fr) is None
    m = TactileSensor(fr.pad, FaultConfig(), seed=0).read(fr)
    assert np.array_equal(clipped_taxels(m), m.saturated)
    none = m.with_forces(np.zeros(fr.forces.shape))
    assert clipped_taxels(none) is None


def test_grip_reference_has_no_value_where_a_grip_frame_clipped(lobe_pinch):
    fr, grip = lobe_pinch.frames[0], lobe_pinch.grip_frames[0]
    s = TactileSensor(fr.pad, FaultConfig(), seed=0)
    zero = fr.with_forces(np.zeros(fr.forces.shape), truth=None)
    tare = Tare.from_frames([s.read(zero, timestamp=0.001 * (i + 1)) for i in range(2)])
    tare = Tare(offset=tare.offset, noise_std=np.full(3, 1e-4), n_frames=200)
    frames = [s.read(grip, timestamp=0.01 + 0.001 * i) for i in range(3)]
    clipped = frames[0].saturated.copy()
    assert clipped.any()
    # one frame's clipped taxel (the others unclipped there): still no reference, as
    # the mean of the rest would be a censored one
    forces = frames[1].forces.copy()
    r, c = np.argwhere(clipped)[0]
    frames[1] = frames[1].with_forces(forces, saturated=np.zeros_like(clipped))
    frames[2] = frames[2].with_forces(frames[2].forces, saturated=np.zeros_like(clipped))
    ref = tare.with_grip(frames, min_load=1.0)
    assert np.isnan(ref.grip[clipped]).all()
    assert np.isnan(ref.grip_load[clipped]).all()
    assert not ref.grip_contact[r, c]
    assert np.isfinite(ref.grip[~clipped]).all()


def test_saturated_load_is_the_share_of_the_normal_force_on_clipped_taxels(lobe_pinch):
    # noise-free, the fills near the truth (test above): the share is about the
    # ideal frame's, the clipped taxels' normal force over the strip's
    _, _, m, hold = _pad_cog(lobe_pinch, True)
    ideal = lobe_pinch.frames[0].forces[..., 2]
    on = m.strip & hold.saturated
    truth = ideal[on].sum() / ideal[m.strip & (ideal > 0)].sum()
    assert on.sum() == 8 and truth == pytest.approx(0.305, abs=0.005)
    # the fills' share: 0.283 (their normal force 10 % under the truth's)
    assert m.saturated_load == pytest.approx(truth, rel=0.1)
    # no clipped taxel (the force array; a sensor that does not clip): no share
    assert _pad_cog(lobe_pinch, True, as_array=True)[2].saturated_load == 0.0
    assert _pad_cog(lobe_pinch, False)[2].saturated_load == 0.0


def _obs(s, share=0.0, n_sat=0):
    return PoseObservation(
        tilt=0.1,
        cog_offset=s,
        covariance=np.diag([1e-3**2, 0.5e-3**2]),
        axis_angle=0.0,
        load=0.1,
        load_source="catalogue",
        gravity_source="pose",
        n_saturated=n_sat,
        saturated_load=share,
    )


def test_the_filter_does_not_trust_frames_resting_on_saturated_taxels():
    assert SATURATED_LOAD_MAX == 0.15

    def fused(shares):
        f = ObjectFilter()
        for k, share in enumerate(shares):
            f.update(_obs(0.01 + 1e-4 * (k % 3), share, 6 if share else 0), pad=k % 2)
        return f.estimate

    clean = fused([0.0] * 12)
    assert clean.trusted
    # pad 1's frames carry 20 % of its normal force on clipped taxels: not trusted,
    # with the same state (the frames are fused, not rejected)
    e = fused([0.0, 0.2] * 6)
    assert not e.trusted and e.n_frames == 12 and e.n_rejected == 0
    assert e.trust_reason.startswith("saturated taxels: 20 % of pad 1's normal force")
    assert "6.0 a frame over its 6 fused frames" in e.trust_reason
    assert e.cog_offset == clean.cog_offset and np.array_equal(e.covariance, clean.covariance)
    # the rule is on the mean share over the pad's fused frames: 2 of 6 at 30 % is 10 %
    mixed = fused([0.0, 0.3, 0.0, 0.3] + [0.0] * 8)
    assert mixed.trusted
    f = ObjectFilter(trust_saturated_load=0.25)
    for _ in range(6):
        f.update(_obs(0.01, 0.2), pad=0)
    assert f.estimate.trusted
    f.reset()  # a new object forgets the shares
    for _ in range(6):
        f.update(_obs(0.01), pad=0)
    assert f.estimate.trusted and f._pads[0][9] == 0.0


def test_a_noisy_saturated_pinch_is_not_trusted(lobe_pinch):
    # 12 N on the lobe, 2 % noise: taxels near full scale clip in some frames only and
    # the fill extrapolates; the COG offset reads 5 mm off, beyond 3 standard
    # deviations (trusted before the rule); a sensor that does not clip reads it
    sat = FAULT_PRESETS["default"]
    _, e = run_hold(lobe_pinch, n_frames=30, noise=0.02, seed=101, faults=sat)
    err = e.cog_offset - lobe_pinch.offset_ref
    assert abs(err) > 3.0 * e.cog_offset_std
    assert not e.trusted and e.trust_reason.startswith("saturated taxels: ")
    _, e0 = run_hold(
        lobe_pinch, n_frames=30, noise=0.02, seed=101, faults=sat.with_(saturation=False)
    )
    assert e0.trusted
    assert abs(e0.cog_offset - lobe_pinch.offset_ref) < 3.0 * e0.cog_offset_std


def test_a_clipping_sensors_frames_saved_as_a_bare_array_keep_their_clipped_taxels(
    lobe_pinch, tmp_path
):
    """A bare .npy array was flagged saturated only beyond the pad's range, so the
    readings a clipping sensor gives at its full scale (lower bounds of the force)
    loaded as values: the measurement took them so. At the range they now count as
    saturated, and a loaded frame is measured as the sensor's own."""
    from tactile_grasp.sensor.recording import load_frames

    fr = lobe_pinch.frames[0]
    hold = TactileSensor(fr.pad, "none", seed=1).read(fr, timestamp=1.0)
    assert hold.saturated.sum() == 8
    path = tmp_path / "hold.npy"
    np.save(path, hold.forces)
    (loaded,) = load_frames(path, pad=fr.pad)
    np.testing.assert_array_equal(loaded.saturated, hold.saturated)
    np.testing.assert_array_equal(clipped_taxels(loaded), hold.saturated)
    # the reading just under the full scale is a value
    under = hold.forces.copy()
    under[hold.saturated, 2] = np.minimum(under[hold.saturated, 2], 0.999 * fr.pad.normal_range)
    under[..., :2] = np.clip(
        under[..., :2], -0.999 * fr.pad.shear_range, 0.999 * fr.pad.shear_range
    )
    np.save(path, under)
    (loaded,) = load_frames(path, pad=fr.pad)
    assert not loaded.saturated.any() and clipped_taxels(loaded) is None
