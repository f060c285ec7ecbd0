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
    row: np.ndarray  # (N,) row index r
    col: np.ndarray  # (N,) column index c
    edge_rows: np.ndarray  # (N,) bool, first or last row
    edge_cols: np.ndarray  # (N,) bool, first or last column
    border_one: np.ndarray  # (2, N) rows: border (0/1), 1
    xy: np.ndarray  # (2, N) rows x, y [m]
    rldu: np.ndarray  # (4, N) rows right, left, down, up (clamped at the border)
    stack_shape: tuple[int, int]  # two doubled grids stacked with a blank row between
    low_offset: int  # flat offset of the lower doubled grid in the stack
    node_pos_low: np.ndarray  # (N,) node_pos on the lower grid of the stack
    link_pos_low: np.ndarray  # (P,) link_pos on the lower grid of the stack
    nbr4: np.ndarray  # (N, 4) 4-neighbours (up, down, left, right), -1 off the pad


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
    edge_rows = (r == 0) | (r == rows - 1)
    edge_cols = (c == 0) | (c == cols - 1)
    border_one = np.stack((border.astype(np.float64), np.ones_like(x)))
    xy = np.stack((x, y))
    rldu = np.stack((right, left, down, up))
    height = 2 * rows - 1
    low_offset = (height + 1) * width
    node_pos_low = node_pos + low_offset
    link_pos_low = link_pos + low_offset
    k = np.arange(rows * cols)
    nbr4 = np.stack(
        (
            np.where(r > 0, k - cols, -1),
            np.where(r < rows - 1, k + cols, -1),
            np.where(c > 0, k - 1, -1),
            np.where(c < cols - 1, k + 1, -1),
        ),
        axis=1,
    )
    for a in (
        inv_dx,
        inv_dy,
        ones_xy,
        r,
        c,
        edge_rows,
        edge_cols,
        border_one,
        nbr4,
        xy,
        rldu,
        node_pos_low,
        link_pos_low,
    ):
        a.setflags(write=False)
    return Grid(
        rows=rows, cols=cols, pitch=pitch, x=x, y=y, pair_i=pi, pair_j=pj, pair_dx=dx,
        pair_dy=dy, node_pos=node_pos, link_pos=link_pos, left=left, right=right, up=up,
        down=down, border=border, inv_dx=inv_dx, inv_dy=inv_dy, ones_xy=ones_xy, row=r,
        col=c, edge_rows=edge_rows, edge_cols=edge_cols, border_one=border_one, nbr4=nbr4, xy=xy, rldu=rldu,
        stack_shape=(2 * height + 1, width), low_offset=low_offset, node_pos_low=node_pos_low,
        link_pos_low=link_pos_low,
    )  # fmt: skip
