"""One seeded closed-loop knob turn (:mod:`tactile_grasp.tasks.knob`).

The world (:class:`~tactile_grasp.sim.knob_world.KnobWorld`) holds the knob's truth;
the :class:`~tactile_grasp.tasks.knob.KnobPlanner` sees only the frames. The phases
and the success criterion are described in :mod:`tactile_grasp.tasks.knob`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._checks import as_finite_float, check_int, check_seed
from ..exceptions import InputError
from ..objects import EccentricKnob
from ..sensor.simulator import IndentationLimitError
from ..tasks.knob import (
    KnobPlanner,
    KnobTask,
    _rotate_about,
    must_regrasp,
    regrasp_pose,
    regrasp_room,
    turn_target,
    unload_angle,
    unload_direction,
    unloaded,
    wrist_yaw_range,
)
from .knob_world import HOME_Q, KnobWorld
from .knob_world import PADS as WPADS
from .trial import TrialResult

__all__ = ["run_trial"]

#: Unloading steps before a re-grasp lets go however loaded the pads are.
MAX_UNLOAD_STEPS = 20


def run_trial(
    object_name: str = "knob_eccentric",
    seed: int = 0,
    faults: str = "none",
    recorder: Any = None,
    *,
    knob: Any = None,
    target: float | None = None,
    grip_max: float = 15.0,
    step_angle: float = math.radians(4.0),
    max_steps: int | None = None,
    lose_contact_at_step: int | None = None,
    use_axis_estimate: bool = True,
):
    """One seeded knob-turn trial (module doc) -> :class:`~tactile_grasp.sim.trial.TrialResult`.

    Args:
        object_name: ``"knob_eccentric"``.
        seed: trial seed (axis position, knob angle, target, approach error, sensors).
        faults: sensor fault preset.
        recorder: optional viewer recorder.
        knob: knob model of the world (default: the catalogue knob); the planner
            assumes the same R, τ_d, τ_f.
        target: rotation to achieve [rad] (default: seeded, ±U(20°, 120°)), at most
            one turn. A turn the wrist's yaw range (±π) cannot make in one grasp is
            made in several: before the wrist comes within
            :func:`~tactile_grasp.tasks.knob.regrasp_room` of the limit ahead, the
            hand unloads the pads, lets go, turns back and grasps again (each counted
            in ``regrasps``, the grasp's yaw chosen to leave the most range), and the
            axis estimate and the angle carry over.
            Success is judged while the hand holds the knob (the issue's criterion);
            ``metrics["released_angle_error_rad"]`` is the error after the hand lets
            go, when the detents pull the knob into the friction band of the nearest
            one (off a detent, up to half the detent pitch); ``released_knob_angle_rad``
            the knob's angle then.
        grip_max: largest normal force per pad [N]. A grip that would indent a pad
            past the simulator's limit
            (:class:`~tactile_grasp.sensor.simulator.IndentationLimitError`) ends the
            trial as a failure (``"pressed too deep: ..."``), not the run.
        step_angle: largest turning increment [rad].
        max_steps: cycle budget (a trial that exceeds it fails with a clear reason);
            default ``max(150, 2 ceil(|target| / step_angle) + 40 + (ceil(|target| / π) + 1)
            (MAX_UNLOAD_STEPS + 1))``.
        lose_contact_at_step: fault injection for tests: the fingers lose the knob at
            this cycle (it must be reported as a drop).
        use_axis_estimate: False ignores the axis estimate (an ablation that shows
            why it matters): no re-placement, the hand turns about the measured cap
            centre, no common-mode correction.
    """

    if object_name != "knob_eccentric":
        from ..exceptions import UnknownNameError

        raise UnknownNameError("object_name", object_name, ["knob_eccentric"])
    seed = check_seed("seed", seed)
    if max_steps is not None:
        max_steps = check_int("max_steps", max_steps, 1)
    if lose_contact_at_step is not None:
        # the loop's steps count from 1: a 0 or a fraction injected nothing, silently
        lose_contact_at_step = check_int("lose_contact_at_step", lose_contact_at_step, 1)
    knob = EccentricKnob() if knob is None else knob
    rng = np.random.default_rng(np.random.SeedSequence([seed, 81]))
    axis = rng.uniform(-5e-3, 5e-3, 2)
    pitch = knob.detent_pitch
    band = math.asin(min(knob.friction_torque / max(knob.detent_torque, 1e-12), 1.0))
    band /= knob.detents_per_rev
    angle0 = pitch * int(rng.integers(0, knob.detents_per_rev)) + rng.uniform(-0.9, 0.9) * band
    if target is None:
        target = float(rng.choice([-1.0, 1.0]) * math.radians(rng.uniform(20.0, 120.0)))
    target = as_finite_float("target", target)
    # the task checks the target (at most one turn) and the step before the budget
    task = KnobTask(object_name, target, knob=knob, grip_max=grip_max, step_angle=step_angle)
    if max_steps is None:
        # the turn's steps twice over, the probe's, and each re-grasp's unloading
        n_grasps = math.ceil(abs(target) / math.pi) + 1
        max_steps = max(
            150, 2 * math.ceil(abs(target) / step_angle) + 40 + n_grasps * (MAX_UNLOAD_STEPS + 1)
        )
    approach_err = rng.uniform(-1.5e-3, 1.5e-3, 2)
    world = KnobWorld(knob, axis, angle0, faults=faults, seed=int(rng.integers(2**31)))
    crosstalk = world.sensors[WPADS[0]].faults.crosstalk
    planner = KnobPlanner(task, dict(world.calibrations), crosstalk=crosstalk)
    est_c0 = world.cap_centre + approach_err  # "vision": the cap position, ±1.5 mm
    if recorder is not None:
        recorder.start_trial("knob", object_name, world.hand, world.obj)

    steps = 0
    yaw_range = wrist_yaw_range(world.hand)
    turned_at_grasp = 0.0  # the estimated angle at the last re-grasp
    # a grasp that cannot finish the turn lets go this far before the wrist's limit
    room = regrasp_room(knob)
    slips_detected = 0
    regrasps = 0
    drops = 0
    reason = ""
    log: dict[str, list] = {
        "t": [],
        "turned_est": [],
        "turned_true": [],
        "grip": [],
        "axis_err": [],
    }

    def record(obs, est, given=True):
        # given=False: a step the viewer shows but the planner is not given (the
        # re-grasp's open hand; readings={} keeps it out of --record-frames)
        if recorder is None:
            return
        a_true = np.array([world.axis_in_hand[0], world.axis_in_hand[1], 0.105])
        frames = {p: f for p, f in obs.frames.items() if f is not None}
        recorder.record(
            obs.t,
            q=obs.q,
            transform_object_to_hand=world.transform_object_to_hand(),
            frames=frames,
            contact_forces=world.contact_forces_in_hand(),
            cog_true_in_hand=a_true,
            cog_est_in_hand=None if est is None else est.axis_in_hand,
            **({} if given else {"readings": {}}),
        )

    est = None
    status = "abort"
    theta_true0 = world.angle
    try:
        # tare: unloaded frames before the grasp
        q = HOME_Q.copy()
        q[:2] = est_c0
        obs = world.move(q)
        record(obs, None)  # the tare's frames are frames the planner is given too
        tare_frames = [obs.frames]
        for _ in range(3):
            obs = world.move(q)
            record(obs, None)
            tare_frames.append(obs.frames)
        planner.set_tare(tare_frames)
        planner.set_grip(8.0)
        obs = world.close(q, planner.grip)
        theta_true0 = world.angle

        def cycle(obs):
            nonlocal steps, drops, reason, slips_detected
            steps += 1
            est, sol, req = planner.cycle(obs.frames, obs.q, obs.t)
            record(obs, est)
            if est is None:
                return None, sol, req
            log["t"].append(obs.t)
            log["turned_est"].append(est.turned)
            log["turned_true"].append(world.angle - theta_true0)
            log["grip"].append(planner.grip)
            log["axis_err"].append(float(np.linalg.norm(est.axis_in_hand[:2] - world.axis_in_hand)))
            return est, sol, req

        def grip_from(req):
            if not math.isfinite(req):
                return None
            g = min(task.grip_max, max(task.grip_min, planner.safety_factor * req))
            return round(g / 0.5) * 0.5

        est, sol, req = cycle(obs)
        for _ in range(5):  # dropped frames: hold and read again
            if est is not None or not planner.stale:
                break
            est, sol, req = cycle(world.move(world.q))
        status = "probe"
        if est is None:
            status, reason = "abort", "no contact with the knob after closing"
        elif not math.isfinite(req):
            status = "abort"
            reason = (
                f"infeasible: holding the detent torque {task.max_torque:.3f} N m needs more "
                f"than {task.grip_max:.1f} N per pad at mu = {task.mu:.2f} "
                f"({getattr(sol, 'reason', '')})"
            )
        probe_step = math.copysign(math.radians(2.0), target)
        probe_left = 3
        turn_dir = probe_step  # the direction the knob last turned
        unload_dir = turn_dir  # the direction the pads unload it (set as they start)
        unload_steps = 0
        while status not in ("done", "abort"):
            if steps >= max_steps:
                status, reason = "abort", f"step limit {max_steps} reached"
                break
            if lose_contact_at_step is not None and steps == lose_contact_at_step:
                world.open()
            g = grip_from(req)
            if g is not None and status in ("turn", "probe"):
                planner.set_grip(max(g, planner.grip) if status == "probe" else g)
            if status == "probe":
                qt = _rotate_about(world.q, est.cap_centre_in_hand, probe_step)
                probe_left -= 1
                obs = world.move(qt, planner.grip)
                if probe_left == 0:
                    status = "unload"
            elif status == "unload":
                # turn until the pads carry next to no torque about the axis
                # the pads (k_rot) and the detent (tau_d n) act in series while the knob
                # follows the fingers back
                # (a knob that rolls back off a detent's crest with the fingers takes a
                # dozen steps; let go loaded, it turns on unseen: 0.8 deg after 8 steps)
                # (to a small torque the way the knob last turned: a braking one lets a
                # knob past a detent's crest fall into the next detent once let go)
                # (the way the knob last moved: back where the pads unload it by
                # turning back, unload_direction)
                law = planner.law(planner.grip)
                if unload_steps == 0:
                    unload_dir = unload_direction(est.pad_torque, turn_dir)
                dth = unload_angle(est.pad_torque, law, planner.radius, task.knob, unload_dir)
                unload_steps += 1
                if unloaded(est.pad_torque, unload_dir) or unload_steps > MAX_UNLOAD_STEPS:
                    status = "regrasp"
                    continue
                obs = world.move(_rotate_about(world.q, est.axis_in_hand[:2], dth), planner.grip)
            elif status == "regrasp" and not use_axis_estimate:
                status = "turn"  # ablation: keep the first grasp
                continue
            elif status == "regrasp":
                # the viewer shows the open hand going round (without these steps the
                # animation turned the closed hand half a turn about the knob)
                record(world.open(), est, given=False)
                planner.estimator.release()
                qn = regrasp_pose(world.q, est, target - est.turned, yaw_range)
                record(world.move(qn), est, given=False)
                obs = world.close(qn, planner.grip)
                regrasps += 1
                turned_at_grasp = est.turned
                status = "turn"
            elif status == "turn":
                remaining = target - est.turned
                if abs(remaining) <= math.radians(0.05):
                    status = "done"
                    break
                dth = math.copysign(min(abs(remaining), step_angle), remaining)
                turn_dir = dth
                if use_axis_estimate:
                    qt = turn_target(world.q, est, dth)
                else:
                    qt = _rotate_about(world.q, est.cap_centre_in_hand, dth)
                if must_regrasp(qt[3], remaining, dth, yaw_range, room):
                    # the rest of the turn leaves the wrist's range: unload (which may
                    # turn the pads on by up to half a detent, where the detent pulls
                    # the knob on), let go, grasp again further back; the estimate
                    # carries over
                    if not use_axis_estimate:
                        status = "abort"
                        reason = (
                            f"wrist out of its range at yaw {qt[3]:.3f} rad (the ablation "
                            "keeps its first grasp)"
                        )
                        break
                    if abs(est.turned - turned_at_grasp) < 0.5 * step_angle:
                        status = "abort"
                        reason = (
                            f"wrist out of its range at yaw {qt[3]:.3f} rad right after a re-grasp"
                        )
                        break
                    status, unload_steps = "unload", 0
                    continue
                obs = world.move(qt, planner.grip)
            est, sol, req = cycle(obs)
            for _ in range(5):  # a dropped frame: hold still and read again
                if est is not None or not planner.stale:
                    break
                est, sol, req = cycle(world.move(world.q))
            if est is None:
                drops += 1
                status, reason = "abort", "contact lost: the knob left the fingers (drop)"
                break
            law = planner.law(planner.grip)
            near = max(abs(planner._last[p].shear_y) for p in WPADS) > 0.9 * law.f[-1]
            if near:
                slips_detected += 1
            if status == "turn" and not math.isfinite(req):
                status = "abort"
                reason = f"infeasible: no grip up to {task.grip_max:.1f} N holds the detent torque"
    except IndentationLimitError as exc:
        # a grip that would indent a pad past the simulator's limit (3 elastomer
        # thicknesses): no frame exists there; the trial fails, the run goes on
        status, reason = "abort", exc.reason
    except InputError as exc:
        # a turn whose wrist target leaves the yaw range (the axis' offset adds to the
        # target's yaw), or a frame the reading checks refuse (a false alarm on a very
        # noisy sensor): the trial fails, the run goes on; any other bad input raises
        arg = str(exc.argument)
        if arg.startswith("q_target["):
            status, reason = "abort", f"wrist out of its range: {exc}"
        elif arg.startswith("frames["):
            status, reason = "abort", f"frame refused by the planner: {exc}"
        else:
            raise

    final_err = world.angle - theta_true0 - target
    true_slips = world.slips
    turned_true = world.angle - theta_true0  # held
    sim_time = world.t
    released_err = released_angle = float("nan")
    if status == "done":
        # the hand lets go: the detents pull the knob into the friction band of the
        # nearest one (the success criterion is the issue's, judged while held; the
        # other figures are of the held knob too)
        world.open()
        released_err = world.angle - theta_true0 - target
        released_angle = world.angle
    success = status == "done" and abs(final_err) <= task.tolerance and true_slips == 0
    if not reason:
        if true_slips:
            reason = f"slip: {true_slips} gross-slip events"
        elif abs(final_err) > task.tolerance:
            reason = f"angle error {math.degrees(final_err):.2f} deg > {math.degrees(task.tolerance):.1f} deg"
    if success:
        reason = ""
    a_est = None if est is None else est.axis_in_hand[:2]
    metrics = {
        "target_rad": target,
        "final_angle_error_rad": float(final_err),
        "final_angle_error_deg": math.degrees(final_err),
        "released_angle_error_rad": float(released_err),
        "released_knob_angle_rad": float(released_angle),
        "turned_true_rad": float(turned_true),
        "turned_est_rad": float(np.nan if est is None else est.turned),
        "axis_error_m": float("nan")
        if a_est is None
        else float(np.linalg.norm(a_est - world.axis_in_hand)),
        "eccentricity_m": knob.eccentricity,
        "true_slips": int(true_slips),
        "status": status,
        "loop_cycle_s": list(planner.cycle_times),
    }
    result = TrialResult(
        task="knob",
        object_name=object_name,
        seed=int(seed),
        faults=faults,
        success=bool(success),
        failure_reason=reason,
        regrasps=regrasps,
        peak_force=float(world.peak_force),
        slips=int(slips_detected),
        drops=int(drops),
        steps=int(steps),
        sim_time=float(sim_time),
        metrics=metrics,
        history=log,
    )
    if recorder is not None:
        recorder.end_trial(result)
    return result
