"""``tactile-grasp dataset``: generate (or resume) a sharded tactile data set.

Sweeps each contact surface of the chosen objects in ``--step-mm`` steps over loads,
pad angles, noise seeds and fault presets, renders the frames with the pad simulator
and writes HDF5 shards plus a manifest to ``--out``. Running it again on the same
directory with the same settings resumes: valid shards are kept, corrupt or missing
ones are regenerated and named (``--on-corrupt raise`` stops instead).
"""

from __future__ import annotations

import math

from tactile_grasp.exceptions import InputError, UnknownNameError

from . import CommandResult

NAME = "dataset"
HELP = "generate a sharded train/val/test tactile data set (2 mm sweeps; resumable)"


def add_arguments(parser) -> None:
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument("--objects", nargs="+", metavar="NAME", help="objects (default: all)")
    parser.add_argument("--step-mm", type=float, default=2.0, help="sweep step [mm] (2)")
    parser.add_argument("--seed", type=int, default=0, help="base seed (0)")
    parser.add_argument("--workers", type=int, default=1, help="worker processes (1)")
    parser.add_argument("--backend", default="process", help="process | ray (process)")
    parser.add_argument(
        "--ray-address",
        default=None,
        help="Ray cluster address (default: RAY_ADDRESS, else the cluster `ray start` "
        "started on this machine, else a local Ray of --workers CPUs)",
    )
    parser.add_argument(
        "--pad",
        default=None,
        metavar="NAME|FILE.json",
        help="pad preset name (default: the default pad) or a pad file (JSON of "
        "TactilePad.to_dict(), SI units; the manifest records it whole)",
    )
    parser.add_argument(
        "--faults",
        nargs="+",
        default=["default"],
        metavar="PRESET",
        help="sensor fault presets: none, default, harsh (default: default)",
    )
    parser.add_argument(
        "--loads", nargs="+", type=float, default=[1.0, 3.0], metavar="N", help="loads [N] (1 3)"
    )
    parser.add_argument(
        "--angles-deg",
        nargs="+",
        type=float,
        default=[0.0],
        metavar="DEG",
        help="pad angles [deg] (0)",
    )
    parser.add_argument(
        "--roll-offsets-deg", nargs="+", type=float, default=[0.0], metavar="DEG",
        help="offsets added to each tool/knob surface's roll (0)",
    )  # fmt: skip
    parser.add_argument("--n-seeds", type=int, default=1, help="noise seeds per train point (1)")
    parser.add_argument("--val-seeds", type=int, default=1, help="noise seeds per val point (1)")
    parser.add_argument("--test-seeds", type=int, default=1, help="noise seeds per test point (1)")
    parser.add_argument("--no-gravity", action="store_true", help="no gravity shear on tools")
    parser.add_argument("--shard-size", type=int, default=256, help="frames per shard (256)")
    parser.add_argument(
        "--max-shards", type=int, default=None, help="stop after K new shards (resume later)"
    )
    parser.add_argument(
        "--on-corrupt", default="regenerate", help="regenerate | raise (regenerate)"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def build_spec(args):
    """The :class:`~tactile_grasp.dataset.SweepSpec` of parsed arguments; its errors name
    the flags."""
    from tactile_grasp._checks import check_range
    from tactile_grasp.dataset import SweepSpec
    from tactile_grasp.dataset.spec import MIN_STEP

    step = check_range("--step-mm", args.step_mm, MIN_STEP * 1e3, 100.0, unit="mm") * 1e-3
    for flag, values in (
        ("--angles-deg", args.angles_deg),
        ("--roll-offsets-deg", args.roll_offsets_deg),
    ):
        for i, v in enumerate(values):  # degrees: one turn either way (1000 was taken)
            check_range(f"{flag}[{i}]", v, -360.0, 360.0, unit="deg")
        if len(set(values)) != len(values):  # named here, in deg (the spec's are in rad)
            raise InputError(flag, list(values), "distinct values in deg")
    try:
        from tactile_grasp.sensor import get_pad

        from ._args import pad_of

        pad = pad_of("--pad", args.pad) if args.pad is not None else get_pad()
        most = pad.normal_range * pad.rows * pad.cols  # every taxel at its full scale
        for i, f in enumerate(args.loads):  # 2000 failed in the first shard, not here
            if f > most:
                raise InputError(
                    f"loads[{i}]", f, f"a load the pad can read, at most {most:g} N ({pad.name})"
                )
        return SweepSpec(
            objects=tuple(args.objects) if args.objects else None,
            step=step,
            loads=tuple(args.loads),
            angles=tuple(math.radians(a) for a in args.angles_deg),
            roll_offsets=tuple(math.radians(r) for r in args.roll_offsets_deg),
            faults=tuple(args.faults),
            seed=args.seed,
            n_seeds=args.n_seeds,
            val_seeds=args.val_seeds,
            test_seeds=args.test_seeds,
            gravity=not args.no_gravity,
            shard_size=args.shard_size,
            pad=None if args.pad is None else pad.name,
        )
    except InputError as exc:
        raise flag_error(exc) from None


def flag_error(exc: InputError) -> InputError:
    """``exc`` naming the flag that set the spec field it names (``exc`` itself for
    other arguments)."""
    field, _, index = exc.argument.partition("[")
    flag = _FLAGS.get(field)
    if flag is None:
        return exc
    name = flag + (f"[{index}" if index else "")
    if isinstance(exc, UnknownNameError):  # keeps its type (a KeyError too) and .valid
        return UnknownNameError(name, exc.value, exc.valid)
    return InputError(name, exc.value, exc.expected)


#: SweepSpec fields -> the flags that set them (the angle fields are in rad, their flags
#: in degrees: their errors keep the field's name and unit)
_FLAGS = {
    "objects": "--objects",
    "loads": "--loads",
    "faults": "--faults",
    "seed": "--seed",
    "n_seeds": "--n-seeds",
    "val_seeds": "--val-seeds",
    "test_seeds": "--test-seeds",
    "shard_size": "--shard-size",
    "pad": "--pad",
}


def check_args(args) -> None:
    """The run flags that :func:`generate_dataset` would only check after writing the
    manifest and starting the progress bar: named by their flag, before anything is
    written."""
    from tactile_grasp.dataset import BACKENDS, CORRUPT_POLICIES

    from ._args import check_choice, check_count, check_output_dir

    check_choice("--backend", args.backend, BACKENDS)
    check_choice("--on-corrupt", args.on_corrupt, CORRUPT_POLICIES)
    check_count("--workers", args.workers, what="worker processes")
    if args.max_shards is not None:
        check_count("--max-shards", args.max_shards, minimum=0, what="new shards this run")
    check_output_dir("--out", args.out)


def run(args) -> CommandResult:
    from tactile_grasp.dataset import generate_dataset

    spec = build_spec(args)
    check_args(args)
    source = None
    if args.pad is not None and args.pad.lower().endswith(".json"):
        from tactile_grasp.dataset.simulator import SimulatorSource

        from ._args import pad_of

        source = SimulatorSource(pad=pad_of("--pad", args.pad))
    try:
        result = generate_dataset(
            spec,
            args.out,
            source=source,
            workers=args.workers,
            backend=args.backend,
            max_shards=args.max_shards,
            on_corrupt=args.on_corrupt,
            progress=not args.no_progress,
            ray_address=args.ray_address,
        )
    except InputError as exc:  # the spec's fields checked against the catalogue
        raise flag_error(exc) from None
    except KeyboardInterrupt as exc:  # Ctrl-C: the shards written are complete and kept
        _keep_written(exc, args.out)
        raise
    data = result.as_dict()
    from tactile_grasp.dataset.store import read_manifest

    manifest = read_manifest(result.out_dir)
    data["spec"] = manifest["spec"]  # as recorded: the pad named (None before)
    data["pad"] = manifest["source"]["pad"]["name"]
    about = f"(pad {data['pad']}, step {spec.step * 1e3:g} mm, seed {spec.seed})"
    if result.complete:
        head = f"complete, {result.frames_total} frames in {result.shards_total} shards {about}"
    else:
        head = (
            f"INCOMPLETE: {result.shards_written} of {result.shards_total} shards written "
            f"({result.frames_written} of {result.frames_total} frames) {about}; rerun the "
            "same command to resume"
        )
    lines = [
        f"data set {result.out_dir}: {head}",
        f"this run: {len(result.generated)} shards / {result.frames_generated} frames "
        f"generated, {len(result.kept)} kept, {len(result.adopted)} adopted, "
        f"{len(result.regenerated)} regenerated; {result.elapsed_s:.2f} s, "
        f"{result.frames_per_s:.1f} frames/s ({result.backend}, {result.workers} workers)",
    ]
    for name, reason in result.regenerated:
        lines.append(f"  regenerated {name}: {reason}")
    for split, per_obj in result.counts.items():
        done = result.counts_written.get(split, {})
        if result.complete:
            parts = ", ".join(f"{k} {v}" for k, v in per_obj.items())
            lines.append(f"  {split:<5} {sum(per_obj.values()):>7} frames: {parts}")
        else:  # written of planned, per split and object
            parts = ", ".join(f"{k} {done.get(k, 0)}/{v}" for k, v in per_obj.items())
            lines.append(
                f"  {split:<5} {sum(done.values()):>7} of {sum(per_obj.values())} frames "
                f"written: {parts}"
            )
    return CommandResult("\n".join(lines), data)


def _keep_written(exc: BaseException, out) -> None:
    """Name the shards an interrupted run leaves (each complete, in the manifest)."""
    from tactile_grasp.dataset.store import read_manifest
    from tactile_grasp.exceptions import DataError

    from ._interrupt import keep

    try:
        shards = read_manifest(out)["shards"]
    except (DataError, KeyError, TypeError):  # stopped before the manifest was written
        return
    written = sum(e.get("sha256") is not None for e in shards)
    keep(
        exc,
        f"kept {written} of {len(shards)} shards in {out} (each complete; the same "
        "command resumes)",
    )
