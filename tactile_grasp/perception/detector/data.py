"""Frames for training and evaluating the detector: the simulator sweep, or the store.

:class:`FrameSet` holds frames ``(N, rows, cols, 3)`` [N] with per-frame boxes
``(x1, y1, x2, y2)`` [taxel] and class ids (classes = catalogue object names).

In-process sweep (:func:`simulate_frames`, used by ``train detector`` without
``--data`` and by ``eval detector``), rendered with
:func:`tactile_grasp.sensor.simulate` on the catalogue objects
(:mod:`tactile_grasp.objects`):

* ``split="train"`` (the training grid): every contact surface of every object, at the
  offsets ``ContactSurface.offsets(step)`` (``np.arange(lo, hi, step)``, the paper's
  2 mm sweep; buttons are swept in 2-D: the same grid for ``offset`` and ``lateral``),
  times ``loads`` [N] times in-plane ``angles`` [rad]. An object whose grid has fewer
  than ``min_per_object`` points is repeated with fresh noise seeds up to that count
  (class balance: the buttons have few grid points, the screwdriver many).
  ``jitter=True`` (``train detector --jitter``) moves every training sample's angle by
  a seeded uniform draw within its angle bin (``+-`` half the grid spacing, so the
  bins still tile the circle with the 90 deg rotations) and shifts tools and the knob
  sideways by a uniform ``lateral`` in ``[-JITTER_LATERAL, JITTER_LATERAL]``: a
  line contact (a key's edge or lobe) then crosses the taxel grid at every sub-taxel
  position and angle instead of the grid's 24 fixed lines through the pad centre.
  The offsets stay on the training grid, so the test split stays off it.
* ``split="test"``: offsets (and button laterals) **off the training grid** -- the
  midpoints between consecutive grid offsets, each moved by a seeded uniform jitter in
  ``[-step/4, step/4]`` (so >= step/4 = 0.5 mm from every training offset); a load
  drawn uniformly in ``[min(loads), max(loads)]`` and an angle uniformly in
  ``[0, 2 pi)`` per sample (off the training angle grid too), repeated with new angles
  and loads up to ``min_per_object / 3`` samples per object; ``n_frames`` samples
  drawn without replacement from that list when given.
* Detection targets (:func:`detection_boxes`), from the simulator's boxes (one per
  4-connected region of one face carrying >= 2 % of the normal load): a box lying
  mostly (>= 50 % of its area) inside a larger one is merged into it -- at a cap's rim
  the per-taxel majority-face vote splits one contact patch into a top face and a
  fillet ring around it, or into corner fragments, depending on the cap's sub-taxel
  position, and these are one contact region at the pad's 1 mm resolution; then boxes
  under ``MIN_BOX_AREA = 3`` taxel^2 (1-2 taxel fragments) are dropped. Regions side
  by side (a key's two flats at an edge, a Torx key's lobes, screwdriver flutes) stay
  separate boxes.
* Tools and the knob (pinched, held horizontally by two pads) also carry gravity: a
  tangential load ``m g / 2`` per pad across the principal axis and a torsion
  ``m g d / 2`` about the pad normal, ``d`` the grasp's offset from the COG [m]
  (quasi-static equal-share model, as the dataset generator's). Buttons (pressed) get
  none. That is the held protocol (``gravity="held"``, the default): the tool level,
  the pads vertical. ``gravity`` draws other hand orientations (``GRAVITY_MODES``):
  ``"none"`` (the pads horizontal, or the tool still on its support: no tangential
  load, no torsion); ``"any"`` (a share ``s ~ U(0, 1)`` of the weight in the pad plane,
  at an angle ``phi ~ U(0, 2 pi)`` from "down" across the axis toward the axis: shear
  ``s m g / 2`` in that direction and torsion ``s m g (d cos(phi) + e sin(phi)) / 2``,
  its moment at the COG, ``e`` the COG's offset across the contact line in the pad
  plane, about 1 mm for the rolled keys' edge and valley surfaces, 0 where the COG lies
  on it); ``"mixed"`` (half the samples held, half
  ``"any"``: what the robust weights, ``Detector.pretrained("robust")``, are trained on,
  with ``faults="mixed"``, so that they name a tool by its contact, not by the one
  shear direction and size of the held protocol and the default sensor's noise).
* Sensor faults: the ``"default"`` preset (2 % FS noise, 5 % dead taxels read NaN,
  crosstalk, offsets, drift); ``noise`` overrides its white-noise fraction.
* Pick-up protocol (``grip_frames=K``, ``eval detector --grip-frames K``): each
  pinched sample (tools and the knob) is read as a pick-up reads it, by one sensor (one
  fault realisation, its drift running at ``GRIP_RATE``): ``tare_frames`` unloaded
  frames (the tare), ``K`` grip frames (the same contact with the support carrying the
  weight: no gravity share, no torsion), then the frame itself with its load. The frame
  set keeps, per frame, the tared grip mean (a :class:`~.grip.GripMean`,
  ``FrameSet.grips``; None for the pressed buttons), which
  :meth:`~.detector.Detector.detect` takes as ``grip=``.
* Seeds: sample ``i`` of ``split`` gets
  ``SeedSequence(seed, spawn_key=(split_code, i))`` (train 0, test 2), so test seeds
  never coincide with training seeds, whatever the base seeds (``split="val"``, code
  1, is drawn like the test split, for validation during training).

Store (:func:`load_store`): a data set written by ``tactile-grasp dataset``
(:class:`tactile_grasp.dataset.DatasetReader`), one split read in full.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from tactile_grasp._checks import (
    check_int,
    check_name,
    check_nonnegative,
    check_positive,
    check_seed,
)
from tactile_grasp._constants import GRAVITY
from tactile_grasp.exceptions import DataError, InputError

from ..metrics import BoxSet

__all__ = [
    "FrameSet",
    "DEFAULT_LOADS",
    "DEFAULT_ANGLES",
    "GRAVITY",
    "MIN_BOX_AREA",
    "CONTAINED",
    "MIN_PER_OBJECT",
    "JITTER_LATERAL",
    "GRAVITY_MODES",
    "FAULT_MIX",
    "GRIP_RATE",
    "TARE_FRAMES",
    "detection_boxes",
    "sample_seed",
    "sweep_samples",
    "simulate_frames",
    "load_store",
]

#: Training loads [N] per pad (fingertip pinch and press forces of light tools and
#: panel buttons; the test split draws loads uniformly between the extremes).
DEFAULT_LOADS = (1.0, 2.0, 4.0)
#: Training in-plane angles [rad] (0, 15, ..., 75 deg; the 90 deg rotations come from
#: the training augmentation, so the grid covers the circle in 15 deg steps).
DEFAULT_ANGLES = tuple(np.deg2rad([0.0, 15.0, 30.0, 45.0, 60.0, 75.0]).tolist())
#: Smallest detection target [taxel^2] (see :func:`detection_boxes`).
MIN_BOX_AREA = 3.0
#: Area fraction inside a larger box that merges a box into it (see :func:`detection_boxes`).
CONTAINED = 0.5
#: Training samples per object at least (grid repeated with fresh noise seeds).
MIN_PER_OBJECT = 600
#: Half-range of the sideways shift of tools and the knob with ``jitter`` [m].
JITTER_LATERAL = 0.5e-3
#: ``simulate_frames(faults="mixed")``: each sample's fault preset, by weight [-]: the
#: default sensor most of the time, the ideal and the harsh one a fifth each (the
#: robust weights' mix; a quarter each lost 0.006 of recall on the default frames of
#: the validation seeds, ``tactile_grasp/data/detector_robust.md``).
FAULT_MIX = {"none": 0.2, "default": 0.6, "harsh": 0.2}
#: The gravity shares a sweep can give its pinched samples (module docstring).
GRAVITY_MODES = ("held", "none", "any", "mixed")
#: Frame rate of the pick-up protocol's tare and grip reads [Hz].
GRIP_RATE = 1000.0
#: Unloaded frames of the pick-up protocol's tare, by default [-].
TARE_FRAMES = 100
_SPLIT_CODE = {"train": 0, "val": 1, "test": 2}


@dataclass(frozen=True)
class FrameSet:
    """Frames with ground truth.

    Attributes:
        forces: (N, rows, cols, 3) float32 [N] (NaN = invalid taxel).
        boxes: per frame (k, 4) ``(x1, y1, x2, y2)`` [taxel].
        labels: per frame (k,) class ids into ``class_names``.
        class_names: classes (catalogue object names).
        pad: ``{"name", "rows", "cols", "pitch_m", "normal_range_N"}``.
        objects: (N,) object name of each frame.
        meta: how the frames were made (JSON-serialisable).
        grips: per frame the pick-up's grip (a :class:`~.grip.GripMean`, or None),
            or None for the whole set: frames rendered without the pick-up protocol
            (module docstring). Not written by :meth:`save`.
    """

    forces: np.ndarray
    boxes: tuple
    labels: tuple
    class_names: tuple
    pad: dict
    objects: tuple
    meta: dict = field(default_factory=dict)
    grips: tuple | None = None

    def __len__(self) -> int:
        return int(self.forces.shape[0])

    def truths(self) -> list[BoxSet]:
        """Ground truth per frame for :mod:`tactile_grasp.perception.metrics`."""
        return [BoxSet(b, lab) for b, lab in zip(self.boxes, self.labels)]

    def subset(self, index) -> FrameSet:
        """The frames ``index`` (int array or bool mask)."""
        idx = np.arange(len(self))[np.asarray(index)]
        return replace(
            self,
            forces=self.forces[idx],
            boxes=tuple(self.boxes[i] for i in idx),
            labels=tuple(self.labels[i] for i in idx),
            objects=tuple(self.objects[i] for i in idx),
            grips=None if self.grips is None else tuple(self.grips[i] for i in idx),
        )

    def save(self, path) -> Path:
        """Write an ``.npz`` cache (boxes flattened with offsets) to ``path`` as named
        (numpy would add ``.npz`` to another name), whole or not at all (written to a
        temporary file and renamed: a run stopped while it writes leaves no truncated
        cache to be read back). The grip references are not written: a set read back is
        one of single frames (its meta loses the ``"pickup"`` record)."""
        import json

        from tactile_grasp._io import save_npz

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        counts = np.array([len(b) for b in self.boxes], dtype=np.int64)
        arrays = dict(
            forces=self.forces,
            boxes=np.concatenate(
                [np.reshape(b, (-1, 4)) for b in self.boxes] or [np.zeros((0, 4))]
            ),
            labels=np.concatenate([np.reshape(x, -1) for x in self.labels] or [np.zeros(0)]),
            counts=counts,
            info=np.array(
                json.dumps(
                    {
                        "class_names": list(self.class_names),
                        "pad": self.pad,
                        "objects": list(self.objects),
                        "meta": {k: v for k, v in self.meta.items() if k != "pickup"},
                    }
                )
            ),
        )
        return save_npz(path, **arrays)

    @classmethod
    def load(cls, path) -> FrameSet:
        """Read a cache written by :meth:`save`.

        Raises:
            DataError: the file is missing, no ``.npz`` of :meth:`save` (an ``.npy``
                array, another archive, arrays that disagree), truncated or damaged.
        """
        import json
        import zipfile
        import zlib

        try:
            z = np.load(Path(path), allow_pickle=False)
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            raise DataError(f"cannot read frame cache {path}: {exc}") from exc
        if not isinstance(z, np.lib.npyio.NpzFile):  # an .npy array under an .npz name
            raise DataError(
                f"cannot read frame cache {path}: it is one array, not the .npz of FrameSet.save"
            )
        try:
            with z:
                info = json.loads(str(z["info"]))
                offs = np.concatenate([[0], np.cumsum(z["counts"])])
                bx, lb = z["boxes"], z["labels"].astype(np.int64)
                forces = z["forces"]
                n = len(z["counts"])
                if not (
                    forces.ndim == 4
                    and len(forces) == n == len(info["objects"])
                    and offs[-1] == len(bx) == len(lb)
                ):
                    raise ValueError(
                        f"its arrays disagree: forces {forces.shape}, {n} box counts for "
                        f"{offs[-1]} boxes, {len(bx)} boxes, {len(lb)} labels, "
                        f"{len(info['objects'])} objects"
                    )
                return cls(
                    forces.astype(np.float32),
                    tuple(bx[a:b] for a, b in zip(offs[:-1], offs[1:])),
                    tuple(lb[a:b] for a, b in zip(offs[:-1], offs[1:])),
                    tuple(info["class_names"]),
                    info["pad"],
                    tuple(info["objects"]),
                    info["meta"],
                )
        except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
            raise DataError(f"cannot read frame cache {path}: {exc}") from exc


def sample_seed(base_seed: int, split: str, index: int) -> int:
    """Noise seed of sample ``index`` of ``split`` (a 63-bit integer)."""
    ss = np.random.SeedSequence(int(base_seed), spawn_key=(_SPLIT_CODE[split], int(index)))
    w = ss.generate_state(2, dtype=np.uint32)
    return int((int(w[0]) << 31) ^ int(w[1])) & ((1 << 63) - 1)


def _offgrid(grid: np.ndarray, step: float, lo: float, hi: float, rng) -> np.ndarray:
    if grid.size >= 2:
        mids = 0.5 * (grid[:-1] + grid[1:])
    elif grid.size == 1:
        mids = grid + np.array([-0.5, 0.5]) * step
    else:
        return grid
    mids = mids + rng.uniform(-0.25, 0.25, mids.shape) * step
    keep = (mids >= lo - 1e-12) & (mids <= hi + 1e-12)
    if not keep.any():  # very narrow range: stay on the quarter points inside it
        mids = np.clip(grid + 0.25 * step, lo, hi)
        return mids
    return mids[keep]


def sweep_samples(
    split: str,
    *,
    seed: int = 0,
    objects: Sequence[str] | None = None,
    step: float = 2e-3,
    loads: Sequence[float] = DEFAULT_LOADS,
    angles: Sequence[float] = DEFAULT_ANGLES,
    n_seeds: int = 1,
    min_per_object: int = MIN_PER_OBJECT,
    surfaces: Sequence[str] | None = None,
    jitter: bool = False,
    gravity: str = "held",
) -> list[dict]:
    """The sample list of the sweep (see the module docstring), in a fixed order.

    ``jitter`` (train split only): angles jittered within their bins and tools shifted
    sideways (module docstring). ``gravity``: the in-plane gravity share of the pinched
    samples (``GRAVITY_MODES``, module docstring); each sample gets ``"gravity": (s,
    phi)``, drawn from a seed stream of its own (``"held"`` leaves every other draw as it
    was).

    Each sample: ``{"object", "surface", "offset" [m], "lateral" [m], "angle" [rad],
    "load" [N], "seed"}``.
    """
    check_name("split", split, ("train", "val", "test"))
    check_seed("seed", seed)
    check_positive("step", step, "m")
    from tactile_grasp.objects import OBJECT_NAMES, get_object

    names = tuple(OBJECT_NAMES) if objects is None else tuple(objects)
    for n in names:
        check_name("objects", n, OBJECT_NAMES)
    rng = np.random.default_rng(
        np.random.SeedSequence(int(seed), spawn_key=(9, _SPLIT_CODE[split]))
    )
    lo_l, hi_l = float(min(loads)), float(max(loads))
    ang_sorted = np.sort(np.asarray(angles, dtype=float))
    # angle bin width: the grid spacing (a single angle: the 90 deg rotation period)
    spacing = float(np.min(np.diff(ang_sorted))) if ang_sorted.size > 1 else 0.5 * np.pi
    out = []
    for name in names:
        obj = get_object(name)
        per_obj = []
        for cs in obj.contact_surfaces:
            if surfaces is not None and cs.name not in surfaces:
                continue
            grid = np.asarray(cs.offsets(step), dtype=float)
            lo, hi = cs.sweep_range
            button = obj.kind == "button"
            if split == "train":
                lats = grid if button else np.zeros(1)
                for off in grid:
                    for lat in lats:
                        for ang in angles:
                            for load in loads:
                                per_obj.append(
                                    {
                                        "object": name,
                                        "surface": cs.name,
                                        "offset": float(off),
                                        "lateral": float(lat),
                                        "angle": float(ang),
                                        "load": float(load),
                                    }
                                )
            else:
                offs = _offgrid(grid, step, lo, hi, rng)
                lats = _offgrid(grid, step, lo, hi, rng) if button else np.zeros(1)
                for off in offs:
                    for lat in lats:
                        per_obj.append(
                            {
                                "object": name,
                                "surface": cs.name,
                                "offset": float(off),
                                "lateral": float(lat),
                                "angle": float(rng.uniform(0.0, 2 * np.pi)),
                                "load": float(rng.uniform(lo_l, hi_l)),
                            }
                        )
        reps = int(n_seeds)
        if split == "train" and per_obj:
            reps *= max(1, int(np.ceil(min_per_object / len(per_obj))))
        elif per_obj:  # test: resample angles/loads to reach the same balance
            reps = max(1, int(np.ceil(min_per_object / 3 / len(per_obj))))
        for r in range(reps):
            for smp in per_obj:
                smp = dict(smp)
                if split != "train" and r > 0:
                    smp["angle"] = float(rng.uniform(0.0, 2 * np.pi))
                    smp["load"] = float(rng.uniform(lo_l, hi_l))
                elif split == "train" and jitter:
                    smp["angle"] = float(smp["angle"] + rng.uniform(-0.5, 0.5) * spacing)
                    if obj.kind != "button":
                        smp["lateral"] = float(rng.uniform(-1.0, 1.0) * JITTER_LATERAL)
                out.append(smp)
    check_name("gravity", gravity, GRAVITY_MODES)
    g_rng = np.random.default_rng(
        np.random.SeedSequence(int(seed), spawn_key=(10, _SPLIT_CODE[split]))
    )
    for i, smp in enumerate(out):
        smp["seed"] = sample_seed(seed, split, i)
        smp["gravity"] = _gravity_draw(gravity, g_rng)
    return out


def _sample_record(s: dict) -> dict:
    """A sample's pose and load, rounded for a report (SI units)."""
    out = {k: s[k] for k in ("object", "surface") if k in s}
    for k in ("offset", "lateral", "angle", "load"):
        if k in s:
            out[k] = round(float(s[k]), 6)
    return out


