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
    # what reruns it: the base seed, the count and the version
    from tactile_grasp import __version__

    assert (data["seed"], data["n_trials"], data["version"]) == (3, 1, __version__)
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


# (argv, flag, kind): every output flag, "file" or "dir"
OUTPUT_FLAGS = [
    (["simulate", "--object", "hex_key"], "--png", "file"),
    (["inspect", "--object", "hex_key"], "--png", "file"),
    (["run", "knob", "--trials", "1"], "--export-html", "file"),
    (["train", "detector", "--epochs", "1", "--no-progress"], "--out", "file"),
    (["train", "detector", "--epochs", "1", "--no-progress"], "--pr-png", "file"),
    (["train", "detector", "--epochs", "1", "--no-progress"], "--cache", "file"),
    (["train", "verifier", "--no-progress"], "--out", "file"),
    (["dataset", "--objects", "button_round", "--no-progress"], "--out", "dir"),
    (["demo", "--no-loop"], "--out", "dir"),
    (["eval", "detector", "--n", "1", "--multi-n", "0", "--no-progress"], "--coco-out", "dir"),
]


@pytest.mark.parametrize(
    "argv,flag,kind", OUTPUT_FLAGS, ids=[f"{a[0]}-{a[1]}{f}" for a, f, _ in OUTPUT_FLAGS]
)
def test_output_paths_of_the_wrong_kind_are_rejected_up_front(
    argv, flag, kind, capsys, tmp_path, monkeypatch
):
    from tactile_grasp.sensor.simulator import PadSimulator

    def no_work(*args, **kwargs):  # every command's work simulates frames
        raise AssertionError("a frame was simulated before the output flag was checked")

    monkeypatch.setattr(PadSimulator, "simulate", no_work)
    wrong = tmp_path / "taken"
    if kind == "file":
        wrong.mkdir()  # a file output whose path is a directory
        expected = "expected a file path, not an existing directory"
    else:
        wrong.write_text("x")  # a directory output whose path is a file
        expected = "expected a directory, not an existing file"
    if argv[:2] == ["train", "detector"] and flag != "--out":
        argv = [*argv, "--out", str(tmp_path / "det.pt")]  # never the working directory
    code = main([*argv, flag, str(wrong)])
    captured = capsys.readouterr()
    assert code == 2, captured.out
    assert f"error: {flag}='{wrong}': {expected}" in captured.err
    # a folder below an existing file cannot be created
    blocked = tmp_path / "file.txt"
    blocked.write_text("x")
    assert main([*argv, flag, str(blocked / "sub" / "out.png")]) == 2
    assert f"{blocked} is a file" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["simulate", "inspect"])
def test_png_creates_missing_parent_folders_like_export_html(command, capsys, tmp_path):
    png = tmp_path / "a" / "b" / "frame.png"
    assert main([command, "--object", "hex_key", "--png", str(png)]) == 0
    assert png.stat().st_size > 1000 and str(png) in capsys.readouterr().out


def _no_frames(*args, **kwargs):
    raise AssertionError("frames simulated before the arguments were checked")


@pytest.mark.parametrize(
    "flags,text",
    [
        (["--multi-n", "-1"], "--multi-n=-1: expected an integer >= 0"),
        (["--score-threshold", "2"], "--score-threshold=2.0: expected a number in [0, 1]"),
        (["--noise", "-1"], "--noise=-1.0: expected a fraction in [0, 1) (of full scale)"),
        (["--noise", "1"], "--noise=1.0: expected a fraction in [0, 1) (of full scale)"),
        (["--nms", "soft"], "--nms='soft': expected one of gaussian, hard"),
        (
            ["--weights", "nope.pt"],
            "--weights='nope.pt': expected a shipped variant (default, robust) or an existing checkpoint",
        ),
    ],
)
def test_eval_detector_checks_its_flags_before_simulating(flags, text, capsys, monkeypatch):
    monkeypatch.setattr("tactile_grasp.perception.detector.data.simulate_frames", _no_frames)
    assert main(["eval", "detector", "--n", "2", "--no-progress", *flags]) == 2
    assert f"tactile-grasp eval detector: error: {text}" in capsys.readouterr().err


