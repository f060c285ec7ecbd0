"""The command-line flags of closed-loop trials, shared by ``tactile-grasp run`` and the
scripts in ``scenarios/`` (top floor: it may open the viewer from :mod:`tactile_grasp.viz`).
"""

from __future__ import annotations

from pathlib import Path

from tactile_grasp.sim.trial import FAULT_PRESETS, TASKS, RunSummary, run_trials

__all__ = ["add_trial_arguments", "run_from_args", "scenario_main", "HTML_SUFFIXES"]

#: File name endings ``--export-html`` accepts (the animation is an HTML page).
HTML_SUFFIXES = (".html", ".htm")


def add_trial_arguments(parser, task: str | None = None, *, trials: int = 10) -> None:
    """The flags every closed-loop entry point shares (``tactile-grasp run``, scenarios).

    Args:
        parser: an ``argparse`` parser.
        task: fix the task (scenarios); ``None`` adds a positional ``task`` argument.
        trials: default number of trials.
    """
    if task is None:
        parser.add_argument("task", choices=sorted(TASKS), help="task family")
        parser.add_argument(
            "--object", default=None, help="catalogue object (default: the task's first)"
        )
    elif len(TASKS[task]) > 1:
        parser.add_argument(
            "--object",
            choices=TASKS[task],
            default=TASKS[task][0],
            help=f"catalogue object (default {TASKS[task][0]})",
        )
    parser.add_argument(
        "--trials", type=int, default=trials, help="number of seeded trials (default %(default)s)"
    )
    parser.add_argument("--seed", type=int, default=0, help="base seed (default %(default)s)")
    parser.add_argument(
        "--faults",
        choices=FAULT_PRESETS,
        default="none",
        help="sensor fault preset (default %(default)s)",
    )
    parser.add_argument(
        "--no-progress", action="store_true", help="no progress bar on stderr (logs, --json)"
    )
    parser.add_argument("--meshcat", action="store_true", help="watch in a live meshcat viewer")
    parser.add_argument(
        "--export-html",
        metavar="FILE",
        default=None,
        help="write a static HTML animation (a .html or .htm file)",
    )
    if task in (None, "knob"):
        turn = parser.add_mutually_exclusive_group()
        turn.add_argument(
            "--target-deg",
            type=float,
            default=None,
            metavar="DEG",
            help="knob: the rotation every trial turns [deg], at most one turn (sign: "
            "direction; default a seeded one, 20-120 deg either way); a turn beyond the "
            "wrist's range is made in several grasps",
        )
        turn.add_argument(
            "--detents",
            type=int,
            default=None,
            metavar="K",
            help=f"knob: turn K detent positions (K x {_detent_deg():g} deg on the catalogue "
            "knob; the sign is the direction), a selector switch's move from one position to "
            "another: released, the knob stays there",
        )
    parser.add_argument(
        "--record-frames",
        metavar="DIR",
        default=None,
        help="write each trial's pad frames as the planner read them (one stream a pad, the joint positions "
        "in each frame's meta) to DIR/<task>_<object>_<seed>.npz (tactile-grasp perceive "
        "reads them)",
    )


def run_from_args(args, task: str | None = None) -> RunSummary:
    """Run the trials that :func:`add_trial_arguments` flags describe; the viewer or
    HTML recorder (``--meshcat`` / ``--export-html``) is opened and always closed."""
    from tactile_grasp.exceptions import InputError

    from ._args import check_choice, check_count, check_output_file, check_seed

    task = task or args.task
    if getattr(args, "object", None) is not None:  # named by its flag, as the others are
        check_choice("--object", args.object, TASKS[task])
    check_count("--trials", args.trials)
    check_seed("--seed", args.seed)
    if args.export_html is not None:  # before the trials, not when the recorder closes
        check_output_file("--export-html", args.export_html)
        if Path(args.export_html).suffix.lower() not in HTML_SUFFIXES:
            raise InputError(
                "--export-html",
                args.export_html,
                "a file name ending in " + " or ".join(HTML_SUFFIXES),
                "the animation is written as HTML",
            )
    options = _task_options(args, task)
    frames_dir = getattr(args, "record_frames", None)
    if frames_dir is not None:
        from ._args import check_output_dir

        check_output_dir("--record-frames", frames_dir)
    recorder = viewer = frame_recorder = None
    if args.meshcat or args.export_html:
        from tactile_grasp.viz.recorder import make_recorder

        recorder = viewer = make_recorder(meshcat=args.meshcat, export_html=args.export_html)
    if frames_dir is not None:
        from tactile_grasp.sim.frame_recorder import FrameRecorder, TeeRecorder

        frame_recorder = FrameRecorder(frames_dir)
        recorder = TeeRecorder(viewer, frame_recorder)
    from ._interrupt import stoppable

    try:
        # a SIGTERM (``timeout``, a cancelled job) unwinds the run as Ctrl-C does, so the
        # recorder drops an unfinished trial's page and stops its meshcat-server (left
        # running, orphaned, on its port by Python's default); called as a library too
        with stoppable():
            return run_trials(
                task,
                getattr(args, "object", None),
                trials=args.trials,
                seed=args.seed,
                faults=args.faults,
                recorder=recorder,
                progress=not getattr(args, "no_progress", False),
                options=options,
            )
    except KeyboardInterrupt as exc:  # Ctrl-C: no file of an unfinished trial
        from ._interrupt import keep

        if recorder is not None:
            recorder.discard()
        if viewer is not None and viewer.export_html and viewer.exported:
            keep(exc, f"kept {viewer.export_html} (the first trial's animation)")
        if frame_recorder is not None and frame_recorder.paths:
            n = len(frame_recorder.paths)
            keep(exc, f"kept the recordings of the {n} trial{'s' * (n != 1)} done in {frames_dir}")
        raise
    finally:
        if recorder is not None:
            recorder.close()


