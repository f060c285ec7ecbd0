import json
import math

import numpy as np
import pytest

from tactile_grasp import _checks
from tactile_grasp.cli import main
from tactile_grasp.exceptions import (
    InputError,
    NegativeValueError,
    NonFiniteError,
    ShapeError,
    TactileGraspError,
    UnknownNameError,
)


def test_shape_error_names_argument_and_expected_shape():
    with pytest.raises(ShapeError) as info:
        _checks.as_array("forces", np.zeros((4, 4)), (None, None, 3))
    msg = str(info.value)
    assert "forces" in msg and "(4, 4)" in msg and "(N, N, 3)" in msg
    assert isinstance(info.value, TactileGraspError)


def test_nonfinite_error_counts_bad_values():
    x = np.ones(10)
    x[[2, 5]] = [np.nan, np.inf]
    with pytest.raises(NonFiniteError) as info:
        _checks.as_array("load", x)
    assert info.value.count == 2 and "load" in str(info.value)
    # NaN may be allowed (masked taxels), inf never
    with pytest.raises(NonFiniteError):
        _checks.as_array("load", x, allow_nan=True)
    y = np.ones(3)
    y[0] = np.nan
    assert np.isnan(_checks.as_array("load", y, allow_nan=True)[0])


def test_negative_and_range_checks():
    with pytest.raises(NegativeValueError) as info:
        _checks.check_nonnegative("normal_force", -1.0, "N")
    assert "normal_force=-1.0" in str(info.value) and ">= 0" in str(info.value)
    with pytest.raises(NegativeValueError):
        _checks.check_positive("pitch", 0.0)
    assert _checks.check_range("mu", 0.5, 0.0, 2.0) == 0.5
    with pytest.raises(InputError):
        _checks.check_range("mu", 3.0, 0.0, 2.0)
    with pytest.raises(NonFiniteError):
        _checks.check_positive("pitch", math.nan)


def test_unknown_name_lists_valid_names():
    with pytest.raises(UnknownNameError) as info:
        _checks.check_name("object", "spanner", ["screwdriver", "hex_key"])
    assert "spanner" in str(info.value)
    assert "hex_key, screwdriver" in str(info.value)
    assert isinstance(info.value, KeyError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    "value, kind",
    [(np.zeros(8), "ndarray"), (np.zeros(1), "ndarray"), (["left"], "list"), (3, "int"),
     (None, "NoneType"), (b"left", "bytes")],
)  # fmt: skip
def test_check_name_refuses_what_is_no_name(value, kind):
    # an array compared with the names raised numpy's "truth value ... is ambiguous"
    with pytest.raises(UnknownNameError) as info:
        _checks.check_name("pad", value, ["left", "right"])
    msg = str(info.value)
    assert (
        msg.startswith("pad=") and f"expected a name (str), not {kind}, one of left, right" in msg
    )
    assert info.value.valid == ["left", "right"] and info.value.value is value
    assert _checks.check_name("pad", np.str_("left"), ["left", "right"]) == "left"


def test_seed_check():
    assert _checks.check_seed("seed", np.uint32(7)) == 7
    assert _checks.check_seed("seed", None, allow_none=True) is None
    with pytest.raises(NegativeValueError, match="seed=-1: expected a non-negative integer"):
        _checks.check_seed("seed", -1)
    for bad in (1.5, 2.0, True, "3", None):
        with pytest.raises(InputError, match="seed"):
            _checks.check_seed("seed", bad)


def test_flag_check():
    assert _checks.check_flag("exact", True) is True
    assert _checks.check_flag("exact", np.bool_(False)) is False
    for bad in (1, 0, "yes", None, 1.0):
        with pytest.raises(InputError, match="exact=.*expected True or False"):
            _checks.check_flag("exact", bad)


def test_unit_vector_check():
    _checks.check_unit_vector("normal", [0, 0, 1])
    with pytest.raises(InputError) as info:
        _checks.check_unit_vector("normal", [0, 0, 2])
    assert "norm is 2" in str(info.value)


def test_bench_and_validate_print_one_json_object(capsys):
    assert main(["bench", "--json", "--scale", "0.02", "--only", "objects"]) == 0
    out = capsys.readouterr().out
    data = json.loads(out)
    assert data["results"] and all(r["name"].startswith("objects.") for r in data["results"])
    assert out.strip().count("\n") == 0


@pytest.mark.parametrize("command", ["bench", "validate"])
def test_unknown_area_names_are_rejected_with_the_valid_ones(command, capsys):
    assert main([command, "--only", "objects", "nope"] if command == "bench" else
                [command, "--only", "contact", "nope"]) == 2  # fmt: skip
    err = capsys.readouterr().err
    assert f"tactile-grasp {command}: error: --only='nope': expected one of" in err
    assert ("sensor" in err and "grasp" in err) and "results" not in err
    with pytest.raises(SystemExit):  # --only without a name is argparse's error
        main([command, "--only"])


@pytest.mark.parametrize("scale", ["nan", "inf", "0", "-1"])
def test_bench_scale_must_be_finite_and_positive(scale, capsys):
    assert main(["bench", "--scale", scale, "--only", "objects"]) == 2
    err = capsys.readouterr().err
    assert f"--scale={float(scale)!r}: expected a finite positive number" in err


def test_a_reader_that_stops_early_gets_no_traceback():
    """``tactile-grasp ... | head``: the summary's write meets a closed pipe; the
    command ends quietly with its own exit code instead of a BrokenPipeError."""
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "tactile_grasp", "validate", "--only", "contact"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.close()  # the reader is gone before anything is printed
    err = proc.stderr.read().decode()
    proc.stderr.close()
    assert proc.wait(timeout=120) == 0, err
    assert "Traceback" not in err and "BrokenPipe" not in err, err


