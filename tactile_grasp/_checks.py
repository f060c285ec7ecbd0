"""Argument checks shared by every package (internal).

Each check raises a specific :mod:`tactile_grasp.exceptions` error whose message names
the argument, its value and what was expected. Use them in constructors and at API
boundaries, never ``assert`` (skipped under ``python -O``).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from .exceptions import (
    InputError,
    NegativeValueError,
    NonFiniteError,
    OutOfRangeError,
    ShapeError,
    UnknownNameError,
)

__all__ = [
    "as_array",
    "as_finite_float",
    "check_positive",
    "check_grip_force",
    "check_nonnegative",
    "check_range",
    "check_name",
    "check_seed",
    "check_unit_vector",
    "check_tilt",
    "check_length",
    "check_point_within",
    "check_object_point",
    "check_patch_radius",
    "check_gravity",
    "GRAVITY_RANGE",
    "MAX_OBJECT_DISTANCE",
    "MAX_PATCH_RADIUS",
]


def _shape_text(shape: Sequence[int | None]) -> str:
    return (
        "("
        + ", ".join("N" if s is None else str(s) for s in shape)
        + ("," if len(shape) == 1 else "")
        + ")"
    )


def as_array(
    name: str,
    value: Any,
    shape: Sequence[int | None] | None = None,
    *,
    finite: bool = True,
    dtype: Any = float,
    allow_nan: bool = False,
) -> np.ndarray:
    """Convert an array-like to ``np.ndarray`` and check its shape and finiteness.

    Args:
        name: argument name used in error messages.
        value: array-like.
        shape: expected shape; ``None`` entries match any size.
        finite: reject NaN and inf.
        allow_nan: accept NaN (but not inf) even when ``finite`` is set (masked taxels).
    """
    try:  # one conversion: the input's own dtype first, then the one asked for
        raw = np.asarray(value)
        if raw.dtype.kind in "bUS" and np.dtype(dtype).kind in "fc":
            raise TypeError(raw.dtype)  # bools and text are no numbers here
        if raw.dtype.kind == "c" and np.dtype(dtype).kind != "c":
            raise TypeError(raw.dtype)  # astype would drop the imaginary part
        arr = raw.astype(dtype, copy=False)
    except (TypeError, ValueError) as exc:  # ragged, not numeric, bools or text
        raise InputError(name, value, "an array of numbers") from exc
    if shape is not None:
        if arr.ndim != len(shape) or any(
            s is not None and a != s for a, s in zip(arr.shape, shape)
        ):
            raise ShapeError(name, arr.shape, _shape_text(shape))
    if finite and arr.dtype.kind in "fc":
        bad = ~np.isfinite(arr)
        if allow_nan:
            bad &= ~np.isnan(arr)
        n_bad = int(np.count_nonzero(bad))
        if n_bad:
            n_nan = int(np.count_nonzero(np.isnan(arr[bad])))
            kind = "NaN" if n_nan == n_bad else "inf" if n_nan == 0 else "NaN or inf"
            raise NonFiniteError(name, n_bad, arr.size, kind)
    return arr


def as_finite_float(name: str, value: Any) -> float:
    """A finite Python float, or an :class:`InputError` naming ``name`` (text and bools
    are no numbers here: ``"3"`` or ``True`` passed for a force is a caller's slip)."""
    if isinstance(value, (str, bytes, bool, np.bool_)):
        raise InputError(name, value, "a number")
    try:
        out = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(name, value, "a number") from exc
    if not np.isfinite(out):
        raise NonFiniteError(name, 1, 1, "NaN" if out != out else f"{out:g}")
    return out


def check_positive(name: str, value: Any, unit: str = "") -> float:
    """A finite float > 0."""
    out = as_finite_float(name, value)
    if out <= 0.0:
        raise NegativeValueError(name, value, f"a positive number{' in ' + unit if unit else ''}")
    return out


def check_grip_force(name: str, value: Any) -> float:
    """A grip force per pad in (0, :data:`~tactile_grasp._constants.MAX_GRIP`] [N]: a
    robot hand's; more is a force in mN (planned with 1000-fold joint torques)."""
    from ._constants import MAX_GRIP

    out = check_positive(name, value, "N")
    if out > MAX_GRIP:
        raise OutOfRangeError(name, value, f"a grip force in N up to {MAX_GRIP:g}", "given in mN?")
    return out


def check_nonnegative(name: str, value: Any, unit: str = "") -> float:
    """A finite float >= 0."""
    out = as_finite_float(name, value)
    if out < 0.0:
        raise NegativeValueError(name, value, f"a number >= 0{' in ' + unit if unit else ''}")
    return out


def check_range(
    name: str, value: Any, low: float, high: float, *, inclusive: bool = True, unit: str = ""
) -> float:
    """A finite float in [low, high] (or (low, high) when ``inclusive`` is False)."""
    out = as_finite_float(name, value)
    ok = low <= out <= high if inclusive else low < out < high
    if not ok:
        br = "[]" if inclusive else "()"
        u = f" {unit}" if unit else ""
        raise OutOfRangeError(name, value, f"a number in {br[0]}{low}, {high}{br[1]}{u}")
    return out


#: largest taxel pitch a reading is taken to have [m]: tactile arrays of robot skins go
#: to about 1-2 cm; 1.25 typed for 1.25 mm gave a 56 m^2 contact
MAX_PITCH = 0.05


def check_length(
    name: str, value: Any, maximum: float, what: str, *, allow_zero: bool = False
) -> float:
    """A length [m] in (0, ``maximum``] ([0, ...] with ``allow_zero``), or an
    :class:`InputError` naming ``name``; ``what`` says what it is (a length in mm reads
    1000 times too large)."""
    out = check_nonnegative(name, value, "m") if allow_zero else check_positive(name, value, "m")
    if out > maximum:
        raise OutOfRangeError(
            name, value, f"{what} in m (at most {maximum:g} m)", "a length in mm typed as m?"
        )
    return out


def check_point_within(
    name: str, value: Any, maximum: float, of: str, shape: Sequence[int | None] | None = None
) -> np.ndarray:
    """A finite point [m] (``as_array`` with ``shape``) within ``maximum`` of the origin
    of its frame (``of`` names it), or an :class:`OutOfRangeError` naming ``name`` with
    its distance (and the point in m when it reads as given in mm)."""
    arr = as_array(name, value, shape)
    dist = float(np.linalg.norm(arr))
    if dist > maximum:
        hint = f"{dist:.3g} m from {of}"
        if 1e-3 * dist <= maximum:
            hint += f"; given in mm? {dist:g} mm = {1e-3 * dist:g} m"
        raise OutOfRangeError(
            name, arr.tolist(), f"a point in m within {maximum:g} m of {of}", hint
        )
    return arr


def check_pitch(name: str, value: Any) -> float:
    """A taxel pitch [m] in (0, ``MAX_PITCH``], or an :class:`InputError` naming ``name``."""
    return check_length(name, value, MAX_PITCH, "a taxel pitch")


#: farthest a contact point, a tool tip or the centre of gravity may lie from the
#: object frame's reference point (the COG, or the grasp surface) [m]: this package plans
#: for hand-held objects, well under a metre across; 25 typed for 25 mm put the COG 25 m
#: away (the placement's COG check and the grasp's contact and task geometry share it)
MAX_OBJECT_DISTANCE = 1.0

#: largest contact patch radius [m]: a fingertip's patch is a few mm (the 16 mm x 16 mm
#: pads of the bundled hands touch with a <= 8 mm radius, a human fingertip's pad about
#: 10 mm); 0.05 m is five times that and still catches a radius in mm (2 for 2 mm)
MAX_PATCH_RADIUS = 0.05


def check_object_point(
    name: str, value: Any, shape: Sequence[int | None] | None = None
) -> np.ndarray:
    """A point [m] within ``MAX_OBJECT_DISTANCE`` of the COG (a hand-held object):
    :func:`check_point_within`."""
    return check_point_within(name, value, MAX_OBJECT_DISTANCE, "the COG", shape)


def check_patch_radius(name: str, value: Any, *, allow_zero: bool = False) -> float:
    """A contact patch radius [m] in (0, ``MAX_PATCH_RADIUS``] ([0, ...] when
    ``allow_zero``): :func:`check_length`."""
    return check_length(
        name, value, MAX_PATCH_RADIUS, "a fingertip contact patch radius", allow_zero=allow_zero
    )


def check_tilt(
    name: str, value: Any, what: str = "a tilt of the tool axis from the horizontal"
) -> float:
    """An angle [rad] strictly inside (-pi/2, pi/2), or an :class:`OutOfRangeError`
    naming ``name`` (with the value in degrees, and a hint when it reads as degrees:
    ``tilt=20`` meant 20 deg; at +-pi/2 the axis is vertical)."""
    out = as_finite_float(name, value)
    if not abs(out) < 0.5 * np.pi:
        hint = f"{out:g} rad is {np.degrees(out):.4g} deg"
        if 0.5 * np.pi < abs(out) < 90.0:
            hint += f"; in degrees? {out:g} deg = {np.radians(out):.4g} rad"
        raise OutOfRangeError(name, value, f"{what} in (-pi/2, pi/2) rad", hint)
    return out


def check_name(name: str, value: Any, valid: Iterable[str], detail: str = "") -> str:
    """``value`` must be one of ``valid`` (names: text); the error lists them (and
    ``detail``: where else a valid value may come from). A value that is no ``str`` is
    refused as such before any comparison (an array passed where a name goes, e.g. the
    arguments of ``hand.pad_pose(name, q)`` swapped, would compare elementwise)."""
    valid = list(valid)
    if not isinstance(value, str):
        kind = f"a name (str), not {type(value).__name__}"
        raise UnknownNameError(name, value, valid, detail, kind=kind)
    if value not in valid:
        raise UnknownNameError(name, value, valid, detail)
    return value


def check_int(name: str, value: Any, minimum: int = 0, what: str = "") -> int:
    """An integer >= ``minimum`` (numpy's too; not a bool, not 2.7 truncated to 2), or
    an :class:`InputError` naming ``name``; ``what`` says what it counts."""
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not ok or value < minimum:
        raise InputError(name, value, f"an integer >= {minimum}" + (f" ({what})" if what else ""))
    return int(value)


def check_flag(name: str, value: Any) -> bool:
    """``value`` must be a bool (numpy's too; not 0/1 or a string); returns it as one."""
    if not isinstance(value, (bool, np.bool_)):
        raise InputError(name, value, "True or False")
    return bool(value)


def check_seed(name: str, value: Any, *, allow_none: bool = False) -> int | None:
    """A random seed: a non-negative integer (``None`` too when ``allow_none``).

    numpy's ``SeedSequence`` takes only non-negative integers; checking at the API
    entry names the argument instead of failing deep inside numpy. ``bool`` and floats
    (even integral ones) are rejected: a seed is an integer.
    """
    if value is None and allow_none:
        return None
    expected = "a non-negative integer" + (" or None" if allow_none else "")
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InputError(name, value, expected)
    if value < 0:
        raise NegativeValueError(name, value, expected)
    return int(value)


#: magnitudes a gravity vector [m/s^2] is taken to have: the Moon's 1.62 to three
#: times the Earth's 9.81; a unit direction (norm 1), a value in g or one in mm/s^2 is
#: refused (the planner's weight, and the lever arm read from it, scale with |g|: a
#: unit direction read a screwdriver's 20 mm COG offset as 191 mm)
GRAVITY_RANGE = (1.5, 30.0)


def check_gravity(name: str, value: Any, dims: tuple[int, ...] = (3,)) -> np.ndarray:
    """A finite gravity vector [m/s^2] of a length in ``dims`` whose norm lies in
    ``GRAVITY_RANGE``; a planar (2,) one is gravity's share in the plane (``g sin θ``
    on a tilted plane, 0 on a level one), so only its upper bound applies."""
    from ._constants import GRAVITY

    g = as_array(name, value)
    if g.ndim != 1 or g.shape[0] not in dims:
        raise ShapeError(name, g.shape, " or ".join(f"({d},)" for d in dims))
    norm = float(np.linalg.norm(g))
    lo, hi = GRAVITY_RANGE
    if g.shape[0] == 2:
        lo = 0.0
    if not lo <= norm <= hi:
        raise OutOfRangeError(
            name,
            value,
            f"a gravity vector in m/s^2 of norm in [{lo:g}, {hi:g}] ({GRAVITY:g} on Earth)",
            f"norm {norm:.4g}: a unit direction, or a value in g or mm/s^2?",
        )
    return g


def check_unit_vector(name: str, value: Any, dim: int = 3, tol: float = 1e-6) -> np.ndarray:
    """A finite vector of length ``dim`` with norm 1 within ``tol``."""
    arr = as_array(name, value, (dim,))
    norm = float(np.linalg.norm(arr))
    if abs(norm - 1.0) > tol:
        raise InputError(
            name, value, f"a unit vector (norm 1 within {tol:g})", f"norm is {norm:.6g}"
        )
    return arr
