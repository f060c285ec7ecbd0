"""Subcommands of ``tactile-grasp``, one module each.

A command module defines ``NAME`` (str), ``HELP`` (str), ``add_arguments(parser)`` and
``run(args) -> CommandResult``. ``eval`` and ``train`` have targets, discovered from the
modules ``eval_<target>.py`` and ``train_<target>.py`` in this package, each with
``HELP``, ``add_arguments`` and ``run``.
"""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
from dataclasses import dataclass, field
from typing import Any

__all__ = ["COMMANDS", "CommandResult", "discover_targets"]

#: Top-level commands, in the order ``--help`` lists them. A name is listed once its
#: module exists.
_ALL = [
    "simulate",
    "inspect",
    "perceive",
    "validate",
    "dataset",
    "train",
    "eval",
    "run",
    "bench",
    "demo",
]


def _exists(name: str) -> bool:
    return importlib.util.find_spec(f"tactile_grasp.commands.{name}") is not None


COMMANDS = [name for name in _ALL if _exists(name)]


@dataclass(frozen=True)
class CommandResult:
    """What a command returns: a readable summary and a JSON-serialisable dict."""

    summary: str
    data: dict[str, Any] = field(default_factory=dict)
    exit_code: int = 0


def discover_targets(prefix: str) -> dict[str, Any]:
    """Modules ``<prefix>_<target>.py`` of this package, by target name."""
    import tactile_grasp.commands as pkg

    out = {}
    for info in pkgutil.iter_modules(pkg.__path__):
        if info.name.startswith(prefix + "_"):
            out[info.name[len(prefix) + 1 :]] = importlib.import_module(
                f"tactile_grasp.commands.{info.name}"
            )
    return dict(sorted(out.items()))
