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
    only by bending the pad away (here 20 mm beside the hover pose, past the index
    finger's workspace in that direction: 8.5 deg) raises PadTiltError, naming the tilt and the miss; a press at
    the hover pose keeps the pad square (well inside MAX_PAD_TILT)."""
    import math

    from tactile_grasp.sim.button_world import MAX_PAD_TILT, ButtonWorld, PadTiltError

    hand = button_trial._hand("allegro_right")
    world = ButtonWorld("button_rect", 0, hand=hand)
    n = world.press_normal_in_hand
    hover = world.pad_pose(world.hover_q).position
    world.move_pad(hover + 1e-3 * n, lateral=False)
    z = world.pad_pose().rotation[:, 2]
    assert math.acos(min(1.0, abs(float(z @ n)))) < 0.05 * MAX_PAD_TILT
    # 20 mm along -(n x (n x e_x)) from the hover pose: past the finger's reach there
    e1 = np.cross(n, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    world = ButtonWorld("button_rect", 0, hand=hand)
    with pytest.raises(PadTiltError) as info:
        world.move_pad(hover - 20e-3 * np.cross(n, e1), lateral=False)
    err = info.value
    assert err.tilt > MAX_PAD_TILT and err.miss > 1e-3
    assert err.argument == "position_in_hand"
    assert err.reason.startswith("out of reach: the hand gets to the commanded pad position only ")


def test_harsh_irregular_button_run_ends_the_out_of_reach_trial_and_goes_on():
    """Seed 0 with harsh faults: a cap fit 5 mm off sends the pad toward a position the
    index finger reaches only bent away from the panel. The world's undamped IK steps
    diverged there and bent the pad 33 deg, and the irregular cap's surface refused
    that pose with an InputError out of run_trials: the run was lost. Now the world
    refuses the bent pose (PadTiltError), that trial fails on it, and the others run."""
    run = run_trials("button", "button_irregular", trials=3, seed=0, faults="harsh", progress=False)
    assert len(run.trials) == 3
    bent = [t for t in run.trials if t.failure_reason.startswith("out of reach: ")]
    assert len(bent) == 1 and not bent[0].success
    assert bent[0].metrics["out_of_reach_tilt_deg"] > 2.0
    assert bent[0].failure_reason.endswith("mm short of it")
    others = [t for t in run.trials if t is not bent[0]]
    assert all(np.isnan(t.metrics["out_of_reach_tilt_deg"]) for t in others)
