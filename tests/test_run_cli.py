"""``tactile-grasp run``: one JSON object with the contract keys, and the HTML export;
the argument errors every command shares (seeds, ``--json``, output paths)."""

import json

import pytest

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


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--object", "hex_key", "--faults", "default"],
        ["inspect", "--object", "hex_key"],
        ["eval", "perception", "--n", "1"],
        ["eval", "detector", "--n", "1", "--no-progress"],
        ["eval", "pose", "--n", "1", "--no-progress"],
        ["run", "tool", "--trials", "1"],
        ["demo", "--no-loop"],
    ],
    ids=lambda a: " ".join(a[:2]),
)
def test_every_command_rejects_a_negative_seed_up_front(argv, capsys, tmp_path):
    if argv[0] == "demo":
        argv = [*argv, "--out", str(tmp_path / "demo")]
    code = main([*argv, "--seed", "-1"])
    err = capsys.readouterr().err
    prog = "tactile-grasp " + " ".join(argv[:2] if argv[0] == "eval" else argv[:1])
    assert code == 2
    assert f"{prog}: error: --seed=-1: expected a non-negative integer" in err
    assert not (tmp_path / "demo").exists()  # checked before any work


@pytest.mark.parametrize("where", ["group", "target"])
def test_json_works_before_and_after_the_target(where, capsys):
    flags = ["--n", "2", "--multi-n", "0", "--no-progress", "--no-verify"]
    argv = (
        ["eval", "--json", "detector", *flags]
        if where == "group"
        else ["eval", "detector", "--json", *flags]
    )
    assert main(argv) == 0
    out = capsys.readouterr().out
    data = json.loads(out)  # one JSON object, not the readable summary
    assert data["n_frames"] == 2 and out.strip().count("\n") == 0
    assert main(["eval", "detector", *flags]) == 0
    assert capsys.readouterr().out.startswith("detector on 2 fresh frames")


def test_group_json_reports_errors_as_json(capsys):
    assert main(["train", "--json", "detector", "--epochs", "0"]) == 2
    assert json.loads(capsys.readouterr().out)["error"] == "InputError"
