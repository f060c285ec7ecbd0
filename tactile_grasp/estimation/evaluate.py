"""Held-out evaluation of the pose estimate (``tactile-grasp eval pose``).

Scene of one sample (all random numbers from one seeded generator):

* a tool (screwdriver, hex key, star key) pinched between two opposed pads of the
  default 16 × 16 pad; pad 2's frame is pad 1's turned by π about pad y (its normal is
  opposite, the mirror view), both centred on the same point of the tool's axis;
* the tool's COG offset ``|s|`` uniform in [0, 40] mm with a random sign (a sign or a
  contact surface that cannot hold it — the pad would touch the key's short arm or
  miss the screwdriver's handle — is flipped, then resampled), the tilt to the
  horizontal uniform in ±30°, the pad's roll about its normal (the gravity direction
  in the pad plane) uniform over the circle, a lateral shift uniform in ±0.5 mm, a
  random contact surface of the tool and a random roll of the tool's own +x end
  (left/right); offsets are continuous (off the dataset's 2 mm grid);
* loads: each pad carries half the weight along the gravity direction and half of
  gravity's torque about its centre of pressure, ``M = ((p_cog - cop) × f)·ẑ``
  (computed from the ideal frame's centre of pressure); the grip force starts uniform
  in [4, 8] N and is raised ×1.4 until neither pad slips grossly or over more than
  half its contact area (a grip with a safety margin, as a planner would hold it);
  the same grip without the load is the **pre-lift** frame: the fingers closed on the
  tool while its support (the table, the holder) still carries the weight;
* the sensor: the ``default`` fault preset (noise, 5 % dead taxels flagged NaN,
  crosstalk, gain and offset spread, drift) with the white noise set by ``noise``;
  a fresh sensor realisation per pad and sample, calibrated
  (:func:`tactile_grasp.sensor.calibrate`) and compensated; 200 unloaded frames at
  1 kHz are the tare; with ``grip_reference`` (the default, as a pick-up reads it)
  200 pre-lift frames at 1 kHz follow, whose mean shear is each pad's grip reference
  (:meth:`~tactile_grasp.estimation.Tare.with_grip`: the shear the load adds is
  measured, not the conforming traction of the pad wrapping the tool); then
  ``frames`` frames of the static hold follow at 100 Hz.

Reported (each figure with its 95 % bootstrap interval, ``median_ci95``/``p95_ci95``):
single-frame errors (one frame of each pad, fused) and fused errors (the
filter over ``frames`` frames of both pads): tilt error [deg] and COG-offset error
[mm], median and 95th percentile, per object and overall; per object the COG error
in units of its reported standard deviation (``cog_z``: |z| median and p95, a
calibrated covariance gives 0.67 and 1.96, and the trusted estimates beyond 3σ);
per object the calibration of the fused estimate's error bars (``calibration``:
for the tilt and the COG offset, ``z = (estimate − truth)/σ`` with σ the reported
standard deviation, its count ``n``, ``mean``, standard deviation ``std`` (1 for
calibrated error bars, below 1 over-cautious, above 1 overconfident) and the
fractions beyond 2σ and 3σ, 4.6 % and 0.27 % for a normal error; :func:`calibration`)
and every pinch's record (``pinches``: truth, fused estimate and σ of the tilt [rad]
and of the COG offset [m], the surface, the grip force, whether trusted), from which a
user can recompute it; the estimator's time per
pad frame (measurement + observation + filter update) on one core [µs], median over
every step, the steps of a hold timed back to back once its frames are read.
The object class is given (the true one) unless a detector names it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .._bootstrap import summary
from .._checks import check_flag, check_name, check_nonnegative, check_positive, check_tilt
from ..exceptions import InputError
from .estimator import PinchEstimator
from .measure import Tare
from .pose import GRAVITY, PadContext, tilt_from_axis

__all__ = [
    "PinchScene",
    "EVAL_OBJECTS",
    "make_scene",
    "build_scene",
    "run_hold",
    "evaluate_pose",
    "calibration",
]

EVAL_OBJECTS = ("screwdriver", "hex_key", "star_key")
_FRAME_DT = 0.01  # [s] 100 Hz hold
_TARE_DT = 0.001  # [s] 1 kHz tare
_N_TARE = 200
_N_GRIP = 200  # pre-lift frames at 1 kHz (0.2 s of the closed grip before the lift)


@dataclass(frozen=True, eq=False)
class PinchScene:
    """One simulated pinch (truth and ideal frames).

    Attributes:
        object_name, surface: tool and contact surface.
        cog_offset: truth offset (grasp point − COG) along the tool's +x axis [m].
        tilt: truth tilt to the horizontal [rad], clockwise positive in pad 1's view.
        offset_ref: truth offset along the right-pointing axis of pad 1's view [m].
        gravity_in_pad: (2, 2) gravity direction in each pad.
        normal_force: grip force per pad [N].
        frames: the two ideal frames (pad 1, pad 2).
        contexts: the two :class:`PadContext`.
        grip_frames: the two ideal pre-lift frames: the same grip without the load
            (the support carries the weight).
    """

    object_name: str
    surface: str
    cog_offset: float
    tilt: float
    offset_ref: float
    gravity_in_pad: np.ndarray
    normal_force: float
    frames: tuple
    contexts: tuple
    grip_frames: tuple = ()


def _half_extent(pad, angle: float) -> float:
    """Half-extent of the pad footprint along a direction at ``angle`` [m]."""
    w, h = pad.size
    return 0.5 * (w * abs(np.cos(angle)) + h * abs(np.sin(angle)))


#: catalogue geometry used by the feasibility test (objects.catalogue defaults) [m]
_SCREWDRIVER_HANDLE = 105e-3
_KEY_WIDTH = {"hex_key": 5e-3, "star_key": 5.5e-3}


def _feasible(obj, surface, s: float, e: float) -> bool:
    """Can a pad centred at offset ``s`` [m] (footprint half-extent ``e``) press it?"""
    x = float(obj.cog_in_object[0]) + s
    if obj.name == "screwdriver":
        lh = _SCREWDRIVER_HANDLE
        if surface.name == "shaft":
            return lh + e + 1e-3 <= x <= obj.principal_length - 2e-3
        return 2e-3 <= x <= lh - 2e-3  # a truncated contact at the handle's ends is fine
    # L-keys: the short arm (from x = l1 - width) must stay off the opposed pad
    width = _KEY_WIDTH[obj.name]
    return 2e-3 <= x and x + e <= obj.principal_length - width - 0.5e-3


def make_scene(object_name: str, rng: np.random.Generator, simulator=None) -> PinchScene:
    """Draw and simulate one pinch (module docstring); ``simulator``: a PadSimulator."""
    from ..objects import get_object
    from ..sensor import get_pad

    check_name("object_name", object_name, EVAL_OBJECTS)
    pad = get_pad("fingertip_16x16") if simulator is None else simulator.pad
    obj = get_object(object_name)
    tilt = rng.uniform(-np.pi / 6, np.pi / 6)
    psi = rng.uniform(-np.pi, np.pi)
    flip = bool(rng.random() < 0.5)  # which end of the tool points right
    angle = _axis_angle(tilt, psi, flip)
    e = _half_extent(pad, angle)
    surfaces = list(obj.contact_surfaces)
    found = None
    for _ in range(200):
        mag = rng.uniform(0.0, 0.04)
        sign = 1.0 if rng.random() < 0.5 else -1.0
        order = rng.permutation(len(surfaces))
        for sg in (sign, -sign):
            for k in order:
                if _feasible(obj, surfaces[k], sg * mag, e):
                    found = (sg * mag, surfaces[k])
                    break
            if found:
                break
        if found:
            break
    if found is None:  # pragma: no cover - the ranges above always admit some offsets
        raise InputError("object_name", object_name, "a tool with a feasible pinch")
    s, cs = found
    return build_scene(
        object_name,
        surface=cs.name,
        offset=s,
        tilt=tilt,
        gravity_angle=psi,
        lateral=rng.uniform(-0.5e-3, 0.5e-3),
        flip=flip,
        normal_force=rng.uniform(4.0, 8.0),
        simulator=simulator,
    )


def _axis_angle(tilt: float, gravity_angle: float, flip: bool) -> float:
    """Pad-1 angle of the tool's +x axis for a tilt and gravity direction [rad]."""
    g1 = np.array([np.cos(gravity_angle), np.sin(gravity_angle)])
    up = -g1
    h = np.array([up[1], -up[0]])
    a_right = np.cos(tilt) * h - np.sin(tilt) * up  # right-pointing axis, pad 1
    a_obj = -a_right if flip else a_right
    return float(np.arctan2(a_obj[1], a_obj[0]))


