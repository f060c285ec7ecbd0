"""The contact-force QP: balance, cones, bounds, references, infeasibility, warm starts."""

import math

import numpy as np
import pytest

from tactile_grasp.contact.friction import pyramid_edges, pyramid_facets, torsion_coefficient
from tactile_grasp.exceptions import (
    ConfigurationError,
    InfeasibleError,
    InputError,
    NegativeValueError,
    NonFiniteError,
    ShapeError,
    UnknownNameError,
)
from tactile_grasp.grasp import (
    Contact,
    ContactForceQP,
    build_contact_force_problem,
    contact_wrench,
    grasp_matrix,
    solve_contact_forces,
)

cp = pytest.importorskip("cvxpy")

R = 0.03  # [m]
G0 = 9.81  # [m/s^2]


def pinch(mu=0.5, soft=False, patch=4e-3):
    if soft:
        return [
            Contact.soft_from_patch([R, 0, 0], [-1, 0, 0], mu, patch),
            Contact.soft_from_patch([-R, 0, 0], [1, 0, 0], mu, patch),
        ]
    return [Contact([R, 0, 0], [-1, 0, 0], mu), Contact([-R, 0, 0], [1, 0, 0], mu)]


def random_grasp(rng, n=4, soft_every=2):
    """Contacts on a sphere of radius R, normals towards the centre (seeded)."""
    d = rng.standard_normal((n, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    out = []
    for i in range(n):
        mu = rng.uniform(0.3, 1.0)
        if soft_every and i % soft_every == 1:
            out.append(Contact.soft_from_patch(R * d[i], -d[i], mu, 3e-3))
        else:
            out.append(Contact(R * d[i], -d[i], mu))
    return out


def feasible_wrench(rng, cs, scale=2.0):
    """An external wrench that admissible forces balance: -G x for x inside the cones."""
    forces, torsions = [], []
    for c in cs:
        lam = rng.uniform(0.0, 1.0, 8)
        f = scale * lam @ (pyramid_edges(c.normal, c.mu, 8)) / 8
        forces.append(f)
        fn = f @ c.normal
        torsions.append(rng.uniform(-1, 1) * c.torsion_coefficient * fn if c.is_soft else 0.0)
    return -contact_wrench(cs, np.array(forces), np.array(torsions))


def four_finger(mu=0.6):
    dirs = np.array([[1, 0, 0.2], [-1, 0, 0.2], [0, 1, -0.3], [0, -1, -0.3]], float)
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    return [Contact(R * d, -d, mu) for d in dirs]


def check_solution(cs, w, sol, f_min=0.0, f_max=math.inf, n_edges=8, tol=1e-6):
    assert sol.status == "optimal", sol.reason
    np.testing.assert_allclose(
        contact_wrench(cs, sol.forces, sol.torsions), -np.asarray(w), atol=tol
    )
    for c, f, m in zip(cs, sol.forces, sol.torsions):
        fn = f @ c.normal
        assert np.all(pyramid_facets(c.normal, c.mu, n_edges) @ f >= -tol)
        assert f_min - tol <= fn <= f_max + tol
        if c.is_soft:
            assert abs(m) <= c.torsion_coefficient * fn + tol
        else:
            assert m == 0.0


def reference_min_norm(cs, w, f_min=0.0, f_max=math.inf, n_edges=8):
    """Independent cvxpy + Clarabel solve of the same pyramid formulation."""
    n = len(cs)
    f = cp.Variable((n, 3))
    m = cp.Variable(n)
    cons = []
    force = 0
    torque = 0
    cost = 0
    for i, c in enumerate(cs):
        fn = c.normal @ f[i]
        cons.append(pyramid_facets(c.normal, c.mu, n_edges) @ f[i] >= 0)
        cons.append(fn >= f_min)
        if np.isfinite(f_max):
            cons.append(fn <= f_max)
        p = c.position
        skew = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
        force = force + f[i]
        torque = torque + skew @ f[i] + m[i] * c.normal
        cost = cost + cp.sum_squares(f[i])
        if c.is_soft:
            g = c.torsion_coefficient
            cons += [m[i] <= g * fn, -m[i] <= g * fn]
            cost = cost + cp.square(m[i] / g)
        else:
            cons.append(m[i] == 0)
    w = np.asarray(w, float)
    cons += [force == -w[:3], torque == -w[3:]]
    cp.Problem(cp.Minimize(cost), cons).solve(solver=cp.CLARABEL)
    return f.value, m.value


# ------------------------------------------------------------------ analytic cases


def test_point_pinch_holds_gravity_with_the_analytic_grip():
    # n = -x: t1 = z, so a pyramid edge points along +z and the cone is exact there;
    # min-norm: each finger carries mg/2 by friction with f_n = mg / (2 mu)
    mass, mu = 0.2, 0.5
    w = [0, 0, -mass * G0, 0, 0, 0]
    sol = solve_contact_forces(pinch(mu), w)
    check_solution(pinch(mu), w, sol)
    half = mass * G0 / 2
    np.testing.assert_allclose(sol.forces, [[-half / mu, 0, half], [half / mu, 0, half]], atol=1e-8)
    np.testing.assert_allclose(sol.friction_margins, 0.0, atol=1e-8)


def test_planar_pinch_is_analytic():
    mu, wy = 0.4, -3.0
    cs = [Contact([R, 0], [-1, 0], mu), Contact([-R, 0], [1, 0], mu)]
    sol = solve_contact_forces(cs, [0.0, wy, 0.0])
    f = -wy / 2
    np.testing.assert_allclose(sol.forces, [[-f / mu, f], [f / mu, f]], atol=1e-8)
    np.testing.assert_allclose(sol.cone_margins, 0.0, atol=1e-8)


def test_soft_pinch_carries_axial_torque_by_torsion():
    # torque T about the pinch axis: nu_1 + nu_2 = T / gamma with |nu_i| <= f_n,i;
    # min sum f^2 + nu^2 splits it evenly: f_n = |nu| = T / (2 gamma), M_i = T / 2
    mu, patch, torque = 0.5, 4e-3, 0.02
    cs = pinch(mu, soft=True, patch=patch)
    gamma = torsion_coefficient(mu, patch)
    w = [0, 0, 0, torque, 0, 0]
    sol = solve_contact_forces(cs, w)
    check_solution(cs, w, sol)
    # the contacts supply -T about +x: M_i n_i = -T/2 x
    np.testing.assert_allclose(
        sol.torsions * np.array([-1, 1]), [-torque / 2, -torque / 2], atol=1e-9
    )
    np.testing.assert_allclose(sol.normal_forces, torque / (2 * gamma), rtol=1e-7)
    np.testing.assert_allclose(sol.torsion_margins, 0.0, atol=1e-9)


# ------------------------------------------------------------------ feasibility and reference


@pytest.mark.parametrize("seed", range(6))
def test_min_norm_matches_cvxpy_reference(seed):
    rng = np.random.default_rng(seed)
    cs = random_grasp(rng, n=4)
    w = feasible_wrench(rng, cs)
    f_min = 0.2 if seed % 2 else 0.0
    sol = solve_contact_forces(cs, w, f_min=f_min)
    check_solution(cs, w, sol, f_min=f_min)
    f_ref, m_ref = reference_min_norm(cs, w, f_min=f_min)
    scale = np.abs(f_ref).max()
    np.testing.assert_allclose(sol.forces, f_ref, atol=1e-4 * scale)
    np.testing.assert_allclose(sol.torsions, m_ref, atol=1e-4 * scale * R)


def test_other_qpsolvers_backends_agree():
    cs = four_finger()
    w = [0.3, -0.2, -2.0, 0.01, 0.0, -0.004]
    ref = solve_contact_forces(cs, w)
    for name in ("clarabel",):
        sol = solve_contact_forces(cs, w, solver=name)
        check_solution(cs, w, sol)
        np.testing.assert_allclose(sol.forces, ref.forces, atol=1e-6)


def test_max_margin_reaches_the_lp_optimum_within_budget():
    from tactile_grasp.validation.grasp import max_margin_lp

    cs = four_finger()
    w = np.array([0.3, -0.2, -2.0, 0.01, 0.0, -0.004])
    budget = 12.0
    sol = solve_contact_forces(cs, w, objective="max_margin", grip_budget=budget)
    check_solution(cs, w, sol)
    assert sol.normal_forces.sum() <= budget + 1e-6
    # LP: maximise s s.t. balance, a_ik . f_i >= s, sum f_n <= B (independent build)
    assert sol.min_margin == pytest.approx(max_margin_lp(cs, w, budget), rel=1e-6)
    # deeper inside the cones than the min-norm forces
    assert sol.min_margin > solve_contact_forces(cs, w).min_margin + 1.0


@pytest.mark.parametrize("seed", range(4))
def test_solutions_respect_cones_and_bounds(seed):
    rng = np.random.default_rng(100 + seed)
    cs = random_grasp(rng, n=5, soft_every=2)
    w = feasible_wrench(rng, cs)
    for objective in ("min_norm", "max_margin"):
        sol = solve_contact_forces(cs, w, f_min=0.0, f_max=40.0, objective=objective)
        check_solution(cs, w, sol, f_min=0.0, f_max=40.0)
        assert sol.max_violation <= 1e-6


# ------------------------------------------------------------------ infeasible


def test_wrench_beyond_friction_is_infeasible_with_reason():
    # one finger under the COG pushing up, asked for more shear than mu allows
    cs = [Contact([0, 0, 0], [0, 0, 1], 0.5)]
    sol = solve_contact_forces(cs, [1.0, 0, -1.0, 0, 0, 0])
    assert sol.status == "infeasible"
    assert "friction[0]" in sol.binding and "contact 0" in sol.reason
    assert np.all(np.isnan(sol.forces))
    with pytest.raises(InfeasibleError) as info:
        sol.raise_if_infeasible()
    assert "friction" in info.value.reason


def test_heavy_object_beyond_the_grip_limit_names_the_bound():
    # mg/2 = 1.47 N per finger needs f_n = 2.94 N at mu = 0.5, but f_max = 2 N
    sol = solve_contact_forces(pinch(0.5), [0, 0, -0.3 * G0, 0, 0, 0], f_max=2.0)
    assert sol.status == "infeasible"
    assert {"friction[0]", "friction[1]"} <= set(sol.binding)
    assert "f_max = 2 N" in sol.reason


def test_torsion_about_the_axis_of_two_point_contacts_is_infeasible():
    sol = solve_contact_forces(pinch(0.9), [0, 0, 0, 0.01, 0, 0])
    assert sol.status == "infeasible" and sol.binding == ("balance",)
    assert "rank 5 of 6" in sol.reason


def test_soft_torsion_limit_is_named():
    sol = solve_contact_forces(pinch(0.5, soft=True), [0, 0, -1.0, 0.05, 0, 0], f_max=5.0)
    assert sol.status == "infeasible"
    assert any(b.startswith("torsion[") for b in sol.binding)


# ------------------------------------------------------------------ warm workspace


@pytest.mark.parametrize("short", [3e-8, 1e-7])
@pytest.mark.parametrize("solver", ["osqp", "clarabel"])
def test_grip_limit_a_fraction_of_a_micronewton_short_is_solved(short, solver):
    """A pinch whose f_max is 3e-8 or 1e-7 N below the analytic m g / (2 mu): within the
    phase-1 tolerance (1e-7 N of total relaxation), so not infeasible, while the exact
    QP has no point; it raised SolverError ("... although the phase-1 LP finds it
    feasible"). The forces now meet every bound to the 1e-6 N accuracy."""
    m, mu = 0.1, 0.5
    need = m * G0 / (2 * mu)  # 0.981 N per finger
    w = np.array([0, 0, -m * G0, 0, 0, 0])
    sol = solve_contact_forces(pinch(mu), w, f_max=need - short, solver=solver)
    assert sol.ok, sol.reason
    assert sol.max_violation <= 1e-6
    np.testing.assert_allclose(sol.normal_forces, need, atol=1e-6)
    np.testing.assert_allclose(sol.forces[:, 2], m * G0 / 2, atol=1e-9)
    assert sol.residual <= 1e-9
    assert np.all(sol.normal_forces <= need - short + 1e-6)
    assert np.all(sol.friction_margins >= -1e-6)
    # 1e-6 N short is beyond the tolerance: infeasible, named
    far = solve_contact_forces(pinch(mu), w, f_max=need - 1e-6, solver=solver)
    assert far.status == "infeasible" and {"friction[0]", "friction[1]"} <= set(far.binding)


def test_warm_solves_match_cold_solves_and_follow_moving_contacts(rng):
    cs = four_finger()
    qp = ContactForceQP(cs, f_min=0.1, f_max=30.0)
    for k in range(10):
        w = np.array([0.2 * math.sin(k), 0.1, -2.0 + 0.1 * k, 0.005, -0.002 * k, 0.001])
        moved = [Contact(c.position + 1e-3 * k * np.array([0, 0, 1]), c.normal, c.mu) for c in cs]
        warm = qp.solve(w, contacts=moved)
        cold = solve_contact_forces(moved, w, f_min=0.1, f_max=30.0)
        assert warm.warm == (k > 0)
        check_solution(moved, w, warm, f_min=0.1, f_max=30.0)
        np.testing.assert_allclose(warm.forces, cold.forces, atol=1e-7)
    # bounds can change too
    qp.set_bounds(f_min=1.0)
    sol = qp.solve(w)
    check_solution(moved, w, sol, f_min=1.0, f_max=30.0)


def test_structure_change_needs_a_new_qp():
    qp = ContactForceQP(four_finger())
    qp.solve([0, 0, -1.0, 0, 0, 0])
    with pytest.raises(ConfigurationError):
        qp.update_contacts(four_finger()[:3])
    with pytest.raises(ConfigurationError):
        qp.update_contacts(pinch(soft=True) + pinch(soft=True))


def test_problem_is_inspectable():
    prob = build_contact_force_problem(four_finger(), [0, 0, -1.0, 0, 0, 0])
    # 12 force unknowns, 6 balance equalities, 4 x 8 facets + nothing else finite
    assert prob.P.shape == (12, 12) and prob.A.shape == (6, 12)
    assert prob.G.shape == (32 + 4, 12)


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize(
    "kwargs, error",
    [
        ({"wrench": [0, 0, -1.0]}, ShapeError),
        ({"wrench": [0, 0, np.nan, 0, 0, 0]}, NonFiniteError),
        ({"f_min": -1.0}, NegativeValueError),
        ({"f_min": np.nan}, InputError),
        ({"f_max": 0.0}, NegativeValueError),
        ({"f_min": 5.0, "f_max": 2.0}, InputError),
        ({"f_max": [1.0, 2.0]}, InputError),
        ({"objective": "max_volume"}, UnknownNameError),
        ({"solver": "gurobi_not_installed"}, UnknownNameError),
        ({"objective": "max_margin"}, InputError),  # no budget, no finite f_max
        ({"n_edges": 2}, InputError),
        ({"grip_budget": 10.0}, InputError),  # a budget needs objective="max_margin"
        ({"objective": "max_margin", "grip_budget": -1.0}, NegativeValueError),
    ],
)
def test_bad_input_raises(kwargs, error):
    args = {"contacts": four_finger(), "wrench": [0, 0, -1.0, 0, 0, 0], **kwargs}
    with pytest.raises(error):
        solve_contact_forces(**args)


def test_problem_rows_are_the_grasp_matrix_and_the_facets():
    cs = [
        Contact([0.01, -0.02, 0.03], [0.0, 0.6, -0.8], 0.7),
        Contact.soft_from_patch([-0.02, 0.01, -0.01], [0.0, 0.0, 1.0], 0.4, 3e-3),
    ]
    prob = build_contact_force_problem(cs, np.zeros(6))
    g = grasp_matrix(cs)
    g[:, 6] *= cs[1].torsion_coefficient  # the soft unknown is nu = M / gamma [N]
    np.testing.assert_allclose(prob.A.toarray(), g, atol=1e-15)
    # the first 8 inequality rows are -(facets of contact 0) <= 0
    np.testing.assert_allclose(
        prob.G.toarray()[:8, :3], -pyramid_facets(cs[0].normal, 0.7, 8), atol=1e-15
    )


def test_warm_solves_are_optimal_not_just_feasible():
    # a polished solution on a wrong active set can be feasible but sub-optimal; the
    # multiplier-sign certificate must reject it. Compare objective values with cvxpy.
    for seed in range(8):
        rng = np.random.default_rng(500 + seed)
        cs = random_grasp(rng, n=4)
        qp = ContactForceQP(cs, f_min=0.05)
        w = feasible_wrench(rng, cs)
        for _ in range(4):
            w = w + 0.3 * feasible_wrench(rng, cs)
            sol = qp.solve(w)
            check_solution(cs, w, sol, f_min=0.05)
            f_ref, m_ref = reference_min_norm(cs, w, f_min=0.05)
            gam = np.array([c.torsion_coefficient or 1.0 for c in cs])
            ref_obj = 0.5 * ((f_ref**2).sum() + ((m_ref / gam) ** 2).sum())
            assert sol.objective_value <= ref_obj * (1 + 1e-7) + 1e-12
            assert sol.objective_value == pytest.approx(ref_obj, rel=1e-6)


# ------------------------------------------------------------------ active-set reuse


def smooth_wrenches(n=60, seed=3):
    """A slowly moving gravity + disturbance wrench, as in a control loop."""
    rng = np.random.default_rng(seed)
    k = np.arange(n)
    tilt = 0.4 * np.sin(2 * math.pi * k / n)
    w = np.zeros((n, 6))
    w[:, 0] = 0.2 * G0 * np.sin(tilt)
    w[:, 2] = -0.2 * G0 * np.cos(tilt)
    w[:, :3] += 0.05 * rng.standard_normal((n, 3)).cumsum(axis=0) / math.sqrt(n)
    w[:, 3:] = 0.004 * np.sin(2 * math.pi * k[:, None] / n * np.array([1.0, 2.0, 3.0]))
    return w


@pytest.mark.parametrize("f_min", [0.0, 0.6])
def test_active_set_reuse_is_taken_and_matches_the_reference(f_min):
    cs = four_finger()
    qp = ContactForceQP(cs, f_min=f_min, f_max=30.0)
    plain = ContactForceQP(cs, f_min=f_min, f_max=30.0, active_set=False)
    used = 0
    for k, w in enumerate(smooth_wrenches()):
        sol = qp.solve(w)
        check_solution(cs, w, sol, f_min=f_min, f_max=30.0, tol=1e-9)
        used += sol.solver == "active-set"
        # both are exact KKT points (polished OSQP / the active-set solve)
        np.testing.assert_allclose(sol.forces, plain.solve(w).forces, atol=1e-9)
        if k % 6 == 0:  # cvxpy is slow: a sample of the steps
            f_ref, _ = reference_min_norm(cs, w, f_min=f_min, f_max=30.0)
            np.testing.assert_allclose(sol.forces, f_ref, rtol=1e-4, atol=1e-5)
            assert sol.objective_value <= 0.5 * (f_ref**2).sum() * (1 + 1e-9)
    # it must actually be used along a smooth trajectory (else the speed-up is fiction)
    assert used >= 50


def test_active_set_reuse_survives_jumps_bounds_and_infeasible_wrenches():
    # random jumps change the active set: the primal-dual steps or OSQP must still give
    # the optimum, equal to the OSQP-only path; an infeasible wrench in between must
    # not leave a stale set behind
    rng = np.random.default_rng(11)
    cs = random_grasp(rng, n=4)
    fast = ContactForceQP(cs, f_min=0.05)
    plain = ContactForceQP(cs, f_min=0.05, active_set=False)
    kinds = set()
    for k in range(30):
        w = feasible_wrench(rng, cs)
        if k == 12:
            w = np.array([0.0, 0.0, -1e3, 0.0, 0.0, 0.0])  # far beyond friction
        if k == 20:
            fast.set_bounds(f_min=0.5)
            plain.set_bounds(f_min=0.5)
        a, b = fast.solve(w), plain.solve(w)
        assert a.status == b.status
        kinds.add(a.solver)
        if a.ok:
            check_solution(cs, w, a, f_min=0.5 if k >= 20 else 0.05)
            np.testing.assert_allclose(a.forces, b.forces, atol=1e-6)
            assert a.objective_value <= b.objective_value + 1e-9
    assert "active-set" in kinds and "osqp" in kinds


def test_grip_budget_nan_is_refused():
    from tactile_grasp.grasp import ContactForceQP

    cs = [
        Contact([0.03, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.5),
        Contact([-0.03, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5),
    ]
    with pytest.raises(InputError, match="grip_budget"):
        ContactForceQP(cs, objective="min_norm", grip_budget=float("nan"))
    with pytest.raises(InputError, match="grip_budget"):
        ContactForceQP(cs, objective="max_margin", grip_budget=float("nan"), f_max=10.0)
    ContactForceQP(cs, objective="min_norm", grip_budget=float("inf"))  # "no budget"
    with pytest.raises(InputError, match="grip_budget='abc': expected None or a number"):
        ContactForceQP(cs, objective="min_norm", grip_budget="abc")
    with pytest.raises(InputError, match=r"None \(or inf\) unless"):
        ContactForceQP(cs, objective="min_norm", grip_budget=10.0)


def test_an_infeasible_solution_is_still_json():
    import json

    contacts = [Contact([0.03, 0.0], [-1.0, 0.0], 0.5), Contact([-0.03, 0.0], [1.0, 0.0], 0.5)]
    sol = solve_contact_forces(contacts, [0.0, -100.0, 0.0], f_max=1.0)
    assert sol.status != "optimal"
    d = json.loads(json.dumps(sol.as_dict(), allow_nan=False))  # NaN as null
    assert d["status"] == sol.status


def test_a_polished_point_that_is_not_stationary_is_not_certified():
    # a random 4-point grasp whose cold OSQP polish reported success on a point 1.8 mN
    # off stationarity (contact 2 held on a facet it does not need): the sign test
    # alone passed it. The strictly convex min-norm QP has one optimum (Clarabel's).
    pts = [
        ([0.008315381753811094, 0.02501114099443011, 0.017562805058227642],
         [-0.1020472465139624, -0.7949648943719534, -0.5980110167840619], 0.8876055417295847),
        ([-0.0034421112750705526, -0.027848368206044007, -0.012304769352128847],
         [0.26259683489004904, 0.964788739188622, 0.015019688430775315], 0.7988762397562572),
        ([-0.0070716649704911675, 0.03027936568046975, 0.0013946952181074618],
         [0.04157220032507652, -0.9479717134470091, -0.31562855172571663], 0.39063572365137045),
        ([-0.006117481244538237, 0.022904035995905684, -0.023850597050483997],
         [0.6676196840534081, -0.6560105622771057, 0.3520427525817045], 0.48070305441456584),
    ]  # fmt: skip
    w = np.array([-1.8204458063115478, 1.3208568293492986, 2.7561678398232456,
                  0.008303912076457117, 0.034357080502736184, -0.026335868350542878])  # fmt: skip
    cs = [Contact(np.array(p), np.array(n) / np.linalg.norm(n), mu) for p, n, mu in pts]
    ref = solve_contact_forces(cs, w, f_max=15.0, solver="clarabel")
    for sol in (
        solve_contact_forces(cs, w, f_max=15.0),
        ContactForceQP(cs, f_max=15.0, active_set=False).solve(w),
    ):
        assert sol.ok and sol.solver == "osqp"
        np.testing.assert_allclose(sol.forces, ref.forces, atol=1e-5)
        assert sol.friction_margins[2] == pytest.approx(1.114e-3, abs=1e-5)
        assert sol.objective_value <= ref.objective_value + 1e-9


def test_an_osqp_point_that_never_certifies_ends_on_the_independent_solver(monkeypatch):
    # the last refinement used to return ADMM's point whenever it was feasible; it must
    # pass the KKT test too, else the cold re-solve with Clarabel answers
    rng = np.random.default_rng(500)
    cs = random_grasp(rng, n=4)
    w = feasible_wrench(rng, cs)
    qp = ContactForceQP(cs, f_min=0.05, active_set=False)
    monkeypatch.setattr(ContactForceQP, "_stationary", lambda self, x, y: False)
    sol = qp.solve(w)
    assert sol.ok and sol.solver == "clarabel"
    check_solution(cs, w, sol, f_min=0.05)
    monkeypatch.undo()
    ref = ContactForceQP(cs, f_min=0.05, active_set=False).solve(w)
    assert ref.solver == "osqp"
    np.testing.assert_allclose(sol.forces, ref.forces, atol=1e-5)
