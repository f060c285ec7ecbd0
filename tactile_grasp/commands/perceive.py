"""``tactile-grasp perceive FILE``: what the perception and the detector see in recorded
frames.

The frames come from a file (:mod:`tactile_grasp.sensor.recording`): a ``.npz``
recording (``save_frames``, ``simulate --out``) or a bare ``.npy`` force array in N
with its pad named by ``--pad`` (a preset or a pad file ``FILE.json``). Each frame goes
through :func:`tactile_grasp.perception.perceive` (surfaces, edges, contact summary) and,
where the shipped detector's weights are for the frame's pad, through
``Detector.pretrained()`` (contact regions and the object class). One frame is listed
in full, as ``inspect`` lists a simulated one; several give one line each and a count
of the classes detected. ``--png`` draws one frame's picture (surfaces, shear, edges,
detection boxes) or, for several, the load, centre of pressure and detections over
time.
"""

from __future__ import annotations

import sys

import numpy as np

from . import CommandResult
from ._args import keeps_line_tables

NAME = "perceive"
HELP = "show what the perception and the detector see in recorded frames (.npz or .npy)"


def add_arguments(parser) -> None:
    parser.add_argument(
        "file",
        metavar="FILE",
        help="frames: a recording (.npz: simulate --out, tactile_grasp.sensor.recording."
        "save_frames) or a force array (.npy: (rows, cols, 3) or (N, rows, cols, 3) in N, "
        "with --pad)",
    )
    parser.add_argument(
        "--pad",
        default=None,
        metavar="NAME",
        help="the pad of a .npy array: a preset or a pad file FILE.json (TactilePad."
        "to_dict()'s keys, SI units); for a recording, a check of its own pad",
    )
    parser.add_argument(
        "--stream", default=None, metavar="NAME", help="stream of a recording of several"
    )
    parser.add_argument(
        "--frame",
        type=int,
        default=None,
        metavar="K",
        help="only frame K (0 the first, -1 the last; default every frame)",
    )
    parser.add_argument(
        "--period-s",
        type=float,
        default=None,
        metavar="S",
        help="time between the frames of a .npy array [s] (default: every frame at 0 s)",
    )
    parser.add_argument(
        "--crosstalk",
        type=float,
        default=0.0,
        metavar="FRACTION",
        help="the sensor's nearest-neighbour crosstalk, taken out before the perception "
        "(default 0; the simulator's default preset has 0.01)",
    )
    parser.add_argument(
        "--score",
        type=float,
        default=0.5,
        metavar="S",
        help="detector score threshold in [0, 1] (default 0.5)",
    )
    parser.add_argument(
        "--taxel-noise",
        type=float,
        default=None,
        metavar="N",
        help="normal-force noise of one taxel reading [N], for the no-contact test (default: "
        "the simulator's default preset on this pad, its white noise and offset spread "
        "together, 2.2 %% of its normal range)",
    )
    parser.add_argument(
        "--weights",
        metavar="PT",
        default=None,
        help="detector: a shipped variant (default; robust: trained on any hand orientation "
        "and sensor quality, the better choice for frames of another sensor) or a checkpoint",
    )
    parser.add_argument("--no-detect", action="store_true", help="perception only")
    parser.add_argument(
        "--png",
        default=None,
        metavar="FILE",
        help="save a picture (PNG): one frame's perception, or several frames over time",
    )
    from ._args import add_line_table_argument

    add_line_table_argument(parser)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def _check(args):
    from tactile_grasp.exceptions import InputError

    from ._args import check_png_file, check_positive, check_range, pad_of

    pad = None if args.pad is None else pad_of("--pad", args.pad)
    if args.period_s is not None:
        check_positive("--period-s", args.period_s, "s")
        if not str(args.file).lower().endswith(".npy"):
            raise InputError("--period-s", args.period_s, "no period for a recording")
    check_range("--crosstalk", args.crosstalk, 0.0, 0.2)
    if args.taxel_noise is not None:
        check_positive("--taxel-noise", args.taxel_noise, "N")
    check_range("--score", args.score, 0.0, 1.0)
    if args.png is not None:
        check_png_file("--png", args.png)
    if args.weights is not None and args.no_detect:
        raise InputError("--weights", args.weights, "no weights with --no-detect")
    from ._args import register_table_of

    table = register_table_of("--line-table", getattr(args, "line_table", None))
    return pad, table


def _load(args, pad):
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.sensor.recording import load_frames

    try:
        frames = load_frames(args.file, stream=args.stream, pad=pad, period=args.period_s)
    except InputError as exc:
        flag = {"path": "FILE", "stream": "--stream", "pad": "--pad", "period": "--period-s"}
        if exc.argument in flag:
            raise InputError(flag[exc.argument], exc.value, exc.expected, exc.detail) from exc
        raise
    index = list(range(len(frames)))
    if args.frame is not None:
        k = args.frame
        if not -len(frames) <= k < len(frames):
            raise InputError(
                "--frame", k, f"an index in [{-len(frames)}, {len(frames) - 1}] (the file's frames)"
            )
        index = [index[k]]
    return frames, index


