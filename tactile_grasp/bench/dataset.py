"""Dataset throughput: frames/s generated (1 and 2 workers), written and read.

- ``dataset.generate_1w``: :func:`generate_dataset` of a small real sweep
  (``button_round``, ``button_irregular`` and ``knob_eccentric`` surfaces at 2 mm,
  loads 1-4 N, shards of 16, default pad, ``default`` faults, train split only)
  into a fresh directory, one process: simulation + sensor model + HDF5 shards +
  manifest.
- ``dataset.generate_2w``: the same with 2 spawned worker processes (pool start-up
  included, so it understates the steady-state rate of long runs).
- ``dataset.generate_2w_pool``: 2 workers of a pool created once in the setup and
  reused (steady state of a long run: warm workers, cached simulators); its
  baseline is ``generate_1w``, timed in the same run, interleaved.
- ``dataset.store_write``: the store alone (analytic frames, 16×16 pad): frames/s
  through stacking, checksum and atomic HDF5 writes.
- ``dataset.read_batches``: :class:`DatasetReader` streaming batches of 64 with
  checksum verification.
"""

from __future__ import annotations

import atexit
import itertools
import shutil
import tempfile
from pathlib import Path

from . import BenchCase


def _tmpdir(prefix: str) -> Path:
    """A temporary directory removed when the process exits."""
    root = Path(tempfile.mkdtemp(prefix=prefix))
    atexit.register(shutil.rmtree, root, ignore_errors=True)
    return root


__all__ = ["cases"]

_SPEC_KW = {
    "objects": ("button_round", "button_irregular", "knob_eccentric"),
    "loads": (1.0, 2.0, 3.0, 4.0),
    "faults": ("default",),
    "splits": ("train",),
    "shard_size": 16,
}


def _real_spec():
    from tactile_grasp.dataset import SweepSpec

    return SweepSpec(**_SPEC_KW)


class _Generate:
    def __init__(self, workers: int, persistent_pool: bool = False):
        from tactile_grasp.dataset import expand_sweep
        from tactile_grasp.dataset.backends import make_process_pool
        from tactile_grasp.dataset.simulator import SimulatorSource

        self.workers = workers
        self.pool = make_process_pool(workers) if persistent_pool else None
        self.source = SimulatorSource()
        self.spec = _real_spec()
        self.frames = len(expand_sweep(self.spec, self.source))
        self.root = _tmpdir("tg_bench_ds_")
        self.counter = itertools.count()

    def __call__(self):
        from tactile_grasp.dataset import generate_dataset

        out = self.root / f"run{next(self.counter)}"
        generate_dataset(self.spec, out, source=self.source, workers=self.workers, progress=False)
        shutil.rmtree(out, ignore_errors=True)


def _frames() -> int:
    from tactile_grasp.dataset import expand_sweep
    from tactile_grasp.dataset.simulator import SimulatorSource

    try:
        return len(expand_sweep(_real_spec(), SimulatorSource()))
    except Exception:  # pragma: no cover - simulator not importable
        return 1


def _store_setup():
    from tactile_grasp.dataset import AnalyticSource, SweepSpec, expand_sweep
    from tactile_grasp.dataset.store import write_shard
    from tactile_grasp.dataset.worker import Tables, render_shard

    source = AnalyticSource(rows=16, cols=16, pitch=1e-3)
    spec = SweepSpec(loads=(1.0, 2.0, 3.0, 4.0), splits=("train",))
    samples = expand_sweep(spec, source)[:64]
    tables = Tables(source.object_names, ["sphere_small/cap", "sphere_large/cap",
                                          "sphere_large/side"], spec.faults)  # fmt: skip
    arrays = render_shard(source, samples, tables)
    root = _tmpdir("tg_bench_store_")

    def run():
        write_shard(root / "shard.h5", arrays)

    return run


def _read_setup():
    from tactile_grasp.dataset import AnalyticSource, DatasetReader, SweepSpec, generate_dataset

    source = AnalyticSource(rows=16, cols=16, pitch=1e-3)
    spec = SweepSpec(loads=(1.0, 2.0, 3.0, 4.0), n_seeds=4, splits=("train",), shard_size=64)
    root = _tmpdir("tg_bench_read_")
    generate_dataset(spec, root, source=source, progress=False)
    reader = DatasetReader(root)

    def run():
        for _ in reader.iter_batches("train", 64):
            pass

    return run, reader.num_frames("train")


_READ_FRAMES = 192  # 12 grid points x 4 loads x 4 seeds


def cases() -> list[BenchCase]:
    frames = _frames()
    return [
        BenchCase(
            "dataset.generate_1w",
            lambda: _Generate(1),
            unit="per_s",
            items_per_call=frames,
            warmup=1,
            repeats=3,
            note=f"frames/s, {frames} simulated frames, 1 process",
        ),
        BenchCase(
            "dataset.generate_2w",
            lambda: _Generate(2),
            unit="per_s",
            items_per_call=frames,
            warmup=1,
            repeats=3,
            note=f"frames/s, {frames} frames, 2 spawned workers (pool start included)",
        ),
        BenchCase(
            "dataset.generate_2w_pool",
            lambda: _Generate(2, persistent_pool=True),
            unit="per_s",
            items_per_call=frames,
            baseline="dataset.generate_1w",
            warmup=1,
            repeats=5,
            note=f"frames/s, {frames} frames, 2 workers, pool kept across calls (steady state)",
        ),
        BenchCase(
            "dataset.store_write",
            _store_setup,
            unit="per_s",
            items_per_call=64,
            warmup=3,
            repeats=30,
            note="frames/s, HDF5 shard write (64 frames 16x16, checksum, atomic rename)",
        ),
        BenchCase(
            "dataset.read_batches",
            lambda: _read_setup()[0],
            unit="per_s",
            items_per_call=_READ_FRAMES,
            warmup=2,
            repeats=20,
            note="frames/s, DatasetReader.iter_batches(64) with checksum verification",
        ),
    ]
