"""Segmentation of a tactile vector array into force-bearing surfaces (paper Figs. 10-11).

Model and assumptions:

* Where the soft pad conforms to a rigid face, the force on each taxel is along the
  face's contact normal ``n`` (``F_pad = -p n``), plus a frictional shear from tangential
  load and torsion. The normal part changes **abruptly** at an edge between two faces
  (a step in direction), whereas the shear part varies **smoothly** over the contact
  (uniform stick traction, or a swirl growing linearly with the distance from the
  torsion centre; saturating at ``mu p`` in the slip zone).
* **Contact**: ``fn`` above a threshold: a fraction of the peak, and at least three
  robust noise levels (``1.4826 * MAD(fn)``, the pad being mostly unloaded) above the
  median, with one step of hysteresis growth into taxels above one noise level.
* **Cores**: a surface is a connected region in which the force direction is locally
  constant. Two 4-neighbour contact taxels are *linked* when the angle between their
  force directions is below ``edge_angle`` plus twice the direction noise of the pair
  (``sigma_t sqrt(1/|F_i|^2 + 1/|F_j|^2)``, ``sigma_t`` the RMS shear of the unloaded
  taxels; a contact that leaves fewer than 8 of them, over nearly the whole pad, takes
  it from its own shear's second differences along rows and columns:
  :func:`._segment_kernels.contact_shear_noise`). The linked graph's connected
  components (union-find, numbered in raster order of their first taxel) with at
  least ``min_core`` taxels are cores; the contact regions are the 4-connected
  components of the contact (and invalid) taxels.
* **Chains** (:func:`._segment_kernels.split_chains`): along an edge a few degrees off
  the taxel rows the straddling taxels' area share changes by about ``tan(angle)`` of
  a taxel per taxel, so their directions step by less than ``edge_angle`` from one to
  the next and link the two faces into one component (15-25 deg faces at 5-20 deg to
  the grid read as one surface at 0 deg). A core whose taxel directions span more
  than ``merge_angle`` is cut without its taxels that have an unlinked contact
  neighbour (the direction steps); it is replaced when its pieces fall into groups
  that the merge rule below keeps apart and that a straight line along their edge
  direction ``n_a x n_b`` separates (an elongated land whose direction turns along it
  under torsion has no such edge and stays whole). Ideal two-face frames of
  :func:`~.synthetic.ridge_planes` 1 mm deep: 15-30 deg faces at 0-45 deg all two
  surfaces with exact normals (before: 8 of the 36 poses at 5-45 deg one surface).
* **Direction cores**: a narrow edge contact running
  diagonally over the grid (a hex key on its edge, two or three taxels wide) holds
  each flat's taxels as isolated pairs along a staircase, never 4-connected: the
  contact taxels outside every core whose direction differs from all core normals by
  more than ``edge_angle`` plus three noise levels are clustered by direction (same
  contact region; seed the strongest, members within ``edge_angle`` plus two noise
  levels of the cluster mean, two refinements, at most four clusters) and a cluster with ``min_core`` taxels and ``min_core_fraction`` of
  the force is a core too. A contact region still without a core becomes one core.
* **Merging**: within one contact region (4-connected), cores that touch (directly or
  through one small non-core component) and whose normals differ by less than
  ``merge_angle`` plus three standard errors of the difference (noise) are merged: a
  face split by noise or a dead row. Separate contact regions (two lobes astride a
  valley) stay separate surfaces, and so do parallel faces that do not touch.
* **Assignment**: taxels outside every core (straddling an edge, noisy rim taxels) join
  the surface of their region whose normal is closest to their direction: a taxel
  straddling an edge carries the area-weighted mix of both faces' forces and joins the
  face covering most of it. One-taxel-wide strips of such taxels along an edge that
  runs inside a taxel row, and the one-taxel-wide rounded edge between two flats,
  are dissolved into the two faces along the bisector (:func:`_dissolve_mixed`),
  and surfaces carrying less than ``small_surface_fraction`` of the normal force join
  their strongest neighbour (the project's force-bearing-surface rule, as in
  ``FrameTruth.boxes``).
* **Pressure valleys** (:func:`_split_valleys`): two parallel line contacts a taxel or
  two apart (a star key's two lobes astride a valley) touch on the grid and their force
  directions differ by only a few degrees (the pad averages each lobe's curvature:
  2-8 deg measured on the simulator's frames, against a 45 deg difference of the lobes'
  face normals), so no direction rule separates them; an elongated region whose
  normal-force profile across its axis has two peaks over a valley deeper than
  ``valley_ratio`` is split at the valley instead.
* **Normals** (:func:`_refine_normals`): from the core taxels touching no other surface,
  ``n ~ (-gx, -gy, 1)`` with ``(gx, gy)`` the force-weighted tilt ``sum(fx, fy)/sum(fn)``
  (the pressure-weighted mean normal for a curved face) or, when a uniform stick shear
  is statistically significant, the slope of the regression ``(fx, fy) = fn g + q``.
* Limitation: a shear that is proportional to the pressure (slip, or stick on a face
  of nearly uniform pressure) is indistinguishable from a tilt of the face; it ends up
  in the normal. A torsion about the contact centre shears two faces of an edge in
  opposite directions along the edge and tilts their normals along it. The total
  tangential load is always available from the frame sum.
* Limitation (measured, not modelled): at a 1 mm pitch a narrow ridge reads the same
  whether it is an edge between two flats (a hex key on its 0.3 mm rounded edge, two
  surfaces) or a curved lobe (a Torx key's lobe, one surface): across the contact the
  transverse force direction swings about +-30 deg in both, and a step model
  ``c + A tanh(d / 0.35 taxel)`` and a ramp ``c + b d`` fit both about equally (ratio
  of their weighted residuals 0.6-3.8 on hex edges, 0.75-3.1 on Torx lobes at the
  default noise; 0.1-1.6 and 0.15-1.25 on ideal frames). A step-model split of every
  narrow ridge was tried: on the hex edges the mIoU went 0.40 -> 0.65 and the normal
  error median 26.7 -> 11.0 deg, on the Torx lobes 0.57 -> 0.52 and 2.0 -> 12.9 deg;
  it is not used. Which of the two a ridge is takes a fit of the whole ridge against
  both line models, which :func:`~tactile_grasp.perception.pipeline.perceive` runs on
  narrow ridges, then segments them with :func:`segment_ridge` (the contact mask, then
  the ridge's faces; :func:`relabel_ridge` does the same to a finished segmentation):
  ``eval perception`` seeds 1/3/5, hex-edge IoU 0.40/0.39/0.35 -> 0.67/0.56/0.60, their
  face normals 27 -> 7-8 deg median, Torx-lobe IoU 0.57/0.59/0.62 -> 0.75/0.77/0.77;
  the faces' normals by the symmetric-tilt rule fitted to the whole ridge
  (:func:`_ridge_normals`, a parabola pressure across the line) then 2.4/4.0/3.3 deg,
  and 1.7/2.1/2.3 deg when the fit takes the below-threshold taxels too and the
  sensor's crosstalk is removed (``perceive(..., crosstalk=)``).
* Line contacts of the catalogue tools (measured on ``eval perception``; the test
  seeds in the README). Where a line-profile model explains the contact (the ridge
  test above; the valley test: a Torx key's valley, two lobe flanks,
  :func:`segment_valley`) the contact is the fitted model's, the taxels where it
  predicts force: the threshold misses the taxels a contact edge barely enters (their
  force is below the noise) and takes those that noise or crosstalk lift over it.
  Their normals follow the prism rule (:func:`_prism_directions`, :func:`prism_normals`
  for the single face of an elongated contact): a prism pressed along its axis has no
  along-line conforming traction, and the two faces of an edge or a valley are mirror
  images, so a friction shear common to both cancels in their difference. What stays
  is the across-line friction on a single face (a screwdriver's land: 5-10 deg), and,
  on the hex-key edges, the taxels straddling the edge (resolved shares near 0.5): split
  by the best straight line, the truth's own contact gives the hex edges an IoU of
  0.954, by the ridge fit's line 0.926 (seeds 1, 3, 5, the 60 frames with two truth
  surfaces; a 0.1 deg x 5 um grid search); the pipeline reaches 0.88 there (its own
  contact, and 6-7 % of the edges called one face) and 0.93-0.95 on the valleys.
* Invalid (NaN) taxels never enter any estimate; a NaN taxel whose 4-neighbours are
  mostly (>= 2) one surface inherits that label so that surfaces stay whole (a line
  model's contact labels its NaN taxels by their side of the line).

Implementation (speed, issue 5): the frame is read once into contiguous ``(3, N)``
rows and the per-frame passes are numba kernels (:mod:`._segment_kernels`: contact
mask, links and labellings; cores, merging and assignment; the mixed-strip
dissolution, small-surface merge, valley split, normal refinement and NaN fill);
neighbour tables are cached per pad shape (:func:`_tables`). Python keeps the
argument checks, the result records and the final projection. Against the numpy
formulation they replaced, labels, masks and thresholds are identical and normals
agree to 1e-13 relative (summation order) on 501 frames of all catalogue objects
(default and 5 % noise, ideal, with NaN taxels), 1,111 runs with non-default options
and 3,000 random frames of 1x1 to 20x20 pads. Exact ties are the exception: on
symmetric noise-free frames a taxel can score the same against two surfaces, or two
surfaces carry the same force, and the last bit of the summation order decides (a
review found 4 such frames in 5,500 random ones); neither answer is more right.

The per-surface scalar map is the paper's "dimensionality reduction": the normal force
``p = (-fx, -fy, fn) . n`` [N] per taxel (pressure ``p / pitch**2`` [Pa]).
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from .._checks import (
    MAX_PITCH,
    as_array,
    as_finite_float,
    check_nonnegative,
    check_pitch,
    check_range,
)
from ..exceptions import InputError, NonFiniteError, ShapeError
from . import _segment_kernels as _k
from ._grid import grid

__all__ = [
    "Surface",
    "Segmentation",
    "segment_surfaces",
    "segment_ridge",
    "relabel_ridge",
    "taxel_centres",
]

_FLIP = np.array([-1.0, -1.0, 1.0])
#: relabel_ridge: a face's normal comes from its taxels whose centre is farther than this
#: from the line [pitch] (0.5: the taxel lies on one side; picked on seed 7, 0.45-0.55 alike)
#: where the ridge fit of :func:`_ridge_normals` fails
_RIDGE_CORE = 0.5
#: the ridge fit's taxels: within this distance of the line [pitch] ...
RIDGE_TILT_BAND = 2.5
#: ... and the range of its contact half-width [pitch]
RIDGE_HALF_WIDTH = (0.05, 2.0)
#: a ridge whose taxels wholly on one side of the line carry this share of each side's
#: normal force, or whose fitted half-width reaches the range's end, keeps the core
#: directions (pure face forces: exact for a wide ridge, which the parabola fits
#: poorly; the ``eval perception`` ridges stay below 0.3, an analytic 25 deg wedge
#: pressed 1.2 mm deep has 0.44-0.55) [-]
RIDGE_PURE_SHARE = 0.4
#: A fitted narrow two-face ridge takes the contact of its line model: the taxels
#: (valid or not) whose footprint reaches the line contact ``|s| < a`` of the fitted half-width,
#: within the thresholded contact's extent along the line (the threshold misses the
#: taxels a contact edge barely enters, below the noise, and takes the ones that noise
#: or the crosstalk spill lift over it). ``eval perception`` hex-key edges (tuning
#: seeds 7, 11): IoU 0.59 -> 0.71; ``a`` minus 0.025-0.1 taxel gave 0.716-0.720.
RIDGE_MODEL_CONTACT = True
#: Touching surfaces whose mean force directions differ by less than this many standard
#: errors of the difference are one surface (:func:`_merge_noise`) [-]; 0: off. The
#: fragments are chosen by direction, so they differ by more than their own noise
#: suggests: 3 left a synthetic light flat in more pieces than 5. ``eval perception``
#: tuning seeds 7 / 11 / 13: irregular-button IoU 0.19-0.23 -> 0.32-0.33, seed 13's hex
#: flats 0.65 -> 0.80 (a fragmented flat), the other cases unchanged; mIoU over all
#: frames +0.009 / +0.009 / +0.027.
NOISE_MERGE_SIGMAS = 5.0
#: a fitted face tilt beyond 60 deg (the simulator's cap on the conforming tilt) is a
#: failed fit: the core directions stand
_TAN_MAX_TILT = math.tan(math.radians(60.0))
#: Largest noise allowance added to ``edge_angle`` for a link [rad].
_MAX_EXTRA = math.radians(30.0)


def taxel_centres(rows: int, cols: int, pitch: float) -> tuple[np.ndarray, np.ndarray]:
    """Pad-frame taxel centre coordinates ``(x, y)`` [m], each ``(rows, cols)``.

    ``x = (c - (cols-1)/2) * pitch``, ``y = (r - (rows-1)/2) * pitch`` (CONTRIBUTING.md).
    """
    g = grid(int(rows), int(cols), float(pitch))
    return g.x.reshape(rows, cols), g.y.reshape(rows, cols)


@dataclass(frozen=True)
class Surface:
    """One force-bearing surface.

    Attributes:
        label: index of the surface in ``Segmentation.surfaces`` (and in ``labels``).
        normal: unit contact normal [-] (pad frame, into the object).
        n_taxels: number of taxels [-] (including invalid taxels filled from neighbours).
        total_normal_force: sum of the normal-projected forces ``p`` [N].
        pitch: taxel pitch [m].
        segmentation: the :class:`Segmentation` it belongs to.

    Properties (computed on access): ``mask`` ``(rows, cols)`` bool, the surface's
    taxels; ``core_mask`` the taxels of its locally constant-direction core (those the
    normal was estimated from); ``normal_force`` ``(rows, cols)`` the normal-projected
    force ``p = (-fx, -fy, fn) . n`` [N] (0 off-surface); ``pressure`` ``p / pitch**2``
    [Pa]; ``tangential_residual`` ``(rows, cols, 3)`` the part of the force on the pad
    not explained by the normal, ``F_pad + p n`` [N] (0 off-surface).
    """

    label: int
    normal: np.ndarray
    n_taxels: int
    total_normal_force: float
    pitch: float
    segmentation: Segmentation = field(repr=False, compare=False)

    @property
    def mask(self) -> np.ndarray:
        return self.segmentation.labels == self.label

    @property
    def core_mask(self) -> np.ndarray:
        return self.segmentation.core & self.mask

    @property
    def tangential_residual(self) -> np.ndarray:
        return np.where(self.mask[..., None], self.segmentation.tangential_residual, 0.0)

    @property
    def normal_force(self) -> np.ndarray:
        return np.where(self.mask, self.segmentation.normal_force, 0.0)

    @property
    def pressure(self) -> np.ndarray:
        return self.normal_force / (self.pitch * self.pitch)


@dataclass(frozen=True)
class Segmentation:
    """Surfaces of one frame.

    Attributes:
        labels: ``(rows, cols)`` int, surface index per taxel, ``-1`` off-contact
            (invalid taxels inside a surface carry its label).
        surfaces: the surfaces, sorted by decreasing total normal force.
        normals: ``(n_surfaces, 3)`` their unit contact normals [-].
        contact_mask: ``(rows, cols)`` bool, valid taxels with ``fn > threshold``
            (the direction rules); a line model's split (:func:`segment_ridge`,
            :func:`segment_valley`, :func:`relabel_ridge`) holds the model's contact,
            invalid taxels included (labelled by their side of the line).
        valid_mask: ``(rows, cols)`` bool, finite taxels.
        forces: ``(rows, cols, 3)`` the frame forces with invalid taxels zeroed [N].
        normal_force: ``(rows, cols)`` the scalar ("dimensionality-reduced") map: each
            contact taxel's force projected on its own surface's normal, ``p`` [N].
        unit_forces: ``(rows * cols, 3)`` unit frame forces ``(fx, fy, fn)/|F|`` (0
            off-contact); the contact direction is ``(-ux, -uy, uz)``.
        core: ``(rows, cols)`` bool, taxels of the surface cores (locally constant
            direction; the normals are estimated from them).
        threshold: normal-force contact threshold used [N].
        pitch: taxel pitch [m].
        line: ``(angle [rad], lateral [m])`` of the line ``-sin(angle) x + cos(angle) y
            = lateral`` between the two surfaces of a line split (:func:`segment_ridge`
            with two faces, :func:`segment_valley`, :func:`relabel_ridge`: the fitted
            line the pipeline split along), None otherwise. :func:`~.edges.find_edges`
            reports it as that pair's edge line.

    Properties (computed on access): ``direction`` ``(rows, cols, 3)`` unit contact
    directions ``(-fx, -fy, fn)/|F|``; ``pressure`` ``normal_force / pitch**2`` [Pa];
    ``tangential_residual`` ``(rows, cols, 3)`` ``F_pad + p n`` per taxel [N].
    """

    labels: np.ndarray
    surfaces: tuple[Surface, ...]
    normals: np.ndarray
    contact_mask: np.ndarray
    valid_mask: np.ndarray
    forces: np.ndarray
    normal_force: np.ndarray
    unit_forces: np.ndarray = field(repr=False)
    core: np.ndarray = field(repr=False)
    threshold: float = 0.0
    pitch: float = 1.0
    line: tuple[float, float] | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        # A Segmentation built or edited by hand (``dataclasses.replace``) is checked
        # and its arrays put in C order, as the compiled passes of its consumers
        # (summaries, edges) need; segment_surfaces builds its own without __init__.
        set_ = object.__setattr__
        lab = np.ascontiguousarray(self.labels)
        if lab.ndim != 2:
            raise ShapeError("labels", lab.shape, "(rows, cols)")
        k = len(self.surfaces)
        if lab.size and (int(lab.max()) >= k or int(lab.min()) < -1):
            raise InputError(
                "labels", f"[{int(lab.min())}, {int(lab.max())}]",
                f"labels in [-1, {k - 1}] (one per surface, -1 off-contact)",
            )  # fmt: skip
        set_(self, "labels", lab)
        for name, shape in (
            ("forces", (*lab.shape, 3)),
            ("normals", (k, 3)),
            ("contact_mask", lab.shape),
            ("valid_mask", lab.shape),
            ("normal_force", lab.shape),
            ("core", lab.shape),
        ):
            a = getattr(self, name)
            if a is None and name == "valid_mask":  # optional: every taxel valid
                continue
            a = np.ascontiguousarray(a)
            if a.shape != shape:
                raise ShapeError(name, a.shape, str(shape))
            set_(self, name, a)

    @property
    def n_surfaces(self) -> int:
        return len(self.surfaces)

    @property
    def direction(self) -> np.ndarray:
        return (self.unit_forces * _FLIP).reshape(*self.labels.shape, 3)

    @property
    def pressure(self) -> np.ndarray:
        return self.normal_force / (self.pitch * self.pitch)

    @property
    def tangential_residual(self) -> np.ndarray:
        lab = self.labels.ravel()
        ext = np.zeros((self.n_surfaces + 1, 3))
        ext[1:] = self.normals
        n = ext.take(lab + 1, axis=0)
        f_pad = self.forces.reshape(-1, 3) * _PAD
        p = self.normal_force.ravel()
        out = np.where((lab >= 0)[:, None], f_pad + p[:, None] * n, 0.0)
        return out.reshape(*self.labels.shape, 3)


_PAD = np.array([1.0, 1.0, -1.0])


class _ConstMask(dict):
    """``(N,)`` constant bool masks by taxel count: all False (``_NO_NAN``: a frame
    without NaN, no dissolved taxels) or all True (``_NOT_NAN``: every taxel valid).
    Shared and never written; left writable so that the kernels see the same array type
    as a frame's own NaN mask (a read-only array is another numba type and would
    compile every kernel a second time)."""

    def __init__(self, value: bool):
        super().__init__()
        self.value = bool(value)

    def __missing__(self, n):
        m = np.full(n, self.value, dtype=bool)
        self[n] = m
        return m


_NO_NAN = _ConstMask(False)
_NOT_NAN = _ConstMask(True)
_NO_BAD = np.zeros(0, dtype=np.intp)  # no invalid taxels to fill


def _new(cls, **fields):
    """A frozen dataclass instance from all its fields (what the generated ``__init__``
    does, without one ``object.__setattr__`` call per field)."""
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj


@lru_cache(maxsize=64)
def _options(
    edge_angle, merge_angle, relative_threshold, min_core, min_core_fraction, noise_sigmas,
    shear_sigmas, small_surface_fraction, valley_ratio, dissolve_mixed, touching_only,
    extra_cores,
):  # fmt: skip
    """The options checked and normalised to the kernels' types (floats, int, bools):
    an int where a float is expected would otherwise compile the kernels again, seconds
    in the middle of a control loop. Cached on the raw values."""
    out = (
        check_range("edge_angle", edge_angle, 0.0, np.pi / 2, inclusive=False, unit="rad"),
        check_range("merge_angle", merge_angle, 0.0, np.pi, unit="rad"),
        check_range("relative_threshold", relative_threshold, 0.0, 1.0, unit="-"),
        min_core,
        check_range("min_core_fraction", min_core_fraction, 0.0, 1.0, unit="-"),
        check_nonnegative("noise_sigmas", noise_sigmas, "-"),
        check_nonnegative("shear_sigmas", shear_sigmas, "-"),
        check_nonnegative("small_surface_fraction", small_surface_fraction, "-"),
        check_range("valley_ratio", valley_ratio, 0.0, 1.0, unit="-"),
        bool(dissolve_mixed),
        bool(touching_only),
        bool(extra_cores),
    )
    if int(min_core) != min_core or not 1 <= min_core <= 2**31:
        raise InputError("min_core", min_core, "an integer in [1, 2**31] (taxels)")
    if out[8] >= 1.0:
        raise InputError("valley_ratio", valley_ratio, "a fraction in [0, 1) (0: off)")
    return (*out[:3], int(min_core), *out[4:])


def _forces(forces) -> np.ndarray:
    if isinstance(forces, np.ndarray) and forces.dtype == np.float64:
        f = forces
    else:
        f = as_array("forces", forces, allow_nan=True, finite=False)
    if f.ndim != 3 or f.shape[2] != 3 or f.shape[0] < 1 or f.shape[1] < 1:
        raise ShapeError("forces", f.shape, "(rows, cols, 3) with rows, cols >= 1")
    if not f.flags.c_contiguous:  # a strided view (a slice, a frame of a log)
        f = np.ascontiguousarray(f)
    return f


def segment_surfaces(
    forces,
    pitch: float,
    *,
    contact_threshold: float | None = None,
    relative_threshold: float = 0.04,
    edge_angle: float = math.radians(10.0),
    merge_angle: float = math.radians(20.0),
    min_core: int = 3,
    min_core_fraction: float = 0.02,
    noise_sigmas: float = 3.0,
    small_surface_fraction: float = 0.10,
    shear_sigmas: float = 3.0,
    dissolve_mixed: bool = True,
    touching_only: bool = True,
    extra_cores: bool = True,
    valley_ratio: float = 0.6,
) -> Segmentation:
    """Split a frame into force-bearing surfaces by force direction.

    Args:
        forces: ``(rows, cols, 3)`` frame forces ``(fx, fy, fn)`` [N]; NaN marks an
            invalid taxel (inf is rejected).
        pitch: taxel pitch [m].
        contact_threshold: a taxel is in contact when ``fn`` exceeds this [N]; default
            ``max(relative_threshold * max(fn), median(fn) + noise_sigmas * sigma)``
            with ``sigma = 1.4826 * MAD(fn)`` the robust noise level of the frame
            (capped at a quarter of the peak); taxels above ``median(fn) + sigma``
            that are 4-neighbours of such a taxel are in contact too (hysteresis, as
            in Canny's edge detector; one step: not their neighbours in turn).
        relative_threshold: fraction [-] of the peak normal force used when
            ``contact_threshold`` is None.
        edge_angle: neighbours whose force directions differ by more than this [rad]
            are not linked (a direction step: an edge).
        merge_angle: cores whose normals differ by less than this [rad] are merged.
        min_core: smallest number of taxels of a core [-].
        min_core_fraction: smallest share [-] of the total normal force of a core.
        noise_sigmas: noise multiples [-] for the automatic threshold (0: off).
        small_surface_fraction: a surface carrying less than this share [-] of the
            normal force joins the neighbouring surface it shares the longest border
            with (the project's force-bearing-surface rule: fillets, rounded corners
            and fragments belong to the surface they border).
        shear_sigmas: significance [-] (standard errors) a uniform frictional shear
            must reach to be separated from the normals (0: never; see
            :func:`_refine_normals`).
        touching_only: merge only cores that touch (directly or through one small
            non-core component), so that two lobes with parallel normals stay apart.
        extra_cores: also make cores of direction clusters of taxels that are not
            4-connected (see *Direction cores* above): the flats of a narrow edge
            contact running diagonally over the grid.
        dissolve_mixed: dissolve one-taxel-wide strips of straddling taxels (see
            :func:`_dissolve_mixed`) into the two faces they lie between.
        valley_ratio: an elongated contact region whose pressure profile across its
            axis has two peaks with a valley below this fraction [-] of the lower peak
            is split at the valley into two surfaces (two lobes of a star key astride a
            valley), whatever the direction cores said (0: off; see
            :func:`_split_valleys`).

    Returns:
        A :class:`Segmentation`; no contact gives zero surfaces and all labels ``-1``.
    """
    (
        edge_angle, merge_angle, relative_threshold, min_core, min_core_fraction,
        noise_sigmas, shear_sigmas, small_surface_fraction, valley_ratio, dissolve_mixed,
        touching_only, extra_cores,
    ) = _options(
        edge_angle, merge_angle, relative_threshold, min_core, min_core_fraction,
        noise_sigmas, shear_sigmas, small_surface_fraction, valley_ratio, dissolve_mixed,
        touching_only, extra_cores,
    )  # fmt: skip
    f, ft, nan, pitch, rows, cols, tb, front = _front(
        forces, pitch, contact_threshold, relative_threshold, noise_sigmas, edge_angle
    )
    cf, thr, peak, ut, mag, sigma_t, comp, n_comp, reg_flat, n_reg, linked = front
    fn = ft[2]
    if peak <= 0.0 or n_comp == 0:
        return _empty(f, nan, thr, pitch)
    # Cores, direction cores, orphan regions, the greedy merge of cores into surfaces
    # and the assignment of the other contact taxels (compiled).
    lab, core, nf = _k.group_cores(
        comp, n_comp, cf, ut, ft, mag, reg_flat, n_reg, sigma_t, edge_angle, merge_angle,
        min_core, min_core_fraction, extra_cores, touching_only, tb.pair_i, tb.pair_j, linked,
        cols,
    )  # fmt: skip
    n_surf = nf.shape[0]
    u = ut.T  # (N, 3) view: unit frame forces per taxel
    if n_surf > 2 and dissolve_mixed:
        lab, nf, n_surf, mixed = _dissolve_mixed(lab, nf, u, rows, cols)
        if mixed is not None:  # dissolved taxels mix two faces: no normal estimate
            core &= ~mixed
    else:
        mixed = None
    if n_surf > 1 and small_surface_fraction > 0.0:
        lab, nf, n_surf = _merge_small(lab, nf, fn, rows, cols, small_surface_fraction)
        core &= lab >= 0
    if n_surf > 1 and NOISE_MERGE_SIGMAS > 0.0:
        lab, nf, n_surf = _merge_noise(lab, nf, ft, rows, cols, sigma_t)
    if valley_ratio > 0.0:
        got = _split_valleys(lab, nf, ft, cf, rows, cols, valley_ratio)
        if got is not None:
            lab, nf, n_surf, split = got
            core |= split
            if mixed is not None:
                mixed &= ~split
    nf = _refine_normals(lab, core, ft, nf, rows, cols, shear_sigmas, mixed)
    return _finish(lab, core, nf, ft, f, nan, cf, u, thr, pitch, rows, cols, tb)


def _front(
    forces, pitch, contact_threshold, relative_threshold, noise_sigmas, edge_angle, links=True
):
    """The checked frame and the compiled front pass of :func:`segment_surfaces`:
    ``(f, ft, nan, pitch, rows, cols, tables, front)`` with ``f`` the frame with invalid
    taxels zeroed, ``ft`` its (3, N) rows, ``nan`` the (rows, cols) invalid mask or None,
    and ``front`` the outputs of :func:`._segment_kernels.front` (contact mask, unit
    forces, direction links and the components of both labellings); ``links`` False:
    those of :func:`._segment_kernels.contact_pass` (the contact alone: the line
    splits)."""
    f = _forces(forces)
    if not (type(pitch) is float and 0.0 < pitch <= MAX_PITCH):  # fast path: a float
        pitch = check_pitch("pitch", pitch)
    rows, cols, _ = f.shape
    n_tax = rows * cols
    nan = nan_flat = None
    ft, f0, nan_flat, n_inf = _k.frame_rows(f)  # (3, N) contiguous rows fx, fy, fn
    if n_inf:
        raise NonFiniteError("forces", n_inf, f.size, "inf")
    if nan_flat.any():  # invalid taxels: zero in f and ft
        nan = nan_flat.reshape(rows, cols)
        f = f0
    else:
        nan_flat = None
    if contact_threshold is None:
        given = -1.0
    else:
        given = check_nonnegative("contact_threshold", contact_threshold, "N")
    tb = _tables(rows, cols)
    if not links:
        front = _k.contact_pass(ft, tb.nbr4t, relative_threshold, noise_sigmas, given)
        return f, ft, nan, pitch, rows, cols, tb, front
    # Contact mask, unit forces, noise-aware direction links and the components of
    # the linked graph and of the contact regions, in one compiled pass.
    front = _k.front(
        ft, _NO_NAN[n_tax] if nan_flat is None else nan_flat, tb.pair_i, tb.pair_j,
        tb.nbr4t, relative_threshold, noise_sigmas, given, edge_angle, _MAX_EXTRA,
    )  # fmt: skip
    return f, ft, nan, pitch, rows, cols, tb, front


def segment_ridge(
    forces,
    pitch: float,
    two_faces: bool,
    angle: float,
    lateral: float,
    *,
    contact=None,
    rim_inset: float = 0.0,
    **options,
) -> Segmentation:
    """``relabel_ridge(segment_surfaces(forces, pitch, **options), two_faces, angle,
    lateral, rim_inset=rim_inset)`` without the direction rules' passes (the ridge
    labels do not depend on them): the contact mask of :func:`segment_surfaces`, then the ridge labels and
    normals of :func:`relabel_ridge`. The same labels and normals (tests). ``options``
    are :func:`segment_surfaces`' keyword options, checked as it checks them; only the
    contact threshold's and ``shear_sigmas`` act here (``edge_angle`` only links
    directions, which a line split does not use). ``contact``, ``rim_inset``: as
    :func:`relabel_ridge`'s."""
    return _line_split(
        forces, pitch, bool(two_faces), angle, lateral, contact, options, False, rim_inset
    )