def test_bench_discover_cases_rejects_an_unknown_area():
    from tactile_grasp.bench import area_names, discover_cases

    assert {"sensor", "objects"} <= set(area_names())
    with pytest.raises(UnknownNameError, match="areas='nope'"):
        discover_cases(["nope"])


def test_bench_harness_medians_baseline_and_failures():
    import time

    from tactile_grasp.bench import BenchCase, run_cases

    def slow():
        return lambda: time.sleep(2e-3)

    def fast():
        return lambda: time.sleep(2e-4)

    def broken():
        def f():
            raise RuntimeError("boom")

        return f

    cases = [
        BenchCase("t.slow", slow, unit="ms", warmup=1, repeats=10),
        BenchCase("t.fast", fast, unit="ms", baseline="t.slow", warmup=1, repeats=10),
        BenchCase("t.broken", broken, warmup=1, repeats=5),
    ]
    res = {r.name: r for r in run_cases(cases)}
    assert res["t.slow"].value >= 2.0  # [ms] per call, at least the sleep
    assert res["t.fast"].speedup_vs_baseline > 2.0
    assert "boom" in res["t.broken"].error and res["t.broken"].value != res["t.broken"].value


def test_lower_floors_never_import_higher_ones():
    # DESIGN.md's floors: a package may import only its own floor and those below
    import ast
    import pathlib

    import tactile_grasp

    floor = {
        "contact": 1,
        "objects": 1,
        "hand": 1,
        "sensor": 2,
        "grasp": 2,
        "perception": 3,
        "dataset": 3,
        "estimation": 4,
        "planning": 5,
        "tasks": 6,
        "sim": 7,
        "viz": 8,
    }
    root = pathlib.Path(tactile_grasp.__file__).parent
    bad = []
    for path in root.rglob("*.py"):
        rel = path.relative_to(root).parts
        if len(rel) < 2 or rel[0] not in floor:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.ImportFrom):
                continue
            mod = node.module or ""
            if node.level >= 2:
                target = mod.split(".")[0]
            elif node.level == 0 and mod.startswith("tactile_grasp."):
                target = mod.split(".")[1]
            else:
                continue
            if floor.get(target, 0) > floor[rel[0]]:
                bad.append(f"{'/'.join(rel)}:{node.lineno} imports {mod}")
    assert not bad, bad


def test_one_gravity_for_every_model():
    """The simulators, estimators, planner and detector read one standard gravity, and no
    module spells its own (a frame rendered with 9.81 and read with 9.80665 biases
    every mass and lever arm by 0.03 %)."""
    import re
    from pathlib import Path

    import tactile_grasp
    from tactile_grasp._constants import GRAVITY
    from tactile_grasp.dataset.simulator import GRAVITY as g_dataset
    from tactile_grasp.estimation import DEFAULT_GRAVITY_IN_HAND
    from tactile_grasp.estimation import GRAVITY as g_pose
    from tactile_grasp.perception.detector.data import GRAVITY as g_detector
    from tactile_grasp.tasks import GRAVITY as g_tasks

    assert GRAVITY == 9.80665
    assert g_dataset == g_pose == g_detector == g_tasks == DEFAULT_GRAVITY_IN_HAND[2] == GRAVITY
    root = Path(tactile_grasp.__file__).parent
    literal = re.compile(r"(?<![\d.])9\.8(?:0665|1)?(?![\d])")
    spelled = []
    for path in root.rglob("*.py"):
        if path.name == "_constants.py":
            continue
        for n, line in enumerate(path.read_text().splitlines(), 1):
            code = line.split("#", 1)[0]
            if literal.search(code) and "``" not in code:
                spelled.append(f"{path.relative_to(root)}:{n}: {line.strip()}")
    assert not spelled, spelled


def test_text_and_bools_are_no_numbers():
    """``"3"`` or ``True`` for a force is a caller's slip: refused by name, as ``[3.0]``
    is, not read as 3 N or 1 N."""
    from tactile_grasp._checks import as_finite_float, check_positive
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.sensor import simulate

    assert as_finite_float("x", np.float32(2.5)) == 2.5
    for bad in ("3", b"3", True, np.bool_(True)):
        with pytest.raises(InputError, match="x=.*expected a number"):
            check_positive("x", bad)
    with pytest.raises(InputError, match="normal_force"):
        simulate("fingertip_16x16", "hex_key", normal_force="3")


def test_check_int_refuses_what_is_no_count():
    from tactile_grasp._checks import check_int
    from tactile_grasp.exceptions import InputError

    assert check_int("n", np.int64(3), 1) == 3 and type(check_int("n", 3)) is int
    for bad in (2.7, True, np.bool_(True), "3", 0):
        with pytest.raises(InputError, match=r"n=.*expected an integer >= 1 \(frames\)"):
            check_int("n", bad, 1, "frames")


@pytest.mark.parametrize(
    ("area", "case"), [("loop_tool", "hex_key"), ("loop_button", "button_round")]
)
def test_the_loop_benches_replay_their_stream_more_than_once(area, case):
    # the full-scale bench replays its recorded stream several times; the frames kept
    # their timestamps, so the planner refused the second lap as going back in time
    import importlib

    mod = importlib.import_module(f"tactile_grasp.bench.{area}")
    call = mod._cycle(case)()
    for _ in range(2 * mod._N_FRAMES + 3):
        step = call()
    from tactile_grasp.planning.planner import ACTIONS

    assert step.action in ACTIONS and step.action != "abort", step.reason
    assert "repeated" not in step.reason
