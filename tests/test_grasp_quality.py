"""Force closure, Ferrari-Canny epsilon and the grasp wrench space volume."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tactile_grasp.contact.friction import torsion_coefficient
from tactile_grasp.exceptions import (
    ConfigurationError,
    InputError,
    NegativeValueError,
    OutOfRangeError,
)
from tactile_grasp.grasp import (
    Contact,
    contact_wrench,
    ferrari_canny,
    force_closure,
    grasp_matrix,
    grasp_quality,
    gravity_task,
    is_force_closure,
    primitive_wrenches,
    task_quality,
    wrench_space_volume,
)
from tactile_grasp.validation.grasp import brute_force_epsilon

R = 0.04  # [m] object radius


def pinch(mu=0.5, model="point", patch=0.004, axis=(1.0, 0.0, 0.0), r=R):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    if model == "soft":
        return [
            Contact.soft_from_patch(r * a, -a, mu, patch),
            Contact.soft_from_patch(-r * a, a, mu, patch),
        ]
    return [Contact(r * a, -a, mu), Contact(-r * a, a, mu)]


def disc(mu, beta, angles_deg=(10.0, 130.0, 250.0), planar=False):
    """Three contacts at 120 deg on a disc, normals tilted by beta [rad] from radial."""
    out = []
    for a in np.deg2rad(angles_deg):
        p = R * np.array([math.cos(a), math.sin(a), 0.0])
        n = -np.array([math.cos(a + beta), math.sin(a + beta), 0.0])
        out.append(Contact(p[:2], n[:2], mu) if planar else Contact(p, n, mu))
    return out


# ------------------------------------------------------------------ grasp matrix


def test_grasp_matrix_maps_forces_to_the_wrench(rng):
    cs = [
        Contact([0.01, 0.02, -0.03], [0.0, 0.0, 1.0], 0.4),
        Contact.soft_from_patch([-0.02, 0.01, 0.03], [0.0, 0.6, -0.8], 0.5, 3e-3),
    ]
    g = grasp_matrix(cs)
    assert g.shape == (6, 7)
    f = rng.standard_normal((2, 3))
    tau = np.array([0.0, 0.013])
    x = np.concatenate([f[0], f[1], [tau[1]]])
    w = contact_wrench(cs, f, tau)
    np.testing.assert_allclose(g @ x, w, atol=1e-15)
    np.testing.assert_allclose(w[:3], f.sum(axis=0))
    expected = np.cross(cs[0].position, f[0]) + np.cross(cs[1].position, f[1])
    np.testing.assert_allclose(w[3:], expected + tau[1] * cs[1].normal, atol=1e-15)


def test_planar_grasp_matrix():
    cs = [Contact([0.02, 0.01], [-1.0, 0.0], 0.3)]
    np.testing.assert_allclose(grasp_matrix(cs), [[1, 0], [0, 1], [-0.01, 0.02]])


# ------------------------------------------------------------------ closure


def test_antipodal_soft_pinch_is_in_force_closure():
    res = force_closure(pinch(model="soft"))
    assert res.in_force_closure and res.rank == 6 and res.interior_margin > 0


def test_two_point_contacts_are_never_in_force_closure(rng):
    # antipodal, large friction: cannot resist torsion about the pinch axis
    res = force_closure(pinch(mu=2.0))
    assert not res.in_force_closure and res.rank == 5
    # and any two point contacts, anywhere (seeded random)
    for _ in range(20):
        n = rng.standard_normal((2, 3))
        n /= np.linalg.norm(n, axis=1)[:, None]
        cs = [Contact(0.05 * rng.standard_normal(3), n[i], rng.uniform(0.2, 3.0)) for i in range(2)]
        assert not is_force_closure(cs)
        assert ferrari_canny(cs) == 0.0


@pytest.mark.parametrize(
    "planar, n_edges, factor",
    [(True, 8, 1.0), (False, 8, 1.0), (False, 5, 1 / math.cos(math.pi / 5)), (False, 3, 2.0)],
)
def test_disc_closure_threshold_matches_analytic(planar, n_edges, factor):
    # Normals tilted by beta: a normal force has torque -R sin(beta) f_n about z; the
    # opposite torque needs a tangential force beyond tan(beta) f_n, so closure needs
    # mu > tan(beta) (exact cone, or an even pyramid with an edge along the tangent);
    # an odd pyramid reaches only mu cos(pi/m) along -t1, so mu > tan(beta)/cos(pi/m).
    beta = 0.3
    mu_star = math.tan(beta) * factor
    assert not is_force_closure(disc(mu_star * 0.999, beta, planar=planar), n_edges)
    assert is_force_closure(disc(mu_star * 1.001, beta, planar=planar), n_edges)
    assert ferrari_canny(disc(mu_star * 0.999, beta, planar=planar), n_edges, R) == 0.0
    assert ferrari_canny(disc(mu_star * 1.001, beta, planar=planar), n_edges, R) > 0.0


def test_radial_disc_grasp_closes_for_any_friction():
    assert is_force_closure(disc(1e-3, 0.0))


# ------------------------------------------------------------------ epsilon


def test_planar_antipodal_epsilon_and_volume_are_analytic():
    # primitives (-1, +-mu, +-c), (1, +-mu, -+c) with c = R mu / s: a tetrahedron in the
    # box [+-1] x [+-mu] x [+-c]; faces x + y/mu + z/c = 1 -> eps = 1/sqrt(1+mu^-2+c^-2),
    # volume = box / 3 = 8 mu c / 3.
    mu, s = 0.5, 0.02
    cs = [Contact([R, 0.0], [-1.0, 0.0], mu), Contact([-R, 0.0], [1.0, 0.0], mu)]
    c = R * mu / s
    q = grasp_quality(cs, torque_scale=s)
    assert q.epsilon == pytest.approx(1.0 / math.sqrt(1 + mu**-2 + c**-2), rel=1e-12)
    assert q.volume == pytest.approx(8 * mu * c / 3, rel=1e-12)
    assert q.in_force_closure and not q.degenerate


def test_soft_pinch_epsilon_is_torsion_limited():
    # every primitive has |torque about the pinch axis| = gamma / s exactly, so the hull
    # is cut by the slab |m_x| <= gamma/s; a small patch makes that the nearest facet.
    mu, patch, s = 0.5, 2e-3, R
    q = grasp_quality(pinch(mu, "soft", patch), torque_scale=s, soft_primitives="normal_bound")
    gamma = torsion_coefficient(mu, patch)
    assert q.epsilon == pytest.approx(gamma / s, rel=1e-12)
    np.testing.assert_allclose(np.abs(q.weakest_direction), [0, 0, 0, 1, 0, 0], atol=1e-9)


def test_soft_pinch_pure_torque_epsilon_is_the_bipyramid_inradius():
    # issue 3's soft primitives: the point primitives (all with m_x = 0 for a pinch along
    # x) plus [0; +-gamma n / s]. The hull is a bipyramid over the 5-D point hull with
    # apexes at +-h = +-gamma/s on the m_x axis, so each facet's distance obeys
    # 1/eps^2 = 1/r^2 + 1/h^2, with r the 5-D inradius of the point hull (computed here
    # independently by qhull in the 5 coordinates without m_x).
    from scipy.spatial import ConvexHull

    mu, patch, s = 0.5, 2e-3, R
    gamma = torsion_coefficient(mu, patch)
    pts = primitive_wrenches(pinch(mu), 8, s)
    assert np.abs(pts[:, 3]).max() < 1e-15
    base = np.vstack([np.zeros(5), np.delete(pts, 3, axis=1)])
    r5 = float(np.min(-ConvexHull(base).equations[:, -1]))
    h = gamma / s
    expected = 1.0 / math.sqrt(1.0 / r5**2 + 1.0 / h**2)
    q = grasp_quality(pinch(mu, "soft", patch), torque_scale=s)  # default: pure_torque
    assert q.epsilon == pytest.approx(expected, rel=1e-9)
    assert q.epsilon < min(r5, h)


def test_epsilon_matches_brute_force_facet_enumeration():
    cs = disc(0.6, 0.1) + [Contact([0.0, 0.0, 0.02], [0.0, 0.0, -1.0], 0.4)]
    w = primitive_wrenches(cs, 4, R)
    assert w.shape == (16, 6)
    ref = brute_force_epsilon(w)
    assert ferrari_canny(cs, 4, R) == pytest.approx(ref, rel=1e-9)


def test_epsilon_invariant_to_rigid_motion(rng):
    cs = disc(0.5, 0.1)
    # rotations about z turn the tangent basis with the grasp: exact invariance
    for angle in rng.uniform(-np.pi, np.pi, 3):
        rz = Rotation.from_rotvec([0.0, 0.0, angle]).as_matrix()
        moved = [c.moved(rz) for c in cs]
        assert ferrari_canny(moved, 8, R) == pytest.approx(ferrari_canny(cs, 8, R), rel=1e-9)
        assert wrench_space_volume(moved, 8, R) == pytest.approx(
            wrench_space_volume(cs, 8, R), rel=1e-9
        )
    # general rotations: only the pyramids' orientation in the tangent plane changes; each
    # pyramid lies between the cones of mu cos(pi/m) and mu, so the spread shrinks like
    # 1 - cos(pi/m) (0.86 % for 24 edges)
    m = 24
    e0 = ferrari_canny(cs, m, R)
    for seed in range(3):
        rot = Rotation.random(random_state=seed).as_matrix()
        e = ferrari_canny([c.moved(rot) for c in cs], m, R)
        assert e == pytest.approx(e0, rel=1 - math.cos(math.pi / m))


def test_epsilon_grows_monotonically_with_mu():
    mus = [0.32, 0.4, 0.5, 0.7, 1.0, 1.5]
    eps = [ferrari_canny(disc(mu, 0.3), 8, R) for mu in mus]
    assert eps[0] > 0.0
    assert all(b > a for a, b in zip(eps, eps[1:]))


def test_epsilon_zero_out_of_closure_and_degenerate_hulls():
    q = grasp_quality(pinch(mu=1.0))  # two point contacts: 5-D hull
    assert q.epsilon == 0.0 and q.volume == 0.0 and q.degenerate
    assert q.weakest_direction is None
    single = [Contact([0.0, 0.0, -R], [0.0, 0.0, 1.0], 0.5)]
    assert grasp_quality(single).degenerate
    q = grasp_quality(disc(0.2, 0.3))  # full-dimensional but out of closure
    assert q.epsilon == 0.0 and not q.in_force_closure and q.volume > 0.0


def test_pure_torque_soft_primitives_lie_inside_the_normal_bound_hull():
    # antipodal pinch: [0; +-gamma n] = half of one contact's [e; p x e + gamma n] plus half
    # of the opposite one, so the pure-torque hull is contained in the normal-bound hull
    cs = pinch(0.5, "soft", 3e-3)
    a = grasp_quality(cs, torque_scale=R, soft_primitives="normal_bound")
    b = grasp_quality(cs, torque_scale=R)  # the default is the pure-torque set
    assert b.in_force_closure and a.in_force_closure
    assert a.volume > b.volume


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize(
    "make, error",
    [
        (lambda: Contact([0, 0, np.nan], [0, 0, 1], 0.5), InputError),
        (lambda: Contact([0, 0, 0], [0, 0, 1.1], 0.5), InputError),
        (lambda: Contact([0, 0, 0], [0, 0, 1], 0.0), NegativeValueError),
        (lambda: Contact([0, 0, 0], [0, 0, 1], -1.0), NegativeValueError),
        (lambda: Contact([0, 0], [0, 0, 1], 0.5), InputError),
        (lambda: Contact([0, 0, 0, 0], [0, 0, 0, 1], 0.5), InputError),
        (lambda: Contact([0, 0, 0], [0, 0, 1], 0.5, "soft"), InputError),
        (lambda: Contact([0, 0, 0], [0, 0, 1], 0.5, "point", 1e-3), InputError),
        (lambda: Contact([0, 0], [0, 1], 0.5, "soft", 1e-3), InputError),
        (lambda: Contact([0, 0, 0], [0, 0, 1], 0.5, "sticky"), InputError),
        (lambda: ferrari_canny(disc(0.5, 0.0), n_edges=2), InputError),
        (lambda: ferrari_canny(disc(0.5, 0.0), torque_scale=0.0), NegativeValueError),
        (lambda: is_force_closure([]), InputError),
        (lambda: is_force_closure([1, 2]), InputError),
        (
            lambda: is_force_closure(disc(0.5, 0.0) + disc(0.5, 0.0, planar=True)),
            ConfigurationError,
        ),
    ],
)
def test_bad_input_raises_clear_errors(make, error):
    with pytest.raises(error):
        make()


def test_closure_lp_and_epsilon_agree_on_random_grasps(rng):
    # the LP test and the qhull epsilon are independent computations of one property
    n_closed = 0
    for _ in range(25):
        k = int(rng.integers(2, 5))
        d = rng.standard_normal((k, 3))
        d /= np.linalg.norm(d, axis=1)[:, None]
        tilt = rng.normal(0.0, 0.3, (k, 3))
        n = -(d + tilt)
        n /= np.linalg.norm(n, axis=1)[:, None]
        cs = [Contact(R * d[i], n[i], rng.uniform(0.2, 1.0)) for i in range(k)]
        closed = is_force_closure(cs, 6)
        n_closed += closed
        assert closed == (ferrari_canny(cs, 6, R) > 0.0)
    assert 0 < n_closed < 25


# ------------------------------------------------------------------ soft closure


def _three_soft_contacts():
    # three soft contacts (mu 0.4, 5 mm patches) that the pure-torque primitives call
    # closed: a wrench the admissible forces cannot balance exists (fresh-review case)
    p = [
        [0.01271973, -0.02711859, -0.00167054],
        [-0.01795806, 0.02378057, -0.00346301],
        [-0.0106072, -0.01834224, 0.02123793],
    ]
    n = np.array(
        [
            [-0.81180432, 0.38106541, 0.44245101],
            [0.93383506, -0.18339288, 0.30711421],
            [0.39658085, 0.35557944, -0.84633734],
        ]
    )
    n /= np.linalg.norm(n, axis=1)[:, None]
    return [Contact.soft_from_patch(pi, ni, 0.4, 0.005) for pi, ni in zip(p, n)]


def test_soft_closure_needs_normal_force_for_torsion():
    from scipy.spatial import ConvexHull

    from tactile_grasp.grasp import solve_contact_forces

    cs = _three_soft_contacts()
    assert not force_closure(cs).in_force_closure  # default: the admissible forces
    assert not is_force_closure(cs)
    assert force_closure(cs, soft_primitives="pure_torque").in_force_closure
    assert ferrari_canny(cs, torque_scale=1.0, soft_primitives="normal_bound") == 0.0
    # the hull facet of the admissible primitives nearest the origin: no admissible
    # forces push against its normal (the force QP agrees with the closure test)
    w = primitive_wrenches(cs, 8, 1.0, "normal_bound")
    eq = ConvexHull(w).equations  # a . x + b <= 0 inside; b >= 0: origin not inside
    a = eq[int(np.argmax(eq[:, -1])), :-1]
    assert eq[:, -1].max() >= -1e-12
    sol = solve_contact_forces(cs, -a)
    assert sol.status == "infeasible"
    # an antipodal soft pinch: both primitive sets agree
    pinch_cs = pinch(0.5, "soft", 3e-3)
    assert is_force_closure(pinch_cs) and is_force_closure(pinch_cs, soft_primitives="pure_torque")
    # grasp_quality's pure-torque epsilon is positive, yet its in_force_closure is the
    # admissible forces' answer (it said True before, with the epsilon)
    q = grasp_quality(cs, torque_scale=0.02)
    assert q.epsilon > 0.0 and not q.in_force_closure
    assert grasp_quality(pinch_cs, torque_scale=0.02).in_force_closure


def test_grasp_quality_closure_agrees_with_force_closure_on_random_soft_grasps():
    rng = np.random.default_rng(3)
    differ_eps = 0
    for _ in range(150):
        k = int(rng.integers(2, 4))
        pts = rng.normal(size=(k, 3)) * 0.015
        nrm = -pts / np.linalg.norm(pts, axis=1, keepdims=True) + 0.3 * rng.normal(size=(k, 3))
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
        cs = [Contact.soft_from_patch(p, n, 0.4, 0.005) for p, n in zip(pts, nrm)]
        q = grasp_quality(cs, torque_scale=0.02)
        assert q.in_force_closure == force_closure(cs).in_force_closure
        differ_eps += (q.epsilon > 0.0) != q.in_force_closure
    assert differ_eps > 0  # the pure-torque epsilon alone would have disagreed


def test_contact_wrench_refuses_torsion_on_a_point_contact():
    cs = [
        Contact([0.0, 0.0, -R], [0.0, 0.0, 1.0], 0.5),
        Contact([0.0, 0.0, R], [0.0, 0.0, -1.0], 0.5),
    ]
    with pytest.raises(InputError, match=r"torsions\[0\]"):
        contact_wrench(cs, np.zeros((2, 3)), [0.7, 0.0])
    np.testing.assert_allclose(contact_wrench(cs, np.zeros((2, 3)), [0.0, 0.0]), 0.0)


@pytest.mark.parametrize(
    "call",
    [
        lambda cs, s: ferrari_canny(cs, torque_scale=s),
        lambda cs, s: grasp_quality(cs, torque_scale=s),
        lambda cs, s: wrench_space_volume(cs, torque_scale=s),
        lambda cs, s: primitive_wrenches(cs, torque_scale=s),
        lambda cs, s: task_quality(cs, gravity_task(0.1), torque_scale=s),
    ],
)
def test_torque_scale_in_mm_is_refused(call):
    """The planar antipodal pinch's epsilon 1/sqrt(1 + mu^-2 + (R mu / s)^-2) is 0.436
    at s = 20 mm; s = 20 (mm typed as m) gave 0.0447 without a word. A torque scale
    above 1 m (the hand-held object bound, as the planner's) is refused, naming it."""
    mu, s = 0.5, 0.02
    planar = [Contact([R, 0.0], [-1.0, 0.0], mu), Contact([-R, 0.0], [1.0, 0.0], mu)]
    eps = ferrari_canny(planar, torque_scale=s)
    assert eps == pytest.approx(1.0 / math.sqrt(1 + mu**-2 + (R * mu / s) ** -2), rel=1e-12)
    assert ferrari_canny(planar, torque_scale=1.0) > 0.0  # the default, 1 m, stays valid
    with pytest.raises(OutOfRangeError, match=r"torque_scale=20: .*at most 1 m.*in mm"):
        call(pinch(mu, "soft"), 20)
