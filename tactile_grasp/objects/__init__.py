"""Object catalogue: rigid shapes with per-face ids, buttons, knob (floor 1).

The tactile pad simulator asks a :class:`Shape` for the object's surface over pad-plane
points (``surface_below``); the catalogue (:func:`get_object`, :data:`OBJECT_NAMES`)
holds the paper's power-system objects with masses, centres of gravity, materials and
the contact surfaces a dataset sweep presses (``pose_on_pad``). ``button`` models the
micro-switch mechanics (paper Eq. 4, F = P·A) and the button panel; ``knob`` the
eccentric detent knob. SI units throughout.
"""

from .button import Button, ButtonPanel, ButtonPress, MicroSwitch, PanelResponse, SwitchState
from .cap import ButtonCap
from .catalogue import (
    KINDS,
    OBJECT_NAMES,
    SWEEP_STEP,
    CatalogueObject,
    ContactSurface,
    catalogue,
    get_object,
    make_knob,
)
from .knob import EccentricKnob, KnobTurn
from .materials import MATERIALS, Material
from .outlines import CircleOutline, Outline, RoundedPolygonOutline, irregular_outline
from .prism import ExtrudedPrism
from .sections import CrossSection
from .shapes import (
    CompositeShape,
    Shape,
    SurfaceSample,
    TransformedShape,
    homogeneous,
    rotation_x,
    rotation_y,
    rotation_z,
)

__all__ = [
    "Button",
    "ButtonCap",
    "ButtonPanel",
    "ButtonPress",
    "CatalogueObject",
    "CircleOutline",
    "CompositeShape",
    "ContactSurface",
    "CrossSection",
    "EccentricKnob",
    "ExtrudedPrism",
    "KINDS",
    "KnobTurn",
    "MATERIALS",
    "Material",
    "MicroSwitch",
    "OBJECT_NAMES",
    "Outline",
    "PanelResponse",
    "RoundedPolygonOutline",
    "SWEEP_STEP",
    "Shape",
    "SurfaceSample",
    "SwitchState",
    "TransformedShape",
    "catalogue",
    "get_object",
    "homogeneous",
    "irregular_outline",
    "make_knob",
    "rotation_x",
    "rotation_y",
    "rotation_z",
]
