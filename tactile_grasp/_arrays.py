"""Small array helpers shared by every floor (no project imports).

Each is a few numpy operations cheaper than its general numpy counterpart on the tiny
arrays of the control loop (``np.cross``/``np.linalg.norm`` spend microseconds in
dispatch), or a read-only copy for frozen result dataclasses; and the bounded cache
the per-shape and per-mask tables of the loop live in.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "frozen",
    "cross3",
    "norm3",
    "neighbour_sum",
    "grow4",
    "BoundedCache",
    "unloaded_mean",
    "valid_mean",
    "jsonable",
]


class BoundedCache(dict):
    """A dict of built values holding at most ``limit`` of them, the least recently
    used forgotten first (the per-pad, per-shape and per-dead-mask tables of the loop:
    a handful in use). Evicting the oldest rather than clearing all keeps the tables
    of the frames in flight, so what a frame gets does not depend on how many other
    keys came before it (a fill reused within its pose tolerance stays reused)."""

    def __init__(self, limit: int) -> None:
        super().__init__()
        self.limit = max(int(limit), 1)

    def fetch(self, key: Any, build: Any, *args: Any) -> Any:
        """The value of ``key``, built by ``build(*args)`` when absent."""
        value = self.pop(key, None)
        if value is None:
            value = build(*args)
            while len(self) >= self.limit:
                del self[next(iter(self))]
        self[key] = value  # (re)inserted last: the most recently used
        return value


def frozen(a: Any, dtype: Any = float) -> np.ndarray:
    """A read-only copy of ``a`` (as ``dtype``; ``None`` keeps its dtype)."""
    out = np.array(a, dtype=dtype, copy=True)
    out.flags.writeable = False
    return out


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors."""
    return np.array(
        (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    )


def norm3(v: np.ndarray) -> float:
    """Euclidean norm of a small vector."""
    return math.sqrt(float(v @ v))


def neighbour_sum(a: np.ndarray) -> np.ndarray:
    """Sum of the 4-neighbours of every taxel (axes 0 and 1; zero beyond the border)."""
    out = np.zeros_like(a)
    out[1:] += a[:-1]
    out[:-1] += a[1:]
    out[:, 1:] += a[:, :-1]
    out[:, :-1] += a[:, 1:]
    return out


def grow4(mask: np.ndarray) -> np.ndarray:
    """4-neighbour dilation of a boolean taxel mask."""
    out = mask.copy()
    out[1:] |= mask[:-1]
    out[:-1] |= mask[1:]
    out[:, 1:] |= mask[:, :-1]
    out[:, :-1] |= mask[:, 1:]
    return out


def unloaded_mean(stack: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """``(offset, ok, noise)`` of unloaded frames ``stack`` (n, rows, cols, 3): the
    per-taxel mean (NaN where a frame read NaN), the taxels valid on every axis, and the
    square root of the median over them of the per-axis sample variance (3,), or None
    when no taxel is valid (the tare's rules: ``Tare.from_frames`` and the detector's
    ``GripMean.from_frames``)."""
    with np.errstate(invalid="ignore"):
        offset = stack.mean(axis=0)
        ok = np.isfinite(offset).all(axis=-1)
        if not ok.any():
            return offset, ok, None
        var = stack[:, ok].var(axis=0, ddof=1)  # (n_ok, 3)
    return offset, ok, np.sqrt(np.median(var, axis=0))


def valid_mean(stack: np.ndarray, min_share: float = 0.5) -> np.ndarray:
    """Per-taxel mean (rows, cols, 3) of frames ``stack`` (n, rows, cols, 3) over the
    frames where the taxel read validly on every axis; NaN where that is fewer than
    ``min_share`` of them (a dropout in one frame does not kill the taxel: the grip
    references' rule)."""
    valid = ~np.isnan(stack).any(axis=-1)
    count = valid.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(valid[..., None], stack, 0.0).sum(axis=0) / count[..., None]
    mean[count < min_share * len(stack)] = np.nan
    return mean


def jsonable(obj: Any) -> Any:
    """``obj`` with numpy arrays and scalars as Python lists and numbers, dict keys as
    strings, and NaN or infinite floats as None (JSON's null: ``json.dumps(...,
    allow_nan=False)`` writes it; bare ``NaN`` tokens are no JSON)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj
