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
  taxels). The linked graph's connected components are found with
  :func:`scipy.ndimage.label` on a doubled grid (taxels at even pixels, links between
  them at odd pixels): exact graph connectivity; the same call labels the contact
  regions on the plain taxel grid stacked below (:func:`_label_graphs`). Components with at least
  ``min_core`` taxels are cores.
* **Direction cores** (:func:`_direction_cores`): a narrow edge contact running
  diagonally over the grid (a hex key on its edge, two or three taxels wide) holds
  each flat's taxels as isolated pairs along a staircase, never 4-connected: the
  contact taxels outside every core whose direction differs from all core normals by
  more than ``edge_angle`` plus three noise levels are clustered by direction (same
  contact region) and a cluster with ``min_core`` taxels and ``min_core_fraction`` of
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
  it is not used. Which of the two a ridge is needs the object's class.
* Invalid (NaN) taxels never enter any estimate; a NaN taxel whose 4-neighbours are
  mostly (>= 2) one surface inherits that label so that surfaces stay whole.

Implementation (speed, issue 5): the frame is read once into contiguous ``(3, N)``
rows; neighbour pairs, index tables and the labelling image layout are cached per pad
shape (:func:`_tables`, :mod:`._grid`); row gathers of 2-D arrays use ``take``
(several times cheaper than fancy indexing on these small arrays), reductions run
along the long axis, per-surface sums are one one-hot matrix product and the few
per-surface scalars are plain Python floats. The results equal those of the plain
formulation up to floating-point round-off (summation order).

The per-surface scalar map is the paper's "dimensionality reduction": the normal force
``p = (-fx, -fy, fn) . n`` [N] per taxel (pressure ``p / pitch**2`` [Pa]).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from scipy import ndimage

from .._checks import as_array, check_nonnegative, check_positive, check_range
from ..exceptions import InputError, NonFiniteError, ShapeError
from . import _segment_kernels as _k
from ._grid import grid

__all__ = ["Surface", "Segmentation", "segment_surfaces", "taxel_centres"]

_CROSS = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)


_FLIP = np.array([-1.0, -1.0, 1.0])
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
        contact_mask: ``(rows, cols)`` bool, valid taxels with ``fn > threshold``.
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
_NO = np.zeros(1, dtype=bool)  # appended so that index -1 (off the pad) reads False


class _NoNan(dict):
    """``(N,)`` all-False read-only masks by taxel count (a frame without NaN)."""

    def __missing__(self, n):
        m = np.zeros(n, dtype=bool)
        m.setflags(write=False)
        self[n] = m
        return m


_NO_NAN = _NoNan()
_MINUS1 = np.full(1, -1, dtype=np.intp)  # the same for labels


def _new(cls, **fields):
    """A frozen dataclass instance from all its fields (what the generated ``__init__``
    does, without one ``object.__setattr__`` call per field)."""
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj


@lru_cache(maxsize=64)
def _options(edge_angle, merge_angle, relative_threshold, min_core, min_core_fraction):
    check_range("edge_angle", edge_angle, 0.0, np.pi / 2, inclusive=False, unit="rad")
    check_range("merge_angle", merge_angle, 0.0, np.pi, unit="rad")
    check_range("relative_threshold", relative_threshold, 0.0, 1.0, unit="-")
    check_range("min_core_fraction", min_core_fraction, 0.0, 1.0, unit="-")
    if int(min_core) != min_core or min_core < 1:
        raise InputError("min_core", min_core, "an integer >= 1 (taxels)")
    return math.cos(edge_angle), math.cos(merge_angle)


