"""Catalogue objects: names, masses, COGs, poses on the pad, contact-surface sweeps."""

import numpy as np
import pytest

from tactile_grasp.exceptions import UnknownNameError
from tactile_grasp.objects import OBJECT_NAMES, SurfaceSample, catalogue, get_object
from tactile_grasp.objects.materials import CELLULOSE_ACETATE, CHROME_VANADIUM_STEEL


def _trapezoid(y, x):
    """The trapezoid rule (numpy's is trapz before 2.0, trapezoid since; pyproject
    allows numpy >= 1.24)."""
    return float(0.5 * np.sum((y[1:] + y[:-1]) * np.diff(x)))


GRID = np.meshgrid(np.linspace(-8e-3, 8e-3, 33), np.linspace(-8e-3, 8e-3, 33))


def test_names_and_unknown_name():
    assert OBJECT_NAMES == (
        "button_rect",
        "button_round",
        "button_irregular",
        "screwdriver",
        "hex_key",
        "star_key",
        "knob_eccentric",
    )
    assert set(catalogue()) == set(OBJECT_NAMES)
    with pytest.raises(UnknownNameError) as err:
        get_object("spanner")
    assert "hex_key" in str(err.value) and "spanner" in str(err.value)
    assert set(err.value.valid) == set(OBJECT_NAMES)
    with pytest.raises(UnknownNameError, match="long_arm_flat"):
        get_object("hex_key").pose_on_pad("no_such_surface")


