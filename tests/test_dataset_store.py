"""Shard store, manifest and the streaming reader (analytic Hertz source)."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest

from tactile_grasp.dataset import (
    AnalyticSource,
    DatasetReader,
    SweepSpec,
    arrays_checksum,
    expand_sweep,
    generate_dataset,
    read_shard,
)
from tactile_grasp.dataset.analytic import hertz_radius
from tactile_grasp.exceptions import CorruptShardError, DataError, UnknownNameError

SPEC = SweepSpec(loads=(0.5, 1.5), angles=(0.0, 0.4), faults=("none", "default"), shard_size=7)


@pytest.fixture(scope="module")
def source():
    return AnalyticSource(rows=8, cols=8)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory, source):
    out = tmp_path_factory.mktemp("ds")
    result = generate_dataset(SPEC, out, source=source, progress=False)
    return out, result


def test_analytic_frames_carry_the_applied_wrench(source):
    """Independent check of the test source: taxel sums equal the applied load
    and torsion (no faults), contact radius is Hertz's."""
    spec = SweepSpec(faults=("none",), loads=(1.0, 2.0), angles=(0.0, 0.7))
    for s in expand_sweep(spec, source):
        rec = source(s)
        f = rec.forces
        assert f[..., 2].sum() == pytest.approx(s.load, rel=1e-12)
        assert f[..., 0].sum() == pytest.approx(s.tangential[0], abs=1e-12)
        assert f[..., 1].sum() == pytest.approx(s.tangential[1], abs=1e-12)
        X, Y = np.meshgrid((np.arange(8) - 3.5) * source.pitch, (np.arange(8) - 3.5) * source.pitch)
        w = f[..., 2] / f[..., 2].sum()
        X, Y = X - (w * X).sum(), Y - (w * Y).sum()  # about the force centroid
        moment = float((X * f[..., 1] - Y * f[..., 0]).sum())
        assert moment == pytest.approx(s.torsion, rel=1e-9, abs=1e-15)
    a = hertz_radius(1.0, 10e-3, source.e_star)
    # F = 1 N, R = 10 mm, E* = 0.5 MPa / (1 - 0.49^2): a = (3FR / 4E*)^(1/3)
    assert a == pytest.approx((3 * 1.0 * 0.01 / (4 * 0.5e6 / (1 - 0.49**2))) ** (1 / 3))


def test_manifest_contents(dataset, source):
    out, result = dataset
    m = json.loads((out / "manifest.json").read_text())
    assert m["format"] == "tactile_grasp.dataset/1"
    assert SweepSpec.from_dict(m["spec"]) == replace(SPEC, pad="analytic_8x8")
    assert m["class_names"] == list(source.class_names)
    assert m["source"]["pad"] == {"name": "analytic_8x8", "rows": 8, "cols": 8, "pitch": 1.25e-3}
    assert m["complete"] is True
    samples = expand_sweep(SPEC, source)
    assert m["frames_total"] == len(samples) == result.frames_total
    for split in ("train", "val", "test"):
        mine = [s for s in samples if s.split == split]
        assert m["splits"][split] == len(mine)
        for obj in source.object_names:
            assert m["counts"][split][obj] == sum(s.object_name == obj for s in mine)
        shards = [e for e in m["shards"] if e["split"] == split]
        assert sum(e["count"] for e in shards) == len(mine)
        assert all(e["count"] == 7 for e in shards[:-1])
    for e in m["shards"]:
        arrays = read_shard(out / e["file"]).arrays
        assert arrays_checksum(arrays) == e["sha256"]
        with h5py.File(out / e["file"]) as f:
            assert f.attrs["sha256"] == e["sha256"]
            assert f["forces"].dtype == np.float32
            assert f["forces"].chunks is not None
        assert arrays["forces"].shape == (e["count"], 8, 8, 3)
        names = [m["tables"]["objects"][i] for i in arrays["sample/object"]]
        assert {k: names.count(k) for k in set(names)} == e["frames_per_object"]


