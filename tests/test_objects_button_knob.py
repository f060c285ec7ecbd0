"""Micro-switch mechanics, button panel (combined triggering), eccentric knob."""

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError, UnknownNameError
from tactile_grasp.objects import (
    Button,
    ButtonPanel,
    EccentricKnob,
    MicroSwitch,
    SwitchState,
    get_object,
)


def test_switch_curve_monotone_and_triggers_within_travel():
    sw = MicroSwitch()
    d = np.linspace(0.0, sw.damage_travel * 1.1, 5001)
    f = sw.force_at(d)
    assert np.all(np.diff(f) > 0.0)
    assert 1.5e-3 <= sw.effective_travel <= 2e-3
    assert sw.trigger_travel == pytest.approx(sw.pretravel_gap + sw.effective_travel)
    assert float(sw.force_at(sw.trigger_travel)) == pytest.approx(sw.trigger_force)
    # inverse is consistent
    np.testing.assert_allclose(sw.travel_at(f), d, atol=1e-12)
    assert sw.state(force=0.99 * sw.trigger_force) is SwitchState.UNTRIGGERED
    assert sw.state(force=sw.trigger_force) is SwitchState.TRIGGERED
    assert sw.state(travel=0.99 * sw.trigger_travel) is SwitchState.UNTRIGGERED
    assert sw.state(force=sw.damage_force) is SwitchState.DAMAGED
    assert float(sw.travel_at(0.1)) == 0.0  # below the return-spring preload
    with pytest.raises(InputError):
        sw.state()
    with pytest.raises(InputError):
        sw.force_at(-1e-3)
    with pytest.raises(InputError):
        MicroSwitch(trigger_force=0.1)


def test_required_pressure_follows_area():
    sw = MicroSwitch()
    rect = Button("r", get_object("button_rect"), sw)
    rnd = Button("c", get_object("button_round"), sw)
    irr = Button("i", get_object("button_irregular"), sw)
    assert rect.cap_area == pytest.approx(24e-6)
    assert rnd.cap_area == pytest.approx(np.pi * 16e-6)
    assert irr.cap_area == pytest.approx(300e-6)
    for b in (rect, rnd, irr):
        assert b.required_pressure * b.cap_area == pytest.approx(sw.trigger_force)  # Eq. 4
        assert not b.press(0.999 * b.required_pressure * b.cap_area).triggered
        assert b.press(b.required_pressure * b.cap_area).triggered
    assert rect.required_pressure > rnd.required_pressure > irr.required_pressure


def test_panel_combined_triggering():
    panel = ButtonPanel.default()
    # fine grid over the panel, uniform pressure disc of radius rd centred on button_round
    h = 0.1e-3
    x, y = np.meshgrid(np.arange(-0.02, 0.035, h), np.arange(-0.04, 0.01, h))
    area = h * h

    def press(centre, radius, pressure):
        p = np.where(np.hypot(x - centre[0], y - centre[1]) <= radius, pressure, 0.0)
        return panel.forces_to_buttons(x, y, p, area)

    # small fingertip (r 3 mm) inside the round cap: force = p·π·r², only it triggers
    f_trig = panel.button("button_round").switch.trigger_force
    p_small = 1.2 * f_trig / (np.pi * 9e-6)
    res = press((0.0, 0.0), 3e-3, p_small)
    assert res.by_name("button_round").force == pytest.approx(1.2 * f_trig, rel=1e-2)
    assert res.triggered == ("button_round",)
    assert not res.neighbour_triggered("button_round")
    # a wide fingertip (r 9 mm) also loads the neighbour at 9 mm pitch: the force on it
    # is p × the lens area of the two circles (r1 = 9 mm, r2 = 4 mm, d = 9 mm)
    rnd = panel.button("button_round")
    p_wide = 2.5 * rnd.required_pressure
    wide = press((0.0, 0.0), 9e-3, p_wide)
    r1, r2, d = 9e-3, 4e-3, 9e-3
    lens = (
        r1**2 * np.arccos((d * d + r1 * r1 - r2 * r2) / (2 * d * r1))
        + r2**2 * np.arccos((d * d + r2 * r2 - r1 * r1) / (2 * d * r2))
        - 0.5 * np.sqrt((-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2))
    )
    assert wide.by_name("button_round_2").force == pytest.approx(p_wide * lens, rel=2e-2)
    assert wide.by_name("button_round").force == pytest.approx(2.5 * f_trig, rel=1e-2)
    assert {"button_round", "button_round_2"} <= set(wide.triggered)
    assert wide.neighbour_triggered("button_round")
    under = panel.buttons_under(x, y, np.hypot(x, y) <= 9e-3)
    assert {"button_rect", "button_round", "button_round_2"} <= set(under)
    assert "button_rect_2" not in under
    with pytest.raises(UnknownNameError):
        res.by_name("nope")


