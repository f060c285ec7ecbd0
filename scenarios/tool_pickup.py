"""Tool pick-up: pinch a tool off-centre, estimate its COG from the shear field, re-grasp.

Runs seeded closed-loop trials of the tool task (``tactile_grasp.tasks.tool``) in the
quasi-static pinch world (``tactile_grasp.sim.world``): a two-pad gripper grasps the
screwdriver, hex key or Torx key 10-40 mm from its centre of gravity with the tool
tilted up to 20 degrees, lifts it, reads the lever arm (torsion / load) from its
tactile pads, re-grasps toward the estimated COG with the placement optimiser until
it is within about 1 mm, then holds it against a push. Prints, per trial, the true
offset after each re-grasp, the grip, slips and the outcome. Headless by default.

Usage::

    python scenarios/tool_pickup.py --object hex_key --trials 5 --seed 0 --faults default
    python scenarios/tool_pickup.py --meshcat            # watch in a meshcat viewer
    python scenarios/tool_pickup.py --export-html tool.html
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np


def main(argv: list[str] | None = None) -> int:
    from tactile_grasp.commands.trial_flags import add_trial_arguments, run_from_args

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_trial_arguments(ap, "tool", trials=5)
    args = ap.parse_args(argv)
    summary = run_from_args(args, "tool")
    print(
        f"{args.object}, faults={args.faults}: success {summary.success_rate:.0%} over "
        f"{len(summary.trials)} trials, loop {summary.loop_hz:.0f} Hz"
    )
    for t in summary.trials:
        m = t.metrics
        path = " -> ".join(f"{abs(r['offset_true']) * 1e3:.2f}" for r in m["regrasp_log"])
        print(
            f"  seed {t.seed:>10}  tilt {math.degrees(m['initial_tilt_rad']):+5.1f} deg  "
            f"offset [mm] {path}  est {m['final_offset_est_m'] * 1e3:+.2f} mm  "
            f"grip {m['final_grip_N']:4.1f} N (peak {t.peak_force:4.1f})  "
            f"cycle {np.median(m['loop_cycle_s']) * 1e3:.2f} ms  "
            f"{'ok' if t.success else 'FAIL: ' + t.failure_reason}"
        )
    if args.export_html:
        print(f"wrote {args.export_html}")
    return 0 if summary.success_rate > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
