"""Contact measurement: tare, shear wrench sums, dead-taxel filling, rejections."""

import numpy as np
import pytest

from tactile_grasp.estimation import FrameRejectedError, Tare, measure_contact
from tactile_grasp.exceptions import InputError, ShapeError

PITCH = 1e-3


def _grid(n=16):
    x = (np.arange(n) - 0.5 * (n - 1)) * PITCH
    return np.meshgrid(x, x)


def _strip_frame(angle=0.3, half_width=1.2e-3, u=(0.01, -0.02), omega=0.5, over=9):
    """A line contact along ``angle``: a parabolic pressure profile across it and a
    rigid stick shear field ``u + ω ẑ × r`` [N per taxel area], integrated over each
    taxel's area on an ``over``-times finer grid (as a real taxel integrates)."""
    n = 16 * over
    xf = (np.arange(n) - 0.5 * (n - 1)) * PITCH / over
    X, Y = np.meshgrid(xf, xf)
    a = np.array([np.cos(angle), np.sin(angle)])
    eta = -a[1] * X + a[0] * Y
    inside = np.abs(eta) <= half_width
    fine = np.zeros((n, n, 3))
    fine[..., 2] = np.where(inside, 0.1 * (1.0 - (eta / half_width) ** 2), 0.0)
    fine[..., 0] = np.where(inside, u[0] - omega * Y, 0.0)
    fine[..., 1] = np.where(inside, u[1] + omega * X, 0.0)
    f = fine.reshape(16, over, 16, over, 3).mean(axis=(1, 3))
    return f, f[..., 2] > 0


def test_shear_sums_and_torsion_match_the_analytic_field():
    f, inside = _strip_frame()
    X, Y = _grid()
    m = measure_contact(f, pitch=PITCH, noise_std=0.0)
    assert m.shear_force == pytest.approx(f[..., :2].sum(axis=(0, 1)), abs=1e-12)
    mo = float(np.sum(X * f[..., 1] - Y * f[..., 0]))
    assert m.torsion_origin == pytest.approx(mo, rel=1e-12)
    # torsion about the centre of pressure: M_o - cop x F
    cop = m.centre_of_pressure
    F = m.shear_force
    assert m.torsion == pytest.approx(mo - (cop[0] * F[1] - cop[1] * F[0]), rel=1e-12)
    assert m.strip[inside].all()


@pytest.mark.parametrize("angle", [0.0, 0.3, -1.1, np.pi / 2])
def test_axis_of_a_symmetric_line_contact(angle):
    f, _ = _strip_frame(angle=angle, half_width=0.9e-3)
    m = measure_contact(f, pitch=PITCH, noise_std=0.0)
    err = (m.axis_angle - angle + np.pi / 2) % np.pi - np.pi / 2
    assert abs(err) < np.deg2rad(0.3), np.rad2deg(err)


def test_crosstalk_is_divided_out():
    f, _ = _strip_frame(angle=0.0)
    c = 0.02
    nb = np.zeros_like(f)
    nb[1:] += f[:-1]
    nb[:-1] += f[1:]
    nb[:, 1:] += f[:, :-1]
    nb[:, :-1] += f[:, 1:]
    m0 = measure_contact(f, pitch=PITCH, noise_std=0.0)
    m1 = measure_contact(f + c * nb, pitch=PITCH, noise_std=0.0, crosstalk=c)
    # the contact reaches the pad's left/right border, where spill-over is lost
    assert m1.torsion_origin == pytest.approx(m0.torsion_origin, rel=0.02)


def test_dead_taxel_on_a_line_is_filled_from_the_same_line():
    f, inside = _strip_frame(angle=0.0, omega=0.0, u=(0.003, 0.001))
    ref = measure_contact(f, pitch=PITCH, noise_std=0.0)
    g = f.copy()
    g[7, 3] = np.nan  # inside the strip (row 7 is at y = -0.5 mm)
    assert inside[7, 3]
    m = measure_contact(g, pitch=PITCH, noise_std=0.0)
    assert m.n_imputed == 1
    assert m.shear_force == pytest.approx(ref.shear_force, rel=1e-6)
    assert m.normal_force == pytest.approx(ref.normal_force, rel=1e-6)


def test_tare_recovers_offset_and_noise():
    rng = np.random.default_rng(3)
    offset = rng.normal(0.0, 0.01, (16, 16, 3))
    sig = np.array([0.004, 0.004, 0.008])
    frames = [offset + sig * rng.standard_normal((16, 16, 3)) for _ in range(200)]
    t = Tare.from_frames(frames)
    assert t.n_frames == 200
    assert np.abs(t.offset - offset).max() < 5 * 0.008 / np.sqrt(200)
    assert t.noise_std == pytest.approx(sig, rel=0.05)


def test_loaded_tare_frames_are_rejected():
    from tactile_grasp.sensor import TactileFrame, TactileSensor, get_pad, simulate

    pad = get_pad()  # 0.5 N normal full scale per taxel
    loaded = simulate(pad, "button_rect", normal_force=8.0)
    assert loaded.forces[..., 2].max() > 0.8 * pad.normal_range
    with pytest.raises(InputError, match=r"unloaded frames: .*0.8 x the 0.5 N full scale"):
        Tare.from_frames([loaded, loaded])
    # the limit follows the pad; raw arrays are checked against normal_range when given
    with pytest.raises(InputError, match=r"taxel \(\d+, \d+\) reads"):
        Tare.from_frames([loaded.forces, loaded.forces], normal_range=pad.normal_range)
    assert Tare.from_frames([loaded.forces] * 2).n_frames == 2  # no full scale: unchecked
    # a raw (uncompensated) harsh sensor at T_ref + 20 K is still an unloaded tare
    sensor = TactileSensor(pad, "harsh", seed=0)
    zero = TactileFrame(np.zeros(pad.shape + (3,)), pad, temperature=313.15)
    tare = Tare.from_frames([sensor.read(zero, timestamp=0.01 * i) for i in range(2)])
    assert np.nanmax(tare.offset[..., 2]) > 0.2 * pad.normal_range  # a 20 % rule would fail
    with pytest.raises(InputError, match="max_normal_fraction"):
        Tare.from_frames([zero, zero], max_normal_fraction=1.5)


def test_nan_frame_is_rejected_with_a_reason():
    f = np.full((16, 16, 3), np.nan)
    with pytest.raises(FrameRejectedError, match="dropped frame: 256 of 256 taxels NaN"):
        measure_contact(f, pitch=PITCH)
    with pytest.raises(FrameRejectedError, match="no contact"):
        measure_contact(np.zeros((16, 16, 3)), pitch=PITCH)


