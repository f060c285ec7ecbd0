"""What the dataset generator needs from a frame generator (a *frame source*).

A frame source turns one :class:`~tactile_grasp.dataset.spec.SampleSpec` into one
:class:`FrameRecord` (a tactile frame plus its ground truth). It also tells the sweep
which objects exist, which contact surfaces each has and how far the pad may slide
along them, and what gravity does to a tool held at an offset from its centre of
gravity. The generator only talks to this interface, so the store, sharding, resume
and the parallel backends are independent of the physics; the real source is
:class:`~tactile_grasp.dataset.simulator.SimulatorSource` (the tactile pad simulator
on the object catalogue), and :class:`~tactile_grasp.dataset.analytic.AnalyticSource`
is a small analytic one (Hertz spheres) used in tests and benchmarks of the store.

A source must be picklable (it is shipped to worker processes and Ray tasks) and
deterministic: the same sample gives bitwise the same record in any process.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from .._checks import as_array
from ..exceptions import DataError

__all__ = ["SurfaceSweep", "FrameRecord", "FrameSource", "GravityShear"]


@dataclass(frozen=True)
class SurfaceSweep:
    """One contact surface of an object, as the sweep sees it.

    Attributes:
        name: surface name (unique within the object).
        sweep_range: ``(lo, hi)`` [m] of the pose ``offset`` parameter along the
            object's surface (the pad slides from ``lo`` to ``hi``).
        rolls: rolls [rad] of the object about its own axis that are relevant for
            this surface (e.g. a hex key resting on a face or on an edge); ``(None,)``
            where roll has no meaning (flat button caps).
        kind: free-form kind (``"press"`` for buttons, ``"pinch"`` for held tools);
            gravity shear is applied to pinched surfaces only.
    """

    name: str
    sweep_range: tuple[float, float]
    rolls: tuple[float | None, ...] = (None,)
    kind: str = "press"


@dataclass(frozen=True)
class GravityShear:
    """Tangential load and torsion that gravity puts on one pad [N], [N m]."""

    tangential: tuple[float, float]
    torsion: float


@dataclass(frozen=True)
class FrameRecord:
    """One generated frame with its ground truth, as the store writes it.

    Attributes:
        forces: (rows, cols, 3) taxel forces [N] in the pad frame, ``(fx, fy, fn)``.
        contact_mask: (rows, cols) bool, taxels in contact.
        face_id: (rows, cols) int, object face id per taxel (-1: no contact).
        boxes: (k, 4) boxes ``(x1, y1, x2, y2)`` in continuous taxel coordinates.
        box_labels: (k,) class indices into the source's ``class_names``.
        box_face_ids: (k,) face id of each box.
        truth: further per-frame truth, name -> fixed-shape float array (e.g.
            ``cog_offset`` [m], ``axis_angle`` [rad], ``transform_object_to_pad``).
        saturated: (rows, cols) bool, taxels clipped at their range (``None``: none).
    """

    forces: np.ndarray
    contact_mask: np.ndarray
    face_id: np.ndarray
    boxes: np.ndarray
    box_labels: np.ndarray
    box_face_ids: np.ndarray
    truth: dict[str, np.ndarray] = field(default_factory=dict)
    saturated: np.ndarray | None = None

    def __post_init__(self) -> None:
        forces = as_array("forces", self.forces, (None, None, 3), allow_nan=True)
        rows, cols = forces.shape[:2]
        mask = np.asarray(self.contact_mask, dtype=bool)
        face = np.asarray(self.face_id)
        if mask.shape != (rows, cols):
            raise DataError(f"contact_mask has shape {mask.shape}, expected {(rows, cols)}")
        if face.shape != (rows, cols):
            raise DataError(f"face_id has shape {face.shape}, expected {(rows, cols)}")
        boxes = np.asarray(self.boxes, dtype=float).reshape(-1, 4)
        labels = np.asarray(self.box_labels, dtype=np.int64).reshape(-1)
        box_faces = np.asarray(self.box_face_ids, dtype=np.int64).reshape(-1)
        if not (len(boxes) == len(labels) == len(box_faces)):
            raise DataError(
                f"boxes ({len(boxes)}), box_labels ({len(labels)}) and box_face_ids "
                f"({len(box_faces)}) differ in length"
            )
        sat = np.zeros((rows, cols), bool) if self.saturated is None else self.saturated
        sat = np.asarray(sat, dtype=bool)
        if sat.shape != (rows, cols):
            raise DataError(f"saturated has shape {sat.shape}, expected {(rows, cols)}")
        object.__setattr__(self, "saturated", sat)
        object.__setattr__(self, "forces", forces)
        object.__setattr__(self, "contact_mask", mask)
        object.__setattr__(self, "face_id", face.astype(np.int64))
        object.__setattr__(self, "boxes", boxes)
        object.__setattr__(self, "box_labels", labels)
        object.__setattr__(self, "box_face_ids", box_faces)
        object.__setattr__(
            self, "truth", {k: np.asarray(v, dtype=float) for k, v in self.truth.items()}
        )


@runtime_checkable
class FrameSource(Protocol):
    """The interface the generator uses (see the module docstring)."""

    #: Box class names; ``FrameRecord.box_labels`` index into it.
    class_names: tuple[str, ...]
    #: Objects this source can render.
    object_names: tuple[str, ...]
    #: Sensor fault presets it knows.
    fault_names: tuple[str, ...]

    def surfaces(self, object_name: str) -> tuple[SurfaceSweep, ...]:
        """The contact surfaces of ``object_name``."""

    def gravity_shear(
        self,
        object_name: str,
        surface: str,
        offset: float,
        angle: float,
        roll: float | None,
        n_pads: int,
    ) -> GravityShear:
        """Shear [N] and torsion [N m] per pad from gravity at this grasp."""

    def describe(self) -> dict:
        """JSON-serialisable description (pad geometry, model), stored in the manifest."""

    def __call__(self, sample) -> FrameRecord:
        """Render one sample (deterministic for ``sample.seed``)."""
