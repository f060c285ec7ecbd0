"""Benchmarks of the tactile detector (shipped weights, one CPU thread).

* ``detector.detect_b1``: batch-1 inference with NMS (``Detector.detect``: the numpy
  single-frame network), frames/s; baseline ``detector.detect_b1_graph``, the same
  frame through the traced torch graph and the batch decoder (the former path).
* ``detector.detect_b256``: batched throughput (``detect_batch`` of 256 frames,
  decoding and NMS per frame included), frames/s.
* ``detector.forward_b1`` / ``detector.forward_b1_graph`` / ``detector.nms_soft``: the
  network alone (single-frame path / traced graph) and linear soft-NMS alone (on a
  frame's candidates) [us].
* ``detector.detect_b1_keys``: batch-1 frames/s on hex-key and Torx-key frames only,
  where the line-profile verifier runs (:mod:`~tactile_grasp.perception.detector.verify`);
  baseline ``detector.detect_b1_keys_plain``, the same frames without the verifier;
  ``detector.verify``: the verifier alone on those frames [us].
* ``detector.detect_b1_keys_grip``: the same with each frame's pick-up grip
  (``Detector.detect(frame, grip=)``: the verifier fits the grip's tared mean, key ends
  included, is never skipped, and refits the frames it decides with the simulator's
  own frames), frames/s; baseline ``detector.detect_b1_keys``. A grip is read once per
  grasp, so this is the cost of naming a grasped key.

The frames are real simulator frames when the sensor and catalogue import, otherwise
seeded synthetic force arrays of the same shape (speed does not depend on content
beyond the candidate count). The bench harness pins torch to one thread.
"""

from __future__ import annotations

import numpy as np

from . import BenchCase

__all__ = ["cases"]


def _frames(n: int, seed: int = 0) -> np.ndarray:
    try:
        from tactile_grasp.perception.detector.data import simulate_frames

        fs = simulate_frames(n_frames=min(n, 32), seed=seed, split="test")
        reps = int(np.ceil(n / len(fs)))
        return np.concatenate([fs.forces] * reps)[:n]
    except Exception:  # simulator not available: synthetic patches
        rng = np.random.default_rng(seed)
        f = np.zeros((n, 16, 16, 3), np.float32)
        for i in range(n):
            r, c = rng.integers(2, 10, 2)
            f[i, r : r + 4, c : c + 4, 2] = 0.1
        f += rng.normal(0, 0.01, f.shape).astype(np.float32)
        return f


def _key_frames(n: int, seed: int = 0) -> np.ndarray:
    """Hex-key and Torx-key frames (all surfaces) of the test split."""
    from tactile_grasp.perception.detector.data import simulate_frames

    fs = simulate_frames(n_frames=n, seed=seed, split="test", objects=("hex_key", "star_key"))
    return fs.forces


def _cycling(fn, frames):
    """A call that applies ``fn`` to the next frame of ``frames`` (round robin)."""
    state = {"i": 0}

    def call():
        i = state["i"] = (state["i"] + 1) % len(frames)
        fn(frames[i])

    return call


def _detect_b1_keys(verify: bool = True):
    d = _detector()
    return _cycling(d.with_nms(d.nms_method, verify=verify).detect, _key_frames(64))


def _detect_b1_keys_grip():
    from tactile_grasp.perception.detector.data import simulate_frames

    d = _detector()
    fs = simulate_frames(
        n_frames=64, seed=0, split="test", objects=("hex_key", "star_key"), grip_frames=20
    )
    pairs = list(zip(fs.forces, fs.grips))
    return _cycling(lambda p: d.detect(p[0], grip=p[1]), pairs)


def _verify():
    from tactile_grasp.perception.detector.verify import LineVerifier

    return _cycling(LineVerifier().hex_torx, _key_frames(64))


def _detector():
    from tactile_grasp.perception.detector import Detector

    return Detector.pretrained()


def _detect_b1():
    return _cycling(_detector().detect, _frames(64))


def _detect_b1_graph():
    det = _detector()
    return _cycling(lambda f: det._decode(det.raw(f[None]), f[None]), _frames(64))


def _detect_batch():
    det = _detector()
    frames = _frames(256)
    return lambda: det.detect_batch(frames)


def _forward_b1():
    det = _detector()
    x = _frames(1)[0]
    return lambda: det._net_one(x)


def _forward_b1_graph():
    det = _detector()
    x = _frames(1)
    return lambda: det.raw(x)


def _nms_soft():
    from tactile_grasp.perception.nms import soft_nms

    rng = np.random.default_rng(0)
    xy = rng.uniform(0, 12, (8, 2))
    boxes = np.hstack([xy, xy + rng.uniform(1, 4, (8, 2))])
    scores = rng.random(8)
    return lambda: soft_nms(boxes, scores, "linear", nt=0.5)


def cases() -> list[BenchCase]:
    return [
        BenchCase(
            "detector.detect_b1",
            _detect_b1,
            unit="per_s",
            warmup=50,
            repeats=2000,
            baseline="detector.detect_b1_graph",
            note="frames/s, batch 1, 1 thread, NMS included",
        ),
        BenchCase(
            "detector.detect_b1_graph",
            _detect_b1_graph,
            unit="per_s",
            warmup=50,
            repeats=1000,
            note="frames/s, batch 1 via the traced graph + batch decoder",
        ),
        BenchCase(
            "detector.detect_b256",
            _detect_batch,
            unit="per_s",
            items_per_call=256,
            warmup=3,
            repeats=20,
            note="frames/s, batches of 256, 1 thread, NMS included",
        ),
        BenchCase(
            "detector.forward_b1",
            _forward_b1,
            unit="us",
            warmup=50,
            repeats=1000,
            baseline="detector.forward_b1_graph",
            note="network alone, batch 1 (single-frame path)",
        ),
        BenchCase(
            "detector.forward_b1_graph",
            _forward_b1_graph,
            unit="us",
            warmup=50,
            repeats=1000,
            note="network alone, batch 1, traced torch graph",
        ),
        BenchCase(
            "detector.detect_b1_keys",
            _detect_b1_keys,
            unit="per_s",
            warmup=50,
            repeats=1000,
            baseline="detector.detect_b1_keys_plain",
            note="frames/s, batch 1, hex/Torx-key frames, line-profile verifier on",
        ),
        BenchCase(
            "detector.detect_b1_keys_plain",
            lambda: _detect_b1_keys(verify=False),
            unit="per_s",
            warmup=50,
            repeats=1000,
            note="frames/s, batch 1, hex/Torx-key frames, verifier off",
        ),
        BenchCase(
            "detector.detect_b1_keys_grip",
            _detect_b1_keys_grip,
            unit="per_s",
            warmup=5,
            repeats=100,  # the exact refit: tens of ms a decided grip
            baseline="detector.detect_b1_keys",
            note="frames/s, batch 1, hex/Torx-key frames with their pick-up grip",
        ),
        BenchCase(
            "detector.verify",
            _verify,
            unit="us",
            warmup=50,
            repeats=1000,
            note="line-profile verifier alone (4 hypotheses), hex/Torx-key frames",
        ),
        BenchCase(
            "detector.nms_soft",
            _nms_soft,
            unit="us",
            warmup=50,
            repeats=1000,
            note="linear soft-NMS, 8 boxes",
        ),
    ]
