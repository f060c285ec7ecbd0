"""Tactile frames on disk: :func:`save_frames`, :func:`load_frames`, :func:`load_streams`.

What it is for: frames recorded from a real pad (or simulated ones kept for later) go
through the same perception, detection and pose code as the simulator's frames
(``tactile-grasp perceive FILE``). A recording holds one or more *streams* (e.g. the
``left`` and ``right`` pads of a pinch), each a time-ordered list of frames of one pad.

Format (``.npz``: numpy's zip of arrays, read without pickles):

* ``header``: a JSON text ``{"format": "tactile_grasp.recording", "version": 1,
  "units": {...}, "streams": {name: {"pad": TactilePad.to_dict(), "n_frames": N,
  "meta": [one JSON object per frame]}}}``;
* per stream ``s``: ``s.forces`` (N, rows, cols, 3) float64 ``(fx, fy, fn)`` [N], NaN
  for an invalid taxel; ``s.timestamps`` (N,) [s], non-decreasing; ``s.temperatures``
  (N,) [K]; ``s.saturated`` (N, rows, cols) bool; ``s.measured`` (N,) bool.

Not stored: the simulator's ground truth (``TactileFrame.truth``); a recording holds
what a sensor gives. A frame's ``meta`` must be JSON (numpy scalars and arrays are
written as numbers and lists).

A bare force array (``.npy``, shape (rows, cols, 3) or (N, rows, cols, 3), in N, in
this package's convention: CONTRIBUTING.md, :mod:`.frame`) loads too, with its pad
named (``pad=``) and, for several frames, their period (``period=``; without it every
frame has timestamp 0, which is fine for perception but not for a closed loop). Its
frames are taken at 293.15 K, as measured readings (``measured=True``), saturated where
a force reaches the pad's per-taxel range (``SATURATION_SHARE`` of it or more: a sensor
that clips reads its full scale there, a lower bound of the force, which the estimators
fill in, :func:`~.frame.clipped_taxels`; a reading beyond the range is beyond what the
pad is stated to measure, and counts so too).

Loading checks what a reading must be (:func:`~.frame.check_reading`: a force beyond
ten times the pad's range is no reading in N, e.g. a frame in mN; a contact with its
sign flipped) and names the file, the stream and the frame index in its error.
"""

from __future__ import annotations

import json
import math
import os
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._io import save_npz
from ..exceptions import InputError, ShapeError
from .frame import TactileFrame, check_reading, reading_noise
from .pad import TactilePad, get_pad

__all__ = [
    "RECORDING_FORMAT",
    "RECORDING_VERSION",
    "DEFAULT_STREAM",
    "save_frames",
    "load_frames",
    "load_streams",
]

#: ``header["format"]`` of a recording file.
RECORDING_FORMAT = "tactile_grasp.recording"
#: The format version this code writes and reads.
RECORDING_VERSION = 1
#: The stream name :func:`save_frames` gives a plain list of frames.
DEFAULT_STREAM = "frames"
_UNITS = {"forces": "N", "timestamps": "s", "temperatures": "K"}
#: the temperature a bare array's frames are given [K] (it carries none)
_ROOM = 293.15
_ARRAYS = ("forces", "timestamps", "temperatures", "saturated", "measured")


#: a bare array's taxel reading at least this share of the pad's range is taken as
#: saturated [-]: a clipping sensor's full scale, within a float's rounding of a gain
#: applied after the clip
SATURATION_SHARE = 1.0 - 1e-9


def _json_value(value: Any):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON")


def _streams_of(frames: Any) -> dict[str, list]:
    if isinstance(frames, TactileFrame):
        return {DEFAULT_STREAM: [frames]}
    if isinstance(frames, Mapping):
        out = {}
        for name, seq in frames.items():
            if not isinstance(name, str) or not name or "." in name or "/" in name:
                raise InputError(
                    "frames",
                    f"<stream name {name!r}>",
                    "stream names that are non-empty strings without '.' or '/'",
                )
            out[name] = _frame_list(f"frames[{name!r}]", seq)
        if not out:
            raise InputError("frames", "<empty mapping>", "at least one stream of frames")
        return out
    return {DEFAULT_STREAM: _frame_list("frames", frames)}