def _forces(forces) -> np.ndarray:
    if isinstance(forces, np.ndarray) and forces.dtype == np.float64:
        f = forces
    else:
        f = as_array("forces", forces, allow_nan=True, finite=False)
    if f.ndim != 3 or f.shape[2] != 3:
        raise ShapeError("forces", f.shape, "(rows, cols, 3)")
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
            within two 4-neighbour steps of such a taxel are in contact too
            (hysteresis, as in Canny's edge detector; one step).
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
            4-connected (see :func:`_direction_cores`): the flats of a narrow edge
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
    f = _forces(forces)
    if not (type(pitch) is float and 0.0 < pitch < math.inf):  # fast path: a float
        pitch = check_positive("pitch", pitch, "m")
    cos_edge, cos_merge = _options(
        edge_angle, merge_angle, relative_threshold, min_core, min_core_fraction
    )
    if not (type(valley_ratio) is float and 0.0 <= valley_ratio < 1.0):  # fast path: float
        check_range("valley_ratio", valley_ratio, 0.0, 1.0, unit="-")
        if valley_ratio >= 1.0:
            raise InputError("valley_ratio", valley_ratio, "a fraction in [0, 1) (0: off)")
    rows, cols, _ = f.shape
    n_tax = rows * cols
    ft = f.reshape(n_tax, 3).T.copy()  # (3, N) contiguous rows fx, fy, fn
    nan = nan_flat = None
    if not math.isfinite(float(np.add.reduce(ft, axis=None))):  # slow path: NaN (inf raises)
        if np.isinf(f).any():
            raise NonFiniteError("forces", int(np.isinf(f).sum()), f.size)
        nan_flat = np.isnan(ft.sum(axis=0))
        nan = nan_flat.reshape(rows, cols)
        f = np.where(nan[..., None], 0.0, f)
        np.copyto(ft, 0.0, where=nan_flat)
    if contact_threshold is None:
        given = -1.0
    else:
        given = check_nonnegative("contact_threshold", contact_threshold, "N")
    tb = _tables(rows, cols)
    # Contact mask, unit forces, noise-aware direction links and the components of
    # the linked graph and of the contact regions, in one compiled pass.
    cf, thr, peak, ut, mag, sq2, sigma_t, comp, n_comp, reg_flat, n_reg = _k.front(
        ft, _NO_NAN[n_tax] if nan_flat is None else nan_flat, tb.pair_i, tb.pair_j,
        tb.nbr4t, relative_threshold, noise_sigmas, given, edge_angle, _MAX_EXTRA,
    )  # fmt: skip
    fn = ft[2]
    if peak <= 0.0 or n_comp == 0:
        return _empty(f, nan, thr, pitch)
    n_bins = n_comp + 1
    counts, sx, sy, sz = _k.comp_sums(comp, n_bins, ft)
    ok = (counts >= min_core) & (sz >= min_core_fraction * (sz.sum() - sz[0]))
    ok[0] = False
    if extra_cores:
        got = _direction_cores(
            comp, n_bins, ok, sx, sy, sz, ut, f.reshape(n_tax, 3), fn, cf, mag, reg_flat,
            sigma_t, edge_angle, min_core, min_core_fraction,
        )  # fmt: skip
        if got is not None:
            comp, n_bins = got
            counts, sx, sy, sz = _k.comp_sums(comp, n_bins, ft)
            ok = (counts >= min_core) & (sz >= min_core_fraction * (sz.sum() - sz[0]))
            ok[0] = False
    # A contact region without a core (a small or very noisy contact) becomes one core.
    comp_region = np.zeros(n_bins, dtype=np.intp)
    comp_region[comp] = reg_flat  # every taxel of a component lies in one region
    has_core = np.zeros(n_reg + 1, dtype=bool)
    has_core[comp_region[ok]] = True
    if np.count_nonzero(has_core) < n_reg:  # has_core[0] stays False
        reg_size = np.bincount(reg_flat[cf], minlength=n_reg + 1)
        orphan = ~has_core & (reg_size >= min_core)
        orphan[0] = False
        if orphan.any():
            take = cf & orphan[reg_flat]
            comp = np.where(take, n_bins + reg_flat, comp)
            n_bins += n_reg + 1
            counts, sx, sy, sz = _k.comp_sums(comp, n_bins, ft)
            ok = (counts >= min_core) & (sz >= min_core_fraction * (sz.sum() - sz[0]))
            ok[0] = False
            comp_region = np.zeros(n_bins, dtype=np.intp)
            comp_region[comp] = reg_flat
    cores = ok.nonzero()[0]
    if cores.size == 0:  # only tiny regions: one surface of all contact taxels
        comp = cf.astype(np.intp)
        n_bins = 2
        counts, sx, sy, sz = _k.comp_sums(comp, n_bins, ft)
        cores = np.array([1])
        comp_region = np.zeros(n_bins, dtype=np.intp)
        comp_region[comp] = reg_flat

    # Merge cores with nearly equal normals within one contact region (strongest
    # first, greedy, tiny arrays); separate contact regions stay separate surfaces.
    cx, cy, cz = sx.tolist(), sy.tolist(), sz.tolist()
    cnt = counts.tolist()
    regs = comp_region.tolist()
    order = sorted(cores.tolist(), key=lambda c: -cz[c])  # stable, decreasing force
    # Touching test only needed when two cores share a contact region (computed once).
    # Touching test only needed when two cores share a contact region, and computed on
    # the first pair that passes the angle test (two faces of an edge never do).
    need_reach = touching_only and len(set(regs[c] for c in order)) < len(order)
    reach = None  # reach[a][b] for cores a, b in ``order`` positions (nested lists)
    members: list[list[int]] = []  # positions in ``order`` of each leader's cores
    leaders: list[tuple[float, float, float, int]] = []
    group = [-1] * n_bins
    acc: list[list[float]] = []  # summed (fx, fy, fn), taxel count
    s2 = sigma_t * sigma_t
    for pos, c in enumerate(order):
        xc, yc, zc = cx[c], cy[c], cz[c]
        norm = math.sqrt(xc * xc + yc * yc + zc * zc)
        ncx, ncy, ncz = xc / norm, yc / norm, zc / norm
        # Standard error [rad] of a core's mean direction: sigma_t sqrt(n) / sum(fn).
        var_c = (s2 * cnt[c] / (zc * zc)) if sigma_t > 0 else 0.0
        best, best_angle = -1, math.inf
        rc = regs[c]
        for j, (lx, ly, lz, lr) in enumerate(leaders):
            if lr != rc:
                continue
            ang = math.acos(max(-1.0, min(1.0, lx * ncx + ly * ncy + lz * ncz)))
            a_ = acc[j]
            var_l = s2 * a_[3] / (a_[2] * a_[2]) if sigma_t > 0 else 0.0
            if not (ang < merge_angle + 3.0 * math.sqrt(var_c + var_l) and ang < best_angle):
                continue
            if need_reach:
                if reach is None:
                    reach = _reach(comp, cores, order, tb)
                rp = reach[pos]
                if not any(rp[m] for m in members[j]):
                    continue
            best, best_angle = j, ang
        if best < 0:
            best = len(leaders)
            leaders.append((ncx, ncy, ncz, rc))
            acc.append([0.0, 0.0, 0.0, 0.0])
            members.append([])
        members[best].append(pos)
        group[c] = best
        a = acc[best]
        a[0] += xc
        a[1] += yc
        a[2] += zc
        a[3] += cnt[c]
    n_surf = len(leaders)
    # Surface normals from their cores, in the frame convention (fx, fy, fn)/|F|; the
    # contact normal is (-nx, -ny, nz).
    nrm = [math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]) for a in acc]
    nf = np.array([(a[0] / n, a[1] / n, a[2] / n) for a, n in zip(acc, nrm)])
    lab = np.array(group, dtype=np.intp)[comp]  # -1 off-contact and for non-core taxels
    core = lab >= 0

    # Non-core contact taxels join the surface of their contact region whose normal is
    # closest to their direction; regions without a core (isolated spikes, fewer than
    # ``min_core`` taxels) are noise and get no label.
    loose = cf & ~core
    li = loose.nonzero()[0]
    if li.size:
        score = nf @ ut.take(li, axis=1)  # (n_surf, m) cosines
        if n_reg == 1:  # every surface and loose taxel in the one contact region
            lab[li] = score.argmax(axis=0) if n_surf > 1 else 0
        else:
            surf_region = np.array([ld[3] for ld in leaders])
            score = np.where(surf_region[:, None] == reg_flat[li], score, -3.0)
            best = score.argmax(axis=0)
            lab[li] = np.where(score.max(axis=0) > -3.0, best, -1)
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
    if valley_ratio > 0.0:
        got = _split_valleys(lab, nf, ft, cf, rows, cols, valley_ratio)
        if got is not None:
            lab, nf, n_surf, split = got
            core |= split
            if mixed is not None:
                mixed &= ~split
    nf = _refine_normals(lab, core, ft, nf, rows, cols, shear_sigmas, mixed)
    ext = np.zeros((3, n_surf + 1))
    ext[:, 1:] = nf.T
    lab1 = lab + 1
    p = (ft * ext.take(lab1, axis=1)).sum(axis=0)  # = (-fx, -fy, fn) . n; 0 off-contact
    totals = np.bincount(lab1, weights=p, minlength=n_surf + 1)[1:]
    if n_surf > 1:
        tl = totals.tolist()
        perm_l = sorted(range(n_surf), key=lambda i: -tl[i])  # stable, decreasing
        if perm_l != list(range(n_surf)):
            perm = np.array(perm_l)
            inv = np.empty(n_surf + 1, dtype=np.intp)
            inv[0] = -1
            inv[perm + 1] = np.arange(n_surf)
            lab = inv[lab1]
            nf, totals = nf[perm], totals[perm]
    labels = lab.reshape(rows, cols)
    if nan is not None:
        labels = _fill_invalid(labels, nan, tb)
        n_per = np.bincount(labels.ravel() + 1, minlength=n_surf + 1)[1:].tolist()
    else:
        n_per = np.bincount(lab + 1, minlength=n_surf + 1)[1:].tolist()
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


