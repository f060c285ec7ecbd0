"""Tactile pads mounted on fingertips, and the hand files that place them.

A hand file (``robots/<hand>.pads.json``) names the URDF of a hand, and for each
fingertip pad: the link it is fixed to, the :class:`~tactile_grasp.sensor.TactilePad`
preset it uses, its size, and its frame relative to the link. Optionally it overrides
joint torque limits (``{"joint": limit}``, ``"*"`` for every joint the file does not
name) and gives a home configuration.

``preset`` is required in every pad entry of a hand file (and of the pad dicts given
to ``Hand.from_urdf``): it fixes the pad's taxel grid, the shape of its frames and the
planner's reading checks, so a pad left without one must not quietly become a
``fingertip_16x16`` next to pads that name another. It must name a preset of
``tactile_grasp.sensor.PAD_PRESETS`` when the entry is read (a typo is refused there,
naming the file and the pad, not deep in the planner); a pad of your own is named by its
pad file (``"preset": "my_pad.json"``, ``TactilePad.to_dict()``'s keys, relative to the
hand file's folder, or to the working directory in the pad dicts given to
``Hand.from_urdf``: its grid is read here and registered under the pad's name, which
no preset may have; the sensor reads the whole pad from the file on first use), or
registered with ``tactile_grasp.sensor.register_pad`` before the hand is loaded. (The names and
grids are read from ``tactile_grasp._pad_grids``: this floor never imports the sensor.) Only :class:`PadMount` built directly in Python
keeps the default ``DEFAULT_PAD`` (``fingertip_16x16``), which its signature shows.

Pad frame (CONTRIBUTING): origin at the pad centre on the undeformed elastomer surface,
x and y in the pad plane, z the pad's outward normal (towards the object). In the file it
is given by ``xyz`` [m] (origin in the link frame; default the link origin; within
:data:`MAX_PAD_OFFSET` of it, so a value in mm is refused) and the link-frame directions
of its ``z_axis`` and ``x_axis`` (both or neither, which keeps the link's axes; y = z ×
x). ``x_axis`` must lie in the pad plane within :data:`MAX_AXIS_TILT` rad (only that
much is projected away: more is a wrong axis, and the error gives the nearest in-plane
direction). ``size`` [m] is optional and must match the preset's own size within
:data:`SIZE_TOLERANCE` (the preset's taxel grid fixes it; the preset's value is kept).

Keys: a pad entry takes ``name``, ``link``, ``preset``, ``size``, ``xyz``, ``z_axis``,
``x_axis`` (:data:`PAD_KEYS`), a file ``hand``, ``urdf``, ``pads``, ``torque_limits``,
``home`` (:data:`FILE_KEYS`); free text goes in ``description`` or a key ending in
``_note`` (a file's ``units`` too). Any other key is refused by name (a misspelled ``x_axs`` would
otherwise leave x at its default and turn the pad 90 degrees), and so are a preset's
own fields (``rows``, ``cols``, ``pitch``, ...), which the preset alone sets.

Locating files: the project's ``robots/`` folder is found next to the package source
(a checkout, an editable install), or where an installed wheel put it
(``<prefix>/share/tactile_grasp/robots``, read from the distribution's file list, so a
``pip install --user`` is found too); ``TACTILE_GRASP_ROBOTS`` overrides both. A URDF given as ``{"package": ..., "path":
...}`` is looked up in an installed data package (example-robot-data), never copied.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from .._checks import (
    as_array,
    as_finite_float,
    check_name,
    check_nonnegative,
    check_pitch,
    check_point_within,
    check_positive,
)
from .._pad_grids import PAD_FIELDS, PAD_FILES, PAD_GRIDS, grid_size
from ..exceptions import InputError, OutOfRangeError, UnknownNameError
from .errors import HandFileError

__all__ = [
    "PadMount",
    "HandFile",
    "robots_dir",
    "robots_search_path",
    "available_hands",
    "hand_file_path",
    "is_hand_file_path",
    "read_hand_file",
    "find_data_package_file",
    "pad_rotation_from_axes",
]


#: keys of a pad entry; free text goes in ``description`` or a key ending in ``_note``
PAD_KEYS = ("name", "link", "preset", "size", "xyz", "z_axis", "x_axis", "description")
#: keys of a hand file (free text: ``description``, ``units`` or a key ending in ``_note``)
FILE_KEYS = ("hand", "description", "units", "urdf", "torque_limits", "home", "pads")


def _check_keys(name: str, data: Mapping[str, Any], valid: tuple[str, ...]) -> None:
    """Every key of ``data`` in ``valid`` (or a free-text ``*_note``), else an
    :class:`UnknownNameError` naming it: a misspelled key ("x_axs") is not left out."""
    for key in data:
        if key in valid or (isinstance(key, str) and key.endswith("_note")):
            continue
        if valid is PAD_KEYS and key in PAD_FIELDS:
            raise InputError(
                f"{name}{key}",
                data[key],
                "no such key in a pad entry",
                "the taxel grid and the elastomer are the preset's: name a preset, or "
                "register your TactilePad with tactile_grasp.sensor.register_pad first",
            )
        raise UnknownNameError(f"{name}key", key, [*valid, "<anything>_note"])


def _where(where: Any) -> Any:
    """The file a pad entry came from, or what names pad dicts given in Python."""
    return "(the pads argument)" if where is None else where


_OWN_PAD = "a pad of your own: tactile_grasp.sensor.register_pad(TactilePad(...)) first"


def _pad_file_preset(name: str, value: str, where: Any) -> str:
    """A pad entry's ``preset`` that is a pad file (``*.json``, relative to the hand
    file's folder, ``where``; to the working directory when ``where`` is None): its grid registered in ``PAD_GRIDS`` under the pad's name and the
    file in ``PAD_FILES`` (the sensor reads the whole pad from it); returns the name.
    Only the grid is read here (this floor never imports the sensor); the sensor checks
    the rest of the file when the pad is first used."""
    base = Path(where).parent if isinstance(where, (str, os.PathLike)) else Path.cwd()
    path = (base / value).resolve()
    try:
        data = json.loads(path.read_text())
    except OSError as exc:
        raise InputError(name, value, "an existing pad file (JSON)", f"{path}: {exc}") from exc
    except json.JSONDecodeError as exc:
        raise InputError(name, value, "a pad file of JSON", f"{path}: {exc}") from exc
    want = "a pad file of TactilePad.to_dict()'s keys (name, rows, cols, pitch_m, ...)"
    if not isinstance(data, dict) or not all(k in data for k in ("name", "rows", "cols")):
        raise InputError(name, value, want, str(path))
    pad_name = data["name"]
    if not isinstance(pad_name, str) or not pad_name:
        raise InputError(f"{name} ({path}) name", pad_name, "a non-empty pad name")
    if "pitch_m" not in data:
        raise InputError(name, value, want, f"{path}: no 'pitch_m'")
    # checked as TactilePad checks them (a pad file's 8.5 or "8" rows is no 8-row grid)
    for k in ("rows", "cols"):
        v = data[k]
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 4096:
            raise InputError(f"{name} ({path}) {k}", v, "an integer in [1, 4096] (taxels)")
    rows, cols = data["rows"], data["cols"]
    pitch = check_pitch(f"{name} ({path}) pitch_m", data["pitch_m"])
    other = PAD_FILES.get(pad_name)
    if other is None and pad_name in PAD_GRIDS:
        raise InputError(
            f"{name} ({path}) name",
            pad_name,
            "a name no preset or registered pad has (the file would be another pad under "
            "it): rename the pad in its file",
        )
    if other is not None and other != str(path):
        raise InputError(
            f"{name} ({path}) name", pad_name, f"a name no other pad file has ({other} has it)"
        )
    old = PAD_GRIDS.get(pad_name) if other is not None else None
    if old is not None and old != (rows, cols, pitch):
        # the file's grid changed since this process first read it: the hands loaded
        # then (and the sensor's pad, once read) keep the old one
        raise InputError(
            f"{name} ({path}) grid",
            f"{rows}x{cols} at {pitch * 1e3:g} mm",
            f"the grid of pad {pad_name!r} when its file was first read in this process "
            f"({old[0]}x{old[1]} at {old[2] * 1e3:g} mm): restart, or give the edited pad "
            "a new name",
        )
    PAD_GRIDS[pad_name] = (rows, cols, pitch)
    PAD_FILES[pad_name] = str(path)
    return pad_name


@contextmanager
def _pad_files_undone_on_failure() -> Iterator[None]:
    """Undo, if the block raises, the pad files it registered (``PAD_GRIDS`` and
    ``PAD_FILES`` as they were): a hand load that fails after reading a pad file must
    not leave that pad known to the process (a later, fixed or moved copy of the file
    would be refused as another file of the same name)."""
    grids, files = dict(PAD_GRIDS), dict(PAD_FILES)
    try:
        yield
    except BaseException:
        for table, before in ((PAD_GRIDS, grids), (PAD_FILES, files)):
            for key in [k for k in table if k not in before]:
                del table[key]
        raise


def _check_preset(name: str, value: Any) -> str:
    """``value`` must name a pad preset (``tactile_grasp._pad_grids.PAD_GRIDS``, which
    ``tactile_grasp.sensor.register_pad`` extends; looked up now)."""
    if not isinstance(value, str):
        raise InputError(
            name, value, "a pad preset name, one of " + ", ".join(sorted(PAD_GRIDS)), _OWN_PAD
        )
    return check_name(name, value, PAD_GRIDS, _OWN_PAD)


#: a ``size`` may differ from its preset's by this much [m] (decimals); the preset's wins
SIZE_TOLERANCE = 1e-5
#: farthest a pad origin may lie from its link's origin [m]: a fingertip pad sits a few
#: cm from its link frame, the largest hands are about 0.3 m long; a value typed in mm
#: lies 1000 times too far (``"xyz": [0, 0, 45]`` put the pad 45 m away)
MAX_PAD_OFFSET = 0.5
#: largest angle [rad] between ``x_axis`` and the pad plane that is projected away: the
#: rounding of typed decimals (4 digits: ~1e-4); more is a wrong z or x axis
MAX_AXIS_TILT = 1e-3


def _check_size(name: str, value: Any, preset: str) -> tuple[float, float]:
    """The preset's size when ``value`` (two lengths [m]) matches it within
    :data:`SIZE_TOLERANCE` or is ``None``; else an error naming ``name``."""
    rows, cols, pitch = PAD_GRIDS[preset]
    want = grid_size(preset)
    if value is None:
        return want
    expected = f"[x, y] in m, the size of preset {preset!r}: [{want[0]:g}, {want[1]:g}]"
    arr = as_array(name, value)
    if arr.shape != (2,):
        raise InputError(name, value, expected)
    got = [check_positive(f"{name}[{i}]", v, "m") for i, v in enumerate(arr)]
    if max(abs(g - w) for g, w in zip(got, want)) > SIZE_TOLERANCE:
        hint = (
            f"the preset's {cols} x {rows} taxels at {pitch * 1e3:g} mm pitch fix "
            "it; leave 'size' out to take it"
        )
        if max(abs(1e-3 * g - w) for g, w in zip(got, want)) <= SIZE_TOLERANCE:
            hint = f"given in mm? {got[0]:g} x {got[1]:g} mm = {want[0]:g} x {want[1]:g} m; " + hint
        raise OutOfRangeError(name, value, f"{expected} within {SIZE_TOLERANCE:g} m", hint)
    return want


def _no_bools(name: str, value: Any) -> Any:
    """A hand file's vector given as JSON booleans (``[true, 0, 0]``: 1 and 0 to numpy)
    is no vector: refused, naming it."""
    if isinstance(value, bool) or (
        isinstance(value, (list, tuple)) and any(isinstance(v, bool) for v in value)
    ):
        raise InputError(name, value, "numbers (true/false are no coordinates)")
    return value


def _check_offset(name: str, value: Any) -> np.ndarray:
    """A pad origin [m] in its link frame, within :data:`MAX_PAD_OFFSET` of the link's."""
    return check_point_within(name, _no_bools(name, value), MAX_PAD_OFFSET, "the link origin", (3,))


