"""Closed loops end a trial, not the run, when a world meets the simulator's limits;
world and scene arguments are checked at the entry."""

from __future__ import annotations

import numpy as np
import pytest

from tactile_grasp.hand import Hand
from tactile_grasp.sensor import get_pad
from tactile_grasp.sensor.simulator import INDENTATION_LIMIT, IndentationLimitError
from tactile_grasp.sim import button_trial, knob_trial, run_trials, tool_trial
from tactile_grasp.sim.knob_world import KnobWorld
from tactile_grasp.sim.world import PinchWorld

PAD = get_pad("fingertip_16x16")
TOO_DEEP = "pressed too deep: the pad would indent "


def test_harsh_button_run_ends_the_too_deep_trial_and_goes_on():
    """Trial 1 of seed 0 with harsh faults drives the pad 11.6 mm into the panel (its
    re-centring leaves the cap: see the review); it raised out of run_trials and lost
    trial 0's result. Now it is a failed trial with the physical reason."""
    run = run_trials("button", "button_round", trials=2, seed=0, faults="harsh", progress=False)
    assert len(run.trials) == 2
    first, deep = run.trials
    assert not first.failure_reason.startswith(TOO_DEEP)
    assert not deep.success
    assert deep.failure_reason.startswith(TOO_DEEP)
    assert deep.failure_reason.endswith(
        "mm, beyond the simulator's 9 mm limit (3 x the 3 mm elastomer of pad 'fingertip_16x16')"
    )
    assert deep.metrics["too_deep_indentation_mm"] > INDENTATION_LIMIT * PAD.thickness * 1e3
    assert np.isnan(first.metrics["too_deep_indentation_mm"])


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