def _frame_list(name: str, seq: Any) -> list:
    if isinstance(seq, TactileFrame):
        return [seq]
    if isinstance(seq, (str, bytes)) or not isinstance(seq, Sequence):
        raise InputError(
            name, f"<{type(seq).__name__}>", "a TactileFrame or a sequence of TactileFrames"
        )
    if not seq:
        raise InputError(name, "<empty sequence>", "at least one frame")
    for i, f in enumerate(seq):
        if not isinstance(f, TactileFrame):
            raise InputError(f"{name}[{i}]", f"<{type(f).__name__}>", "a TactileFrame")
    return list(seq)


def save_frames(path: Any, frames: Any) -> Path:
    """Write frames as a recording (``.npz``, module docstring).

    Args:
        path: the file to write; its name must end in ``.npz``. Missing folders are
            created; an existing file is replaced.
        frames: a :class:`TactileFrame`, a sequence of them (one stream,
            ``DEFAULT_STREAM``), or a mapping ``stream name -> sequence`` (e.g. a
            pinch's ``{"left": [...], "right": [...]}``). The frames of a stream share
            one pad and come in time order (non-decreasing timestamps).

    Returns:
        The path written.
    """
    p = _npz_path("path", path)
    streams = _streams_of(frames)
    header: dict[str, Any] = {
        "format": RECORDING_FORMAT,
        "version": RECORDING_VERSION,
        "units": _UNITS,
        "streams": {},
    }
    arrays = {}
    for name, seq in streams.items():
        pad = seq[0].pad
        for i, f in enumerate(seq):
            if f.pad != pad:
                raise InputError(
                    f"frames[{name!r}][{i}].pad",
                    f.pad.name,
                    f"the pad of the stream's first frame, {pad.name} (one pad a stream)",
                )
        t = np.array([f.timestamp for f in seq])
        _check_order(f"frames[{name!r}]", t)
        meta = []
        for i, f in enumerate(seq):
            try:
                meta.append(json.loads(json.dumps(f.meta, default=_json_value)))
            except (TypeError, ValueError) as exc:
                raise InputError(
                    f"frames[{name!r}][{i}].meta", f.meta, "JSON-serialisable values", str(exc)
                ) from exc
        header["streams"][name] = {"pad": pad.to_dict(), "n_frames": len(seq), "meta": meta}
        arrays[f"{name}.forces"] = np.stack([np.asarray(f.forces, dtype=float) for f in seq])
        arrays[f"{name}.timestamps"] = t
        arrays[f"{name}.temperatures"] = np.array([f.temperature for f in seq])
        arrays[f"{name}.saturated"] = np.stack([np.asarray(f.saturated, bool) for f in seq])
        arrays[f"{name}.measured"] = np.array([bool(f.measured) for f in seq])
    p.parent.mkdir(parents=True, exist_ok=True)
    # replaced in one step: no half-written file, and on a full disk none left, the
    # file named
    return save_npz(p, header=np.array(json.dumps(header)), **arrays)


def _check_order(where: str, t: np.ndarray) -> None:
    """A stream's timestamps ``t`` [s] must not decrease: the first frame that goes back
    in time is named (``where[i].timestamp``)."""
    back = np.flatnonzero(np.diff(t) < 0.0)
    if back.size:
        i = int(back[0]) + 1
        raise InputError(
            f"{where}[{i}].timestamp",
            float(t[i]),
            f"a time >= the frame before's {float(t[i - 1]):g} s (frames in time order)",
        )


def _npz_path(name: str, path: Any) -> Path:
    if not isinstance(path, (str, os.PathLike)) or not str(path):
        raise InputError(name, path, "a file path ending in .npz")
    p = Path(path)
    if p.suffix.lower() != ".npz":
        raise InputError(name, str(path), "a file name ending in .npz (a recording)")
    return p


