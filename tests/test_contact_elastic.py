"""Elastic half-space solver: kernel, linearity, symmetry, analytic cases, errors."""

import math

import numpy as np
import pytest
from scipy.integrate import dblquad
from scipy.special import ellipe, ellipk

from tactile_grasp.contact import (
    ElasticHalfSpace,
    NormalContactSolution,
    effective_modulus,
    flat_punch,
    hertz_sphere,
    influence_kernel,
    solve_normal_contact,
)
from tactile_grasp.exceptions import (
    InputError,
    NegativeValueError,
    NonFiniteError,
    ShapeError,
    TactileGraspError,
)

E_STAR = effective_modulus(0.5e6, 0.49, 210e9, 0.3)  # silicone on steel [Pa]


def _sphere_gap(n, spacing, radius=0.01, shift=(0.0, 0.0), ny=None):
    ny = n if ny is None else ny
    x = (np.arange(n) - (n - 1) / 2) * spacing - shift[0]
    y = (np.arange(ny) - (ny - 1) / 2) * spacing - shift[1]
    xx, yy = np.meshgrid(x, y)
    return (xx**2 + yy**2) / (2 * radius), np.hypot(xx, yy)


@pytest.mark.parametrize(("ox", "oy"), [(0, 0), (1, 0), (2, 3), (-3, 1), (5, -7)])
def test_influence_kernel_matches_numerical_integration_of_boussinesq(ox, oy):
    spacing, e_star = 2e-4, 1e6
    k = influence_kernel((8, 8), spacing, e_star)

    # u = 1/(π E*) ∫∫_cell dA / r, integrated numerically (singular at the centre: split)
    def integrand(y, x):
        return 1.0 / math.hypot(ox * spacing - x, oy * spacing - y)

    h = spacing / 2
    if ox == 0 and oy == 0:  # 8 × the triangle 0 <= y <= x <= h: ∫ asinh(1) dx = h asinh(1)
        integral = 8 * h * math.asinh(1.0)
    else:
        integral = dblquad(integrand, -h, h, -h, h, epsabs=1e-14, epsrel=1e-10)[0]
    assert k[oy % 16, ox % 16] == pytest.approx(integral / (math.pi * e_star), rel=1e-8)


def test_displacement_is_linear_and_equals_direct_summation(rng):
    hs = ElasticHalfSpace((7, 5), 1e-4, 1e6)
    k = influence_kernel((7, 5), 1e-4, 1e6)
    p1, p2 = rng.random((7, 5)) * 1e3, rng.random((7, 5)) * 1e3 - 500.0
    u1 = hs.displacement(p1)
    # direct (non-periodic) double sum over all source cells
    direct = np.zeros((7, 5))
    for i in range(7):
        for j in range(5):
            for a in range(7):
                for b in range(5):
                    direct[i, j] += k[(i - a) % 14, (j - b) % 10] * p1[a, b]
    np.testing.assert_allclose(u1, direct, rtol=1e-10, atol=1e-20)
    combo = hs.displacement(2.5 * p1 - 0.7 * p2)
    np.testing.assert_allclose(combo, 2.5 * u1 - 0.7 * hs.displacement(p2), rtol=1e-9, atol=1e-18)


