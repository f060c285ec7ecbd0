"""Benchmarks of the vector-array pipeline (``tactile_grasp.perception``).

The target (issue 5): decomposition + segmentation + edges + summary of one default
frame (16 x 16 taxels) in <= 200 us on one core. Cases:

* ``perception.perceive_edge``: :func:`perceive` on a hex key pressed on an edge
  (two faces and a rounded corner), read through the ``default`` sensor preset
  (segmentation and summaries; ``Perception.edges`` is computed on first access); the
  ``perceive`` cases are told the preset's 1 % crosstalk and remove it first, as
  ``eval perception`` does (``perception.remove_crosstalk``: that step alone);
* ``perception.perceive_edge_all``: the same with ``.edges`` accessed (everything of
  issue 5: segmentation, the ridge test and re-segmentation, edges, boundary and
  summaries); ``perception.perceive_edge_all_noridge`` without the ridge test
  (``perceive(ridge=False)``, as the planner's loop runs it);
  ``perception.perceive_valley_all`` the same on a Torx key's valley (the valley test);
* ``perception.perceive_button``: the same on a round button (top and rim fillet);
* ``perception.perceive_synthetic_ridge``: an analytic two-face ridge with a torsion
  swirl (:mod:`tactile_grasp.perception.synthetic`);
* ``perception.segment_edge``: only the segmentation of the hex-key frame (baseline of
  ``perceive_edge``: the ratio is the share of edges and summaries);
* ``perception.polar_decomposition``: paper Eq. 6 on the whole frame;
* ``perception.numpy_100_ops``: 100 small numpy operations on 16 x 16 arrays, the
  machine's per-call overhead (the pipeline is a few hundred such calls): baseline of
  ``perceive_edge`` so that the ratio says how many small-array operations a frame
  costs whatever the machine's load.
"""

from __future__ import annotations

import math

from . import BenchCase

__all__ = ["cases", "numpy_100_ops"]


def _frame(obj: str, **pose):
    from ..sensor import simulate

    return simulate("fingertip_16x16", obj, normal_force=3.0, sensor="default", seed=7, **pose)


def _crosstalk() -> float:
    """The ``default`` preset's crosstalk, which the pipeline is told (as in ``eval``)."""
    from ..sensor import FAULT_PRESETS

    return FAULT_PRESETS["default"].crosstalk


def _perceive(obj: str, edges: bool = False, ridge: bool = True, **pose):
    def setup():
        from ..perception import perceive

        frame = _frame(obj, **pose)
        c = _crosstalk()
        _ = perceive(frame, ridge=ridge, crosstalk=c).edges  # warm the caches (lazy edges)
        if edges:
            return lambda: perceive(frame, ridge=ridge, crosstalk=c).edges
        return lambda: perceive(frame, ridge=ridge, crosstalk=c)

    return setup


def _remove_crosstalk():
    from ..perception import remove_crosstalk

    f = _frame("hex_key", surface="long_arm_edge", angle=math.radians(20.0)).forces
    c = _crosstalk()
    remove_crosstalk(f, c)
    return lambda: remove_crosstalk(f, c)


def _segment_edge():
    from ..perception import segment_surfaces

    frame = _frame("hex_key", surface="long_arm_edge", angle=math.radians(20.0))
    f, pitch = frame.forces, frame.pad.pitch
    return lambda: segment_surfaces(f, pitch)


def _synthetic():
    from ..perception import perceive
    from ..perception.synthetic import ridge_planes, synthetic_frame

    planes = ridge_planes(0.35, math.radians(25.0), math.radians(25.0), 1e-3)
    sf = synthetic_frame(planes, depth=1.2e-3, stiffness=2e8, torsion_rate=10.0, noise=0.002)
    return lambda: perceive(sf.forces, sf.pitch)


def _polar():
    import numpy as np

    from ..perception import polar_decomposition

    frame = _frame("button_round", surface="top")
    f = np.nan_to_num(frame.forces)
    return lambda: polar_decomposition(f, (0.0, 0.0, 1.0))


def numpy_100_ops():
    """The machine's per-call baseline: a callable doing 100 ``np.add`` on 16 x 16
    arrays (``perception.numpy_100_ops``; ``eval perception`` times it beside its
    frames)."""
    import numpy as np

    a = np.random.default_rng(0).random((16, 16))
    b = a.copy()

    def call():
        for _ in range(100):
            np.add(a, b)

    return call


def cases() -> list[BenchCase]:
    return [
        BenchCase(
            "perception.perceive_edge",
            _perceive("hex_key", surface="long_arm_edge", angle=math.radians(20.0)),
            baseline="perception.numpy_100_ops",
            note="perceive(): hex key edge, default faults, 16x16 (edges lazy)",
        ),
        BenchCase(
            "perception.perceive_edge_all",
            _perceive("hex_key", edges=True, surface="long_arm_edge", angle=math.radians(20.0)),
            baseline="perception.numpy_100_ops",
            note="perceive() + .edges: all of issue 5 on one frame (target <= 200 us)",
        ),
        BenchCase(
            "perception.perceive_edge_all_noridge",
            _perceive(
                "hex_key",
                edges=True,
                ridge=False,
                surface="long_arm_edge",
                angle=math.radians(20.0),
            ),
            baseline="perception.perceive_edge_all",
            note="the same without the ridge test (perceive(ridge=False), as the planner runs)",
        ),
        BenchCase(
            "perception.perceive_valley_all",
            _perceive("star_key", edges=True, surface="long_arm_valley", angle=0.4),
            baseline="perception.perceive_edge_all",
            note="the same on a Torx key's valley (two lobes; the valley test and its split)",
        ),
        BenchCase(
            "perception.numpy_100_ops",
            numpy_100_ops,
            note="100 x np.add on 16x16 arrays (per-call overhead of this machine)",
        ),
        BenchCase(
            "perception.segment_edge",
            _segment_edge,
            baseline="perception.numpy_100_ops",
            note="segment_surfaces() only, same frame",
        ),
        BenchCase(
            "perception.remove_crosstalk",
            _remove_crosstalk,
            baseline="perception.perceive_edge_all",
            note="the sensor's 1 % crosstalk taken out (part of every perceive case here)",
        ),
        BenchCase(
            "perception.perceive_button",
            _perceive("button_round", surface="top"),
            note="perceive(): round button, default faults, 16x16",
        ),
        BenchCase(
            "perception.perceive_synthetic_ridge",
            _synthetic,
            note="perceive(): analytic two-face ridge with torsion swirl",
        ),
        BenchCase(
            "perception.polar_decomposition",
            _polar,
            note="paper Eq. 6 on a 16x16 frame",
        ),
    ]
