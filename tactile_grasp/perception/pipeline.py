"""One call for the whole vector-array pipeline: segment -> ridge test -> edges -> summaries.

``perceive(frame)`` runs :func:`~tactile_grasp.perception.segment.segment_surfaces`
and the contact summaries on one frame, and
:func:`~tactile_grasp.perception.edges.find_edges` on the first access of
``Perception.edges`` (lazy: the result is the same as computing it eagerly, the
segmentation being immutable, and a control loop that only needs the summaries does
not pay for it); see those modules for the models and their assumptions. A narrow
ridge contact (a hex key's edge, a Torx key's lobe) is fitted with the line-profile
models of :mod:`tactile_grasp.perception.detector.verify` and re-segmented along the
fitted line (two faces) or as one curved face: the direction rules alone cannot tell
the two at a 1 mm pitch. It costs ~+120 us on those frames (``tactile-grasp bench
--only perception``, ``perceive_edge_all`` against ``perceive_edge_all_noridge``);
``perceive(..., ridge=False)`` skips it (the planner's loop, which reads whole-contact
quantities only). The
decomposition of paper Eqs. 5-6 is in :mod:`tactile_grasp.perception.decompose`; the
segmentation applies Eq. 6 with the radial direction set to each surface's normal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from ..exceptions import InputError
from .edges import Edges, find_edges
from .segment import Segmentation, relabel_ridge, segment_surfaces
from .summary import ContactSummary, summarize_all

__all__ = ["Perception", "perceive"]


@dataclass(frozen=True)
class Perception:
    """Everything the pipeline extracts from one frame.

    Attributes:
        segmentation: surfaces, labels and masks.
        edges: lines between surfaces and the outer contact boundary (from
            :func:`perceive`: computed on first access, then kept).
        surfaces: one :class:`ContactSummary` per surface, in label order.
        contact: summary of the whole contact, or None without contact.
    """

    segmentation: Segmentation
    edges: Edges
    surfaces: tuple[ContactSummary, ...]
    contact: ContactSummary | None

    @property
    def in_contact(self) -> bool:
        return self.contact is not None

    def __getattr__(self, name: str):
        # Only reached when ``edges`` was left unset by :func:`perceive` (lazy edges).
        if name == "edges":
            edges = find_edges(object.__getattribute__(self, "segmentation"))
            object.__setattr__(self, "edges", edges)
            return edges
        raise AttributeError(name)


def _lazy(seg: Segmentation, surfaces, contact) -> Perception:
    """A :class:`Perception` whose ``edges`` are found on first access."""
    out = object.__new__(Perception)
    object.__setattr__(out, "segmentation", seg)
    object.__setattr__(out, "surfaces", surfaces)
    object.__setattr__(out, "contact", contact)
    return out


#: A contact whose moment ratio ``sqrt(major / minor)`` reaches this is a narrow ridge
#: [-] (hex-key edges and Torx-key lobes: 9-16 on the default pad; flats 4-7, a star
#: key's valley 2-5, a screwdriver's land 3-9.5).
RIDGE_ELONGATION = 9.0


#: Gauss-Newton steps of the ridge test's line fit [-] (as the detector's verifier).
#: Hex-edge / Torx-lobe IoU, mean over ``eval perception`` seeds 1, 3, 5, 11 (96 frames
#: each): 0.556 / 0.711 with 0 steps (the pose from the moments), 0.595 / 0.743 with
#: 1, 0.611 / 0.758 with 2; the fit costs ~35 / 55 / 80 us.
RIDGE_GN_PASSES = 2
#: The ridge test fits the taxels within this distance of the line [m]: the edge and
#: lobe profiles vanish beyond 1.3 mm (the same IoUs as with the detector's 3.5 mm band
#: to 0.003, at 44 instead of 68 us per fit).
RIDGE_NEAR = 2.0e-3


@lru_cache(maxsize=8)
def _ridge_verifier(rows: int, cols: int, pitch: float):
    """The line-profile verifier for this pad geometry, or None (no table for it)."""
    from tactile_grasp.exceptions import CheckpointError

    from .detector.verify import DEFAULT_TABLE, LineTable, LineVerifier

    try:
        table = LineTable.load(DEFAULT_TABLE)
    except CheckpointError:
        return None
    rec = table.pad
    if (rec["rows"], rec["cols"]) != (rows, cols) or abs(rec["pitch_m"] - pitch) > 1e-12:
        return None
    return LineVerifier(table, gn_passes=RIDGE_GN_PASSES, near=RIDGE_NEAR)


def _ridge(seg: Segmentation, forces, contact):
    """``seg`` re-segmented by the ridge test (:func:`perceive`), or None to keep it."""
    if contact is None or contact.elongation < RIDGE_ELONGATION:
        return None
    v = _ridge_verifier(*seg.labels.shape, float(seg.pitch))
    if v is None:
        return None
    # the frame's shape and values were checked by segment_surfaces: the kernel directly
    f = np.ascontiguousarray(forces, dtype=np.float64).reshape(-1, 3)
    sse = v._sse(f, _RIDGE_HYPOTHESES)
    if not (math.isfinite(sse[0]) and math.isfinite(sse[1])):
        return None  # nothing to fit
    two = bool(sse[0] < sse[1])
    return relabel_ridge(seg, two, float(v._pose[0, 0]), float(v._pose[0, 1]))


#: the two ridge models: an edge between two faces (the hex key's) and one curved face
#: (the Torx key's lobe). No flat-face gate: a flat narrow enough to reach the ridge
#: elongation is one surface, as the curved-face verdict makes it.
_RIDGE_HYPOTHESES = np.array([0, 1], dtype=np.int64)


def perceive(
    frame: Any, pitch: float | None = None, *, ridge: bool = True, **segment_options
) -> Perception:
    """Run the perception pipeline on a frame.

    Args:
        frame: a ``TactileFrame`` (uses ``frame.forces`` and ``frame.pad.pitch``) or a
            ``(rows, cols, 3)`` array of frame forces ``(fx, fy, fn)`` [N].
        pitch: taxel pitch [m]; required for an array, ignored for a frame.
        ridge: test a narrow ridge contact (moment ratio >= ``RIDGE_ELONGATION``) for
            an edge between two faces or one curved face by fitting both line models
            (:class:`~tactile_grasp.perception.detector.verify.LineVerifier`, where its
            table is for this pad) and re-segment it accordingly
            (:func:`~tactile_grasp.perception.segment.relabel_ridge`).
        **segment_options: passed to :func:`segment_surfaces` (thresholds, angles).

    Returns:
        A :class:`Perception`; its ``edges`` are computed on first access.
    """
    forces = getattr(frame, "forces", None)
    if forces is not None:
        pitch = frame.pad.pitch
    else:
        forces = frame
        if pitch is None:
            raise InputError("pitch", pitch, "the taxel pitch in m when frame is an array")
    seg = segment_surfaces(forces, pitch, **segment_options)
    surfaces, contact = summarize_all(seg)
    if ridge:
        again = _ridge(seg, forces, contact)
        if again is not None:
            seg = again
            surfaces, contact = summarize_all(seg)
    return _lazy(seg, surfaces, contact)
