"""``tactile-grasp eval pose``: tilt and COG-offset accuracy on fresh simulated pinches.

Each sample is a fresh two-pad pinch of a tool (offsets uniform in 0–40 mm from the
COG, tilts within ±30°, continuous positions off the 2 mm dataset grid, random pad
roll, lateral shift and grip force), read through the ``default`` sensor faults with
the white noise set by ``--noise``, tared, referenced to the pre-lift grip (the pads
closed on the tool while its support still carries the weight; ``--no-grip-reference``
measures the hold against the unloaded tare alone), and estimated by
:class:`tactile_grasp.estimation.PinchEstimator` (see
:mod:`tactile_grasp.estimation.evaluate`). Prints the median and 95th percentile of
the absolute tilt error [deg] and COG-offset error [mm] for the fused hold of
``--frames`` frames per pad (and for a single frame per pad), per object and overall,
the calibration of the reported error bars (``z = (estimate − truth)/σ`` of the tilt
and of the COG offset per object: mean, standard deviation, fractions beyond 2σ and
3σ; every pinch's truth, estimate and σ are in the JSON, ``per_object.<tool>.pinches``),
and the estimator's time per pad frame on one core [µs].
"""

from __future__ import annotations

import sys

from . import CommandResult

HELP = "evaluate the tilt and COG-offset estimate on fresh simulated pinches"

#: issue 7 targets at the default noise (fused estimate)
TARGETS = {
    "angle_median_deg": 0.3,
    "angle_p95_deg": 1.0,
    "cog_median_mm": 0.5,
    "cog_p95_mm": 2.0,
    "us_per_frame": 100.0,
}


def add_arguments(parser) -> None:
    parser.add_argument(
        "--object",
        action="append",
        default=None,
        metavar="NAME",
        help="tool to evaluate (repeatable; default: screwdriver, hex_key, star_key)",
    )
    parser.add_argument("--seed", type=int, default=1, help="scene seed (default 1)")
    parser.add_argument("--n", type=int, default=40, help="pinches per object (default 40)")
    parser.add_argument(
        "--noise",
        type=float,
        default=0.02,
        metavar="FRACTION",
        help="white-noise std, a fraction of full scale in [0, 1) (default 0.02, the preset's)",
    )
    parser.add_argument(
        "--frames",
        type=int,
        default=30,
        metavar="K",
        help="frames per pad fused in the static hold (default 30: 0.3 s at 100 Hz; "
        "the light keys need it at 2 %% noise, see the single-frame figures)",
    )
    parser.add_argument(
        "--faults",
        default="default",
        choices=("none", "default", "harsh"),
        help="sensor fault preset (default: default; its noise is set by --noise)",
    )
    parser.add_argument(
        "--no-grip-reference",
        action="store_true",
        help="measure the hold's shear against the unloaded tare only, without the "
        "pre-lift grip's (the conforming traction then stays in the torsion)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress lines on stderr")


