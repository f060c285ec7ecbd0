"""On-disk store: one HDF5 file per shard plus a JSON manifest.

Layout of a data set directory::

    manifest.json          spec, source description, class/object/surface/fault tables,
                           the shard list with per-shard counts and sha256 checksums
    train-00000.h5 ...     one file per shard (``val-*``, ``test-*`` likewise)

A shard file holds, for its ``n`` frames (datasets chunked along the frame axis,
gzip level 1):

- ``forces`` (n, rows, cols, 3) float32 [N], pad frame, ``(fx, fy, fn)``;
- ``contact_mask`` (n, rows, cols) uint8; ``face_id`` (n, rows, cols) int16;
  ``saturated`` (n, rows, cols) uint8 (taxels clipped at their range);
- ragged boxes: ``boxes`` (m, 4) float32 taxel coordinates, ``box_labels`` (m,)
  int16 class indices, ``box_face_ids`` (m,) int16, and ``box_offsets`` (n + 1,)
  int64 (frame ``i`` owns rows ``box_offsets[i]:box_offsets[i+1]``);
- ``sample/*``: the sample inputs per frame (``object`` / ``surface`` / ``fault``
  indices into the manifest tables, ``offset`` [m], ``angle`` [rad], ``roll`` [rad]
  (NaN where irrelevant), ``load`` [N], ``tangential`` (n, 2) [N], ``torsion``
  [N m], ``seed``, ``index`` (position in the split), ``grid_distance`` [m]);
- ``truth/*``: the source's further per-frame truth (``cog_offset`` [m],
  ``axis_angle`` [rad], ``transform_object_to_pad``, ...).

The checksum of a shard is the sha256 of its arrays (name, dtype, shape and bytes of
each dataset in sorted order), not of the file bytes, so it does not depend on the
HDF5 library's layout; it is stored in the manifest and as the file attribute
``sha256``. A shard is written under a temporary name and atomically renamed
(``os.replace``) once complete and flushed, so a file with the final name is never
half-written by us; a truncated or altered file is detected on open or by its
checksum and reported as :class:`~tactile_grasp.exceptions.CorruptShardError`.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._io import write_atomically
from ..exceptions import CorruptShardError, DataError, OptionalDependencyError

__all__ = [
    "FORMAT",
    "MANIFEST",
    "ShardArrays",
    "arrays_checksum",
    "write_shard",
    "read_shard",
    "verify_shard",
    "write_json_atomic",
    "read_manifest",
]

FORMAT = "tactile_grasp.dataset/1"
MANIFEST = "manifest.json"


def _h5py():
    try:
        import h5py
    except ImportError as exc:  # pragma: no cover - core dependency
        raise OptionalDependencyError("the dataset store", "h5py") from exc
    return h5py


@dataclass(frozen=True)
class ShardArrays:
    """The arrays of one shard, by dataset path (``forces``, ``sample/load``, ...)."""

    arrays: dict[str, np.ndarray]

    @property
    def count(self) -> int:
        """Number of frames."""
        return int(self.arrays["forces"].shape[0])

    @property
    def checksum(self) -> str:
        return arrays_checksum(self.arrays)


def arrays_checksum(arrays: dict[str, np.ndarray]) -> str:
    """sha256 (hex) of arrays: name, dtype, shape and C-order bytes, sorted by name."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(name.encode())
        h.update(a.dtype.str.encode())
        h.update(repr(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def write_shard(path: str | Path, shard: ShardArrays, attrs: dict | None = None) -> str:
    """Write ``shard`` to ``path`` atomically; returns its checksum.

    The file is built in memory, written as ``<path>.tmp-<pid>``, flushed and fsynced,
    then renamed. HDF5 itself never writes to the disk: a write it could not make (a
    full disk, a file size limit) crashed the interpreter (a segmentation fault on
    closing the file, the lock and the temporary file left behind); here it is an
    :class:`OSError` naming the file, and the temporary file is removed.
    """
    h5py = _h5py()
    path = Path(path)
    checksum = shard.checksum
    n = shard.count
    image = io.BytesIO()
    with h5py.File(image, "w", track_order=True) as f:
        for name in sorted(shard.arrays):
            a = np.ascontiguousarray(shard.arrays[name])
            kw = {}
            if a.ndim >= 1 and a.shape[0] > 0:
                rows = max(1, min(a.shape[0], 64 if a.shape[0] == n else 1024))
                kw = {"chunks": (rows, *a.shape[1:]), "compression": "gzip"}
                kw["compression_opts"] = 1
            f.create_dataset(name, data=a, **kw)
        f.attrs["format"] = FORMAT
        f.attrs["sha256"] = checksum
        f.attrs["count"] = n
        for k, v in (attrs or {}).items():
            f.attrs[k] = v

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as fh:
            fh.write(image.getbuffer())
            fh.flush()
            os.fsync(fh.fileno())

    write_atomically(path, write, sync_dir=True)
    return checksum


def read_shard(path: str | Path, expected_sha256: str | None = None) -> ShardArrays:
    """Read a whole shard and check it.

    Args:
        path: shard file.
        expected_sha256: checksum from the manifest (``None``: check against the
            checksum stored in the file only).

    Raises:
        CorruptShardError: the file is missing, unreadable, truncated, lacks datasets,
            or its arrays do not match the checksum; the error names the file.
    """
    h5py = _h5py()
    path = Path(path)
    if not path.is_file():
        raise CorruptShardError(path, "file is missing")
    arrays: dict[str, np.ndarray] = {}
    try:
        with h5py.File(path, "r") as f:
            stored = f.attrs.get("sha256")
            if isinstance(stored, bytes):
                stored = stored.decode()

            def visit(name, obj):
                if isinstance(obj, h5py.Dataset):
                    arrays[name] = obj[()]

            f.visititems(visit)
    except CorruptShardError:
        raise
    except Exception as exc:  # h5py raises OSError/KeyError/RuntimeError on damage
        raise CorruptShardError(path, f"cannot be read ({type(exc).__name__}: {exc})") from exc
    for key in ("forces", "box_offsets", "boxes", "box_labels"):
        if key not in arrays:
            raise CorruptShardError(path, f"dataset '{key}' is missing")
    actual = arrays_checksum(arrays)
    if stored is None:
        raise CorruptShardError(path, "no checksum attribute (incomplete write)")
    if actual != stored:
        raise CorruptShardError(path, f"data checksum {actual[:12]}… != stored {stored[:12]}…")
    if expected_sha256 is not None and actual != expected_sha256:
        raise CorruptShardError(
            path, f"data checksum {actual[:12]}… != manifest {expected_sha256[:12]}…"
        )
    n = arrays["forces"].shape[0]
    offs = arrays["box_offsets"]
    if offs.shape != (n + 1,) or offs[0] != 0 or offs[-1] != len(arrays["boxes"]):
        raise CorruptShardError(path, "box offsets inconsistent with the boxes")
    return ShardArrays(arrays)


def verify_shard(path: str | Path, expected_sha256: str | None = None) -> str:
    """Checksum of a valid shard, else :class:`CorruptShardError` naming it."""
    return read_shard(path, expected_sha256).checksum


def write_json_atomic(path: str | Path, data: dict) -> None:
    """Write JSON to ``path`` via a temporary file and ``os.replace``."""

    def write(tmp: Path) -> None:
        with open(tmp, "w") as fh:
            json.dump(data, fh, indent=1, sort_keys=False)
            fh.write("\n")
            fh.flush()
            os.fsync(fh.fileno())

    write_atomically(path, write, sync_dir=True)


def read_manifest(directory: str | Path) -> dict:
    """The manifest of a data set directory.

    Raises:
        DataError: no manifest, or it is not valid JSON of this format.
    """
    path = Path(directory) / MANIFEST
    if not path.is_file():
        raise DataError(f"{path} not found: not a tactile_grasp data set directory")
    try:
        with open(path) as fh:
            data = json.load(fh)
    except (OSError, json.JSONDecodeError) as exc:
        raise DataError(f"{path} is not valid JSON: {exc}") from exc
    if data.get("format") != FORMAT:
        raise DataError(f"{path}: format {data.get('format')!r}, expected {FORMAT!r}")
    return data