def _gravity_draw(mode: str, rng) -> tuple[float, float]:
    """``(s, phi)`` of one sample (module docstring): the share of the weight that lies
    in the pad plane and its direction from the across-axis "down" toward the axis."""
    if mode == "held":
        return (1.0, 0.0)
    if mode == "none":
        return (0.0, 0.0)
    u = rng.uniform(size=3)  # three draws whatever the mode: one stream for both
    if mode == "mixed" and u[0] < 0.5:
        return (1.0, 0.0)
    return (float(u[1]), float(2.0 * np.pi * u[2]))


def detection_boxes(
    boxes: np.ndarray, min_area: float = MIN_BOX_AREA, contained: float = CONTAINED
) -> np.ndarray:
    """Detection targets from the simulator's force-bearing regions (module docstring).

    1. A box with at least ``contained`` of its area inside a larger box is merged into
       it (their union replaces the larger box), repeatedly: a cap's top face inside its
       fillet ring, edge fragments inside a face, are one contact region at the pad's
       resolution.
    2. Boxes with an area under ``min_area`` are dropped (1-2 taxel fragments).

    Args:
        boxes: (k, 4) ``FrameTruth.boxes`` ``(x1, y1, x2, y2)`` [taxel].
        min_area: smallest box area kept [taxel^2].
        contained: area fraction inside a larger box that merges a box [-].

    Returns:
        (m, 4) target boxes [taxel], m <= k, in input order of the surviving boxes.
    """
    b = [np.asarray(x, dtype=float) for x in np.asarray(boxes, dtype=float).reshape(-1, 4)]
    alive = [True] * len(b)

    def area(x):
        return max(0.0, x[2] - x[0]) * max(0.0, x[3] - x[1])

    changed = True
    while changed:
        changed = False
        for i in range(len(b)):
            if not alive[i] or area(b[i]) <= 0:
                continue
            for j in range(len(b)):
                if i == j or not alive[j] or area(b[j]) < area(b[i]):
                    continue
                if area(b[j]) == area(b[i]) and j > i:
                    continue
                iw = min(b[i][2], b[j][2]) - max(b[i][0], b[j][0])
                ih = min(b[i][3], b[j][3]) - max(b[i][1], b[j][1])
                inter = max(0.0, iw) * max(0.0, ih)
                if inter >= contained * area(b[i]):
                    b[j] = np.array(
                        [
                            min(b[i][0], b[j][0]),
                            min(b[i][1], b[j][1]),
                            max(b[i][2], b[j][2]),
                            max(b[i][3], b[j][3]),
                        ]
                    )
                    alive[i] = False
                    changed = True
                    break
    out = [x for x, ok in zip(b, alive) if ok and area(x) >= min_area]
    return np.array(out, dtype=float).reshape(-1, 4)


