"""Fresh-user findings on the commands: eval perception's --pad, the NMS study's default
size and progress, the verifier's own-call summary, help texts, flags checked before
any work (dataset --backend, run --export-html's suffix, run --object), a clean
no-contact inspection, simulate's indentation warning and what --faults none reads."""

import json
import os
import time
import warnings
from types import SimpleNamespace

import numpy as np
import pytest

from tactile_grasp.cli import main


class Stop(Exception):
    """Raised by a stand-in to end a command once it has been reached."""


def _help(capsys, *argv) -> str:
    with pytest.raises(SystemExit):
        main([*argv, "--help"])
    return " ".join(capsys.readouterr().out.split())  # argparse wraps the lines


# -- 1. eval perception --pad --------------------------------------------------------


def test_generate_frames_takes_the_pad_and_draws_the_same_contacts_on_every_pad():
    from tactile_grasp.perception.evaluate import generate_frames

    default = list(generate_frames(5, 2))
    fine = list(generate_frames(5, 2, pad="fingertip_32x32"))
    assert [f.pad.name for f, *_ in default] == ["fingertip_16x16"] * 2
    assert [f.pad.name for f, *_ in fine] == ["fingertip_32x32"] * 2
    assert fine[0][0].forces.shape == (32, 32, 3)
    for (a, case_a, *_), (b, case_b, *_) in zip(default, fine):
        assert case_a == case_b
        np.testing.assert_allclose(a.truth.applied_force, b.truth.applied_force, rtol=1e-12)
        assert a.truth.axis_angle == b.truth.axis_angle


def test_evaluate_scores_on_the_chosen_pad_with_its_noise_floor(monkeypatch):
    import tactile_grasp.perception.evaluate as ev

    seen = []
    score = ev.score_frame

    def spy(p, frame, case, straight, multi, noise_sigma):
        seen.append((frame.pad.name, noise_sigma))
        return score(p, frame, case, straight, multi, noise_sigma)

    monkeypatch.setattr(ev, "score_frame", spy)
    r = ev.evaluate(seed=3, n=1, noise=0.02, pad="fingertip_32x32")
    assert r["pad"] == "fingertip_32x32"
    # the resolvable IoU's floor: 2 % of the 0.5 mm pad's 0.125 N range, not the 0.5 N one
    assert seen == [("fingertip_32x32", pytest.approx(0.02 * 0.125))]


