"""benchmarks/report.py: target checks, the table, the plot, and that every target
names a figure the commands really report."""

from __future__ import annotations

import importlib.util
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def report():
    spec = importlib.util.spec_from_file_location("bench_report", ROOT / "benchmarks" / "report.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_checks_against_upper_and_lower_bounds_and_missing_figures(report):
    T = report.Target
    targets = [
        T("time", 5, "bench", ("results", "perception.perceive_edge_all", "value"), "<=", 200.0,
          "us"),
        T("rate", 6, "bench", ("results", "detector.detect_b1", "value"), ">=", 2000.0,
          "frames/s"),
        T("broken case", 6, "bench", ("results", "detector.detect_b256", "value"), ">=", 1.0,
          "frames/s"),
        T("miou", 5, "eval_perception", ("segmentation_miou",), ">=", 0.9, "-"),
        T("normal", 5, "eval_perception", ("normal_err_deg", "median"), "<=", 2.0, "deg"),
        T("absent key", 5, "eval_perception", ("edge_angle_err_deg", "median"), "<=", 1.0,
          "deg"),
        T("nan", 5, "eval_perception", ("orientation_err_deg", "median"), "<=", 0.5, "deg"),
        T("no command", 7, "eval_pose", ("cog_err_mm", "median"), "<=", 0.5, "mm"),
    ]  # fmt: skip
    outputs = {
        "bench": {
            "results": [
                {"name": "perception.perceive_edge_all", "value": 93.8, "error": None},
                {"name": "detector.detect_b1", "value": 1999.0, "error": None},
                {"name": "detector.detect_b256", "value": None, "error": "out of memory"},
            ]
        },
        "eval_perception": {
            "segmentation_miou": 0.95,
            "normal_err_deg": {"median": 2.5},
            "orientation_err_deg": {"median": float("nan")},
        },
        "eval_pose": None,
    }
    got = {c.target.label: c for c in report.check(targets, outputs)}
    assert got["time"].met is True and got["time"].measured == 93.8
    assert got["rate"].met is False  # 1999 < 2000: a lower bound missed by one
    assert got["miou"].met is True
    assert got["normal"].met is False
    # Missing figures are reported with the reason, never dropped or counted as met.
    assert got["broken case"].met is None and "out of memory" in got["broken case"].reason
    assert got["absent key"].met is None and "edge_angle_err_deg" in got["absent key"].reason
    assert got["nan"].met is None and "nan" in got["nan"].reason
    assert got["no command"].met is None and got["no command"].reason == "command failed"
    md = report.to_markdown(list(got.values()), {"mode": "quick", "date": "d", "machine": {}})
    assert "2 targets met, 2 missed, 4 missing" in md
    assert "| 6 | rate | 1,999 frames/s | >= 2,000 frames/s | **no** |" in md
    assert "missing (command failed)" in md and "Quick mode" in md
    with pytest.raises(ValueError, match="op '<'"):
        report.check([T("bad", 5, "bench", ("x",), "<", 1.0, "us")], outputs)


def test_plot_writes_a_png(report, tmp_path):
    T = report.Target
    checks = [
        report.Check(T("a", 5, "bench", ("x",), "<=", 2.0, "us"), 1.0, True),
        report.Check(T("b", 5, "bench", ("y",), ">=", 2.0, "-"), 1.0, False),
        report.Check(T("c", 5, "bench", ("z",), ">=", 2.0, "-"), None, None, "command failed"),
    ]
    path = tmp_path / "r.png"
    report.plot(checks, path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_unknown_source_is_a_clear_error(report, capsys):
    with pytest.raises(SystemExit):
        report.parse_args(["--only", "eval_pose", "eval_knob"])
    err = capsys.readouterr().err
    assert "--only" in err and "'eval_knob'" in err and "eval_detector" in err


def test_every_bench_target_names_a_case_with_its_unit(report):
    from tactile_grasp.bench import discover_cases

    cases = {c.name: c for c in discover_cases()}
    units = {"us": "us", "ms": "ms", "per_s": ("frames/s", "cycles/s")}
    for t in report.TARGETS:
        assert t.source in report.SOURCES, t.label
        if t.source != "bench":
            continue
        name = t.path[1]
        assert name in cases, f"{t.label}: no bench case {name!r}"
        want = units[cases[name].unit]
        assert t.unit in (want if isinstance(want, tuple) else (want,)), t.label


@pytest.mark.parametrize(
    "source, argv",
    [
        ("eval_perception", ["eval", "perception", "--json", "--seed", "3", "--n", "10"]),
        ("eval_pose", ["eval", "pose", "--json", "--seed", "3", "--n", "2", "--frames", "3",
                       "--no-progress"]),
    ],
)  # fmt: skip
def test_every_eval_target_resolves_on_the_commands_output(report, source, argv):
    # A renamed JSON key would make the report say "missing": the real output of a
    # small run holds every figure the targets of that command name.
    proc = subprocess.run(
        [sys.executable, "-m", "tactile_grasp", *argv], capture_output=True, text=True, check=True
    )
    out = json.loads(proc.stdout)
    targets = [t for t in report.TARGETS if t.source == source]
    assert targets
    checks = report.check(targets, {source: out})
    for c in checks:
        assert c.measured is not None and math.isfinite(c.measured), (c.target.label, c.reason)
    # The report judges each figure as the command itself does (same bound, same side).
    met = out["targets_met"]
    if source == "eval_perception":
        by_label = {c.target.label: c.met for c in checks}
        assert by_label["perception time per frame"] == met["us_per_frame"]
        assert (
            by_label["perception segmentation mIoU, multi-face contacts"]
            == met["segmentation_miou"]
        )
        assert by_label["perception surface normal error, median"] == met["normal_err_deg_median"]
        # the mIoU (a mean) and the medians carry their bootstrap intervals
        for c in checks:
            if c.target.path[-1] in ("segmentation_miou", "median"):
                assert c.interval is not None and c.interval[0] <= c.measured <= c.interval[1]
    else:
        pooled = {c.target.path: c.met for c in checks if c.target.path[0] != "per_object"}
        assert pooled[("angle_err_deg", "median")] == met["angle_median_deg"]
        assert pooled[("cog_err_mm", "p95")] == met["cog_p95_mm"]
        # per tool too: the command's own per-object verdicts are the report's
        for c in checks:
            if c.target.path[0] == "per_object":
                obj, fig, stat = c.target.path[1:]
                key = {"angle_err_deg": "angle", "cog_err_mm": "cog"}[fig]
                unit = {"angle": "deg", "cog": "mm"}[key]
                assert c.met == out["per_object"][obj]["targets_met"][f"{key}_{stat}_{unit}"]
        # the medians and p95s carry their bootstrap intervals into the report
        with_ci = [c for c in checks if c.target.path[-1] in ("median", "p95")]
        assert with_ci and all(c.interval is not None for c in with_ci)
        assert all(c.interval[0] <= c.measured <= c.interval[1] for c in with_ci)


def test_interval_beside_a_figure_is_shown_and_a_malformed_one_ignored(report):
    T = report.Target
    targets = [
        T("cog", 7, "eval_pose", ("cog_err_mm", "median"), "<=", 0.5, "mm"),
        T("ang", 7, "eval_pose", ("angle_err_deg", "median"), "<=", 0.3, "deg"),
        T("fps", 6, "eval_detector", ("fps",), ">=", 2000.0, "frames/s"),
    ]
    outputs = {
        "eval_pose": {
            "cog_err_mm": {"median": 0.509, "median_ci95": [0.301, 0.68]},
            "angle_err_deg": {"median": 0.1, "median_ci95": [0.2, "x"]},
        },
        "eval_detector": {"fps": 3000.0},
    }
    got = {c.target.label: c for c in report.check(targets, outputs)}
    assert got["cog"].interval == (0.301, 0.68) and got["cog"].met is False
    assert got["ang"].interval is None and got["fps"].interval is None
    md = report.to_markdown(list(got.values()), {"mode": "full", "date": "d", "machine": {}})
    assert "| 7 | cog | 0.509 mm (95 % CI 0.301–0.68) | <= 0.5 mm | **no** |" in md