def _render_pickup(
    sample: dict, pad, faults, class_index: dict, grip_frames: int, tare_frames: int
):
    """The frame of ``sample`` read at the end of a pick-up (module docstring):
    ``(forces, target boxes, labels, grip)``; the grip is a
    :class:`~.grip.GripMean` (None for a button)."""
    from tactile_grasp.objects import get_object
    from tactile_grasp.sensor import TactileSensor

    from .grip import GripMean

    if get_object(sample["object"]).kind == "button":
        return (*_render(sample, pad, faults, class_index), None)
    sensor = TactileSensor(pad, faults, seed=sample["seed"])
    temp, dt = faults.reference_temperature, 1.0 / GRIP_RATE
    zeros = np.zeros((pad.rows, pad.cols, 3))
    tare = [sensor.measure(zeros, temp, i * dt)[0] for i in range(tare_frames)]
    ideal = _render(sample, pad, None, class_index, mass=0.0)[0].astype(float)
    grip = [sensor.measure(ideal, temp, (tare_frames + i) * dt)[0] for i in range(grip_frames)]
    held, boxes, labels = _render(sample, pad, None, class_index)
    forces = sensor.measure(held.astype(float), temp, (tare_frames + grip_frames) * dt)[0]
    return forces.astype(np.float32), boxes, labels, GripMean.from_frames(tare, grip)


