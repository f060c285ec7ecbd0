"""Generation: determinism across workers/backends, resume, corruption, kill."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from tactile_grasp.dataset import (
    AnalyticSource,
    DatasetReader,
    SweepSpec,
    expand_sweep,
    generate_dataset,
    read_shard,
)
from tactile_grasp.exceptions import (
    ConfigurationError,
    CorruptShardError,
    DataError,
    InputError,
    OptionalDependencyError,
    UnknownNameError,
)

SPEC = SweepSpec(loads=(0.5, 1.5), angles=(0.0, 0.4), faults=("default",), shard_size=6)
SOURCE = AnalyticSource(rows=6, cols=6)


class FailingSource(AnalyticSource):
    """Raises on one sample (a worker crash in the middle of a run)."""

    def __init__(self, fail_split: str, fail_index: int):
        super().__init__(rows=6, cols=6)
        self.fail = (fail_split, fail_index)

    def __call__(self, sample):
        if (sample.split, sample.index) == self.fail:
            raise RuntimeError("simulated worker failure")
        return super().__call__(sample)


def _shard_data(out: Path) -> dict:
    m = json.loads((out / "manifest.json").read_text())
    return {e["name"]: read_shard(out / e["file"], e["sha256"]).arrays for e in m["shards"]}


def _assert_identical(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for name in a:
        assert a[name].keys() == b[name].keys()
        for k in a[name]:
            assert a[name][k].dtype == b[name][k].dtype
            np.testing.assert_array_equal(a[name][k], b[name][k], err_msg=f"{name}/{k}")


def _assert_each_sample_once(out: Path) -> None:
    reader = DatasetReader(out)
    samples = expand_sweep(SPEC, SOURCE)
    for split in reader.splits:
        idx = np.concatenate([b.sample["index"] for b in reader.iter_batches(split, 50)])
        n = sum(s.split == split for s in samples)
        np.testing.assert_array_equal(np.sort(idx), np.arange(n))  # none lost, none twice


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    result = generate_dataset(SPEC, out, source=SOURCE, workers=1, progress=False)
    assert result.complete and result.frames_generated == result.frames_total
    return out


def test_one_and_two_workers_give_identical_shards(serial, tmp_path):
    result = generate_dataset(SPEC, tmp_path, source=SOURCE, workers=2, progress=False)
    assert result.complete and result.workers == 2
    _assert_identical(_shard_data(serial), _shard_data(tmp_path))
    a = json.loads((serial / "manifest.json").read_text())
    b = json.loads((tmp_path / "manifest.json").read_text())
    assert a == b


def test_other_seed_gives_other_noise(serial, tmp_path):
    spec = SweepSpec(**{**SPEC.to_dict(), "seed": 5})
    generate_dataset(spec, tmp_path, source=SOURCE, progress=False)
    a = _shard_data(serial)["train-00000"]["forces"]
    b = _shard_data(tmp_path)["train-00000"]["forces"]
    assert a.shape == b.shape and not np.array_equal(a, b)


def test_resume_after_max_shards(serial, tmp_path):
    first = generate_dataset(SPEC, tmp_path, source=SOURCE, max_shards=3, progress=False)
    assert not first.complete and len(first.generated) == 3
    assert first.shards_written == 3 and first.frames_written == first.frames_generated
    assert first.frames_written < first.frames_total
    written = sum(sum(c.values()) for c in first.counts_written.values())
    assert written == first.frames_written and first.counts_written.keys() == first.counts.keys()
    second = generate_dataset(SPEC, tmp_path, source=SOURCE, max_shards=2, progress=False)
    assert len(second.generated) == 2 and not set(second.generated) & set(first.generated)
    assert set(second.kept) == set(first.generated)
    third = generate_dataset(SPEC, tmp_path, source=SOURCE, workers=2, progress=False)
    assert third.complete
    assert (third.shards_written, third.frames_written) == (third.shards_total, third.frames_total)
    assert third.counts_written == third.counts
    done = first.generated + second.generated + third.generated
    assert len(done) == len(set(done)) == third.shards_total
    _assert_each_sample_once(tmp_path)
    _assert_identical(_shard_data(serial), _shard_data(tmp_path))
    again = generate_dataset(SPEC, tmp_path, source=SOURCE, progress=False)
    assert again.generated == () and len(again.kept) == again.shards_total


@pytest.mark.parametrize("workers", [1, 2])
def test_resume_after_worker_failure(serial, tmp_path, workers):
    samples = expand_sweep(SPEC, SOURCE)
    n_train = sum(s.split == "train" for s in samples)
    bad = FailingSource("val", 3)  # in shard val-00000
    with pytest.raises(DataError, match="val-00000"):
        generate_dataset(SPEC, tmp_path, source=bad, workers=workers, progress=False)
    m = json.loads((tmp_path / "manifest.json").read_text())
    recorded = [e["name"] for e in m["shards"] if e["sha256"]]
    assert "val-00000" not in recorded and not m["complete"]
    if workers == 1:  # serial: everything before the failing shard was written
        assert len(recorded) == -(-n_train // SPEC.shard_size)
    assert not list(tmp_path.glob("*.tmp-*"))
    result = generate_dataset(SPEC, tmp_path, source=SOURCE, workers=workers, progress=False)
    assert result.complete and "val-00000" in result.generated
    assert set(result.kept) == set(recorded)
    _assert_each_sample_once(tmp_path)
    _assert_identical(_shard_data(serial), _shard_data(tmp_path))


_KILL_SCRIPT = """
import time
from tactile_grasp.dataset import AnalyticSource, SweepSpec, generate_dataset

