"""Percentile-bootstrap intervals of the evaluation commands' figures.

A median over 40 pinches or 64 frames is itself uncertain (about ±20 % here), and a
figure near its target is only settled when its interval clears the target. The
intervals are percentile bootstraps (``N_RESAMPLES`` resamples, a fixed seed, so an
interval is a reproducible property of the sample). Values that come in groups
sharing a cause (the several surface normals of one frame) are resampled by group
(cluster bootstrap), since resampling them one by one would treat correlated errors
as independent and give too narrow an interval.

Coverage (measured by simulation, 300 repeats): a median's 95 % interval held the true
median 92-93 % of the time at 40 to 320 samples; a p95's only 84 % at 40 samples, 91 %
at 120 and 94 % at 320 (a tail quantile of few samples is resampled from the few values
beyond it), so a p95 read on 40 pinches is less settled than its interval says. A
proportion near 0 or 1 is given a Wilson interval (:func:`wilson_interval`) instead: the
percentile bootstrap of a count of 0 is ``0-0``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["N_RESAMPLES", "summary", "mean_interval", "percentile_interval", "wilson_interval"]

#: bootstrap resamples per interval [-]
N_RESAMPLES = 2000
_NAN2 = [float("nan"), float("nan")]


def wilson_interval(rate: float, n: float, z: float = 1.959963984540054) -> list[float]:
    """Wilson score interval ``[lo, hi]`` (95 % by default) of a proportion ``rate``
    observed on ``n`` independent draws (``n`` may be an effective size, not an
    integer); NaN when ``n`` is 0. Unlike a percentile bootstrap it is not ``0-0`` for
    an event never seen: ``0`` of 200 gives ``0-1.9 %``."""
    if not n > 0 or not np.isfinite(rate):
        return list(_NAN2)
    z2n = z * z / n
    centre = (rate + 0.5 * z2n) / (1.0 + z2n)
    half = z / (1.0 + z2n) * np.sqrt(max(rate * (1.0 - rate), 0.0) / n + 0.25 * z2n / n)
    lo = 0.0 if rate <= 0.0 else max(centre - half, 0.0)  # exact ends, not 1e-18
    hi = 1.0 if rate >= 1.0 else min(centre + half, 1.0)
    return [float(lo), float(hi)]


def percentile_interval(draws) -> list[float]:
    """``[2.5 %, 97.5 %]`` percentiles of the finite bootstrap ``draws`` (NaN if none)."""
    a = np.asarray(draws, dtype=float)
    a = a[np.isfinite(a)]
    return [float(q) for q in np.percentile(a, [2.5, 97.5])] if a.size else list(_NAN2)


def _resampled_by_group(v: np.ndarray, groups: np.ndarray, rng) -> list[np.ndarray]:
    """``N_RESAMPLES`` resamples of ``v``, whole groups drawn with replacement."""
    keys, inverse = np.unique(groups, return_inverse=True)
    members = [np.flatnonzero(inverse == k) for k in range(keys.size)]
    out = []
    for pick in rng.integers(0, keys.size, (N_RESAMPLES, keys.size)):
        out.append(v[np.concatenate([members[k] for k in pick])])
    return out


def _clean(values, groups):
    v = np.asarray(values, dtype=float).ravel()
    g = None if groups is None else np.asarray(groups).ravel()
    if g is not None and g.size != v.size:
        raise ValueError(f"groups: {g.size} labels for {v.size} values")
    ok = np.isfinite(v)
    return v[ok], (None if g is None else g[ok])


def summary(values: Sequence[float], *, groups: Sequence | None = None) -> dict:
    """``{"median", "p95", "n", "median_ci95", "p95_ci95"}`` of the finite ``values``.

    ``groups``: one label per value; values of one label are resampled together.
    """
    v, g = _clean(values, groups)
    if v.size == 0:
        nan = float("nan")
        return {"median": nan, "p95": nan, "n": 0, "median_ci95": _NAN2, "p95_ci95": _NAN2}
    rng = np.random.default_rng(0)
    if g is None:
        boot = v[rng.integers(0, v.size, (N_RESAMPLES, v.size))]
        med_b = np.median(boot, axis=1)
        p95_b = np.percentile(boot, 95, axis=1)
    else:
        res = _resampled_by_group(v, g, rng)
        med_b = np.array([np.median(r) for r in res])
        p95_b = np.array([np.percentile(r, 95) for r in res])
    return {
        "median": float(np.median(v)),
        "p95": float(np.percentile(v, 95)),
        "n": int(v.size),
        "median_ci95": percentile_interval(med_b),
        "p95_ci95": percentile_interval(p95_b),
    }


def mean_interval(values: Sequence[float]) -> list[float]:
    """95 % bootstrap interval ``[lo, hi]`` of the mean of the finite ``values``."""
    v, _ = _clean(values, None)
    if v.size == 0:
        return list(_NAN2)
    rng = np.random.default_rng(0)
    return percentile_interval(v[rng.integers(0, v.size, (N_RESAMPLES, v.size))].mean(axis=1))
