"""Removing the sensor's nearest-neighbour crosstalk before the perception pipeline
(:func:`tactile_grasp.perception.remove_crosstalk`, ``perceive(..., crosstalk=c)``)."""

import math

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError, NonFiniteError
from tactile_grasp.perception import perceive, remove_crosstalk
from tactile_grasp.perception.evaluate import generate_frames
from tactile_grasp.sensor import FaultConfig, TactileSensor, get_pad, simulate


def _hex_edge(angle=0.4, lateral=0.2e-3):
    from tactile_grasp.objects import get_object

    pad = get_pad("fingertip_16x16")
    return simulate(pad, get_object("hex_key"), normal_force=3.0, surface="long_arm_edge",
                    angle=angle, lateral=lateral, tangential_force=(0.05, -0.03))  # fmt: skip


@pytest.mark.parametrize("c", [0.01, 0.04, 0.2])
def test_inverts_the_sensor_model(c):
    """The sensor model with crosstalk only (no noise, gain or offset) read back: the
    ideal forces to 1e-4 of full scale, a dead (NaN) taxel stays NaN."""
    frame = _hex_edge()
    faults = FaultConfig(crosstalk=c)
    measured = TactileSensor(frame.pad, faults, seed=1).read(frame).forces
    out = remove_crosstalk(measured, c)
    ideal = frame.forces
    assert np.abs(measured - ideal).max() > 0.5 * c * np.abs(ideal).max()  # it did mix
    np.testing.assert_allclose(out, ideal, atol=1e-4 * frame.pad.full_scale.max())
    # a NaN taxel: NaN in the output; to first order in c its neighbours keep its
    # c share (checked where the higher orders are small)
    m = measured.copy()
    r, q = np.unravel_index(np.argmax(ideal[..., 2]), ideal.shape[:2])
    m[r, q] = np.nan
    out = remove_crosstalk(m, c)
    rest = np.delete(out.reshape(-1, 3), r * 16 + q, axis=0)
    assert np.isnan(out[r, q]).all() and np.isfinite(rest).all()
    if c <= 0.04:
        expect = ideal[r, q + 1, 2] + c * ideal[r, q, 2]
        assert out[r, q + 1, 2] == pytest.approx(expect, rel=0.02)


def test_zero_crosstalk_and_bad_input():
    f = _hex_edge().forces
    out = remove_crosstalk(f, 0.0)
    np.testing.assert_array_equal(out, f)
    assert out is not f
    with pytest.raises(InputError, match="crosstalk"):
        remove_crosstalk(f, 0.3)
    with pytest.raises(InputError, match="crosstalk"):
        remove_crosstalk(f, -0.01)
    g = f.copy()
    g[3, 3, 0] = np.inf
    with pytest.raises(NonFiniteError, match="forces"):
        remove_crosstalk(g, 0.01)
    with pytest.raises(NonFiniteError, match="forces"):
        perceive(g, 1e-3, crosstalk=0.01)


def test_perceive_with_crosstalk_equals_perceive_of_the_unmixed_frame():
    frame = _hex_edge()
    m = TactileSensor(frame.pad, FaultConfig(crosstalk=0.01), seed=2).read(frame).forces
    a = perceive(m, 1e-3, crosstalk=0.01)
    b = perceive(remove_crosstalk(m, 0.01), 1e-3)
    np.testing.assert_array_equal(a.segmentation.labels, b.segmentation.labels)
    np.testing.assert_allclose(a.segmentation.normals, b.segmentation.normals)


def _angle_deg(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return math.degrees(math.acos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))


def test_hex_edge_faces_with_the_crosstalk_removed():
    """Held hex keys on an edge (``eval perception``'s generator, default faults with
    1 % crosstalk, generator seed 11): told the crosstalk, the ridge fit's face normals
    have a median error under 1.6 deg (1.2 measured), against 2.2 deg on the raw
    frames, whose spill to the next taxels widens the fitted profile and lowers the
    fitted tilt."""
    errs = {0.0: [], 0.01: []}
    for frame, case, _, _ in generate_frames(11, 48, 0.02):
        if case != "hex_key/long_arm_edge":
            continue
        faces = [n for n in frame.truth.face_normals.values() if abs(n[2]) < 0.99]
        for c, out in errs.items():
            p = perceive(frame, crosstalk=c)
            if p.ridge == "two faces":
                out.extend(min(_angle_deg(s.normal, -np.asarray(n)) for n in faces)
                           for s in p.segmentation.surfaces)  # fmt: skip
    assert len(errs[0.01]) >= 12
    assert np.median(errs[0.01]) < 1.6 < np.median(errs[0.0]), errs
