"""A small analytic frame source: rigid spheres on a flat pad (Hertz).

Used to test and benchmark the store, sharding, resume and backends independently of
the full pad simulator, and as an independent reference. It is a real (if simple)
contact model, not a stub:

Assumptions:

- Rigid sphere of radius ``R`` [m] on an elastic half-space pad (``E`` [Pa], ``ν``);
  Hertz: ``a = (3FR/4E*)^(1/3)``, ``p(r) = p0·sqrt(1 - r²/a²)``,
  ``p0 = 3F/(2πa²)``, ``E* = E/(1 - ν²)`` (paper Eqs. 1-2 with a rigid indenter).
- Taxel forces integrate ``p`` over each taxel's area on an ``n_sub × n_sub``
  sub-grid (midpoint rule) and are rescaled so that they sum to the load exactly.
- Shear: the tangential load ``t`` [N] is distributed in proportion to the taxel
  normal forces, and the torsion ``T`` [N m] as a rigid-rotation field
  ``q ∝ f_n·(-y', x')`` about the centroid of the taxel normal forces, scaled so that
  its moment about that centroid equals ``T`` (full stick, no slip limit).
- The sweep ``offset`` [m] moves the contact centre along the object's axis, which
  the in-plane ``angle`` [rad] rotates about the pad normal.
- Faults: ``none``; ``default`` adds Gaussian noise of 0.5 % of the taxel full scale
  per component; ``harsh`` 2 % noise and 3 % dead taxels (reading 0), all from the
  sample's seed.

One box per frame: the tight box of the contact mask, class = the object's name.
"""

from __future__ import annotations

import math

import numpy as np

from .._checks import check_name, check_pitch, check_positive
from .._constants import GRAVITY
from .source import FrameRecord, GravityShear, SurfaceSweep

__all__ = ["AnalyticSource", "hertz_radius"]

_G = GRAVITY  # [m/s^2]
_OBJECTS = {
    # name: (radius [m], mass [kg], surfaces)
    "sphere_small": (
        5e-3,
        0.004,
        (SurfaceSweep("cap", (-3e-3, 3e-3), (None,), "press"),),
    ),
    "sphere_large": (
        10e-3,
        0.03,
        (
            SurfaceSweep("cap", (-2e-3, 2e-3), (None,), "press"),
            SurfaceSweep("side", (-4e-3, 4e-3), (0.0,), "pinch"),
        ),
    ),
}
_FAULTS = {"none": (0.0, 0.0), "default": (0.005, 0.0), "harsh": (0.02, 0.03)}


def hertz_radius(force: float, radius: float, e_star: float) -> float:
    """Hertz contact radius ``a = (3FR/4E*)^(1/3)`` [m] (force [N], radius [m], E* [Pa])."""
    return (3.0 * force * radius / (4.0 * e_star)) ** (1.0 / 3.0)