def test_eval_perception_pad_flag(capsys):
    assert main(["eval", "perception", "--n", "1", "--pad", "fingertip_32x32", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["pad"] == "fingertip_32x32"
    assert "fingertip_32x32" in _help(capsys, "eval", "perception")


@pytest.mark.parametrize(
    "flags,text",
    [
        (
            ["--pad", "palm"],
            "--pad='palm': expected a pad preset (fingertip_16x16, fingertip_32x32",
        ),
        (["--noise", "2"], "--noise=2.0: expected a fraction in [0, 1) (of full scale)"),
        (["--noise", "1"], "--noise=1.0: expected a fraction in [0, 1)"),
    ],
)
def test_eval_perception_checks_pad_and_noise_before_any_frame(flags, text, capsys, monkeypatch):
    import tactile_grasp.perception.evaluate as ev

    def no_frames(*args, **kwargs):
        raise AssertionError("frames generated before the flags were checked")

    monkeypatch.setattr(ev, "generate_frames", no_frames)
    assert main(["eval", "perception", *flags]) == 2
    assert f"tactile-grasp eval perception: error: {text}" in capsys.readouterr().err


def test_check_fraction_accepts_zero_to_just_below_one():
    from tactile_grasp.commands._args import check_fraction
    from tactile_grasp.exceptions import InputError

    assert check_fraction("--noise", 0.0) == 0.0
    assert check_fraction("--noise", 0.999) == 0.999
    for bad in (1.0, -0.01, float("inf"), "x"):
        with pytest.raises(InputError, match="--noise"):
            check_fraction("--noise", bad)


# -- 2. eval detector: the NMS study's size and progress -----------------------------


@pytest.mark.parametrize(
    "flags,n,progress",
    [
        (["--n", "3"], 3, True),  # min(240, --n)
        (["--n", "3", "--no-progress"], 3, False),
        (["--n", "3", "--multi-n", "5", "--no-progress"], 5, False),
    ],
)
def test_eval_detector_multi_n_defaults_to_min_240_n(flags, n, progress, monkeypatch):
    import tactile_grasp.perception.detector.evaluate as ev
    from tactile_grasp.sensor import get_pad

    calls = []

    def record(seed, k, noise, **kw):
        calls.append((k, kw))
        raise Stop

    monkeypatch.setattr(ev, "multi_contact_frames", record)
    with pytest.raises(Stop):
        main(["eval", "detector", *flags])
    assert calls[0][0] == n
    assert calls[0][1]["progress"] is progress
    assert calls[0][1]["pad"] is get_pad("fingertip_16x16")  # the detector's pad


def test_default_multi_n_keeps_240_for_the_default_n():
    from tactile_grasp.commands.eval_detector import default_multi_n

    assert default_multi_n(700) == 240 and default_multi_n(8) == 8


def _fake_sweep(monkeypatch, box_counts):
    """``multi_contact_frames`` on a stand-in sweep: each round's samples carry the number
    of boxes their frame has; returns the list of rendered (round seed, index)."""
    import tactile_grasp.perception.detector.data as data

    rendered = []

    def sweep(split, *, seed, objects, surfaces):
        return [
            {"object": "hex_key", "seed": seed, "i": i, "k": k} for i, k in enumerate(box_counts)
        ]

    def render(smp, pad, faults, index):
        rendered.append((smp["seed"], smp["i"]))
        f = np.full((pad.rows, pad.cols, 3), smp["i"], np.float32)
        return f, np.zeros((smp["k"], 4)), np.zeros(smp["k"], np.int64)

    monkeypatch.setattr(data, "sweep_samples", sweep)
    monkeypatch.setattr(data, "_render", render)
    return rendered


def test_multi_contact_frames_stops_rendering_at_the_nth_frame(monkeypatch, capsys):
    from tactile_grasp.perception.detector.evaluate import multi_contact_frames

    rendered = _fake_sweep(monkeypatch, [1, 2, 3, 1])
    fs = multi_contact_frames(7, 3, progress=True)
    # round 0 gives two frames with >= 2 boxes, round 1 (seed + 100000) the third
    assert [len(b) for b in fs.boxes] == [2, 3, 2]
    assert rendered == [(7, 0), (7, 1), (7, 2), (7, 3), (100007, 0), (100007, 1)]
    assert fs.forces[:, 0, 0, 0].tolist() == [1, 2, 1] and fs.meta["rounds"] == 2
    assert "simulate multi-contact frames" in capsys.readouterr().err
    rendered.clear()
    assert len(multi_contact_frames(7, 0)) == 0 and rendered == []
    assert len(multi_contact_frames(7, 50, max_rounds=2)) == 4  # what two rounds hold


# -- 3. the verifier's summary -------------------------------------------------------


def test_verifier_summary_warms_up_before_timing():
    from tactile_grasp.perception.detector.evaluate import verifier_summary

    calls = []

    def hex_torx(frame):
        if not calls:
            time.sleep(0.2)  # the first call compiles
        calls.append(frame)
        return SimpleNamespace(applies=True, log_ratio=1.0, reason="")

    det = SimpleNamespace(
        verifier=SimpleNamespace(hex_torx=hex_torx),
        verify_weight=1.0,
        verify_exact=False,
        _frame_call=hex_torx,
    )
    fs = SimpleNamespace(forces=[0, 1, 2], objects=("hex_key", "button_rect", "star_key"))
    s = verifier_summary(det, fs)
    assert s["key_frames"] == 2 and s["decided"] == 2 and s["accuracy_decided"] == 0.5
    assert len(calls) == 3  # one warm-up, then one per key frame
    assert s["us_per_call"] < 0.05e6  # the 0.2 s first call is not among the timed ones
    assert s["us_per_decided_call"] < 0.05e6


def test_eval_detector_labels_the_verifiers_own_call(capsys):
    assert main(["eval", "detector", "--n", "2", "--multi-n", "0", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "its own call before it is combined with the network's" in out
    assert "us per call, " in out and "per decided call (medians, after a warm-up call)" in out


def test_eval_detector_says_an_unmeasured_confusion_is_not_a_missed_target(capsys):
    # one frame, no hex or Torx key box among it: the confusion is not measured, and
    # the summary and targets_met called it MISSED (NaN <= 0.02 is False)
    flags = ["--n", "1", "--multi-n", "0", "--no-progress"]
    assert main(["eval", "detector", *flags, "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["hex_star_confusion"] is None and rep["targets_met"]["hex_star_confusion"] is None
    assert rep["targets_met"]["map50"] == (rep["map50"] >= 0.97)  # measured: a bool
    assert main(["eval", "detector", *flags]) == 0
    out = capsys.readouterr().out
    assert "hex_star_confusion n/a" in out and "hex_star_confusion MISSED" not in out


# -- 4. help texts and the run command's --object ------------------------------------


def test_help_texts_show_defaults_and_choices(capsys):
    from tactile_grasp.bench import area_names as bench_areas
    from tactile_grasp.commands.validate import area_names as validate_areas

    text = _help(capsys, "run")
    for s in ("trials (default 10)", "base seed (default 0)", "fault preset (default none)"):
        assert s in text
    assert f"areas to check: {', '.join(validate_areas())}" in _help(capsys, "validate")
    assert f"areas to run: {', '.join(bench_areas())}" in _help(capsys, "bench")
    text = _help(capsys, "train", "detector")
    assert "frames per training step (default 64)" in text
    assert "peak Adam learning rate" in text and "(default 0.004)" in text
    text = _help(capsys, "eval", "detector")
    assert "--score-threshold S detection confidence in [0, 1]" in text
    assert "default: min(240, --n), 240 for the default --n" in text


def _options(parser, name=""):
    """(command path, option action) of every flag of ``parser`` and its subcommands."""
    import argparse

    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            for sub, p in a.choices.items():
                yield from _options(p, f"{name} {sub}".strip())
        elif a.option_strings and a.dest != "help":
            yield name, a


def _shown(value) -> str:
    if isinstance(value, (list, tuple)):
        return " ".join(_shown(v) for v in value)
    return f"{value:g}" if isinstance(value, float) else str(value)


def test_every_flag_has_help_that_names_its_default():
    import argparse

    from tactile_grasp.cli import build_parser

    missing, silent = [], []
    for name, a in _options(build_parser()):
        flag = f"{name} {a.option_strings[-1]}"
        if not a.help:
            missing.append(flag)
            continue
        d = a.default
        zero = isinstance(d, (int, float, list, tuple)) and not any(
            v for v in (d if isinstance(d, (list, tuple)) else [d])
        )
        if d is None or d is argparse.SUPPRESS or isinstance(d, bool) or zero:
            continue
        help_text = a.help % {"default": d} if "%(default)" in a.help else a.help
        if "default" not in help_text.lower() and f"({_shown(d)})" not in help_text:
            silent.append(f"{flag} (default {d!r})")
    assert not missing, f"flags without help: {missing}"
    assert not silent, f"help texts not naming the default: {silent}"


def _no_trials(*args, **kwargs):
    raise AssertionError("trials ran before the flags were checked")


def test_run_names_the_object_flag(capsys, monkeypatch):
    monkeypatch.setattr("tactile_grasp.commands.trial_flags.run_trials", _no_trials)
    assert main(["run", "tool", "--object", "spanner", "--trials", "1"]) == 2
    err = capsys.readouterr().err
    assert "tactile-grasp run: error: --object='spanner': expected one of hex_key" in err


@pytest.mark.parametrize(
    "flags,text",
    [
        (["--batch-size", "0"], "--batch-size=0: expected a positive integer (frames per step)"),
        (["--lr", "-1"], "--lr=-1.0: expected a finite positive number"),
    ],
)
def test_train_detector_checks_batch_size_and_lr_first(flags, text, capsys, tmp_path, monkeypatch):
    def no_frames(*args, **kwargs):
        raise AssertionError("frames simulated before the flags were checked")

    monkeypatch.setattr("tactile_grasp.perception.detector.data.simulate_frames", no_frames)
    argv = ["train", "detector", "--no-progress", "--out", str(tmp_path / "d.pt"), *flags]
    assert main(argv) == 2
    assert f"tactile-grasp train detector: error: {text}" in capsys.readouterr().err


# -- 5. dataset: run flags before anything is written --------------------------------


@pytest.mark.parametrize(
    "flags,text",
    [
        (["--backend", "dask"], "--backend='dask': expected one of process, ray"),
        (["--on-corrupt", "skip"], "--on-corrupt='skip': expected one of raise, regenerate"),
        (["--workers", "0"], "--workers=0: expected a positive integer (worker processes)"),
        (["--max-shards", "-1"], "--max-shards=-1: expected an integer >= 0"),
        # the sweep's fields are named by the flags that set them
        (["--loads", "-1"], "--loads[0]=-1.0: expected a positive number"),
        (["--faults", "nope"], "--faults='nope': expected one of default, harsh, none"),
        (["--pad", "nope"], "--pad='nope': expected a pad preset (fingertip_16x16"),
        (["--shard-size", "0"], "--shard-size=0: expected an integer >= 1"),
        (["--n-seeds", "0"], "--n-seeds=0: expected an integer >= 1"),
        # a repeated value rendered the same poses again (a fault twice in the table)
        (["--loads", "1", "2", "1"], "--loads=(1.0, 2.0, 1.0): expected distinct values"),
        (["--faults", "none", "none"], "--faults=('none', 'none'): expected distinct fault"),
        (["--angles-deg", "5", "5"], "--angles-deg=[5.0, 5.0]: expected distinct values in deg"),
    ],
)
def test_dataset_checks_run_flags_before_writing(flags, text, capsys, tmp_path):
    out = tmp_path / "ds"
    assert main(["dataset", "--out", str(out), "--objects", "button_round", *flags]) == 2
    err = capsys.readouterr().err
    assert f"tactile-grasp dataset: error: {text}" in err
    assert not out.exists()  # no manifest.json, no lock
    assert "%|" not in err  # no progress bar started


def test_dataset_backend_ray_without_ray_fails_before_the_progress_bar(
    capsys, tmp_path, monkeypatch
):
    import sys

    from tactile_grasp.dataset import AnalyticSource, SweepSpec, generate_dataset
    from tactile_grasp.exceptions import OptionalDependencyError

    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    out = tmp_path / "ds"
    argv = ["dataset", "--out", str(out), "--objects", "button_round", "--backend", "ray"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err == (
        "tactile-grasp dataset: error: ray backend needs the package 'ray': install it "
        "with `pip install 'tactile_grasp[ray]'`\n"
    )  # one line: no progress bar before it
    assert not out.exists()  # no manifest.json, no lock
    spec = SweepSpec(objects=("button_round",), loads=(1.0,), faults=("none",))
    with pytest.raises(OptionalDependencyError, match="tactile_grasp\\[ray\\]"):
        generate_dataset(spec, out, source=AnalyticSource(rows=6, cols=6), backend="ray")
    assert not out.exists()


# -- 6. run --export-html must name an HTML file -------------------------------------


def test_export_html_refuses_other_suffixes(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr("tactile_grasp.commands.trial_flags.run_trials", _no_trials)
    png = tmp_path / "x.png"
    assert main(["run", "knob", "--trials", "1", "--export-html", str(png)]) == 2
    err = capsys.readouterr().err
    assert f"--export-html='{png}': expected a file name ending in .html or .htm" in err
    assert not png.exists()

    def stop(*args, **kwargs):
        raise Stop

    monkeypatch.setattr("tactile_grasp.commands.trial_flags.run_trials", stop)
    for name in ("a.HTML", "b.htm"):  # accepted: the trials start
        with pytest.raises(Stop):
            main(["run", "knob", "--trials", "1", "--export-html", str(tmp_path / name)])


# -- 7. inspect: a no-contact frame draws without warnings ---------------------------


@pytest.mark.parametrize("flags", [["--force", "0"], []], ids=["no contact", "no shear"])
def test_inspect_png_without_contact_or_shear_has_no_warnings(flags, capsys, tmp_path):
    png = tmp_path / "frame.png"
    with warnings.catch_warnings():
        # quiver leaked "Mean of empty slice" (no contact) and "divide by zero" (a
        # contact without shear, the default press)
        warnings.simplefilter("error")
        assert main(["inspect", "--object", "hex_key", *flags, "--png", str(png)]) == 0
    assert png.stat().st_size > 1000
    assert ("0 surface(s)" in capsys.readouterr().out) == bool(flags)


# -- 8. simulate: past one elastomer thickness; what --faults none reads -------------


def test_simulate_warns_past_one_elastomer_thickness(capsys):
    assert main(["simulate", "--object", "hex_key", "--force", "30"]) == 0
    err = capsys.readouterr().err
    assert "tactile-grasp simulate: warning: the approach 4.84 mm exceeds the 3 mm " in err
    assert "elastomer thickness of pad fingertip_16x16" in err
    assert main(["simulate", "--object", "hex_key"]) == 0  # 0.37 mm: no warning
    assert "warning" not in capsys.readouterr().err


def test_faults_none_reads_through_the_ideal_sensor_that_clips(capsys):
    from tactile_grasp.sensor import get_pad, simulate

    pad = get_pad("fingertip_16x16")
    assert main(["simulate", "--object", "hex_key", "--force", "30", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    f = np.array(data["forces_N"])
    # saturated taxels are clipped ones: at the range, and the frame short of the load
    assert data["saturated_taxels"] == 36 and f[..., 2].max() == pytest.approx(pad.normal_range)
    assert data["total_force_N"][2] < 30.0
    assert main(["simulate", "--object", "hex_key", "--force", "30"]) == 0
    assert "36 taxels saturated: clipped at the pad's per-taxel range" in capsys.readouterr().out
    # below the range the ideal sensor reads the ideal frame exactly
    assert main(["simulate", "--object", "hex_key", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    ideal = simulate(pad, "hex_key")
    np.testing.assert_array_equal(np.array(data["forces_N"]), ideal.forces)
    assert data["saturated_taxels"] == 0


# -- 9. a file that cannot be written or read: one line, exit 2, JSON too --------------


@pytest.mark.parametrize(
    "exc, line",
    [
        (
            PermissionError(13, "Permission denied", "/data/out.png"),
            "could not write/read /data/out.png: Permission denied",
        ),
        (
            FileNotFoundError(2, "No such file or directory", "/data/in.npz"),
            "could not write/read /data/in.npz: No such file or directory",
        ),
        (OSError(28, "No space left on device"), "could not write/read a file: No space left"),
    ],
)
@pytest.mark.parametrize("as_json", [False, True])
def test_an_os_error_in_a_command_is_one_line_and_exit_2(exc, line, as_json, capsys, monkeypatch):
    from tactile_grasp.commands import simulate

    def fail(args):
        raise exc

    monkeypatch.setattr(simulate, "run", fail)
    assert main(["simulate", "--object", "hex_key", *(["--json"] if as_json else [])]) == 2
    out, err = capsys.readouterr()
    assert err.startswith(f"tactile-grasp simulate: error: {line}") and err.count("\n") == 1
    if as_json:
        data = json.loads(out)  # exactly one JSON object
        assert data["error"] == type(exc).__name__ and data["message"].startswith(line)
    else:
        assert out == ""


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="needs /proc (a place nothing is written)")
@pytest.mark.parametrize(
    "argv, flag, path",
    [
        (["simulate", "--object", "hex_key", "--png", "/proc/x.png"], "--png", "/proc/x.png"),
        (
            ["demo", "--out", "/proc/tactile_grasp_demo", "--no-loop"],
            "--out",
            "/proc/tactile_grasp_demo",
        ),
        (
            ["run", "knob", "--trials", "1", "--export-html", "/proc/x.html"],
            "--export-html",
            "/proc/x.html",
        ),
    ],
)
def test_an_unwritable_output_path_is_one_line_and_exit_2(argv, flag, path, capsys):
    """Refused before the work, naming the flag: the permission bits pass for root on
    /proc (and on a read-only mount), so the check writes a temporary file there; the
    write failed after the work before (``run --export-html`` after all its trials)."""
    # root passes the permission bits and is refused on the write; anyone else on the
    # bits (the test asserted root's reason alone and failed for every other user)
    root = os.access("/proc", os.W_OK | os.X_OK)
    why = "takes no new file: " if root else "is not writable)"
    assert main(argv) == 2
    out, err = capsys.readouterr()
    line = f"error: {flag}={path!r}: expected a writable location (/proc {why}"
    assert line in err and "Traceback" not in err and err.count("\n") == 1
    assert main([*argv, "--json"]) == 2
    data = json.loads(capsys.readouterr().out)
    assert data["message"].startswith(line[len("error: ") :])
    assert not os.path.exists(path)


def test_a_scenario_reports_an_os_error_as_one_line(capsys, monkeypatch):
    from tactile_grasp.commands import trial_flags

    def fail(args, task):
        raise PermissionError(13, "Permission denied", "/data/anim.html")

    monkeypatch.setattr(trial_flags, "run_from_args", fail)
    assert trial_flags.scenario_main("knob", [], str) == 2
    assert "error: could not write/read /data/anim.html: Permission denied" in (
        capsys.readouterr().err
    )


def test_the_trial_bar_is_closed_when_a_trial_fails(monkeypatch):
    import tqdm

    from tactile_grasp.sim.trial import run_trials

    bars = []

    class Bar(tqdm.tqdm):
        def __init__(self, *args, **kw):
            super().__init__(*args, **kw)
            bars.append(self)

    def fail(*args, **kw):
        raise PermissionError(13, "Permission denied", "/data/anim.html")

    monkeypatch.setattr(tqdm, "tqdm", Bar)
    with pytest.raises(PermissionError):
        run_trials("knob", None, trials=2, trial_fn=fail, progress=True)
    # closed (and cleared: leave=False) before the error's line is printed after it
    assert len(bars) == 1 and bars[0].disable


def test_a_broken_pipe_while_a_command_runs_is_no_file_error(capsys, monkeypatch, tmp_path):
    import io
    import sys

    from tactile_grasp.commands import simulate

    def fail(args):
        raise BrokenPipeError(32, "Broken pipe")

    with open(tmp_path / "stdout", "w") as pipe:  # stands in for the closed pipe's fd

        class Stdout(io.StringIO):
            def fileno(self):
                return pipe.fileno()

        monkeypatch.setattr(simulate, "run", fail)
        monkeypatch.setattr(sys, "stdout", Stdout())
        assert main(["simulate", "--object", "hex_key", "--json"]) == 1
        assert sys.stdout.getvalue() == ""  # no JSON written into the broken pipe
        # stdout's fd now goes to devnull: the interpreter's final flush cannot fail
        assert os.path.samestat(os.fstat(pipe.fileno()), os.stat(os.devnull))
    assert "could not write/read" not in capsys.readouterr().err


def test_scenario_object_flag_names_its_default():
    import argparse

    from tactile_grasp.commands.trial_flags import add_trial_arguments

    parser = argparse.ArgumentParser()
    add_trial_arguments(parser, "tool")
    (action,) = [a for a in parser._actions if "--object" in a.option_strings]
    assert action.default == "screwdriver"
    assert action.help == "catalogue object (default screwdriver)"


def test_train_help_names_every_target(capsys):
    from tactile_grasp.commands import discover_targets

    text = _help(capsys)  # the top-level listing of the commands
    line = text[text.index(" train ") :][:120]
    for target in discover_targets("train"):
        assert target in line, (target, line)


def test_eval_detector_nms_help_lists_every_method(capsys):
    from tactile_grasp.perception.nms import NMS_METHODS

    text = _help(capsys, "eval", "detector")
    assert f"NMS method override: {', '.join(NMS_METHODS)} (default: the weights' own)" in text
