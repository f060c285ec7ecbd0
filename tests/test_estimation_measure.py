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