def test_stored_frames_equal_rendered_ones(dataset, source):
    out, _ = dataset
    reader = DatasetReader(out)
    samples = {(s.split, s.index): s for s in expand_sweep(SPEC, source)}
    n = 0
    for split in reader.splits:
        for fr in reader.iter_frames(split):
            s = samples[(split, fr.index)]
            rec = source(s)
            np.testing.assert_array_equal(fr.forces, rec.forces.astype(np.float32))
            np.testing.assert_array_equal(fr.contact_mask, rec.contact_mask)
            np.testing.assert_array_equal(fr.boxes, rec.boxes.astype(np.float32))
            assert reader.class_names[fr.labels[0]] == s.object_name == fr.object_name
            assert fr.surface == s.surface and fr.faults == s.faults
            assert fr.sample["seed"] == s.seed
            assert fr.sample["offset"] == s.offset and fr.sample["load"] == s.load
            np.testing.assert_array_equal(fr.truth["contact_centre"], rec.truth["contact_centre"])
            n += 1
    assert n == len(samples) == len(reader)
    assert reader.spec == replace(SPEC, pad="analytic_8x8")
    assert sum(sum(c.values()) for c in reader.counts.values()) == n


@pytest.mark.parametrize("batch_size", [1, 5, 7, 16])
def test_batches_span_shards_and_match_frames(dataset, batch_size):
    out, _ = dataset
    reader = DatasetReader(out)
    frames = list(reader.iter_frames("train"))
    batches = list(reader.iter_batches("train", batch_size))
    assert [len(b) for b in batches[:-1]] == [batch_size] * (len(batches) - 1)
    assert sum(len(b) for b in batches) == len(frames) == reader.num_frames("train")
    forces = np.concatenate([b.forces for b in batches])
    np.testing.assert_array_equal(forces, np.stack([f.forces for f in frames]))
    k = 0
    for b in batches:
        assert b.box_offsets[0] == 0 and b.box_offsets[-1] == len(b.boxes)
        for i in range(len(b)):
            boxes, labels = b.boxes_of(i)
            np.testing.assert_array_equal(boxes, frames[k].boxes)
            np.testing.assert_array_equal(labels, frames[k].labels)
            assert b.sample["index"][i] == frames[k].index
            k += 1
    dropped = list(reader.iter_batches("train", 16, drop_last=True))
    assert all(len(b) == 16 for b in dropped)


def test_shuffle_is_a_seeded_permutation(dataset):
    reader = DatasetReader(DatasetReader(dataset[0]).directory)
    a = np.concatenate(
        [b.sample["index"] for b in reader.iter_batches("val", 6, shuffle=True, seed=1)]
    )
    b = np.concatenate(
        [b.sample["index"] for b in reader.iter_batches("val", 6, shuffle=True, seed=1)]
    )
    c = np.concatenate(
        [b.sample["index"] for b in reader.iter_batches("val", 6, shuffle=True, seed=2)]
    )
    np.testing.assert_array_equal(a, b)
    assert sorted(a) == list(range(reader.num_frames("val")))
    assert not np.array_equal(a, c)
    assert not np.array_equal(a, np.sort(a))


def test_reader_bad_arguments(dataset):
    reader = DatasetReader(dataset[0])
    with pytest.raises(UnknownNameError) as info:
        reader.num_frames("holdout")
    assert "train" in str(info.value)
    with pytest.raises(ValueError, match="batch_size"):
        next(reader.iter_batches("train", 0))
    with pytest.raises(ValueError, match="seed"):
        next(reader.iter_batches("train", 2, shuffle=True))
    with pytest.raises(DataError, match="manifest.json"):
        DatasetReader(dataset[0] / "nowhere")


def _copy(src: Path, dst: Path) -> Path:
    dst.mkdir()
    for p in src.iterdir():
        (dst / p.name).write_bytes(p.read_bytes())
    return dst


