"""Frictional shear under a tangential load and a torsion: brush stick-slip model.

Model (a tangential Winkler "brush" of the elastomer; Johnson, *Contact Mechanics*,
1985, §7.2 and the brush tyre models; Kalker's simplified theory):

- The object moves rigidly in the pad plane relative to the finger base by a
  displacement ``u = (u_x, u_y)`` [m] and a rotation ``ω`` [rad] about the reference
  point ``c`` (the centre of pressure). A contact cell at ``r`` (relative to ``c``)
  would then carry the stick traction ``q* = k·(u + ω ẑ × r)`` [Pa] with the brush
  stiffness ``k = G / h`` [Pa/m] of an elastomer layer of shear modulus ``G`` and
  thickness ``h``.
- Coulomb's law caps it: where ``|q*| <= μ·p`` the cell sticks (``q = q*``), otherwise
  it slips with ``q = μ·p·q*/|q*|`` (the direction of the would-be stick traction).
- The three unknowns ``(u_x, u_y, ω)`` are fixed by the load: the frictional shear
  sums to the target tangential force and its moment about ``c`` equals the target
  torsion. The map from ``(u, ω)`` to ``(F, M)`` is the gradient of the convex
  potential ``Φ = Σ A·φ(q*)``, ``φ`` Huber-like (quadratic in stick, linear in slip),
  so the equations are solved by a damped Newton method on ``Φ - T·x``.
- If the target lies outside what friction can transmit (outside the limit surface,
  e.g. ``|F| > μ·N``), the iterate runs off to infinity: the contact slides as a
  whole (gross slip). The shear is then ``μ·p`` everywhere, directed along the slip
  twist the iteration found, and the result records ``gross_slip=True``.

Assumptions: small slopes (friction acts in the pad plane and is capped by the normal
pressure ``p``); quasi-static loading from zero (no load history); the brush has no
coupling between cells (so the slip pattern follows ``p`` directly, slip starting at
the contact edge where ``p → 0``); normal and tangential problems are uncoupled
(valid for an incompressible pad on a rigid object, ν ≈ 0.5, Johnson §7.1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import as_array, as_finite_float, check_nonnegative, check_positive
from ..exceptions import NegativeValueError, ShapeError

__all__ = ["BrushSolution", "solve_brush_traction"]


@dataclass(frozen=True, eq=False)
class BrushSolution:
    """Frictional shear on the contact cells.

    Attributes:
        traction: (n, 2) frictional traction q [Pa] per cell.
        slipping: (n,) bool, cells at the Coulomb limit.
        displacement: (2,) tangential rigid displacement u [m]. In gross slip: the
            sliding direction, scaled to the slip-onset displacement μ·p_max/k.
        rotation: in-plane rotation ω about the reference point [rad] (in gross slip
            scaled like ``displacement``).
        force: (2,) frictional force transmitted Σ q·A [N].
        torsion: its moment about the reference point [N·m].
        slip_fraction: slipping area / contact area [-].
        gross_slip: True when the target could not be held.
        iterations: Newton iterations.
        converged: whether the residual met the tolerance (always True for gross slip,
            where the limit state is exact).
    """

    traction: np.ndarray
    slipping: np.ndarray
    displacement: np.ndarray
    rotation: float
    force: np.ndarray
    torsion: float
    slip_fraction: float
    gross_slip: bool
    iterations: int
    converged: bool

    @classmethod
    def unloaded(cls, n: int) -> BrushSolution:
        """No frictional shear on ``n`` cells (nothing for friction to carry)."""
        return cls(
            np.zeros((n, 2)), np.zeros(n, bool), np.zeros(2), 0.0, np.zeros(2), 0.0, 0.0,
            False, 0, True,
        )  # fmt: skip


def _evaluate(x, rx, ry, cap, k, area):
    vx = x[0] - x[2] * ry
    vy = x[1] + x[2] * rx
    vn = np.sqrt(vx * vx + vy * vy)
    kv = k * vn
    slip = kv > cap
    scale = np.where(slip, cap / np.where(vn > 0, vn, 1.0), k)
    qx = scale * vx
    qy = scale * vy
    # potential (Huber-like): k v²/2 in stick, cap·v - cap²/(2k) in slip
    phi = np.where(slip, cap * vn - cap * cap / (2.0 * k), 0.5 * k * vn * vn)
    return vx, vy, vn, slip, qx, qy, area * float(phi.sum())


def solve_brush_traction(
    pressure: np.ndarray,
    points: np.ndarray,
    cell_area: float,
    mu: float,
    stiffness: float,
    force: np.ndarray,
    torsion: float,
    *,
    tol: float = 1e-9,
    max_iter: int = 100,
    initial: BrushSolution | None = None,
) -> BrushSolution:
    """Solve the brush stick-slip problem on the contact cells.

    Args:
        pressure: (n,) contact pressure p >= 0 of the cells [Pa] (a negative one is
            refused: its Coulomb cap ``mu p`` would be negative).
        points: (n, 2) cell centres relative to the reference point (the centre of
            pressure) [m].
        cell_area: area of one cell [m²].
        mu: friction coefficient [-].
        stiffness: brush stiffness k [Pa/m].
        force: (2,) frictional force to transmit [N].
        torsion: frictional moment about the reference point to transmit [N·m].
        tol: relative tolerance on the force/torsion residual (relative to μ·N and
            μ·N·L with L the contact's radius of gyration).
        max_iter: Newton iteration limit.
        initial: a previous solution on the same cells to start from (warm start; a
            gross-slip solution is ignored).

    Returns:
        :class:`BrushSolution`.
    """
    p = as_array("pressure", pressure, (None,))
    if p.size and p.min() < 0.0:  # a negative cap pulled the shear against the slip
        raise NegativeValueError(
            "pressure", f"<min {float(p.min()):g} Pa>", "contact pressures >= 0 in Pa"
        )
    r = as_array("points", points, (len(p), 2))
    area = check_positive("cell_area", cell_area, "m^2")
    mu = check_nonnegative("mu", mu)
    k = check_positive("stiffness", stiffness, "Pa/m")
    T = np.empty(3)
    T[:2] = as_array("force", force, (2,))
    T[2] = as_finite_float("torsion", torsion)
    if len(p) == 0:
        if np.any(T != 0.0):
            raise ShapeError("pressure", p.shape, "(n,) with n >= 1 contact cells")
        return BrushSolution.unloaded(0)
    rx, ry = r[:, 0], r[:, 1]
    cap = mu * p
    normal = float(p.sum() * area)
    L = float(np.sqrt(np.sum(p * (rx * rx + ry * ry)) / max(p.sum(), 1e-300)))
    L = max(L, np.sqrt(area))
    fscale = max(mu * normal, 1e-300)
    wscale = np.array([1.0, 1.0, 1.0 / L])  # residual weights: force [N], torsion/L [N]
    # stick stiffness matrix (all cells stick): K = k·A·Σ BᵀB
    n = len(p)
    sx, sy = rx.sum(), ry.sum()
    K = (
        k
        * area
        * np.array([[n, 0.0, -sy], [0.0, n, sx], [-sy, sx, float(np.sum(rx * rx + ry * ry))]])
    )
    # tiny Tikhonov term: keeps K and the Hessian invertible (one-cell contacts, full slip)
    reg = 1e-12 * np.diag([K[0, 0], K[1, 1], K[0, 0] * L * L])
    x = np.linalg.solve(K + reg, T)
    if initial is not None and not initial.gross_slip and initial.traction.shape == (n, 2):
        x = np.array([initial.displacement[0], initial.displacement[1], initial.rotation])
    cap_disp = float(cap.max()) / k  # displacement at which the most loaded cell slips
    x_max = 1e7 * max(cap_disp, 1e-300)
    converged = False
    gross = False
    it = 0
    if mu == 0.0:
        gross = bool(np.any(T != 0.0))
        converged = not gross
    else:
        for it in range(1, max_iter + 1):  # noqa: B007 - reported after the loop
            vx, vy, vn, slip, qx, qy, phi = _evaluate(x, rx, ry, cap, k, area)
            F = area * np.array([qx.sum(), qy.sum(), np.sum(rx * qy - ry * qx)])
            R = F - T
            if np.max(np.abs(R * wscale)) <= tol * fscale:
                converged = True
                break
            # Hessian: stick k·I, slip (cap/|v|)(I - v̂v̂ᵀ)
            inv = np.where(vn > 0, 1.0 / np.where(vn > 0, vn, 1.0), 0.0)
            a = np.where(slip, cap * inv, k)
            ux = vx * inv
            uy = vy * inv
            hxx = a - np.where(slip, a * ux * ux, 0.0)
            hyy = a - np.where(slip, a * uy * uy, 0.0)
            hxy = -np.where(slip, a * ux * uy, 0.0)
            # B = [[1, 0, -ry], [0, 1, rx]]; H3 = Σ Bᵀ h B
            bx_w = hxx * (-ry) + hxy * rx  # (h B)_x,ω
            by_w = hxy * (-ry) + hyy * rx  # (h B)_y,ω
            H = (
                area
                * np.array(
                    [
                        [hxx.sum(), hxy.sum(), bx_w.sum()],
                        [hxy.sum(), hyy.sum(), by_w.sum()],
                        [bx_w.sum(), by_w.sum(), np.sum(-ry * bx_w + rx * by_w)],
                    ]
                )
                + reg
            )
            try:
                step = -np.linalg.solve(H, R)
            except np.linalg.LinAlgError:
                step = -R / np.diag(K + reg)
            f0 = phi - T @ x
            slope = float(R @ step)
            t = 1.0
            while True:
                xn = x + t * step
                fn = _evaluate(xn, rx, ry, cap, k, area)[6] - T @ xn
                if fn <= f0 + 1e-4 * t * slope or t < 1e-10:
                    break
                t *= 0.5
            x = xn
            if np.max(np.abs(x[:2])) + abs(x[2]) * L > x_max:
                gross = True
                break
    if gross:
        xi = x / max(np.max(np.abs(x[:2])) + abs(x[2]) * L, 1e-300)
        if mu == 0.0 or not np.any(xi):
            qx = np.zeros(n)
            qy = np.zeros(n)
        else:
            vx = xi[0] - xi[2] * ry
            vy = xi[1] + xi[2] * rx
            vn = np.hypot(vx, vy)
            s = np.where(vn > 0, cap / np.where(vn > 0, vn, 1.0), 0.0)
            qx, qy = s * vx, s * vy
        slip = np.ones(n, bool)
        converged = True
        x = xi * cap_disp  # sliding direction, scaled to the slip-onset displacement
    else:
        _, _, _, slip, qx, qy, _ = _evaluate(x, rx, ry, cap, k, area)
    q = np.stack([qx, qy], axis=1)
    Fq = area * q.sum(axis=0)
    Mq = area * float(np.sum(rx * qy - ry * qx))
    return BrushSolution(
        traction=q,
        slipping=slip,
        displacement=x[:2].copy(),
        rotation=float(x[2]),
        force=Fq,
        torsion=Mq,
        slip_fraction=float(slip.mean()),
        gross_slip=gross,
        iterations=it,
        converged=converged,
    )
