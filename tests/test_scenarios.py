"""The closed-loop scenario scripts run headless and report every trial."""

import importlib.util
import os

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
SCEN = os.path.join(os.path.dirname(HERE), "scenarios")


def _load(name):
    spec = importlib.util.spec_from_file_location(name, os.path.join(SCEN, f"{name}.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize(
    "name,extra",
    [("tool_pickup", ["--object", "hex_key"]), ("button_press", []), ("knob_turn", [])],
)
def test_scenario_runs_one_trial(name, extra, capsys, tmp_path):
    html = tmp_path / f"{name}.html"
    code = _load(name).main(["--trials", "1", "--seed", "1", "--export-html", str(html), *extra])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "success 100% over 1 trials" in out
    assert html.stat().st_size > 10_000


@pytest.mark.parametrize("name", ["tool_pickup", "button_press", "knob_turn"])
@pytest.mark.parametrize(
    "argv,text",
    [
        (["--trials", "0"], "--trials=0: expected a positive integer"),
        (["--seed", "-1"], "--seed=-1: expected a non-negative integer"),
    ],
)
def test_scenario_bad_arguments_are_a_clean_error(name, argv, text, capsys):
    assert _load(name).main(argv) == 2
    captured = capsys.readouterr()
    assert f": error: {text}" in captured.err  # "<script>: error: ..." (prog is argv[0])
    assert "Traceback" not in captured.err and captured.out == ""


def test_scenario_script_exits_2_without_a_traceback():
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, os.path.join(SCEN, "knob_turn.py"), "--trials", "0"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip() == "knob_turn.py: error: --trials=0: expected a positive integer"


def test_scenario_json_is_the_run_commands_summary(capsys):
    import json

    from tactile_grasp.cli import main as cli_main

    argv = ["--trials", "1", "--seed", "1", "--no-progress", "--json"]
    assert _load("knob_turn").main(argv) == 0
    data = json.loads(capsys.readouterr().out)  # exactly one JSON object on stdout
    assert cli_main(["run", "knob", *argv]) == 0
    run = json.loads(capsys.readouterr().out)
    assert data.keys() == run.keys()
    for key in ("task", "object", "faults", "seed", "n_trials", "success_rate"):
        assert data[key] == run[key]
    assert [t["seed"] for t in data["trials"]] == [t["seed"] for t in run["trials"]]
    assert data["success_rate"] == 1.0


def test_scenario_json_error_is_one_json_object(capsys):
    import json

    assert _load("knob_turn").main(["--trials", "0", "--json"]) == 2
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert data["error"] == "InputError"
    assert data["message"] == "--trials=0: expected a positive integer"
    assert "error: --trials=0" in captured.err
