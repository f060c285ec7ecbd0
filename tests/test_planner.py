"""GraspPlanner and LeverArmEstimator against the pinch world's ground truth and analytic cases."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError, OutOfRangeError, UnknownNameError
from tactile_grasp.hand import Hand
from tactile_grasp.planning import (
    ACTIONS,
    Decision,
    GraspPlanner,
    LeverArmEstimator,
    PlanStep,
)
from tactile_grasp.sim.world import PinchWorld
from tactile_grasp.tasks import Task, patch_contact
from tactile_grasp.tasks.tool import ToolTask


@pytest.fixture(scope="module")
def hand():
    return Hand.load("pinch_gripper")


def _held(hand, name="hex_key", offset=-0.02, tilt=0.175, grip=3.0, faults="none"):
    """A tool held off the support; ``tilt`` [rad] (0.175 rad = 10 deg)."""
    world = PinchWorld(hand, name, faults=faults, seed=3)
    world.place(offset, tilt)
    world.step(grip, support=1.0)
    ws = world.step(grip, support=0.0)
    return world, ws


def test_patch_contact_gamma_is_hertz_soft_finger():
    c = patch_contact([0.0, 0.0, 0.0], [0.0, 1.0, 0.0], 0.6, area=math.pi * 0.002**2)
    assert c.model == "soft"
    # gamma = (3 pi / 16) mu a
    assert c.torsion_coefficient == pytest.approx(3 * math.pi / 16 * 0.6 * 0.002, rel=1e-12)


def test_patch_contact_names_a_bad_area_or_normal():
    """A negative area was clipped to the smallest radius, a NaN one named as a NaN
    ``torsion_coefficient``, and a zero normal as NaN with a RuntimeWarning."""
    for area, text in ((-1e-5, "area=-1e-05: expected a number >= 0 in m"), (math.nan, "area")):
        with pytest.raises(InputError, match=text):
            patch_contact([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 0.5, area)
    with pytest.raises(InputError, match=r"normal=\[0.0, 0.0, 0.0\]: expected a non-zero"):
        patch_contact([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0.5, 1e-5)
    c = patch_contact([0.0, 0.0, 0.0], [0.0, 0.0, 2.0], 0.5, 0.0)  # the smallest patch
    assert c.normal.tolist() == [0.0, 0.0, 1.0]
    assert c.torsion_coefficient == pytest.approx(3 * math.pi / 16 * 0.5 * 2e-4)


def test_estimator_reads_the_lever_arm(hand):
    """Ideal frames: the COG from torsion / load matches the world's true COG."""
    world, ws = _held(hand, offset=-0.025)
    planner = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    planner.begin_estimate()
    for _ in range(3):
        ws = world.step(world.grip)
        st = planner.step(ws.frames, world.q, ws.t)
    est = st.estimate
    a_true = world.axis_in_hand()
    # the COG estimate lies on the true COG's vertical line (lever arm), within 0.3 mm,
    # and its offset along the axis matches the truth's 25 mm (sign: the axis' sign)
    lever_err = (est.cog_in_hand - world.cog_in_hand()) @ np.cross(
        world.pinch_axis(), world.gravity / np.linalg.norm(world.gravity)
    )
    assert abs(lever_err) < 3e-4, lever_err
    assert abs(est.cog_offset) == pytest.approx(0.025, abs=5e-4)
    assert abs(abs(est.axis_in_hand @ a_true) - 1.0) < 1e-3
    assert est.tilt == pytest.approx(
        math.asin(abs(a_true @ world.gravity) / np.linalg.norm(world.gravity))
        * np.sign(est.axis_in_hand @ world.gravity),
        abs=np.deg2rad(1.0),
    )
    assert est.mass == pytest.approx(world.mass, rel=0.02)


def test_step_forces_balance_and_map_to_torques(hand):
    world, ws = _held(hand, offset=-0.015)
    task = ToolTask("hex_key")
    planner = GraspPlanner(hand, task, use_detector=False)
    st = planner.step(ws.frames, world.q, ws.t)
    assert isinstance(st, PlanStep)
    assert st.action in ACTIONS
    assert st.forces is not None and st.forces.ok
    # the solved contact wrenches balance the worst task wrench: sum f = -w_force
    f_sum = st.forces.forces.sum(axis=0)
    w = task.task_wrench_set(st.estimate)
    assert np.min(np.linalg.norm(w[:, :3] + f_sum, axis=1)) < 1e-6
    # torques: tau = sum J_i^T [f_i; M_i n_i] at the contact points, recomputed with
    # the hand's own torque map (Jacobian shifted to the point in the pad frame)
    poses = hand.pad_poses(world.q)
    wr, pts = {}, {}
    for p, c, f, m in zip(hand.pad_names, st.contacts, st.forces.forces, st.forces.torsions):
        wr[p] = np.concatenate([f, m * c.normal])
        p_hand = c.position + st.estimate.cog_in_hand
        pts[p] = poses[p].rotation.T @ (p_hand - poses[p].position)
    np.testing.assert_allclose(
        st.torques, hand.joint_torques(wr, world.q, points_in_pad=pts), atol=1e-12
    )
    # the finger joints push with the normal force (prismatic: tau = -J^T f along y)
    assert np.abs(st.torques[6:8]).max() == pytest.approx(st.forces.normal_forces.max(), rel=1e-6)
    assert st.quality.force_closure
    assert st.quality.epsilon > 0
    assert st.quality.torque_ok
    assert st.grip_force >= st.quality.grip_required
    assert set(st.timings) >= {"detect", "perceive", "estimate", "qp", "check", "replan", "total"}


def test_required_grip_matches_the_soft_finger_limit(hand):
    """Analytic: two antipodal soft fingers on the pinch axis carry a moment about that
    axis by torsion only, so N = M / (gamma_1 + gamma_2) per pad (ideal frames)."""
    world, ws = _held(hand, offset=-0.03, tilt=0.0)
    task = ToolTask("hex_key")
    planner = GraspPlanner(hand, task, use_detector=False)
    planner.begin_estimate()
    st = None
    for _ in range(14):
        ws = world.step(world.grip)
        st = planner.step(ws.frames, world.q, ws.t)
        if st.estimate.converged:
            break
    est = st.estimate
    assert est.converged
    w = est.mass * np.linalg.norm(est.gravity_in_hand)
    gammas = sum(c.torsion_coefficient for c in st.contacts)
    # the hardest task wrench: the weight plus the 1 N push along gravity, at the COG,
    # 30 mm from the pinch line; its tangential part needs far less
    moment = (w + task.disturbance_force) * abs(est.cog_offset)
    torsion_need = moment / gammas
    friction_need = (w + task.disturbance_force) / (2 * task.mu * math.cos(math.pi / 8))
    assert torsion_need > 5 * friction_need
    assert st.quality.grip_required == pytest.approx(torsion_need, rel=0.02)
    assert st.quality.min_torsion_margin == pytest.approx(0.0, abs=1e-6)


def test_dropped_frame_reuses_the_last_perception(hand):
    world, ws = _held(hand)
    planner = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    st0 = planner.step(ws.frames, world.q, ws.t)
    frames = dict(world.step(world.grip).frames)
    frames["left"] = None
    st1 = planner.step(frames, world.q, ws.t + 0.01)
    assert st1.stale == {"left": True, "right": False}
    assert st1.perceptions["left"] is st0.perceptions["left"]
    assert st1.action != "abort"


def test_a_repeated_frame_is_not_fused_twice(hand):
    """A frame with its pad's previous timestamp is the same reading (a loop faster
    than the sensor): it keeps the loop going on the last perception, but the
    estimator fuses it once (30 copies of one step's frames were fused as 30 frames,
    with an error bar as if they were); a timestamp that goes back is an error."""
    world, ws = _held(hand)
    planner = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    planner.begin_estimate()
    st = planner.step(ws.frames, world.q, ws.t)
    n0 = st.estimate.n_frames
    for k in range(1, planner.max_stale_steps + 1):
        st = planner.step(ws.frames, world.q, ws.t + 0.001 * k)
        assert st.estimate.n_frames == n0 and st.action != "abort"
        assert "repeated frame on left, right" in st.reason
        assert st.stale == {"left": True, "right": True}
    # a driver that froze: as many repeats as a sensor that stays down
    frozen = planner.step(ws.frames, world.q, ws.t + 0.2)
    assert frozen.action == "abort" and "no usable frame from left, right" in frozen.reason
    planner.reset()
    planner.begin_estimate()
    assert planner.step(ws.frames, world.q, ws.t).estimate.n_frames == n0
    fresh = world.step(world.grip)
    st = planner.step(fresh.frames, world.q, ws.t + 1.0)
    assert st.estimate.n_frames > n0 and "repeated" not in st.reason
    older = {p: f.with_forces(f.forces, timestamp=ws.t) for p, f in fresh.frames.items()}
    with pytest.raises(InputError, match=r"frames\['left'\]\.timestamp=.*previous frame's"):
        planner.step(older, world.q, ws.t + 2.0)
    # timestamp 0 (the default) is no timestamp: such frames are each a reading (the
    # ideal frames of a static hold repeat their forces bit for bit: warned about)
    unset = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    unset.begin_estimate()
    with pytest.warns(RuntimeWarning, match="no timestamp"):
        for k in range(3):
            frames = world.step(world.grip).frames
            frames = {p: f.with_forces(f.forces, timestamp=0.0) for p, f in frames.items()}
            st = unset.step(frames, world.q, 0.01 * k)
    assert "repeated" not in st.reason and st.estimate.n_frames >= 3


def test_pads_read_at_different_ticks_are_fused_once_each(hand):
    """A loop at 3 x the sensor rate whose right pad's reading lands a tick after the
    left's: a cycle is fused once both pads have a reading not fused yet (no cycle had
    both fresh, and nothing was ever fused); pads in step give the same count."""
    world, _ = _held(hand)
    for lags, want in (((0, 1), 10), ((0, 0), 10)):  # staggered by a tick, in step
        planner = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
        planner.begin_estimate()
        last = {"left": None, "right": None}
        for k in range(30):
            for p, lag in zip(last, lags):
                if k % 3 == lag:  # a new reading of pad p, at this tick
                    f = world.step(world.grip).frames[p]
                    last[p] = f.with_forces(f.forces, timestamp=0.001 * (k + 1))
            st = planner.step(dict(last), world.q, 0.001 * (k + 1))
        assert st.estimate.n_frames == want  # one per sensor period: 30 ticks / 3
    # a None on alternate pads (each pad's frame dropped every other step): fused too
    other = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    other.begin_estimate()
    for k in range(20):
        frames = world.step(world.grip).frames
        frames = {p: (f if (k + (p == "right")) % 2 else None) for p, f in frames.items()}
        st = other.step(frames, world.q, 0.01 * k)
    assert st.estimate.n_frames >= 9


def test_a_step_that_raises_consumes_no_reading(hand):
    """A step refused for one pad's timestamp keeps the other pad's reading unconsumed
    (the corrected retry was taken for a repeat); timestamp 0 after stamped frames is
    no timestamp (it raised as going back in time); an unstamped frame that repeats
    its pad's previous forces is warned about (it is fused again)."""
    world, ws = _held(hand)
    planner = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    planner.step(ws.frames, world.q, 1.0)
    new = world.step(world.grip).frames
    bad = {"left": new["left"].with_forces(new["left"].forces, timestamp=9.0)}
    bad["right"] = new["right"].with_forces(new["right"].forces, timestamp=0.001)
    with pytest.raises(InputError, match=r"frames\['right'\]\.timestamp=0\.001"):
        planner.step(bad, world.q, 1.01)
    good = {p: f.with_forces(f.forces, timestamp=9.0) for p, f in new.items()}
    st = planner.step(good, world.q, 1.02)
    assert "repeated" not in st.reason and st.stale == {"left": False, "right": False}
    unset = {p: f.with_forces(f.forces, timestamp=0.0) for p, f in new.items()}
    st = planner.step(unset, world.q, 1.03)  # no timestamp: not compared
    with pytest.warns(
        RuntimeWarning, match=r"frames\['(left|right)'\] repeats its previous.*no timestamp"
    ):
        planner.step(unset, world.q, 1.04)


