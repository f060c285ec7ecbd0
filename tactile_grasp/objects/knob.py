"""Eccentric circular knob with detents (the paper's "eccentric circular button").

Model and assumptions:

* Geometry: a circular cylinder cap of radius R [m] and height h [m] whose rotation
  axis is parallel to the cap's axis but offset by the eccentricity e [m] (e < R).
  Object frame: x = rotation axis (origin on it, at the panel face; the cap spans
  0 <= x <= h), section plane (u, v) = (y, z). At knob angle θ [rad] the cap centre
  is at (u, v) = e·(cos θ, sin θ). The rim point in direction φ from the rotation axis
  lies at the distance ρ(φ) = e·cos(φ-θ) + sqrt(R² - e²·sin²(φ-θ)) (law of cosines),
  so the lever arm of a tangential fingertip force depends on where the rim is
  touched: fingers must turn the knob about the true axis, not the cap centre.
* Detents: n equally spaced stable positions (pitch 2π/n). The quasi-static torque
  [N·m] that must be applied about +x to hold the knob at θ is
  τ(θ) = τ_d·sin(n·θ) (detent energy U(θ) = (τ_d/n)·(1 - cos nθ), stable at
  θ = 2πk/n), plus a Coulomb bearing friction torque τ_f opposing motion.
  Values: τ_d = 0.10 N·m, n = 12 (30° pitch), τ_f = 0.02 N·m are typical of panel
  rotary switches/selector knobs (0.05–0.2 N·m detent torques in switch datasheets).
* The knob body is rigid ABS; its mass and centre of gravity follow from the cap
  volume and density (the COG is on the cap axis, i.e. off the rotation axis by e).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._checks import as_array, as_finite_float, check_length, check_nonnegative
from ..exceptions import InputError
from .materials import ABS, Material
from .prism import ExtrudedPrism
from .sections import circle_section

__all__ = ["EccentricKnob", "KnobTurn"]

RIM, BACK, FRONT = 0, 1, 2
KNOB_FACE_NAMES = {RIM: "rim", BACK: "back", FRONT: "front"}


@dataclass(frozen=True)
class KnobTurn:
    """Torque needed to turn the knob at an angle.

    Attributes:
        angle: knob angle θ [rad].
        detent_torque: τ_d·sin(nθ) [N·m].
        friction_torque: bearing friction opposing the turn [N·m] (signed).
        torque: total torque to apply about +x [N·m].
        tangential_force: force [N] at the rim contact needed for ``torque`` (``torque``
            divided by the lever arm ρ(φ)).
        lever_arm: ρ(φ) [m], rim distance from the true rotation axis at the contact.
    """

    angle: float
    detent_torque: float
    friction_torque: float
    torque: float
    tangential_force: float
    lever_arm: float


#: largest cap radius and rim height of a knob [m]: a hand pinches caps up to about
#: 10 cm across; a value in mm (15 for 15 mm) is refused
MAX_KNOB_SIZE = 0.1


@dataclass(frozen=True)
class EccentricKnob:
    """Eccentric knob (see module doc; all lengths in m, torques in N·m).

    Attributes:
        cap_radius: R [m], in (0, 0.1] (``MAX_KNOB_SIZE``).
        eccentricity: e [m], 0 <= e < R.
        height: h [m] (rim width along the axis), in (0, 0.1].
        detent_torque: τ_d [N·m].
        detents_per_rev: n [-].
        friction_torque: τ_f [N·m].
        material: cap material.
    """

    cap_radius: float = 15e-3
    eccentricity: float = 3e-3
    height: float = 15e-3
    detent_torque: float = 0.10
    detents_per_rev: int = 12
    friction_torque: float = 0.02
    material: Material = field(default=ABS)

    def __post_init__(self):
        # a knob a hand pinches: 15 typed for 15 mm is refused
        r = check_length("cap_radius", self.cap_radius, MAX_KNOB_SIZE, "a knob cap radius")
        e = check_nonnegative("eccentricity", self.eccentricity, "m")
        if e >= r:
            raise InputError("eccentricity", e, f"less than cap_radius = {r:g} m")
        check_length("height", self.height, MAX_KNOB_SIZE, "a knob rim height")
        check_nonnegative("detent_torque", self.detent_torque, "N·m")
        check_nonnegative("friction_torque", self.friction_torque, "N·m")
        if int(self.detents_per_rev) != self.detents_per_rev or self.detents_per_rev < 1:
            raise InputError("detents_per_rev", self.detents_per_rev, "a positive integer")

    @property
    def detent_pitch(self) -> float:
        """Angle between detents [rad]."""
        return 2.0 * np.pi / self.detents_per_rev

    @property
    def volume(self) -> float:
        """Cap volume πR²h [m³]."""
        return float(np.pi * self.cap_radius**2 * self.height)

    @property
    def mass(self) -> float:
        """Cap mass [kg] = density × volume."""
        return self.material.density * self.volume

    def cog_in_object(self, angle: float = 0.0) -> np.ndarray:
        """(3,) centre of gravity [m] at knob angle ``angle`` [rad] (the cap centre)."""
        a = as_finite_float("angle", angle)
        e = self.eccentricity
        return np.array([0.5 * self.height, e * np.cos(a), e * np.sin(a)])

    def shape_at(self, angle: float = 0.0, n: int = 720) -> ExtrudedPrism:
        """Prism of the cap at knob angle ``angle`` [rad] (faces rim/back/front)."""
        a = as_finite_float("angle", angle)
        e = self.eccentricity
        sec = circle_section(self.cap_radius, n=n, face_id=RIM).transformed(
            shift=(e * np.cos(a), e * np.sin(a))
        )
        return ExtrudedPrism(sec, 0.0, self.height, (BACK, FRONT), KNOB_FACE_NAMES)

    def rim_radius(self, direction, angle: float = 0.0) -> np.ndarray:
        """ρ(φ) [m]: rim distance from the rotation axis along direction φ [rad]."""
        phi = as_array("direction", direction)
        a = as_finite_float("angle", angle)
        e, r = self.eccentricity, self.cap_radius
        rel = phi - a
        return e * np.cos(rel) + np.sqrt(r * r - (e * np.sin(rel)) ** 2)

    def torque_at(self, angle) -> np.ndarray:
        """Detent holding torque τ_d·sin(nθ) [N·m] at knob angle(s) ``angle`` [rad]."""
        a = as_array("angle", angle)
        return self.detent_torque * np.sin(self.detents_per_rev * a)

    def detent_energy(self, angle) -> np.ndarray:
        """U(θ) = (τ_d/n)(1 - cos nθ) [J]; dU/dθ = torque_at(θ)."""
        a = as_array("angle", angle)
        n = self.detents_per_rev
        return self.detent_torque / n * (1.0 - np.cos(n * a))

    def nearest_detent(self, angle: float) -> float:
        """The stable detent angle [rad] closest to ``angle`` [rad]."""
        a = as_finite_float("angle", angle)
        p = self.detent_pitch
        return float(np.round(a / p) * p)

    def turn(self, angle: float, direction: int, contact_direction: float) -> KnobTurn:
        """Torque and rim force to keep turning at ``angle`` [rad].

        Args:
            angle: knob angle θ [rad].
            direction: +1 (increasing θ) or -1.
            contact_direction: φ [rad], where the finger touches the rim (direction from
                the rotation axis in the section plane).
        """
        a = as_finite_float("angle", angle)
        if direction not in (1, -1):
            raise InputError("direction", direction, "+1 or -1")
        tau_d = float(self.torque_at(a))
        tau_f = direction * self.friction_torque
        lever = float(self.rim_radius(as_finite_float("contact_direction", contact_direction), a))
        total = tau_d + tau_f
        return KnobTurn(a, tau_d, tau_f, total, total / lever, lever)

    @property
    def max_turning_torque(self) -> float:
        """Largest torque [N·m] needed over a revolution: τ_d + τ_f."""
        return self.detent_torque + self.friction_torque
