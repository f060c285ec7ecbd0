"""Dataset generator: 2 mm sweeps of every contact surface, sharded HDF5 store.

Sweep each contact surface of each catalogue object along the object's surface in
2 mm steps (paper, "Experiment"), over loads, in-plane pad angles, rolls, noise seeds
and sensor fault presets; render each sample with the tactile pad simulator; write
fixed-size shards (one HDF5 file each, atomically) and a JSON manifest with
checksums; resume interrupted runs; stream the result back with
:class:`DatasetReader`. Parallel on local processes (default) or on Ray.

Typical use::

    from tactile_grasp.dataset import SweepSpec, generate_dataset, DatasetReader

    result = generate_dataset(SweepSpec(objects=("button_round",)), "data/ds", workers=2)
    reader = DatasetReader("data/ds")
    for batch in reader.iter_batches("train", 64):
        ...

See :mod:`.spec` (sweep, splits, seeds, gravity shear), :mod:`.store` (file layout,
checksums), :mod:`.generate` (resume policy), :mod:`.backends` and :mod:`.reader`.
"""

from __future__ import annotations

from .analytic import AnalyticSource
from .backends import BACKENDS
from .generate import CORRUPT_POLICIES, GenerationResult, generate_dataset
from .reader import Batch, DatasetFrame, DatasetReader
from .source import FrameRecord, FrameSource, GravityShear, SurfaceSweep
from .spec import (
    SPLITS,
    SampleSpec,
    ShardPlan,
    SweepSpec,
    expand_sweep,
    grid_offsets,
    offgrid_offsets,
    plan_shards,
)
from .store import ShardArrays, arrays_checksum, read_shard, verify_shard

__all__ = [
    "AnalyticSource",
    "BACKENDS",
    "Batch",
    "CORRUPT_POLICIES",
    "DatasetFrame",
    "DatasetReader",
    "FrameRecord",
    "FrameSource",
    "GenerationResult",
    "GravityShear",
    "SPLITS",
    "SampleSpec",
    "ShardArrays",
    "ShardPlan",
    "SurfaceSweep",
    "SweepSpec",
    "arrays_checksum",
    "expand_sweep",
    "generate_dataset",
    "grid_offsets",
    "plan_shards",
    "read_shard",
    "offgrid_offsets",
    "verify_shard",
]
