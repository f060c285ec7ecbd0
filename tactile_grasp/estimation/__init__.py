"""Pose estimation of a pinched tool and the running object estimate (floor 4).

* :mod:`.measure` — one frame (or the pads' frames together) ->
  :class:`ContactMeasurement` (axis line, centre of pressure, shear force and
  torsion), tare, dead-taxel filling;
* :mod:`.pose` — tilt to the horizontal (clockwise positive) and COG offset
  (lever arm = torsion / tangential gravity load) -> :class:`PoseObservation`;
* :mod:`.slip` — slip detection (friction utilisation, shear-field change);
* :mod:`.filter` — :class:`ObjectEstimate` and the Kalman filter on the static
  (tilt, offset), re-grasp shifts, outlier rejection, trust;
* :mod:`.estimator` — :class:`PinchEstimator`: frames of all pads -> estimate (pad
  frames, no hand model);
* :mod:`.hand_frame` — :class:`LeverArmEstimator`: the closed loop's estimator, from
  the pads' perceptions and poses (hand kinematics) -> :class:`GraspEstimate` in the
  hand base frame;
* :mod:`.evaluate` — the held-out evaluation behind ``tactile-grasp eval pose``.

SI units throughout; see each module for its model and assumptions.
"""

from .errors import FrameRejectedError
from .estimator import PinchEstimator, StepReport
from .filter import ObjectEstimate, ObjectFilter, Rejection
from .hand_frame import DEFAULT_GRAVITY_IN_HAND, GraspEstimate, LeverArmEstimator
from .measure import ContactMeasurement, Tare, forces_of, measure_contact, measure_contacts
from .pose import GRAVITY, PadContext, PoseObservation, observe_pad, tilt_from_axis
from .slip import SlipDetector, SlipStatus

__all__ = [
    "ContactMeasurement",
    "DEFAULT_GRAVITY_IN_HAND",
    "GraspEstimate",
    "LeverArmEstimator",
    "FrameRejectedError",
    "GRAVITY",
    "ObjectEstimate",
    "ObjectFilter",
    "PadContext",
    "PinchEstimator",
    "PoseObservation",
    "Rejection",
    "SlipDetector",
    "SlipStatus",
    "StepReport",
    "Tare",
    "forces_of",
    "measure_contact",
    "measure_contacts",
    "observe_pad",
    "tilt_from_axis",
]