@pytest.mark.parametrize("name", OBJECT_NAMES)
def test_pose_touches_pad_and_puts_cog_at_offset(name):
    obj = get_object(name)
    assert obj.kind in ("button", "tool", "knob")
    np.testing.assert_allclose(np.linalg.norm(obj.principal_axis_in_object), 1.0)
    for cs in obj.contact_surfaces:
        offs = cs.offsets()
        assert offs.size >= 1
        np.testing.assert_allclose(np.diff(offs), 0.002, atol=1e-12)
        off = float(offs[len(offs) // 2])
        kw = {"pad_size": (0.016, 0.016)} if cs.needs_pad_size else {}
        tf = obj.pose_on_pad(cs.name, offset=off, angle=0.3, lateral=0.5e-3, **kw)
        if not cs.needs_pad_size:
            assert obj.shape.lowest_z(tf) == pytest.approx(0.0, abs=1e-12)
        # dense sampling of the pad finds the touching point at z ~ 0 and nothing below
        x, y = np.meshgrid(np.linspace(-8e-3, 8e-3, 161), np.linspace(-8e-3, 8e-3, 161))
        s = obj.shape.surface_below(x, y, tf)
        assert isinstance(s, SurfaceSample)
        assert np.nanmin(s.height) >= -1e-12
        assert np.nanmin(s.height) < 2e-5
        assert np.all(s.normal_in_pad[s.hit][:, 2] <= 1e-12)
        touched = set(np.unique(s.face_id[s.hit & (s.height < 1e-4)]).tolist())
        assert touched & set(cs.face_ids), (cs.name, touched)
        if obj.kind == "button":
            centre = tf[:3, 3]
            np.testing.assert_allclose(
                centre[:2],
                off * np.array([np.cos(0.3), np.sin(0.3)])
                + 0.5e-3 * np.array([-np.sin(0.3), np.cos(0.3)]),
                atol=1e-15,
            )
        else:
            # the pad centre, expressed in the object frame, sits `off` along the axis
            # from the COG and `-lateral` across it
            p_obj = tf[:3, :3].T @ (np.zeros(3) - tf[:3, 3])
            ax = obj.principal_axis_in_object
            assert p_obj @ ax - obj.cog_in_object @ ax == pytest.approx(off, abs=1e-12)
            across = tf[:3, :3].T @ np.array([-np.sin(0.3), np.cos(0.3), 0.0])
            assert p_obj @ across == pytest.approx(-0.5e-3, abs=1e-12)


def test_screwdriver_mass_and_cog_from_parts():
    obj = get_object("screwdriver")
    handle, shaft = obj.shape.parts
    m_h = CELLULOSE_ACETATE.density * handle.volume()
    m_s = CHROME_VANADIUM_STEEL.density * shaft.volume()
    # independent volumes: fluted area = ∫ r²/2 dφ, shaft = π r² L
    phi = np.linspace(0, 2 * np.pi, 100001)
    r = 0.016 - 0.6e-3 * (1 - np.cos(6 * phi))
    area = _trapezoid(0.5 * r**2, phi)
    assert handle.volume() == pytest.approx(area * 0.105, rel=1e-4)
    assert shaft.volume() == pytest.approx(np.pi * 3.5e-3**2 * 0.15, rel=1e-4)
    assert obj.mass == pytest.approx(m_h + m_s, rel=1e-12)
    assert 0.1 <= obj.mass <= 0.2
    cog_x = (m_h * 0.0525 + m_s * (0.105 + 0.075)) / (m_h + m_s)
    np.testing.assert_allclose(obj.cog_in_object, [cog_x, 0.0, 0.0], atol=1e-6)


def test_keys_mass_and_section_areas():
    hexk, star = get_object("hex_key"), get_object("star_key")
    s, rc = 5e-3, 0.3e-3
    # rounded hexagon area: regular hexagon minus corner losses 6·(2√3 - π)·rc²/... exact:
    a_hex = np.sqrt(3) / 2 * s**2 - (2 * np.sqrt(3) - np.pi) * rc**2
    long_arm = hexk.shape.parts[0]
    assert long_arm.section.area == pytest.approx(a_hex, rel=2e-4)
    vol = a_hex * 0.09 + a_hex * (0.025 - s)
    assert hexk.mass == pytest.approx(7850 * vol, rel=2e-4)
    assert 0.01 < hexk.mass < 0.05 and 0.01 < star.mass < 0.05
    # the short arm (up at roll 0) lifts the COG above the long-arm axis
    m_l, m_s = 7850 * a_hex * 0.09, 7850 * a_hex * 0.02
    z_cog = m_s * (0.5 * s + 0.5 * (0.025 - s)) / (m_l + m_s)
    assert hexk.cog_in_object[2] == pytest.approx(z_cog, rel=2e-3)
    assert star.principal_length == hexk.principal_length == 0.09


def test_hex_key_roll_selects_flat_or_edge():
    obj = get_object("hex_key")
    x, y = GRID
    flat = obj.shape.surface_below(x, y, obj.pose_on_pad("long_arm_flat"))
    edge = obj.shape.surface_below(x, y, obj.pose_on_pad("long_arm_edge"))
    on_flat = flat.face_id[flat.height < 1e-9]
    assert set(on_flat.tolist()) == {0}
    low_edge = edge.face_id[edge.hit][np.argmin(edge.height[edge.hit])]
    assert 6 <= low_edge <= 11


def test_knob_rim_radius_changes_with_roll():
    obj = get_object("knob_eccentric")
    # roll -90 presses the far rim (R + e from the axis), +90 the near rim (R - e)
    for surface, rim in (("rim_far", 18e-3), ("rim_near", 12e-3)):
        tf = obj.pose_on_pad(surface)
        axis_point = tf[:3, :3] @ np.array([obj.cog_in_object[0], 0.0, 0.0]) + tf[:3, 3]
        assert axis_point[2] == pytest.approx(rim, abs=1e-6)


@pytest.mark.parametrize("seed", [0, 1])
def test_composite_equals_lowest_part(seed):
    """Footprint culling must not change the answer: compare with every part in full."""
    rng = np.random.default_rng(seed)
    obj = get_object("hex_key")
    tf = obj.pose_on_pad(offset=0.03, roll=rng.uniform(0, 2 * np.pi), angle=rng.uniform(-1, 1))
    x, y = rng.uniform(-0.03, 0.03, 2000), rng.uniform(-0.03, 0.03, 2000)
    s = obj.shape.surface_below(x, y, tf)
    parts = [p.surface_below(x, y, tf) for p in obj.shape.parts]
    h = np.minimum(parts[0].height, parts[1].height)
    np.testing.assert_array_equal(s.height, h)
    pick = parts[1].height < parts[0].height
    np.testing.assert_array_equal(s.face_id, np.where(pick, parts[1].face_id, parts[0].face_id))


def test_l_key_rolled_over_rests_on_short_arm_tip():
    obj = get_object("hex_key")
    tf = obj.pose_on_pad(offset=0.0, roll=np.pi)
    # the short arm points down: its tip (object z = l2 - s/2) touches, the axis is l2 - s/2 up
    axis = tf[:3, :3] @ np.array([obj.cog_in_object[0], 0.0, 0.0]) + tf[:3, 3]
    assert axis[2] == pytest.approx(0.025 - 0.0025, abs=1e-12)
    tip = tf[:3, :3] @ np.array([0.09 - 0.0025, 0.0, 0.0225]) + tf[:3, 3]
    s = obj.shape.surface_below(np.array([tip[0]]), np.array([tip[1]]), tf)
    assert s.height[0] == pytest.approx(0.0, abs=1e-12)
    assert obj.face_names[int(s.face_id[0])] == "short_arm_tip"


def test_a_material_refuses_a_modulus_in_gpa_and_a_friction_percentage():
    """E=2.2 (GPa typed as Pa) indented the pad 46 m deep and the simulator's limit
    blamed the normal force; mu=50 built a 50-fold cone. Both are named at the
    material; the catalogue's own materials pass."""
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.objects.materials import MATERIALS, Material
    from tactile_grasp.sensor.indenters import IndenterMaterial

    with pytest.raises(InputError, match=r"E=2.2: expected a rigid .* 2.2 GPa = 2.2e\+09 Pa"):
        Material("abs?", E=2.2, nu=0.35, mu=0.5)
    with pytest.raises(InputError, match=r"mu=50.0: .*up to 5.*percentage"):
        Material("abs?", E=2.2e9, nu=0.35, mu=50)
    with pytest.raises(InputError, match=r"E=2.2: .*2.2 MPa = 2.2e\+06 Pa"):
        IndenterMaterial(E=2.2)
    with pytest.raises(InputError, match=r"mu=50: .*\[0, 5\]"):
        IndenterMaterial(mu=50)
    assert IndenterMaterial(mu=0.0).mu == 0.0  # frictionless stays
    assert all(m.E >= 1e9 for m in MATERIALS.values())


def test_a_soft_material_in_pa_is_refused_without_a_unit_hint():
    """A rubber's 5 MPa, typed in Pa, is too soft for the rigid-object model but no
    unit slip: it was told "given in MPa or GPa? 5e+06 GPa = 5e+15 Pa"."""
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.objects.materials import Material

    with pytest.raises(InputError, match=r"E=5000000.0: expected a rigid") as info:
        Material("rubber", E=5e6, nu=0.49, mu=0.8)
    assert "GPa" not in str(info.value) and "MPa?" not in str(info.value)
    with pytest.raises(InputError, match=r"200 GPa = 2e\+11 Pa; in MPa\? 200 MPa = 2e\+08 Pa"):
        Material("abs?", E=200.0, nu=0.35, mu=0.5)
