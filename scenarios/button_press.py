"""Button press: find a cap from the wrapping forces, re-centre, press it to its trigger.

Runs seeded closed-loop trials of the button task (``tactile_grasp.tasks.button``) in
the quasi-static button world (``tactile_grasp.sim.button_world``): the Allegro index
fingertip (a crowned 16 x 16 tactile pad) approaches ``button_rect``, ``button_round``
or ``button_irregular`` on a panel of neighbours at 9 mm pitch, missing the cap centre
by up to 3 mm per panel axis; it touches lightly, fits the cap outline to the contact patch and the
outward (wrapping) shear at the rim, re-centres, and presses until the force on the
cap reaches F = P A (paper Eq. 4), backing off if a neighbour is loaded. Prints, per
trial, the approach and final offsets, the locate rounds, the forces on the target and
its most loaded neighbour, and the outcome. Headless by default.

Usage::

    python scenarios/button_press.py --object button_round --trials 5 --seed 0
    python scenarios/button_press.py --faults default --trials 10
    python scenarios/button_press.py --meshcat            # watch in a meshcat viewer
    python scenarios/button_press.py --export-html button.html
    python scenarios/button_press.py --json --no-progress   # the run summary as one JSON object
"""

from __future__ import annotations

import sys

import numpy as np


def _describe(t) -> str:
    m = t.metrics
    return (
        f"offset {m['initial_offset_mm']:4.2f} -> "
        f"{m['final_offset_mm']:4.2f} mm  rounds {m['locate_rounds']}  "
        f"shifts {m['neighbour_shifts']}  F = P A = {m['press_force_N']:.2f} N  "
        f"cap max {m['target_max_force_N']:.2f} N  neighbour max "
        f"{m['neighbour_max_force_N']:.2f} N  cue {m['trigger_cue'] or '-':8s}  "
        f"cycle {np.median(m['loop_cycle_s']) * 1e3:.2f} ms"
    )


def main(argv: list[str] | None = None) -> int:
    from tactile_grasp.commands.trial_flags import scenario_main

    return scenario_main("button", argv, _describe, description=__doc__.splitlines()[0])


if __name__ == "__main__":
    sys.exit(main())