def test_panel_shape_and_pose():
    panel = ButtonPanel.default()
    shape = panel.shape()
    tf = panel.pose_on_pad("button_round_2", offset=1e-3)
    s = shape.surface_below(np.array([1e-3, 1e-3 - 9e-3]), np.array([0.0, 0.0]), tf)
    np.testing.assert_allclose(s.height, 0.0, atol=1e-15)
    assert s.face_id[0] == 20 and s.face_id[1] == 10  # round_2 top, round top
    assert shape.face_names[20] == "button_round_2.top"
    # pitch 9 mm between caps of r 4 mm: a 1 mm gap at x = 4.5 mm from round's centre
    s2 = shape.surface_below(np.array([1e-3 - 4.5e-3]), np.array([0.0]), tf)
    assert np.isinf(s2.height[0])


def test_knob_detent_torque():
    k = EccentricKnob()
    n = k.detents_per_rev
    detents = np.arange(n) * k.detent_pitch
    np.testing.assert_allclose(k.torque_at(detents), 0.0, atol=1e-15)
    th = np.linspace(0, 2 * np.pi, 2001)
    tau = k.torque_at(th)
    assert tau.max() == pytest.approx(k.detent_torque, rel=1e-4)
    assert 0.05 <= k.detent_torque <= 0.2
    # torque = dU/dθ (finite differences)
    eps = 1e-6
    fd = (k.detent_energy(th + eps) - k.detent_energy(th - eps)) / (2 * eps)
    np.testing.assert_allclose(fd, tau, atol=1e-8)
    # stable: restoring slope at the detents
    assert np.all((k.torque_at(detents + 1e-3) - k.torque_at(detents - 1e-3)) > 0)
    assert k.nearest_detent(0.2) == pytest.approx(k.detent_pitch * round(0.2 / k.detent_pitch))
    # mean of tau over a revolution is zero (a conservative detent)
    assert abs(np.mean(tau[:-1])) < 1e-12


def test_knob_eccentric_rim_geometry():
    k = EccentricKnob()
    r, e = k.cap_radius, k.eccentricity
    phi = np.linspace(-np.pi, np.pi, 721)
    for theta in (0.0, 1.0):
        rho = k.rim_radius(phi, theta)
        assert rho.max() <= r + e + 1e-15 and rho.min() >= r - e - 1e-15
        assert float(k.rim_radius(theta, theta)) == pytest.approx(r + e, rel=1e-12)
        assert float(k.rim_radius(theta + np.pi, theta)) == pytest.approx(r - e, rel=1e-12)
        # rim points lie on the cap circle about the offset centre
        pts = rho[:, None] * np.stack([np.cos(phi), np.sin(phi)], 1)
        c = e * np.array([np.cos(theta), np.sin(theta)])
        np.testing.assert_allclose(np.linalg.norm(pts - c, axis=1), r, atol=1e-12)
    t = k.turn(np.deg2rad(7.5), +1, np.pi / 2)
    assert t.torque == pytest.approx(k.detent_torque * np.sin(np.pi / 2) + k.friction_torque)
    rel = np.pi / 2 - np.deg2rad(7.5)
    lever = e * np.cos(rel) + np.sqrt(r * r - (e * np.sin(rel)) ** 2)
    assert t.lever_arm == pytest.approx(lever) and t.tangential_force == pytest.approx(
        t.torque / lever
    )
    assert k.mass == pytest.approx(1050 * np.pi * r * r * k.height)
    # the knob's shape at an angle: the rim passes R + e from the axis along θ
    shape = k.shape_at(np.pi / 2)
    from tactile_grasp.objects.shapes import homogeneous

    tf = homogeneous(np.eye(3), [-0.0075, 0.0, 0.05])
    s = shape.surface_below(np.array([0.0]), np.array([0.0]), tf)
    assert s.height[0] == pytest.approx(0.05 - (r - e), abs=1e-6)  # lowest rim: R - e below
    with pytest.raises(InputError):
        EccentricKnob(eccentricity=0.02)
    # lengths in mm typed as m: a 15 m knob was accepted
    for kw in ({"cap_radius": 15.0, "eccentricity": 3.0}, {"height": 15.0}):
        name = next(iter(kw))
        with pytest.raises(
            InputError, match=rf"{name}=15.0: expected a knob .* in m \(at most 0.1 m\)"
        ):
            EccentricKnob(**kw)


