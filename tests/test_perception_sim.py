"""Perception on the project's simulator frames, against its ground truth."""

import argparse
import math

import numpy as np
import pytest

from tactile_grasp.perception import perceive
from tactile_grasp.perception.evaluate import score_frame, truth_surfaces
from tactile_grasp.sensor import simulate

PAD = "fingertip_16x16"


def _line_err_deg(a, b):
    d = (a - b) % math.pi
    return math.degrees(min(d, math.pi - d))


def _normal_err_deg(n, truth_outward):
    return math.degrees(math.acos(min(1.0, float(-np.asarray(truth_outward) @ n))))


def test_hex_key_edge_two_faces_ridge_angle_and_line():
    # Edge along pad x between two taxel rows: each row carries one flat.
    frame = simulate(PAD, "hex_key", surface="long_arm_edge", angle=0.0, normal_force=4.0)
    p = perceive(frame)
    seg = p.segmentation
    assert seg.n_surfaces == 2
    faces = [f for f in (0, 5) if f in frame.truth.face_normals]
    for s in seg.surfaces:
        assert min(_normal_err_deg(s.normal, frame.truth.face_normals[f]) for f in faces) < 1.0
    assert len(p.edges.lines) == 1
    e = p.edges.lines[0]
    assert _line_err_deg(e.angle, frame.truth.axis_angle) < 0.5
    # Hexagon: interior angle 120 deg between neighbouring flats, tilts 30/30 deg.
    assert e.convex
    assert math.degrees(e.ridge_angle) == pytest.approx(120.0, abs=2.0)
    assert math.degrees(e.tilt_a) == pytest.approx(30.0, abs=1.5)
    assert math.degrees(e.tilt_b) == pytest.approx(30.0, abs=1.5)
    score = score_frame(p, frame, "hex_key/long_arm_edge", True, True)
    assert score.iou > 0.9


def test_hex_key_flat_normal_and_orientation():
    frame = simulate(
        PAD, "hex_key", surface="long_arm_flat", angle=math.radians(27.0), normal_force=3.0
    )
    p = perceive(frame)
    assert p.segmentation.n_surfaces == 1
    assert _normal_err_deg(p.segmentation.normals[0], frame.truth.face_normals[0]) < 1.0
    assert p.contact.elongation > 2.0
    assert _line_err_deg(p.contact.orientation, frame.truth.axis_angle) < 0.5
    # The summary's force is the frame's force over the contact taxels.
    f = frame.forces[p.segmentation.labels >= 0].sum(axis=0)
    np.testing.assert_allclose(p.contact.total_force, f, rtol=1e-12, atol=1e-12)
    assert p.contact.total_force[2] == pytest.approx(3.0, rel=0.02)


def test_torsion_matches_the_frame_torsion():
    frame = simulate(PAD, "button_round", surface="top", normal_force=3.0, torsion=1.0e-3)
    p = perceive(frame)
    # About the pressure-weighted centroid and the (vertical) normal, as the frame's.
    assert p.contact.torsion == pytest.approx(frame.torsion, rel=0.02)
    assert p.contact.torsion == pytest.approx(1.0e-3, rel=0.05)


def test_faulty_frame_is_masked_and_finite():
    frame = simulate(
        PAD, "hex_key", surface="long_arm_flat", angle=0.4, normal_force=3.0,
        sensor="default", seed=11,
    )  # fmt: skip
    assert not frame.valid.all()
    p = perceive(frame)
    seg = p.segmentation
    assert seg.n_surfaces >= 1
    for arr in (seg.normal_force, seg.tangential_residual, seg.normals):
        assert np.isfinite(arr).all()
    assert np.isfinite(p.contact.centroid).all() and np.isfinite(p.contact.torsion)
    assert _line_err_deg(p.contact.orientation, frame.truth.axis_angle) < 3.0


def test_truth_surfaces_follow_the_merge_rule():
    face_id = np.full((6, 6), -1)
    face_id[1:5, 1:4] = 0
    face_id[1:5, 4] = 1  # a thin strip carrying little force
    fn = np.where(face_id == 0, 1.0, np.where(face_id == 1, 0.05, 0.0))
    surfaces = truth_surfaces(face_id, fn)
    assert len(surfaces) == 1 and surfaces[0][1] == 0
    assert surfaces[0][0].sum() == 16
    fn2 = np.where(face_id >= 0, 1.0, 0.0)
    assert len(truth_surfaces(face_id, fn2)) == 2


def test_eval_command_reports_the_contract():
    from tactile_grasp.commands import eval_perception

    args = argparse.Namespace(seed=97, n=5, noise=0.02, raw_crosstalk=False, no_line_models=False)
    r = eval_perception.run(args)
    assert r.data["crosstalk_removed"] == 0.01  # the default preset's, told to perceive
    for key in ("segmentation_miou", "normal_err_deg", "edge_angle_err_deg",
                "orientation_err_deg", "us_per_frame"):  # fmt: skip
        assert key in r.data
    for key in ("normal_err_deg", "edge_angle_err_deg", "orientation_err_deg"):
        assert set(r.data[key]) >= {"median", "p95"}
    assert r.data["n_frames"] == 5 and r.data["us_per_frame"] > 0
    # the same-run machine baseline beside the absolute time (the ratio is their quotient
    # frame by frame, so near but not equal to the ratio of the medians)
    assert r.data["baseline_us"] > 0
    ratio = r.data["us_per_frame"] / r.data["baseline_us"]
    assert 0.5 * ratio < r.data["frame_per_baseline"] < 2.0 * ratio


def test_inspect_command_draws(tmp_path):
    from tactile_grasp.cli import main

    png = tmp_path / "inspect.png"
    rc = main(["inspect", "--object", "hex_key", "--surface", "long_arm_edge",
               "--angle-deg", "0", "--force", "4", "--png", str(png)])  # fmt: skip
    assert rc == 0 and png.stat().st_size > 1000


def test_bench_cases_build():
    from tactile_grasp.bench import perception

    cases = perception.cases()
    names = {c.name for c in cases}
    assert "perception.perceive_edge" in names
    for c in cases:
        if c.baseline:
            assert c.baseline in names
    fn = cases[0].setup()
    fn()
