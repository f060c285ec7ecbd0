import json

import numpy as np
import pytest

from tactile_grasp.cli import main


def _run(capsys, *argv):
    rc = main(["simulate", *argv])
    out = capsys.readouterr().out
    return rc, out


def test_simulate_json_reports_the_frame_and_truth(capsys):
    rc, out = _run(
        capsys,
        "--object",
        "screwdriver",
        "--force",
        "5",
        "--offset-mm",
        "-30",
        "0",
        "--tangential",
        "0",
        "0.5",
        "--torsion",
        "0.01",
        "--json",
    )
    assert rc == 0
    data = json.loads(out)
    np.testing.assert_allclose(data["total_force_N"], [0.0, 0.5, 5.0], atol=1e-6)
    assert data["torsion_Nm"] == pytest.approx(0.01, rel=0.02)
    assert data["truth"]["object"] == "screwdriver"
    assert data["truth"]["cog_offset_m"] == pytest.approx(-0.03, abs=1e-9)
    assert len(data["truth"]["boxes"]) >= 1
    assert data["pad"]["rows"] == 16
    assert np.array(data["forces_N"]).shape == (16, 16, 3)


def test_simulate_summary_png_and_faults(capsys, tmp_path):
    png = tmp_path / "edge.png"
    rc, out = _run(
        capsys,
        "--object",
        "hex_key",
        "--roll-deg",
        "30",
        "--faults",
        "default",
        "--seed",
        "3",
        "--png",
        str(png),
    )
    assert rc == 0 and "hex_key" in out and png.stat().st_size > 10_000
    rc, out = _run(
        capsys, "--object", "button_round", "--pad", "uskin_4x4", "--faults", "default", "--json"
    )
    data = json.loads(out)
    assert np.array(data["forces_N"]).shape == (4, 4, 3)


def test_simulate_unknown_object_is_a_clean_error(capsys):
    rc = main(["simulate", "--object", "spanner", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert rc == 2 and data["error"] == "UnknownNameError" and "hex_key" in data["message"]


@pytest.mark.parametrize("command", ["simulate", "inspect"])
def test_the_summary_names_the_contact_surface(command, capsys):
    from tactile_grasp.objects import get_object

    first, *others = [c.name for c in get_object("hex_key").contact_surfaces]
    assert main([command, "--object", "hex_key"]) == 0
    out = capsys.readouterr().out
    assert f"{first} (the default; others: {', '.join(others)})" in out
    assert main([command, "--object", "hex_key", "--surface", others[0], "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["surface"] == others[0]


@pytest.mark.parametrize(
    "flags,text",
    [
        (["--depth-mm", "-1"], "--depth-mm=-1.0: expected a finite number >= 0 in mm"),
        (["--force", "nan"], "--force=nan: expected a finite number >= 0 in N"),
        (["--offset-mm", "nan", "0"], "--offset-mm=[nan, 0.0]: expected two finite numbers"),
        (["--offset-mm", "100", "0"], "--offset-mm=[100.0, 0.0]: expected a grasp offset"),
        (["--angle-deg", "inf"], "--angle-deg=inf: expected a number in [-360, 360] in deg"),
        (["--roll-deg", "nan"], "--roll-deg=nan: expected a number in [-360, 360] in deg"),
        # a turn and more is a typo, as dataset's angles (1e9 wrapped without a word)
        (["--angle-deg", "1e9"], "--angle-deg=1000000000.0: expected a number in [-360, 360]"),
        (["--tangential", "0", "inf"], "--tangential=[0.0, inf]: expected two finite numbers"),
        (["--torsion", "nan"], "--torsion=nan: expected a finite number"),
        (["--temperature-k", "0"], "--temperature-k=0.0: expected a number in [200, 400] in K"),
        (["--seed", "5"], "--seed=5: expected --faults default or harsh with it"),
        (["--png", "x.txt"], "--png='x.txt': expected a file name ending in .png"),
        (["--temperature-k", "500"], "--temperature-k=500.0: expected a number in [200, 400]"),
        (["--depth-mm", "50"], "--depth-mm=50.0: expected an indentation below 9 mm"),
        (["--force", "1e6"], "--force=1000000.0: expected a load pad fingertip_16x16 can carry"),
        (["--surface", "tip"], "--surface='tip': expected one of long_arm_edge, long_arm_flat"),
        (["--pad", "nopad"], "--pad='nopad': expected a pad preset (fingertip_16x16"),
    ],
)
@pytest.mark.parametrize("command", ["simulate", "inspect"])
def test_bad_contact_flags_name_the_flag_and_the_value_typed(command, flags, text, capsys):
    assert main([command, "--object", "hex_key", *flags]) == 2
    err = capsys.readouterr().err
    assert f"tactile-grasp {command}: error: {text}" in err


def test_unknown_object_names_the_object_flag(capsys):
    assert main(["simulate", "--object", "spanner"]) == 2
    assert "--object='spanner': expected one of" in capsys.readouterr().err
