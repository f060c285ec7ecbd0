"""Errors specific to the hand package.

Both derive from the project's error tree (:mod:`tactile_grasp.exceptions`):

- :class:`TorqueLimitError` (an :class:`~tactile_grasp.exceptions.InputError`): the
  contact forces asked of the hand would need a joint torque (or, for a prismatic
  joint, a force) beyond that joint's limit. It names the joint.
- :class:`HandFileError` (a :class:`~tactile_grasp.exceptions.ConfigurationError`): a
  hand description (URDF or pad file) is missing, unreadable or inconsistent.
"""

from __future__ import annotations

from ..exceptions import ConfigurationError, InputError

__all__ = ["TorqueLimitError", "HandFileError"]


class TorqueLimitError(InputError):
    """A joint would exceed its effort limit.

    Attributes:
        joint: name of the joint with the largest |torque| / limit ratio.
        torque: the torque it would need [N m] (force [N] for a prismatic joint).
        limit: its limit, same unit.
        torques: all joint torques [N m or N], shape (nv,).
    """

    def __init__(
        self,
        joint: str,
        torque: float,
        limit: float,
        torques=None,
        *,
        argument: str = "tau",
        prismatic: bool | None = None,
    ):
        self.joint = joint
        self.torque = float(torque)
        self.limit = float(limit)
        self.torques = torques
        unit = (
            "N m, or N for a prismatic joint"
            if prismatic is None
            else ("N" if prismatic else "N m")
        )
        super().__init__(
            argument,
            f"<joint {joint!r} needs {self.torque:.4g}>",
            f"|{'force' if prismatic else 'torque'}| <= {self.limit:.4g} {unit} at joint {joint!r}",
            f"{abs(self.torque) / self.limit:.3g} x its limit" if self.limit > 0 else "",
        )


class HandFileError(ConfigurationError):
    """A URDF or pad placement file is missing, unreadable or inconsistent.

    Attributes:
        path: the file concerned (may be ``None`` for an in-memory description).
        reason: what is wrong with it.
    """

    def __init__(self, path, reason: str):
        self.path = path
        self.reason = reason
        super().__init__(f"hand file {path}: {reason}")