def test_bad_inputs_name_the_argument():
    with pytest.raises(ShapeError, match="frame"):
        measure_contact(np.zeros((16, 16)), pitch=PITCH)
    with pytest.raises(InputError, match="pitch"):
        measure_contact(np.zeros((16, 16, 3)))
    f, _ = _strip_frame()
    with pytest.raises(InputError, match="crosstalk"):
        measure_contact(f, pitch=PITCH, crosstalk=0.5)
    with pytest.raises(InputError, match="frames"):
        Tare.from_frames([np.zeros((16, 16, 3))])


def _conforming_frame(angle=0.4, half_width=1.5e-3, u=(0.004, -0.002), omega=0.3, slope=1.0):
    """A line contact whose traction also follows its curved surface: the conforming
    traction ``p·tan θ`` across the axis with ``tan θ = slope·η/half_width`` (odd in
    ``η``: no net force, no torsion) plus the rigid stick field of :func:`_strip_frame`."""
    over = 9
    n = 16 * over
    xf = (np.arange(n) - 0.5 * (n - 1)) * PITCH / over
    X, Y = np.meshgrid(xf, xf)
    a = np.array([np.cos(angle), np.sin(angle)])
    b = np.array([-a[1], a[0]])
    eta = b[0] * X + b[1] * Y
    inside = np.abs(eta) <= half_width
    p = np.where(inside, 0.1 * (1.0 - (eta / half_width) ** 2), 0.0)
    conf = p * slope * eta / half_width
    fine = np.zeros((n, n, 3))
    fine[..., 2] = p
    fine[..., 0] = conf * b[0] + np.where(inside, u[0] - omega * Y, 0.0)
    fine[..., 1] = conf * b[1] + np.where(inside, u[1] + omega * X, 0.0)
    return fine.reshape(16, over, 16, over, 3).mean(axis=(1, 3))


def test_pivot_takes_the_lever_away_from_a_filled_rim_taxel():
    f = _conforming_frame()
    X, Y = _grid()
    F_true = f[..., :2].sum(axis=(0, 1))
    M_true = float(np.sum(X * f[..., 1] - Y * f[..., 0]))
    ref = measure_contact(f, pitch=PITCH, noise_std=0.0)
    assert ref.torsion_origin == pytest.approx(M_true, rel=1e-9)
    # without filled taxels the pivot is the contact centre and the identity is exact
    p = ref.pivot
    assert ref.pivot_torsion + p[0] * F_true[1] - p[1] * F_true[0] == pytest.approx(M_true)
    # kill the contact taxel farthest out along the line (on the pad's rim)
    cand = np.argwhere(ref.strip & (f[..., 2] > 0.02))
    r, c = max(cand, key=lambda rc: X[rc[0], rc[1]] ** 2 + Y[rc[0], rc[1]] ** 2)
    g = f.copy()
    g[r, c] = np.nan
    m = measure_contact(g, pitch=PITCH, noise_std=0.0)
    assert m.n_imputed == 1
    p = m.pivot
    M_pivot = m.pivot_torsion + p[0] * F_true[1] - p[1] * F_true[0]
    err_sum = abs(m.torsion_origin - M_true)
    err_pivot = abs(M_pivot - M_true)
    # the pivot sits on the axis at the dead taxel: only its along-axis error × η remains
    lever = np.hypot(X[r, c], Y[r, c])
    assert np.hypot(*(p - [X[r, c], Y[r, c]])) < lever
    assert err_pivot < 0.25 * err_sum, (err_pivot, err_sum)
    assert m.pivot_torsion_bias_std > 0.0
    assert ref.axis_bias_std == 0.0  # no filled taxels, no static axis error


def _double_line_frame(angle, gap=3.5e-3, half_width=1.3e-3, over=9):
    """Two parallel line contacts ``±gap`` [m] off the axis (a fluted handle pressed
    across a flute): wider than long inside the moment window."""
    n = 16 * over
    xf = (np.arange(n) - 0.5 * (n - 1)) * PITCH / over
    X, Y = np.meshgrid(xf, xf)
    eta = -np.sin(angle) * X + np.cos(angle) * Y
    fine = np.zeros((n, n, 3))
    for e0 in (-gap, gap):
        d = (eta - e0) / half_width
        fine[..., 2] += np.where(np.abs(d) <= 1.0, 0.1 * (1.0 - d * d), 0.0)
    return fine.reshape(16, over, 16, over, 3).mean(axis=(1, 3))


@pytest.mark.parametrize("angle", [0.2, -0.9, 1.3])
def test_wide_double_line_axis_with_dead_taxels(angle):
    f = _double_line_frame(angle)
    rng = np.random.default_rng(4)
    g = f.copy()
    g[rng.random((16, 16)) < 0.05] = np.nan
    for frame in (f, g):
        m = measure_contact(frame, pitch=PITCH, noise_std=0.0)
        err = (m.axis_angle - angle + np.pi / 2) % np.pi - np.pi / 2
        assert abs(err) < np.deg2rad(0.5), np.rad2deg(err)
        assert (m.axis_bias_std > 0.0) == (m.n_imputed > 0)


_FIELDS = [
    "axis_angle",
    "axis_std",
    "centre_of_pressure",
    "normal_force",
    "shear_force",
    "shear_force_std",
    "torsion_origin",
    "torsion",
    "torsion_std",
    "torsion_bias_std",
    "torsion_capacity",
    "n_strip",
    "n_imputed",
    "valid_fraction",
    "noise_std",
    "shear_field",
    "strip",
    "axis_bias_std",
    "pivot",
    "pivot_torsion",
    "pivot_torsion_std",
    "pivot_torsion_bias_std",
]


def _assert_same(a, b, rel=1e-12):
    for name in _FIELDS:
        va = np.asarray(getattr(a, name), dtype=float)
        vb = np.asarray(getattr(b, name), dtype=float)
        scale = max(float(np.abs(va).max()), 1e-300)
        assert np.abs(va - vb).max() <= rel * scale, (name, va, vb)


