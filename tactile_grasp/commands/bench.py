"""``tactile-grasp bench``: in-process timings, medians after warm-up, one core."""

from __future__ import annotations

import platform
import sys

from . import CommandResult

NAME = "bench"
HELP = "time the hot paths (medians after warm-up; baselines measured in the same run)"


def add_arguments(parser) -> None:
    from tactile_grasp.bench import area_names

    parser.add_argument(
        "--only",
        nargs="+",
        metavar="AREA",
        help=f"areas to run: {', '.join(area_names())} (default: all)",
    )
    parser.add_argument(
        "--scale",
        type=float,
        default=1.0,
        help="multiply repeats by this (default 1; e.g. 0.1 for a smoke run)",
    )


def run(args) -> CommandResult:
    from tactile_grasp.bench import area_names, discover_cases, run_cases, single_thread

    from ._args import check_choice, check_positive

    check_positive("--scale", args.scale)  # NaN crashed int(), inf overflowed
    for area in args.only or ():
        check_choice("--only", area, area_names())
    single_thread()
    cases = discover_cases(args.only)
    results = run_cases(
        cases, scale=args.scale, progress=lambda n: print(f"bench {n}", file=sys.stderr)
    )
    lines = [f"{'case':<34} {'median':>12}  {'p10..p90':>22}  note"]
    for r in results:
        if r.error:
            lines.append(f"{r.name:<34} {'FAILED':>15}   {r.error}")
            continue
        f = 1.0 / r.items_per_call
        scale = {"us": 1e6, "ms": 1e3, "per_s": None}[r.unit]
        if scale is None:
            lo, hi = 1.0 / (r.p90_s * f), 1.0 / (r.p10_s * f)
        else:
            lo, hi = r.p10_s * f * scale, r.p90_s * f * scale
        extra = f"  x{r.speedup_vs_baseline:.2f} vs {r.baseline}" if r.speedup_vs_baseline else ""
        lines.append(
            f"{r.name:<34} {r.value:>10.4g} {r.unit:<4} {lo:>9.4g}..{hi:<9.4g}   {r.note}{extra}"
        )
    data = {
        "machine": {"python": sys.version.split()[0], "platform": platform.platform()},
        "threads": 1,
        "results": [r.as_dict() for r in results],
    }
    failed = [r.name for r in results if r.error]
    if failed:
        lines.append(f"{len(failed)} case(s) failed: {', '.join(failed)}")
    return CommandResult("\n".join(lines), data, exit_code=1 if failed else 0)
