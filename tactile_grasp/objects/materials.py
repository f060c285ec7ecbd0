"""Materials of the catalogue objects (rigid against the silicone pad).

Elastic constants and densities are typical handbook values (e.g. MatWeb / ASM
handbook ranges, mid-range picks). Friction coefficients are against a smooth
silicone-rubber pad, dry: published values for silicone elastomers on hard smooth
surfaces range roughly 0.5–1.5 and depend on load and surface finish; we take
moderate values (0.5–0.7) because the pad surface is usually textured or coated.
All objects are treated as rigid by the pad model (E ≥ 1 GPa vs. pad E ≈ 0.1–1 MPa);
E and ν matter only for Hertz checks and yield (damage) limits.
"""

from __future__ import annotations

from dataclasses import dataclass

from .._checks import check_positive, check_range
from ..contact.friction import check_mu
from ..exceptions import OutOfRangeError

#: Smallest Young's modulus of a catalogue material [Pa]: the pad model takes objects
#: as rigid against its 0.1-1 MPa elastomer, so an object as soft as the pad breaks
#: that assumption, and E=2.2 (GPa typed as Pa) indented the pad 46 m deep before
#: the simulator's limit named the normal force instead
MIN_RIGID_MODULUS = 1e7

__all__ = [
    "Material",
    "CHROME_VANADIUM_STEEL",
    "S2_TOOL_STEEL",
    "ABS",
    "CELLULOSE_ACETATE",
    "POLYAMIDE_66",
    "MATERIALS",
]


@dataclass(frozen=True)
class Material:
    """Isotropic material of a rigid object.

    Attributes:
        name: readable name.
        E: Young's modulus [Pa], at least :data:`MIN_RIGID_MODULUS` (a rigid object).
        nu: Poisson's ratio [-] (0 <= ν <= 0.5; 0.5: incompressible).
        mu: Coulomb friction coefficient against the silicone pad [-], in (0, 5].
        yield_strength: tensile yield strength [Pa], or None if not relevant.
        density: mass density [kg/m³] (extension; 0 means unknown).
    """

    name: str
    E: float
    nu: float
    mu: float
    yield_strength: float | None = None
    density: float = 0.0

    def __post_init__(self):
        e = check_positive("E", self.E, "Pa")
        if e < MIN_RIGID_MODULUS:
            raise OutOfRangeError(
                "E",
                self.E,
                f"a rigid object's Young's modulus >= {MIN_RIGID_MODULUS:g} Pa (the pad "
                "model takes objects as rigid against its 0.1-1 MPa elastomer)",
                # a unit slip only where the number reads as one (5e6, a rubber in Pa,
                # was told "5e+06 GPa = 5e+15 Pa")
                (f"given in GPa? {e:g} GPa = {e * 1e9:g} Pa" if e < 1e3 else "")
                + (f"; in MPa? {e:g} MPa = {e * 1e6:g} Pa" if 10.0 <= e < 1e3 else ""),
            )
        check_range("nu", self.nu, 0.0, 0.5, inclusive=True)
        check_mu(self.mu)
        if self.yield_strength is not None:
            check_positive("yield_strength", self.yield_strength, "Pa")
        check_range("density", self.density, 0.0, 25000.0, unit="kg/m³")


#: Hex/Torx keys and screwdriver blades (DIN 1.2210-class Cr-V, hardened ~52 HRC).
CHROME_VANADIUM_STEEL = Material(
    "chrome-vanadium steel", E=210e9, nu=0.29, mu=0.6, yield_strength=1.5e9, density=7850.0
)
#: S2 shock-resisting tool steel (Torx keys), ~58 HRC.
S2_TOOL_STEEL = Material(
    "S2 tool steel", E=210e9, nu=0.29, mu=0.6, yield_strength=1.8e9, density=7850.0
)
#: Button caps and knobs (acrylonitrile butadiene styrene, moulded).
ABS = Material("ABS", E=2.2e9, nu=0.35, mu=0.5, yield_strength=40e6, density=1050.0)
#: Screwdriver handles (cellulose acetate butyrate, the classic clear handle plastic).
CELLULOSE_ACETATE = Material(
    "cellulose acetate butyrate", E=1.4e9, nu=0.39, mu=0.7, yield_strength=35e6, density=1190.0
)
#: Glass-free PA66, an alternative knob material.
POLYAMIDE_66 = Material("PA66", E=2.8e9, nu=0.39, mu=0.5, yield_strength=70e6, density=1140.0)

MATERIALS = {
    m.name: m for m in (CHROME_VANADIUM_STEEL, S2_TOOL_STEEL, ABS, CELLULOSE_ACETATE, POLYAMIDE_66)
}
