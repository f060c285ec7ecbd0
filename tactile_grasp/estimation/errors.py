"""Errors of the estimation package.

:class:`FrameRejectedError` is raised by :func:`~tactile_grasp.estimation.measure.measure_contact`
when a frame carries no usable contact (dropped, mostly NaN, no load); the recursive
filter catches it and records the reason instead of fusing the frame.
"""

from __future__ import annotations

from ..exceptions import DataError

__all__ = ["FrameRejectedError"]


class FrameRejectedError(DataError):
    """A tactile frame cannot be used; ``reason`` says why (short, human readable)."""

    def __init__(self, reason: str):
        self.reason = reason
        super().__init__(f"frame rejected: {reason}")