def test_eval_perception_progress_ends_at_n_of_n(capsys):
    assert main(["eval", "perception", "--n", "3", "--json"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == "eval perception: 3/3 frames"


def test_eval_perception_noise_error_shows_the_value(capsys):
    assert main(["eval", "perception", "--noise", "nan"]) == 2
    assert "--noise=nan: expected a fraction in [0, 1) (of full scale)" in capsys.readouterr().err


def test_demo_checks_trials_before_writing(capsys, tmp_path):
    out = tmp_path / "demo"
    assert main(["demo", "--trials", "0", "--out", str(out)]) == 2
    assert "tactile-grasp demo: error: --trials=0: expected a positive integer" in (
        capsys.readouterr().err
    )
    assert not out.exists()


def test_run_no_progress_writes_nothing_to_stderr(capsys):
    assert main(["run", "knob", "--trials", "1", "--json", "--no-progress"]) == 0
    assert capsys.readouterr().err == ""


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # pyzmq's, on meshcat's import
def test_demo_loop_writes_its_files_and_no_progress_keeps_stderr_quiet(capsys, tmp_path):
    # demo had no --no-progress (run, eval, dataset and train have it): its three tool
    # runs drew progress bars on stderr whatever was asked
    out = tmp_path / "demo"
    argv = ["demo", "--trials", "1", "--out", str(out), "--json", "--no-progress"]
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert captured.err == ""
    data = json.loads(captured.out)
    assert sorted(data["tool_task"]) == ["hex_key", "screwdriver", "star_key"]
    for obj, run in data["tool_task"].items():
        assert run["n_trials"] == 1 and run["success_rate"] == 1.0, obj
        assert abs(run["trials"][0]["final_cog_offset_mm"]) <= 2.0, obj
        html = out / f"tool_{obj}.html"
        assert run["html"] == str(html) and html.stat().st_size > 10_000
        assert (out / f"tool_{obj}_convergence.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for name in ("button_press", "screwdriver_pinch"):
        assert (out / f"{name}.png").read_bytes()[:4] == b"\x89PNG"


def test_a_trial_that_raises_names_itself_for_a_rerun(monkeypatch):
    from tactile_grasp.sim import trial as trial_mod

    def boom(name, seed, faults="none", recorder=None):
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError) as info:
        trial_mod.run_trials("knob", trials=2, seed=5, progress=False, trial_fn=boom)
    note = info.value.__notes__[0]
    assert note.startswith("in trial 0 of run_trials('knob', 'knob_eccentric', seed=5")
    assert f"run_trial('knob_eccentric', {trial_mod.trial_seed(5, 0)}" in note

    # with options, the rerun the note names passes them too
    def boom_at(name, seed, faults="none", recorder=None, *, target=None):
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError) as info:
        trial_mod.run_trials(
            "knob", trials=1, seed=5, progress=False, trial_fn=boom_at, options={"target": 0.5}
        )
    assert info.value.__notes__[0].endswith("faults='none', target=0.5)")


def test_large_base_seeds_give_trials_of_their_own():
    from tactile_grasp.sim.trial import trial_seed

    # the trials of every run reported so far keep their seeds (README, JSON outputs)
    assert (trial_seed(0, 0), trial_seed(0, 1)) == (2968811710, 3964924996)
    # a base seed past 32 bits ran its words into the index's: [2**32, 0] hashed as
    # [0, 1, 0], the same as [0, 1] (trailing zero words do not change a SeedSequence)
    pairs = [((2**32, 0), (0, 1)), ((5 + 7 * 2**32, 0), (5, 7)), ((2**64, 0), (0, 2**32))]
    for big, small in pairs:
        assert trial_seed(*big) != trial_seed(*small), (big, small)
    seeds = {trial_seed(b, i) for b in (0, 1, 2**32 - 1, 2**32, 2**32 + 1, 2**64) for i in range(8)}
    assert len(seeds) == 48


def test_knob_flags_set_the_turn_and_a_detent_turn_stays_when_released(capsys):
    import math

    from tactile_grasp.objects import EccentricKnob

    argv = ["run", "knob", "--trials", "3", "--faults", "default", "--json", "--no-progress"]
    assert main([*argv, "--detents", "-2"]) == 0
    trials = json.loads(capsys.readouterr().out)["trials"]
    pitch = EccentricKnob().detent_pitch
    for t in trials:
        m = t["metrics"]
        assert m["target_rad"] == pytest.approx(-2 * pitch)
        assert t["success"]
        # a turn of whole detents ends where the start sat in its detent: the detents
        # hold it there when the hand lets go (a seeded target off a detent moved
        # by up to half a pitch; README: released median 7 deg)
        assert abs(m["released_angle_error_rad"]) < math.radians(1.0)
    assert main([*argv[:3], "1", "--json", "--no-progress", "--target-deg", "45"]) == 0
    (t,) = json.loads(capsys.readouterr().out)["trials"]
    assert t["metrics"]["target_rad"] == pytest.approx(math.radians(45.0))


@pytest.mark.parametrize(
    "argv,text",
    [
        (["knob", "--detents", "0"], "--detents=0: expected a number of detent positions"),
        (["knob", "--detents", "13"], "--detents=13: expected a number of detent positions"),
        (["knob", "--target-deg", "400"], "--target-deg=400.0: expected a rotation"),
        (["knob", "--target-deg", "nan"], "--target-deg=nan: expected a rotation"),
        (["tool", "--detents", "2"], "--detents=2: expected no knob flag for the tool task"),
    ],
)
def test_knob_flags_are_checked_before_any_trial(argv, text, capsys):
    assert main(["run", *argv, "--trials", "1", "--no-progress"]) == 2
    assert text in capsys.readouterr().err


def test_run_trials_options_reach_every_trial_and_unknown_ones_are_named():
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.sim import trial as trial_mod

    seen = []

    def fake(name, seed, faults="none", recorder=None, *, target=None):
        seen.append(target)
        return trial_mod.TrialResult("knob", name, seed, faults, True)

    trial_mod.run_trials("knob", trials=2, progress=False, trial_fn=fake, options={"target": 0.3})
    assert seen == [0.3, 0.3]
    with pytest.raises(InputError, match=r"options\['tagret'\]"):
        trial_mod.run_trials("knob", trials=1, progress=False, trial_fn=fake, options={"tagret": 1})
    with pytest.raises(InputError, match=r"options\['seed'\]"):
        trial_mod.run_trials("knob", trials=1, progress=False, trial_fn=fake, options={"seed": 1})


def test_run_exits_1_when_no_trial_succeeds(capsys, monkeypatch):
    # the scenario scripts exit 1 when no trial succeeded, tactile-grasp run exited 0
    # (a knob whose detent the pinch cannot hold: every trial fails)
    import functools

    from tactile_grasp.objects import EccentricKnob
    from tactile_grasp.sim import knob_trial

    real = knob_trial.run_trial

    @functools.wraps(real)
    def stiff(*args, **kwargs):
        return real(*args, **{**kwargs, "knob": EccentricKnob(detent_torque=1.0)})

    monkeypatch.setattr(knob_trial, "run_trial", stiff)
    argv = ["run", "knob", "--trials", "1", "--target-deg", "360", "--json", "--no-progress"]
    assert main(argv) == 1
    data = json.loads(capsys.readouterr().out)  # the JSON still comes
    assert data["success_rate"] == 0.0
    assert data["trials"][0]["failure_reason"].startswith("infeasible")


def test_demo_exits_1_when_a_tool_has_no_successful_trial(capsys, tmp_path, monkeypatch):
    """`run` exits 1 when no trial succeeds; `demo` exited 0 whatever its trials did."""
    import dataclasses

    from tactile_grasp.sim import tool_trial
    from tactile_grasp.sim import trial as trial_mod

    real = trial_mod.run_trials

    def failing(task, obj, **kw):
        def fn(name, seed, faults="none", recorder=None):
            r = tool_trial.run_trial(name, seed, faults, recorder=recorder)
            return dataclasses.replace(r, success=False, failure_reason="forced by the test")

        return real(task, obj, **kw, trial_fn=fn if obj == "hex_key" else None)

    monkeypatch.setattr(trial_mod, "run_trials", failing)
    out = tmp_path / "demo"
    argv = ["demo", "--trials", "1", "--out", str(out), "--no-progress"]
    assert main(argv) == 1
    text = capsys.readouterr().out
    assert "tool/hex_key      success 0% of 1" in text
    assert text.rstrip().endswith("no trial succeeded for hex_key")
