"""``tactile-grasp validate``: models against analytic results and references."""

from __future__ import annotations

from . import CommandResult

NAME = "validate"
HELP = "check the physics and the grasp metrics against analytic/reference cases"


def add_arguments(parser) -> None:
    parser.add_argument("--only", nargs="*", metavar="AREA", help="areas (default: all)")


def run(args) -> CommandResult:
    from tactile_grasp.validation import all_cases

    cases = all_cases(args.only)
    lines = []
    for c in cases:
        errs = ", ".join(f"{k}={v:.3g}" for k, v in c.get("errors", {}).items())
        lines.append(f"[{'PASS' if c['passed'] else 'FAIL'}] {c['name']}: {errs}")
    n_ok = sum(c["passed"] for c in cases)
    lines.append(f"{n_ok}/{len(cases)} cases passed")
    return CommandResult(
        "\n".join(lines), {"cases": cases}, exit_code=0 if n_ok == len(cases) else 1
    )
