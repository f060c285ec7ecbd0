"""Evaluation of a detector on a frame set: COCO mAP, P/R/F1, confusion, speed, NMS study.

:func:`evaluate_detector` runs the detector on every frame and reports

* ``map50``, ``map50_95`` (COCO, 101-point), ``precision``, ``recall``, ``f1`` at the
  score threshold (IoU 0.5, class-aware), ``per_class``, ``confusion`` (see
  :func:`tactile_grasp.perception.metrics.evaluate_detections`);
* ``hex_star_confusion``: detections matched to a hex-key box labelled star key, plus
  the reverse, as a fraction of all detections matched to hex- or star-key boxes;
* ``fps``: batch-1 frames/s of ``Detector.detect`` (network, decoding and NMS) on one
  torch thread, ``1 / median`` per-frame wall time over the set [1/s];
* ``nms``: on *multi-contact* frames (two or more target boxes: Torx-key lobes, hex-key
  edge flats, screwdriver flutes; by default those of the set, or a dedicated set from
  :func:`multi_contact_frames`), recall at the score threshold, the recall of all kept
  boxes, precision and AP50, for hard NMS, linear soft-NMS (Eq. 11, N_t 0.5 and 0.7)
  and Gaussian soft-NMS on the same network outputs.

:func:`hex_torx_oracle` asks whether the frames hold the information that tells the
hex key's edge from the Torx key's lobe (the pair the detector confuses): a
likelihood-ratio test that knows each test sample's pose and load (but not its
noise) and compares the noisy frame with the two ideal frames of that pose.
:func:`hex_torx_bound` is the same test without the grasp's offset from the COG, which
no detector frame gives: the Bayes accuracy of that call, an upper bound for a detector.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import torch

from tactile_grasp._checks import check_nonnegative
from tactile_grasp.exceptions import InputError

from ..._bootstrap import wilson_interval
from ..metrics import (
    bootstrap_intervals,
    evaluate_detections,
    frame_confusion_matrices,
    pr_curves,
    precision_recall_f1,
)
from .data import FrameSet, frame_set
from .detector import Detector

__all__ = [
    "evaluate_detector",
    "measure_fps",
    "frame_times",
    "verifier_summary",
    "hex_star_confusion",
    "hex_star_confusion_interval",
    "plot_pr_curves",
    "nms_study",
    "multi_contact_frames",
    "MULTI_CONTACT",
    "hex_torx_oracle",
    "hex_torx_bound",
    "offset_prior_bins",
    "HEX_TORX_PAIR",
]


def measure_fps(detector: Detector, forces: np.ndarray, max_frames: int = 500) -> float:
    """Batch-1 frames/s of ``detector.detect`` on one torch thread [1/s]
    (``1 / median`` frame time; :func:`frame_times` for the times)."""
    return float(1.0 / np.median(frame_times(detector, forces, max_frames)))


def frame_times(detector: Detector, forces: np.ndarray, max_frames: int = 500) -> np.ndarray:
    """Wall time [s] of ``detector.detect`` on each of the first ``max_frames`` frames,
    one torch thread, after 20 warm-up calls."""
    old = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        frames = forces[:max_frames]
        for f in frames[:20]:
            detector.detect(f)
        times = np.empty(len(frames))
        clock = time.perf_counter
        for i, f in enumerate(frames):
            t0 = clock()
            detector.detect(f)
            times[i] = clock() - t0
    finally:
        torch.set_num_threads(old)
    return times


def _hex_star_counts(matrix, labels) -> tuple[float, float]:
    """(hex <-> star swaps, detections matched to hex- or star-key boxes) of a
    confusion matrix (K+1, K+1), or of per-frame ones (F, K+1, K+1), per frame."""
    cm = np.asarray(matrix, dtype=float)
    h, s = labels.index("hex_key"), labels.index("star_key")
    k = len(labels) - 1
    swaps = cm[..., h, s] + cm[..., s, h]
    matched = cm[..., h, :k].sum(axis=-1) + cm[..., s, :k].sum(axis=-1)
    return swaps, matched


def hex_star_confusion(confusion: dict) -> float:
    """Hex-key <-> star-key confusions / detections matched to hex- or star-key boxes;
    NaN when no detection matched one (nothing was measured: not a 0 % that meets the
    target)."""
    labels = confusion["labels"]
    if "hex_key" not in labels or "star_key" not in labels:
        return float("nan")
    swaps, matched = _hex_star_counts(confusion["matrix"], labels)
    return float(swaps / matched) if matched else float("nan")


def hex_star_confusion_interval(
    truths, detections, class_names, *, score_threshold: float = 0.5, iou_threshold: float = 0.5
) -> list[float]:
    """95 % interval ``[lo, hi]`` of :func:`hex_star_confusion`: the Wilson score
    interval of the detections' swap rate on the effective size of its frames.

    A frame's key boxes (a hex edge's two flats, a Torx key's lobes) share its pose,
    noise and class call, so they are taken as fully correlated: with ``m_f`` matched
    key boxes in frame ``f``, the effective size is ``(sum m_f)^2 / sum m_f^2`` (Kish;
    the frame count when every frame holds the same number, less when the counts
    differ), the smallest their correlation allows. A percentile bootstrap over frames,
    used before, gave ``0-0`` for a sample with no swaps; this interval gives ``0-1.9 %``
    for none in 200 one-box frames. NaN when nothing was matched.
    """
    labels = [*class_names, "background"]
    if "hex_key" not in labels or "star_key" not in labels:
        return [float("nan"), float("nan")]
    per_frame = frame_confusion_matrices(
        truths,
        detections,
        len(class_names),
        score_threshold=score_threshold,
        iou_threshold=iou_threshold,
    )
    swaps, matched = _hex_star_counts(per_frame, labels)
    total = matched.sum()
    if total == 0:
        return [float("nan"), float("nan")]
    n_eff = float(total**2 / (matched**2).sum())
    return wilson_interval(float(swaps.sum() / total), n_eff)


#: Contact surfaces that give two or more target boxes (lobes, edge flats, flutes).
MULTI_CONTACT = {
    "objects": ("star_key", "hex_key", "screwdriver"),
    "surfaces": ("long_arm_valley", "long_arm_edge", "handle_flute"),
}


def multi_contact_frames(
    seed: int,
    n: int,
    noise: float | None = None,
    max_rounds: int = 12,
    *,
    pad: Any = "fingertip_16x16",
    progress: bool = False,
) -> FrameSet:
    """Up to ``n`` fresh test-split frames of :data:`MULTI_CONTACT` surfaces with >= 2
    target boxes.

    Each round walks the off-grid test sweep of those surfaces from the base seed
    ``seed + 100000 * round`` (test seed stream: never a training seed) in its fixed
    order, rendered as :func:`~.data.simulate_frames` renders it (the same frame for
    the same sample), and keeps the frames with two or more boxes, until ``n`` are
    found or ``max_rounds`` have run. Rendering stops at the ``n``-th frame found, so
    the frames are the first ``n`` of those the whole sweeps would give and a small
    ``n`` costs a few renders, not a round (600 frames, about 50 s).

    Args:
        seed: base seed of the test split.
        n: number of frames wanted (0: an empty set, nothing rendered).
        noise: white-noise fraction of full scale (``None``: the default preset's).
        max_rounds: the most sweeps to walk.
        pad: pad preset name or TactilePad (the detector's pad).
        progress: a tqdm bar on stderr counting the frames found.
    """
    import sys

    from tactile_grasp.exceptions import InputError

    from .data import _render, render_setup, sweep_samples

    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise InputError("n", n, "a number of frames >= 0")
    pad_obj, faults, class_names, class_index = render_setup(pad, noise)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(
            total=int(n), desc="simulate multi-contact frames", file=sys.stderr, unit="frame"
        )
    forces, boxes, labels, objects = [], [], [], []
    rounds = 0
    try:
        for r in range(max_rounds if n > 0 else 0):
            rounds = r + 1
            samples = sweep_samples(
                "test",
                seed=seed + 100000 * r,
                objects=MULTI_CONTACT["objects"],
                surfaces=MULTI_CONTACT["surfaces"],
            )
            for smp in samples:
                f, b, lab = _render(smp, pad_obj, faults, class_index)
                if len(b) < 2:
                    continue
                forces.append(f)
                boxes.append(b)
                labels.append(lab)
                objects.append(smp["object"])
                if bar is not None:
                    bar.update(1)
                if len(forces) >= n:
                    break
            if len(forces) >= n:
                break
    finally:
        if bar is not None:
            bar.close()
    # the pad, class and meta fields as simulate_frames fills them
    return frame_set(
        forces,
        boxes,
        labels,
        class_names,
        pad_obj,
        objects,
        {
            "source": "simulator",
            "split": "test",
            "seed": int(seed),
            "n_frames": len(forces),
            "objects": list(MULTI_CONTACT["objects"]),
            "surfaces": list(MULTI_CONTACT["surfaces"]),
            "rounds": rounds,
            "multi_contact": True,
            "faults": "default" if noise is None else f"default, noise={float(noise):g}",
        },
    )


def nms_study(detector: Detector, fs: FrameSet, score_threshold: float = 0.5) -> dict:
    """Hard vs soft NMS on the frames of ``fs`` with two or more target boxes."""
    multi = np.array([len(b) >= 2 for b in fs.boxes], dtype=bool)
    out = {
        "n_frames": int(multi.sum()),
        "n_boxes": int(sum(len(b) for b in fs.boxes if len(b) >= 2)),
    }
    if not multi.any():
        return out
    sub = fs.subset(multi)
    truths = sub.truths()
    variants = {
        "hard_0.5": ("hard", 0.5),
        "linear_0.5": ("linear", 0.5),
        "linear_0.7": ("linear", 0.7),
        "gaussian": ("gaussian", 0.5),
    }
    from ..metrics import average_precision

    for key, (method, thr) in variants.items():
        det = detector.with_nms(method, thr)
        dets = [d.to_boxset() for d in det.detect_batch(sub.forces, grips=sub.grips)]
        at = precision_recall_f1(truths, dets, score_threshold=score_threshold)
        allk = precision_recall_f1(truths, dets, score_threshold=0.0)
        ap = average_precision(truths, dets, fs.class_names, iou_thresholds=[0.5])
        out[key] = {
            "recall": at.recall,
            "precision": at.precision,
            "recall_all_kept": allk.recall,
            "ap50": ap.map50,
        }
    return out


def evaluate_detector(
    detector: Detector,
    fs: FrameSet,
    *,
    score_threshold: float = 0.5,
    fps_frames: int = 500,
    study_nms: bool = True,
    multi: FrameSet | None = None,
) -> tuple[dict, list, list]:
    """Evaluate ``detector`` on ``fs`` (see the module docstring).

    Returns:
        ``(report, truths, detections)``: the JSON-ready report, and the per-frame
        ground-truth and detection :class:`~tactile_grasp.perception.metrics.BoxSet`
        lists (for COCO export).
    """
    truths = fs.truths()
    dets = [d.to_boxset() for d in detector.detect_batch(fs.forces, grips=fs.grips)]
    m = evaluate_detections(truths, dets, fs.class_names, score_threshold=score_threshold)
    report = m.as_dict()
    report["hex_star_confusion"] = hex_star_confusion(m.confusion)
    # 95 % intervals (a figure near its target is settled only when its interval clears
    # it): "<figure>_ci95" beside each figure; frame-bootstrap ones, and a Wilson one for
    # the confusion (a rare event, where the percentile bootstrap reads 0-0)
    ci = bootstrap_intervals(truths, dets, fs.class_names, score_threshold=score_threshold)
    for key, interval in ci.items():
        report[f"{key}_ci95"] = interval
    report["hex_star_confusion_ci95"] = hex_star_confusion_interval(
        truths, dets, fs.class_names, score_threshold=score_threshold
    )
    report["fps"] = None
    if fps_frames:
        times = frame_times(detector, fs.forces, fps_frames)
        report["fps"] = float(1.0 / np.median(times))
        # the verifier runs on the key frames only: the mean shows its share too
        report["fps_mean"] = float(1.0 / np.mean(times))
        if detector.verifier is not None:
            plain = detector.with_nms(detector.nms_method, verify=False)
            t0 = frame_times(plain, fs.forces, fps_frames)
            report["fps_without_verifier"] = float(1.0 / np.median(t0))
            report["fps_mean_without_verifier"] = float(1.0 / np.mean(t0))
    if detector.verifier is not None:
        report["verifier"] = verifier_summary(detector, fs)
    report["n_frames"] = len(fs)
    report["n_boxes"] = int(sum(len(b) for b in fs.boxes))
    # the pick-up protocol's figures use each grasp's grip reference; the speed figures
    # above are of single frames (a grip is read once per grasp)
    report["pickup"] = fs.meta.get("pickup") if fs.grips is not None else None
    report["nms_method"] = detector.nms_method
    report["nms_threshold"] = detector.nms_threshold
    if detector.frame_class and not detector.alternatives:
        # the multi-label convention of YOLOv5's validation: each box once more with the
        # runner-up class at its own confidence (a separate figure; the numbers above
        # are single-label)
        alt = detector.with_nms(detector.nms_method, alternatives=True)
        da = [d.to_boxset() for d in alt.detect_batch(fs.forces, grips=fs.grips)]
        ma = evaluate_detections(truths, da, fs.class_names, score_threshold=score_threshold)
        report["multi_label"] = {"map50": ma.map50, "map50_95": ma.map50_95}
    if study_nms:
        report["nms"] = nms_study(detector, multi if multi is not None else fs, score_threshold)
    return report, truths, dets


def verifier_summary(detector: Detector, fs: FrameSet) -> dict:
    """How the line-profile verifier acts on the hex-key and Torx-key frames of ``fs``:
    how many it decides, why it leaves the rest to the network (its gates), how often
    its own call (the sign of its log-likelihood ratio, before the detector combines it
    with the network's score) is right on those it decides, and its median time per
    call and per decided call [us], after one untimed warm-up call (the first call
    compiles its kernels), and how many decided calls that should have been refitted
    (a grip's; every one with ``detector.verify_exact``) kept the table's ratio
    because the refit failed (``refit_fallbacks``).
    With grip references (``fs.grips``) the calls are those the detector makes on them:
    on the grip's tared mean, with its noise and the key ends fitted; with
    ``detector.verify_exact`` the single-frame calls are the held-key refit's."""
    n, gated, right, decided, times, decided_times = 0, {}, 0, 0, [], []
    fallbacks = 0  # decided calls whose exact refit failed (the table's ratio stood)
    exact = detector.verify_exact
    clock = time.perf_counter
    grips = getattr(fs, "grips", None)
    if grips is None:
        grips = (None,) * len(fs.forces)

    def call_of(f, grip):
        if grip is None:
            return detector._frame_call(f)
        return detector._grip_call(detector._checked_grip(grip))

    keys = [
        (f, obj, g)
        for f, obj, g in zip(fs.forces, fs.objects, grips)
        if obj in ("hex_key", "star_key")
    ]
    if keys:
        call_of(keys[0][0], keys[0][2])  # warm-up: not timed, not counted
    for f, obj, grip in keys:
        n += 1
        t0 = clock()
        call = call_of(f, grip)
        times.append(clock() - t0)
        if not call.applies:
            gated[call.reason] = gated.get(call.reason, 0) + 1
            continue
        decided += 1
        decided_times.append(times[-1])
        fallbacks += (grip is not None or exact) and call.exact is None
        right += (call.log_ratio > 0) == (obj == "hex_key")
    return {
        "weight": detector.verify_weight,
        "key_frames": n,
        "decided": decided,
        "gated": gated,
        "accuracy_decided": right / decided if decided else float("nan"),
        "us_per_call": float(np.median(times) * 1e6) if times else float("nan"),
        "refit_fallbacks": int(fallbacks),
        # the exact refit runs on the decided frames only: their own median
        "us_per_decided_call": (
            float(np.median(decided_times) * 1e6) if decided_times else float("nan")
        ),
    }


def plot_pr_curves(truths, dets, class_names, path, title: str = "") -> None:
    """Write the per-class PR curves at IoU 0.5 (COCO-interpolated) as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..metrics import RECALL_POINTS

    curves = pr_curves(truths, dets, class_names)
    fig, ax = plt.subplots(figsize=(6, 4.5), dpi=110)
    for c in curves:
        ax.plot(RECALL_POINTS, c.interpolated, label=f"{c.class_name} (AP50 {c.ap:.3f})")
    ax.set_xlabel("recall")
    ax.set_ylabel("precision")
    ax.set_xlim(0, 1.01)
    ax.set_ylim(0, 1.01)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title(title or "tactile detector, PR at IoU 0.5")
    fig.tight_layout()
    from ..._io import save_figure

    save_figure(fig, path)
    plt.close(fig)


#: The confused pair: (object, contact surface) of the hex-key edge and the Torx lobe.
HEX_TORX_PAIR = (("hex_key", "long_arm_edge"), ("star_key", "long_arm_lobe"))


def _pair_samples(seed: int, n: int | None) -> list[dict]:
    """The test split's samples of the :data:`HEX_TORX_PAIR` surfaces (seeded as in
    :func:`~.data.simulate_frames`), or ``n`` of them drawn from seed ``(seed, 11)``."""
    from .data import sweep_samples

    surf = dict(HEX_TORX_PAIR)
    samples = [
        smp
        for smp in sweep_samples("test", seed=seed, objects=tuple(surf))
        if smp["surface"] == surf[smp["object"]]
    ]
    if n is not None:
        rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(11,)))
        pick = np.sort(rng.choice(len(samples), size=min(int(n), len(samples)), replace=False))
        samples = [samples[i] for i in pick]
    return samples


def hex_torx_oracle(seed: int = 1, n: int | None = None, noise: float | None = None) -> dict:
    """Pose-known separability of the hex-key edge and the Torx-key lobe frames.

    For each test-split sample of those two surfaces (seeded as in
    :func:`~.data.simulate_frames`), the noisy frame ``F`` is compared with the ideal
    frames ``I_h``, ``I_s`` (no sensor faults) of the hex edge and the Torx lobe at the
    same offset, angle, lateral shift, load, gravity share and torsion (each key with
    its own mass): the class is the one with the smaller
    ``sum((F - I)^2 / var)`` over the valid taxels, ``var = ((noise^2 + offset^2) FS^2
    + (gain^2 + crosstalk^2) I^2)`` per channel (``FS`` the channel's full scale). The
    test is an upper bound for a classifier that must also find the pose; it is done
    on all channels, on the normal force alone, on the shear alone, and with both
    hypotheses given the true key's gravity load (no mass cue).

    Returns:
        ``{"n", "accuracy": {"all", "normal", "shear", "same_mass"}, "median_margin"}``
        (margin: the wrong hypothesis' weighted SSE minus the right one's, all channels).
    """
    from dataclasses import replace as _replace

    from tactile_grasp.objects import OBJECT_NAMES, get_object
    from tactile_grasp.sensor import get_faults, get_pad

    from .data import _render

    pad = get_pad("fingertip_16x16")
    faults = get_faults("default")
    if noise is not None:
        faults = _replace(faults, noise=float(noise))
    objects = tuple(o for o, _ in HEX_TORX_PAIR)
    samples = _pair_samples(seed, n)
    index = {name: i for i, name in enumerate(OBJECT_NAMES)}
    fs = np.array([pad.shear_range, pad.shear_range, pad.normal_range])
    a_var = (faults.noise**2 + faults.offset_std**2) * fs**2
    b_var = faults.gain_std**2 + faults.crosstalk**2
    hits = {"all": 0, "normal": 0, "shear": 0, "same_mass": 0}
    margins = []
    for smp in samples:
        f, _, _ = _render(smp, pad, faults, index)
        ok = ~np.isnan(f).any(axis=-1)
        true_mass = get_object(smp["object"]).mass
        sse = {k: {} for k in hits}
        for obj, sname in HEX_TORX_PAIR:
            hyp = {**smp, "object": obj, "surface": sname}
            for key, mass in (("own", None), ("same_mass", true_mass)):
                ideal = _render(hyp, pad, None, index, mass=mass)[0]
                r = ((f - ideal) ** 2 / (a_var + b_var * ideal**2))[ok]
                if key == "own":
                    sse["all"][obj] = r.sum()
                    sse["normal"][obj] = r[:, 2].sum()
                    sse["shear"][obj] = r[:, :2].sum()
                else:
                    sse["same_mass"][obj] = r.sum()
        for key in hits:
            hits[key] += min(sse[key], key=sse[key].get) == smp["object"]
        other = objects[1] if smp["object"] == objects[0] else objects[0]
        margins.append(sse["all"][other] - sse["all"][smp["object"]])
    m = max(len(samples), 1)
    return {
        "n": len(samples),
        "accuracy": {k: v / m for k, v in hits.items()},
        "median_margin": float(np.median(margins)) if margins else float("nan"),
    }


#: :func:`hex_torx_bound`'s offset integral: every prior bin is first scored at its
#: centre; the bins within ``BOUND_REFINE_WITHIN`` of the best centre's log-likelihood
#: (at least the ``BOUND_REFINE_TOP`` best) are averaged over ``BOUND_COARSE_POINTS``
#: points (midpoint rule), and those whose log-likelihood's second differences over
#: those points exceed ``BOUND_SMOOTH`` over ``BOUND_BIN_POINTS`` (0.024 mm apart in a
#: 1 mm bin; the likelihood's narrowest peaks, where a key's end lies on the pad, are
#: about 0.03-0.1 mm wide, away from the ends it spans millimetres); the other bins
#: count with their centre's value, below ``exp(-BOUND_REFINE_WITHIN)`` of the best.
#: Limitations: a narrow peak far off its bin's centre, whose centre value lies more
#: than ``BOUND_REFINE_WITHIN`` below the best's and outside the top bins, and one on a
#: smooth plateau that the 5 points straddle, are not seen (the review's synthetic
#: case: off by up to 9.8 in log-likelihood). On 23 real frames of seed 1 (key ends and
#: the closest calls) the rule agreed with 81 points a bin to 0.26 in log ratio and
#: changed no call.
BOUND_REFINE_WITHIN = 20.0
BOUND_REFINE_TOP = 3
BOUND_COARSE_POINTS = 5
BOUND_SMOOTH = 1.0
BOUND_BIN_POINTS = 41


def offset_prior_bins(obj: str, surface: str, step: float = 2e-3) -> np.ndarray:
    """(k, 2) the intervals [m] the test split draws a surface's offsets from, each
    equally likely: a midpoint between consecutive training-grid offsets plus a uniform
    jitter of ``step / 4`` either way (:func:`~.data.sweep_samples`; ``step`` its
    default)."""
    from tactile_grasp.objects import get_object

    grid = np.asarray(get_object(obj).contact_surface(surface).offsets(step), dtype=float)
    mids = 0.5 * (grid[:-1] + grid[1:])
    return np.stack([mids - 0.25 * step, mids + 0.25 * step], axis=1)


def _bound_log_like(log_like, bins: np.ndarray, bin_points: int = BOUND_BIN_POINTS):
    """``(log p, best offset, its log-likelihood)``: the log of the prior-averaged
    likelihood over the equally likely ``bins`` (k, 2) [m] of ``log_like(offset)``
    (module constants above), the best offset scored [m] and its value."""
    from scipy.special import logsumexp

    centres = bins.mean(axis=1)
    lc = np.array([log_like(float(c)) for c in centres])
    order = np.argsort(-lc)
    refine = set(order[:BOUND_REFINE_TOP].tolist())
    refine |= set(np.flatnonzero(lc >= lc.max() - BOUND_REFINE_WITHIN).tolist())
    per_bin = lc.copy()  # log of the bin's mean likelihood
    best, best_d = lc[order[0]], float(centres[order[0]])
    for k in sorted(refine):
        a, b = bins[k]
        for m in (BOUND_COARSE_POINTS, bin_points):
            pts = a + (np.arange(m) + 0.5) * (b - a) / m
            lp = np.array([log_like(float(d)) for d in pts])
            if np.abs(np.diff(lp, 2)).max() <= BOUND_SMOOTH:
                break  # no sharper feature than the points resolve
        per_bin[k] = float(logsumexp(lp) - np.log(pts.size))
        if lp.max() > best:
            best, best_d = float(lp.max()), float(pts[int(np.argmax(lp))])
    return float(logsumexp(per_bin) - np.log(len(bins))), best_d, float(best)


def hex_torx_bound(
    seed: int = 1,
    n: int | None = None,
    noise: float | None = None,
    *,
    progress: bool = False,
) -> dict:
    """Bayes accuracy of the hex-edge / Torx-lobe call when the grasp offset is unknown.

    :func:`hex_torx_oracle` knows everything but the noise. A detector frame does not
    give the grasp's offset ``d`` from the COG, which sets the torsion ``m g d / 2``
    and, near a key's end, where the line stops. This test knows each sample's angle,
    lateral shift and normal load, and integrates ``d`` out over the test split's own
    prior for each key (its own mass, its own offset bins:
    :func:`offset_prior_bins`): ``p(F | key) = mean over bins of the bin-averaged
    p(F | key, d)``. The classifier that picks the larger is the Bayes classifier of
    that information on the test split's distribution. So, up to the approximations
    below, no detector that labels these frames hex key or Torx key (one of the two)
    can be right more often, least of all one that must also find the angle, the
    shift and the load.

    Likelihood: the sensor model of :class:`tactile_grasp.sensor.FaultConfig` at the
    frame's temperature (the reference) and time 0, over the valid taxels. The ideal
    frame with the preset's crosstalk applied (deterministic) is read with independent
    Gaussian static offsets, gains and white noise per taxel and channel, so each
    reading is Gaussian with variance ``(noise^2 + offset^2) FS^2 + gain^2 I^2``
    (``I`` the crosstalked ideal force): an exact marginal, up to saturation (unreached
    at these loads) and the dead taxels (left out, as the sensor flags them). The
    integral over ``d``: :func:`_bound_log_like` (55-180 renders per hypothesis and
    frame).

    Recorded (``tactile_grasp/data/detector_default.md``), 240 frames per seed: right
    on 0.954 / 0.983 / 0.967 / 0.950 / 0.958 on seeds 1 / 2 / 3 / 5 / 9 (offset
    known: 0.983 / 0.992 / 0.988 / 0.979 / 0.988), about 5 minutes a seed here. Every
    hex- or star-key frame of the test split is one box and half of them are edges
    or lobes, so on the whole split a detector of that kind swaps hex and Torx on at
    least half this test's error rate of the key detections (``confusion_floor``;
    a sample of ``n < 240`` frames only estimates it).

    Returns:
        ``{"n", "accuracy": {"offset_unknown", "offset_known", "hex_key",
        "star_key"}, "confusion_floor", "samples": [{"object", "offset", "log_ratio",
        "known_log_ratio", "offset_fit": {key: best offset}}]}`` (``log_ratio``:
        ``log p(F | hex) - log p(F | star)``, offset unknown; ``hex_key`` /
        ``star_key``: the offset-unknown accuracy on that key's frames;
        ``confusion_floor``: half the offset-unknown error rate).
    """
    import sys
    from dataclasses import replace as _replace

    from tactile_grasp._arrays import neighbour_sum
    from tactile_grasp.objects import OBJECT_NAMES
    from tactile_grasp.sensor import get_faults, get_pad

    from .data import _render

    if n is not None and (isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1):
        raise InputError("n", n, "a number of samples >= 1, or None for all")
    pad = get_pad("fingertip_16x16")
    faults = get_faults("default")
    if noise is not None:
        faults = _replace(faults, noise=check_nonnegative("noise", noise))
    samples = _pair_samples(seed, n)
    index = {name: i for i, name in enumerate(OBJECT_NAMES)}
    full = np.array([pad.shear_range, pad.shear_range, pad.normal_range])
    a_var = max(faults.noise**2 + faults.offset_std**2, 1e-12) * full**2
    c = faults.crosstalk
    bins = {obj: offset_prior_bins(obj, sname) for obj, sname in HEX_TORX_PAIR}

    def frame_log_like(f, ok, hyp):
        ideal = _render(hyp, pad, None, index)[0].astype(float)
        ideal = ideal + c * np.stack([neighbour_sum(ideal[..., k]) for k in range(3)], -1)
        var = a_var + faults.gain_std**2 * ideal**2
        return -0.5 * float(((f - ideal) ** 2 / var + np.log(var))[ok].sum())

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(samples), desc="hex/Torx bound", file=sys.stderr, unit="frame")
    rows = []
    try:
        for smp in samples:
            f = _render(smp, pad, faults, index)[0].astype(float)
            ok = ~np.isnan(f).any(axis=-1)
            row = {"object": smp["object"], "offset": float(smp["offset"]), "offset_fit": {}}
            marg, known = {}, {}
            for obj, sname in HEX_TORX_PAIR:
                hyp = {**smp, "object": obj, "surface": sname}
                known[obj] = frame_log_like(f, ok, hyp)
                marg[obj], row["offset_fit"][obj], _ = _bound_log_like(
                    lambda d, hyp=hyp, f=f, ok=ok: frame_log_like(f, ok, {**hyp, "offset": d}),
                    bins[obj],
                )
            (h, _), (s, _) = HEX_TORX_PAIR
            row["log_ratio"] = marg[h] - marg[s]
            row["known_log_ratio"] = known[h] - known[s]
            rows.append(row)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()

    def acc(key, objs):
        sub = [r for r in rows if r["object"] in objs]
        if not sub:
            return float("nan")
        return float(np.mean([(r[key] > 0) == (r["object"] == h) for r in sub]))

    (h, _), (s, _) = HEX_TORX_PAIR
    unknown = acc("log_ratio", (h, s))
    return {
        "n": len(rows),
        "accuracy": {
            "offset_unknown": unknown,
            "offset_known": acc("known_log_ratio", (h, s)),
            h: acc("log_ratio", (h,)),
            s: acc("log_ratio", (s,)),
        },
        "confusion_floor": 0.5 * (1.0 - unknown),
        "samples": rows,
    }
