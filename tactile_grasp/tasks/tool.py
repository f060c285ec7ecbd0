"""Tool pick-up: pinch a tool off-centre, lift, estimate the COG, re-grasp toward it, hold.

Task (issue 8): for ``screwdriver``, ``hex_key`` and ``star_key``, grasp at a random
10-40 mm from the centre of gravity with the tool tilted within ±20° in the pads'
plane, lift and estimate, re-grasp toward the COG until the grasp is within ~1 mm of
the *estimated* COG, then hold against gravity and a push. Success: final true offset
≤ 2 mm, no drop, grip within its limit, at most 3 re-grasps.

:class:`ToolTask` is the :class:`~tactile_grasp.tasks.base.Task`: its task wrench set
is the weight at the estimated COG plus a disturbance box (a push of up to
``disturbance_force`` [N] at the COG along the tool axis and along gravity, both
signs, and a torque of up to ``disturbance_torque`` [N m] about the pinch axis); its
graspable surface for the placement optimiser is the handle (a cylinder about the
estimated axis, through the grasp point, radius half the pinch width).

:func:`run_trial` runs one seeded closed-loop trial in the
:class:`~tactile_grasp.sim.world.PinchWorld` with the
:class:`~tactile_grasp.planning.GraspPlanner`. Phases: close (support carries the
tool) → lift (support 75/50/25/0 %) → estimate (until the planner re-grasps or holds
a converged estimate, ≤ ``estimate_steps`` cycles) → re-grasp (world: put down, move
with execution error, close) → ... → hold test (a push of 0.5-1 N at the COG in a
random direction in the pads' plane for 5 cycles, then 5 quiet cycles).

Assumptions: see :mod:`tactile_grasp.sim.world` (quasi-static pinch, Coulomb friction
with torsion) and :mod:`tactile_grasp.planning.planner` (lever-arm COG estimate). The
robot knows the tool's catalogue mass as a prior (scaled by ``known_mass_scale`` in
the infeasible-task test); the world's true mass and friction may differ
(``mass_scale``, ``mu_scale``).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from .._checks import check_name, check_nonnegative, check_positive
from ..exceptions import InputError
from .base import Task

__all__ = ["TOOL_OBJECTS", "ToolTask", "run_trial", "trial_setup"]

TOOL_OBJECTS = ("screwdriver", "hex_key", "star_key")

_HAND = None


def _hand():
    global _HAND
    if _HAND is None:
        from ..hand import Hand

        _HAND = Hand.load("pinch_gripper")
    return _HAND


class ToolTask(Task):
    """Pick up and hold a tool in a two-pad pinch (module docstring).

    Args:
        object_name: ``screwdriver``, ``hex_key`` or ``star_key``.
        disturbance_force: largest push the hold must resist, at the COG [N] (>= 0).
        disturbance_torque: largest torque about the pinch axis it must resist [N m].
        grip_min: smallest normal force per pad [N].
        grip_max: largest normal force per pad (the grip limit of the success
            criterion) [N].
        mass: the tool's mass known to the robot [kg] (default: catalogue).
        mu: friction guess (default: catalogue).
        cog_uncertainty: largest COG offset the grasp must tolerate before it is
            estimated [m] (the spec's 40 mm).
    """

    name = "tool"

    def __init__(
        self,
        object_name: str,
        *,
        disturbance_force: float = 1.0,
        disturbance_torque: float = 0.0,
        grip_min: float = 1.0,
        grip_max: float = 15.0,
        mass: float | None = None,
        mu: float | None = None,
        cog_uncertainty: float = 0.04,
    ) -> None:
        check_name("object_name", object_name, TOOL_OBJECTS)
        super().__init__(object_name, mu=mu, mass=mass, grip_min=grip_min, grip_max=grip_max)
        self.disturbance_force = check_nonnegative("disturbance_force", disturbance_force, "N")
        self.disturbance_torque = check_nonnegative("disturbance_torque", disturbance_torque, "N m")
        self.cog_uncertainty = check_positive("cog_uncertainty", cog_uncertainty, "m")
        surf = self.object.contact_surfaces[0]
        lo, hi = surf.sweep_range
        #: half-length of the handle usable on either side of the COG [m] (the sign of
        #: the estimated axis is arbitrary, so the range is taken symmetric)
        self.handle_half_length = float(min(abs(lo), abs(hi)))

    def task_wrench_set(self, estimate: Any) -> np.ndarray:
        """Weight at the estimated COG plus the disturbance box, (k, 6) [N, N m].

        Rows: ``[m g; 0]``; once the estimate has converged also ``[m g ± F_d u; 0]``
        for ``u`` the tool axis and the gravity direction, and ``[m g; ± T_d e]`` about
        the pinch axis ``e``.
        """
        g = np.asarray(estimate.gravity_in_hand, float)
        w = float(estimate.mass) * g
        rows = [np.concatenate([w, np.zeros(3)])]
        axis = np.asarray(estimate.axis_in_hand, float)
        dirs = []
        if np.linalg.norm(axis) > 0.5:
            dirs.append(axis / np.linalg.norm(axis))
        dirs.append(g / np.linalg.norm(g))
        if not getattr(estimate, "converged", True):
            # while estimating, hold the weight only (with the planner's COG
            # uncertainty): a light tool's lever arm reads best at a moderate grip
            return np.array(rows)
        fd = self.disturbance_force
        if fd > 0:
            for u in dirs:
                for sgn in (1.0, -1.0):
                    rows.append(np.concatenate([w + sgn * fd * u, np.zeros(3)]))
        td = self.disturbance_torque
        e = np.asarray(estimate.pinch_axis_in_hand, float)
        if td > 0 and np.linalg.norm(e) > 0.5:
            for sgn in (1.0, -1.0):
                rows.append(np.concatenate([w, sgn * td * e]))
        return np.array(rows)

    def contacts_from_frames(self, perceptions, pad_poses, estimate):
        """Two antipodal soft contacts on the pinch line (see :class:`Task`).

        The two pads squeeze one rigid tool through opposite faces; their patch
        centroids are averaged into one point of the pinch line and the contacts sit
        on it, half the pinch width to either side (on a light key the sensor noise
        moves each centroid by ~1 mm at a low grip, which would otherwise read as a
        skewed, non-antipodal grasp). Normals: the pads' outward normals.
        """
        from .base import patch_contact

        names = [n for n, p in perceptions.items() if p is not None and p.contact is not None]
        if len(names) != 2:
            return super().contacts_from_frames(perceptions, pad_poses, estimate)
        cog = np.asarray(estimate.cog_in_hand, float)
        pts = []
        for name in names:
            c = perceptions[name].contact
            pose = pad_poses[name]
            pts.append(
                pose.position + pose.rotation @ np.array([c.centroid[0], c.centroid[1], 0.0])
            )
        mid = 0.5 * (pts[0] + pts[1])
        out = []
        for name, p in zip(names, pts):
            n = np.asarray(pad_poses[name].normal, float)
            half = abs(float((p - mid) @ n))
            area = perceptions[name].contact.area
            out.append(patch_contact(mid - half * n - cog, n, self.mu, area))
        return tuple(out)

    def grasp_surface(self, estimate: Any):
        """The handle for the placement optimiser, in an estimated object frame.

        Frame: origin at the grasp point, z along the estimated tool axis, x along the
        pinch axis. Returns ``(CylinderSurface, transform_object_to_hand (4, 4),
        cog_in_object (3,))`` [m].
        """
        from ..planning import CylinderSurface

        z = np.asarray(estimate.axis_in_hand, float)
        x = np.asarray(estimate.pinch_axis_in_hand, float)
        x = x - (x @ z) * z
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        t = np.eye(4)
        t[:3, :3] = np.column_stack([x, y, z])
        t[:3, 3] = np.asarray(estimate.grasp_point_in_hand, float)
        width = float(estimate.pinch_width)
        if not math.isfinite(width) or width <= 0:
            raise InputError("estimate.pinch_width", width, "a measured pinch width > 0 m")
        s = float(estimate.cog_offset)
        half = self.handle_half_length
        surface = CylinderSurface(0.5 * width, s - half, s + half)
        return surface, t, np.array([0.0, 0.0, s])


# ============================================================================ trial


def trial_setup(object_name: str, seed: int) -> dict:
    """The seeded initial grasp of a trial: offset [m] and tilt [rad].

    The offset magnitude is uniform in 10-40 mm, on a side of the COG where the pad
    (half-width 8 mm) still lies on the handle; the tilt is uniform in ±20°.
    """
    from ..objects import get_object

    obj = get_object(object_name)
    lo, hi = obj.contact_surfaces[0].sweep_range
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 81]))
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
        ``loop_cycle_cpu_s`` (its thread CPU time [s]), ``initial_offset_m``,
        ``initial_tilt_rad``, ``push_N``, ``final_offset_est_m`` / ``_std_m``,
        ``mass_est_kg`` / ``mass_true_kg``, ``pivots`` and ``slides`` (world events),
        ``final_grip_N``, ``regrasp_log`` (true offset after each re-grasp, the
        estimate that triggered it, the method). ``history``: per cycle ``t``,
        ``phase``, ``action``, ``reason``, ``grip``, the two normal forces, the true
        and estimated offsets, the estimate's standard error and the re-grasp count.
    """
    # the world and the runner live one floor up (sim); imported here, on demand
    from ..planning import GraspPlanner
    from ..sim.trial import FAULT_PRESETS, TrialResult
    from ..sim.world import PinchWorld

    check_name("object_name", object_name, TOOL_OBJECTS)
    check_name("faults", faults, FAULT_PRESETS)
    seed = int(seed)
    hand = _hand()
    setup = trial_setup(object_name, seed)
    world = PinchWorld(
        hand, object_name, faults=faults, seed=seed, mass_scale=mass_scale, mu_scale=mu_scale
    )
    world.place(setup["offset"], setup["tilt"])
    calibrations = world.calibrate(seed) if faults != "none" else None
    kms = mass_scale if known_mass_scale is None else known_mass_scale
    task = ToolTask(object_name, mass=world.catalogue_object.mass * float(kms))
    options = {"perceive_edges": False}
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
    drops = 0
    t_wall = time.perf_counter()

    def lost(ws, st) -> str:
        if ws.dropped or world.dropped:
            return "drop: the tool slid out of the grasp"
        if st.action == "abort":
            return f"abort: {st.reason}"
        return ""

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
        for _ in range(int(estimate_steps)):
            if state["steps"] >= max_steps:
                failure = f"timeout after {state['steps']} cycles"
                break
            ws, st = cycle("estimate")
            failure = lost(ws, st)
            if failure:
                break
            if st.action == "regrasp" and st.targets is not None and st.targets.q is not None:
                world.regrasp(st.targets.q)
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
    if world.dropped:
        drops = 1
    final_offset = abs(world.cog_offset())
    regrasps = planner.regrasps
    if not failure:
        if final_offset > 2e-3:
            failure = f"offset {final_offset * 1e3:.2f} mm > 2 mm after {regrasps} re-grasps"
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