def build_scene(
    object_name: str,
    *,
    surface: str | None = None,
    offset: float = 0.0,
    tilt: float = 0.0,
    gravity_angle: float = -0.5 * np.pi,
    lateral: float = 0.0,
    flip: bool = False,
    normal_force: float = 6.0,
    simulator=None,
) -> PinchScene:
    """Simulate one two-pad pinch with given parameters (ideal frames).

    Args:
        object_name: catalogue tool.
        surface: contact surface (default: the first).
        offset: grasp point − COG along the tool's +x axis [m]; part of the tool must
            be able to lie over the pad (``OutOfRangeError`` naming it and the range,
            :func:`tactile_grasp.sensor.simulator.pose_ranges`).
        tilt: tool axis to the horizontal, clockwise positive in pad 1's view [rad],
            in (-π/2, π/2) (a value in degrees is refused).
        gravity_angle: direction of gravity in pad 1's plane from pad x [rad]
            (default -π/2: gravity along -y, pad 1 "upright").
        lateral: shift of the tool across its axis [m] (checked like ``offset``).
        flip: the tool's +x end points left in pad 1's view.
        normal_force: initial grip force per pad [N] (raised ×1.4 while a pad slips).
        simulator: a ``PadSimulator`` to reuse.
    """
    from ..objects import OBJECT_NAMES, get_object
    from ..sensor import PadSimulator
    from ..sensor.simulator import check_pose_arguments

    tools = [n for n in OBJECT_NAMES if get_object(n).kind == "tool"]
    check_name("object_name", object_name, tools)  # a pinched tool, not a button
    tilt = check_tilt("tilt", tilt, "a tilt of the tool axis to the horizontal")
    flip = check_flag("flip", flip)
    normal_force = check_positive("normal_force", normal_force, "N")
    sim = PadSimulator("fingertip_16x16", warm_start=True) if simulator is None else simulator
    # warm starts only within this scene: its frames do not depend on earlier scenes
    # (an object evaluated alone reproduces its figures of a full run)
    sim.forget()
    pad = sim.pad
    obj = get_object(object_name)
    cs = obj.contact_surface(surface)
    angle = _axis_angle(tilt, gravity_angle, flip)
    # before the geometry: an offset in mm (offset=-12) missed the pad and failed as
    # the simulator's 'transform_object_to_pad=<pose>' error
    check_pose_arguments(obj, pad, surface=cs.name, angle=angle, offset=offset, lateral=lateral)
    s = float(offset)
    g1 = np.array([np.cos(gravity_angle), np.sin(gravity_angle)])
    kw = {"pad_size": pad.size} if cs.needs_pad_size else {}
    T1 = obj.pose_on_pad(surface=cs.name, offset=s, angle=angle, lateral=lateral, **kw)
    T2 = obj.pose_on_pad(
        surface=cs.name, offset=s, angle=np.pi - angle, roll=cs.roll + np.pi, lateral=-lateral, **kw
    )
    g2 = np.array([-g1[0], g1[1]])
    load = 0.5 * obj.mass * GRAVITY
    fn = float(normal_force)
    for _ in range(8):
        frames = []
        grips = []
        ok = True
        for T, gd in ((T1, g1), (T2, g2)):
            f0 = sim.simulate(obj, T, normal_force=fn)
            cop = f0.centre_of_pressure
            d = f0.truth.cog_in_pad[:2] - cop
            ft = load * gd
            M = float(d[0] * ft[1] - d[1] * ft[0])
            fr = sim.simulate(obj, T, normal_force=fn, tangential_force=ft, torsion=M)
            ok &= not fr.truth.gross_slip and fr.truth.slip_fraction < 0.5
            frames.append(fr)
            grips.append(f0)
        if ok:
            break
        fn *= 1.4
    truth = frames[0].truth
    tilt_true, a_ref = tilt_from_axis(truth.axis_angle, g1)
    ax_true = np.array([np.cos(truth.axis_angle), np.sin(truth.axis_angle)])
    offset_ref = truth.cog_offset if float(ax_true @ a_ref) > 0 else -truth.cog_offset
    return PinchScene(
        object_name=object_name,
        surface=cs.name,
        cog_offset=float(truth.cog_offset),
        tilt=float(tilt_true),
        offset_ref=float(offset_ref),
        gravity_in_pad=np.stack([g1, g2]),
        normal_force=float(fn),
        frames=tuple(frames),
        contexts=(PadContext(g1, 1), PadContext(g2, -1)),
        grip_frames=tuple(grips),
    )