def test_batched_frames_equal_one_by_one_measurements():
    from tactile_grasp.estimation import measure_contacts

    rng = np.random.default_rng(11)
    frames = []
    for angle, hw in ((0.4, 1.5e-3), (-1.0, 1.1e-3), (0.2, 0.0)):
        f = _conforming_frame(angle=angle) if hw else _double_line_frame(angle)
        f = f + 0.002 * rng.standard_normal(f.shape)
        f[rng.random((16, 16)) < 0.05] = np.nan
        frames.append(f)
    # a dropped frame in the batch is rejected alone
    frames.insert(1, np.full((16, 16, 3), np.nan))
    one = []
    for f in frames:
        try:
            one.append(measure_contact(f, pitch=PITCH, noise_std=0.002, crosstalk=0.01))
        except FrameRejectedError as exc:
            one.append(exc)
    # each call keeps its fills to itself: both orders get the same weights
    many = measure_contacts(frames, pitch=PITCH, noise_std=0.002, crosstalk=0.01)
    assert len(many) == len(frames)
    assert isinstance(many[1], FrameRejectedError) and "dropped frame" in many[1].reason
    for a, b in zip(one, many):
        if isinstance(a, FrameRejectedError):
            assert isinstance(b, FrameRejectedError) and a.reason == b.reason
        else:
            assert a.n_imputed > 0
            _assert_same(a, b)
    with pytest.raises(InputError, match="tares"):
        measure_contacts(frames, [None], pitch=PITCH)


def _fill_fixture(seed=5, angle=0.3, cx=0.4e-3, cy=-0.7e-3):
    """A strip, its dead taxels and their fill (real local fits) on the 16 x 16 grid."""
    from tactile_grasp.estimation import measure as M

    g = M._grid(16, 16, PITCH)
    xi, eta = M._xi_eta(angle, cx, cy, g)
    region = np.abs(eta) <= 3e-3
    idx = np.flatnonzero(region)
    bad = idx[[4, 19, 40, 41, 63]]
    good = np.setdiff1d(idx, bad)
    wmat, dmat, design, ainv = M._fill_weights(xi, eta, bad, good, PITCH)
    fill = M._Fill((angle, cx, cy, 3e-3), bad, good, wmat, g, dmat, design, ainv)
    return M, g, xi, eta, region, bad, good, fill


def _local_fit_residual_var(xi, eta, b, good, y, h):
    """Reference of one filled taxel's residual variance: the weighted least-squares fit
    of the fill's model (basis 1, s, d|eta|, s d|eta|, d xi; weights exp(-(d|eta|/h)^2);
    the fill's ridge on the asymmetry terms) done with numpy."""
    from tactile_grasp.estimation import measure as M

    de = (np.abs(eta[good]) - abs(eta[b])) / PITCH
    dx = (xi[good] - xi[b]) / PITCH
    sg = np.where(eta[good] * (1.0 if eta[b] >= 0 else -1.0) >= 0, 1.0, -1.0)
    w = np.exp(-((de / h) ** 2))
    X = np.stack([np.ones_like(de), sg, de, sg * de, dx], axis=1)
    reg = np.array([1e-9, M.IMPUTE_RIDGE, 1e-9, M.IMPUTE_RIDGE, 1e-9]) * w.sum()
    beta = np.linalg.solve(X.T @ (w[:, None] * X) + np.diag(reg), X.T @ (w * y))
    r = y - X @ beta
    neff = w.sum() ** 2 / np.sum(w * w)
    return np.sum(w * r * r) / w.sum() * neff / max(neff - 5.0, 1.0)


def test_fill_residual_scatter_matches_a_numpy_weighted_least_squares():
    """The compiled residual variance of each fill's local fit (along and across the
    axis) against the same fit done with numpy."""
    M, g, xi, eta, region, bad, good, fill = _fill_fixture()
    rng = np.random.default_rng(2)
    F = rng.standard_normal((3, g.n)) * 0.01
    ca, sa = np.cos(0.3), np.sin(0.3)
    got = M._k.fill_residuals(F, good, fill.design, fill.ainv, ca, sa)
    f_xi, f_eta = ca * F[0] + sa * F[1], ca * F[1] - sa * F[0]
    for t, b in enumerate(bad):
        de = (np.abs(eta[good]) - abs(eta[b])) / PITCH
        h = _fill_h(fill, t, de)  # the fill's kernel width: a doubling of IMPUTE_H
        assert np.log2(h / M.IMPUTE_H) == pytest.approx(round(np.log2(h / M.IMPUTE_H)))
        assert got[t, 0] == pytest.approx(_local_fit_residual_var(xi, eta, b, good, f_xi[good], h))
        assert got[t, 1] == pytest.approx(_local_fit_residual_var(xi, eta, b, good, f_eta[good], h))


def _fill_h(fill, t, de):
    """The kernel width [pitch] behind fill ``t``'s weights (one weight inverts it)."""
    w = fill.design[t, :, 0]
    i = int(np.argmax((w < 0.9) & (w > 1e-3)))
    return abs(de[i]) / np.sqrt(-np.log(w[i]))


def test_fill_residual_scatter_predicts_the_fill_error_on_a_rough_profile():
    """Sub-taxel structure the fill's model cannot follow (a static roughness of std
    tau on every taxel, as the taxel sampling of a line thinner than the pitch makes)
    shows in the local fit's residuals: over many roughness draws the fill errors'
    mean square matches the predicted variance (plus the fitted value's own spread),
    within 30 %."""
    M, g, xi, eta, region, bad, good, fill = _fill_fixture()
    rng = np.random.default_rng(11)
    ca, sa = np.cos(0.3), np.sin(0.3)
    tau = 2e-3
    smooth = 0.05 - 8.0 * np.abs(eta) + 0.3 * xi  # [N]: even in eta, a trend along
    err2, pred = [], []
    for _ in range(300):
        f_eta = smooth + tau * rng.standard_normal(g.n)
        F = np.zeros((3, g.n))
        F[0], F[1] = -sa * f_eta, ca * f_eta  # across the axis only
        filled = fill.wmat @ f_eta[good]
        err2.append((filled - f_eta[bad]) ** 2)
        pred.append(M._k.fill_residuals(F, good, fill.design, fill.ainv, ca, sa)[:, 1])
    err2, pred = np.mean(err2, axis=0), np.mean(pred, axis=0)
    spread = tau**2 * np.sum(fill.wmat**2, axis=1)  # the filled value's own noise
    ratio = err2 / (pred + spread)
    assert np.all((ratio > 0.7) & (ratio < 1.3)), ratio


