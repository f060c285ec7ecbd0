"""The grasp validation cases (``tactile-grasp validate``) and the bench cases run."""

import json

import numpy as np
import pytest

from tactile_grasp.bench import time_call
from tactile_grasp.bench.grasp import cases as bench_cases
from tactile_grasp.validation.grasp import brute_force_epsilon, cases


def test_every_grasp_validation_case_passes_and_is_json():
    out = cases()
    names = [c["name"] for c in out]
    assert len(names) == len(set(names)) >= 8
    for c in out:
        assert set(c) == {
            "name",
            "inputs",
            "simulated",
            "reference",
            "errors",
            "tolerances",
            "passed",
        }
        assert c["passed"], c
        for k, v in c["errors"].items():
            assert v <= c["tolerances"][k]
    json.dumps(out)


def test_brute_force_epsilon_of_a_cube():
    # hull of the 8 cube corners (+-1)^3: nearest facet at distance 1; shifted out: 0
    cube = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    assert brute_force_epsilon(cube) == pytest.approx(1.0, rel=1e-12)
    assert brute_force_epsilon(cube + 2.0) == 0.0


def test_bench_cases_run_once():
    by_name = {c.name: c for c in bench_cases()}
    assert {"grasp.qp_warm", "grasp.qp_cold", "grasp.epsilon", "grasp.closure"} <= set(by_name)
    assert by_name["grasp.qp_warm"].baseline == "grasp.qp_cold"
    for case in by_name.values():
        fn = case.setup()
        assert time_call(fn, 0, 2).shape == (2,)
    # the warm solve returns an accurate solution
    sol = by_name["grasp.qp_warm"].setup()()
    assert sol.ok and sol.warm and sol.max_violation < 1e-6