def test_a_repeated_frame_gets_no_second_detection(hand):
    """The name vote counts readings: a repeated frame was detected when it was new."""
    calls = []

    class Counting:
        def __init__(self):
            from tactile_grasp.perception.detector import Detector

            self.det = Detector.pretrained()

        def detect(self, frame):
            calls.append(frame)
            return self.det.detect(frame)

    world, ws = _held(hand)
    planner = GraspPlanner(hand, ToolTask("hex_key"), detector=Counting())
    planner.begin_estimate()
    planner.step(ws.frames, world.q, ws.t)
    n = len(calls)
    assert n == 2
    planner.step(ws.frames, world.q, ws.t + 0.01)  # the same readings
    assert len(calls) == n


def test_all_nan_frames_are_a_frame_fault_not_a_drop(hand):
    """No valid taxel says nothing about the contact: handled as dropped frames."""
    world, ws = _held(hand)
    planner = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    st0 = planner.step(ws.frames, world.q, ws.t)
    bad = {p: f.with_forces(np.full_like(f.forces, np.nan)) for p, f in ws.frames.items()}
    st = planner.step(bad, world.q, ws.t + 0.01)
    assert st.action != "abort" and "dropped" not in st.reason.split(";")[0]
    assert "frame fault on left, right: no valid taxel" in st.reason
    assert st.stale == {"left": True, "right": True}
    assert st.perceptions["left"] is st0.perceptions["left"]


@pytest.mark.filterwarnings("ignore:GraspPlanner.*come from a sensor")  # raw on purpose
def test_the_object_is_named_on_the_first_frames_that_touch_it(hand):
    """Frames read before the fingers touch give the detector nothing (its no-contact
    gate): the planner names no object from them and detects again on the next step,
    where the contact names the tool."""
    world = PinchWorld(hand, "hex_key", faults="default", seed=3)
    world.place(-0.02, 0.175)
    open_frames = world.step(0.0, support=1.0)  # the fingers still open: no contact
    planner = GraspPlanner(hand, ToolTask("hex_key"))
    st = planner.step(open_frames.frames, world.q, open_frames.t)
    assert all(len(d) == 0 and d.reason for d in st.detections.values())
    assert planner.object_name is None
    world.step(3.0, support=1.0)
    ws = world.step(3.0, support=0.0)
    st = planner.step(ws.frames, world.q, ws.t)
    assert any(len(d) for d in st.detections.values())
    assert planner.object_name == "hex_key"


def test_the_lifted_frames_name_the_tool_again(hand):
    """The detector was trained on tools hanging in the grasp: the frames before the
    lift (the support carries the weight) name the object provisionally, and the first
    frames after ``begin_estimate`` name it again; that name stands, with the task's
    friction when it agrees."""
    world = PinchWorld(hand, "screwdriver", faults="none", seed=3)
    world.place(-0.03, 0.1)
    task = ToolTask("screwdriver")
    planner = GraspPlanner(hand, task)
    ws = world.step(3.0, support=1.0)
    st = planner.step(ws.frames, world.q, ws.t)
    assert planner.name_source == "contact" and planner.object_name is not None
    ws = world.step(3.0, support=0.5)
    st = planner.step(ws.frames, world.q, ws.t)
    assert not st.detections  # named: the detector rests until the lift
    ws = world.step(3.0, support=0.0)
    planner.begin_estimate()
    for _ in range(planner.name_frames):  # the name is the vote of name_frames steps
        assert planner.name_source == "contact"
        ws = world.step(3.0, support=0.0)
        st = planner.step(ws.frames, world.q, ws.t)
        assert st.detections
    assert planner.object_name == "screwdriver" and planner.name_source == "lifted"
    assert planner.mu == task.mu
    assert st.estimate.object_name == "screwdriver"
    planner.regrasp_done()  # a new grasp: named again from its first frames
    ws = world.step(3.0, support=0.0)
    st = planner.step(ws.frames, world.q, ws.t)
    assert st.detections and planner.name_source == "contact"


class _Names:
    """A stand-in detector: every frame ``name`` (score 0.9); or, for a list, the calls
    in turn (the last repeated), each a name, ``(name, score)`` or None (no boxes)."""

    def __init__(self, name):
        from tactile_grasp.objects import OBJECT_NAMES

        self.classes = tuple(OBJECT_NAMES)
        self.calls_of = [name] if isinstance(name, str) else list(name)
        self.calls = 0

    def detect(self, frame):
        from tactile_grasp.perception.detector import Detections

        item = self.calls_of[min(self.calls, len(self.calls_of) - 1)]
        self.calls += 1
        if item is None:
            return Detections(np.zeros((0, 4)), np.zeros(0), np.zeros(0, int), self.classes)
        name, score = (item, 0.9) if isinstance(item, str) else item
        label = self.classes.index(name)
        return Detections(np.zeros((1, 4)), np.array([score]), np.array([label]), self.classes)


def _steps(*per_step):
    """Detector calls of whole steps (both pads read the same)."""
    return [c for c in per_step for _ in range(2)]


def _lifted_planner(hand, calls, name_frames):
    world, ws = _held(hand)
    planner = GraspPlanner(
        hand, ToolTask("hex_key"), detector=_Names(calls), name_frames=name_frames
    )
    planner.step(ws.frames, world.q, ws.t)  # the contact's name
    planner.begin_estimate()
    state = {"t": ws.t}

    def step():  # the held frame read again: a new reading, so a new timestamp
        state["t"] += 0.01
        t = state["t"]
        planner.step(
            {p: f.with_forces(f.forces, timestamp=t) for p, f in ws.frames.items()}, world.q, t
        )

    return planner, step


@pytest.mark.parametrize(("name_frames", "want"), [(1, "star_key"), (4, "hex_key")])
def test_the_lifted_name_is_the_vote_of_name_frames_steps(hand, name_frames, want):
    """Once lifted the scores of ``name_frames`` steps (both pads each) are summed per
    class: two steps' star key (0.9 and 0.5 a box) against two steps' hex key (0.9),
    whatever the last step says."""
    calls = _steps("knob_eccentric", "star_key", "hex_key", "hex_key", ("star_key", 0.5))
    planner, step = _lifted_planner(hand, calls, name_frames)
    assert planner.object_name == "knob_eccentric" and planner.name_source == "contact"
    for _ in range(name_frames):
        step()
    assert planner.object_name == want and planner.name_source == "lifted"
    with pytest.raises(InputError, match="name_frames"):
        GraspPlanner(hand, ToolTask("hex_key"), name_frames=0)


def test_the_lifted_vote_counts_steps_with_boxes_and_needs_0_3_a_step(hand):
    # two gated steps (no boxes) are not counted: the name comes after 3 boxed steps
    calls = _steps("knob_eccentric", None, None, "hex_key", "hex_key", "hex_key")
    planner, step = _lifted_planner(hand, calls, 3)
    for _ in range(4):
        step()
    assert planner.name_source == "contact"
    step()
    assert planner.object_name == "hex_key" and planner.name_source == "lifted"
    # weak boxes (0.2 a step for both pads) name nothing until their sum reaches
    # 0.3 a step: never, here
    weak = ("hex_key", 0.1)
    planner, step = _lifted_planner(hand, _steps("knob_eccentric", weak), 3)
    for _ in range(6):
        step()
    assert planner.object_name == "knob_eccentric" and planner.name_source == "contact"


def test_begin_estimate_starts_the_vote_afresh(hand):
    """Votes of an earlier, undecided lifted vote do not carry into the next: three
    strong star-key steps, then begin_estimate, then five weaker hex-key steps."""
    hexes = [("hex_key", 0.5)] * 5
    calls = _steps("knob_eccentric", "star_key", "star_key", "star_key", *hexes)
    planner, step = _lifted_planner(hand, calls, 5)
    for _ in range(3):
        step()
    planner.begin_estimate()
    for _ in range(5):
        step()
    assert planner.object_name == "hex_key" and planner.name_source == "lifted"


@pytest.mark.parametrize(
    ("task_mu", "named", "want"),
    [
        (None, "hex_key", 0.6),  # agrees: the task's (catalogue) friction
        (0.3, "hex_key", 0.3),  # agrees: the task's own guess stands
        (None, "knob_eccentric", 0.5),  # the knob's ABS is the smaller
        (None, "screwdriver", 0.6),  # the task's steel is the smaller
    ],
)
def test_a_name_that_disagrees_with_the_task_takes_the_smaller_friction(hand, task_mu, named, want):
    world, ws = _held(hand)
    task = ToolTask("hex_key", mu=task_mu)
    planner = GraspPlanner(hand, task, detector=_Names(named))
    planner.step(ws.frames, world.q, ws.t)
    assert planner.object_name == named and planner.name_source == "contact"
    assert planner.mu == pytest.approx(want)


def test_the_qp_plans_with_the_smaller_friction_of_a_name_that_disagrees(hand):
    """The named object's smaller friction reaches the QP, not only ``planner.mu``: a
    screwdriver (steel, mu 0.7) held at its COG and named the knob (ABS, 0.5) needs
    N = W / (2 mu) per pad at 0.5 (the contacts kept the task's 0.7 and the grip
    W / 1.4), its gammas scaled with mu; a name that agrees plans at 0.7."""
    grips = {}
    for named in ("screwdriver", "knob_eccentric"):
        world = PinchWorld(hand, "screwdriver", faults="none", seed=0)
        world.place(0.0, 0.0)
        # the weight alone, the COG at the grasp (no uncertainty moment): friction binds
        task = ToolTask("screwdriver", grip_min=0.05, cog_uncertainty=1e-9)
        planner = GraspPlanner(hand, task, detector=_Names(named), uncertainty_sigmas=0.0)
        for _ in range(3):
            ws = world.step(5.0, support=0.0)
            st = planner.step(ws.frames, world.q, ws.t)
        assert planner.object_name == named and st.quality.qp_ok
        mu = 0.5 if named == "knob_eccentric" else 0.7
        assert planner.mu == pytest.approx(mu)
        assert [c.mu for c in st.contacts] == pytest.approx([mu, mu])
        a = [math.sqrt(p.contact.area / math.pi) for p in st.perceptions.values()]
        gammas = [c.torsion_coefficient for c in st.contacts]
        assert gammas == pytest.approx([3 * math.pi / 16 * mu * max(r, 2e-4) for r in a])
        w = st.estimate.mass * np.linalg.norm(st.estimate.gravity_in_hand)
        # the weight lies along a pyramid edge (8 edges, one along the pads' x)
        assert st.quality.grip_required == pytest.approx(w / (2 * mu), rel=1e-3)
        grips[named] = st.quality.grip_required
    assert grips["knob_eccentric"] == pytest.approx(grips["screwdriver"] * 0.7 / 0.5, rel=1e-3)


