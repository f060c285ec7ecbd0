"""Closed-loop tool pick-up: success, determinism, drops and infeasible tasks."""

from __future__ import annotations

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError, UnknownNameError
from tactile_grasp.sim.tool_trial import run_trial, trial_setup
from tactile_grasp.sim.trial import run_trials, trial_seed


@pytest.mark.parametrize(
    ("name", "seed", "faults"),
    [
        ("hex_key", 1, "none"),
        ("screwdriver", 2, "none"),
        ("star_key", 3, "none"),
        ("hex_key", 4, "default"),
    ],
)
def test_tool_pickup_succeeds(name, seed, faults):
    r = run_trial(name, seed, faults)
    setup = trial_setup(name, seed)
    assert 0.010 <= abs(setup["offset"]) <= 0.040
    assert abs(setup["tilt"]) <= np.deg2rad(20.0)
    assert r.success, r.failure_reason
    assert r.failure_reason == ""
    assert r.final_cog_offset <= 2e-3
    assert 1 <= r.regrasps <= 3
    assert r.drops == 0
    assert r.peak_force <= 15.0 * (1 + 1e-6)
    # the history records the re-grasps: the true offset shrinks from the start
    log = r.metrics["regrasp_log"]
    assert abs(log[0]["offset_true"]) == pytest.approx(abs(setup["offset"]), abs=1e-9)
    assert abs(log[-1]["offset_true"]) == pytest.approx(r.final_cog_offset, abs=1e-9)
    assert len(r.history["t"]) == r.steps == len(r.metrics["loop_cycle_s"])
    # the end-of-trial estimate is the last cycle's, after the push test's (5 push
    # cycles, 5 quiet ones), not the one that ended the estimation
    assert r.history["phase"][-10:] == ["hold"] * 10
    assert r.metrics["final_offset_est_m"] == r.history["offset_est"][-1]
    assert r.metrics["final_offset_std_m"] == r.history["offset_std"][-1]
    # the detector names the tool from the lifted frames (the screwdriver's handle read
    # as the knob on the frames before the lift)
    assert r.metrics["named_object"] == name
    assert r.metrics["name_source"] == "lifted"


def test_same_seed_same_result():
    a = run_trial("hex_key", 11, "default")
    b = run_trial("hex_key", 11, "default")
    da, db = a.as_dict(with_history=True), b.as_dict(with_history=True)
    for d in (da, db):
        d["metrics"].pop("loop_cycle_s")
        d["metrics"].pop("loop_cycle_cpu_s")
        d["metrics"].pop("wall_time_s")
    assert da == db


def test_drop_is_detected_and_reported():
    # the true friction is 20x lower than the robot believes: the screwdriver slides out
    r = run_trial("screwdriver", 5, "none", mu_scale=0.05)
    assert not r.success
    assert r.drops == 1
    assert r.failure_reason.startswith("drop")


def test_too_heavy_tool_aborts_with_a_clear_reason():
    # 30x the screwdriver's mass (41 N): mu 0.7 x 2 pads x 15 N cannot hold it
    r = run_trial("screwdriver", 6, "none", mass_scale=30.0)
    assert not r.success
    assert r.drops == 0
    assert r.failure_reason.startswith("abort: infeasible")
    assert "exceeds what friction can hold" in r.failure_reason
    assert r.steps < 10  # no hang: it stops before lifting


def test_recorder_sees_every_step():
    class Rec:
        def __init__(self):
            self.calls = []

        def start_trial(self, task, object_name, hand, obj):
            self.calls.append(("start", task, object_name))

        def record(self, t, **kw):
            assert kw["transform_object_to_hand"].shape == (4, 4)
            assert set(kw["contact_forces"]) <= {"left", "right"}
            self.calls.append(("record", t))

        def end_trial(self, result):
            self.calls.append(("end", result.success))

    rec = Rec()
    r = run_trial("hex_key", 7, "none", recorder=rec, disturbance=False)
    assert rec.calls[0] == ("start", "tool", "hex_key")
    assert rec.calls[-1] == ("end", r.success)
    assert sum(c[0] == "record" for c in rec.calls) == r.steps


