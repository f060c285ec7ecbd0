"""One call for the whole vector-array pipeline: segment -> edges -> summaries.

``perceive(frame)`` runs :func:`~tactile_grasp.perception.segment.segment_surfaces`
and the contact summaries on one frame, and
:func:`~tactile_grasp.perception.edges.find_edges` on the first access of
``Perception.edges`` (lazy: the result is the same as computing it eagerly, the
segmentation being immutable, and a control loop that only needs the summaries does
not pay for it); see those modules for the models and their assumptions. The
decomposition of paper Eqs. 5-6 is in :mod:`tactile_grasp.perception.decompose`; the
segmentation applies Eq. 6 with the radial direction set to each surface's normal.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..exceptions import InputError
from .edges import Edges, find_edges
from .segment import Segmentation, segment_surfaces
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


def perceive(frame: Any, pitch: float | None = None, **segment_options) -> Perception:
    """Run the perception pipeline on a frame.

    Args:
        frame: a ``TactileFrame`` (uses ``frame.forces`` and ``frame.pad.pitch``) or a
            ``(rows, cols, 3)`` array of frame forces ``(fx, fy, fn)`` [N].
        pitch: taxel pitch [m]; required for an array, ignored for a frame.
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
    return _lazy(seg, surfaces, contact)