@dataclass(frozen=True)
class _Tables:
    """Per-pad-shape index tables of the segmentation (cached by :func:`_tables`)."""

    rows: int
    cols: int
    pair_i: np.ndarray  # (P,) first taxel of each 4-neighbour pair (as ``Grid.pair_i``)
    pair_j: np.ndarray  # (P,) second taxel
    pair_i3: np.ndarray  # (3, P) flat indices of pair_i in a (3, N) array
    pair_j3: np.ndarray  # (3, P) the same for pair_j
    nbr4t: np.ndarray  # (4, N) 4-neighbours up, down, left, right; -1 off the pad
    label_shape: tuple[int, int]  # labelling image: doubled grid, blank row, plain grid
    label_pos: np.ndarray  # (N + P + N,) pixels of the nodes, links, region taxels
    read_pos: np.ndarray  # (2 N,) pixels of the nodes, then of the region taxels


@lru_cache(maxsize=16)
def _tables(rows: int, cols: int) -> _Tables:
    g = grid(rows, cols, 1.0)  # pitch-independent index tables
    n = rows * cols
    off3 = (n * np.arange(3))[:, None]
    width = 2 * cols - 1
    height = 2 * rows - 1
    r, c = np.divmod(np.arange(n), cols)
    reg_pos = (height + 1 + r) * width + c  # plain grid below a blank row
    out = _Tables(
        rows=rows,
        cols=cols,
        pair_i=g.pair_i,
        pair_j=g.pair_j,
        pair_i3=g.pair_i + off3,
        pair_j3=g.pair_j + off3,
        nbr4t=np.ascontiguousarray(g.nbr4.T),
        label_shape=(height + 1 + rows, width),
        label_pos=np.concatenate((g.node_pos, g.link_pos, reg_pos)),
        read_pos=np.concatenate((g.node_pos, reg_pos)),
    )
    for a in (out.pair_i3, out.pair_j3, out.nbr4t, out.label_pos, out.read_pos):
        a.setflags(write=False)
    return out


