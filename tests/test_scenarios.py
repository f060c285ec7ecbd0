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
