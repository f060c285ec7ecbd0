"""The contact validation cases (also run by ``tactile-grasp validate``) pass."""

import pytest

from tactile_grasp.validation import all_cases
from tactile_grasp.validation.contact import (
    cases,
    flat_punch_case,
    hertz_sphere_case,
    thin_layer_case,
)

_KEYS = {"name", "inputs", "simulated", "reference", "errors", "tolerances", "passed"}


@pytest.fixture(scope="module")
def contact_cases():
    return cases()


def test_contract_and_all_cases_pass(contact_cases):
    names = [c["name"] for c in contact_cases]
    assert names.count("hertz_sphere") == 3 and "flat_punch" in names
    assert "thin_layer_winkler" in names
    for case in contact_cases:
        assert _KEYS <= set(case), case["name"]
        assert case["passed"], (case["name"], case["errors"], case["tolerances"])
        for key, err in case["errors"].items():
            assert err <= case["tolerances"][key]


def test_hertz_case_contents(contact_cases):
    loads = sorted(c["inputs"]["force_N"] for c in contact_cases if c["name"] == "hertz_sphere")
    assert loads == [0.5, 2.0, 5.0]
    case = next(c for c in contact_cases if c["name"] == "hertz_sphere")
    for key in ("radius_m", "force_N", "E_pad_Pa", "nu_pad", "E_object_Pa", "nu_object"):
        assert key in case["inputs"]
    for key in ("contact_radius_m", "peak_pressure_Pa", "total_normal_force_N"):
        assert key in case["simulated"] and key in case["reference"]
    assert case["tolerances"]["contact_radius_m"] == 0.03
    assert case["tolerances"]["peak_pressure_Pa"] == 0.05
    assert case["tolerances"]["total_normal_force_N"] == 0.005


def test_flat_punch_case_contents():
    case = flat_punch_case()
    assert set(case["inputs"]) >= {"punch_radius_m", "depth_m", "E_pad_Pa", "nu_pad"}
    assert case["simulated"]["force_N"] == pytest.approx(case["reference"]["force_N"], rel=0.03)


def test_thin_layer_case_fails_for_a_thick_layer():
    # the Winkler reference only holds for a thin layer: the check can fail
    assert not thin_layer_case(thickness_m=1e-3)["passed"]


def test_coarse_grid_fails_the_tolerance():
    # the check can fail: 3 cells across the contact radius is too coarse
    assert not hertz_sphere_case(0.5, n_cells=9)["passed"]


def test_discovered_by_the_validate_harness():
    names = [c["name"] for c in all_cases(["contact"])]
    assert "hertz_sphere" in names and "flat_punch" in names
