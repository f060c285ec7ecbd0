"""The 3-axis tactile pad simulator.

* :mod:`.pad` — :class:`TactilePad` and its presets (``get_pad``).
* :mod:`.frame` — :class:`TactileFrame` (rows × cols × 3 forces [N]) and
  :class:`FrameTruth`.
* :mod:`.simulator` — :func:`simulate` / :class:`PadSimulator`: elastic normal contact
  on a fine grid, force directions following the object's surface, brush stick-slip
  friction under tangential load and torsion, integration over taxels.
* :mod:`.traction` — the brush stick-slip solver.
* :mod:`.faults` — noise, crosstalk, saturation, dead/shorted taxels, drift,
  temperature effects (:class:`TactileSensor`, presets ``none|default|harsh``).
* :mod:`.calibration` — calibration and temperature compensation.
* :mod:`.indenters` — analytic indenters (sphere, wedge, flat punch) for validation.
* :mod:`.recording` — frames on disk (``save_frames`` / ``load_frames``: ``.npz``
  recordings, bare ``.npy`` force arrays), read by ``tactile-grasp perceive``.
* :mod:`.plot` — heat map with shear arrows (matplotlib, imported lazily).
"""

from .calibration import Calibration, calibrate, compensation_error
from .faults import FAULT_PRESETS, FaultConfig, TactileSensor, get_faults
from .frame import FrameTruth, TactileFrame
from .pad import (
    DEFAULT_PAD,
    PAD_PRESETS,
    TactilePad,
    get_pad,
    load_pad,
    pad_names,
    register_pad,
)
from .plot import plot_frame, save_frame_png
from .simulator import DEFAULT_NORMAL_FORCE, ContactField, PadSimulator, simulate
from .traction import BrushSolution, solve_brush_traction

__all__ = [
    "TactilePad",
    "PAD_PRESETS",
    "DEFAULT_PAD",
    "get_pad",
    "load_pad",
    "pad_names",
    "register_pad",
    "TactileFrame",
    "FrameTruth",
    "simulate",
    "PadSimulator",
    "ContactField",
    "DEFAULT_NORMAL_FORCE",
    "BrushSolution",
    "solve_brush_traction",
    "FaultConfig",
    "FAULT_PRESETS",
    "get_faults",
    "TactileSensor",
    "Calibration",
    "calibrate",
    "compensation_error",
    "plot_frame",
    "save_frame_png",
]
