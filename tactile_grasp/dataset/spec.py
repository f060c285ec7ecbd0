"""Sweep specification: what frames a data set holds, expanded deterministically.

A :class:`SweepSpec` says which objects, loads, pad angles, rolls, noise seeds and
fault presets to sweep, at which step along each contact surface. :func:`expand_sweep`
turns it into the ordered list of :class:`SampleSpec` (one per frame), and
:func:`plan_shards` cuts each split's list into fixed-size shards.

Sweep (paper, "Experiment"): each contact surface of each object is swept along the
object's surface in steps of ``step`` (2 mm in the paper). The grid of pose offsets
of a surface with sweep range ``(lo, hi)`` starts at ``lo``: ``lo + k·step`` for
``k = 0, 1, ...`` up to ``hi`` (the catalogue's convention, ``np.arange(lo, hi, step)``
with ``hi`` a hair above the last wanted offset; the catalogue's button ranges are
symmetric, so the centred press is on the grid).

Splits:

- ``train``: every grid offset × roll (surface roll + ``roll_offsets``) × angle ×
  load × fault preset × ``n_seeds`` noise seeds.
- ``val``: the same grid, ``val_seeds`` noise seeds per point, none used in train.
- ``test``: offsets **off the training grid**: the midpoints ``lo + (k + 1/2)·step``
  between grid points, each moved by a seeded uniform jitter in
  ``[-step/4, step/4]`` (seeded by ``seed`` and the object/surface name); so every
  test offset lies at least ``step/4`` (0.5 mm for 2 mm) from the nearest training
  offset. A surface whose range holds a single grid point gets one test offset
  between it and the end of the range, see :func:`offgrid_offsets`. ``test_seeds``
  noise seeds per point. Loads, angles, rolls and fault presets are those of train.

Noise seeds: each sample gets its own 63-bit seed from
``numpy.random.SeedSequence(spec.seed, spawn_key=(split, index))``; the expansion
checks that no val or test seed occurs in train (and raises if one did).

Gravity (``gravity=True``, pinched surfaces only): a tool of weight ``W = m·g`` held
horizontally by ``n_pads`` pads at a distance ``d`` from its centre of gravity (along
its axis) loads each pad with a tangential force ``W/n_pads`` (in the pad plane,
perpendicular to the tool axis, downwards) and a torsion about the pad normal of
``W·d/n_pads``. This is the quasi-static, equal-share simplification (both pads
carry the same share; the tool axis is horizontal; the pad normal is horizontal);
the source computes it (:meth:`FrameSource.gravity_shear`). Pressed surfaces
(buttons) get no shear.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from .._checks import as_finite_float, check_nonnegative, check_positive
from ..exceptions import ConfigurationError, InputError, UnknownNameError

__all__ = [
    "SPLITS",
    "SweepSpec",
    "SampleSpec",
    "ShardPlan",
    "expand_sweep",
    "plan_shards",
    "grid_offsets",
    "offgrid_offsets",
    "sample_seed",
]

#: Split names, in storage order.
SPLITS = ("train", "val", "test")
_SPLIT_CODE = {"train": 0, "val": 1, "test": 2}
_JITTER_KEY = 7


#: Smallest sweep step [m] (a twentieth of a 1 mm taxel).
MIN_STEP = 5e-5


def _tuple_of_floats(name: str, values, *, positive=False, nonneg=False, unit="") -> tuple:
    if isinstance(values, (int, float)):
        values = (values,)
    try:
        values = tuple(values)
    except TypeError as exc:
        raise InputError(name, values, "a sequence of numbers") from exc
    if not values:
        raise InputError(name, values, "at least one value")
    out = []
    for i, v in enumerate(values):
        label = f"{name}[{i}]"
        if positive:
            out.append(check_positive(label, v, unit))
        elif nonneg:
            out.append(check_nonnegative(label, v, unit))
        else:
            out.append(as_finite_float(label, v))
    if len(set(out)) != len(out):
        # a repeated value renders the same poses again under other noise seeds: the
        # split grows with no new pose (``n_seeds`` is the count of noise seeds)
        raise InputError(name, values, "distinct values (more noise seeds: n_seeds)")
    return tuple(out)


def _count(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputError(name, value, f"an integer >= {minimum}")
    if value < minimum:
        raise InputError(name, value, f"an integer >= {minimum}")
    return int(value)


@dataclass(frozen=True)
class SweepSpec:
    """What to generate (all lengths in [m], angles in [rad], forces in [N]).

    Attributes:
        objects: object names (``None``: every object of the source).
        pad: pad preset name for the simulator source (``None``: the sensor package's
            default pad); a given source must render this pad (checked).
        step: sweep step along each contact surface [m] (paper: 2 mm).
        loads: normal loads per pad [N].
        angles: in-plane pad angles [rad] (rotation of the object about the pad normal).
        roll_offsets: offsets [rad] added to each surface's own roll(s)
            (``SurfaceSweep.rolls``: the roll about the object's axis that presses
            that surface) on the surfaces where roll is relevant (tools, knob; not
            buttons, whose rolls are ``(None,)``). ``(0.0,)``: the nominal rolls.
        faults: sensor fault preset names (``"none"``, ``"default"``, ``"harsh"``).
            The values of ``loads``, ``angles``, ``roll_offsets`` and ``faults`` are
            distinct (more frames of one pose: ``n_seeds``).
        seed: base seed [-]; all noise seeds and test jitters derive from it.
        n_seeds: noise seeds per train grid point.
        val_seeds: noise seeds per val grid point.
        test_seeds: noise seeds per test point.
        gravity: add gravity shear and torsion on pinched surfaces (see module doc).
        n_pads: pads sharing the tool's weight in a pinch.
        test_jitter: jitter the test offsets (``False``: exact grid midpoints).
        shard_size: frames per shard (the last shard of a split may hold fewer).
        splits: which splits to generate.
    """

    objects: tuple[str, ...] | None = None
    pad: str | None = None
    step: float = 2e-3
    loads: tuple[float, ...] = (1.0, 3.0)
    angles: tuple[float, ...] = (0.0,)
    roll_offsets: tuple[float, ...] = (0.0,)
    faults: tuple[str, ...] = ("default",)
    seed: int = 0
    n_seeds: int = 1
    val_seeds: int = 1
    test_seeds: int = 1
    gravity: bool = True
    n_pads: int = 2
    test_jitter: bool = True
    shard_size: int = 256
    splits: tuple[str, ...] = SPLITS

    def __post_init__(self) -> None:
        if self.objects is not None:
            objs = (self.objects,) if isinstance(self.objects, str) else tuple(self.objects)
            if not objs:
                raise InputError("objects", self.objects, "at least one object name")
            if len(set(objs)) != len(objs):
                raise InputError("objects", self.objects, "distinct object names")
            object.__setattr__(self, "objects", objs)
        if self.pad is not None and (not isinstance(self.pad, str) or not self.pad):
            raise InputError("pad", self.pad, "a pad preset name or None")
        object.__setattr__(self, "step", check_positive("step", self.step, "m"))
        # below 0.05 mm (a twentieth of a taxel) a sweep has millions of poses per
        # surface: 0.002 for 2 um ran on past 30 s writing nothing
        if not MIN_STEP <= self.step <= 0.1:
            raise InputError("step", self.step, f"a step in metres in [{MIN_STEP:g}, 0.1] m")
        object.__setattr__(
            self, "loads", _tuple_of_floats("loads", self.loads, positive=True, unit="N")
        )
        object.__setattr__(self, "angles", _tuple_of_floats("angles", self.angles))
        object.__setattr__(
            self, "roll_offsets", _tuple_of_floats("roll_offsets", self.roll_offsets)
        )
        try:
            faults = (self.faults,) if isinstance(self.faults, str) else tuple(self.faults)
        except TypeError:  # None, a number: no sequence
            faults = ()
        if not faults or not all(isinstance(f, str) for f in faults):
            raise InputError("faults", self.faults, "a sequence of fault preset names")
        if len(set(faults)) != len(faults):  # the manifest's fault table names each once
            raise InputError("faults", self.faults, "distinct fault preset names")
        object.__setattr__(self, "faults", faults)
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)):
            raise InputError("seed", self.seed, "a non-negative integer")
        if self.seed < 0:
            raise InputError("seed", self.seed, "a non-negative integer")
        object.__setattr__(self, "seed", int(self.seed))
        for name in ("n_seeds", "val_seeds", "test_seeds"):
            object.__setattr__(self, name, _count(name, getattr(self, name), 1))
        object.__setattr__(self, "n_pads", _count("n_pads", self.n_pads, 1))
        object.__setattr__(self, "shard_size", _count("shard_size", self.shard_size, 1))
        splits = (self.splits,) if isinstance(self.splits, str) else tuple(self.splits)
        for s in splits:
            if s not in SPLITS:
                raise UnknownNameError("splits", s, SPLITS)
        if not splits or len(set(splits)) != len(splits):
            raise InputError("splits", self.splits, "distinct names among " + ", ".join(SPLITS))
        object.__setattr__(self, "splits", tuple(s for s in SPLITS if s in splits))
        object.__setattr__(self, "gravity", bool(self.gravity))
        object.__setattr__(self, "test_jitter", bool(self.test_jitter))

    def to_dict(self) -> dict:
        """JSON-serialisable form (lists for tuples)."""
        d = asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}

    @classmethod
    def from_dict(cls, data: dict) -> SweepSpec:
        """Inverse of :meth:`to_dict`."""
        known = {f for f in cls.__dataclass_fields__}
        unknown = set(data) - known
        if unknown:
            raise ConfigurationError(f"unknown SweepSpec fields {sorted(unknown)}")
        kw = {k: tuple(v) if isinstance(v, list) else v for k, v in data.items()}
        return cls(**kw)


@dataclass(frozen=True)
class SampleSpec:
    """Everything needed to render one frame (lengths [m], angles [rad], forces [N]).

    Attributes:
        split: ``train``, ``val`` or ``test``.
        index: position in its split's sample list.
        object_name: catalogue object.
        surface: contact surface name.
        offset: pose offset along the surface [m] (``CatalogueObject.pose_on_pad``).
        angle: in-plane pad angle [rad].
        roll: roll about the object axis [rad], ``None`` where irrelevant.
        load: normal load on the pad [N].
        tangential: tangential load on the pad ``(fx, fy)`` [N] in pad axes.
        torsion: torque about the pad normal [N m].
        faults: sensor fault preset.
        seed: noise seed (unique per sample).
        grid_distance: distance of ``offset`` to the nearest training-grid offset [m].
    """

    split: str
    index: int
    object_name: str
    surface: str
    offset: float
    angle: float
    roll: float | None
    load: float
    tangential: tuple[float, float]
    torsion: float
    faults: str
    seed: int
    grid_distance: float


@dataclass(frozen=True)
class ShardPlan:
    """One shard: a fixed-size slice ``[start, start + count)`` of a split's samples."""

    name: str
    split: str
    start: int
    count: int