class Slow(AnalyticSource):
    def __call__(self, sample):
        time.sleep(0.02)
        return super().__call__(sample)

spec = SweepSpec(**{spec!r})
src = Slow(rows=6, cols=6)
generate_dataset(spec, {out!r}, source=src, progress=False)
"""


def test_resume_after_kill(serial, tmp_path):
    """SIGKILL a generating process mid-way; resume loses and duplicates nothing."""
    out = tmp_path / "killed"
    spec = {**SPEC.to_dict()}
    script = _KILL_SCRIPT.format(spec=spec, out=str(out))
    proc = subprocess.Popen([sys.executable, "-c", textwrap.dedent(script)])
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            try:
                m = json.loads((out / "manifest.json").read_text())
                if sum(e["sha256"] is not None for e in m["shards"]) >= 3:
                    break
            except (FileNotFoundError, json.JSONDecodeError):
                pass
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    m = json.loads((out / "manifest.json").read_text())
    before = {e["name"] for e in m["shards"] if e["sha256"] is not None}
    assert 3 <= len(before) < len(m["shards"])
    result = generate_dataset(SPEC, out, source=SOURCE, progress=False)
    assert result.complete
    assert before <= set(result.kept) | set(result.adopted)
    assert not set(result.generated) & before
    assert not list(out.glob("*.tmp-*"))
    _assert_each_sample_once(out)
    _assert_identical(_shard_data(serial), _shard_data(out))


def test_unrecorded_shard_is_adopted(serial, tmp_path):
    """A crash between the rename and the manifest update leaves a valid file."""
    generate_dataset(SPEC, tmp_path, source=SOURCE, progress=False)
    path = tmp_path / "manifest.json"
    m = json.loads(path.read_text())
    m["shards"][2]["sha256"] = None
    m["complete"] = False
    path.write_text(json.dumps(m))
    (tmp_path / "train-00004.h5.tmp-999").write_bytes(b"half a file")
    result = generate_dataset(SPEC, tmp_path, source=SOURCE, progress=False)
    assert result.adopted == (m["shards"][2]["name"],) and result.generated == ()
    assert not (tmp_path / "train-00004.h5.tmp-999").exists()
    _assert_identical(_shard_data(serial), _shard_data(tmp_path))


def test_corrupt_shard_is_regenerated_and_reported(serial, tmp_path):
    generate_dataset(SPEC, tmp_path, source=SOURCE, progress=False)
    victim = tmp_path / "val-00001.h5"
    victim.write_bytes(victim.read_bytes()[:1000])
    (tmp_path / "test-00000.h5").unlink()
    with pytest.warns(UserWarning) as caught:
        result = generate_dataset(SPEC, tmp_path, source=SOURCE, progress=False)
    text = " ".join(str(w.message) for w in caught)
    assert "val-00001.h5" in text and "test-00000.h5" in text
    names = dict(result.regenerated)
    assert set(names) == {"val-00001", "test-00000"}
    assert "missing" in names["test-00000"]
    assert set(result.generated) == {"val-00001", "test-00000"}
    _assert_identical(_shard_data(serial), _shard_data(tmp_path))


def test_corrupt_shard_can_raise(tmp_path):
    generate_dataset(SPEC, tmp_path, source=SOURCE, progress=False)
    victim = tmp_path / "train-00002.h5"
    victim.write_bytes(victim.read_bytes()[:-50])
    with pytest.raises(CorruptShardError) as info:
        generate_dataset(SPEC, tmp_path, source=SOURCE, on_corrupt="raise", progress=False)
    assert Path(info.value.path).name == "train-00002.h5"


def test_other_dataset_in_same_directory_is_refused(tmp_path):
    generate_dataset(SPEC, tmp_path, source=SOURCE, max_shards=1, progress=False)
    other = SweepSpec(**{**SPEC.to_dict(), "loads": [0.5]})
    # the error names the field that differs, with both values
    with pytest.raises(
        ConfigurationError, match=r"spec\.loads \(there \[0\.5, 1\.5\], now \[0\.5\]\)"
    ):
        generate_dataset(other, tmp_path, source=SOURCE, progress=False)
    with pytest.raises(ConfigurationError, match="differs"):
        generate_dataset(SPEC, tmp_path, source=AnalyticSource(rows=5, cols=5), progress=False)


def test_bad_arguments(tmp_path):
    with pytest.raises(UnknownNameError) as info:
        generate_dataset(SPEC, tmp_path, source=SOURCE, backend="dask", progress=False)
    assert "process" in str(info.value) and "ray" in str(info.value)
    for bad in (0, 1.5, True):
        with pytest.raises(InputError, match=f"workers={bad}: expected an integer >= 1"):
            generate_dataset(SPEC, tmp_path / "w", source=SOURCE, workers=bad, progress=False)
    assert not (tmp_path / "w").exists()  # refused before its manifest was written
    with pytest.raises(UnknownNameError, match="regenerate"):
        generate_dataset(SPEC, tmp_path, source=SOURCE, on_corrupt="ignore", progress=False)
    with pytest.raises(InputError, match="max_shards"):
        generate_dataset(SPEC, tmp_path, source=SOURCE, max_shards=-1, progress=False)
    # a dict for the spec (AttributeError), a file for the directory (FileExistsError)
    with pytest.raises(InputError, match=r"spec=\{'loads': \[1.0\]\}: expected a SweepSpec"):
        generate_dataset({"loads": [1.0]}, tmp_path / "d", source=SOURCE, progress=False)
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match="out_dir=.*file': expected a directory, not an existing"):
        generate_dataset(SPEC, tmp_path / "file", source=SOURCE, progress=False)
    with pytest.raises(InputError, match="out_dir=None: expected a directory path"):
        generate_dataset(SPEC, None, source=SOURCE, progress=False)
    assert not (tmp_path / "d").exists()


def test_ray_missing_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(OptionalDependencyError) as info:
        generate_dataset(SPEC, tmp_path, source=SOURCE, backend="ray", progress=False)
    assert "tactile_grasp[ray]" in str(info.value) and "ray backend" in str(info.value)


@pytest.mark.ray
def test_ray_backend_matches_process_backend(serial, tmp_path):
    ray = pytest.importorskip("ray", reason="the optional 'ray' extra is not installed")
    os.environ.setdefault("RAY_DISABLE_USAGE_STATS", "1")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        result = generate_dataset(
            SPEC, tmp_path, source=SOURCE, backend="ray", workers=2, progress=False
        )
    finally:
        ray.shutdown()
    assert result.complete and result.backend == "ray"
    _assert_identical(_shard_data(serial), _shard_data(tmp_path))


class _FakeRay:
    """Ray's calls the backend makes, run in this process; ``init`` refuses
    ``num_cpus`` with a cluster to join, as Ray's own ``ray.init`` does."""

    class _Ref:
        def __init__(self, value):
            self.value = value

    def __init__(self):
        self.inits = []
        self.up = False

    def is_initialized(self):
        return self.up

    def init(self, address=None, num_cpus=None, **kw):
        from ray._private.services import canonicalize_bootstrap_address as joins

        if address is None and joins(None) is not None and num_cpus is not None:
            raise ValueError(
                "When connecting to an existing cluster, num_cpus and num_gpus must not "
                "be provided."
            )
        self.inits.append({"address": address, "num_cpus": num_cpus})
        self.up = True

    def remote(self, fn):
        ref = self._Ref
        get = self.get

        class Remote:
            def remote(self, *args):
                return ref(fn(*(get(a) if isinstance(a, ref) else a for a in args)))

        return Remote()

    def put(self, value):
        return self._Ref(value)

    def get(self, ref):
        return ref.value

    def wait(self, refs, num_returns=1):
        return refs[:num_returns], refs[num_returns:]

    def cancel(self, ref):
        pass

    def shutdown(self):
        self.up = False