def segment_valley(
    forces,
    pitch: float,
    angle: float,
    lateral: float,
    *,
    contact=None,
    rim_inset: float = 0.0,
    **options,
) -> Segmentation:
    """A contact on both flanks of a valley (the two lobes of a Torx key either side of
    the valley between them, pressed together on the pad), split along the valley's
    line ``-sin(angle) x + cos(angle) y = lateral`` [rad, m]: the contact taxels on each
    side are one surface, with its normal by the direction rules' final rule
    (:func:`_refine_normals`: the conforming traction proportional to the normal
    force, a friction uniform per area), then the prism rule
    (:func:`_prism_directions`: the two flanks mirror images about the valley's plane). Each flank of a Torx valley is its own curved
    face; the direction rules split most such frames the same way but not all, and a
    fitted line puts the split where the valley is. The contact is the thresholded one
    unless ``contact`` is given (as :func:`relabel_ridge`'s:
    :func:`~tactile_grasp.perception.pipeline.perceive` passes the fitted valley
    profile's); ``rim_inset`` as :func:`relabel_ridge`'s. ``options``:
    :func:`segment_surfaces`' keyword options, checked as it checks them; the contact
    threshold's and ``shear_sigmas`` act here."""
    return _line_split(forces, pitch, True, angle, lateral, contact, options, True, rim_inset)


