"""Closed-loop benchmark: one perceive → estimate → QP cycle of the button task (no re-plan).

``loop_button.cycle_round``: :meth:`GraspPlanner.step` on a recorded stream of measured
frames (the ``default`` fault preset: 2 % noise, 5 % dead taxels, +10 K with
temperature compensation) of the Allegro index pad pressing ``button_round`` on the
panel, with the task in its press phase: the planner perceives the pad, the
:class:`~tactile_grasp.tasks.button.ButtonEstimator` splits the force between the
target cap and its neighbours, the single-contact QP holds the switch's reaction and
the forces map to joint torques; the task decides the next depth step. No cap fit
(re-plan) runs in these cycles. ``loop_button.cycle_irregular``: the same on the large
irregular cap. ``loop_button.perceive``: the perception alone (segmentation and contact summaries,
no edge finder, as the planner runs it for this task; the floor of the cycle),
the baseline of both. Issue 8's target: >= 500 cycles/s on one core.
"""

from __future__ import annotations

from tactile_grasp.bench import BenchCase

from ._replay import replayer

__all__ = ["cases", "recorded_stream"]

_N_FRAMES = 40


def recorded_stream(object_name: str = "button_round", n: int = _N_FRAMES, seed: int = 0):
    """(planner, task, [(frames, q, t)]): a seeded press read through the default faults.

    The pad is put over the true cap centre and pressed in 0.05 mm steps from the
    touch to the trigger; the planner is built as in
    :func:`tactile_grasp.sim.button_trial.run_trial` (no detector), with the world's
    calibration as it is (the trial re-tares it on unloaded frames first; the cycle's
    cost is the same).
    """
    from tactile_grasp.planning import GraspPlanner
    from tactile_grasp.sim.button_trial import _hand
    from tactile_grasp.sim.button_world import ButtonWorld

    world = ButtonWorld(object_name, seed, "default", hand=_hand("allegro_right"))
    hover = world.pad_pose(world.hover_q).position
    n_vec = world.press_normal_in_hand
    centre = world.true_cap_centre_in_hand()
    start = centre + ((hover - centre) @ n_vec) * n_vec  # above the true centre
    task = world.task(start)
    task.centre_in_hand = centre
    planner = GraspPlanner(
        world.hand,
        task,
        estimator=task.estimator,
        calibrations={world.pad_name: world.calibration},
        use_detector=False,
        perceive_edges=False,
    )
    stream = []
    depth = world.config.hover + 0.3e-3
    while len(stream) < n:
        obs = world.move_pad(start + depth * n_vec, lateral=False)
        depth += 0.05e-3
        if obs.frame is not None and obs.cap_forces[object_name] > 0.5:
            stream.append(({world.pad_name: obs.frame}, obs.q.copy(), obs.t))
    return planner, task, stream


def _cycle(object_name: str):
    def setup():
        planner, task, stream = recorded_stream(object_name)
        next_step = replayer(stream)

        def call():
            frames, q, t = next_step()
            task.phase = "press"
            task._above = 0
            task.refined = True
            task.history = task.history[-6:]
            return planner.step(frames, q, t)

        return call

    return setup


def _perceive():
    from tactile_grasp.perception import segment_surfaces, summarize_all

    planner, _, stream = recorded_stream("button_round")
    cal = planner.calibrations
    frames = [cal[p].compensate(f) for fr, _, _ in stream for p, f in fr.items()]
    state = {"i": 0}

    def call():
        fr = frames[state["i"] % len(frames)]
        state["i"] += 1
        return summarize_all(segment_surfaces(fr.forces, fr.pad.pitch))

    return call


def cases() -> list[BenchCase]:
    return [
        BenchCase(
            "loop_button.cycle_round",
            _cycle("button_round"),
            unit="per_s",
            baseline="loop_button.perceive",
            warmup=10,
            repeats=200,
            note="planner.step, button_round press, default faults (cycles/s; target >= 500)",
        ),
        BenchCase(
            "loop_button.cycle_irregular",
            _cycle("button_irregular"),
            unit="per_s",
            baseline="loop_button.perceive",
            warmup=10,
            repeats=200,
            note="planner.step, button_irregular press, default faults (cycles/s)",
        ),
        BenchCase(
            "loop_button.perceive",
            _perceive,
            unit="us",
            warmup=10,
            repeats=200,
            note="perception of one compensated frame (floor of the cycle)",
        ),
    ]
