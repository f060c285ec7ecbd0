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
    """The button world simulates the pad facing the panel. A press at the hover pose
    keeps it square; a position beside the panel outside the finger's workspace ends
    at the nearest pose it reaches, square and short of it (simulated); one also far
    past the panel can only be reached with the pad bent (16.5 deg): PadTiltError,
    naming the tilt and the miss, and the world stays where it was."""
    import math

    from tactile_grasp.sim.button_world import MAX_PAD_TILT, ButtonWorld, PadTiltError

    hand = button_trial._hand("allegro_right")
    world = ButtonWorld("button_rect", 0, hand=hand)
    n = world.press_normal_in_hand
    hover = world.pad_pose(world.hover_q).position
    e1 = np.cross(n, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)

    def tilt():
        z = world.pad_pose().rotation[:, 2]
        return math.acos(float(np.clip(z @ n, -1.0, 1.0)))

    world.move_pad(hover + 1e-3 * n, lateral=False)
    assert tilt() < 0.05 * MAX_PAD_TILT
    world = ButtonWorld("button_rect", 0, hand=hand)
    far = hover - 20e-3 * e2  # the weak direction, in the panel plane
    world.move_pad(far, lateral=False)
    assert tilt() < 0.1 * MAX_PAD_TILT
    assert np.linalg.norm(world.pad_pose().position - far) > 5e-3  # saturated, short
    world = ButtonWorld("button_rect", 0, hand=hand)
    q0 = world.q.copy()
    with pytest.raises(PadTiltError) as info:
        world.move_pad(hover + 10e-3 * e2 + 30e-3 * n, lateral=False)
    err = info.value
    assert err.tilt > 5 * MAX_PAD_TILT and err.miss > 1e-3
    assert err.argument == "position_in_hand"
    assert err.reason.startswith("out of reach: the hand gets to the commanded pad position only ")
    np.testing.assert_array_equal(world.q, q0)  # not moved


def test_a_button_trial_out_of_reach_is_a_failed_trial(monkeypatch):
    """A PadTiltError ends the trial with its reason and the out-of-reach metric (the
    run goes on); harsh runs of the irregular button end without an error (its cap
    surface refused the 33 deg bent pose the old IK reached, which ended the run)."""
    from tactile_grasp.sim.button_world import ButtonWorld, PadTiltError

    def fail(original):
        count = {"n": 0}

        def wrapped(self, target, lateral=None):
            count["n"] += 1
            if count["n"] > 3:
                raise PadTiltError(target, 0.1, 4e-3)
            return original(self, target, lateral)

        return wrapped

    with monkeypatch.context() as m:
        m.setattr(ButtonWorld, "move_pad", fail(ButtonWorld.move_pad))
        r = button_trial.run_trial("button_round", 0, faults="none")
    assert not r.success
    assert r.failure_reason == (
        "out of reach: the hand gets to the commanded pad position only with the pad bent "
        "5.7 deg off the press normal (limit 2.0 deg), 4.0 mm short of it"
    )
    assert r.metrics["out_of_reach_tilt_deg"] == pytest.approx(np.degrees(0.1))
    assert np.isnan(r.metrics["too_deep_indentation_mm"])
    run = run_trials("button", "button_irregular", trials=3, seed=0, faults="harsh", progress=False)
    assert len(run.trials) == 3
