"""Rendering one shard: samples -> frame records -> the shard's arrays.

:func:`render_shard` is a module-level function so that it pickles by reference
(``spawn`` process pools, Ray tasks). It depends only on the source and the samples,
never on what the process rendered before, so a shard is bitwise the same whichever
worker renders it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..exceptions import DataError
from .source import FrameRecord
from .spec import SampleSpec
from .store import ShardArrays

__all__ = ["Tables", "render_shard", "records_to_arrays"]


class Tables:
    """Name -> index tables of a data set (objects, ``object/surface``, faults)."""

    def __init__(self, objects: Sequence[str], surfaces: Sequence[str], faults: Sequence[str]):
        self.objects = tuple(objects)
        self.surfaces = tuple(surfaces)
        self.faults = tuple(faults)
        self._obj = {n: i for i, n in enumerate(self.objects)}
        self._surf = {n: i for i, n in enumerate(self.surfaces)}
        self._fault = {n: i for i, n in enumerate(self.faults)}

    def as_dict(self) -> dict:
        return {
            "objects": list(self.objects),
            "surfaces": list(self.surfaces),
            "faults": list(self.faults),
        }

    def object_index(self, name: str) -> int:
        return self._obj[name]

    def surface_index(self, obj: str, surface: str) -> int:
        return self._surf[f"{obj}/{surface}"]

    def fault_index(self, name: str) -> int:
        return self._fault[name]


def records_to_arrays(
    samples: Sequence[SampleSpec], records: Sequence[FrameRecord], tables: Tables
) -> ShardArrays:
    """Stack frame records (and their samples' inputs) into a shard's arrays."""
    if len(samples) != len(records) or not records:
        raise DataError(f"{len(records)} records for {len(samples)} samples")
    shape = records[0].forces.shape
    truth_keys = sorted(records[0].truth)
    for s, r in zip(samples, records):
        if r.forces.shape != shape:
            raise DataError(f"sample {s.split}[{s.index}]: frame shape {r.forces.shape} != {shape}")
        if sorted(r.truth) != truth_keys:
            raise DataError(f"sample {s.split}[{s.index}]: truth keys differ from the first frame")
    n_boxes = np.array([len(r.boxes) for r in records], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(n_boxes)]).astype(np.int64)
    arrays: dict[str, np.ndarray] = {
        "forces": np.stack([r.forces for r in records]).astype(np.float32),
        "contact_mask": np.stack([r.contact_mask for r in records]).astype(np.uint8),
        "face_id": np.stack([r.face_id for r in records]).astype(np.int16),
        "saturated": np.stack([r.saturated for r in records]).astype(np.uint8),
        "boxes": np.concatenate([r.boxes for r in records]).astype(np.float32).reshape(-1, 4),
        "box_labels": np.concatenate([r.box_labels for r in records]).astype(np.int16),
        "box_face_ids": np.concatenate([r.box_face_ids for r in records]).astype(np.int16),
        "box_offsets": offsets,
        "sample/index": np.array([s.index for s in samples], dtype=np.int64),
        "sample/object": np.array(
            [tables.object_index(s.object_name) for s in samples], dtype=np.int16
        ),
        "sample/surface": np.array(
            [tables.surface_index(s.object_name, s.surface) for s in samples], dtype=np.int16
        ),
        "sample/fault": np.array([tables.fault_index(s.faults) for s in samples], dtype=np.int16),
        "sample/offset": np.array([s.offset for s in samples], dtype=np.float64),
        "sample/angle": np.array([s.angle for s in samples], dtype=np.float64),
        "sample/roll": np.array(
            [np.nan if s.roll is None else s.roll for s in samples], dtype=np.float64
        ),
        "sample/load": np.array([s.load for s in samples], dtype=np.float64),
        "sample/tangential": np.array([s.tangential for s in samples], dtype=np.float64),
        "sample/torsion": np.array([s.torsion for s in samples], dtype=np.float64),
        "sample/seed": np.array([s.seed for s in samples], dtype=np.int64),
        "sample/grid_distance": np.array([s.grid_distance for s in samples], dtype=np.float64),
    }
    for key in truth_keys:
        arrays[f"truth/{key}"] = np.stack([r.truth[key] for r in records]).astype(np.float64)
    return ShardArrays(arrays)


def render_shard(source, samples: Sequence[SampleSpec], tables: Tables) -> ShardArrays:
    """Render every sample of a shard with ``source`` and stack the results."""
    records = []
    for s in samples:
        rec = source(s)
        if not isinstance(rec, FrameRecord):
            raise DataError(f"source returned {type(rec).__name__}, expected FrameRecord")
        records.append(rec)
    return records_to_arrays(samples, records, tables)
