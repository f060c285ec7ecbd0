"""``tactile-grasp demo``: the main job on built-in defaults (what ``make demo`` runs).

1. Simulates a round-button press (2 mm off centre, so the pad wraps the cap edge)
   and an off-centre screwdriver pinch (gravity's shear and torsion), prints their
   totals and writes heat-map pictures.
2. Runs the closed-loop tool pick-up task (screwdriver, hex key, star key; grasped
   10–40 mm off the COG, re-grasped toward it) and writes its convergence plot and a
   static HTML animation of the first trial.
"""

from __future__ import annotations

import os

from tactile_grasp._constants import GRAVITY

from . import CommandResult

NAME = "demo"
HELP = "simulate a button press and a screwdriver pinch, then run closed-loop tool pick-ups"


def add_arguments(parser) -> None:
    parser.add_argument(
        "--out",
        default="out/demo",
        help="folder for pictures and the HTML export (default out/demo)",
    )
    parser.add_argument(
        "--trials", type=int, default=3, help="closed-loop trials per tool (default 3)"
    )
    parser.add_argument("--seed", type=int, default=0, help="base seed (default 0)")
    parser.add_argument("--no-loop", action="store_true", help="skip the closed-loop part")
    parser.add_argument(
        "--no-progress", action="store_true", help="no progress bar on stderr (logs, --json)"
    )


def _frames(out: str, written: list[str]) -> tuple[list[str], dict]:
    from tactile_grasp.objects import get_object
    from tactile_grasp.sensor import get_pad, save_frame_png, simulate

    pad = get_pad()
    lines, data = [], {}
    button = simulate(pad, "button_round", normal_force=2.0, offset=0.002, seed=1)
    g = GRAVITY
    sd = get_object("screwdriver")
    offset = 0.025  # [m] grasp point from the COG
    weight_share = sd.mass * g / 2  # [N] per pad of a two-pad pinch
    screw = simulate(
        pad,
        sd,
        normal_force=8.0,
        offset=offset,
        tangential_force=(0.0, weight_share),
        torsion=weight_share * offset,
        seed=2,
    )
    for name, frame in (("button_press", button), ("screwdriver_pinch", screw)):
        path = os.path.join(out, f"{name}.png")
        save_frame_png(frame, path)
        written.append(path)
        f = frame.total_force
        lines.append(
            f"{name:<18} total force ({f[0]:+.3f}, {f[1]:+.3f}, {f[2]:+.3f}) N, "
            f"torsion {frame.torsion * 1e3:+.2f} N·mm -> {path}"
        )
        data[name] = {
            "total_force_N": f,
            "torsion_Nm": frame.torsion,
            "png": path,
        }
    return lines, data


def run(args) -> CommandResult:
    from ._args import check_count, check_output_dir, check_seed

    check_seed("--seed", args.seed)
    check_count("--trials", args.trials)
    check_output_dir("--out", args.out)
    os.makedirs(args.out, exist_ok=True)
    written: list[str] = []  # the files done, named when Ctrl-C stops the demo
    try:
        return _run(args, written)
    except KeyboardInterrupt as exc:
        if written:
            from ._interrupt import keep

            keep(exc, f"kept {', '.join(written)} (complete)")
        raise


def _run(args, written: list[str]) -> CommandResult:
    lines, data = _frames(args.out, written)
    if not args.no_loop:
        from tactile_grasp.sim.trial import TASKS, run_trials
        from tactile_grasp.viz.recorder import make_recorder

        loop = {}
        for obj in TASKS["tool"]:
            html = os.path.join(args.out, f"tool_{obj}.html")
            rec = make_recorder(export_html=html)
            try:
                s = run_trials(
                    "tool",
                    obj,
                    trials=args.trials,
                    seed=args.seed,
                    recorder=rec,
                    progress=not args.no_progress,
                )
            except KeyboardInterrupt:  # no page of part of a trial
                rec.discard()
                raise
            finally:
                rec.close()
                if rec.exported:
                    written.append(html)
            png = os.path.join(args.out, f"tool_{obj}_convergence.png")
            try:
                from tactile_grasp.viz.figures import plot_convergence

                plot_convergence(s.trials, png)
                written.append(png)
            except (ImportError, KeyError):  # history not recorded by the task
                png = None
            loop[obj] = {**s.as_dict(), "html": html, "convergence_png": png}
            offs = ", ".join(f"{t.final_cog_offset * 1e3:.2f}" for t in s.trials)
            lines.append(
                f"tool/{obj:<12} success {s.success_rate:.0%} of {len(s.trials)}, "
                f"final offsets [{offs}] mm, loop {s.loop_hz:.0f} Hz -> {html}"
            )
        data["tool_task"] = loop
        # as `run`: a tool none of whose trials succeeded fails the command
        failed = [obj for obj, d in loop.items() if not d["success_rate"] > 0]
        if failed:
            lines.append(f"no trial succeeded for {', '.join(failed)}")
            return CommandResult("\n".join(lines), data, exit_code=1)
    return CommandResult("\n".join(lines), data)
