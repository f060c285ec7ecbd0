"""Validation cases behind ``tactile-grasp validate``.

Each area adds a module here (``validation/contact.py``, ``validation/grasp.py``, ...)
with ``cases() -> list[dict]``. A case is ``{"name", "inputs", "simulated",
"reference", "errors", "tolerances", "passed"}``, all numbers in SI units: the model
against an analytic result or an independent reference. The tests call the same
functions, so the command and the suite can never disagree.
"""

from __future__ import annotations

import importlib
import pkgutil

__all__ = ["all_cases"]


def all_cases(areas: list[str] | None = None) -> list[dict]:
    import tactile_grasp.validation as pkg

    out: list[dict] = []
    for info in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda i: i.name):
        if info.name.startswith("_") or (areas and info.name not in areas):
            continue
        out.extend(importlib.import_module(f"tactile_grasp.validation.{info.name}").cases())
    return out
