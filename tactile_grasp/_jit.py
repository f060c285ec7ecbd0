"""Small numba helpers shared by the compiled per-frame passes (perception, estimation).

Compiled with ``cache=True, error_model="numpy"`` like the kernels that call them
(CONTRIBUTING.md, compiled hot paths).
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["FOLD_TOL", "fold_end", "fold_line"]

#: Line angles within this of -pi/2 [rad] fold to +pi/2: above the round-off of the
#: angle arithmetic (moments, atan2), which reaches ~6e-14.
FOLD_TOL = 1e-12
_HALF_PI = 0.5 * math.pi


@njit(cache=True, error_model="numpy")
def fold_end(t):
    """A line angle ``t`` in ``[-pi/2, pi/2]`` [rad] with ``-pi/2`` (to ``FOLD_TOL``)
    turned into ``pi/2``: the result is in ``(-pi/2, pi/2]``."""
    return _HALF_PI if t <= -_HALF_PI + FOLD_TOL else t


@njit(cache=True, error_model="numpy")
def fold_line(angle):
    """Any angle [rad] as a line angle in ``(-pi/2, pi/2]`` (a line is the same line
    turned by pi)."""
    return fold_end((angle + _HALF_PI) % math.pi - _HALF_PI)
