"""Streaming reader of a generated data set (torch-free).

:class:`DatasetReader` opens a data set directory, reads its manifest, and streams
frames or batches split by split, one shard in memory at a time. Every shard is
checked against the manifest's checksum as it is read; a truncated or corrupt shard
raises :class:`~tactile_grasp.exceptions.CorruptShardError` naming the file (it is
never skipped). Batches may span shard boundaries; ``shuffle`` permutes the shard
order and the frames within each shard from a seed (a cheap, memory-bounded
shuffle, exact per shard).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._checks import check_name
from ..exceptions import DataError, InputError
from .store import ShardArrays, read_manifest, read_shard

__all__ = ["DatasetReader", "DatasetFrame", "Batch"]

_BOX_KEYS = ("boxes", "box_labels", "box_face_ids")


@dataclass(frozen=True)
class DatasetFrame:
    """One stored frame with its labels.

    Attributes:
        split: split name; index: position in the split.
        object_name, surface, faults: names resolved from the manifest tables.
        forces: (rows, cols, 3) float32 [N], pad frame ``(fx, fy, fn)``.
        contact_mask: (rows, cols) bool; face_id: (rows, cols) int16 (-1: none).
        saturated: (rows, cols) bool, taxels clipped at their range.
        boxes: (k, 4) float32 taxel coordinates; labels: (k,) class indices into
            :attr:`DatasetReader.class_names`; box_face_ids: (k,).
        sample: the sample inputs (``offset`` [m], ``angle`` [rad], ``roll`` [rad],
            ``load`` [N], ``tangential`` [N], ``torsion`` [N m], ``seed``, ...).
        truth: further truth (``cog_offset`` [m], ``axis_angle`` [rad], ...).
    """

    split: str
    index: int
    object_name: str
    surface: str
    faults: str
    forces: np.ndarray
    contact_mask: np.ndarray
    face_id: np.ndarray
    saturated: np.ndarray
    boxes: np.ndarray
    labels: np.ndarray
    box_face_ids: np.ndarray
    sample: dict
    truth: dict


@dataclass(frozen=True)
class Batch:
    """A batch of frames as stacked arrays (boxes ragged: flat + offsets).

    Attributes:
        split: split name.
        forces: (b, rows, cols, 3) float32 [N]; contact_mask: (b, rows, cols) bool;
        face_id: (b, rows, cols) int16; saturated: (b, rows, cols) bool.
        boxes: (m, 4) float32; box_labels: (m,) class indices; box_face_ids: (m,);
        box_offsets: (b + 1,) int64, frame ``i`` owns ``box_offsets[i]:box_offsets[i+1]``.
        sample: per-frame sample inputs, name -> (b, ...) array (``object`` index,
            ``offset`` [m], ``load`` [N], ``seed``, ``index``, ...).
        truth: per-frame truth, name -> (b, ...) array.
    """

    split: str
    forces: np.ndarray
    contact_mask: np.ndarray
    face_id: np.ndarray
    saturated: np.ndarray
    boxes: np.ndarray
    box_labels: np.ndarray
    box_face_ids: np.ndarray
    box_offsets: np.ndarray
    sample: dict
    truth: dict

    def __len__(self) -> int:
        return int(self.forces.shape[0])

    def boxes_of(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Boxes (k, 4) and their labels (k,) of frame ``i`` of the batch."""
        a, b = self.box_offsets[i], self.box_offsets[i + 1]
        return self.boxes[a:b], self.box_labels[a:b]


def _take(arrays: dict, idx: np.ndarray) -> dict:
    """The frames ``idx`` of a shard's arrays, boxes re-offset (internal)."""
    offs = arrays["box_offsets"]
    out = {k: v[idx] for k, v in arrays.items() if k not in _BOX_KEYS and k != "box_offsets"}
    if len(idx):
        rows = np.concatenate([np.arange(offs[i], offs[i + 1]) for i in idx]).astype(np.int64)
    else:
        rows = np.zeros(0, dtype=np.int64)
    for k in _BOX_KEYS:
        out[k] = arrays[k][rows]
    counts = offs[idx + 1] - offs[idx]
    out["box_offsets"] = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    return out