def sample_seed(base_seed: int, split: str, index: int) -> int:
    """The noise seed of sample ``index`` of ``split`` [-], a 63-bit integer."""
    state = np.random.SeedSequence(base_seed, spawn_key=(_SPLIT_CODE[split], index))
    words = state.generate_state(2, dtype=np.uint32)
    return int((int(words[0]) << 31) ^ int(words[1])) & ((1 << 63) - 1)


def grid_offsets(sweep_range: tuple[float, float], step: float) -> np.ndarray:
    """Training-grid offsets [m]: ``lo + k·step`` for ``k >= 0`` while ``<= hi``."""
    lo, hi = float(sweep_range[0]), float(sweep_range[1])
    if hi < lo:
        raise InputError("sweep_range", sweep_range, "lo <= hi")
    kmax = int(math.floor((hi - lo) / step + 1e-9))
    return lo + step * np.arange(kmax + 1, dtype=float)


def offgrid_offsets(
    sweep_range: tuple[float, float], step: float, rng: np.random.Generator | None
) -> np.ndarray:
    """Off-grid test offsets [m] (see the module docstring).

    The midpoints between consecutive grid offsets, each moved by a uniform jitter of
    up to half its distance to the grid (``±step/4``) drawn from ``rng`` (``None``: no
    jitter). A range holding a single grid point ``lo`` gets the one point
    ``min(lo + step/2, (lo + hi)/2)``; a zero-width range has none (empty array). So
    every offset lies in ``[lo, hi]`` and at least ``step/4`` (less only in the narrow
    single-point case: half the distance of that point) from the nearest grid offset.
    """
    lo, hi = float(sweep_range[0]), float(sweep_range[1])
    grid = grid_offsets(sweep_range, step)
    if len(grid) >= 2:
        mids = 0.5 * (grid[:-1] + grid[1:])
    elif hi > lo:
        mids = np.array([min(lo + 0.5 * step, 0.5 * (lo + hi))])
    else:
        return np.zeros(0)
    if rng is not None:
        half = 0.5 * np.min(np.abs(mids[:, None] - grid[None, :]), axis=1)
        mids = mids + half * rng.uniform(-1.0, 1.0, size=mids.shape)
    return np.clip(mids, lo, hi)


