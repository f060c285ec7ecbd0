"""Benchmarks of the pose estimator (``tactile-grasp bench --only estimation``).

Time per pad frame on one core for the default 16 × 16 pad, on a hex-key pinch frame
read through the ``default`` sensor faults (noise, 5 % dead taxels, crosstalk) and
tared: ``estimation.measure`` (tare subtraction, dead-taxel filling, axis fit, shear
wrench), ``estimation.measure_pair`` (the same for both pads' frames together, per
frame: what ``PinchEstimator.step`` does), ``estimation.pad_frame`` (measurement + slip test + pose observation +
Kalman update: what ``tactile-grasp eval pose`` reports as µs per frame) and, as the
baseline, ``estimation.measure_ideal`` (the same measurement on the ideal frame: no
dead taxels to fill), and ``estimation.numpy_baseline``: a fixed workload of 60 small
numpy operations on 256-element arrays (the size of one pad frame), the machine-load
reference of ``pad_frame`` (its ratio is comparable between runs on a shared machine).
"""

from __future__ import annotations

import numpy as np

from . import BenchCase

__all__ = ["cases"]


def _frames():
    from tactile_grasp.estimation import Tare
    from tactile_grasp.estimation.evaluate import build_scene
    from tactile_grasp.sensor import TactileSensor

    scene = build_scene("hex_key", offset=-0.012, tilt=np.deg2rad(7.0), gravity_angle=-1.3)
    tares, measured = [], []
    for k, ideal in enumerate(scene.frames):
        sensor = TactileSensor(ideal.pad, "default", seed=3 + k)
        zero = ideal.with_forces(np.zeros(ideal.forces.shape), truth=None)
        tares.append(Tare.from_frames([sensor.read(zero, timestamp=1e-3 * i) for i in range(200)]))
        measured.append([sensor.read(ideal, timestamp=0.3 + 0.01 * j) for j in range(32)])
    return scene, tares, measured


def _measure(ideal_frame: bool):
    def setup():
        from tactile_grasp.estimation import measure_contact
        from tactile_grasp.estimation.measure import fill_cache

        scene, tares, measured = _frames()
        if ideal_frame:
            ideal = scene.frames[0]
            return lambda: measure_contact(ideal)
        k = [0]
        fills = fill_cache()  # a loop's store of fill weights, as an estimator keeps

        def run():
            k[0] += 1
            measure_contact(measured[0][k[0] % 32], tares[0], crosstalk=0.01, fills=fills)

        return run

    return setup


def _measure_pair():
    from tactile_grasp.estimation import measure_contacts
    from tactile_grasp.estimation.measure import fill_cache

    scene, tares, measured = _frames()
    k = [0]
    fills = fill_cache()

    def run():
        k[0] += 1
        pair = [measured[0][k[0] % 32], measured[1][k[0] % 32]]
        measure_contacts(pair, tares, crosstalk=0.01, fills=fills)

    return run


def _pad_frame():
    from tactile_grasp.estimation import PinchEstimator

    scene, tares, measured = _frames()
    est = PinchEstimator(scene.contexts, class_name="hex_key", tares=tares, crosstalk=0.01)
    k = [0]

    def run():
        k[0] += 1
        est._readings.forget()  # the 32-frame cycle goes back in time
        est.step([measured[0][k[0] % 32], measured[1][k[0] % 32]])

    return run


def _numpy_baseline():
    rng = np.random.default_rng(0)
    a = rng.standard_normal((256, 3))
    b = rng.standard_normal(256)
    m = np.ones(3)

    def run():
        for _ in range(10):
            c = a @ m  # 6 small operations, x 10
            d = np.where(c > 0.0, b, 0.0)
            e = d * b
            float(e.sum())
            np.maximum(c, 0.0)
            float(b @ d)

    return run


def cases() -> list[BenchCase]:
    return [
        BenchCase(
            "estimation.numpy_baseline",
            _numpy_baseline,
            unit="us",
            warmup=50,
            repeats=500,
            note="60 small numpy operations on 256-element arrays (machine-load reference)",
        ),
        BenchCase(
            "estimation.measure_ideal",
            _measure(True),
            unit="us",
            warmup=50,
            repeats=500,
            note="measure_contact on an ideal hex-key frame (no dead taxels)",
        ),
        BenchCase(
            "estimation.measure",
            _measure(False),
            unit="us",
            baseline="estimation.measure_ideal",
            warmup=50,
            repeats=500,
            note="measure_contact on a tared default-fault frame (fills dead taxels, their "
            "weights kept in a loop's store, fills=; without one a call computes its own)",
        ),
        BenchCase(
            "estimation.measure_pair",
            _measure_pair,
            unit="us",
            items_per_call=2,
            baseline="estimation.measure",
            warmup=50,
            repeats=500,
            note="per frame of measure_contacts on both pads' frames together",
        ),
        BenchCase(
            "estimation.pad_frame",
            _pad_frame,
            unit="us",
            items_per_call=2,
            baseline="estimation.numpy_baseline",
            warmup=50,
            repeats=500,
            note="per pad frame of a 2-pad PinchEstimator.step (measure, slip, pose, Kalman)",
        ),
    ]
