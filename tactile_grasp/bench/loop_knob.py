"""Benchmarks of the knob-turn loop: one perceive → estimate → QP cycle (no re-plan).

``loop_knob.cycle``: :meth:`tactile_grasp.tasks.knob.KnobPlanner.cycle` on two
measured frames (faults ``default``: compensation, tare, dead-taxel filling), the axis
estimator update and the warm-started contact-force QP for both task wrenches; the
issue's target is >= 500 cycles/s on one core. Baseline ``loop_knob.cycle_measure_contact``:
the general per-frame estimator (:func:`tactile_grasp.estimation.measure.measure_contact`)
on both pads plus the same QP solves (no axis estimator, no kinematics), timed in the
same run.
"""

from __future__ import annotations

import numpy as np

from . import BenchCase

__all__ = ["cases"]


def _setup_state():
    from ..objects import EccentricKnob
    from ..sim.knob_world import HOME_Q, KnobWorld
    from ..tasks.knob import KnobPlanner, KnobTask

    knob = EccentricKnob()
    world = KnobWorld(knob, (1e-3, -1e-3), 0.0, faults="default", seed=3, drop_every=10**9)
    task = KnobTask("knob_eccentric", 0.5, knob=knob)
    planner = KnobPlanner(task, dict(world.calibrations), crosstalk=0.01)
    q = HOME_Q.copy()
    q[:2] = world.cap_centre
    tare = [world.move(q).frames for _ in range(4)]
    planner.set_tare(tare)
    planner.set_grip(10.0)
    obs = world.close(q, 10.0)
    planner.cycle(obs.frames, obs.q, obs.t)
    return planner, obs


def _cycle():
    planner, obs = _setup_state()

    def run():
        return planner.cycle(obs.frames, obs.q, obs.t)

    return run


def _cycle_measure_contact():
    from ..estimation.measure import fill_cache, measure_contact

    planner, obs = _setup_state()
    fills = fill_cache()  # a loop's store of fill weights, as an estimator keeps
    qp = planner._qp
    task = planner.task
    est, _, _ = planner.cycle(obs.frames, obs.q, obs.t)
    contacts = qp.contacts

    def run():
        for p in ("left", "right"):
            fr = planner._comp(p, obs.frames[p])
            measure_contact(fr, planner.tares.get(p), crosstalk=planner.crosstalk, fills=fills)
        out = [qp.solve(w, contacts) for w in task.task_wrench_set(est)]
        return np.max([np.max(s.normal_forces) for s in out])

    return run


def cases() -> list[BenchCase]:
    return [
        BenchCase(
            "loop_knob.cycle",
            _cycle,
            unit="per_s",
            baseline="loop_knob.cycle_measure_contact",
            warmup=20,
            repeats=300,
            note="knob planner cycle (2 pads, default faults): perceive, estimate, QP",
        ),
        BenchCase(
            "loop_knob.cycle_measure_contact",
            _cycle_measure_contact,
            unit="per_s",
            warmup=20,
            repeats=300,
            note="measure_contact on both pads + the same QP solves (no estimator)",
        ),
    ]