def _comp_sums(comp: np.ndarray, n_bins: int, ft: np.ndarray):
    """Taxel counts and summed ``fx, fy, fn`` per component (``ft`` the (3, N) rows)."""
    return (
        np.bincount(comp, minlength=n_bins),
        np.bincount(comp, weights=ft[0], minlength=n_bins),
        np.bincount(comp, weights=ft[1], minlength=n_bins),
        np.bincount(comp, weights=ft[2], minlength=n_bins),
    )


def _label_graphs(g, nodes: np.ndarray, linked: np.ndarray, region: np.ndarray):
    """Connected components of the linked graph and of the contact regions.

    ``nodes`` (N,) bool taxels of the linked graph, ``linked`` (P,) bool its links
    between the 4-neighbour pairs of ``g`` (a :class:`._grid.Grid` or the cached
    tables of the pad shape); ``region`` (N,) bool taxels whose 4-connected components
    are the contact regions. Returns ``(comp, n_comp, reg, n_reg)``: per-taxel labels
    ``1..n`` (0 outside) and counts, numbered in raster order exactly as
    :func:`scipy.ndimage.label` numbers each graph on its own.

    One labelling pass does both (a label call costs ~15 us whatever its size): the
    linked graph on a doubled grid (taxels at even pixels, links between them at odd
    pixels) and the regions on the plain grid below it, after a blank row. Components
    are numbered in raster order, so the upper ones keep their own numbering and the
    lower ones follow.
    """
    tb = g if isinstance(g, _Tables) else _tables(g.rows, g.cols)
    img = np.zeros(tb.label_shape, dtype=bool)
    img.ravel()[tb.label_pos] = np.concatenate((nodes, linked, region))
    lab_img, n_all = ndimage.label(img, _CROSS)
    both = lab_img.ravel().take(tb.read_pos)
    n = nodes.size
    comp = both[:n]
    n_comp = int(comp.max())  # every component of the linked graph holds a taxel
    reg = both[n:]
    return comp, n_comp, np.maximum(reg - n_comp, 0), int(n_all) - n_comp


