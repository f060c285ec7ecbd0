import numpy as np
import pytest

from tactile_grasp.exceptions import InputError, NonFiniteError, ShapeError
from tactile_grasp.sensor import TactileFrame, TactilePad


@pytest.fixture
def pad():
    return TactilePad(
        "t",
        rows=4,
        cols=5,
        pitch=1e-3,
        E=5e5,
        nu=0.49,
        thickness=3e-3,
        normal_range=1.0,
        shear_range=0.5,
        oversample=2,
    )


def test_views_and_total(pad):
    f = np.zeros((4, 5, 3))
    f[1, 2] = [0.1, -0.2, 0.5]
    f[2, 3] = [0.05, 0.0, 0.25]
    fr = TactileFrame(f, pad, timestamp=1.5, temperature=300.0)
    assert fr.normal.shape == (4, 5) and fr.shear.shape == (4, 5, 2)
    np.testing.assert_allclose(fr.total_force, [0.15, -0.2, 0.75])
    assert not fr.saturated.any()
    # centre of pressure: normal-force weighted taxel centre
    c = pad.taxel_centers()
    cop = (0.5 * c[1, 2] + 0.25 * c[2, 3]) / 0.75
    np.testing.assert_allclose(fr.centre_of_pressure, cop)
    with pytest.raises(ValueError):
        fr.forces[0, 0, 0] = 1.0  # frozen


def test_torsion_of_a_pure_couple_is_point_independent(pad):
    c = pad.taxel_centers()
    f = np.zeros((4, 5, 3))
    # two opposite tangential forces 2 mm apart along x: couple Mz = 2e-3 * 0.3
    f[1, 1] = [0.0, -0.3, 0.2]
    f[1, 3] = [0.0, 0.3, 0.2]
    fr = TactileFrame(f, pad)
    dx = c[1, 3, 0] - c[1, 1, 0]
    assert fr.torsion == pytest.approx(dx * 0.3)
    assert fr.torsion_about([5e-3, -7e-3]) == pytest.approx(dx * 0.3)


def test_torsion_about_a_point_of_a_single_force(pad):
    f = np.zeros((4, 5, 3))
    f[0, 0] = [0.2, 0.0, 0.1]
    fr = TactileFrame(f, pad)
    x, y = pad.taxel_centers()[0, 0]
    # M = (x - px) fy - (y - py) fx about the origin
    assert fr.torsion_about([0.0, 0.0]) == pytest.approx(-y * 0.2)


def test_nan_marks_invalid_taxels_but_inf_is_rejected(pad):
    f = np.zeros((4, 5, 3))
    f[..., 2] = 0.1
    f[0, 0] = np.nan
    fr = TactileFrame(f, pad)
    assert not fr.valid[0, 0] and fr.valid.sum() == 19
    assert fr.total_force[2] == pytest.approx(1.9)
    f[0, 0, 1] = np.inf
    with pytest.raises(NonFiniteError):
        TactileFrame(f, pad)


def test_wrong_shape_and_bad_metadata(pad):
    with pytest.raises(ShapeError) as info:
        TactileFrame(np.zeros((5, 4, 3)), pad)
    assert "(4, 5, 3)" in str(info.value)
    with pytest.raises(InputError):
        TactileFrame(np.zeros((4, 5, 3)), pad, temperature=-3.0)
    with pytest.raises(InputError):
        TactileFrame(np.zeros((4, 5, 3)), "not a pad")


def test_saturation_is_recorded(pad):
    f = np.zeros((4, 5, 3))
    f[2, 2, 2] = 1.5  # above the 1 N normal range
    f[0, 1, 0] = -0.6  # above the 0.5 N shear range
    fr = TactileFrame(f, pad)
    assert fr.saturated[2, 2] and fr.saturated[0, 1] and fr.saturated.sum() == 2


def test_check_reading_refuses_mn_and_flipped_contacts_not_offsets():
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.sensor import TactileSensor, get_pad, simulate
    from tactile_grasp.sensor.frame import check_reading

    pad = get_pad("fingertip_16x16")
    sd = 0.0112  # the default preset's additive noise on the normal axis [N]
    kw = {"normal_force": 3.0, "sensor": "default"}
    fr = simulate(pad, "hex_key", surface="long_arm_edge", seed=2, **kw)
    check_reading("f", fr.forces, pad, sd)  # a reading in N passes
    with pytest.raises(InputError, match="a frame in mN"):
        check_reading("f", fr.forces * 1000.0, pad, sd)
    flip = np.array([1.0, 1.0, -1.0])
    # noisy flipped contacts of 2-3 N, narrow and wide (the noise is taken above the
    # median, which a flipped contact leaves alone)
    for obj, surface, load in (
        ("hex_key", "long_arm_edge", 2.0),
        ("hex_key", "long_arm_flat", 3.0),
        ("screwdriver", "handle_land", 2.0),
        ("button_round", None, 3.0),
        ("knob_eccentric", None, 3.0),
    ):
        extra = {} if surface is None else {"surface": surface}
        g = simulate(pad, obj, normal_force=load, sensor="default", seed=1, **extra)
        check_reading("f", g.forces, pad, sd)
        with pytest.raises(InputError, match="f=.*below their median.*compressive"):
            check_reading("f", g.forces * flip, pad, sd)
    # a coherent offset of every taxel (-0.02 N: the frame sums to -1.9 N) is no flipped
    # contact, nor is noise, raw or offset, of the default and harsh presets
    shifted = fr.forces - np.array([0.0, 0.0, 0.02])
    assert np.nansum(shifted[..., 2]) < -1.5
    check_reading("f", shifted, pad, sd)
    zero = fr.with_forces(np.zeros(fr.forces.shape), measured=False)  # ideal: unloaded
    for preset in ("default", "harsh"):
        for seed in range(20):
            noise = TactileSensor(pad, preset, seed=seed).read(zero).forces
            for off in (0.0, -0.02):
                check_reading("f", noise + np.array([0.0, 0.0, off]), pad, sd)
