"""``tactile-grasp train verifier``: build the line-profile verifier's table.

The table (:mod:`tactile_grasp.perception.detector.verify`) holds the across-line
profiles, rim factors and near-rim profiles of the hex key's edge and flat and the
Torx key's lobe and valley, from the simulator's ideal frames of the pad (no noise, no
faults: nothing random, so the table is the same on every run). The shipped one,
``tactile_grasp/data/line_table.npz``, was written by this command with its defaults.
"""

from __future__ import annotations

from pathlib import Path

from . import CommandResult

HELP = "build the hex-edge / Torx-lobe line-profile verifier's table from the simulator"


def add_arguments(parser) -> None:
    parser.add_argument(
        "--pad",
        default="fingertip_16x16",
        metavar="NAME|FILE.json",
        help="a pad preset or a pad file (JSON of TactilePad.to_dict(), SI units; the "
        "table records it, and --line-table FILE registers it) (default fingertip_16x16)",
    )
    parser.add_argument("--out", required=True, metavar="PATH", help="table file (.npz) to write")
    parser.add_argument("--no-progress", action="store_true", help="no progress lines on stderr")


def run(args) -> CommandResult:
    import sys

    from tactile_grasp.perception.detector.verify import build_line_table

    from ._args import check_output_file, pad_of

    pad = pad_of("--pad", args.pad)
    check_output_file("--out", args.out)
    from ._args import check_not_overwriting

    check_not_overwriting("--out", args.out, args.out, {"--pad": args.pad})

    def progress(line: str) -> None:
        if not args.no_progress:
            print(line, file=sys.stderr, flush=True)

    table = build_line_table(pad, progress=progress)
    path = table.save(Path(args.out))
    size = path.stat().st_size
    data = {
        "out": str(path),
        "bytes": size,
        "pad": table.pad,
        "surfaces": [":".join(s) for s in table.surfaces],
        "seconds": table.meta.get("seconds"),
    }
    return CommandResult(
        f"line table for {table.pad['name']} written to {path} ({size / 1e6:.2f} MB, "
        f"{table.meta.get('seconds')} s)",
        data,
    )
