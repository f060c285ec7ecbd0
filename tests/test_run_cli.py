"""``tactile-grasp run``: one JSON object with the contract keys, and the HTML export."""

import json

from tactile_grasp.cli import main


def test_run_json_and_export_html(capsys, tmp_path):
    html = tmp_path / "knob.html"
    code = main(
        ["run", "knob", "--trials", "1", "--seed", "3", "--json", "--export-html", str(html)]
    )
    out = capsys.readouterr().out
    data = json.loads(out)  # exactly one JSON object on stdout
    assert code == 0
    assert {"task", "object", "success_rate", "trials", "loop_hz"} <= set(data)
    assert data["task"] == "knob" and data["object"] == "knob_eccentric"
    t = data["trials"][0]
    assert {
        "success",
        "final_cog_offset_mm",
        "regrasps",
        "peak_force_N",
        "slips",
        "drops",
        "failure_reason",
    } <= set(t)
    page = html.read_text()
    assert "MeshCat.Viewer" in page and "tactile_grasp knob" in page
    assert page.count("_cmd(") > 50


def test_run_rejects_an_object_of_another_task(capsys):
    code = main(["run", "tool", "--object", "button_rect", "--trials", "1"])
    err = capsys.readouterr().err
    assert code == 2 and "button_rect" in err and "hex_key" in err