def test_filled_taxel_terms_match_the_array_formulas():
    """The per-taxel loop of ``_filled_terms`` against the module docstring's sums: a
    filled shear component's static variance is the larger of its relative floor and
    its local fit's residual scatter beyond the white noise."""
    M, g, xi_g, eta_g, region, bad, good, fill = _fill_fixture()
    rng = np.random.default_rng(5)
    F = rng.standard_normal((3, 256)) * 0.01
    wxe = rng.standard_normal(256) * 1e-6
    strip = rng.random(256) < 0.7
    strip[bad[0]] = False
    strip[bad[1:]] = True
    ca, sa, cx, cy = np.cos(0.3), np.sin(0.3), 0.4e-3, -0.7e-3
    shrink_n = 3e-6
    fill.dmat[:] = 0.0  # no line-position term here (its own test below)
    res = M._k.fill_residuals(F, good, fill.design, fill.ainv, ca, sa)
    noise_var = 0.5 * np.median(res)
    axis_b, var_b, xi_p, var_p = M._filled_terms(
        fill, F, wxe, strip, ca, sa, cx, cy, shrink_n, g, noise_var
    )
    rel = g.impute_rel[bad]
    fx, fy, fn = F[:, bad]
    x, y = g.x[bad], g.y[bad]
    f_xi, f_eta = ca * fx + sa * fy, ca * fy - sa * fx
    e_xi = np.maximum((rel * f_xi) ** 2, res[:, 0] - noise_var)
    e_eta = np.maximum((rel * f_eta) ** 2, res[:, 1] - noise_var)
    assert np.any(res[:, 1] - noise_var > (rel * f_eta) ** 2)  # both branches taken
    assert np.any(res[:, 1] - noise_var < (rel * f_eta) ** 2)
    v_fx, v_fy = ca**2 * e_xi + sa**2 * e_eta, sa**2 * e_xi + ca**2 * e_eta
    assert axis_b == pytest.approx(np.sqrt(np.sum((wxe[bad] * rel * np.maximum(fn, 0)) ** 2)))
    assert var_b == pytest.approx(np.sum(y**2 * v_fx + x**2 * v_fy))
    k = strip[bad]
    xi = ca * x + sa * y - (ca * cx + sa * cy)
    eta = ca * y - sa * x - (ca * cy - sa * cx)
    wb = e_eta[k] + 1e-30
    xi_ref = np.sum(wb * xi[k]) / (np.sum(wb) + shrink_n / M.PIVOT_FRAMES)
    assert xi_p == pytest.approx(xi_ref, rel=1e-12)
    ref = np.sum((xi[k] - xi_ref) ** 2 * e_eta[k] + eta[k] ** 2 * e_xi[k])
    assert var_p == pytest.approx(ref, rel=1e-12)


def test_fast_built_results_carry_every_field():
    """The hot path builds its frozen results without ``__init__``: all fields set."""
    from dataclasses import fields

    from tactile_grasp.estimation import (
        ContactMeasurement,
        ObjectFilter,
        PadContext,
        PoseObservation,
        SlipDetector,
        SlipStatus,
        observe_pad,
    )
    from tactile_grasp.estimation.filter import ObjectEstimate

    f = _conforming_frame()
    m = measure_contact(f, pitch=PITCH, noise_std=0.001)
    ob = observe_pad(m, PadContext((0.0, -1.0)), mass=0.02)
    st = SlipDetector(0.5).update(m)
    flt = ObjectFilter()
    flt.update(ob)
    for obj, cls in (
        (m, ContactMeasurement),
        (ob, PoseObservation),
        (st, SlipStatus),
        (flt.estimate, ObjectEstimate),
    ):
        assert set(vars(obj)) == {fl.name for fl in fields(cls)}, cls.__name__


def test_gradient_axis_sensitivity_matches_finite_differences():
    from tactile_grasp.estimation._kernels import gradient_axis

    f = _double_line_frame(0.4)
    p = np.maximum(f[..., 2], 0.0).ravel()
    X, Y = _grid()
    win = np.maximum(1.0 - (X**2 + Y**2).ravel() / 5e-3**2, 0.0) ** 2
    valid = np.ones(256, bool)
    valid[[40, 41, 130]] = False
    th, sens = gradient_axis(p, win, valid, 16, 16)
    h = 1e-7
    for i in (37, 60, 101, 118, 130, 200):
        q = p.copy()
        q[i] += h
        fd = (gradient_axis(q, win, valid, 16, 16)[0] - th) / h
        assert fd == pytest.approx(sens[i], rel=1e-4, abs=1e-3)
    # a taxel inside a 3 x 3 dead block is a tap only of gradients that touch the block
    # with a difference tap: it cannot move the angle at all
    block = np.zeros((16, 16), bool)
    block[8:11, 7:10] = True  # centred on taxel (9, 8) = 152
    v2 = ~block.ravel()
    th2, sens2 = gradient_axis(p, win, v2, 16, 16)
    assert sens2[152] == 0.0
    q = p.copy()
    q[152] += 1.0
    assert gradient_axis(q, win, v2, 16, 16)[0] == th2
    assert gradient_axis(q, win, valid, 16, 16)[0] != th  # ... which a valid one does


@pytest.mark.parametrize("tilt", [-0.45, -0.1, 0.2, 0.5])
def test_fluted_handle_axis_on_ideal_simulator_frames(tilt):
    """A fluted handle across the pad: a near-square contact whose windowed moments are
    nearly isotropic, so the angle comes from the Sobel structure tensor. On ideal
    frames it holds the simulator's axis to 0.1° (the moments' eigenvector was off by
    up to 0.64°, plain central differences by up to 1.9°)."""
    from tactile_grasp.estimation.evaluate import build_scene

    sc = build_scene(
        "screwdriver", surface="handle_flute", offset=-0.02, tilt=tilt, gravity_angle=-1.0 + tilt
    )
    fr = sc.frames[0]
    m = measure_contact(fr)
    err = (m.axis_angle - fr.truth.axis_angle + np.pi / 2) % np.pi - np.pi / 2
    assert abs(np.rad2deg(err)) < 0.1, np.rad2deg(err)


