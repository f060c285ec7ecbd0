"""Closed loops end a trial, not the run, when a world meets the simulator's limits;
world and scene arguments are checked at the entry."""

from __future__ import annotations

import numpy as np
import pytest

from tactile_grasp.hand import Hand
from tactile_grasp.sensor import get_pad
from tactile_grasp.sensor.simulator import IndentationLimitError
from tactile_grasp.sim import button_trial, knob_trial, run_trials, tool_trial
from tactile_grasp.sim.knob_world import KnobWorld
from tactile_grasp.sim.world import PinchWorld

PAD = get_pad("fingertip_16x16")
TOO_DEEP = "pressed too deep: the pad would indent "


def test_harsh_button_run_ends_the_out_of_reach_trial_and_goes_on():
    """Trial 1 of seed 0 with harsh faults commands a pad position ~40 mm beside the
    cap (its re-centring leaves the cap: see the review). The hand reached it only with
    the pad bent 40 deg off the press normal, which the world went on simulating, and
    drove that tilted pad 11.6 mm into the panel: an IndentationLimitError that raised
    out of run_trials and lost trial 0's result (then a 'pressed too deep' failure).
    Now the world refuses the bent pose (PadTiltError) and the trial fails on it; the
    too-deep path is checked below with a stand-in world."""
    run = run_trials("button", "button_round", trials=2, seed=0, faults="harsh", progress=False)
    assert len(run.trials) == 2
    first, bent = run.trials
    assert not first.failure_reason.startswith("out of reach")
    assert not bent.success
    assert bent.failure_reason.startswith("out of reach: the commanded pad position needs ")
    assert bent.failure_reason.endswith("mm from it)")
    assert bent.metrics["out_of_reach_tilt_deg"] > 30.0
    assert np.isnan(first.metrics["out_of_reach_tilt_deg"])
    assert np.isnan(bent.metrics["too_deep_indentation_mm"])


def test_pinch_world_step_beyond_the_indentation_limit_raises_it():
    """The exposure of the tool task's world: a grip the simulator cannot model."""
    world = PinchWorld(Hand.load("pinch_gripper"), "hex_key", grip_limit=500.0)
    world.place(-0.02, 0.0)
    with pytest.raises(IndentationLimitError) as info:
        world.step(300.0)
    assert info.value.argument == "normal_force" and info.value.indentation > info.value.limit


def _raise_after(calls: int):
    """A stand-in for a world's frame source that fails as the simulator does."""
    count = {"n": 0}

    def fail(original):
        def wrapped(*args, **kwargs):
            count["n"] += 1
            if count["n"] > calls:
                raise IndentationLimitError("normal_force", 99.0, PAD, 0.0123)
            return original(*args, **kwargs)

        return wrapped

    return fail


def test_tool_trial_too_deep_is_a_failed_trial(monkeypatch):
    monkeypatch.setattr(PinchWorld, "step", _raise_after(4)(PinchWorld.step))
    r = tool_trial.run_trial("hex_key", 0, faults="none", disturbance=False)
    assert not r.success
    assert r.failure_reason == (
        "pressed too deep: the pad would indent 12.3 mm, beyond the simulator's 9 mm "
        "limit (3 x the 3 mm elastomer of pad 'fingertip_16x16')"
    )
    assert r.steps == 4


def test_knob_trial_too_deep_is_a_failed_trial(monkeypatch):
    monkeypatch.setattr(KnobWorld, "move", _raise_after(8)(KnobWorld.move))
    r = knob_trial.run_trial("knob_eccentric", 0, faults="none")
    assert not r.success and r.metrics["status"] == "abort"
    assert r.failure_reason.startswith(TOO_DEEP + "12.3 mm")


def test_button_trial_too_deep_keeps_the_neighbour_fact(monkeypatch):
    """The reason names what the world's truth also holds (a neighbour triggered)."""
    from tactile_grasp.sim.button_world import ButtonWorld

    monkeypatch.setattr(ButtonWorld, "move_pad", _raise_after(3)(ButtonWorld.move_pad))
    monkeypatch.setattr(
        ButtonWorld, "triggered", property(lambda self: ("button_rect",)), raising=True
    )
    r = button_trial.run_trial("button_round", 0, faults="none")
    assert not r.success
    assert r.failure_reason == (
        "pressed too deep: the pad would indent 12.3 mm, beyond the simulator's 9 mm "
        "limit (3 x the 3 mm elastomer of pad 'fingertip_16x16'); button_rect triggered"
    )


def test_a_pad_position_out_of_the_fingers_reach_is_refused():
    """The button world simulates the pad facing the panel: a position the IK reaches
    only by bending the pad away (here 60 mm beside the hover pose, past the index
    finger's workspace) raises PadTiltError, naming the tilt and the miss; a press at
    the hover pose keeps the pad square (well inside MAX_PAD_TILT)."""
    import math

    from tactile_grasp.sim.button_world import MAX_PAD_TILT, ButtonWorld, PadTiltError

    world = ButtonWorld("button_rect", 0, hand=button_trial._hand("allegro_right"))
    n = world.press_normal_in_hand
    hover = world.pad_pose(world.hover_q).position
    world.move_pad(hover + 1e-3 * n, lateral=False)
    z = world.pad_pose().rotation[:, 2]
    assert math.acos(min(1.0, abs(float(z @ n)))) < 0.05 * MAX_PAD_TILT
    side = np.cross(n, [1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    with pytest.raises(PadTiltError) as info:
        world.move_pad(hover + 60e-3 * side, lateral=False)
    err = info.value
    assert err.tilt > MAX_PAD_TILT and err.miss > 1e-3
    assert err.argument == "position_in_hand"
    assert err.reason.startswith("out of reach: the commanded pad position needs the pad tilted ")


def test_harsh_irregular_button_run_ends_the_out_of_reach_trial_and_goes_on():
    """Trial 0 of seed 0 with harsh faults commands a pad position 32 mm beside the
    panel; the hand reached it with the pad tilted 33 deg, and the irregular cap's
    surface refused that pose: an InputError out of run_trials, which lost the run. Now
    it is a failed trial with the reason, and the next trial runs."""
    run = run_trials("button", "button_irregular", trials=2, seed=0, faults="harsh", progress=False)
    assert len(run.trials) == 2
    first = run.trials[0]
    assert not first.success
    assert first.failure_reason.startswith("out of reach: ")
    assert first.metrics["out_of_reach_tilt_deg"] > 2.0
    assert np.isnan(run.trials[1].metrics["out_of_reach_tilt_deg"]) or not run.trials[1].success
