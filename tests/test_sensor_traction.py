"""Brush stick-slip model against its closed-form Hertz-pressure solution."""

import numpy as np
import pytest
from scipy.optimize import brentq

from tactile_grasp.sensor.traction import solve_brush_traction


def _hertz_cells(a=3e-3, n=40, p0=1e5):
    h = a / n
    x = (np.arange(-n - 2, n + 2) + 0.5) * h
    X, Y = np.meshgrid(x, x)
    r2 = X**2 + Y**2
    m = r2 < a * a
    p = p0 * np.sqrt(1.0 - r2[m] / a**2)
    return p, np.stack([X[m], Y[m]], axis=1), h * h, a


@pytest.mark.parametrize("frac", [0.2, 0.6, 0.9, 0.98])
def test_slip_fraction_follows_the_brush_hertz_solution(frac):
    # brush + Hertz pressure: stick where k u <= mu p(r); with s = k u / (mu p0),
    # F / (mu N) = 1.5 (s - s^3/3) and the slipping area fraction is s^2.
    p, pts, A, a = _hertz_cells()
    mu, k = 0.7, 1e8
    N = p.sum() * A
    sol = solve_brush_traction(p, pts, A, mu, k, [frac * mu * N, 0.0], 0.0)
    s = brentq(lambda s: 1.5 * (s - s**3 / 3) - frac, 0.0, 1.0)
    assert sol.converged and not sol.gross_slip
    np.testing.assert_allclose(sol.force, [frac * mu * N, 0.0], rtol=1e-9, atol=1e-12)
    assert sol.slip_fraction == pytest.approx(s**2, abs=0.01)
    # stick traction is uniform k u; slip traction is mu p
    q = np.hypot(*sol.traction.T)
    np.testing.assert_allclose(q[sol.slipping], mu * p[sol.slipping], rtol=1e-12)
    np.testing.assert_allclose(q[~sol.slipping], k * sol.displacement[0], rtol=1e-9)


def test_gross_slip_beyond_mu_n():
    p, pts, A, a = _hertz_cells()
    mu = 0.5
    N = p.sum() * A
    sol = solve_brush_traction(p, pts, A, mu, 1e8, [0.0, 1.05 * mu * N], 0.0)
    assert sol.gross_slip and sol.slip_fraction == 1.0
    np.testing.assert_allclose(np.hypot(*sol.traction.T), mu * p, rtol=1e-12)
    assert sol.force[1] == pytest.approx(mu * N, rel=1e-3)


def test_torsional_limit_is_the_soft_finger_value():
    # full torsional slip of a Hertz patch: M_max = (3 pi / 16) mu N a
    p, pts, A, a = _hertz_cells(n=60)
    mu = 0.6
    N = p.sum() * A
    m_max = 3 * np.pi / 16 * mu * N * a
    held = solve_brush_traction(p, pts, A, mu, 1e8, [0.0, 0.0], 0.97 * m_max)
    assert not held.gross_slip and held.torsion == pytest.approx(0.97 * m_max, rel=1e-8)
    lost = solve_brush_traction(p, pts, A, mu, 1e8, [0.0, 0.0], 1.03 * m_max)
    assert lost.gross_slip
    assert lost.torsion == pytest.approx(m_max, rel=0.01)


def test_combined_load_is_met_exactly_and_zero_load_gives_zero():
    p, pts, A, a = _hertz_cells()
    mu = 0.8
    N = p.sum() * A
    target = np.array([0.4 * mu * N, -0.3 * mu * N])
    m = 0.2 * 3 * np.pi / 16 * mu * N * a
    sol = solve_brush_traction(p, pts, A, mu, 1e8, target, m)
    np.testing.assert_allclose(sol.force, target, rtol=1e-8)
    assert sol.torsion == pytest.approx(m, rel=1e-7)
    assert 0.0 < sol.slip_fraction < 1.0
    zero = solve_brush_traction(p, pts, A, mu, 1e8, [0.0, 0.0], 0.0)
    assert np.all(zero.traction == 0.0) and zero.slip_fraction == 0.0


def test_degenerate_contacts_do_not_break():
    # one cell at the centre of pressure cannot carry torsion: gross slip, no crash
    one = solve_brush_traction([1e4], [[0.0, 0.0]], 1e-8, 0.5, 1e8, [0.0, 0.0], 1e-6)
    assert one.gross_slip and one.torsion == 0.0
    held = solve_brush_traction([1e4], [[0.0, 0.0]], 1e-8, 0.5, 1e8, [1e-5, 0.0], 0.0)
    assert not held.gross_slip and held.force[0] == pytest.approx(1e-5)
    # frictionless: any load slides
    assert solve_brush_traction([1e4], [[0.0, 0.0]], 1e-8, 0.0, 1e8, [1e-6, 0.0], 0.0).gross_slip


def test_gross_slip_displacement_is_the_slip_onset_along_the_sliding_direction():
    # documented: in gross slip the displacement is the sliding direction scaled to the
    # slip-onset displacement mu p_max / k of the most loaded cell
    p, pts, A, a = _hertz_cells()
    mu, k = 0.5, 1e8
    N = p.sum() * A
    sol = solve_brush_traction(p, pts, A, mu, k, [0.0, 1.05 * mu * N], 0.0)
    assert sol.gross_slip
    np.testing.assert_allclose(
        sol.displacement, [0.0, mu * p.max() / k], atol=1e-3 * mu * p.max() / k
    )


def test_negative_pressure_is_refused_zero_pressure_carries_nothing():
    """A negative cell pressure gave a negative Coulomb cap: that cell carried -5000 Pa
    against the slip, the others 3000 Pa each, and the solve reported convergence. It
    is refused naming ``pressure``; a cell at zero pressure carries no shear."""
    from tactile_grasp.exceptions import NegativeValueError

    pts = np.array([[0.0, 0.0], [1e-3, 0.0], [-1e-3, 0.0]])
    with pytest.raises(NegativeValueError, match=r"pressure='<min -10000 Pa>'"):
        solve_brush_traction([1e4, -1e4, 1e4], pts, 1e-8, 0.5, 1e8, [1e-5, 0.0], 0.0)
    sol = solve_brush_traction([1e4, 0.0, 1e4], pts, 1e-8, 0.5, 1e8, [1e-5, 0.0], 0.0)
    # two loaded cells in stick share the load: 1e-5 N / (2 x 1e-8 m^2) = 500 Pa each
    np.testing.assert_allclose(sol.traction[:, 0], [500.0, 0.0, 500.0], rtol=1e-9)
    assert sol.force[0] == pytest.approx(1e-5) and sol.slipping.tolist() == [False, True, False]