def load_streams(path: Any, *, check: bool = True) -> dict[str, list[TactileFrame]]:
    """Every stream of a recording written by :func:`save_frames`, by name.

    Args:
        path: a ``.npz`` recording.
        check: test each frame as a reading of its pad (module docstring).

    Raises:
        InputError: naming the file (and the stream and frame) when it is missing, not
            a recording of this format and version, inconsistent, or holds a frame that
            is no reading of its pad.
    """
    p = Path(path) if isinstance(path, (str, os.PathLike)) else None
    if p is None or not p.is_file():
        raise InputError("path", path, "an existing recording file (.npz)")
    if p.suffix.lower() != ".npz":
        raise InputError("path", str(path), "a recording ending in .npz")
    where = p.name
    try:
        z = np.load(p, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:  # EOFError: empty
        raise InputError("path", str(path), "a recording (.npz) numpy can read", str(exc)) from exc
    if not isinstance(z, np.lib.npyio.NpzFile):  # an .npy array under an .npz name
        raise InputError(
            "path", str(path), "a recording (.npz, a zip of arrays)", "it is one array"
        )
    with z:
        if "header" not in z.files:
            raise InputError("path", str(path), "a tactile_grasp recording (no 'header' in it)")
        try:
            header = json.loads(str(z["header"]))
        except (ValueError, TypeError) as exc:
            raise InputError(f"{where}: header", "<unreadable>", "a JSON text", str(exc)) from exc
        if not isinstance(header, dict) or header.get("format") != RECORDING_FORMAT:
            raise InputError(
                f"{where}: header['format']",
                header.get("format") if isinstance(header, dict) else header,
                repr(RECORDING_FORMAT),
            )
        if header.get("version") != RECORDING_VERSION:
            raise InputError(
                f"{where}: header['version']",
                header.get("version"),
                f"{RECORDING_VERSION} (the version this tactile_grasp reads)",
            )
        streams = header.get("streams")
        if not isinstance(streams, dict) or not streams:
            raise InputError(f"{where}: header['streams']", streams, "at least one stream")
        out = {}
        for name, info in streams.items():
            missing = [k for k in _ARRAYS if f"{name}.{k}" not in z.files]
            if missing or not isinstance(info, dict):
                raise InputError(
                    f"{where}: stream {name!r}",
                    f"<without {', '.join(missing) or 'its header entry'}>",
                    f"the arrays {', '.join(_ARRAYS)} and a header entry",
                )
            pad = TactilePad.from_dict(info.get("pad"), name=f"{where}: stream {name!r} pad")
            arrays = {}
            for k in _ARRAYS:  # read here: a damaged or pickled member shows on reading
                try:
                    arrays[k] = z[f"{name}.{k}"]
                except (OSError, ValueError, zipfile.BadZipFile) as exc:
                    raise InputError(
                        f"{where}: {name}.{k}", "<unreadable>", "an array numpy can read", str(exc)
                    ) from exc
            out[name] = _frames(f"{where}[{name!r}]", pad, arrays, info.get("meta"), check)
    return out


def _frames(where: str, pad: TactilePad, a: dict, meta: Any, check: bool) -> list[TactileFrame]:
    forces = a["forces"]
    if forces.ndim != 4 or forces.shape[1:] != (pad.rows, pad.cols, 3):
        raise ShapeError(f"{where} forces", forces.shape, f"(N, {pad.rows}, {pad.cols}, 3)")
    n = forces.shape[0]
    if n == 0:
        raise InputError(f"{where}", "<no frames>", "at least one frame")
    for key, shape in (
        ("timestamps", (n,)),
        ("temperatures", (n,)),
        ("saturated", (n, pad.rows, pad.cols)),
        ("measured", (n,)),
    ):
        if a[key].shape != shape:
            raise ShapeError(f"{where} {key}", a[key].shape, str(shape))
    if not np.issubdtype(forces.dtype, np.floating):
        raise InputError(f"{where} forces", f"<{forces.dtype} array>", "floats in N (NaN: invalid)")
    if np.isinf(forces).any():
        raise InputError(f"{where} forces", "<inf values>", "finite floats or NaN (no inf)")
    for key in ("timestamps", "temperatures"):
        if a[key].dtype.kind not in "iuf":
            raise InputError(f"{where} {key}", f"<{a[key].dtype} array>", "numbers")
    t = np.asarray(a["timestamps"], dtype=float)
    if not np.isfinite(t).all():
        raise InputError(f"{where} timestamps", "<non-finite>", "finite times in s")
    _check_order(where, t)
    if meta is None:
        meta = [{}] * n
    if not isinstance(meta, list) or len(meta) != n or not all(isinstance(m, dict) for m in meta):
        raise InputError(f"{where} meta", f"<{type(meta).__name__}>", f"{n} JSON objects")
    noise = reading_noise(pad)
    out = []
    for i in range(n):
        if check:
            check_reading(f"{where}[{i}]", forces[i], pad, noise)
        try:
            out.append(
                TactileFrame(
                    forces=forces[i],
                    pad=pad,
                    timestamp=float(t[i]),
                    temperature=float(a["temperatures"][i]),
                    saturated=np.asarray(a["saturated"][i], dtype=bool),
                    measured=bool(a["measured"][i]),
                    meta=dict(meta[i]),
                )
            )
        except InputError as exc:
            raise InputError(f"{where}[{i}].{exc.argument}", exc.value, exc.expected) from exc
    return out


def load_frames(
    path: Any,
    *,
    stream: str | None = None,
    pad: Any = None,
    period: float | None = None,
    check: bool = True,
) -> list[TactileFrame]:
    """The frames of one stream of a recording, or of a bare force array.

    Args:
        path: a ``.npz`` recording (:func:`save_frames`) or a ``.npy`` force array of
            shape (rows, cols, 3) or (N, rows, cols, 3) [N] (module docstring).
        stream: which stream of a recording; None: its only one (a recording of
            several streams then needs the name; the error lists them).
        pad: the pad (a :class:`TactilePad` or a preset name): required for ``.npy``;
            for a recording, a check that the file's pad is this one.
        period: ``.npy`` only: the time between frames [s] (timestamps ``i * period``);
            None: every frame at 0 s.
        check: test each frame as a reading of its pad (module docstring).
    """
    p = Path(path) if isinstance(path, (str, os.PathLike)) else None
    if p is None or not p.is_file():
        raise InputError("path", path, "an existing frame file (.npz recording or .npy array)")
    want = None if pad is None else get_pad(pad)
    suffix = p.suffix.lower()
    if suffix == ".npz":
        if period is not None:
            raise InputError("period", period, "None for a recording (its frames carry times)")
        streams = load_streams(p, check=check)
        if stream is None:
            if len(streams) > 1:
                raise InputError(
                    "stream", None, f"one of the recording's streams: {', '.join(streams)}"
                )
            stream = next(iter(streams))
        if stream not in streams:
            raise InputError("stream", stream, f"one of {', '.join(streams)}")
        frames = streams[stream]
        if want is not None and frames[0].pad != want:
            raise InputError(
                "pad",
                want.name,
                f"the recording's own pad, {frames[0].pad.name}",
                f"{p.name} holds frames of {frames[0].pad.to_dict()}",
            )
        return frames
    if suffix != ".npy":
        raise InputError("path", str(path), "a .npz recording or a .npy force array")
    if stream is not None:
        raise InputError("stream", stream, "None for a .npy array (it holds one stream)")
    if want is None:
        raise InputError("pad", None, "the pad of a .npy force array (a preset name or pad)")
    try:
        forces = np.load(p, allow_pickle=False)
    except (OSError, ValueError, EOFError) as exc:  # EOFError: an empty file
        raise InputError("path", str(path), "a .npy array numpy can read", str(exc)) from exc
    shape = forces.shape  # the file's, for the error
    if forces.ndim == 3:
        forces = forces[None]
    if forces.ndim != 4 or forces.shape[1:] != (want.rows, want.cols, 3):
        raise ShapeError(
            p.name,
            shape,
            f"({want.rows}, {want.cols}, 3) or (N, {want.rows}, {want.cols}, 3) forces in N of "
            f"pad {want.name}",
        )
    if period is not None and (
        isinstance(period, (bool, np.bool_, str, bytes))
        or not isinstance(period, (int, float, np.integer, np.floating))
        or not math.isfinite(float(period))
        or float(period) <= 0.0
    ):  # "1ms" or [0.001] raised a ValueError / TypeError of float() before
        raise InputError("period", period, "a positive time between frames in s, or None")
    n = forces.shape[0]
    if forces.dtype.kind == "f":
        forces = forces.astype(float, copy=False)
    with np.errstate(invalid="ignore"):  # a bare array carries no flags: the range test's
        # (at the full scale: a clipping sensor's reading there is a lower bound; only
        # beyond it, a device clipped at exactly 0.5 N went unflagged and its readings
        # were measured as values, 3 mm short on a 12 N Torx pinch)
        lim = SATURATION_SHARE
        saturated = (np.abs(forces[..., :2]) >= lim * want.shear_range).any(axis=-1) | (
            np.abs(forces[..., 2]) >= lim * want.normal_range
        )
    arrays = {
        "forces": forces,
        "timestamps": np.zeros(n) if period is None else np.arange(n) * float(period),
        "temperatures": np.full(n, _ROOM),
        "saturated": saturated,
        "measured": np.ones(n, dtype=bool),
    }
    return _frames(p.name, want, arrays, [{"source": p.name}] * n, check)
