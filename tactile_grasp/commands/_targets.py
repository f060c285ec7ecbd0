"""Shared plumbing for commands with targets (``eval X``, ``train X``)."""

from __future__ import annotations

from . import CommandResult, discover_targets


def add_target_arguments(parser, prefix: str) -> None:
    targets = discover_targets(prefix)
    sub = parser.add_subparsers(dest="target", metavar="TARGET")
    sub.required = True
    for name, module in targets.items():
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
        module.add_arguments(p)
        p.set_defaults(_target_module=module, _prog=p.prog)


def run_target(args) -> CommandResult:
    return args._target_module.run(args)
