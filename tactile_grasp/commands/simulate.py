"""``tactile-grasp simulate``: one physically simulated tactile frame."""

from __future__ import annotations

import math
import sys

import numpy as np

from . import CommandResult

NAME = "simulate"
HELP = "simulate one 3-axis tactile frame of a catalogue object pressed on a pad"


def add_arguments(parser) -> None:
    from tactile_grasp.sensor.faults import FAULT_PRESETS
    from tactile_grasp.sensor.pad import DEFAULT_PAD, pad_names

    parser.add_argument("--object", required=True, metavar="NAME", help="catalogue object name")
    parser.add_argument(
        "--pad",
        default=DEFAULT_PAD,
        metavar="NAME",
        help=f"pad preset ({', '.join(pad_names())}; default {DEFAULT_PAD}) or a pad "
        "file FILE.json (TactilePad.to_dict()'s keys, SI units)",
    )
    parser.add_argument(
        "--surface",
        default=None,
        metavar="NAME",
        help="contact surface of the object (default: its first)",
    )
    load = parser.add_mutually_exclusive_group()
    load.add_argument(
        "--force", type=float, default=None, metavar="N", help="normal load [N] (default 2)"
    )
    load.add_argument(
        "--depth-mm",
        type=float,
        default=None,
        metavar="MM",
        help="indentation depth [mm] instead of a load",
    )
    parser.add_argument(
        "--offset-mm",
        type=float,
        nargs=2,
        default=(0.0, 0.0),
        metavar=("X", "Y"),
        help="grasp offset [mm]: along the contact surface (X) and across it (Y)",
    )
    parser.add_argument(
        "--angle-deg",
        type=float,
        default=0.0,
        metavar="A",
        help="in-plane angle of the object on the pad [deg]",
    )
    parser.add_argument(
        "--roll-deg",
        type=float,
        default=None,
        metavar="R",
        help="roll of the object about its axis [deg] (edge contacts)",
    )
    parser.add_argument(
        "--tangential",
        type=float,
        nargs=2,
        default=(0.0, 0.0),
        metavar=("FX", "FY"),
        help="tangential load on the pad [N]",
    )
    parser.add_argument(
        "--torsion",
        type=float,
        default=0.0,
        metavar="NM",
        help="torsion about the pad normal through the centre of pressure [N·m]",
    )
    parser.add_argument(
        "--faults",
        default="none",
        choices=sorted(FAULT_PRESETS),
        help="sensor preset the frame is read through (default none: the ideal sensor, "
        "no noise or faults, clipping at the pad's per-taxel range)",
    )
    parser.add_argument(
        "--temperature-k",
        type=float,
        default=293.15,
        metavar="K",
        help="pad temperature [K] (default 293.15), recorded in the frame (it moves the "
        "offsets and gains of --faults default|harsh; the ideal sensor reads the same at any "
        "temperature)",
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=None,
        help="seed of the sensor faults and noise (default 0; needs --faults default|harsh: "
        "the ideal sensor has none)",
    )
    parser.add_argument(
        "--png", default=None, metavar="FILE", help="save a picture of the frame (PNG)"
    )
    parser.add_argument(
        "--out",
        default=None,
        metavar="FILE",
        help="save the frame as a recording (.npz; tactile-grasp perceive reads it)",
    )


def check_args(args) -> None:
    """Check the flags of :func:`add_arguments` (also ``inspect``'s) before any work; the
    errors name the flag and the value as typed (``--depth-mm=-1.0 ... in mm``)."""
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.objects import OBJECT_NAMES, get_object

    from ._args import (
        check_choice,
        check_finite,
        check_nonnegative,
        check_output_file,
        check_png_file,
        check_range,
        check_seed,
        pad_of,
    )

    check_choice("--object", args.object, OBJECT_NAMES)
    args.pad_ = pad_of("--pad", args.pad)
    if args.surface is not None:
        surfaces = [c.name for c in get_object(args.object).contact_surfaces]
        check_choice("--surface", args.surface, surfaces)
    if args.force is not None:
        check_nonnegative("--force", args.force, "N")
    if args.depth_mm is not None:
        check_nonnegative("--depth-mm", args.depth_mm, "mm")
    for flag, values, unit in (
        ("--offset-mm", args.offset_mm, "mm"),
        ("--tangential", args.tangential, "N"),
    ):
        if not all(math.isfinite(v) for v in values):
            raise InputError(flag, list(values), f"two finite numbers in {unit}")
    # as dataset's angles: a value beyond a turn is a typo (1e9 wrapped without a word)
    check_range("--angle-deg", args.angle_deg, -360.0, 360.0, unit="deg")
    if args.roll_deg is not None:
        check_range("--roll-deg", args.roll_deg, -360.0, 360.0, unit="deg")
    check_finite("--torsion", args.torsion, "N·m")
    from tactile_grasp.sensor.simulator import TEMPERATURE_RANGE

    check_range("--temperature-k", args.temperature_k, *TEMPERATURE_RANGE, "K")
    if args.seed is not None:
        check_seed("--seed", args.seed)
        if args.faults == "none":
            raise InputError(
                "--seed",
                args.seed,
                "--faults default or harsh with it (the ideal sensor of --faults none has "
                "no noise or faults for a seed to draw)",
            )
    if args.png is not None:
        check_png_file("--png", args.png)
    if args.out is not None:
        check_output_file("--out", args.out)
        if not str(args.out).lower().endswith(".npz"):
            raise InputError("--out", args.out, "a file name ending in .npz (a recording)")


