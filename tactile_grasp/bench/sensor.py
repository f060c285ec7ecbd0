"""Benchmarks of the tactile pad simulator (``tactile-grasp bench --only sensor``).

Frames/s of *physically solved* frames on one core for the default pad
(fingertip_16x16, 48 × 48 fine cells): every frame queries the object's surface,
solves the elastic normal contact (Polonsky-Keer CG, tolerance 1e-5), the brush
stick-slip friction and integrates over taxels. The sweep cases move a button across
the pad in 0.25 mm steps (consecutive frames of a dataset sweep); the warm case
starts each elastic solve from the previous frame's pressure and is compared with
the same sweep solved cold.
"""

from __future__ import annotations

import numpy as np

from . import BenchCase

__all__ = ["cases"]

_SWEEP = 8


def _sweep(warm: bool):
    from tactile_grasp.objects import get_object
    from tactile_grasp.sensor import PadSimulator

    sim = PadSimulator("fingertip_16x16", warm_start=warm)
    obj = get_object("button_round")
    poses = [obj.pose_on_pad(offset=-1e-3 + 0.25e-3 * i) for i in range(_SWEEP)]

    def run():
        for T in poses:
            sim.simulate(obj, T, normal_force=2.0, tangential_force=(0.2, 0.1), torsion=2e-4)

    return run


def _single(name: str, **kw):
    def setup():
        from tactile_grasp.objects import get_object
        from tactile_grasp.sensor import PadSimulator

        sim = PadSimulator("fingertip_16x16")
        obj = get_object(name)
        pose = {k: kw.pop(k) for k in list(kw) if k in ("offset", "roll", "angle", "surface")}
        T = obj.pose_on_pad(**pose)
        return lambda: sim.simulate(obj, T, **kw)

    return setup


def _read_default():
    from tactile_grasp.sensor import TactileFrame, TactileSensor, get_pad

    pad = get_pad()
    sensor = TactileSensor(pad, "default", seed=0)
    f = np.zeros(pad.shape + (3,))
    f[..., 2] = 0.1
    frame = TactileFrame(f, pad)
    t = [0.0]

    def run():
        t[0] += 1e-3
        sensor.read(frame, timestamp=t[0])

    return run


def cases() -> list[BenchCase]:
    return [
        BenchCase(
            "sensor.frame_button_cold",
            _single("button_round", normal_force=2.0, tangential_force=(0.2, 0.1), torsion=2e-4),
            unit="per_s",
            warmup=5,
            repeats=100,
            note="frames/s, button_round 2 N + shear + torsion, cold elastic solve",
        ),
        BenchCase(
            "sensor.frame_screwdriver_pinch",
            _single(
                "screwdriver",
                offset=-0.04,
                normal_force=8.0,
                tangential_force=(0.0, 0.68),
                torsion=0.02,
            ),
            unit="per_s",
            warmup=5,
            repeats=100,
            note="frames/s, off-centre screwdriver pinch with partial slip, cold",
        ),
        BenchCase(
            "sensor.sweep_cold",
            lambda: _sweep(False),
            unit="per_s",
            items_per_call=_SWEEP,
            warmup=2,
            repeats=20,
            note="frames/s, button sweep in 0.25 mm steps, cold starts",
        ),
        BenchCase(
            "sensor.sweep_warm",
            lambda: _sweep(True),
            unit="per_s",
            items_per_call=_SWEEP,
            baseline="sensor.sweep_cold",
            warmup=2,
            repeats=20,
            note="frames/s, same sweep, elastic solve warm-started from the previous frame",
        ),
        BenchCase(
            "sensor.read_default_faults",
            _read_default,
            unit="us",
            warmup=20,
            repeats=200,
            note="one TactileSensor.read with the 'default' faults (16x16)",
        ),
    ]