def test_gradient_axis_std_matches_the_scatter_under_noise(monkeypatch):
    """Fluted handle (gradient path): the propagated σ_θ equals the angle scatter of
    noisy frames within sampling error (300 frames: ±~10 %)."""
    from tactile_grasp.estimation import measure as measure_mod
    from tactile_grasp.estimation.evaluate import build_scene

    fr = build_scene("screwdriver", surface="handle_flute", offset=-0.02, tilt=0.3).frames[0]
    f = np.asarray(fr.forces)
    truth = fr.truth.axis_angle
    sig = 0.01  # the default pad's normal-force noise [N]
    rng = np.random.default_rng(11)
    ang, pred = [], []
    for _ in range(300):
        m = measure_contact(f + rng.normal(0.0, sig, f.shape), pitch=PITCH, noise_std=sig)
        ang.append((m.axis_angle - truth + np.pi / 2) % np.pi - np.pi / 2)
        pred.append(m.axis_std)
    ratio = np.std(ang) / np.median(pred)
    assert 0.75 < ratio < 1.33, (np.std(ang), np.median(pred))
    # it is the gradient path: the moments' eigenvector gives another angle
    ref = measure_contact(f, pitch=PITCH, noise_std=sig)
    monkeypatch.setattr(measure_mod, "GRADIENT_MAX_ANISOTROPY", 0.0)
    assert measure_contact(f, pitch=PITCH, noise_std=sig).axis_angle != ref.axis_angle


def test_fill_value_and_slope_are_exact_on_a_linear_even_profile():
    """A field linear in |η| (even across the line, any offset along it) is inside the
    fill's model: the filled value and the fit's slope in |η| (the line-position term
    of the fill uncertainty) come out exact."""
    from tactile_grasp.estimation import measure as M

    g = M._grid(16, 16, PITCH)
    angle, cx, cy = 0.37, 0.3e-3, -0.2e-3
    xi, eta = M._xi_eta(angle, cx, cy, g)
    A, B = 0.2, -0.05 / PITCH  # [N], [N/m]
    field = A + B * np.abs(eta) + 0.01 * xi / PITCH  # plus a linear trend along the line
    region = np.abs(eta) <= 3e-3
    bad = np.flatnonzero(region)[[5, 20, 41]]
    good = np.setdiff1d(np.flatnonzero(region), bad)
    wmat, dmat, _, _ = M._fill_weights(xi, eta, bad, good, PITCH)
    assert wmat @ field[good] == pytest.approx(field[bad], rel=1e-6)
    assert dmat @ field[good] == pytest.approx(np.full(bad.size, B * PITCH), rel=1e-6)


def test_thin_line_axis_averages_taxel_aliasing_over_the_inscribed_window():
    # Torx-key pinches (lobes and the valley's double line, thinner than the pitch) on
    # ideal simulator frames: the axis comes from the windowed moments, whose taxel
    # aliasing only a long stretch of line averages out. With the pad's inscribed
    # circle (8 mm) as window: mean 0.25°, 90th percentile 0.75° on these 30 scenes;
    # the 7 mm window of before gave 0.36° and 1.15°.
    from tactile_grasp.estimation.evaluate import make_scene
    from tactile_grasp.sensor import PadSimulator

    sim = PadSimulator("fingertip_16x16", warm_start=True)
    err = []
    for j in range(30):
        rng = np.random.default_rng(np.random.SeedSequence([4, 7, 2, j]))
        fr = make_scene("star_key", rng, sim).frames[0]
        m = measure_contact(fr, noise_std=1e-4)
        d = np.rad2deg(m.axis_angle - fr.truth.axis_angle)
        err.append(abs((d + 90.0) % 180.0 - 90.0))
    assert np.mean(err) <= 0.3
    assert np.percentile(err, 90) <= 0.9


# --- grip reference and the shear's crosstalk -----------------------------------------


def _flat_tare(shape=(16, 16, 3), sigma=1e-4, n=200):
    return Tare(offset=np.zeros(shape), noise_std=np.full(3, sigma), n_frames=n)


def test_grip_reference_takes_the_conforming_traction_out_of_the_torsion():
    """The hold = grip (conforming traction, odd across the line) + the load's rigid
    stick field; with three dead taxels along the line the fill of the conforming part
    errs, and only the grip-referenced torsion matches the load's analytic torsion."""
    angle, u, omega = 0.4, (0.004, -0.002), 0.3
    hold = _conforming_frame(angle=angle, u=u, omega=omega, slope=1.5)
    grip = _conforming_frame(angle=angle, u=(0.0, 0.0), omega=0.0, slope=1.5)
    load = hold[..., :2] - grip[..., :2]
    X, Y = _grid()
    M_load = float(np.sum(X * load[..., 1] - Y * load[..., 0]))
    F_load = load.sum(axis=(0, 1))
    a = np.array([np.cos(angle), np.sin(angle)])
    xi = a[0] * X + a[1] * Y
    eta = -a[1] * X + a[0] * Y
    dead = np.zeros((16, 16), bool)
    for x0 in (-6e-3, -1.2e-3, 4.5e-3):  # along the line, one taxel off it each
        k = np.argmin((xi - x0) ** 2 + (eta - 0.6e-3) ** 2)
        dead.flat[k] = True
    h, g = hold.copy(), grip.copy()
    h[dead] = np.nan
    g[dead] = np.nan
    tare = _flat_tare()
    with_grip = tare.with_grip([g, g])
    m0 = measure_contact(h, tare, pitch=PITCH)
    m1 = measure_contact(h, with_grip, pitch=PITCH)
    assert m1.n_imputed == 3
    assert m1.shear_force == pytest.approx(F_load, rel=0.02)

    def about_origin(m):  # the pose observation's torsion: about the pivot, load known
        p = m.pivot
        return m.pivot_torsion + p[0] * F_load[1] - p[1] * F_load[0]

    err0 = abs(about_origin(m0) - M_load)
    err1 = abs(about_origin(m1) - M_load)
    assert err1 < 0.01 * abs(M_load), (err1, M_load)
    assert err1 < 0.2 * err0, (err1, err0)
    # the grip's contact holds the line; the wrench strip is that contact
    assert with_grip.grip_contact[(grip[..., 2] > 1e-3) & ~dead].all()
    assert not with_grip.grip_contact[np.abs(eta) > 2.6e-3].any()


def test_grip_reference_subtracts_its_shear_and_the_tares_normal():
    rng = np.random.default_rng(3)
    off = rng.normal(0.0, 0.01, (16, 16, 3))
    tare = Tare(offset=off, noise_std=np.full(3, 0.005), n_frames=200)
    assert tare.subtracted is tare.offset and tare.shear_frames == 200
    f, _ = _strip_frame()
    frames = [off + f + rng.normal(0.0, 0.005, f.shape) for _ in range(50)]
    g = tare.with_grip(frames)
    assert g.grip_frames == 50 and g.shear_frames == 50 and g.n_frames == 200
    sub = g.subtracted
    assert sub[..., 2] == pytest.approx(off[..., 2])
    assert sub[..., :2] == pytest.approx(np.mean(frames, axis=0)[..., :2])
    assert g.without_grip().grip is None
    assert g.without_grip().subtracted is off
    assert tare.without_grip() is tare


