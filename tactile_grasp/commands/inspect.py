"""``tactile-grasp inspect``: simulate one frame and show what the perception sees.

Same contact flags as ``simulate``; runs :func:`tactile_grasp.perception.perceive` and
prints the surfaces (normal tilt, area, orientation, force, torsion) and the edges
(line angle, ridge angle). With ``--png`` it draws the normal-force heat map with the
surface segmentation (outlines per surface), the tangential arrows, the sub-taxel edge
lines and the outer contact boundary.
"""

from __future__ import annotations

import math

from . import CommandResult

NAME = "inspect"
HELP = "simulate one frame and show its segmentation, edges and contact summary"


def add_arguments(parser) -> None:
    from .simulate import add_arguments as simulate_arguments

    simulate_arguments(parser)  # the same contact flags as ``simulate``


def run(args) -> CommandResult:
    from tactile_grasp.perception import perceive

    from .simulate import frame_from_args, save_out, surface_of, surface_text

    frame = frame_from_args(args)
    pad = frame.pad
    per = perceive(frame)
    lines = [
        f"{args.object} on {pad.name}, contact surface {surface_text(args)}",
        f"  perceived: {per.segmentation.n_surfaces} surface(s), "
        f"{len(per.edges.lines)} edge line(s), contact threshold "
        f"{per.segmentation.threshold * 1e3:.1f} mN",
    ]
    described, surfaces, edges = describe(per)
    lines += described
    truth = frame.truth
    lines.append(
        f"  truth: {len(truth.boxes)} surface box(es), axis angle "
        f"{math.degrees(truth.axis_angle):.2f} deg"
    )
    png = None
    if args.png is not None:
        png = str(save_inspection_png(frame, per, args.png))
        lines.append(f"picture {png}")
    out = save_out(args, frame)
    if out:
        lines.append(f"frame {out}")
    data = {
        "object": args.object,
        "surface": surface_of(args)[0],
        "pad": pad.name,
        "n_surfaces": per.segmentation.n_surfaces,
        "labels": per.segmentation.labels,
        "surfaces": surfaces,
        "edges": edges,
        "boundary_points_m": per.edges.boundary.points,
        "contact_orientation_rad": None if per.contact is None else per.contact.orientation,
        "truth_axis_angle_rad": truth.axis_angle,
        "png": png,
        "out": out,
    }
    return CommandResult("\n".join(lines), data)


def describe(per) -> tuple[list[str], list[dict], list[dict]]:
    """The readable lines and the JSON records of a perception's surfaces and edges
    (also ``perceive``'s)."""
    lines: list[str] = []
    surfaces = []
    for s, summ in zip(per.segmentation.surfaces, per.surfaces):
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, float(s.normal[2])))))
        lines.append(
            f"  surface {s.label}: {s.n_taxels} taxels, area {summ.area * 1e6:.1f} mm², "
            f"normal tilt {tilt:.1f} deg, orientation {math.degrees(summ.orientation):.2f} "
            f"deg, Fn {summ.normal_force:.3f} N, torsion {summ.torsion * 1e3:.3f} N·mm"
        )
        surfaces.append(
            {
                "label": s.label,
                "n_taxels": s.n_taxels,
                "normal": s.normal,
                "area_m2": summ.area,
                "centroid_m": summ.centroid,
                "orientation_rad": summ.orientation,
                "total_force_N": summ.total_force,
                "torsion_Nm": summ.torsion,
            }
        )
    edges = []
    for e in per.edges.lines:
        lines.append(
            f"  edge {e.surfaces}: angle {math.degrees(e.angle):.2f} deg, ridge angle "
            f"{math.degrees(e.ridge_angle):.1f} deg ({'convex' if e.convex else 'concave'}), "
            f"length {e.length * 1e3:.1f} mm, rms {e.rms_residual * 1e6:.0f} um"
        )
        edges.append(
            {
                "surfaces": list(e.surfaces),
                "point_m": e.point,
                "angle_rad": e.angle,
                "ridge_angle_rad": e.ridge_angle,
                "tilts_rad": [e.tilt_a, e.tilt_b],
                "length_m": e.length,
            }
        )
    return lines, surfaces, edges


def save_inspection_png(frame, per, path, detections=None):
    """Heat map of fn with surface outlines, shear arrows, edge lines and boundary [mm];
    with ``detections`` (a detector's ``Detections``) their boxes, named and scored."""
    from pathlib import Path

    import numpy as np

    from tactile_grasp.exceptions import OptionalDependencyError

    try:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - matplotlib is a core dependency
        raise OptionalDependencyError("inspection plots", "matplotlib") from exc
    pad = frame.pad
    seg = per.segmentation
    rows, cols = seg.labels.shape
    h = pad.pitch * 1e3
    ext = (-cols * h / 2, cols * h / 2, -rows * h / 2, rows * h / 2)
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    fn = np.where(seg.valid_mask, seg.forces[..., 2], np.nan)
    im = ax.imshow(fn, origin="lower", extent=ext, cmap="viridis", interpolation="nearest")
    fig.colorbar(im, ax=ax, label="normal force fn [N]")
    x = (np.arange(cols) - (cols - 1) / 2) * h
    y = (np.arange(rows) - (rows - 1) / 2) * h
    colours = plt.get_cmap("tab10")
    for s in seg.surfaces:
        m = s.mask.astype(float)
        ax.contour(x, y, m, levels=[0.5], colors=[colours(s.label % 10)], linewidths=2.0)
    f = seg.forces
    on = seg.labels >= 0
    u, v = f[..., 0][on], f[..., 1][on]
    # no arrows to draw without contact or shear: quiver's autoscale would take the mean
    # of no arrows (no contact) or divide by a zero length (no shear), with warnings
    if np.any(np.hypot(u, v) > 0.0):
        xx, yy = np.meshgrid(x, y)
        ax.quiver(xx[on], yy[on], u, v, color="white", width=0.004)
    for e in per.edges.lines:
        c = e.point * 1e3
        d = e.direction * (0.5 * max(e.length, pad.pitch) * 1e3)
        ax.plot([c[0] - d[0], c[0] + d[0]], [c[1] - d[1], c[1] + d[1]], "r-", lw=2.5)
        ax.plot(*(e.crossings * 1e3).T, "r.", ms=4)
    b = per.edges.boundary
    if len(b.points):
        ax.plot(*(b.points * 1e3).T, "w.", ms=3)
    if detections is not None:
        from matplotlib.patches import Rectangle

        for name, score, (x1, y1, x2, y2) in zip(
            detections.names, detections.scores, detections.boxes
        ):
            # taxel (r, c) covers [c, c+1) x [r, r+1): box corners in mm from the centre
            a, b = (x1 - cols / 2) * h, (y1 - rows / 2) * h
            ax.add_patch(
                Rectangle((a, b), (x2 - x1) * h, (y2 - y1) * h, fill=False, ec="orange", lw=1.5)
            )
            ax.text(
                a,
                (y2 - rows / 2) * h,
                f"{name} {score:.2f}",
                color="orange",
                fontsize=8,
                va="bottom",
            )
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title(
        f"{frame.truth.object_name if frame.truth else 'frame'}: "
        f"{seg.n_surfaces} surface(s), {len(per.edges.lines)} edge(s)"
    )
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)  # as every output flag does
    from tactile_grasp._io import save_figure

    save_figure(fig, out, dpi=110)
    plt.close(fig)
    return out