def _render(sample: dict, pad, sensor_config, class_index: dict, mass: float | None = None):
    """One frame of ``sample``: ``(forces, target boxes, labels)``; ``mass`` [kg]
    overrides the object's mass in the gravity share (analysis only)."""
    from tactile_grasp.objects import get_object
    from tactile_grasp.sensor import simulate

    obj = get_object(sample["object"])
    cs = obj.contact_surface(sample["surface"])
    kw = {}
    if getattr(cs, "needs_pad_size", False):
        kw["pad_size"] = (pad.cols * pad.pitch, pad.rows * pad.pitch)
    ft, mz = (0.0, 0.0), 0.0
    if obj.kind != "button":
        share, phi = sample.get("gravity", (1.0, 0.0))
        w = share * (obj.mass if mass is None else float(mass)) * GRAVITY / 2.0
        a = sample["angle"]
        across = np.array([np.sin(a), -np.cos(a)])  # across the axis, "down" at phi = 0
        along = np.array([np.cos(a), np.sin(a)])
        ft = tuple(w * (np.cos(phi) * across + np.sin(phi) * along))
        # the moment of the weight's share at the COG about the pad normal through the
        # grasp line, (c x F)_z with c = -d along + e across: w (d cos phi + e sin phi),
        # d the grasp's offset from the COG, e the COG's offset across the contact line
        # in the pad plane (a rolled L-key's COG lies ~1 mm off its edge's line); the
        # held protocol (phi = 0) needs no pose for it
        mz = w * np.cos(phi) * sample["offset"]
        if np.sin(phi) != 0.0:
            T = obj.pose_on_pad(surface=sample["surface"], offset=sample["offset"], angle=a, **kw)
            cog = T[:3, :3] @ np.asarray(obj.cog_in_object, float) + T[:3, 3]
            mz += w * np.sin(phi) * float(cog[:2] @ across)
    frame = simulate(
        pad,
        obj,
        normal_force=sample["load"],
        tangential_force=ft,
        torsion=mz,
        sensor=sensor_config,
        seed=sample["seed"],
        surface=sample["surface"],
        offset=sample["offset"],
        lateral=sample.get("lateral", 0.0),
        angle=sample["angle"],
        **kw,
    )
    labels = np.array([class_index[str(n)] for n in frame.truth.box_labels], dtype=np.int64)
    boxes = detection_boxes(frame.truth.boxes)
    lab = int(labels[0]) if len(labels) else class_index[obj.name]
    return np.asarray(frame.forces, np.float32), boxes, np.full(len(boxes), lab, np.int64)