class AnalyticSource:
    """Hertz spheres on a small flat pad (see the module docstring).

    Args:
        rows, cols: taxels.
        pitch: taxel pitch [m].
        young: pad Young's modulus [Pa]; poisson: pad Poisson ratio.
        full_scale: taxel full scale [N] (noise is a fraction of it).
        n_sub: sub-samples per taxel side for the pressure integral.
    """

    def __init__(
        self,
        rows: int = 8,
        cols: int = 8,
        pitch: float = 1.25e-3,
        young: float = 0.5e6,
        poisson: float = 0.49,
        full_scale: float = 1.0,
        n_sub: int = 4,
    ):
        self.rows, self.cols, self.n_sub = int(rows), int(cols), int(n_sub)
        self.pitch = check_pitch("pitch", pitch)
        self.young = check_positive("young", young, "Pa")
        self.poisson = float(poisson)
        self.full_scale = check_positive("full_scale", full_scale, "N")
        self.e_star = self.young / (1.0 - self.poisson**2)
        self.object_names = tuple(_OBJECTS)
        self.class_names = tuple(_OBJECTS)
        self.fault_names = tuple(_FAULTS)

    def surfaces(self, object_name: str) -> tuple[SurfaceSweep, ...]:
        check_name("object_name", object_name, self.object_names)
        return _OBJECTS[object_name][2]

    def gravity_shear(self, object_name, surface, offset, angle, roll, n_pads) -> GravityShear:
        """Equal share of the weight: ``W/n`` along the downward in-plane direction
        ``(sin θ, -cos θ)`` and torsion ``W·offset/n`` (centre of gravity at offset 0)."""
        weight = _OBJECTS[object_name][1] * _G
        t = weight / n_pads
        return GravityShear((t * math.sin(angle), -t * math.cos(angle)), weight * offset / n_pads)

    def describe(self) -> dict:
        return {
            "model": "analytic_hertz_sphere",
            "pad": {
                "name": f"analytic_{self.rows}x{self.cols}",
                "rows": self.rows,
                "cols": self.cols,
                "pitch": self.pitch,
            },
            "young_Pa": self.young,
            "poisson": self.poisson,
            "full_scale_N": self.full_scale,
            "n_sub": self.n_sub,
        }

    def pressure_forces(self, load: float, radius: float, centre) -> np.ndarray:
        """(rows, cols) taxel normal forces [N] of a Hertz patch at ``centre`` [m]."""
        a = hertz_radius(load, radius, self.e_star)
        s = self.n_sub
        sub = (np.arange(s) + 0.5) / s - 0.5
        xc = (np.arange(self.cols) - (self.cols - 1) / 2) * self.pitch
        yc = (np.arange(self.rows) - (self.rows - 1) / 2) * self.pitch
        x = (xc[:, None] + sub[None, :] * self.pitch).reshape(-1) - centre[0]
        y = (yc[:, None] + sub[None, :] * self.pitch).reshape(-1) - centre[1]
        r2 = (y[:, None] ** 2 + x[None, :] ** 2) / a**2
        p = np.sqrt(np.clip(1.0 - r2, 0.0, None))
        f = p.reshape(self.rows, s, self.cols, s).sum(axis=(1, 3))
        total = f.sum()
        return f * (load / total) if total > 0 else f

    def __call__(self, sample) -> FrameRecord:
        radius = _OBJECTS[sample.object_name][0]
        u = np.array([math.cos(sample.angle), math.sin(sample.angle)])
        centre = sample.offset * u
        fn = self.pressure_forces(sample.load, radius, centre)
        xc = (np.arange(self.cols) - (self.cols - 1) / 2) * self.pitch
        yc = (np.arange(self.rows) - (self.rows - 1) / 2) * self.pitch
        X, Y = np.meshgrid(xc, yc)
        w = fn / fn.sum()
        X, Y = X - (w * X).sum(), Y - (w * Y).sum()  # about the taxel-force centroid
        fx = sample.tangential[0] * w
        fy = sample.tangential[1] * w
        polar = float((fn * (X**2 + Y**2)).sum())
        if polar > 0 and sample.torsion:
            k = sample.torsion / polar
            fx = fx - k * fn * Y
            fy = fy + k * fn * X
        forces = np.stack([fx, fy, fn], axis=-1)
        mask = fn > 0
        noise, dead = _FAULTS[sample.faults]
        rng = np.random.default_rng(sample.seed)
        if noise:
            forces = forces + rng.normal(0.0, noise * self.full_scale, forces.shape)
        if dead:
            forces[rng.random((self.rows, self.cols)) < dead] = 0.0
        rr, cc = np.nonzero(mask)
        boxes = (
            np.array([[cc.min(), rr.min(), cc.max() + 1, rr.max() + 1]], dtype=float)
            if len(rr)
            else np.zeros((0, 4))
        )
        label = self.class_names.index(sample.object_name)
        return FrameRecord(
            forces=forces,
            contact_mask=mask,
            face_id=np.where(mask, 0, -1),
            boxes=boxes,
            box_labels=np.full(len(boxes), label),
            box_face_ids=np.zeros(len(boxes)),
            truth={
                "contact_centre": centre,
                "contact_radius": hertz_radius(sample.load, radius, self.e_star),
                "applied_force": np.array([*sample.tangential, sample.load]),
                "applied_torsion": sample.torsion,
            },
        )
