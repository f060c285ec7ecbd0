"""One seeded closed-loop button press (:mod:`tactile_grasp.tasks.button`).

The world (:class:`~tactile_grasp.sim.button_world.ButtonWorld`) holds the panel's
truth; the :class:`~tactile_grasp.planning.GraspPlanner` with a
:class:`~tactile_grasp.tasks.button.ButtonTask` sees only the frames. The phases and
the success criterion are described in :mod:`tactile_grasp.tasks.button`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._checks import check_int, check_name
from ..exceptions import InputError
from ..hand import Hand
from ..planning.planner import GraspPlanner
from ..sensor.simulator import IndentationLimitError
from ..tasks.button import TARE_FRAMES
from .button_world import ButtonWorld, ButtonWorldConfig, PadTiltError
from .trial import TASKS, TrialResult, check_options

__all__ = ["run_trial"]

_HANDS: dict[str, Any] = {}


def _hand(name: str):
    if name not in _HANDS:
        _HANDS[name] = Hand.load(name)
    return _HANDS[name]


def run_trial(object_name: str, seed: int, faults: str = "none", recorder: Any = None, **options):
    """One seeded closed-loop button press (see the module doc).

    Args:
        object_name: the target button.
        seed: trial seed.
        faults: ``"none"``, ``"default"`` or ``"harsh"``.
        recorder: optional viewer recorder (``start_trial``/``record``/``end_trial``).
        **options: passed to :class:`ButtonTask` (``press_margin``, ...); a
            ``config`` key goes to the world (:class:`~tactile_grasp.sim.button_world.ButtonWorldConfig`),
            ``max_steps`` bounds the loop (default 300), ``panel`` replaces the default
            :class:`~tactile_grasp.objects.ButtonPanel` (world and map).

    Returns:
        :class:`~tactile_grasp.sim.trial.TrialResult` (metrics: ``loop_cycle_s``,
        ``triggered``, ``target_max_force_N``, ``neighbour_max_force_N``,
        ``initial_offset_mm``, ``final_offset_mm``, ``trigger_cue``, ``max_joint_torque_Nm``,
        ``too_deep_indentation_mm``, ...). A command that would press the pad past the
        simulator's indentation limit (:class:`~tactile_grasp.sensor.simulator.IndentationLimitError`)
        ends the trial as a failure (``"pressed too deep: ..."``), not the run; so does
        one the hand reaches only with the pad bent away from the panel
        (:class:`~tactile_grasp.sim.button_world.PadTiltError`: ``"out of reach: ..."``,
        metric ``out_of_reach_tilt_deg``).
    """
    from ..tasks.button import ButtonTask

    # ButtonWorld.task passes the first 7 (the target, hand, pad, panel, its nominal
    # pose, the press normal, the start)
    check_options(
        "options", options, ButtonTask.__init__, also=("config", "max_steps", "panel"), supplied=7
    )
    config = options.pop("config", None) or ButtonWorldConfig()
    max_steps = check_int("max_steps", options.pop("max_steps", 300), 1)
    options.setdefault("crown_radius", config.crown_radius)
    panel = options.pop("panel", None)
    # named as the caller typed it (the world calls it its ``target``)
    check_name("object_name", object_name, TASKS["button"])
    if panel is not None:
        check_name("object_name", object_name, panel.names)
    world = ButtonWorld(
        object_name, seed, faults, config=config, panel=panel, hand=_hand(config.hand)
    )
    task = world.task(**options)
    cal = None
    obs = world.settle()
    if world.calibration is not None:
        # tare at no load before touching (the average of a few frames at the hover
        # pose): removes the offset drift since calibration
        tare = [world.settle().frame for _ in range(TARE_FRAMES)]
        tare = [f for f in tare if f is not None]
        if tare:
            mean = np.mean([f.forces for f in tare], axis=0)
            cal = {world.pad_name: world.calibration.retare(tare[-1].with_forces(mean))}
        else:
            cal = {world.pad_name: world.calibration}
    planner = GraspPlanner(
        world.hand,
        task,
        estimator=task.estimator,
        calibrations=cal,
        use_detector=False,
        perceive_edges=False,
        # told the sensor's crosstalk, as the tool's and the knob's planners are (a
        # datasheet value): the compensated frames keep it (calibrate fits it apart)
        crosstalk=0.0 if world.sensor is None else float(world.sensor.faults.crosstalk),
    )
    if recorder is not None:
        recorder.start_trial("button", object_name, world.hand, world.viewer_object())
    cycles: list[float] = []
    actions: dict[str, int] = {}
    reason = ""
    final = "timeout"
    hist: dict[str, list] = {"t": [], "depth_mm": [], "target_force_N": [], "action": []}
    steps = 0
    tau_max = 0.0
    too_deep: IndentationLimitError | None = None
    out_of_reach: PadTiltError | None = None
    refused: InputError | None = None
    while steps < max_steps:
        steps += 1
        try:
            ps = planner.step({world.pad_name: obs.frame}, obs.q, obs.t)
        except InputError as exc:
            # a frame the planner's reading checks refuse (a false alarm of the sign
            # test on a very noisy sensor): the trial fails with it, the run goes on;
            # any other bad input is the caller's and raises
            if not str(exc.argument).startswith("frames["):
                raise
            refused = exc
            final = "refused"
            break
        cycles.append(max(ps.timings["cycle"] - task.estimator.fit_time, 0.0))
        actions[ps.action] = actions.get(ps.action, 0) + 1
        est = ps.estimate
        hist["t"].append(obs.t)
        hist["depth_mm"].append(obs.depth * 1e3)
        hist["target_force_N"].append(float(getattr(est, "target_force", 0.0)))
        hist["action"].append(ps.action)
        if recorder is not None:
            _record(recorder, world, obs, est)
        target = None
        if ps.targets is not None and world.pad_name in ps.targets.pad_targets:
            target = np.asarray(ps.targets.pad_targets[world.pad_name], float)
        try:
            if ps.action in ("release", "abort"):
                reason = ps.reason
                final = ps.action
                obs = world.move_pad(target if target is not None else task.lateral, lateral=False)
                break
            obs = world.move_pad(target) if target is not None else world.settle()
        except IndentationLimitError as exc:
            # the command would indent the pad past the simulator's limit (3 elastomer
            # thicknesses): there is no frame to give, the press has failed; the trial
            # ends here and the run goes on
            too_deep = exc
            final = "too deep"
            break
        except PadTiltError as exc:
            # a position outside the finger's workspace: the world does not simulate a
            # pad bent that far from the panel; the press has failed, the run goes on
            out_of_reach = exc
            final = "out of reach"
            break
        tau_max = max(tau_max, float(np.max(np.abs(obs.joint_torques))))
    # outcome from the world's truth
    trig = world.triggered
    damaged = world.damaged
    neighbours = [n for n in trig if n != object_name]
    success = object_name in trig and not neighbours and not damaged and final == "release"
    if success:
        why = ""
    elif refused is not None:
        why = f"frame refused by the planner: {refused}"
    elif too_deep is not None or out_of_reach is not None:
        facts = [f"{', '.join(damaged)} damaged"] if damaged else []
        facts += [f"{', '.join(neighbours)} triggered"] if neighbours else []
        why = "; ".join([(too_deep or out_of_reach).reason, *facts])
    elif damaged:
        why = f"damage force on {', '.join(damaged)}"
    elif neighbours:
        why = f"neighbour {', '.join(neighbours)} triggered"
    elif final == "abort":
        # the planner's reason is its belief; the world's truth beside it (a harsh
        # sensor's trial triggered the target, then aborted on "no contact")
        why = f"aborted: {reason}" + ("; the target had triggered" if object_name in trig else "")
    elif final == "timeout":
        why = f"no decision within {max_steps} steps" + (
            "; the target had triggered" if object_name in trig else ""
        )
    else:
        why = f"released without trigger ({reason})"
    true_centre = world.true_cap_centre_in_hand()
    n = world.press_normal_in_hand

    def lateral_err(p):
        d = np.asarray(p, float) - true_centre
        return float(np.linalg.norm(d - (d @ n) * n))

    ti = world.target_index
    others = [i for i in range(len(world.panel.buttons)) if i != ti]
    metrics = {
        "loop_cycle_s": cycles,
        "triggered": list(trig),
        "damaged": list(damaged),
        "target_max_force_N": float(world.max_force[ti]),
        "neighbour_max_force_N": float(max(world.max_force[others])) if others else 0.0,
        "press_force_N": task.press_force,
        "required_pressure_Pa": task.required_pressure,
        "cap_area_m2": task.cap_area,
        "initial_offset_mm": lateral_err(world.pad_pose(world.hover_q).position) * 1e3,
        "final_offset_mm": lateral_err(task.lateral) * 1e3,
        "locate_rounds": task.locate_rounds,
        "neighbour_shifts": task.shifts,
        "trigger_cue": task.trigger_cue,
        "actions": actions,
        "elastic_solves": world.solves,
        "max_joint_torque_Nm": tau_max,
        "too_deep_indentation_mm": math.nan if too_deep is None else too_deep.indentation * 1e3,
        "out_of_reach_tilt_deg": (
            math.nan if out_of_reach is None else math.degrees(out_of_reach.tilt)
        ),
    }
    result = TrialResult(
        task="button",
        object_name=object_name,
        seed=int(seed),
        faults=faults,
        success=bool(success),
        failure_reason=why,
        regrasps=task.locate_rounds - 1 + task.shifts if task.locate_rounds else task.shifts,
        peak_force=float(world.peak_force),
        steps=steps,
        sim_time=float(world.t),
        metrics=metrics,
        history=hist,
    )
    if recorder is not None:
        recorder.end_trial(result)
    return result


def _record(recorder, world, obs, est) -> None:
    pose = world.pad_pose(obs.q)
    T_obj_hand = world.transform_panel_to_hand
    frames = {world.pad_name: obs.frame if obs.frame is not None else obs.ideal_frame}
    recorder.record(
        obs.t,
        q=obs.q,
        transform_object_to_hand=T_obj_hand,
        frames=frames,
        contact_forces={world.pad_name: obs.contact_force_in_hand},  # pad on the panel
        cog_true_in_hand=world.true_cap_centre_in_hand(),
        cog_est_in_hand=getattr(est, "cog_in_hand", None),
        readings={world.pad_name: obs.frame},  # what the planner got: None when dropped
    )
    del pose
