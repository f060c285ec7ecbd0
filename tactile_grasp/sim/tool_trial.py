"""One seeded closed-loop tool pick-up trial (:mod:`tactile_grasp.tasks.tool`).

The world (:class:`~tactile_grasp.sim.world.PinchWorld`) holds the truth; the
:class:`~tactile_grasp.planning.GraspPlanner` with a
:class:`~tactile_grasp.tasks.tool.ToolTask` sees only the frames. The phases and the
success criterion are described in :mod:`tactile_grasp.tasks.tool`.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from .._checks import check_int, check_name, check_seed
from ..exceptions import InputError
from ..planning import GraspPlanner
from ..sensor.simulator import IndentationLimitError
from ..tasks.tool import TOOL_OBJECTS, ToolTask
from .trial import FAULT_PRESETS, TrialResult, check_options
from .world import PinchWorld

__all__ = ["run_trial", "trial_setup"]

_HAND = None


def _hand():
    global _HAND
    if _HAND is None:
        from ..hand import Hand

        _HAND = Hand.load("pinch_gripper")
    return _HAND


# ============================================================================ trial


def trial_setup(object_name: str, seed: int) -> dict:
    """The seeded initial grasp of a trial: offset [m] and tilt [rad].

    The offset magnitude is uniform in 10-40 mm, on a side of the COG where the pad
    (half-width 8 mm) still lies on the handle; the tilt is uniform in ±20°.
    """
    from ..objects import get_object

    obj = get_object(object_name)
    lo, hi = obj.contact_surfaces[0].sweep_range
    rng = np.random.default_rng(np.random.SeedSequence([check_seed("seed", seed), 81]))
    mag = float(rng.uniform(0.010, 0.040))
    margin = 0.008
    sides = [s for s in (1.0, -1.0) if lo + margin <= s * mag <= hi - margin]
    if not sides:  # pragma: no cover - every catalogue tool has a long side
        sides = [-1.0 if abs(lo) > abs(hi) else 1.0]
        mag = min(mag, max(abs(lo), abs(hi)) - margin)
    side = sides[int(rng.integers(len(sides)))]
    tilt = float(rng.uniform(-np.deg2rad(20.0), np.deg2rad(20.0)))
    push_dir = float(rng.uniform(0.0, 2.0 * np.pi))
    push = float(rng.uniform(0.5, 1.0))
    return {"offset": side * mag, "tilt": tilt, "push_angle": push_dir, "push": push}


def run_trial(
    object_name: str,
    seed: int,
    faults: str = "none",
    recorder: Any = None,
    *,
    mass_scale: float = 1.0,
    mu_scale: float = 1.0,
    known_mass_scale: float | None = None,
    max_steps: int = 400,
    estimate_steps: int = 80,
    disturbance: bool = True,
    planner_options: dict | None = None,
):
    """One seeded closed-loop tool pick-up trial (module docstring).

    Args:
        object_name: ``screwdriver``, ``hex_key`` or ``star_key``.
        seed: trial seed (initial grasp, sensor faults, frame drops, execution error,
            push).
        faults: sensor fault preset ``none``, ``default`` or ``harsh``.
        recorder: optional viewer/recorder (:mod:`tactile_grasp.viz.recorder`).
        mass_scale: true mass over the catalogue mass [-].
        mu_scale: true friction over the catalogue friction [-].
        known_mass_scale: the mass the robot is told, over the catalogue mass
            (default ``mass_scale``: the robot knows which tool it picks up).
        max_steps: cycle budget; the trial fails with ``"timeout"`` beyond it.
        estimate_steps: most cycles spent estimating per grasp.
        disturbance: run the push test at the end.
        planner_options: extra keyword arguments of :class:`GraspPlanner`.

    Returns:
        :class:`~tactile_grasp.sim.trial.TrialResult`. ``metrics``: ``loop_cycle_s``
        (wall time of every planner cycle without re-plan or detection [s]),
        ``loop_cycle_cpu_s`` (its thread CPU time [s]), ``initial_offset_m`` (grasp
        point − COG along the tool axis, :meth:`PinchWorld.place`'s ``offset`` [m]),
        ``initial_tilt_rad``, ``push_N``, ``final_offset_est_m`` / ``_std_m`` (the
        planner's estimate at the trial's end: with ``disturbance``, after the push
        test's 5 cycles of the push and 5 quiet ones, all of them given to the
        estimator; it fuses a push frame only where its load passes the estimator's
        load-deviation test: of 20 trials each, seed 1, default faults, none of the
        keys' push frames and 38 of the screwdriver's 100 (9 trials), whose 1.4 N
        weight is closer to the 0.5-1 N push), ``mass_est_kg`` / ``mass_true_kg``, ``pivots`` and ``slides`` (world events),
        ``final_grip_N``, ``regrasp_log`` (``offset_true``: the COG − grasp centre after
        each re-grasp, :meth:`PinchWorld.cog_offset`, the opposite sign of
        ``initial_offset_m``; the estimate that triggered it, the method),
        ``detector_failures`` (detector calls that raised), ``options`` (the keyword
        arguments above, to rerun the trial), ``named_object`` (the planner's
        detector's name for the tool at the end, None
        without one) and ``name_source`` (``"lifted"`` or ``"contact"``: the frames
        that named it). ``history``: per cycle ``t``, ``phase``, ``action``, ``reason``, ``grip``, the two normal forces, the true
        and estimated offsets, the estimate's standard error and the re-grasp count.
        A grip that would indent a pad past the simulator's limit
        (:class:`~tactile_grasp.sensor.simulator.IndentationLimitError`) ends the trial
        as a failure (``"pressed too deep: ..."``), not the run.
    """
    check_name("object_name", object_name, TOOL_OBJECTS)
    check_name("faults", faults, FAULT_PRESETS)
    seed = check_seed("seed", seed)
    max_steps = check_int("max_steps", max_steps, 1)
    estimate_steps = check_int("estimate_steps", estimate_steps, 1)
    hand = _hand()
    setup = trial_setup(object_name, seed)
    world = PinchWorld(
        hand, object_name, faults=faults, seed=seed, mass_scale=mass_scale, mu_scale=mu_scale
    )
    world.place(setup["offset"], setup["tilt"])
    calibrations = world.calibrate(seed) if faults != "none" else None
    kms = mass_scale if known_mass_scale is None else known_mass_scale
    task = ToolTask(object_name, mass=world.catalogue_object.mass * float(kms))
    check_options("planner_options", planner_options or {}, GraspPlanner.__init__, supplied=2)
    # the planner is told the sensors' crosstalk, as the knob's is (a datasheet value)
    options = {"perceive_edges": False, "crosstalk": world.crosstalk}
    options.update(planner_options or {})
    planner = GraspPlanner(hand, task, calibrations=calibrations, **options)
    if recorder is not None:
        recorder.start_trial("tool", object_name, hand, world.object)

    hist: dict[str, list] = {
        k: []
        for k in (
            "t",
            "phase",
            "action",
            "reason",
            "grip",
            "normal_force_left",
            "normal_force_right",
            "offset_true",
            "offset_est",
            "offset_std",
            "regrasp",
        )
    }
    regrasp_log: list[dict] = [{"regrasp": 0, "offset_true": world.cog_offset()}]
    cycles: list[float] = []
    cycles_cpu: list[float] = []
    state = {"grip": task.grip_min, "peak": 0.0, "steps": 0, "slips": 0, "last": None}

    def cycle(phase: str, support=None, force=(0.0, 0.0, 0.0)):
        ws = world.step(state["grip"], support=support, disturbance_force=force)
        c0 = time.thread_time()
        st = planner.step(ws.frames, world.q, ws.t)
        cpu = time.thread_time() - c0
        state["steps"] += 1
        cycles.append(float(st.timings["cycle"]))
        if st.targets is None and not st.detections:  # no re-plan, no detector run
            cycles_cpu.append(cpu)
        if st.action not in ("abort",):
            state["grip"] = float(st.grip_force)
        if st.slipping:
            state["slips"] += 1
        nf = ws.normal_forces
        state["peak"] = max(state["peak"], *(float(v) for v in nf.values()))
        est = st.estimate
        hist["t"].append(ws.t)
        hist["phase"].append(phase)
        hist["action"].append(st.action)
        hist["reason"].append(st.reason)
        hist["grip"].append(world.grip)
        hist["normal_force_left"].append(float(nf.get(world.pads[0], 0.0)))
        hist["normal_force_right"].append(float(nf.get(world.pads[1], 0.0)))
        hist["offset_true"].append(ws.cog_offset)
        hist["offset_est"].append(float(est.cog_offset))
        hist["offset_std"].append(float(est.cog_offset_std))
        hist["regrasp"].append(planner.regrasps)
        if recorder is not None:
            recorder.record(
                ws.t,
                q=world.q.copy(),
                transform_object_to_hand=world.transform_object_to_hand.copy(),
                frames={p: f for p, f in ws.frames.items() if f is not None},
                contact_forces=ws.contact_forces,
                cog_true_in_hand=ws.cog_in_hand,
                cog_est_in_hand=np.asarray(est.cog_in_hand) if est.n_frames else None,
            )
        state["last"] = st
        return ws, st

    failure = ""
    cut_short = ""  # the last grasp's estimate ran out of cycles unconverged
    drops = 0
    t_wall = time.perf_counter()

    def lost(ws, st) -> str:
        if ws.dropped or world.dropped:
            return "drop: the tool slid out of the grasp"
        if st.action == "abort":
            return f"abort: {st.reason}"
        return ""

    try:
        done = False
        while not done and not failure:
            # close and lift
            for support in (1.0, 1.0, 0.75, 0.5, 0.25, 0.0):
                ws, st = cycle("lift", support=support)
                failure = lost(ws, st)
                if failure:
                    break
            if failure:
                break
            planner.begin_estimate()
            regrasped = False
            cut_short = ""
            for k in range(estimate_steps):
                if state["steps"] >= max_steps:
                    failure = f"timeout after {state['steps']} cycles"
                    break
                ws, st = cycle("estimate")
                failure = lost(ws, st)
                if failure:
                    break
                if st.action == "regrasp" and st.targets is not None and st.targets.q is not None:
                    if not world.regrasp(st.targets.q)["closed"]:
                        # the fingers closed beside the tool: the targets left it
                        failure = (
                            f"re-grasp missed the tool: targets for a COG "
                            f"{st.estimate.cog_offset * 1e3:+.1f} mm along the axis put "
                            "the pads off it"
                        )
                        break
                    planner.regrasp_done()
                    state["grip"] = task.grip_min  # the fingers reopened and closed
                    regrasp_log.append(
                        {
                            "regrasp": planner.regrasps,
                            "offset_true": world.cog_offset(),
                            "offset_est_before": float(st.estimate.cog_offset),
                            "method": st.targets.method,
                        }
                    )
                    regrasped = True
                    break
                if st.estimate.converged and st.action == "hold":
                    break
                if k == estimate_steps - 1:
                    e = st.estimate
                    cut_short = (
                        f"COG estimate not converged within {estimate_steps} cycles "
                        f"({e.cog_offset * 1e3:+.2f} +- {e.cog_offset_std * 1e3:.2f} mm)"
                    )
            if failure:
                break
            if not regrasped:
                done = True
        # hold test: a push at the COG in the pads' plane, then quiet
        if not failure and disturbance:
            e = world.pinch_axis()
            g = world.gravity / np.linalg.norm(world.gravity)
            u = np.cross(e, g)
            ang = setup["push_angle"]
            direction = math.cos(ang) * g + math.sin(ang) * u
            push = setup["push"] * direction
            for k in range(10):
                ws, st = cycle("hold", force=push if k < 5 else (0.0, 0.0, 0.0))
                failure = lost(ws, st)
                if failure:
                    break
    except IndentationLimitError as exc:
        # the grip would indent a pad past the simulator's limit (3 elastomer
        # thicknesses): no frame exists there; the trial fails, the run goes on
        failure = exc.reason
    except InputError as exc:
        # a frame the planner's reading checks refuse (a false alarm of the sign test
        # on a very noisy sensor): the trial fails with it, the run goes on; any other
        # bad input is the caller's and raises
        if not str(exc.argument).startswith("frames["):
            raise
        failure = f"frame refused by the planner: {exc}"
    if world.dropped:
        drops = 1
    final_offset = abs(world.cog_offset())
    regrasps = planner.regrasps
    if not failure:
        if final_offset > 2e-3:
            failure = f"offset {final_offset * 1e3:.2f} mm > 2 mm after {regrasps} re-grasps"
            if cut_short:
                failure += f"; {cut_short}"
        elif regrasps > 3:
            failure = f"{regrasps} re-grasps > 3"
        elif state["peak"] > task.grip_max * (1.0 + 1e-6):
            failure = f"grip {state['peak']:.2f} N beyond the limit {task.grip_max:.1f} N"
    last = state["last"]
    est = last.estimate if last is not None else None
    metrics = {
        "loop_cycle_s": cycles,
        "loop_cycle_cpu_s": cycles_cpu,
        "initial_offset_m": setup["offset"],
        "initial_tilt_rad": setup["tilt"],
        "push_N": setup["push"] if disturbance else 0.0,
        "final_offset_est_m": float(est.cog_offset) if est is not None else math.nan,
        "final_offset_std_m": float(est.cog_offset_std) if est is not None else math.nan,
        "mass_est_kg": float(est.mass) if est is not None else math.nan,
        "mass_true_kg": world.mass,
        "pivots": world.pivots,
        "slides": world.slides,
        "final_grip_N": float(world.grip),
        "regrasp_log": regrasp_log,
        "wall_time_s": time.perf_counter() - t_wall,
        "detector": planner.detector() is not None,
        "detector_failures": planner.detector_failures,
        # what reruns this trial with run_trial (beside its object, seed and faults)
        "options": {
            "mass_scale": float(mass_scale),
            "mu_scale": float(mu_scale),
            "known_mass_scale": None if known_mass_scale is None else float(known_mass_scale),
            "max_steps": max_steps,
            "estimate_steps": estimate_steps,
            "disturbance": bool(disturbance),
            # objects (an estimator, calibrations) by their repr: the dict stays JSON
            "planner_options": {
                k: v if isinstance(v, (bool, int, float, str, type(None))) else repr(v)
                for k, v in (planner_options or {}).items()
            },
        },
        "named_object": planner.object_name,
        "name_source": planner.name_source,
    }
    result = TrialResult(
        task="tool",
        object_name=object_name,
        seed=seed,
        faults=faults,
        success=not failure,
        failure_reason=failure,
        final_cog_offset=final_offset,
        regrasps=regrasps,
        peak_force=float(state["peak"]),
        slips=int(state["slips"]),
        drops=drops,
        steps=int(state["steps"]),
        sim_time=float(world.t),
        metrics=metrics,
        history=hist,
    )
    if recorder is not None:
        recorder.end_trial(result)
    return result