def _detector(pad, det, weights=None):
    """``(detector or None, what the summary says of it)``; ``det`` the loaded one, or
    None for ``--no-detect``."""
    if det is None:
        return None, "not run (--no-detect)"
    from tactile_grasp.perception.detector import PRETRAINED

    which = (
        f"the shipped {weights or 'default'} weights"
        if weights is None or weights in PRETRAINED
        else f"the weights {weights}"
    )
    if not det.fits(pad):
        mine = det.pad
        return None, (
            f"not run: {which} are for pad {mine['name']} ({mine['rows']}x"
            f"{mine['cols']} at {mine['pitch_m'] * 1e3:g} mm), these frames are of "
            f"{pad.name} ({pad.rows}x{pad.cols} at {pad.pitch * 1e3:g} mm); train one "
            "for it (tactile-grasp train detector --pad FILE.json)"
        )
    if det.verifier is not None:
        verifier = "hex/Torx verifier on"
    elif not det._verify_wanted:
        verifier = "hex/Torx verifier off (the weights were saved without one)"
    elif det._pair is None:
        verifier = "no hex/Torx verifier (no hex_key and star_key classes)"
    else:
        verifier = "no hex/Torx verifier (no line table for this pad: --line-table)"
    return det, (f"{which} ({det.pad['name']}; classes {', '.join(det.class_names)}; {verifier})")


def _box_text(box) -> str:
    return "(" + ", ".join(f"{float(v):.1f}" for v in box) + ")"


@keeps_line_tables  # its --line-table is for this command only
def run(args) -> CommandResult:
    from tactile_grasp.perception import perceive
    from tactile_grasp.perception.detector.detector import no_contact_reason
    from tactile_grasp.sensor.frame import reading_noise

    from .inspect import describe

    pad, table = _check(args)
    loaded = None
    if not args.no_detect:  # a bad --weights before the frames are read
        from ._args import detector_of

        loaded = detector_of("--weights", args.weights)
    frames, index = _load(args, pad)
    pad = frames[0].pad
    from ._args import check_table_pad, detector_with_table

    line_table = getattr(args, "line_table", None)
    check_table_pad("--line-table", line_table, table, pad, "the frames' pad")
    if loaded is not None and loaded.fits(pad):  # the table's verifier for its weights
        loaded = detector_with_table("--line-table", line_table, table, loaded)
    det, det_text = _detector(pad, loaded, args.weights)
    stream = args.stream or _stream_name(args.file)
    t = [frames[i].timestamp for i in index]
    lines = [
        f"{args.file}: {len(frames)} frame(s) of pad {pad.name} ({pad.rows}x{pad.cols} taxels, "
        f"{pad.pitch * 1e3:g} mm pitch)"
        + (f", stream {stream!r}" if stream else "")
        + (f", {t[0]:.4f}-{t[-1]:.4f} s" if len(index) > 1 else f", frame {index[0]}"),
        f"detector: {det_text}" + (f", score >= {args.score:g}" if det is not None else ""),
    ]
    bar = None
    if len(index) > 1 and not args.no_progress:
        from tqdm import tqdm

        bar = tqdm(total=len(index), desc="perceive", file=sys.stderr, unit="frame", leave=False)
    records, pers, dets = [], [], []
    counts: dict[str, int] = {}
    noise = reading_noise(pad) if args.taxel_noise is None else args.taxel_noise
    for i in index:
        f = frames[i]
        # the perception finds the strongest taxels of any frame, of noise alone too:
        # the detector's no-contact test says whether there is a contact to perceive
        # (without its reading check: load_frames made it)
        idle = no_contact_reason(f.forces, noise)
        per = None if idle else perceive(f, crosstalk=args.crosstalk)
        d = None if det is None or idle else det.detect(f).above(args.score)
        pers.append(per)
        dets.append(d)
        described, surfaces, edges = ([], [], []) if per is None else describe(per)
        tot, cop, n_bad = f.total_force, f.centre_of_pressure, int((~f.valid).sum())
        found = [] if d is None else list(zip(d.names, d.scores, d.boxes))
        for name in {n for n, _, _ in found}:  # frames that name the class, not boxes
            counts[name] = counts.get(name, 0) + 1
        head = (
            f"frame {i} at {f.timestamp:.4f} s: Fn {tot[2]:.3f} N, shear ({tot[0]:.3f}, "
            f"{tot[1]:.3f}) N, "
            + (
                f"centre of pressure ({cop[0] * 1e3:.2f}, {cop[1] * 1e3:.2f}) mm, torsion "
                f"{f.torsion * 1e3:.3f} N·mm, "
                f"{per.segmentation.n_surfaces} surface(s), {len(per.edges.lines)} edge(s)"
                if per is not None and per.in_contact
                else idle or "no contact"
            )
            + (f", {n_bad} invalid taxel(s)" if n_bad else "")
        )
        if len(index) == 1:
            lines.append(head)
            lines += described
            if d is not None and d.reason:
                lines.append(f"  detector: {d.reason}")
            for name, score, box in found:
                lines.append(f"  detected {name} {score:.3f}, box {_box_text(box)} taxels")
        else:
            top = ", ".join(f"{n} {s:.2f}" for n, s, _ in found) or (
                "-" if d is None else (d.reason or "nothing")
            )
            lines.append(f"  {head}; detected: {top}")
        records.append(
            {
                "index": i,
                "timestamp_s": f.timestamp,
                "in_contact": per is not None and per.in_contact,
                "no_contact_reason": idle or None,
                "total_force_N": tot,
                "centre_of_pressure_m": cop,
                "torsion_Nm": f.torsion,
                "invalid_taxels": n_bad,
                "saturated_taxels": int(f.saturated.sum()),
                "n_surfaces": 0 if per is None else per.segmentation.n_surfaces,
                "ridge": "" if per is None else per.ridge,
                "surfaces": surfaces,
                "edges": edges,
                "detections": [
                    {"class": n, "score": float(s), "box_taxel": [float(v) for v in b]}
                    for n, s, b in found
                ],
                "detector_reason": None if d is None else d.reason,
            }
        )
        if bar is not None:
            bar.update()
    if bar is not None:
        bar.close()
    if len(index) > 1:
        n_contact = sum(r["in_contact"] for r in records)
        lines.append(f"in contact: {n_contact} of {len(index)} frames")
        if det is not None:
            lines.append(
                "frames with a detection of: "
                + (", ".join(f"{n} {c}" for n, c in sorted(counts.items())) or "none")
            )
    png = None
    if args.png is not None:
        from ._args import make_parent

        path = make_parent(args.png)
        if len(index) == 1 and pers[0] is None:  # no contact: the frame as it reads
            from tactile_grasp.sensor.plot import save_frame_png

            png = str(save_frame_png(frames[index[0]], path))
        elif len(index) == 1:
            from .inspect import save_inspection_png

            png = str(save_inspection_png(frames[index[0]], pers[0], path, detections=dets[0]))
        else:
            png = str(save_series_png(frames, index, records, path))
        lines.append(f"picture {png}")
    data = {
        "file": str(args.file),
        "stream": stream,
        "pad": pad.to_dict(),
        "n_frames": len(frames),
        "crosstalk": args.crosstalk,
        "taxel_noise_N": noise,
        "detector": {
            "run": det is not None,
            "text": det_text,
            "score_threshold": args.score if det is not None else None,
        },
        "detections_by_class": counts,
        "frames": records,
        "png": png,
    }
    return CommandResult("\n".join(lines), data)


