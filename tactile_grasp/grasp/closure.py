"""Force-closure test on the primitive wrenches (LP plus rank).

Model
-----
A grasp is in force closure when its contacts can balance every external wrench, with
forces inside their (linearised) friction cones and of any magnitude. Equivalently
(Murray, Li & Sastry 1994, Prop. 5.2; Mishra, Schwartz & Sharir 1987) the primitive
wrenches ``w_j`` (:func:`tactile_grasp.grasp.primitive_wrenches`) positively span the
wrench space: ``rank [w_j] = d`` (6, or 3 in the plane) **and** there are weights
``lambda_j > 0`` with ``sum_j lambda_j w_j = 0``. The second part is the LP

    maximise t  s.t.  sum_j lambda_j w_j = 0,  sum_j lambda_j = 1,  lambda_j >= t,

solved with HiGHS (``scipy.optimize.linprog``); closure iff ``t* > tol``. The origin is
then strictly inside the convex hull of the primitive wrenches, which is the same
condition as a positive Ferrari-Canny epsilon of the same primitive set. The result
does not depend on the torque scale; torques are scaled by the largest lever arm for
conditioning.

Soft fingers: the test uses the ``"normal_bound"`` primitives by default,
``[e_k; (p x e_k +/- gamma n) / s]``, the generators of ``{f in pyramid, |M| <= gamma
f_n}``: exactly the forces the contact can apply (torsional friction needs normal
force), which is what "balance every wrench with admissible forces" means. The
``"pure_torque"`` set (Ferrari-Canny's quality convention, the default of
:func:`~tactile_grasp.grasp.ferrari_canny`) adds ``[0; +/- gamma n / s]``, a torsion
without normal force; as a closure test it calls grasps closed that no admissible
forces hold (three soft contacts, mu 0.4, 5 mm patches: closed under it, the
normal-bound hull misses the origin and the force QP finds no forces for the wrench
along that facet's normal; 77 of 400 random 2-3-contact soft grasps differed, never the
other way round). For two antipodal soft contacts the two sets agree.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

from tactile_grasp.exceptions import SolverError

from .contact import check_contacts
from .matrix import primitive_wrenches, wrench_dim

__all__ = ["ClosureResult", "force_closure", "is_force_closure"]

_T_TOL = 1e-9
_RANK_RTOL = 1e-9


@dataclass(frozen=True)
class ClosureResult:
    """Outcome of the force-closure test.

    Attributes:
        in_force_closure: whether the grasp is in force closure.
        rank: rank of the primitive wrench matrix (must equal ``wrench_dim``).
        wrench_dim: 6 (spatial) or 3 (planar).
        interior_margin: LP optimum ``t*`` (smallest weight of a strictly positive
            combination summing to 1 that cancels; 0 when none), dimensionless.
        n_primitives: number of primitive wrenches.
        reason: why it is not in closure (empty when it is).
    """

    in_force_closure: bool
    rank: int
    wrench_dim: int
    interior_margin: float
    n_primitives: int
    reason: str = ""


def _lever_scale(contacts) -> float:
    r = max(float(np.linalg.norm(c.position)) for c in contacts)
    return r if r > 0 else 1.0


def force_closure(
    contacts, n_edges: int = 8, soft_primitives: str = "normal_bound"
) -> ClosureResult:
    """Force-closure test with details (see the module docstring).

    Args:
        contacts: sequence of :class:`~tactile_grasp.grasp.Contact`.
        n_edges: pyramid edges per contact (>= 3; planar cones are exact).
        soft_primitives: soft-finger primitive set, ``"normal_bound"`` (default: the
            admissible forces) or ``"pure_torque"`` (module docstring).
    """
    cs = check_contacts(contacts)
    d = wrench_dim(cs)
    w = primitive_wrenches(cs, n_edges, _lever_scale(cs), soft_primitives)
    n = w.shape[0]
    sv = np.linalg.svd(w, compute_uv=False)
    rank = int(np.sum(sv > _RANK_RTOL * max(sv[0], 1e-300)))
    if rank < d:
        return ClosureResult(
            False,
            rank,
            d,
            0.0,
            n,
            f"the primitive wrenches span only {rank} of {d} dimensions "
            "(some wrench direction cannot be produced at all)",
        )
    # variables [lambda (n), t]; minimise -t
    c = np.zeros(n + 1)
    c[-1] = -1.0
    a_eq = np.zeros((d + 1, n + 1))
    a_eq[:d, :n] = w.T
    a_eq[d, :n] = 1.0
    b_eq = np.zeros(d + 1)
    b_eq[d] = 1.0
    a_ub = np.hstack([-np.eye(n), np.ones((n, 1))])  # t - lambda_j <= 0
    b_ub = np.zeros(n)
    bounds = [(0.0, None)] * n + [(None, 1.0)]
    try:
        res = linprog(c, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=bounds, method="highs")
    except ValueError as exc:  # pragma: no cover - scipy input errors
        raise SolverError(f"force-closure LP failed: {exc}", solver="highs") from exc
    if res.status == 2:  # infeasible: origin not in the hull at all
        return ClosureResult(
            False, rank, d, 0.0, n, "the origin is outside the hull of the primitive wrenches"
        )
    if res.status != 0:
        raise SolverError(
            f"force-closure LP failed: {res.message}", solver="highs", info=res.status
        )
    t = float(-res.fun)
    if t > _T_TOL:
        return ClosureResult(True, rank, d, t, n)
    return ClosureResult(
        False,
        rank,
        d,
        max(t, 0.0),
        n,
        "the origin lies on the boundary of the hull of the primitive wrenches "
        "(some wrench direction can be resisted only one way)",
    )


def is_force_closure(contacts, n_edges: int = 8, soft_primitives: str = "normal_bound") -> bool:
    """Whether the grasp is in force closure (linearised cones with ``n_edges`` edges).

    Args:
        contacts: sequence of :class:`~tactile_grasp.grasp.Contact`.
        n_edges: pyramid edges per contact (>= 3; planar cones are exact).
        soft_primitives: soft-finger primitive set, ``"normal_bound"`` (default: the
            admissible forces) or ``"pure_torque"`` (module docstring).
    """
    return force_closure(contacts, n_edges, soft_primitives).in_force_closure