def run_hold(
    scene: PinchScene,
    *,
    n_frames: int,
    noise: float,
    seed: int,
    class_name: str | None = None,
    timer: list | None = None,
    faults=None,
    calibrated: bool = True,
    grip_reference: bool = True,
):
    """Tare, the pre-lift grip reference (``grip_reference``), then ``n_frames`` noisy
    frames of both pads through a :class:`PinchEstimator`.

    Returns ``(single-frame estimate, fused estimate)``; ``timer`` (a list) collects
    the per-pad-frame estimator times [s].
    """
    from ..sensor import FAULT_PRESETS, TactileSensor, calibrate

    base = FAULT_PRESETS["default"] if faults is None else faults
    cfg = base.with_(noise=float(noise))
    pads = [f.pad for f in scene.frames]
    ss = np.random.SeedSequence(seed).spawn(len(pads))
    sensors = [TactileSensor(p, cfg, seed=int(s_.generate_state(1)[0])) for p, s_ in zip(pads, ss)]
    cals = [calibrate(sensor, seed=seed) for sensor in sensors] if calibrated else None
    t_cal = max(s_.last_timestamp or 0.0 for s_ in sensors) if calibrated else 0.0

    def read(k: int, t: float, fr):
        m = sensors[k].read(fr, timestamp=t)
        return cals[k].compensate(m) if cals else m

    tares = []
    for k, fr in enumerate(scene.frames):
        zero = fr.with_forces(np.zeros(fr.forces.shape), truth=None)
        tares.append(
            Tare.from_frames([read(k, t_cal + _TARE_DT * (i + 1), zero) for i in range(_N_TARE)])
        )
    t0 = t_cal + _TARE_DT * _N_TARE
    name = scene.object_name if class_name is None else class_name
    est = PinchEstimator(scene.contexts, class_name=name, tares=tares, crosstalk=cfg.crosstalk)
    if grip_reference:
        if len(scene.grip_frames) != len(pads):
            raise InputError("scene", "<no pre-lift frames>", "a scene from build_scene")
        est.set_grip_reference(
            [
                [read(k, t0 + _TARE_DT * (i + 1), fr) for i in range(_N_GRIP)]
                for k, fr in enumerate(scene.grip_frames)
            ]
        )
        t0 += _TARE_DT * _N_GRIP
    single = None
    t0 += _FRAME_DT
    # the hold's frames are read first, so the timed steps run back to back (the
    # estimator's own cost, not that of the sensor model run between them)
    hold = [
        [read(i, t0 + _FRAME_DT * k, fr) for i, fr in enumerate(scene.frames)]
        for k in range(n_frames)
    ]
    for k, frames in enumerate(hold):
        c0 = time.perf_counter()
        est.step(frames)
        c1 = time.perf_counter()
        if timer is not None:
            timer.append((c1 - c0) / len(frames))
        if k == 0:
            single = est.estimate
    return single, est.estimate


