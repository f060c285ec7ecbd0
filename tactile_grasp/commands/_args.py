"""Checks of command-line flags (internal), run before a command starts its work.

Each check raises an :class:`~tactile_grasp.exceptions.InputError` whose message names
the flag as the user typed it (``--seed``), the value in the flag's own unit (``mm``
stays ``mm``) and what was expected, so the CLI can print it as one line and exit 2.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Iterable
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from tactile_grasp.exceptions import InputError, NegativeValueError

__all__ = [
    "check_seed",
    "check_count",
    "check_finite",
    "check_nonnegative",
    "check_positive",
    "check_range",
    "check_fraction",
    "check_choice",
    "pad_of",
    "named_by_flag",
    "add_line_table_argument",
    "register_table_of",
    "keeps_line_tables",
    "detector_of",
    "check_output_file",
    "check_png_file",
    "check_output_dir",
    "make_parent",
    "os_error_message",
]


@contextmanager
def named_by_flag(flag: str, value: Any, expected: str, *errors: type[Exception]):
    """An error of ``errors`` raised in the block, as an :class:`InputError` naming the
    command-line ``flag``, its ``value`` and what was ``expected`` (the error's own
    message as the detail)."""
    try:
        yield
    except errors as exc:
        raise InputError(flag, value, expected, str(exc)) from exc


def _unit(unit: str) -> str:
    return f" in {unit}" if unit else ""


def check_seed(flag: str, value: Any) -> int:
    """A seed: an integer >= 0 (numpy's generators reject negative seeds); the API's
    own check (:func:`tactile_grasp._checks.check_seed`), named by the flag."""
    from tactile_grasp._checks import check_seed as _check_seed

    return _check_seed(flag, value)


def check_count(flag: str, value: Any, minimum: int = 1, what: str = "") -> int:
    """An integer >= ``minimum`` (a number of frames, trials, ...)."""
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        text = "a positive integer" if minimum == 1 else f"an integer >= {minimum}"
        raise InputError(flag, value, text + (f" ({what})" if what else ""))
    return value


def _number(flag: str, value: Any, expected: str) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(flag, value, expected) from exc
    if not math.isfinite(out):
        raise InputError(flag, value, expected)
    return out


def check_finite(flag: str, value: Any, unit: str = "") -> float:
    """A finite number (NaN and inf are named as the user typed them)."""
    return _number(flag, value, f"a finite number{_unit(unit)}")


def check_nonnegative(flag: str, value: Any, unit: str = "") -> float:
    """A finite number >= 0."""
    expected = f"a finite number >= 0{_unit(unit)}"
    out = _number(flag, value, expected)
    if out < 0.0:
        raise NegativeValueError(flag, value, expected)
    return out


def check_positive(flag: str, value: Any, unit: str = "") -> float:
    """A finite number > 0."""
    expected = f"a finite positive number{_unit(unit)}"
    out = _number(flag, value, expected)
    if out <= 0.0:
        raise NegativeValueError(flag, value, expected)
    return out


def check_range(flag: str, value: Any, low: float, high: float, unit: str = "") -> float:
    """A finite number in [low, high]."""
    expected = f"a number in [{low:g}, {high:g}]{_unit(unit)}"
    out = _number(flag, value, expected)
    if not low <= out <= high:
        raise InputError(flag, value, expected)
    return out


def check_fraction(flag: str, value: Any, what: str = "") -> float:
    """A fraction in [0, 1) (a noise level as a fraction of full scale: 1 would be noise
    as large as the sensor's whole range)."""
    expected = "a fraction in [0, 1)" + (f" ({what})" if what else "")
    out = _number(flag, value, expected)
    if not 0.0 <= out < 1.0:
        raise InputError(flag, value, expected)
    return out


def check_choice(flag: str, value: Any, valid: Iterable[str]) -> str:
    """One of ``valid``; the error lists them (the API's ``check_name``, by the flag)."""
    from tactile_grasp._checks import check_name

    return check_name(flag, value, valid)


def pad_of(flag: str, value: Any):
    """The pad a ``--pad`` flag names: a preset, or a pad file ending in ``.json``
    (:func:`tactile_grasp.sensor.load_pad`: ``TactilePad.to_dict()``'s keys, SI units),
    so a pad that is no preset needs no Python to be used from the command line."""
    from tactile_grasp.sensor.pad import PAD_PRESETS, get_pad, load_pad, pad_names

    if isinstance(value, str) and value in PAD_PRESETS:
        return get_pad(value)
    if isinstance(value, str) and value.lower().endswith(".json"):
        with named_by_flag(flag, value, "a pad file (JSON of TactilePad.to_dict())", InputError):
            return load_pad(value)
    raise InputError(
        flag, value, f"a pad preset ({', '.join(pad_names())}) or a pad file ending in .json"
    )


def add_line_table_argument(parser) -> None:
    """``--line-table FILE.npz``: the verifier's table of a pad of one's own."""
    parser.add_argument(
        "--line-table",
        metavar="FILE.npz",
        help="the line-profile table of a pad of your own (tactile-grasp train verifier "
        "--pad FILE.json --out FILE.npz), used for its pad geometry before the shipped "
        "tables (the detector's hex/Torx verifier, the perception's line tests); it must "
        "be of the pad it serves (the weights' or the frames')",
    )


def keeps_line_tables(run):
    """Decorate a command's ``run``: the tables its ``--line-table`` registers
    (:func:`register_table_of`) are unregistered when it returns or raises, so they do
    not leak into a later command of the same process (``cli.main`` called again)."""
    import functools

    @functools.wraps(run)
    def wrapper(args):
        from tactile_grasp.perception.detector.verify import _registrations_restored

        with _registrations_restored():
            return run(args)

    return wrapper


def register_table_of(flag: str, value: Any):
    """Register the table a ``--line-table`` flag names (None: nothing); before the
    detector is loaded, whose verifier looks it up then. For the command only: its
    ``run`` is decorated with :func:`keeps_line_tables`."""
    if value is None:
        return None
    from tactile_grasp.exceptions import CheckpointError
    from tactile_grasp.perception.detector.verify import register_line_table

    if not Path(value).is_file():
        raise InputError(flag, value, "an existing line table file (.npz)")
    with named_by_flag(flag, value, "a line table (tactile-grasp train verifier)", CheckpointError):
        return register_line_table(value)


def check_table_pad(flag: str, value: Any, table: Any, pad: Any, whose: str) -> None:
    """The table a ``--line-table`` flag registered must be of ``pad``'s geometry (a
    ``TactilePad`` or a pad record; ``whose`` names it): a table of another
    pad would be looked up for nothing, and the pad's own (or none) used instead."""
    if table is None:
        return
    from tactile_grasp.perception.detector.detector import pad_record

    want, have = pad_record(pad), table.pad
    same = (int(have["rows"]), int(have["cols"])) == (want["rows"], want["cols"]) and abs(
        float(have["pitch_m"]) - want["pitch_m"]
    ) <= 1e-12
    if not same:
        raise InputError(
            flag,
            value,
            f"a line table of {whose}, '{want['name']}' ({want['rows']}x{want['cols']} "
            f"at {want['pitch_m'] * 1e3:g} mm), not of '{have['name']}' ({have['rows']}x"
            f"{have['cols']} at {float(have['pitch_m']) * 1e3:g} mm) (build one: "
            "tactile-grasp train verifier --pad FILE.json --out FILE.npz)",
        )


def detector_with_table(flag: str, value: Any, table: Any, det: Any):
    """``det`` with the verifier of the table a ``--line-table`` flag registered (None:
    ``det`` as it is): the table must be of the weights' pad geometry; it replaces the
    verifier the weights came with (the shipped weights' own table was kept before, and
    the flag did nothing), and weights whose checkpoint has no verifier (trained before
    their pad had a table) get one. Its noise model is the weights' (their recorded
    training noise)."""
    if table is None:
        return det
    check_table_pad(flag, value, table, det.pad, "the weights' pad")
    from tactile_grasp.exceptions import CheckpointError

    # a table recording no pad, of no known pad: CheckpointError
    with named_by_flag(flag, value, "a line table that records its pad", CheckpointError):
        return det.with_verifier(table)


def detector_of(flag: str, value: Any):
    """The detector a ``--weights`` flag names: a shipped variant (``default``,
    ``robust``: ``Detector.pretrained``) or a checkpoint file; None: the default."""
    from tactile_grasp.perception.detector import PRETRAINED, Detector

    if value is None or value in PRETRAINED:
        return Detector.pretrained(value or "default")
    if not Path(value).is_file():
        raise InputError(
            flag, value, f"a shipped variant ({', '.join(PRETRAINED)}) or an existing checkpoint"
        )
    from tactile_grasp.exceptions import CheckpointError

    with named_by_flag(flag, value, "a detector checkpoint (Detector.save)", CheckpointError):
        return Detector.load(value)


def _check_location(flag: str, path: str, folder: Path) -> None:
    """``folder`` exists as a writable directory, or can be created (its nearest
    existing ancestor is a writable directory)."""
    a = Path(os.path.abspath(folder))
    while not a.exists() and a != a.parent:
        a = a.parent
    if not a.is_dir():
        raise InputError(flag, path, "a path whose folders can be created", f"{a} is a file")
    if not os.access(a, os.W_OK | os.X_OK):
        raise InputError(flag, path, "a writable location", f"{a} is not writable")
    # the permission bits pass for root on a read-only mount and on /proc or /sys,
    # where the write failed after the work was done: write there, and nothing stays
    try:
        with tempfile.TemporaryFile(dir=a):
            pass
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise InputError(
            flag, path, "a writable location", f"{a} takes no new file: {reason}"
        ) from None


def os_error_message(exc: OSError) -> str:
    """One line for a file a command could not write or read: ``could not write/read
    PATH: REASON`` (both paths of a rename or copy; no path when the OS gave none)."""
    reason = exc.strerror or str(exc) or type(exc).__name__
    paths = [p for p in (exc.filename, getattr(exc, "filename2", None)) if p is not None]
    where = " -> ".join(os.fsdecode(p) if isinstance(p, bytes) else str(p) for p in paths)
    return f"could not write/read {where or 'a file'}: {reason}"


def check_output_file(flag: str, path: Any) -> Path:
    """The path of a file a command will write. Missing parent folders are created when
    it is written (:func:`make_parent`); an existing directory is an error."""
    if not isinstance(path, (str, os.PathLike)) or not str(path):
        raise InputError(flag, path, "a file path")
    p = Path(path)
    if p.is_dir():
        raise InputError(flag, str(path), "a file path, not an existing directory")
    if p.exists() and not os.access(p, os.W_OK):
        raise InputError(flag, str(path), "a writable file", "permission denied")
    _check_location(flag, str(path), p.parent)
    return p


def check_not_overwriting(flag: str, value: Any, path: Any, inputs: dict) -> None:
    """``path`` (a file a command writes for ``flag=value``) must not be one of its
    input files, ``{input flag: path}`` (None: not given): ``train detector --pad
    my_pad.json --out my_pad.pt`` wrote its record to ``my_pad.json``, over the pad."""
    out = Path(os.path.abspath(path))
    for in_flag, in_path in inputs.items():
        if in_path is None or not Path(in_path).is_file():
            continue
        if out == Path(os.path.abspath(in_path)) or (
            out.exists() and os.path.samefile(out, in_path)
        ):
            raise InputError(
                flag,
                str(value),
                f"an output that is not the {in_flag} file: it would write {out.name} over "
                f"{in_flag} {in_path} (name the output otherwise)",
            )


def check_png_file(flag: str, path: Any) -> Path:
    """:func:`check_output_file` for a picture written as PNG: the name must end in
    ``.png`` (matplotlib picks the format from it; another suffix would write another
    format, or fail after the work is done)."""
    p = check_output_file(flag, path)
    if p.suffix.lower() != ".png":
        raise InputError(flag, str(path), "a file name ending in .png", "the picture is a PNG")
    return p


def check_output_dir(flag: str, path: Any) -> Path:
    """The path of a directory a command will write into (created with its parents when
    missing); an existing file is an error."""
    if not isinstance(path, (str, os.PathLike)) or not str(path):
        raise InputError(flag, path, "a directory path")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise InputError(flag, str(path), "a directory, not an existing file")
    _check_location(flag, str(path), p)
    return p


def make_parent(path: Any) -> Path:
    """Create the missing parent folders of an output file (checked before)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    return p