def _direction_cores(
    comp, n_bins, ok, sx, sy, sz, ut, ff, fn, cf, mag, reg_flat, sigma_t, edge_angle,
    min_core, min_core_fraction,
):  # fmt: skip
    """Cores from direction clusters of taxels outside every linked core.

    A narrow contact (an edge strip two or three taxels wide, running diagonally over
    the grid) holds the taxels of each flat as isolated pairs along a staircase: they
    share one direction but are not 4-connected, so no linked core forms and only the
    rounded edge's (vertical) taxels make cores. Here the contact taxels outside
    every core whose direction differs from all core normals by more than
    ``edge_angle`` plus three direction-noise levels (``sigma_t / |F|``) are
    clustered greedily in direction (seed: the strongest; members: the same contact
    region, within ``edge_angle`` plus two noise levels of the cluster mean, one
    refinement); a cluster with ``min_core`` taxels and ``min_core_fraction`` of the
    normal force becomes a core.

    ``ok`` marks the components that are cores, ``ut`` holds the (3, N) unit forces
    and ``ff`` the (N, 3) forces. Returns ``(comp, n_bins)`` with the new cores, or
    None when there is none.
    """
    free = cf & ~ok[comp]
    if np.count_nonzero(free) < min_core:
        return None
    idx = free.nonzero()[0]
    noise = sigma_t / np.maximum(mag[idx], 1e-300) if sigma_t > 0 else np.zeros(idx.size)
    ui = ut.take(idx, axis=1).T  # (m, 3)
    cores = ok.nonzero()[0]
    if cores.size:
        # Unit directions of the cores (a few; plain floats), one row each.
        dirs = []
        for x, y, z in zip(*np.array((sx, sy, sz)).take(cores, axis=1).tolist()):
            n = math.sqrt(x * x + y * y + z * z)
            dirs.append((x / n, y / n, z / n))
        best_cos = (np.array(dirs) @ ui.T).max(axis=0)
        cand = best_cos < np.cos(np.minimum(edge_angle + 3.0 * noise, np.pi))
    else:
        cand = np.ones(idx.size, dtype=bool)
    fn_idx = fn[idx]
    limit = min_core_fraction * float(np.add.reduce(sz[1:]))
    if float(fn_idx @ cand) < limit:  # not enough force outside the cores' directions
        return None
    new_cores = []
    comp = comp.copy()
    reg_idx = reg_flat.take(idx)
    tol = np.cos(np.minimum(edge_angle + 2.0 * noise, np.pi / 2))
    for _ in range(4):
        if np.count_nonzero(cand) < min_core:
            break
        seed = int(np.argmax(np.where(cand, fn_idx, -np.inf)))
        d = ui[seed]
        same_reg = cand & (reg_idx == reg_idx[seed])
        for _refine in range(2):
            mem = same_reg & (ui @ d > tol)
            if not mem.any():
                break
            v = ff.take(idx[mem], axis=0).sum(axis=0)
            d = v / max(float(np.sqrt(v @ v)), 1e-300)
        cand[seed] = False
        if np.count_nonzero(mem) < min_core or float(fn_idx[mem].sum()) < limit:
            continue
        cand &= ~mem
        comp[idx[mem]] = n_bins + len(new_cores)
        new_cores.append(n_bins + len(new_cores))
    if not new_cores:
        return None
    return comp, n_bins + len(new_cores)


