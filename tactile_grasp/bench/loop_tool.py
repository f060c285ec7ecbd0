"""Closed-loop benchmark: one perceive → estimate → QP cycle of the tool task (no re-plan).

``loop_tool.cycle_hex_key``: :meth:`GraspPlanner.step` on a recorded stream of
measured frames (the default fault preset: noise, dead taxels, +10 K with temperature
compensation) of a hex key held 2 mm off its COG in the pinch world; the planner
perceives both pads, updates the COG estimate, solves the contact-force QP for the
hardest task wrenches and checks stability. The step's re-plan never triggers here
(the grasp is on the COG), so the time is the loop's. ``loop_tool.cycle_screwdriver``:
the same on the screwdriver. ``loop_tool.perceive_pair``: the two pads' perception
alone (the floor of the cycle), the baseline of both. Issue 8's target: >= 500
cycles/s on one core.
"""

from __future__ import annotations

import numpy as np

from tactile_grasp.bench import BenchCase

from ._replay import replayer

__all__ = ["cases", "recorded_stream"]

_N_FRAMES = 60


def recorded_stream(object_name: str = "hex_key", n: int = _N_FRAMES, seed: int = 0):
    """(hand, planner, [(frames, q, t)]): a seeded held grasp read through the default faults."""
    from tactile_grasp.hand import Hand
    from tactile_grasp.planning import GraspPlanner
    from tactile_grasp.sim.world import PinchWorld
    from tactile_grasp.tasks.tool import ToolTask

    hand = Hand.load("pinch_gripper")
    world = PinchWorld(hand, object_name, faults="default", seed=seed)
    world.place(-0.002, np.deg2rad(5.0))
    cal = world.calibrate(seed)
    grip = 3.0 if object_name != "screwdriver" else 6.0
    world.step(grip, support=1.0)
    stream = []
    for _ in range(n):
        ws = world.step(grip, support=0.0)
        stream.append((ws.frames, world.q.copy(), ws.t))
    planner = GraspPlanner(
        hand,
        ToolTask(object_name),
        calibrations=cal,
        use_detector=False,
        max_regrasps=0,
        perceive_edges=False,
        crosstalk=world.crosstalk,  # as the tool trial
    )
    planner.begin_estimate()
    return hand, planner, stream


def _cycle(object_name: str):
    def setup():
        _, planner, stream = recorded_stream(object_name)
        next_step = replayer(stream)

        def call():
            frames, q, t = next_step()
            return planner.step(frames, q, t)

        return call

    return setup


def _perceive_pair():
    from tactile_grasp.perception import perceive  # edges are lazy: not computed here

    _, planner, stream = recorded_stream("hex_key")
    cal = planner.calibrations
    frames = [
        [(cal[p].compensate(f).forces, f.pad.pitch) for p, f in fr.items() if f is not None]
        for fr, _, _ in stream
    ]
    state = {"i": 0}

    def call():
        pair = frames[state["i"] % len(frames)]
        state["i"] += 1
        return [perceive(f, pitch, valley_ratio=0.0) for f, pitch in pair]  # as the planner

    return call


def cases() -> list[BenchCase]:
    return [
        BenchCase(
            "loop_tool.perceive_pair",
            _perceive_pair,
            unit="us",
            repeats=200,
            note="perception of both pads, no edges, frames pre-compensated (the floor)",
        ),
        BenchCase(
            "loop_tool.cycle_hex_key",
            _cycle("hex_key"),
            unit="per_s",
            baseline="loop_tool.perceive_pair",
            repeats=200,
            note="GraspPlanner.step: compensate, perceive x2, estimate, QP, checks (default faults)",
        ),
        BenchCase(
            "loop_tool.cycle_screwdriver",
            _cycle("screwdriver"),
            unit="per_s",
            baseline="loop_tool.perceive_pair",
            repeats=200,
            note="the same on the screwdriver handle",
        ),
    ]