def _stream_name(path) -> str | None:
    """The stream a ``.npz`` file's only stream is called (None for ``.npy``)."""
    if not str(path).lower().endswith(".npz"):
        return None
    import json

    with np.load(path, allow_pickle=False) as z:
        return next(iter(json.loads(str(z["header"]))["streams"]))


def save_series_png(frames, index, records, path):
    """Total normal and shear force, centre of pressure and detections over time."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    t = np.array([frames[i].timestamp for i in index])
    x = t if np.ptp(t) > 0.0 else np.asarray(index, float)
    xlabel = "time [s]" if np.ptp(t) > 0.0 else "frame"
    tot = np.array([r["total_force_N"] for r in records], dtype=float)
    cop = np.array([r["centre_of_pressure_m"] for r in records], dtype=float) * 1e3
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 7.5), sharex=True)
    axes[0].plot(x, tot[:, 2], label="Fn")
    axes[0].plot(x, np.hypot(tot[:, 0], tot[:, 1]), label="|shear|")
    axes[0].set_ylabel("force [N]")
    axes[0].legend(loc="best")
    on = np.array([r["in_contact"] for r in records])
    axes[1].plot(x, np.where(on, cop[:, 0], np.nan), label="x")
    axes[1].plot(x, np.where(on, cop[:, 1], np.nan), label="y")
    axes[1].set_ylabel("centre of pressure [mm]")
    axes[1].legend(loc="best")
    names = sorted({d["class"] for r in records for d in r["detections"]})
    for k, name in enumerate(names):
        pts = [
            (xi, d["score"])
            for xi, r in zip(x, records)
            for d in r["detections"]
            if d["class"] == name
        ]
        axes[2].plot(*zip(*pts), ".", color=plt.get_cmap("tab10")(k % 10), label=name)
    if names:
        axes[2].legend(loc="best", fontsize=8)
    axes[2].set_ylim(0.0, 1.05)
    axes[2].set_ylabel("detection score")
    axes[2].set_xlabel(xlabel)
    fig.suptitle(f"{len(index)} frames of pad {frames[0].pad.name}")
    fig.tight_layout()
    from tactile_grasp._io import save_figure

    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path
