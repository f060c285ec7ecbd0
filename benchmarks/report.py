"""Every speed and accuracy target of the project, measured in one run.

Runs ``tactile-grasp bench`` and the ``eval perception|detector|pose`` commands (each as
a subprocess with ``--json``), checks each figure against the target its issue set,
and writes three files to ``--out``:

* ``report.json``: the commands' raw outputs, the checks, the machine and the command
  lines (enough to reproduce each figure);
* ``report.md``: the table (what, measured, target, met), ready to paste;
* ``report.png``: one bar per target, the measured value over the target on a log axis
  (a target is met left of 1 for an upper bound, right of 1 for a lower bound).

Usage::

    python benchmarks/report.py                 # full run (~3 min on 2 cores)
    python benchmarks/report.py --quick         # fewer repeats and frames (~1 min)
    python benchmarks/report.py --only eval_pose bench --out /tmp/report

Figures are medians over repeats after warm-up (``bench``) or over the held-out frames
of the eval seed (``eval``); on a shared machine compare timings only within one run
(the bench's baselines are measured in the same run for that reason). Reported units
are those of the commands: microseconds, degrees and millimetres.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

#: The commands, full and quick (arguments after ``tactile-grasp``).
SOURCES: dict[str, dict[str, list[str]]] = {
    "bench": {
        "full": ["bench", "--json"],
        "quick": ["bench", "--json", "--scale", "0.2"],
    },
    "eval_perception": {
        "full": ["eval", "perception", "--json", "--seed", "1"],
        "quick": ["eval", "perception", "--json", "--seed", "1", "--n", "48"],
    },
    "eval_detector": {
        "full": ["eval", "detector", "--json", "--seed", "1", "--no-progress"],
        "quick": [
            "eval",
            "detector",
            "--json",
            "--seed",
            "1",
            "--n",
            "200",
            "--multi-n",
            "0",
            "--no-progress",
        ],
    },  # fmt: skip
    "eval_pose": {
        "full": ["eval", "pose", "--json", "--seed", "1", "--no-progress"],
        "quick": ["eval", "pose", "--json", "--seed", "1", "--n", "12", "--no-progress"],
    },
}


@dataclass(frozen=True)
class Target:
    """One target: the figure at ``path`` in the output of ``source`` must satisfy
    ``op`` (``"<="`` or ``">="``) against ``value`` [``unit``]."""

    label: str
    issue: int
    source: str
    path: tuple[str, ...]
    op: str
    value: float
    unit: str


def _bench(name: str) -> tuple[str, ...]:
    return ("results", name, "value")


def _eval_targets() -> tuple[Target, ...]:
    """The eval commands' targets, from the ``TARGETS`` each command checks itself
    (one place for each bound)."""
    from tactile_grasp.commands import eval_detector, eval_perception, eval_pose

    per = eval_perception.TARGETS
    det = eval_detector.TARGETS
    pose = eval_pose.TARGETS
    out = [
        Target(f"perception {label}", 5, "eval_perception", path, per[key][1], per[key][0], unit)
        for label, key, path, unit in (
            ("time per frame", "us_per_frame", ("us_per_frame",), "us"),
            (
                "segmentation mIoU, multi-face contacts",
                "segmentation_miou",
                ("segmentation_miou",),
                "-",
            ),
            (
                "surface normal error, median",
                "normal_err_deg_median",
                ("normal_err_deg", "median"),
                "deg",
            ),
            (
                "edge line angle error, median",
                "edge_angle_err_deg_median",
                ("edge_angle_err_deg", "median"),
                "deg",
            ),
            (
                "contact axis error, median",
                "orientation_err_deg_median",
                ("orientation_err_deg", "median"),
                "deg",
            ),
        )
    ]
    out += [
        Target(
            f"detector {label}",
            6,
            "eval_detector",
            (key,),
            "<=" if key == "hex_star_confusion" else ">=",
            float(det[key]),
            unit,
        )
        for label, key, unit in (
            ("mAP@0.5", "map50", "-"),
            ("precision", "precision", "-"),
            ("recall", "recall", "-"),
            ("hex/Torx confusion", "hex_star_confusion", "-"),
        )
    ]
    pose_rows = (
        ("angle error median", ("angle_err_deg", "median"), "angle_median_deg", "deg"),
        ("angle error p95", ("angle_err_deg", "p95"), "angle_p95_deg", "deg"),
        ("COG error median", ("cog_err_mm", "median"), "cog_median_mm", "mm"),
        ("COG error p95", ("cog_err_mm", "p95"), "cog_p95_mm", "mm"),
    )
    out += [
        Target(f"pose {label} (pooled)", 7, "eval_pose", path, "<=", pose[key], unit)
        for label, path, key, unit in pose_rows
    ]
    out += [
        Target(f"{obj}: {label}", 7, "eval_pose", ("per_object", obj, *path), "<=", pose[key], unit)
        for obj in ("screwdriver", "hex_key", "star_key")
        for label, path, key, unit in pose_rows
    ]
    # The same bounds on the bench's timings of those paths.
    out += [
        Target("perception of one frame, all of issue 5", 5, "bench",
               _bench("perception.perceive_edge_all"), "<=", per["us_per_frame"][0], "us"),
        Target("detector batch-1 with NMS", 6, "bench", _bench("detector.detect_b1"), ">=",
               float(det["fps"]), "frames/s"),
        Target("pose estimate per pad frame", 7, "bench", _bench("estimation.pad_frame"),
               "<=", pose["us_per_frame"], "us"),
    ]  # fmt: skip
    return tuple(out)


#: The issues' targets: the eval commands' own (also applied to the bench's timings of
#: those paths), then the other issues' bench targets (stated in the issues and in the
#: bench cases' notes).
TARGETS: tuple[Target, ...] = (
    *_eval_targets(),
    Target("contact-force QP, warm", 3, "bench", _bench("grasp.qp_warm"), "<=", 50.0,
           "us"),
    Target("placement re-plan", 4, "bench", _bench("hand.placement_replan"), "<=", 100.0,
           "ms"),
    Target("closed-loop cycle, tool", 8, "bench", _bench("loop_tool.cycle_hex_key"),
           ">=", 500.0, "cycles/s"),
    Target("closed-loop cycle, button", 8, "bench", _bench("loop_button.cycle_round"),
           ">=", 500.0, "cycles/s"),
    Target("closed-loop cycle, knob", 8, "bench", _bench("loop_knob.cycle"), ">=", 500.0,
           "cycles/s"),
)  # fmt: skip


@dataclass(frozen=True)
class Check:
    """A target and what was measured: ``met`` is None when the figure is missing
    (the command failed or did not report it; ``reason`` says which)."""

    target: Target
    measured: float | None
    met: bool | None
    reason: str = ""
    #: 95 % interval of the figure where its command reports one (``<stat>_ci95``
    #: beside a median or p95: a sample of 40 decides a figure near its target only
    #: when the interval clears it)
    interval: tuple[float, float] | None = None


def lookup(output: dict | None, path: tuple[str, ...]) -> tuple[float | None, str]:
    """The number at ``path`` in a command's JSON output, or ``(None, reason)``.

    A ``"results"`` step (the bench's list of cases) looks the next key up by case
    name; a case that reports an ``error`` gives that error as the reason.
    """
    if output is None:
        return None, "command failed"
    node: object = output
    for i, key in enumerate(path):
        where = "/".join(path[: i + 1])
        if key == "results" and isinstance(node, dict) and isinstance(node.get(key), list):
            node = {r.get("name"): r for r in node[key] if isinstance(r, dict)}
            continue
        if not isinstance(node, dict) or key not in node:
            return None, f"no {where} in the output"
        node = node[key]
        if isinstance(node, dict) and node.get("error"):
            return None, f"{where}: {node['error']}"
    where = "/".join(path)
    if not isinstance(node, (int, float)) or isinstance(node, bool):
        return None, f"{where} is not a number ({node!r})"
    v = float(node)
    if not math.isfinite(v):
        return None, f"{where} is {v}"
    return v, ""


def lookup_interval(output: dict | None, path: tuple[str, ...]) -> tuple[float, float] | None:
    """The ``[lo, hi]`` reported beside the figure at ``path`` as ``<last>_ci95``, if any."""
    if output is None or not path:
        return None
    node: object = output
    for key in path[:-1]:
        if not isinstance(node, dict) or key not in node:
            return None
        node = node[key]
    ci = node.get(f"{path[-1]}_ci95") if isinstance(node, dict) else None
    if (
        isinstance(ci, (list, tuple))
        and len(ci) == 2
        and all(isinstance(q, (int, float)) and math.isfinite(q) for q in ci)
    ):
        return float(ci[0]), float(ci[1])
    return None


def check(targets, outputs: dict) -> list[Check]:
    """Each target against the outputs (``{source: JSON or None}``)."""
    out = []
    for t in targets:
        if t.op not in ("<=", ">="):
            raise ValueError(f"target {t.label!r}: op {t.op!r}, expected '<=' or '>='")
        v, reason = lookup(outputs.get(t.source), t.path)
        if v is None:
            out.append(Check(t, None, None, reason))
            continue
        met = v <= t.value if t.op == "<=" else v >= t.value
        out.append(Check(t, v, met, interval=lookup_interval(outputs.get(t.source), t.path)))
    return out


def _fmt(v: float | None) -> str:
    if v is None:
        return "–"
    a = abs(v)
    if a >= 1000:
        return f"{v:,.0f}"
    if a >= 10:
        return f"{v:.1f}"
    return f"{v:.3g}" if a >= 0.01 or a == 0 else f"{v:.2e}"


def to_markdown(checks: list[Check], meta: dict) -> str:
    """The report table; a summary line counts met, missed and missing targets."""
    n_met = sum(c.met is True for c in checks)
    n_miss = sum(c.met is False for c in checks)
    n_none = sum(c.met is None for c in checks)
    lines = [
        f"# Benchmark report ({meta.get('mode', '')}, {meta.get('date', '')})",
        "",
        f"{n_met} targets met, {n_miss} missed, {n_none} missing; machine: "
        f"{meta.get('machine', {}).get('platform', '?')}, Python "
        f"{meta.get('machine', {}).get('python', '?')}.",
        "",
        *(
            [
                "Quick mode: fewer repeats and frames than the issues' evaluations; judge a",
                "target on a full run.",
                "",
            ]
            if meta.get("mode") == "quick"
            else []
        ),
        "| issue | what | measured | target | met |",
        "|---|---|---|---|---|",
    ]
    for c in checks:
        t = c.target
        unit = "" if t.unit == "-" else f" {t.unit}"
        met = {True: "yes", False: "**no**", None: f"missing ({c.reason})"}[c.met]
        ci = "" if c.interval is None else f" (95 % CI {_fmt(c.interval[0])}–{_fmt(c.interval[1])})"
        lines.append(
            f"| {t.issue} | {t.label} | {_fmt(c.measured)}{unit if c.measured is not None else ''}"
            f"{ci} | {t.op} {_fmt(t.value)}{unit} | {met} |"
        )
    return "\n".join(lines) + "\n"


def plot(checks: list[Check], path: Path) -> None:
    """Measured / target per target on a log axis (a bar from 1), coloured by met;
    missing figures are listed with no bar."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 0.32 * len(checks) + 1.2))
    ys = range(len(checks))
    lo, hi = 1.0, 1.0
    for y, c in zip(ys, checks):
        if c.measured is None:
            ax.text(1.0, y, " missing", va="center", fontsize=8, color="0.4")
            continue
        ratio = max(c.measured, 1e-12) / c.target.value
        colour = "tab:green" if c.met else "tab:red"
        ax.hlines(y, 1.0, ratio, color=colour, lw=3)
        ax.plot([ratio], [y], "o", color=colour, ms=5)
        lo, hi = min(lo, ratio), max(hi, ratio)
    ax.axvline(1.0, color="k", lw=0.8)
    ax.set_xscale("log")
    span = max(hi, 1.0 / lo, 2.0) * 1.3
    ax.set_xlim(1.0 / span, span)
    ticks = [
        t for t in (0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0) if 1 / span <= t <= span
    ]
    ax.set_xticks(ticks)
    ax.set_xticklabels([f"{t:g}" for t in ticks])
    ax.minorticks_off()
    ax.set_yticks(list(ys))
    ax.set_yticklabels([f"#{c.target.issue} {c.target.label} ({c.target.op})" for c in checks],
                       fontsize=7)  # fmt: skip
    ax.invert_yaxis()
    ax.set_xlabel("measured / target (upper bounds: met left of 1; lower bounds: right of 1)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run_source(name: str, mode: str) -> tuple[dict | None, dict]:
    """Run one command; returns ``(JSON or None, record of the run)``."""
    argv = [sys.executable, "-m", "tactile_grasp", *SOURCES[name][mode]]
    t0 = time.perf_counter()
    proc = subprocess.run(argv, capture_output=True, text=True)
    rec = {
        "argv": argv[2:],
        "returncode": proc.returncode,
        "seconds": round(time.perf_counter() - t0, 1),
    }
    if proc.returncode != 0:
        rec["stderr_tail"] = proc.stderr[-2000:]
        return None, rec
    try:
        return json.loads(proc.stdout), rec
    except json.JSONDecodeError as e:
        rec["error"] = f"output is not JSON: {e}"
        return None, rec


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="fewer repeats and frames")
    p.add_argument("--out", type=Path, default=Path("benchmarks/results"),
                   help="output folder (default benchmarks/results)")  # fmt: skip
    p.add_argument("--only", nargs="+", metavar="SOURCE", default=list(SOURCES),
                   help=f"commands to run, of {', '.join(SOURCES)} (default: all)")  # fmt: skip
    args = p.parse_args(argv)
    bad = [s for s in args.only if s not in SOURCES]
    if bad:
        p.error(f"--only: {', '.join(map(repr, bad))} unknown; expected some of "
                f"{', '.join(SOURCES)}")  # fmt: skip
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    mode = "quick" if args.quick else "full"
    outputs, runs = {}, {}
    for k, name in enumerate(args.only):
        print(f"[{k + 1}/{len(args.only)}] tactile-grasp {' '.join(SOURCES[name][mode])}",
              file=sys.stderr, flush=True)  # fmt: skip
        outputs[name], runs[name] = run_source(name, mode)
        status = "ok" if outputs[name] is not None else f"failed (rc {runs[name]['returncode']})"
        print(f"    {status} in {runs[name]['seconds']} s", file=sys.stderr, flush=True)
    targets = [t for t in TARGETS if t.source in args.only]
    checks = check(targets, outputs)
    meta = {
        "mode": mode,
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "machine": {"python": platform.python_version(), "platform": platform.platform()},
    }
    args.out.mkdir(parents=True, exist_ok=True)
    record = {
        **meta,
        "runs": runs,
        "checks": [
            {"label": c.target.label, "issue": c.target.issue, "source": c.target.source,
             "path": list(c.target.path), "op": c.target.op, "target": c.target.value,
             "unit": c.target.unit, "measured": c.measured, "met": c.met, "reason": c.reason,
             "ci95": None if c.interval is None else list(c.interval)}
            for c in checks
        ],
        "outputs": outputs,
    }  # fmt: skip
    (args.out / "report.json").write_text(json.dumps(record, indent=1))
    md = to_markdown(checks, meta)
    (args.out / "report.md").write_text(md)
    plot(checks, args.out / "report.png")
    print(md)
    print(f"wrote {args.out / 'report.json'}, report.md, report.png", file=sys.stderr)
    return 0 if all(c.met is not None for c in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