def _line_split(
    forces, pitch, two_faces, angle, lateral, contact, options, refine_sides, rim_inset=0.0
):
    """:func:`segment_ridge` / :func:`segment_valley`: the checked options and line, the
    front pass's contact, then :func:`_ridge_segmentation`."""
    contact_threshold, opts = _checked_options(options)
    edge_angle, relative_threshold, noise_sigmas, shear_sigmas = opts[0], opts[2], opts[5], opts[6]
    angle = as_finite_float("angle", angle)
    lateral = as_finite_float("lateral", lateral)
    f, ft, nan, pitch, rows, cols, tb, front = _front(
        forces, pitch, contact_threshold, relative_threshold, noise_sigmas, edge_angle, False
    )
    inset = _check_inset(rim_inset, pitch)  # checked on every frame, contact or not
    cf, thr, peak, ut, _, _, _, n_cf = front  # _k.contact_pass's outputs
    if peak <= 0.0 or n_cf == 0:  # no contact taxel
        return _empty(f, nan, thr, pitch)
    return _ridge_segmentation(
        ft, f, nan, cf, ut.T, thr, pitch, rows, cols, tb, two_faces, angle, lateral, shear_sigmas,
        _contact_rule(contact, (rows, cols)), refine_sides, inset,
    )  # fmt: skip