def test_a_sensor_that_stays_down_ends_the_grasp(hand):
    """Dropped frames reuse the pad's last perception, but not for ever: after
    ``max_stale_steps`` steps without a usable frame from a pad the planner aborts,
    naming the pad; a frame that arrives in time resets the count."""
    world, ws = _held(hand)
    planner = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False, max_stale_steps=5)

    def read(p, t):  # the held frame read again: a new reading of that pad
        return ws.frames[p].with_forces(ws.frames[p].forces, timestamp=t)

    t = ws.t
    planner.step(ws.frames, world.q, t)
    nan = ws.frames["left"].with_forces(np.full_like(ws.frames["left"].forces, np.nan))
    for k in range(5):  # dropped, then faulty: both count
        t += 0.01
        frames = {"left": None if k % 2 else nan, "right": read("right", t)}
        assert planner.step(frames, world.q, t).action != "abort"
    t += 0.01
    planner.step({p: read(p, t) for p in ws.frames}, world.q, t)  # back: the count restarts
    for _ in range(5):
        t += 0.01
        st = planner.step({"left": None, "right": read("right", t)}, world.q, t)
        assert st.action != "abort"
    t += 0.01
    st = planner.step({"left": None, "right": read("right", t)}, world.q, t)
    assert st.action == "abort" and st.reason.startswith("sensor fault: no usable frame from left")
    assert "right" not in st.reason
    with pytest.raises(InputError, match="max_stale_steps"):
        GraspPlanner(hand, ToolTask("hex_key"), max_stale_steps=0)


def test_contact_lost_is_an_abort_naming_the_pad(hand):
    world, ws = _held(hand)
    planner = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    planner.step(ws.frames, world.q, ws.t)
    world.in_grasp = False  # the object is gone: the pads read no contact
    ws = world.step(world.grip)
    st = planner.step(ws.frames, world.q, ws.t)
    assert st.action == "abort"
    assert "dropped" in st.reason and "left" in st.reason


def test_task_decide_hook_overrides_the_default(hand):
    class Press(Task):
        name = "press"

        def decide(self, context):
            assert context.default_action in ACTIONS
            return Decision("press", "test", grip_force=2.5, q_target=context.q)

    world, ws = _held(hand)
    planner = GraspPlanner(hand, Press("hex_key"), use_detector=False)
    st = planner.step(ws.frames, world.q, ws.t)
    assert st.action == "press"
    assert st.grip_force == 2.5
    assert st.targets is not None and st.targets.method == "task"


@pytest.mark.parametrize(
    ("decision", "match"),
    [
        (dict(grip_force=20.0), r"Press\.decide\(\.\.\.\)\.grip_force=20.*grip_max 15 N"),
        (dict(q_target=np.zeros(3)), r"decide\(\.\.\.\)\.q_target.*expected shape \(8,\)"),
        (dict(pad_targets={"thumb": np.zeros(3)}), r"pad_targets key='thumb'"),
        (dict(pad_targets={"left": [0.0, 0.1]}), r"pad_targets\['left'\].*shape \(3,\)"),
    ],
)
def test_a_task_decision_beyond_the_limits_is_named(hand, decision, match):
    """A task's Decision goes to the robot: a grip above the task's grip_max (its
    actuator or damage limit), a joint target of another hand and a pad target of a
    pad the hand lacks or of two coordinates are refused, naming the task (20 N was
    commanded past the 15 N limit); the grip limit itself passes."""

    class Press(Task):
        name = "press"
        answer: dict = {}

        def decide(self, context):
            return Decision("press", "test", **self.answer)

    world, ws = _held(hand)
    task = Press("hex_key", grip_max=15.0)
    task.answer = dict(grip_force=15.0)
    assert GraspPlanner(hand, task, use_detector=False).step(
        ws.frames, world.q, ws.t
    ).grip_force == pytest.approx(15.0)
    task.answer = decision
    with pytest.raises(InputError, match=match):
        GraspPlanner(hand, task, use_detector=False).step(ws.frames, world.q, ws.t)


@pytest.mark.parametrize(
    ("grip", "error"),
    [(-3.0, "NegativeValueError"), (math.nan, "NonFiniteError"), ("5", "InputError")],
)
def test_a_decision_grip_that_is_no_force_is_named(grip, error):
    with pytest.raises(InputError, match="Decision.grip_force") as info:
        Decision("hold", grip_force=grip)
    assert type(info.value).__name__ == error
    assert Decision("hold", grip_force=np.float32(2.5)).grip_force == 2.5


def test_a_task_of_an_object_not_in_the_catalogue_names_object_name():
    with pytest.raises(UnknownNameError, match=r"object_name='hammer'.*screwdriver"):
        Task("hammer")
    assert Task("screwdriver").mass == pytest.approx(0.13847625028295668)


def test_regrasp_targets_move_the_grasp_onto_the_cog(hand):
    """Placement toward the estimated COG: the planned pads straddle the COG line."""
    world, ws = _held(hand, offset=-0.02, tilt=np.deg2rad(5.0))
    planner = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    planner.begin_estimate()
    st = None
    for _ in range(30):
        ws = world.step(world.grip)
        st = planner.step(ws.frames, world.q, ws.t)
        if st.action == "regrasp":
            break
    assert st.action == "regrasp", st.reason
    tg = st.targets
    assert tg.method in ("placement", "ik")
    centre = 0.5 * (tg.pad_targets["left"] + tg.pad_targets["right"])
    # the new grasp centre lies within 0.5 mm of the true COG's vertical line
    g = world.gravity / np.linalg.norm(world.gravity)
    lever = np.cross(world.pinch_axis(), g)
    assert abs((centre - world.cog_in_hand()) @ lever) < 5e-4
    world.regrasp(tg.q)
    assert abs(world.cog_offset()) < 1.5e-3  # 0.2 mm execution error, ideal frames


def test_bad_options_raise(hand):
    task = ToolTask("hex_key")
    with pytest.raises(InputError, match="safety_factor"):
        GraspPlanner(hand, task, safety_factor=0.5)
    with pytest.raises(InputError, match="max_regrasps"):
        GraspPlanner(hand, task, max_regrasps=-1)
    with pytest.raises(InputError, match="objective"):
        GraspPlanner(hand, task, objective="fastest")
    # a count with a fraction, and thresholds in mm or degrees read as m or rad
    for kw, text in (
        ({"n_edges": 3.5}, "n_edges=3.5: expected an integer >= 3"),
        ({"slip_angle": 3.0}, "slip_angle=3.0: expected .*in degrees"),
        (
            {"recentre_tolerance": 1.0},
            r"recentre_tolerance=1.0: expected a number in \(0.0, 0.05\) m",
        ),
        ({"slip_distance": 0.6}, r"slip_distance=0.6: expected a number in \(0.0, 0.01\) m"),
        ({"slip_angle": 0.0}, r"slip_angle=0.0: expected a number in \(0.0, 1.57"),
        ({"recentre_tolerance": 0.0}, r"recentre_tolerance=0.0: expected a number in \(0.0"),
    ):
        with pytest.raises(InputError, match=text):
            GraspPlanner(hand, task, **kw)
    planner = GraspPlanner(hand, task, use_detector=False)
    with pytest.raises(InputError, match="frames"):
        planner.step([None, None], hand.home(), 0.0)
    with pytest.raises(InputError, match="t=.*finite"):
        planner.step({"left": None, "right": None}, hand.home(), float("nan"))
    with pytest.raises(UnknownNameError, match="frames='bogus': expected one of left, right"):
        planner.step({"bogus": None}, hand.home(), 0.0)
    planner.step({"left": None, "right": None}, hand.home(), 5.0)
    with pytest.raises(InputError, match="t=1.0: expected a time >= the previous step's 5 s"):
        planner.step({"left": None, "right": None}, hand.home(), 1.0)
    planner.reset()  # a new grasp, a new clock
    planner.step({"left": None, "right": None}, hand.home(), 1.0)
    with pytest.raises(InputError, match="min_frames"):
        LeverArmEstimator(min_frames=1)
    with pytest.raises(InputError, match="action"):
        Decision("dance")


def test_gravity_that_is_no_acceleration_in_m_s2_is_refused(hand):
    """A unit direction (or a value in g or mm/s^2) as ``gravity_in_hand`` scales the
    weight, and the lever arm read from it: (0, 0, 1) read a screwdriver's 20 mm COG
    offset as 191 mm. The planner and its estimator refuse it, naming the norm."""
    task = ToolTask("screwdriver")
    for g in ((0.0, 0.0, 1.0), (0.0, 0.0, -9806.65), (0.0, 0.0, 0.0)):
        with pytest.raises(
            InputError, match=r"gravity_in_hand=.*expected a gravity vector in m/s\^2"
        ):
            GraspPlanner(hand, task, use_detector=False, gravity_in_hand=g)
        with pytest.raises(InputError, match=r"gravity_in_hand=.*norm in \[1.5, 30\]"):
            LeverArmEstimator(g)
    tilted = (0.0, 9.80665 * math.sin(0.3), -9.80665 * math.cos(0.3))  # any direction
    planner = GraspPlanner(hand, task, use_detector=False, gravity_in_hand=tilted)
    assert np.allclose(planner.gravity_in_hand, tilted)
    LeverArmEstimator((0.0, 0.0, 1.62))  # the Moon's


def test_counts_and_tolerances_are_checked_not_clipped(hand):
    """``quality_refresh_steps`` 0, -3 or 2.5 was silently made 1, 1 or 2, and a
    ``contact_tolerance`` in mm (0.1 for 0.1 mm) kept the QP's contacts for ever."""
    task = ToolTask("hex_key")
    for v in (0, -3, 2.5, True):
        with pytest.raises(
            InputError, match=rf"quality_refresh_steps={v!r}: expected an integer >= 1"
        ):
            GraspPlanner(hand, task, use_detector=False, quality_refresh_steps=v)
    with pytest.raises(
        InputError, match=r"contact_tolerance=0.1: expected a number in \(0.0, 0.01\) m"
    ):
        GraspPlanner(hand, task, use_detector=False, contact_tolerance=0.1)
    p = GraspPlanner(hand, task, use_detector=False, quality_refresh_steps=np.int64(3))
    assert p.quality_refresh_steps == 3 and type(p.quality_refresh_steps) is int


def test_frames_and_configurations_in_the_wrong_units_are_refused(hand):
    """Raw arrays, forces in mN, a flipped normal-force sign and joints in mm are
    errors that name what is wrong, not a "closing on the object" or a stable hold."""
    from tactile_grasp.exceptions import ShapeError

    world, ws = _held(hand)
    planner = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    q = world.q
    with pytest.raises(InputError, match=r"frames\['left'\]='<ndarray>': expected a TactileFrame"):
        planner.step({p: f.forces for p, f in ws.frames.items()}, q, 0.0)
    with pytest.raises(InputError, match=r"frames\['left'\].*fn up to .*a frame in mN"):
        planner.step({p: f.with_forces(f.forces * 1000) for p, f in ws.frames.items()}, q, 0.0)
    flipped = {}
    for p, f in ws.frames.items():
        g = f.forces.copy()
        g[..., 2] *= -1.0
        flipped[p] = f.with_forces(g)
    with pytest.raises(InputError, match=r"frames\['left'\].*compressive normal forces"):
        planner.step(flipped, q, 0.0)
    # the same through a noisy calibrated sensor (default faults), at the 3 N grip
    wn = PinchWorld(hand, "hex_key", faults="default", seed=3)
    cal = wn.calibrate(3)
    wn.place(-0.02, 0.175)
    wn.step(3.0, support=1.0)
    wsn = wn.step(3.0, support=0.0)
    noisy = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False, calibrations=cal)
    flipped_noisy = {}
    for p, f in wsn.frames.items():
        g = f.forces.copy()
        dT = f.temperature - cal[p].reference_temperature  # fn flipped after compensation:
        g[..., 2] = 2.0 * (cal[p].offset + cal[p].offset_tc * dT)[..., 2] - g[..., 2]
        flipped_noisy[p] = f.with_forces(g)
    with pytest.raises(InputError, match=r"frames\['(left|right)'\].*compressive normal forces"):
        noisy.step(flipped_noisy, wn.q, 0.0)
    assert noisy.step(wsn.frames, wn.q, 0.0).action != "abort"
    # a frame compensated already, with the calibration given too: twice compensated
    done = {p: cal[p].compensate(f) for p, f in wsn.frames.items()}
    with pytest.raises(InputError, match=r"frames\['left'\]=.*compensated.*a raw frame"):
        noisy.step(done, wn.q, 0.01)
    # the mount's taxel count at another pitch: another pad, not the mount's
    from dataclasses import replace

    wide = {
        p: f.with_forces(f.forces, pad=replace(f.pad, pitch=2 * f.pad.pitch))
        for p, f in ws.frames.items()
    }
    with pytest.raises(InputError, match=r"frames\['left'\]\.pad\.pitch=0\.002.*0\.001 m"):
        planner.step(wide, q, 0.0)
    bare = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    assert bare.step(done, wn.q, 0.0).action != "abort"  # no calibration: taken as they are
    from tactile_grasp.sensor import simulate

    other = simulate("fingertip_32x32", "hex_key", normal_force=2.0)  # another pad's frame
    with pytest.raises(ShapeError, match=r"frames\['left'\].forces.*\(16, 16, 3\)"):
        planner.step({"left": other, "right": None}, q, 0.0)
    bad_q = np.array(q, float)
    k = hand.joint_names.index("left_finger")
    bad_q[k] *= 1000.0  # a finger opening given in mm
    with pytest.raises(InputError, match=rf"q\[{k}\]=.*'left_finger' within its limits"):
        planner.step(ws.frames, bad_q, 0.0)
    step = planner.step(ws.frames, q, 0.0)  # the same frames in N and m are planned
    assert step.action in ("hold", "squeeze", "regrasp", "lift")


