"""Closed-form contact formulas: hand-computed numbers and independent identities."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from tactile_grasp.contact.hertz import (
    effective_modulus,
    flat_punch,
    hertz_cylinder,
    hertz_sphere,
    hertz_sphere_at_approach,
    yield_onset,
)
from tactile_grasp.exceptions import InputError, NegativeValueError, NonFiniteError


def test_effective_modulus_silicone_on_steel_by_hand():
    # (1 - 0.49²)/0.5 MPa + (1 - 0.3²)/210 GPa = 1.5198e-6 + 4.3333e-12 [1/Pa]
    expected = 1.0 / (0.7599 / 0.5e6 + 0.91 / 210e9)
    assert effective_modulus(0.5e6, 0.49, 210e9, 0.3) == pytest.approx(expected, rel=1e-12)
    assert expected == pytest.approx(657979.44, rel=1e-7)
    # paper Eq. 2 as printed: E1 E2 / (E1 (1 - nu2²) + E2 (1 - nu1²))
    e1, n1, e2, n2 = 0.5e6, 0.49, 210e9, 0.3
    paper = e1 * e2 / (e1 * (1 - n2**2) + e2 * (1 - n1**2))
    assert effective_modulus(e1, n1, e2, n2) == pytest.approx(paper, rel=1e-12)


def test_effective_modulus_rigid_and_identical():
    assert effective_modulus(1.0, 0.0, 1.0, 0.0) == pytest.approx(0.5)
    assert effective_modulus(2.0e6, 0.5) == pytest.approx(2.0e6 / 0.75)
    assert effective_modulus(2.0e6, 0.5, math.inf, 0.3) == pytest.approx(2.0e6 / 0.75)


def test_hertz_sphere_matches_hand_numbers_and_alternate_forms():
    e_star, r, f = 657979.4372652796, 0.01, 2.0
    res = hertz_sphere(f, r, e_star)
    # a³ = 3·2·0.01 / (4·657979.44) = 2.27971e-8 m³
    assert res.contact_radius == pytest.approx(2.27971e-8 ** (1 / 3), rel=1e-5)
    assert res.contact_radius == pytest.approx(2.8355e-3, rel=1e-4)
    # Johnson's forms: p0 = (6 F E*² / (π³ R²))^(1/3), δ = (9 F² / (16 R E*²))^(1/3)
    p0 = (6 * f * e_star**2 / (math.pi**3 * r**2)) ** (1 / 3)
    delta = (9 * f**2 / (16 * r * e_star**2)) ** (1 / 3)
    assert res.peak_pressure == pytest.approx(p0, rel=1e-12)
    assert res.approach == pytest.approx(delta, rel=1e-12)
    assert res.mean_pressure == pytest.approx(2 * p0 / 3, rel=1e-12)
    # the pressure profile integrates to the load
    total, _ = quad(lambda s: 2 * math.pi * s * float(res.pressure(s)), 0, res.contact_radius)
    assert total == pytest.approx(f, rel=1e-6)
    assert float(res.pressure(1.01 * res.contact_radius)) == 0.0
    # stiffness dF/dδ = 2 E* a, by finite differences of the approach-controlled form
    h = 1e-9
    df = (
        hertz_sphere_at_approach(res.approach + h, r, e_star).force
        - hertz_sphere_at_approach(res.approach - h, r, e_star).force
    ) / (2 * h)
    assert df == pytest.approx(res.stiffness, rel=1e-6)


def test_hertz_sphere_at_approach_inverts_load_control():
    res = hertz_sphere(3.0, 0.02, 1e6)
    back = hertz_sphere_at_approach(res.approach, 0.02, 1e6)
    assert back.force == pytest.approx(3.0, rel=1e-12)
    assert back.contact_radius == pytest.approx(res.contact_radius, rel=1e-12)


def test_hertz_cylinder_hand_numbers():
    res = hertz_cylinder(100.0, 0.01, 1e6)
    # a = sqrt(4·100·0.01 / (π·1e6)) = 1.12838e-3 m; p0 = sqrt(F' E* / (π R)) = 56419 Pa
    assert res.half_width == pytest.approx(1.128379e-3, rel=1e-6)
    assert res.peak_pressure == pytest.approx(math.sqrt(100.0 * 1e6 / (math.pi * 0.01)), rel=1e-12)
    assert res.peak_pressure == pytest.approx(56418.96, rel=1e-6)
    total, _ = quad(lambda x: float(res.pressure(x)), -res.half_width, res.half_width)
    assert total == pytest.approx(100.0, rel=1e-6)


def test_flat_punch_hand_numbers():
    res = flat_punch(0.004, 1e6, depth=1e-4)
    assert res.force == pytest.approx(0.8, rel=1e-12)  # 2·0.004·1e6·1e-4
    assert res.mean_pressure == pytest.approx(0.8 / (math.pi * 0.004**2), rel=1e-12)
    assert float(res.pressure(0.0)) == pytest.approx(0.8 / (2 * math.pi * 0.004**2), rel=1e-12)
    assert float(res.pressure(0.005)) == 0.0 and math.isinf(float(res.pressure(0.004)))
    # the singular profile still integrates to F
    total, _ = quad(lambda s: 2 * math.pi * s * float(res.pressure(s)), 0, 0.004, limit=200)
    assert total == pytest.approx(0.8, rel=1e-6)
    assert flat_punch(0.004, 1e6, force=0.8).depth == pytest.approx(1e-4, rel=1e-12)


def test_yield_onset_is_where_hertz_peak_pressure_reaches_1p6_sigma_y():
    res = yield_onset(0.01, 1e9, 1e8)
    # F_y = π³ R² (1.6 σy)³ / (6 E*²) = 2116.7 N by hand
    assert res.force == pytest.approx(math.pi**3 * 1e-4 * 1.6e8**3 / 6e18, rel=1e-12)
    assert res.force == pytest.approx(2116.7, rel=1e-4)
    hz = hertz_sphere(res.force, 0.01, 1e9)
    assert hz.peak_pressure == pytest.approx(1.6e8, rel=1e-12)
    assert hz.contact_radius == pytest.approx(res.contact_radius, rel=1e-12)
    assert hz.approach == pytest.approx(res.approach, rel=1e-12)


def test_zero_load_gives_zero_contact():
    res = hertz_sphere(0.0, 0.01, 1e6)
    assert res.contact_radius == 0.0 and res.peak_pressure == 0.0
    assert np.all(res.pressure([0.0, 1e-3]) == 0.0)


@pytest.mark.parametrize(
    ("call", "error", "argument"),
    [
        (lambda: hertz_sphere(-1.0, 0.01, 1e6), NegativeValueError, "force"),
        (lambda: hertz_sphere(1.0, 0.0, 1e6), NegativeValueError, "radius"),
        (lambda: hertz_sphere(math.nan, 0.01, 1e6), NonFiniteError, "force"),
        (lambda: hertz_sphere(1.0, 0.01, -5.0), NegativeValueError, "E_star"),
        (lambda: hertz_cylinder(-1.0, 0.01, 1e6), NegativeValueError, "force_per_length"),
        (lambda: effective_modulus(1e6, 0.7), InputError, "nu1"),
        (lambda: effective_modulus(-1e6, 0.3), NegativeValueError, "E1"),
        (lambda: effective_modulus(math.inf, 0.3, None, 0.3), InputError, "E1"),
        (lambda: flat_punch(0.004, 1e6), InputError, "depth/force"),
        (lambda: flat_punch(0.004, 1e6, depth=1e-4, force=1.0), InputError, "depth/force"),
        (lambda: flat_punch(0.004, 1e6, depth=-1e-4), NegativeValueError, "depth"),
        (lambda: yield_onset(0.01, 1e9, 0.0), NegativeValueError, "yield_strength"),
    ],
)
def test_bad_inputs_raise_named_errors(call, error, argument):
    with pytest.raises(error) as info:
        call()
    assert info.value.argument == argument
    assert argument in str(info.value)


def test_hertz_cylinder_mean_pressure_is_pi_over_4_of_the_peak():
    # Johnson §4.2: p(x) = p0 sqrt(1 - x²/a²) has the mean F'/(2a) = π p0/4 over |x| < a
    res = hertz_cylinder(100.0, 0.01, 1e6)
    assert res.mean_pressure == pytest.approx(100.0 / (2 * res.half_width), rel=1e-12)
    assert res.mean_pressure == pytest.approx(math.pi * res.peak_pressure / 4, rel=1e-12)