@lru_cache(maxsize=1)
def _option_defaults() -> tuple[dict, tuple[str, ...]]:
    """:func:`segment_surfaces`' keyword options with their defaults, and the order of
    :func:`_options`' arguments (both read from the signatures: one source of truth)."""
    sig = inspect.signature(segment_surfaces)
    defaults = {k: p.default for k, p in sig.parameters.items() if k not in ("forces", "pitch")}
    return defaults, tuple(inspect.signature(_options).parameters)


@lru_cache(maxsize=1)
def _default_options():
    """:func:`_checked_options` of no options (the common call, computed once)."""
    defaults, order = _option_defaults()
    return defaults["contact_threshold"], _options(*(defaults[k] for k in order))


def _checked_options(options: dict):
    """``(contact_threshold, normalised options of _options)`` from keyword options of
    :func:`segment_surfaces`, with its errors (an unknown name raises a TypeError)."""
    if not options:
        return _default_options()
    defaults, order = _option_defaults()
    unknown = set(options) - set(defaults)
    if unknown:
        raise TypeError(f"segment_surfaces() got unexpected keyword arguments {sorted(unknown)}")
    vals = {**defaults, **options}
    return vals["contact_threshold"], _options(*(vals[k] for k in order))


def _ridge_segmentation(
    ft,
    f,
    nan,
    cf,
    u,
    thr,
    pitch,
    rows,
    cols,
    tb,
    two_faces,
    angle,
    lateral,
    shear_sigmas,
    contact=None,
    refine_sides=False,
    rim_inset=0.0,
) -> Segmentation:
    """The ridge labels, cores and normals (:func:`relabel_ridge`) and the result.
    ``contact``: None (the thresholded mask ``cf``, or the fitted ridge's line contact),
    or a callable taking the valid thresholded contact (N,) and returning the contact
    (N,) bool to split (a line model's: :func:`~.pipeline.perceive`).
    ``refine_sides``: the two sides' normals by :func:`_refine_normals` instead of the
    ridge fit (:func:`segment_valley`). ``rim_inset`` [m]: the border taxels' side of
    the line (and core) at their centres moved that far into the pad
    (:func:`_side_positions`)."""
    g = grid(rows, cols, float(pitch))
    sx, sy = _side_positions(rows, cols, float(pitch), float(rim_inset))
    nan_f = None if nan is None else nan.ravel()
    valid = _NOT_NAN[cf.size] if nan is None else ~nan_f
    inside = cf if nan is None else cf & valid
    given = contact is not None
    # the normals come from the thresholded contact's measured forces (a model's
    # contact adds taxels of noise-level force); a model's contact is split below
    none = _NO_NAN[cf.size]
    lab, core, nf = _k.ridge_labels(
        ft, inside, none, sx, sy, float(angle), float(lateral), bool(two_faces),
        _RIDGE_CORE * pitch,
    )  # fmt: skip
    fitted = False
    modelled = given  # a model's contact labels its invalid taxels itself
    if nf.shape[0] == 1 or refine_sides:
        nf = _refine_normals(lab, core, ft, nf, rows, cols, shear_sigmas)
    else:
        nf, a = _ridge_normals(ft, inside, valid, g, float(angle), float(lateral), float(pitch), nf)
        fitted = math.isfinite(a)
        if RIDGE_MODEL_CONTACT and not given and math.isfinite(a):
            # the contact of the fitted line model, not the thresholded one; its invalid
            # taxels are labelled by their side of the line (the neighbour vote of
            # _finish would leave one in a line one taxel wide unlabelled)
            cf = _k.ridge_contact(inside, g.x, g.y, float(angle), float(lateral), pitch, a)
            modelled = True
            inside, extra = (cf, none) if nan is None else (cf & valid, cf & nan_f)
            lab, core, _ = _k.ridge_labels(
                ft, inside, extra, sx, sy, float(angle), float(lateral), True,
                _RIDGE_CORE * pitch,
            )  # fmt: skip
    if given:
        cf = _given_contact(contact, inside)
        inside, extra = (cf, none) if nan is None else (cf & valid, cf & nan_f)
        if not inside.any():
            return _empty(f, nan, thr, pitch)  # the model's contact holds no valid taxel
        lab, core, nf_model = _k.ridge_labels(
            ft, inside, extra, sx, sy, float(angle), float(lateral), nf.shape[0] == 2,
            _RIDGE_CORE * pitch,
        )  # fmt: skip
        if nf_model.shape[0] != nf.shape[0]:  # the model's contact left one side empty
            nf = _refine_normals(lab, core, ft, nf_model, rows, cols, shear_sigmas)
            fitted = False
    if not fitted:
        nf = _prism_directions(nf, float(angle))  # the ridge fit's normals have that form
    # a model's contact has labelled its invalid taxels; those outside it are off-contact
    line = (float(angle), float(lateral))
    return _finish(lab, core, nf, ft, f, nan, cf, u, thr, pitch, rows, cols, tb, not modelled, line)


