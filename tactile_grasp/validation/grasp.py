"""Grasp-analysis reference cases for ``tactile-grasp validate``.

Each case compares :mod:`tactile_grasp.grasp` with an analytic result or an
independent computation (brute-force facet enumeration, an LP, or cvxpy + Clarabel for
the contact-force QP; SciPy's SLSQP stands in when cvxpy is not installed). All numbers
are SI: positions [m], forces [N], torques [N m], epsilon dimensionless.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from tactile_grasp._constants import GRAVITY

__all__ = ["cases", "brute_force_epsilon", "max_margin_lp"]


def max_margin_lp(contacts, wrench, budget: float, n_edges: int = 8) -> float:
    """Largest smallest pyramid-facet margin ``s`` [N] by an LP (HiGHS), built
    independently of the QP: maximise ``s`` s.t. ``G f = -wrench``, ``a_ik . f_i >= s``
    and ``sum_i n_i . f_i <= budget`` (point contacts, ``n_edges`` facets)."""
    from scipy.optimize import linprog

    from tactile_grasp.contact.friction import pyramid_facets
    from tactile_grasp.grasp import grasp_matrix

    n = len(contacts)
    nv = 3 * n + 1
    rows, rhs = [], []
    for i, c in enumerate(contacts):
        for a in pyramid_facets(c.normal, c.mu, n_edges):
            r = np.zeros(nv)
            r[3 * i : 3 * i + 3] = -a
            r[-1] = 1.0
            rows.append(r)
            rhs.append(0.0)
    r = np.zeros(nv)
    for i, c in enumerate(contacts):
        r[3 * i : 3 * i + 3] = c.normal
    rows.append(r)
    rhs.append(budget)
    cost = np.zeros(nv)
    cost[-1] = -1.0
    lp = linprog(
        cost,
        A_ub=np.array(rows),
        b_ub=rhs,
        A_eq=np.hstack([grasp_matrix(contacts), np.zeros((6, 1))]),
        b_eq=-np.asarray(wrench, float),
        bounds=[(None, None)] * nv,
        method="highs",
    )
    if lp.status != 0:
        raise RuntimeError(f"reference LP failed: {lp.message}")
    return float(-lp.fun)


def brute_force_epsilon(points, tol: float = 1e-10) -> float:
    """Ferrari-Canny epsilon by enumerating every hyperplane through ``d`` points.

    An independent reference for qhull (small point sets only: ``C(n, d)`` planes).

    Args:
        points: (n, d) primitive wrenches (torques already scaled).
        tol: tolerance for "all points on one side" (same units as ``points``).

    Returns:
        distance from the origin to the nearest supporting hyperplane (0 when the origin
        is not strictly inside the hull).
    """
    p = np.asarray(points, dtype=float)
    n, d = p.shape
    combos = np.array(list(itertools.combinations(range(n), d)))
    base = p[combos[:, 0]]
    diffs = p[combos[:, 1:]] - base[:, None, :]  # (k, d-1, d)
    _, sv, vt = np.linalg.svd(diffs)
    ok = sv[:, -1] > 1e-9 * np.maximum(sv[:, 0], 1e-300)  # affinely independent
    a = vt[ok, -1, :]  # plane normals
    b = np.einsum("kj,kj->k", a, base[ok])
    # each plane bounds the hull with outward normal a or -a (offset b or -b)
    a = np.vstack([a, -a])
    b = np.concatenate([b, -b])
    support = np.all(p @ a.T <= b[None, :] + tol, axis=0)
    if not np.any(support):
        return 0.0
    best = float(np.min(b[support]))
    return best if best > tol else 0.0


def _case(name, inputs, simulated, reference, errors, tolerances, passed=None) -> dict:
    if passed is None:
        passed = all(errors[k] <= tolerances[k] for k in errors)
    return {
        "name": name,
        "inputs": inputs,
        "simulated": simulated,
        "reference": reference,
        "errors": errors,
        "tolerances": tolerances,
        "passed": bool(passed),
    }


def _rel(a: float, b: float) -> float:
    return abs(a - b) / max(abs(b), 1e-300)


def _pinch(mu, radius, soft=False, patch=4e-3):
    from tactile_grasp.grasp import Contact

    if soft:
        return [
            Contact.soft_from_patch([radius, 0, 0], [-1, 0, 0], mu, patch),
            Contact.soft_from_patch([-radius, 0, 0], [1, 0, 0], mu, patch),
        ]
    return [Contact([radius, 0, 0], [-1, 0, 0], mu), Contact([-radius, 0, 0], [1, 0, 0], mu)]


def _disc(mu, beta, radius, planar):
    from tactile_grasp.grasp import Contact

    out = []
    for a in np.deg2rad([10.0, 130.0, 250.0]):
        p = radius * np.array([math.cos(a), math.sin(a), 0.0])
        n = -np.array([math.cos(a + beta), math.sin(a + beta), 0.0])
        out.append(Contact(p[:2], n[:2], mu) if planar else Contact(p, n, mu))
    return out


def _closure_threshold(beta, radius, planar, n_edges) -> float:
    from tactile_grasp.grasp import is_force_closure

    lo, hi = 1e-3, 5.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if is_force_closure(_disc(mid, beta, radius, planar), n_edges):
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def _four_finger(mu=0.6, radius=0.03):
    from tactile_grasp.grasp import Contact

    dirs = np.array([[1, 0, 0.2], [-1, 0, 0.2], [0, 1, -0.3], [0, -1, -0.3]], float)
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    return [Contact(radius * d, -d, mu) for d in dirs]


def _reference_min_norm(contacts, wrench, n_edges=8):
    """Independent min-norm solve: cvxpy + Clarabel, else SciPy SLSQP. Forces (n, 3)."""
    from tactile_grasp.contact.friction import pyramid_facets
    from tactile_grasp.grasp import grasp_matrix

    g = grasp_matrix(contacts)
    facets = [pyramid_facets(c.normal, c.mu, n_edges) for c in contacts]
    n = len(contacts)
    try:
        import cvxpy as cp
    except ImportError:
        cp = None
    if cp is not None:
        f = cp.Variable(3 * n)
        cons = [g @ f == -np.asarray(wrench)]
        cons += [facets[i] @ f[3 * i : 3 * i + 3] >= 0 for i in range(n)]
        cp.Problem(cp.Minimize(cp.sum_squares(f)), cons).solve(solver=cp.CLARABEL)
        return np.asarray(f.value).reshape(n, 3), "cvxpy+clarabel"
    from scipy.optimize import minimize

    a_in = np.zeros((n * n_edges, 3 * n))
    for i in range(n):
        a_in[i * n_edges : (i + 1) * n_edges, 3 * i : 3 * i + 3] = facets[i]
    res = minimize(
        lambda x: x @ x,
        np.zeros(3 * n),
        jac=lambda x: 2 * x,
        constraints=[
            {"type": "eq", "fun": lambda x: g @ x + wrench, "jac": lambda x: g},
            {"type": "ineq", "fun": lambda x: a_in @ x, "jac": lambda x: a_in},
        ],
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 500},
    )
    return res.x.reshape(n, 3), "scipy-slsqp"


def cases() -> list[dict]:
    """Grasp reference cases (analytic or independent references), SI units."""
    from tactile_grasp.contact.friction import torsion_coefficient
    from tactile_grasp.grasp import (
        Contact,
        force_closure,
        grasp_quality,
        gravity_task,
        primitive_wrenches,
        solve_contact_forces,
        task_quality,
    )

    out = []
    g0 = GRAVITY  # standard gravity, as gravity_task

    # 1. planar antipodal pinch on a disc: eps and volume in closed form
    mu, r, s = 0.5, 0.04, 0.02
    cs = [Contact([r, 0.0], [-1.0, 0.0], mu), Contact([-r, 0.0], [1.0, 0.0], mu)]
    q = grasp_quality(cs, torque_scale=s)
    c = r * mu / s
    eps_ref = 1.0 / math.sqrt(1 + mu**-2 + c**-2)
    vol_ref = 8 * mu * c / 3
    out.append(
        _case(
            "grasp.planar_antipodal_epsilon",
            {"mu": mu, "radius_m": r, "torque_scale_m": s},
            {"epsilon": q.epsilon, "volume": q.volume},
            {"epsilon": eps_ref, "volume": vol_ref},
            {"epsilon_rel": _rel(q.epsilon, eps_ref), "volume_rel": _rel(q.volume, vol_ref)},
            {"epsilon_rel": 1e-9, "volume_rel": 1e-9},
        )
    )

    # 2. antipodal soft pinch on a sphere: closure, eps = gamma / s (torsion-limited) with
    # the QP's soft-finger model ("normal_bound" primitives)
    mu, r, patch = 0.5, 0.03, 2e-3
    cs = _pinch(mu, r, soft=True, patch=patch)
    q = grasp_quality(cs, torque_scale=r, soft_primitives="normal_bound")
    gamma = torsion_coefficient(mu, patch)
    pts = _pinch(mu, r)
    qp_ = grasp_quality(pts, torque_scale=r)
    cl = force_closure(pts)
    out.append(
        _case(
            "grasp.sphere_pinch_soft_vs_point",
            {"mu": mu, "radius_m": r, "patch_radius_m": patch, "n_edges": 8},
            {
                "soft_closure": q.in_force_closure,
                "soft_epsilon": q.epsilon,
                "point_closure": cl.in_force_closure,
                "point_rank": cl.rank,
                "point_epsilon": qp_.epsilon,
            },
            {"soft_closure": True, "soft_epsilon": gamma / r, "point_closure": False},
            {"soft_epsilon_rel": _rel(q.epsilon, gamma / r), "point_epsilon": qp_.epsilon},
            {"soft_epsilon_rel": 1e-9, "point_epsilon": 0.0},
            passed=q.in_force_closure
            and not cl.in_force_closure
            and _rel(q.epsilon, gamma / r) <= 1e-9
            and qp_.epsilon == 0.0,
        )
    )

    # 3. three contacts at 120 deg on a disc, normals tilted by beta: mu* = tan(beta)
    beta, r = 0.3, 0.04
    found = {
        "planar": _closure_threshold(beta, r, True, 8),
        "spatial_8_edges": _closure_threshold(beta, r, False, 8),
        "spatial_5_edges": _closure_threshold(beta, r, False, 5),
    }
    ref = {
        "planar": math.tan(beta),
        "spatial_8_edges": math.tan(beta),
        "spatial_5_edges": math.tan(beta) / math.cos(math.pi / 5),
    }
    out.append(
        _case(
            "grasp.disc_120deg_closure_threshold_mu",
            {"beta_rad": beta, "radius_m": r},
            found,
            ref,
            {k + "_rel": _rel(found[k], ref[k]) for k in found},
            {k + "_rel": 1e-6 for k in found},
        )
    )

    # 4. epsilon (qhull) against brute-force facet enumeration, 6-D
    cs = _disc(0.6, 0.1, 0.04, False) + [Contact([0, 0, 0.02], [0, 0, -1.0], 0.4)]
    w = primitive_wrenches(cs, 4, 0.04)
    e_hull = grasp_quality(cs, 4, 0.04).epsilon
    e_ref = brute_force_epsilon(w)
    out.append(
        _case(
            "grasp.epsilon_vs_brute_force_facets",
            {"n_contacts": 4, "n_edges": 4, "torque_scale_m": 0.04},
            {"epsilon": e_hull},
            {"epsilon": e_ref},
            {"epsilon_rel": _rel(e_hull, e_ref)},
            {"epsilon_rel": 1e-9},
        )
    )

    # 5. point pinch holding gravity: f_n = m g / (2 mu) per finger (edge along gravity)
    mass, mu = 0.2, 0.5
    sol = solve_contact_forces(_pinch(mu, 0.03), [0, 0, -mass * g0, 0, 0, 0])
    fn_ref = mass * g0 / (2 * mu)
    out.append(
        _case(
            "grasp.qp_point_pinch_gravity",
            {"mass_kg": mass, "mu": mu},
            {"normal_forces_N": sol.normal_forces.tolist(), "residual": sol.residual},
            {"normal_forces_N": [fn_ref, fn_ref]},
            {
                "normal_force_abs_N": float(np.max(np.abs(sol.normal_forces - fn_ref))),
                "residual": sol.residual,
            },
            {"normal_force_abs_N": 1e-6, "residual": 1e-6},
        )
    )

    # 6. min-norm QP against an independent solve of the same pyramid formulation
    cs = _four_finger()
    wr = np.array([0.3, -0.2, -2.0, 0.01, 0.0, -0.004])
    sol = solve_contact_forces(cs, wr)
    f_ref, ref_name = _reference_min_norm(cs, wr)
    rel = float(np.max(np.abs(sol.forces - f_ref)) / np.max(np.abs(f_ref)))
    out.append(
        _case(
            "grasp.qp_min_norm_vs_reference",
            {"n_contacts": 4, "n_edges": 8, "wrench": wr.tolist(), "reference": ref_name},
            {"forces_N": sol.forces.tolist(), "residual": sol.residual},
            {"forces_N": f_ref.tolist()},
            {"forces_rel": rel, "residual": sol.residual},
            {"forces_rel": 1e-4, "residual": 1e-6},
        )
    )

    # 7. task measure: required grip of a soft pinch vs COG offset, max(mg/mu, c mg/gamma)
    mu, patch, mass, offset = 0.5, 4e-3, 0.1, 0.01
    cs = _pinch(mu, 0.03, soft=True, patch=patch)
    tq = task_quality(cs, gravity_task(mass, cog_offset=[0, offset, 0]), torque_scale=0.03)
    gamma = torsion_coefficient(mu, patch)
    ref_f = max(mass * g0 / mu, offset * mass * g0 / gamma)
    out.append(
        _case(
            "grasp.task_alpha_cog_offset",
            {"mass_kg": mass, "cog_offset_m": offset, "mu": mu, "patch_radius_m": patch},
            {"required_normal_force_N": tq.required_normal_force},
            {"required_normal_force_N": ref_f},
            {"required_rel": _rel(tq.required_normal_force, ref_f)},
            {"required_rel": 1e-9},
        )
    )

    # 8. max-margin QP: its smallest facet margin equals the LP optimum (HiGHS)
    cs = _four_finger()
    budget = 12.0
    sol = solve_contact_forces(cs, wr, objective="max_margin", grip_budget=budget)
    lp_margin = max_margin_lp(cs, wr, budget)
    out.append(
        _case(
            "grasp.qp_max_margin_vs_lp",
            {"n_contacts": 4, "grip_budget_N": budget, "wrench": wr.tolist()},
            {"min_margin_N": sol.min_margin, "sum_normal_N": float(sol.normal_forces.sum())},
            {"min_margin_N": lp_margin},
            {"margin_rel": _rel(sol.min_margin, lp_margin)},
            {"margin_rel": 1e-6},
        )
    )

    # 9. beyond friction: infeasible with a reason naming the contact
    sol = solve_contact_forces(_pinch(0.5, 0.03), [0, 0, -0.3 * g0, 0, 0, 0], f_max=2.0)
    out.append(
        _case(
            "grasp.qp_infeasible_beyond_friction",
            {"mass_kg": 0.3, "mu": 0.5, "f_max_N": 2.0},
            {"status": sol.status, "reason": sol.reason, "binding": list(sol.binding)},
            {"status": "infeasible", "binding_contains": ["friction[0]", "friction[1]"]},
            {},
            {},
            passed=sol.status == "infeasible"
            and {"friction[0]", "friction[1]"} <= set(sol.binding)
            and bool(np.all(np.isnan(sol.forces))),
        )
    )
    return out