@pytest.mark.filterwarnings("ignore:GraspPlanner.*come from a sensor")  # raw on purpose
def test_a_pad_without_a_detector_is_reported(hand):
    from tactile_grasp.sensor import simulate

    pads = [
        {"name": "left", "link": "left_finger", "preset": "fingertip_32x32"},
        {"name": "right", "link": "right_finger", "preset": "fingertip_32x32"},
    ]
    h32 = Hand.from_urdf(hand.urdf_path, pads=pads)
    planner = GraspPlanner(h32, ToolTask("hex_key"))
    fr = simulate("fingertip_32x32", "hex_key", normal_force=2.0, sensor="default", seed=1)
    with pytest.warns(RuntimeWarning, match="no detector for pad preset 'fingertip_32x32'"):
        step = planner.step({"left": fr, "right": fr}, h32.home(), 0.0)
    assert planner.detector() is None and step.detections == {}


def test_a_hand_with_a_custom_pad_preset_still_plans(hand, monkeypatch):
    # a preset name must be known when the hand is built (a typo is refused there, not
    # deep in the planner); a pad of one's own is registered first
    from dataclasses import replace

    from tactile_grasp._pad_grids import PAD_GRIDS
    from tactile_grasp.sensor import PAD_PRESETS, register_pad

    pads = [
        {"name": "left", "link": "left_finger", "preset": "my_pad"},
        {"name": "right", "link": "right_finger", "preset": "my_pad"},
    ]
    with pytest.raises(UnknownNameError, match="pad 'left' preset='my_pad'"):
        Hand.from_urdf(hand.urdf_path, pads=pads)
    my_pad = replace(PAD_PRESETS["fingertip_16x16"], name="my_pad", normal_range=2.0)
    monkeypatch.setitem(PAD_PRESETS, "my_pad", None)  # undone after the test, with
    monkeypatch.setitem(PAD_GRIDS, "my_pad", None)  # what register_pad writes
    del PAD_PRESETS["my_pad"], PAD_GRIDS["my_pad"]
    assert register_pad(my_pad) is my_pad and register_pad(my_pad) is my_pad
    with pytest.raises(InputError, match="pad.name='my_pad': expected a name no other"):
        register_pad(replace(my_pad, normal_range=1.0))
    custom = Hand.from_urdf(hand.urdf_path, pads=pads)
    planner = GraspPlanner(custom, ToolTask("hex_key"), use_detector=False)
    assert planner.step({"left": None, "right": None}, custom.home(), 0.0).action in ACTIONS
    # the readings are checked with the registered pad's own ranges: one 10 N taxel is
    # a reading of my_pad (the default preset's 1 N range would call it mN)
    from tactile_grasp.sensor import TactileFrame

    def frames(fn, t):
        f = np.zeros((my_pad.rows, my_pad.cols, 3))
        f[8, 8, 2] = fn
        return {p: TactileFrame(f, my_pad, timestamp=t) for p in ("left", "right")}

    planner.step(frames(10.0, 0.01), custom.home(), 0.01)
    with pytest.raises(InputError, match=r"frames\['left'\].*mN"):
        planner.step(frames(25.0, 0.02), custom.home(), 0.02)


def test_a_detector_that_is_none_or_fails_is_said(hand):
    """``detector=`` must be a detector; one that raises on a frame does not stop the
    loop, but it is warned about once and counted."""
    with pytest.raises(InputError, match="detector"):
        GraspPlanner(hand, ToolTask("hex_key"), detector="x")

    class Broken:
        def detect(self, frame):
            raise RuntimeError("no weights")

    world, ws = _held(hand)
    planner = GraspPlanner(hand, ToolTask("hex_key"), detector=Broken())
    with pytest.warns(RuntimeWarning, match="detector failed on frames.*no weights"):
        st = planner.step(ws.frames, world.q, ws.t)
    assert st.action in ACTIONS and planner.object_name is None
    assert planner.detector_failures == 2  # both pads
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # said once
        planner.step(world.step(world.grip).frames, world.q, ws.t + 0.01)
    assert planner.detector_failures == 4


def test_uncompensated_sensor_frames_without_a_calibration_are_warned_about(hand):
    """Frames of a faulty simulated sensor read without its calibration carry its
    offsets as forces: warned once per pad; compensated or ideal frames are not."""
    import warnings

    world = PinchWorld(hand, "hex_key", faults="default", seed=3)
    world.place(-0.02, 0.175)
    ws = world.step(3.0, support=1.0)
    planner = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    with pytest.warns(RuntimeWarning, match=r"frames\['(left|right)'\] come from a sensor") as rec:
        planner.step(ws.frames, world.q, ws.t)
    assert len([w for w in rec if "come from a sensor" in str(w.message)]) == 2  # per pad
    cal = world.calibrate(3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ws = world.step(3.0, support=1.0)
        planner.step(ws.frames, world.q, ws.t)  # warned once
        calibrated = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False, calibrations=cal)
        calibrated.step(ws.frames, world.q, ws.t)
        ideal, wsi = _held(hand)
        GraspPlanner(hand, ToolTask("hex_key"), use_detector=False).step(wsi.frames, ideal.q, wsi.t)


def test_an_estimator_without_min_frames_gets_one_default_for_every_rule(hand):
    """A custom estimator without ``min_frames`` is read as ``DEFAULT_MIN_FRAMES`` by the
    decide rule as by the settle and hold rules (the decide rule once read 2); a bad
    value is refused when the planner is built."""
    from dataclasses import replace

    from tactile_grasp.planning.planner import DEFAULT_MIN_FRAMES

    class Bare:
        def __init__(self, inner):
            self.inner = inner

        def update(self, *args, **kwargs):
            return self.inner.update(*args, **kwargs)

        def reset(self):
            self.inner.reset()

    planner = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    bare = GraspPlanner(
        hand, ToolTask("hex_key"), use_detector=False, estimator=Bare(planner.estimator)
    )
    world = PinchWorld(hand, "hex_key", seed=0)
    world.place(-0.02, 0.1)
    ws = world.step(2.0, support=0.0)
    est = bare.step(ws.frames, world.q, ws.t).estimate
    decisive = replace(est, converged=False, cog_offset=-2.5e-3, cog_offset_std=0.35e-3)
    n = 2 * DEFAULT_MIN_FRAMES
    assert bare._decisive(replace(decisive, n_frames=n))
    assert not bare._decisive(replace(decisive, n_frames=n - 1))
    # the hold names the unconverged estimate after 4 x the same count
    stable = _stable_check()
    held = replace(est, converged=False, cog_offset=0.0, cog_offset_std=2e-3)
    both = {"left": True, "right": True}
    _, why, _ = bare._default(
        replace(held, n_frames=4 * DEFAULT_MIN_FRAMES), stable, both, False, 1.0
    )
    assert "not converged after 40 frames" in why
    _, why, _ = bare._default(
        replace(held, n_frames=4 * DEFAULT_MIN_FRAMES - 1), stable, both, False, 1.0
    )
    assert why == "grasp stable"
    for bad in (0, 2.5, "12", True):
        planner.estimator.min_frames = bad
        with pytest.raises(InputError, match=r"estimator\.min_frames"):
            GraspPlanner(hand, ToolTask("hex_key"), use_detector=False, estimator=planner.estimator)


def test_a_decisive_estimate_regrasps_before_it_converges(hand):
    from dataclasses import replace

    from tactile_grasp.planning.planner import DECISIVE_BIAS

    # the rule at 2 errors (the default is 1, below)
    planner = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False, regrasp_confidence=2.0)
    world = PinchWorld(hand, "hex_key", seed=0)
    world.place(-0.02, 0.1)
    ws = world.step(2.0, support=0.0)
    est = planner.step(ws.frames, world.q, ws.t).estimate
    n = 2 * planner.estimator.min_frames
    base = replace(est, converged=False, n_frames=n)
    err = math.hypot(0.35e-3, DECISIVE_BIAS)  # 0.61 mm: the standard error and the bias
    # 2.5 mm: 2 errors beyond the 1 mm tolerance; 2.2 mm is not
    assert planner._decisive(replace(base, cog_offset=-2.5e-3, cog_offset_std=0.35e-3))
    assert not planner._decisive(
        replace(base, cog_offset=-(1e-3 + 1.95 * err), cog_offset_std=0.35e-3)
    )
    # an error beyond the tolerance: decisive when the offset is 2 errors beyond it
    # (8 mm +- 1.03 mm), not when it is not (3 mm +- 1.03 mm: 0.94 mm < 1 mm)
    assert planner._decisive(replace(base, cog_offset=-8e-3, cog_offset_std=0.9e-3))
    assert not planner._decisive(replace(base, cog_offset=-3e-3, cog_offset_std=0.9e-3))
    # an error over half the offset waits (-60 +- 35 mm: 25 mm beyond by 1 error)
    one = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    assert one.regrasp_confidence == 1.0
    assert not one._decisive(replace(base, cog_offset=-60e-3, cog_offset_std=35e-3))
    assert one._decisive(replace(base, cog_offset=-60e-3, cog_offset_std=25e-3))
    # at 1 error the near-COG hold of seed 1's hex trial 20 (-1.62 +- 0.35 mm) decides
    assert one._decisive(replace(base, cog_offset=-1.62e-3, cog_offset_std=0.35e-3))
    assert not planner._decisive(replace(base, cog_offset=-1.62e-3, cog_offset_std=0.35e-3))
    assert not planner._decisive(
        replace(base, cog_offset=-2.5e-3, cog_offset_std=0.35e-3, n_frames=n - 1)
    )
    assert planner._decisive(replace(base, converged=True, cog_offset_std=math.inf))
    planner.regrasps = planner.max_regrasps - 1  # the last re-grasp waits for convergence
    assert not planner._decisive(replace(base, cog_offset=-2.5e-3, cog_offset_std=0.35e-3))
    assert planner._decisive(replace(base, converged=True))
    off = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False, regrasp_confidence=0.0)
    assert not off._decisive(replace(base, cog_offset=-2.5e-3, cog_offset_std=0.35e-3))
    with pytest.raises(InputError, match="regrasp_confidence"):
        GraspPlanner(hand, ToolTask("hex_key"), regrasp_confidence=-1.0)
    # _default acts on it: a decisive estimate re-grasps where the converged rule held
    planner.regrasps = 0
    est2 = replace(base, cog_offset=-2.5e-3, cog_offset_std=0.35e-3)
    stable = _stable_check()
    action = planner._default(est2, stable, {"left": True, "right": True}, False, 1.0)[0]
    held = off._default(est2, stable, {"left": True, "right": True}, False, 1.0)[0]
    assert (action, held) == ("regrasp", "hold")