def _rotation(zname: str, z_axis: Any, xname: str, x_axis: Any, max_tilt: float) -> np.ndarray:
    z = as_array(zname, _no_bools(zname, z_axis), (3,))
    x = as_array(xname, _no_bools(xname, x_axis), (3,))
    nz, nx = float(np.linalg.norm(z)), float(np.linalg.norm(x))
    if nz < 1e-12:
        raise InputError(zname, z_axis, "a non-zero 3-vector")
    if nx < 1e-12:
        raise InputError(xname, x_axis, "a non-zero 3-vector")
    z = z / nz
    x = x / nx
    tilt = float(np.arcsin(min(1.0, abs(float(np.dot(x, z))))))
    x = x - np.dot(x, z) * z
    if tilt > max_tilt:
        detail = f"{np.degrees(tilt):.3g} deg off the plane"
        if np.linalg.norm(x) > 1e-9:
            near = x / np.linalg.norm(x)
            detail += f"; the in-plane direction nearest to it is {np.round(near, 4).tolist()}"
        raise InputError(
            xname,
            x_axis,
            f"a direction in the pad plane (normal to {zname.rsplit(' ', 1)[-1]} "
            f"{np.round(z, 4).tolist()}) within {max_tilt:g} rad",
            detail,
        )
    x = x / np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def pad_rotation_from_axes(
    z_axis: Any, x_axis: Any, name: str = "pad", max_tilt: float = MAX_AXIS_TILT
) -> np.ndarray:
    """Rotation (3, 3) whose columns are the pad's x, y, z axes in the link frame.

    Both axes are normalised, and ``x_axis`` is projected onto the plane normal to
    ``z_axis``, but only when it lies within ``max_tilt`` [rad] of that plane (the
    rounding of typed decimals): an ``x_axis`` farther off means a wrong z or x axis
    (the pad would be turned by an angle nobody wrote) and is an :class:`InputError`
    that says how far off it is and gives the nearest in-plane direction.
    """
    return _rotation(
        f"{name}.z_axis", z_axis, f"{name}.x_axis", x_axis, check_nonnegative("max_tilt", max_tilt)
    )


