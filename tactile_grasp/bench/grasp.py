"""Grasp benchmarks: the contact-force QP warm vs cold, epsilon, closure, task alpha.

The QP cases solve the same 4-contact, 8-edge min-norm problem (12 unknowns, 42 rows)
along a smooth, seeded wrench trajectory (gravity of a 0.2 kg object swinging with
disturbances, as in a control loop):

* ``grasp.qp_warm``: :class:`ContactForceQP` first re-solves the KKT system of the
  last active set (exact when it is still optimal), else it updates ``l/u`` of its kept
  OSQP workspace and warm-starts (polished, balance to ~1e-12 N).
* ``grasp.qp_warm_osqp``: the same with ``active_set=False`` (OSQP every call).
* ``grasp.qp_warm_moving``: the contacts also move each call (``update(Ax=...)``).
* ``grasp.qp_cold``: ``qpsolvers.solve_qp(..., solver="osqp")`` on the same matrices
  (built outside the timing) with the same tolerances, from scratch each call.
* ``grasp.qp_max_margin_warm``: the max-margin objective, warm.
"""

from __future__ import annotations

import math

import numpy as np

from tactile_grasp._constants import GRAVITY
from tactile_grasp.bench import BenchCase

__all__ = ["cases", "wrench_trajectory", "four_finger_grasp"]

_N_STEPS = 400


def four_finger_grasp(mu: float = 0.6, radius: float = 0.03, lift: float = 0.0):
    """Four point contacts on a sphere of ``radius`` [m] (two pinch pairs), shifted by
    ``lift`` [m] along z."""
    from tactile_grasp.grasp import Contact

    dirs = np.array([[1, 0, 0.2], [-1, 0, 0.2], [0, 1, -0.3], [0, -1, -0.3]], float)
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    return [Contact(radius * d + [0.0, 0.0, lift], -d, mu) for d in dirs]


def wrench_trajectory(n: int = _N_STEPS, seed: int = 0) -> np.ndarray:
    """(n, 6) smooth external wrenches [N, N m]: 0.2 kg under gravity, tilting slowly,
    plus small seeded disturbances."""
    rng = np.random.default_rng(seed)
    k = np.arange(n)
    tilt = 0.3 * np.sin(2 * math.pi * k / n)
    mg = 0.2 * GRAVITY
    w = np.zeros((n, 6))
    w[:, 0] = mg * np.sin(tilt)
    w[:, 2] = -mg * np.cos(tilt)
    w[:, :3] += 0.02 * rng.standard_normal((n, 3)).cumsum(axis=0) / math.sqrt(n)
    w[:, 3:] = 0.004 * np.sin(2 * math.pi * k[:, None] / n * np.array([1.0, 2.0, 3.0]))
    return w


def _cycle(items):
    state = {"i": 0}
    n = len(items)

    def nxt():
        i = state["i"]
        state["i"] = (i + 1) % n
        return items[i]

    return nxt


def _qp_warm(active_set: bool = True):
    def setup():
        from tactile_grasp.grasp import ContactForceQP

        qp = ContactForceQP(four_finger_grasp(), active_set=active_set)
        nxt = _cycle(list(wrench_trajectory()))
        qp.solve(nxt())
        return lambda: qp.solve(nxt())

    return setup


def _qp_warm_moving():
    from tactile_grasp.grasp import ContactForceQP

    lifts = 2e-3 * np.sin(np.linspace(0, 2 * math.pi, _N_STEPS))
    grasps = [four_finger_grasp(lift=float(z)) for z in lifts]
    pairs = list(zip(wrench_trajectory(), grasps))
    qp = ContactForceQP(grasps[0])
    nxt = _cycle(pairs)
    qp.solve(*nxt())

    def call():
        w, cs = nxt()
        return qp.solve(w, contacts=cs)

    return call


def _qp_cold():
    import warnings

    import qpsolvers

    # qpsolvers calls OSQP.solve() without raise_error; osqp 1.x warns about it
    warnings.filterwarnings("ignore", category=PendingDeprecationWarning, module="osqp")

    from tactile_grasp.grasp import ContactForceQP

    qp = ContactForceQP(four_finger_grasp())
    problems = [qp.problem(w) for w in wrench_trajectory()]
    nxt = _cycle(problems)
    opts = {"eps_abs": qp.eps_abs, "eps_rel": qp.eps_rel, "polishing": True, "verbose": False}

    def call():
        p = nxt()
        return qpsolvers.solve_qp(p.P, p.q, p.G, p.h, p.A, p.b, solver="osqp", **opts)

    return call


def _qp_max_margin_warm():
    from tactile_grasp.grasp import ContactForceQP

    qp = ContactForceQP(four_finger_grasp(), objective="max_margin", grip_budget=15.0)
    nxt = _cycle(list(wrench_trajectory()))
    qp.solve(nxt())
    return lambda: qp.solve(nxt())


def _epsilon():
    from tactile_grasp.grasp import ferrari_canny

    cs = four_finger_grasp()
    return lambda: ferrari_canny(cs, 8, 0.03)


def _closure():
    from tactile_grasp.grasp import is_force_closure

    cs = four_finger_grasp()
    return lambda: is_force_closure(cs, 8)


def _task_alpha():
    from tactile_grasp.grasp import gravity_task, task_quality

    cs = four_finger_grasp()
    task = gravity_task(0.2, force_disturbance=0.5, torque_disturbance=0.01)
    return lambda: task_quality(cs, task, 8, 0.03)


def cases() -> list[BenchCase]:
    return [
        BenchCase(
            "grasp.qp_warm",
            _qp_warm(),
            baseline="grasp.qp_cold",
            repeats=2000,
            warmup=200,
            note="ContactForceQP min-norm, 4 contacts x 8 edges: last active set reused, "
            "else OSQP update + warm start",
        ),
        BenchCase(
            "grasp.qp_warm_osqp",
            _qp_warm(active_set=False),
            baseline="grasp.qp_cold",
            repeats=2000,
            warmup=200,
            note="as qp_warm with active_set=False: OSQP update + warm start every call",
        ),
        BenchCase(
            "grasp.qp_warm_moving",
            _qp_warm_moving,
            baseline="grasp.qp_cold",
            repeats=2000,
            warmup=200,
            note="as qp_warm, contacts move each call (update Ax)",
        ),
        BenchCase(
            "grasp.qp_cold",
            _qp_cold,
            repeats=400,
            warmup=20,
            note="qpsolvers.solve_qp(solver='osqp') from scratch, same tolerances",
        ),
        BenchCase(
            "grasp.qp_max_margin_warm",
            _qp_max_margin_warm,
            repeats=1000,
            warmup=100,
            note="max-margin objective, grip budget 15 N, warm",
        ),
        BenchCase(
            "grasp.epsilon",
            _epsilon,
            repeats=100,
            warmup=5,
            note="Ferrari-Canny eps, 4 contacts x 8 edges, 6-D qhull",
        ),
        BenchCase(
            "grasp.closure",
            _closure,
            repeats=100,
            warmup=5,
            note="force-closure LP (HiGHS), 4 contacts x 8 edges",
        ),
        BenchCase(
            "grasp.task_alpha",
            _task_alpha,
            repeats=50,
            warmup=3,
            note="task alpha, gravity + 64-vertex disturbance box",
        ),
    ]