def simulate_frames(
    split: str = "train",
    *,
    seed: int = 0,
    n_frames: int | None = None,
    objects: Sequence[str] | None = None,
    pad: Any = "fingertip_16x16",
    step: float = 2e-3,
    loads: Sequence[float] = DEFAULT_LOADS,
    angles: Sequence[float] = DEFAULT_ANGLES,
    n_seeds: int = 1,
    noise: float | None = None,
    progress: bool = False,
    surfaces: Sequence[str] | None = None,
    jitter: bool = False,
    grip_frames: int = 0,
    tare_frames: int = TARE_FRAMES,
    gravity: str = "held",
    faults: str = "default",
) -> FrameSet:
    """Render the sweep (module docstring) with the pad simulator.

    Args:
        split: ``"train"`` (grid), ``"test"`` (off-grid offsets, random angles/loads) or
            ``"val"`` (drawn like ``"test"``, from its own seed stream).
        seed: base seed [-].
        n_frames: draw this many samples (seeded, without replacement); ``None``: all.
        objects: object names (default: the whole catalogue).
        pad: pad preset name, or a :class:`~tactile_grasp.sensor.TactilePad` (a pad of
            your own: ``load_pad(FILE.json)``); its whole description is kept in
            ``meta["pad_properties"]``, so that weights trained on it can be evaluated
            on the same pad.
        step: sweep step along each surface [m].
        loads: normal loads [N] (test: the range they span).
        angles: in-plane angles [rad] (train only).
        n_seeds: noise seeds per training grid point.
        noise: white-noise fraction of full scale (``None``: the default preset's).
        progress: a tqdm bar on stderr.
        surfaces: only these contact-surface names (``None``: all).
        jitter: training angles jittered within their bins, tools shifted sideways
            (module docstring; train split only).
        grip_frames: > 0: the pick-up protocol with this many grip frames (module
            docstring; at least 2), 0: single frames.
        tare_frames: the pick-up protocol's unloaded frames (at least 2).
        gravity: the in-plane gravity share of the pinched samples (``GRAVITY_MODES``,
            module docstring; single frames only for other than ``"held"``).
        faults: the sensor's fault preset (``"default"``; ``"none"``: the ideal
            sensor, ``"harsh"``), or ``"mixed"`` (``FAULT_MIX``: each sample's preset
            drawn from a seed stream of its own; for training on every sensor quality,
            as the robust weights were).
    """
    fault_name = faults
    mix = None
    if faults == "mixed":
        mix = {
            name: render_setup(pad, noise, name)[1] for name in FAULT_MIX
        }  # the mix's presets, each with ``noise`` when given
        faults = "default"
    pad_obj, faults, class_names, class_index = render_setup(pad, noise, faults)
    for name, v, lo in (("grip_frames", grip_frames, 0), ("tare_frames", tare_frames, 2)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
            raise InputError(name, v, f"a number of frames >= {lo}")
    if grip_frames == 1:
        raise InputError("grip_frames", grip_frames, "0 (single frames) or at least 2")
    check_name("gravity", gravity, GRAVITY_MODES)
    if grip_frames and gravity != "held":
        raise InputError("gravity", gravity, '"held" with grip_frames (the pick-up protocol)')
    if grip_frames and mix is not None:
        raise InputError("faults", fault_name, "one preset with grip_frames")
    samples = sweep_samples(
        split,
        seed=seed,
        objects=objects,
        step=step,
        loads=loads,
        angles=angles,
        n_seeds=n_seeds,
        surfaces=surfaces,
        jitter=jitter,
        gravity=gravity,
    )
    if n_frames is not None:
        k = check_int("n_frames", n_frames, 1, "frames to draw")
        if k > len(samples):
            raise InputError(
                "n_frames",
                n_frames,
                f"at most {len(samples)}, the {split} split's samples at these settings "
                "(drawn without replacement; None: all)",
            )
        rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(8,)))
        pick = np.sort(rng.choice(len(samples), size=k, replace=False))
        samples = [samples[i] for i in pick]
    it = samples
    if progress:
        from tqdm import tqdm

        it = tqdm(samples, desc=f"simulate {split} frames", file=sys.stderr, unit="frame")
    forces, boxes, labels, grips, kept, skipped = [], [], [], [], [], []
    if mix is not None:
        m_rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(11,)))
        names = list(FAULT_MIX)
        p = np.array([FAULT_MIX[n] for n in names])
        drawn = m_rng.choice(len(names), size=len(samples), p=p / p.sum())
    for i, s in enumerate(it):
        config = faults if mix is None else mix[names[int(drawn[i])]]
        try:
            if grip_frames:
                f, b, lab, g = _render_pickup(
                    s, pad_obj, config, class_index, int(grip_frames), int(tare_frames)
                )
            else:
                f, b, lab = _render(s, pad_obj, config, class_index)
        except InputError as exc:
            if exc.argument != "normal_force":
                raise
            # a load the pad cannot carry at that pose (a tool's end at the pad's
            # corner: its sliver of contact would need more than the simulator's
            # indentation limit): no frame a pinch could give; listed, not rendered
            skipped.append({**_sample_record(s), "index": i, "reason": str(exc)})
            continue
        if grip_frames:
            grips.append(g)
        kept.append(s)
        forces.append(f)
        boxes.append(b)
        labels.append(lab)
    if skipped:
        print(
            f"simulate_frames: {len(skipped)} of {len(samples)} {split} samples skipped, their "
            f"load too large for the pad at their pose (FrameSet.meta['skipped']); first: "
            f"{skipped[0]}",
            file=sys.stderr,
        )
    samples = kept
    meta = {
        "source": "simulator",
        "split": split,
        "seed": int(seed),
        "n_frames": len(samples),
        "objects": list(objects) if objects is not None else list(class_names),
        "step_m": float(step),
        "loads_N": [float(x) for x in loads],
        "angles_rad": [float(x) for x in angles],
        "n_seeds": int(n_seeds),
        "jitter": bool(jitter) and split == "train",
        "gravity": gravity,
        "faults": fault_name if noise is None else f"{fault_name}, noise={float(noise):g}",
        "seed_scheme": "SeedSequence(seed, spawn_key=(split_code, index)), train 0 / test 2",
        "pad_properties": pad_obj.to_dict(),
    }
    if noise is not None:  # the white noise the frames were read with [full scale]
        meta["noise_fs"] = float(noise)
    if mix is not None:
        meta["fault_mix"] = dict(FAULT_MIX)
    if skipped:
        meta["skipped"] = skipped
    if grip_frames:
        meta["pickup"] = {
            "grip_frames": int(grip_frames),
            "tare_frames": int(tare_frames),
            "rate_Hz": GRIP_RATE,
        }
    out = frame_set(
        forces, boxes, labels, class_names, pad_obj, [s["object"] for s in samples], meta
    )
    return replace(out, grips=tuple(grips)) if grip_frames else out


