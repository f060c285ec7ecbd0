"""The real source (pad simulator on the catalogue) and the ``dataset`` command."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tactile_grasp.cli import main
from tactile_grasp.dataset import DatasetReader, SweepSpec, expand_sweep, generate_dataset
from tactile_grasp.dataset.simulator import GRAVITY, SimulatorSource, physics_fingerprint
from tactile_grasp.objects import OBJECT_NAMES, get_object


@pytest.fixture(scope="module")
def source():
    return SimulatorSource()


SMALL = SweepSpec(
    objects=("button_round", "knob_eccentric"),
    loads=(1.5,),
    faults=("default",),
    shard_size=8,
)


def test_surfaces_follow_the_catalogue(source):
    assert source.class_names == tuple(OBJECT_NAMES)
    for name in OBJECT_NAMES:
        obj = get_object(name)
        surfs = source.surfaces(name)
        assert [s.name for s in surfs] == [c.name for c in obj.contact_surfaces]
        for s, c in zip(surfs, obj.contact_surfaces):
            assert s.sweep_range == pytest.approx(c.sweep_range)
            assert s.kind == ("pinch" if obj.kind == "tool" else "press")


def test_train_grid_is_the_catalogue_2mm_sweep(source):
    spec = SweepSpec(objects=("button_irregular", "hex_key"), loads=(1.0,), splits=("train",))
    samples = expand_sweep(spec, source)
    for name in spec.objects:
        for cs in get_object(name).contact_surfaces:
            got = [s.offset for s in samples if s.object_name == name and s.surface == cs.name]
            np.testing.assert_allclose(got, cs.offsets(2e-3), atol=1e-12)
            assert np.allclose(np.diff(got), 2e-3)


def test_test_split_is_off_the_catalogue_grid(source):
    samples = expand_sweep(SweepSpec(loads=(1.0,), splits=("train", "test")), source)
    for name in OBJECT_NAMES:
        for cs in get_object(name).contact_surfaces:
            grid = cs.offsets(2e-3)
            test = np.array(
                [
                    s.offset
                    for s in samples
                    if s.split == "test" and (s.object_name, s.surface) == (name, cs.name)
                ]
            )
            assert len(test) == len(grid) - 1
            dist = np.min(np.abs(test[:, None] - grid[None, :]), axis=1)
            assert dist.min() >= 0.5e-3 - 1e-12  # >= step/4 from every training offset


def test_gravity_shear_matches_weight_and_cog_offset(source):
    """Per pad: |F_t| = m·g/2, torsion = m·g·s/2 with s the simulator's COG offset."""
    obj = get_object("screwdriver")
    spec = SweepSpec(objects=("screwdriver",), loads=(3.0,), angles=(0.0, 0.6), splits=("train",))
    samples = [s for s in expand_sweep(spec, source) if s.surface == "handle_land"][::9]
    weight = obj.mass * GRAVITY
    for s in samples:
        assert np.hypot(*s.tangential) == pytest.approx(weight / 2, rel=1e-12)
        truth = source(s)
        cog_offset = float(truth.truth["cog_offset"])
        assert cog_offset == pytest.approx(s.offset, abs=1e-9)
        assert s.torsion == pytest.approx(weight * cog_offset / 2, rel=1e-9, abs=1e-12)
        np.testing.assert_allclose(truth.truth["applied_force"][:2], s.tangential, atol=1e-12)
    button = expand_sweep(SweepSpec(objects=("button_round",)), source)
    assert all(s.tangential == (0.0, 0.0) and s.torsion == 0.0 for s in button)


def test_stored_frames_carry_the_load(source, tmp_path):
    """Ideal sensor: stored taxel forces sum to the applied load (sensor contract, 1 %)."""
    spec = SweepSpec(objects=("button_round", "hex_key"), loads=(0.8,), faults=("none",),
                     splits=("val",), shard_size=64, gravity=False)  # fmt: skip
    generate_dataset(spec, tmp_path, source=source, progress=False)
    reader = DatasetReader(tmp_path)
    n = 0
    for b in reader.iter_batches("val", 32):
        ok = ~b.saturated.any(axis=(1, 2))
        total = b.forces.astype(float).sum(axis=(1, 2))
        np.testing.assert_allclose(total[ok, 2], b.sample["load"][ok], rtol=0.01)
        np.testing.assert_allclose(total[ok, :2], 0.0, atol=0.01 * 0.8)
        for i in range(len(b)):
            boxes, labels = b.boxes_of(i)
            assert len(boxes) >= 1
            assert {reader.class_names[k] for k in labels} == {
                reader.object_names[b.sample["object"][i]]
            }
        n += int(ok.sum())
    assert n > 40


def test_real_frames_identical_with_one_and_two_workers(source, tmp_path):
    before = physics_fingerprint()
    a = generate_dataset(SMALL, tmp_path / "a", source=source, workers=1, progress=False)
    b = generate_dataset(SMALL, tmp_path / "b", workers=2, progress=False)
    if physics_fingerprint() != before:  # spawned workers import the sources afresh
        pytest.skip("the simulator's source files changed while the test ran")
    assert a.complete and b.complete
    ma = json.loads((tmp_path / "a" / "manifest.json").read_text())
    mb = json.loads((tmp_path / "b" / "manifest.json").read_text())
    assert [e["sha256"] for e in ma["shards"]] == [e["sha256"] for e in mb["shards"]]
    fa = np.concatenate([x.forces for x in DatasetReader(tmp_path / "a").iter_batches("test", 16)])
    fb = np.concatenate([x.forces for x in DatasetReader(tmp_path / "b").iter_batches("test", 16)])
    np.testing.assert_array_equal(fa, fb)
    assert np.isnan(fa).any()  # the default fault preset flags dead taxels