def _check_inset(rim_inset, pitch: float) -> float:
    """``rim_inset`` [m] checked: a number in ``[0, pitch / 2)`` (``pitch`` [m] checked
    too when the fast path does not take it)."""
    if type(rim_inset) is float and type(pitch) is float and 0.0 <= rim_inset < 0.5 * pitch:
        return rim_inset  # fast path
    pitch = check_pitch("pitch", pitch)
    v = as_finite_float("rim_inset", rim_inset)
    if not 0.0 <= v < 0.5 * pitch:
        raise InputError(
            "rim_inset", rim_inset, f"a distance in [0, {0.5 * pitch:g}) m (half a pitch)"
        )
    return v


@lru_cache(maxsize=16)
def _side_positions(rows: int, cols: int, pitch: float, inset: float):
    """``(x, y)`` (N,) [m]: the taxel centres, those of the border rows and columns
    moved ``inset`` [m] into the pad (a corner both ways): where a border taxel's force
    acts when the pad's rounded rim leaves its outer part unloaded (the line splits'
    side of the line, :func:`relabel_ridge`). Read-only; the grid's own arrays for 0."""
    g = grid(rows, cols, pitch)
    if inset == 0.0:
        return g.x, g.y
    x = g.x.copy()
    y = g.y.copy()
    if cols > 1:
        x[g.col == 0] += inset
        x[g.col == cols - 1] -= inset
    if rows > 1:
        y[g.row == 0] += inset
        y[g.row == rows - 1] -= inset
    for a in (x, y):
        a.setflags(write=False)
    return x, y