def run(args) -> CommandResult:
    from tactile_grasp.estimation.evaluate import EVAL_OBJECTS, evaluate_pose
    from tactile_grasp.exceptions import InputError

    from ._args import check_choice, check_count, check_fraction, check_seed

    check_seed("--seed", args.seed)
    check_count("--n", args.n, what="pinches per object")
    check_fraction("--noise", args.noise, "of full scale")
    check_count("--frames", args.frames, what="frames per pad")
    objects = tuple(args.object) if args.object else EVAL_OBJECTS
    for name in objects:
        check_choice("--object", name, EVAL_OBJECTS)
        if objects.count(name) > 1:
            raise InputError(
                "--object", name, "each tool at most once", f"given {objects.count(name)} times"
            )

    def progress(text: str) -> None:
        if not args.no_progress:
            print(text, file=sys.stderr, flush=True)

    rep = evaluate_pose(
        objects,
        seed=args.seed,
        n=args.n,
        noise=args.noise,
        frames=args.frames,
        faults=args.faults,
        grip_reference=not args.no_grip_reference,
        progress=progress,
    )
    a, c = rep["angle_err_deg"], rep["cog_err_mm"]
    rep["targets_met"] = {
        **_accuracy_met(rep),
        "us_per_frame": rep["us_per_frame"] <= TARGETS["us_per_frame"],
    }
    # the table holds for each tool, not only pooled
    for v in rep["per_object"].values():
        v["targets_met"] = _accuracy_met(v)
    rep["all_objects_met"] = all(all(v["targets_met"].values()) for v in rep["per_object"].values())
    s1 = rep["single_frame"]
    lines = [
        f"pose estimate on {rep['n_per_object']} fresh pinches per object, seed {args.seed}, "
        f"noise {args.noise:g} FS, faults {args.faults!r}, 2 pads, class given, "
        + ("pre-lift grip reference" if rep["grip_reference"] else "no grip reference"),
        f"fused ({args.frames} frames/pad; 95 % bootstrap intervals in brackets): angle error "
        f"median {_ci(a, 'median', '°')} p95 {_ci(a, 'p95', '°')}   COG error median "
        f"{_ci(c, 'median', ' mm')} p95 {_ci(c, 'p95', ' mm')}",
        f"single frame/pad:  angle error median {s1['angle_err_deg']['median']:.3f}° "
        f"p95 {s1['angle_err_deg']['p95']:.3f}°   COG error median "
        f"{s1['cog_err_mm']['median']:.3f} mm p95 {s1['cog_err_mm']['p95']:.3f} mm",
        f"{'object':<12} {'ang med':>8} {'ang p95':>8} {'cog med':>8} {'cog p95':>8} "
        f"{'1f cog p95':>10} {'trusted':>8} {'|z| med':>8} {'|z| p95':>8}",
    ]
    for name, v in rep["per_object"].items():
        lines.append(
            f"{name:<12} {v['angle_err_deg']['median']:8.3f} {v['angle_err_deg']['p95']:8.3f} "
            f"{v['cog_err_mm']['median']:8.3f} {v['cog_err_mm']['p95']:8.3f} "
            f"{v['single_frame']['cog_err_mm']['p95']:10.3f} {v['trusted_fraction']:8.2f} "
            f"{v['cog_z']['median']:8.2f} {v['cog_z']['p95']:8.2f}"
        )
    lines.append(
        "error-bar calibration, z = (estimate - truth)/σ (calibrated: std 1, 4.6 % beyond "
        "2σ, 0.27 % beyond 3σ; per pinch in the JSON's per_object.<tool>.pinches):"
    )
    for name, v in rep["per_object"].items():
        cal = v["calibration"]
        lines.append(
            f"  {name:<12} "
            + "   ".join(
                f"{q} mean {c['mean']:+.2f} std {c['std']:.2f} >2σ {100 * c['beyond_2']:.1f} % "
                f">3σ {100 * c['beyond_3']:.1f} %"
                for q, c in (("tilt", cal["tilt"]), ("COG", cal["cog_offset"]))
            )
            + f" (n {cal['cog_offset']['n']})"
        )
    lines.append(f"estimator time {rep['us_per_frame']:.1f} µs per pad frame (1 core)")
    lines.append(
        "targets, pooled: "
        + ", ".join(
            f"{k} {'ok' if ok else 'MISSED'}"
            + ("" if ok or k not in _ACCURACY else f" ({_with_ci(rep, k)})")
            for k, ok in rep["targets_met"].items()
        )
    )
    for name, v in rep["per_object"].items():
        missed = [k for k, ok in v["targets_met"].items() if not ok]
        lines.append(
            f"targets, {name}: "
            + (", ".join(f"{k} MISSED ({_with_ci(v, k)})" for k in missed) if missed else "all met")
        )
    return CommandResult("\n".join(lines), rep)


#: accuracy target -> (figure, statistic) in a report block
_ACCURACY = {
    "angle_median_deg": ("angle_err_deg", "median"),
    "angle_p95_deg": ("angle_err_deg", "p95"),
    "cog_median_mm": ("cog_err_mm", "median"),
    "cog_p95_mm": ("cog_err_mm", "p95"),
}


def _accuracy_met(block: dict) -> dict:
    """The accuracy targets judged on one block (pooled or one object) of the report."""
    return {k: block[f][q] <= TARGETS[k] for k, (f, q) in _ACCURACY.items()}


def _ci(d: dict, q: str, unit: str) -> str:
    """``"0.080° [0.059-0.098]"``: statistic ``q`` of a summary with its interval."""
    lo, hi = d[f"{q}_ci95"]
    return f"{d[q]:.3f}{unit} [{lo:.3f}-{hi:.3f}]"


def _with_ci(block: dict, key: str) -> str:
    """``"0.509, 95 % CI 0.40-0.66, target 0.5"`` for one accuracy target of a block."""
    f, q = _ACCURACY[key]
    d = block[f]
    lo, hi = d[f"{q}_ci95"]
    return f"{d[q]:.3f}, 95 % CI {lo:.3f}-{hi:.3f}, target {TARGETS[key]:g}"