def test_truncated_shard_is_reported_by_name(dataset, tmp_path):
    out = _copy(dataset[0], tmp_path / "copy")
    victim = out / "train-00001.h5"
    data = victim.read_bytes()
    victim.write_bytes(data[: len(data) // 2])
    reader = DatasetReader(out)
    with pytest.raises(CorruptShardError) as info:
        for _ in reader.iter_batches("train", 4):
            pass
    assert "train-00001.h5" in str(info.value)
    assert Path(info.value.path).name == "train-00001.h5"
    # the frames before it were read; the corrupt shard is never skipped silently
    with pytest.raises(CorruptShardError, match="train-00001.h5"):
        reader.verify()


def test_altered_data_fails_the_checksum(dataset, tmp_path):
    out = _copy(dataset[0], tmp_path / "copy")
    victim = out / "val-00000.h5"
    with h5py.File(victim, "r+") as f:
        f["forces"][0, 0, 0, 2] += 1.0
    with pytest.raises(CorruptShardError, match="val-00000.h5.*checksum"):
        list(DatasetReader(out).iter_frames("val"))
    # an attacker/bug that also rewrites the file's checksum attribute is still
    # caught against the manifest
    with h5py.File(victim, "r+") as f:
        f.attrs["sha256"] = read_shard.__module__  # anything else
        arrays = {}
        f.visititems(
            lambda n, o: arrays.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None
        )
        f.attrs["sha256"] = arrays_checksum(arrays)
    with pytest.raises(CorruptShardError, match="val-00000.h5.*manifest"):
        list(DatasetReader(out).iter_frames("val"))


def test_missing_shard_is_reported(dataset, tmp_path):
    out = _copy(dataset[0], tmp_path / "copy")
    (out / "test-00000.h5").unlink()
    with pytest.raises(CorruptShardError, match="test-00000.h5.*missing"):
        list(DatasetReader(out).iter_frames("test"))


def test_incomplete_dataset_needs_opt_in(source, tmp_path):
    result = generate_dataset(SPEC, tmp_path, source=source, max_shards=2, progress=False)
    assert not result.complete and len(result.generated) == 2
    with pytest.raises(DataError, match="incomplete"):
        DatasetReader(tmp_path)
    reader = DatasetReader(tmp_path, allow_incomplete=True)
    assert len(reader) == 14
    assert math.isclose(reader.num_frames("train"), 14)


def test_bench_cases_are_well_formed():
    from tactile_grasp.bench import dataset as bench

    cases = {c.name: c for c in bench.cases()}
    assert {"dataset.generate_1w", "dataset.generate_2w", "dataset.store_write"} <= set(cases)
    assert cases["dataset.generate_2w_pool"].baseline == "dataset.generate_1w"
    assert all(c.unit == "per_s" and c.items_per_call > 1 for c in cases.values())
    cases["dataset.store_write"].setup()()  # runs once (no timing asserted)
    run, n = bench._read_setup()
    run()
    assert n == cases["dataset.read_batches"].items_per_call


_FULL_DISK_SCRIPT = """
import json, os, resource, signal, sys
import numpy as np
from tactile_grasp.dataset.store import ShardArrays, write_json_atomic, write_shard

signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails: EFBIG
rng = np.random.default_rng(0)
n = 64
arrays = {{
    "forces": rng.normal(size=(n, 16, 16, 3)).astype(np.float32),  # 196 kB, incompressible
    "box_offsets": np.zeros(n + 1, np.int64),
    "boxes": np.zeros((0, 4), np.float32),
    "box_labels": np.zeros(0, np.int16),
}}
resource.setrlimit(resource.RLIMIT_FSIZE, (50_000, 50_000))
out = {{}}
for key, write in (
    ("shard", lambda p: write_shard(p, ShardArrays(arrays))),
    ("manifest", lambda p: write_json_atomic(p, {{"x": "y" * 100_000}})),
):
    path = os.path.join({out!r}, key)
    try:
        write(path)
        out[key] = None
    except OSError as exc:
        out[key] = [exc.errno, exc.filename]
print(json.dumps({{"errors": out, "left": sorted(os.listdir({out!r}))}}))
"""


@pytest.mark.skipif(not hasattr(__import__("signal"), "SIGXFSZ"), reason="POSIX file limits")
def test_a_write_the_disk_refuses_is_an_oserror_naming_the_file(tmp_path):
    """A shard (or manifest) the file system cannot take: HDF5 segfaulted on closing the
    file (exit -11, the temporary file left); now an OSError naming the file."""
    import errno
    import subprocess
    import sys

    script = _FULL_DISK_SCRIPT.format(out=str(tmp_path))
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    for key in ("shard", "manifest"):
        assert report["errors"][key] == [errno.EFBIG, str(tmp_path / key)]
    assert report["left"] == []  # no temporary file, no half-written shard


def test_a_lock_the_disk_refuses_is_named_and_removed(tmp_path, monkeypatch):
    import errno
    import os

    import tactile_grasp.dataset.generate as gen

    class Full:
        def __init__(self, fd, mode):
            os.close(fd)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def write(self, text):
            raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(gen.os, "fdopen", Full)
    with pytest.raises(OSError) as info:
        generate_dataset(SPEC, tmp_path, source=AnalyticSource(rows=8, cols=8), progress=False)
    assert info.value.errno == errno.ENOSPC and info.value.filename == str(tmp_path / ".lock")
    assert not (tmp_path / ".lock").exists()  # no empty lock left behind
