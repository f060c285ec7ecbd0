"""Inverse kinematics of the pads: damped least squares with joint limits, as a QP.

Each target asks a pad origin to reach a point, and optionally the pad's outward normal
(its z axis, the direction it presses along) to point along a given unit vector, all in
the hand base frame. One iteration linearises the stacked residual e(q) and solves the
box-constrained damped least-squares QP (Levenberg–Marquardt step, damping after
Sugihara 2011)

    min_Δq  ½‖W (J Δq − e)‖² + ½ λ ‖Δq‖²,   λ = λ₀ + ‖W e‖²,
    s.t.    max(q_lo − q, −Δ_max) ≤ Δq ≤ min(q_hi − q, Δ_max),

with qpsolvers, then backtracks until the residual decreases. The position residual is
p* − p [m]; the normal residual is θ·(z × n*)/‖z × n*‖ [rad] (θ the angle between z and
n*), whose Jacobian is (I − z zᵀ) J_ω, weighted by ``angle_scale`` [m/rad] to mix units.
A run that stalls before the tolerances restarts from seeded random configurations; the
best run is returned (a run within the tolerances first, else the lowest residual). An unreachable target therefore comes back with
``converged=False`` and the distance and angle left, never a silently wrong q.

References: Sugihara, "Solvability-unconcerned inverse kinematics by the
Levenberg–Marquardt method", IEEE T-RO 27(5), 2011; Caron et al., pink (QP-based IK).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import (
    MAX_OBJECT_DISTANCE,
    check_int,
    check_name,
    check_nonnegative,
    check_point_within,
    check_positive,
    check_seed,
    check_unit_vector,
)
from ..exceptions import InputError, SolverError

__all__ = ["IKTarget", "IKResult", "solve_ik", "default_qp_solver"]


@dataclass(frozen=True)
class IKTarget:
    """Where one pad must go, in the hand base frame.

    Attributes:
        pad: pad name.
        position: target of the pad origin [m], shape (3,), within
            ``MAX_OBJECT_DISTANCE`` (1 m) of the base frame's origin: a hand reaches no
            farther, and a target in mm (0.1 typed as 100) is refused, not solved to
            ``converged=False`` tens of metres off.
        normal: optional unit vector (3,) the pad's outward normal z must point along
            (the direction the pad presses, i.e. into the object).
        weight: relative weight of this target (dimensionless, > 0).
    """

    pad: str
    position: np.ndarray
    normal: np.ndarray | None = None
    weight: float = 1.0

    def __post_init__(self) -> None:
        p = check_point_within(
            "position", self.position, MAX_OBJECT_DISTANCE, "the hand base frame's origin", (3,)
        ).copy()
        p.flags.writeable = False
        object.__setattr__(self, "position", p)
        if self.normal is not None:
            n = check_unit_vector("normal", self.normal, tol=1e-6).copy()
            n /= np.linalg.norm(n)
            n.flags.writeable = False
            object.__setattr__(self, "normal", n)
        object.__setattr__(self, "weight", check_positive("weight", self.weight))


@dataclass(frozen=True)
class IKResult:
    """Outcome of :func:`solve_ik`.

    Attributes:
        q: best configuration found (within the joint limits) [rad or m], shape (nq,).
        converged: every target within the position and angle tolerances.
        position_errors: pad -> distance left between pad origin and target [m].
        angle_errors: pad -> angle left between pad normal and target normal [rad]
            (0 for targets without a normal).
        iterations: QP iterations used, over all restarts.
        restarts: random restarts used.
        status: ``"converged"``, ``"stalled"`` or ``"max_iterations"``.
    """

    q: np.ndarray
    converged: bool
    position_errors: Mapping[str, float]
    angle_errors: Mapping[str, float]
    iterations: int
    restarts: int
    status: str

    @property
    def max_position_error(self) -> float:
        """Largest distance left [m]."""
        return max(self.position_errors.values())

    @property
    def max_angle_error(self) -> float:
        """Largest angle left [rad]."""
        return max(self.angle_errors.values())


_PREFERRED = ("daqp", "proxqp", "quadprog", "piqp", "clarabel", "osqp", "highs", "scs")
_SPARSE = {"clarabel", "osqp", "scs", "highs", "piqp"}


def default_qp_solver() -> str:
    """The first installed qpsolvers backend among dense active-set / interior-point ones."""
    import qpsolvers

    for name in _PREFERRED:
        if name in qpsolvers.available_solvers:
            return name
    raise SolverError("no QP solver available to qpsolvers", solver="qpsolvers")


def _as_targets(hand, targets: Any) -> list[IKTarget]:
    if isinstance(targets, IKTarget):
        targets = [targets]
    elif isinstance(targets, Mapping):
        targets = [IKTarget(k, v) for k, v in targets.items()]
    out = []
    for t in targets if isinstance(targets, Iterable) else [targets]:
        if not isinstance(t, IKTarget):
            raise InputError("targets", t, "IKTarget objects or a {pad: position} mapping")
        check_name("targets[].pad", t.pad, hand.pad_names)
        out.append(t)
    if not out:
        raise InputError("targets", targets, "at least one IKTarget")
    if len({t.pad for t in out}) != len(out):
        raise InputError("targets", [t.pad for t in out], "at most one target per pad")
    return out


def _residual(hand, q, targets, angle_scale, with_jacobian=True):
    """Weighted residual r (m), Jacobian, per-pad errors."""
    kin = hand.pad_kinematics(q) if with_jacobian else None
    poses = kin.poses if kin is not None else hand.pad_poses(q)
    rows_r, rows_j, perr, aerr = [], [], {}, {}
    for t in targets:
        pose = poses[t.pad]
        w = np.sqrt(t.weight)
        e_p = t.position - pose.position
        perr[t.pad] = float(np.linalg.norm(e_p))
        rows_r.append(w * e_p)
        if with_jacobian:
            rows_j.append(w * kin.jacobians[t.pad][:3])
        if t.normal is None:
            aerr[t.pad] = 0.0
            continue
        z = pose.rotation[:, 2]
        c = float(np.clip(z @ t.normal, -1.0, 1.0))
        axis = np.cross(z, t.normal)
        s = float(np.linalg.norm(axis))
        theta = float(np.arctan2(s, c))
        aerr[t.pad] = theta
        if s > 1e-12:
            e_n = theta * axis / s
        elif c < 0:  # opposite: turn about any axis normal to z
            x = pose.rotation[:, 0]
            e_n = theta * x
        else:
            e_n = np.zeros(3)
        rows_r.append(w * angle_scale * e_n)
        if with_jacobian:
            proj = np.eye(3) - np.outer(z, z)
            rows_j.append(w * angle_scale * proj @ kin.jacobians[t.pad][3:])
    r = np.concatenate(rows_r)
    jac = np.vstack(rows_j) if with_jacobian else None
    return r, jac, perr, aerr


def solve_ik(
    hand,
    targets: IKTarget | Iterable[IKTarget] | Mapping[str, Any],
    q0: Any = None,
    *,
    position_tolerance: float = 1e-5,
    angle_tolerance: float = 1e-3,
    max_iterations: int = 60,
    restarts: int = 4,
    seed: int = 0,
    damping: float = 1e-8,
    angle_scale: float = 0.02,
    max_step_revolute: float = 0.4,
    max_step_prismatic: float = 0.03,
    solver: str | None = None,
) -> IKResult:
    """Joint configuration that puts the pads on their targets.

    Args:
        hand: the :class:`~tactile_grasp.hand.model.Hand`.
        targets: :class:`IKTarget` objects (or ``{pad: position}``), base frame, SI units.
        q0: start configuration [rad or m] (default: ``hand.home()``), within the joint
            limits as :meth:`~tactile_grasp.hand.Hand.check_q_limits` checks them (as
            ``PlacementOptimizer.solve`` does): a q0 in degrees or mm is refused, not
            clipped into the limits and solved from there; only that check's 1e-6
            tolerance beyond a limit is clipped.
        position_tolerance: convergence threshold on every pad's distance [m].
        angle_tolerance: convergence threshold on every normal's angle [rad].
        max_iterations: QP iterations per (re)start.
        restarts: random restarts (seeded by ``seed``) if a run stalls.
        seed: seed of the restart configurations.
        damping: λ₀ of the damped least squares [m²].
        angle_scale: length that weights angle residuals [m/rad].
        max_step_revolute: trust region per iteration for revolute joints [rad].
        max_step_prismatic: trust region per iteration for prismatic joints [m].
        solver: qpsolvers backend name (default :func:`default_qp_solver`).
    """
    import qpsolvers
    from scipy.sparse import csc_matrix

    tlist = _as_targets(hand, targets)
    check_positive("position_tolerance", position_tolerance, "m")
    check_positive("angle_tolerance", angle_tolerance, "rad")
    check_positive("angle_scale", angle_scale, "m/rad")
    check_nonnegative("damping", damping, "m^2")
    check_positive("max_step_revolute", max_step_revolute, "rad")
    check_positive("max_step_prismatic", max_step_prismatic, "m")
    check_int("max_iterations", max_iterations, 1)
    check_int("restarts", restarts, 0)
    check_seed("seed", seed)
    solver = solver or default_qp_solver()
    check_name("solver", solver, qpsolvers.available_solvers)
    lo, hi = hand.lower_limits, hand.upper_limits
    q_start = hand.home() if q0 is None else hand.check_q_limits(q0, "q0")
    q_start = np.clip(q_start, lo, hi)  # within the check's tolerance
    step = np.where(hand.prismatic, max_step_prismatic, max_step_revolute)
    rng = np.random.default_rng(seed)
    eye = np.eye(hand.nv)

    def converged(perr, aerr):
        return max(perr.values()) <= position_tolerance and max(aerr.values()) <= angle_tolerance

    best = None
    total_iter = 0
    used_restarts = 0
    for attempt in range(restarts + 1):
        if attempt:
            used_restarts = attempt
            q = hand.random_configuration(rng, margin=0.05)
        else:
            q = q_start.copy()
        r, jac, perr, aerr = _residual(hand, q, tlist, angle_scale)
        cost = float(r @ r)
        status = "max_iterations"
        for _ in range(max_iterations):
            if converged(perr, aerr):
                status = "converged"
                break
            total_iter += 1
            lam = damping + cost
            P = jac.T @ jac + lam * eye
            g = -jac.T @ r
            lb = np.maximum(lo - q, -step)
            ub = np.minimum(hi - q, step)
            try:
                P_qp = csc_matrix(P) if solver in _SPARSE else P
                dq = qpsolvers.solve_qp(P_qp, g, lb=lb, ub=ub, solver=solver)
            except Exception as exc:  # noqa: BLE001 - backend errors are re-raised as ours
                raise SolverError(f"IK QP failed: {exc}", solver=solver) from exc
            if dq is None:  # fall back on the clipped unconstrained step
                dq = np.clip(np.linalg.solve(P, -g), lb, ub)
            improved = False
            # backtracking on the QP step, then on the clipped Newton step (which helps
            # when an interior-point backend's accuracy limits the last digits)
            for cand in (dq, np.clip(np.linalg.solve(P, -g), lb, ub)):
                alpha = 1.0
                for _ls in range(8):
                    q_try = np.clip(q + alpha * cand, lo, hi)
                    r_try = _residual(hand, q_try, tlist, angle_scale, False)[0]
                    if float(r_try @ r_try) < cost:
                        improved = True
                        break
                    alpha *= 0.5
                if improved:
                    break
            if not improved:
                status = "stalled"
                break
            q = q_try
            r, jac, perr, aerr = _residual(hand, q, tlist, angle_scale)
            cost = float(r @ r)
        else:
            if converged(perr, aerr):
                status = "converged"
        # a run within the tolerances beats any run outside them, whatever the
        # weighted cost: a least-squares optimum of a target no configuration meets
        # exactly can cost less and still miss a tolerance that a restart meets
        done = status == "converged"
        if best is None or (done, -cost) > (best[4] == "converged", -best[0]):
            best = (cost, q.copy(), perr, aerr, status)
        if status == "converged":
            break
    cost, q, perr, aerr, status = best
    q.flags.writeable = False
    return IKResult(
        q=q,
        converged=status == "converged",
        position_errors=perr,
        angle_errors=aerr,
        iterations=total_iter,
        restarts=used_restarts,
        status=status,
    )
