"""``tactile-grasp eval detector``: the detector on a fresh simulated test set.

The test set comes from the simulator sweep's ``test`` split
(:func:`tactile_grasp.perception.detector.data.simulate_frames`): offsets off the
training grid (>= 0.5 mm from every training offset), random angles and loads, and
noise seeds from the ``test`` seed stream (never used in training, for any seed).
Prints mAP@0.5, mAP@[.5:.95], precision, recall, F1 at ``--score-threshold``, batch-1
frames/s on one thread, per-class figures, the confusion matrix, the hex/star-key
confusion and the hard- vs soft-NMS recall on multi-contact frames. With the
line-profile verifier on (the default; ``--no-verify`` turns it off) it also prints
what the verifier's own call decided on the hex/Torx-key frames (before it is combined
with the network's score; the figures above are the combined detector's), its time
per call and the frames/s without it, measured in the same run. The NMS study uses
``--multi-n`` dedicated frames, ``min(240, --n)`` by default.

``--grip-frames K`` evaluates the pick-up protocol instead of single frames: each
pinched sample is read by one sensor as a pick-up reads it (``--tare-frames`` unloaded
frames, ``K`` grip frames with the support still carrying the weight, then the frame
with its load; :func:`~tactile_grasp.perception.detector.data.simulate_frames`), and
the detector gets each frame's grip reference (``Detector.detect(frame, grip=)``: the
hex/Torx call from the grip's tared mean). The speed figures and the NMS study stay
single-frame.

``--exact-verifier`` (single frames): the verifier refits the key frames it decides
with the simulator's frames of a held key, its weight's share and a fitted grasp
offset's torsion included (``Detector.pretrained().with_nms(verify_exact=True)``);
about 0.2 s a decided frame, which the speed figures then include.
"""

from __future__ import annotations

import math

from . import CommandResult
from ._args import keeps_line_tables

HELP = "evaluate the contact detector on fresh off-grid simulated frames"

#: Multi-contact frames of the NMS study when ``--multi-n`` is not given (fewer when
#: ``--n`` is smaller: ``min(MULTI_N, --n)``).
MULTI_N = 240

TARGETS = {
    "map50": 0.97,
    "precision": 0.97,
    "recall": 0.97,
    "hex_star_confusion": 0.02,
    "fps": 2000,
}


def add_arguments(parser) -> None:
    parser.add_argument("--seed", type=int, default=1, help="test-set seed (default 1)")
    parser.add_argument("--n", type=int, default=700, help="test frames (default 700)")
    parser.add_argument(
        "--noise",
        type=float,
        default=None,
        metavar="FRACTION",
        help="white-noise std, a fraction of full scale in [0, 1) (default: the --faults "
        "preset's, 0.02 for default; with the default faults, the noise weights trained "
        "with train detector --noise record)",
    )
    parser.add_argument("--coco-out", metavar="DIR", help="write gt.json and detections.json")
    parser.add_argument(
        "--weights",
        metavar="PT",
        help="a shipped variant (default, the targets' weights; robust: trained on any hand "
        "orientation and sensor quality) or a checkpoint file",
    )
    parser.add_argument(
        "--score-threshold",
        type=float,
        default=0.5,
        metavar="S",
        help="detection confidence in [0, 1] at which precision, recall, F1, the confusion "
        "and the NMS study's recall are counted (default 0.5; mAP uses every score)",
    )
    from tactile_grasp.perception.nms import NMS_METHODS

    parser.add_argument(
        "--nms",
        default=None,
        help=f"NMS method override: {', '.join(NMS_METHODS)} (default: the weights' own)",
    )
    parser.add_argument(
        "--multi-n",
        type=int,
        default=None,
        metavar="K",
        help="multi-contact frames (>= 2 boxes, off-grid, fresh seeds) for the hard vs soft NMS "
        f"study (default: min({MULTI_N}, --n), {MULTI_N} for the default --n; 0: off)",
    )
    parser.add_argument(
        "--no-verify",
        action="store_true",
        help="the network's hex/Torx call alone (no line-profile verifier)",
    )
    parser.add_argument(
        "--exact-verifier",
        action="store_true",
        help="single frames: the verifier refits the key frames it decides with the "
        "simulator's frames of a held key (about 0.2 s a decided frame; off by default)",
    )
    parser.add_argument(
        "--grip-frames",
        type=int,
        default=0,
        metavar="K",
        help="the pick-up protocol: K >= 2 pre-lift grip frames per pinched sample, whose "
        "tared mean decides hex key against Torx key (default 0: single frames)",
    )
    parser.add_argument(
        "--tare-frames",
        type=int,
        default=None,
        metavar="K",
        help="unloaded frames of the pick-up protocol's tare (default 100; needs --grip-frames)",
    )
    parser.add_argument(
        "--gravity",
        default="held",
        choices=("held", "none", "any"),
        help="in-plane gravity share of the pinched test frames: held (level tool, vertical "
        "pads: the protocol the targets are set on), none (no tangential load: the tool "
        "still supported, or the pads horizontal), any (random hand orientations). "
        "Default held",
    )
    parser.add_argument(
        "--faults",
        default="default",
        choices=("none", "default", "harsh"),
        help="sensor fault preset of the test frames (default: default, the protocol the "
        "targets are set on; none: the ideal sensor)",
    )
    parser.add_argument(
        "--pad",
        metavar="NAME|FILE.json",
        help="the pad the test frames are simulated on: a preset or a pad file (JSON of "
        "TactilePad.to_dict()) of the weights' geometry (default: the pad the weights "
        "were trained on, as they record it)",
    )
    from ._args import add_line_table_argument

    add_line_table_argument(parser)
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def _unlike(made_for, pad) -> list[str] | None:
    """How ``pad`` differs from the pad ``made_for()`` returns (the weights'
    ``trained_pad``, a table's ``pad_model``; None where it records none), the
    simulator's oversampling aside (:meth:`TactilePad.differences`)."""
    from tactile_grasp.exceptions import CheckpointError

    try:
        ref = made_for()
    except CheckpointError:
        return None
    return ref.differences(pad, skip=("oversample",))