def _reach(comp: np.ndarray, cores: np.ndarray, order: list[int], tb) -> list[list[bool]]:
    """``reach[a][b]`` for the cores ``order[a]``, ``order[b]``: they touch (4-neighbours)
    directly or through one non-core component (``comp`` flat, 0 off-contact)."""
    a_, b_ = comp[tb.pair_i], comp[tb.pair_j]
    m = (a_ != b_) & (np.minimum(a_, b_) > 0)
    nbr: dict[int, set[int]] = {}
    for a, b in set(zip(a_[m].tolist(), b_[m].tolist())):  # the few touching pairs
        nbr.setdefault(a, set()).add(b)
        nbr.setdefault(b, set()).add(a)
    core_set = set(cores.tolist())
    out = []
    for c in order:
        direct = nbr.get(c, set())
        r = set(direct)
        for x in direct:
            if x not in core_set:
                r |= nbr[x]
        out.append([d in r for d in order])
    return out


@lru_cache(maxsize=32)
def _pair_onehot(k: int) -> np.ndarray:
    """``((k + 1)^2, 2 (k + 1))``: row ``a (k + 1) + b`` holds ones in columns ``a`` and
    ``k + 1 + b`` (two one-hot label encodings side by side, label + 1 in ``0..k``)."""
    n = k + 1
    m = np.zeros((n * n, 2 * n))
    idx = np.arange(n * n)
    m[idx, idx // n] = 1.0
    m[idx, n + idx % n] = 1.0
    m.setflags(write=False)
    return m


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


def _adjacency(ll: np.ndarray, k: int, diagonal: bool) -> np.ndarray:
    """Counts of neighbour pairs between labels (symmetric ``k x k``)."""
    pairs = [(ll[:, :-1], ll[:, 1:]), (ll[:-1], ll[1:])]
    if diagonal:
        pairs += [(ll[:-1, :-1], ll[1:, 1:]), (ll[:-1, 1:], ll[1:, :-1])]
    codes = []
    for a_, b_ in pairs:
        m = (a_ != b_) & (a_ >= 0) & (b_ >= 0)
        codes.append(a_[m] * k + b_[m])
    adj = np.bincount(np.concatenate(codes), minlength=k * k).reshape(k, k).astype(float)
    return adj + adj.T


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
    between them is below ``ratio`` times the lower peak and each side carries at least
    15 % of the normal force and 3 taxels, the contact taxels become two surfaces split
    at that minimum (replacing the direction-based labels); their normals start from
    their summed forces.

    Returns:
        ``(lab, nf, n_surf, split)`` with ``split`` the (N,) taxels relabelled, or None
        when the contact was not split.
    """
    tab = _moment_table(rows, cols)
    split, side, dirs = _k.split_valleys(
        ft, cf, tab[1], tab[2], _KERNEL, _VALLEY_STEP, ratio, _VALLEY_SHARE, _VALLEY_TAXELS
    )
    if not split:
        return None
    out = np.where(cf, side.astype(np.intp), -1)
    return out, dirs, 2, cf.copy()


def _merge_small(lab, nf, fn, rows, cols, fraction):
    """Merge surfaces below ``fraction`` of the normal force into their strongest
    8-neighbouring surface (smallest first; ties to the lower label); the target keeps
    its normal (compiled: :func:`._segment_kernels.merge_small`)."""
    new, keep = _k.merge_small(lab, fn, rows, cols, nf.shape[0], fraction)
    return new, nf[keep], int(keep.size)


def _valid(nan, rows: int, cols: int) -> np.ndarray:
    return np.ones((rows, cols), dtype=bool) if nan is None else ~nan


def _fill_invalid(labels: np.ndarray, nan: np.ndarray, g) -> np.ndarray:
    """Give an invalid taxel the label held by >= 2 of its 4-neighbours (majority).

    Ties go to the label met first in the order up, down, left, right. ``nan`` is the
    ``(rows, cols)`` mask of invalid taxels, ``g`` the cached grid geometry (or the
    segmentation's cached tables of the pad shape).
    """
    tb = g if isinstance(g, _Tables) else _tables(g.rows, g.cols)
    bad = nan.ravel().nonzero()[0]
    return _k.fill_invalid(labels.ravel(), bad, tb.nbr4t).reshape(labels.shape)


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