def _given_contact(contact, inside) -> np.ndarray:
    """The (N,) bool contact that ``contact(inside)`` returns, checked."""
    cf = np.asarray(contact(inside))
    if cf.dtype != bool or cf.shape != inside.shape:
        raise InputError(
            "contact", f"<{cf.dtype} array of shape {cf.shape}>", f"{inside.shape} bool"
        )
    return np.ascontiguousarray(cf)


def _prism_directions(nf, angle: float):
    """Unit force directions ``nf`` (k, 3) of a prism's contact along the line at
    ``angle`` [rad]: without their along-line part, and for two faces with the
    across-line part split by the symmetric-tilt rule (``±`` half the difference).

    Model: a prism pressed along its axis (the line in the pad plane) is invariant
    along it, so its faces' conforming traction has no along-line part; a friction
    shear shifts every face's force direction the same way, which the difference of
    two mirror-image faces (the two faces of an edge, the two flanks of a valley)
    cancels. What is left of the friction is the across-line part on a single face.
    ``eval perception`` (seeds 5, 7, default): Torx-valley flank normals 2.09 -> 0.92
    deg median (1.12 with the along-line part removed alone), hex-key flats 1.93 ->
    1.25, Torx lobes 1.46 -> 0.84, screwdriver lands 9.0 -> 7.0 (their across-line
    friction stays). The fitted ridge's normals have that form already."""
    k = nf.shape[0]
    if k not in (1, 2):
        return nf
    sn, cs = math.sin(angle), math.cos(angle)
    rows = nf.tolist()  # plain floats: a few operations on one or two vectors
    if not all(r[2] > 0.0 for r in rows):
        return nf  # a direction in the pad plane: nothing to project
    across = [(-sn * r[0] + cs * r[1]) / r[2] for r in rows]  # tan of the across tilt
    if k == 2:
        half = 0.5 * (across[0] - across[1])
        across = [half, -half]
    return _across_normals(across, sn, cs)


def _across_normals(tans, sn: float, cs: float) -> np.ndarray:
    """(k, 3) unit normals tilted across the line at angle ``atan2(sn, cs)`` by ``atan``
    of each of ``tans`` (towards the line's left normal ``(-sn, cs)``), none along it."""
    out = []
    for t in tans:
        c = 1.0 / math.sqrt(t * t + 1.0)
        out.append((-sn * t * c, cs * t * c, c))
    return np.array(out)


def prism_normals(seg: Segmentation, angle: float) -> Segmentation:
    """``seg`` with the normals of a prism pressed along the line at ``angle`` [rad]
    (:func:`_prism_directions`: no along-line part; two surfaces by the
    symmetric-tilt rule); the normal-projected forces follow, the labels stay. A
    segmentation of more than two surfaces is returned as it is.
    """
    angle = as_finite_float("angle", angle)
    k = seg.n_surfaces
    if k not in (1, 2):
        return seg
    rows, cols = seg.labels.shape
    ft = seg.forces.reshape(rows * cols, 3).T.copy()
    nan = None if seg.valid_mask.all() else ~seg.valid_mask
    nf = _prism_directions(np.asarray(seg.normals) * _FLIP, angle)
    return _finish(
        seg.labels.ravel(), seg.core.ravel(), nf, ft, seg.forces, nan, seg.contact_mask.ravel(),
        seg.unit_forces, seg.threshold, seg.pitch, rows, cols, _tables(rows, cols), False,
    )  # fmt: skip


def _ridge_normals(ft, inside, valid, g, angle, lateral, pitch, nf):
    """The two faces' normals of a ridge by the symmetric-tilt rule, from a fit of the
    whole ridge (``nf`` (2, 3) the core taxels' mean directions, kept if the fit fails),
    and the fitted contact half-width ``a`` [m] (NaN where ``nf`` is kept).

    Model (a prism's edge pressed along its axis, the edge line in the pad plane): the
    faces are mirror images about the plane through the line and the pad normal, each
    tilted by φ across the line, so the conforming traction is ``p·tan φ`` pointing
    away from the line on either side and has no along-line part; the pressure across
    the line is a parabola ``p(s) = P·(1 - s²/a²)`` (a line contact of half-width
    ``a``), and each taxel reports its footprint's integral of it. A taxel next to the
    line holds both faces' tractions, which cancel in part; the core taxels alone are
    too few on a one- or two-taxel-wide ridge (their mean direction underestimates φ:
    the hex-key edge's 30 deg faces came out at 20-29 deg). So ``a`` is fitted to the
    normal forces of the valid taxels within ``RIDGE_TILT_BAND`` of the line and within
    the contact's along-line extent, below the contact threshold or not (the
    thresholded taxels alone include only the weak ones that noise lifted over the
    threshold: a wider profile, a smaller tilt), and the
    across-line shear is regressed on the side-signed pressure each taxel then holds
    (slope ``tan φ``) plus a friction uniform per contact area (the brush model's
    stick shear of a tangential load), which the rule removes with the along-line
    shear. Compiled: :func:`._segment_kernels.ridge_tilt`. Fitted tilt of the hex key's
    30 deg faces (``eval perception`` frames, median): 30.0 deg on ideal frames (seeds
    1, 3); at the default noise 26-28 deg with the thresholded taxels only, 27.5-28
    with every valid one (seeds 1/3/5/7), 29-30 when the sensor's 1 % crosstalk is
    removed too (``perceive(..., crosstalk=)``: its spill widens the profile).
    Limitations: an asymmetric edge (faces of unequal tilt) gets the mean tilt.
    """
    t, a, pure = _k.ridge_tilt(
        ft, inside, valid, g.x, g.y, angle, lateral, pitch, RIDGE_TILT_BAND * pitch,
        RIDGE_HALF_WIDTH[0] * pitch, RIDGE_HALF_WIDTH[1] * pitch,
    )  # fmt: skip
    wide = pure >= RIDGE_PURE_SHARE or not a < 0.95 * RIDGE_HALF_WIDTH[1] * pitch
    if wide or not (math.isfinite(t) and abs(t) <= _TAN_MAX_TILT):
        return nf, math.nan  # a wide ridge (its core taxels: pure face forces) or no fit
    # the two faces tilt away from the line on either side (surface 1 on its left)
    return _across_normals((-t, t), math.sin(angle), math.cos(angle)), a


