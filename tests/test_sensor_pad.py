import json

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError, NegativeValueError, UnknownNameError
from tactile_grasp.sensor import DEFAULT_PAD, PAD_PRESETS, TactilePad, get_pad


def test_default_pad_is_high_resolution():
    pad = get_pad()
    assert pad.name == DEFAULT_PAD
    assert pad.rows >= 16 and pad.cols >= 16 and pad.pitch <= 1.25e-3
    assert 0.1e6 <= pad.E <= 1e6 and 0.45 <= pad.nu < 0.5


def test_commercial_preset_is_4x4_at_4p7mm():
    pad = get_pad("uskin_4x4")
    assert (pad.rows, pad.cols) == (4, 4)
    assert pad.pitch == pytest.approx(4.7e-3)


def test_taxel_centres_follow_the_convention():
    pad = TactilePad(
        "t",
        rows=3,
        cols=4,
        pitch=2e-3,
        E=5e5,
        nu=0.49,
        thickness=3e-3,
        normal_range=1.0,
        shear_range=0.5,
        oversample=2,
    )
    c = pad.taxel_centers()
    assert c.shape == (3, 4, 2)
    # column index runs along x, row along y, centred
    assert c[0, 0] == pytest.approx([-3e-3, -2e-3])
    assert c[2, 3] == pytest.approx([3e-3, 2e-3])
    assert c[1, 2] == pytest.approx([1e-3, 0.0])
    # fine cells bin back to taxels, and fine centres average to the taxel centres
    X, Y = pad.fine_centers()
    assert X.shape == pad.fine_shape == (6, 8)
    cx = pad.bin_to_taxels(X) / 4
    cy = pad.bin_to_taxels(Y) / 4
    np.testing.assert_allclose(cx, c[..., 0], atol=1e-15)
    np.testing.assert_allclose(cy, c[..., 1], atol=1e-15)
    assert pad.taxel_of_point(-4e-3, -3e-3) == pytest.approx((0.0, 0.0))
    assert pad.taxel_of_point(0.0, 0.0) == pytest.approx((2.0, 1.5))


def test_brush_stiffness_is_G_over_h():
    pad = get_pad()
    assert pad.tangential_stiffness == pytest.approx(pad.E / (2 * (1 + pad.nu)) / pad.thickness)


def test_unknown_pad_lists_valid_names():
    with pytest.raises(UnknownNameError) as info:
        get_pad("gelsight_9000")
    for name in PAD_PRESETS:
        assert name in str(info.value)


@pytest.mark.parametrize(
    "field,value,err",
    [
        ("rows", 0, InputError),
        ("cols", 2.5, InputError),
        ("pitch", -1e-3, NegativeValueError),
        ("E", 0.0, NegativeValueError),
        ("nu", 0.5, InputError),
        ("thickness", float("nan"), InputError),
        ("normal_range", -1.0, NegativeValueError),
        ("oversample", 0, InputError),
    ],
)
def test_bad_pad_fields_raise(field, value, err):
    with pytest.raises(err) as info:
        get_pad().with_(**{field: value})
    assert field in str(info.value)


@pytest.mark.parametrize("nu", [-0.1, 0.5, 0.6])
def test_a_poissons_ratio_outside_its_range_is_refused_with_the_range_it_has(nu):
    # -0.1 was answered "a number in [0.0, 0.5]", a range that 0.5 is not in either
    with pytest.raises(InputError, match=r"nu=.*: expected a Poisson's ratio in \[0, 0\.5\)$"):
        get_pad().with_(nu=nu)
    assert get_pad().with_(nu=0.0).nu == 0.0


@pytest.mark.parametrize(
    "key, value, hint",
    [("thickness_m", 3.0, "mm typed as m"), ("E_Pa", 0.5, "0.5 MPa = 500000 Pa")],
)
def test_a_pad_file_value_in_mm_or_mpa_is_refused_with_the_unit(tmp_path, key, value, hint):
    # 3 for a 3 mm elastomer was taken as a 3 m one (silently); 0.5 for 0.5 MPa made a
    # pad a million times too soft, refused only later as a load it cannot carry
    from tactile_grasp.sensor import get_pad, load_pad

    path = tmp_path / "lab.json"
    path.write_text(json.dumps({**get_pad().to_dict(), "name": "lab", key: value}))
    with pytest.raises(InputError, match=rf"lab.json\['{key}'\]") as info:
        load_pad(path)
    assert hint in str(info.value)


def test_a_misspelt_pad_file_key_is_answered_with_the_key_it_means(tmp_path):
    from tactile_grasp.sensor import get_pad, load_pad

    rec = {**get_pad().to_dict(), "name": "lab"}
    rec["pitch"] = rec.pop("pitch_m")  # the field's name, not the record's
    path = tmp_path / "lab.json"
    path.write_text(json.dumps(rec))
    with pytest.raises(InputError, match=r"lab.json\['pitch'\]=.*did you mean 'pitch_m'\?"):
        load_pad(path)