def test_runner_aggregates_tool_trials():
    s = run_trials("tool", "hex_key", trials=2, seed=3, progress=False)
    assert len(s.trials) == 2
    assert s.loop_hz > 0
    assert 0.0 <= s.success_rate <= 1.0
    assert s.as_dict()["trials"][0]["task"] == "tool"
    assert s.named_rate == pytest.approx(
        np.mean([t.metrics["named_object"] == "hex_key" for t in s.trials])
    )
    assert s.as_dict()["named_rate"] == s.named_rate


def test_named_rate_counts_the_trials_that_name_something():
    from tactile_grasp.sim.trial import RunSummary, TrialResult

    def trial(name, detector=True):
        m = {"named_object": name, "detector": detector}
        return TrialResult("tool", "star_key", 0, "none", True, metrics=m)

    def rate(*trials):
        return RunSummary("tool", "star_key", "none", trials, 1.0, 1.0).named_rate

    assert rate(trial("star_key"), trial("hex_key")) == 0.5
    assert rate(trial(None), trial("star_key")) == 0.5  # a detector that never named: wrong
    assert rate(trial(None, detector=False), trial("star_key")) == 1.0  # no detector: left out
    assert rate(trial(None, detector=False)) is None
    assert RunSummary("knob", "knob_eccentric", "none", (), 1.0, 1.0).named_rate is None


def test_bad_arguments():
    with pytest.raises(UnknownNameError):
        run_trial("button_rect", 0)
    with pytest.raises(UnknownNameError):
        run_trial("hex_key", 0, faults="awful")
    with pytest.raises(InputError):
        run_trial("hex_key", 0, mass_scale=0.0)
    with pytest.raises(InputError, match="seed=-1: expected a non-negative integer"):
        run_trial("hex_key", -1)
    with pytest.raises(InputError, match="seed=-1: expected a non-negative integer"):
        run_trials("tool", "hex_key", trials=1, seed=-1, progress=False)
    with pytest.raises(InputError, match="base_seed=-2"):
        trial_seed(-2, 0)
    with pytest.raises(InputError, match="trials=True"):
        run_trials("tool", "hex_key", trials=True, progress=False)
    # budgets and options: named, not a "timeout after 6 cycles" or a bare TypeError
    for key, bad in (("max_steps", 0), ("max_steps", 2.5), ("estimate_steps", -1)):
        with pytest.raises(InputError, match=f"{key}={bad}: expected an integer >= 1"):
            run_trial("hex_key", 0, **{key: bad})
    for bad in ({"bar": 2}, {"hand": 2}):  # "hand": the trial passes it itself
        with pytest.raises(InputError, match=r"planner_options\['(bar|hand)'\]=2: expected a"):
            run_trial("hex_key", 0, planner_options=bad)


def test_tool_task_refuses_a_cog_uncertainty_in_mm():
    """``cog_uncertainty=40`` (mm typed as m) widened the task wrench by the weight at
    a 40 m lever arm; a hand-held tool's COG lies within 1 m of the grasp."""
    from tactile_grasp.tasks.tool import ToolTask

    for bad in (40.0, 1.0, 0.0):
        with pytest.raises(
            InputError, match=rf"cog_uncertainty={bad}: expected a number in \(0.0, 1.0\) m"
        ):
            ToolTask("hex_key", cog_uncertainty=bad)
    assert ToolTask("hex_key", cog_uncertainty=0.02).cog_uncertainty == 0.02


def test_tool_task_refuses_a_mass_in_g_a_friction_in_percent_and_grips_in_mn():
    # ToolTask(mass=18) planned an 18 kg screwdriver (the first step aborted, the next
    # ones held); mu=60 planned a 60-fold friction (a 1.5 N grip); grips in mN went to
    # the hand as 1,500 N commands
    from tactile_grasp.exceptions import OutOfRangeError
    from tactile_grasp.tasks.tool import ToolTask

    g = 9.80665
    # five pads at the 15 N grip limit and mu 0.5 carry 5 x 0.5 x 15 N = 37.5 N: 3.82 kg
    with pytest.raises(OutOfRangeError, match=r"mass=18.*at most 3.82 kg.*given in g\?"):
        ToolTask("screwdriver", mass=18.0, mu=0.5)
    limit = 5 * 0.5 * 15.0 / g
    assert ToolTask("screwdriver", mass=0.99 * limit, mu=0.5).mass == pytest.approx(0.99 * limit)
    with pytest.raises(OutOfRangeError, match=r"mu=60.*a percentage\?"):
        ToolTask("hex_key", mu=60.0)
    assert ToolTask("hex_key", mu=1.8).mu == 1.8  # a soft elastomer on a smooth tool
    with pytest.raises(OutOfRangeError, match=r"grip_max=1500.*given in mN\?"):
        ToolTask("hex_key", grip_min=1000.0, grip_max=1500.0)


