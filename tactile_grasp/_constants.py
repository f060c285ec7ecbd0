"""Physical constants shared by the package (SI units).

One value for every model, so that the simulators, the estimators and the planner
agree to the last digit (a frame rendered with one gravity and read with another
leaves a 0.03 % bias in every mass and lever arm).
"""

from __future__ import annotations

__all__ = ["GRAVITY"]

#: Standard acceleration of gravity [m/s^2] (3rd CGPM, 1901; ISO 80000-3).
GRAVITY = 9.80665
