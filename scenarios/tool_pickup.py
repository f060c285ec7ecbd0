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
    python scenarios/tool_pickup.py --json --no-progress   # the run summary as one JSON object
"""

from __future__ import annotations

import math
import sys

import numpy as np


def _describe(t) -> str:
    m = t.metrics
    path = " -> ".join(f"{abs(r['offset_true']) * 1e3:.2f}" for r in m["regrasp_log"])
    return (
        f"tilt {math.degrees(m['initial_tilt_rad']):+5.1f} deg  "
        f"offset [mm] {path}  est {m['final_offset_est_m'] * 1e3:+.2f} mm  "
        f"grip {m['final_grip_N']:4.1f} N (peak {t.peak_force:4.1f})  "
        f"cycle {np.median(m['loop_cycle_s']) * 1e3:.2f} ms"
    )


def main(argv: list[str] | None = None) -> int:
    from tactile_grasp.commands.trial_flags import scenario_main

    return scenario_main("tool", argv, _describe, description=__doc__.splitlines()[0])


if __name__ == "__main__":
    sys.exit(main())
