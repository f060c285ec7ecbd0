"""Benchmark harness behind ``tactile-grasp bench``.

Each area adds a module to this package (``bench/sensor.py``, ``bench/grasp.py``, ...)
that defines ``cases() -> list[BenchCase]``. The harness times every case in-process:
it runs ``setup`` once, calls the timed function ``warmup`` times untimed, then
``repeats`` times, and reports the median (and the 10th/90th percentiles) per call.
A case can name a ``baseline`` case of the same module; both are timed in the same
run, interleaved, so that the ratio survives a noisy machine. Benchmark numbers
never decide a test.
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "BenchCase",
    "BenchResult",
    "area_names",
    "run_cases",
    "discover_cases",
    "time_call",
    "single_thread",
]


@dataclass(frozen=True)
class BenchCase:
    """One timed operation.

    Attributes:
        name: dotted name, ``area.what`` (e.g. ``grasp.qp_warm``).
        setup: returns the callable to time (built once, not timed).
        unit: how to report a call: ``"us"``, ``"ms"``, or ``"per_s"`` (throughput).
        items_per_call: for throughput, items (frames, solves) done per call.
        baseline: name of another case in the same list to report a ratio against.
        warmup: untimed calls first.
        repeats: timed calls.
        note: what is being timed, printed in the summary.
    """

    name: str
    setup: Callable[[], Callable[[], Any]]
    unit: str = "us"
    items_per_call: int = 1
    baseline: str | None = None
    warmup: int = 20
    repeats: int = 200
    note: str = ""


@dataclass(frozen=True)
class BenchResult:
    name: str
    median_s: float
    p10_s: float
    p90_s: float
    repeats: int
    unit: str
    items_per_call: int
    note: str = ""
    baseline: str | None = None
    speedup_vs_baseline: float | None = None
    extra: dict = field(default_factory=dict)
    error: str = ""

    @property
    def value(self) -> float:
        """The reported figure in ``unit`` (NaN when the case failed)."""
        if self.error:
            return float("nan")
        per_item = self.median_s / self.items_per_call
        return {"us": per_item * 1e6, "ms": per_item * 1e3, "per_s": 1.0 / per_item}[self.unit]

    def as_dict(self) -> dict:
        return {
            "name": self.name,
            "value": self.value,
            "unit": self.unit,
            "median_s_per_call": self.median_s,
            "p10_s_per_call": self.p10_s,
            "p90_s_per_call": self.p90_s,
            "repeats": self.repeats,
            "items_per_call": self.items_per_call,
            "baseline": self.baseline,
            "speedup_vs_baseline": self.speedup_vs_baseline,
            "note": self.note,
            "error": self.error or None,
        }


def time_call(fn: Callable[[], Any], warmup: int, repeats: int) -> np.ndarray:
    """Per-call wall times [s] of ``repeats`` calls after ``warmup`` untimed ones."""
    for _ in range(warmup):
        fn()
    out = np.empty(repeats)
    clock = time.perf_counter
    for i in range(repeats):
        t0 = clock()
        fn()
        out[i] = clock() - t0
    return out


def single_thread() -> None:
    """Pin numpy/BLAS and torch to one thread (benchmarks report one-core figures)."""
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:  # pragma: no cover - optional
        pass
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # pragma: no cover
        pass


def area_names() -> list[str]:
    """The benchmark areas: the modules of this package (``sensor``, ``grasp``, ...)."""
    import tactile_grasp.bench as pkg

    return sorted(i.name for i in pkgutil.iter_modules(pkg.__path__) if not i.name.startswith("_"))


def discover_cases(areas: list[str] | None = None) -> list[BenchCase]:
    """All cases of the area modules in this package (or only ``areas``).

    Raises:
        UnknownNameError: an entry of ``areas`` is not an area (lists the areas).
    """
    from tactile_grasp._checks import check_name

    names = area_names()
    for area in areas or ():
        check_name("areas", area, names)
    cases: list[BenchCase] = []
    for name in names:
        if areas and name not in areas:
            continue
        module = importlib.import_module(f"tactile_grasp.bench.{name}")
        cases.extend(module.cases())
    return cases


def run_cases(
    cases: list[BenchCase], scale: float = 1.0, progress: Callable[[str], None] | None = None
) -> list[BenchResult]:
    """Time ``cases``; a case with a baseline is timed in alternating blocks with it."""
    by_name = {c.name: c for c in cases}
    fns: dict[str, Callable] = {}
    times: dict[str, list[np.ndarray]] = {}
    errors: dict[str, str] = {}

    def setup(c: BenchCase) -> bool:
        if c.name in errors:
            return False
        if c.name not in fns:
            try:
                fns[c.name] = c.setup()
            except Exception as exc:  # a broken case is reported, the others still run
                errors[c.name] = f"setup: {type(exc).__name__}: {exc}"
                return False
        return True

    for case in cases:
        if progress:
            progress(case.name)
        names = [case.name]
        if case.baseline:
            names.append(by_name[case.baseline].name)
        if not all(setup(by_name[n]) for n in names):
            continue
        reps = max(3, int(case.repeats * scale))
        blocks = 5 if case.baseline else 1
        try:
            for _ in range(blocks):
                for n in names:
                    c = by_name[n]
                    times.setdefault(n, []).append(
                        time_call(fns[n], max(1, int(c.warmup * scale)), max(1, reps // blocks))
                    )
        except Exception as exc:
            errors[case.name] = f"{type(exc).__name__}: {exc}"
    results: dict[str, BenchResult] = {}
    for case in cases:
        if case.name in errors or case.name not in times:
            results[case.name] = BenchResult(
                case.name,
                float("nan"),
                float("nan"),
                float("nan"),
                0,
                case.unit,
                case.items_per_call,
                case.note,
                case.baseline,
                error=errors.get(case.name, "not run"),
            )
            continue
        t = np.concatenate(times[case.name])
        results[case.name] = BenchResult(
            name=case.name,
            median_s=float(np.median(t)),
            p10_s=float(np.percentile(t, 10)),
            p90_s=float(np.percentile(t, 90)),
            repeats=int(t.size),
            unit=case.unit,
            items_per_call=case.items_per_call,
            note=case.note,
            baseline=case.baseline,
        )
    out = []
    for case in cases:
        r = results[case.name]
        b = results.get(case.baseline) if case.baseline else None
        if b is not None and not r.error and not b.error:
            r = BenchResult(**{**r.__dict__, "speedup_vs_baseline": b.median_s / r.median_s})
        out.append(r)
    return out
