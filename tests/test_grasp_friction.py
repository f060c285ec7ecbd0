"""Friction cones, tangent basis and the soft-finger torsion coefficient."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from tactile_grasp.contact.friction import (
    check_mu,
    cone_margin,
    in_friction_cone,
    in_friction_pyramid,
    planar_tangent,
    pyramid_edges,
    pyramid_facets,
    pyramid_margin,
    tangent_basis,
    torsion_coefficient,
)
from tactile_grasp.exceptions import InputError, NegativeValueError, NonFiniteError, ShapeError


def _random_normals(rng, k):
    v = rng.standard_normal((k, 3))
    return v / np.linalg.norm(v, axis=1)[:, None]


def test_tangent_basis_rule_on_axes():
    # n = z: |n.x| = |n.y| = 0, the first (x) wins -> t1 = unit(x cross z) = -y
    t1, t2 = tangent_basis([0.0, 0.0, 1.0])
    np.testing.assert_allclose(t1, [0.0, -1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(t2, [1.0, 0.0, 0.0], atol=1e-15)
    # n = -x: y wins -> t1 = y cross (-x) = z, t2 = (-x) cross z = y
    t1, t2 = tangent_basis([-1.0, 0.0, 0.0])
    np.testing.assert_allclose(t1, [0.0, 0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(t2, [0.0, 1.0, 0.0], atol=1e-15)


def test_tangent_basis_is_right_handed_orthonormal(rng):
    for n in _random_normals(rng, 50):
        t1, t2 = tangent_basis(n)
        frame = np.stack([t1, t2, n], axis=1)
        np.testing.assert_allclose(frame.T @ frame, np.eye(3), atol=1e-12)
        assert np.linalg.det(frame) == pytest.approx(1.0, abs=1e-12)
        e = np.eye(3)[np.argmin(np.abs(n))]
        # t1 is perpendicular to the chosen axis e
        assert abs(t1 @ e) < 1e-12


def test_edges_lie_on_the_exact_cone_and_facets_contain_edges(rng):
    for n in _random_normals(rng, 10):
        mu, m = rng.uniform(0.1, 1.5), int(rng.integers(3, 17))
        e = pyramid_edges(n, mu, m)
        assert e.shape == (m, 3)
        np.testing.assert_allclose(e @ n, 1.0, atol=1e-12)
        np.testing.assert_allclose(cone_margin(e, n, mu), 0.0, atol=1e-12)
        a = pyramid_facets(n, mu, m)
        # facet k passes through edges k and k+1, and the other edges are inside
        for k in range(m):
            assert a[k] @ e[k] == pytest.approx(0.0, abs=1e-12)
            assert a[k] @ e[(k + 1) % m] == pytest.approx(0.0, abs=1e-12)
            assert np.all(e @ a[k] >= -1e-12)


def test_pyramid_lies_inside_the_exact_cone(rng):
    n = _random_normals(rng, 1)[0]
    mu, m = 0.6, 6
    e = pyramid_edges(n, mu, m)
    # random nonnegative combinations of edges are inside the pyramid and the cone
    lam = rng.uniform(0.0, 1.0, (2000, m))
    f = lam @ e
    assert np.all(in_friction_pyramid(f, n, mu, m, tol=1e-12))
    assert np.all(in_friction_cone(f, n, mu, tol=1e-12))
    # and the cone is strictly larger: its rim between two edges is outside the pyramid
    t1, t2 = tangent_basis(n)
    th = math.pi / m
    rim = n + mu * (math.cos(th) * t1 + math.sin(th) * t2)
    assert in_friction_cone(rim, n, mu)
    assert pyramid_margin(rim, n, mu, m) == pytest.approx(mu * (math.cos(th) - 1.0), rel=1e-12)
    assert not in_friction_pyramid(rim, n, mu, m)


def test_cone_margin_value():
    n = [0.0, 0.0, 1.0]
    assert cone_margin([0.3, 0.4, 2.0], n, 0.5) == pytest.approx(0.5 * 2.0 - 0.5)
    assert not in_friction_cone([0.3, 0.4, 0.9], n, 0.5)


def test_planar_cone_is_exact():
    n = np.array([0.6, 0.8])
    t = planar_tangent(n)
    np.testing.assert_allclose(t, [-0.8, 0.6])
    e = pyramid_edges(n, 0.3)
    np.testing.assert_allclose(e, [n + 0.3 * t, n - 0.3 * t])
    assert pyramid_margin(e[0], n, 0.3) == pytest.approx(0.0, abs=1e-15)
    assert pyramid_margin(2.0 * n, n, 0.3) == pytest.approx(0.6)


def test_torsion_coefficient_matches_hertz_integral():
    # gamma = int mu p(r) r dA / int p dA for p ~ sqrt(1 - r^2/a^2), by quadrature
    mu, a = 0.7, 4e-3

    # substitute r = a sin(phi): p = cos(phi), dr = a cos(phi) dphi (smooth integrands)
    def ring(phi, power):
        r = a * math.sin(phi)
        return math.cos(phi) * 2 * math.pi * r**power * a * math.cos(phi)

    moment = mu * quad(ring, 0, math.pi / 2, args=(2,), epsabs=0, epsrel=1e-13)[0]
    force = quad(ring, 0, math.pi / 2, args=(1,), epsabs=0, epsrel=1e-13)[0]
    assert torsion_coefficient(mu, a) == pytest.approx(moment / force, rel=1e-9)
    assert torsion_coefficient(mu, a) == pytest.approx(3 * math.pi / 16 * mu * a, rel=1e-15)


@pytest.mark.parametrize(
    "call, error",
    [
        (lambda: pyramid_edges([0, 0, 1], 0.0), NegativeValueError),
        (lambda: pyramid_edges([0, 0, 1], -0.2), NegativeValueError),
        (lambda: pyramid_edges([0, 0, 1], 0.5, 2), InputError),
        (lambda: pyramid_edges([0, 0, 1], 0.5, 4.0), InputError),
        (lambda: pyramid_edges([0, 0, 2], 0.5), InputError),
        (lambda: pyramid_edges([0, np.nan, 1], 0.5), NonFiniteError),
        (lambda: pyramid_edges([[0, 0, 1]], 0.5), ShapeError),
        (lambda: tangent_basis([0.0, 1.0]), ShapeError),
        (lambda: torsion_coefficient(0.5, -1e-3), NegativeValueError),
        (lambda: cone_margin([1.0, 2.0], [0, 0, 1], 0.5), ShapeError),
    ],
)
def test_bad_input_raises(call, error):
    with pytest.raises(error) as info:
        call()
    assert "expected" in str(info.value)


def test_pyramid_facet_margin_falls_when_pushing_along_its_direction():
    # a_k . f is the tangential force still available along +(cos ph_k t1 + sin ph_k t2)
    n = np.array([0.0, 0.0, 1.0])
    m, mu = 8, 0.5
    a = pyramid_facets(n, mu, m)
    t1, t2 = tangent_basis(n)
    ph = 2.0 * np.pi * np.arange(m) / m + np.pi / m
    f0 = n.copy()
    for k in range(m):
        u = np.cos(ph[k]) * t1 + np.sin(ph[k]) * t2
        base = a[k] @ f0
        assert base == pytest.approx(mu * np.cos(np.pi / m))
        assert a[k] @ (f0 + 0.1 * u) == pytest.approx(base - 0.1)
        assert a[k] @ (f0 - 0.1 * u) == pytest.approx(base + 0.1)


def test_mu_refuses_a_bool():
    with pytest.raises(InputError, match="mu"):
        check_mu(True)
    assert check_mu(0.5) == 0.5


def test_mu_refuses_a_percentage_at_every_entry():
    """``Contact(mu=50)`` built a 50-fold cone (tasks refused it, the contact layer
    did not): every check of the layer now refuses it, 5 is taken."""
    from tactile_grasp.exceptions import OutOfRangeError
    from tactile_grasp.grasp import Contact

    assert check_mu(5.0) == 5.0
    for bad in (5.01, 50.0):
        with pytest.raises(
            OutOfRangeError, match=rf"mu={bad}: expected a friction coefficient up to 5.*percentage"
        ):
            check_mu(bad)
    with pytest.raises(OutOfRangeError, match="mu=50"):
        Contact(np.zeros(3), np.array([0.0, 0.0, 1.0]), 50.0)
    c = Contact(np.zeros(3), np.array([0.0, 0.0, 1.0]), 1.5)
    assert c.mu == 1.5


def test_planar_facets_are_the_exact_cone(rng):
    # in 2-D the "pyramid" is the cone: each facet is orthogonal to its edge, and the
    # facet margin equals the cone margin mu f_n - |f_t| for any force
    n = np.array([0.6, 0.8])
    mu = 0.3
    e = pyramid_edges(n, mu)
    a = pyramid_facets(n, mu)
    np.testing.assert_allclose(np.sort(np.abs(a @ e.T), axis=1)[:, 0], 0.0, atol=1e-15)
    f = rng.standard_normal((50, 2))
    np.testing.assert_allclose(pyramid_margin(f, n, mu), cone_margin(f, n, mu), atol=1e-14)