def test_ray_backend_joins_the_cluster_ray_start_left(serial, tmp_path, monkeypatch):
    # README: `ray start --head`, then `tactile-grasp dataset --backend ray --workers
    # 64`: ray.init(num_cpus=64) found the cluster from ray start's address file and
    # refused the num_cpus (ValueError traceback, exit 1)
    pytest.importorskip("ray", reason="the optional 'ray' extra is not installed")
    from tactile_grasp.dataset import backends

    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    ray_tmp = tmp_path / "raytmp" / "ray"
    ray_tmp.mkdir(parents=True)
    monkeypatch.setenv("RAY_TMPDIR", str(ray_tmp.parent))  # ray start's address file
    (ray_tmp / "ray_current_cluster").write_text("10.1.2.3:6379\n")
    fake = _FakeRay()
    monkeypatch.setattr(backends, "import_ray", lambda: fake)
    out = tmp_path / "joined"
    result = generate_dataset(SPEC, out, source=SOURCE, backend="ray", workers=2, progress=False)
    assert result.complete and fake.inits == [{"address": "10.1.2.3:6379", "num_cpus": None}]
    _assert_identical(_shard_data(serial), _shard_data(out))
    (ray_tmp / "ray_current_cluster").unlink()  # no cluster: a local Ray of 2 CPUs
    fake.inits.clear()
    out = tmp_path / "local"
    result = generate_dataset(SPEC, out, source=SOURCE, backend="ray", workers=2, progress=False)
    assert result.complete and fake.inits == [{"address": None, "num_cpus": 2}]
    monkeypatch.setenv("RAY_ADDRESS", "10.9.9.9:6379")  # the variable before the file
    fake.inits.clear()
    generate_dataset(SPEC, tmp_path / "env", source=SOURCE, backend="ray", progress=False)
    assert fake.inits == [{"address": "10.9.9.9:6379", "num_cpus": None}]


