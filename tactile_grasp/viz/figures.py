"""Matplotlib figures (Agg backend; matplotlib imported late).

* :func:`plot_tactile_frame` — heat map, shear quiver, surface segmentation and edges
  of one frame (the perception pipeline's output drawn over the simulator's frame).
* :func:`plot_pr_curves` — precision–recall curve per class (detector evaluation).
* :func:`plot_wrench_space` — 2-D projections of the grasp wrench space (primitive
  wrenches and their hull) with the task wrench set that the grasp must resist.
* :func:`plot_convergence` — closed loop: COG offset against re-grasp, grip force
  against time.

Each takes an output path (PNG) or an axes, and returns the path or the figure.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

__all__ = ["plot_tactile_frame", "plot_pr_curves", "plot_wrench_space", "plot_convergence"]


def _plt():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        try:
            matplotlib.use("Agg")
        except Exception:  # pragma: no cover
            pass
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path):
    if path is None:
        return fig
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    from .._io import save_figure

    save_figure(fig, path, dpi=110, bbox_inches="tight")
    _plt().close(fig)
    return path


def plot_tactile_frame(frame, path: str, *, result=None):
    """Heat map + shear arrows of ``frame`` with its surfaces, edges and boundary drawn.

    Args:
        frame: a :class:`~tactile_grasp.sensor.TactileFrame`.
        path: PNG to write.
        result: a :class:`~tactile_grasp.perception.Perception` (default: run
            :func:`~tactile_grasp.perception.perceive` on ``frame``).

    Returns:
        ``path``.
    """
    from tactile_grasp.commands.inspect import save_inspection_png
    from tactile_grasp.perception import perceive

    _plt()
    per = perceive(frame) if result is None else result
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    save_inspection_png(frame, per, path)
    return str(path)


def plot_pr_curves(curves: dict, path: str | None = None, *, title: str = "precision–recall"):
    """PR curve per class.

    Args:
        curves: ``{class: (recall (n,), precision (n,), ap)}``.
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.6, 4.6))
    for name, (rec, prec, ap) in sorted(curves.items()):
        ax.plot(rec, prec, label=f"{name} (AP {ap:.3f})")
    ax.set_xlim(0, 1.01)
    ax.set_ylim(0, 1.01)
    ax.set_xlabel("recall")
    ax.set_ylabel("precision")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    return _save(fig, path)


_AXES6 = ("fx [N]", "fy [N]", "fz [N]", "mx/s [N]", "my/s [N]", "mz/s [N]")
_AXES3 = ("fx [N]", "fy [N]", "mz/s [N]")


