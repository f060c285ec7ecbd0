"""Benchmarks of the elastic pad solver (``tactile-grasp bench``).

The problem is the one the tactile sensor solves per frame: a steel sphere (R = 10 mm)
pressed with 2 N into a silicone pad (E* ≈ 0.66 MPa) of 8 mm × 8 mm side, meshed with
32 × 32 or 64 × 64 cells (Hertz contact radius ≈ 2.8 mm, i.e. 11 or 23 cells).

* ``contact.solve_<n>_cold``: load-controlled solve from scratch (default tol 1e-6).
* ``contact.solve_<n>_warm``: frame-to-frame use — the load alternates between 2.0 and
  2.1 N and each solve is warm-started from the previous frame's pressure; the cold
  solve is its baseline.
* ``contact.solve_<n>_warm_tol1e-4``: the same with ``tol=1e-4`` (force still exact
  under load control; pressures to ~1e-4 relative).
* ``contact.displacement_<n>``: one FFT convolution ``u = K p`` on the full grid.
* ``contact.solve_64_small_warm``: a partial touch — sphere R = 5 mm, 0.5 N
  alternating with 0.55 N, 2 mm off-centre on the 64 × 64 pad (contact radius
  ≈ 1.4 mm): the solver iterates on a sub-block of the grid.
* ``contact.solve_48_sensor_warm``: the sensor's default pad (16 × 16 taxels at 1 mm,
  3 cells per taxel: 48 × 48 cells over 16 mm), sphere R = 10 mm at 1.0/1.1 N,
  warm-started, ``tol=1e-5`` (the sensor's default); ``..._layer_warm``: the same on
  a 3 mm bonded layer.
"""

from __future__ import annotations

import numpy as np

from tactile_grasp.bench import BenchCase
from tactile_grasp.contact.elastic import ElasticHalfSpace
from tactile_grasp.contact.hertz import effective_modulus

__all__ = ["cases", "sphere_problem"]

_SIDE = 8e-3  # pad side [m]
_RADIUS = 0.01  # sphere radius [m]


def sphere_problem(
    n: int,
    radius: float = _RADIUS,
    offset: float = 0.0,
    side: float = _SIDE,
    thickness: float | None = None,
) -> tuple[ElasticHalfSpace, np.ndarray]:
    """The benchmark solver and sphere gap [m] (paraboloid of ``radius`` [m], centre
    at ``x = offset`` [m]) on an ``n`` × ``n`` grid over a pad of ``side`` [m]
    (half-space, or a bonded layer of ``thickness`` [m])."""
    if thickness is None:
        e_star = effective_modulus(0.5e6, 0.49, 210e9, 0.3)
    else:  # the layer model assumes a rigid indenter
        e_star = effective_modulus(0.5e6, 0.49)
    hs = ElasticHalfSpace((n, n), side / n, e_star, thickness=thickness, nu=0.49)
    xx, yy = hs.cell_centres()
    return hs, ((xx - offset) ** 2 + yy**2) / (2.0 * radius)


def _cold(n: int):
    def setup():
        hs, gap = sphere_problem(n)
        return lambda: hs.solve(gap, load=2.0)

    return setup


def _warm(n: int, tol: float = 1e-6):
    def setup():
        hs, gap = sphere_problem(n)
        state = {"p": hs.solve(gap, load=2.0, tol=tol).pressure, "k": 0}

        def step():
            state["k"] += 1
            load = 2.0 + 0.1 * (state["k"] % 2)
            sol = hs.solve(gap, load=load, tol=tol, initial_pressure=state["p"])
            state["p"] = sol.pressure
            return sol

        return step

    return setup


def _frames(hs: ElasticHalfSpace, gap: np.ndarray, load: float, tol: float = 1e-6):
    """Frame-to-frame solves: load alternating by 10 %, warm-started."""
    state = {"p": hs.solve(gap, load=load, tol=tol).pressure, "k": 0}

    def step():
        state["k"] += 1
        sol = hs.solve(
            gap, load=load * (1.0 + 0.1 * (state["k"] % 2)), tol=tol, initial_pressure=state["p"]
        )
        state["p"] = sol.pressure
        return sol

    return step


def _small_warm():
    hs, gap = sphere_problem(64, radius=5e-3, offset=2e-3)
    return _frames(hs, gap, 0.5)


def _sensor_default(thickness: float | None):
    def setup():
        # the sensor's default pad: 16 x 16 taxels at 1 mm, oversample 3 -> 48 x 48 cells
        hs, gap = sphere_problem(48, side=16e-3, thickness=thickness)
        return _frames(hs, gap, 1.0, tol=1e-5)

    return setup


def _displacement(n: int):
    def setup():
        hs, gap = sphere_problem(n)
        p = hs.solve(gap, load=2.0).pressure
        return lambda: hs.displacement(p)

    return setup


def cases() -> list[BenchCase]:
    out: list[BenchCase] = []
    for n, reps in ((32, 200), (64, 60)):
        out += [
            BenchCase(
                f"contact.solve_{n}_cold",
                _cold(n),
                unit="us",
                warmup=3,
                repeats=reps,
                note=f"Hertz sphere 2 N, {n}x{n} cells, cold start, tol 1e-6",
            ),
            BenchCase(
                f"contact.solve_{n}_warm",
                _warm(n),
                unit="us",
                warmup=3,
                repeats=reps,
                baseline=f"contact.solve_{n}_cold",
                note=f"{n}x{n}, load 2.0/2.1 N alternating, warm start, tol 1e-6",
            ),
            BenchCase(
                f"contact.solve_{n}_warm_tol1e-4",
                _warm(n, 1e-4),
                unit="us",
                warmup=3,
                repeats=reps,
                note=f"{n}x{n}, warm start, tol 1e-4",
            ),
            BenchCase(
                f"contact.displacement_{n}",
                _displacement(n),
                unit="us",
                warmup=10,
                repeats=5 * reps,
                note=f"u = K p on {n}x{n} (zero-padded FFT)",
            ),
        ]
    out.append(
        BenchCase(
            "contact.solve_64_small_warm",
            _small_warm,
            unit="us",
            warmup=3,
            repeats=60,
            note="64x64, R 5 mm, 0.5/0.55 N, off-centre partial touch, warm, tol 1e-6",
        )
    )
    out += [
        BenchCase(
            "contact.solve_48_sensor_warm",
            _sensor_default(None),
            unit="us",
            warmup=3,
            repeats=100,
            note="sensor default pad 48x48 (16 mm), R 10 mm, 1.0/1.1 N, warm, tol 1e-5",
        ),
        BenchCase(
            "contact.solve_48_sensor_layer_warm",
            _sensor_default(3e-3),
            unit="us",
            warmup=3,
            repeats=100,
            baseline="contact.solve_48_sensor_warm",
            note="same on a 3 mm bonded layer, nu 0.49 (bulge-aware sub-block)",
        ),
    ]
    return out