@dataclass(frozen=True)
class PadMount:
    """One tactile pad fixed to a fingertip link.

    Attributes:
        name: pad name (``"index"``, ``"left"``, ...).
        link: URDF link (Pinocchio body frame) that carries the pad.
        preset: name of the ``TactilePad`` preset (``tactile_grasp.sensor.get_pad``); it
            must be a preset (or registered with ``tactile_grasp.sensor.register_pad``)
            when the mount is built.
        size: pad extent along its x and y axes [m]: the preset's (``None``, the default,
            takes it; another value must match it within :data:`SIZE_TOLERANCE`, as the
            preset's taxel grid fixes it).
        position_in_link: pad origin in the link frame [m], shape (3,), within
            :data:`MAX_PAD_OFFSET` of the link origin.
        rotation_pad_to_link: rotation (3, 3) mapping pad-frame vectors to link-frame
            vectors; its z column is the outward normal.
    """

    name: str
    link: str
    preset: str = "fingertip_16x16"
    size: tuple[float, float] | None = None
    position_in_link: np.ndarray = None  # type: ignore[assignment]
    rotation_pad_to_link: np.ndarray = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InputError("name", self.name, "a non-empty pad name")
        if not isinstance(self.link, str) or not self.link:
            raise InputError("link", self.link, "a non-empty link name")
        _check_preset("preset", self.preset)
        pos = np.zeros(3) if self.position_in_link is None else self.position_in_link
        pos = _check_offset("position_in_link", pos).copy()
        rot = np.eye(3) if self.rotation_pad_to_link is None else self.rotation_pad_to_link
        rot = as_array("rotation_pad_to_link", rot, (3, 3)).copy()
        if not np.allclose(rot.T @ rot, np.eye(3), atol=1e-9) or np.linalg.det(rot) < 0:
            raise InputError(
                "rotation_pad_to_link", rot.tolist(), "a proper rotation matrix (R^T R = I, det 1)"
            )
        size = _check_size("size", self.size, self.preset)
        pos.flags.writeable = False
        rot.flags.writeable = False
        object.__setattr__(self, "position_in_link", pos)
        object.__setattr__(self, "rotation_pad_to_link", rot)
        object.__setattr__(self, "size", size)

    @property
    def transform_pad_to_link(self) -> np.ndarray:
        """4×4 homogeneous transform mapping pad-frame points to link-frame points."""
        out = np.eye(4)
        out[:3, :3] = self.rotation_pad_to_link
        out[:3, 3] = self.position_in_link
        return out

    @property
    def half_diagonal(self) -> float:
        """Half the pad diagonal [m] (radius of the circle that holds the pad)."""
        return 0.5 * float(np.hypot(*self.size))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: Any = None) -> PadMount:
        """Build from a hand-file entry (keys: name, link, preset, size, xyz, z_axis, x_axis).

        ``name``, ``link`` and ``preset`` are required (module docstring); ``where`` (the
        hand file) is named in the errors, with the pad.
        """
        try:
            name = data["name"]
            link = data["link"]
        except (KeyError, TypeError) as exc:
            raise HandFileError(
                _where(where), f"pad entry {data!r} needs 'name' and 'link'"
            ) from exc
        if not isinstance(name, str) or not name:
            raise InputError(f"{_where(where)}: pad name", name, "a non-empty pad name")
        ctx = f"{where}: pad {name!r} " if where is not None else f"pad {name!r} "
        if not isinstance(link, str) or not link:
            raise InputError(f"{ctx}link", link, "a non-empty link name")
        _check_keys(ctx, data, PAD_KEYS)
        if "preset" not in data:
            raise HandFileError(
                _where(where),
                f"pad {name!r} has no 'preset': expected one of {', '.join(sorted(PAD_GRIDS))} "
                "(required in every pad entry: it fixes the taxel grid; there is no default)",
            )
        preset = data["preset"]
        if isinstance(preset, str) and preset.lower().endswith(".json"):
            preset = _pad_file_preset(f"{ctx}preset", preset, where)
        preset = _check_preset(f"{ctx}preset", preset)
        if ("z_axis" in data) != ("x_axis" in data):
            given, missing = ("z_axis", "x_axis") if "z_axis" in data else ("x_axis", "z_axis")
            raise HandFileError(
                _where(where),
                f"pad {name!r} gives {given!r} but no {missing!r}: give both (the pad's "
                "outward normal and its x direction, in the link frame) or neither (the "
                "link's own axes)",
            )
        rot = _rotation(
            f"{ctx}z_axis",
            data.get("z_axis", (0.0, 0.0, 1.0)),
            f"{ctx}x_axis",
            data.get("x_axis", (1.0, 0.0, 0.0)),
            MAX_AXIS_TILT,
        )
        return cls(
            name=name,
            link=link,
            preset=preset,
            size=_check_size(f"{ctx}size", data.get("size"), preset),
            position_in_link=_check_offset(f"{ctx}xyz", data.get("xyz", (0.0, 0.0, 0.0))),
            rotation_pad_to_link=rot,
        )


