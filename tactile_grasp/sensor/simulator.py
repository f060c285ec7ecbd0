"""Physically simulated 3-axis tactile frames: :func:`simulate` and :class:`PadSimulator`.

Pipeline for one frame (pad frame, SI units):

1. **Geometry.** The pad footprint is split into fine cells (``pad.oversample`` per
   taxel and axis). For each cell the object's lowest surface above it is queried
   (``shape.surface_below``): height ``h`` [m] above the undeformed pad surface z = 0,
   the object's outward unit normal ``n`` (towards the pad, ``n_z < 0``) and the face
   id. ``h`` is the undeformed gap (``+inf`` where the object is absent).
2. **Normal contact.** A rigid object on an elastic half-space of effective modulus
   ``E* = 1/((1-ν_pad²)/E_pad + (1-ν_obj²)/E_obj)`` (paper Eq. 2), solved on the fine
   grid (the undeformed gap includes the pad's rounded rim, ``pad.edge_radius``)
   with non-negative pressure by the Polonsky-Keer conjugate-gradient method
   (:class:`tactile_grasp.contact.elastic.ElasticHalfSpace`), under load control (the
   normal force) or displacement control (the indentation depth). Only the pad
   footprint can carry pressure: an object that overhangs the pad bears on the
   footprint only (the finger's rim beyond the elastomer is assumed lower).
3. **Direction of force where the pad conforms.** A frictionless contact pushes along
   the object's surface normal, so a cell with pressure ``p`` (the normal traction
   per unit pad area) carries the conforming traction ``(p·n_x/|n_z|, p·n_y/|n_z|)``
   tangentially plus ``p`` normally; the normal parts sum exactly to the normal load.
   On a face lying flat on the pad the force is perpendicular; on a face tilted by θ
   it tilts by θ; on the two faces of an edge the tilts are mirror images. Sign: at a
   convex edge (a button's rim, a key's edge) the object pushes the pad **outward**
   (away from the contact's interior), equivalently the wrapped pad squeezes the
   object **inward** (the paper's "inward squeezing force"). The tilt is capped at
   ``MAX_TILT`` (60°) where the small-slope half-space model has no meaning (side
   walls).
4. **Friction.** The tangential load and the torsion about the pad normal through the
   centre of pressure that the object applies, minus what the conforming traction
   already carries, are carried by a brush stick-slip model
   (:mod:`tactile_grasp.sensor.traction`): stick traction ``k·(u + ω × r)`` capped at
   ``μ·p``; if friction cannot hold the load the contact slides as a whole
   (``truth.gross_slip``; the frame then shows ``|q| = μ·p`` everywhere and
   ``truth.held_force`` < ``truth.applied_force``).
5. **Taxels.** Cell forces (traction × cell area) are summed over each taxel's area:
   the taxel forces sum exactly to the cell forces, so (with nothing saturated and no
   gross slip) the frame's total force equals the applied load up to the elastic
   solver's tolerance. Torsion: a 3-axis taxel reports only the net force over its
   area, so the moment that the shear carries *within* each taxel, about
   ``(pitch/contact size)²/3`` of the total in stick, is invisible to the array. The
   requested torsion is therefore taken as the torsion the array reports (taxel
   centres, about the frame's centre of pressure: ``frame.torsion``); a secant
   iteration on the brush's torsion target matches it to 1e-4, and the physical moment
   on the contact (which differs by that part) is ``truth.contact_torsion``.

Physical limits (checked, :class:`IndentationLimitError`, an
:class:`~tactile_grasp.exceptions.OutOfRangeError`): the
indentation, the rigid approach minus the object's first-touch gap over the pad
(``depth - min(gap)`` under displacement control, the solved approach minus it under
load control), is refused at ``INDENTATION_LIMIT`` (3) times the elastomer thickness
``pad.thickness`` or more, where the half-space model means nothing. Between one and
three thicknesses the model has no layer to bottom out on and extrapolates (a real
layer stiffens and carries the load with less indentation; the half-space model is an
approximation well before one thickness): closed loops reach there, and must not stop
(notebook 04 squeezes a hex key to 5.5 N, which needed 3.1 mm on the 3 mm pad in its
closed loop's pose; a button pressed past 6 mm of travel, 2.0 thicknesses, is still
short of the 15 N its task's damage guard aborts at); a closed loop that drives a pad
to the limit ends that trial as a failure (``IndentationLimitError.reason``, "pressed
too deep"). The pad temperature must lie in
``TEMPERATURE_RANGE`` (200-400 K, :mod:`.frame`): the sensor model's temperature terms
are linear around ``reference_temperature`` (293.15 K, calibrated over -10..+30 K of
it), which has no meaning far outside an elastomer sensor's operating range.

Assumptions: rigid object, linear-elastic half-space pad (contact size below the
layer thickness; no layer correction), small slopes, quasi-static loading, normal and
tangential problems uncoupled (ν_pad ≈ 0.5), friction in the pad plane, uniform
friction coefficient ``obj.material.mu``. References: Johnson, *Contact Mechanics*
(1985) §§3, 7; Polonsky & Keer, Wear 231 (1999) 206-219.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, NamedTuple

import numpy as np

from .._arrays import BoundedCache
from .._checks import (
    as_array,
    as_finite_float,
    check_flag,
    check_int,
    check_nonnegative,
    check_positive,
    check_range,
    check_seed,
)
from ..exceptions import InputError, OutOfRangeError
from .faults import FaultConfig, TactileSensor
from .frame import TEMPERATURE_RANGE, FrameTruth, TactileFrame
from .pad import TactilePad, get_pad
from .traction import BrushSolution, solve_brush_traction

__all__ = [
    "INDENTATION_LIMIT",
    "IndentationLimitError",
    "check_pose_arguments",
    "pose_ranges",
    "TEMPERATURE_RANGE",
    "simulate",
    "PadSimulator",
    "ContactField",
    "DEFAULT_NORMAL_FORCE",
    "REGION_THRESHOLD",
    "MERGE_THRESHOLD",
    "BLEND_ANGLE",
    "MAX_TILT",
]

#: Normal force used when neither ``normal_force`` nor ``depth`` is given [N].
DEFAULT_NORMAL_FORCE = 2.0
#: Regions carrying less than this fraction of the total normal force get no box.
REGION_THRESHOLD = 0.02
#: Face components carrying less than this fraction are merged into a neighbour.
MERGE_THRESHOLD = 0.10
#: Adjacent faces whose mean normals differ by less than this are one surface [rad].
BLEND_ANGLE = np.deg2rad(45.0)
#: Largest tilt of the conforming traction from the pad normal [rad].
MAX_TILT = np.deg2rad(60.0)
#: An indentation of this many elastomer thicknesses or more is refused [-] (module
#: docstring: below it, past one thickness, the half-space model extrapolates).
INDENTATION_LIMIT = 3.0


class IndentationLimitError(OutOfRangeError):
    """A depth or load that would indent the pad ``INDENTATION_LIMIT`` elastomer
    thicknesses or more (the module docstring's physical limits).

    A closed loop that drives a pad that deep ends its trial on it (a failure with
    :attr:`reason`) instead of stopping the run.

    Attributes:
        indentation: the indentation the depth or load would need [m] (the rigid
            approach minus the object's first-touch gap over the pad).
        thickness: the pad's elastomer thickness [m].
        limit: the largest indentation simulated, ``INDENTATION_LIMIT * thickness`` [m].
        pad_name: the pad.
        first_touch: the first-touch gap [m] (depth control; 0 for a touching pose).
    """

    def __init__(
        self, argument: str, value: Any, pad: TactilePad, indentation: float, first_touch=0.0
    ):
        self.indentation = float(indentation)
        self.thickness = float(pad.thickness)
        self.limit = INDENTATION_LIMIT * self.thickness
        self.pad_name = pad.name
        self.first_touch = float(first_touch)
        what = "a depth" if argument == "depth" else "a load"
        expected = (
            f"{what} that indents pad {pad.name!r} less than {self.limit:.4g} m, "
            f"{INDENTATION_LIMIT:g} x its elastomer thickness {pad.thickness:g} m"
        )
        if argument != "depth":
            detail = f"it needs an indentation of {self.indentation:.4g} m"
        elif abs(self.first_touch) > 1e-9:
            detail = (
                f"it indents {self.indentation:.4g} m: the depth minus the first-touch "
                f"gap {self.first_touch:.4g} m"
            )
        else:
            detail = f"it indents {self.indentation:.4g} m"
        super().__init__(argument, value, expected, detail)

    @property
    def reason(self) -> str:
        """A trial's failure reason, in mm: ``"pressed too deep: ..."``."""
        return (
            f"pressed too deep: the pad would indent {self.indentation * 1e3:.1f} mm, beyond "
            f"the simulator's {self.limit * 1e3:.3g} mm limit ({INDENTATION_LIMIT:g} x the "
            f"{self.thickness * 1e3:.3g} mm elastomer of pad {self.pad_name!r})"
        )


@dataclass(frozen=True, eq=False)
class ContactField:
    """Fine-grid fields of a simulated contact (for plots, tests and the world model).

    Attributes:
        x, y: (ny, nx) fine-cell centres [m].
        pressure: (ny, nx) normal pressure p [Pa].
        traction: (ny, nx, 2) total tangential traction (conforming + friction) [Pa].
        conforming: (ny, nx, 2) conforming (normal-following) traction [Pa].
        friction: (ny, nx, 2) frictional traction [Pa].
        slipping: (ny, nx) bool, cells at the Coulomb limit.
        face_id: (ny, nx) int object face over the cell (-1 none).
        normal_in_pad: (ny, nx, 3) object outward normal (NaN where none).
        cell_area: fine-cell area [m²].
    """

    x: np.ndarray
    y: np.ndarray
    pressure: np.ndarray
    traction: np.ndarray
    conforming: np.ndarray
    friction: np.ndarray
    slipping: np.ndarray
    face_id: np.ndarray
    normal_in_pad: np.ndarray
    cell_area: float


def _resolve_object(obj: Any):
    if isinstance(obj, str):
        from ..objects import get_object  # lazy: objects is a lower floor, but optional here

        return get_object(obj)
    for attr in ("name", "shape", "material", "cog_in_object", "principal_axis_in_object"):
        if not hasattr(obj, attr):
            raise InputError("obj", obj, "an object name or a catalogue object", f"no {attr!r}")
    return obj


_SIMULATE_ARGUMENTS = (
    "normal_force",
    "depth",
    "tangential_force",
    "torsion",
    "temperature",
    "timestamp",
    "sensor",
    "seed",
)


@lru_cache(maxsize=32)
def _pose_arguments(fn: Any) -> tuple[str, ...] | None:
    """Keyword arguments ``fn`` (a ``pose_on_pad``) accepts; None: any (``**kwargs``)."""
    try:
        params = inspect.signature(fn).parameters.values()
    except (TypeError, ValueError):  # pragma: no cover - builtins without a signature
        return None
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        return None
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return tuple(p.name for p in params if p.kind in kinds and p.name != "self")


def _check_pose_kwargs(obj: Any, pose_kwargs: dict) -> None:
    """Unknown pose arguments (a typo such as ``force=``) as an error listing the valid."""
    fn = getattr(type(obj), "pose_on_pad", None)
    valid = _pose_arguments(fn) if fn is not None else _pose_arguments(obj.pose_on_pad)
    if valid is None:
        return
    for name, value in pose_kwargs.items():
        if name not in valid:
            raise InputError(
                name,
                value,
                f"a pose argument of {type(obj).__name__}.pose_on_pad "
                f"({', '.join(sorted(valid))}) or of simulate ({', '.join(_SIMULATE_ARGUMENTS)})",
                f"unknown keyword {name!r}",
            )


def _axis_frame(axis: np.ndarray) -> np.ndarray:
    """(3, 3) orthonormal rows (axis, b, c): projections onto the axis and across it."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    helper = np.array([0.0, 1.0, 0.0]) if abs(a[1]) < 0.9 else np.array([0.0, 0.0, 1.0])
    b = helper - (helper @ a) * a
    b /= np.linalg.norm(b)
    return np.stack([a, b, np.cross(a, b)])


def _projected_box(shape: Any, rows: np.ndarray):
    """(lo, hi) of the shape's points projected on the first two of ``rows`` [m], or
    None where the shape gives no bounding box."""
    tf = np.eye(4)
    tf[:3, :3] = rows
    try:
        box = shape._bounds_xy(tf)
    except (AttributeError, NotImplementedError):  # a duck-typed shape without one
        return None
    return None if box is None else (np.asarray(box[0], float), np.asarray(box[1], float))


def pose_ranges(
    obj: Any, pad: TactilePad | str, angle: float = 0.0
) -> dict[str, tuple[float, float]] | None:
    """Ranges of ``pose_on_pad``'s ``offset`` and ``lateral`` [m] within which part of
    a catalogue object can lie over the pad footprint (outside them none can), for any
    of its contact surfaces (the bounds come from the whole object's bounding box).

    Tools and the knob: the pad centre's distance along the principal axis from the
    COG must reach the object's extent along the axis within the footprint's
    half-extent along it (``angle`` [rad] is the axis's angle in the pad plane), and
    the axis's shift across it must stay within the object's largest distance from its
    axis plus the footprint's half-extent across it. Buttons: the cap centre's offset
    and lateral shift within the cap's plan radius plus those half-extents. A necessary
    condition only (a pose inside can still miss the pad, where the object is narrow);
    it catches a value in the wrong unit (millimetres for metres) before the geometry.

    Returns:
        ``{"offset": (lo, hi), "lateral": (lo, hi)}`` [m], or None for an object
        without catalogue geometry (a kind, a principal axis and a bounding box).
    """
    pad = get_pad(pad)
    kind = getattr(obj, "kind", None)
    axis = getattr(obj, "principal_axis_in_object", None)
    if kind is None or axis is None or not hasattr(obj, "shape"):
        return None
    a = as_finite_float("angle", angle)
    w, h = pad.size
    e_along = float(0.5 * (w * abs(np.cos(a)) + h * abs(np.sin(a))))
    e_across = float(0.5 * (w * abs(np.sin(a)) + h * abs(np.cos(a))))
    if kind == "button":  # offset and lateral place the cap centre in the pad plane
        box = _projected_box(obj.shape, np.eye(3))
        if box is None:
            return None
        r = float(np.hypot(*np.maximum(np.abs(box[0]), np.abs(box[1]))))
        return {"offset": (-(r + e_along), r + e_along), "lateral": (-(r + e_across), r + e_across)}
    rows = _axis_frame(axis)
    box_b = _projected_box(obj.shape, rows)
    box_c = _projected_box(obj.shape, rows[[0, 2, 1]])
    if box_b is None or box_c is None:
        return None
    s_cog = float(np.asarray(obj.cog_in_object, float) @ rows[0])
    rho = float(
        np.hypot(max(abs(box_b[0][1]), abs(box_b[1][1])), max(abs(box_c[0][1]), abs(box_c[1][1])))
    )
    return {
        "offset": (float(box_b[0][0]) - s_cog - e_along, float(box_b[1][0]) - s_cog + e_along),
        "lateral": (-(rho + e_across), rho + e_across),
    }


def check_pose_arguments(
    obj: Any,
    pad: TactilePad | str,
    *,
    surface: str | None = None,
    angle: float = 0.0,
    offset: float = 0.0,
    lateral: float = 0.0,
) -> None:
    """``offset`` and ``lateral`` [m] within :func:`pose_ranges`, or an
    :class:`~tactile_grasp.exceptions.OutOfRangeError` naming the argument, its value
    in m and the range (with a hint when the value reads as millimetres)."""
    pad = get_pad(pad)
    ranges = pose_ranges(obj, pad, angle)
    if ranges is None:
        return
    where = f"surface {surface!r}, " if surface is not None else ""
    for name, value in (("offset", offset), ("lateral", lateral)):
        v = as_finite_float(name, value)
        lo, hi = ranges[name]
        if lo <= v <= hi:
            continue
        hint = ""
        if lo <= v * 1e-3 <= hi:
            hint = f"{v:g} m; given in mm? {v:g} mm = {v * 1e-3:g} m lies in the range"
        raise OutOfRangeError(
            name,
            value,
            f"{'an' if name == 'offset' else 'a'} {name} in [{lo:.4g}, {hi:.4g}] m, where part "
            f"of {obj.name} can lie over the {pad.size[0] * 1e3:g} x {pad.size[1] * 1e3:g} mm "
            f"footprint of pad {pad.name!r} ({where}angle {float(angle):.4g} rad)",
            hint,
        )


def _check_material_mu(mu: Any) -> float:
    """The object's friction coefficient in [0, ``MAX_MU``] (0: a frictionless
    indenter; more than ``MAX_MU``, 5, is a percentage: 60 for 0.6 made a contact that
    never slides), or an :class:`OutOfRangeError` naming ``obj.material.mu``."""
    from ..contact.friction import MAX_MU

    out = check_nonnegative("obj.material.mu", mu)
    if out > MAX_MU:
        raise OutOfRangeError(
            "obj.material.mu",
            mu,
            f"a friction coefficient in [0, {MAX_MU:g}] (a plain number)",
            "a percentage?",
        )
    return out


def _effective_modulus(pad: TactilePad, material: Any) -> float:
    from ..contact.hertz import effective_modulus

    E_obj = getattr(material, "E", None)
    nu_obj = float(getattr(material, "nu", 0.3))
    if E_obj is None or not np.isfinite(E_obj):
        return effective_modulus(pad.E, pad.nu)
    return effective_modulus(pad.E, pad.nu, float(E_obj), nu_obj)


class PadSimulator:
    """Simulator of one pad: caches the fine grid and the elastic solvers.

    Args:
        pad: the pad (or a preset name).
        warm_start: start each elastic solve from the previous frame's pressure
            (faster for consecutive frames of a sweep; results then depend on the
            order of the calls within the solver tolerance).
        tol: elastic solver tolerance on the relative pressure change [-].
        max_iter: elastic solver iteration limit.
    """

    def __init__(
        self,
        pad: TactilePad | str = "fingertip_16x16",
        *,
        warm_start: bool = False,
        tol: float = 1e-5,
        max_iter: int = 300,
    ):
        self.pad = get_pad(pad)
        # a flag and a count: bool("no") was True, int(2.7) 2
        self.warm_start = check_flag("warm_start", warm_start)
        self.tol = check_positive("tol", tol)
        self.max_iter = check_int("max_iter", max_iter, 1, "elastic solver iterations")
        self.x, self.y = self.pad.fine_centers()
        self.x.setflags(write=False)
        self.y.setflags(write=False)
        self._centres = self.pad.taxel_centers()
        self.drop = self.pad.surface_drop()
        self.drop.setflags(write=False)
        self._solvers: dict[float, Any] = {}
        self._last_pressure: np.ndarray | None = None
        self.last_field: ContactField | None = None

    def solver(self, E_star: float):
        """The (cached) elastic half-space of this pad for modulus ``E_star`` [Pa]."""
        key = float(E_star)
        s = self._solvers.get(key)
        if s is None:
            from ..contact.elastic import ElasticHalfSpace

            s = ElasticHalfSpace(self.pad.fine_shape, self.pad.fine_spacing, key)
            if len(self._solvers) > 8:
                self._solvers.clear()
            self._solvers[key] = s
        return s

    def forget(self) -> None:
        """Drop the warm start: the next solve starts cold, so what follows does not
        depend on what was simulated before (one scene of an evaluation)."""
        self._last_pressure = None

    # ---------------------------------------------------------------------------------
    def simulate(
        self,
        obj: Any,
        transform_object_to_pad: np.ndarray | None = None,
        *,
        normal_force: float | None = None,
        depth: float | None = None,
        tangential_force: Any = (0.0, 0.0),
        torsion: float = 0.0,
        temperature: float = 293.15,
        timestamp: float = 0.0,
        sensor: TactileSensor | FaultConfig | str | None = None,
        seed: int | None = None,
        with_truth: bool = True,
        **pose_kwargs: Any,
    ) -> TactileFrame:
        """One frame; see :func:`simulate` for the arguments. ``with_truth=False``: the
        frame's ``truth`` is None (its regions, boxes and labels are not worked out:
        about half the time of an ideal frame, for a caller that needs the forces
        alone)."""
        check_flag("with_truth", with_truth)
        pad = self.pad
        seed = check_seed("seed", seed, allow_none=True)
        obj = _resolve_object(obj)
        if transform_object_to_pad is None:
            if not hasattr(obj, "pose_on_pad"):
                raise InputError(
                    "transform_object_to_pad", None, "a 4x4 transform (obj has no pose_on_pad)"
                )
            _check_pose_kwargs(obj, pose_kwargs)
            # offset/lateral against the footprint first: a value in mm (offset=5) missed
            # the pad and failed as 'transform_object_to_pad=<pose>', naming neither
            check_pose_arguments(
                obj,
                pad,
                surface=pose_kwargs.get("surface"),
                angle=pose_kwargs.get("angle", 0.0),
                offset=pose_kwargs.get("offset", 0.0),
                lateral=pose_kwargs.get("lateral", 0.0),
            )
            if "pad_size" not in pose_kwargs and hasattr(obj, "contact_surface"):
                cs = obj.contact_surface(pose_kwargs.get("surface"))
                if getattr(cs, "needs_pad_size", False):
                    pose_kwargs["pad_size"] = pad.size  # only the part over the pad counts
            T = np.asarray(obj.pose_on_pad(**pose_kwargs), dtype=float)
        else:
            if pose_kwargs:
                raise InputError(
                    "pose_kwargs",
                    sorted(pose_kwargs),
                    "no pose arguments when transform_object_to_pad is given",
                )
            T = as_array("transform_object_to_pad", transform_object_to_pad, (4, 4))
        if normal_force is not None and depth is not None:
            raise InputError("normal_force/depth", (normal_force, depth), "at most one of the two")
        if depth is not None:
            depth = check_nonnegative("depth", depth, "m")
        else:
            normal_force = check_nonnegative(
                "normal_force", DEFAULT_NORMAL_FORCE if normal_force is None else normal_force, "N"
            )
        ft = as_array("tangential_force", tangential_force, (2,))
        mz = as_finite_float("torsion", torsion)
        temperature = check_range("temperature", temperature, *TEMPERATURE_RANGE, unit="K")
        timestamp = as_finite_float("timestamp", timestamp)
        material = obj.material
        mu = _check_material_mu(getattr(material, "mu", 0.5))

        # 1. geometry
        sample = obj.shape.surface_below(self.x, self.y, T)
        gap = np.asarray(sample.height, dtype=float) + self.drop
        if not np.isfinite(gap).any() and (depth is None and normal_force > 0):
            raise InputError(
                "transform_object_to_pad", "<pose>", "a pose with the object over the pad footprint"
            )
        # first-touch gap: the indentation is the approach minus it (0 for pose_on_pad)
        h_touch = float(np.min(gap[np.isfinite(gap)])) if np.isfinite(gap).any() else np.inf
        if depth is not None and depth - h_touch >= INDENTATION_LIMIT * pad.thickness:
            raise IndentationLimitError("depth", depth, pad, depth - h_touch, h_touch)
        # 2. normal contact
        solver = self.solver(_effective_modulus(pad, material))
        init = self._last_pressure if self.warm_start else None
        sol = solver.solve(
            gap,
            load=normal_force,
            approach=depth,
            tol=self.tol,
            max_iter=self.max_iter,
            initial_pressure=init,
            edge="ignore",  # the grid is the pad: a contact may cover all of it
        )
        if depth is None and sol.approach - h_touch >= INDENTATION_LIMIT * pad.thickness:
            raise IndentationLimitError("normal_force", normal_force, pad, sol.approach - h_touch)
        p = sol.pressure
        if self.warm_start:
            self._last_pressure = p if p.sum() > 0 else None
        contact = p > 0.0
        A = solver.cell_area
        # 3. conforming traction
        n = np.asarray(sample.normal_in_pad, dtype=float)
        conf = np.zeros(p.shape + (2,))
        if contact.any():
            nc = n[contact]
            nz = np.abs(nc[:, 2])
            ratio = (
                np.where(nz > 0, 1.0, 0.0)[:, None] * nc[:, :2] / np.where(nz > 0, nz, 1.0)[:, None]
            )
            rn = np.hypot(ratio[:, 0], ratio[:, 1])
            tmax = np.tan(MAX_TILT)
            ratio *= np.where(rn > tmax, tmax / np.where(rn > 0, rn, 1.0), 1.0)[:, None]
            ratio[~np.isfinite(ratio)] = 0.0
            conf[contact] = p[contact][:, None] * ratio
        total_p = float(p.sum())
        if total_p > 0:
            cop = np.array([np.sum(p * self.x), np.sum(p * self.y)]) / total_p
        else:
            cop = np.zeros(2)
        rx = self.x[contact] - cop[0]
        ry = self.y[contact] - cop[1]
        cq = conf[contact]
        Fc = A * cq.sum(axis=0) if contact.any() else np.zeros(2)
        Mc = A * float(np.sum(rx * cq[:, 1] - ry * cq[:, 0])) if contact.any() else 0.0
        # 4. friction
        fric = np.zeros(p.shape + (2,))
        slipping = np.zeros(p.shape, bool)
        if contact.any():
            brush, contact_m = self._friction(p, contact, conf, rx, ry, A, mu, ft - Fc, mz, Mc)
            fric[contact] = brush.traction
            slipping[contact] = brush.slipping
            slip_fraction = brush.slip_fraction
            gross = brush.gross_slip
            disp, rot = brush.displacement, brush.rotation
            held_t = Fc + brush.force
        else:
            if np.any(ft != 0) or mz != 0:
                raise InputError(
                    "tangential_force/torsion",
                    (ft.tolist(), mz),
                    "zero loads when there is no contact",
                )
            slip_fraction, gross = 0.0, False
            disp, rot = np.zeros(2), 0.0
            held_t, contact_m = np.zeros(2), 0.0
        traction = conf + fric
        fine = np.concatenate([traction, p[..., None]], axis=-1) * A
        forces = pad.bin_to_taxels(fine)
        held_m = self._taxel_torsion(forces)
        self.last_field = ContactField(
            x=self.x,
            y=self.y,
            pressure=p,
            traction=traction,
            conforming=conf,
            friction=fric,
            slipping=slipping,
            face_id=np.asarray(sample.face_id),
            normal_in_pad=n,
            cell_area=A,
        )
        truth = (
            None
            if not with_truth
            else self._truth(
                obj,
                T,
                sol,
                sample,
                forces,
                contact,
                cop,
                mu,
                applied=np.array([ft[0], ft[1], sol.total_force]),
                applied_m=mz,
                held=np.array([held_t[0], held_t[1], sol.total_force]),
                held_m=held_m,
                contact_m=contact_m,
                slip_fraction=slip_fraction,
                gross=gross,
                disp=disp,
                rot=rot,
            )
        )
        frame = TactileFrame(
            forces=forces, pad=pad, timestamp=timestamp, temperature=temperature, truth=truth
        )
        if sensor is None:
            return frame
        if not isinstance(sensor, TactileSensor):
            sensor = TactileSensor(pad, sensor, seed=0 if seed is None else seed)
        elif sensor.pad != pad:
            raise InputError("sensor", sensor.pad.name, f"a sensor of pad {pad.name!r}")
        return sensor.read(frame)

    # ---------------------------------------------------------------------------------
    def _taxel_torsion(self, forces: np.ndarray) -> float:
        """Torsion of taxel forces about their centre of pressure (as TactileFrame.torsion)."""
        c = self._centres
        fn = forces[..., 2]
        tot = float(fn.sum())
        cop = (c * fn[..., None]).sum(axis=(0, 1)) / tot if tot > 0 else np.zeros(2)
        d = c - cop
        return float(np.sum(d[..., 0] * forces[..., 1] - d[..., 1] * forces[..., 0]))

    def _friction(self, p, contact, conf, rx, ry, A, mu, force, mz, Mc):
        """Brush friction whose taxel-level torsion equals the requested ``mz``.

        A 3-axis taxel reports only the force over its area, so the moment the shear
        carries inside each taxel is invisible to the array. The requested torsion is
        taken as the torsion the taxel array reports (about its centre of pressure);
        the physical moment on the contact (returned second, about the fine-grid
        centre of pressure) exceeds it by that within-taxel part. A secant iteration
        on the brush's torsion target finds it (2-3 brush solves).
        """
        pad = self.pad
        k = pad.tangential_stiffness
        pts = np.stack([rx, ry], axis=1)
        pc = p[contact]
        base = np.zeros(p.shape + (3,))
        base[..., :2] = conf
        base[..., 2] = p
        base_t = pad.bin_to_taxels(base) * A
        shear = np.zeros(p.shape + (2,))

        def frame_torsion(sol):
            shear[contact] = sol.traction
            f = base_t.copy()
            f[..., :2] += pad.bin_to_taxels(shear) * A
            return self._taxel_torsion(f)

        target = mz - Mc
        unit = max(mu, 1e-3) * float(pc.sum()) * A  # [N]
        if np.max(np.abs(force)) <= 1e-12 * unit and abs(target) <= 1e-12 * unit * pad.pitch:
            # nothing for friction to carry (a symmetric press)
            zero = BrushSolution.unloaded(len(pc))
            return zero, Mc
        sol = solve_brush_traction(pc, pts, A, mu, k, force, target)
        if not (np.any(force != 0.0) or mz != 0.0):
            return sol, Mc + sol.torsion
        scale = max(abs(mz), mu * float(pc.sum()) * A * pad.pitch, 1e-300)
        m_frame = frame_torsion(sol)
        slope = 1.0
        for _ in range(6):
            err = mz - m_frame
            if sol.gross_slip or abs(err) <= 1e-4 * scale:
                break
            new_target = target + err / slope
            new = solve_brush_traction(pc, pts, A, mu, k, force, new_target, initial=sol)
            m_new = frame_torsion(new)
            if new_target != target and m_new != m_frame:
                slope = (m_new - m_frame) / (new_target - target)
                if not 0.2 < slope < 5.0:
                    slope = 1.0
            target, sol, m_frame = new_target, new, m_new
        return sol, Mc + sol.torsion

    def _truth(
        self,
        obj,
        T,
        sol,
        sample,
        forces,
        contact,
        cop,
        mu,
        *,
        applied,
        applied_m,
        held,
        held_m,
        contact_m,
        slip_fraction,
        gross,
        disp,
        rot,
    ) -> FrameTruth:
        pad = self.pad
        p = sol.pressure
        fid_fine = np.asarray(sample.face_id, dtype=int)
        normals = np.asarray(sample.normal_in_pad, dtype=float)
        taxel_contact = pad.bin_to_taxels(contact.astype(float)) > 0
        faces = np.unique(fid_fine[contact]) if contact.any() else np.zeros(0, int)
        faces = faces[faces >= 0]
        face_id = np.full(pad.shape, -1, dtype=int)
        face_normals: dict[int, np.ndarray] = {}
        if len(faces):
            per_face = np.stack([pad.bin_to_taxels(np.where(fid_fine == f, p, 0.0)) for f in faces])
            best = np.argmax(per_face, axis=0)
            face_id = np.where(taxel_contact & (per_face.max(axis=0) > 0), faces[best], -1)
            for f in faces:
                sel = contact & (fid_fine == f)
                v = (normals[sel] * p[sel][:, None]).sum(axis=0)
                norm = np.linalg.norm(v)
                if norm > 0 and np.all(np.isfinite(v)):
                    face_normals[int(f)] = v / norm
        boxes, box_faces, surface_label = _face_surfaces(face_id, forces[..., 2], face_normals)

        def sampler(x, y):
            smp = obj.shape.surface_below(x, y, T)
            return np.asarray(smp.face_id, dtype=int), np.asarray(smp.normal_in_pad, float)

        resolved_label, resolved_faces, resolved_share = _resolved_surfaces(
            pad, fid_fine, normals, p, contact, faces, face_normals, taxel_contact, sampler
        )
        region_boxes = _contact_regions(taxel_contact, forces[..., 2])
        labels = [obj.name] * len(boxes)
        R = T[:3, :3]
        axis = R @ np.asarray(obj.principal_axis_in_object, dtype=float)
        na = np.linalg.norm(axis)
        axis = axis / na if na > 0 else np.array([1.0, 0.0, 0.0])
        cog = R @ np.asarray(obj.cog_in_object, dtype=float) + T[:3, 3]
        s = float(-cog @ axis)  # grasp point = cog + s·axis (projection of the pad centre)
        return FrameTruth(
            object_name=obj.name,
            transform_object_to_pad=T,
            contact_mask=taxel_contact,
            face_id=face_id,
            boxes=np.array(boxes, dtype=float).reshape(-1, 4),
            box_labels=tuple(labels),
            box_face_ids=np.array(box_faces, dtype=int),
            region_boxes=np.array(region_boxes, dtype=float).reshape(-1, 4),
            face_normals=face_normals,
            axis_angle=float(np.arctan2(axis[1], axis[0])),
            cog_offset=s,
            cog_in_pad=cog,
            cog_offset_in_pad=-s * axis,
            applied_force=applied,
            applied_torsion=float(applied_m),
            held_force=held,
            held_torsion=float(held_m),
            contact_torsion=float(contact_m),
            approach=float(sol.approach),
            contact_area=float(contact.sum()) * self.pad.fine_spacing**2,
            peak_pressure=float(p.max()) if p.size else 0.0,
            centre_of_pressure=cop,
            slip_fraction=float(slip_fraction),
            gross_slip=bool(gross),
            displacement=np.asarray(disp, dtype=float),
            rotation=float(rot),
            friction_coefficient=float(mu),
            region_threshold=REGION_THRESHOLD,
            merge_threshold=MERGE_THRESHOLD,
            surface_label=surface_label,
            resolved_label=resolved_label,
            resolved_face_ids=np.array(resolved_faces, dtype=int),
            resolved_share=resolved_share,
            taxel_forces=np.array(forces, dtype=float),
            solver_iterations=int(sol.iterations),
            solver_converged=bool(sol.converged),
        )


_EIGHT = np.ones((3, 3), dtype=bool)


def _box(mask: np.ndarray) -> tuple[int, int, int, int]:
    rr, cc = np.nonzero(mask)
    return (int(cc.min()), int(rr.min()), int(cc.max()) + 1, int(rr.max()) + 1)


def _face_surfaces(face_id: np.ndarray, fn: np.ndarray, normals: dict) -> tuple[list, list, Any]:
    """Boxes, face ids and per-taxel labels of the force-bearing surfaces.

    The label map (``FrameTruth.surface_label``) holds, per taxel, the index of the
    box (surface) it belongs to, ``-1`` off-contact and for surfaces below
    ``REGION_THRESHOLD`` (no box).
    """
    from scipy import ndimage

    total = float(fn[face_id >= 0].sum())
    if total <= 0.0:
        return [], [], np.full(face_id.shape, -1, dtype=int)
    # one label image of the 8-connected components of every face
    comp = np.zeros(face_id.shape, dtype=int)
    faces_of: list[int] = [-1]
    for f in np.unique(face_id[face_id >= 0]):
        lab, k = ndimage.label(face_id == f, structure=_EIGHT)
        m = lab > 0
        comp[m] = lab[m] + (len(faces_of) - 1)
        faces_of.extend([int(f)] * k)
    n = len(faces_of)
    force = np.bincount(comp.ravel(), weights=fn.ravel(), minlength=n)
    # adjacency of components (8-neighbourhood), from shifted label images
    rows, cols = comp.shape
    codes = []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        c0, c1 = max(0, -dc), cols - max(0, dc)
        a = comp[: rows - dr, c0:c1]
        b = comp[dr:, c0 + dc : c1 + dc]
        sel = (a != b) & (a > 0) & (b > 0)
        lo, hi = np.minimum(a[sel], b[sel]), np.maximum(a[sel], b[sel])
        codes.append(lo * n + hi)
    pairs = np.unique(np.concatenate(codes)).tolist() if codes else []
    nbr: dict[int, set] = {i: set() for i in range(1, n)}
    for code in pairs:
        u, v = divmod(code, n)
        nbr[u].add(v)
        nbr[v].add(u)
    # merge, smallest first, a component into its largest neighbour if it is small
    # (< MERGE_THRESHOLD of the load) or blends smoothly into it (mean face normals
    # closer than BLEND_ANGLE: fillets, rounded corners, flutes)
    mr = _merge_regions(n, nbr, force, faces_of, normals, total)
    merged, alive, tot, per_face = mr.owner[comp], mr.alive, mr.tot, mr.per_face
    boxes, faces = [], []
    label = np.full(face_id.shape, -1, dtype=int)
    for j in sorted(alive, key=lambda j: -tot[j]):
        if tot[j] < REGION_THRESHOLD * total:
            continue
        m = merged == j
        label[m] = len(boxes)
        boxes.append(_box(m))
        faces.append(max(per_face[j], key=per_face[j].get))
    return boxes, faces, label


def _split_blends(fid_fine, normals, p, contact, faces, face_normals):
    """Fine-cell face ids with sub-taxel blends split between the faces they join.

    A face in contact whose mean normal is within ``BLEND_ANGLE`` of two other faces in
    contact that are more than ``BLEND_ANGLE`` apart (a key's rounded edge between two
    flats, a lobe's crest between its flanks) is a blend between them, not a surface
    of its own: each of its cells joins whichever of the two faces has the closer
    normal (the blend is cut along its bisector). Only faces carrying at least
    ``REGION_THRESHOLD`` of the normal force take part (face ids None when no face is
    such a blend). This is the rule of :class:`FrameTruth` ("the two flats of a hex
    key's edge, 60 deg apart, stay two surfaces") applied before the merge, so that a
    rounded edge carrying most of the load cannot chain its two flats into one.
    Returns ``(face ids or None, {blend: (a, b)})``: the split ids and each blend's two
    faces (the boundary-cell split of :func:`_resolved_surfaces` applies the same rule).
    """
    total = float(p[contact].sum())
    if total <= 0.0:
        return None, {}
    share = {int(f): float(p[contact & (fid_fine == f)].sum()) / total for f in faces}
    sig = [f for f in share if share[f] >= REGION_THRESHOLD and f in face_normals]
    cos_b = float(np.cos(BLEND_ANGLE))
    out = None
    blends: dict[int, tuple[int, int]] = {}
    for f in sig:
        nf = face_normals[f]
        near = [a for a in sig if a != f and float(nf @ face_normals[a]) > cos_b]
        pairs = [
            (share[a] + share[b], a, b)
            for i, a in enumerate(near)
            for b in near[i + 1 :]
            if float(face_normals[a] @ face_normals[b]) <= cos_b
        ]
        if not pairs:
            continue
        _, a, b = max(pairs)
        sel = contact & (fid_fine == f)
        if out is None:
            out = fid_fine.copy()
        out[sel] = _closer_face(normals[sel], a, b, face_normals)
        blends[int(f)] = (int(a), int(b))
    return out, blends


def _closer_face(normals, a: int, b: int, face_normals) -> np.ndarray:
    """Per point of a blend between faces ``a`` and ``b``: the one whose mean normal is
    closer to the point's ``normals`` (..., 3) (the blend cut along its bisector)."""
    return np.where(normals @ face_normals[a] >= normals @ face_normals[b], a, b)


#: sub-points per fine-cell side at which the resolved truth splits a cell on the
#: boundary between two surfaces (:func:`_resolved_surfaces`) [-]
BOUNDARY_SUBSAMPLE = 6


def _resolved_surfaces(
    pad, fid_fine, normals, p, contact, faces, face_normals, taxel_contact, sampler=None
):
    """Per-taxel labels and dominant faces of the resolved force-bearing surfaces.

    The merge rule of the boxes applied on the fine grid (physical connectivity, so a
    narrow face crossing the taxel grid diagonally is not cut into fragments): blends
    are first split (:func:`_split_blends`); the surfaces start as the fine cells of
    one face within one 8-connected contact region and, smallest first, a component
    joins its largest neighbour when it carries less than ``MERGE_THRESHOLD`` of the
    normal force or when their dominant faces' mean normals are within
    ``BLEND_ANGLE``. (Starting from the 8-connected components of each face's cells
    instead cut a light hex-key edge, a line thinner than a cell, into four or six
    surfaces where for a stretch one face had no cell: 6 of the 288 hex-key edges of
    ``eval perception --n 480`` seeds 7, 11 and 13. The boxes' taxel rule,
    :func:`_face_surfaces`, keeps the per-face components: the shipped detector was
    trained and is scored on those boxes.)
    A taxel takes the label of the surface carrying most of its normal force;
    surfaces below ``REGION_THRESHOLD`` get label -1. Labels are sorted by force.

    A fine cell on the boundary between two kept surfaces is split between them rather
    than given whole to one: ``sampler(x, y)`` (the object's face ids and normals at
    pad points) is queried at ``BOUNDARY_SUBSAMPLE²`` points of the cell, each point
    takes its face (a blend's point by the closer normal, as above), that face's
    surface among the cell's 8-neighbourhood, and the cell's pressure is shared out in
    proportion (uniform within the cell). Without it a cell straddling an edge goes
    whole to the face at its centre, and a taxel whose centre lies 1/6-1/3 of a pitch
    from a hex key's edge can be given to the far face (its cell nearest the edge, at the
    pressure peak, outweighs the others): 21-23 % of those taxels against 12 % at
    0.1-0.2 pitch (``eval perception`` hex-key edges, seeds 7, 11, 13). None: no split.

    Returns:
        ``(label, dominant faces, share)``: ``share`` is the fraction of each labelled
        taxel's normal force that its surface carries (1 inside a face, about 0.5 on a
        taxel straddling an edge; 0 off-contact).
    """
    from scipy import ndimage

    empty = np.full(pad.shape, -1, dtype=int), [], np.zeros(pad.shape)
    total = float(p[contact].sum())
    if total <= 0.0 or not len(faces):
        return empty
    fid, blends = _split_blends(fid_fine, normals, p, contact, faces, face_normals)
    if fid is None:
        fid = fid_fine
    # one start component per face and connected contact region: a face's cells within
    # one contact are one plane's, even where a contact thinner than a cell leaves
    # that face no cell for a stretch along it (see the docstring)
    region, _ = ndimage.label(contact, structure=_EIGHT)
    comp = np.zeros(fid.shape, dtype=int)
    face_of: list[int] = [-1]
    for f in faces:
        sel = contact & (fid == f)
        for r in np.unique(region[sel]).tolist():
            comp[sel & (region == r)] = len(face_of)
            face_of.append(int(f))
    n = len(face_of)
    flat = comp.ravel()
    force = np.bincount(flat, weights=p.ravel(), minlength=n)
    rows, cols = comp.shape
    codes = []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        c0, c1 = max(0, -dc), cols - max(0, dc)
        a = comp[: rows - dr, c0:c1]
        b = comp[dr:, c0 + dc : c1 + dc]
        sel = (a != b) & (a > 0) & (b > 0)
        codes.append(np.minimum(a[sel], b[sel]) * n + np.maximum(a[sel], b[sel]))
    nbr: dict[int, set] = {i: set() for i in range(1, n)}
    for code in np.unique(np.concatenate(codes)).tolist():
        u, v = divmod(code, n)
        nbr[u].add(v)
        nbr[v].add(u)
    mr = _merge_regions(n, nbr, force, face_of, face_normals, total)
    owner, alive, tot, per_face = mr.owner[comp], mr.alive, mr.tot, mr.per_face
    keep = [j for j in sorted(alive, key=lambda j: -tot[j]) if tot[j] >= REGION_THRESHOLD * total]
    if not keep:
        return empty
    weights = np.stack([(owner == j).astype(float) for j in keep])  # (k, ny, nx) shares
    if sampler is not None and len(keep) > 1:
        _split_boundary_cells(weights, owner, fid, keep, blends, face_normals, pad, sampler)
    per_surf = np.stack([pad.bin_to_taxels(w * p) for w in weights])
    best = np.argmax(per_surf, axis=0)
    top = per_surf.max(axis=0)
    label = np.where(taxel_contact & (top > 0), best, -1)
    share = np.where(label >= 0, top / np.where(top > 0, per_surf.sum(axis=0), 1.0), 0.0)
    dominant = [max(per_face[j], key=per_face[j].get) for j in keep]
    return label.astype(int), dominant, share


def _split_boundary_cells(weights, owner, fid, keep, blends, face_normals, pad, sampler):
    """Share each boundary cell's pressure between the kept surfaces by sub-points, in
    place in ``weights`` (k, ny, nx) (:func:`_resolved_surfaces`)."""
    ny, nx = owner.shape
    idx = {j: i for i, j in enumerate(keep)}
    lab = np.full(owner.shape, -1)
    for j, i in idx.items():
        lab[owner == j] = i  # -1 off the contact (owner 0, never kept)
    pad_lab = np.pad(lab, 1, constant_values=-1)
    pad_fid = np.pad(fid, 1, constant_values=-1)
    mixed = np.zeros(owner.shape, bool)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            nb = pad_lab[1 + dr : 1 + dr + ny, 1 + dc : 1 + dc + nx]
            mixed |= (nb >= 0) & (nb != lab)
    cells = np.argwhere(mixed & (lab >= 0))
    if not len(cells):
        return
    h = pad.fine_spacing
    k = BOUNDARY_SUBSAMPLE
    u = (np.arange(k) + 0.5) / k - 0.5  # sub-point offsets [cells]
    du, dv = np.meshgrid(u * h, u * h)
    X, Y = pad.fine_centers()
    x0, y0 = X[cells[:, 0], cells[:, 1]], Y[cells[:, 0], cells[:, 1]]
    xs = x0[:, None] + du.ravel()[None, :]
    ys = y0[:, None] + dv.ravel()[None, :]
    face, nrm = sampler(xs, ys)  # (m, k²), (m, k², 3)
    for f, (a, b) in blends.items():  # a blend's sub-points by the closer normal
        sel = face == f
        if sel.any():
            face[sel] = _closer_face(nrm[sel], a, b, face_normals)
    for c, (r, q) in enumerate(cells):
        # the surfaces of the cell's neighbourhood, by the face each cell carries
        win_l = pad_lab[r : r + 3, q : q + 3].ravel()
        win_f = pad_fid[r : r + 3, q : q + 3].ravel()
        own = lab[r, q]
        counts = np.zeros(len(keep))
        fc = face[c]
        for ff in np.unique(fc):
            hit = win_l[(win_f == ff) & (win_l >= 0)]
            # the cell's own surface when it carries that face, else a neighbour's
            counts[hit[0] if hit.size and own not in hit else own] += np.count_nonzero(fc == ff)
        weights[:, r, q] = counts / counts.sum()


def _contact_regions(contact: np.ndarray, fn: np.ndarray) -> list:
    """Boxes of the 8-connected contact regions carrying >= REGION_THRESHOLD of the load."""
    from scipy import ndimage

    total = float(fn[contact].sum())
    if total <= 0.0:
        return []
    lab, k = ndimage.label(contact, structure=_EIGHT)
    out = []
    for i in range(1, k + 1):
        m = lab == i
        if float(fn[m].sum()) >= REGION_THRESHOLD * total:
            out.append(_box(m))
    return out


_SIMULATORS = BoundedCache(16)  # pad -> PadSimulator


def _simulator(pad: TactilePad) -> PadSimulator:
    return _SIMULATORS.fetch(pad, PadSimulator, pad)


def simulate(
    pad: TactilePad | str,
    obj: Any,
    transform_object_to_pad: np.ndarray | None = None,
    *,
    normal_force: float | None = None,
    depth: float | None = None,
    tangential_force: Any = (0.0, 0.0),
    torsion: float = 0.0,
    temperature: float = 293.15,
    timestamp: float = 0.0,
    sensor: TactileSensor | FaultConfig | str | None = None,
    seed: int | None = None,
    **pose_kwargs: Any,
) -> TactileFrame:
    """Simulate one tactile frame of ``obj`` pressed on ``pad`` (module docstring: physics).

    Args:
        pad: a :class:`TactilePad` or preset name.
        obj: a catalogue object or its name (:func:`tactile_grasp.objects.get_object`).
        transform_object_to_pad: (4, 4) object pose in the pad frame [m]; ``None``:
            ``obj.pose_on_pad(**pose_kwargs)`` (just touching z = 0).
        normal_force: normal load [N] >= 0 (load control), or
        depth: indentation depth (rigid approach) [m] >= 0 (displacement control);
            neither: ``DEFAULT_NORMAL_FORCE``. The indentation (``depth`` minus the
            first-touch gap, or the approach the load needs minus it) must stay below
            ``INDENTATION_LIMIT`` times ``pad.thickness`` (``IndentationLimitError`` naming
            ``depth`` or ``normal_force``); past one thickness the half-space model
            extrapolates (module docstring).
        tangential_force: (2,) tangential load (fx, fy) the object applies to the pad,
            pad axes [N].
        torsion: torsion the object applies about the pad normal (+z, right handed)
            through the centre of pressure [N·m].
        temperature: pad temperature [K] in ``TEMPERATURE_RANGE`` (200-400 K; only
            the sensor model depends on it).
        timestamp: time of the frame [s].
        sensor: ``None`` (ideal frame), a :class:`TactileSensor` (its state advances)
            or a fault preset / :class:`FaultConfig` (a fresh sensor seeded ``seed``).
        seed: seed of the fault realisation and noise when ``sensor`` is a preset
            (None: 0, so two calls give the same frame). It has no effect with no
            sensor (an ideal frame holds nothing random) or with a ``TactileSensor``
            (seeded when it was made), so code that passes it either way may.
        **pose_kwargs: ``surface``, ``offset`` [m], ``angle`` [rad], ``roll`` [rad],
            ``lateral`` [m] (and ``pad_size``) of ``obj.pose_on_pad``; for a surface
            that needs it (the screwdriver shaft) ``pad_size`` defaults to the pad's.
            Any other keyword (a typo such as ``force=``) raises an ``InputError``
            naming it and listing the accepted ones. ``offset`` and ``lateral`` of a
            catalogue object outside :func:`pose_ranges` (no part of the object could
            lie over the footprint: a value in mm, say) raise an ``OutOfRangeError``
            naming the argument and the range in m.

    Returns:
        :class:`TactileFrame` with :class:`FrameTruth`.
    """
    return _simulator(get_pad(pad)).simulate(
        obj,
        transform_object_to_pad,
        normal_force=normal_force,
        depth=depth,
        tangential_force=tangential_force,
        torsion=torsion,
        temperature=temperature,
        timestamp=timestamp,
        sensor=sensor,
        seed=seed,
        **pose_kwargs,
    )


class _Merged(NamedTuple):
    owner: np.ndarray  # (n,) root region of each region (0: background)
    alive: set  # the root regions
    tot: dict  # root region -> load [N]
    per_face: dict  # root region -> {face id: load [N]}


def _merge_regions(n: int, nbr: dict, force, face_of, face_normals: dict, total: float) -> _Merged:
    """Merge connected face regions into force-bearing surfaces (the boxes' rule).

    Region ``i`` (1..n-1; 0 is the background) with neighbour sets ``nbr``, load
    ``force[i]`` [N] and face ``face_of[i]`` merges, smallest first, into its largest
    neighbour when it carries under ``MERGE_THRESHOLD`` of ``total`` or its dominant
    face's normal is within ``BLEND_ANGLE`` of the neighbour's (fillets, rounded
    corners, flutes). ``nbr`` is updated in place.
    """
    tot = {i: float(force[i]) for i in range(1, n)}
    per_face = {i: {face_of[i]: tot[i]} for i in range(1, n)}
    alive = set(range(1, n))
    parent = list(range(n))
    cos_blend = float(np.cos(BLEND_ANGLE))

    def normal(i: int):
        return face_normals.get(max(per_face[i], key=per_face[i].get))

    def smooth(i: int, j: int) -> bool:
        a, b = normal(i), normal(j)
        return a is not None and b is not None and float(a @ b) > cos_blend

    changed = True
    while changed:
        changed = False
        for i in sorted(alive, key=lambda i: tot[i]):
            small = tot[i] < MERGE_THRESHOLD * total
            cand = [j for j in nbr[i] if small or smooth(i, j)]
            if not cand:
                continue
            j = max(cand, key=lambda j: tot[j])
            tot[j] += tot[i]
            for f, v in per_face[i].items():
                per_face[j][f] = per_face[j].get(f, 0.0) + v
            for k in nbr[i]:
                nbr[k].discard(i)
                if k != j:
                    nbr[k].add(j)
                    nbr[j].add(k)
            nbr[j].discard(j)
            parent[i] = j
            alive.discard(i)
            changed = True
            break

    def root(i: int) -> int:
        while parent[i] != i:
            i = parent[i]
        return i

    return _Merged(np.array([0] + [root(i) for i in range(1, n)]), alive, tot, per_face)