def _errors(scene: PinchScene, estimate) -> tuple[float, float]:
    d_tilt = float(np.rad2deg(estimate.tilt - scene.tilt))
    d_tilt = (d_tilt + 90.0) % 180.0 - 90.0
    return d_tilt, 1e3 * (estimate.cog_offset - scene.offset_ref)


def _stats(values: Sequence[float]) -> dict:
    """Median, 95th percentile and max of ``|values|``, each with its 95 % bootstrap
    interval (``median_ci95``, ``p95_ci95``: :mod:`tactile_grasp._bootstrap`; on 40
    samples a median is only known to about ±20 %, which decides a figure near its
    target)."""
    v = np.abs(np.asarray(values, dtype=float))
    out = summary(v)
    out["max"] = float(v.max()) if v.size else float("nan")
    return out


def calibration(errors: Sequence[float], stds: Sequence[float]) -> dict:
    """Calibration of error bars: ``z = error/σ`` over samples (module docstring).

    Args:
        errors: estimate − truth per sample (any unit).
        stds: the reported standard deviation per sample (the same unit, > 0).

    Returns:
        ``{"n", "mean", "std", "beyond_2", "beyond_3"}``: the count, the mean and the
        sample standard deviation (``ddof=1``) of ``z``, and the fractions of
        ``|z| > 2`` and ``|z| > 3``; NaN statistics without samples (``std`` with
        fewer than two).
    """
    e = np.asarray(errors, dtype=float)
    s = np.asarray(stds, dtype=float)
    if e.shape != s.shape or e.ndim != 1:
        raise InputError("stds", s.shape, f"one standard deviation per error, shape {e.shape}")
    if np.any(~(s > 0.0)):
        raise InputError("stds", "<a value <= 0 or NaN>", "standard deviations > 0")
    z = e / s
    nan = float("nan")
    return {
        "n": int(z.size),
        "mean": float(z.mean()) if z.size else nan,
        "std": float(z.std(ddof=1)) if z.size > 1 else nan,
        "beyond_2": float(np.mean(np.abs(z) > 2.0)) if z.size else nan,
        "beyond_3": float(np.mean(np.abs(z) > 3.0)) if z.size else nan,
    }


