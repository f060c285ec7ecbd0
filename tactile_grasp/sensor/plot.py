"""Picture of a tactile frame: normal-force heat map with tangential-force arrows.

matplotlib is imported lazily (Agg backend) so that importing the sensor package never
needs it. The image is drawn in the pad frame in millimetres (x right, y up; taxel
``(r, c)`` at ``x = (c - (cols-1)/2)·pitch``), so arrows point the way the object's
traction on the pad points. Ground-truth boxes (if any) are outlined.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..exceptions import OptionalDependencyError
from .frame import TactileFrame

__all__ = ["plot_frame", "save_frame_png"]


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - matplotlib is a core dependency
        raise OptionalDependencyError("frame plots", "matplotlib") from exc
    return plt


def plot_frame(
    frame: TactileFrame,
    ax=None,
    *,
    title: str | None = None,
    arrow_scale: float | None = None,
    show_boxes: bool = True,
):
    """Draw ``frame`` on ``ax`` (a new figure if None); returns the axes.

    Args:
        frame: the frame to draw.
        ax: matplotlib axes or None.
        title: title text (default: object name and totals).
        arrow_scale: shear force [N] drawn as one pitch of arrow length (default: the
            largest taxel shear, so the longest arrow spans one pitch).
        show_boxes: outline the ground-truth boxes.
    """
    plt = _pyplot()
    if ax is None:
        _, ax = plt.subplots(figsize=(6.0, 5.2))
    pad = frame.pad
    p_mm = pad.pitch * 1e3
    w, h = pad.size[0] * 1e3, pad.size[1] * 1e3
    fn = np.array(frame.normal, dtype=float)
    im = ax.imshow(
        np.ma.masked_invalid(fn),
        origin="lower",
        extent=(-w / 2, w / 2, -h / 2, h / 2),
        cmap="viridis",
        interpolation="nearest",
        vmin=0.0,
    )
    cb = ax.figure.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    cb.set_label("normal force per taxel fn [N]")
    dead = ~frame.valid
    c = pad.taxel_centers() * 1e3
    if dead.any():
        ax.plot(c[dead][:, 0], c[dead][:, 1], "x", color="red", ms=5, label="invalid taxel")
    if frame.saturated is not None and frame.saturated.any():
        s = frame.saturated
        ax.plot(c[s][:, 0], c[s][:, 1], "s", mfc="none", mec="orange", ms=7, label="saturated")
    sh = np.where(frame.valid[..., None], frame.shear, 0.0)
    mag = np.hypot(sh[..., 0], sh[..., 1])
    scale = arrow_scale if arrow_scale is not None else float(mag.max())
    if scale > 0:
        k = p_mm / scale
        show = mag > 1e-3 * mag.max()
        ax.quiver(
            c[show][:, 0],
            c[show][:, 1],
            sh[show][:, 0] * k,
            sh[show][:, 1] * k,
            angles="xy",
            scale_units="xy",
            scale=1.0,
            color="white",
            width=0.004,
            headwidth=4,
            headlength=4,
        )
    truth = frame.truth
    if show_boxes and truth is not None:
        for (x1, y1, x2, y2), fid in zip(truth.boxes, truth.box_face_ids):
            X = (np.array([x1, x2, x2, x1, x1]) - pad.cols / 2) * p_mm
            Y = (np.array([y1, y1, y2, y2, y1]) - pad.rows / 2) * p_mm
            ax.plot(X, Y, "--", color="tab:red", lw=1.0)
            ax.text(X[0], Y[2], f"face {fid}", color="tab:red", fontsize=7, va="bottom")
    tot = frame.total_force
    if title is None:
        name = truth.object_name if truth is not None else "measured frame"
        title = (
            f"{name}: F = ({tot[0]:.3f}, {tot[1]:.3f}, {tot[2]:.3f}) N, "
            f"Mz = {frame.torsion * 1e3:.3f} N·mm"
        )
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("pad x [mm]")
    ax.set_ylabel("pad y [mm]")
    ax.set_xlim(-w / 2, w / 2)
    ax.set_ylim(-h / 2, h / 2)
    ax.set_aspect("equal")
    if scale > 0:
        ax.text(
            0.01,
            0.01,
            f"arrow of one pitch = {scale:.3g} N shear",
            transform=ax.transAxes,
            color="white",
            fontsize=7,
        )
    if dead.any() or (frame.saturated is not None and frame.saturated.any()):
        ax.legend(loc="upper right", fontsize=7)
    return ax


def save_frame_png(frame: TactileFrame, path: str | Path, **kwargs) -> Path:
    """Draw ``frame`` (see :func:`plot_frame`) and save it as a PNG at ``path``."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 5.2))
    plot_frame(frame, ax, **kwargs)
    fig.tight_layout()
    out = Path(path)
    from .._io import save_figure

    save_figure(fig, out, dpi=120)
    plt.close(fig)
    return out