def test_live_writer_lock_is_respected_and_stale_one_taken_over(tmp_path):
    (tmp_path / ".lock").write_text(str(os.getppid()))  # a live process
    with pytest.raises(ConfigurationError, match="being written by process"):
        generate_dataset(SPEC, tmp_path, source=SOURCE, progress=False)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (tmp_path / ".lock").write_text(str(dead.pid))  # its writer died
    result = generate_dataset(SPEC, tmp_path, source=SOURCE, progress=False)
    assert result.complete and not (tmp_path / ".lock").exists()


def test_unknown_backend_is_refused_before_anything_is_written(tmp_path):
    from tactile_grasp.exceptions import UnknownNameError

    out = tmp_path / "ds"
    with pytest.raises(UnknownNameError, match="backend"):
        generate_dataset(SPEC, out, source=SOURCE, backend="dask", progress=False)
    assert not out.exists()  # no directory, manifest or lock left behind


_KILL_POOL_SCRIPT = """
import os, time
from pathlib import Path
from tactile_grasp.dataset import AnalyticSource, SweepSpec, generate_dataset

class Slow(AnalyticSource):
    def __call__(self, sample):
        Path({pids!r}, str(os.getpid())).touch()  # the worker that renders it
        time.sleep(0.02)
        return super().__call__(sample)

if __name__ == "__main__":  # a spawned worker imports this file for Slow
    spec = SweepSpec(**{spec!r})
    generate_dataset(spec, {out!r}, source=Slow(rows=6, cols=6), workers=2, progress=False)
"""


def _gone(pid: int) -> bool:
    """The process ``pid`` has exited (a zombie that nobody reaped counts as gone)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return True
    return state in ("Z", "X")


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_killed_generator_leaves_no_worker_processes(tmp_path):
    """SIGKILL of a generator with a process pool: its workers end too (they waited on
    the pool's queue for good, idle, each holding its memory)."""
    out, pids = tmp_path / "killed", tmp_path / "pids"
    pids.mkdir()
    script = tmp_path / "generate.py"
    script.write_text(_KILL_POOL_SCRIPT.format(spec=SPEC.to_dict(), out=str(out), pids=str(pids)))
    proc = subprocess.Popen([sys.executable, str(script)])
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and len(list(pids.iterdir())) < 2:
            assert proc.poll() is None, "the generator ended before it was killed"
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait()
    workers = [int(p.name) for p in pids.iterdir()]
    assert len(workers) == 2
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and not all(_gone(p) for p in workers):
        time.sleep(0.05)
    alive = [p for p in workers if not _gone(p)]
    for p in alive:  # no leftovers from a failing run
        os.kill(p, signal.SIGKILL)
    assert not alive, f"workers {alive} outlived their killed generator"
    result = generate_dataset(SPEC, out, source=SOURCE, progress=False)
    assert result.complete
