"""``tactile-grasp validate``: models against analytic results and references."""

from __future__ import annotations

from . import CommandResult

NAME = "validate"
HELP = "check the physics and the grasp metrics against analytic/reference cases"

#: unit suffixes of the error names (``approach_m``, ``face0_tilt_deg``, ...)
_UNITS = ("_deg", "_rad", "_Pa", "_Nm", "_N", "_mm", "_m", "_kg")

#: errors that are relative although their quantity is not in the case's reference
#: (the Hertz pressure profile's RMS is relative to the peak pressure p0)
_RELATIVE = {"pressure_profile_rms"}


def add_arguments(parser) -> None:
    parser.add_argument(
        "--only",
        nargs="+",
        metavar="AREA",
        help=f"areas to check: {', '.join(area_names())} (default: all)",
    )


def area_names() -> list[str]:
    """The validation areas: the modules of :mod:`tactile_grasp.validation`."""
    import pkgutil

    import tactile_grasp.validation as pkg

    return sorted(i.name for i in pkgutil.iter_modules(pkg.__path__) if not i.name.startswith("_"))


def _strip_unit(key: str) -> tuple[str, str]:
    for suffix in _UNITS:
        if key.endswith(suffix):
            return key[: -len(suffix)], suffix[1:]
    return key, ""


def format_error(case: dict, key: str, value: float) -> str:
    """One error of a case as it reads: a relative error in % (``contact_radius 1.16 %``;
    the validation modules compute the error of a reference quantity relative to it, and
    name other relative errors ``*_rel``), an absolute one in the unit its name ends
    with (``face0_tilt 3.6e-15 deg``)."""
    if key.endswith("_rel"):
        return f"{key[:-4]} {100 * value:.3g} %"
    if key in case.get("reference", {}) or key in _RELATIVE:
        return f"{_strip_unit(key)[0]} {100 * value:.3g} %"
    label, unit = _strip_unit(key)
    return f"{label} {value:.3g}" + (f" {unit}" if unit else "")


def run(args) -> CommandResult:
    from tactile_grasp.validation import all_cases

    from ._args import check_choice

    for area in args.only or ():
        check_choice("--only", area, area_names())
    cases = all_cases(args.only)
    lines = []
    for c in cases:
        errs = ", ".join(format_error(c, k, v) for k, v in c.get("errors", {}).items())
        lines.append(
            f"[{'PASS' if c['passed'] else 'FAIL'}] {case_label(c, cases)}"
            + (f": {errs}" if errs else "")
        )
    n_ok = sum(c["passed"] for c in cases)
    lines.append(f"{n_ok}/{len(cases)} cases passed")
    return CommandResult(
        "\n".join(lines), {"cases": cases}, exit_code=0 if n_ok == len(cases) else 1
    )


def case_label(case: dict, cases: list[dict]) -> str:
    """The case's name, with the inputs that tell it from the other cases of that name,
    in their units (``hertz_sphere (2 N)``)."""
    same = [c for c in cases if c["name"] == case["name"]]
    inputs = case.get("inputs", {})
    differ = [k for k, v in inputs.items() if any(c.get("inputs", {}).get(k) != v for c in same)]
    if len(same) < 2 or not differ:
        return case["name"]
    units = {"_N": "N", "_m": "m", "_Pa": "Pa", "_rad": "rad", "_deg": "deg", "_Nm": "N m"}
    parts = []
    for k in differ:
        v = inputs[k]
        unit = next((u for suf, u in units.items() if k.endswith(suf)), None)
        text = f"{v:g}" if isinstance(v, (int, float)) else str(v)
        parts.append(f"{text} {unit}" if unit else f"{k.replace('_', ' ')} {text}")
    return f"{case['name']} ({', '.join(parts)})"
