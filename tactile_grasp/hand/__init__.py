"""The hand: Pinocchio models with tactile fingertip pads.

``Hand.load("allegro_right")`` / ``Hand.load("pinch_gripper")`` /
``Hand.load("my.pads.json")`` / ``Hand.from_urdf(path, pads=...)``; forward kinematics (``pad_poses``), Jacobians, joint
and torque limits, the static torque map τ = Σ Jᵢᵀ wᵢ, inverse kinematics
(``solve_ik``) and casadi kinematics (``symbolic``). Frames: every pose, Jacobian and
force is in the hand base frame (the URDF root link). Units: m, rad, N, N m.
"""

from .errors import HandFileError, TorqueLimitError
from .ik import IKResult, IKTarget, solve_ik
from .model import Hand, PadKinematics, Pose
from .pads import PadMount, available_hands

__all__ = [
    "Hand",
    "Pose",
    "PadKinematics",
    "PadMount",
    "available_hands",
    "IKTarget",
    "IKResult",
    "solve_ik",
    "SymbolicKinematics",
    "TorqueLimitError",
    "HandFileError",
]


def __getattr__(name: str):
    # casadi is imported only when the symbolic kinematics are asked for
    if name == "SymbolicKinematics":
        from .symbolic import SymbolicKinematics

        return SymbolicKinematics
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