def _detent_deg() -> float:
    """The catalogue knob's detent pitch [deg] (for the help text)."""
    import math

    from tactile_grasp.objects import EccentricKnob

    return math.degrees(EccentricKnob().detent_pitch)


def _task_options(args, task: str) -> dict:
    """The ``run_trial`` keywords the task's flags set (the knob's target), checked."""
    import math

    from tactile_grasp.exceptions import InputError

    target_deg = getattr(args, "target_deg", None)
    detents = getattr(args, "detents", None)
    if task != "knob":
        for flag, value in (("--target-deg", target_deg), ("--detents", detents)):
            if value is not None:
                raise InputError(flag, value, f"no knob flag for the {task} task")
        return {}
    from tactile_grasp.objects import EccentricKnob

    if target_deg is not None:
        if not (math.isfinite(target_deg) and 0.0 < abs(target_deg) <= 360.0):
            raise InputError("--target-deg", target_deg, "a rotation in [-360, 360] deg, not 0")
        return {"target": math.radians(target_deg)}
    if detents is not None:
        n = EccentricKnob().detents_per_rev
        if detents == 0 or abs(detents) > n:
            raise InputError(
                "--detents", detents, f"a number of detent positions in [-{n}, {n}], not 0"
            )
        return {"target": detents * EccentricKnob().detent_pitch}
    return {}


def scenario_main(task: str, argv, describe, *, description: str = "", trials: int = 5) -> int:
    """The body of a ``scenarios/`` script: parse its flags, run the trials, print a
    header and one line per trial (``describe(trial) -> str``); with ``--json``, one
    JSON object on stdout instead: the run summary, as ``tactile-grasp run --json``
    prints it (an error too: ``{"error": ..., "message": ...}``).

    Returns:
        The exit code: 0 when at least one trial succeeded, 1 otherwise, 2 for a bad
        argument or a file that cannot be written (printed as ``<script>: error: ...``
        on stderr, as argparse does), 130 for Ctrl-C and 143 for SIGTERM.
    """
    import argparse

    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    add_trial_arguments(ap, task, trials=trials)
    args = ap.parse_args(argv)
    from ._interrupt import report, stoppable

    try:  # Ctrl-C, SIGTERM: one line and 130, 143, as ``tactile-grasp run``
        with stoppable():
            return _scenario_run(ap, args, task, describe)
    except KeyboardInterrupt as exc:
        return report(ap.prog, exc, args.json)


def _scenario_run(ap, args, task: str, describe) -> int:
    import json
    import sys

    from tactile_grasp._arrays import jsonable
    from tactile_grasp.exceptions import TactileGraspError

    from ._args import os_error_message

    try:
        summary = run_from_args(args, task)
    except BrokenPipeError:  # stdout's reader went away: no file of the run's
        raise
    except (TactileGraspError, OSError) as exc:  # as ``tactile-grasp run`` reports them
        message = str(exc) if isinstance(exc, TactileGraspError) else os_error_message(exc)
        if args.json:
            print(json.dumps({"error": type(exc).__name__, "message": message}))
        print(f"{ap.prog}: error: {message}", file=sys.stderr)
        return 2
    code = 0 if summary.success_rate > 0 else 1
    if args.json:
        print(json.dumps(jsonable(summary.as_dict()), allow_nan=False))
        return code
    name = getattr(args, "object", None) or TASKS[task][0]
    print(
        f"{name}, faults={args.faults}: success {summary.success_rate:.0%} over "
        f"{len(summary.trials)} trials, loop {summary.loop_hz:.0f} Hz" + summary.named_text
    )
    for t in summary.trials:
        status = "ok" if t.success else "FAIL: " + t.failure_reason
        print(f"  seed {t.seed:>10}  {describe(t)}  {status}")
    if args.export_html:
        print(f"wrote {args.export_html}")
    return code
