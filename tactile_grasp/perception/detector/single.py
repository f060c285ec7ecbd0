"""Batch-1 inference of :class:`~.model.TactileYOLO` without the torch graph.

At batch 1 a traced torch graph spends most of its time in per-operator dispatch
(about 60 operators, ~300 us on one CPU thread for ~4 M multiply-adds). :class:`SingleFrameNet`
evaluates the same network -- batch norms folded into the convolutions -- as ~40 numpy
operations on channels-last arrays:

* each 3x3 convolution is an ``im2col`` (a strided view of a zero-padded buffer that is
  allocated once, reshaped into a ``(cells, 9 C_in)`` copy) times a
  ``(9 C_in, C_out)`` matrix, plus the folded bias and the leaky ReLU;
* the matrix products run in torch's ``mm`` on the numpy buffers (no copy), so the
  thread count is the one of ``torch.set_num_threads`` (numpy's BLAS would pick its own);
* the 1x1 head is split into its feature part and its context part, so the broadcast
  context vector is added once instead of being concatenated to every cell.

It gives the traced graph's head output to float32 rounding (~1e-5 absolute on logits
of order 10; checked in tests/test_detector_model.py). The padded buffers are reused
between calls, so one instance is not re-entrant: a lock serialises concurrent calls.
"""

from __future__ import annotations

import math
import threading

import numpy as np
import torch
from numpy.lib.stride_tricks import as_strided

from .model import TactileYOLO

__all__ = ["SingleFrameNet"]


class SingleFrameNet:
    """The network of ``model`` for one frame ``(rows, cols, 3)`` [N] (see module doc).

    Args:
        model: a :class:`~.model.TactileYOLO` (its batch norms are folded here; the
            model itself is not modified).
    """

    def __init__(self, model: TactileYOLO):
        m = model.fused()
        c = m.config
        self.config = c
        self.rows, self.cols = c.rows, c.cols
        self.s0 = 0.05 * c.normal_range  # channel scale of frame_channels [N]
        blocks = [*m.backbone, m.down]
        self._w = []  # (9 C_in, C_out) torch matrices, (kh, kw, c_in) row order
        self._b = []  # (C_out,) numpy biases
        self._stride = []
        for blk in blocks:
            conv = blk[0]
            w = conv.weight.detach().float()  # (C_out, C_in, 3, 3)
            self._w.append(w.permute(2, 3, 1, 0).reshape(-1, w.shape[0]).contiguous())
            self._b.append(conv.bias.detach().float().numpy().copy())
            self._stride.append(int(conv.stride[0]))
        lin = m.context[0]
        self._ctx_w = lin.weight.detach().float().numpy().T.copy()
        self._ctx_b = lin.bias.detach().float().numpy().copy()
        hw = m.head.weight.detach().float()[:, :, 0, 0]
        self._head_feat = hw[:, : c.c2].T.contiguous()  # torch, (c2, 5B + K)
        self._head_ctx = hw[:, c.c2 :].numpy().T.copy()  # (context, 5B + K)
        self._head_b = m.head.bias.detach().float().numpy().copy()
        self._frame_w = m.frame_head.weight.detach().float().numpy().T.copy()
        self._frame_b = m.frame_head.bias.detach().float().numpy().copy()
        # zero-padded channels-last input buffers of every convolution and their
        # im2col views (Ho, Wo, 3, 3, C_in)
        cins = [blk[0].in_channels for blk in blocks]
        size = (c.rows, c.cols)
        self._bufs, self._cols = [], []
        for cin, s in zip(cins, self._stride, strict=True):
            buf = np.zeros((size[0] + 2, size[1] + 2, cin), np.float32)
            ho, wo = size[0] // s, size[1] // s
            st = buf.strides
            view = as_strided(buf, (ho, wo, 3, 3, cin), (st[0] * s, st[1] * s, st[0], st[1], st[2]))
            self._bufs.append(buf)
            self._cols.append((view, ho * wo, (ho, wo, -1)))
            size = (ho, wo)
        self._lock = threading.Lock()

    def __call__(self, forces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Head of one frame.

        Args:
            forces: (rows, cols, 3) float32 taxel forces ``(fx, fy, fn)`` [N], NaN =
                invalid taxel (shape not checked here: the caller does).

        Returns:
            ``(cells, frame)``: (S_r * S_c, 5B + K) cell outputs in row-major cell order
            and (K,) frame-class logits -- the traced network's head without its
            broadcast frame logits.
        """
        with self._lock:
            return self._forward(forces)

    def _forward(self, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        inv = np.isnan(f).any(axis=-1)
        has_inv = inv.any()
        if has_inv:
            f = np.where(inv[..., None], np.float32(0.0), f)
        fx, fy = f[..., 0], f[..., 1]
        fn = np.maximum(f[..., 2], np.float32(0.0))
        s = max(float(fn.max()), 1e-9)
        ft = np.sqrt(fx * fx + fy * fy)
        x = self._bufs[0][1:-1, 1:-1]
        s0 = np.float32(self.s0)
        x[..., 0] = fx / s0
        x[..., 1] = fy / s0
        x[..., 2] = fn / s0
        x[..., 3] = ft / s0
        x[..., 4] = np.where(fn > 0.02 * s, np.arctan2(ft, fn) * np.float32(2.0 / math.pi), 0.0)
        x[..., 5] = fn / np.float32(s)
        x[..., 6] = inv if has_inv else 0.0
        n_conv = len(self._w)
        y = None
        feat = None
        for i in range(n_conv):
            view, n, shape = self._cols[i]
            a = torch.from_numpy(view.reshape(n, -1))
            y = torch.mm(a, self._w[i]).numpy()
            y += self._b[i]
            y = np.maximum(y, np.float32(0.1) * y)
            if i + 1 < n_conv:
                self._bufs[i + 1][1:-1, 1:-1] = y.reshape(shape)
            if i == n_conv - 2:
                feat = y
        g = np.concatenate([y.mean(axis=0), y.max(axis=0)]) @ self._ctx_w
        g += self._ctx_b
        g = np.maximum(g, np.float32(0.1) * g)
        cells = torch.mm(torch.from_numpy(feat), self._head_feat).numpy()
        cells += g @ self._head_ctx + self._head_b
        frame = g @ self._frame_w + self._frame_b
        return cells, frame