def _pad_for(det, flag_value):
    """The pad to simulate the test frames on: ``--pad`` (of the weights' geometry),
    else the one the weights were trained on (:meth:`Detector.trained_pad`)."""
    from ._args import pad_of

    if flag_value is None:
        return det.trained_pad()
    pad = pad_of("--pad", flag_value)
    if not det.fits(pad):
        from tactile_grasp.exceptions import InputError

        d = det.pad
        raise InputError(
            "--pad",
            flag_value,
            f"a pad of the weights' geometry, {d['rows']}x{d['cols']} taxels at "
            f"{d['pitch_m'] * 1e3:g} mm ('{d['name']}'), not {pad.rows}x{pad.cols} at "
            f"{pad.pitch * 1e3:g} mm (train weights for it: tactile-grasp train detector "
            "--pad FILE.json)",
        )
    return pad


def default_multi_n(n: int) -> int:
    """The NMS study's frames when ``--multi-n`` is not given: ``min(MULTI_N, n)``."""
    return min(MULTI_N, n)


@keeps_line_tables  # its --line-table is for this command only
def run(args) -> CommandResult:
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.perception.detector.data import (
        TARE_FRAMES,
        simulate_frames,
        sweep_samples,
    )
    from tactile_grasp.perception.detector.evaluate import evaluate_detector, multi_contact_frames
    from tactile_grasp.perception.metrics import write_coco

    from ._args import check_choice, check_count, check_fraction, check_output_dir, check_range

    if args.n < 1:
        raise InputError("--n", args.n, "a positive number of frames")
    from ._args import check_seed

    check_seed("--seed", args.seed)
    if args.noise is not None:
        check_fraction("--noise", args.noise, "of full scale")
    check_range("--score-threshold", args.score_threshold, 0.0, 1.0)  # before the frames
    if args.nms is not None:
        from tactile_grasp.perception.nms import NMS_METHODS

        check_choice("--nms", args.nms, NMS_METHODS)
    from ._args import check_table_pad, detector_of, detector_with_table, register_table_of

    line_table = getattr(args, "line_table", None)
    table = register_table_of("--line-table", line_table)
    det = detector_of("--weights", args.weights)
    if not args.no_verify:  # the table's verifier, for the weights' pad
        det = detector_with_table("--line-table", line_table, table, det)
    else:
        check_table_pad("--line-table", line_table, table, det.pad, "the weights' pad")
    pad = _pad_for(det, getattr(args, "pad", None))
    # the white noise: --noise, else the one the weights were trained at when they
    # record one (train detector --noise: the user's sensor), else the preset's
    noise = args.noise
    if noise is None and args.faults == "default":
        noise = det.trained_noise
    multi_n = default_multi_n(args.n) if args.multi_n is None else args.multi_n
    check_count("--multi-n", multi_n, minimum=0, what="0: no multi-contact study")
    if args.coco_out is not None:
        check_output_dir("--coco-out", args.coco_out)
    if args.grip_frames != 0:
        check_count("--grip-frames", args.grip_frames, minimum=2, what="0: single frames")
        if args.no_verify:
            raise InputError(
                "--grip-frames",
                args.grip_frames,
                "0 with --no-verify (the grip's frames only feed the verifier)",
            )
    if args.gravity != "held" and args.grip_frames:
        raise InputError(
            "--gravity", args.gravity, "held with --grip-frames (the pick-up protocol)"
        )
    if args.tare_frames is not None:
        check_count("--tare-frames", args.tare_frames, minimum=2, what="the tare's unloaded frames")
        if not args.grip_frames:
            raise InputError(
                "--tare-frames",
                args.tare_frames,
                "--grip-frames K with it (single frames have no tare)",
            )
    tare_frames = TARE_FRAMES if args.tare_frames is None else args.tare_frames
    available = len(sweep_samples("test", seed=args.seed))
    if args.n > available:
        raise InputError("--n", args.n, f"at most {available}, the test split's samples")
    from tactile_grasp.objects import OBJECT_NAMES as catalogue

    if tuple(catalogue) != det.class_names:  # before minutes of simulation
        from tactile_grasp.exceptions import CheckpointError

        raise CheckpointError(
            f"detector classes {list(det.class_names)} differ from the catalogue's "
            f"{list(catalogue)}"
        )
    if args.nms is not None:
        det = det.with_nms(args.nms)
    if args.exact_verifier:
        if args.no_verify:
            raise InputError("--exact-verifier", True, "not with --no-verify")
        if args.grip_frames:
            raise InputError(
                "--exact-verifier",
                True,
                "single frames only (a grip's call is always refitted, without friction)",
            )
        det = det.with_nms(det.nms_method, verify_exact=True)
    if args.no_verify:
        det = det.with_nms(det.nms_method, verify=False)
    fs = simulate_frames(
        "test",
        seed=args.seed,
        n_frames=args.n,
        pad=pad,
        noise=noise,
        progress=not args.no_progress,
        grip_frames=args.grip_frames,
        tare_frames=tare_frames,
        gravity=args.gravity,
        faults=args.faults,
    )
    multi = None
    if multi_n > 0:
        multi = multi_contact_frames(
            args.seed,
            multi_n,
            noise,
            pad=pad,
            progress=not args.no_progress,
        )
    rep, truths, dets = evaluate_detector(
        det, fs, score_threshold=args.score_threshold, multi=multi, study_nms=multi_n > 0
    )
    rep["seed"] = args.seed
    rep["exact_verifier"] = bool(args.exact_verifier)
    rep["multi_n"] = multi_n
    from tactile_grasp.sensor import get_faults

    rep["noise"] = noise if noise is not None else get_faults(args.faults).noise
    rep["weights"] = args.weights or "default"
    rep["pad"] = pad.name
    rep["gravity"] = args.gravity
    rep["faults"] = args.faults
    # what the weights and their verifier's table were made for, against the frames'
    # pad (a pad of the weights' geometry but another elastomer reads otherwise)
    rep["pad_unlike_trained"] = _unlike(det.trained_pad, pad)
    vt = det.verifier.table if det.verifier is not None else None
    rep["verifier_table_pad"] = None if vt is None else vt.pad.get("name")
    rep["pad_unlike_table"] = None if vt is None else _unlike(vt.pad_model, pad)
    if args.coco_out is not None:
        g, d = write_coco(args.coco_out, truths, dets, fs.class_names, det.shape)
        rep["coco"] = {"gt": str(g), "detections": str(d)}
    rep["targets_met"] = {  # None: not measured (no key box for the confusion: a NaN)
        k: None
        if math.isnan(rep[k])
        else (rep[k] <= v if k == "hex_star_confusion" else rep[k] >= v)
        for k, v in TARGETS.items()
    }
    pick = rep.get("pickup")
    lines = [
        f"detector on {rep['n_frames']} fresh frames ({rep['n_boxes']} boxes), seed {args.seed}, "
        f"noise {rep['noise']:g} FS, score >= {args.score_threshold}"
        + (
            f"; pick-up protocol: the hex/Torx call from {pick['grip_frames']} pre-lift grip "
            f"frames tared by {pick['tare_frames']} unloaded ones (speed and NMS figures: "
            "single frames)"
            if pick
            else "; single frames"
            + ("; exact verifier (held-key refit)" if args.exact_verifier else "")
        )
        + (f"; gravity {args.gravity}" if args.gravity != "held" else "")
        + (f"; faults {args.faults}" if args.faults != "default" else "")
        + (f"; weights {args.weights}" if args.weights not in (None, "default") else "")
        + (f"; pad {pad.name}" if pad.name != "fingertip_16x16" else ""),
        *(
            [
                f"note: pad {pad.name} is not the pad the weights were trained on "
                f"({'; '.join(rep['pad_unlike_trained'])}); train detector --pad makes weights "
                "for it"
            ]
            if rep["pad_unlike_trained"]
            else []
        ),
        *(
            [
                f"note: the verifier's line table is of pad {rep['verifier_table_pad']}, not "
                f"{pad.name} ({'; '.join(rep['pad_unlike_table'])}); train verifier --pad "
                "and --line-table give it the pad's own"
            ]
            if rep["pad_unlike_table"]
            else []
        ),
        f"mAP@0.5 {rep['map50']:.4f}   mAP@[.5:.95] {rep['map50_95']:.4f}   precision "
        f"{rep['precision']:.4f}   recall {rep['recall']:.4f}   F1 {rep['f1']:.4f}",
        "95 % intervals (frame bootstrap; Wilson on the key frames for the confusion): "
        + "   ".join(
            (
                f"{k} {rep[k + '_ci95'][0]:.4f}-{rep[k + '_ci95'][1]:.4f}"
                if not math.isnan(rep[k + "_ci95"][0])
                else f"{k} n/a"
            )
            for k in ("map50", "precision", "recall", "f1", "hex_star_confusion")
        ),
        *(
            [
                f"multi-label (YOLOv5 convention: + runner-up class) mAP@0.5 "
                f"{rep['multi_label']['map50']:.4f}   mAP@[.5:.95] "
                f"{rep['multi_label']['map50_95']:.4f} (targets are judged single-label)"
            ]
            if "multi_label" in rep
            else []
        ),
        (
            f"hex/star-key confusion {100 * rep['hex_star_confusion']:.2f} %"
            if not math.isnan(rep["hex_star_confusion"])
            else "hex/star-key confusion n/a (no detection matched a hex- or star-key box)"
        )
        + f"   batch-1 "
        f"{rep['fps']:.0f} frames/s (1 thread, NMS {det.nms_method}; mean-time "
        f"{rep.get('fps_mean', float('nan')):.0f})",
        *(
            [
                f"line-profile verifier (weight {vs['weight']:g}), its own call before it is "
                f"combined with the network's: decided {vs['decided']} of "
                f"{vs['key_frames']} hex/Torx-key frames, its own call right on "
                f"{100 * vs['accuracy_decided']:.1f} % of those, gated "
                + (", ".join(f"{k} {n}" for k, n in vs["gated"].items()) or "none")
                + f"; {vs['us_per_call']:.0f} us per call, "
                f"{vs['us_per_decided_call']:.0f} per decided call "
                "(medians, after a warm-up call); "
                f"the detector without it "
                f"{rep.get('fps_without_verifier', float('nan')):.0f} frames/s (mean-time "
                f"{rep.get('fps_mean_without_verifier', float('nan')):.0f})"
            ]
            if (vs := rep.get("verifier"))
            else []
        ),
        f"{'class':<18} {'AP50':>7} {'AP':>7} {'P':>7} {'R':>7} {'n_gt':>6}",
    ]
    for name, v in rep["per_class"].items():
        lines.append(
            f"{name:<18} {v['ap50']:7.4f} {v['ap50_95']:7.4f} {v['precision']:7.4f} "
            f"{v['recall']:7.4f} {v['n_gt']:6d}"
        )
    nm = rep.get("nms", {})
    if nm.get("n_frames"):
        lines.append(
            f"multi-contact frames ({nm['n_frames']}, {nm['n_boxes']} boxes): recall@thr / all kept / AP50"
        )
        for k, v in nm.items():
            if isinstance(v, dict):
                lines.append(
                    f"  {k:<11} {v['recall']:.4f} / {v['recall_all_kept']:.4f} / {v['ap50']:.4f}"
                )
    lines.append(
        "targets: "
        + ", ".join(
            f"{k} {'n/a' if ok is None else 'ok' if ok else 'MISSED'}"
            for k, ok in rep["targets_met"].items()
        )
        + (
            " (the targets are set on held frames with the default faults)"
            if args.gravity != "held" or args.faults != "default"
            else ""
        )
    )
    return CommandResult("\n".join(lines), rep)
