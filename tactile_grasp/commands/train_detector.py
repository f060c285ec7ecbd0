"""``tactile-grasp train detector``: train the tactile contact detector.

Data: ``--data DIR`` (a data set written by ``tactile-grasp dataset``, its ``train``
split) or, without it, the in-process simulator sweep of
:func:`tactile_grasp.perception.detector.data.simulate_frames` (every contact surface
of every catalogue object in 2 mm steps, loads 1/2/4 N, angles 0-75 deg in 15 deg steps,
default sensor faults, noise seeds from ``--seed``; ``--jitter`` jitters the angles
within their bins and shifts tools sideways, ``--n-seeds K`` renders every grid point K
times). After training, a validation set (simulated: off-grid, its own seed stream;
with ``--data``: the data set's ``val`` split, the training grid with other noise
seeds) gives the PR curves written as a PNG. The checkpoint,
a JSON record (command, seed, data, hyper-parameters, loss history, validation
metrics) and a markdown summary are written to ``--out`` and ``--out`` with the
suffixes ``.json`` and ``.md``.
"""

from __future__ import annotations

import shlex
import sys
import time
from pathlib import Path

from . import CommandResult

HELP = "train the tactile contact detector (YOLO-style CNN, soft-NMS)"


def add_arguments(parser) -> None:
    parser.add_argument("--data", metavar="DIR", help="data set directory (default: simulate)")
    parser.add_argument("--epochs", type=int, default=40, help="training epochs (default 40)")
    parser.add_argument(
        "--seed", type=int, default=0, help="seed of data noise and weights (default 0)"
    )
    parser.add_argument(
        "--out",
        default="detector.pt",
        help="checkpoint path (default detector.pt); its record and summary are written "
        "next to it, with the suffixes .json and .md",
    )
    parser.add_argument("--pr-png", metavar="PATH", help="PR-curve PNG (default: next to --out)")
    parser.add_argument("--threads", type=int, default=2, help="torch threads (default 2)")
    parser.add_argument(
        "--batch-size", type=int, default=64, help="frames per training step (default 64)"
    )
    parser.add_argument(
        "--lr",
        type=float,
        default=4e-3,
        help="peak Adam learning rate, cosine-decayed to 5 %% of it over the epochs "
        "(default 0.004)",
    )
    parser.add_argument(
        "--val-n",
        type=int,
        default=400,
        help="validation frames, at most (default 400; 0: no validation and no PR curve)",
    )
    parser.add_argument(
        "--cache",
        metavar="NPZ",
        help="cache of the simulated training frames (read/written; read back, it must "
        "hold the frames of the same --pad, --jitter, --n-seeds, --gravity and --faults; "
        "its frames keep their own seed, --seed then seeds the weights)",
    )
    parser.add_argument("--init", metavar="PT", help="start from this checkpoint (fine-tune)")
    parser.add_argument(
        "--oversample",
        nargs="*",
        default=[],
        metavar="CLASS=K",
        help="see the frames of CLASS K times per epoch (e.g. hex_key=3 star_key=3)",
    )
    parser.add_argument(
        "--jitter",
        action="store_true",
        help="jitter the training angles within their 15 deg bins and shift tools "
        "sideways by up to 0.5 mm (line contacts at every sub-taxel position)",
    )
    parser.add_argument(
        "--n-seeds",
        type=int,
        default=1,
        help="noise seeds (and jitter draws) per training grid point (default 1)",
    )
    parser.add_argument(
        "--gravity",
        default="held",
        choices=("held", "any", "mixed"),
        help="in-plane gravity share of the pinched training frames: held (level tool, "
        "vertical pads: the eval's protocol; the default weights), any (random hand "
        "orientations), mixed (half each; the robust weights). Default held",
    )
    parser.add_argument(
        "--faults",
        default="default",
        choices=("default", "mixed"),
        help="sensor fault preset of the training frames: default, or mixed (each frame's "
        "preset drawn: none 1/5, default 3/5, harsh 1/5; the robust weights). Default default",
    )
    parser.add_argument(
        "--noise",
        type=float,
        default=None,
        metavar="FRACTION",
        help="white-noise std of the simulated frames, a fraction of full scale in [0, 1) "
        "(default: the fault preset's, 0.02): your sensor's; the weights record it, and "
        "their no-contact gate and verifier take it",
    )
    parser.add_argument(
        "--pad",
        metavar="NAME|FILE.json",
        help="the pad to train for: a preset or a pad file (JSON of TactilePad.to_dict(), "
        "SI units), simulated in process (default fingertip_16x16); with --data or a "
        "--cache file the frames' pad, which --pad must match",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def _check_frames_pad(flag: str, where: str, fs, pad, value: str) -> None:
    """Frames read from ``where`` (``--data`` / ``--cache``) must be of the pad that
    ``--pad`` (``value``) named: its geometry, and the whole pad where the frames
    record it (``meta["pad_properties"]``: the weights record that pad, the validation
    frames are simulated on ``--pad``'s)."""
    from tactile_grasp.exceptions import InputError

    have = fs.pad
    same = (int(have["rows"]), int(have["cols"])) == (pad.rows, pad.cols) and abs(
        float(have["pitch_m"]) - pad.pitch
    ) <= 1e-9 * max(pad.pitch, 1.0)
    if not same:
        raise InputError(
            "--pad",
            value,
            f"the pad of the frames in {flag} {where}: '{have['name']}' ({have['rows']}x"
            f"{have['cols']} at {float(have['pitch_m']) * 1e3:g} mm), not {pad.rows}x"
            f"{pad.cols} at {pad.pitch * 1e3:g} mm (leave --pad out to train for theirs)",
        )
    # the whole pad, as the frames record it: a pad file changed since (its range, its
    # elastomer) trained weights for the frames' old pad under the new file's name
    rec = fs.meta.get("pad_properties")
    if isinstance(rec, dict):
        mine = pad.to_dict()
        changed = [k for k in mine if k in rec and rec[k] != mine[k]]
        if changed:
            raise InputError(
                "--pad",
                value,
                f"the pad the frames in {flag} {where} were simulated on, which differs in "
                + ", ".join(f"{k} ({rec[k]!r} there, {mine[k]!r} here)" for k in changed)
                + (
                    " (simulate them again: another --cache file)"
                    if flag == "--cache"
                    else " (render the data set again: tactile-grasp dataset --pad FILE.json)"
                ),
            )


def _check_cache_flags(path: str, fs, args) -> None:
    """A ``--cache`` file read back holds the frames of the flags it was simulated with:
    another ``--jitter``, ``--n-seeds``, ``--gravity`` or ``--faults`` would silently
    train on the cached frames of the old ones."""
    meta = fs.meta
    if meta.get("source") != "simulator":
        return
    want = {
        "jitter": bool(args.jitter),
        "n_seeds": int(args.n_seeds),
        "gravity": args.gravity,
        "faults": args.faults,  # the preset (its white noise: _check_cache_noise)
    }
    have = {**meta}
    if isinstance(have.get("faults"), str):  # "default, noise=0.05": the preset's name
        have["faults"] = have["faults"].split(",")[0]
    changed = [k for k, v in want.items() if k in have and have[k] != v]
    if changed:
        from tactile_grasp.exceptions import InputError

        raise InputError(
            "--cache",
            path,
            "a cache of frames simulated with these flags; it holds "
            + ", ".join(f"{k}={have[k]!r} (asked: {want[k]!r})" for k in changed)
            + " (name another --cache file to simulate them, or give its flags)",
        )


def _check_cache_noise(path: str, fs, faults: str, noise) -> None:
    """A ``--cache`` read back holds frames at the white noise they were simulated with:
    ``--noise`` must be it (the preset's when the cache records none), and a cache at
    another noise than the preset's (under ``--faults mixed``: any recorded noise, the mix's
    presets keep their own) needs ``--noise`` (the weights record it)."""
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.sensor import get_faults

    if fs.meta.get("source") != "simulator":
        return
    recorded = fs.meta.get("noise_fs")
    preset = get_faults(faults).noise if faults != "mixed" else None
    have = recorded if recorded is not None else preset
    if noise is not None and (have is None or abs(float(have) - float(noise)) > 1e-12):
        raise InputError(
            "--noise",
            noise,
            f"the noise of the frames in --cache {path} "
            f"({'the presets of the mix' if have is None else f'{have:g}'}; leave --noise out "
            "or name another --cache file)",
        )
    # the mix's presets keep their own noises without --noise: a recorded one is --noise's
    if noise is None and recorded is not None and (preset is None or recorded != preset):
        raise InputError(
            "--cache",
            path,
            f"frames at the white noise of --noise (they are at {recorded:g}): --noise "
            f"{recorded:g}, or another --cache file",
        )


def _markdown(rec: dict, res, out: Path) -> str:
    """A short human-readable record of how the weights were trained."""
    d = rec.get("data", {})
    cfg = rec.get("train_config", {})
    lines = [
        f"# {out.name}: how it was trained",
        "",
        f"- command: `{rec.get('command', '')}`",
        f"- seed: {rec.get('seed')}",
        f"- data: {d.get('source')} ({d.get('n_frames')} frames; "
        + ", ".join(
            f"{k}={d[k]}"
            for k in ("split", "step_m", "loads_N", "n_seeds", "jitter", "gravity", "faults")
            if k in d
        )
        + ")",
        f"- angles [rad]: {d.get('angles_rad')}",
        *(
            [
                f"- pad: {pp['name']} ({pp['rows']}x{pp['cols']} taxels at "
                f"{pp['pitch_m'] * 1e3:g} mm; {pp})"
            ]
            if isinstance(pp := d.get("pad_properties"), dict)
            else []
        ),
        f"- seed scheme: {d.get('seed_scheme', 'n/a')}",
        f"- epochs {cfg.get('epochs')}, batch {cfg.get('batch_size')}, lr {cfg.get('lr')}, "
        f"threads {cfg.get('threads')}, augment (90 deg rotations) {cfg.get('augment')}, "
        f"oversample {cfg.get('oversample') or 'none'}",
        f"- training time: {res.seconds:.0f} s; final loss {res.history[-1]['loss']:.4f}",
    ]
    v = rec.get("validation")
    if v:
        lines.append(
            f"- validation ({v['data'].get('n_frames')} {_val_frames(v['data'])}): "
            f"mAP@0.5 {v['map50']:.4f}, mAP@[.5:.95] {v['map50_95']:.4f}, "
            f"P {v['precision']:.4f}, R {v['recall']:.4f}, F1 {v['f1']:.4f}"
        )
    return "\n".join(lines) + "\n"


def _val_frames(meta: dict) -> str:
    """What the validation frames were: a data set's 'val' split holds the training
    grid's offsets with noise seeds of its own (``tactile_grasp.dataset.spec``), the
    simulator's validation set off-grid offsets."""
    if meta.get("source") == "store":
        return "frames of the data set's split 'val': the training grid, other noise seeds"
    return "off-grid frames, split 'val'"


def run(args) -> CommandResult:
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.perception.detector.data import FrameSet, load_store, simulate_frames
    from tactile_grasp.perception.detector.evaluate import evaluate_detector, plot_pr_curves
    from tactile_grasp.perception.detector.train import TrainConfig, train_detector

    if args.epochs < 1:
        raise InputError("--epochs", args.epochs, "a positive integer")
    from ._args import check_seed

    check_seed("--seed", args.seed)
    if args.n_seeds < 1:
        raise InputError("--n-seeds", args.n_seeds, "a positive integer")
    from ._args import check_count, check_output_file, check_png_file, check_positive

    check_count("--batch-size", args.batch_size, what="frames per step")
    check_count("--val-n", args.val_n, minimum=0, what="0: no validation")
    check_count("--threads", args.threads, what="torch threads")
    check_positive("--lr", args.lr)
    noise = getattr(args, "noise", None)
    if noise is not None:
        from ._args import check_fraction

        check_fraction("--noise", noise, "of full scale")
        if args.data:
            raise InputError("--noise", noise, "no noise with --data (its frames are rendered)")

    if args.data is not None and not (Path(args.data) / "manifest.json").is_file():
        what = "a file" if Path(args.data).is_file() else "no manifest.json in it"
        if not Path(args.data).exists():
            what = "it does not exist"
        raise InputError(
            "--data", args.data, "a data set directory (tactile-grasp dataset --out DIR)", what
        )
    # the checkpoint, and the record and summary written next to it
    written = (args.out, *(Path(args.out).with_suffix(s) for s in (".json", ".md")))
    for path in written:
        check_output_file("--out", path)
    png = args.pr_png or Path(args.out).with_suffix(".pr.png")
    check_png_file("--pr-png", png)
    if args.cache is not None:  # read when it exists (a read-only one too), else written
        cache = Path(args.cache)
        if cache.is_dir():
            raise InputError("--cache", str(args.cache), "a file path, not an existing directory")
        if not cache.exists():
            check_output_file("--cache", args.cache)
    from ._args import pad_of

    pad = None if getattr(args, "pad", None) is None else pad_of("--pad", args.pad)
    from ._args import check_not_overwriting

    inputs = {"--pad": getattr(args, "pad", None), "--init": args.init, "--cache": args.cache}
    for path in written:
        check_not_overwriting("--out", args.out, path, inputs)  # the record's .json too
    check_not_overwriting("--pr-png", png, png, inputs)
    # the outputs one over another: --out det.json wrote the checkpoint, then its
    # record over it (the weights lost, the command reporting both as written)
    import os

    if Path(args.out).suffix.lower() in (".json", ".md"):
        raise InputError(
            "--out",
            args.out,
            "a checkpoint name not ending in .json or .md (its record and summary are "
            "written next to it with those suffixes), e.g. detector.pt",
        )
    outputs = {os.path.abspath(p) for p in written}
    if os.path.abspath(png) in outputs:
        raise InputError(
            "--pr-png", str(png), "a picture other than the checkpoint, its record or summary"
        )
    if args.cache is not None and not Path(args.cache).exists():  # written after the frames
        if os.path.abspath(args.cache) in outputs | {os.path.abspath(png)}:
            raise InputError(
                "--cache",
                args.cache,
                "a file other than the checkpoint, its record, summary or PR curve",
            )
    if pad is not None and (pad.rows % 2 or pad.cols % 2):  # before minutes of frames
        raise InputError(
            "--pad",
            args.pad,
            f"a pad of even taxel counts (the network halves its grid), not {pad.rows}x{pad.cols}",
        )
    # the flags read before minutes of frames: --oversample, --init
    from tactile_grasp.objects import OBJECT_NAMES
    from tactile_grasp.perception.detector import Detector

    oversample = {}
    for item in args.oversample:
        name, _, k = item.partition("=")
        if not k.isdigit() or int(k) < 1:
            raise InputError("--oversample", item, "CLASS=K with an integer K >= 1")
        if not args.data and not args.cache:  # the simulator's classes: the catalogue
            from tactile_grasp._checks import check_name

            check_name("--oversample", name, OBJECT_NAMES)
        oversample[name] = int(k)
    if args.init:
        from tactile_grasp.exceptions import CheckpointError

        # the frames' pad: --pad, else the simulator's default (with --data or a --cache
        # the frames' own, checked when they are read)
        read = args.data or (args.cache and Path(args.cache).exists())
        early_pad = pad if pad is not None or read else "fingertip_16x16"
        try:
            Detector.load(args.init, pad=early_pad)
        except CheckpointError as exc:
            raise InputError("--init", args.init, "a detector checkpoint", str(exc)) from exc
    progress = not args.no_progress
    t0 = time.perf_counter()
    if args.data:
        fs = load_store(args.data, "train")
        if pad is not None:
            _check_frames_pad("--data", args.data, fs, pad, args.pad)
    elif args.cache and Path(args.cache).exists():
        fs = FrameSet.load(args.cache)
        if pad is not None:
            _check_frames_pad("--cache", args.cache, fs, pad, args.pad)
        _check_cache_flags(args.cache, fs, args)
        _check_cache_noise(args.cache, fs, args.faults, noise)
        cached_seed = fs.meta.get("seed")
        if fs.meta.get("source") == "simulator" and cached_seed not in (None, args.seed):
            # --seed draws the frames and the weights; the cache's frames keep their
            # own (the record keeps both: "seed" and data["seed"])
            print(
                f"train detector: --cache {args.cache} holds the frames of seed "
                f"{cached_seed}; --seed {args.seed} seeds the weights and the validation "
                "frames only (another --cache file simulates frames of this seed)",
                file=sys.stderr,
            )
    else:
        fs = simulate_frames(
            "train",
            seed=args.seed,
            pad="fingertip_16x16" if pad is None else pad,
            noise=noise,
            progress=progress,
            jitter=args.jitter,
            n_seeds=args.n_seeds,
            gravity=args.gravity,
            faults=args.faults,
        )
        if args.cache:
            fs.save(args.cache)
    t_data = time.perf_counter() - t0
    from tactile_grasp._checks import check_name

    for name in oversample:  # the frames' classes (a data set's or a cache's)
        check_name("--oversample", name, fs.class_names)
    init = None
    if args.init:  # the frames' pad and classes
        from tactile_grasp.exceptions import CheckpointError

        from ._args import named_by_flag

        expected = "a checkpoint of the frames' pad and classes"
        with named_by_flag("--init", args.init, expected, CheckpointError):
            init = Detector.load(args.init, pad=fs.pad, class_names=fs.class_names)
    cfg = TrainConfig(
        oversample=oversample,
        epochs=args.epochs,
        batch_size=args.batch_size,
        lr=args.lr,
        seed=args.seed,
        threads=args.threads,
    )
    command = "tactile-grasp train detector " + " ".join(shlex.quote(a) for a in sys.argv[3:])
    record = {"command": command.strip(), "seed": args.seed, "data": fs.meta}
    if args.init:
        from tactile_grasp.perception.detector import Detector as _D

        record["init"] = {"path": args.init, "training": _D.load(args.init).training}
    res = train_detector(
        fs.forces,
        fs.boxes,
        fs.labels,
        fs.class_names,
        fs.pad,
        cfg,
        normal_range=float(fs.pad.get("normal_range_N", 1.0)),
        progress=progress,
        record=record,
        init=init,
    )
    det = res.detector
    # validation: off-grid frames from their own seed stream (split code 1)
    val = None
    if args.val_n > 0 and not args.data:
        # the frames' pad (a cache's may be of another preset or pad than the default)
        val_pad = pad if pad is not None else det.trained_pad()
        val = simulate_frames(
            "val",
            seed=args.seed,
            n_frames=args.val_n,
            pad=val_pad,
            noise=fs.meta.get("noise_fs"),  # a cache's frames' noise, or --noise
            progress=progress,
        )
    elif args.data and args.val_n > 0:
        from tactile_grasp.dataset import DatasetReader

        if "val" in DatasetReader(args.data).splits:  # any other read error is raised
            val = load_store(args.data, "val", limit=args.val_n)
        else:
            print(
                f"train detector: {args.data} has no 'val' split: no validation, no PR curve",
                file=sys.stderr,
            )
    out = Path(args.out)
    rep = None
    png = Path(png)  # the PR curve checked above
    if val is not None and len(val):
        rep, truths, dets = evaluate_detector(det, val, fps_frames=0, study_nms=False)
        png.parent.mkdir(parents=True, exist_ok=True)
        plot_pr_curves(truths, dets, val.class_names, png, "validation PR (IoU 0.5)")
        det.training["validation"] = {
            "data": val.meta,
            **{k: rep[k] for k in ("map50", "map50_95", "precision", "recall", "f1")},
        }
    det.training["history"] = res.history
    det.training["data_seconds"] = t_data
    det.save(out)
    import json

    rec_path = out.with_suffix(".json")
    from .._io import write_atomically

    record = json.dumps(det.training, indent=1, default=float)
    write_atomically(rec_path, lambda tmp: tmp.write_text(record))
    notes = _markdown(det.training, res, out)
    write_atomically(out.with_suffix(".md"), lambda tmp: tmp.write_text(notes))
    data = {
        "checkpoint": str(out),
        "record": str(rec_path),
        "pr_png": str(png) if rep is not None else None,
        "n_frames": res.n_frames,
        "epochs": args.epochs,
        "train_seconds": res.seconds,
        "data_seconds": t_data,
        "final_loss": res.history[-1]["loss"],
        "validation": rep
        and {k: rep[k] for k in ("map50", "map50_95", "precision", "recall", "f1")},
    }
    lines = [
        f"trained on {res.n_frames} frames, {args.epochs} epochs in {res.seconds:.0f} s "
        f"(data {t_data:.0f} s); final loss {data['final_loss']:.4f}",
        f"checkpoint: {out}   record: {rec_path}",
    ]
    if rep is not None:
        lines.append(
            f"validation ({len(val)} frames): mAP@0.5 {rep['map50']:.4f}  mAP@[.5:.95] "
            f"{rep['map50_95']:.4f}  P {rep['precision']:.4f}  R {rep['recall']:.4f}  "
            f"F1 {rep['f1']:.4f};  PR curves: {png}"
        )
    return CommandResult("\n".join(lines), data)