def test_grip_reference_bad_input_names_the_argument():
    tare = _flat_tare(sigma=0.005)
    f, _ = _strip_frame()
    with pytest.raises(InputError, match="at least 2 grip frames"):
        tare.with_grip([f])
    with pytest.raises(InputError, match="shape"):
        tare.with_grip([f[:8], f[:8]])
    bad = f.copy()
    bad[3, 3, 0] = np.inf
    with pytest.raises(InputError, match="inf"):
        tare.with_grip([bad, f])
    # unloaded frames passed by mistake: no contact
    zero = np.random.default_rng(1).normal(0.0, 0.005, (5, 16, 16, 3))
    with pytest.raises(InputError, match="gripping the object"):
        tare.with_grip(list(zero))


def _neighbour_mix(s, c):
    nb = np.zeros_like(s)
    nb[1:] += s[:-1]
    nb[:-1] += s[1:]
    nb[:, 1:] += s[:, :-1]
    nb[:, :-1] += s[:, 1:]
    return s + c * nb


def test_shear_unmixing_matches_a_dense_solve_with_dead_taxels():
    from tactile_grasp.estimation import _kernels as K
    from tactile_grasp.estimation.measure import UNMIX_TOL, _unmix_steps

    rng = np.random.default_rng(7)
    n = 16
    valid = rng.random((n, n)) > 0.1
    idx = -np.ones((n, n), int)
    idx[valid] = np.arange(valid.sum())
    for c in (0.01, 0.05, 0.2):
        s = rng.normal(0.0, 1.0, (n, n, 3))
        s[~valid] = 0.0
        # dense system over the valid taxels: m = (I + c N) s, dead ones count zero
        A = np.eye(valid.sum())
        for r, q in zip(*np.nonzero(valid)):
            for dr, dq in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                rr, qq = r + dr, q + dq
                if 0 <= rr < n and 0 <= qq < n and valid[rr, qq]:
                    A[idx[r, q], idx[rr, qq]] = c
        m = np.zeros_like(s)
        m[valid] = A @ s[valid]
        F = np.ascontiguousarray(m.reshape(-1, 3).T)
        K.unmix_shear(F, valid.ravel(), n, n, c, _unmix_steps(c))
        got = F[:2].T.reshape(n, n, 2)
        exact = np.linalg.solve(A, m[valid][:, :2])
        err = np.abs(got[valid] - exact).max() / np.abs(exact).max()
        assert err <= UNMIX_TOL, (c, err)
        assert np.all(got[~valid] == 0.0)
        assert F[2] == pytest.approx(m[..., 2].ravel())  # the normal row untouched


