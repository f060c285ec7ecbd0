"""Shared plumbing for commands with targets (``eval X``, ``train X``)."""

from __future__ import annotations

import argparse

from . import CommandResult, discover_targets


def add_target_arguments(parser, prefix: str) -> None:
    targets = discover_targets(prefix)
    sub = parser.add_subparsers(dest="target", metavar="TARGET")
    sub.required = True
    for name, module in targets.items():
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        # SUPPRESS: left out after the target, the group's ``--json`` (``eval --json X``)
        # is kept instead of being reset to False by the target parser's default
        p.add_argument(
            "--json",
            action="store_true",
            default=argparse.SUPPRESS,
            help="print one JSON object on stdout",
        )
        module.add_arguments(p)
        p.set_defaults(_target_module=module, _prog=p.prog)


def run_target(args) -> CommandResult:
    return args._target_module.run(args)
