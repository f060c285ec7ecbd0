"""Error tree of tactile_grasp.

Every error the package raises on purpose derives from :class:`TactileGraspError`.
Subclasses carry the data needed to debug (the argument name, the offending value,
what was expected, the valid names) as attributes, and their messages say all three.
Backend exceptions (qhull, OSQP, IPOPT, h5py, torch) are never leaked: they are
caught and re-raised as one of these with ``raise ... from exc``.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

__all__ = [
    "TactileGraspError",
    "InputError",
    "ShapeError",
    "NonFiniteError",
    "NegativeValueError",
    "OutOfRangeError",
    "UnknownNameError",
    "ConfigurationError",
    "SolverError",
    "InfeasibleError",
    "DataError",
    "CorruptShardError",
    "CheckpointError",
    "OptionalDependencyError",
]


def _short(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class TactileGraspError(Exception):
    """Base class of every error raised by tactile_grasp."""


class InputError(TactileGraspError, ValueError):
    """A bad argument: names the argument, its value and what was expected."""

    def __init__(self, argument: str, value: Any, expected: str, detail: str = ""):
        self.argument = argument
        self.value = value
        self.expected = expected
        self.detail = detail
        msg = f"{argument}={_short(value)}: expected {expected}"
        if detail:
            msg += f" ({detail})"
        super().__init__(msg)


class ShapeError(InputError):
    """An array argument has the wrong shape."""

    def __init__(self, argument: str, shape: tuple, expected: str):
        self.shape = tuple(shape)
        super().__init__(argument, f"<array of shape {self.shape}>", f"shape {expected}")


class NonFiniteError(InputError):
    """An argument holds NaN or inf where finite numbers are required."""

    def __init__(self, argument: str, count: int, total: int, kind: str = "NaN or inf"):
        self.count = count
        self.total = total
        self.kind = kind
        super().__init__(
            argument,
            f"<{count} of {total} values {kind}>" if total != 1 else f"<{kind}>",
            "finite numbers" if total != 1 else "a finite number",
        )


class NegativeValueError(InputError):
    """A load, length, mass or similar quantity is negative (or not positive)."""


class OutOfRangeError(InputError):
    """A number lies outside its admissible interval."""


class UnknownNameError(InputError, KeyError):
    """An unknown object, preset, hand, solver, ... name; lists the valid ones (and
    ``detail``, when given: where else a valid value may come from). ``kind`` says what
    the value must be before the list (``"a name (str)"`` for a value that is no text:
    an array passed where a pad name goes)."""

    def __init__(
        self, argument: str, value: Any, valid: Iterable[str], detail: str = "", *, kind: str = ""
    ):
        self.valid = sorted(valid)
        expected = (
            "one of " + ", ".join(self.valid) if self.valid else "a known name (none is available)"
        )
        if kind:
            expected = f"{kind}, {expected}"
        super().__init__(argument, value, expected, detail)

    def __str__(self) -> str:  # KeyError would quote the message otherwise
        return self.args[0]


class ConfigurationError(TactileGraspError):
    """An inconsistent combination of otherwise valid settings or files."""


class SolverError(TactileGraspError):
    """A numerical solver failed; ``solver`` names it, ``info`` holds its status."""

    def __init__(self, message: str, solver: str = "", info: Any = None):
        self.solver = solver
        self.info = info
        super().__init__(message)


class InfeasibleError(SolverError):
    """A problem has no solution; ``reason`` names the binding constraint."""

    def __init__(self, message: str, reason: str = "", solver: str = "", info: Any = None):
        self.reason = reason
        super().__init__(message, solver=solver, info=info)


class DataError(TactileGraspError):
    """A data set, file or record is missing or inconsistent."""


class CorruptShardError(DataError):
    """A dataset shard is truncated or corrupt; ``path`` names it."""

    def __init__(self, path: Any, reason: str):
        self.path = path
        self.reason = reason
        super().__init__(f"corrupt shard {path}: {reason}")


class CheckpointError(DataError):
    """A model checkpoint does not match the pad, classes or architecture asked for."""


class OptionalDependencyError(TactileGraspError, ImportError):
    """An optional extra is needed; the message says which to install."""

    def __init__(self, feature: str, package: str, extra: str | None = None):
        self.feature = feature
        self.package = package
        self.extra = extra
        how = f"pip install 'tactile_grasp[{extra}]'" if extra else f"pip install {package}"
        super().__init__(f"{feature} needs the package '{package}': install it with `{how}`")