def _grid_distance(offset: float, grid: np.ndarray) -> float:
    return float(np.min(np.abs(grid - offset)))


def expand_sweep(spec: SweepSpec, source) -> list[SampleSpec]:
    """All samples of ``spec`` in storage order (train, then val, then test).

    Within a split the order is object, surface, offset, roll, angle, load, fault,
    seed slot: deterministic for a given spec and source.

    Raises:
        UnknownNameError: an object name the source does not know (lists the valid ones).
        ConfigurationError: a seed collision between splits (practically impossible).
    """
    objects = spec.objects if spec.objects is not None else tuple(source.object_names)
    for name in objects:
        if name not in source.object_names:
            raise UnknownNameError("objects", name, source.object_names)
    for name in spec.faults:
        if name not in source.fault_names:
            raise UnknownNameError("faults", name, source.fault_names)
    per_split: dict[str, list[tuple]] = {s: [] for s in spec.splits}
    for obj in objects:
        for surf in source.surfaces(obj):
            grid = grid_offsets(surf.sweep_range, spec.step)
            rng = (
                np.random.default_rng(
                    np.random.SeedSequence(
                        spec.seed,
                        spawn_key=(_JITTER_KEY, zlib.crc32(f"{obj}/{surf.name}".encode())),
                    )
                )
                if spec.test_jitter
                else None
            )
            tests = offgrid_offsets(surf.sweep_range, spec.step, rng)
            rolls = tuple(
                None if r is None else r + d for r in surf.rolls for d in spec.roll_offsets
            )
            rolls = tuple(dict.fromkeys(rolls))  # buttons: (None,) once
            offsets = {"train": grid, "val": grid, "test": tests}
            slots = {"train": spec.n_seeds, "val": spec.val_seeds, "test": spec.test_seeds}
            for split in spec.splits:
                for off in offsets[split]:
                    dist = _grid_distance(float(off), grid)
                    for roll in rolls:
                        for angle in spec.angles:
                            for load in spec.loads:
                                for fault in spec.faults:
                                    for _ in range(slots[split]):
                                        per_split[split].append(
                                            (obj, surf, float(off), angle, roll, load, fault, dist)
                                        )
    samples: list[SampleSpec] = []
    shear_cache: dict[tuple, object] = {}
    for split in spec.splits:
        for i, (obj, surf, off, angle, roll, load, fault, dist) in enumerate(per_split[split]):
            if spec.gravity and surf.kind == "pinch":
                key = (obj, surf.name, off, angle, roll)
                if key not in shear_cache:
                    shear_cache[key] = source.gravity_shear(
                        obj, surf.name, off, angle, roll, spec.n_pads
                    )
                shear = shear_cache[key]
                tangential = (float(shear.tangential[0]), float(shear.tangential[1]))
                torsion = float(shear.torsion)
            else:
                tangential, torsion = (0.0, 0.0), 0.0
            samples.append(
                SampleSpec(
                    split=split,
                    index=i,
                    object_name=obj,
                    surface=surf.name,
                    offset=off,
                    angle=float(angle),
                    roll=None if roll is None else float(roll),
                    load=float(load),
                    tangential=tangential,
                    torsion=torsion,
                    faults=fault,
                    seed=sample_seed(spec.seed, split, i),
                    grid_distance=dist,
                )
            )
    train_seeds = {s.seed for s in samples if s.split == "train"}
    clash = [s for s in samples if s.split != "train" and s.seed in train_seeds]
    if clash:  # pragma: no cover - 63-bit collision
        raise ConfigurationError(f"noise seed collision between splits: {clash[0]}")
    return samples


def plan_shards(samples: Sequence[SampleSpec], shard_size: int) -> list[ShardPlan]:
    """Fixed-size shards per split, named ``<split>-<nnnnn>``, in storage order."""
    shard_size = _count("shard_size", shard_size, 1)
    counts: dict[str, int] = {}
    for s in samples:
        counts[s.split] = counts.get(s.split, 0) + 1
    plans = []
    for split in SPLITS:
        n = counts.get(split, 0)
        for k, start in enumerate(range(0, n, shard_size)):
            plans.append(ShardPlan(f"{split}-{k:05d}", split, start, min(shard_size, n - start)))
    return plans
