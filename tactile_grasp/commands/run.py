"""``tactile-grasp run TASK``: seeded closed-loop trials."""

from __future__ import annotations

from . import CommandResult

NAME = "run"
HELP = "run closed-loop trials of a task (button press, tool pick-up, knob turn)"


def add_arguments(parser) -> None:
    from tactile_grasp.commands.trial_flags import add_trial_arguments

    add_trial_arguments(parser)
    parser.add_argument("--history", action="store_true", help="include per-step histories in JSON")


def run(args) -> CommandResult:
    from tactile_grasp.commands.trial_flags import run_from_args

    summary = run_from_args(args)
    data = summary.as_dict()
    if args.history:
        data["trials"] = [t.as_dict(with_history=True) for t in summary.trials]
    lines = [
        f"task {summary.task} / {summary.object_name}, faults={summary.faults}: "
        f"success {summary.success_rate:.1%} over {len(summary.trials)} trials, "
        f"loop {summary.loop_hz:.0f} Hz, {summary.wall_time:.1f} s" + summary.named_text
    ]
    for t in summary.trials:
        status = "ok  " if t.success else "FAIL"
        extra = "" if t.success else f"  ({t.failure_reason})"
        named = t.metrics.get("named_object")
        if named and named != t.object_name:
            extra += f"  named {named}"
        off = (
            f"{t.final_cog_offset * 1e3:5.2f} mm"
            if t.final_cog_offset == t.final_cog_offset
            else "   -    "
        )
        lines.append(
            f"  [{status}] seed {t.seed:>10}  offset {off}  regrasps {t.regrasps}  "
            f"peak {t.peak_force:5.2f} N  slips {t.slips}  drops {t.drops}{extra}"
        )
    if args.export_html:
        lines.append(f"wrote {args.export_html}")
    # as the scenario scripts: 1 when no trial succeeded (a script's `&&` stops there)
    return CommandResult("\n".join(lines), data, exit_code=0 if summary.success_rate > 0 else 1)
