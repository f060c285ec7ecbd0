"""Push-button mechanics: micro-switch force–travel model and a panel of neighbours.

Model (paper Section "button touch", Figs. 1–3, Eq. 4):

* A cap sits above a micro-switch with a **pre-travel gap** (anti-vibration free
  travel, here 0.5 mm) before it meets the switch plunger; the switch then needs its
  **effective travel** (paper: 1.5–2 mm; here 1.8 mm) to snap (trigger). After the
  snap comes a short over-travel (0.5 mm) and then a hard stop; pressing the stop
  to the **damage force** breaks the switch.
* Force–travel curve F(δ) [N] vs. cap travel δ [m], piecewise linear and strictly
  increasing (so a force-controlled press has a unique travel):
  ``(0, F_pre) → (gap, F_pre + k_r·gap) → (gap + travel, F_trig) →
  (… + over_travel, 1.2·F_trig) → hard stop, slope k_stop``. The real snap-through
  (negative stiffness "click") is replaced by the low-slope over-travel segment:
  the trigger event (δ >= gap + travel ⇔ F >= F_trig) is the same, the click feel is
  not modelled.
* Numbers: F_trig = 2.5 N, F_pre = 0.3 N, k_r = 200 N/m, k_stop = 2·10⁵ N/m,
  damage 30 N — typical of panel tactile/micro-switches (operating force 1.5–3.5 N,
  static load limits of 20–50 N in manufacturers' datasheets).
* Paper Eq. 4, F = P·A: the same switch under caps of different area A needs
  different contact pressures P = F_trig / A to trigger
  (:attr:`Button.required_pressure`).
* Panel: caps are neighbours at ~9 mm pitch, so a fingertip larger than a cap can
  load (and trigger) several at once; the force on each cap is the contact pressure
  integrated over its outline.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from .._checks import as_array, as_finite_float, check_length, check_nonnegative, check_positive
from .._constants import MAX_GRIP
from ..exceptions import InputError, OutOfRangeError, ShapeError
from .cap import ButtonCap
from .catalogue import CatalogueObject, get_object
from .shapes import (
    CompositeShape,
    TransformedShape,
    check_xy,
    homogeneous,
    rotation_x,
    rotation_z,
)

__all__ = ["SwitchState", "MicroSwitch", "ButtonPress", "Button", "PanelResponse", "ButtonPanel"]


class SwitchState(str, Enum):
    """State of a button's micro-switch."""

    UNTRIGGERED = "untriggered"
    TRIGGERED = "triggered"
    DAMAGED = "damaged"


#: Longest travel of a switch stage [m]: a push button's travels are millimetres.
MAX_SWITCH_TRAVEL = 0.05