def test_uniform_circular_load_centre_displacement():
    # uniform pressure q on a disc of radius c: u(0) = 2 q c / E* (Johnson 1985, §3.4)
    n, spacing, q = 101, 1e-4, 1e4
    _, r = _sphere_gap(n, spacing)
    c = 4e-3
    p = np.where(r <= c, q, 0.0)
    c_eff = math.sqrt(np.count_nonzero(p) * spacing**2 / math.pi)  # same area as the cells
    u = ElasticHalfSpace((n, n), spacing, E_STAR).displacement(p)
    assert u[n // 2, n // 2] == pytest.approx(2 * q * c_eff / E_STAR, rel=2e-3)
    # outside the disc: u(ρ) = 4 q ρ / (π E*) [E(k) - (1 - k²) K(k)], k = c/ρ (Johnson §3.4)
    hs = ElasticHalfSpace((n, 3 * n), spacing, E_STAR)
    p_wide = np.zeros((n, 3 * n))
    p_wide[:, :n] = p
    u_far = hs.displacement(p_wide)[n // 2, -1]
    rho = (3 * n - 1 - n // 2) * spacing
    m = (c_eff / rho) ** 2
    exact = 4 * q * rho / (math.pi * E_STAR) * (ellipe(m) - (1 - m) * ellipk(m))
    assert u_far == pytest.approx(exact, rel=2e-4)
    # ... which tends to the Boussinesq point load F / (π E* ρ)
    force = p.sum() * spacing**2
    assert exact == pytest.approx(force / (math.pi * E_STAR * rho), rel=5e-3)


@pytest.mark.parametrize("force", [0.5, 5.0])
def test_hertz_sphere_load_control(force):
    n, spacing, radius = 81, 10e-3 / 81, 0.01
    gap, r = _sphere_gap(n, spacing, radius)
    sol = ElasticHalfSpace((n, n), spacing, E_STAR).solve(gap, load=force)
    ref = hertz_sphere(force, radius, E_STAR)
    assert isinstance(sol, NormalContactSolution) and sol.converged
    assert sol.total_force == pytest.approx(force, rel=1e-9)
    assert np.all(sol.pressure >= 0.0)
    assert math.sqrt(sol.contact.sum() * spacing**2 / math.pi) == pytest.approx(
        ref.contact_radius, rel=0.03
    )
    assert sol.pressure.max() == pytest.approx(ref.peak_pressure, rel=0.01)
    assert sol.approach == pytest.approx(ref.approach, rel=0.01)
    # complementarity: deformed gap ~0 in contact, >= 0 outside
    deformed = gap + sol.displacement - sol.approach
    assert np.abs(deformed[sol.contact]).max() < 1e-3 * ref.approach
    assert deformed[~sol.contact].min() > -1e-3 * ref.approach


def test_load_and_displacement_control_agree():
    n, spacing = 48, 8e-3 / 48
    gap, _ = _sphere_gap(n, spacing, shift=(3e-4, -2e-4))
    hs = ElasticHalfSpace((n, n), spacing, E_STAR)
    by_load = hs.solve(gap, load=1.5, tol=1e-9, max_iter=500)
    by_depth = hs.solve(gap, approach=by_load.approach, tol=1e-9, max_iter=500)
    assert by_load.converged and by_depth.converged
    assert by_depth.total_force == pytest.approx(1.5, rel=1e-5)
    np.testing.assert_array_equal(by_load.contact, by_depth.contact)
    np.testing.assert_allclose(
        by_depth.pressure, by_load.pressure, atol=1e-5 * by_load.pressure.max()
    )


def test_symmetry_and_translation():
    n, spacing = 41, 8e-3 / 41
    gap, _ = _sphere_gap(n, spacing)
    hs = ElasticHalfSpace((n, n), spacing, E_STAR)
    sol = hs.solve(gap, load=1.0, tol=1e-9, max_iter=500)
    p = sol.pressure
    scale = p.max()
    np.testing.assert_allclose(p, p[::-1, :], atol=1e-7 * scale)
    np.testing.assert_allclose(p, p[:, ::-1], atol=1e-7 * scale)
    np.testing.assert_allclose(p, p.T, atol=1e-7 * scale)
    # shifting the indenter by whole cells shifts the solution (grid large enough)
    big = 61
    gap_a, _ = _sphere_gap(big, spacing, shift=(-3 * spacing, 0.0))
    gap_b, _ = _sphere_gap(big, spacing, shift=(4 * spacing, 2 * spacing))
    hb = ElasticHalfSpace((big, big), spacing, E_STAR)
    pa = hb.solve(gap_a, load=1.0, tol=1e-9, max_iter=500).pressure
    pb = hb.solve(gap_b, load=1.0, tol=1e-9, max_iter=500).pressure
    np.testing.assert_allclose(np.roll(pa, (2, 7), axis=(0, 1)), pb, atol=1e-7 * pa.max())


def test_rectangular_grid_transposes():
    spacing = 1.5e-4
    gap, _ = _sphere_gap(40, spacing, ny=30, shift=(2e-4, 1e-4))
    # the contact reaches the short side: the same truncated problem either way
    a = ElasticHalfSpace((30, 40), spacing, E_STAR).solve(gap, load=0.8, tol=1e-9, edge="ignore")
    b = ElasticHalfSpace((40, 30), spacing, E_STAR).solve(gap.T, load=0.8, tol=1e-9, edge="ignore")
    np.testing.assert_allclose(a.pressure.T, b.pressure, atol=1e-7 * a.pressure.max())
    assert a.approach == pytest.approx(b.approach, rel=1e-9)


def test_flat_punch_force_and_infinite_gap_cells_carry_nothing():
    radius, depth = 4e-3, 1e-4
    e_star = effective_modulus(0.5e6, 0.49)
    n = 49
    spacing = 2.4 * radius / n  # grid larger than the punch: the rim cells are +inf
    _, r = _sphere_gap(n, spacing)
    gap = np.where(r <= radius, 0.0, np.inf)
    sol = solve_normal_contact(gap, spacing, e_star, approach=depth)
    a_eff = math.sqrt(np.isfinite(gap).sum() * spacing**2 / math.pi)
    assert sol.converged
    assert sol.total_force == pytest.approx(flat_punch(a_eff, e_star, depth=depth).force, rel=0.02)
    assert np.all(sol.pressure[~np.isfinite(gap)] == 0.0)
    # the displacement under the punch is the imposed depth
    np.testing.assert_allclose(sol.displacement[np.isfinite(gap)], depth, rtol=1e-4)
    # load control on the same punch finds the depth back
    back = solve_normal_contact(gap, spacing, e_star, load=sol.total_force)
    assert back.approach == pytest.approx(depth, rel=1e-4)


def test_warm_start_reaches_the_same_solution_faster():
    n, spacing = 32, 8e-3 / 32
    gap, _ = _sphere_gap(n, spacing)
    hs = ElasticHalfSpace((n, n), spacing, E_STAR)
    prev = hs.solve(gap, load=2.0)
    cold = hs.solve(gap, load=2.05)
    warm = hs.solve(gap, load=2.05, initial_pressure=prev.pressure)
    assert warm.converged and cold.converged
    assert warm.iterations <= cold.iterations
    np.testing.assert_allclose(warm.pressure, cold.pressure, atol=1e-4 * cold.pressure.max())
    same = hs.solve(gap, load=2.0, initial_pressure=prev.pressure)
    assert same.iterations <= 3


def test_indenter_that_never_touches_gives_zero_force():
    n, spacing = 16, 2e-4
    gap, _ = _sphere_gap(n, spacing)
    gap = gap + 1e-4  # first touch at 0.1 mm
    sol = solve_normal_contact(gap, spacing, E_STAR, approach=5e-5)
    assert sol.total_force == 0.0 and not sol.contact.any() and sol.converged
    assert np.all(sol.displacement == 0.0)
    zero = solve_normal_contact(gap, spacing, E_STAR, load=0.0)
    assert zero.total_force == 0.0 and zero.approach == pytest.approx(gap.min())
    # negative approach (indenter lifted) is just no contact
    assert solve_normal_contact(gap, spacing, E_STAR, approach=-1e-3).total_force == 0.0


def test_unconverged_solve_is_flagged():
    n, spacing = 32, 8e-3 / 32
    gap, _ = _sphere_gap(n, spacing)
    sol = ElasticHalfSpace((n, n), spacing, E_STAR).solve(gap, load=2.0, max_iter=2)
    assert not sol.converged and sol.iterations == 2 and sol.residual > 1e-6
    assert sol.total_force == pytest.approx(2.0, rel=1e-12)


def test_bad_inputs_raise_clear_errors():
    hs = ElasticHalfSpace((8, 8), 1e-4, 1e6)
    gap = np.zeros((8, 8))
    with pytest.raises(NegativeValueError, match="load=-1"):
        hs.solve(gap, load=-1.0)
    bad = gap.copy()
    bad[2, 3] = np.nan
    with pytest.raises(NonFiniteError, match="gap"):
        hs.solve(bad, load=1.0)
    with pytest.raises(ShapeError, match=r"\(8, 8\)"):
        hs.solve(np.zeros((8, 7)), load=1.0)
    with pytest.raises(InputError, match="exactly one"):
        hs.solve(gap)
    with pytest.raises(InputError, match="exactly one"):
        hs.solve(gap, load=1.0, approach=1e-4)
    neg_inf = gap.copy()
    neg_inf[0, 0] = -np.inf
    with pytest.raises(InputError, match="gap"):
        hs.solve(neg_inf, load=1.0)
    with pytest.raises(NonFiniteError, match="approach"):
        hs.solve(gap, approach=math.nan)
    with pytest.raises(InputError, match="max_iter"):
        hs.solve(gap, load=1.0, max_iter=0)
    with pytest.raises(NegativeValueError, match="tol"):
        hs.solve(gap, load=1.0, tol=0.0)
    with pytest.raises(ShapeError, match="initial_pressure"):
        hs.solve(gap, load=1.0, initial_pressure=np.zeros(3))
    with pytest.raises(ShapeError, match="pressure"):
        hs.displacement(np.zeros((3, 3)))
    with pytest.raises(InputError, match="gap"):
        hs.solve(np.full((8, 8), np.inf), load=1.0)
    with pytest.raises(InputError, match="shape"):
        ElasticHalfSpace((0, 8), 1e-4, 1e6)
    with pytest.raises(NegativeValueError, match="spacing"):
        ElasticHalfSpace((8, 8), -1e-4, 1e6)
    with pytest.raises(NegativeValueError, match="E_star"):
        solve_normal_contact(gap, 1e-4, 0.0, load=1.0)
    with pytest.raises(ShapeError):
        solve_normal_contact(np.zeros(8), 1e-4, 1e6, load=1.0)
    assert issubclass(ShapeError, TactileGraspError)


def test_solution_is_frozen():
    sol = solve_normal_contact(np.zeros((4, 4)), 1e-4, 1e6, load=0.1, edge="ignore")
    with pytest.raises(AttributeError):
        sol.approach = 0.0  # type: ignore[misc]


def _dense_kernel(shape, spacing, e_star):
    ny, nx = shape
    k = influence_kernel(shape, spacing, e_star)
    iy, ix = np.divmod(np.arange(ny * nx), nx)
    return k[(iy[:, None] - iy[None, :]) % (2 * ny), (ix[:, None] - ix[None, :]) % (2 * nx)]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rough_indenter_matches_independent_nnls_solution(seed):
    # LCP  K p + h - α >= 0, p >= 0, complementary  <=>  min ½ pᵀKp + pᵀ(h - α), p >= 0
    # <=>  NNLS  min |Lᵀp - b|,  K = L Lᵀ,  L b = -(h - α)   (scipy's active-set NNLS)
    from scipy.linalg import cholesky, solve_triangular
    from scipy.optimize import nnls

    rng = np.random.default_rng(seed)
    shape, spacing = (12, 14), 1e-4
    gap = rng.random(shape) * 2e-5 + np.linspace(0, 1e-5, 14)[None, :]
    gap -= gap.min()
    alpha = 1.2e-5
    k = _dense_kernel(shape, spacing, E_STAR)
    lower = cholesky(k, lower=True)
    b = solve_triangular(lower, -(gap.ravel() - alpha), lower=True)
    p_ref, _ = nnls(lower.T, b, maxiter=5000)
    hs = ElasticHalfSpace(shape, spacing, E_STAR)
    # the rough indenter covers the grid: NNLS solves the same grid-bounded problem
    sol = hs.solve(gap, approach=alpha, tol=1e-10, max_iter=1000, edge="ignore")
    assert sol.converged and sol.at_edge
    scale = p_ref.max()
    np.testing.assert_allclose(sol.pressure.ravel(), p_ref, atol=1e-6 * scale)
    force = p_ref.sum() * spacing**2
    assert sol.total_force == pytest.approx(force, rel=1e-7)
    # and load control with that force recovers α and the same field
    by_load = hs.solve(gap, load=force, tol=1e-10, max_iter=1000, edge="ignore")
    assert by_load.approach == pytest.approx(alpha, rel=1e-6)
    np.testing.assert_allclose(by_load.pressure.ravel(), p_ref, atol=1e-6 * scale)


def test_small_contact_on_large_grid_uses_a_box_and_stays_exact():
    n, spacing = 96, 1e-4
    gap, r = _sphere_gap(n, spacing, radius=5e-3, shift=(-2.5e-3, 1.5e-3))
    hs = ElasticHalfSpace((n, n), spacing, E_STAR)
    ref = hertz_sphere(0.05, 5e-3, E_STAR)
    sol = hs.solve(gap, load=0.05, tol=1e-10, max_iter=500)
    assert any(shape != (n, n) for shape in hs._blocks)  # a sub-block was used
    assert sol.pressure.max() == pytest.approx(ref.peak_pressure, rel=0.02)
    assert sol.approach == pytest.approx(ref.approach, rel=0.02)
    # the full-grid displacement is returned and is consistent with the pressure
    np.testing.assert_allclose(
        sol.displacement, hs.displacement(sol.pressure), rtol=1e-9, atol=1e-15
    )
    assert sol.displacement[0, 0] > 0.0
    by_depth = hs.solve(gap, approach=sol.approach, tol=1e-10, max_iter=500)
    np.testing.assert_allclose(by_depth.pressure, sol.pressure, atol=1e-6 * sol.pressure.max())


def test_box_enlarges_when_the_approach_estimate_is_too_small(monkeypatch):
    n, spacing = 64, 1e-4
    gap, _ = _sphere_gap(n, spacing, radius=5e-3)
    hs = ElasticHalfSpace((n, n), spacing, E_STAR)
    ref = hs.solve(gap, load=0.2, tol=1e-10, max_iter=500)
    monkeypatch.setattr(ElasticHalfSpace, "_approach_estimate", lambda self, hs_, w: 1e-7)
    sol = hs.solve(gap, load=0.2, tol=1e-10, max_iter=500)
    assert sol.converged
    np.testing.assert_allclose(sol.pressure, ref.pressure, atol=1e-6 * ref.pressure.max())
    assert sol.approach == pytest.approx(ref.approach, rel=1e-8)


def test_pruned_fft_matches_scipy_fft(rng):
    from tactile_grasp.contact.elastic import _apply_scipy, _apply_spectral

    field, factor = rng.random((9, 13)), rng.random((20, 14))
    np.testing.assert_allclose(
        _apply_spectral(field, (20, 26), factor), _apply_scipy(field, (20, 26), factor), rtol=1e-12
    )


def test_tiny_grids_and_single_cell():
    # 1x1 and 2x3 grids exercise the continuum preconditioner fallback
    one = solve_normal_contact(np.zeros((1, 1)), 1e-3, 1e6, load=1.0, edge="ignore")
    assert one.total_force == pytest.approx(1.0) and one.converged
    k00 = influence_kernel((1, 1), 1e-3, 1e6)[0, 0]
    assert one.approach == pytest.approx(k00 * 1.0 / 1e-6, rel=1e-9)
    small = solve_normal_contact(
        np.array([[0.0, 1e-6, 2e-6], [1e-6, 2e-6, 3e-6]]), 1e-3, 1e6, load=0.5, edge="ignore"
    )
    assert small.converged and small.total_force == pytest.approx(0.5)


def test_docstring_example_and_cell_centres():
    hs = ElasticHalfSpace((32, 30), 0.25e-3, effective_modulus(0.5e6, 0.49, 210e9, 0.3))
    x, y = hs.cell_centres()
    assert x.shape == (32, 30) and x[0, 0] == pytest.approx(-14.5 * 0.25e-3)
    assert y[-1, 0] == pytest.approx(15.5 * 0.25e-3) and np.all(x[:, 1] > x[:, 0])
    gap = (x**2 + y**2) / (2 * 0.01)
    sol = hs.solve(gap, load=2.0)
    nxt = hs.solve(gap, load=2.1, initial_pressure=sol.pressure)
    assert nxt.total_force == pytest.approx(2.1) and nxt.converged
    assert nxt.approach > sol.approach
    assert hs.contact_area(sol) == pytest.approx(sol.contact.sum() * 0.25e-3**2)


def test_warm_start_from_a_different_indenter_position_is_harmless():
    hs = ElasticHalfSpace((48, 48), 1.5e-4, E_STAR)
    gap_a, _ = _sphere_gap(48, 1.5e-4, shift=(-1e-3, 0.0))
    gap_b, _ = _sphere_gap(48, 1.5e-4, shift=(1e-3, 5e-4))
    stale = hs.solve(gap_a, load=1.0).pressure
    cold = hs.solve(gap_b, load=1.0, tol=1e-9, max_iter=500)
    warm = hs.solve(gap_b, load=1.0, tol=1e-9, max_iter=500, initial_pressure=stale)
    np.testing.assert_allclose(warm.pressure, cold.pressure, atol=1e-6 * cold.pressure.max())
    warm_d = hs.solve(gap_b, approach=cold.approach, tol=1e-9, max_iter=500, initial_pressure=stale)
    assert warm_d.total_force == pytest.approx(1.0, rel=1e-6)


def test_a_contact_cut_off_by_the_grid_is_said():
    # the docstring's 32 x 32 grid of 0.25 mm under a 10 mm sphere: 2 N fits, 20 N
    # reaches the border (the approach 9 % and the peak pressure 2.5 times Hertz's)
    hs = ElasticHalfSpace((32, 32), 0.25e-3, E_STAR)
    gap, _ = _sphere_gap(32, 0.25e-3)
    fits = hs.solve(gap, load=2.0, edge="raise")
    assert not fits.at_edge
    assert fits.approach == pytest.approx(hertz_sphere(2.0, 0.01, E_STAR).approach, rel=0.02)
    with pytest.warns(RuntimeWarning, match="border of the 32 x 32 grid"):
        cut = hs.solve(gap, load=20.0)
    assert cut.at_edge and cut.converged
    assert cut.approach > 1.05 * hertz_sphere(20.0, 0.01, E_STAR).approach
    with pytest.raises(InputError, match="contains the contact"):
        hs.solve(gap, load=20.0, edge="raise")
    with pytest.raises(InputError, match="edge"):
        hs.solve(gap, load=2.0, edge="quiet")
    # both verbs name the user's line, not one of their own
    for solve in (
        lambda: hs.solve(gap, load=20.0),
        lambda: solve_normal_contact(gap, 0.25e-3, E_STAR, load=20.0),
    ):
        with pytest.warns(RuntimeWarning, match="border") as caught:
            solve()
        assert [w.filename for w in caught] == [__file__]
    with pytest.raises(InputError, match="contains the contact"):
        solve_normal_contact(gap, 0.25e-3, E_STAR, load=20.0, edge="raise")
    with pytest.raises(InputError, match="edge"):
        solve_normal_contact(gap, 0.25e-3, E_STAR, load=2.0, edge="quiet")
    for bad in ("1e-4", True):
        with pytest.raises(InputError, match="approach"):
            hs.solve(gap, approach=bad)


def test_at_edge_means_the_border_cells_themselves():
    # a flat punch of rows/cols 1..n-2: the contact ends one cell short of the border
    n = 12
    gap = np.full((n, n), np.inf)
    gap[1:-1, 1:-1] = 0.0
    hs = ElasticHalfSpace((n, n), 1e-4, E_STAR)
    inside = hs.solve(gap, load=0.1, edge="raise")
    assert inside.contact[1:-1, 1:-1].all() and not inside.at_edge
    for rows, cols in ((slice(None), slice(1, -1)), (slice(1, -1), slice(None))):
        g = np.full((n, n), np.inf)
        g[rows, cols] = 0.0  # now reaching two opposite borders
        assert hs.solve(g, load=0.1, edge="ignore").at_edge


def test_solve_normal_contact_names_a_gap_that_is_no_numbers():
    """Text or a ragged list for the gap failed in numpy ('could not convert string to
    float') without the argument; it is an InputError naming ``gap`` (as
    ElasticHalfSpace.solve does), and a numeric gap still solves: a flat 4 x 4 block
    of 0.1 mm cells under 0.1 N carries it at 0.1 / 16e-8 Pa on average."""
    for bad in ("a gap", [[0.0, 0.0], [0.0]]):
        with pytest.raises(InputError, match=r"gap=.*expected an array of numbers \[m\]"):
            solve_normal_contact(bad, 1e-4, 1e6, load=1.0)
    sol = solve_normal_contact(np.zeros((4, 4)), 1e-4, 1e6, load=0.1, edge="ignore")
    assert sol.total_force == pytest.approx(0.1)
    assert sol.pressure.mean() == pytest.approx(0.1 / 16e-8)
