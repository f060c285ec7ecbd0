"""Knob turn: find an eccentric knob's true axis from the shear field, then turn it.

Runs seeded closed-loop trials of the knob task (``tactile_grasp.tasks.knob``) in the
quasi-static knob world (``tactile_grasp.sim.knob_world``): probe, unload, re-place
the pinch about the estimated axis, turn in increments with the QP's grip force, and
report the final angle error, the axis error and slips. Headless by default.

Usage::

    python scenarios/knob_turn.py --trials 5 --seed 0 --faults default
    python scenarios/knob_turn.py --meshcat            # watch in a meshcat viewer
    python scenarios/knob_turn.py --export-html knob.html
"""

from __future__ import annotations

import argparse
import math
import sys


def main(argv: list[str] | None = None) -> int:
    from tactile_grasp.commands.trial_flags import add_trial_arguments, run_from_args

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_trial_arguments(ap, "knob", trials=5)
    args = ap.parse_args(argv)
    summary = run_from_args(args, "knob")
    print(
        f"knob_eccentric, faults={args.faults}: success {summary.success_rate:.0%} over "
        f"{len(summary.trials)} trials, loop {summary.loop_hz:.0f} Hz"
    )
    for t in summary.trials:
        m = t.metrics
        print(
            f"  seed {t.seed:>10}  target {math.degrees(m['target_rad']):7.1f} deg  "
            f"error {m['final_angle_error_deg']:+6.3f} deg  axis error "
            f"{m['axis_error_m'] * 1e3:5.3f} mm  grip {t.peak_force:4.1f} N  "
            f"slips {t.slips}  {'ok' if t.success else 'FAIL: ' + t.failure_reason}"
        )
    return 0 if summary.success_rate > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