def _finish(
    lab, core, nf, ft, f, nan, cf, u, thr, pitch, rows, cols, tb, fill: bool = True, line=None
) -> Segmentation:
    """The :class:`Segmentation` of flat labels ``lab`` (N,) with the unit force
    directions ``nf`` (k, 3) of its surfaces: normal-projected forces, surfaces sorted by
    decreasing normal force, invalid taxels labelled from their neighbours (``fill``;
    False: labels already final); ``line``: the split line ``(angle, lateral)`` a
    two-surface result records (``Segmentation.line``)."""
    n_surf = nf.shape[0]
    bad = _NO_BAD if nan is None or not fill else nan.ravel().nonzero()[0]
    lab, p, totals, perm, n_per = _k.finish_pass(ft, lab, nf, bad, tb.nbr4t)
    if n_surf > 1:
        nf = nf[perm]
    labels = lab.reshape(rows, cols)
    n_per = n_per.tolist()
    normals = nf * _FLIP
    seg = _new(
        Segmentation,
        labels=labels,
        surfaces=(),
        normals=normals,
        contact_mask=cf.reshape(rows, cols),
        valid_mask=_valid(nan, rows, cols),
        forces=f,
        normal_force=p.reshape(rows, cols),
        unit_forces=u,
        core=core.reshape(rows, cols),
        threshold=float(thr),
        pitch=pitch,
        line=line if n_surf == 2 else None,
    )
    tl = totals.tolist()
    surfaces = tuple(
        _new(
            Surface,
            label=k,
            normal=normals[k],
            n_taxels=n_per[k],
            total_normal_force=tl[k],
            pitch=pitch,
            segmentation=seg,
        )
        for k in range(n_surf)
    )
    object.__setattr__(seg, "surfaces", surfaces)  # frozen: set once, at construction
    return seg


def relabel_ridge(
    seg: Segmentation,
    two_faces: bool,
    angle: float,
    lateral: float,
    shear_sigmas: float = 3.0,
    *,
    contact=None,
    rim_inset: float = 0.0,
) -> Segmentation:
    """The contact of ``seg`` re-segmented as one narrow ridge along a known line
    (``angle``, ``lateral``: finite numbers, else an :class:`InputError` naming them).

    A ridge one or two taxels wide is either a sharp edge between two faces (a hex
    key's edge: the force direction steps across the line) or one curved face (a Torx
    lobe: it turns gradually); at a 1 mm pitch the direction rules above cannot tell
    the two apart (module docstring), a fit of the whole ridge can
    (:meth:`tactile_grasp.perception.detector.verify.LineVerifier.fit`, used by
    :func:`~tactile_grasp.perception.pipeline.perceive`). This takes that verdict:

    * ``two_faces``: the contact taxels on either side of the line
      ``-sin(angle) x + cos(angle) y = lateral`` [rad, m] (pad coordinates) are the
      two faces. Their normals follow from the symmetric-tilt rule fitted to the whole
      ridge (:func:`_ridge_normals`): on a 1 mm pad every taxel of a two-taxel-wide
      ridge touches the other face, so the core rule of :func:`_refine_normals` would
      leave none. Measured, the hex-key edge's face normals (``eval perception``,
      seeds 1 / 3 / 5 / 7): 2.4 / 4.0 / 3.3 / 3.4 deg median error, against 7-8 deg
      from the force-weighted mean direction of each face's taxels more than
      ``_RIDGE_CORE`` (half a pitch) from the line, which stays the rule for a wide
      ridge (pure face forces on its core taxels) and where the fit fails, and 27 deg
      unsplit;
    * otherwise: all contact taxels are one surface, normal as in
      :func:`_refine_normals`.

    Every normal then follows the prism rule (:func:`_prism_directions`: no along-line
    part; two faces split their across-line part symmetrically), which the fitted
    ridge's normals satisfy already.

    The contact split is ``seg``'s, except for a narrow two-face ridge whose fit holds:
    the taxels whose footprint reaches its fitted line contact (``RIDGE_MODEL_CONTACT``).
    ``contact`` overrides both: a (rows, cols) bool mask, or a callable taking the valid
    contact taxels (N,) bool and returning the (N,) bool contact (the pipeline passes
    the contact of the fitted line-profile model,
    :meth:`~tactile_grasp.perception.detector.verify.LineVerifier.model_contact`).

    ``rim_inset`` [m] (in ``[0, pitch / 2)``): a border taxel's side of the line (and
    whether it is a core taxel) is taken at its centre moved that far into the pad.
    Model: a pad whose rounded rim spans the border taxels (``TactilePad.edge_radius``
    >= pitch) leaves their outer part unloaded, so their force, and each face's share
    of it, sits inside their centre (on the simulator's fine field, hex-key edges at
    1.5-5 N on the 16x16 pad: the border taxels' pressure centroid 0.14-0.28 mm inside,
    median 0.2 mm). A geometric side put border taxels up to 0.24 mm from the line on
    the wrong face (their other face's share 0.52-0.6). The pipeline's inset
    (:data:`~tactile_grasp.perception.pipeline.RIM_SIDE_INSET`, 0.4 pitch, about twice
    that centroid shift) is tuned on the segmentation IoU: which face holds more of a
    taxel's force is not where its force's centroid lies when the line crosses it
    obliquely. 0 (the default) takes the centres.

    Invalid taxels as in :func:`segment_surfaces` (compiled part:
    :func:`._segment_kernels.ridge_labels`). A segmentation without surfaces is
    returned as it is.
    """
    angle = as_finite_float("angle", angle)
    lateral = as_finite_float("lateral", lateral)
    shear_sigmas = check_nonnegative("shear_sigmas", shear_sigmas, "-")
    inset = _check_inset(rim_inset, seg.pitch)
    shape = seg.labels.shape
    if seg.n_surfaces == 0:
        return seg
    rows, cols = seg.labels.shape
    ft = seg.forces.reshape(rows * cols, 3).T.copy()
    nan = None if seg.valid_mask.all() else ~seg.valid_mask
    cf = seg.contact_mask.ravel()
    return _ridge_segmentation(
        ft, seg.forces, nan, cf, seg.unit_forces, seg.threshold, seg.pitch, rows, cols,
        _tables(rows, cols), bool(two_faces), angle, lateral, shear_sigmas,
        _contact_rule(contact, shape), False, inset,
    )  # fmt: skip


def _contact_rule(contact, shape):
    """``contact`` of :func:`relabel_ridge` / :func:`segment_ridge` as the callable
    :func:`_ridge_segmentation` takes (None stays None): a ``shape`` (rows, cols) bool
    mask, or a callable of the valid thresholded contact (N,) returning the (N,)
    contact."""
    if contact is None or callable(contact):
        return contact
    m = np.asarray(contact)
    if m.dtype != bool or m.shape != tuple(shape):
        raise InputError("contact", m.shape, f"a {tuple(shape)} bool mask or a callable")
    flat = m.ravel().copy()  # the result's contact mask: not the caller's array
    return lambda inside: flat


@dataclass(frozen=True)
class _Tables:
    """Per-pad-shape index tables of the segmentation (cached by :func:`_tables`)."""

    rows: int
    cols: int
    pair_i: np.ndarray  # (P,) first taxel of each 4-neighbour pair (as ``Grid.pair_i``)
    pair_j: np.ndarray  # (P,) second taxel
    nbr4t: np.ndarray  # (4, N) 4-neighbours up, down, left, right; -1 off the pad


@lru_cache(maxsize=16)
def _tables(rows: int, cols: int) -> _Tables:
    g = grid(rows, cols, 1.0)  # pitch-independent index tables
    out = _Tables(
        rows=rows,
        cols=cols,
        pair_i=np.ascontiguousarray(g.pair_i),
        pair_j=np.ascontiguousarray(g.pair_j),
        nbr4t=np.ascontiguousarray(g.nbr4.T),
    )
    for a in (out.pair_i, out.pair_j, out.nbr4t):
        a.setflags(write=False)
    return out