def test_dead_taxels_spill_is_taken_out_after_their_fill():
    """The sensor mixes the crosstalk before it flags dead taxels: a dead taxel's share
    stays in its neighbours, and comes out with its filled value."""
    f, _ = _strip_frame(angle=0.25)
    c = 0.04
    mixed = _neighbour_mix(f, c)
    X, Y = _grid()
    ref = measure_contact(f, pitch=PITCH, noise_std=0.0)
    on = np.argwhere(ref.strip & (f[..., 2] > 0.05))
    g = mixed.copy()
    for r, q in on[:: max(1, len(on) // 4)][:4]:
        g[r, q] = np.nan
    m = measure_contact(g, pitch=PITCH, noise_std=0.0, crosstalk=c)
    assert m.n_imputed == 4
    # against the same dead taxels without crosstalk (the fill's own error taken out)
    dead = np.isnan(g[..., 0])
    h = f.copy()
    h[dead] = np.nan
    m0 = measure_contact(h, pitch=PITCH, noise_std=0.0)
    assert m.shear_force == pytest.approx(m0.shear_force, rel=2e-3)
    err_new = abs(m.torsion_origin / m0.torsion_origin - 1.0)
    # unmixed before the fill, the dead taxels' spill stays in their neighbours
    from tactile_grasp.estimation import _kernels as K
    from tactile_grasp.estimation.measure import _unmix_steps

    F = np.ascontiguousarray(np.where(dead[..., None], 0.0, g).reshape(-1, 3).T)
    K.unmix_shear(F, (~dead).ravel(), 16, 16, c, _unmix_steps(c))
    u = F.T.reshape(16, 16, 3).copy()
    u[dead] = np.nan
    old = measure_contact(u, pitch=PITCH, noise_std=0.0)
    err_old = abs(old.torsion_origin / m0.torsion_origin - 1.0)
    assert err_new < 0.03 and err_new < 0.5 * err_old, (err_new, err_old)


def test_shear_crosstalk_is_unmixed_before_a_narrow_strip(monkeypatch):
    """Scaling the sums by 1/(1 + 4c) is exact only where the strip holds the spill;
    unmixing the shear taxel by taxel is exact for any strip."""
    import tactile_grasp.estimation.measure as M

    f, _ = _strip_frame(angle=0.25)
    c = 0.02
    mixed = _neighbour_mix(f, c)
    ref = measure_contact(f, pitch=PITCH, noise_std=0.0)
    monkeypatch.setattr(M, "STRIP_MARGIN", 0.0)
    narrow = measure_contact(f, pitch=PITCH, noise_std=0.0)
    m1 = measure_contact(mixed, pitch=PITCH, noise_std=0.0, crosstalk=c)
    assert m1.torsion_origin == pytest.approx(narrow.torsion_origin, rel=2e-4)
    assert m1.shear_force == pytest.approx(narrow.shear_force, rel=2e-4)
    # the former correction: the mixed field's sums over the same strip over 1 + 4c
    m2 = measure_contact(mixed, pitch=PITCH, noise_std=0.0)
    assert m2.n_strip == m1.n_strip
    assert abs(m2.torsion_origin / (1.0 + 4.0 * c) / narrow.torsion_origin - 1.0) > 5e-3
    assert ref.n_strip > narrow.n_strip


def _scaled_grip(scale, angle=0.4):
    """Grip frames of :func:`_conforming_frame` at ``scale`` times the pressure (and so
    the conforming traction), without the load."""
    return scale * _conforming_frame(angle=angle, u=(0.0, 0.0), omega=0.0, slope=1.5)


def test_grip_force_change_scales_or_drops_the_reference():
    hold = _conforming_frame(angle=0.4, u=(0.004, -0.002), omega=0.3, slope=1.5)
    load = hold[..., :2] - _scaled_grip(1.0)[..., :2]
    X, Y = _grid()
    M_load = float(np.sum(X * load[..., 1] - Y * load[..., 0]))
    tare = _flat_tare()
    # 3 % softer grip: within GRIP_FORCE_TOL, the conforming part scaled (exact here)
    g97 = _scaled_grip(0.97)
    m = measure_contact(hold, tare.with_grip([g97, g97]), pitch=PITCH)
    g100 = _scaled_grip(1.0)
    matched = measure_contact(hold, tare.with_grip([g100, g100]), pitch=PITCH)
    assert m.grip_referenced
    assert m.torsion_origin == pytest.approx(matched.torsion_origin, rel=1e-6)
    assert matched.torsion_origin == pytest.approx(M_load, rel=0.01)
    # 10 % softer: beyond the tolerance, the unloaded tare's shear (no grip)
    g90 = _scaled_grip(0.9)
    m90 = measure_contact(hold, tare.with_grip([g90, g90]), pitch=PITCH)
    plain = measure_contact(hold, tare, pitch=PITCH)
    assert not m90.grip_referenced and not plain.grip_referenced
    assert m90.torsion_origin == pytest.approx(plain.torsion_origin, rel=1e-9)


def test_grip_force_tolerance_covers_the_force_ratios_noise():
    """A 7.5 % force ratio is beyond GRIP_FORCE_TOL, but not beyond 3 sigma of the
    ratio's white noise of a noisy sensor: the reference stays (before, a fixed 5 %
    dropped it on noise at 5 % white noise); on a quiet sensor it goes, and on the
    noisy one a 43 % change still drops it."""
    import tactile_grasp.estimation.measure as M

    hold = _conforming_frame(angle=0.4, u=(0.004, -0.002), omega=0.3, slope=1.5)
    g93 = _scaled_grip(0.93)
    left = hold[..., :2] - g93[..., :2]  # the load and 7 % of the conforming traction
    X, Y = _grid()
    M_left = float(np.sum(X * left[..., 1] - Y * left[..., 0]))
    sigma = 0.0125  # the normal force's white noise per taxel [N]
    noisy = _flat_tare(sigma=sigma).with_grip([g93] * 200)
    idx, ref, _ = noisy.grip_tables
    sd_ratio = sigma * np.sqrt(idx.size) / ref.sum()
    ratio = 1.0 / 0.93
    assert M.GRIP_FORCE_TOL < ratio - 1.0 < 3.0 * sd_ratio  # the case
    m = measure_contact(hold, noisy, pitch=PITCH)
    assert m.grip_referenced
    # measured against the grip (the 2 % its noisy threshold leaves out of the strip);
    # against the unloaded tare it reads the whole conforming traction, 2.4 x that
    assert m.torsion_origin == pytest.approx(M_left, rel=0.03)
    quiet = _flat_tare(sigma=1e-4).with_grip([g93] * 200)
    q = measure_contact(hold, quiet, pitch=PITCH)
    assert not q.grip_referenced
    assert q.torsion_origin > 2.0 * M_left
    g70 = _scaled_grip(0.7)
    assert 1.0 / 0.7 - 1.0 > 3.0 * sd_ratio
    far = _flat_tare(sigma=sigma).with_grip([g70] * 200)
    assert not measure_contact(hold, far, pitch=PITCH).grip_referenced


def test_a_wide_grip_contact_sums_the_hold_wrench_over_all_of_it():
    """A fluted handle's wide, low-pressure contact (30 mN a taxel over 12 x 12, two
    ridge rows at 100 mN) read at 25 mN of white noise: only the ridges pass the
    hold's 3-sigma threshold, and the strip about them held half the load's force and
    31 % of its torsion. The grip's contact (the mean of 200 frames) holds the whole
    block; the load's sums over it are exact."""
    X, Y = _grid()
    block = np.zeros((16, 16), bool)
    block[2:14, 2:14] = True
    grip = np.zeros((16, 16, 3))
    grip[..., 2] = np.where(block, 0.03, 0.0)
    grip[7:9, 2:14, 2] = 0.1
    hold = grip.copy()  # + the load's rigid stick shear over the contact
    hold[..., 0] = np.where(block, 0.004 / 144 - 0.015 * Y, 0.0)
    hold[..., 1] = np.where(block, -0.002 / 144 + 0.015 * X, 0.0)
    M_load = float(np.sum(X * hold[..., 1] - Y * hold[..., 0]))
    tare = _flat_tare(sigma=0.025).with_grip([grip] * 200)
    assert tare.grip_contact.sum() == 144
    m = measure_contact(hold, tare, pitch=PITCH)
    assert m.grip_referenced
    assert m.shear_force == pytest.approx([0.004, -0.002], rel=1e-9)
    assert m.torsion_origin == pytest.approx(M_load, rel=1e-9)
    assert tare.grip_half_width == pytest.approx(5.5)  # [pitch]: 12 taxels across
    line = _flat_tare().with_grip([_scaled_grip(1.0)] * 2)
    assert line.grip_half_width < 3.0  # a line's grip contact keeps its strip rule


def test_grip_half_width_of_an_empty_grip_contact_is_nan():
    """A Tare built with a grip reference whose contact holds no taxel: its half-width
    is NaN, as without a contact (numpy's zero-size max raised a ValueError), and a
    hold measured against it reads as against the unloaded tare."""
    base = _flat_tare()
    tare = Tare(
        offset=base.offset,
        noise_std=base.noise_std,
        n_frames=base.n_frames,
        grip=np.zeros((16, 16, 2)),
        grip_frames=3,
        grip_contact=np.zeros((16, 16), bool),
        grip_load=np.zeros((16, 16)),
    )
    assert np.isnan(tare.grip_half_width)
    assert np.isnan(base.grip_half_width)
    hold = _conforming_frame(angle=0.4, u=(0.004, -0.002), omega=0.3, slope=1.5)
    m = measure_contact(hold, tare, pitch=PITCH)
    plain = measure_contact(hold, base, pitch=PITCH)
    assert not m.grip_referenced
    assert m.torsion_origin == pytest.approx(plain.torsion_origin, rel=1e-12)


def test_far_noise_in_the_grip_does_not_widen_the_wrench_strip(monkeypatch):
    import tactile_grasp.estimation.measure as M

    grip = _scaled_grip(1.0)
    hold = _conforming_frame(angle=0.4, u=(0.004, -0.002), omega=0.3, slope=1.5)
    tare = Tare(offset=np.zeros((16, 16, 3)), noise_std=np.full(3, 0.005), n_frames=200)
    clean = tare.with_grip([grip, grip])
    bumped = grip.copy()
    bumped[0, 15, 2] += 0.03  # one taxel far away, lifted by noise or drift (8 white sigma)
    spur = tare.with_grip([bumped, bumped])
    assert not spur.grip_contact[0, 15]
    a = measure_contact(hold, clean, pitch=PITCH)
    b = measure_contact(hold, spur, pitch=PITCH)
    assert b.n_strip == a.n_strip
    # offsets drifted since the tare (2 % FS rms per taxel, 2x the white noise): no
    # taxel off the contact joins it (a white-noise threshold alone would take ~16 %
    # of them), the contact keeps most of its taxels
    X, Y = _grid()
    eta = -np.sin(0.4) * X + np.cos(0.4) * Y
    drift = grip.copy()
    drift[..., 2] += np.random.default_rng(2).normal(0.0, 0.01, (16, 16))
    d = tare.with_grip([drift, drift])
    assert not d.grip_contact[np.abs(eta) > 3.0e-3].any()
    assert clean.grip_contact.sum() - 16 <= d.grip_contact.sum() <= clean.grip_contact.sum() + 4
    monkeypatch.setattr(M, "GRIP_PATCH_SIGMA", 0.0)  # every patch kept: far taxels join
    monkeypatch.setattr(M, "_MAD", 0.0)
    assert tare.with_grip([drift, drift]).grip_contact[np.abs(eta) > 3.0e-3].any()


def test_a_dropout_in_one_grip_frame_does_not_kill_the_taxel():
    grip = _scaled_grip(1.0)
    frames = [grip.copy() for _ in range(10)]
    r, q = np.unravel_index(np.argmax(grip[..., 2]), (16, 16))
    frames[3][r, q] = np.nan
    g = _flat_tare().with_grip(frames)
    assert np.isfinite(g.subtracted[r, q]).all() and g.grip_contact[r, q]
    for k in range(6):  # invalid in more than half the frames: invalid
        frames[k][r, q] = np.nan
    assert np.isnan(_flat_tare().with_grip(frames).subtracted[r, q, :2]).all()


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (
            {
                "grip": np.zeros((16, 16, 2)),
                "grip_frames": 2,
                "grip_contact": np.ones((4, 4), bool),
            },
            "grip_contact",
        ),
        (
            {"grip": np.zeros((16, 16, 2)), "grip_frames": 2, "grip_contact": np.ones((16, 16))},
            "grip_contact",
        ),
        ({"grip": np.zeros((16, 16, 2)), "grip_frames": "3"}, "grip_frames"),
        ({"grip": np.zeros((16, 16, 2)), "grip_frames": 2.5}, "grip_frames"),
        ({"grip": np.zeros((4, 4, 2)), "grip_frames": 2}, "grip"),
        ({"grip": np.zeros((16, 16, 2))}, "grip_frames"),
        ({"grip_contact": np.zeros((16, 16), bool), "grip_frames": 7}, "grip_frames"),
        ({"grip_contact": np.zeros((16, 16), bool)}, "grip_contact"),
        (
            {
                "grip": np.zeros((16, 16, 2)),
                "grip_frames": 2,
                "grip_contact": np.ones((16, 16), bool),
                "grip_load": np.zeros((16, 16, 3)),
            },
            "grip_load",
        ),
        (
            {"grip": np.zeros((16, 16, 2)), "grip_frames": 2, "grip_load": np.zeros((16, 16))},
            "grip_load",
        ),
    ],
)
def test_tare_grip_fields_are_checked(kwargs, name):
    with pytest.raises(InputError) as info:
        Tare(offset=np.zeros((16, 16, 3)), noise_std=np.ones(3), n_frames=2, **kwargs)
    assert info.value.argument == name


