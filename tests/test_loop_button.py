"""Button task and its world: physics checks, the cap fit, and seeded closed-loop trials."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError
from tactile_grasp.objects import Button, ButtonPanel, MicroSwitch, SwitchState, get_object
from tactile_grasp.sim.button_trial import _hand, run_trial
from tactile_grasp.sim.button_world import ButtonWorld, ButtonWorldConfig, CrownedPanel
from tactile_grasp.tasks.button import ButtonTask, fit_cap_centre, hertz_radius


@pytest.fixture(scope="module")
def hand():
    return _hand("allegro_right")


def _task(world: ButtonWorld) -> ButtonTask:
    return world.task()


def _press_to(world: ButtonWorld, position: np.ndarray, force: float, step: float = 0.05e-3):
    """Advance the pad from ``position`` along its normal until the ideal frame reads
    ``force`` [N]; returns the last observation."""
    n = world.press_normal_in_hand
    p = np.asarray(position, float).copy()
    obs = world.move_pad(p, lateral=False)
    while obs.ideal_frame.forces[..., 2].sum() < force:
        p = p + step * n
        obs = world.move_pad(p, lateral=False)
    return obs


# ----------------------------------------------------------------------------- world


def test_crown_adds_r2_over_2R_to_the_gap():
    panel = ButtonPanel.default()
    flat = CrownedPanel(panel, np.zeros(5), np.inf)
    crowned = CrownedPanel(panel, np.zeros(5), 20e-3)
    T = panel.pose_on_pad("button_irregular")
    x = np.array([0.0, 1e-3, 3e-3, -4e-3])
    y = np.array([0.0, 2e-3, -1e-3, 4e-3])
    h_flat = flat.surface_below(x, y, T).height
    h_crown = crowned.surface_below(x, y, T).height
    np.testing.assert_allclose(h_crown - h_flat, (x * x + y * y) / (2 * 20e-3), atol=1e-12)


def test_cap_travel_lowers_the_surface():
    panel = ButtonPanel.default()
    travel = np.zeros(5)
    travel[panel.names.index("button_irregular")] = 1.2e-3
    shape = CrownedPanel(panel, travel, np.inf)
    T = panel.pose_on_pad("button_irregular")
    h = shape.surface_below(np.zeros(1), np.zeros(1), T).height
    assert h[0] == pytest.approx(1.2e-3, abs=1e-12)


def test_single_cap_equilibrium_matches_the_switch(hand):
    """On the large irregular cap (the only cap under the pad) the contact force equals
    the switch force at the cap travel, and the frame carries the same load."""
    world = ButtonWorld(
        "button_irregular", 3, config=ButtonWorldConfig(offset=(0.0, 0.0)), hand=hand
    )
    sw = world.panel.button("button_irregular").switch
    obs = _press_to(world, world.pad_pose(world.hover_q).position, 1.8, step=0.2e-3)
    f_cap = obs.cap_forces["button_irregular"]
    d = obs.travels["button_irregular"]
    assert d > sw.pretravel_gap  # past the gap, in the effective travel
    assert f_cap == pytest.approx(float(sw.force_at(d)), abs=0.01)
    assert obs.ideal_frame.forces[..., 2].sum() == pytest.approx(f_cap, rel=0.01)
    assert all(v == 0.0 for k, v in obs.cap_forces.items() if k != "button_irregular")
    # the contact force maps to the joint torques tau = J^T f
    tau = world.hand.joint_torques({world.pad_name: obs.contact_force_in_hand}, obs.q)
    np.testing.assert_allclose(obs.joint_torques, tau, atol=1e-12)


def test_trigger_exactly_at_trigger_travel(hand):
    world = ButtonWorld(
        "button_irregular", 4, config=ButtonWorldConfig(offset=(0.0, 0.0)), hand=hand
    )
    sw = world.panel.button("button_irregular").switch
    n = world.press_normal_in_hand
    p = world.pad_pose(world.hover_q).position + (world.config.hover + 2.2e-3) * n
    seen = []
    for _ in range(40):
        obs = world.move_pad(p, lateral=False)
        d = obs.travels["button_irregular"]
        seen.append((d, obs.states["button_irregular"]))
        if d > sw.trigger_travel + 0.2e-3:
            break
        p = p + 0.05e-3 * n
    for d, st in seen:
        want = SwitchState.TRIGGERED if d >= sw.trigger_travel else SwitchState.UNTRIGGERED
        assert st is want
    assert world.triggered == ("button_irregular",)
    assert world.max_force[world.target_index] >= sw.trigger_force


def test_an_over_press_reads_force_instead_of_failing(hand):
    """Pressed 6 mm past hover (the pad's indentation twice its 3 mm elastomer), the
    world still reads a frame: the force keeps rising toward the task's damage guard
    instead of the simulator refusing the press (the half-space extrapolates there)."""
    world = ButtonWorld("button_round", 0, config=ButtonWorldConfig(offset=(0.0, 0.0)), hand=hand)
    n = world.press_normal_in_hand
    hover = world.pad_pose(world.hover_q).position + world.config.hover * n
    forces = []
    for depth in (5.5e-3, 6.0e-3, 6.5e-3):
        obs = world.move_pad(hover + depth * n, lateral=False)
        forces.append(float(world.max_force[world.target_index]))
        assert obs is not None
    assert forces[0] < forces[1] < forces[2], forces


# ----------------------------------------------------------------------------- Eq. 4


def test_press_force_is_pressure_times_area(hand):
    """Paper Eq. 4: the same switch behind every cap, so P = F / A differs per cap."""
    tasks = {
        n: _task(ButtonWorld(n, 0, hand=hand))
        for n in ("button_rect", "button_round", "button_irregular")
    }
    for t in tasks.values():
        assert t.press_force == pytest.approx(t.required_pressure * t.cap_area, rel=1e-12)
        assert t.press_force == pytest.approx(t.button.switch.trigger_force, rel=1e-12)
    p = {n: t.required_pressure for n, t in tasks.items()}
    assert p["button_rect"] == pytest.approx(2.5 / 24e-6, rel=1e-9)
    assert p["button_rect"] > p["button_round"] > p["button_irregular"]
    assert p["button_rect"] / p["button_irregular"] == pytest.approx(300.0 / 24.0, rel=1e-9)


# ----------------------------------------------------------------------------- the fit


def _touch_frame(hand, name, offset):
    from tactile_grasp.perception import perceive

    world = ButtonWorld(
        name, 0, config=ButtonWorldConfig(offset=offset, angle_error=0.0), hand=hand
    )
    obs = _press_to(world, world.pad_pose(world.hover_q).position, 1.3, step=0.1e-3)
    pose = world.pad_pose()
    task = _task(world)
    b = world.panel.button(name)
    T = world.transform_panel_to_pad()
    truth = (T @ np.array([b.centre_in_panel[0], b.centre_in_panel[1], 0.0, 1.0]))[:2]
    seg = perceive(obs.ideal_frame).segmentation
    contact = seg.contact_mask | (seg.labels >= 0)
    f = obs.ideal_frame.forces
    fz = f[..., 2][contact].sum()
    a = 0.9 * hertz_radius(fz, task.crown_radius, task.modulus)
    rot = task.cap_rotation_in_pad(pose)
    fit = fit_cap_centre(
        f,
        contact,
        task.taxel_centres,
        b.cap.outline,
        rot,
        b.cap.fillet_radius,
        disc_radius=a,
        others=task.neighbour_map(rot, pose, np.zeros(2)),
    )
    return fit, truth


@pytest.mark.parametrize(
    "name, offset", [("button_round", (2.5e-3, 1.5e-3)), ("button_rect", (-2.0e-3, 2.0e-3))]
)
def test_cap_fit_moves_toward_the_true_centre(hand, name, offset):
    """With the cap's rim inside the patch the fit closes most of the offset."""
    fit, truth = _touch_frame(hand, name, offset)
    assert np.linalg.norm(truth) > 2e-3
    err = np.linalg.norm(fit.centre - truth)
    assert err < 0.5 * np.linalg.norm(truth)
    assert fit.centre @ truth > 0.0


def test_cap_fit_of_a_centred_cap_stays_put(hand):
    fit, truth = _touch_frame(hand, "button_round", (0.0, 0.0))
    assert np.linalg.norm(truth) < 0.2e-3
    assert np.linalg.norm(fit.centre - truth) < 0.5e-3


# ----------------------------------------------------------------------------- the loop


@pytest.mark.parametrize("name", ["button_rect", "button_round", "button_irregular"])
def test_button_press_succeeds(name):
    r = run_trial(name, 3)
    assert r.success, r.failure_reason
    m = r.metrics
    assert m["triggered"] == [name]
    assert m["neighbour_max_force_N"] < 2.5  # below the neighbours' trigger force
    assert m["target_max_force_N"] >= 2.5
    assert m["target_max_force_N"] < 30.0  # below the damage force
    assert m["initial_offset_mm"] > 0.5
    assert len(m["loop_cycle_s"]) == r.steps
    assert 0.0 < m["max_joint_torque_Nm"] < 0.7  # Allegro joint torque limit


def test_button_press_with_default_faults():
    r = run_trial("button_round", 1, faults="default")
    assert r.success, r.failure_reason
    assert r.metrics["triggered"] == ["button_round"]


def test_same_seed_same_result():
    a = run_trial("button_irregular", 5, faults="default")
    b = run_trial("button_irregular", 5, faults="default")
    da, db = a.as_dict(with_history=True), b.as_dict(with_history=True)
    for d in (da, db):
        d["metrics"].pop("loop_cycle_s")  # wall-clock times
        assert np.isnan(d.pop("final_cog_offset_mm"))  # no COG in the button task
    assert da == db


def test_a_planner_reset_starts_the_button_task_anew(hand):
    """``GraspPlanner.reset()`` resets the task's own state too (its phase, command and
    counts): the planner reused on a new panel steps as a fresh one, target for target
    (the task kept its phase and the pad's commanded depth; a press ended "done" held
    on "done" for the whole next trial, 300 steps)."""
    from tactile_grasp.planning import GraspPlanner

    def run(planner, task, world, n):
        obs, out = world.settle(), []
        for _ in range(n):
            st = planner.step({world.pad_name: obs.frame}, obs.q, obs.t)
            target = st.targets.pad_targets[world.pad_name] if st.targets else None
            out.append((st.action, st.reason, None if target is None else target.tolist()))
            obs = world.move_pad(target) if target is not None else world.settle()
        return out

    def world():
        return ButtonWorld("button_round", 3, "none", hand=hand)

    w = world()
    task = w.task()
    reused = GraspPlanner(w.hand, task, estimator=task.estimator, use_detector=False)
    run(reused, task, w, 20)
    assert task.phase == "locate" and task.depth() > 2e-3  # touched at 1.3 N
    task.phase = "done"  # as after a release
    reused.reset()
    assert task.phase == "touch" and task.depth() == 0.0 and task.locate_rounds == 0
    w2 = world()
    fresh_task = w2.task()
    fresh = GraspPlanner(w2.hand, fresh_task, estimator=fresh_task.estimator, use_detector=False)
    want = run(fresh, fresh_task, w2, 24)  # touch, locate, re-centre, touch again
    assert any(a == "recentre" for a, _, _ in want)
    assert run(reused, task, world(), 24) == want


def test_the_planner_takes_the_button_tasks_own_estimator(hand):
    """``GraspPlanner(hand, task)`` without ``estimator=`` plans a button task with its
    ButtonEstimator: the touch is confirmed on the first two frames whose summed
    normal force reaches PROBE_FORCE (the ideal frames' truth). With the lever-arm
    estimator the task saw no contact and pressed blind to its 8 mm abort (13.8 N on the
    cap at 7.8 mm, three neighbours triggered); an estimator without update/reset is
    named."""
    from tactile_grasp.planning import GraspPlanner
    from tactile_grasp.tasks.button import PROBE_FORCE

    w = ButtonWorld("button_round", 3, "none", hand=hand)
    task = w.task()
    planner = GraspPlanner(w.hand, task, use_detector=False)
    assert planner.estimator is task.estimator
    obs, forces = w.settle(), []
    for _ in range(40):
        forces.append(float(obs.ideal_frame.forces[..., 2].sum()))
        st = planner.step({w.pad_name: obs.frame}, obs.q, obs.t)
        if st.action == "hold":
            break
        obs = w.move_pad(st.targets.pad_targets[w.pad_name])
    assert st.reason.endswith("confirming the touch")
    assert forces[-1] >= PROBE_FORCE > max(forces[:-1])
    assert not w.triggered
    with pytest.raises(InputError, match="estimator.*update"):
        GraspPlanner(w.hand, task, estimator=object(), use_detector=False)


def test_recentring_prevents_a_neighbour_trigger():
    """3 mm toward button_round_2: pressing where the approach landed triggers the
    neighbour (reported as the failure), re-centring on the fitted cap does not."""
    cfg = ButtonWorldConfig(offset=(-3e-3, 0.0))
    blind = run_trial(
        "button_round", 0, config=cfg, recentre_tolerance=math.inf, neighbour_limit=math.inf
    )
    assert not blind.success
    assert "neighbour button_round_2 triggered" in blind.failure_reason
    assert "button_round_2" in blind.metrics["triggered"]
    guided = run_trial("button_round", 0, config=cfg)
    assert guided.success, guided.failure_reason
    assert guided.metrics["final_offset_mm"] < 1.0


def test_negative_seed_is_named(hand):
    with pytest.raises(InputError, match="seed=-1: expected a non-negative integer"):
        ButtonWorld("button_round", -1, hand=hand)


def test_infeasible_switch_ends_with_a_clear_status():
    """A switch whose trigger force needs more than the damage guard: abort at once."""
    sw = MicroSwitch(trigger_force=20.0, damage_force=30.0)
    panel = ButtonPanel.default(switch=sw)
    r = run_trial("button_rect", 0, panel=panel)
    assert not r.success
    assert r.failure_reason.startswith("aborted: infeasible")
    assert r.steps < 5
    assert r.metrics["damaged"] == []


def test_the_untouched_pad_reads_no_touch_at_harsh_noise():
    """At the hover pose (no contact) the harsh preset's 5 % noise put 0.9-1.9 N into the
    contact-masked force sum (its threshold is capped at a quarter of a noise frame's
    peak), past the 1.3 N touch force: the trial 'located' a cap at the hover pose and
    re-centred on noise. The whole pad's sum is zero-mean (its spread and a per-trial
    tare bias still reach 1.6 N now and then) and a touch needs two frames in a row:
    over eight seeds the first five frames start no cap fit."""
    from tactile_grasp.sim.trial import trial_seed

    for i in range(8):
        r = run_trial("button_rect", trial_seed(0, i), faults="harsh", max_steps=5)
        assert r.metrics["locate_rounds"] == 0, (i, r.history["action"])
        assert "recentre" not in r.history["action"]


def _decide_with_fit(world, task, centre_in_pad, phase="locate", rounds=0):
    """``task.decide`` on a stand-in estimate whose cap fit puts the cap centre at
    ``centre_in_pad`` [m] (pad frame, the pad at the world's current pose)."""
    from types import SimpleNamespace

    from tactile_grasp.tasks.button import CapFit

    task.phase = phase
    task.fit_ready = True
    task.locate_rounds = rounds
    fit = CapFit(np.asarray(centre_in_pad, float), 3, 20, 0.0)
    est = SimpleNamespace(stale=False, in_contact=True, normal_force=1.5, cap_fit=fit)
    return task.decide(SimpleNamespace(estimate=est, q=world.q))


def test_the_map_guard_acts_on_the_point_the_task_presses(hand):
    """A located cap nearer a neighbour's mapped place: re-centring onto it aborts
    (phase done, back to the hover point); with the locate rounds used up the task
    presses where it is, so the guard looks there: the pad still in the target's cell
    presses on and keeps its last centre estimate (the fit is astray)."""
    world = ButtonWorld("button_round", 0, config=ButtonWorldConfig(offset=(0.0, 0.0)), hand=hand)
    task = _task(world)
    pose = world.pad_pose()
    c0 = task._nominal_centre_in_hand()
    nb = next(b for b in world.panel.buttons if b.name != task.object_name)
    cb = task._mapped_centre_in_hand(nb)
    near_nb = pose.rotation.T @ (c0 + 0.8 * (cb - c0) - pose.position)  # pad frame
    d = _decide_with_fit(world, task, near_nb[:2])
    assert d.action == "abort" and task.phase == "done"
    assert d.reason.startswith("cap located nearer ") and "not pressing a neighbour" in d.reason
    np.testing.assert_allclose(d.pad_targets[task.pad], task.lateral)
    task.reset()
    before = task.centre_in_hand.copy()
    d = _decide_with_fit(world, task, near_nb[:2], rounds=task.max_locate_rounds)
    assert d.action == "press" and task.phase == "press"
    np.testing.assert_allclose(task.centre_in_hand, before)  # the astray fit is not kept


def test_a_cap_located_nearer_a_neighbours_place_is_not_pressed(hand):
    """The map's guard: a located cap whose centre lies nearer a neighbour's mapped
    centre than the target's is that neighbour (or a fit astray: the approach error is
    less than half the 9 mm cap pitch), so the task does not press it."""
    world = ButtonWorld("button_round", 0, config=ButtonWorldConfig(offset=(0.0, 0.0)), hand=hand)
    task = _task(world)
    c0 = task._nominal_centre_in_hand()
    assert task.nearer_neighbour(c0) is None
    mapped = {
        b.name: task._mapped_centre_in_hand(b)
        for b in world.panel.buttons
        if b.name != task.object_name
    }
    for cb in mapped.values():
        assert task.nearer_neighbour(cb) in mapped
    nearest = min(float(np.linalg.norm(cb - c0)) for cb in mapped.values())
    adjacent = {k: cb for k, cb in mapped.items() if np.linalg.norm(cb - c0) < 1.01 * nearest}
    assert adjacent
    for name, cb in adjacent.items():
        assert task.nearer_neighbour(cb) == name
        assert task.nearer_neighbour(c0 + 0.45 * (cb - c0)) is None  # short of half way
        assert task.nearer_neighbour(c0 + 0.55 * (cb - c0)) == name
        # along the press normal nothing changes: the test is in the panel plane
        assert task.nearer_neighbour(c0 + 0.45 * (cb - c0) + 5e-3 * task.normal) is None


def test_the_viewer_gets_the_force_the_pad_applies_to_the_panel():
    """The scene draws ``contact_forces`` as the force the pad applies to the object:
    at the press's peak it points out of the pad (along its outward normal), into the
    panel."""

    class Rec:
        def __init__(self):
            self.hand, self.peak = None, (0.0, None)

        def start_trial(self, task, object_name, hand, obj):
            self.hand = hand

        def record(self, t, *, q, contact_forces, cog_true_in_hand, **kw):
            ((pad, f),) = contact_forces.items()
            f = np.asarray(f, float)
            if np.linalg.norm(f) > self.peak[0]:
                out = self.hand.pad_poses(q)[pad].normal  # the pad's outward normal
                self.peak = (float(np.linalg.norm(f)), float(f @ out))

        def end_trial(self, result):
            pass

    rec = Rec()
    assert run_trial("button_round", 0, recorder=rec).success
    force, along = rec.peak
    assert force > 2.0 and along > 0.9 * force


@pytest.mark.parametrize(
    ("option", "name"),
    [
        ({"press_margin": float("nan")}, "press_margin"),
        ({"crown_radius": -1.0}, "crown_radius"),
        ({"max_locate_rounds": 2.7}, "max_locate_rounds"),
        ({"max_locate_rounds": 0}, "max_locate_rounds"),
        ({"max_shifts": -1}, "max_shifts"),
    ],
)
def test_button_task_checks_its_options(option, name):
    world = ButtonWorld("button_round", 0)
    with pytest.raises(InputError, match=name):
        world.task(**option)
    with pytest.raises(InputError, match="hover_position_in_hand"):
        world.task(start=[float("nan")] * 3)


def test_button_task_refuses_a_map_in_mm_a_non_rigid_pose_and_wrong_types(hand):
    """The map's panel pose and the hover point are where the pad is sent: in mm (the
    hover 121 m from the hand base), or a rotation that is none, they are refused
    naming the argument; a hand name or a missing panel is named too (an
    AttributeError before). The world's own map, 0.13 m away, passes."""
    w = ButtonWorld("button_round", 0, hand=hand)
    T, n = w.nominal_transform_panel_to_hand, w.press_normal_in_hand
    hover = w.pad_pose(w.hover_q).position
    assert 0.05 < np.linalg.norm(hover) < 0.5 and 0.05 < np.linalg.norm(T[:3, 3]) < 0.5

    def task(**kw):
        args = dict(hand=w.hand, panel=w.panel, nominal=T, hover=hover) | kw
        return ButtonTask(
            "button_round", args["hand"], "index", args["panel"], args["nominal"], n, args["hover"]
        )

    assert task().hover.tolist() == hover.tolist()
    t_mm = T.copy()
    t_mm[:3, 3] *= 1e3
    with pytest.raises(InputError, match=r"nominal_transform_panel_to_hand=.*given in mm"):
        task(nominal=t_mm)
    with pytest.raises(InputError, match=r"hover_position_in_hand=.*within 1 m.*given in mm"):
        task(hover=hover * 1e3)
    scaled = T.copy()
    scaled[:3, :3] *= 2.0
    with pytest.raises(InputError, match=r"(?s)nominal_transform_panel_to_hand.*rigid transform"):
        task(nominal=scaled)
    with pytest.raises(InputError, match=r"hand='allegro_right'.*Hand"):
        task(hand="allegro_right")
    with pytest.raises(InputError, match=r"panel='<NoneType>'.*ButtonPanel"):
        task(panel=None)


def test_move_pad_names_its_argument():
    w = ButtonWorld("button_round", 0)
    with pytest.raises(InputError, match="position_in_hand"):
        w.move_pad([float("nan"), 0.0, 0.0])
    with pytest.raises(InputError, match="position_in_hand"):
        w.move_pad([0.0, 0.0])


def test_a_panel_of_one_button_is_pressed():
    # no neighbour to protect: the task's neighbour limit is infinite (it raised on
    # min() of no neighbours before)
    panel = ButtonPanel((Button("button_round", get_object("button_round")),))
    r = run_trial("button_round", 0, panel=panel)
    assert r.success, r.failure_reason
    assert r.metrics["triggered"] == ["button_round"]
    assert r.metrics["neighbour_max_force_N"] == 0.0


@pytest.mark.parametrize(
    ("option", "name"),
    [
        ({"max_equilibrium_iter": 2.5}, "max_equilibrium_iter"),
        ({"max_equilibrium_iter": 0}, "max_equilibrium_iter"),
        ({"max_offset": 3.0}, "max_offset"),  # 3 mm typed as m
        ({"offset": (1e-3,)}, "offset"),
        ({"offset": (1e-3, float("nan"))}, "offset"),
        ({"offset": (2.0, 0.0)}, "offset"),
    ],
)
def test_button_world_config_checks_its_fields(option, name):
    with pytest.raises(InputError, match=name):
        ButtonWorldConfig(**option)
    assert ButtonWorldConfig(offset=np.array([1e-3, -2e-3])).offset == (1e-3, -2e-3)


def test_a_refused_frame_fails_the_trial_and_the_run_goes_on(monkeypatch):
    """A frame the planner's reading checks refuse (3 of 120 harsh button trials: a
    false alarm of the sign test) ends that trial with the reason, as in the tool
    trial; it once raised out of the run and lost every finished trial. Other bad input
    still raises."""
    from tactile_grasp.planning.planner import GraspPlanner

    def refuse(self, frames, q, t):
        raise InputError("frames['index']", "<frame>", "compressive normal forces")

    monkeypatch.setattr(GraspPlanner, "step", refuse)
    r = run_trial("button_rect", 0)
    assert not r.success and r.steps == 1
    assert r.failure_reason.startswith("frame refused by the planner: frames['index']")

    def bad(self, frames, q, t):
        raise InputError("q", "<q>", "joint angles")

    monkeypatch.setattr(GraspPlanner, "step", bad)
    with pytest.raises(InputError, match="q="):
        run_trial("button_rect", 0)


def test_bad_trial_options_are_named():
    with pytest.raises(InputError, match=r"options\['foo'\]=1: expected a keyword of"):
        run_trial("button_rect", 0, foo=1)
    with pytest.raises(InputError, match="max_steps=0: expected an integer >= 1"):
        run_trial("button_rect", 0, max_steps=0)
    # a parameter the world passes itself is no option (a "multiple values" TypeError)
    with pytest.raises(InputError, match=r"options\['pad'\]='x'"):
        run_trial("button_round", 0, pad="x")
    # the object by its own name (the world calls it its target)
    with pytest.raises(InputError, match="object_name='hex_key': expected one of button_"):
        run_trial("hex_key", 0)
    one = ButtonPanel((ButtonPanel.default().button("button_rect"),))
    with pytest.raises(InputError, match="object_name='button_round': expected one of button_rect"):
        run_trial("button_round", 0, panel=one)


def test_a_failed_press_that_triggered_the_target_says_so():
    # under the harsh preset a trial triggered its target and then aborted ("no
    # trigger within 6 mm of travel"): the reason held the planner's belief only
    from tactile_grasp.sim.button_trial import run_trial
    from tactile_grasp.sim.trial import trial_seed

    r = run_trial("button_rect", trial_seed(1, 1), faults="harsh")
    assert not r.success and "button_rect" in r.metrics["triggered"]
    assert r.failure_reason.startswith("aborted: ")
    assert r.failure_reason.endswith("; the target had triggered")


def test_button_task_guards_take_their_range_or_inf(hand):
    """A neighbour limit above 1 lets a neighbour trigger before the task backs off, a
    re-centring tolerance of 0.4 (mm typed as m) never re-centres and a crown radius of
    20 (mm) made the Hertz contact 1000x too wide: each is refused, naming it; inf
    switches a guard off."""
    w = ButtonWorld("button_round", 0, hand=hand)
    args = (w.hand, "index", w.panel, w.nominal_transform_panel_to_hand, w.press_normal_in_hand)
    hover = w.pad_pose(w.hover_q).position

    def task(**kw):
        return ButtonTask("button_round", *args, hover, **kw)

    for kw, text in (
        ({"neighbour_limit": 1.5}, r"neighbour_limit=1.5: expected a fraction in \(0, 1\], or inf"),
        ({"neighbour_limit": -0.5}, r"neighbour_limit=-0.5: expected a fraction in \(0, 1\]"),
        ({"neighbour_limit": "0.5"}, r"neighbour_limit='0.5': expected a number"),
        ({"neighbour_limit": 0.0}, r"neighbour_limit=0.0: expected a fraction in \(0, 1\]"),
        ({"recentre_tolerance": 0.4}, r"recentre_tolerance=0.4: expected .*\(0.0, 0.05\) m"),
        ({"crown_radius": 20.0}, r"crown_radius=20.0"),
    ):
        with pytest.raises(InputError, match=text):
            task(**kw)
    off = task(neighbour_limit=math.inf, recentre_tolerance=math.inf)
    assert off.neighbour_force_limit == math.inf and off.recentre_tolerance == math.inf
    t = task(neighbour_limit=1.0, recentre_tolerance=0.049, crown_radius=1.0)
    assert t.neighbour_force_limit == pytest.approx(
        min(b.switch.trigger_force for b in w.panel.buttons if b.name != "button_round")
    )


def _located_error(hand, name, seed, faults):
    """Lateral error [m] of the cap centre the button estimator locates from a touch at
    the probe force (the pad pressed straight down from the hover pose and held still,
    as the loop holds it to confirm the touch), and the approach's own error [m]."""
    from tactile_grasp.planning.planner import GraspPlanner

    w = ButtonWorld(name, seed, faults, hand=hand)
    task = _task(w)
    planner = GraspPlanner(
        w.hand,
        task,
        estimator=task.estimator,
        calibrations=None if w.calibration is None else {w.pad_name: w.calibration},
        use_detector=False,
        perceive_edges=False,
        crosstalk=0.0 if w.sensor is None else float(w.sensor.faults.crosstalk),
    )
    _press_to(w, w.pad_pose(w.hover_q).position, 1.3, step=0.1e-3)
    task.phase, task.fit_request, task.fit_ready = "locate", "locate", False
    for _ in range(30):
        obs = w.settle()
        if obs.frame is not None:
            planner.step({w.pad_name: obs.frame}, obs.q, obs.t)
        if task.fit_ready:
            break
    assert task.fit_ready
    b = w.panel.button(name)
    truth = (w.transform_panel_to_pad() @ np.array([*b.centre_in_panel, 0.0, 1.0]))[:2]
    fit = task.estimator._last.cap_fit
    return float(np.linalg.norm(fit.centre - truth)), float(np.linalg.norm(truth))


def test_the_cap_fit_averages_the_still_frames_of_a_harsh_touch(hand):
    """At the harsh preset one frame's cap fit landed farther from the true centre than
    the pad itself (median 3.5 mm over these six seeds against 3.1 mm of approach
    error): the light touch's taxels sit at 2-3 noise sigmas. The pad holds still to
    confirm the touch, so the fit takes the mean of the frames read there
    (``FIT_FRAMES``: the noise over sqrt(5)): median 1.3 mm, and every fit within 6 mm
    (a neighbour's cap is 9 mm away)."""
    from tactile_grasp.tasks.button import FIT_FRAMES

    assert FIT_FRAMES >= 3
    res = [_located_error(hand, "button_round", s, "harsh") for s in range(6)]
    err = np.array([e for e, _ in res])
    approach = np.array([a for _, a in res])
    assert np.median(err) < 2.0e-3, err
    assert np.median(err) < 0.7 * np.median(approach), (err, approach)
    assert err.max() < 6e-3, err


def test_a_fit_the_task_does_not_move_to_does_not_move_its_belief(hand):
    """With the locate rounds used up the task presses where the pad is; a last fit
    2 mm off (past the 1 mm the refine re-centres on, not nearer a neighbour) was
    still taken as the cap centre, so the force split looked for the cap 2 mm beside
    the pad (at the harsh preset a fit 5.5 mm off put the target's force on a
    neighbour, and its guard aborted). Such a fit leaves the estimate where it was;
    one within 1 mm is taken, as before."""
    world = ButtonWorld("button_round", 0, config=ButtonWorldConfig(offset=(0.0, 0.0)), hand=hand)
    task = _task(world)
    before = task.centre_in_hand.copy()
    d = _decide_with_fit(world, task, (2.0e-3, 0.0), rounds=task.max_locate_rounds)
    assert d.action == "press" and task.phase == "press"
    np.testing.assert_allclose(task.centre_in_hand, before, atol=1e-12)
    task.reset()
    pose = world.pad_pose()
    d = _decide_with_fit(world, task, (0.6e-3, 0.0), rounds=task.max_locate_rounds)
    assert d.action == "press"
    expect = pose.position + pose.rotation[:, 0] * 0.6e-3
    expect = expect - ((expect - pose.position) @ task.normal) * task.normal
    np.testing.assert_allclose(task.centre_in_hand, expect, atol=1e-9)


def test_a_refined_fit_the_task_does_not_move_to_is_undone(hand):
    """The refine fit replaces the centre estimate in the estimator; one more than
    1 mm off re-centres while a round is left, and with none left the task presses on:
    that fit is then undone (the estimate before it comes back), as one nearer a
    neighbour was."""
    from types import SimpleNamespace

    from tactile_grasp.tasks.button import CapFit

    world = ButtonWorld("button_round", 0, config=ButtonWorldConfig(offset=(0.0, 0.0)), hand=hand)
    task = _task(world)
    back = task.centre_in_hand.copy()
    pose = world.pad_pose()
    task.phase, task.refined, task.fit_ready, task.fit_request = "press", True, True, None
    task.locate_rounds = task.max_locate_rounds + 1
    task.centre_before_refine = back.copy()
    task.centre_in_hand = back + 2.0e-3 * pose.rotation[:, 0]
    fit = CapFit(np.array([2.0e-3, 0.0]), 3, 20, 0.0)
    est = SimpleNamespace(
        stale=False,
        in_contact=True,
        normal_force=2.2,
        target_force=1.0,
        target_force_std=0.0,
        off_target_force=0.0,
        off_target_centroid=np.full(2, np.nan),
        cap_fit=fit,
    )
    d = task.decide(SimpleNamespace(estimate=est, q=world.q))
    assert d.action == "press"
    np.testing.assert_allclose(task.centre_in_hand, back, atol=1e-12)


def _estimate_of(world, task, forces):
    """The button estimator's estimate of a frame of ``forces`` [N] (rows, cols, 3) at
    the world's pad pose."""
    from tactile_grasp.perception import perceive

    per = perceive(np.asarray(forces, float), task.pitch, ridge=False, valley_ratio=0.0)
    task.estimator.reset()
    return task.estimator.update({task.pad: per}, {task.pad: world.pad_pose()}, 0.0)


def _noisy_frame(rng, rows=16, cols=16, sigma=0.025):
    """The harsh preset's white noise (5 % of the 0.5 N normal and 0.25 N shear range)."""
    f = np.empty((rows, cols, 3))
    f[..., :2] = rng.normal(0.0, 0.5 * sigma, (rows, cols, 2))
    f[..., 2] = rng.normal(0.0, sigma, (rows, cols))
    return f


def _patch(task, centre, radius, force):
    """A paraboloid normal-force patch of ``force`` [N] in total, radius ``radius`` [m]
    about ``centre`` (pad frame [m])."""
    c = task.taxel_centres
    r2 = ((c[..., 0] - centre[0]) ** 2 + (c[..., 1] - centre[1]) ** 2) / radius**2
    w = np.clip(1.0 - r2, 0.0, None)
    out = np.zeros((*w.shape, 3))
    out[..., 2] = force * w / w.sum()
    return out


def test_a_neighbours_force_is_not_read_from_the_noise(hand):
    """The neighbour guard's force: at the harsh preset's noise the contact mask (its
    threshold capped at a quarter of the peak: 0.8-2 noise sigmas) put a fifth of the
    untouched taxels in contact, and their sum on an untouched neighbour read 1-2 N,
    near the guard's 2.1 N. Only taxels above the frame's noise, in patches of at
    least PATCH_FORCE, grown by their rim, count: over 12 seeded noise frames with a
    1.3 N touch on the target the most an untouched neighbour reads is 0.12 N on
    average and 0.22 N at most (without the rim 0.22 / 0.37 N; the bare contact mask:
    0.9 N and 1.3 N), and a 1 N patch on a neighbour's cap reads 0.91-1.22 N (without
    the rim 0.80-1.27 N)."""
    world = ButtonWorld(
        "button_rect", 0, config=ButtonWorldConfig(offset=(0.0, 0.0), angle_error=0.0), hand=hand
    )
    task = _task(world)
    rot = task.cap_rotation_in_pad(world.pad_pose())
    offsets = dict(zip(task.layout_names, (off for _, off in task.layout(rot))))
    nb = "button_round"
    u = offsets[nb] / np.linalg.norm(offsets[nb])
    rng = np.random.default_rng(7)
    idle, pressed = [], []
    for _ in range(12):
        touch = _patch(task, (0.0, 0.0), 3.0e-3, 1.3)
        est = _estimate_of(world, task, touch + _noisy_frame(rng))
        idle.append(max(est.neighbour_forces.values()))
        on_nb = _patch(task, 6.5e-3 * u, 1.5e-3, 1.0)
        est = _estimate_of(world, task, touch + on_nb + _noisy_frame(rng))
        pressed.append(est.neighbour_forces[nb])
    assert np.mean(idle) < 0.3 and max(idle) < 0.45, idle
    assert 0.7 < min(pressed) and max(pressed) < 1.35, pressed


def test_the_target_force_carries_its_noise(hand):
    """The target force sums every taxel of the cap's outline, most of them unloaded on
    a large cap: its standard error is the taxel noise times sqrt(n). The robust
    noise level of seeded white noise of 0.025 N comes out within 6 %, and the
    estimate's ``target_force_std`` is that times the square root of the taxels
    summed."""
    from tactile_grasp.tasks.button import _noise_level

    world = ButtonWorld(
        "button_irregular",
        0,
        config=ButtonWorldConfig(offset=(0.0, 0.0), angle_error=0.0),
        hand=hand,
    )
    task = _task(world)
    rng = np.random.default_rng(3)
    frame = _noisy_frame(rng) + _patch(task, (0.0, 0.0), 3.0e-3, 1.3)
    _, sigma = _noise_level(frame[..., 2], np.ones((16, 16), bool))
    assert sigma == pytest.approx(0.025, rel=0.06)
    est = _estimate_of(world, task, frame)
    _, on_target = task.estimator._owners(world.pad_pose())
    assert on_target.sum() > 150  # the irregular cap covers most of the pad
    assert est.target_force_std == pytest.approx(sigma * math.sqrt(on_target.sum()), rel=1e-9)


def _press_decisions(world, task, forces, std):
    """``task.decide`` in the press phase on stand-in estimates with these target
    forces [N] and standard error ``std`` [N], the pad stepping down as told."""
    from types import SimpleNamespace

    task.reset()
    task.phase, task.touch_depth = "press", 0.0
    out = []
    for f in forces:
        est = SimpleNamespace(
            stale=False,
            in_contact=True,
            normal_force=f,
            target_force=f,
            target_force_std=std,
            off_target_force=0.0,
            off_target_centroid=np.full(2, np.nan),
            cap_fit=None,
        )
        task.refined = True  # no refine fit in between
        out.append(task.decide(SimpleNamespace(estimate=est, q=world.q)).action)
    return out


def test_the_force_cue_takes_the_target_force_one_standard_error_down(hand):
    """Two frames 0.1 N past the stop force release a noise-free press; with a
    standard error of 0.3 N (the harsh preset on a large cap, whose presses released
    on noise before the 2.5 N trigger) the press goes on until the force less its
    standard error passes the stop force."""
    world = ButtonWorld("button_round", 0, config=ButtonWorldConfig(offset=(0.0, 0.0)), hand=hand)
    task = _task(world)
    s = task.stop_force
    assert _press_decisions(world, task, [s + 0.1, s + 0.1], 0.0) == ["press", "release"]
    assert _press_decisions(world, task, [s + 0.1] * 3, 0.3) == ["press"] * 3
    assert _press_decisions(world, task, [s + 0.35, s + 0.35], 0.3) == ["press", "release"]


def test_the_stiffness_cue_takes_the_slope_one_standard_error_down(hand):
    """The bottoming-out cue's stiffness is the least-squares slope of the target force
    over depth less its standard error, ``std / sqrt(sum (d - mean d)^2)``: samples on
    a 5 N/mm line 0.1 mm apart give 5 N/mm exactly without noise and that less
    ``std / 0.4183 mm`` with it."""
    world = ButtonWorld("button_round", 0, config=ButtonWorldConfig(offset=(0.0, 0.0)), hand=hand)
    task = _task(world)
    d = np.arange(6) * 0.1e-3
    task.history = [(float(x), 1.0 + 5000.0 * float(x)) for x in d]
    assert task._stiffness() == pytest.approx(5000.0, rel=1e-9)
    spread = math.sqrt(float(((d - d.mean()) ** 2).sum()))
    assert spread == pytest.approx(0.4183e-3, rel=1e-3)
    assert task._stiffness(0.3) == pytest.approx(5000.0 - 0.3 / spread, rel=1e-9)


def _straddle_reads(hand, target, neighbour, seed, frames=8):
    """A tared harsh-preset pad pressed halfway from the ``target`` cap toward the
    ``neighbour`` cap (the task's map true) until the neighbour's cap carries the task's
    neighbour guard force: the true force on it [N] and the neighbour force the button
    estimator reads on ``frames`` frames there [N]."""
    from tactile_grasp.perception import perceive
    from tactile_grasp.tasks.button import TARE_FRAMES

    w = ButtonWorld(
        target,
        seed,
        "harsh",
        config=ButtonWorldConfig(offset=(0.0, 0.0), angle_error=0.0),
        hand=hand,
    )
    task = _task(w)
    w.settle()
    tare = [f for f in (w.settle().frame for _ in range(TARE_FRAMES)) if f is not None]
    cal = w.calibration.retare(tare[-1].with_forces(np.mean([f.forces for f in tare], axis=0)))
    d = w.true_cap_centre_in_hand(neighbour) - w.true_cap_centre_in_hand(target)
    p = w.pad_pose(w.hover_q).position + 0.5 * d
    obs = w.move_pad(p, lateral=False)
    while obs.cap_forces[neighbour] < task.neighbour_force_limit:
        p = p + 0.02e-3 * w.press_normal_in_hand
        obs = w.move_pad(p, lateral=False)
    truth, reads = obs.cap_forces[neighbour], []
    while len(reads) < frames:
        obs = w.settle()
        if obs.frame is None:
            continue
        per = perceive(
            np.asarray(cal.compensate(obs.frame).forces, float),
            task.pitch,
            ridge=False,
            valley_ratio=0.0,
            crosstalk=float(w.sensor.faults.crosstalk),
        )
        est = task.estimator.update({task.pad: per}, {task.pad: w.pad_pose()}, obs.t)
        reads.append(est.neighbour_forces[neighbour])
    return truth, np.array(reads)


@pytest.mark.parametrize(
    ("target", "neighbour", "seed"),
    [("button_round", "button_rect", 2), ("button_rect", "button_round", 1)],
)
def test_a_neighbour_at_its_guard_force_reads_it_at_harsh_noise(hand, target, neighbour, seed):
    """A press straddling two caps, the neighbour's cap at the guard force (0.85 of its
    trigger force): the neighbour force the guard reads must not fall short of it, or
    the neighbour triggers first. Summing only the taxels above the frame's noise (about
    2 sigmas in a pressed frame) cut the patch's rim: 1.47 and 1.64 N read on average
    for 2.13 N here (in half of 36 such presses the neighbour triggered before the guard
    fired); with the patches grown by their rim, within 10 % of the truth."""
    truth, reads = _straddle_reads(hand, target, neighbour, seed)
    assert truth == pytest.approx(2.13, abs=0.03)
    assert abs(reads.mean() - truth) < 0.1 * truth, (truth, reads)