def _stable_check():
    from tactile_grasp.planning import StabilityCheck

    return StabilityCheck(
        qp_ok=True, force_closure=True, epsilon=0.1, min_friction_margin=0.5,
        min_torsion_margin=0.5, torque_ratio=0.2, torque_ok=True, grip_required=1.0, binding=(),
    )  # fmt: skip


def test_a_decisive_estimate_regrasps_a_far_torx_key(hand):
    # seed 1's trial 8 (default faults): the Torx key hangs 22.4 mm off; its estimate,
    # -23.3 +- 6.2 mm (the rim's dead-taxel fills in the error), never converges to
    # 10 %, and with converged estimates only the trial held there and failed; 1
    # error beyond the tolerance, it is decisive and one re-grasp centres the key
    from tactile_grasp.sim.tool_trial import run_trial
    from tactile_grasp.sim.trial import trial_seed

    seed = trial_seed(1, 8)
    old = run_trial("star_key", seed, faults="default", planner_options={"regrasp_confidence": 0})
    assert not old.success and old.final_cog_offset > 20e-3 and old.regrasps == 0
    assert "COG estimate not converged within 80 cycles" in old.failure_reason
    new = run_trial("star_key", seed, faults="default")
    # within the trial's 2 mm (the planner re-centres on its estimate, whose error is
    # what is left: 1.01 mm since the calibration fits the crosstalk, 0.86 before)
    assert new.success and new.final_cog_offset < 2e-3 and new.regrasps == 1


def test_a_hold_that_cannot_estimate_the_cog_says_so(hand):
    """A key at 2 % of its mass (0.4 g, its weight within the pads' noise) is held
    'grasp stable' for ever without a re-grasp: the reason now says the estimate has
    not converged, with its error, once 4 x min_frames frames are in."""
    world = PinchWorld(hand, "hex_key", faults="default", seed=3, mass_scale=0.02)
    cal = world.calibrate(3)
    world.place(-0.025, 0.1)
    # at 2 errors its noise never decides a re-grasp (at the default 1 it moves 1.8 mm
    # once, on an estimate its 50-times-too-large mass prior keeps near zero)
    planner = GraspPlanner(
        hand, ToolTask("hex_key"), use_detector=False, calibrations=cal, regrasp_confidence=2.0
    )
    grip = 1.0
    for support in (1.0, 0.5, 0.0):
        grip = planner.step(world.step(grip, support=support).frames, world.q, world.t).grip_force
    planner.begin_estimate()
    need = 4 * planner.estimator.min_frames
    for _ in range(need + 10):  # some frames are dropped (the default faults)
        st = planner.step(world.step(grip).frames, world.q, world.t)
        grip = st.grip_force
    assert st.action == "hold" and not st.estimate.converged
    assert st.estimate.n_frames >= need
    m = re.search(r"COG estimate not converged after \d+ frames \(\+-([\d.]+) mm\)", st.reason)
    assert m and float(m.group(1)) == pytest.approx(st.estimate.cog_offset_std * 1e3, rel=1e-2)
    assert abs(world.cog_offset()) > 0.02  # held there: the trial fails on the offset


def test_a_pad_released_before_the_lift_is_a_drop_not_an_error(hand):
    """Before the lift the lever-arm estimate is metres off (moment over a load near
    zero); with one pad in contact the task's contacts took that COG and Contact
    refused a position more than 1 m from it, so step raised instead of aborting."""
    world = PinchWorld(hand, "hex_key", faults="none", seed=0)
    world.place(-0.02, 0.175)
    planner = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    for _ in range(6):
        ws = world.step(3.0, support=1.0)
        st = planner.step(ws.frames, world.q, ws.t)
    far = np.linalg.norm(np.asarray(st.estimate.cog_in_hand) - st.estimate.grasp_point_in_hand)
    assert far > 1.0  # the case: no hand-held object's COG
    ws = world.step(3.0, support=1.0)
    frames = dict(ws.frames)
    frames["right"] = frames["right"].with_forces(np.zeros_like(frames["right"].forces))
    st = planner.step(frames, world.q, ws.t)
    assert st.action == "abort" and "contact lost on right" in st.reason


def test_patch_contact_refuses_an_area_in_mm2():
    # it bypassed Contact.soft_from_patch's radius bound (0.05 m) up to ~0.085 m
    from tactile_grasp.exceptions import OutOfRangeError

    with pytest.raises(OutOfRangeError, match=r"area=.*radius 0.06 m; an area in mm\^2"):
        patch_contact([0.0, 0.0, 0.01], [0.0, 0.0, 1.0], 0.5, math.pi * 0.06**2)
    c = patch_contact([0.0, 0.0, 0.01], [0.0, 0.0, 1.0], 0.5, math.pi * 0.004**2)
    assert c.torsion_coefficient == pytest.approx(3 * math.pi / 16 * 0.5 * 0.004)


def test_a_reading_fused_before_an_error_is_not_fused_again(hand):
    """Once the estimator has a cycle's readings they are consumed: a task policy that
    raises later in the step let the retry fuse the same readings a second time."""

    class Flaky(ToolTask):
        boom = False

        def decide(self, ctx):
            if self.boom:
                self.boom = False
                raise RuntimeError("transient")
            return super().decide(ctx)

    world, _ = _held(hand)
    task = Flaky("hex_key")
    planner = GraspPlanner(hand, task, use_detector=False)
    planner.begin_estimate()
    for _ in range(3):
        ws = world.step(world.grip)
        st = planner.step(ws.frames, world.q, ws.t)
    ws = world.step(world.grip)
    task.boom = True
    with pytest.raises(RuntimeError, match="transient"):
        planner.step(ws.frames, world.q, ws.t)
    n = planner.estimator._n
    st = planner.step(ws.frames, world.q, ws.t)  # the same readings again
    assert st.estimate.n_frames == n and "repeated frame" in st.reason


def test_a_reading_too_old_is_not_paired_with_a_new_one(hand):
    """A pad's unfused reading waits for the other pad's for max_pair_age (by t); an
    older one waits for a new reading of its own instead of being paired."""
    world, _ = _held(hand)
    planner = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False, max_pair_age=0.02)
    planner.begin_estimate()
    ws = world.step(world.grip)
    planner.step(ws.frames, world.q, 0.0)
    n0 = planner.estimator._n
    ws = world.step(world.grip)
    planner.step({"left": ws.frames["left"], "right": None}, world.q, 0.01)
    ws = world.step(world.grip)
    st = planner.step({"left": None, "right": ws.frames["right"]}, world.q, 0.04)
    assert st.estimate.n_frames == n0  # left's reading 30 ms old: not paired
    ws = world.step(world.grip)
    st = planner.step({"left": ws.frames["left"], "right": None}, world.q, 0.05)
    assert st.estimate.n_frames == n0 + 1  # right's 10 ms old one is
    with pytest.raises(InputError, match="max_pair_age"):
        GraspPlanner(hand, ToolTask("hex_key"), max_pair_age=-1.0)


def test_a_stale_cycle_adds_nothing_to_the_estimate(hand):
    """A reused perception (``stale``) is fused neither for its load nor for its
    patches' axis: fed 20 times as stale, a 10-deg frame leaves the axis fused from the
    fresh frames (it once pulled the axis 20:1 toward the repeated frame)."""
    from tactile_grasp.perception import perceive

    def cycle(tilt):
        world, ws = _held(hand, tilt=tilt)
        pers = {p: perceive(f, ridge=False, valley_ratio=0.0) for p, f in ws.frames.items()}
        return pers, hand.pad_poses(world.q), ws.t

    flat, tilted = cycle(0.0), cycle(0.175)
    fresh = {"left": False, "right": False}
    stale = {"left": True, "right": False}
    ref = LeverArmEstimator()
    for pers, poses, t in (flat, tilted):
        ref_est = ref.update(pers, poses, t, stale=fresh)
    est = LeverArmEstimator()
    est.update(*flat, stale=fresh)
    for _ in range(20):
        est.update(*tilted, stale=stale)
    got = est.update(*tilted, stale=fresh)
    assert got.n_frames == ref_est.n_frames
    np.testing.assert_allclose(got.axis_in_hand, ref_est.axis_in_hand, atol=1e-12)
    assert got.cog_offset == pytest.approx(ref_est.cog_offset, abs=1e-12)
    # the two fresh frames' tilts differ, so a repeat would have moved the axis
    assert abs(ref_est.tilt) > 0.01


def _line_patch(angle=0.3, dead=(), rows=16, pitch=1e-3, conform=0.08, torsion=0.0):
    """An ideal line contact through the pad centre: pressure even across the line,
    conforming traction odd (along the across-line direction), invariant along it,
    plus a torsional shear ``torsion * (-y, x)`` [N/m]; ``dead`` taxels read NaN."""
    from types import SimpleNamespace

    c = (np.arange(rows) - 0.5 * (rows - 1)) * pitch
    x, y = np.meshgrid(c, c)
    n = np.array([-math.sin(angle), math.cos(angle)])
    eta = n[0] * x + n[1] * y
    w = 1.5e-3
    g = np.exp(-((eta / w) ** 2))
    t = conform * (eta / w) * g
    f = np.stack([t * n[0] - torsion * y, t * n[1] + torsion * x, 0.3 * g], axis=-1)
    ideal = f.copy()
    valid = np.ones((rows, rows), bool)
    for r, cc in dead:
        f[r, cc] = np.nan
        valid[r, cc] = False
    seg = SimpleNamespace(forces=f, valid_mask=valid, contact_mask=g > 0.05, pitch=pitch)
    return seg, ideal


def test_dead_taxels_of_a_line_contact_are_filled_across_the_line():
    """A dead taxel on a flank of a line contact (conforming traction 28 mN there, which
    cancels against the other flank) is filled from the taxels at the same distance
    from the line: the summed shear and torsion come back to within 10 % of that
    taxel's traction and its lever, where the 4-neighbour mean left 2-5 times more;
    the variance said is 30 % of the filled value per component."""
    from tactile_grasp.estimation.hand_frame import patch_load, patch_load_with_fill

    # (6, 8): 1.6 mm across the line, on its flank
    seg, ideal = _line_patch(dead=[(6, 8)])
    full = _line_patch()[0]
    f0, m0 = patch_load(full)
    axis = (0.3, 0.0, 0.0)
    f_sym, m_sym, xy, sd = patch_load_with_fill(seg, axis=axis)
    f_nb, m_nb, xy_nb, sd_nb = patch_load_with_fill(seg)
    traction = np.hypot(*ideal[6, 8, :2])
    assert traction > 0.025
    err_sym = np.hypot(*(f_sym - f0)[:2])
    err_nb = np.hypot(*(f_nb - f0)[:2])
    assert err_sym < 0.1 * traction and err_nb > 2 * err_sym
    lever = math.hypot(0.5e-3, 1.5e-3)  # the taxel's distance from the pad origin
    assert abs(m_sym[2] - m0[2]) < 0.1 * traction * lever
    assert abs(m_nb[2] - m0[2]) > 2 * abs(m_sym[2] - m0[2])
    # its error: 0.3 x the filled value per force component, at the taxel's centre
    filled = f_sym - (f0 - ideal[6, 8] * [1, 1, -1])  # the filled taxel's F_pad
    np.testing.assert_allclose(xy, [[0.5e-3, -1.5e-3]], atol=1e-15)  # taxel (6, 8)
    np.testing.assert_allclose(sd, [0.3 * np.abs(filled)], rtol=1e-9, atol=1e-12)
    assert xy_nb.shape == (1, 2) and (sd_nb > 0).any()
    # no dead taxel: nothing filled, no variance; a torsion is read exactly either way
    seg_t, _ = _line_patch(torsion=2.0)
    _, m_t, xy_t, sd_t = patch_load_with_fill(seg_t, axis=axis)
    assert xy_t.shape == (0, 2) and sd_t.shape == (0, 3)
    _, m_nt = patch_load(_line_patch()[0])
    # the torsional shear's moment: 2 N/m x sum (x^2 + y^2) over the dilated contact
    from tactile_grasp._arrays import grow4

    c = (np.arange(16) - 7.5) * 1e-3
    r2 = c[None, :] ** 2 + c[:, None] ** 2
    assert m_t[2] - m_nt[2] == pytest.approx(2.0 * r2[grow4(seg_t.contact_mask)].sum(), rel=1e-9)