@dataclass(frozen=True)
class MicroSwitch:
    """Micro-switch behind a cap (see module doc).

    Attributes:
        pretravel_gap: free cap travel before the plunger [m].
        effective_travel: plunger travel to the snap point [m] (paper 1.5–2 mm).
        over_travel: travel after the snap before the hard stop [m].
        trigger_force: operating (snap) force [N].
        return_preload: force to start moving the cap [N].
        return_stiffness: return-spring stiffness in the gap [N/m].
        stop_stiffness: stiffness at the hard stop [N/m].
        damage_force: force that damages the switch [N].

    The travels are at most :data:`MAX_SWITCH_TRAVEL` (a push button's are millimetres:
    1.8 typed for 1.8 mm is refused), the forces at most ``MAX_GRIP`` (1000 N; a
    force in mN is refused).
    """

    pretravel_gap: float = 0.5e-3
    effective_travel: float = 1.8e-3
    over_travel: float = 0.5e-3
    trigger_force: float = 2.5
    return_preload: float = 0.3
    return_stiffness: float = 200.0
    stop_stiffness: float = 2.0e5
    damage_force: float = 30.0

    def __post_init__(self):
        what = "a switch travel"
        check_length("pretravel_gap", self.pretravel_gap, MAX_SWITCH_TRAVEL, what, allow_zero=True)
        check_length("effective_travel", self.effective_travel, MAX_SWITCH_TRAVEL, what)
        check_length("over_travel", self.over_travel, MAX_SWITCH_TRAVEL, what)
        for name in ("trigger_force", "damage_force", "return_preload"):
            f = check_positive(name, getattr(self, name), "N")
            if f > MAX_GRIP:
                raise OutOfRangeError(name, f, f"a force in N up to {MAX_GRIP:g} N", "given in mN?")
        check_positive("return_stiffness", self.return_stiffness, "N/m")
        check_positive("stop_stiffness", self.stop_stiffness, "N/m")
        f_gap = self.return_preload + self.return_stiffness * self.pretravel_gap
        if check_positive("trigger_force", self.trigger_force, "N") <= f_gap:
            raise InputError("trigger_force", self.trigger_force, f"greater than {f_gap:g} N")
        if check_positive("damage_force", self.damage_force, "N") <= 1.2 * self.trigger_force:
            raise InputError(
                "damage_force", self.damage_force, f"greater than {1.2 * self.trigger_force:g} N"
            )

    @property
    def trigger_travel(self) -> float:
        """Cap travel at the snap [m]: gap + effective travel."""
        return self.pretravel_gap + self.effective_travel

    def _nodes(self) -> tuple[np.ndarray, np.ndarray]:
        f_gap = self.return_preload + self.return_stiffness * self.pretravel_gap
        d3 = self.trigger_travel + self.over_travel
        f3 = 1.2 * self.trigger_force
        d4 = d3 + (self.damage_force - f3) / self.stop_stiffness
        d = np.array([0.0, self.pretravel_gap, self.trigger_travel, d3, d4])
        f = np.array([self.return_preload, f_gap, self.trigger_force, f3, self.damage_force])
        return d, f

    @property
    def damage_travel(self) -> float:
        """Cap travel [m] at which the damage force is reached."""
        return float(self._nodes()[0][-1])

    def force_at(self, travel) -> np.ndarray:
        """Force F(δ) [N] holding the cap at travel δ [m] (δ >= 0)."""
        t = as_array("travel", travel)
        if np.any(t < 0.0):
            raise InputError("travel", travel, "travel >= 0 m")
        d, f = self._nodes()
        beyond = f[-1] + self.stop_stiffness * (t - d[-1])
        return np.where(t > d[-1], beyond, np.interp(t, d, f))

    def travel_at(self, force) -> np.ndarray:
        """Travel δ(F) [m] under a quasi-static force F [N] (0 below the preload)."""
        fa = as_array("force", force)
        if np.any(fa < 0.0):
            raise InputError("force", force, "force >= 0 N")
        d, f = self._nodes()
        beyond = d[-1] + (fa - f[-1]) / self.stop_stiffness
        return np.where(fa > f[-1], beyond, np.interp(fa, f, d, left=0.0))

    def state(self, *, travel: float | None = None, force: float | None = None) -> SwitchState:
        """State at a travel [m] or a force [N] (give exactly one)."""
        if (travel is None) == (force is None):
            raise InputError("travel/force", (travel, force), "exactly one of travel or force")
        if force is not None:
            f = check_nonnegative("force", force, "N")
            t = float(self.travel_at(f))
        else:
            t = check_nonnegative("travel", travel, "m")
            f = float(self.force_at(t))
        if f >= self.damage_force:
            return SwitchState.DAMAGED
        if t >= self.trigger_travel - 1e-15:
            return SwitchState.TRIGGERED
        return SwitchState.UNTRIGGERED


@dataclass(frozen=True)
class ButtonPress:
    """Result of pressing one button quasi-statically.

    Attributes:
        name: button instance name.
        force: normal force on the cap [N].
        pressure: mean pressure force / cap area [Pa].
        travel: cap travel [m].
        state: switch state.
    """

    name: str
    force: float
    pressure: float
    travel: float
    state: SwitchState

    @property
    def triggered(self) -> bool:
        """True if the switch snapped (triggered or damaged)."""
        return self.state is not SwitchState.UNTRIGGERED


