"""Knob turn: find an eccentric knob's true axis from the shear field, then turn it.

Runs seeded closed-loop trials of the knob task (``tactile_grasp.tasks.knob``) in the
quasi-static knob world (``tactile_grasp.sim.knob_world``): probe, unload, re-place
the pinch about the estimated axis, turn in increments with the QP's grip force, and
report the final angle error, the axis error and slips. Headless by default.

Usage::

    python scenarios/knob_turn.py --trials 5 --seed 0 --faults default
    python scenarios/knob_turn.py --meshcat            # watch in a meshcat viewer
    python scenarios/knob_turn.py --export-html knob.html
    python scenarios/knob_turn.py --json --no-progress   # the run summary as one JSON object
"""

from __future__ import annotations

import math
import sys


def _describe(t) -> str:
    m = t.metrics
    return (
        f"target {math.degrees(m['target_rad']):7.1f} deg  "
        f"error {m['final_angle_error_deg']:+6.3f} deg  axis error "
        f"{m['axis_error_m'] * 1e3:5.3f} mm  grip {t.peak_force:4.1f} N  slips {t.slips}"
    )


def main(argv: list[str] | None = None) -> int:
    from tactile_grasp.commands.trial_flags import scenario_main

    return scenario_main("knob", argv, _describe, description=__doc__.splitlines()[0])


if __name__ == "__main__":
    sys.exit(main())