@pytest.mark.filterwarnings("ignore:.*come from a sensor")
def test_a_planner_reused_through_reset_matches_a_fresh_one(hand):
    """``reset()`` forgets the QP's and the placement's warm starts too: the same frames
    after another grasp give a fresh planner's grips and estimates bit for bit (the OSQP
    workspace once carried over and changed the last bits from the first cycle)."""

    def frames(seed, offset):
        world = PinchWorld(hand, "hex_key", faults="default", seed=seed)
        world.place(offset, 0.1)
        out = []
        for k, support in enumerate((1.0, 0.5, 0.0) + (0.0,) * 12):
            ws = world.step(2.0 + 0.1 * k, support=support)
            out.append((ws.frames, world.q.copy(), ws.t))
        return out

    def run(planner, seq):
        got = []
        for k, (f, q, t) in enumerate(seq):
            if k == 3:
                planner.begin_estimate()
            st = planner.step(f, q, t)
            got.append(
                (st.action, st.grip_force, st.estimate.cog_offset, st.estimate.cog_offset_std)
            )
        return got

    # the same placement: the contacts agree within the QP's tolerance, so a kept OSQP
    # workspace would be reused warm
    first, second = frames(1, -0.03), frames(2, -0.03)
    fresh = run(GraspPlanner(hand, ToolTask("hex_key"), use_detector=False), second)
    reused = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    run(reused, first)
    reused.reset()
    assert run(reused, second) == fresh


def _hold_and_estimate(world, planner, grip, *, settle, frames):
    """Lift at a fixed ``grip`` [N], let it settle, then fuse ``frames`` cycles; the
    last estimate."""
    world.step(grip, support=1.0)
    for _ in range(settle):
        world.step(grip, support=0.0)
    planner.begin_estimate()
    for _ in range(frames):
        ws = world.step(grip, support=0.0)
        est = planner.step(ws.frames, world.q, ws.t).estimate
    return est


@pytest.mark.parametrize("seed", [0, 6])
def test_a_torx_key_held_hard_reads_its_lever_arm_through_dead_taxels(hand, seed, monkeypatch):
    """At 7 N the pads' conforming traction on the Torx key's lobes is far larger than
    the weight's share; dead taxels filled from their 4-neighbours left part of it
    uncancelled and the lever arm read 39 % short (sensor seed 0) with a standard error
    that missed it by 5. Filled across the line, the 36 mm lever reads within 12 %,
    and within 2 standard errors (the fills' static error counted)."""
    world = PinchWorld(hand, "star_key", faults="default", seed=seed)
    world.place(-0.036, 0.0)
    cal = world.calibrate(seed)
    planner = GraspPlanner(hand, ToolTask("star_key"), use_detector=False, calibrations=cal)
    est = _hold_and_estimate(world, planner, 7.0, settle=5, frames=15)
    err = abs(est.cog_offset) - abs(world.cog_offset())
    assert abs(err) < 0.12 * abs(world.cog_offset())
    assert abs(err) < 2 * est.cog_offset_std
    if seed == 0:  # the fills' static error is in that standard error: without it, less
        import tactile_grasp.estimation.hand_frame as hf

        monkeypatch.setattr(hf, "FILL_REL", 0.0)
        monkeypatch.setattr(hf, "FILL_REL_RIM", 0.0)
        hf._fill_rel.cache_clear()
        try:
            world = PinchWorld(hand, "star_key", faults="default", seed=seed)
            world.place(-0.036, 0.0)
            bare = GraspPlanner(
                hand, ToolTask("star_key"), use_detector=False, calibrations=world.calibrate(seed)
            )
            no_fill = _hold_and_estimate(world, bare, 7.0, settle=5, frames=15)
        finally:
            hf._fill_rel.cache_clear()
        # (the mass, weighted by its own errors, moves the offset a little: 1.5 %)
        assert no_fill.cog_offset == pytest.approx(est.cog_offset, rel=0.03)
        assert no_fill.cog_offset_std < 0.8 * est.cog_offset_std


@pytest.mark.parametrize("name", ["hex_key", "star_key"])
def test_the_planner_takes_the_sensors_crosstalk_out(hand, name):
    """A sensor with 3 % crosstalk and no other fault: left in, the summed torsion grows
    by about 4c = 12 % and the mass by 2 % (it leans on its catalogue prior), so the
    lever arm read 9 % long; with ``crosstalk=0.03`` it is within 0.1 % (2 % asked)."""
    from tactile_grasp.sensor import FaultConfig, TactileSensor

    def lever(c_planner):
        world = PinchWorld(hand, name, seed=4)
        for p in world.pads:
            world.sensors[p] = TactileSensor(
                world.tactile_pads[p], FaultConfig(crosstalk=0.03), seed=4
            )
        world.place(-0.03, 0.0)
        planner = GraspPlanner(hand, ToolTask(name), use_detector=False, crosstalk=c_planner)
        est = _hold_and_estimate(world, planner, 3.0, settle=3, frames=13)
        return abs(est.cog_offset) / abs(world.cog_offset()) - 1.0

    assert lever(0.0) > 0.07
    assert abs(lever(0.03)) < 0.02
    with pytest.raises(InputError, match="crosstalk=0.5"):
        GraspPlanner(hand, ToolTask(name), crosstalk=0.5)


def test_the_fills_variance_is_the_moment_and_loads_own_monte_carlo():
    """:func:`fill_variance` against the estimator's own sums perturbed: each filled
    taxel's force on the pad drawn with its standard deviation, the moment along the
    pinch axis about the grasp point (``(o - c) x R F + R M``) and the load along
    gravity recomputed; two pads, rotated, the centre off the pads' origins (the
    force-moment correlation of one taxel counts: the variance of its moment about the
    centre is not that about the pad origin plus that of its force)."""
    from scipy.spatial.transform import Rotation

    from tactile_grasp.estimation.hand_frame import fill_variance

    rng = np.random.default_rng(5)
    rots = [Rotation.from_euler("xyz", a).as_matrix() for a in ([0.3, -1.2, 0.4], [2.9, 0.2, -0.7])]
    origins = [np.array([0.004, 0.01, 0.03]), np.array([-0.006, -0.002, 0.02])]
    xys = [rng.uniform(-7e-3, 7e-3, (3, 2)), rng.uniform(-7e-3, 7e-3, (2, 2))]
    sds = [rng.uniform(0.01, 0.05, (3, 3)), rng.uniform(0.01, 0.05, (2, 3))]
    centre = np.array([0.001, 0.006, 0.024])
    e = np.array([0.2, -0.9, 0.4]) / np.linalg.norm([0.2, -0.9, 0.4])
    g_hat = np.array([0.1, 0.3, -0.95]) / np.linalg.norm([0.1, 0.3, -0.95])
    n = 40000
    m_all = np.zeros(n)
    w_all = np.zeros(n)
    for rot, o, xy, sd in zip(rots, origins, xys, sds):
        d = rng.standard_normal((n, len(xy), 3)) * sd  # force errors, pad axes
        r = np.concatenate([xy, np.zeros((len(xy), 1))], axis=1)
        force = d.sum(axis=1) @ rot.T  # R sum dF
        moment = np.cross(r, d).sum(axis=1) @ rot.T  # R sum r x dF (about the origin)
        m_e = (np.cross(o - centre, force) + moment) @ e
        w = force @ g_hat
        var_m, var_w = fill_variance([(rot, xy, sd)], [o], centre, e, g_hat)
        assert var_m == pytest.approx(m_e.var(), rel=0.03)
        assert var_w == pytest.approx(w.var(), rel=0.03)
        m_all += m_e
        w_all += w
    var_m, var_w = fill_variance(list(zip(rots, xys, sds)), origins, centre, e, g_hat)
    assert (var_m, var_w) == pytest.approx((m_all.var(), w_all.var()), rel=0.03)


def test_the_lever_fills_keep_to_their_own_store():
    """The closed loop's line fills (their region follows the contact) go to the store
    they are given (80 of them once pushed the pad estimator's fills out of a shared
    one), or without one stay in the call: the load does not depend on what was
    filled before."""
    from tactile_grasp.estimation.hand_frame import LeverArmEstimator, patch_load_with_fill
    from tactile_grasp.estimation.measure import fill_cache

    store = fill_cache()
    loads = []
    for r in range(4, 12):
        seg, _ = _line_patch(dead=[(6, r)])
        loads.append(patch_load_with_fill(seg, axis=(0.3, 0.0, 0.0), fills=store)[0])
        alone = patch_load_with_fill(seg, axis=(0.3, 0.0, 0.0))[0]
        np.testing.assert_array_equal(loads[-1], alone)  # each mask's own fill
    assert len(store) == 8
    est = LeverArmEstimator()
    first = est._fills
    est.reset()  # a reset estimator starts as a fresh one
    assert est._fills is not first and len(est._fills) == 0


def test_a_lever_load_without_a_store_does_not_depend_on_what_was_filled_before():
    """Without ``fills=`` a line fill stays in its call: the same dead taxel's fill
    about an axis 0.01 rad away (within the fill's 1.5 deg pose tolerance) is reused
    from a shared store (9 and 30 uN of shear, 0.13 mN of normal force apart), but not
    from an earlier call without one: the load is the frame's alone, bit for bit."""
    from tactile_grasp.estimation.hand_frame import patch_load_with_fill
    from tactile_grasp.estimation.measure import fill_cache

    seg, _ = _line_patch(dead=[(6, 8)])
    a, b = (0.30, 0.0, 0.0), (0.31, 0.0, 0.0)
    patch_load_with_fill(seg, axis=a)
    after = patch_load_with_fill(seg, axis=b)
    alone = patch_load_with_fill(seg, axis=b, fills=fill_cache())  # a store of its own
    for x, y in zip(alone, after):
        np.testing.assert_array_equal(x, y)
    store = fill_cache()
    patch_load_with_fill(seg, axis=a, fills=store)
    shared = patch_load_with_fill(seg, axis=b, fills=store)
    assert len(store) == 1 and not np.array_equal(shared[0], alone[0])  # a's weights
    np.testing.assert_allclose(shared[0], alone[0], atol=1e-3)