def render_setup(pad, noise, faults: str = "default"):
    """``(pad, faults, class names, class index)`` of a rendered frame set: the pad
    preset, the fault preset ``faults`` (``"default"``; its white noise ``noise`` [-]
    when given) and the catalogue's classes, as :func:`simulate_frames` renders with
    them."""
    from tactile_grasp.objects import OBJECT_NAMES
    from tactile_grasp.sensor import FAULT_PRESETS, get_faults, get_pad

    check_name("faults", faults, FAULT_PRESETS)
    faults = get_faults(faults)
    if noise is not None:
        faults = replace(faults, noise=check_nonnegative("noise", noise))
    class_names = tuple(OBJECT_NAMES)
    return get_pad(pad), faults, class_names, {n: i for i, n in enumerate(class_names)}


def frame_set(forces, boxes, labels, class_names, pad_obj, objects, meta) -> FrameSet:
    """A :class:`FrameSet` of rendered frames of ``pad_obj`` (a ``TactilePad``), with its
    pad record as :func:`simulate_frames` writes it (an empty set keeps the pad shape)."""
    return FrameSet(
        np.stack(forces) if forces else np.zeros((0, pad_obj.rows, pad_obj.cols, 3), np.float32),
        tuple(boxes),
        tuple(labels),
        class_names,
        {
            "name": pad_obj.name,
            "rows": pad_obj.rows,
            "cols": pad_obj.cols,
            "pitch_m": pad_obj.pitch,
            "normal_range_N": pad_obj.normal_range,
        },
        tuple(objects),
        meta,
    )