def plot_wrench_space(
    contacts,
    task=None,
    path: str | None = None,
    *,
    pairs: Sequence[tuple[int, int]] | None = None,
    n_edges: int = 8,
    torque_scale: float = 0.02,
    grip: float = 1.0,
):
    """Projections of the grasp wrench space with the task wrench set.

    The GWS drawn is the L1 one scaled by ``grip`` [N] of total normal force: the hull of
    ``grip × primitive wrenches`` (paper Figs. 14–15). The task set is drawn negated
    (the wrenches the grasp must apply). Torques are divided by ``torque_scale`` [m].
    """
    from scipy.spatial import ConvexHull, QhullError

    from tactile_grasp.grasp import primitive_wrenches

    plt = _plt()
    W = grip * primitive_wrenches(contacts, n_edges=n_edges, torque_scale=torque_scale)
    dim = W.shape[1]
    labels = _AXES6 if dim == 6 else _AXES3
    if pairs is None:
        pairs = [(0, 1), (1, 5), (3, 4)] if dim == 6 else [(0, 1), (0, 2), (1, 2)]
    fig, axes = plt.subplots(1, len(pairs), figsize=(4.4 * len(pairs), 4.2))
    axes = np.atleast_1d(axes)
    T = None
    if task is not None:
        T = -np.asarray(task.vertices, float).copy()
        T[:, dim // 2 :] /= torque_scale
    for ax, (i, j) in zip(axes, pairs):
        P = W[:, [i, j]]
        ax.scatter(P[:, 0], P[:, 1], s=8, color="#1f77b4", label="primitive wrenches")
        try:
            h = ConvexHull(np.vstack([P, [[0.0, 0.0]]]))
            loop = np.append(h.vertices, h.vertices[0])
            ax.fill(
                h.points[loop, 0],
                h.points[loop, 1],
                alpha=0.2,
                color="#1f77b4",
                label="GWS projection",
            )
        except QhullError:
            pass
        if T is not None:
            Q = T[:, [i, j]]
            ax.scatter(Q[:, 0], Q[:, 1], marker="x", color="#d62728", label="−task wrenches")
            try:
                h = ConvexHull(Q)
                loop = np.append(h.vertices, h.vertices[0])
                ax.plot(Q[loop, 0], Q[loop, 1], color="#d62728", lw=1)
            except QhullError:
                pass
        ax.axhline(0, color="k", lw=0.5)
        ax.axvline(0, color="k", lw=0.5)
        ax.set_xlabel(labels[i])
        ax.set_ylabel(labels[j])
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(
        f"grasp wrench space ({len(contacts)} contacts, {grip:g} N grip, s = {torque_scale * 1e3:g} mm)"
    )
    fig.tight_layout()
    return _save(fig, path)


def plot_convergence(trials, path: str | None = None):
    """Closed loop: |COG offset| against re-grasp and grip force against time.

    Args:
        trials: :class:`~tactile_grasp.sim.TrialResult` s of the tool task: their
            ``metrics["regrasp_log"]`` holds the true offset after each grasp (the first
            is the initial grasp) and their ``history`` the per-cycle ``t`` [s],
            ``grip`` [N] and ``offset_true`` / ``offset_est`` [m].
        path: PNG to write (None: return the figure).
    """
    plt = _plt()
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(14, 4))
    for tr in trials:
        h = tr.history
        log = tr.metrics.get("regrasp_log") or []
        off = np.abs([e["offset_true"] for e in log]) * 1e3
        label = f"{tr.object_name} seed {tr.seed}"
        a1.plot(np.arange(len(off)), off, marker="o", label=label)
        if "t" in h and "grip" in h:
            a2.plot(h["t"], h["grip"], lw=1)
        if "t" in h and "offset_true" in h and "offset_est" in h:
            # magnitudes: the estimate's sign is along the pad's view of the axis, the
            # truth's along the object's own axis
            (line,) = a3.plot(h["t"], np.abs(h["offset_true"]) * 1e3, lw=1)
            est = np.abs(np.asarray(h["offset_est"], float)) * 1e3
            std = np.asarray(h.get("offset_std", np.zeros(len(est))), float)
            # not observable yet (unloaded pads: lever arm 0/0) or implausible
            est[~(np.isfinite(std) & (std < 0.01) & (np.abs(est) < 150.0))] = np.nan
            a3.plot(h["t"], est, lw=1, ls="--", color=line.get_color())
    a1.axhline(2.0, color="r", ls="--", lw=1, label="2 mm target")
    a1.set_xlabel("grasp (0 = initial)")
    a1.set_ylabel("|COG offset| [mm]")
    a1.set_ylim(bottom=0.0)
    a1.xaxis.set_major_locator(plt.MaxNLocator(integer=True))
    a1.grid(alpha=0.3)
    a1.legend(fontsize=7)
    a2.set_xlabel("time [s]")
    a2.set_ylabel("grip force per pad [N]")
    a2.grid(alpha=0.3)
    a3.set_xlabel("time [s]")
    a3.set_ylabel("|COG offset| [mm]")
    a3.set_title("true (solid) and estimated (dashed)", fontsize=9)
    a3.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)
