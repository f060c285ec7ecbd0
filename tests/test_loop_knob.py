"""Knob-turn loop: the world's mechanics, the rim measurement, the axis estimator, trials."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError, UnknownNameError
from tactile_grasp.objects import EccentricKnob, get_object
from tactile_grasp.sensor import PadSimulator, TactileSensor, calibrate
from tactile_grasp.sim.knob_trial import run_trial
from tactile_grasp.sim.knob_world import HOME_Q, PADS, KnobWorld
from tactile_grasp.sim.trial import run_trials
from tactile_grasp.tasks.knob import (
    KnobAxisEstimator,
    KnobTask,
    measure_rim,
)

KNOB = EccentricKnob()
DEG = math.pi / 180.0


# ----------------------------------------------------------------------------- sensing
def test_measure_rim_matches_the_applied_load():
    obj = get_object("knob_eccentric")
    sim = PadSimulator("fingertip_16x16")
    fr = sim.simulate(obj, obj.pose_on_pad("rim"), normal_force=9.0, tangential_force=(0.4, -2.5))
    m = measure_rim(fr.forces, fr.pad.pitch)
    np.testing.assert_allclose(m.shear_force, [0.4, -2.5], atol=1e-6)
    assert m.normal_force == pytest.approx(9.0, rel=1e-6)
    # taxel-level centre of pressure vs the fine-grid truth
    np.testing.assert_allclose(m.centre_of_pressure, fr.truth.centre_of_pressure, atol=0.2e-3)


def test_measure_rim_checks_its_arguments():
    f = np.zeros((16, 16, 3))
    with pytest.raises(InputError, match="forces"):
        measure_rim(f[..., 2], 1e-3)
    with pytest.raises(InputError, match="offset"):
        measure_rim(f, 1e-3, np.zeros((16, 16)))
    for pitch in (0.0, float("nan"), -1e-3):
        with pytest.raises(InputError, match="pitch"):
            measure_rim(f, pitch)


def test_measure_rim_with_default_faults_after_compensation_and_tare():
    obj = get_object("knob_eccentric")
    sim = PadSimulator("fingertip_16x16")
    sensor = TactileSensor("fingertip_16x16", "default", seed=5)
    cal = calibrate(sensor)
    temp = sensor.faults.reference_temperature + 10.0
    from tactile_grasp.estimation.measure import Tare
    from tactile_grasp.sensor import TactileFrame

    zero = np.zeros((16, 16, 3))
    tare = Tare.from_frames(
        [
            cal.compensate(sensor.read(TactileFrame(zero, sim.pad, 3.0 + 0.02 * i, temp)))
            for i in range(4)
        ]
    )
    fr = sim.simulate(
        obj,
        obj.pose_on_pad("rim"),
        normal_force=10.0,
        tangential_force=(0.0, 3.0),
        temperature=temp,
        timestamp=3.2,
        sensor=sensor,
    )
    m = measure_rim(
        cal.compensate(fr).forces, 1e-3, tare.offset, noise_std=tare.noise_std[2], crosstalk=0.01
    )
    assert m.n_filled > 0  # dead taxels inside the contact were filled
    assert m.shear_force[1] == pytest.approx(3.0, rel=0.05)
    assert m.normal_force == pytest.approx(10.0, rel=0.05)


def test_measure_rim_without_contact_is_none():
    assert measure_rim(np.zeros((16, 16, 3)), 1e-3) is None


# ----------------------------------------------------------------------------- world
def _closed_world(angle=0.0, axis=(1e-3, -2e-3), grip=10.0, yaw=0.0):
    w = KnobWorld(KNOB, axis, angle, faults="none", seed=1)
    q = HOME_Q.copy()
    q[:2] = w.cap_centre
    q[3] = yaw
    w.close(q, grip)
    return w


def test_world_stick_law_agrees_with_the_sensor_brush_solver():
    w = _closed_world()
    law = w._law(10.0)
    assert law.f_max == pytest.approx(w.mu * 10.0, rel=1e-3)  # sliding at mu N
    obj = get_object("knob_eccentric")
    sim = PadSimulator("fingertip_16x16")
    for frac in (0.2, 0.5, 0.8):
        u = frac * law.u_slip
        f = law.force(u)
        fr = sim.simulate(obj, obj.pose_on_pad("rim"), normal_force=10.0, tangential_force=(0, f))
        # the sensor's brush solver, under the world's force, displaces by u
        assert fr.truth.displacement[1] == pytest.approx(u, rel=0.03)
        assert not fr.truth.gross_slip


def test_free_knob_settles_at_the_edge_of_its_friction_band():
    w = KnobWorld(KNOB, (0.0, 0.0), 5.0 * DEG, faults="none", seed=0)
    w.open()
    n, td, tf = KNOB.detents_per_rev, KNOB.detent_torque, KNOB.friction_torque
    assert abs(td * math.sin(n * w.angle)) == pytest.approx(tf, rel=1e-6)
    assert w.angle == pytest.approx(math.asin(tf / td) / n, rel=1e-6)


def _turn_about(w, centre, dth):
    from tactile_grasp.tasks.knob import _rotate_about

    return w.move(_rotate_about(w.q, np.asarray(centre), dth))


def test_knob_is_in_quasi_static_equilibrium_while_turned():
    w = _closed_world()
    _turn_about(w, w.axis_in_hand, 3.0 * DEG)
    contacts = w._contacts(w.q)
    from tactile_grasp.sim.knob_world import _s

    tau = sum(
        w.state[p].force * float(contacts[p][1] @ _s(contacts[p][0] - w.axis_in_hand)) for p in PADS
    )
    detent = KNOB.detent_torque * math.sin(KNOB.detents_per_rev * w.angle)
    assert tau - detent == pytest.approx(KNOB.friction_torque, abs=1e-6)  # driven: +tau_f
    assert 0.0 < w.angle < 3.0 * DEG  # the knob lags the fingers (pad compliance)
    assert w.slips == 0


def test_turning_about_the_cap_centre_loads_the_pads_in_common_mode():
    e = KNOB.eccentricity
    # axis offset along the pinch axis (e_y at yaw 0): C - A = (0, e). Eq. (1) with the
    # hand turned about C: u_L - u_R = -dtheta (lambda_L(A) - lambda_R(A)) = 2 e dtheta
    w = _closed_world(axis=(0.0, 0.0), angle=-90.0 * DEG)
    theta0 = w.angle
    _turn_about(w, w.cap_centre.copy(), 2.0 * DEG)
    dth = w.angle - theta0
    assert dth > 0.5 * DEG
    assert w.state["left"].u - w.state["right"].u == pytest.approx(2 * e * dth, rel=0.05)
    # axis offset across the pinch axis: C - A = (e, 0): no common mode to first order,
    # but the cap centre moves along e_y by -e dtheta, and the fingers follow it
    w2 = _closed_world(axis=(0.0, 0.0), angle=0.0)
    theta0 = w2.angle
    _turn_about(w2, w2.cap_centre.copy(), 2.0 * DEG)
    dth2 = w2.angle - theta0
    u_l, u_r = w2.state["left"].u, w2.state["right"].u
    assert abs(u_l - u_r) < 0.05 * abs(u_l)
    assert w2.q[6] - w2.q[7] == pytest.approx(-2 * e * dth2, rel=0.05)


def test_estimator_recovers_the_axis_from_noise_free_probes():
    w = _closed_world(axis=(1.5e-3, -1.0e-3), angle=40.0 * DEG, grip=12.0)
    task = KnobTask("knob_eccentric", 0.5)
    from tactile_grasp.tasks.knob import KnobPlanner

    planner = KnobPlanner(task)
    planner.set_grip(12.0)
    obs = w._observe()
    est, _, _ = planner.cycle(obs.frames, obs.q, obs.t)
    theta0 = w.angle
    for _ in range(4):
        obs = _turn_about(w, est.cap_centre_in_hand, 2.0 * DEG)
        est, _, _ = planner.cycle(obs.frames, obs.q, obs.t)
    assert np.linalg.norm(est.axis_in_hand[:2] - w.axis_in_hand) < 0.1e-3
    assert est.turned == pytest.approx(w.angle - theta0, abs=0.02 * DEG)


def _pinch_pads(centre, radius, yaw):
    """pad -> 4x4 pad-to-hand pose of a pinch across a rim (hand plane z = 0): the
    pads at ``centre ± radius e_y``, their y axes (the rim tangents) ``∓e_x``, their
    normals towards the rim."""
    ex = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    ey = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    out = {}
    for p, s in (("left", 1.0), ("right", -1.0)):
        tf = np.eye(4)
        tf[:3, :3] = np.column_stack([np.array([0.0, 0.0, 1.0]), -s * ex, -s * ey])
        tf[:2, 3] = np.asarray(centre, float) + s * radius * ey[:2]
        out[p] = tf
    return out


@pytest.mark.parametrize("step_deg", [4.0, 8.0, 30.0])
def test_the_angle_estimate_is_exact_for_finite_steps(step_deg):
    """A pinch that turns with the knob (no stick change) about the true axis: the
    estimate is the knob's angle whatever the step. Its first-order sum of the pads'
    motions (a chord, 2R sin(step)) lost step^3/6 a step: a whole turn in 8 deg
    steps came to 358.83 deg (the trials' 1.0-1.2 deg drift at step_angle 8 deg)."""
    r, e = KNOB.cap_radius, 3e-3
    axis = np.array([1.2e-3, -0.7e-3])
    est = KnobAxisEstimator(r)
    step = step_deg * DEG
    n = round(360.0 / step_deg)
    zero = {p: np.zeros(2) for p in PADS}
    u = {p: 0.0 for p in PADS}
    for k in range(n + 1):
        th = k * step  # the knob angle about -z; the cap centre and the pinch turn with it
        c = axis + e * np.array([math.cos(th), -math.sin(th)])
        est.update(_pinch_pads(c, r, 0.3 - th), zero, u, 0.0)
    assert est.turned == pytest.approx(2.0 * math.pi, abs=1e-9)


def test_estimator_rejects_bad_arguments():
    with pytest.raises(InputError, match="cap_radius"):
        KnobAxisEstimator(-1.0)
    with pytest.raises(InputError, match="target"):
        KnobTask("knob_eccentric", float("nan"))
    with pytest.raises(UnknownNameError):
        KnobWorld(KNOB, (0.0, 0.0), faults="bad")
    with pytest.raises(InputError, match="knob"):
        KnobWorld("knob", (0.0, 0.0))
    with pytest.raises(InputError, match="seed=-1: expected a non-negative integer"):
        KnobWorld(KNOB, (0.0, 0.0), seed=-1)
    with pytest.raises(InputError, match="seed=-3: expected a non-negative integer"):
        run_trial(seed=-3)


# ----------------------------------------------------------------------------- trials
@pytest.mark.parametrize("seed,faults", [(0, "none"), (2, "none"), (3, "default"), (6, "default")])
def test_trial_reaches_the_target_within_one_degree_without_slip(seed, faults):
    r = run_trial("knob_eccentric", seed, faults)
    assert r.success, r.failure_reason
    assert abs(r.metrics["final_angle_error_rad"]) <= 1.0 * DEG
    assert r.metrics["true_slips"] == 0 and r.slips == 0 and r.drops == 0
    assert r.metrics["axis_error_m"] < 0.3e-3  # the axis came from the shear field
    assert r.regrasps == 1  # re-placed once about the estimated axis
    assert r.peak_force <= 15.0
    assert len(r.metrics["loop_cycle_s"]) >= r.steps


def test_same_seed_same_result():
    a = run_trial("knob_eccentric", 4, "default")
    b = run_trial("knob_eccentric", 4, "default")

    def strip(r):
        d = r.as_dict(with_history=True)
        d.pop("final_cog_offset_mm")  # NaN for the knob
        d["metrics"] = {k: v for k, v in d["metrics"].items() if k != "loop_cycle_s"}
        return d

    assert strip(a) == strip(b)
    c = run_trial("knob_eccentric", 5, "default")
    assert c.metrics["target_rad"] != a.metrics["target_rad"]


def test_turning_without_the_axis_estimate_slips_and_the_planner_sees_it():
    r = run_trial("knob_eccentric", 0, "none", use_axis_estimate=False)
    assert not r.success
    assert r.metrics["true_slips"] > 0
    assert r.slips > 0  # detected from the shear at the friction limit
    assert "slip" in r.failure_reason


def test_lost_contact_is_reported_as_a_drop():
    r = run_trial("knob_eccentric", 0, "none", lose_contact_at_step=15)
    assert not r.success
    assert r.drops == 1
    assert "drop" in r.failure_reason


def test_detent_too_strong_for_the_friction_ends_with_a_clear_status():
    strong = EccentricKnob(detent_torque=1.0)
    r = run_trial("knob_eccentric", 0, "none", knob=strong)
    assert not r.success
    assert r.failure_reason.startswith("infeasible")
    assert r.steps <= 3
    assert r.metrics["status"] == "abort"


def test_run_trials_runs_the_knob_task():
    s = run_trials("knob", trials=2, seed=1, progress=False)
    assert s.success_rate == 1.0
    assert np.isfinite(s.loop_hz) and s.loop_hz > 0


def test_unknown_object_is_rejected():
    with pytest.raises(UnknownNameError):
        run_trial("screwdriver", 0)


def test_grasp_planner_runs_the_turning_steps_with_the_knob_estimator():
    from tactile_grasp.planning.planner import GraspPlanner
    from tactile_grasp.tasks.knob import KnobEstimate, KnobGraspEstimator

    task = KnobTask("knob_eccentric", 12.0 * DEG)
    w = _closed_world(axis=(0.5e-3, 0.8e-3), angle=0.0, grip=12.0)  # C - A along e_x
    planner = GraspPlanner(w.hand, task, estimator=KnobGraspEstimator(task), use_detector=False)
    theta0 = w.angle
    obs = w._observe()
    actions = []
    for _ in range(12):
        ps = planner.step(obs.frames, obs.q, obs.t)
        actions.append(ps.action)
        assert isinstance(ps.estimate, KnobEstimate)
        assert ps.forces is not None and ps.forces.ok  # QP about the estimated axis
        if ps.action != "turn":
            break
        obs = w.move(ps.targets.q, ps.grip_force)
    assert actions[0] == "turn" and actions[-1] == "release"
    est = ps.estimate
    assert est.turned == pytest.approx(w.angle - theta0, abs=0.2 * DEG)
    assert abs(w.angle - theta0 - task.target) < 1.0 * DEG
    assert np.linalg.norm(est.axis_in_hand[:2] - w.axis_in_hand) < 0.3e-3
    assert w.slips == 0


def _planner_turn(task, yaw, max_steps=40, faults="none", seed=1):
    """The GraspPlanner path (``decide``) on a closed world: turn, and on a re-grasp
    unload, let go, re-grasp at the decision's target and tell the planner; a step
    without a target (a dropped frame: "squeeze" or "hold") reads the pads again."""
    from tactile_grasp.planning.planner import GraspPlanner
    from tactile_grasp.tasks.knob import KnobGraspEstimator

    if faults == "none":
        w = _closed_world(axis=(0.5e-3, 0.8e-3), angle=0.0, grip=12.0, yaw=yaw)
    else:
        w = KnobWorld(KNOB, (0.5e-3, 0.8e-3), 0.0, faults=faults, seed=seed)
        q = HOME_Q.copy()
        q[:2] = w.cap_centre
        q[3] = yaw
        w.close(q, 12.0)
    estimator = KnobGraspEstimator(task)
    planner = GraspPlanner(
        w.hand,
        task,
        estimator=estimator,
        use_detector=False,
        calibrations=dict(w.calibrations),
        crosstalk=w.sensors["left"].faults.crosstalk,
    )
    theta0 = w.angle
    obs = w._observe()
    actions, moved_free = [], []
    for _ in range(max_steps):
        ps = planner.step(obs.frames, obs.q, obs.t)
        actions.append(ps.action)
        if ps.action == "regrasp":
            q = ps.targets.q
            assert w.hand.within_limits(q)
            assert ps.targets.data["remaining"] == pytest.approx(task.target - ps.estimate.turned)
            est = ps.estimate
            for _ in range(20):
                if estimator.unloaded(est):
                    break
                obs = w.move(estimator.unload_target(w.q, est))
                est = planner.step(obs.frames, obs.q, obs.t).estimate
            before = w.angle
            w.open()
            moved_free.append(w.angle - before)
            w.move(q)
            obs = w.close(q, 12.0)
            planner.regrasp_done()
            continue
        if ps.action in ("squeeze", "hold") and ps.targets is None:
            obs = w._observe()
            continue
        if ps.action != "turn":
            break
        assert w.hand.within_limits(ps.targets.q)
        obs = w.move(ps.targets.q, ps.grip_force)
    return w, ps, actions, moved_free, theta0


@pytest.mark.parametrize(
    "target,yaw", [(12.0, -3.05), (60.0, -2.3), (-60.0, 2.3), (60.0, -2.5), (-60.0, 2.5)]
)
def test_the_grasp_planner_path_regrasps_before_the_wrists_limit(target, yaw):
    """Near the wrist's yaw limit, the task's turn step commanded a yaw beyond it (the
    world refused the target: an InputError out of the user's loop). It now asks for
    a re-grasp at a yaw that fits the rest of the turn; unloaded first, the knob keeps
    its angle when let go, ``regrasp_done`` keeps the angle turned so far (it reset
    the estimate: a 60 deg target turned 89 deg), and the turn ends within the
    tolerance. From yaw -/+2.5 the re-grasp comes 16 deg into the turn, just past the
    detent's crest (n theta = 192 deg), where the pads' torque passes through 0 at the
    edge of the friction band: let go with the -0.5 mN m braking torque there
    (``abs(pad_torque) < UNLOADED_TORQUE``), the knob fell 13.05 deg into the next
    detent unseen (a 13.25 deg error); :meth:`KnobGraspEstimator.unloaded` asks for a
    torque the way of the turn."""
    task = KnobTask("knob_eccentric", target * DEG)
    w, ps, actions, moved_free, theta0 = _planner_turn(task, yaw)
    assert actions.count("regrasp") == 1 and actions[-1] == "release"
    assert abs(moved_free[0]) < 0.2 * DEG  # the pads left next to no torque on the knob
    assert abs(w.angle - theta0 - task.target) < 1.0 * DEG
    assert ps.estimate.turned == pytest.approx(w.angle - theta0, abs=1.0 * DEG)
    assert w.slips == 0


def test_the_grasp_planner_path_lets_go_without_the_knob_settling_back():
    """The GraspPlanner path's unloading (``unload_target`` / ``unloaded``) aimed at a
    small torque the way of the turn also where the pads unload the knob by turning
    back, the knob following them down its detent: let go, the knob settled back by
    that torque, unseen, 0.111 and 0.094 deg at the two let-goes of a whole turn
    (ended 0.261 deg short, no faults), 0.092 deg in this half turn (ended 0.152 deg
    short). The estimator now keeps the unloading's direction from the grasp's
    first unloading step (as the trial loop does): 0.002 deg, 0.068 deg short."""
    task = KnobTask("knob_eccentric", 180.0 * DEG)
    w, ps, actions, moved_free, theta0 = _planner_turn(task, -1.0, max_steps=200)
    assert ps.action == "release" and actions.count("regrasp") == 1
    assert abs(moved_free[0]) < 0.01 * DEG
    assert abs(w.angle - theta0 - task.target) < 0.1 * DEG
    assert ps.estimate.turned == pytest.approx(w.angle - theta0, abs=0.05 * DEG)


def test_the_knob_estimator_names_its_pinch_pads_and_takes_its_pads_preset():
    # a hand whose pads are not 'left' / 'right' never started an estimate, and the
    # stick law was the 16 x 16 pad's whatever the hand's pads were
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.sensor import get_pad
    from tactile_grasp.tasks.knob import KnobGraspEstimator

    task = KnobTask("knob_eccentric", 12.0 * DEG)
    est = KnobGraspEstimator(task)
    with pytest.raises(InputError, match=r"perceptions=\['index', 'thumb'\].*'left', 'right'"):
        est.update({"thumb": None, "index": None}, {}, 0.0)
    assert est.update({"left": None, "right": None}, {}, 0.0).n_frames == 0  # dropped
    from dataclasses import replace

    stiff = replace(get_pad("fingertip_16x16"), name="stiff_knob_pad", E=1.0e6)
    mine = KnobGraspEstimator(task, pad=stiff)
    assert mine.pad is stiff and est.pad == get_pad("fingertip_16x16")
    # the stick law's tangential stiffness is the layer's, G / t per area: twice E, twice k
    assert mine._law(2.0).k == pytest.approx(2.0 * est._law(2.0).k, rel=1e-12)
    with pytest.raises(InputError, match="task"):
        KnobGraspEstimator("knob_eccentric")
    # the planner refuses an estimator of other pads than the hand's
    from tactile_grasp.hand import Hand
    from tactile_grasp.planning.planner import GraspPlanner

    hand = Hand.load("pinch_gripper")
    with pytest.raises(InputError, match=r"estimator=.*'stiff_knob_pad'.*pad='fingertip_16x16'"):
        GraspPlanner(hand, task, estimator=mine, use_detector=False)
    GraspPlanner(hand, task, estimator=est, use_detector=False)  # its own pads: accepted


def test_knob_planner_memory_is_bounded_over_a_long_run(monkeypatch):
    """A planner run for hours keeps its newest cycle times only: it kept every one
    (32 bytes a cycle, 115 MB an hour at 1 kHz)."""
    import gc
    import tracemalloc

    from tactile_grasp.tasks import knob as knob_mod
    from tactile_grasp.tasks.knob import KnobPlanner

    monkeypatch.setattr(knob_mod, "CYCLE_TIMES_KEPT", 100)
    w = _closed_world()
    planner = KnobPlanner(KnobTask("knob_eccentric", 0.5))
    planner.set_grip(10.0)
    obs = w._observe()

    def cycles(n, start):
        for k in range(n):
            est, _, _ = planner.cycle(obs.frames, obs.q, obs.t + 0.01 * (start + k))
            assert est is not None

    cycles(150, 0)
    # the memory the knob module's own lines hold (the whole process's total moved by
    # as much as the effect under xdist, 30 B a cycle in a fresh clone's run)
    only_knob = [tracemalloc.Filter(True, knob_mod.__file__)]
    tracemalloc.start()
    try:
        cycles(1050, 150)  # the first 1200 cycles fill the solvers' and numpy's caches
        gc.collect()
        s0 = tracemalloc.take_snapshot().filter_traces(only_knob)
        cycles(600, 1200)
        gc.collect()
        s1 = tracemalloc.take_snapshot().filter_traces(only_knob)
    finally:
        tracemalloc.stop()
    grown = sum(st.size_diff for st in s1.compare_to(s0, "filename"))
    assert len(planner.cycle_times) == 100
    assert all(t > 0.0 for t in planner.cycle_times)
    assert grown / 600 < 8.0  # bytes a cycle (32 when every cycle time was kept)


def test_knob_planner_refuses_frames_in_mn_and_raw_arrays():
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.tasks.knob import KnobPlanner

    w = _closed_world()
    planner = KnobPlanner(KnobTask("knob_eccentric", 0.5))
    planner.set_grip(12.0)
    obs = w._observe()
    with pytest.raises(InputError, match=r"frames\['left'\]='<ndarray>': expected a TactileFrame"):
        planner.cycle({p: f.forces for p, f in obs.frames.items()}, obs.q, obs.t)
    with pytest.raises(InputError, match=r"frames\['left'\].*a frame in mN"):
        planner.cycle(
            {p: f.with_forces(f.forces * 1000) for p, f in obs.frames.items()}, obs.q, obs.t
        )
    est, _, _ = planner.cycle(obs.frames, obs.q, obs.t)  # the frames in N are fused
    assert est is not None


def test_the_wrist_target_is_checked_the_fingers_are_the_worlds():
    """A finger out of travel leaves the world's own q beyond the finger limits (and
    the hand open); moving to it again is no error. A wrist joint beyond its limits
    (a yaw in degrees) is refused by name."""
    w = KnobWorld(EccentricKnob(), (0, 0), 0.0)
    w.move(HOME_Q)
    w.close(HOME_Q, 8.0)
    qt = w.q.copy()
    qt[1] += 0.02
    w.move(qt, 8.0)
    assert w.q[6] < 0.0 and not w.closed  # out of travel
    w.move(w.q)  # the trial's retry on a stale frame
    bad = HOME_Q.copy()
    bad[5] = 90.0
    with pytest.raises(InputError, match=r"q_target\[5\].*limits"):
        w.move(bad)
    with pytest.raises(InputError, match=r"q\[5\].*limits"):
        w.close(bad, 8.0)


def test_a_whole_turn_in_large_steps_ends_on_its_target():
    """step_angle 8 deg (twice the default) over a whole turn ended 1.04 deg past the
    target (seed 0; 1.03-1.24 deg for seeds 0-4 under the default faults): the
    estimate lost step^3/6 a step. Now within 0.5 deg, as at the default step."""
    r = run_trial(seed=0, faults="none", target=2.0 * math.pi, step_angle=8.0 * DEG)
    assert r.success, r.failure_reason
    assert abs(r.metrics["final_angle_error_rad"]) < 0.5 * DEG


@pytest.mark.parametrize(
    "seed,faults,target", [(0, "none", 2.0 * math.pi), (1, "default", -5.0), (5, "default", 4.5)]
)
def test_a_turn_beyond_one_grasp_is_made_in_several(seed, faults, target):
    """The wrist's yaw spans ±π: a full turn failed on it ("wrist out of its range").
    The trial now lets go before the limit and grasps again further back; the angle
    estimate carries over the re-grasps, the knob does not move while it is let go
    (the pads were unloaded), and the turn ends within the tolerance, without slip."""
    r = run_trial(seed=seed, faults=faults, target=target)
    assert r.success, r.failure_reason
    assert abs(r.metrics["final_angle_error_rad"]) <= 1.0 * DEG
    assert r.metrics["true_slips"] == 0 and r.drops == 0
    # the first re-placement and at least one re-grasp at the wrist's limit (one
    # grasp turns at most 2 pi minus the margins; these seeds' first grasp less)
    assert r.regrasps >= 2
    h = r.history
    err = np.abs(np.asarray(h["turned_est"]) - np.asarray(h["turned_true"]))
    assert err.max() < 1.0 * DEG  # the estimate tracked the knob across every re-grasp
    # nor did the knob turn unseen while let go: with the unloading cut at 8 steps, a
    # knob rolled back off a detent's crest was let go with 16 mN m on it and turned
    # on 0.79 deg (seed 5 at 4.5 rad; 0.10 deg on the other re-grasps)
    d = np.asarray(h["turned_true"]) - np.asarray(h["turned_est"])
    assert np.abs(np.diff(d)).max() < 0.3 * DEG
    assert r.metrics["turned_true_rad"] == pytest.approx(target, abs=1.0 * DEG)


def test_the_knob_keeps_its_angle_when_let_go_for_a_regrasp(monkeypatch):
    """Pads that unload the knob by turning back (it follows them down a detent) were
    let go with a small torque the way of the turn, which held it at the edge of its
    friction band: let go, it settled back by 0.09-0.12 deg each time, unseen (a whole
    turn, seed 0: -0.221 deg). They now let go with a small torque the way the knob
    last moved: it keeps its angle and the turn ends on the estimate's target."""
    moved = []
    opened = KnobWorld.open

    def open_(self):
        before, held = self.angle, self.closed
        obs = opened(self)
        if held:
            moved.append(self.angle - before)
        return obs

    monkeypatch.setattr(KnobWorld, "open", open_)
    r = run_trial(seed=0, faults="none", target=2.0 * math.pi)
    assert r.success, r.failure_reason
    assert r.regrasps >= 2 and len(moved) == r.regrasps + 1  # the last: the release at the end
    np.testing.assert_allclose(moved[:-1], 0.0, atol=1e-12)
    assert abs(r.metrics["final_angle_error_rad"]) < 0.05 * DEG


def test_the_ablation_keeps_its_grasp_and_a_turn_past_one_revolution_is_refused():
    """Without the axis estimate there is no re-placement: a turn beyond the wrist's
    range fails that trial with the reason (the run goes on); a target of more than
    one turn is refused up front (it was accepted and failed on the wrist)."""
    r = run_trial(seed=0, target=5.0, use_axis_estimate=False)
    assert not r.success and r.failure_reason.startswith("wrist out of its range")
    for bad in (2.0 * math.pi + 0.01, -7.0, float("nan")):
        with pytest.raises(InputError, match="target="):
            run_trial(seed=0, target=bad)
    # a whole turn of 25 detents, 25 x pitch, is 9e-16 past 2 pi: a whole turn
    knob = EccentricKnob(detents_per_rev=25)
    full = 25 * knob.detent_pitch
    assert full > 2.0 * math.pi
    assert KnobTask("knob_eccentric", full, knob=knob).target == full
    assert KnobTask("knob_eccentric", -full, knob=knob).target == -full
    r = run_trial(seed=0, target=full, knob=knob, max_steps=1)  # taken, not refused
    assert r.metrics["target_rad"] == full and "step limit 1" in r.failure_reason


def test_a_knob_the_wrist_cannot_turn_is_refused_up_front():
    """With 1 detent a turn, the re-grasp room (half a pitch, pi, + 0.05) left a grasp
    that cannot finish its turn nothing to turn (pi - 0.05 - 3.19 - step < 0): a whole
    turn re-grasped until the step limit (seed 4 of 0-4, default faults: 5 re-grasps,
    314.5 deg short) or ran the wrist out of its range (seeds 2, 4 before). Such a turn
    is refused, naming the knob; a turn that fits one grasp, or a knob with 2 detents,
    is taken."""
    one = EccentricKnob(detents_per_rev=1)
    for target in (2.0 * math.pi, -3.1):
        with pytest.raises(InputError, match=r"knob=.*detents_per_rev=1.*target="):
            KnobTask("knob_eccentric", target, knob=one)
    with pytest.raises(InputError, match=r"knob=.*detents_per_rev=1"):
        run_trial(seed=4, faults="default", target=2.0 * math.pi, knob=one)
    assert KnobTask("knob_eccentric", 3.0, knob=one).target == 3.0  # within one grasp
    two = EccentricKnob(detents_per_rev=2)
    assert KnobTask("knob_eccentric", 2.0 * math.pi, knob=two).knob is two
    # 2 detents with a step of 1.5 rad: pi - 0.05 - (pi/2 + 0.05) - 1.5 < 0
    with pytest.raises(InputError, match=r"step_angle"):
        KnobTask("knob_eccentric", 2.0 * math.pi, knob=two, step_angle=1.5)


def test_unloaded_asks_for_a_small_torque_the_way_of_the_turn():
    """Let go with a braking torque, a knob past a detent's crest falls into the next
    detent: :func:`unloaded` takes 0 <= sign(direction) tau < UNLOADED_TORQUE, and
    :func:`unload_angle` aims at the middle of that band."""
    from tactile_grasp.tasks.knob import UNLOADED_TORQUE, KnobPlanner, unload_angle, unloaded

    u = UNLOADED_TORQUE
    assert unloaded(0.5 * u, 1.0) and unloaded(-0.5 * u, -1.0) and unloaded(0.0, 0.3)
    assert not unloaded(-0.1 * u, 1.0) and not unloaded(0.1 * u, -1.0)  # braking
    assert not unloaded(1.01 * u, 1.0) and not unloaded(-1.01 * u, -1.0)
    law = KnobPlanner(KnobTask()).law(12.0)
    r = KNOB.cap_radius
    assert unload_angle(0.5 * u, law, r, KNOB, 1.0) == 0.0
    assert unload_angle(-0.5 * u, law, r, KNOB, -1.0) == 0.0
    # a braking torque is taken off by turning on, the way of the turn
    assert unload_angle(-0.5 * u, law, r, KNOB, 1.0) > 0.0
    assert unload_angle(0.5 * u, law, r, KNOB, -1.0) < 0.0
    k_rot = 2.0 * law.f[1] / law.u[1] * r**2
    k_det = KNOB.detent_torque * KNOB.detents_per_rev
    assert unload_angle(0.05, law, r, KNOB) == pytest.approx(-0.6 * 0.05 * (1 / k_rot + 1 / k_det))


def test_a_knob_without_detents_is_unloaded_by_the_pads_alone():
    """A detent no stronger than the bearing friction never pulls the knob after the
    fingers, so only the pads' stiffness counts in the unloading step; the detent's
    compliance with a 1e-6 N m/rad floor made it -3e4 rad for 0.05 N m, and a knob
    without detents failed every trial at its first unloading ('wrist out of its
    range: q_target[3]=12040.67')."""
    from tactile_grasp.tasks.knob import KnobPlanner, unload_angle

    plain = EccentricKnob(detent_torque=0.0)
    law = KnobPlanner(KnobTask(knob=plain)).law(12.0)
    r = plain.cap_radius
    k_rot = 2.0 * law.f[1] / law.u[1] * r**2
    assert unload_angle(0.05, law, r, plain) == pytest.approx(-0.6 * 0.05 / k_rot)
    weak = EccentricKnob(detent_torque=0.02, friction_torque=0.02)  # never pulls either
    assert unload_angle(0.05, law, r, weak) == pytest.approx(-0.6 * 0.05 / k_rot)
    res = run_trial(seed=0, target=1.0, knob=plain)
    assert res.success, res.failure_reason
    assert abs(res.metrics["final_angle_error_rad"]) < 0.5 * DEG


def test_regrasp_rules_against_hand_worked_cases():
    """:func:`must_regrasp` and :func:`regrasp_yaw` on a ±π wrist (room 0.31 rad)."""
    from tactile_grasp.tasks.knob import REGRASP_MARGIN, must_regrasp, regrasp_room, regrasp_yaw

    lim = (-math.pi, math.pi)
    room = regrasp_room(EccentricKnob())
    assert room == pytest.approx(math.radians(15.0) + REGRASP_MARGIN)
    # the rest fits this grasp (end yaw -0.93): turn on, even near a limit
    assert not must_regrasp(0.0, 1.0, 0.07, lim, room)
    assert not must_regrasp(-3.0, 0.1, 0.07, lim, room)  # ends at -3.03 > -pi + 0.03
    # the rest does not fit (end yaw -3.93): let go once within room of the limit
    assert must_regrasp(-3.0, 1.0, 0.07, lim, room)
    assert not must_regrasp(-2.0, 3.0, 0.07, lim, room)  # far from it yet: turn on
    assert must_regrasp(3.0, -1.0, -0.07, lim, room)  # the other way round
    # the limit behind the turn does not count: a re-grasp next to the upper limit
    # for a turn that lowers the yaw turns on (it let go at once: 9 of 100 full turns
    # failed "right after a re-grasp")
    assert not must_regrasp(3.0, 6.2, 0.07, lim, room)
    assert not must_regrasp(-3.0, -6.2, -0.07, lim, room)
    # a yaw that fits the whole rest: psi itself, then psi - pi ...
    assert regrasp_yaw(0.3, 1.0, lim) == pytest.approx(0.3)
    assert regrasp_yaw(0.3, -3.2, lim) == pytest.approx(0.3 - math.pi)
    # none fits 5.5 rad: the one that leaves the most range in the turn's direction
    assert regrasp_yaw(2.0, 5.5, lim) == pytest.approx(2.0)
    assert regrasp_yaw(2.0, -5.5, lim) == pytest.approx(2.0 - math.pi)
    assert regrasp_yaw(-0.3, 5.5, lim) == pytest.approx(-0.3 + math.pi)


def test_the_release_of_a_done_trial_is_reported():
    """A done trial reports the knob after the hand lets go too, at rest in the
    friction band of a detent, while its other figures stay the held knob's."""
    with pytest.raises(InputError, match="target"):
        run_trial(seed=1, target="abc")
    r = run_trial(seed=2, target=0.75)  # 43 deg: between two detents (30 deg apart)
    m = r.metrics
    assert r.success and abs(m["final_angle_error_rad"]) <= math.radians(1.0)
    assert m["turned_true_rad"] == pytest.approx(0.75 + m["final_angle_error_rad"], abs=1e-12)
    knob = EccentricKnob()
    band = math.asin(knob.friction_torque / knob.detent_torque) / knob.detents_per_rev
    off = m["released_knob_angle_rad"] % knob.detent_pitch
    assert min(off, knob.detent_pitch - off) <= band + 1e-9  # at rest on a detent
    assert abs(m["released_angle_error_rad"] - m["final_angle_error_rad"]) > math.radians(1.0)


def test_knob_task_world_and_planner_check_their_arguments():
    from tactile_grasp.tasks.knob import KnobPlanner

    with pytest.raises(UnknownNameError, match="object_name='button_round'"):
        KnobTask("button_round", 0.5)
    with pytest.raises(InputError, match="grip_max=5.0: expected a force >= grip_min"):
        KnobTask("knob_eccentric", 0.5, grip_min=20.0, grip_max=5.0)
    with pytest.raises(InputError, match="target='abc'"):
        KnobTask("knob_eccentric", "abc")
    # angles in degrees read as rad, and a knob model that is none, are named (a
    # target of 90 turned 14 revolutions; knob="x" was an AttributeError)
    for kw, text in (
        ({"target": 90.0}, r"target=90.0: expected a number in \[-6.28.*in degrees"),
        ({"tolerance": 1.0}, r"tolerance=1.0: expected a number in \(0.0, 0.78.*in degrees"),
        ({"step_angle": 4.0}, r"step_angle=4.0: expected a number in \(0.0, 1.57"),
        ({"stop_tolerance": 0.0}, r"stop_tolerance=0.0: expected a number in \(0.0"),
        ({"knob": "x"}, r"knob='x': expected an EccentricKnob"),
    ):
        with pytest.raises(InputError, match=text):
            KnobTask("knob_eccentric", **{"target": 0.5, **kw})
    assert KnobTask("knob_eccentric", -math.radians(120.0)).target == -math.radians(120.0)
    planner = KnobPlanner(KnobTask("knob_eccentric", 0.5))
    for bad in (float("nan"), 0.0):
        with pytest.raises(InputError, match="grip="):
            planner.set_grip(bad)
    for kw, name in (
        ({"angle": float("nan")}, "angle"),
        ({"frame_interval": -1.0}, "frame_interval"),
        ({"drop_every": 0}, "drop_every"),
    ):
        with pytest.raises(InputError, match=name):
            KnobWorld(KNOB, (0.0, 0.0), **kw)


def test_a_refused_frame_fails_the_knob_trial(monkeypatch):
    """As in the tool and button trials: a frame the reading checks refuse fails the
    trial with the reason (the run goes on); other bad input raises."""
    from tactile_grasp.sim import knob_trial

    def refuse(self, frames, q, t):
        raise InputError("frames['thumb']", "<frame>", "compressive normal forces")

    monkeypatch.setattr(knob_trial.KnobPlanner, "cycle", refuse)
    r = run_trial("knob_eccentric", 0)
    assert not r.success
    assert r.failure_reason == (
        "frame refused by the planner: frames['thumb']='<frame>': expected compressive normal forces"
    )

    def bad(self, frames, q, t):
        raise InputError("q", "<q>", "joint angles")

    monkeypatch.setattr(knob_trial.KnobPlanner, "cycle", bad)
    with pytest.raises(InputError, match="q="):
        run_trial("knob_eccentric", 0)


def test_bad_knob_trial_budgets_are_named():
    """``lose_contact_at_step`` 0 or 5.5 injected nothing and the trial succeeded."""
    for key, bad in (("max_steps", 0), ("lose_contact_at_step", 0), ("lose_contact_at_step", 5.5)):
        with pytest.raises(InputError, match=f"{key}={bad}: expected an integer >= 1"):
            run_trial("knob_eccentric", 0, **{key: bad})
    # the step is checked (by the task) before the default budget divides by it: a
    # ZeroDivisionError before
    with pytest.raises(InputError, match=r"step_angle=0.0: expected a number in \(0.0"):
        run_trial("knob_eccentric", 0, step_angle=0.0)


def test_the_recorded_regrasp_shows_the_open_hand_going_round():
    """The viewer's animation of a multi-grasp turn: the re-grasp's open and free
    move were not recorded, so consecutive recorded steps jumped half a turn in yaw
    with the fingers closed on both (the animation turned the gripping hand about
    the knob). Those steps are recorded now, with ``readings={}``: not frames the
    planner was given, so ``--record-frames`` keeps them out."""

    class Capture:
        def __init__(self):
            self.q, self.given = [], []

        def start_trial(self, *args, **kwargs):
            pass

        def end_trial(self, *args, **kwargs):
            pass

        def record(self, t, q=None, readings=None, **kwargs):
            self.q.append(np.array(q, float))
            self.given.append(readings is None or bool(readings))

    rec = Capture()
    r = run_trial(seed=0, target=-2.0 * math.pi, recorder=rec)
    assert r.success and r.regrasps == 2
    q = np.asarray(rec.q)
    open_ = (q[:, 6] > 0.029) & (q[:, 7] > 0.029)  # HOME_Q's open fingers, 0.03 m
    jumps = np.where(np.abs(np.diff(q[:, 3])) > 0.1)[0]  # turning steps: 0.07 rad
    assert len(jumps) == r.regrasps
    assert open_[jumps].all() and open_[jumps + 1].all()
    assert rec.given.count(False) == 2 * r.regrasps


def test_decide_times_the_regrasp_by_the_planners_own_hand():
    """``decide`` took the stock pinch gripper's yaw limits whatever hand the planner
    was given; it now reads them from the context's hand (the stock ones without)."""
    from types import SimpleNamespace

    from tactile_grasp.tasks.knob import KnobEstimate

    task = KnobTask("knob_eccentric", 60.0 * DEG)
    z = np.zeros(3)
    est = KnobEstimate(0.0, 10, z, np.full(2, 1e-5), z[:2], 0.0, 0.0, 0.0, z, mass=0.05)
    q = HOME_Q.copy()
    q[3] = -1.2
    ctx = SimpleNamespace(estimate=est, in_contact={"left": True, "right": True}, q=q)
    assert task.decide(SimpleNamespace(**vars(ctx), hand=None)).action == "turn"  # +-pi
    narrow = SimpleNamespace(lower_limits=np.full(8, -1.5), upper_limits=np.full(8, 1.5))
    d = task.decide(SimpleNamespace(**vars(ctx), hand=narrow))
    assert d.action == "regrasp"  # -1.2 - 60 deg leaves [-1.5, 1.5]
    assert -1.5 + 0.05 <= d.q_target[3] - task.target <= 1.5


@pytest.mark.parametrize("faults,tol", [("none", 0.3), ("default", 0.5)])
def test_the_grasp_planner_path_measures_the_rim_as_the_knob_planner_does(faults, tol):
    """The knob estimator behind GraspPlanner read each pad's shear and normal force
    from the perception's contact summary, which sums the taxels above its contact
    threshold only: on the rim 9-10 % of the shear and 4-5 % of the normal force
    were lost, and a 180 deg turn ended 0.83 deg long on ideal frames, 1.6-2.3 deg
    under the default faults (seeds 0-4). ``measure_rim`` on the segmented forces, as
    KnobPlanner measures, ends it within 0.2 / 0.35 deg."""
    task = KnobTask("knob_eccentric", 180.0 * DEG)
    w, ps, actions, _, theta0 = _planner_turn(task, 1.5, max_steps=80, faults=faults, seed=0)
    assert actions[-1] == "release"
    assert abs(w.angle - theta0 - task.target) < tol * DEG
    assert ps.estimate.turned == pytest.approx(w.angle - theta0, abs=tol * DEG)


def test_the_grasp_planner_path_holds_until_a_new_grasp_is_measured():
    """Right after a re-grasp the turn is measured from the new grasp's first fused
    frame pair. A dropped frame on the first step after it returned the old
    estimate, and ``decide`` turned on: that step went unmeasured (2.75 deg lost in a
    full turn under the default faults). It now holds, and turns once a fresh pair is
    fused."""
    from tactile_grasp.planning.planner import GraspPlanner
    from tactile_grasp.tasks.knob import KnobGraspEstimator

    task = KnobTask("knob_eccentric", 60.0 * DEG)
    w = _closed_world(axis=(0.5e-3, 0.8e-3), angle=0.0, grip=12.0)
    estimator = KnobGraspEstimator(task)
    planner = GraspPlanner(w.hand, task, estimator=estimator, use_detector=False)
    obs = w._observe()
    for _ in range(3):
        ps = planner.step(obs.frames, obs.q, obs.t)
        assert ps.action == "turn" and ps.estimate.fused
        obs = w.move(ps.targets.q, ps.grip_force)
    n = ps.estimate.n_frames
    planner.regrasp_done()  # (the same grasp: the hand lets go and closes here)
    obs = w._observe()
    dropped = dict(obs.frames, left=None)
    ps = planner.step(dropped, obs.q, obs.t)
    assert ps.action == "hold" and ps.targets is None
    assert not ps.estimate.fused and ps.estimate.n_frames == n
    turned = ps.estimate.turned
    obs = w._observe()
    ps = planner.step(obs.frames, obs.q, obs.t)
    assert ps.action == "turn" and ps.estimate.fused
    assert ps.estimate.n_frames == n + 1
    assert ps.estimate.turned == turned  # the new grasp's first pair: its reference


def _staggered_turn(task, yaw, max_steps=80):
    """The GraspPlanner path with pads read at alternate loop ticks: on each step one
    pad's frame is new and the other's its last reading again (the planner fuses the
    pair once both have a new one). A step without a target reads the pads again; the
    unloading before a re-grasp counts its fused steps (20 at most, as run_trial)."""
    from tactile_grasp.planning.planner import GraspPlanner
    from tactile_grasp.tasks.knob import KnobGraspEstimator

    w = _closed_world(axis=(0.5e-3, 0.8e-3), angle=0.0, grip=12.0, yaw=yaw)
    estimator = KnobGraspEstimator(task)
    planner = GraspPlanner(w.hand, task, estimator=estimator, use_detector=False)
    theta0 = w.angle
    last = dict(w._observe().frames)
    tick = [0]

    def read():
        obs = w._observe()
        tick[0] += 1
        stale = "right" if tick[0] % 2 == 0 else "left"
        frames = dict(obs.frames, **{stale: last[stale]})
        last.update({p: f for p, f in frames.items() if p != stale})
        return frames, obs

    log = {"steps": [], "peak": 0.0, "moved_free": [], "unload_torque": []}
    frames, obs = read()
    for _ in range(max_steps):
        ps = planner.step(frames, obs.q, obs.t)
        log["steps"].append(ps)
        if ps.action == "regrasp":
            est, fused = ps.estimate, 0
            while not estimator.unloaded(est) and fused < 20:
                w.move(estimator.unload_target(w.q, est))
                frames, obs = read()
                est = planner.step(frames, obs.q, obs.t).estimate
                fused += getattr(est, "fused", True)
            log["unload_torque"].append(est.pad_torque)
            before = w.angle
            w.open()
            log["moved_free"].append(w.angle - before)
            w.move(ps.targets.q)
            w.close(ps.targets.q, 12.0)
            planner.regrasp_done()
        elif ps.action == "turn":
            w.move(ps.targets.q, ps.grip_force)
        elif ps.targets is not None or ps.action not in ("hold", "squeeze"):
            break
        log["peak"] = max(log["peak"], w.angle - theta0)
        frames, obs = read()
    return w, ps, log, theta0


def test_the_grasp_planner_path_holds_on_a_step_without_fused_frames():
    """A step whose frames are not fused (a dropped or repeated frame, or pads read at
    alternate ticks waiting for their pair) returns the last estimate, from before
    the last turn. ``decide`` turned again from it, so each remainder was turned
    twice: with the pads read at alternate ticks a 20 deg turn reached 26.2 deg, rocked
    about the target for 33 steps and ended 0.58 deg off, its estimate 0.58 deg from
    the truth (the pairs mixed a frame from before a move with one after it). It now
    holds on such a step (``estimate.fused`` False): 15 steps, 0.02 deg."""
    task = KnobTask("knob_eccentric", 20.0 * DEG)
    w, ps, log, theta0 = _staggered_turn(task, 1.5)
    assert ps.action == "release"
    assert log["peak"] < 22.0 * DEG  # one detent's pull past the target at most
    assert abs(w.angle - theta0 - task.target) < 0.1 * DEG
    assert ps.estimate.turned == pytest.approx(w.angle - theta0, abs=0.2 * DEG)
    assert len(log["steps"]) <= 16
    for s in log["steps"]:
        assert s.estimate.fused == (s.action != "hold")
        if not s.estimate.fused:
            assert s.targets is None


def test_the_knob_unload_holds_still_on_an_estimate_not_fused():
    """``unload_target`` turned the pinch by the torque of an estimate from before the
    last unloading step: with the pads read at alternate ticks every step was taken
    twice, the torque rocked between -20 and +21 mN m for 20 steps and the hand let
    go at -16.8 mN m, braking (the knob sat next to a detent's centre, or it would
    have fallen into the next one). On an estimate not fused it keeps ``q``; the
    unloading then ends within the band after its 12 fused steps."""
    from dataclasses import replace

    from tactile_grasp.tasks.knob import UNLOADED_TORQUE, KnobGraspEstimator

    task = KnobTask("knob_eccentric", 60.0 * DEG)
    w, ps, log, theta0 = _staggered_turn(task, -2.5)
    assert [s.action for s in log["steps"]].count("regrasp") == 1 and ps.action == "release"
    assert 0.0 <= log["unload_torque"][0] < UNLOADED_TORQUE
    assert abs(log["moved_free"][0]) < 0.2 * DEG
    assert abs(w.angle - theta0 - task.target) < 1.0 * DEG
    assert w.slips == 0
    # the method itself: the same estimate fused moves, not fused keeps q
    est = KnobGraspEstimator(task)
    fused = log["steps"][0].estimate
    assert fused.fused and abs(fused.pad_torque) > 0.0
    q = w.q.copy()
    assert np.max(np.abs(est.unload_target(q, fused) - q)) > 1e-6
    np.testing.assert_array_equal(est.unload_target(q, replace(fused, fused=False)), q)


def test_the_unloading_helpers_name_bad_input():
    """unload_target / unloaded given something other than a KnobEstimate, or a q of
    the wrong shape, raised a bare AttributeError / IndexError."""
    from tactile_grasp.tasks.knob import KnobEstimate, KnobGraspEstimator

    task = KnobTask("knob_eccentric", 60.0 * DEG)
    est = KnobGraspEstimator(task)
    z = np.zeros(3)
    good = KnobEstimate(0.0, 3, z, np.full(2, 1e-5), z[:2], 0.1, 1e-3, 0.0, z, mass=0.05)
    with pytest.raises(InputError, match=r"estimate='<dict>': expected a KnobEstimate"):
        est.unloaded({"pad_torque": 0.0})
    with pytest.raises(InputError, match=r"estimate='<NoneType>'"):
        est.unload_target(HOME_Q, None)
    with pytest.raises(InputError, match=r"q"):
        est.unload_target(HOME_Q[:3], good)
    q = est.unload_target(HOME_Q, good)
    assert q.shape == (8,) and est.unloaded(good)  # 1 mN m the way of the turn


def test_a_reset_knob_estimator_forgets_the_last_normal_force():
    """reset() kept the last grasp's fused normal force, which the stick law of
    unload_target reads (H9): a reset estimator now unloads as a fresh one."""
    from tactile_grasp.tasks.knob import KnobEstimate, KnobGraspEstimator

    task = KnobTask("knob_eccentric", 60.0 * DEG)
    fresh, used = KnobGraspEstimator(task), KnobGraspEstimator(task)
    used._normal_force = 14.0  # as after a grasp at 14 N
    used.reset()
    z = np.zeros(3)
    est = KnobEstimate(0.0, 3, z, np.full(2, 1e-5), z[:2], 0.1, 0.02, 0.0, z, mass=0.05)
    np.testing.assert_array_equal(used.unload_target(HOME_Q, est), fresh.unload_target(HOME_Q, est))


def test_the_unloading_direction_is_back_only_while_the_pads_push_the_turn_on():
    """One rule for the trial loop and the GraspPlanner path (``unload_direction``):
    back while the pads push the knob the way of the turn beyond the unloaded band,
    else the turn's way (a braking torque, or one already inside the band)."""
    from tactile_grasp.tasks.knob import UNLOADED_TORQUE, unload_direction

    small = 0.5 * UNLOADED_TORQUE
    for turn in (1.0, -1.0):
        assert unload_direction(turn * 10 * UNLOADED_TORQUE, turn) == -turn
        assert unload_direction(turn * small, turn) == turn
        assert unload_direction(-turn * 10 * UNLOADED_TORQUE, turn) == turn
        assert unload_direction(0.0, turn) == turn