@dataclass(frozen=True)
class HandFile:
    """A parsed hand file.

    Attributes:
        name: hand name.
        path: the file it was read from.
        urdf_path: resolved URDF path.
        package_dirs: folders that resolve ``package://`` mesh URIs of the URDF.
        pads: the pad mounts.
        torque_limits: overrides ``{joint name or "*": limit}`` [N m, or N if prismatic].
        home: optional home configuration ``{joint name: value}`` [rad or m].
    """

    name: str
    path: Path
    urdf_path: Path
    package_dirs: tuple[Path, ...]
    pads: tuple[PadMount, ...]
    torque_limits: Mapping[str, float]
    home: Mapping[str, float]


#: where a wheel installs the hand files, relative to its install prefix (pyproject's
#: ``[tool.setuptools.data-files]``)
ROBOTS_SHARE = ("share", "tactile_grasp", "robots")

#: the distribution whose file list names the installed hand files
DISTRIBUTION = "tactile_grasp"


def _installed_robots_dirs() -> list[Path]:
    """Candidate folders of an installed wheel's hand files, most likely first: the one
    the installed distribution's file list names (its ``share/tactile_grasp/robots/``
    entries, wherever the install's prefix is: a venv, ``pip install --user``,
    ``--prefix``, ``--target``), then ``sys.prefix`` and ``site.USER_BASE``."""
    found: list[Path] = []
    try:
        dist = metadata.distribution(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        dist = None
    n = len(ROBOTS_SHARE)
    for f in (dist.files or ()) if dist is not None else ():
        parts = Path(str(f)).parts
        for i in range(len(parts) - n):
            if parts[i : i + n] == ROBOTS_SHARE:
                found.append(Path(str(dist.locate_file(Path(*parts[: i + n])))))
                break
    import site

    prefixes = [sys.prefix, getattr(site, "USER_BASE", None) or site.getuserbase()]
    found += [Path(p, *ROBOTS_SHARE) for p in prefixes if p]
    out: list[Path] = []
    for d in found:
        d = Path(os.path.normpath(d))
        if d not in out:
            out.append(d)
    return out


def robots_search_path() -> list[Path]:
    """The folders :func:`robots_dir` looks in, in order: ``$TACTILE_GRASP_ROBOTS`` alone
    when set; else the repository's ``robots/`` (source checkout, editable install),
    then an installed wheel's (:func:`_installed_robots_dirs`)."""
    env = os.environ.get("TACTILE_GRASP_ROBOTS")
    if env:
        return [Path(env)]
    return [_source_robots_dir(), *_installed_robots_dirs()]


def _source_robots_dir() -> Path:
    """The repository's ``robots/`` folder next to the package source (a checkout or an
    editable install; absent under an installed wheel)."""
    return Path(__file__).resolve().parents[2] / "robots"


def robots_dir() -> Path:
    """The project's ``robots/`` folder (``$TACTILE_GRASP_ROBOTS`` overrides).

    In a source checkout or editable install it is the repository's ``robots/``; a wheel
    installs the same files under ``<prefix>/share/tactile_grasp/robots``, found through
    the installed distribution's file list (any prefix: a venv, ``pip install --user``),
    with ``sys.prefix`` and ``site.USER_BASE`` as fallbacks. The first folder of
    :func:`robots_search_path` that exists; the last one when none does.
    """
    folders = robots_search_path()
    for folder in folders:
        if folder.is_dir():
            return folder
    return folders[-1]


def available_hands() -> list[str]:
    """Names of the hands that have a ``<name>.pads.json`` file, sorted."""
    folder = robots_dir()
    if not folder.is_dir():
        return []
    return sorted(p.name[: -len(".pads.json")] for p in folder.glob("*.pads.json"))


def hand_file_path(name: str) -> Path:
    """Path of the hand file of ``name``; :class:`UnknownNameError` lists the valid names,
    and says where else a hand may come from (a path, ``Hand.from_urdf``, the folder).
    When no hand file is found at all, the error says so and lists where it looked."""
    own = "a hand of your own: Hand.load('path/to/<hand>.pads.json') or Hand.from_urdf(urdf, pads)"
    hands = available_hands()
    if not hands:
        looked = ", ".join(str(p) for p in robots_search_path())
        raise UnknownNameError(
            "name",
            name,
            [],
            f"no hand files (<hand>.pads.json) were found: looked in {looked}; set "
            "TACTILE_GRASP_ROBOTS to a folder holding them (the project's robots/ "
            f"folder: export TACTILE_GRASP_ROBOTS=/path/to/tactile_grasp/robots); {own}",
        )
    check_name(
        "name",
        name,
        hands,
        f"the hands in {robots_dir()} (set TACTILE_GRASP_ROBOTS to use another folder); {own}",
    )
    return robots_dir() / f"{name}.pads.json"


def is_hand_file_path(value: Any) -> bool:
    """Whether ``Hand.load(value)`` reads ``value`` as a path, not a hand name: a
    ``PathLike``, or text that ends in ``.json`` or ``.urdf`` or holds a path
    separator."""
    if isinstance(value, os.PathLike):
        return True
    return isinstance(value, str) and (
        value.endswith((".json", ".urdf")) or "/" in value or os.sep in value
    )


def _data_package_roots(package: str) -> list[Path]:
    """Candidate share folders of an installed robot-data package (most likely first)."""
    roots: list[Path] = []
    module = package.replace("-", "_")
    try:  # the Python module, when the wheel ships one
        mod = __import__(module)
        for attr in ("EXAMPLE_ROBOT_DATA_MODEL_DIR", "MODEL_DIR"):
            val = getattr(mod, attr, None)
            if val:
                roots.append(Path(val).parent if Path(val).name == "robots" else Path(val))
        get = getattr(mod, "getModelPath", None)
        if callable(get):  # pragma: no cover - depends on the wheel
            try:
                roots.append(Path(get("robots")).parent)
            except Exception:  # noqa: BLE001
                pass
    except ImportError:
        pass
    try:  # the distribution's file list (cmeel wheels install under cmeel.prefix/share)
        dist = metadata.distribution(package)
        for f in dist.files or ():
            parts = Path(str(f)).parts
            if "share" in parts:
                i = parts.index("share")
                if i + 1 < len(parts) and parts[i + 1] == package:
                    roots.append(Path(dist.locate_file(Path(*parts[: i + 2]))))
                    break
    except metadata.PackageNotFoundError:
        pass
    for prefix in {sys.prefix, sys.base_prefix, "/opt/openrobots", "/usr", "/usr/local"}:
        for base in Path(prefix).glob("lib/python*/site-packages/cmeel.prefix/share"):
            roots.append(base / package)
        roots.append(Path(prefix) / "share" / package)
    for var in ("AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH", "ROS_PACKAGE_PATH"):
        for p in os.environ.get(var, "").split(os.pathsep):
            if p:
                roots.append(Path(p) / "share" / package)
    seen: list[Path] = []
    for r in roots:
        if r not in seen:
            seen.append(r)
    return seen


def find_data_package_file(package: str, relative: str) -> tuple[Path, Path]:
    """``(file, share_parent)`` of ``relative`` inside an installed data package.

    ``share_parent`` is the folder holding ``<package>/``; it resolves ``package://``
    URIs. Raises :class:`HandFileError` when the package or the file is not found.
    """
    roots = _data_package_roots(package)
    for root in roots:
        candidate = root / relative
        if candidate.is_file():
            return candidate, root.parent
    raise HandFileError(
        relative,
        f"not found in an installed '{package}' package (looked in "
        f"{', '.join(str(r) for r in roots[:4])}...); install it with `pip install {package}`",
    )


def _joint_map(name: str, value: Any) -> Mapping[str, Any]:
    """``value`` as ``{joint name: value}``, or an :class:`InputError` naming ``name``."""
    if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
        raise InputError(name, value, "an object {joint name: number}")
    return value


def torque_limit_value(name: str, value: Any) -> float:
    """A torque limit as a float [N m, or N for a prismatic joint]; text, bools and
    other non-numbers are an :class:`InputError` naming ``name`` (``inf``: no limit;
    whether it is positive is the :class:`~tactile_grasp.hand.Hand`'s check, which
    names the joint)."""
    expected = "a positive number in N m (N for a prismatic joint), inf for none"
    if isinstance(value, (str, bytes, bool, np.bool_)):
        raise InputError(name, value, expected)
    try:
        return float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(name, value, expected) from exc


def read_hand_file(path: str | os.PathLike) -> HandFile:
    """Parse a hand file (JSON) and resolve its URDF."""
    path = Path(path)
    if not path.is_file():
        raise InputError("path", str(path), "an existing hand file (<hand>.pads.json)")
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise HandFileError(path, f"cannot read JSON: {exc}") from exc
    if not isinstance(data, dict) or "pads" not in data or "urdf" not in data:
        raise HandFileError(path, "expected an object with 'urdf' and 'pads'")
    _check_keys(f"{path}: ", data, FILE_KEYS)
    urdf = data["urdf"]
    package_dirs: list[Path] = [path.parent]
    if isinstance(urdf, str):
        urdf = {"file": urdf}
    if not isinstance(urdf, dict):
        raise InputError(
            f"{path}: urdf", urdf, "a file name, {'file': ...} or {'package': ..., 'path': ...}"
        )
    if "file" in urdf:
        _check_keys(f"{path}: urdf ", urdf, ("file",))
        urdf_path = (path.parent / urdf["file"]).resolve()
    elif "package" in urdf and "path" in urdf:
        _check_keys(f"{path}: urdf ", urdf, ("package", "path"))
        urdf_path, share = find_data_package_file(urdf["package"], urdf["path"])
        package_dirs.insert(0, share)
    else:
        raise HandFileError(path, "'urdf' needs 'file' or 'package' and 'path'")
    if not isinstance(data["pads"], list):
        raise InputError(f"{path}: pads", data["pads"], "a list of pad entries")
    pads = tuple(PadMount.from_dict(p, path) for p in data["pads"])
    names = [p.name for p in pads]
    if len(set(names)) != len(names):
        raise HandFileError(path, f"duplicate pad names in {names}")
    limits = {
        k: torque_limit_value(f"{path}: torque_limits[{k!r}]", v)
        for k, v in _joint_map(f"{path}: torque_limits", data.get("torque_limits", {})).items()
    }
    home = {
        k: as_finite_float(f"{path}: home[{k!r}]", v)
        for k, v in _joint_map(f"{path}: home", data.get("home", {})).items()
    }
    hand = data.get("hand", path.name.split(".")[0])
    if not isinstance(hand, str) or not hand:
        raise InputError(f"{path}: hand", hand, "a non-empty hand name")
    return HandFile(
        name=hand,
        path=path,
        urdf_path=urdf_path,
        package_dirs=tuple(package_dirs),
        pads=pads,
        torque_limits=limits,
        home=home,
    )