def _concat(parts: list[dict]) -> dict:
    if len(parts) == 1:
        return parts[0]
    out = {}
    for k in parts[0]:
        if k == "box_offsets":
            shifts = np.cumsum([0] + [p["box_offsets"][-1] for p in parts[:-1]])
            out[k] = np.concatenate(
                [parts[0][k][:1]] + [p[k][1:] + s for p, s in zip(parts, shifts)]
            )
        else:
            out[k] = np.concatenate([p[k] for p in parts])
    return out


class DatasetReader:
    """Stream a data set written by :func:`~tactile_grasp.dataset.generate_dataset`.

    Args:
        directory: the data set directory (holds ``manifest.json``).
        allow_incomplete: read a data set whose generation has not finished (only
            the shards already recorded); by default that raises :class:`DataError`.

    Raises:
        DataError: no or invalid manifest; incomplete data set.
    """

    def __init__(self, directory: str | Path, *, allow_incomplete: bool = False):
        self.directory = Path(directory)
        self.manifest = read_manifest(self.directory)
        missing = [s["name"] for s in self.manifest["shards"] if s["sha256"] is None]
        if missing and not allow_incomplete:
            raise DataError(
                f"data set {self.directory} is incomplete: {len(missing)} shard(s) not "
                f"generated yet (first: {missing[0]}); resume the generation"
            )
        self._shards = [s for s in self.manifest["shards"] if s["sha256"] is not None]
        tables = self.manifest["tables"]
        self.object_names: tuple[str, ...] = tuple(tables["objects"])
        self.surface_names: tuple[str, ...] = tuple(tables["surfaces"])
        self.fault_names: tuple[str, ...] = tuple(tables["faults"])

    @property
    def class_names(self) -> tuple[str, ...]:
        """Box class names; labels are indices into this tuple."""
        return tuple(self.manifest["class_names"])

    @property
    def splits(self) -> tuple[str, ...]:
        """Split names present in the data set, in storage order."""
        return tuple(self.manifest["splits"])

    @property
    def frame_shape(self) -> tuple[int, int]:
        """(rows, cols) of the pad."""
        pad = self.manifest["source"].get("pad", {})
        return int(pad["rows"]), int(pad["cols"])

    def __len__(self) -> int:
        return sum(s["count"] for s in self._shards)

    @property
    def counts(self) -> dict[str, dict[str, int]]:
        """Frames per split and object of the whole data set (from the manifest)."""
        return {k: dict(v) for k, v in self.manifest["counts"].items()}

    @property
    def spec(self):
        """The :class:`~tactile_grasp.dataset.spec.SweepSpec` the data set was made from."""
        from .spec import SweepSpec

        return SweepSpec.from_dict(self.manifest["spec"])

    def num_frames(self, split: str) -> int:
        """Frames of ``split`` available to read."""
        self._check_split(split)
        return sum(s["count"] for s in self._shards if s["split"] == split)

    def shard_names(self, split: str | None = None) -> list[str]:
        """Names of the readable shards (of ``split``), in storage order."""
        return [s["name"] for s in self._shards if split is None or s["split"] == split]

    def _check_split(self, split: str) -> None:
        check_name("split", split, self.splits)

    def read_shard(self, name: str) -> ShardArrays:
        """All arrays of shard ``name``, verified against the manifest checksum.

        Raises:
            CorruptShardError: the shard file is truncated, corrupt or missing.
        """
        entry = next((s for s in self._shards if s["name"] == name), None)
        if entry is None:
            check_name("name", name, [s["name"] for s in self._shards])
        return read_shard(self.directory / entry["file"], entry["sha256"])

    def verify(self) -> list[str]:
        """Check every shard; returns their names, raises on the first corrupt one."""
        for s in self._shards:
            self.read_shard(s["name"])
        return [s["name"] for s in self._shards]

    def _shard_iter(self, split: str, shuffle: bool, seed: int | None) -> Iterator:
        self._check_split(split)
        names = self.shard_names(split)
        rng = None
        if shuffle:
            if seed is None:
                raise InputError("seed", seed, "an integer seed when shuffle=True")
            rng = np.random.default_rng(seed)
            names = [names[i] for i in rng.permutation(len(names))]
        for name in names:
            arrays = self.read_shard(name).arrays
            n = arrays["forces"].shape[0]
            idx = rng.permutation(n) if rng is not None else np.arange(n)
            yield arrays, idx

    def iter_frames(
        self, split: str, *, shuffle: bool = False, seed: int | None = None
    ) -> Iterator[DatasetFrame]:
        """Frames of ``split`` one at a time (storage order unless ``shuffle``)."""
        surf_names = self.surface_names
        for arrays, idx in self._shard_iter(split, shuffle, seed):
            offs = arrays["box_offsets"]
            for i in idx:
                a, b = offs[i], offs[i + 1]
                sample = {
                    k.split("/", 1)[1]: v[i] for k, v in arrays.items() if k.startswith("sample/")
                }
                truth = {
                    k.split("/", 1)[1]: v[i] for k, v in arrays.items() if k.startswith("truth/")
                }
                yield DatasetFrame(
                    split=split,
                    index=int(sample["index"]),
                    object_name=self.object_names[int(sample["object"])],
                    surface=surf_names[int(sample["surface"])].split("/", 1)[1],
                    faults=self.fault_names[int(sample["fault"])],
                    forces=arrays["forces"][i],
                    contact_mask=arrays["contact_mask"][i].astype(bool),
                    face_id=arrays["face_id"][i],
                    saturated=arrays["saturated"][i].astype(bool),
                    boxes=arrays["boxes"][a:b],
                    labels=arrays["box_labels"][a:b],
                    box_face_ids=arrays["box_face_ids"][a:b],
                    sample=sample,
                    truth=truth,
                )

    def iter_batches(
        self,
        split: str,
        batch_size: int,
        *,
        shuffle: bool = False,
        seed: int | None = None,
        drop_last: bool = False,
    ) -> Iterator[Batch]:
        """Batches of ``batch_size`` frames of ``split`` (the last may be smaller).

        Args:
            split: split name.
            batch_size: frames per batch (>= 1).
            shuffle: permute shards and frames within shards from ``seed``.
            seed: shuffle seed (required with ``shuffle``).
            drop_last: drop a final batch smaller than ``batch_size``.
        """
        if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
            raise InputError("batch_size", batch_size, "an integer >= 1")
        parts: list[dict] = []
        have = 0
        for arrays, idx in self._shard_iter(split, shuffle, seed):
            pos = 0
            while pos < len(idx):
                take = min(batch_size - have, len(idx) - pos)
                parts.append(_take(arrays, idx[pos : pos + take]))
                have += take
                pos += take
                if have == batch_size:
                    yield self._batch(split, _concat(parts))
                    parts, have = [], 0
        if parts and not drop_last:
            yield self._batch(split, _concat(parts))

    @staticmethod
    def _batch(split: str, d: dict) -> Batch:
        return Batch(
            split=split,
            forces=d["forces"],
            contact_mask=d["contact_mask"].astype(bool),
            face_id=d["face_id"],
            saturated=d["saturated"].astype(bool),
            boxes=d["boxes"],
            box_labels=d["box_labels"],
            box_face_ids=d["box_face_ids"],
            box_offsets=d["box_offsets"],
            sample={k.split("/", 1)[1]: v for k, v in d.items() if k.startswith("sample/")},
            truth={k.split("/", 1)[1]: v for k, v in d.items() if k.startswith("truth/")},
        )
