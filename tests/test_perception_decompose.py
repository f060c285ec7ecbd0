"""Decomposition of tactile vector arrays (paper Eqs. 5, 6; normal/tangential split)."""

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError, ShapeError
from tactile_grasp.perception.decompose import (
    cartesian_decomposition,
    contact_direction,
    force_on_pad,
    normal_tangential,
    polar_decomposition,
)


def _random_forces(rng, shape=(5, 7)):
    f = rng.normal(size=(*shape, 3))
    f[..., 2] = np.abs(f[..., 2]) + 0.1
    return f


def test_cartesian_reconstructs_components(rng):
    f = _random_forces(rng)
    d = cartesian_decomposition(f)
    np.testing.assert_allclose(d.magnitude, np.linalg.norm(f, axis=-1), rtol=1e-12)
    # Eq. 5: F_i = F cos(theta_i).
    np.testing.assert_allclose(d.magnitude * np.cos(d.theta_x), f[..., 0], atol=1e-12)
    np.testing.assert_allclose(d.magnitude * np.cos(d.theta_y), f[..., 1], atol=1e-12)
    np.testing.assert_allclose(d.magnitude * np.cos(d.theta_z), f[..., 2], atol=1e-12)
    # Direction cosines are a unit vector.
    c = np.cos(np.stack((d.theta_x, d.theta_y, d.theta_z), axis=-1))
    np.testing.assert_allclose(np.linalg.norm(c, axis=-1), 1.0, rtol=1e-12)


def test_cartesian_straight_press_has_zero_theta_z():
    d = cartesian_decomposition([[0.0, 0.0, 2.0]])
    assert d.theta_z[0] == pytest.approx(0.0)
    assert d.theta_x[0] == pytest.approx(np.pi / 2)


def test_polar_reconstructs_force_and_is_orthogonal(rng):
    f = _random_forces(rng)
    r = rng.normal(size=f.shape)
    r /= np.linalg.norm(r, axis=-1, keepdims=True)
    d = polar_decomposition(f, r)
    recon = d.f_r[..., None] * d.r_hat + d.f_theta[..., None] * d.theta_hat
    np.testing.assert_allclose(recon, f, atol=1e-12)
    np.testing.assert_allclose(np.einsum("...i,...i", d.theta_hat, d.r_hat), 0.0, atol=1e-12)
    assert np.all(d.f_theta >= 0)
    np.testing.assert_allclose(np.hypot(d.f_r, d.f_theta), np.linalg.norm(f, axis=-1))


def test_polar_with_pad_normal_gives_fn_and_shear(rng):
    f = _random_forces(rng)
    d = polar_decomposition(f, [0.0, 0.0, 1.0])
    np.testing.assert_allclose(d.f_r, f[..., 2])
    np.testing.assert_allclose(d.f_theta, np.hypot(f[..., 0], f[..., 1]))
    np.testing.assert_allclose(d.angle, np.arctan2(np.hypot(f[..., 0], f[..., 1]), f[..., 2]))


def test_normal_tangential_of_a_face_force():
    # A face tilted by 30 deg about y: contact normal (sin t, 0, cos t); a conforming
    # taxel's force on the pad is -p n, i.e. frame forces (-p sin t, 0, p cos t).
    t, p = np.deg2rad(30.0), 0.8
    n = np.array([np.sin(t), 0.0, np.cos(t)])
    shear = np.array([0.0, 0.05, 0.0])  # along the face, perpendicular to n
    f_pad = -p * n + shear
    frame = np.array([f_pad[0], f_pad[1], -f_pad[2]])
    d = normal_tangential(frame, n)
    assert d.normal_force == pytest.approx(p)
    np.testing.assert_allclose(d.tangential, shear, atol=1e-15)
    assert d.tangential_magnitude == pytest.approx(0.05)
    np.testing.assert_allclose(force_on_pad(frame), f_pad)
    np.testing.assert_allclose(contact_direction(frame * [1, 1, 1])[..., 2] > 0, True)


def test_polar_radial_of_a_contact_normal_flips_its_x_and_y():
    """The docstring's rule: on a tilted face, ``radial = (-n_x, -n_y, n_z)`` gives the
    compressive normal force and the shear, as ``normal_tangential(n)`` does; ``n``
    itself does not (``p cos 2t`` plus a shear term)."""
    t, p = np.deg2rad(20.0), 1.0
    n = np.array([np.sin(t), 0.0, np.cos(t)])
    shear = 0.1 * np.array([np.cos(t), 0.0, -np.sin(t)])  # along the face
    f_pad = -p * n + shear
    frame = np.array([f_pad[0], f_pad[1], -f_pad[2]])
    d = polar_decomposition(frame, n * [-1.0, -1.0, 1.0])
    assert d.f_r == pytest.approx(normal_tangential(frame, n).normal_force, abs=1e-15)
    assert d.f_r == pytest.approx(p, abs=1e-15)
    assert d.f_theta == pytest.approx(0.1, abs=1e-15)
    assert polar_decomposition(frame, n).f_r == pytest.approx(np.cos(2 * t) + 0.1 * np.sin(2 * t))


def test_contact_direction_of_conforming_force_is_the_normal():
    n = np.array([0.3, -0.2, 0.0])
    n[2] = np.sqrt(1 - n @ n)
    frame = np.array([-n[0], -n[1], n[2]]) * 1.7
    np.testing.assert_allclose(contact_direction(frame), n, atol=1e-15)
    np.testing.assert_array_equal(contact_direction(np.zeros(3)), np.zeros(3))


def test_nan_stays_local():
    f = np.ones((2, 2, 3))
    f[0, 1] = np.nan
    d = cartesian_decomposition(f)
    assert np.isnan(d.magnitude[0, 1]) and np.isfinite(d.magnitude[[0, 1, 1], [0, 0, 1]]).all()


def test_bad_input_raises_named_errors():
    with pytest.raises(ShapeError, match="forces"):
        cartesian_decomposition(np.ones((3, 2)))
    with pytest.raises(InputError, match="radial"):
        polar_decomposition(np.ones((2, 3)), [1.0, 1.0, 0.0])
    with pytest.raises(ShapeError, match="radial"):
        polar_decomposition(np.ones((2, 3)), np.ones((3, 3)) / np.sqrt(3))
    with pytest.raises(InputError, match="forces"):
        cartesian_decomposition([[np.inf, 0.0, 1.0]])