def test_a_hand_or_task_of_the_wrong_type_is_named(hand):
    """A hand name or a task's object name in place of the objects failed inside the
    constructor with an AttributeError ("'str' object has no attribute 'pad_names'")."""
    task = ToolTask("hex_key")
    with pytest.raises(
        InputError, match=r"hand='pinch_gripper': expected a tactile_grasp\.hand\.Hand"
    ):
        GraspPlanner("pinch_gripper", task)
    with pytest.raises(
        InputError, match=r"task='hex_key': expected a tactile_grasp\.tasks\.base\.Task"
    ):
        GraspPlanner(hand, "hex_key")
    with pytest.raises(InputError, match=r"task='<dict>'"):
        GraspPlanner(hand, {"object": "hex_key"})


def test_calibrations_are_checked_against_the_hands_pads(hand):
    """A list raised numpy's TypeError from dict(); a calibration keyed by a pad the
    hand lacks was kept and never applied (the pads went uncompensated without a word);
    one of another pad's grid failed in step() with a broadcast error."""
    from tactile_grasp.sensor import TactileSensor, calibrate

    task = ToolTask("hex_key")
    cal16 = calibrate(TactileSensor("fingertip_16x16", "default", seed=0), seed=0)
    cal32 = calibrate(TactileSensor("fingertip_32x32", "default", seed=0), seed=0)
    with pytest.raises(InputError, match=r"calibrations='<list>': expected a mapping pad name"):
        GraspPlanner(hand, task, calibrations=[cal16, cal16])
    with pytest.raises(
        UnknownNameError, match="calibrations key='thumb': expected one of left, right"
    ):
        GraspPlanner(hand, task, calibrations={"thumb": cal16})
    with pytest.raises(InputError, match=r"calibrations\['left'\]='<str>': expected a Calibration"):
        GraspPlanner(hand, task, calibrations={"left": "cal.npz"})
    with pytest.raises(
        InputError,
        match=r"calibrations\['right'\]='<Calibration of pad fingertip_32x32, 32x32 at "
        r"0.5 mm>': expected a calibration of the hand's pad preset 'fingertip_16x16'",
    ):
        GraspPlanner(hand, task, calibrations={"left": cal16, "right": cal32})
    planner = GraspPlanner(hand, task, calibrations={"left": cal16, "right": None})
    assert list(planner.calibrations) == ["left"]  # None: no calibration for that pad
    assert planner.calibrations["left"] is cal16


def test_the_quality_lengths_in_mm_are_refused(hand):
    """torque_scale=10 and quality_refresh_distance=2 (mm typed as m) were taken: the
    first divided epsilon's torques by 10 m, the second kept a force-closure result
    while the contacts moved by up to 2 m; the defaults and the grasp package's own
    1 m torque scale stay valid."""
    task = ToolTask("hex_key")
    with pytest.raises(InputError, match=r"torque_scale=10.0: expected a number in \[0.0, 1.0\] m"):
        GraspPlanner(hand, task, torque_scale=10.0)
    with pytest.raises(InputError, match="torque_scale=0.0: expected a positive length in m"):
        GraspPlanner(hand, task, torque_scale=0.0)
    with pytest.raises(
        InputError, match=r"quality_refresh_distance=2.0: expected a number in \(0.0, 0.05\) m"
    ):
        GraspPlanner(hand, task, quality_refresh_distance=2.0)
    planner = GraspPlanner(hand, task, torque_scale=1.0, quality_refresh_distance=2e-3)
    assert planner.torque_scale == 1.0 and planner.quality_refresh_distance == 2e-3
    assert planner._normal_scale == pytest.approx(2e-3 / 0.05)


def test_a_task_pad_left_out_of_the_frames_is_an_error(hand):
    """``{}`` or a frames dict without one of the task's pads read as every missing pad
    dropped: the planner squeezed "closing on the object" with no word of the missing
    keys. A dropped frame is an explicit None; the frame of a hand pad the task does not
    use may still be left out."""
    world, ws = _held(hand)
    planner = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    with pytest.raises(
        InputError,
        match=r"frames='<keys none>': expected a frame or None \(a dropped frame\) for every "
        r"pad of the task \(left, right\) \(missing: left, right\)",
    ):
        planner.step({}, world.q, ws.t)
    with pytest.raises(InputError, match=r"frames='<keys left>'.*\(missing: right\)"):
        planner.step({"left": ws.frames["left"]}, world.q, ws.t)
    assert planner.steps == 0  # refused before anything was read
    st = planner.step({"left": ws.frames["left"], "right": None}, world.q, ws.t)
    assert st.stale == {"left": False, "right": True}


def test_a_pinch_task_names_its_two_pads_on_a_hand_of_more():
    # ToolTask on the Allegro hand planned with all four pads (the default policy waited
    # for every one to touch); pads= picks the pinch's two
    from tactile_grasp.hand import Hand

    allegro = Hand.load("allegro_right")
    with pytest.raises(InputError, match=r"task.pads=None: expected 2 of the hand's pads"):
        GraspPlanner(allegro, ToolTask("hex_key"), use_detector=False)
    # the hint opposes the thumb (it suggested index and middle, two parallel fingers)
    with pytest.raises(InputError, match=re.escape("pads=('thumb', 'index'))")):
        GraspPlanner(allegro, ToolTask("hex_key"), use_detector=False)
    planner = GraspPlanner(
        allegro, ToolTask("hex_key", pads=("thumb", "index")), use_detector=False
    )
    assert planner.pads == ("thumb", "index")
    for bad in ("thumb", ("thumb",), ("thumb", "thumb"), ("thumb", "index", "ring")):
        with pytest.raises(InputError, match="pads=.*expected 2 distinct pad names"):
            ToolTask("hex_key", pads=bad)
    with pytest.raises(InputError, match="pads"):
        GraspPlanner(allegro, ToolTask("hex_key", pads=("thumb", "pinky")), use_detector=False)


#: an Allegro configuration whose index and thumb pads pinch 12.2 mm apart, their
#: normals 23.0 deg from face to face (a least-squares search for the closest to face
#: to face at 10 mm; the hand reaches 0 deg only at about 50 mm)
_ALLEGRO_PINCH_Q = (
    -0.0171063, 1.61, 0.20812146, -0.227, 1.39599997, 0.01112082, 0.543946, -0.162,
    0.17640202, 0.14883333, 0.60364615, 0.72020851, -0.05216773, 0.83240658,
    1.12577884, 1.36895047,
)  # fmt: skip


def test_placement_normal_tolerance_lets_a_hand_whose_pads_never_face_replan():
    """The Allegro's index and thumb never meet face to face on a thin tool: with the
    placement's 2 deg the re-plan of the hex key found nothing (the planner held,
    "re-plan failed"), and no argument reached the optimiser's normal tolerance."""
    from types import SimpleNamespace

    allegro = Hand.load("allegro_right")
    q = np.array(_ALLEGRO_PINCH_Q)
    poses = allegro.pad_poses(q)
    a, b = poses["index"], poses["thumb"]
    assert math.degrees(math.acos(-a.normal @ b.normal)) == pytest.approx(23.03, abs=0.01)
    e = a.position - b.position
    width = float(np.linalg.norm(e))
    e = e / width
    axis = np.cross(e, a.rotation[:, 0])
    est = SimpleNamespace(
        axis_in_hand=axis / np.linalg.norm(axis),
        pinch_axis_in_hand=e,
        grasp_point_in_hand=0.5 * (a.position + b.position),
        pinch_width=width,
        cog_offset=0.004,
    )
    task = ToolTask("hex_key", pads=("index", "thumb"))
    assert GraspPlanner(allegro, task, use_detector=False)._replan(est, q, 2.0) is None
    tol = math.radians(30.0)
    planner = GraspPlanner(allegro, task, use_detector=False, placement_normal_tolerance=tol)
    plan = planner._replan(est, q, 2.0)
    assert plan is not None and plan.method == "placement" and plan.placement.success
    assert planner._placement.normal_tolerance == tol
    # the plan keeps its pads within the tolerance of the surface and moves the grasp
    # toward the COG (4 mm ahead along the axis; the pads' inset and reach leave 0.35)
    res = plan.placement
    assert res.cog_distance < 0.5e-3
    moved = allegro.pad_poses(res.q)
    for p in ("index", "thumb"):
        assert np.linalg.norm(moved[p].position - plan.pad_targets[p]) < 1e-6
    for bad in (30.0, 0.0, -0.1, math.pi / 2):
        with pytest.raises(OutOfRangeError, match=r"placement_normal_tolerance=.*\(0\.0, 1\.57"):
            GraspPlanner(allegro, task, use_detector=False, placement_normal_tolerance=bad)


def test_closure_and_epsilon_do_not_change_when_the_whole_grasp_turns():
    """The planner reuses its force-closure / Ferrari-Canny check for a grasp that
    only turned as a whole (``_grasp_residual``): a rotation R of every contact about
    the torque origin maps each primitive wrench (f, tau) to (R f, R tau), an isometry
    of wrench space. Checked on a three-finger grasp against qhull's epsilon: up to
    the friction pyramids' turn about their normals (their tangent bases follow the
    frame, not the grasp), at most 1 - cos(pi / n_edges) of epsilon, and shrinking so.
    """
    from scipy.spatial.transform import Rotation

    from tactile_grasp.grasp import ferrari_canny, is_force_closure
    from tactile_grasp.planning.planner import _grasp_residual

    pts = np.array([[0.02, 0.0, 0.005], [-0.01, 0.017, 0.0], [-0.01, -0.017, -0.004]])
    cs = [patch_contact(p, -p / np.linalg.norm(p), 0.6, 3e-5) for p in pts]
    r = Rotation.from_rotvec([0.3, -0.5, 1.1]).as_matrix()
    turned = [patch_contact(r @ c.position, r @ c.normal, 0.6, 3e-5) for c in cs]
    assert is_force_closure(cs, n_edges=8) and is_force_closure(turned, n_edges=8)
    rels = []  # measured: 0.022, 0.0036, 0.00073
    for n in (8, 16, 32):
        eps = ferrari_canny(cs, n, 0.05, "normal_bound")
        rels.append(abs(ferrari_canny(turned, n, 0.05, "normal_bound") / eps - 1.0))
        assert eps > 0.1 and rels[-1] <= 1.0 - math.cos(math.pi / n)
    assert rels[0] > 3.0 * rels[1] > 9.0 * rels[2]

    def key(contacts):
        m = np.mean([c.position for c in contacts], axis=0)
        return np.array([c.position - m for c in contacts] + [c.normal * 0.04 for c in contacts])

    assert _grasp_residual(key(cs), key(turned)) < 1e-12
    assert np.max(np.abs(key(cs) - key(turned))) > 0.01  # the raw keys differ
    moved = [patch_contact(pts[0] + [0, 0, 0.003], cs[0].normal, 0.6, 3e-5), *cs[1:]]
    res = _grasp_residual(key(cs), key(moved))  # a real change is not rotated away
    assert 1e-3 < res <= 0.003