@pytest.mark.parametrize("pitch", [7e-3, 3e-3, 1e-6])
def test_a_panel_of_overlapping_caps_is_refused(pitch):
    # two round caps (r 4 mm) side by side: the default 9 mm pitch leaves a 1 mm gap,
    # at 8 mm they touch (allowed), below it they overlap
    with pytest.raises(InputError, match="caps 'button_r.*overlap"):
        ButtonPanel.default(pitch=pitch)
    ButtonPanel.default(pitch=8e-3)


def test_a_rotated_cap_is_checked_in_its_own_orientation():
    rect, rnd = get_object("button_rect"), get_object("button_round")
    hu, hv = rect.shape.outline.half_u, rect.shape.outline.half_v
    assert hv > hu + 0.5e-3  # an oblong cap, long along its v axis
    x = hu + 4e-3 + 0.5e-3  # the round cap (r 4 mm) 0.5 mm beside the short half-width
    beside = Button("b", rnd, centre_in_panel=np.array([x, 0.0]))
    ButtonPanel((Button("a", rect), beside))
    with pytest.raises(InputError, match="overlap"):  # turned: its long side reaches it
        ButtonPanel((Button("a", rect, angle=np.pi / 2), beside))


@pytest.mark.parametrize("angle", [0.0, 0.7, np.pi])
def test_knob_mass_and_cog_are_the_cylinder_cap(angle):
    # a solid cylinder cap R x h along object x from 0 to h: mass rho pi R^2 h, COG at
    # mid-height on the cap axis, which sits e off the rotation axis at the knob angle
    k = EccentricKnob()
    r, e, h = k.cap_radius, k.eccentricity, k.height
    assert k.mass == pytest.approx(k.material.density * np.pi * r * r * h, rel=1e-12)
    np.testing.assert_allclose(
        k.cog_in_object(angle), [0.5 * h, e * np.cos(angle), e * np.sin(angle)], atol=1e-15
    )
    # the same point as the solid's own centroid (720-gon of the rim)
    np.testing.assert_allclose(k.cog_in_object(angle), k.shape_at(angle).centroid(), atol=1e-9)
    obj = get_object("knob_eccentric")
    assert obj.mass == pytest.approx(k.mass, rel=1e-12)


def test_a_switch_refuses_travels_in_mm_and_forces_in_mn():
    """MicroSwitch(trigger_force=2500) (mN typed as N) and a travel of 1.8 (mm typed as
    m) were taken; each is refused naming it. The catalogue's switch keeps its
    numbers: snap at 2.5 N after 0.5 + 1.8 mm."""
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.objects.button import MicroSwitch

    with pytest.raises(InputError, match=r"trigger_force=2500.0: .*up to 1000 N.*mN"):
        MicroSwitch(trigger_force=2500.0, damage_force=30000.0)
    with pytest.raises(InputError, match=r"damage_force=30000.0: .*mN"):
        MicroSwitch(damage_force=30000.0)
    for name in ("pretravel_gap", "effective_travel", "over_travel"):
        with pytest.raises(InputError, match=rf"{name}=1.8: .*at most 0.05 m"):
            MicroSwitch(**{name: 1.8})
    sw = MicroSwitch()
    assert sw.trigger_force == 2.5 and sw.trigger_travel == pytest.approx(2.3e-3)
    assert MicroSwitch(pretravel_gap=0.0).trigger_travel == pytest.approx(1.8e-3)
