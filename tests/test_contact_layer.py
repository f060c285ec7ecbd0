"""Finite-thickness pad layer: compliance factor, kernel, thick and thin limits."""

import math

import numpy as np
import pytest
from scipy.integrate import dblquad
from scipy.linalg import expm

from tactile_grasp.contact import ElasticHalfSpace, hertz_sphere, solve_normal_contact
from tactile_grasp.contact.elastic import influence_kernel
from tactile_grasp.contact.layer import (
    layer_compliance_factor,
    layer_exponential_fit,
    rectangle_potential,
)
from tactile_grasp.exceptions import InputError, NegativeValueError


def _f_by_navier_ode(k, thickness, nu, young=1.0):
    """Independent reference: plane-strain Navier equations across the layer for one
    Fourier mode (u = i ũ(z) e^{ikx}, w(z) e^{ikx}), bonded base (z = 0), frictionless
    top under unit pressure; returns the surface compliance over 2/(E* k)."""
    mu = young / (2 * (1 + nu))
    lam = young * nu / ((1 + nu) * (1 - 2 * nu))
    l2, lm = lam + 2 * mu, lam + mu
    a = np.array(
        [
            [0, 0, 1, 0],
            [0, 0, 0, 1],
            [l2 * k * k / mu, 0, 0, -lm * k / mu],
            [0, mu * k * k / l2, lm * k / l2, 0],
        ]
    )
    y = expm(a * thickness)  # state (ũ, w, ũ', w') at the top from (0, 0, ũ'(0), w'(0))
    m = np.array(
        [[lam * (-k * y[0, c] + y[3, c]) + 2 * mu * y[3, c], y[2, c] + k * y[1, c]] for c in (2, 3)]
    ).T
    coef = np.linalg.solve(m, [-1.0, 0.0])  # σzz = -1, σxz = 0 at the top
    w_top = y[1, 2] * coef[0] + y[1, 3] * coef[1]
    e_star = young / (1 - nu**2)
    return -w_top * e_star * k / 2


@pytest.mark.parametrize("nu", [0.0, 0.3, 0.45, 0.49])
@pytest.mark.parametrize("t", [0.05, 0.5, 1.0, 2.5, 5.0])
def test_compliance_factor_matches_navier_solution(nu, t):
    assert float(layer_compliance_factor(t, nu)) == pytest.approx(
        _f_by_navier_ode(t, 1.0, nu), rel=1e-9
    )


def test_compliance_factor_limits():
    assert float(layer_compliance_factor(40.0, 0.3)) == 1.0
    # thin layer: f ≈ t (1 - 2ν) / (2 (1 - ν)²)  (oedometer)
    t, nu = 1e-4, 0.3
    assert float(layer_compliance_factor(t, nu)) == pytest.approx(
        t * (1 - 2 * nu) / (2 * (1 - nu) ** 2), rel=1e-3
    )


@pytest.mark.parametrize("nu", [0.0, 0.3, 0.49, 0.5])
def test_exponential_fit_accuracy(nu):
    b, c = layer_exponential_fit(nu)
    assert c.sum() == pytest.approx(1.0, abs=1e-8)
    t = np.linspace(0, 40, 4001)
    fit = np.exp(-np.outer(t, b)) @ c
    assert np.abs(fit - (1 - layer_compliance_factor(t, nu))).max() < 5e-4


@pytest.mark.parametrize(("x", "y", "d"), [(0, 0, 0.3), (1, 2, 0.5), (-3, 1, 2.0), (4, -2, 0.01)])
def test_rectangle_potential_matches_quadrature(x, y, d):
    ref = dblquad(
        lambda v, u: 1 / math.sqrt((x - u) ** 2 + (y - v) ** 2 + d * d),
        -0.5,
        0.5,
        -0.5,
        0.5,
        epsabs=1e-12,
    )[0]
    assert float(rectangle_potential(np.array(float(x)), np.array(float(y)), d)) == pytest.approx(
        ref, rel=1e-9
    )