def save_out(args, frame) -> str | None:
    """Write the frame to ``--out`` (a recording), or None without the flag."""
    if args.out is None:
        return None
    from tactile_grasp.sensor.recording import save_frames

    return str(save_frames(args.out, frame))


def surface_of(args) -> tuple[str, bool]:
    """The contact surface the flags press and whether it is the object's default."""
    from tactile_grasp.objects import get_object

    obj = get_object(args.object)
    return obj.contact_surface(args.surface).name, args.surface is None


def surface_text(args) -> str:
    """``"long_arm_flat (the default; others: long_arm_edge)"`` for the readable summaries."""
    from tactile_grasp.objects import get_object

    name, default = surface_of(args)
    if not default:
        return name
    others = [c.name for c in get_object(args.object).contact_surfaces if c.name != name]
    return f"{name} (the default" + (f"; others: {', '.join(others)}" if others else "") + ")"


def _reach_mm(args, pad, pose) -> str:
    """``"; it reaches it for offsets in [a, b] mm along and [c, d] mm across"`` (the
    simulator's pose ranges), or ``""`` where the object has none."""
    from tactile_grasp.objects import get_object
    from tactile_grasp.sensor.simulator import pose_ranges

    r = pose_ranges(get_object(args.object), pad, pose["angle"])
    if r is None:
        return ""
    (a, b), (c, d) = r["offset"], r["lateral"]
    return (
        f"; it reaches the pad for --offset-mm in [{a * 1e3:.1f}, {b * 1e3:.1f}] along and "
        f"[{c * 1e3:.1f}, {d * 1e3:.1f}] across"
    )


def frame_from_args(args):
    """The frame the contact flags of :func:`add_arguments` describe (also ``inspect``)."""
    check_args(args)
    pad = args.pad_
    pose = {
        "offset": args.offset_mm[0] * 1e-3,
        "lateral": args.offset_mm[1] * 1e-3,
        "angle": math.radians(args.angle_deg),
    }
    if args.surface is not None:
        pose["surface"] = args.surface
    if args.roll_deg is not None:
        pose["roll"] = math.radians(args.roll_deg)
    from tactile_grasp.exceptions import InputError

    try:
        frame = _simulate(args, pad, pose)
    except InputError as exc:
        if exc.argument in ("depth", "normal_force"):
            # the pad's limit on the indentation: named by the flag, in its unit
            from tactile_grasp.sensor.simulator import INDENTATION_LIMIT

            limit_mm = INDENTATION_LIMIT * pad.thickness * 1e3
            if exc.argument == "depth":
                raise InputError(
                    "--depth-mm",
                    args.depth_mm,
                    f"an indentation below {limit_mm:g} mm ({INDENTATION_LIMIT:g} x the "
                    f"{pad.thickness * 1e3:g} mm elastomer of pad {pad.name}) past first touch",
                ) from exc
            raise InputError(
                "--force",
                args.force,
                f"a load pad {pad.name} can carry with less than {limit_mm:g} mm of indentation",
                str(exc),
            ) from exc
        if exc.argument not in ("transform_object_to_pad", "offset", "lateral"):
            raise
        raise InputError(
            "--offset-mm",
            list(args.offset_mm),
            "a grasp offset that keeps the object over the pad",
            f"{args.object} at --angle-deg {args.angle_deg:g} misses pad {pad.name}"
            + _reach_mm(args, pad, pose),
        ) from exc
    warning = indentation_warning(frame)
    if warning:
        prog = getattr(args, "_prog", f"tactile-grasp {NAME}")
        print(f"{prog}: warning: {warning}", file=sys.stderr)
    return frame


