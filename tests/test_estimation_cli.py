"""``tactile-grasp eval pose`` end to end (tiny run) and the benchmark cases."""

import json
import math

import numpy as np
import pytest

from tactile_grasp.cli import main


def test_eval_pose_json(capsys):
    rc = main(
        [
            "eval",
            "pose",
            "--object",
            "hex_key",
            "--n",
            "2",
            "--frames",
            "3",
            "--seed",
            "4",
            "--json",
            "--no-progress",
        ]
    )
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("angle_err_deg", "cog_err_mm"):
        assert set(out[key]) >= {"median", "p95"}
        assert np.isfinite(out[key]["median"]) and out[key]["median"] >= 0
    assert set(out["per_object"]) == {"hex_key"}
    assert out["per_object"]["hex_key"]["n"] == 2
    z = out["per_object"]["hex_key"]["cog_z"]  # COG error over its reported std
    assert 0.0 <= z["median"] <= z["p95"] <= z["max"] < 50.0
    assert out["us_per_frame"] > 0
    assert out["frames_fused"] == 3
    assert "targets_met" in out
    # a tilt of at most 30° and offsets of at most 40 mm: errors cannot be absurd
    assert out["angle_err_deg"]["max"] < 10.0
    assert out["cog_err_mm"]["max"] < 40.0
    # each tool is judged on its own (the table is per tool), with intervals
    v = out["per_object"]["hex_key"]
    assert set(v["targets_met"]) == {"angle_median_deg", "angle_p95_deg", "cog_median_mm",
                                     "cog_p95_mm"}  # fmt: skip
    assert v["targets_met"]["cog_median_mm"] == (v["cog_err_mm"]["median"] <= 0.5)
    assert out["all_objects_met"] == all(v["targets_met"].values())
    lo, hi = v["cog_err_mm"]["median_ci95"]
    assert lo <= v["cog_err_mm"]["median"] <= hi
    assert out["grip_reference"] is True
    # every pinch's truth, estimate and σ, and the error bars' calibration from them
    pinches = v["pinches"]
    assert len(pinches) == 2
    for q, unit in (("tilt", "rad"), ("cog_offset", "m")):
        z = [(p[f"{q}_{unit}"] - p[f"{q}_true_{unit}"]) / p[f"{q}_std_{unit}"] for p in pinches]
        c = v["calibration"][q]
        assert c["n"] == 2
        assert c["mean"] == pytest.approx(np.mean(z), rel=1e-9, abs=1e-12)
        assert c["std"] == pytest.approx(np.std(z, ddof=1), rel=1e-9)
        assert c["beyond_3"] == np.mean(np.abs(z) > 3.0)
    e_mm = [1e3 * abs(p["cog_offset_m"] - p["cog_offset_true_m"]) for p in pinches]
    assert max(e_mm) == pytest.approx(v["cog_err_mm"]["max"], rel=1e-9)


def test_eval_pose_without_the_grip_reference(capsys):
    args = ["eval", "pose", "--object", "star_key", "--n", "1", "--frames", "2", "--seed", "4"]
    assert main([*args, "--no-progress", "--no-grip-reference"]) == 0
    text = capsys.readouterr().out
    assert "no grip reference" in text
    assert main([*args, "--no-progress", "--no-grip-reference", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["grip_reference"] is False


def test_bootstrap_intervals_bracket_the_figure_narrow_with_n_and_are_reproducible():
    from tactile_grasp.estimation.evaluate import _stats

    rng = np.random.default_rng(5)
    small = _stats(rng.normal(0.0, 1.0, 40))
    large = _stats(rng.normal(0.0, 1.0, 4000))
    for st in (small, large):
        for q in ("median", "p95"):
            lo, hi = st[f"{q}_ci95"]
            assert lo <= st[q] <= hi
    # |N(0, 1)|: median 0.674, p95 1.960; 4000 samples pin them to a few %
    lo, hi = large["median_ci95"]
    assert lo < 0.674 < hi and hi - lo < 0.08
    w_large = hi - lo
    lo, hi = large["p95_ci95"]
    assert lo < 1.960 < hi
    # 100x the samples: a ~10x narrower interval (1/sqrt(n))
    w_small = small["median_ci95"][1] - small["median_ci95"][0]
    assert 4.0 < w_small / w_large < 25.0
    again = _stats(np.random.default_rng(5).normal(0.0, 1.0, 40))
    assert again == small
    empty = _stats([])
    assert empty["n"] == 0 and math.isnan(empty["median_ci95"][0])


def test_eval_pose_of_one_object_reproduces_its_figures_of_a_longer_run():
    # scenes are keyed by the object (not its place in the list) and nothing carries
    # over from one scene to the next (warm starts, cached fills), so an object
    # evaluated alone, or after others, gets the same figures
    from tactile_grasp.estimation.evaluate import evaluate_pose

    kw = {"seed": 3, "n": 2, "frames": 2}
    alone = evaluate_pose(("star_key",), **kw)["per_object"]["star_key"]
    after = evaluate_pose(("screwdriver", "hex_key", "star_key"), **kw)["per_object"]["star_key"]
    for key in ("angle_err_deg", "cog_err_mm"):
        assert alone[key] == after[key]
        assert alone["single_frame"][key] == after["single_frame"][key]


def test_eval_pose_rejects_bad_arguments(capsys):
    assert main(["eval", "pose", "--n", "0", "--json"]) == 2
    err = json.loads(capsys.readouterr().out)
    assert err["error"] == "InputError"


def test_bench_cases_are_well_formed():
    from tactile_grasp.bench.estimation import cases

    names = [c.name for c in cases()]
    assert names == [
        "estimation.numpy_baseline",
        "estimation.measure_ideal",
        "estimation.measure",
        "estimation.measure_pair",
        "estimation.pad_frame",
    ]


def test_eval_pose_rejects_a_tool_given_twice(capsys, monkeypatch):
    import tactile_grasp.estimation.evaluate as ev

    monkeypatch.setattr(ev, "evaluate_pose", lambda *a, **k: pytest.fail("evaluated"))
    assert main(["eval", "pose", "--object", "hex_key", "--object", "hex_key"]) == 2
    err = capsys.readouterr().err
    assert "--object='hex_key': expected each tool at most once (given 2 times)" in err


@pytest.mark.parametrize(
    "flags,text",
    [
        (["--n", "0"], "--n=0: expected a positive integer"),
        (["--noise", "nan"], "--noise=nan: expected a fraction in [0, 1) (of full scale)"),
        (["--noise", "2"], "--noise=2.0: expected a fraction in [0, 1) (of full scale)"),
        (["--frames", "0"], "--frames=0: expected a positive integer"),
        (["--object", "button_rect"], "--object='button_rect': expected one of hex_key"),
    ],
)
def test_eval_pose_errors_name_the_flag(flags, text, capsys):
    assert main(["eval", "pose", "--no-progress", *flags]) == 2
    assert f"tactile-grasp eval pose: error: {text}" in capsys.readouterr().err
