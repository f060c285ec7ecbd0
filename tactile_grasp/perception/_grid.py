"""Cached taxel-grid geometry shared by the perception modules (internal).

Flat indices ``k = r * cols + c``; the 4-neighbour pairs (horizontal then vertical)
with their positions on the doubled grid used for graph connectivity.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

__all__ = ["Grid", "grid"]


@dataclass(frozen=True)
class Grid:
    rows: int
    cols: int
    pitch: float
    x: np.ndarray  # (N,) taxel centre x [m]
    y: np.ndarray  # (N,) taxel centre y [m]
    pair_i: np.ndarray  # (P,) first taxel of each neighbour pair
    pair_j: np.ndarray  # (P,) second taxel (right or below)
    pair_dx: np.ndarray  # (P,) x_j - x_i [m]
    pair_dy: np.ndarray  # (P,) y_j - y_i [m]
    node_pos: np.ndarray  # (N,) flat index of each taxel on the doubled grid
    link_pos: np.ndarray  # (P,) flat index of each pair's link pixel on the doubled grid
    left: np.ndarray  # (N,) neighbour indices clamped at the border
    right: np.ndarray
    up: np.ndarray
    down: np.ndarray
    border: np.ndarray  # (N,) bool, taxel on the pad border
    inv_dx: np.ndarray  # (N,) 1 / (x[right] - x[left]) [1/m] (0 on a 1-wide pad)
    inv_dy: np.ndarray  # (N,) 1 / (y[down] - y[up]) [1/m]
    ones_xy: np.ndarray  # (N, 3) columns 1, x, y


@lru_cache(maxsize=16)
def grid(rows: int, cols: int, pitch: float) -> Grid:
    """Geometry of a ``rows x cols`` pad of pitch ``pitch`` [m] (cached)."""
    r, c = np.divmod(np.arange(rows * cols), cols)
    x = (c - (cols - 1) / 2.0) * pitch
    y = (r - (rows - 1) / 2.0) * pitch
    idx = np.arange(rows * cols).reshape(rows, cols)
    hi, hj = idx[:, :-1].ravel(), idx[:, 1:].ravel()
    vi, vj = idx[:-1].ravel(), idx[1:].ravel()
    pi = np.concatenate((hi, vi))
    pj = np.concatenate((hj, vj))
    width = 2 * cols - 1
    node_pos = (2 * r) * width + 2 * c
    ri, ci = np.divmod(pi, cols)
    rj, cj = np.divmod(pj, cols)
    link_pos = (ri + rj) * width + (ci + cj)
    left = idx[:, np.maximum(np.arange(cols) - 1, 0)].ravel()
    right = idx[:, np.minimum(np.arange(cols) + 1, cols - 1)].ravel()
    up = idx[np.maximum(np.arange(rows) - 1, 0)].ravel()
    down = idx[np.minimum(np.arange(rows) + 1, rows - 1)].ravel()
    border = (r == 0) | (r == rows - 1) | (c == 0) | (c == cols - 1)
    for a in (x, y, pi, pj, node_pos, link_pos, left, right, up, down, border):
        a.setflags(write=False)
    dx, dy = x[pj] - x[pi], y[pj] - y[pi]
    dx.setflags(write=False)
    dy.setflags(write=False)
    spanx = x[right] - x[left]
    spany = y[down] - y[up]
    inv_dx = np.divide(1.0, spanx, out=np.zeros_like(spanx), where=spanx > 0)
    inv_dy = np.divide(1.0, spany, out=np.zeros_like(spany), where=spany > 0)
    ones_xy = np.stack((np.ones_like(x), x, y), axis=1)
    for a in (inv_dx, inv_dy, ones_xy):
        a.setflags(write=False)
    return Grid(
        rows, cols, pitch, x, y, pi, pj, dx, dy, node_pos, link_pos, left, right, up, down,
        border, inv_dx, inv_dy, ones_xy,
    )  # fmt: skip