def _refine_normals(lab, core, ft, nf, rows, cols, shear_sigmas, mixed=None):
    """Final normals: conforming part separated from a uniform frictional shear.

    Per surface, on its core taxels that touch no other surface (a taxel next to an
    edge holds a share of the other face's force; all the surface's taxels but those
    dissolved from a mixed strip (``mixed``) when fewer than ``max(3, 30 %)`` of them
    are such), the tangential force is modelled as
    ``(fx, fy) = fn * g + q``: the conforming traction is proportional to the normal
    force (``g = n_xy / n_z`` of the outward normal, fixed on a face) while the stick
    friction of a tangential load is uniform per unit area (``q`` per full taxel,
    brush model). ``g`` and ``q`` follow from a linear regression of ``fx, fy`` on
    ``fn``; it is used only when the intercept is significant (``|q| > shear_sigmas``
    standard errors) and ``fn`` varies enough to tell the two apart, otherwise ``g`` is
    the force-weighted mean ``sum(fx, fy) / sum(fn)``. ``ft`` holds the (3, N) rows
    ``fx, fy, fn`` (compiled: :func:`._segment_kernels.refine_normals`).
    """
    if mixed is None:
        mixed = _NO_NAN[lab.size]
    return _k.refine_normals(lab, core, ft, nf, _tables(rows, cols).nbr4t, shear_sigmas, mixed)


def _dissolve_mixed(lab, nf, u, rows, cols):
    """Dissolve strips of taxels that straddle an edge into the two faces.

    A taxel cut by an edge carries the area-weighted mix of both faces' forces; where an
    edge runs along a taxel row, those taxels share one intermediate direction and form
    a surface of their own. A surface is such a strip when its normal lies between
    those of two 4-neighbouring surfaces ``A`` and ``B`` (within 5 deg of the great
    circle through them, and closer to each than they are to each other) and at least
    90 % of its taxels touch (8-neighbours) ``A`` or ``B`` (one taxel wide; a rounded
    edge narrower than a taxel). The widest such pair is tried first. Its taxels then
    join the closer of the two by direction (the edge's bisector). Returns the new
    labels, normals, count and the mask of dissolved taxels (None when none).
    """
    new, keep, mixed, changed = _k.dissolve_mixed(lab, nf, u, rows, cols, _SIN_5DEG)
    if not changed:
        return lab, nf, nf.shape[0], None
    return new, nf[keep], int(keep.size), mixed


_SIN_5DEG = math.sin(math.radians(5.0))  # mixed strip: off the faces' great circle
_VALLEY_STEP = 0.1  # [taxel] profile grid step across the axis
_VALLEY_SIGMA = 0.35  # [taxel] Gaussian kernel of the profile (sub-taxel smoothing)
_VALLEY_SHARE = 0.15  # [-] smallest share of the region's normal force per side
_VALLEY_TAXELS = 3  # smallest number of taxels per side
_VALLEY_OUTER = 0.1  # [-] smallest share of a side's force beyond its peak (outer flank)
_VALLEY_GAP = 0.25  # [-] ... unless the valley is below this share of the lower peak


@lru_cache(maxsize=8)
def _moment_table(rows: int, cols: int) -> np.ndarray:
    """(6, rows*cols) monomials ``1, x, y, x^2, y^2, x y`` of the taxel indices."""
    y, x = np.divmod(np.arange(rows * cols, dtype=float), cols)
    out = np.stack([np.ones_like(x), x, y, x * x, y * y, x * y])
    out.setflags(write=False)
    return out


def _valley_kernel() -> np.ndarray:
    r = int(math.ceil(3.0 * _VALLEY_SIGMA / _VALLEY_STEP))
    k = np.arange(-r, r + 1) * (_VALLEY_STEP / _VALLEY_SIGMA)
    return np.exp(-0.5 * k * k)


_KERNEL = _valley_kernel()


def _split_valleys(lab, nf, ft, cf, rows, cols, ratio):
    """Split an elongated contact at a pressure valley running along its axis.

    Two parallel line contacts a taxel or two apart (the lobes of a star key astride a
    valley, pressed by a soft pad) touch on the grid and have force directions only a
    few degrees apart (the pad averages each lobe's curvature), so the direction cores
    cannot separate them; the normal force across the contact's axis can: it has two
    peaks with a valley between. When the contact (all contact taxels, ``fn``-weighted)
    has an elongation (square root of the ratio of its principal second moments) of at
    least 2, the profile of ``fn`` across its axis (binned at 0.1 taxel and smoothed by
    a Gaussian of 0.35 taxel) is searched for its two highest peaks; if the minimum
    between them is below ``ratio`` times the lower peak, each side carries at least
    15 % of the normal force and 3 taxels, and each side's taxels more than half a taxel
    beyond its peak (away from the valley) carry at least ``_VALLEY_OUTER`` of its force
    unless the valley falls below ``_VALLEY_GAP`` (a quarter) of the lower peak (a line
    contact's own outer flank, or a gap between the two: a flat face pressed by the soft
    pad peaks at its two rims, the edge rise of a flat punch, over a plateau of about
    half the peak, which the 0.5 mm pitch of ``fingertip_32x32`` resolves as two peaks
    with nothing beyond them; that split it in two 19 deg "faces"; a Torx valley's lobes
    there peak on their outer rows too, with no force between them), the contact taxels
    become two
    surfaces split at that minimum (replacing the direction-based labels); their normals
    start from their summed forces.

    Returns:
        ``(lab, nf, n_surf, split)`` with ``split`` the (N,) taxels relabelled, or None
        when the contact was not split.
    """
    tab = _moment_table(rows, cols)
    split, side, dirs = _k.split_valleys(
        ft, cf, tab[1], tab[2], _KERNEL, _VALLEY_STEP, ratio, _VALLEY_SHARE, _VALLEY_TAXELS,
        _VALLEY_OUTER, _VALLEY_GAP,
    )  # fmt: skip
    if not split:
        return None
    out = np.where(cf, side.astype(np.intp), -1)
    return out, dirs, 2, cf.copy()


def _merge_noise(lab, nf, ft, rows, cols, sigma_t):
    """Touching surfaces whose force directions agree within ``NOISE_MERGE_SIGMAS``
    standard errors are one (compiled: :func:`._segment_kernels.merge_noise`): on a
    broad, lightly loaded face each taxel's direction is uncertain by tens of degrees
    and the direction rules break it into fragments a few degrees apart. A merged
    surface's direction is its force sum's; the others keep theirs."""
    new, keep, took, F = _k.merge_noise(
        lab, ft, rows, cols, nf.shape[0], float(sigma_t), NOISE_MERGE_SIGMAS
    )
    if keep.size == nf.shape[0]:
        return lab, nf, nf.shape[0]
    nf = nf[keep].copy()
    for j in np.nonzero(took)[0]:
        nrm = float(np.linalg.norm(F[j]))
        if nrm > 0.0:
            nf[j] = F[j] / nrm
    return new, nf, int(keep.size)


def _merge_small(lab, nf, fn, rows, cols, fraction):
    """Merge surfaces below ``fraction`` of the normal force into their strongest
    8-neighbouring surface (smallest first; ties to the lower label); the target keeps
    its normal (compiled: :func:`._segment_kernels.merge_small`)."""
    new, keep = _k.merge_small(lab, fn, rows, cols, nf.shape[0], fraction)
    return new, nf[keep], int(keep.size)


def _valid(nan, rows: int, cols: int) -> np.ndarray:
    return np.ones((rows, cols), dtype=bool) if nan is None else ~nan


def _empty(f: np.ndarray, nan, thr: float, pitch: float) -> Segmentation:
    rows, cols, _ = f.shape
    return Segmentation(
        labels=np.full((rows, cols), -1, dtype=np.intp),
        surfaces=(),
        normals=np.zeros((0, 3)),
        contact_mask=np.zeros((rows, cols), dtype=bool),
        valid_mask=_valid(nan, rows, cols),
        forces=f,
        normal_force=np.zeros((rows, cols)),
        unit_forces=np.zeros((rows * cols, 3)),
        core=np.zeros((rows, cols), dtype=bool),
        threshold=float(thr),
        pitch=pitch,
    )
