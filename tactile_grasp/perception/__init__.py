"""Vector-array processing (the paper's Chapter 3).

* :mod:`.decompose` -- Cartesian (paper Eq. 5), polar (Eq. 6) and normal/tangential
  decompositions of taxel forces.
* :mod:`.segment` -- force-bearing surfaces by force direction (paper Figs. 10-11):
  taxels, normal, scalar normal-force map ("dimensionality reduction"), residual.
* :mod:`.edges` -- sub-taxel boundary lines between surfaces (with the ridge angle from
  the symmetric-tilt rule) and the outer contact boundary.
* :mod:`.summary` -- area, centroid, principal axes, normal, force, torsion per surface.
* :mod:`.pipeline` -- :func:`perceive`: all of the above on one frame.
* :mod:`.evaluate` -- accuracy against the simulator's ground truth.
* :mod:`.synthetic` -- analytic vector arrays (an independent check of the algorithms).
"""

from .decompose import (
    CartesianDecomposition,
    NormalTangential,
    PolarDecomposition,
    cartesian_decomposition,
    contact_direction,
    force_on_pad,
    normal_tangential,
    polar_decomposition,
)
from .edges import ContactBoundary, Edges, SurfaceEdge, find_edges
from .pipeline import Perception, perceive, remove_crosstalk
from .segment import (
    Segmentation,
    Surface,
    prism_normals,
    relabel_ridge,
    segment_ridge,
    segment_surfaces,
    segment_valley,
    taxel_centres,
)
from .summary import ContactSummary, summarize, summarize_all, summarize_contact

__all__ = [
    "CartesianDecomposition",
    "PolarDecomposition",
    "NormalTangential",
    "cartesian_decomposition",
    "polar_decomposition",
    "normal_tangential",
    "force_on_pad",
    "contact_direction",
    "Surface",
    "Segmentation",
    "segment_surfaces",
    "segment_ridge",
    "segment_valley",
    "prism_normals",
    "relabel_ridge",
    "taxel_centres",
    "SurfaceEdge",
    "ContactBoundary",
    "Edges",
    "find_edges",
    "ContactSummary",
    "summarize",
    "summarize_all",
    "summarize_contact",
    "Perception",
    "perceive",
    "remove_crosstalk",
]