def evaluate_pose(
    objects: Sequence[str] = EVAL_OBJECTS,
    *,
    seed: int = 1,
    n: int = 40,
    noise: float = 0.02,
    frames: int = 30,
    faults: str = "default",
    grip_reference: bool = True,
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Accuracy of the pose estimate on fresh pinches (module docstring).

    Args:
        objects: tools to evaluate.
        seed: seed of the scenes and of the sensor realisations.
        n: samples per object [-].
        noise: sensor white-noise std, fraction of full scale [-].
        frames: frames per pad fused in the hold (K) [-].
        faults: sensor fault preset (``"none"``, ``"default"``, ``"harsh"``); its
            white noise is replaced by ``noise``.
        grip_reference: subtract each pad's pre-lift grip shear (module docstring);
            False measures the hold's shear against the unloaded tare alone.
        progress: called with a short text per object.

    Returns:
        ``{"angle_err_deg": {median, p95}, "cog_err_mm": {median, p95},
        "single_frame": {...}, "per_object": {...}, "us_per_frame", ...}``.
    """
    from ..bench import single_thread
    from ..sensor import PadSimulator, get_faults

    fault_cfg = get_faults(faults)
    if isinstance(n, bool) or int(n) < 1:
        raise InputError("n", n, "a positive number of samples")
    if isinstance(frames, bool) or int(frames) < 1:
        raise InputError("frames", frames, "a positive number of frames")
    noise = check_nonnegative("noise", noise)
    objects = [check_name("objects", o, EVAL_OBJECTS) for o in objects]
    single_thread()
    sim = PadSimulator("fingertip_16x16", warm_start=True)
    per_object = {}
    all_f: dict[str, list] = {"t": [], "s": []}
    all_1: dict[str, list] = {"t": [], "s": []}
    timer: list[float] = []
    for name in objects:
        # scenes keyed by the object's place in EVAL_OBJECTS, not in ``objects``: an
        # object evaluated alone sees the scenes it sees in the full run
        oi = EVAL_OBJECTS.index(name)
        if progress:
            progress(f"eval pose: {name} ({n} pinches)")
        f_t, f_s, s_t, s_s, trusted, fn, t_s = [], [], [], [], 0, [], []
        z_all, z_trusted = [], []
        pinches = []
        for j in range(int(n)):
            sub = np.random.SeedSequence([int(seed), 7, oi, j])
            rng = np.random.default_rng(sub)
            scene = make_scene(name, rng, sim)
            sensor_seed = int(sub.generate_state(2)[1])
            single, fused = run_hold(
                scene,
                n_frames=int(frames),
                noise=noise,
                seed=sensor_seed,
                timer=timer,
                faults=fault_cfg,
                grip_reference=grip_reference,
            )
            e1 = _errors(scene, single)
            ef = _errors(scene, fused)
            s_t.append(e1[0])
            s_s.append(e1[1])
            f_t.append(ef[0])
            f_s.append(ef[1])
            trusted += int(fused.trusted)
            # the COG error in units of its reported standard deviation (calibration)
            z = 1e-3 * ef[1] / math.sqrt(float(fused.covariance[1, 1]))
            z_all.append(z)
            if fused.trusted:
                t_s.append(ef[1])
                z_trusted.append(z)
            fn.append(scene.normal_force)
            pinches.append(
                {
                    "surface": scene.surface,
                    "normal_force_N": float(scene.normal_force),
                    "tilt_true_rad": float(scene.tilt),
                    "tilt_rad": float(fused.tilt),
                    "tilt_std_rad": fused.tilt_std,
                    "cog_offset_true_m": float(scene.offset_ref),
                    "cog_offset_m": float(fused.cog_offset),
                    "cog_offset_std_m": fused.cog_offset_std,
                    "trusted": bool(fused.trusted),
                }
            )
        per_object[name] = {
            "angle_err_deg": _stats(f_t),
            "cog_err_mm": _stats(f_s),
            "single_frame": {"angle_err_deg": _stats(s_t), "cog_err_mm": _stats(s_s)},
            "trusted_fraction": trusted / int(n),
            "trusted_cog_err_mm": _stats(t_s),
            "cog_z": {
                **_stats(z_all),
                "trusted_beyond_3": int(np.sum(np.abs(z_trusted) > 3.0)),
            },
            "grip_force_N": {"median": float(np.median(fn)), "max": float(np.max(fn))},
            "n": int(n),
            "calibration": {
                "tilt": calibration(
                    [math.radians(e) for e in f_t], [p["tilt_std_rad"] for p in pinches]
                ),
                "cog_offset": calibration(
                    [1e-3 * e for e in f_s], [p["cog_offset_std_m"] for p in pinches]
                ),
            },
            "pinches": pinches,
        }
        all_f["t"] += f_t
        all_f["s"] += f_s
        all_1["t"] += s_t
        all_1["s"] += s_s
    return {
        "angle_err_deg": _stats(all_f["t"]),
        "cog_err_mm": _stats(all_f["s"]),
        "single_frame": {"angle_err_deg": _stats(all_1["t"]), "cog_err_mm": _stats(all_1["s"])},
        "per_object": per_object,
        "us_per_frame": float(np.median(timer) * 1e6) if timer else float("nan"),
        "frames_fused": int(frames),
        "pads": 2,
        "noise": noise,
        "faults": faults,
        "grip_reference": bool(grip_reference),
        "seed": int(seed),
        "n_per_object": int(n),
        "class_source": "given (true class)",
    }
