"""Tactile pad geometry and elastomer: :class:`TactilePad` and its named presets.

A pad is a rectangular array of ``rows × cols`` 3-axis taxels at a square ``pitch``,
under a soft elastomer layer of Young's modulus ``E`` and Poisson's ratio ``nu``
bonded to a rigid finger. Pad frame (CONTRIBUTING.md): origin at the pad centre on
the undeformed elastomer surface, z the outward normal; taxel ``(r, c)`` is centred
at ``x = (c - (cols-1)/2)·pitch``, ``y = (r - (rows-1)/2)·pitch`` and covers the
square of side ``pitch`` around that centre (taxels tile the pad without gaps).

For the elastic contact solve every taxel is split into ``oversample × oversample``
fine cells; the fine grid covers exactly the pad footprint (the sensing area is the
whole elastomer surface that can touch an object).

Presets (``get_pad(name)``):

- ``fingertip_16x16`` (the default): 16 × 16 taxels at 1.0 mm pitch, a 16 mm square
  fingertip, the size of a human fingertip pad and of GelSight-Mini- / uSkin-class
  robot fingertips, with a resolution (1 mm) close to the human two-point threshold
  at the fingertip (~1-2 mm) so that button edges (4-6 mm caps) and tool edges span
  several taxels. Silicone elastomer E = 0.5 MPa, ν = 0.49 (Shore ~A10-A20 cast
  silicones, e.g. Ecoflex/Dragon Skin class, as in the issue), 3 mm thick. Per-taxel
  range 0.5 N normal (0.5 MPa mean pressure on a 1 mm² taxel: above the 0.1-0.45 MPa
  peak pressures that 1-8 N grips of the catalogue objects produce on this pad, so
  that the "2 % of full scale" noise, 0.01 N, stays well below the 0.03-0.2 N that a
  contact taxel carries) and 0.25 N shear (μ·p at the peak pressures). Rim rounded
  with a 1 mm radius.
- ``uskin_4x4``: 4 × 4 taxels at 4.7 mm pitch (18.8 mm square), the layout of the
  XELA uSkin 4×4 3-axis module; 10 N normal / 5 N shear per taxel (order of the
  published uSkin range), silicone skin E = 0.5 MPa, ν = 0.49, 2.5 mm thick, rim
  rounded with a 2 mm radius.
- ``fingertip_32x32``: 32 × 32 taxels at 0.5 mm pitch (16 mm square), a
  camera-based (GelSight-class) resolution for studies of edge detail; 0.125 N
  normal, 0.0625 N shear per taxel (same full-scale pressure as the default pad).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Any

import numpy as np

from .._checks import (
    as_finite_float,
    check_length,
    check_name,
    check_pitch,
    check_positive,
    check_range,
)
from .._pad_grids import PAD_FILES, PAD_GRIDS
from ..exceptions import InputError, OutOfRangeError

__all__ = [
    "TactilePad",
    "PAD_PRESETS",
    "DEFAULT_PAD",
    "get_pad",
    "load_pad",
    "pad_names",
    "register_pad",
    "known_pad",
]


@lru_cache(maxsize=64)
def _taxel_centers(rows: int, cols: int, pitch: float) -> np.ndarray:
    x = (np.arange(cols) - (cols - 1) / 2.0) * pitch
    y = (np.arange(rows) - (rows - 1) / 2.0) * pitch
    xx, yy = np.meshgrid(x, y)
    out = np.stack([xx, yy], axis=-1)
    out.setflags(write=False)
    return out


#: thickest elastomer layer [m]: fingertip pads are a few mm (the presets 2.5-3 mm); 5 cm
#: still takes any soft finger and refuses a thickness in mm typed as m (3 for 3 mm)
MAX_PAD_THICKNESS = 0.05

#: softest elastomer [Pa]: the softest cast silicones and gels are tens of kPa (the
#: presets 0.5 MPa); 1 kPa still takes them and refuses a modulus in MPa (0.5)
MIN_PAD_MODULUS = 1e3


def _check_int(name: str, value: Any, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputError(name, value, f"an integer in [{low}, {high}]")
    out = int(value)
    if not low <= out <= high:
        raise InputError(name, value, f"an integer in [{low}, {high}]")
    return out


@dataclass(frozen=True)
class TactilePad:
    """A rows × cols array of 3-axis taxels under an elastomer layer.

    Attributes:
        name: preset or user name.
        rows: taxel rows (along pad y), >= 1.
        cols: taxel columns (along pad x), >= 1.
        pitch: taxel pitch [m] (centre-to-centre, and the side of a taxel's area).
        E: elastomer Young's modulus [Pa], at least ``MIN_PAD_MODULUS`` (1 kPa).
        nu: elastomer Poisson's ratio [-], in [0, 0.5).
        thickness: elastomer thickness [m], at most ``MAX_PAD_THICKNESS`` (5 cm); sets
            the tangential (brush) stiffness G/thickness of the friction model.
        normal_range: per-taxel full-scale compressive force [N].
        shear_range: per-taxel full-scale tangential force, each axis [N].
        oversample: fine cells per taxel per axis for the elastic solve (>= 1).
        edge_radius: radius [m] of the elastomer's rounded rim (0: a sharp edge). The
            surface is flat up to ``edge_radius`` from the border and then follows a
            quarter circle down to ``edge_radius`` below z = 0 at the border, like a
            moulded fingertip pad (and like the crowning of a roller: it avoids the
            rigid-punch pressure singularity that a long object overhanging a sharp pad
            edge would produce in the half-space model).
    """

    name: str
    rows: int
    cols: int
    pitch: float
    E: float
    nu: float
    thickness: float
    normal_range: float
    shear_range: float
    oversample: int = 3
    edge_radius: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InputError("name", self.name, "a non-empty string")
        set_ = object.__setattr__
        set_(self, "rows", _check_int("rows", self.rows, 1, 4096))
        set_(self, "cols", _check_int("cols", self.cols, 1, 4096))
        set_(self, "oversample", _check_int("oversample", self.oversample, 1, 64))
        set_(self, "pitch", check_pitch("pitch", self.pitch))
        set_(self, "E", check_positive("E", self.E, "Pa"))
        if self.E < MIN_PAD_MODULUS:  # 0.5 for 0.5 MPa: a pad a million times too soft
            raise OutOfRangeError(
                "E",
                self.E,
                f"an elastomer's Young's modulus in Pa (at least {MIN_PAD_MODULUS:g} Pa)",
                f"given in MPa? {self.E:g} MPa = {self.E * 1e6:g} Pa",
            )
        nu = as_finite_float("nu", self.nu)
        if not 0.0 <= nu < 0.5:  # one answer for -0.1 and 0.5 ("[0.0, 0.5]" for -0.1)
            raise OutOfRangeError("nu", self.nu, "a Poisson's ratio in [0, 0.5)")
        set_(self, "nu", nu)
        set_(
            self,
            "thickness",
            check_length("thickness", self.thickness, MAX_PAD_THICKNESS, "an elastomer thickness"),
        )
        set_(self, "normal_range", check_positive("normal_range", self.normal_range, "N"))
        set_(self, "shear_range", check_positive("shear_range", self.shear_range, "N"))
        half = 0.5 * min(self.rows, self.cols) * self.pitch
        set_(self, "edge_radius", check_range("edge_radius", self.edge_radius, 0.0, half, unit="m"))

    # --- geometry -------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        return (self.rows, self.cols)

    @property
    def size(self) -> tuple[float, float]:
        """Pad footprint (width along x, height along y) [m]."""
        return (self.cols * self.pitch, self.rows * self.pitch)

    @property
    def taxel_area(self) -> float:
        """Area of one taxel [m²]."""
        return self.pitch * self.pitch

    @property
    def full_scale(self) -> np.ndarray:
        """Per-axis full scale (shear, shear, normal) [N], shape (3,)."""
        return np.array([self.shear_range, self.shear_range, self.normal_range])

    def taxel_centers(self) -> np.ndarray:
        """Taxel centres in the pad frame [m], shape (rows, cols, 2) holding (x, y)."""
        return _taxel_centers(self.rows, self.cols, self.pitch).copy()

    def taxel_of_point(self, x: float, y: float) -> tuple[float, float]:
        """Continuous taxel coordinates (column, row) of pad point (x, y) [m].

        Taxel ``(r, c)`` covers ``[c, c+1) × [r, r+1)`` (the box convention).
        """
        return (x / self.pitch + self.cols / 2.0, y / self.pitch + self.rows / 2.0)

    @property
    def fine_spacing(self) -> float:
        """Side of one fine cell of the elastic solve [m]."""
        return self.pitch / self.oversample

    @property
    def fine_shape(self) -> tuple[int, int]:
        """(ny, nx) of the fine grid."""
        return (self.rows * self.oversample, self.cols * self.oversample)

    def fine_centers(self) -> tuple[np.ndarray, np.ndarray]:
        """Fine-cell centres (X, Y) [m], each of shape ``fine_shape``."""
        h = self.fine_spacing
        ny, nx = self.fine_shape
        x = (np.arange(nx) + 0.5) * h - self.size[0] / 2.0
        y = (np.arange(ny) + 0.5) * h - self.size[1] / 2.0
        return np.meshgrid(x, y)

    def surface_drop(self) -> np.ndarray:
        """(ny, nx) depth of the undeformed elastomer surface below z = 0 [m] (rim)."""
        X, Y = self.fine_centers()
        R = self.edge_radius
        out = np.zeros(X.shape)
        if R <= 0.0:
            return out
        for coord, half in ((X, self.size[0] / 2), (Y, self.size[1] / 2)):
            s = np.clip(np.abs(coord) - (half - R), 0.0, R)
            out += R - np.sqrt(R * R - s * s)
        return out

    def bin_to_taxels(self, fine: np.ndarray) -> np.ndarray:
        """Sum a fine-grid field (ny, nx, ...) over each taxel → (rows, cols, ...)."""
        k = self.oversample
        if fine.shape[:2] != self.fine_shape:
            from ..exceptions import ShapeError

            raise ShapeError("fine", fine.shape, f"{self.fine_shape} + (...)")
        rows = fine[0::k]
        for i in range(1, k):  # strided adds: several times faster than reshape-sum
            rows = rows + fine[i::k]
        out = rows[:, 0::k]
        for j in range(1, k):
            out = out + rows[:, j::k]
        return out

    # --- elastomer ------------------------------------------------------------------
    @property
    def shear_modulus(self) -> float:
        """G = E / (2(1 + ν)) [Pa]."""
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def tangential_stiffness(self) -> float:
        """Brush (tangential Winkler) stiffness per unit area, G / thickness [Pa/m]."""
        return self.shear_modulus / self.thickness

    def with_(self, **changes: Any) -> TactilePad:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict:
        """JSON-friendly description (SI units)."""
        return {
            "name": self.name,
            "rows": self.rows,
            "cols": self.cols,
            "pitch_m": self.pitch,
            "E_Pa": self.E,
            "nu": self.nu,
            "thickness_m": self.thickness,
            "normal_range_N": self.normal_range,
            "shear_range_N": self.shear_range,
            "oversample": self.oversample,
            "edge_radius_m": self.edge_radius,
        }

    def differences(self, other: TactilePad, *, skip: tuple[str, ...] = ()) -> list[str]:
        """The :meth:`to_dict` keys, the name aside, in which ``other`` differs from this
        pad, each as ``"key mine -> theirs"`` (an empty list: the same pad under
        any name); ``skip``: keys not to compare (e.g. ``"oversample"``, the
        simulator's resolution, no property of a real pad)."""
        mine, theirs = self.to_dict(), other.to_dict()
        return [
            f"{k} {mine[k]:g} -> {theirs[k]:g}"
            for k in mine
            if k != "name" and k not in skip and mine[k] != theirs[k]
        ]

    @classmethod
    def from_dict(cls, data: Any, name: str = "pad") -> TactilePad:
        """The pad a :meth:`to_dict` record describes (SI units, its keys; ``oversample``
        and ``edge_radius_m`` may be left out for their defaults). A missing or unknown
        key is an :class:`InputError` naming ``name`` and the key, and every value is
        checked as the constructor checks it."""
        if not isinstance(data, dict):
            raise InputError(name, data, "a dict of TactilePad.to_dict() keys")
        unknown = sorted(set(data) - set(_RECORD_KEYS))
        if unknown:
            import difflib

            close = difflib.get_close_matches(str(unknown[0]), _RECORD_KEYS, n=1, cutoff=0.5)
            raise InputError(
                f"{name}[{unknown[0]!r}]",
                data[unknown[0]],
                f"only the keys {', '.join(_RECORD_KEYS)} (SI units, as TactilePad.to_dict())",
                f"did you mean {close[0]!r}?" if close else "",
            )
        missing = [k for k in _RECORD_KEYS if k not in data and k not in _RECORD_OPTIONAL]
        if missing:
            raise InputError(
                name,
                f"<record without {', '.join(missing)}>",
                f"the keys {', '.join(k for k in _RECORD_KEYS if k not in _RECORD_OPTIONAL)}",
            )
        kw = {field: data[key] for key, field in _RECORD_KEYS.items() if key in data}
        try:
            return cls(**kw)
        except InputError as exc:  # the record's key, not the field's
            key = next((k for k, f in _RECORD_KEYS.items() if f == exc.argument), None)
            if key is None:
                raise
            raise InputError(f"{name}[{key!r}]", exc.value, exc.expected, exc.detail) from exc


#: :meth:`TactilePad.to_dict`'s keys -> the fields they hold
_RECORD_KEYS = {
    "name": "name",
    "rows": "rows",
    "cols": "cols",
    "pitch_m": "pitch",
    "E_Pa": "E",
    "nu": "nu",
    "thickness_m": "thickness",
    "normal_range_N": "normal_range",
    "shear_range_N": "shear_range",
    "oversample": "oversample",
    "edge_radius_m": "edge_radius",
}
_RECORD_OPTIONAL = ("oversample", "edge_radius_m")


def load_pad(path: Any) -> TactilePad:
    """The pad a JSON file describes: one object with :meth:`TactilePad.to_dict`'s keys
    (SI units), e.g. ``{"name": "my_pad", "rows": 8, "cols": 8, "pitch_m": 0.002,
    "E_Pa": 5e5, "nu": 0.49, "thickness_m": 0.003, "normal_range_N": 2.0,
    "shear_range_N": 1.0}``. Write one with ``json.dump(pad.to_dict(), f)``. The pad is
    not registered (:func:`register_pad` does that).

    Raises:
        InputError: naming ``path`` when the file is missing or is not such a JSON
            object, or naming the key whose value the pad refuses.
    """
    import json
    from pathlib import Path

    p = Path(path)
    if not p.is_file():
        raise InputError("path", str(path), "an existing pad file (JSON)")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError("path", str(path), "a JSON file of one pad", str(exc)) from exc
    return TactilePad.from_dict(data, name=p.name)


#: Name of the default pad preset.
DEFAULT_PAD = "fingertip_16x16"


def _grid(name: str) -> dict:
    rows, cols, pitch = PAD_GRIDS[name]
    return {"rows": rows, "cols": cols, "pitch": pitch}


#: the presets, on the grids of ``tactile_grasp._pad_grids.PAD_GRIDS`` (which the hand
#: package checks hand files against); add a pad of your own with :func:`register_pad`
PAD_PRESETS: dict[str, TactilePad] = {
    "fingertip_16x16": TactilePad(
        name="fingertip_16x16",
        **_grid("fingertip_16x16"),
        E=0.5e6,
        nu=0.49,
        thickness=3.0e-3,
        normal_range=0.5,
        shear_range=0.25,
        oversample=3,
        edge_radius=1.0e-3,
    ),
    "uskin_4x4": TactilePad(
        name="uskin_4x4",
        **_grid("uskin_4x4"),
        E=0.5e6,
        nu=0.49,
        thickness=2.5e-3,
        normal_range=10.0,
        shear_range=5.0,
        oversample=10,
        edge_radius=2.0e-3,
    ),
    "fingertip_32x32": TactilePad(
        name="fingertip_32x32",
        **_grid("fingertip_32x32"),
        E=0.5e6,
        nu=0.49,
        thickness=3.0e-3,
        normal_range=0.125,
        shear_range=0.0625,
        oversample=2,
        edge_radius=1.0e-3,
    ),
}


def register_pad(pad: TactilePad) -> TactilePad:
    """Add a pad of your own to :data:`PAD_PRESETS` under ``pad.name``, so that
    :func:`get_pad` and hand files (``"preset": pad.name``, checked by the hand package
    when the file is read) know it. Registering the same pad again is a no-op; a name
    another pad already has is an :class:`InputError`."""
    if not isinstance(pad, TactilePad):
        raise InputError("pad", pad, "a TactilePad")
    old = PAD_PRESETS.get(pad.name)
    if old is None and pad.name in PAD_FILES:  # a hand file's pad file names it
        old = _file_pad(pad.name)
    if old is not None and old != pad:
        raise InputError("pad.name", pad.name, "a name no other preset has", f"{old!r} has it")
    PAD_PRESETS[pad.name] = pad
    PAD_GRIDS[pad.name] = (pad.rows, pad.cols, pad.pitch)
    return pad


def _file_pad(name: str) -> TactilePad:
    """The pad of the pad file a hand file named as a preset (``PAD_FILES[name]``), as
    the hand package read its grid."""
    path = PAD_FILES[name]
    pad = load_pad(path)
    if pad.name != name or (pad.rows, pad.cols, pad.pitch) != PAD_GRIDS.get(name):
        raise InputError("pad", name, f"the pad of its file {path} (it changed since)")
    return pad


def known_pad(name: Any) -> TactilePad | None:
    """The pad called ``name`` when one is known (a preset, a registered pad, or the pad
    file a hand file named), else None: :func:`get_pad` without the error."""
    if not isinstance(name, str) or (name not in PAD_PRESETS and name not in PAD_FILES):
        return None
    return get_pad(name)


def pad_names() -> list[str]:
    """Names of the pad presets."""
    return sorted(PAD_PRESETS)


def get_pad(name: str | TactilePad = DEFAULT_PAD) -> TactilePad:
    """The pad preset called ``name`` (a :class:`TactilePad` is returned as is).

    Raises:
        UnknownNameError: listing the valid preset names.
    """
    if isinstance(name, TactilePad):
        return name
    if isinstance(name, str) and name not in PAD_PRESETS and name in PAD_FILES:
        # a pad file a hand file named: read whole on first use, then a preset
        return register_pad(_file_pad(name))
    check_name("pad", name, PAD_PRESETS)
    return PAD_PRESETS[name]