def indentation_warning(frame) -> str | None:
    """A warning when the object indents the pad past one elastomer thickness (the
    half-space model extrapolates there; the simulator refuses only from
    ``INDENTATION_LIMIT`` thicknesses on), else None."""
    from tactile_grasp.sensor.simulator import INDENTATION_LIMIT

    pad, approach = frame.pad, frame.truth.approach
    if approach <= pad.thickness:
        return None
    return (
        f"the approach {approach * 1e3:.2f} mm exceeds the {pad.thickness * 1e3:g} mm "
        f"elastomer thickness of pad {pad.name} ({approach / pad.thickness:.1f} x): past one "
        "thickness the half-space contact model extrapolates (a real layer stiffens and "
        "carries the load with less indentation), so the frame is only indicative; an "
        f"indentation of {INDENTATION_LIMIT:g} x ({INDENTATION_LIMIT * pad.thickness * 1e3:g} "
        "mm) or more is refused"
    )


def _simulate(args, pad, pose):
    from tactile_grasp.sensor import simulate

    return simulate(
        pad,
        args.object,
        normal_force=args.force,
        depth=None if args.depth_mm is None else args.depth_mm * 1e-3,
        tangential_force=tuple(args.tangential),
        torsion=args.torsion,
        temperature=args.temperature_k,
        # every preset, "none" too, is a sensor reading: "none" is the ideal sensor of
        # FAULT_PRESETS, which clips at the pad's range (as in the closed loops and in
        # simulate(sensor="none")), so "saturated" taxels are clipped ones
        sensor=args.faults,
        seed=0 if args.seed is None else args.seed,
        **pose,
    )


def run(args) -> CommandResult:
    frame = frame_from_args(args)
    pad = frame.pad
    truth = frame.truth
    tot = frame.total_force
    png = None
    if args.png is not None:
        from tactile_grasp.sensor.plot import save_frame_png

        from ._args import make_parent

        png = str(save_frame_png(frame, make_parent(args.png)))
    lines = [
        f"object {truth.object_name} on pad {pad.name} ({pad.rows}x{pad.cols} taxels, "
        f"{pad.pitch * 1e3:g} mm pitch), faults {args.faults}",
        f"surface  {surface_text(args)}",
        f"applied  F = ({truth.applied_force[0]:.4f}, {truth.applied_force[1]:.4f}, "
        f"{truth.applied_force[2]:.4f}) N, Mz = {truth.applied_torsion * 1e3:.4f} N·mm",
        f"frame    F = ({tot[0]:.4f}, {tot[1]:.4f}, {tot[2]:.4f}) N, "
        f"Mz = {frame.torsion * 1e3:.4f} N·mm (about the centre of pressure)",
        f"contact  {int(truth.contact_mask.sum())} taxels, "
        f"area {truth.contact_area * 1e6:.2f} mm², "
        f"peak {truth.peak_pressure / 1e3:.1f} kPa, approach {truth.approach * 1e3:.3f} mm",
        f"friction mu = {truth.friction_coefficient:g}, slip fraction {truth.slip_fraction:.2f}"
        + (" (GROSS SLIP: friction cannot hold the load)" if truth.gross_slip else ""),
        f"COG offset {truth.cog_offset * 1e3:.2f} mm, axis angle "
        f"{math.degrees(truth.axis_angle):.1f} deg",
        f"boxes    {len(truth.boxes)}: "
        + ", ".join(
            f"face {f} {tuple(int(v) for v in b)}" for b, f in zip(truth.boxes, truth.box_face_ids)
        ),
    ]
    n_sat = int(frame.saturated.sum())
    if n_sat:
        lines.append(
            f"WARNING  {n_sat} taxels saturated: clipped at the pad's per-taxel range "
            f"({pad.normal_range:g} N normal, {pad.shear_range:g} N shear), so the frame "
            "carries less than the applied load"
        )
    if png:
        lines.append(f"picture  {png}")
    out = save_out(args, frame)
    if out:
        lines.append(f"frame    {out}")
    data = {
        "object": truth.object_name,
        "surface": surface_of(args)[0],
        "pad": pad.to_dict(),
        "faults": args.faults,
        "seed": None if args.faults == "none" else (0 if args.seed is None else args.seed),
        "total_force_N": [float(v) for v in tot],
        "torsion_Nm": frame.torsion,
        "centre_of_pressure_m": frame.centre_of_pressure.tolist(),
        "saturated_taxels": n_sat,
        "invalid_taxels": int((~frame.valid).sum()),
        "temperature_K": frame.temperature,
        "truth": truth.to_dict(),
        "forces_N": np.where(np.isfinite(frame.forces), frame.forces, np.nan).tolist(),
        "png": png,
        "out": out,
    }
    return CommandResult("\n".join(lines), data)