def test_cli_dataset_resume_and_json(tmp_path, capsys):
    argv = ["dataset", "--out", str(tmp_path), "--objects", "button_round", "button_rect",
            "--loads", "1", "--shard-size", "4", "--no-progress", "--json"]  # fmt: skip
    assert main(argv + ["--max-shards", "2"]) == 0
    first = json.loads(capsys.readouterr().out)
    assert first["complete"] is False and first["shards_generated"] == 2
    assert main(argv) == 0
    second = json.loads(capsys.readouterr().out)
    assert second["complete"] is True and second["shards_kept"] == 2
    # button_round: 5 grid offsets (-4..4 mm), button_rect: 3 (-2..2 mm); test: 4 + 2
    assert second["counts"]["train"] == {"button_rect": 3, "button_round": 5}
    assert second["counts"]["val"] == {"button_rect": 3, "button_round": 5}
    assert second["counts"]["test"] == {"button_rect": 2, "button_round": 4}
    assert second["frames_total"] == 22 and second["spec"]["step"] == pytest.approx(2e-3)
    # the spec as the manifest records it, the default pad named (it said None)
    assert second["spec"] == DatasetReader(tmp_path).manifest["spec"]
    assert second["spec"]["pad"] == second["pad"] == "fingertip_16x16"
    assert main(argv[:-1]) == 0
    text = capsys.readouterr().out
    assert "complete" in text and "22 frames" in text


def test_cli_incomplete_summary_says_what_is_written_and_what_is_left(tmp_path, capsys):
    # the tester's run: 3 shards planned (train 6, val 6, test 4 frames), 1 written
    argv = ["dataset", "--out", str(tmp_path), "--objects", "button_round", "--step-mm", "4",
            "--max-shards", "1", "--no-progress"]  # fmt: skip
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "INCOMPLETE: 1 of 3 shards written (6 of 16 frames)" in text
    assert "rerun the same command to resume" in text
    assert "16 frames in 3 shards" not in text
    assert "  train       6 of 6 frames written: button_round 6/6" in text
    assert "  val         0 of 6 frames written: button_round 0/6" in text
    assert "  test        0 of 4 frames written: button_round 0/4" in text
    assert main([*argv, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert (data["shards_written"], data["frames_written"]) == (2, 12)
    assert data["counts_written"] == {
        "train": {"button_round": 6}, "val": {"button_round": 6}, "test": {"button_round": 0}
    }  # fmt: skip
    assert data["counts"]["test"] == {"button_round": 4}  # the plan, unchanged
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "complete, 16 frames in 3 shards" in text and "INCOMPLETE" not in text


@pytest.mark.parametrize(
    "extra, text",
    [
        (["--objects", "teapot"], "screwdriver"),
        (["--step-mm", "0"], "--step-mm"),
        (["--step-mm", "1000"], "--step-mm=1000.0: expected a number in [0.05, 100.0] mm"),
        (["--step-mm", "0.002"], "--step-mm"),  # ran on past 30 s, writing nothing
        (["--angles-deg", "nan"], "--angles-deg[0]"),
        (["--angles-deg", "0", "1000"], "--angles-deg[1]=1000.0"),
        (["--roll-offsets-deg", "720"], "--roll-offsets-deg[0]"),
        (["--loads", "1", "2000"], "--loads[1]=2000.0: expected a load the pad can read"),
        (["--faults", "broken"], "harsh"),
        (["--backend", "dask"], "ray"),
        (["--workers", "0"], "workers"),
        (["--pad", "nopad"], "fingertip_16x16"),
    ],
)
def test_cli_bad_input(tmp_path, capsys, extra, text):
    code = main(["dataset", "--out", str(tmp_path), "--json", "--no-progress", *extra])
    assert code == 2
    out = json.loads(capsys.readouterr().out)
    assert text in out["message"]


def test_stored_shear_field_encodes_the_cog_lever_arm(source, tmp_path):
    """Gravity on an off-centre key: the stored frames' torsion / tangential load
    equals the grasp's distance from the COG (DESIGN: lever arm = torsion / F_t)."""
    spec = SweepSpec(objects=("hex_key",), loads=(3.0,), faults=("none",), splits=("test",),
                     shard_size=128)  # fmt: skip
    generate_dataset(spec, tmp_path, source=source, progress=False)
    reader = DatasetReader(tmp_path)
    c = (np.arange(reader.frame_shape[1]) - (reader.frame_shape[1] - 1) / 2) * source.pad.pitch
    X, Y = np.meshgrid(c, c)
    n = 0
    for fr in list(reader.iter_frames("test"))[::8]:
        if fr.truth["gross_slip"] or fr.saturated.any():
            continue
        f = fr.forces.astype(float)
        w = f[..., 2] / f[..., 2].sum()
        px, py = (w * X).sum(), (w * Y).sum()
        torsion = float(((X - px) * f[..., 1] - (Y - py) * f[..., 0]).sum())
        ft = f[..., :2].sum(axis=(0, 1))
        weight = get_object("hex_key").mass * GRAVITY
        assert np.hypot(*ft) == pytest.approx(weight / 2, rel=0.01)
        assert torsion / np.hypot(*ft) == pytest.approx(fr.sample["offset"], rel=0.02, abs=2e-4)
        n += 1
    assert n >= 8
