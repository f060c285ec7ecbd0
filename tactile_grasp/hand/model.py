"""Pinocchio model of a hand with tactile fingertip pads.

:class:`Hand` wraps a fixed-base Pinocchio model built from a URDF, adds one
operational frame per tactile pad (:class:`~tactile_grasp.hand.pads.PadMount`), and
provides forward kinematics, frame Jacobians, joint and torque limits, the static
torque map τ = Σ Jᵢᵀ wᵢ, inverse kinematics (:mod:`tactile_grasp.hand.ik`) and casadi
expressions of the pad poses (:mod:`tactile_grasp.hand.symbolic`).

Assumptions:

- Fixed base: the URDF root link is the *hand base frame*; every pose, Jacobian and
  force is expressed in it.
- Only one-DoF revolute and prismatic joints (URDF ``revolute``/``prismatic``); a
  ``continuous``, planar or floating joint raises :class:`HandFileError`.
- Quasi-static torque map: gravity, inertia and joint friction are left out;
  τ = Σ Jᵢᵀ wᵢ is the actuator effort that lets pad i push on the object with the wrench
  wᵢ = [fᵢ; mᵢ] (Pinocchio's [force; torque] order), expressed in the base frame at the
  contact point (Jacobians in ``LOCAL_WORLD_ALIGNED``) [Murray, Li & Sastry 1994, §5.2].
- Units: m, rad; revolute torques in N m, prismatic efforts in N.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .._arrays import frozen as _frozen
from .._checks import as_array, as_finite_float, check_name, check_range, check_seed
from ..exceptions import InputError, OutOfRangeError, ShapeError
from .errors import HandFileError, TorqueLimitError
from .pads import (
    HandFile,
    PadMount,
    _joint_map,
    _pad_files_undone_on_failure,
    available_hands,
    hand_file_path,
    is_hand_file_path,
    read_hand_file,
    torque_limit_value,
)

__all__ = ["Pose", "PadKinematics", "Hand"]


@dataclass(frozen=True)
class Pose:
    """A rigid pose in the hand base frame.

    Attributes:
        position: origin [m], shape (3,).
        rotation: rotation (3, 3) mapping local vectors to base-frame vectors; for a pad
            its z column is the pad's outward normal.
    """

    position: np.ndarray
    rotation: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _frozen(as_array("position", self.position, (3,))))
        object.__setattr__(self, "rotation", _frozen(as_array("rotation", self.rotation, (3, 3))))

    @property
    def normal(self) -> np.ndarray:
        """The local z axis in the base frame (a pad's outward normal), shape (3,)."""
        return self.rotation[:, 2].copy()

    @property
    def transform(self) -> np.ndarray:
        """4×4 homogeneous transform mapping local points to base-frame points."""
        out = np.eye(4)
        out[:3, :3] = self.rotation
        out[:3, 3] = self.position
        return out

    @classmethod
    def from_se3(cls, m: pin.SE3) -> Pose:
        """From a Pinocchio ``SE3`` (trusted: no checks, arrays copied and frozen)."""
        out = object.__new__(cls)
        p = np.array(m.translation)
        r = np.array(m.rotation)
        p.flags.writeable = False
        r.flags.writeable = False
        object.__setattr__(out, "position", p)
        object.__setattr__(out, "rotation", r)
        return out


@dataclass(frozen=True)
class PadKinematics:
    """Poses and Jacobians of every pad at one configuration.

    Attributes:
        q: the configuration [rad or m], shape (nq,).
        poses: pad name -> :class:`Pose` in the hand base frame.
        jacobians: pad name -> (6, nv) Jacobian of the pad frame, rows [linear; angular],
            ``LOCAL_WORLD_ALIGNED`` (base-frame axes, at the pad origin) [m/rad, 1].
    """

    q: np.ndarray
    poses: Mapping[str, Pose]
    jacobians: Mapping[str, np.ndarray]


_REFERENCE = {
    "local_world_aligned": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
    "local": pin.ReferenceFrame.LOCAL,
    "world": pin.ReferenceFrame.WORLD,
}


class Hand:
    """A fixed-base hand with tactile pads (see the module docstring for assumptions).

    Build it with :meth:`load` (a named hand in ``robots/``, or the path of a hand file)
    or :meth:`from_urdf` (a URDF and pads).

    Attributes:
        name: hand name.
        model: the Pinocchio model (with one ``OP_FRAME`` per pad, named after it).
        urdf_path: the URDF it was built from.
        package_dirs: folders resolving the URDF's ``package://`` mesh URIs.
        pads: the pad mounts, in :attr:`pad_names` order.
    """

    def __init__(
        self,
        model: pin.Model,
        pads: Sequence[PadMount],
        *,
        name: str,
        urdf_path: Path | None = None,
        package_dirs: Sequence[Path] = (),
        torque_limits: Mapping[str, float] | None = None,
        home: Mapping[str, float] | None = None,
        source: str | os.PathLike | None = None,
    ) -> None:
        """``source``: where ``torque_limits`` and ``home`` come from (a hand file),
        named in their errors."""
        self.name = name
        self.urdf_path = urdf_path
        self.package_dirs = tuple(package_dirs)
        self.model = model
        self._check_joints()
        self.pads = tuple(pads)
        # the pads' mistakes are the hand file's when there is one, else the caller's
        # pad list against this URDF
        where = urdf_path if source is None else source
        if not self.pads:
            raise HandFileError(where, "a hand needs at least one pad")
        self._pad_frame: dict[str, int] = {}
        body_frames = {f.name for f in model.frames if f.type == pin.FrameType.BODY}
        for pad in self.pads:
            if pad.name in self._pad_frame:
                raise HandFileError(where, f"duplicate pad name {pad.name!r}")
            if not model.existFrame(pad.link, pin.FrameType.BODY):
                raise HandFileError(
                    where,
                    f"pad {pad.name!r}: link {pad.link!r} is not in the URDF (links: "
                    f"{', '.join(sorted(body_frames))})",
                )
            if model.existFrame(pad.name):
                raise HandFileError(where, f"pad name {pad.name!r} clashes with a URDF frame")
            link_id = model.getFrameId(pad.link, pin.FrameType.BODY)
            link = model.frames[link_id]
            placement = link.placement * pin.SE3(pad.rotation_pad_to_link, pad.position_in_link)
            fid = model.addFrame(
                pin.Frame(pad.name, link.parentJoint, link_id, placement, pin.FrameType.OP_FRAME)
            )
            self._pad_frame[pad.name] = fid
        self.data = model.createData()
        self._joint_names = tuple(model.names[1:])
        self._lower = _frozen(model.lowerPositionLimit)
        self._upper = _frozen(model.upperPositionLimit)
        pre = "" if source is None else f"{source}: "
        limits = np.array(model.effortLimit, dtype=float)
        overrides = _joint_map(f"{pre}torque_limits", torque_limits or {})
        # "*" first, whatever the key order: a joint's own limit wins over it (a JSON
        # object's order carries no meaning; {"joint_0.0": 0.5, "*": 0.7} gave 0.7)
        for key, value in sorted(overrides.items(), key=lambda kv: kv[0] != "*"):
            value = torque_limit_value(f"{pre}torque_limits[{key!r}]", value)
            if key == "*":
                limits[:] = value
            else:
                check_name(f"{pre}torque_limits key", key, list(self._joint_names) + ["*"])
                limits[self._joint_names.index(key)] = value
        bad_limit = ~(limits > 0)  # NaN too: a NaN limit would switch the check off
        if np.any(bad_limit):
            k = int(np.argmax(bad_limit))
            raise HandFileError(
                urdf_path if source is None else source,
                f"joint {self._joint_names[k]!r} has torque limit {float(limits[k])}: expected a "
                "positive number of N m (inf for none)",
            )
        self._torque_limits = _frozen(limits)
        q_home = np.clip(pin.neutral(model), self._lower, self._upper)
        for key, value in _joint_map(f"{pre}home", home or {}).items():
            check_name(f"{pre}home key", key, self._joint_names)
            k = self._joint_names.index(key)
            lo, hi = float(self._lower[k]), float(self._upper[k])
            check_range(f"{pre}home[{key!r}]", value, lo, hi, unit="rad or m")
            q_home[k] = value
        self._home = _frozen(q_home)
        self._symbolic = None

    # ------------------------------------------------------------------ building
    @staticmethod
    def available() -> list[str]:
        """Names accepted by :meth:`load`."""
        return available_hands()

    @classmethod
    def load(cls, name: str | os.PathLike) -> Hand:
        """Load a named hand, or a hand file given by its path.

        Args:
            name: a hand of the project's ``robots/`` folder (``"allegro_right"``,
                ``"pinch_gripper"``, ...: :meth:`available`; ``$TACTILE_GRASP_ROBOTS``
                names another folder), or the path of a hand file
                (``"my_hand.pads.json"``: a ``PathLike``, or text ending in ``.json`` or
                holding a ``/``). The file's ``"urdf"`` entry is resolved relative to
                the file (:func:`~tactile_grasp.hand.pads.read_hand_file`); to pair a
                pad file with another URDF, use :meth:`from_urdf`.

        Raises:
            UnknownNameError: an unknown name; it lists the valid names and the other
                ways to load a hand.
            InputError: a path that is no hand file (a URDF: use :meth:`from_urdf`).
        """
        if is_hand_file_path(name):
            if str(name).endswith(".urdf"):
                raise InputError(
                    "name",
                    str(name),
                    "a hand name or a hand file (<hand>.pads.json)",
                    "a URDF carries no pads: Hand.from_urdf(urdf, pads=<hand file or pad dicts>)",
                )
        else:
            name = hand_file_path(name)
        with _pad_files_undone_on_failure():
            return cls._from_hand_file(read_hand_file(name))

    @classmethod
    def _from_hand_file(cls, hf: HandFile) -> Hand:
        if not Path(hf.urdf_path).is_file():  # the hand file's entry is the mistake
            raise HandFileError(
                hf.path,
                f"its urdf entry names {hf.urdf_path}: no such URDF file (a file entry "
                "is relative to the hand file's folder)",
            )
        model = _build_model(hf.urdf_path)
        return cls(
            model,
            hf.pads,
            name=hf.name,
            urdf_path=hf.urdf_path,
            package_dirs=hf.package_dirs,
            torque_limits=hf.torque_limits,
            home=hf.home,
            source=hf.path,
        )

    @classmethod
    def from_urdf(
        cls,
        path: str | os.PathLike,
        pads: str | os.PathLike | Iterable[PadMount | Mapping[str, Any]],
        *,
        name: str | None = None,
        torque_limits: Mapping[str, float] | None = None,
        package_dirs: Sequence[str | os.PathLike] = (),
    ) -> Hand:
        """Build a hand from a URDF file.

        Args:
            path: URDF file.
            pads: a hand file (``.pads.json``; its own URDF entry is ignored, ``path``
                wins: :meth:`load` of the file's path uses it) or the pad mounts
                (:class:`PadMount` or hand-file dicts; a dict's pad file preset,
                ``"preset": "my_pad.json"``, is relative to the working directory).
            name: hand name (default: the URDF file stem).
            torque_limits: overrides ``{joint or "*": limit}`` [N m or N], over a hand
                file's (its "*" over every joint of the file's too).
            package_dirs: folders resolving ``package://`` URIs (meshes; optional).
        """
        urdf = Path(path)
        if not urdf.is_file():
            raise InputError("path", str(path), "an existing URDF file")
        with _pad_files_undone_on_failure():
            return cls._from_urdf(urdf, pads, name, torque_limits, package_dirs)

    @classmethod
    def _from_urdf(cls, urdf, pads, name, torque_limits, package_dirs) -> Hand:
        home: Mapping[str, float] = {}
        source = None
        if isinstance(pads, (str, os.PathLike)):
            hf = read_hand_file(pads)
            mounts = hf.pads
            source = hf.path if not torque_limits else f"{hf.path} or the torque_limits argument"
            given = _joint_map("torque_limits", torque_limits or {})
            # the argument overrides the file: its "*" every joint the argument does not
            # name, the file's own joint entries too ({"*": 0.3} left a file's joint at 0.5)
            torque_limits = {**({} if "*" in given else hf.torque_limits), **given}
            home = hf.home
        else:
            mounts = tuple(p if isinstance(p, PadMount) else PadMount.from_dict(p) for p in pads)
        return cls(
            _build_model(urdf),
            mounts,
            name=name or urdf.stem,
            urdf_path=urdf.resolve(),
            package_dirs=tuple(Path(p) for p in package_dirs) or (urdf.parent,),
            torque_limits=torque_limits,
            home=home,
            source=source,
        )

    def _check_joints(self) -> None:
        """Reject joints other than 1-DoF revolute/prismatic; record axes and types."""
        model = self.model
        data = model.createData()
        pin.forwardKinematics(model, data, pin.neutral(model))
        axes, prismatic = [], []
        for jid in range(1, model.njoints):
            j = model.joints[jid]
            s = np.array(data.joints[jid].S).reshape(-1) if j.nv == 1 else np.zeros(6)
            lin, ang = s[:3], s[3:]
            ok = j.nq == 1 and j.nv == 1
            if ok and np.linalg.norm(ang) < 1e-12 and abs(np.linalg.norm(lin) - 1) < 1e-9:
                axes.append(lin)
                prismatic.append(True)
            elif ok and np.linalg.norm(lin) < 1e-12 and abs(np.linalg.norm(ang) - 1) < 1e-9:
                axes.append(ang)
                prismatic.append(False)
            else:
                raise HandFileError(
                    self.urdf_path,
                    f"joint {model.names[jid]!r} is a {j.shortname()} (nq={j.nq}); only "
                    "one-DoF revolute and prismatic joints are supported",
                )
        self._axes = _frozen(np.array(axes).reshape(-1, 3))
        self._prismatic = np.array(prismatic, dtype=bool)
        self._prismatic.flags.writeable = False

    # ------------------------------------------------------------------ properties
    @property
    def nq(self) -> int:
        """Number of configuration variables (= nv for this hand class)."""
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        return int(self.model.nv)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names in q order."""
        return self._joint_names

    @property
    def pad_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.pads)

    @property
    def lower_limits(self) -> np.ndarray:
        """Lower joint position limits [rad or m], shape (nq,)."""
        return self._lower

    @property
    def upper_limits(self) -> np.ndarray:
        """Upper joint position limits [rad or m], shape (nq,)."""
        return self._upper

    @property
    def torque_limits(self) -> np.ndarray:
        """Joint effort limits [N m for revolute, N for prismatic joints], shape (nv,)."""
        return self._torque_limits

    @property
    def prismatic(self) -> np.ndarray:
        """Boolean mask of the prismatic joints, shape (nq,)."""
        return self._prismatic

    @property
    def joint_axes(self) -> np.ndarray:
        """Unit axis of each joint in its own joint frame, shape (nq, 3)."""
        return self._axes

    def pad(self, name: str) -> PadMount:
        """The mount of pad ``name``."""
        check_name("pad", name, self.pad_names)
        return self.pads[self.pad_names.index(name)]

    def pad_frame_id(self, name: str) -> int:
        """Pinocchio frame index of pad ``name``."""
        check_name("pad", name, self.pad_names)
        return self._pad_frame[name]

    def home(self) -> np.ndarray:
        """Home configuration (hand file, else Pinocchio's neutral clipped into the limits)."""
        return self._home.copy()

    def random_configuration(self, seed: int | np.random.Generator = 0, margin: float = 0.0):
        """Uniform random q within the limits shrunk by ``margin`` (fraction of the range,
        in [0, 0.5)); ``seed`` a non-negative integer or a ``numpy`` Generator."""
        margin = as_finite_float("margin", margin)
        if not 0.0 <= margin < 0.5:
            raise OutOfRangeError("margin", margin, "a fraction in [0, 0.5) of each joint's range")
        if not isinstance(seed, np.random.Generator):
            seed = check_seed("seed", seed)
        rng = np.random.default_rng(seed)
        span = self._upper - self._lower
        return rng.uniform(self._lower + margin * span, self._upper - margin * span)

    def check_q(self, q: Any, name: str = "q") -> np.ndarray:
        """``q`` as a finite float array of shape (nq,), or an error naming ``name``."""
        try:
            arr = np.asarray(q, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InputError(name, q, f"an array of {self.nq} numbers") from exc
        if arr.shape != (self.nq,):
            raise ShapeError(name, np.shape(arr), f"({self.nq},) for hand {self.name!r}")
        if not np.isfinite(arr).all():
            return as_array(name, arr, (self.nq,))  # raises NonFiniteError
        return arr

    def check_q_limits(self, q: Any, name: str = "q", tol: float = 1e-6) -> np.ndarray:
        """:meth:`check_q`, and every joint within its limits (``tol`` [rad or m]
        beyond them allowed), or an :class:`InputError` naming the joint: a
        configuration given in mm or degrees is refused instead of planned with."""
        arr = self.check_q(q, name)
        out = (arr < self._lower - tol) | (arr > self._upper + tol)
        if out.any():
            k = int(np.argmax(out))
            raise InputError(
                f"{name}[{k}]",
                float(arr[k]),
                f"joint {self._joint_names[k]!r} within its limits "
                f"[{self._lower[k]:.6g}, {self._upper[k]:.6g}] (rad or m)",
            )
        return arr

    def within_limits(self, q: Any, tol: float = 1e-9) -> bool:
        q = self.check_q(q)
        return bool(np.all(q >= self._lower - tol) and np.all(q <= self._upper + tol))

    # ------------------------------------------------------------------ kinematics
    def _fk(self, q: np.ndarray) -> None:
        pin.framesForwardKinematics(self.model, self.data, q)

    @property
    def frame_names(self) -> tuple[str, ...]:
        """Names of every model frame (links, joints, pads), without repeats."""
        return tuple(dict.fromkeys(f.name for f in self.model.frames))

    def frame_id(self, frame: str) -> int:
        """Pinocchio index of a frame; a name shared by a link and its joint means the link."""
        if not isinstance(frame, str):  # an array compared with each name: refuse first
            check_name("frame", frame, self.frame_names)
        matches = [i for i, f in enumerate(self.model.frames) if f.name == frame]
        if not matches:
            check_name("frame", frame, self.frame_names)
        rank = {pin.FrameType.BODY: 0, pin.FrameType.OP_FRAME: 1, pin.FrameType.FIXED_JOINT: 2}
        return min(matches, key=lambda i: rank.get(self.model.frames[i].type, 3))

    def frame_pose(self, frame: str, q: Any) -> Pose:
        """Pose of any model frame (link, joint or pad) in the hand base frame."""
        q = self.check_q(q)
        fid = self.frame_id(frame)
        self._fk(q)
        return Pose.from_se3(self.data.oMf[fid])

    def pad_pose(self, name: str, q: Any) -> Pose:
        """Pose of pad ``name`` in the hand base frame (z axis = outward normal)."""
        fid = self.pad_frame_id(name)
        self._fk(self.check_q(q))
        return Pose.from_se3(self.data.oMf[fid])

    def pad_poses(self, q: Any) -> dict[str, Pose]:
        """Every pad's pose in the hand base frame, keyed by pad name (``pad_names`` order)."""
        self._fk(self.check_q(q))
        return {n: Pose.from_se3(self.data.oMf[f]) for n, f in self._pad_frame.items()}

    def frame_jacobian(self, frame: str, q: Any, reference: str = "local_world_aligned"):
        """(6, nv) Jacobian of a frame, rows [linear; angular].

        Args:
            frame: model frame name (a pad name works too).
            q: configuration [rad or m], shape (nq,).
            reference: ``"local_world_aligned"`` (base axes at the frame origin, default),
                ``"local"`` (frame axes) or ``"world"`` (base axes at the base origin).
        """
        q = self.check_q(q)
        fid = self.frame_id(frame)
        check_name("reference", reference, _REFERENCE)
        return np.array(
            pin.computeFrameJacobian(self.model, self.data, q, fid, _REFERENCE[reference])
        )

    def pad_jacobian(self, name: str, q: Any) -> np.ndarray:
        """(6, nv) ``LOCAL_WORLD_ALIGNED`` Jacobian of pad ``name`` at its origin."""
        self.pad_frame_id(name)  # validates the name
        return self.frame_jacobian(name, q)

    def pad_kinematics(self, q: Any) -> PadKinematics:
        """Poses and (6, nv) LOCAL_WORLD_ALIGNED Jacobians of all pads in one pass."""
        q = self.check_q(q)
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        poses, jacs = {}, {}
        for n, f in self._pad_frame.items():
            poses[n] = Pose.from_se3(data.oMf[f])
            jacs[n] = np.array(pin.getFrameJacobian(model, data, f, lwa))
        return PadKinematics(q=_frozen(q), poses=poses, jacobians=jacs)

    # ------------------------------------------------------------------ statics
    def joint_torques(
        self,
        wrenches: Mapping[str, Any],
        q: Any,
        *,
        points_in_pad: Mapping[str, Any] | None = None,
        check: bool = False,
    ) -> np.ndarray:
        """Static joint efforts τ = Σ Jᵢᵀ wᵢ [N m, or N for prismatic joints], shape (nv,).

        Args:
            wrenches: pad name -> force (3,) [N] or wrench (6,) [N; N m] that the pad
                applies to the object, in the hand base frame at the contact point.
            q: configuration [rad or m], shape (nq,).
            points_in_pad: pad name -> contact point in the pad frame [m] (default: the
                pad origin); the Jacobian is shifted to that point.
            check: raise :class:`TorqueLimitError` when a joint exceeds its limit.
        """
        if not isinstance(wrenches, Mapping):
            raise InputError("wrenches", wrenches, "a mapping pad name -> (3,) or (6,) array")
        if points_in_pad is not None and not isinstance(points_in_pad, Mapping):
            raise InputError("points_in_pad", points_in_pad, "a mapping pad name -> (3,) point")
        kin = self.pad_kinematics(q)
        tau = np.zeros(self.nv)
        for name in points_in_pad or {}:  # a point of no wrench would be dropped
            check_name("points_in_pad key", name, self.pad_names)
            if name not in wrenches:
                raise InputError(
                    f"points_in_pad[{name!r}]",
                    points_in_pad[name],
                    f"a point of a pad in wrenches ({', '.join(wrenches) or 'none'})",
                )
        for name, w in wrenches.items():
            check_name("wrenches key", name, self.pad_names)
            w = as_array(f"wrenches[{name!r}]", w)
            if w.shape not in ((3,), (6,)):
                raise ShapeError(f"wrenches[{name!r}]", w.shape, "(3,) force or (6,) wrench")
            jac = kin.jacobians[name]
            jv, jw = jac[:3], jac[3:]
            if points_in_pad and name in points_in_pad:
                r_pad = as_array(f"points_in_pad[{name!r}]", points_in_pad[name], (3,))
                reach = 0.5 * math.hypot(*self.pad(name).size) + 0.01
                if not float(np.linalg.norm(r_pad)) <= reach:  # a point in mm is off the pad
                    raise InputError(
                        f"points_in_pad[{name!r}]",
                        r_pad.tolist(),
                        f"a point on the pad, within {reach:g} m of its origin (in m)",
                    )
                r = kin.poses[name].rotation @ r_pad  # offset in base axes [m]
                jv = jv - _skew(r) @ jw  # velocity of the contact point: v + ω × r
            tau += jv.T @ w[:3]
            if w.shape == (6,):
                tau += jw.T @ w[3:]
        if check:
            self.check_torques(tau, "wrenches")
        return tau

    def check_torques(self, tau: Any, name: str = "tau") -> np.ndarray:
        """Raise :class:`TorqueLimitError` naming the worst joint if |τ| exceeds a limit
        (``name``: the argument the efforts came from)."""
        tau = as_array("tau", tau, (self.nv,))
        ratio = np.abs(tau) / self._torque_limits
        worst = int(np.argmax(ratio))
        if ratio[worst] > 1.0:
            raise TorqueLimitError(
                self._joint_names[worst],
                tau[worst],
                self._torque_limits[worst],
                tau.copy(),
                argument=name,
                prismatic=bool(self.prismatic[worst]),
            )
        return tau

    # ------------------------------------------------------------------ IK / symbolic
    def solve_ik(self, targets, q0: Any = None, **options):
        """Inverse kinematics; see :func:`tactile_grasp.hand.ik.solve_ik`."""
        from .ik import solve_ik

        return solve_ik(self, targets, q0, **options)

    def symbolic(self):
        """casadi kinematics of this hand (:class:`~tactile_grasp.hand.symbolic.SymbolicKinematics`)."""
        if self._symbolic is None:
            from .symbolic import SymbolicKinematics

            self._symbolic = SymbolicKinematics(self)
        return self._symbolic

    def __repr__(self) -> str:
        return f"Hand({self.name!r}, nq={self.nq}, pads={list(self.pad_names)})"


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _build_model(urdf: Path) -> pin.Model:
    if not Path(urdf).is_file():  # before Pinocchio's parse error and its C++ noise
        raise HandFileError(urdf, "no such URDF file (check the hand file's urdf entry)")
    try:
        return pin.buildModelFromUrdf(str(urdf))
    except (RuntimeError, ValueError, OSError) as exc:
        raise HandFileError(urdf, f"Pinocchio cannot parse the URDF: {exc}") from exc
