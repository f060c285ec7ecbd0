"""The real frame source: the tactile pad simulator on the object catalogue.

:class:`SimulatorSource` renders a :class:`~tactile_grasp.dataset.spec.SampleSpec`
with :class:`tactile_grasp.sensor.PadSimulator` (elastic contact, conforming
traction, brush stick-slip friction, taxel integration) on
:func:`tactile_grasp.objects.get_object`, then passes the ideal frame through a fresh
:class:`tactile_grasp.sensor.TactileSensor` of the sample's fault preset seeded with
the sample's seed (so dead taxels, offsets and noise differ from frame to frame and
are reproducible). The elastic solver is not warm-started, so a frame does not
depend on which frames a worker rendered before (bitwise determinism across workers).

Sweep surfaces are the catalogue's ``CatalogueObject.contact_surfaces`` with their
``sweep_range`` and ``roll``; surfaces that need ``pose_on_pad(pad_size=...)`` get the
pad footprint. Tools (``kind == "tool"``) are pinched and carry gravity shear;
buttons and the knob are pressed (their mount carries their weight).

Gravity shear (see :mod:`.spec`): with the object posed by ``pose_on_pad``, the tool
axis ``u`` is the pad-plane projection of the principal axis; gravity acts in the
pad plane along ``d = (u_y, -u_x)`` (the axis horizontal, the pad normal horizontal,
"down" to the axis' right). Each of the ``n_pads`` pads carries ``F = (W/n)·d`` and
the torsion ``(c × F)_z`` of that share about the pad centre, with ``c`` the COG's
pad-plane position (= ``W·s/n`` for a grasp at signed distance ``s`` from the COG
along the axis). The simulator takes the torsion about the centre of pressure; the
pad centre is used here (they coincide for a centred contact).

Class of a box = the object's name (``FrameTruth.box_labels``); the class list is
:data:`tactile_grasp.objects.OBJECT_NAMES`.
"""

from __future__ import annotations

import numpy as np

from .._checks import check_name
from .._constants import GRAVITY
from .source import FrameRecord, GravityShear, SurfaceSweep

__all__ = [
    "SimulatorSource",
    "default_pad_name",
    "physics_fingerprint",
    "GRAVITY",
    "TRUTH_KEYS",
]


# Per-process caches (a worker renders many shards; each task unpickles a fresh
# source, which then reuses the simulator with its FFT kernels and the objects).
# A cached PadSimulator has no warm start, so reuse does not change any frame.
_SIMULATORS: dict = {}
_OBJECTS: dict = {}

#: Scalar/vector truth fields copied from ``FrameTruth`` into the store.
TRUTH_KEYS = (
    "transform_object_to_pad",
    "axis_angle",
    "cog_offset",
    "cog_in_pad",
    "cog_offset_in_pad",
    "applied_force",
    "applied_torsion",
    "held_force",
    "held_torsion",
    "approach",
    "contact_area",
    "peak_pressure",
    "centre_of_pressure",
    "slip_fraction",
    "gross_slip",
    "displacement",
    "rotation",
    "friction_coefficient",
    "solver_iterations",
    "solver_converged",
)


def physics_fingerprint() -> str:
    """sha256 of the source files of the contact, objects and sensor packages."""
    import hashlib
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for pkg in ("contact", "objects", "sensor"):
        for path in sorted((root / pkg).glob("*.py")):
            h.update(f"{pkg}/{path.name}".encode())
            h.update(path.read_bytes())
    return h.hexdigest()


def default_pad_name() -> str:
    """Name of the sensor package's default pad preset."""
    from ..sensor import DEFAULT_PAD

    return DEFAULT_PAD