@dataclass(frozen=True, eq=False)
class Button:
    """A cap (catalogue object) on a micro-switch, placed on a panel.

    Attributes:
        name: instance name on the panel (e.g. ``"button_round_2"``).
        obj: the cap's catalogue object (kind ``"button"``).
        switch: the micro-switch.
        centre_in_panel: (2,) cap centre [m] in the panel plane.
        angle: cap rotation in the panel plane [rad].
    """

    name: str
    obj: CatalogueObject
    switch: MicroSwitch = field(default_factory=MicroSwitch)
    centre_in_panel: np.ndarray = field(default_factory=lambda: np.zeros(2))
    angle: float = 0.0

    def __post_init__(self):
        if self.obj.kind != "button" or not isinstance(self.obj.shape, ButtonCap):
            raise InputError("obj", self.obj.name, "a catalogue object of kind 'button'")
        object.__setattr__(
            self, "centre_in_panel", as_array("centre_in_panel", self.centre_in_panel, (2,))
        )
        object.__setattr__(self, "angle", as_finite_float("angle", self.angle))

    @property
    def cap(self) -> ButtonCap:
        return self.obj.shape

    @property
    def cap_area(self) -> float:
        """Cap plan area A [m²]."""
        return self.cap.outline.area

    @property
    def required_pressure(self) -> float:
        """Mean contact pressure [Pa] that triggers: P = F_trig / A (paper Eq. 4)."""
        return self.switch.trigger_force / self.cap_area

    def to_cap(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Panel-plane points [m] -> cap-frame (u, v) [m]."""
        c, s = np.cos(self.angle), np.sin(self.angle)
        dx, dy = x - self.centre_in_panel[0], y - self.centre_in_panel[1]
        return c * dx + s * dy, -s * dx + c * dy

    def covers(self, x, y) -> np.ndarray:
        """True where panel-plane points (x, y) [m] lie on the cap outline."""
        u, v = self.to_cap(*check_xy(x, y))
        return self.cap.outline.contains(u, v)

    def boundary_in_panel(self, n: int = 256) -> tuple[np.ndarray, np.ndarray]:
        """``n`` points of the cap outline in the panel plane [m]."""
        pts, _ = self.cap.outline.boundary(n)
        u, v = pts[:, 0], pts[:, 1]
        c, s = np.cos(self.angle), np.sin(self.angle)
        return self.centre_in_panel[0] + c * u - s * v, self.centre_in_panel[1] + s * u + c * v

    def press(self, force: float) -> ButtonPress:
        """Quasi-static press by a normal force [N]."""
        f = check_nonnegative("force", force, "N")
        return ButtonPress(
            self.name,
            f,
            f / self.cap_area,
            float(self.switch.travel_at(f)),
            self.switch.state(force=f),
        )


@dataclass(frozen=True)
class PanelResponse:
    """Response of every panel button to one contact-pressure map.

    Attributes:
        presses: one :class:`ButtonPress` per button, in panel order.
    """

    presses: tuple[ButtonPress, ...]

    def by_name(self, name: str) -> ButtonPress:
        for p in self.presses:
            if p.name == name:
                return p
        from ..exceptions import UnknownNameError

        raise UnknownNameError("name", name, [p.name for p in self.presses])

    @property
    def forces(self) -> dict[str, float]:
        """Force per button [N]."""
        return {p.name: p.force for p in self.presses}

    @property
    def triggered(self) -> tuple[str, ...]:
        """Names of the buttons that triggered (or were damaged)."""
        return tuple(p.name for p in self.presses if p.triggered)

    @property
    def damaged(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.presses if p.state is SwitchState.DAMAGED)

    def neighbour_triggered(self, target: str) -> bool:
        """True if any button other than ``target`` triggered (combined triggering)."""
        self.by_name(target)
        return any(n != target for n in self.triggered)


def _overlap(a: Button, b: Button, tol: float = 1e-6) -> bool:
    """Whether a point of ``a``'s outline lies more than ``tol`` [m] inside ``b``'s
    (caps that only touch do not overlap)."""
    u, v = b.to_cap(*a.boundary_in_panel())
    return bool(np.any(b.cap.outline.sdf(u, v)[0] < -tol))


@dataclass(frozen=True)
class ButtonPanel:
    """Buttons side by side on a panel (panel frame: x, y in the panel plane, z out of
    the panel towards the finger; unpressed cap tops at panel z = 0).

    Attributes:
        buttons: the buttons (unique names).

    Raises:
        InputError: no buttons, two with one name, or two caps whose outlines overlap.
    """

    buttons: tuple[Button, ...]

    def __post_init__(self):
        names = [b.name for b in self.buttons]
        if not names or len(set(names)) != len(names):
            raise InputError("buttons", names, "a non-empty tuple of uniquely named buttons")
        # caps move only along the panel normal, side by side: two outlines that
        # overlap are no panel (a pitch in mm typed as m would pass, 1e-3 gets here)
        for i, a in enumerate(self.buttons):
            for b in self.buttons[i + 1 :]:
                reach = a.cap.outline.max_radius() + b.cap.outline.max_radius()
                gap = float(np.hypot(*(a.centre_in_panel - b.centre_in_panel)))
                if gap < reach and (_overlap(a, b) or _overlap(b, a)):
                    raise InputError(
                        "buttons",
                        f"<caps {a.name!r} and {b.name!r}, centres {gap * 1e3:.2f} mm apart>",
                        "caps whose outlines do not overlap on the panel",
                    )

    @classmethod
    def default(cls, pitch: float = 9e-3, switch: MicroSwitch | None = None) -> ButtonPanel:
        """The paper's three caps plus duplicates as neighbours.

        Row y = 0 at ``pitch`` [m] (default 9 mm centre to centre): ``button_rect``
        (x = -pitch), ``button_round`` (0), ``button_round_2`` (+pitch),
        ``button_rect_2`` (+2·pitch); ``button_irregular`` below the round cap with a
        2 mm gap.
        """
        p = check_positive("pitch", pitch, "m")
        sw = switch or MicroSwitch()
        rect, rnd, irr = (
            get_object(n) for n in ("button_rect", "button_round", "button_irregular")
        )
        r_irr = irr.shape.outline.max_radius()
        y_irr = -(4e-3 + 2e-3 + r_irr)
        return cls(
            (
                Button("button_rect", rect, sw, np.array([-p, 0.0])),
                Button("button_round", rnd, sw, np.array([0.0, 0.0])),
                Button("button_round_2", rnd, sw, np.array([p, 0.0])),
                Button("button_rect_2", rect, sw, np.array([2.0 * p, 0.0])),
                Button("button_irregular", irr, sw, np.array([0.0, y_irr])),
            )
        )

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(b.name for b in self.buttons)

    def button(self, name: str) -> Button:
        from .._checks import check_name

        check_name("name", name, self.names)
        return self.buttons[self.names.index(name)]

    def buttons_under(self, x, y, in_contact=None) -> tuple[str, ...]:
        """Names of buttons whose cap lies under any contact point.

        Args:
            x, y: panel-plane points [m] (equal shapes).
            in_contact: bool mask of the same shape (default: all points).
        """
        xa, ya = check_xy(x, y)
        mask = np.ones(xa.shape, bool) if in_contact is None else np.asarray(in_contact, bool)
        if mask.shape != xa.shape:
            raise ShapeError("in_contact", mask.shape, f"equal to x's shape {xa.shape}")
        xs, ys = xa[mask], ya[mask]
        return tuple(b.name for b in self.buttons if xs.size and np.any(b.covers(xs, ys)))

    def forces_to_buttons(self, x, y, pressure, cell_area: float) -> PanelResponse:
        """Integrate a contact-pressure map over each cap and press the switches.

        Args:
            x, y: panel-plane sample points [m] (equal shapes; e.g. a fine grid).
            pressure: contact pressure [Pa] at the points (>= 0, same shape).
            cell_area: area [m²] each sample stands for.

        Returns:
            :class:`PanelResponse` (force per cap = Σ p·cell_area over its outline).
        """
        xa, ya = check_xy(x, y)
        p = as_array("pressure", pressure)
        if p.shape != xa.shape:
            raise ShapeError("pressure", p.shape, f"equal to x's shape {xa.shape}")
        if np.any(p < 0.0):
            raise InputError("pressure", "<map>", "pressures >= 0 Pa")
        da = check_positive("cell_area", cell_area, "m²")
        presses = []
        for b in self.buttons:
            f = float(np.sum(p[b.covers(xa, ya)])) * da
            presses.append(b.press(f))
        return PanelResponse(tuple(presses))

    def shape(self) -> CompositeShape:
        """All caps as one shape in the panel frame (top faces at z = 0, +z out).

        Face ids: button i uses ``10·i + {0: top, 1: fillet, 2: side}``, names
        ``"<button>.top"`` etc.
        """
        parts = []
        for i, b in enumerate(self.buttons):
            c = b.cap
            cap = ButtonCap(c.outline, c.fillet_radius, c.height, face_base=10 * i, name=b.name)
            place = homogeneous(
                rotation_z(b.angle), [b.centre_in_panel[0], b.centre_in_panel[1], 0.0]
            )
            parts.append(TransformedShape(cap, place))
        return CompositeShape(parts)

    def pose_on_pad(
        self, target: str, offset: float = 0.0, lateral: float = 0.0, angle: float = 0.0
    ) -> np.ndarray:
        """4x4 ``transform_panel_to_pad``: cap tops touching pad z = 0, the ``target``
        cap's centre at ``offset·(cos a, sin a) + lateral·(-sin a, cos a)`` [m] (a =
        ``angle`` [rad], also the panel's in-plane rotation)."""
        b = self.button(target)
        a = as_finite_float("angle", angle)
        rot = rotation_z(a) @ rotation_x(np.pi)
        along = np.array([np.cos(a), np.sin(a), 0.0])
        across = np.array([-np.sin(a), np.cos(a), 0.0])
        want = (
            as_finite_float("offset", offset) * along + as_finite_float("lateral", lateral) * across
        )
        c = np.array([b.centre_in_panel[0], b.centre_in_panel[1], 0.0])
        return homogeneous(rot, want - rot @ c)
