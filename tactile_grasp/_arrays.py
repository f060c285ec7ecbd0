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

__all__ = ["frozen", "cross3", "norm3", "neighbour_sum", "grow4", "BoundedCache"]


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
