"""Training loop of the tactile detector (Adam on the paper's Eqs. 7-10 loss).

Data: arrays of frames ``(N, rows, cols, 3)`` [N] with per-frame boxes [taxel] and
class ids (from :mod:`.data`: the simulator sweep or the dataset store).

Augmentation (``augment=True``): each batch is rotated by a random multiple of 90 deg
about the pad normal (square pads only). This is an exact symmetry of the physics: the
scene rotated by +90 deg maps a pad point ``(x, y)`` to ``(-y, x)`` and a tangential
force ``(fx, fy)`` to ``(-fy, fx)``; the normal force is unchanged; a box
``(x1, y1, x2, y2)`` becomes ``(W - y2, x1, W - y1, x2)`` [taxel]. Mirror images are
not used (an irregular button is not mirror-symmetric).

Optimiser: Adam, learning rate ``lr`` with a cosine decay to 5 % over the epochs,
weight decay ``weight_decay``; batch norm in training mode; the seed fixes the
initial weights, the batch order and the augmentation.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import torch

from tactile_grasp._checks import as_array, check_name, check_positive
from tactile_grasp.exceptions import InputError, ShapeError

from .detector import Detector
from .loss import encode_targets, yolo_loss
from .model import ModelConfig, TactileYOLO

__all__ = ["TrainConfig", "TrainResult", "train_detector", "rotate90"]


@dataclass(frozen=True)
class TrainConfig:
    """Hyper-parameters.

    Attributes:
        epochs: passes over the training frames.
        batch_size: frames per step.
        lr: peak learning rate [-].
        weight_decay: Adam weight decay [-].
        seed: seed of the weights, batch order and augmentation.
        lambda_coord, lambda_noobj, lambda_class: loss weights (paper Eqs. 8-10).
        lambda_frame: weight of the auxiliary frame-class cross-entropy.
        conf_target: objectness target, ``"one"`` or ``"iou"``.
        augment: random 90 deg rotations (square pads).
        threads: torch intra-op threads during training.
        model: architecture (rows/cols/classes are set from the data).
        oversample: class name -> integer factor: frames of that class are seen this
            many times per epoch (e.g. the hard hex/Torx key pair).
    """

    epochs: int = 40
    batch_size: int = 64
    lr: float = 4e-3
    weight_decay: float = 1e-4
    seed: int = 0
    lambda_coord: float = 5.0
    lambda_noobj: float = 0.5
    lambda_class: float = 1.0
    lambda_frame: float = 1.0
    conf_target: str = "one"
    augment: bool = True
    threads: int = 2
    model: dict = field(default_factory=dict)
    oversample: dict = field(default_factory=dict)

    def __post_init__(self):
        for name in ("epochs", "batch_size", "threads"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise InputError(name, v, "a positive integer")
        check_positive("lr", self.lr)
        check_name("conf_target", self.conf_target, ("one", "iou"))

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class TrainResult:
    """A trained detector and how it got there.

    Attributes:
        detector: the trained :class:`Detector`.
        history: per epoch ``{"epoch", "loss", "coord", "obj", "noobj", "cls", "frame"}``.
        seconds: wall time of the training loop [s].
        n_frames: training frames.
        dropped_boxes: boxes that did not fit their grid cell (per epoch, last epoch).
    """

    detector: Detector
    history: list[dict]
    seconds: float
    n_frames: int
    dropped_boxes: int


def rotate90(forces: np.ndarray, boxes: Sequence[np.ndarray], k: int):
    """Rotate frames ``(N, n, n, 3)`` [N] and their boxes [taxel] by ``k * 90`` deg about z.

    See the module docstring for the mapping. Returns ``(forces, boxes)``.
    """
    k = int(k) % 4
    f = np.asarray(forces)
    n = f.shape[1]
    if f.shape[2] != n:
        raise ShapeError("forces", f.shape, "(N, n, n, 3) (square pad)")
    out_b = [np.asarray(b, dtype=float).reshape(-1, 4).copy() for b in boxes]
    for _ in range(k):
        # new[r', c'] = old[n-1-c', r']  (clockwise in array display = +90 deg in x, y)
        f = np.rot90(f, k=-1, axes=(1, 2))
        fx, fy = f[..., 0].copy(), f[..., 1].copy()
        f = np.stack([-fy, fx, f[..., 2]], axis=-1)
        out_b = [np.stack([n - b[:, 3], b[:, 0], n - b[:, 1], b[:, 2]], axis=1) for b in out_b]
    return np.ascontiguousarray(f, dtype=np.float32), out_b


def _pad_of(pad: Any) -> tuple[dict, dict | None]:
    """``(checkpoint pad record, whole pad record or None)`` of ``train_detector``'s
    ``pad``: a ``TactilePad`` or preset name (both), or a pad record (its own keys)."""
    from tactile_grasp.sensor.pad import TactilePad, get_pad

    from .detector import pad_record

    if isinstance(pad, (TactilePad, str)):
        p = get_pad(pad)
        return {**pad_record(p), "normal_range_N": p.normal_range}, p.to_dict()
    if not isinstance(pad, dict):
        raise InputError("pad", pad, "a TactilePad, a pad preset name or a pad record")
    return {**pad, **pad_record(pad)}, None


def train_detector(
    forces,
    boxes: Sequence[np.ndarray],
    labels: Sequence[np.ndarray],
    class_names: Sequence[str],
    pad: Any,
    config: TrainConfig | None = None,
    *,
    normal_range: float | None = None,
    progress: bool | Callable[[dict], None] = False,
    record: dict | None = None,
    init: Detector | None = None,
) -> TrainResult:
    """Train a detector.

    Args:
        forces: (N, rows, cols, 3) frames [N] (NaN = invalid taxel).
        boxes: per frame (k, 4) boxes ``(x1, y1, x2, y2)`` [taxel].
        labels: per frame (k,) class ids into ``class_names``.
        class_names: the K classes.
        pad: the pad of the frames: a ``TactilePad`` (``load_pad("my_pad.json")``) or
            preset name, whose whole record the checkpoint keeps (``training["data"]
            ["pad_properties"]``: :meth:`Detector.trained_pad`, the no-contact gate at
            its noise, the verifier of its line table), or a pad record ``{"name",
            "rows", "cols", "pitch_m"}`` (``FrameSet.pad``) stored in the checkpoint; a
            record of a pad that is no preset needs its whole pad in ``record``
            (``record={"data": frames.meta}``), else the weights have no gate (warned).
        config: hyper-parameters.
        normal_range: per-taxel full-scale normal force [N] (input channel scale);
            default the pad's (``normal_range_N`` of a record), else 1 N.
        progress: ``True`` for a tqdm bar on stderr, or a callback per epoch.
        record: extra training record (data, command) stored in the checkpoint.
        init: start from this detector's weights (fine-tuning; same architecture).
    """
    cfg = config or TrainConfig()
    f_all = as_array("forces", forces, allow_nan=True, dtype=np.float32)
    if f_all.ndim != 4 or f_all.shape[-1] != 3:
        raise ShapeError("forces", f_all.shape, "(N, rows, cols, 3)")
    n = f_all.shape[0]
    if len(boxes) != n or len(labels) != n:
        raise InputError("boxes/labels", (len(boxes), len(labels)), f"{n} entries (one per frame)")
    names = tuple(class_names)
    rows, cols = f_all.shape[1:3]
    pad, props = _pad_of(pad)
    if (pad["rows"], pad["cols"]) != (rows, cols):  # before the training, not after it
        raise ShapeError(
            "forces",
            f_all.shape,
            f"(N, {pad['rows']}, {pad['cols']}, 3): frames of pad '{pad['name']}' "
            f"({pad['rows']} rows x {pad['cols']} columns)",
        )
    if normal_range is None:
        normal_range = float(pad.get("normal_range_N", 1.0))
    mcfg = ModelConfig(
        **{
            **cfg.model,
            "rows": int(rows),
            "cols": int(cols),
            "n_classes": len(names),
            "normal_range": float(normal_range),
        }
    )
    old_threads = torch.get_num_threads()
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    model = TactileYOLO(mcfg)
    if init is not None:
        try:
            model.load_state_dict(init.model.state_dict())
        except RuntimeError as exc:
            raise InputError("init", "<detector>", "a detector of the same architecture") from exc
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    frame_class = np.array(
        [int(np.asarray(lab).reshape(-1)[0]) if np.size(lab) else -1 for lab in labels]
    )
    pool = [np.arange(n)]
    for name, factor in cfg.oversample.items():
        k = names.index(check_name("oversample", name, names))
        pool += [np.flatnonzero(frame_class == k)] * (int(factor) - 1)
    pool = np.concatenate(pool)
    steps_per_epoch = max(1, math.ceil(pool.size / cfg.batch_size))
    total_steps = cfg.epochs * steps_per_epoch

    def lr_at(step: int) -> float:
        return cfg.lr * (0.05 + 0.95 * 0.5 * (1 + math.cos(math.pi * step / total_steps)))

    boxes = [np.asarray(b, dtype=float).reshape(-1, 4) for b in boxes]
    labels = [np.asarray(lab, dtype=np.int64).reshape(-1) for lab in labels]
    square = rows == cols
    bar = None
    if progress is True:
        from tqdm import tqdm

        bar = tqdm(total=total_steps, desc="train detector", file=sys.stderr, unit="step")
    history = []
    step = 0
    dropped = 0
    t0 = time.perf_counter()
    try:
        for epoch in range(cfg.epochs):
            model.train()
            perm = rng.permutation(pool)
            sums = {"loss": 0.0, "coord": 0.0, "obj": 0.0, "noobj": 0.0, "cls": 0.0, "frame": 0.0}
            dropped = 0
            for s in range(steps_per_epoch):
                idx = perm[s * cfg.batch_size : (s + 1) * cfg.batch_size]
                fb = f_all[idx]
                bb = [boxes[i] for i in idx]
                lb = [labels[i] for i in idx]
                if cfg.augment and square:
                    fb, bb = rotate90(fb, bb, int(rng.integers(4)))
                tg = encode_targets(bb, lb, mcfg)
                dropped += tg.dropped
                for g in opt.param_groups:
                    g["lr"] = lr_at(step)
                raw = model(torch.from_numpy(np.ascontiguousarray(fb)))
                terms = yolo_loss(
                    model,
                    raw,
                    tg,
                    lambda_coord=cfg.lambda_coord,
                    lambda_noobj=cfg.lambda_noobj,
                    lambda_class=cfg.lambda_class,
                    lambda_frame=cfg.lambda_frame,
                    target=cfg.conf_target,
                )
                opt.zero_grad(set_to_none=True)
                terms.total.backward()
                opt.step()
                vals = terms.as_floats()
                w = len(idx) / pool.size
                sums["loss"] += vals["total"] * w
                for key in ("coord", "obj", "noobj", "cls", "frame"):
                    sums[key] += vals[key] * w
                step += 1
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix(epoch=epoch + 1, loss=f"{vals['total']:.3f}")
            entry = {"epoch": epoch + 1, **sums}
            history.append(entry)
            if callable(progress):
                progress(entry)
    finally:
        if bar is not None:
            bar.close()
        torch.set_num_threads(old_threads)
    seconds = time.perf_counter() - t0
    model.eval()
    rec = {
        "train_config": cfg.to_dict(),
        "n_frames": int(n),
        "seconds": seconds,
        "final_loss": history[-1]["loss"] if history else None,
        **(record or {}),
    }
    if props is not None:  # the whole pad, for trained_pad (unless the record has it)
        data = rec.get("data")
        data = dict(data) if isinstance(data, dict) else {}
        data.setdefault("pad_properties", props)
        rec["data"] = data
    det = Detector(model, names, pad, training=rec)
    if not det.contact_gate:
        import warnings

        warnings.warn(
            f"train_detector: the weights do not know the whole pad '{pad['name']}' (no "
            "preset has that name, and the record holds none): they have no no-contact "
            "gate and no line-table verifier; pass the TactilePad as pad= "
            "(load_pad('my_pad.json')) or record={'data': frames.meta}",
            stacklevel=2,
        )
    return TrainResult(det, history, seconds, int(n), int(dropped))