def load_store(directory, split: str = "train", *, limit: int | None = None) -> FrameSet:
    """Read one split of a data set written by the dataset generator.

    Args:
        directory: the data set directory (``manifest.json`` inside).
        split: ``train``, ``val`` or ``test``.
        limit: read at most this many frames, spread evenly over the split (frames
            ``(k * n) // limit`` of its ``n``): a split is stored object by object, so
            its first ``limit`` frames would be of its first objects alone.

    Raises:
        DataError: no data set there, or the split is empty.
    """
    from tactile_grasp.dataset import DatasetReader

    if limit is not None:
        check_int("limit", limit, 1, "frames to read (None: all)")
    reader = DatasetReader(directory)
    check_name("split", split, reader.splits)
    total = reader.num_frames(split)
    keep = None
    if limit is not None and limit < total:
        keep = np.zeros(total, bool)
        keep[(np.arange(limit) * total) // limit] = True
    forces, boxes, labels, objs = [], [], [], []
    n = 0
    for batch in reader.iter_batches(split, 256):
        take = np.arange(len(batch)) if keep is None else np.flatnonzero(keep[n : n + len(batch)])
        for i in take:
            b, lab = batch.boxes_of(i)
            tb = detection_boxes(b)
            lab = np.asarray(lab, np.int64).reshape(-1)
            boxes.append(tb)
            labels.append(np.full(len(tb), int(lab[0]) if len(lab) else -1, np.int64))
            obj_idx = batch.sample.get("object")
            objs.append(reader.object_names[int(obj_idx[i])] if obj_idx is not None else "")
        forces.append(np.asarray(batch.forces[take], np.float32))
        n += len(batch)
    if not objs:
        raise DataError(f"data set {directory} has no frames in split {split!r}")
    f = np.concatenate(forces)
    src_pad = reader.manifest.get("source", {}).get("pad", {})
    rows, cols = f.shape[1:3]
    pad = {
        "name": str(src_pad.get("name", reader.manifest.get("spec", {}).get("pad", "unknown"))),
        "rows": int(rows),
        "cols": int(cols),
        "pitch_m": float(src_pad.get("pitch_m", src_pad.get("pitch", 1e-3))),
        "normal_range_N": float(src_pad.get("normal_range_N", src_pad.get("normal_range", 1.0))),
    }
    meta = {
        "source": "store",
        "directory": str(Path(directory).resolve()),
        "split": split,
        "n_frames": int(f.shape[0]),
        "spec": reader.manifest.get("spec", {}),
    }
    if keep is not None:  # the split's frames this set spreads over
        meta["split_frames"] = int(total)
    props = reader.manifest.get("source", {}).get("pad_properties")
    if props is not None:  # the whole pad, as the simulator source rendered it
        meta["pad_properties"] = props
    return FrameSet(f, tuple(boxes), tuple(labels), reader.class_names, pad, tuple(objs), meta)
