"""Every validation case of ``tactile-grasp validate`` passes, and the command's JSON
follows the contract."""

import json
import re

import pytest

from tactile_grasp.cli import main
from tactile_grasp.validation import all_cases


@pytest.fixture(scope="module")
def cases():
    return all_cases()


def test_every_case_passes(cases):
    failed = [(c["name"], c["errors"], c["tolerances"]) for c in cases if not c["passed"]]
    assert not failed, failed


def test_contract_keys(cases):
    names = {c["name"] for c in cases}
    assert {"hertz_sphere", "flat_punch", "sensor_hertz_sphere", "sensor_load_balance"} <= names
    for c in cases:
        assert {"name", "inputs", "simulated", "passed"} <= set(c)
    sphere = next(c for c in cases if c["name"] == "hertz_sphere")
    assert {"radius_m", "force_N", "E_pad_Pa", "nu_pad", "E_object_Pa", "nu_object"} <= set(
        sphere["inputs"]
    )
    assert {"contact_radius_m", "peak_pressure_Pa", "total_normal_force_N"} <= set(
        sphere["simulated"]
    )
    punch = next(c for c in cases if c["name"] == "flat_punch")
    assert {"punch_radius_m", "depth_m", "E_pad_Pa", "nu_pad"} <= set(punch["inputs"])
    assert "force_N" in punch["simulated"]


def test_validate_json_is_one_object(capsys):
    code = main(["validate", "--json", "--only", "contact", "sensor"])
    out = capsys.readouterr().out
    data = json.loads(out)
    assert code == 0 and data["cases"] and all(c["passed"] for c in data["cases"])


def test_validate_summary_prints_relative_errors_in_percent(capsys):
    from tactile_grasp.commands.validate import format_error

    case = {"reference": {"contact_radius_m": 1e-3}}
    assert format_error(case, "contact_radius_m", 0.0116) == "contact_radius 1.16 %"
    assert format_error(case, "torsion_rel", 2e-3) == "torsion 0.2 %"
    assert format_error(case, "face0_tilt_deg", 0.5) == "face0_tilt 0.5 deg"  # absolute
    assert format_error(case, "residual", 1e-9) == "residual 1e-09"
    assert main(["validate", "--only", "contact"]) == 0
    out = capsys.readouterr().out
    sphere = next(line for line in out.splitlines() if "hertz_sphere" in line)
    assert re.search(r"contact_radius [0-9.e+-]+ %", sphere), sphere
    assert "hertz_sphere (0.5 N)" in out and "hertz_sphere (5 N)" in out  # told apart
    assert "_m=" not in out and "_Pa" not in out and "=" not in out
