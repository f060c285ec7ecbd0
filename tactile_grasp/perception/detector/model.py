"""The tactile detector network: a tiny single-stage, YOLO-style grid CNN.

Input: a batch of tactile frames ``(N, rows, cols, 3)`` of taxel forces ``(fx, fy, fn)``
[N] (CONTRIBUTING.md convention; NaN = invalid taxel). :func:`frame_channels` turns them
into ``C = 7`` dimensionless channels, cheaply and inside the network:

0-3. ``fx/s0, fy/s0, fn/s0, |f_t|/s0`` with ``s0 = normal_range / 20`` (a fixed
     physical scale, 0.05 N on the default pad: noise-robust, unlike a per-frame max);
4.   the direction tilt ``atan2(|f_t|, fn)/(pi/2)`` on loaded taxels (``fn > 2 % s``,
     ``s`` the frame's largest normal force), 0 elsewhere -- the force direction that
     follows the object's surface normal at edges and on curved faces (paper Eq. 6);
5.   ``fn / s`` (load-invariant shape of the normal-force map);
6.   the invalid-taxel mask (NaN taxels are zeroed in the other channels).

Backbone (stride 2, so a 16x16 pad gives an ``S x S = 8 x 8`` grid of 2x2-taxel cells):
conv3x3(C->c1) -> conv3x3/2(c1->c2) -> conv3x3(c2->c2) -> conv3x3(c2->c2),
each with batch norm and leaky ReLU (slope 0.1); a context branch (conv3x3/2 to a
4x4 map, global average and max pooling, a linear layer) whose vector is broadcast to
every cell (the object class is a property of the whole frame); then a 1x1 head.

Output per cell ``i`` and predictor ``j < B`` (paper Eqs. 7-10): the box centre
``(x, y)`` as an offset ``2 sigmoid(t) - 0.5`` in (-0.5, 1.5) cells from the cell's
corner (YOLOv5; a cell can predict a box centred just across its border), the box size
as ``sqrt(w/W) = 1.25 sigmoid(t_w)``, ``sqrt(h/H) = 1.25 sigmoid(t_h)`` (``W, H`` the
pad's columns and rows, so the paper's ``sqrt(w), sqrt(h)`` up to a constant; the gain
1.25 keeps pad-wide boxes off the sigmoid's flat end), an objectness ``c`` (sigmoid); and per cell the
class probabilities ``p(c)`` (softmax over the K catalogue classes).

Assumptions: one frame holds one object (all boxes of a cell share its class, as in
Eq. 10's per-cell class term); boxes are in continuous taxel coordinates
``(x1, y1, x2, y2)`` [taxel]; the pad is at most a few dozen taxels a side.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import torch
from torch import nn

from tactile_grasp.exceptions import InputError

__all__ = ["ModelConfig", "TactileYOLO", "frame_channels", "N_CHANNELS", "SIZE_GAIN"]

#: ``sqrt(w/W) = SIZE_GAIN * sigmoid(t)``: a box as wide as the pad needs no saturated
#: sigmoid (most tool contacts span the whole pad).
SIZE_GAIN = 1.25
#: Number of input channels made by :func:`frame_channels`.
N_CHANNELS = 7


@dataclass(frozen=True)
class ModelConfig:
    """Architecture of :class:`TactileYOLO`.

    Attributes:
        rows, cols: pad taxel rows and columns (must be even).
        n_classes: number of object classes K.
        boxes_per_cell: predictors per grid cell B.
        c1, c2: channel widths of the first and the later conv layers.
        context: width of the global context vector.
        normal_range: per-taxel full-scale normal force [N] (scales channels 0-3).
    """

    rows: int = 16
    cols: int = 16
    n_classes: int = 7
    boxes_per_cell: int = 2
    c1: int = 16
    c2: int = 48
    context: int = 32
    normal_range: float = 1.0

    def __post_init__(self):
        for name in ("rows", "cols", "n_classes", "boxes_per_cell", "c1", "c2", "context"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise InputError(name, v, "a positive integer")
        if self.rows % 2 or self.cols % 2:
            raise InputError("rows, cols", (self.rows, self.cols), "even taxel counts")
        if not (self.normal_range > 0 and math.isfinite(self.normal_range)):
            raise InputError("normal_range", self.normal_range, "a positive force in N")

    @property
    def grid(self) -> tuple[int, int]:
        """(S_rows, S_cols) of the output grid."""
        return (self.rows // 2, self.cols // 2)

    @property
    def cell(self) -> float:
        """Side of one grid cell [taxel]."""
        return 2.0

    def to_dict(self) -> dict:
        return asdict(self)


def frame_channels(forces: torch.Tensor, normal_range: float) -> torch.Tensor:
    """The 7 input channels (see the module docstring) of frames ``(N, rows, cols, 3)`` [N].

    Returns:
        (N, 7, rows, cols) float32 tensor [dimensionless].
    """
    invalid = torch.isnan(forces).any(dim=-1)
    f = torch.where(invalid.unsqueeze(-1), torch.zeros((), dtype=forces.dtype), forces)
    fx, fy, fn = f[..., 0], f[..., 1], f[..., 2]
    fn = fn.clamp_min(0.0)
    s = fn.flatten(1).amax(dim=1).clamp_min(1e-9).view(-1, 1, 1)
    ft = torch.sqrt(fx * fx + fy * fy)
    loaded = fn > 0.02 * s
    tilt = torch.where(loaded, torch.atan2(ft, fn) * (2.0 / math.pi), torch.zeros_like(fn))
    s0 = 0.05 * normal_range
    chans = [fx / s0, fy / s0, fn / s0, ft / s0, tilt, fn / s]
    chans.append(invalid.to(f.dtype))
    return torch.stack(chans, dim=1)


def _block(cin: int, cout: int, stride: int = 1, dilation: int = 1) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, stride=stride, padding=dilation, dilation=dilation, bias=False),
        nn.BatchNorm2d(cout),
        nn.LeakyReLU(0.1, inplace=True),
    )


class TactileYOLO(nn.Module):
    """The grid detector (see the module docstring).

    ``forward(forces)`` takes ``(N, rows, cols, 3)`` forces [N] and returns the raw head
    ``(N, S_r, S_c, 5B + K)``: per predictor ``(tx, ty, tw, th, tc)`` logits, then K
    class logits. :meth:`decode` turns it into boxes [taxel], objectness and class
    probabilities.
    """

    def __init__(self, config: ModelConfig):
        super().__init__()
        self.config = config
        c = config
        self.backbone = nn.Sequential(
            _block(N_CHANNELS, c.c1),
            _block(c.c1, c.c2, stride=2),
            _block(c.c2, c.c2),
            _block(c.c2, c.c2),
        )
        self.down = _block(c.c2, c.c2, stride=2)
        self.context = nn.Sequential(
            nn.Linear(2 * c.c2, c.context), nn.LeakyReLU(0.1, inplace=True)
        )
        self.head = nn.Conv2d(c.c2 + c.context, 5 * c.boxes_per_cell + c.n_classes, 1)
        self.frame_head = nn.Linear(c.context, c.n_classes)
        sr, sc = c.grid
        gy, gx = torch.meshgrid(torch.arange(sr), torch.arange(sc), indexing="ij")
        self.register_buffer("grid_x", gx.float().view(1, sr, sc, 1), persistent=False)
        self.register_buffer("grid_y", gy.float().view(1, sr, sc, 1), persistent=False)
        with torch.no_grad():  # start with low objectness (few false positives early)
            b = self.head.bias.view(-1)
            for j in range(c.boxes_per_cell):
                b[5 * j + 4] = -4.0

    def forward(self, forces: torch.Tensor) -> torch.Tensor:
        x = frame_channels(forces, self.config.normal_range)
        feat = self.backbone(x)
        low = self.down(feat)
        ctx = self.context(torch.cat([low.mean(dim=(2, 3)), low.amax(dim=(2, 3))], dim=1))
        frame = self.frame_head(ctx)
        ctx = ctx[:, :, None, None].expand(-1, -1, feat.shape[2], feat.shape[3])
        # the 1x1 head as a matrix product on channels-last features: same weights as
        # the Conv2d, but torch's CPU 1x1 convolution is ~50x slower at these sizes
        cat = torch.cat([feat, ctx], dim=1).permute(0, 2, 3, 1)
        w = self.head.weight
        out = nn.functional.linear(cat, w.view(w.shape[0], w.shape[1]), self.head.bias)
        frame = frame[:, None, None, :].expand(-1, out.shape[1], out.shape[2], -1)
        return torch.cat([out, frame], dim=-1)

    def decode(self, raw: torch.Tensor) -> dict[str, torch.Tensor]:
        """Boxes and probabilities from the raw head.

        Returns:
            dict with ``xy`` (N, S_r, S_c, B, 2) centres [taxel], ``sqrt_wh``
            (N, S_r, S_c, B, 2) ``sqrt(w/W), sqrt(h/H)`` [dimensionless], ``boxes``
            (N, S_r, S_c, B, 4) ``(x1, y1, x2, y2)`` [taxel], ``conf`` (N, S_r, S_c, B)
            objectness, ``probs`` (N, S_r, S_c, K) class probabilities.
        """
        c = self.config
        nb = c.boxes_per_cell
        n, sr, sc, _ = raw.shape
        box = raw[..., : 5 * nb].reshape(n, sr, sc, nb, 5)
        t = torch.sigmoid(box)
        cx = (self.grid_x + 2.0 * t[..., 0] - 0.5) * c.cell
        cy = (self.grid_y + 2.0 * t[..., 1] - 0.5) * c.cell
        sq = SIZE_GAIN * t[..., 2:4]
        w = sq[..., 0] ** 2 * c.cols
        h = sq[..., 1] ** 2 * c.rows
        boxes = torch.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], dim=-1)
        return {
            "xy": torch.stack([cx, cy], dim=-1),
            "sqrt_wh": sq,
            "boxes": boxes,
            "conf": t[..., 4],
            "probs": torch.softmax(raw[..., 5 * nb : 5 * nb + c.n_classes], dim=-1),
            "frame_logits": raw[:, 0, 0, 5 * nb + c.n_classes :],
        }

    @torch.no_grad()
    def fused(self) -> TactileYOLO:
        """An eval-mode copy with every batch norm folded into its convolution (the new
        convolutions' random initial weights, overwritten at once, come from a forked
        generator: the caller's torch RNG is left as it was)."""
        import copy

        m = copy.deepcopy(self).eval()
        for blk in [*m.backbone, m.down]:
            conv, bn = blk[0], blk[1]
            scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
            with torch.random.fork_rng(devices=[]):
                fused = nn.Conv2d(
                    conv.in_channels,
                    conv.out_channels,
                    3,
                    stride=conv.stride,
                    padding=conv.padding,
                    dilation=conv.dilation,
                    bias=True,
                )
            fused.weight.copy_(conv.weight * scale.view(-1, 1, 1, 1))
            fused.bias.copy_(bn.bias - bn.running_mean * scale)
            blk[0] = fused
            blk[1] = nn.Identity()
        return m
