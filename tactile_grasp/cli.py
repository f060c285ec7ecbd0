"""The ``tactile-grasp`` command.

Each subcommand lives in its own module under :mod:`tactile_grasp.commands`; a module
defines ``NAME``, ``HELP``, ``add_arguments(parser)`` and ``run(args) -> CommandResult``.
This file only dispatches and prints: a readable summary by default, or exactly one
JSON object on stdout with ``--json``. A :class:`~tactile_grasp.exceptions.TactileGraspError`
or an ``OSError`` (a file that cannot be written or read) ends the command with one
line on stderr (and a JSON ``{"error": ..., "message": ...}`` with ``--json``), exit 2. Progress bars and logs go to stderr, so the
JSON stays machine-readable. Ctrl-C (SIGINT) and SIGTERM stop a command the same way,
its temporary files and worker processes cleaned up, with one line on stderr saying
what output it kept, exit 130 and 143 (:mod:`tactile_grasp.commands._interrupt`).
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import sys
from collections.abc import Sequence
from contextlib import contextmanager

from .commands import COMMANDS, CommandResult
from .commands._args import os_error_message
from .exceptions import TactileGraspError

__all__ = ["main", "build_parser"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tactile-grasp",
        description="Grasp planning driven by 3-axis tactile vector arrays.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        module = importlib.import_module(f"tactile_grasp.commands.{name}")
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
        module.add_arguments(p)
        p.set_defaults(_module=module, _prog=p.prog)
    return parser


@contextmanager
def _one_line_warnings(prog: str):
    """A context in which a warning prints as one line on stderr, ``"<prog>: warning:
    <message>"``, not Python's file and source line (the package's own, meaningless to
    a command-line user). Left as it is where something records warnings already
    (``warnings.catch_warnings(record=True)``, pytest)."""
    import warnings

    if warnings.showwarning is not getattr(warnings, "_showwarning_orig", None):
        yield
        return

    def show(message, category, filename, lineno, file=None, line=None):
        print(f"{prog}: warning: {message}", file=sys.stderr)

    with warnings.catch_warnings():
        warnings.showwarning = show
        yield


def main(argv: Sequence[str] | None = None) -> int:
    from .commands._interrupt import report, stoppable

    parsed: dict = {}
    try:
        with stoppable():
            return _main(argv, parsed)
    except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM, the command unwound: no traceback
        args = parsed.get("args")
        return report(getattr(args, "_prog", "tactile-grasp"), exc, getattr(args, "json", False))


def _main(argv: Sequence[str] | None, parsed: dict) -> int:
    from ._arrays import jsonable  # numpy: imported in main, where Ctrl-C is handled

    parser = build_parser()
    args = parser.parse_args(argv)
    parsed["args"] = args
    try:
        with _one_line_warnings(getattr(args, "_prog", parser.prog)):
            result: CommandResult = args._module.run(args)
    except BrokenPipeError:  # the reader of stdout went away: nowhere to report it
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except (TactileGraspError, OSError) as exc:
        # an OSError is a file the command could not write or read (an output folder on a
        # read-only disk, a path that vanished after the up-front checks): the user's to
        # fix, so it is reported like a bad argument, not as a traceback
        message = str(exc) if isinstance(exc, TactileGraspError) else os_error_message(exc)
        if getattr(args, "json", False):
            print(json.dumps({"error": type(exc).__name__, "message": message}))
        # argparse's own style for the flags it rejects: "tactile-grasp simulate: error: ..."
        print(f"{getattr(args, '_prog', parser.prog)}: error: {message}", file=sys.stderr)
        return 2
    try:
        if args.json:
            print(json.dumps(jsonable(result.data), allow_nan=False))
        else:
            print(result.summary)
        sys.stdout.flush()
    except BrokenPipeError:
        # the reader stopped early (``tactile-grasp ... | head``): no traceback; stdout
        # goes to devnull so that the interpreter's final flush does not fail again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return result.exit_code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