def test_thick_layer_is_the_half_space():
    k0 = influence_kernel((16, 16), 1e-4, 1e6)
    k1 = influence_kernel((16, 16), 1e-4, 1e6, thickness=10.0, nu=0.3)
    assert np.abs(k1 - k0).max() < 1e-5 * k0.max()
    n, spacing = 41, 8e-3 / 41
    e_star = 0.5e6 / (1 - 0.49**2)
    hs = ElasticHalfSpace((n, n), spacing, e_star, thickness=10.0, nu=0.49)
    x, y = hs.cell_centres()
    sol = hs.solve((x**2 + y**2) / 0.02, load=1.0)
    ref = ElasticHalfSpace((n, n), spacing, e_star).solve((x**2 + y**2) / 0.02, load=1.0)
    np.testing.assert_allclose(sol.pressure, ref.pressure, atol=1e-4 * ref.pressure.max())
    assert sol.approach == pytest.approx(ref.approach, rel=1e-3)


def test_thin_compressible_layer_tends_to_winkler():
    # sphere R on a thin bonded layer: p = E_oed (δ - r²/2R) / H  =>  F = π E_oed R δ² / H
    young, nu, radius, depth = 0.5e6, 0.3, 0.01, 1e-4
    e_star = young / (1 - nu**2)
    e_oed = young * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    errors = []
    for thickness in (4e-4, 2e-4):
        spacing = thickness / 3
        n = int(2.6 * math.sqrt(2 * radius * depth) / spacing) | 1
        hs = ElasticHalfSpace((n, n), spacing, e_star, thickness=thickness, nu=nu)
        x, y = hs.cell_centres()
        sol = hs.solve((x**2 + y**2) / (2 * radius), approach=depth)
        assert sol.converged
        errors.append(abs(sol.total_force / (math.pi * e_oed * radius * depth**2 / thickness) - 1))
    assert errors[1] < errors[0] < 0.015 and errors[1] < 0.006


def test_thin_incompressible_layer_is_stiffer_and_bulges():
    nu, radius, load = 0.49, 0.01, 2.0
    e_star = 0.5e6 / (1 - nu**2)
    n, spacing = 61, 10e-3 / 61
    hs = ElasticHalfSpace((n, n), spacing, e_star, thickness=3e-3, nu=nu)
    assert not hs._monotone  # the free surface rises beside a load
    x, y = hs.cell_centres()
    gap = (x**2 + y**2) / (2 * radius)
    sol = hs.solve(gap, load=load)
    ref = hertz_sphere(load, radius, e_star)
    assert sol.converged and sol.total_force == pytest.approx(load)
    assert sol.approach < 0.6 * ref.approach and sol.pressure.max() > 1.1 * ref.peak_pressure
    assert sol.displacement.min() < 0.0  # bulge
    deformed = gap + sol.displacement - sol.approach
    assert deformed.min() > -1e-4 * sol.approach
    assert np.abs(deformed[sol.contact]).max() < 1e-3 * sol.approach
    same = solve_normal_contact(gap, spacing, e_star, approach=sol.approach, thickness=3e-3, nu=nu)
    assert same.total_force == pytest.approx(load, rel=1e-4)


def test_layer_bad_inputs():
    with pytest.raises(NegativeValueError, match="thickness"):
        ElasticHalfSpace((8, 8), 1e-4, 1e6, thickness=-1e-3)
    with pytest.raises(InputError, match="nu"):
        ElasticHalfSpace((8, 8), 1e-4, 1e6, thickness=1e-3, nu=0.6)
    with pytest.raises(InputError, match="nu"):
        layer_compliance_factor(1.0, -0.2)


def test_bulging_layer_sub_block_equals_full_grid(monkeypatch):
    nu, radius = 0.49, 5e-3
    e_star = 0.5e6 / (1 - nu**2)
    n, spacing = 64, 16e-3 / 64
    hs = ElasticHalfSpace((n, n), spacing, e_star, thickness=3e-3, nu=nu)
    x, y = hs.cell_centres()
    gap = ((x - 3e-3) ** 2 + y**2) / (2 * radius)
    by_load = hs.solve(gap, load=0.5, tol=1e-10, max_iter=500)
    by_depth = hs.solve(gap, approach=by_load.approach, tol=1e-10, max_iter=500)
    assert any(shape != (n, n) for shape in hs._blocks)  # sub-blocks were used
    full = (slice(0, n), slice(0, n))
    monkeypatch.setattr(ElasticHalfSpace, "_box", lambda self, cand: full)
    ref = hs.solve(gap, load=0.5, tol=1e-10, max_iter=500)
    scale = ref.pressure.max()
    np.testing.assert_allclose(by_load.pressure, ref.pressure, atol=1e-6 * scale)
    np.testing.assert_allclose(by_depth.pressure, ref.pressure, atol=1e-5 * scale)
    assert by_depth.total_force == pytest.approx(0.5, rel=1e-6)