class SimulatorSource:
    """Frames from the pad simulator (see the module docstring).

    Args:
        pad: pad preset name (``tactile_grasp.sensor.get_pad``), or a
            :class:`~tactile_grasp.sensor.TactilePad` (a pad of your own:
            ``load_pad(FILE.json)``; the workers rebuild it from its record).
        temperature: pad temperature of every frame [K].
        tol: elastic solver tolerance [-] (``PadSimulator``).

    Picklable: the simulator, objects and pad are rebuilt lazily in each process.
    """

    def __init__(self, pad=None, temperature: float = 293.15, tol: float = 1e-5):
        from ..objects import OBJECT_NAMES
        from ..sensor import FAULT_PRESETS, TactilePad, get_pad

        if isinstance(pad, TactilePad):
            self.pad_name = pad.name
            self._pad_record = pad.to_dict()  # what a worker process rebuilds it from
            self._pad = pad
        else:
            self.pad_name = default_pad_name() if pad is None else pad
            self._pad_record = None
            self._pad = get_pad(self.pad_name)  # validates the name
        self.temperature = float(temperature)
        self.tol = float(tol)
        self.object_names = tuple(OBJECT_NAMES)
        self.class_names = tuple(OBJECT_NAMES)
        self.fault_names = tuple(FAULT_PRESETS)
        self._sim = None
        self._objects: dict = {}

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_sim"] = None
        state["_objects"] = {}
        state["_pad"] = None
        return state

    def __setstate__(self, state: dict) -> None:
        from ..sensor import TactilePad, get_pad

        self.__dict__.update(state)
        record = state.get("_pad_record")
        self._pad = TactilePad.from_dict(record) if record else get_pad(self.pad_name)

    # ---------------------------------------------------------------------------------
    @property
    def pad(self):
        return self._pad

    def _object(self, name: str):
        obj = self._objects.get(name)
        if obj is None:
            from ..objects import get_object

            check_name("object_name", name, self.object_names)
            obj = _OBJECTS.get(name)
            if obj is None:
                obj = _OBJECTS[name] = get_object(name)
            self._objects[name] = obj
        return obj

    def _simulator(self):
        if self._sim is None:
            from ..sensor import PadSimulator

            key = (self._pad, self.tol)  # the pad itself: one of your own may share a name
            sim = _SIMULATORS.get(key)
            if sim is None:
                sim = _SIMULATORS[key] = PadSimulator(self._pad, warm_start=False, tol=self.tol)
            self._sim = sim
        return self._sim

    def surfaces(self, object_name: str) -> tuple[SurfaceSweep, ...]:
        obj = self._object(object_name)
        kind = "pinch" if obj.kind == "tool" else "press"
        return tuple(
            SurfaceSweep(
                cs.name,
                (float(cs.sweep_range[0]), float(cs.sweep_range[1])),
                (None,) if obj.kind == "button" else (float(cs.roll),),
                kind,
            )
            for cs in obj.contact_surfaces
        )

    def pose(self, object_name, surface, offset, angle, roll) -> np.ndarray:
        """``transform_object_to_pad`` (4, 4) of a sample [m]."""
        obj = self._object(object_name)
        cs = obj.contact_surface(surface)
        kw = {"pad_size": self._pad.size} if getattr(cs, "needs_pad_size", False) else {}
        return np.asarray(
            obj.pose_on_pad(surface=surface, offset=offset, angle=angle, roll=roll, **kw),
            dtype=float,
        )

    def gravity_shear(self, object_name, surface, offset, angle, roll, n_pads) -> GravityShear:
        obj = self._object(object_name)
        T = self.pose(object_name, surface, offset, angle, roll)
        u = T[:3, :3] @ np.asarray(obj.principal_axis_in_object, dtype=float)
        u = u[:2] / np.linalg.norm(u[:2])
        down = np.array([u[1], -u[0]])
        share = obj.mass * GRAVITY / n_pads
        force = share * down
        cog = (T @ np.append(np.asarray(obj.cog_in_object, dtype=float), 1.0))[:2]
        torsion = float(cog[0] * force[1] - cog[1] * force[0])
        return GravityShear((float(force[0]), float(force[1])), torsion)

    def describe(self) -> dict:
        """Pad, catalogue (masses, sweep surfaces) and a fingerprint of the physics code.

        ``code_sha256`` hashes the sources of ``tactile_grasp.contact``, ``.objects``
        and ``.sensor``: resuming a data set after the simulator changed is refused
        (the shards would not be consistent).
        """
        pad = self._pad
        catalogue = {}
        for name in self.object_names:
            obj = self._object(name)
            catalogue[name] = {
                "kind": obj.kind,
                "mass_kg": float(obj.mass),
                "surfaces": [
                    [cs.name, float(cs.sweep_range[0]), float(cs.sweep_range[1]), float(cs.roll)]
                    for cs in obj.contact_surfaces
                ],
            }
        return {
            "model": "tactile_grasp.sensor.PadSimulator",
            "pad": {
                "name": pad.name,
                "rows": pad.rows,
                "cols": pad.cols,
                "pitch": pad.pitch,
                "normal_range_N": pad.normal_range,
                "shear_range_N": pad.shear_range,
            },
            "pad_properties": pad.to_dict(),
            "temperature_K": self.temperature,
            "solver_tol": self.tol,
            "gravity_m_s2": GRAVITY,
            "catalogue": catalogue,
            "code_sha256": physics_fingerprint(),
        }

    def __call__(self, sample) -> FrameRecord:
        from ..sensor import TactileSensor

        obj = self._object(sample.object_name)
        T = self.pose(sample.object_name, sample.surface, sample.offset, sample.angle, sample.roll)
        sensor = TactileSensor(self._pad, sample.faults, seed=sample.seed)
        frame = self._simulator().simulate(
            obj,
            T,
            normal_force=sample.load,
            tangential_force=sample.tangential,
            torsion=sample.torsion,
            temperature=self.temperature,
            sensor=sensor,
        )
        truth = frame.truth
        labels = [self.class_names.index(lbl) for lbl in truth.box_labels]
        values = {k: np.asarray(getattr(truth, k), dtype=float) for k in TRUTH_KEYS}
        values["temperature"] = np.asarray(frame.temperature, dtype=float)
        return FrameRecord(
            forces=frame.forces,
            contact_mask=truth.contact_mask,
            face_id=truth.face_id,
            boxes=truth.boxes,
            box_labels=labels,
            box_face_ids=truth.box_face_ids,
            truth=values,
            saturated=frame.saturated,
        )