def test_a_measurement_does_not_depend_on_what_was_measured_before():
    """Dead-taxel fill weights were cached per process and reused for a frame whose
    axis pose lay within the tolerance of an earlier one's: the same frame of a hex
    key measured alone or after a frame of the same sensor 0.15 mm and 0.6 deg away
    differed by 7.9 mN of shear and 17 um of centre of pressure (a README block gave
    -9.54 mm alone and -9.65 mm after another). A call keeps its fills to itself; a
    store passed as ``fills`` is reused, as an estimator's is."""
    from tactile_grasp.estimation import measure_contact
    from tactile_grasp.estimation.measure import fill_cache
    from tactile_grasp.objects import get_object
    from tactile_grasp.sensor import PadSimulator, TactileSensor

    sim = PadSimulator("fingertip_16x16")
    obj = get_object("hex_key")

    def frame(lateral, angle):
        pose = obj.pose_on_pad(offset=0.0, angle=angle, lateral=lateral)
        ideal = sim.simulate(obj, pose, normal_force=5.0, tangential_force=(0.0, 0.2))
        return TactileSensor(sim.pad, "default", seed=4).read(ideal, timestamp=0.5)

    a, b = frame(0.0, 0.30), frame(0.15e-3, 0.31)
    alone = measure_contact(b)
    assert alone.n_imputed > 0  # dead taxels in the strip, filled
    measure_contact(a)
    after = measure_contact(b)
    for f in ("axis_angle", "centre_of_pressure", "shear_force", "torsion"):
        np.testing.assert_array_equal(getattr(after, f), getattr(alone, f))
    # a shared store reuses a's fill for b (within its pose tolerance): b then reads
    # a's weights, close to its own
    store = fill_cache()
    measure_contact(a, fills=store)
    shared = measure_contact(b, fills=store)
    assert not np.array_equal(shared.shear_force, alone.shear_force)
    np.testing.assert_allclose(shared.shear_force, alone.shear_force, atol=0.02)


def test_mixed_batch_keeps_each_frames_timestamp():
    # frames measured one by one (one tared, one not): each result has its own
    # frame's time, not the last frame's (2.0 for both before)
    from tactile_grasp.estimation import measure_contacts
    from tactile_grasp.sensor import TactileFrame, get_pad

    pad = get_pad("fingertip_16x16")
    f, _ = _strip_frame()
    frames = [TactileFrame(f, pad, timestamp=1.0), TactileFrame(f, pad, timestamp=2.0)]
    tare = Tare(offset=np.zeros(f.shape), noise_std=np.full(3, 1e-3), n_frames=10)
    out = measure_contacts(frames, [tare, None], noise_std=1e-3)
    assert [m.timestamp for m in out] == [1.0, 2.0]
