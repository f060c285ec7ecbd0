"""``tactile-grasp eval perception``: vector-array pipeline accuracy on fresh frames.

Generates ``--n`` simulated frames from ``--seed`` (a seed the tests do not use; see
:mod:`tactile_grasp.perception.evaluate` for the contact distribution and the ground
truth) and reports segmentation mIoU on multi-face contacts, surface-normal, edge-line
and principal-axis errors [deg] and the pipeline time per frame [us]. The segmentation truth is the simulator's
resolved force-bearing surfaces (``FrameTruth.resolved_label``: the boxes' merge rule
with sub-taxel rounded edges split between the flats they join); the mIoU against the
box surfaces themselves (``FrameTruth.surface_label``) is reported alongside, and so is
the resolvable mIoU (taxels below 2 noise sigma and taxels straddling an edge left out;
see :func:`tactile_grasp.perception.evaluate.resolvable_void`). The pipeline is told
the sensor's crosstalk (the ``default`` preset's 1 %, as a calibrated sensor states it)
and removes it first; ``--raw-crosstalk`` shows it the raw frames, ``--no-line-models``
runs the direction rules alone (no line-profile model of a catalogue tool). ``--pad``
simulates the frames on another pad preset (``fingertip_32x32``: the 0.5 mm pad) or a
pad of your own (``FILE.json``; its line tests need its table: ``--line-table``, else
the direction rules alone decide there); the targets were set for the default
``fingertip_16x16``.
"""

from __future__ import annotations

import math
import sys

from . import CommandResult
from ._args import keeps_line_tables

HELP = "accuracy of segmentation, normals, edges and contact axes on fresh simulated frames"

#: Default seed of the held-out frames (tests use other seeds).
DEFAULT_SEED = 20261213

#: issue 5 targets at the default noise: ``(bound, "<=" or ">=")``
TARGETS = {
    "segmentation_miou": (0.9, ">="),
    "normal_err_deg_median": (2.0, "<="),
    "edge_angle_err_deg_median": (1.0, "<="),
    "orientation_err_deg_median": (0.5, "<="),
    "us_per_frame": (200.0, "<="),
}


def add_arguments(parser) -> None:
    from tactile_grasp.sensor.pad import DEFAULT_PAD, pad_names

    parser.add_argument(
        "--seed",
        type=int,
        default=DEFAULT_SEED,
        help=f"seed of the frames (default {DEFAULT_SEED})",
    )
    parser.add_argument("--n", type=int, default=96, help="number of frames (default 96)")
    parser.add_argument(
        "--noise",
        type=float,
        default=0.02,
        metavar="FRACTION",
        help="sensor white noise, a fraction of full scale in [0, 1) (default 0.02, the "
        "default preset)",
    )
    parser.add_argument(
        "--pad",
        default=DEFAULT_PAD,
        metavar="NAME|FILE.json",
        help=f"pad the frames are simulated on: a preset ({', '.join(pad_names())}; default "
        f"{DEFAULT_PAD}) or a pad file (JSON of TactilePad.to_dict()); the same --seed "
        "gives the same contacts on every pad",
    )
    parser.add_argument(
        "--no-line-models",
        action="store_true",
        help="the direction rules alone: no line-profile models of the catalogue tools "
        "(perceive(ridge=False))",
    )
    parser.add_argument(
        "--raw-crosstalk",
        action="store_true",
        help="do not tell the pipeline the sensor's crosstalk (default: it removes the "
        "default preset's 1 %%, as for a calibrated sensor)",
    )
    from ._args import add_line_table_argument

    add_line_table_argument(parser)
    parser.add_argument("--no-progress", action="store_true", help="no progress lines on stderr")


@keeps_line_tables  # its --line-table is for this command only
def run(args) -> CommandResult:
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.perception.evaluate import evaluate
    from tactile_grasp.sensor.pad import DEFAULT_PAD

    from ._args import check_fraction, check_seed, check_table_pad, pad_of, register_table_of

    check_seed("--seed", args.seed)
    if args.n < 1:
        raise InputError("--n", args.n, "at least 1 frame")
    check_fraction("--noise", args.noise, "of full scale")
    # a Namespace built by hand (tests, scripts) may predate --pad: the default pad
    pad = pad_of("--pad", getattr(args, "pad", DEFAULT_PAD))
    line_table = getattr(args, "line_table", None)
    table = register_table_of("--line-table", line_table)
    check_table_pad("--line-table", line_table, table, pad, "the pad of --pad")

    def progress(k, case):
        if (k + 1) % 16 == 0 or k + 1 == args.n:  # the last line reads n/n
            print(f"eval perception: {k + 1}/{args.n} frames", file=sys.stderr)

    r = evaluate(
        seed=args.seed,
        n=args.n,
        noise=args.noise,
        progress=None if getattr(args, "no_progress", False) else progress,
        known_crosstalk=not args.raw_crosstalk,
        line_models=not args.no_line_models,
        pad=pad,
    )

    def fmt(d):
        if not d["n"]:
            return "n/a"
        return f"median {d['median']:.3f}, p95 {d['p95']:.3f} (n={d['n']})"

    measured = {
        "segmentation_miou": r["segmentation_miou"],
        "normal_err_deg_median": r["normal_err_deg"]["median"],
        "edge_angle_err_deg_median": r["edge_angle_err_deg"]["median"],
        "orientation_err_deg_median": r["orientation_err_deg"]["median"],
        "us_per_frame": r["us_per_frame"],
    }
    r["targets_met"] = {
        k: (measured[k] <= v if op == "<=" else measured[k] >= v) for k, (v, op) in TARGETS.items()
    }
    miou = r["segmentation_miou"]
    lines = [
        f"perception on {r['n_frames']} frames (pad {r['pad']}, seed {args.seed}, "
        f"noise {args.noise:g} FS, "
        f"crosstalk removed {100 * r['crosstalk_removed']:g} %"
        + ("" if r["line_models"] else ", no line models")
        + ")",
        "segmentation mIoU, multi-face contacts: "
        + (f"{miou:.3f} (n={r['n_multi_face']})" if math.isfinite(miou) else "n/a")
        + f"; all frames {r['segmentation_miou_all']:.3f}"
        + f"; against the box surfaces {r['segmentation_miou_boxes']:.3f}",
        f"resolvable mIoU, multi-face contacts: {r['segmentation_miou_resolvable']:.3f}"
        + f" ({100 * r['resolvable_fraction']:.0f} % of their truth taxels resolvable)",
        f"normal error [deg]:      {fmt(r['normal_err_deg'])}",
        f"edge angle error [deg]:  {fmt(r['edge_angle_err_deg'])}",
        f"orientation error [deg]: {fmt(r['orientation_err_deg'])}",
        f"time per frame: {r['us_per_frame']:.0f} us ({r['frame_per_baseline']:.1f} x the "
        f"machine's baseline of 100 small numpy calls, {r['baseline_us']:.0f} us in this run)",
        "targets: "
        + ", ".join(f"{k} {'ok' if ok else 'MISSED'}" for k, ok in r["targets_met"].items()),
        "per case: "
        + "; ".join(
            f"{k} mIoU {v['miou']:.2f} normal {v['normal_err_deg_median']:.2f} deg"
            for k, v in r["per_case"].items()
        ),
    ]
    return CommandResult("\n".join(lines), r)
