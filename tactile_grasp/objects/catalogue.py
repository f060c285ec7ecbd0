"""The power-system object catalogue of the reference paper.

Objects (names used everywhere): ``button_rect`` (4 × 6 mm cap), ``button_round``
(r = 4 mm cap), ``button_irregular`` (300 mm² rounded pentagon cap) — paper Fig. 1;
``screwdriver`` (large screwdriver, fluted handle), ``hex_key`` (5 mm Allen key),
``star_key`` (T30 Torx key) — paper Figs. 5, 14, 16; ``knob_eccentric`` (eccentric
circular knob) — paper Fig. 14(c). All objects are rigid.

Object frames: tools and the knob have their principal axis along object +x through
the object origin; buttons have the cap's top face in the plane z = 0 with outward
normal +z, origin at the cap centre.

``pose_on_pad`` conventions (pad frame: z = pad outward normal, towards the object;
the object lies above the pad):

* tools and knob: rotation ``Rz(angle)·Rx(roll)``: the principal axis lies in the pad
  plane at ``angle`` [rad] from pad x; ``roll`` [rad] turns the object about its own
  axis (roll 0: object -z faces the pad: hex key flat, Torx lobe tip, handle land). The
  pad centre lies at signed distance ``offset`` [m] along the axis from the COG's
  projection on the axis, and the object is shifted by ``lateral`` [m] along
  ``Rz(angle)·ŷ`` across the axis (the pad centre is then at -lateral across).
* buttons: rotation ``Rz(angle)·Rx(π)`` (top face towards the pad); the cap centre is
  at ``offset·(cos angle, sin angle) + lateral·(-sin angle, cos angle)`` [m] in the pad
  plane. ``roll`` is ignored.
* the object is then lifted so that its lowest point is at pad z = 0 exactly (just
  touching); with ``pad_size`` only the part over the pad rectangle counts (needed
  e.g. to press the screwdriver shaft, which lies higher than the handle).

Masses follow from density × volume per part (documented per object).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._checks import (
    as_array,
    as_finite_float,
    check_name,
    check_positive,
    check_range,
    check_unit_vector,
)
from ..exceptions import InputError
from .cap import ButtonCap
from .knob import RIM, EccentricKnob
from .materials import (
    ABS,
    CELLULOSE_ACETATE,
    CHROME_VANADIUM_STEEL,
    S2_TOOL_STEEL,
    Material,
)
from .outlines import CircleOutline, Outline, irregular_outline, rectangle_outline
from .prism import ExtrudedPrism
from .sections import CrossSection, circle_section, fluted_section, hex_section, torx_section
from .shapes import (
    CompositeShape,
    Shape,
    TransformedShape,
    homogeneous,
    rotation_x,
    rotation_y,
    rotation_z,
)

__all__ = [
    "ContactSurface",
    "CatalogueObject",
    "OBJECT_NAMES",
    "KINDS",
    "SWEEP_STEP",
    "get_object",
    "catalogue",
    "make_button",
    "make_screwdriver",
    "make_l_key",
    "make_knob",
]

KINDS = ("button", "tool", "knob")
#: the paper's sweep step along an object's surface [m]
SWEEP_STEP = 2e-3
_EPS = 1e-9


@dataclass(frozen=True)
class ContactSurface:
    """A surface of an object a pad can press, and its sweep.

    Attributes:
        name: e.g. ``"long_arm_flat"``.
        face_ids: the face ids belonging to this surface.
        sweep_range: (lo, hi) [m] of ``pose_on_pad``'s ``offset`` along the surface;
            ``np.arange(lo, hi, 0.002)`` gives the paper's 2 mm sweep (``hi`` is set a
            hair above the last wanted offset so that it is included).
        roll: ``pose_on_pad`` roll [rad] that presses this surface.
        kind: ``"flat"``, ``"edge"``, ``"curved"``, ``"lobe"``, ``"top"`` or ``"rim"``.
        needs_pad_size: True if pressing it requires ``pose_on_pad(pad_size=...)``
            (another part of the object lies lower than this surface).
    """

    name: str
    face_ids: tuple[int, ...]
    sweep_range: tuple[float, float]
    roll: float
    kind: str
    needs_pad_size: bool = False

    def offsets(self, step: float = SWEEP_STEP) -> np.ndarray:
        """Sweep offsets [m]: ``np.arange(lo, hi, step)``."""
        return np.arange(self.sweep_range[0], self.sweep_range[1], check_positive("step", step))


@dataclass(frozen=True, eq=False)
class CatalogueObject:
    """A rigid catalogue object.

    Attributes:
        name: catalogue name.
        kind: ``"button"``, ``"tool"`` or ``"knob"``.
        shape: geometry with per-face ids.
        mass: [kg].
        cog_in_object: (3,) centre of gravity [m], object frame.
        principal_axis_in_object: (3,) unit; tools/knob: +x (long/rotation axis);
            buttons: the cap's long plan axis.
        principal_length: [m]; tools: length along the axis (overall); knob: rim
            width; buttons: plan extent along the principal axis.
        material: (dominant) material; the pad touches it.
        description: dimensions and sources.
        contact_surfaces: surfaces a pad can press (first = default).
        parts_mass: per-part masses [kg] (name -> mass), extension.
    """

    name: str
    kind: str
    shape: Shape
    mass: float
    cog_in_object: np.ndarray
    principal_axis_in_object: np.ndarray
    principal_length: float
    material: Material
    description: str
    contact_surfaces: tuple[ContactSurface, ...]
    parts_mass: dict = field(default_factory=dict)

    def __post_init__(self):
        check_name("kind", self.kind, KINDS)
        check_positive("mass", self.mass, "kg")
        cog = np.array(as_array("cog_in_object", self.cog_in_object, (3,)))
        axis = np.array(
            check_unit_vector("principal_axis_in_object", self.principal_axis_in_object)
        )
        cog.setflags(write=False)  # shared, cached objects: keep them immutable
        axis.setflags(write=False)
        object.__setattr__(self, "cog_in_object", cog)
        object.__setattr__(self, "principal_axis_in_object", axis)
        check_positive("principal_length", self.principal_length, "m")
        if not self.contact_surfaces:
            raise InputError("contact_surfaces", self.contact_surfaces, "at least one surface")

    @property
    def face_names(self) -> dict[int, str]:
        """Face id -> name of the shape."""
        return self.shape.face_names

    def contact_surface(self, surface: str | None = None) -> ContactSurface:
        """The named contact surface (default: the first)."""
        if surface is None:
            return self.contact_surfaces[0]
        names = [c.name for c in self.contact_surfaces]
        check_name("surface", surface, names)
        return self.contact_surfaces[names.index(surface)]

    def pose_on_pad(
        self,
        surface: str | None = None,
        offset: float = 0.0,
        angle: float = 0.0,
        roll: float | None = None,
        lateral: float = 0.0,
        *,
        pad_size: tuple[float, float] | None = None,
    ) -> np.ndarray:
        """4x4 ``transform_object_to_pad`` placing the object just touching the pad.

        Args:
            surface: contact surface name (sets the default roll); None = the first.
            offset: [m] tools/knob: pad centre's signed distance along the principal
                axis from the COG; buttons: cap centre offset along ``angle``.
            angle: [rad] in-plane angle of the principal axis (buttons: cap rotation).
            roll: [rad] rotation about the object's own axis; None = the surface's.
            lateral: [m] shift of the object across the axis (buttons: of the cap).
            pad_size: (width along pad x, length along pad y) [m]; if given, only
                the object's surface over this pad rectangle decides the lift.

        Returns:
            (4, 4) homogeneous transform (object -> pad) [m].
        """
        cs = self.contact_surface(surface)
        off = as_finite_float("offset", offset)
        ang = as_finite_float("angle", angle)
        lat = as_finite_float("lateral", lateral)
        rl = cs.roll if roll is None else as_finite_float("roll", roll)
        # no pad reaches the object from beyond its length + 50 mm of the COG (a cap:
        # 100 mm); such an offset was given in mm (simulate checks the pad's own
        # ranges, tactile_grasp.sensor.simulator.pose_ranges)
        reach = 0.1 if self.kind == "button" else float(self.principal_length) + 0.05
        for name, v in (("offset", off), ("lateral", lat)):
            if not abs(v) <= reach:
                raise InputError(
                    name, v, f"a shift of at most {reach:g} m (the pad over {self.name}; in m)"
                )
        along = np.array([np.cos(ang), np.sin(ang), 0.0])
        across = np.array([-np.sin(ang), np.cos(ang), 0.0])
        if self.kind == "button":
            rot = rotation_z(ang) @ rotation_x(np.pi)
            t = off * along + lat * across
        else:
            rot = rotation_z(ang) @ rotation_x(rl)
            ax = self.principal_axis_in_object
            ref = (float(self.cog_in_object @ ax) + off) * ax
            t = -(rot @ ref) + lat * across
            t[2] = 0.0
        tf = homogeneous(rot, t)
        if pad_size is None:
            z0 = self.shape.lowest_z(tf)
        else:
            size = as_array("pad_size", pad_size, (2,))
            if np.any(size <= 0.0):
                raise InputError("pad_size", pad_size, "positive (width, length) in m")
            gx = np.linspace(-0.5 * size[0], 0.5 * size[0], 161)
            gy = np.linspace(-0.5 * size[1], 0.5 * size[1], 161)
            xx, yy = np.meshgrid(gx, gy)
            h = self.shape.surface_below(xx, yy, tf).height
            if not np.any(np.isfinite(h)):
                raise InputError("offset", off, "a placement with part of the object over the pad")
            z0 = float(np.min(h))
        tf[2, 3] -= z0
        return tf


# ----------------------------------------------------------------------------- buttons

_BUTTON_FILLET = 0.4e-3  # [m] top-edge fillet of moulded caps (0.3–0.5 mm typical)
_BUTTON_HEIGHT = 3.0e-3  # [m] cap height above its base


def make_button(name: str, outline: Outline, description: str, long_axis) -> CatalogueObject:
    """A button catalogue object: ABS cap over ``outline`` [m] (fillet 0.4 mm, 3 mm tall).

    ``long_axis`` (3,) is the cap's long plan axis (object frame, z = 0).
    """
    cap = ButtonCap(outline, _BUTTON_FILLET, _BUTTON_HEIGHT, face_base=0)
    ax = np.asarray(long_axis, dtype=float)
    b, _ = outline.boundary(1024)
    proj = b @ ax[:2]
    length = float(proj.max() - proj.min())
    # sweep of the cap centre across the pad along the pad x axis (angle 0)
    half_x = float(max(-b[:, 0].min(), b[:, 0].max()))
    steps = np.floor(half_x / SWEEP_STEP)
    top = ContactSurface(
        "top", (0, 1), (-steps * SWEEP_STEP, steps * SWEEP_STEP + _EPS), 0.0, "top"
    )
    mass = ABS.density * cap.volume()
    return CatalogueObject(
        name=name,
        kind="button",
        shape=cap,
        mass=mass,
        cog_in_object=cap.centroid(),
        principal_axis_in_object=ax,
        principal_length=length,
        material=ABS,
        description=description,
        contact_surfaces=(top,),
        parts_mass={"cap": mass},
    )


def _button_rect() -> CatalogueObject:
    return make_button(
        "button_rect",
        rectangle_outline(4e-3, 6e-3),
        "Rectangular push-button cap 4 mm (x) × 6 mm (y), paper Fig. 1; ABS, 3 mm tall, "
        "0.4 mm top fillet; cap area 24 mm².",
        (0.0, 1.0, 0.0),
    )


def _button_round() -> CatalogueObject:
    return make_button(
        "button_round",
        CircleOutline(4e-3),
        "Round push-button cap r = 4 mm, paper Fig. 1; ABS, 3 mm tall, 0.4 mm top fillet; "
        "cap area 50.27 mm².",
        (1.0, 0.0, 0.0),
    )


def _button_irregular() -> CatalogueObject:
    outline = irregular_outline(300e-6, 2.0e-3)
    b, _ = outline.boundary(1024)
    # long axis: direction of the largest extent (diameter of the boundary points)
    d = b[:, None, :] - b[None, ::8, :]
    i, j = np.unravel_index(np.argmax(np.einsum("ijk,ijk->ij", d, d)), d.shape[:2])
    v = d[i, j] / np.linalg.norm(d[i, j])
    return make_button(
        "button_irregular",
        outline,
        "Irregular push-button cap of 300 mm² (paper Fig. 1): an asymmetric convex "
        "pentagon with 2 mm plan-corner rounding, scaled to exactly 300 mm²; ABS, 3 mm "
        "tall, 0.4 mm top fillet.",
        (v[0], v[1], 0.0),
    )


# ----------------------------------------------------------------------------- tools


def _sweep(x_lo: float, x_hi: float, cog_x: float) -> tuple[float, float]:
    """Offsets (relative to the COG) covering [x_lo, x_hi] [m] in 2 mm steps."""
    n = np.floor((x_hi - x_lo) / SWEEP_STEP + 1e-9)
    lo = x_lo - cog_x
    return (float(lo), float(lo + n * SWEEP_STEP + _EPS))


def make_screwdriver(
    handle_diameter: float = 32e-3,
    handle_length: float = 105e-3,
    flute_depth: float = 1.2e-3,
    shaft_diameter: float = 7e-3,
    shaft_length: float = 150e-3,
) -> CatalogueObject:
    """Large screwdriver: fluted CAB handle (6 flutes) + round Cr-V steel shaft [m].

    Object frame: x from the handle butt (x = 0) to the shaft tip; the handle spans
    [0, handle_length], the shaft [handle_length, handle_length + shaft_length]. Both
    solid (real handles are solid moulded CAB; a bolster/ferrule and the blade tip are
    not modelled). Mass = 1190 kg/m³ × handle volume + 7850 kg/m³ × shaft volume.
    Faces: lands 0–5, flutes 6–11, handle butt 12, handle front 13, shaft side 20,
    shaft back 21 (hidden), shaft tip 22.
    """
    # a hand tool's sizes, in m (32 for a 32 mm handle made a 100 t screwdriver)
    rh = 0.5 * check_range("handle_diameter", handle_diameter, 0.0, 1.0, inclusive=False, unit="m")
    lh = check_range("handle_length", handle_length, 0.0, 1.0, inclusive=False, unit="m")
    rs = 0.5 * check_range("shaft_diameter", shaft_diameter, 0.0, 1.0, inclusive=False, unit="m")
    ls = check_range("shaft_length", shaft_length, 0.0, 1.0, inclusive=False, unit="m")
    names = {k: f"handle_land_{k}" for k in range(6)}
    names.update({6 + k: f"handle_flute_{k}" for k in range(6)})
    names.update({12: "handle_butt", 13: "handle_front"})
    handle = ExtrudedPrism(fluted_section(rh, flute_depth, 6, 480, 0), 0.0, lh, (12, 13), names)
    shaft = ExtrudedPrism(
        circle_section(rs, 360, 20),
        lh,
        lh + ls,
        (21, 22),
        {20: "shaft", 21: "shaft_back", 22: "shaft_tip"},
    )
    m_h = CELLULOSE_ACETATE.density * handle.volume()
    m_s = CHROME_VANADIUM_STEEL.density * shaft.volume()
    cog = (m_h * handle.centroid() + m_s * shaft.centroid()) / (m_h + m_s)
    handle_faces = tuple(range(12))
    surfaces = (
        ContactSurface("handle_land", handle_faces, _sweep(2e-3, lh - 2e-3, cog[0]), 0.0, "curved"),
        ContactSurface(
            "handle_flute", handle_faces, _sweep(2e-3, lh - 2e-3, cog[0]), np.pi / 6, "curved"
        ),
        ContactSurface(
            # starts 10 mm past the handle so that a pad up to 16 mm long misses it
            "shaft",
            (20,),
            _sweep(lh + 10e-3, lh + ls - 2e-3, cog[0]),
            0.0,
            "curved",
            True,
        ),
    )
    return CatalogueObject(
        name="screwdriver",
        kind="tool",
        shape=CompositeShape([handle, shaft]),
        mass=m_h + m_s,
        cog_in_object=cog,
        principal_axis_in_object=np.array([1.0, 0.0, 0.0]),
        principal_length=lh + ls,
        material=CELLULOSE_ACETATE,
        description=(
            f"Large screwdriver: fluted handle Ø{2e3 * rh:.0f} mm × {1e3 * lh:.0f} mm "
            f"(6 flutes, {1e3 * flute_depth:.1f} mm deep, cellulose acetate butyrate "
            f"1190 kg/m³), shaft Ø{2e3 * rs:.0f} mm × {1e3 * ls:.0f} mm (Cr-V steel "
            f"7850 kg/m³); mass {1e3 * (m_h + m_s):.0f} g, COG {1e3 * cog[0]:.1f} mm from "
            "the butt on the axis."
        ),
        contact_surfaces=surfaces,
        parts_mass={"handle": m_h, "shaft": m_s},
    )


def make_l_key(
    name: str,
    section_fn,
    long_arm: float,
    short_arm: float,
    width: float,
    material: Material,
    description: str,
    surfaces: tuple[tuple[str, float, str], ...],
) -> CatalogueObject:
    """An L-shaped key of a prismatic section [m].

    Args:
        name: catalogue name.
        section_fn: face_base -> CrossSection (the arm profile, a face or lobe at -v).
        long_arm: l1 [m], overall length of the long arm along x (x from 0 to l1).
        short_arm: l2 [m], overall length of the short arm, along +z (up at roll 0).
        width: across-flats / profile width [m] (the short arm starts on top of the
            long arm, at z = width/2, and sits at x in [l1 - width, l1]).
        material: steel grade.
        description: text.
        surfaces: (name, roll [rad], kind) of the long-arm contact surfaces.

    Faces: long arm section ids 0..11, caps 12 (x = 0 end), 13 (bend end); short arm
    section ids 20..31, caps 32 (bottom, hidden), 33 (tip). Mass = density × volume.
    """
    sec_long = section_fn(0)
    names = {k: f"long_arm_{k}" for k in np.unique(sec_long.edge_faces).tolist()}
    names.update({12: "long_arm_end", 13: "bend"})
    long = ExtrudedPrism(sec_long, 0.0, long_arm, (12, 13), names)
    sec_short = section_fn(20)
    snames = {k: f"short_arm_{k - 20}" for k in np.unique(sec_short.edge_faces).tolist()}
    snames.update({32: "short_arm_base", 33: "short_arm_tip"})
    short_part = ExtrudedPrism(sec_short, 0.5 * width, short_arm - 0.5 * width, (32, 33), snames)
    place = homogeneous(rotation_y(-0.5 * np.pi), [long_arm - 0.5 * width, 0.0, 0.0])
    short = TransformedShape(short_part, place)
    rho = material.density
    m_l, m_s = rho * long.volume(), rho * short.volume()
    cog = (m_l * long.centroid() + m_s * short.centroid()) / (m_l + m_s)
    long_faces = tuple(int(k) for k in np.unique(sec_long.edge_faces))
    sweep = _sweep(2e-3, long_arm - width - 2e-3, cog[0])
    cs = tuple(ContactSurface(n, long_faces, sweep, r, k) for n, r, k in surfaces)
    return CatalogueObject(
        name=name,
        kind="tool",
        shape=CompositeShape([long, short]),
        mass=m_l + m_s,
        cog_in_object=cog,
        principal_axis_in_object=np.array([1.0, 0.0, 0.0]),
        principal_length=long_arm,
        material=material,
        description=description + f" Mass {1e3 * (m_l + m_s):.1f} g.",
        contact_surfaces=cs,
        parts_mass={"long_arm": m_l, "short_arm": m_s},
    )


def _hex_key() -> CatalogueObject:
    s, rc = 5e-3, 0.3e-3

    def sec(base: int) -> CrossSection:
        return hex_section(s, rc, 12, base)

    return make_l_key(
        "hex_key",
        sec,
        90e-3,
        25e-3,
        s,
        CHROME_VANADIUM_STEEL,
        "Hex (Allen) L-key, 5 mm across flats (ISO 2936 size 5; corners rounded 0.3 mm "
        "giving ~5.68 mm across corners), long arm 90 mm, short arm 25 mm (typical "
        "ISO 2936 normal-series lengths), Cr-V steel 7850 kg/m³. Faces 0–5 flats "
        "(flat k normal at -90°+60°k in the section), 6–11 rounded corners. Roll 0 "
        "presses flat 0, roll 30° presses a corner (edge).",
        (("long_arm_flat", 0.0, "flat"), ("long_arm_edge", np.pi / 6, "edge")),
    )


def _star_key() -> CatalogueObject:
    def sec(base: int) -> CrossSection:
        return torx_section(5.50e-3, 3.95e-3, 360, base)

    return make_l_key(
        "star_key",
        sec,
        90e-3,
        25e-3,
        5.5e-3,
        S2_TOOL_STEEL,
        "Torx (hexalobular) L-key T30: A = 5.50 mm across lobes, B = 3.95 mm across "
        "valleys (ISO 10664 T30), six rounded lobes; same arm lengths as the hex key "
        "(90 mm × 25 mm) so that only the section tells them apart; S2 steel "
        "7850 kg/m³. Faces 0–5 lobes, 6–11 valleys. Roll 0 presses a lobe tip, roll 30° "
        "presses two lobes astride a valley.",
        (("long_arm_lobe", 0.0, "lobe"), ("long_arm_valley", np.pi / 6, "lobe")),
    )


# ----------------------------------------------------------------------------- knob


def make_knob(knob: EccentricKnob | None = None, angle: float = 0.0) -> CatalogueObject:
    """Catalogue object of an eccentric knob at knob angle ``angle`` [rad]."""
    if knob is not None and not isinstance(knob, EccentricKnob):
        raise InputError("knob", knob, "an EccentricKnob or None (the default knob)")
    k = EccentricKnob() if knob is None else knob
    shape = k.shape_at(as_finite_float("angle", angle))
    cog = k.cog_in_object(angle)
    sweep = _sweep(2e-3, k.height - 2e-3, cog[0])
    rim = (RIM,)
    surfaces = (
        ContactSurface("rim", rim, sweep, 0.0, "rim"),
        # roll -90°: object +y faces the pad -> the rim side farthest from the axis (R+e)
        ContactSurface("rim_far", rim, sweep, -0.5 * np.pi, "rim"),
        ContactSurface("rim_near", rim, sweep, 0.5 * np.pi, "rim"),
    )
    return CatalogueObject(
        name="knob_eccentric",
        kind="knob",
        shape=shape,
        mass=k.mass,
        cog_in_object=cog,
        principal_axis_in_object=np.array([1.0, 0.0, 0.0]),
        principal_length=k.height,
        material=k.material,
        description=(
            f"Eccentric circular knob: cap R = {1e3 * k.cap_radius:.0f} mm, "
            f"h = {1e3 * k.height:.0f} mm, rotation axis offset e = "
            f"{1e3 * k.eccentricity:.0f} mm from the cap centre (object x = rotation "
            f"axis); detents {k.detents_per_rev}/rev, τ_d = {k.detent_torque:g} N·m; "
            f"ABS, mass {1e3 * k.mass:.1f} g."
        ),
        contact_surfaces=surfaces,
        parts_mass={"cap": k.mass},
    )


_BUILDERS = {
    "button_rect": _button_rect,
    "button_round": _button_round,
    "button_irregular": _button_irregular,
    "screwdriver": make_screwdriver,
    "hex_key": _hex_key,
    "star_key": _star_key,
    "knob_eccentric": make_knob,
}

#: catalogue names, in the paper's order (buttons, tools, knob)
OBJECT_NAMES: tuple[str, ...] = tuple(_BUILDERS)

_CACHE: dict[str, CatalogueObject] = {}


def get_object(name: str) -> CatalogueObject:
    """The catalogue object ``name`` (built once, then cached; objects are immutable).

    Raises:
        UnknownNameError: listing the valid names.
    """
    check_name("name", name, OBJECT_NAMES)
    obj = _CACHE.get(name)
    if obj is None:
        obj = _BUILDERS[name]()
        _CACHE[name] = obj
    return obj


def catalogue() -> dict[str, CatalogueObject]:
    """All catalogue objects, name -> object."""
    return {n: get_object(n) for n in OBJECT_NAMES}