def test_a_frame_the_planner_refuses_fails_the_trial_not_the_run(monkeypatch):
    from tactile_grasp.planning import GraspPlanner

    real = GraspPlanner.step
    calls = {"n": 0}

    def refusing(self, frames, q, t):
        calls["n"] += 1
        if calls["n"] == 3:
            raise InputError("frames['right']", "<a false alarm>", "compressive normal forces")
        return real(self, frames, q, t)

    monkeypatch.setattr(GraspPlanner, "step", refusing)
    r = run_trial("hex_key", 0, faults="default")
    assert not r.success and r.steps == 2
    assert r.failure_reason.startswith("frame refused by the planner: frames['right']")

    def broken(self, frames, q, t):
        raise InputError("q", "<bad>", "a configuration")

    monkeypatch.setattr(GraspPlanner, "step", broken)
    with pytest.raises(InputError, match="q="):  # the caller's error still raises
        run_trial("hex_key", 0)


def test_a_noisy_sensors_frame_is_no_flipped_contact():
    # harsh faults (5 % noise): the planner's reading checks took the default preset's
    # noise (0.011 N) and refused this compensated frame (hex key, harsh, run_trials
    # seed 2, trial 3: -2.7 N over the pad, 19 taxels below -0.05 N, none above
    # 0.05 N) as a flipped contact, which ended the whole run; with the calibration's
    # normal residual (0.026 N) as the noise it passes
    from pathlib import Path

    from tactile_grasp.hand import Hand
    from tactile_grasp.planning import GraspPlanner
    from tactile_grasp.sensor import get_pad
    from tactile_grasp.sensor.frame import check_reading, reading_noise
    from tactile_grasp.sim.world import PinchWorld
    from tactile_grasp.tasks.tool import ToolTask

    f = np.load(Path(__file__).parent / "data" / "harsh_compensated_frame.npy")
    pad = get_pad("fingertip_16x16")
    with pytest.raises(InputError, match="compressive"):
        check_reading("frame", f, pad, reading_noise(pad))
    hand = Hand.load("pinch_gripper")
    world = PinchWorld(hand, "hex_key", faults="harsh", seed=1)
    cal = world.calibrate(seed=1)
    planner = GraspPlanner(hand, ToolTask("hex_key"), calibrations=cal, use_detector=False)
    noise = planner._reading_noise["right"]
    assert noise == pytest.approx(float(cal["right"].residual_rms[2])) and noise > 0.02
    check_reading("frame", f, pad, noise)
    default = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    assert default._reading_noise["right"] == reading_noise(pad)  # no calibration


def test_a_regrasp_that_misses_the_tool_and_an_unconverged_estimate_are_said():
    """A robot told 1/5 of the key's mass reads its COG 134 mm off and re-grasps beside
    the key: the reason says so (it read "contact lost: object dropped", with no drop
    counted). An estimate cut short by ``estimate_steps`` is named in the offset
    failure."""
    r = run_trial("hex_key", trial_seed(0, 1), known_mass_scale=0.2)
    assert not r.success and r.drops == 0
    assert r.failure_reason.startswith("re-grasp missed the tool: targets for a COG +134")
    r = run_trial("hex_key", trial_seed(0, 1), estimate_steps=2)
    assert not r.success and r.regrasps == 0
    assert "after 0 re-grasps; COG estimate not converged within 2 cycles (" in r.failure_reason


def test_a_trial_records_what_reruns_it():
    import json

    r = run_trial("hex_key", 0, max_steps=60, planner_options={"max_regrasps": 1})
    opts = json.loads(json.dumps(r.as_dict()))["metrics"]["options"]
    assert opts["max_steps"] == 60 and opts["planner_options"] == {"max_regrasps": 1}
    again = run_trial(
        r.object_name,
        r.seed,
        faults=r.faults,
        **{k: v for k, v in opts.items() if k != "planner_options"},
        planner_options=opts["planner_options"],
    )
    assert again.as_dict()["failure_reason"] == r.failure_reason
    assert again.final_cog_offset == r.final_cog_offset and again.steps == r.steps
    assert r.metrics["detector_failures"] == 0