def test_a_turning_knob_pinch_reuses_its_grasp_check():
    """A knob's pinch turns about the knob's axis: every step moved the contacts and
    their normals past the refresh distance, so the planner ran qhull's epsilon on
    every step (about 75 % of a 7 ms GraspPlanner knob step). Compared up to the
    grasp's rotation it runs once per ``quality_refresh_steps`` (25), and the epsilon it
    reports stays within 5 % of a fresh one on every step (3.4 %: the axis estimate
    settling after the first check, and the friction pyramids' own turn, up to
    1 - cos(pi / 8) = 7.6 %)."""
    import tactile_grasp.grasp as grasp_mod
    from tactile_grasp.grasp import ferrari_canny
    from tactile_grasp.sim.knob_world import HOME_Q, KnobWorld
    from tactile_grasp.tasks.knob import KnobGraspEstimator, KnobTask

    calls = []

    def counted(*a, **k):
        calls.append(1)
        return ferrari_canny(*a, **k)

    task = KnobTask("knob_eccentric", math.radians(120.0))
    w = KnobWorld(task.knob, (0.5e-3, 0.8e-3), 0.0, faults="none", seed=1)
    q = HOME_Q.copy()
    q[:2] = w.cap_centre
    q[3] = 1.0
    obs = w.close(q, 12.0)
    planner = GraspPlanner(w.hand, task, estimator=KnobGraspEstimator(task), use_detector=False)
    mp = pytest.MonkeyPatch()
    mp.setattr(grasp_mod, "ferrari_canny", counted)
    rel = []
    try:
        for _ in range(30):
            ps = planner.step(obs.frames, obs.q, obs.t)
            assert ps.action == "turn"
            fresh = ferrari_canny(
                ps.contacts, planner.n_edges, planner.torque_scale, "normal_bound"
            )
            rel.append(ps.quality.epsilon / fresh - 1.0)
            obs = w.move(ps.targets.q, ps.grip_force)
    finally:
        mp.undo()
    # steps 0, 1 (the axis estimate settles 3 mm from the first cap centre, the
    # torque origin: the grasp key is taken about it) and 26 (it was 30)
    assert len(calls) == 3
    assert max(abs(x) for x in rel) < 0.05


def test_the_grasp_check_is_redone_when_the_grip_changes_the_patch():
    """A pinch's epsilon is bound by its torsion, ``gamma = (3 pi / 16) mu a`` with the
    patch radius a, and the patch follows the grip. The planner kept its check while
    the contacts stayed put (or only turned), whatever their patches: a knob pinch
    checked on the first step after a re-grasp, at the 12 N it closed with, kept
    epsilon 0.188 for 25 steps at the 3 N the planner then commanded, where a fresh
    one read 0.152 (23 % high; 38 % in a 360 deg turn under the default faults). It
    is checked again once a torsion coefficient moves by more than 10 %; the
    reported epsilon stays within 6 % of a fresh one (1.2 % here)."""
    from tactile_grasp.grasp import ferrari_canny
    from tactile_grasp.objects import EccentricKnob
    from tactile_grasp.sim.knob_world import HOME_Q, KnobWorld
    from tactile_grasp.tasks.knob import KnobGraspEstimator, KnobTask

    knob = EccentricKnob(detent_torque=0.0)  # the bearing friction alone: a light grip
    task = KnobTask("knob_eccentric", math.radians(60.0), knob=knob)
    w = KnobWorld(knob, (0.5e-3, 0.8e-3), 0.0, faults="none", seed=1)
    q = HOME_Q.copy()
    q[:2] = w.cap_centre
    q[3] = 1.5
    obs = w.close(q, 12.0)
    planner = GraspPlanner(w.hand, task, estimator=KnobGraspEstimator(task), use_detector=False)
    rel, gamma = [], []
    for k in range(14):
        if k == 4:  # let go and close again where the hand is (at 12 N)
            w.open()
            obs = w.close(w.q, 12.0)
            planner.regrasp_done()
        ps = planner.step(obs.frames, obs.q, obs.t)
        assert ps.action == "turn"
        fresh = ferrari_canny(ps.contacts, planner.n_edges, planner.torque_scale, "normal_bound")
        rel.append(ps.quality.epsilon / fresh - 1.0)
        gamma.append(min(c.torsion_coefficient for c in ps.contacts))
        obs = w.move(ps.targets.q, ps.grip_force)
    assert ps.grip_force < 4.0  # the planner's grip, against the 12 N of the close
    assert gamma[4] > 1.15 * gamma[6]  # the patch of the close, then of the grip
    assert max(abs(x) for x in rel) < 0.06


def test_the_grasp_check_is_redone_when_the_cog_estimate_moves(hand):
    """Closure and epsilon are those of the wrenches about the torque origin, the
    estimated COG. The planner kept its check while the contacts stayed put relative
    to their own centre, so a COG estimate that moved left it as it was: a hex key
    held 25 mm off its COG kept the epsilon of the first grip (0.128) through the
    hold after ``begin_estimate``, where the estimate moved to the COG and a fresh
    one read 0.050 (2.6 times less). The key is now taken about the origin; the
    reported epsilon stays within 7 % of a fresh one on every step."""
    from tactile_grasp.grasp import ferrari_canny

    task = ToolTask("hex_key")
    world = PinchWorld(hand, "hex_key", faults="default", seed=0)
    cal = world.calibrate(seed=0)
    planner = GraspPlanner(hand, task, calibrations=cal, crosstalk=0.01, use_detector=False)
    world.place(-0.025, 0.1)
    grip, rel, eps = task.grip_min, [], []

    def step(**kw):
        ws = world.step(grip, **kw)
        ps = planner.step(ws.frames, world.q, ws.t)
        fresh = ferrari_canny(ps.contacts, planner.n_edges, planner.torque_scale, "normal_bound")
        rel.append(ps.quality.epsilon / fresh - 1.0)
        eps.append(fresh)
        return ps

    for support in (1.0, 1.0, 0.75, 0.5, 0.25, 0.0):
        grip = step(support=support).grip_force
    planner.begin_estimate()
    for _ in range(12):
        ps = step()
        grip = ps.grip_force
    assert ps.action == "hold" and planner.steps < planner.quality_refresh_steps
    assert eps[0] > 2.0 * eps[-1]  # the grasp's epsilon about the moved COG fell
    assert max(abs(x) for x in rel) < 0.07


def test_the_grasp_check_is_redone_when_a_name_lowers_the_friction(hand):
    """Force closure and epsilon depend on the contacts' mu: a lifted name that
    disagrees lowers it (0.7 -> 0.5, a screwdriver named the knob), and the check made
    at 0.7 was reused for up to ``quality_refresh_steps`` steps (epsilon 0.193 reported
    against the contacts' own 0.138). Every step's epsilon is that of its contacts."""
    mus, _ = _renamed_screwdriver_epsilons(hand, ToolTask("screwdriver"))
    assert mus[0] == pytest.approx(0.7) and mus[-1] == pytest.approx(0.5)


def _renamed_screwdriver_epsilons(hand, task):
    """A screwdriver pinch of ``task`` whose lifted name becomes the knob (mu 0.5): each
    step's reported epsilon must equal a fresh one of its contacts. Returns the
    planner's mu and the smallest torsion coefficient per step."""
    from tactile_grasp.grasp import ferrari_canny

    world = PinchWorld(hand, "screwdriver", faults="none", seed=0)
    world.place(0.0, 0.0)
    calls = _steps("screwdriver") + ["knob_eccentric"] * 20
    planner = GraspPlanner(hand, task, detector=_Names(calls), name_frames=1)
    mus, gammas = [], []
    for k in range(8):
        ws = world.step(5.0, support=0.0)
        if k == 3:
            planner.begin_estimate()
        st = planner.step(ws.frames, world.q, ws.t)
        mus.append(planner.mu)
        gammas.append(min(c.torsion_coefficient for c in st.contacts))
        assert st.quality.force_closure
        fresh = ferrari_canny(st.contacts, planner.n_edges, planner.torque_scale, "normal_bound")
        assert st.quality.epsilon == pytest.approx(fresh, rel=1e-9)
    return mus, gammas


def test_the_grasp_check_is_keyed_on_the_friction_itself(hand):
    """The friction is a key of its own, not only through the torsion coefficients it
    scales: a task at mu 0.55 whose object is named the knob (0.5) moves each gamma by
    9 %, inside their 10 % tolerance, and with the contacts' mu out of the key the
    check made at 0.55 was kept (epsilon 0.151 against the contacts' own 0.138).
    (The 0.7 -> 0.5 of a screwdriver named the knob moves gamma 29 %: that test passes
    without the friction key.)"""
    mus, gammas = _renamed_screwdriver_epsilons(hand, ToolTask("screwdriver", mu=0.55))
    assert mus[0] == pytest.approx(0.55) and mus[-1] == pytest.approx(0.5)
    assert gammas[-1] > 0.9 * gammas[0]  # inside the torsion tolerance: mu decides


def _lifted_name_at_harsh(hand, seed):
    """The default detector's name for the hex key once lifted, the harsh sensor preset
    (the tool trial's placement, calibration, crosstalk and lift of ``seed``)."""
    from tactile_grasp.sim.tool_trial import trial_setup

    setup = trial_setup("hex_key", seed)
    world = PinchWorld(hand, "hex_key", faults="harsh", seed=seed)
    world.place(setup["offset"], setup["tilt"])
    task = ToolTask("hex_key")
    planner = GraspPlanner(
        hand,
        task,
        calibrations=world.calibrate(seed),
        crosstalk=world.crosstalk,
        perceive_edges=False,
    )
    grip = task.grip_min
    for support in (1.0, 1.0, 0.75, 0.5, 0.25, 0.0):
        ws = world.step(grip, support=support)
        grip = planner.step(ws.frames, world.q, ws.t).grip_force
    planner.begin_estimate()
    for _ in range(planner.name_frames):
        ws = world.step(grip)
        grip = planner.step(ws.frames, world.q, ws.t).grip_force
    return planner.object_name, planner.name_source


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 3])
def test_the_lifted_hex_key_is_named_from_the_mean_of_its_frames_at_harsh_noise(hand, seed):
    """The default weights were trained at 2 % white noise; one frame of the harsh
    preset's 5 % called the lifted hex key the screwdriver or the Torx key (every one
    of these holds, each frame fed alone). The lifted hold is static: named from the
    mean of its frames so far (5 frames: 2.2 % noise) it is the hex key."""
    assert _lifted_name_at_harsh(hand, seed) == ("hex_key", "lifted")


class _Recorder(_Names):
    """A stand-in detector trained at the default preset's noise that keeps the
    forces of every frame it is given."""

    def __init__(self, name):
        super().__init__(name)
        self.seen = []

    def trained_faults(self):
        from tactile_grasp.sensor import get_faults

        return get_faults("default")

    def detect(self, frame):
        self.seen.append(np.array(frame.forces))
        return super().detect(frame)


@pytest.mark.parametrize(("faults", "window"), [("default", 1), ("harsh", 6)])
def test_the_lifted_detector_frame_averages_to_the_training_noise(hand, faults, window):
    """Once lifted the detector gets the mean of the pad's latest k frames, k the
    (rounded) square of the pad's calibrated noise over the training noise: 1 at the
    default preset (the frame itself), 6 at the harsh one (0.025 against 0.010 N)."""
    world = PinchWorld(hand, "hex_key", faults=faults, seed=3)
    world.place(-0.02, 0.175)
    det = _Recorder("hex_key")
    planner = GraspPlanner(
        hand,
        ToolTask("hex_key"),
        calibrations=world.calibrate(3),
        detector=det,
        name_frames=8,  # named at the eighth lifted step: every step is detected
    )
    world.step(3.0, support=1.0)
    ws = world.step(3.0, support=0.0)
    planner.step(ws.frames, world.q, ws.t)
    planner.begin_estimate()
    det.seen.clear()
    given = []
    while len(given) < 8:
        ws = world.step(3.0, support=0.0)
        if any(f is None for f in ws.frames.values()):
            continue  # a dropped frame: keep the two pads' streams in step
        given.append({p: planner._compensated(p, f) for p, f in ws.frames.items()})
        planner.step(ws.frames, world.q, ws.t)
    assert planner.name_source == "lifted"
    assert len(det.seen) == 2 * len(given)
    for i in range(len(given)):
        for j, p in enumerate(world.pads):
            want = np.mean([g[p] for g in given[max(0, i + 1 - window) : i + 1]], axis=0)
            np.testing.assert_allclose(det.seen[2 * i + j], want, rtol=1e-12, atol=1e-15)
