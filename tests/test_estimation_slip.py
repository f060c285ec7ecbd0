"""Slip detection on simulated streams: latency, utilisation at gross slip, no false alarms."""

import numpy as np
import pytest

from tactile_grasp.estimation import SlipDetector, Tare, measure_contact
from tactile_grasp.exceptions import InputError
from tactile_grasp.objects import get_object
from tactile_grasp.sensor import PadSimulator, TactileSensor

KEY = get_object("hex_key")
MU = KEY.material.mu


@pytest.fixture(scope="module")
def stream():
    """Hex key on one pad, 4 N grip: 8 steady frames, then the tangential load ramps
    from 0.2 to 1.3 μN over 8 frames (gross slip from some frame on)."""
    sim = PadSimulator("fingertip_16x16", warm_start=True)
    T = KEY.pose_on_pad(offset=-0.01, angle=0.4)
    fn = 4.0
    loads = [0.2 * MU * fn] * 8 + list(np.linspace(0.2, 1.3, 8) * MU * fn)
    d = np.array([np.cos(1.2), np.sin(1.2)])
    frames = [sim.simulate(KEY, T, normal_force=fn, tangential_force=q * d) for q in loads]
    return frames


def _measured(frames, seed):
    sensor = TactileSensor(frames[0].pad, "default", seed=seed)
    zero = frames[0].with_forces(np.zeros(frames[0].forces.shape), truth=None)
    tare = Tare.from_frames([sensor.read(zero, timestamp=1e-3 * i) for i in range(100)])
    out = [sensor.read(f, timestamp=0.2 + 0.01 * k) for k, f in enumerate(frames)]
    return [measure_contact(f, tare, crosstalk=0.01) for f in out]


def test_utilisation_is_one_at_gross_slip(stream):
    last = stream[-1]
    assert last.truth.gross_slip
    det = SlipDetector(MU)
    u = det.utilisation(measure_contact(last, noise_std=0.0))
    assert u == pytest.approx(1.0, abs=0.08)
    first = stream[0]
    assert det.utilisation(measure_contact(first, noise_std=0.0)) == pytest.approx(0.2, abs=0.03)


@pytest.mark.parametrize("seed", [1, 2])
def test_slip_is_detected_within_the_reported_latency(stream, seed):
    onset = next(k for k, f in enumerate(stream) if f.truth.gross_slip)
    assert onset >= 8
    det = SlipDetector(MU)
    flagged = [k for k, m in enumerate(_measured(stream, seed)) if det.update(m).slipping]
    assert flagged, "no slip reported"
    assert min(flagged) >= 8  # no false alarm in the steady part
    assert min(flagged) - onset <= det.latency_frames
    # with confirmation over 2 frames the latency is 1 frame
    det2 = SlipDetector(MU, confirm=2)
    assert det2.latency_frames == 1
    flagged2 = [k for k, m in enumerate(_measured(stream, seed)) if det2.update(m).slipping]
    assert min(flagged2) - onset <= det2.latency_frames


def test_steady_hold_has_no_false_alarm(stream):
    det = SlipDetector(MU)
    steady = stream[:8] * 3
    for m in _measured(steady, 9):
        st = det.update(m)
        assert not st.slipping, st.reason
        assert not st.warning


def test_detector_checks():
    with pytest.raises(InputError, match="mu"):
        SlipDetector(0.0)
    with pytest.raises(InputError, match="confirm"):
        SlipDetector(0.5, confirm=0)
