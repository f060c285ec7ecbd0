"""Physical constants shared by the package (SI units).

One value for every model, so that the simulators, the estimators and the planner
agree to the last digit (a frame rendered with one gravity and read with another
leaves a 0.03 % bias in every mass and lever arm).
"""

from __future__ import annotations

__all__ = ["GRAVITY"]

#: Standard acceleration of gravity [m/s^2] (3rd CGPM, 1901; ISO 80000-3).
GRAVITY = 9.80665

#: how far a pad may reach past the end of the surface it grasps [m] (two taxels of the
#: 1 mm pads): the placement plans within it, :meth:`tactile_grasp.sim.world.PinchWorld.place`
#: warns beyond it. A screwdriver pinched at its COG reaches 0.2 mm past the handle's
#: end; the hex key pinched at +25 mm reaches 3.5 mm onto its bend.
MAX_PAD_OVERHANG = 2e-3

#: Largest grip force per pad taken by tasks and the placement [N] (a robot hand's;
#: more is a force in mN).
MAX_GRIP = 1000.0
