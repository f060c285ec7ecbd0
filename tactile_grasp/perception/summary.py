"""Contact summary per force-bearing surface: area, centroid, axes, normal, force, torsion.

Definitions (pad frame, SI units):

* weights ``w_i``: the normal-projected force ``p_i >= 0`` [N] of each taxel on its own
  surface (the whole contact uses the same weights over all its surfaces);
* ``centroid = sum(w_i r_i) / sum(w_i)`` [m] (centre of pressure on the pad plane);
* second central moments ``M = sum(w_i (r_i - c)(r_i - c)^T) / sum(w_i)`` [m^2]; the
  principal axes are its eigenvectors and the orientation is
  ``0.5 atan2(2 M_xy, M_xx - M_yy)`` [rad], folded to ``(-pi/2, pi/2]`` (a line angle);
  for elongated contacts cut by the pad border (moment ratio > 4; a tool crossing
  the pad) the orientation is refined from the
  contact's centre line (weighted centres of its cross-sections), which the pad
  border does not bias (a tool crossing the pad is cut by it), and
  ``principal_axes`` follow that orientation;
* ``projected_area = n_taxels * pitch^2`` [m^2] on the pad plane and
  ``area = projected_area / n_z`` [m^2] on the object face (a face tilted by ``t`` covers
  ``1/cos t`` more surface than its footprint);
* ``total_force = sum (fx, fy, fn)`` [N] in the frame convention, over the group's
  taxels: those above the segmentation's contact threshold. It is not the pad's
  whole load: a soft pad spreads a contact's shear beyond the pressed taxels, and a
  knob rim across the pad (15 N, 3 N shear, ideal frame) left 0.29 N of the shear
  (10 %) and 0.66 N of the normal force in the rows below the threshold. For the load,
  sum the frame or take :func:`tactile_grasp.tasks.knob.measure_rim` (the contact
  grown by one taxel);
* ``torsion = sum(((r_i - c) x F_pad_i) . n)`` [N m]: the moment about the surface's
  normal through its centroid of the forces the object applies to the pad
  (``F_pad = (fx, fy, -fn)``), positive counter-clockwise about ``n``.

Assumption: a taxel's force acts at its centre (taxel-level resolution for the moments;
the sub-taxel accuracy of orientation comes from the pressure weighting).

Implementation (speed, issue 5): the arithmetic is one numba kernel per frame
(:mod:`._summary_kernels`): per-group sums about the pad origin in one pass over the
taxels, shifted to the centroids afterwards, then the centre lines of the elongated
groups; Python builds the records. The results equal those of the former numpy
formulation (one one-hot matrix product) up to the round-off of the summation order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._grid import grid
from ._summary_kernels import summary_pass
from .segment import Segmentation, _new

__all__ = [
    "ContactSummary",
    "summarize",
    "summarize_all",
    "summarize_surface",
    "summarize_contact",
]


@dataclass(frozen=True)
class ContactSummary:
    """Geometry and load of one surface (``label >= 0``) or the whole contact (``-1``).

    Attributes:
        label: surface label, or ``-1`` for the whole contact.
        n_taxels: number of taxels [-].
        projected_area: footprint on the pad plane [m^2].
        area: area on the object's face, ``projected_area / n_z`` [m^2].
        centroid: ``(2,)`` pressure-weighted centre [m], pad x/y.
        orientation: major-axis angle [rad] from the pad x axis, in ``(-pi/2, pi/2]``.
        principal_axes: ``(2, 2)`` columns: unit major and minor axes [-].
        principal_moments: ``(2,)`` weighted variances along them [m^2], major first.
        normal: ``(3,)`` unit contact normal [-] (into the object).
        total_force: ``(3,)`` summed ``(fx, fy, fn)`` [N].
        normal_force: summed normal-projected force [N].
        torsion: moment about the normal through the centroid [N m].
    """

    label: int
    n_taxels: int
    projected_area: float
    area: float
    centroid: np.ndarray
    orientation: float
    principal_axes: np.ndarray
    principal_moments: np.ndarray
    normal: np.ndarray
    total_force: np.ndarray
    normal_force: float
    torsion: float

    @property
    def elongation(self) -> float:
        """``sqrt(major / minor)`` moment ratio [-] (inf for a line)."""
        lo = self.principal_moments[1]
        return float(np.sqrt(self.principal_moments[0] / lo)) if lo > 0 else float("inf")


def _summaries(seg: Segmentation) -> list[ContactSummary]:
    """Summaries of every surface, then of the whole contact (label -1).

    The sums, the per-group scalars and the centre-line refinement are one compiled
    pass (:func:`._summary_kernels.summary_pass`); the records are views of its
    per-group rows.
    """
    k = seg.n_surfaces
    rows, cols = seg.labels.shape
    xy = grid(rows, cols, seg.pitch).xy
    geo, vec, scalars = summary_pass(
        seg.labels, seg.normal_force, seg.forces, seg.normals, xy, seg.pitch
    )
    return [
        _new(
            ContactSummary,
            label=j if j < k else -1,
            n_taxels=int(count),
            projected_area=proj,
            area=area,
            centroid=geo[j, 0],
            orientation=theta,
            principal_axes=geo[j, 2:],
            principal_moments=geo[j, 1],
            normal=vec[j, 0],
            total_force=vec[j, 1],
            normal_force=fn,
            torsion=torsion,
        )
        for j, (count, proj, area, theta, fn, torsion) in enumerate(scalars.tolist())
    ]


def summarize_all(seg: Segmentation) -> tuple[tuple[ContactSummary, ...], ContactSummary | None]:
    """Per-surface summaries and the whole-contact summary (None without contact)."""
    if not seg.surfaces:
        return (), None
    out = _summaries(seg)
    return tuple(out[:-1]), out[-1]


def summarize(seg: Segmentation) -> tuple[ContactSummary, ...]:
    """Summaries of every surface of ``seg``, in label order."""
    return summarize_all(seg)[0]


def summarize_surface(seg: Segmentation, label: int) -> ContactSummary:
    """Summary of surface ``label`` of a segmentation."""
    return summarize(seg)[label]


def summarize_contact(seg: Segmentation) -> ContactSummary | None:
    """Summary of the whole contact (all surfaces); None without contact.

    Its normal is the unit vector of the summed contact-direction forces; its weights
    are each taxel's normal force on its own surface.
    """
    return summarize_all(seg)[1]
