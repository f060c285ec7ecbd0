"""A pad of one's own, end to end from its JSON file: simulated frames, a data set,
detector training and evaluation, and the line-profile verifier's table."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from tactile_grasp.cli import main
from tactile_grasp.exceptions import CheckpointError, InputError
from tactile_grasp.perception.detector import Detector, LineVerifier, build_line_table
from tactile_grasp.perception.detector import verify as verify_mod
from tactile_grasp.perception.detector.data import FrameSet, simulate_frames
from tactile_grasp.sensor import TactilePad, get_pad


@pytest.fixture(scope="module")
def my_pad():
    # no preset's geometry (12 x 12 at 1.25 mm) and a stiffer elastomer
    return replace(get_pad(), name="my_pad", rows=12, cols=12, pitch=1.25e-3, E=0.8e6)


@pytest.fixture(scope="module")
def pad_file(my_pad, tmp_path_factory):
    path = tmp_path_factory.mktemp("pad") / "my_pad.json"
    path.write_text(json.dumps(my_pad.to_dict()))
    return path


@pytest.fixture(scope="module")
def cache(my_pad, tmp_path_factory):
    fs = simulate_frames("train", seed=0, n_frames=48, pad=my_pad)
    path = tmp_path_factory.mktemp("cache") / "frames.npz"
    fs.save(path)
    return path


@pytest.fixture
def clean_tables():
    """Tables registered by a test do not outlive it."""
    before = list(verify_mod._REGISTERED)
    yield
    verify_mod._REGISTERED[:] = before
    from tactile_grasp.perception.pipeline import _ridge_verifier

    _ridge_verifier.cache_clear()


def _last_json(capsys):
    return json.loads(capsys.readouterr().out.splitlines()[-1])


def test_frames_of_a_pad_of_ones_own_record_it_whole(my_pad):
    fs = simulate_frames("test", seed=3, n_frames=6, pad=my_pad)
    assert fs.forces.shape == (6, 12, 12, 3)
    assert fs.pad["name"] == "my_pad" and fs.pad["pitch_m"] == 1.25e-3
    assert TactilePad.from_dict(fs.meta["pad_properties"]) == my_pad
    # the stiffer elastomer is simulated, not the preset's: another frame
    soft = simulate_frames("test", seed=3, n_frames=6, pad=replace(my_pad, E=get_pad().E))
    assert not np.allclose(fs.forces, soft.forces, equal_nan=True)


def test_weights_know_the_pad_they_were_trained_on(my_pad, tmp_path):
    assert Detector.pretrained().trained_pad() is get_pad("fingertip_16x16")  # recorded by name
    det = Detector.pretrained()
    rec = {**my_pad.to_dict()}
    other = Detector(
        det.model,
        det.class_names,
        {"name": "my_pad", "rows": 16, "cols": 16, "pitch_m": 1e-3, "normal_range_N": 0.5},
        training={"data": {"pad_properties": {**rec, "rows": 16, "cols": 16, "pitch_m": 1e-3}}},
    )
    got = other.trained_pad()
    assert got.name == "my_pad" and math.isclose(got.E, 0.8e6)
    # neither recorded nor a preset: the error says how to name it
    bare = Detector(det.model, det.class_names, {**det.pad, "name": "nobody's"}, training={})
    with pytest.raises(CheckpointError, match="--pad FILE.json"):
        bare.trained_pad()
    # a record that is no pad is a checkpoint fault, not a traceback
    broken = Detector(
        det.model, det.class_names, det.pad, training={"data": {"pad_properties": {"x": 1}}}
    )
    with pytest.raises(CheckpointError, match="recorded pad is unreadable"):
        broken.trained_pad()


def test_train_and_evaluate_a_detector_for_a_pad_file(pad_file, cache, tmp_path, capsys):
    out = tmp_path / "my.pt"
    argv = ["train", "detector", "--cache", str(cache), "--pad", str(pad_file)]
    rc = main([*argv, "--epochs", "1", "--val-n", "6", "--out", str(out), "--no-progress"])
    assert rc == 0
    capsys.readouterr()
    det = Detector.load(out)
    assert det.shape == (12, 12) and det.trained_pad().name == "my_pad"
    # its no-contact gate is on, at its pad's noise (it was off for a pad of no preset)
    from tactile_grasp.sensor import TactileSensor
    from tactile_grasp.sensor.frame import reading_noise

    assert det.contact_gate and det.contact_noise == reading_noise(det.trained_pad())
    sensor = TactileSensor(det.trained_pad(), "default", seed=2)
    idle, _ = sensor.measure(np.zeros((12, 12, 3)), 293.15, 0.0)  # unloaded: noise alone
    got = det.detect(idle)
    assert len(got.boxes) == 0 and got.reason
    assert "- pad: my_pad (12x12 taxels at 1.25 mm" in out.with_suffix(".md").read_text()
    rec = json.loads(out.with_suffix(".json").read_text())
    assert rec["validation"]["data"]["pad_properties"]["E_Pa"] == 0.8e6  # validated on it
    # evaluated on the pad it records, without naming it
    ev = ["eval", "detector", "--weights", str(out), "--n", "4", "--multi-n", "0"]
    assert main([*ev, "--no-progress", "--json"]) == 0
    rep = _last_json(capsys)
    assert rep["pad"] == "my_pad" and rep["n_frames"] == 4
    # a pad of another geometry is refused, naming the flag and the weights' pad
    assert main([*ev, "--pad", "fingertip_16x16", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "--pad='fingertip_16x16'" in err and "12x12 taxels at 1.25 mm" in err
    # frames of another pad than --pad names are refused before training
    rc = main([*argv[:4], "--pad", "fingertip_16x16", "--epochs", "1", "--out", str(out)])
    assert rc == 2
    assert "the pad of the frames in --cache" in capsys.readouterr().err
    # the record written next to --out must not overwrite the pad file (my_pad.pt's
    # record is my_pad.json): refused, the pad file left as it was
    before = pad_file.read_text()
    clash = pad_file.with_suffix(".pt")
    assert main(["train", "detector", "--pad", str(pad_file), "--out", str(clash)]) == 2
    assert "not the --pad file" in capsys.readouterr().err
    assert pad_file.read_text() == before and not clash.exists()
    # a pad the network cannot take is refused before its frames are simulated
    odd = tmp_path / "odd.json"
    odd.write_text(json.dumps({**json.loads(pad_file.read_text()), "rows": 13}))
    assert main(["train", "detector", "--pad", str(odd), "--out", str(out)]) == 2
    assert "even taxel counts" in capsys.readouterr().err


def test_a_data_set_of_a_pad_file_through_worker_processes(pad_file, my_pad, tmp_path, capsys):
    argv = ["dataset", "--pad", str(pad_file), "--objects", "hex_key", "--step-mm", "8"]
    argv += ["--loads", "2", "--workers", "2", "--shard-size", "8", "--no-progress"]
    assert main([*argv, "--out", str(tmp_path / "ds")]) == 0
    capsys.readouterr()
    manifest = json.loads((tmp_path / "ds" / "manifest.json").read_text())
    assert TactilePad.from_dict(manifest["source"]["pad_properties"]) == my_pad
    from tactile_grasp.perception.detector.data import load_store

    fs = load_store(tmp_path / "ds", "train")
    assert fs.forces.shape[0] > 0 and fs.forces.shape[1:] == (12, 12, 3)
    # the frames read back keep the whole pad (weights trained --data DIR record it)
    assert TactilePad.from_dict(fs.meta["pad_properties"]) == my_pad
    # the worker processes rebuilt the pad of the file (its elastomer) from its record:
    # the frames this process renders, bit for bit
    one = [*argv[:-5], "--workers", "1", "--shard-size", "8", "--no-progress"]
    assert main([*one, "--out", str(tmp_path / "ds1")]) == 0
    capsys.readouterr()
    ref = load_store(tmp_path / "ds1", "train")
    np.testing.assert_array_equal(ref.forces, fs.forces)
    # the same directory with another pad file is another data set: refused
    other = tmp_path / "other.json"
    other.write_text(json.dumps({**my_pad.to_dict(), "E_Pa": 0.9e6}))
    i = argv.index(str(pad_file))
    again = [*argv[:i], str(other), *argv[i + 1 :], "--out", str(tmp_path / "ds")]
    assert main(again) == 2
    assert "source.pad_properties" in capsys.readouterr().err


def test_a_registered_line_table_gives_a_pad_of_ones_own_its_verifier(
    my_pad, tmp_path, clean_tables, capsys
):
    # a coarse table (two angle and two load bins): its pad, its lookup, not its accuracy
    table = build_line_table(my_pad, thetas=np.radians([0.0, 3.0]), loads=(1.0, 3.0))
    assert table.pad_model() == my_pad  # the whole pad, from the table alone
    with pytest.raises(CheckpointError, match="no line table for a 12x12 pad"):
        verify_mod.table_for(my_pad)
    path = table.save(tmp_path / "my_table.npz")
    from tactile_grasp.perception.detector.model import ModelConfig, TactileYOLO

    det = Detector.pretrained()
    cfg = {**det.model.config.__dict__, "rows": 12, "cols": 12}
    mine = Detector(
        TactileYOLO(ModelConfig(**cfg)),  # untrained: only the verifier's lookup matters
        det.class_names,
        {"name": "my_pad", "rows": 12, "cols": 12, "pitch_m": 1.25e-3, "normal_range_N": 0.5},
        training={"data": {"pad_properties": my_pad.to_dict()}},
    )
    assert mine.verifier is None  # no table for it yet
    saved = mine.save(tmp_path / "mine.pt")  # weights trained before their table was built
    from tactile_grasp.perception.pipeline import _ridge_verifier

    assert _ridge_verifier(12, 12, 1.25e-3) is None  # cached: no table for it yet
    verify_mod.register_line_table(path)
    # loaded once the table is registered, they verify (their checkpoint kept the wish)
    assert Detector.load(saved).verifier is not None
    assert verify_mod.table_for(my_pad).pad["name"] == "my_pad"
    v = LineVerifier()  # the shipped default table is still the default
    assert v.pad.name == "fingertip_16x16"
    v = LineVerifier(verify_mod.table_for(my_pad))
    assert v.pad == my_pad
    again = mine.with_nms(verify=True)
    assert again.verifier is not None and again.verifier.pad == my_pad
    # the perception pipeline's line tests find it too (the cached "none" was dropped)
    assert _ridge_verifier(12, 12, 1.25e-3) is not None
    # on the command line --line-table turns the verifier on, also for weights saved
    # without one (as this package saved weights trained before their table was built)
    off = mine.with_nms(verify=False).save(tmp_path / "off.pt")
    ev = ["eval", "detector", "--weights", str(off), "--n", "2", "--multi-n", "0", "--json"]
    assert main([*ev, "--no-progress"]) == 0
    assert "verifier" not in _last_json(capsys)
    assert main([*ev, "--no-progress", "--line-table", str(path)]) == 0
    assert "verifier" in _last_json(capsys)
    # on the command line: a file that is no table is refused by its flag
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"no zip")
    frame = tmp_path / "f.npz"
    sim = ["simulate", "--object", "hex_key", "--pad", str(path.with_suffix(".json"))]
    (tmp_path / "my_table.json").write_text(json.dumps(my_pad.to_dict()))
    assert main([*sim, "--out", str(frame)]) == 0
    capsys.readouterr()
    assert main(["perceive", str(frame), "--no-detect", "--line-table", str(bad)]) == 2
    assert "--line-table=" in capsys.readouterr().err
    assert main(["perceive", str(frame), "--no-detect", "--line-table", str(path)]) == 0
    capsys.readouterr()
    pv = ["perceive", str(frame), "--weights", str(off), "--json"]
    assert main([*pv, "--line-table", str(path)]) == 0
    assert "hex/Torx verifier on" in _last_json(capsys)["detector"]["text"]


def test_eval_perception_on_a_pad_file(pad_file, capsys):
    argv = ["eval", "perception", "--pad", str(pad_file), "--n", "2", "--no-progress"]
    assert main([*argv, "--json"]) == 0
    rep = _last_json(capsys)
    assert rep["pad"] == "my_pad" and rep["n_frames"] == 2
    assert main(["eval", "perception", "--pad", "no_such_pad", "--n", "2"]) == 2
    assert "a pad preset" in capsys.readouterr().err


def test_a_cache_of_another_preset_is_validated_on_its_own_pad(tmp_path, capsys):
    # before: the validation frames were always of the default pad, whatever was trained
    fs = simulate_frames("train", seed=0, n_frames=24, pad="fingertip_32x32")
    cache = tmp_path / "c.npz"
    fs.save(cache)
    out = tmp_path / "d.pt"
    argv = ["train", "detector", "--cache", str(cache), "--epochs", "1", "--val-n", "4"]
    assert main([*argv, "--out", str(out), "--no-progress"]) == 0
    assert FrameSet.load(cache).pad["rows"] == 32
    rec = json.loads(out.with_suffix(".json").read_text())
    assert rec["validation"]["data"]["pad_properties"]["rows"] == 32


def test_a_cache_of_another_seed_says_whose_frames_it_trains_on(tmp_path, capsys):
    """--seed draws the training frames; a cache's frames keep their own seed. A seed-3
    run on a seed-0 cache trained on seed 0's frames without a word (the record holds
    both seeds); it now says so on stderr, and seeds the weights with 3."""
    fs = simulate_frames("train", seed=0, n_frames=16)
    cache = tmp_path / "c.npz"
    fs.save(cache)
    argv = ["train", "detector", "--cache", str(cache), "--epochs", "1", "--val-n", "0"]
    out = tmp_path / "d.pt"
    assert main([*argv, "--out", str(out), "--no-progress", "--seed", "3"]) == 0
    err = capsys.readouterr().err
    assert f"--cache {cache} holds the frames of seed 0; --seed 3 seeds the weights" in err
    rec = json.loads(out.with_suffix(".json").read_text())
    assert rec["seed"] == 3 and rec["data"]["seed"] == 0
    assert main([*argv, "--out", str(out), "--no-progress", "--seed", "0"]) == 0
    assert "holds the frames of seed" not in capsys.readouterr().err


def test_weights_trained_at_another_noise_gate_and_verify_at_it(tmp_path, capsys):
    from tactile_grasp.sensor import get_faults

    fs = simulate_frames("train", seed=0, n_frames=24, noise=0.05)
    assert fs.meta["noise_fs"] == 0.05
    cache = tmp_path / "noisy.npz"
    fs.save(cache)
    out = tmp_path / "noisy.pt"
    argv = ["train", "detector", "--cache", str(cache), "--epochs", "1", "--val-n", "4"]
    assert main([*argv, "--out", str(out), "--no-progress", "--noise", "0.05"]) == 0
    capsys.readouterr()
    det = Detector.load(out)
    assert det.trained_faults().noise == 0.05
    default = get_faults("default")
    want = math.hypot(0.05, default.offset_std) * det.trained_pad().normal_range
    assert det.contact_noise == pytest.approx(want)
    assert Detector.pretrained().contact_noise == pytest.approx(
        default.additive_std * get_pad().normal_range
    )  # the shipped weights: the preset's noise, as before
    assert det.verifier is not None
    assert det.verifier._av[2] == pytest.approx(want**2)  # the verifier's normal-force noise
    rec = json.loads(out.with_suffix(".json").read_text())
    assert rec["validation"]["data"]["noise_fs"] == 0.05  # validated at that noise
    # evaluated at the noise it was trained at, unless told otherwise
    ev = ["eval", "detector", "--weights", str(out), "--n", "2", "--multi-n", "0", "--json"]
    assert main([*ev, "--no-progress"]) == 0
    assert _last_json(capsys)["noise"] == 0.05
    assert main([*ev, "--no-progress", "--noise", "0.02"]) == 0
    assert _last_json(capsys)["noise"] == 0.02
    # a cache at another noise than --noise names is refused, and one at another noise
    # than the preset's without --noise
    assert main([*argv, "--out", str(out), "--noise", "0.03"]) == 2
    assert "--noise=0.03: expected the noise of the frames in --cache" in capsys.readouterr().err
    assert main([*argv, "--out", str(out)]) == 2
    assert "--noise 0.05, or another --cache file" in capsys.readouterr().err
    # the preset's own noise named on a cache that records none is that cache's
    plain = tmp_path / "plain.npz"
    simulate_frames("train", seed=0, n_frames=24).save(plain)
    argv[3] = str(plain)
    assert main([*argv, "--out", str(tmp_path / "p.pt"), "--no-progress", "--noise", "0.02"]) == 0


@pytest.fixture(scope="module")
def coarse_table(my_pad, tmp_path_factory):
    """A coarse line table of ``my_pad`` (two angle and two load bins), as a file."""
    table = build_line_table(my_pad, thetas=np.radians([0.0, 3.0]), loads=(1.0, 3.0))
    return table.save(tmp_path_factory.mktemp("table") / "my_table.npz")


def _untrained_detector(my_pad, **kw):
    from tactile_grasp.perception.detector.model import ModelConfig, TactileYOLO

    det = Detector.pretrained()
    cfg = {**det.model.config.__dict__, "rows": 12, "cols": 12}
    return Detector(
        TactileYOLO(ModelConfig(**cfg)),
        det.class_names,
        {"name": "my_pad", "rows": 12, "cols": 12, "pitch_m": 1.25e-3, "normal_range_N": 0.5},
        training={"data": {"pad_properties": my_pad.to_dict()}},
        **kw,
    )


def test_weights_trained_before_their_table_get_its_verifier(
    my_pad, coarse_table, tmp_path, clean_tables
):
    # trained (and saved) while its pad had no table: the verifier is wanted, not made
    # (it was saved as "no verifier", so a table registered later was never used)
    det = _untrained_detector(my_pad)
    assert det.verifier is None
    path = det.save(tmp_path / "mine.pt")
    verify_mod.register_line_table(coarse_table)
    loaded = Detector.load(path)
    assert loaded.verifier is not None and loaded.verifier.pad == my_pad
    # a verifier turned off stays off through a checkpoint
    off = _untrained_detector(my_pad, verifier=None).save(tmp_path / "off.pt")
    assert Detector.load(off).verifier is None
    off = loaded.with_nms(verify=False).save(tmp_path / "off2.pt")
    assert Detector.load(off).verifier is None


def test_line_table_flag_is_for_the_pad_it_serves(
    my_pad, coarse_table, tmp_path, clean_tables, capsys
):
    # weights whose checkpoint has no verifier (saved so before their table existed)
    weights = _untrained_detector(my_pad, verifier=None).save(tmp_path / "mine.pt")
    ev = ["eval", "detector", "--n", "4", "--multi-n", "0", "--no-progress", "--json"]
    table = ["--line-table", str(coarse_table)]
    assert main([*ev, "--weights", str(weights), *table]) == 0
    rep = _last_json(capsys)
    assert rep["pad"] == "my_pad" and "verifier" in rep  # the table's verifier was used
    # a table of another pad than the weights' was registered and silently not used
    # (the shipped table of the default weights' pad decided instead): refused
    assert main([*ev, *table]) == 2
    err = capsys.readouterr().err
    assert "--line-table=" in err and "the weights' pad, 'fingertip_16x16'" in err
    assert "not of 'my_pad' (12x12 at 1.25 mm)" in err
    frame = tmp_path / "f.npz"
    assert main(["simulate", "--object", "hex_key", "--out", str(frame)]) == 0
    capsys.readouterr()
    assert main(["perceive", str(frame), "--no-detect", *table]) == 2
    assert "the frames' pad, 'fingertip_16x16'" in capsys.readouterr().err
    assert main(["eval", "perception", "--n", "2", *table]) == 2
    assert "the pad of --pad, 'fingertip_16x16'" in capsys.readouterr().err
    # on a recording of its own pad, perceive runs the weights with the table's verifier
    mine = tmp_path / "m.npz"
    pad_json = tmp_path / "my_pad.json"
    pad_json.write_text(json.dumps(my_pad.to_dict()))
    assert (
        main(["simulate", "--object", "hex_key", "--pad", str(pad_json), "--out", str(mine)]) == 0
    )
    capsys.readouterr()
    assert main(["perceive", str(mine), "--weights", str(weights), *table]) == 0
    assert "hex/Torx verifier on" in capsys.readouterr().out


def test_training_outputs_never_overwrite_the_pad_file(pad_file, tmp_path, capsys, monkeypatch):
    # the README's own example wrote the training record (--out's .json) over the pad
    def no_work(*a, **k):
        raise AssertionError("the work started: the outputs were not checked first")

    from tactile_grasp.perception.detector import data as data_mod

    monkeypatch.setattr(data_mod, "simulate_frames", no_work)
    monkeypatch.setattr(verify_mod, "build_line_table", no_work)
    before = pad_file.read_text()
    out = pad_file.with_suffix(".pt")
    assert main(["train", "detector", "--pad", str(pad_file), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"--out='{out}'" in err and "not the --pad file" in err and "my_pad.json" in err
    assert main(["train", "verifier", "--pad", str(pad_file), "--out", str(pad_file)]) == 2
    assert "not the --pad file" in capsys.readouterr().err
    assert pad_file.read_text() == before and not out.exists()


def test_train_detector_reads_oversample_and_init_before_the_frames(
    pad_file, tmp_path, capsys, monkeypatch
):
    # both were read after the sweep's frames were simulated: minutes, then the error
    def no_work(*a, **k):
        raise AssertionError("frames simulated before the flags were read")

    from tactile_grasp.perception.detector import data as data_mod

    monkeypatch.setattr(data_mod, "simulate_frames", no_work)
    argv = ["train", "detector", "--pad", str(pad_file), "--out", str(tmp_path / "d.pt")]
    assert main([*argv, "--oversample", "hexkey=3"]) == 2
    err = capsys.readouterr().err
    assert "--oversample='hexkey'" in err and "hex_key" in err
    assert main([*argv, "--oversample", "hex_key=0"]) == 2
    assert "--oversample='hex_key=0'" in capsys.readouterr().err
    assert main([*argv, "--init", str(tmp_path / "none.pt")]) == 2
    assert "--init=" in capsys.readouterr().err
    from tactile_grasp.perception.detector import PRETRAINED

    assert main([*argv, "--init", str(PRETRAINED["default"])]) == 2  # another pad's
    assert "trained for the pad 'fingertip_16x16'" in capsys.readouterr().err


def test_a_pad_file_given_as_weights_is_one_line_naming_the_flag(pad_file, capsys):
    # torch's own message (many lines of weights_only advice) was passed on, unnamed
    argv = ["eval", "detector", "--weights", str(pad_file), "--n", "2", "--multi-n", "0"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"--weights='{pad_file}'" in err
    assert "no zip archive" in err and "weights_only" not in err
    with pytest.raises(CheckpointError, match="no zip archive"):
        Detector.load(pad_file)


def test_a_cache_of_a_changed_pad_file_or_other_flags_is_refused(
    pad_file, my_pad, cache, tmp_path, capsys
):
    # only the geometry was compared: weights for the cache's old pad were trained and
    # recorded for it under the changed file, and --jitter etc. silently did nothing
    changed = tmp_path / "my_pad.json"
    changed.write_text(json.dumps({**my_pad.to_dict(), "normal_range_N": 1.0}))
    argv = ["train", "detector", "--cache", str(cache), "--epochs", "1", "--val-n", "0"]
    argv += ["--out", str(tmp_path / "d.pt"), "--no-progress"]
    assert main([*argv, "--pad", str(changed)]) == 2
    err = capsys.readouterr().err
    assert "--pad=" in err and "normal_range_N (0.5 there, 1.0 here)" in err
    for flag in (["--jitter"], ["--n-seeds", "2"], ["--gravity", "any"], ["--faults", "mixed"]):
        assert main([*argv, "--pad", str(pad_file), *flag]) == 2
        err = capsys.readouterr().err
        assert f"--cache='{cache}'" in err and flag[0][2:].replace("-", "_") in err
    assert not (tmp_path / "d.pt").exists()


def test_train_detector_in_python_records_the_pad_it_is_given(my_pad, cache):
    from tactile_grasp.perception.detector.train import TrainConfig, train_detector

    fs = FrameSet.load(cache)
    args = (fs.forces, fs.boxes, fs.labels, fs.class_names)
    cfg = TrainConfig(epochs=1, threads=1)
    det = train_detector(*args, my_pad, cfg).detector  # the TactilePad itself
    assert det.trained_pad() == my_pad and det.contact_gate
    assert det.model.config.normal_range == my_pad.normal_range  # its range, not 1 N
    # the frames' record alone: before, weights without their pad, the gate silently off
    with pytest.warns(UserWarning, match="no no-contact gate"):
        bare = train_detector(*args, fs.pad, cfg).detector
    assert not bare.contact_gate
    # frames of another shape than the pad's: refused before the training, not after
    from tactile_grasp.exceptions import ShapeError

    with pytest.raises(ShapeError, match=r"\(N, 10, 12, 3\)"):
        train_detector(*args, replace(my_pad, rows=10), cfg)


def test_a_line_table_named_on_the_command_line_is_for_that_command_only(
    my_pad, pad_file, tmp_path, clean_tables, capsys
):
    # --line-table registers its table for the command it is given to: a later command
    # in the same process (cli.main called again, as tests and scripts do) must not
    # find it, nor the pipeline's cached line verifier built from it
    from tactile_grasp.perception.pipeline import _ridge_verifier

    table = build_line_table(my_pad, thetas=np.radians([0.0, 3.0]), loads=(1.0, 3.0))
    path = table.save(tmp_path / "t.npz")
    before = list(verify_mod._REGISTERED)
    argv = ["eval", "perception", "--pad", str(pad_file), "--n", "1", "--no-progress"]
    assert main([*argv, "--json", "--line-table", str(path)]) == 0
    capsys.readouterr()
    assert verify_mod._REGISTERED == before
    with pytest.raises(CheckpointError, match="no line table for a 12x12 pad"):
        verify_mod.table_for(my_pad)
    assert _ridge_verifier(12, 12, 1.25e-3) is None
    # a refused command leaves none behind either
    assert main([*argv, "--n", "0", "--line-table", str(path)]) == 2
    capsys.readouterr()
    assert verify_mod._REGISTERED == before


def test_train_detector_refuses_frames_of_another_pad_of_the_same_geometry(
    my_pad, cache, tmp_path, capsys
):
    # the cache's frames record their whole pad: a --pad of the same grid and pitch but
    # another elastomer is another pad (before: accepted, trained on the cache's pad,
    # which the weights then recorded, and validated on the --pad file's)
    other = tmp_path / "other.json"
    other.write_text(json.dumps({**my_pad.to_dict(), "E_Pa": 0.9e6}))
    out = tmp_path / "o.pt"
    argv = ["train", "detector", "--cache", str(cache), "--epochs", "1", "--val-n", "2"]
    assert main([*argv, "--pad", str(other), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "error: --pad='" in err and "E_Pa (800000.0 there, 900000.0 here)" in err
    assert not out.exists()
    # the pad the frames record, given as --pad, is theirs
    same = tmp_path / "same.json"
    same.write_text(json.dumps(my_pad.to_dict()))
    assert main([*argv, "--pad", str(same), "--out", str(out), "--no-progress"]) == 0


def test_perceive_says_why_the_detector_has_no_verifier(tmp_path, capsys):
    # weights saved without a verifier, for a pad whose table is shipped: the summary
    # must not send the user after a line table (--line-table) that exists
    off = Detector.pretrained().with_nms(verify=False).save(tmp_path / "off.pt")
    frame = tmp_path / "f.npz"
    assert main(["simulate", "--object", "hex_key", "--out", str(frame)]) == 0
    capsys.readouterr()
    assert main(["perceive", str(frame), "--weights", str(off), "--json"]) == 0
    text = _last_json(capsys)["detector"]["text"]
    assert "no line table" not in text and "saved without" in text
    assert main(["perceive", str(frame), "--json"]) == 0
    assert "hex/Torx verifier on" in _last_json(capsys)["detector"]["text"]


def test_simulator_sources_of_two_pads_of_one_name_keep_their_own_simulators(my_pad):
    from tactile_grasp.dataset.simulator import SimulatorSource

    soft = replace(my_pad, E=get_pad().E)  # the same name, another elastomer
    a, b = SimulatorSource(pad=my_pad), SimulatorSource(pad=soft)
    assert a._simulator() is not b._simulator()
    assert a._simulator().pad == my_pad and b._simulator().pad == soft


def test_a_gate_off_for_want_of_its_pad_stays_wanted_through_a_checkpoint(
    my_pad, tmp_path, monkeypatch
):
    # weights of a pad neither recorded nor a preset run without their no-contact gate;
    # saved so, they kept it off even once the pad became known (its state() saved
    # whether a gate ran, not whether one was wanted)
    from tactile_grasp.sensor import pad as pad_mod

    lab = replace(my_pad, name="lab_pad_gate")
    det = _untrained_detector(lab)
    det = Detector(det.model, det.class_names, {**det.pad, "name": "lab_pad_gate"}, training={})
    assert not det.contact_gate
    path = det.save(tmp_path / "lab.pt")
    monkeypatch.setitem(pad_mod.PAD_PRESETS, "lab_pad_gate", lab)  # register_pad, undone
    again = Detector.load(path)
    assert again.contact_gate and again.trained_pad() == lab
    off = Detector(det.model, det.class_names, det.pad, training={}, contact_gate=False)
    assert not Detector.load(off.save(tmp_path / "off.pt")).contact_gate


def test_a_table_of_the_pad_itself_comes_before_one_of_its_geometry(clean_tables):
    # a registered table of a pad of one's own with the default pad's grid and pitch
    # (another elastomer) displaced the shipped table for the shipped weights
    default = get_pad("fingertip_16x16")
    stiff = replace(default, name="stiff_16x16", E=0.9e6)
    shipped = verify_mod.table_for(default)
    mine = build_line_table(stiff, thetas=np.radians([0.0, 3.0]), loads=(1.0, 3.0))
    verify_mod.register_line_table(mine)
    assert verify_mod.table_for(default) is shipped  # the preset's own, as before
    assert verify_mod.table_for(stiff) is mine  # its own, registered
    other = replace(default, name="soft_16x16", E=0.3e6)  # no table of its own:
    assert verify_mod.table_for(other) is mine  # one of its geometry, registered first
    assert Detector.pretrained().verifier.table is shipped


def test_a_table_registered_twice_is_listed_once(clean_tables, tmp_path):
    # registering one table file twice (two commands' --line-table in one process, or
    # a script run twice) put it into the lookup list twice
    stiff = replace(get_pad("fingertip_16x16"), name="stiff_16x16", E=0.9e6)
    mine = build_line_table(stiff, thetas=np.radians([0.0, 3.0]), loads=(1.0, 3.0))
    path = mine.save(tmp_path / "t.npz")
    n = len(verify_mod._REGISTERED)
    first = verify_mod.register_line_table(path)
    second = verify_mod.register_line_table(path)  # the file read again: an equal table
    assert first is not second and verify_mod._equal_tables(first, second)
    assert len(verify_mod._REGISTERED) == n + 1 and verify_mod._REGISTERED[0] is second
    verify_mod.register_line_table(first)
    assert len(verify_mod._REGISTERED) == n + 1 and verify_mod._REGISTERED[0] is first
    other = build_line_table(stiff, thetas=np.radians([0.0, 4.0]), loads=(1.0, 3.0))
    assert not verify_mod._equal_tables(first, other)  # other numbers: another table
    verify_mod.register_line_table(other)
    assert verify_mod._REGISTERED[0] is other and verify_mod._REGISTERED[1] is first


def test_a_hand_file_names_its_pads_file(my_pad, tmp_path, monkeypatch):
    # a hand whose pads are no preset: its hand file names the pad file, and the planner
    # (its reading checks) and get_pad know the pad without register_pad in Python
    import shutil

    from tactile_grasp._pad_grids import PAD_FILES, PAD_GRIDS
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.hand import Hand
    from tactile_grasp.hand.pads import robots_dir
    from tactile_grasp.planning import GraspPlanner
    from tactile_grasp.sensor import PAD_PRESETS, TactileFrame
    from tactile_grasp.tasks.tool import ToolTask

    name = "hand_file_pad"
    pad = replace(my_pad, name=name, normal_range=2.0)
    for table in (PAD_FILES, PAD_GRIDS, PAD_PRESETS):  # undone after the test
        monkeypatch.setitem(table, name, None)
        del table[name]
    shutil.copy(robots_dir() / "pinch_gripper.urdf", tmp_path / "gripper.urdf")
    (tmp_path / "pads").mkdir()
    (tmp_path / "pads" / "lab.json").write_text(json.dumps(pad.to_dict()))
    hand_file = json.loads((robots_dir() / "pinch_gripper.pads.json").read_text())
    hand_file["urdf"] = {"file": "gripper.urdf"}
    for entry in hand_file["pads"]:
        entry["preset"] = "pads/lab.json"  # relative to the hand file's folder
        entry.pop("size")
    path = tmp_path / "lab_gripper.pads.json"
    path.write_text(json.dumps(hand_file))
    hand = Hand.load(str(path))
    assert {hand.pad(p).preset for p in ("left", "right")} == {name}
    assert get_pad(name) == pad  # the whole pad, read from its file on first use
    planner = GraspPlanner(hand, ToolTask("hex_key"), use_detector=False)
    f = np.zeros((12, 12, 3))
    f[6, 6, 2] = 10.0  # a reading of this 2 N pad (the default 0.5 N range: mN)
    frames = {p: TactileFrame(f, pad, timestamp=0.01) for p in ("left", "right")}
    planner.step(frames, hand.home(), 0.01)
    # a pad file under a preset's name, or a missing one, is refused by its pad entry
    (tmp_path / "pads" / "fake.json").write_text(
        json.dumps({**pad.to_dict(), "name": "fingertip_16x16"})
    )
    for preset, text in (("pads/fake.json", "a name no preset"), ("pads/no.json", "existing")):
        for entry in hand_file["pads"]:
            entry["preset"] = preset
        path.write_text(json.dumps(hand_file))
        with pytest.raises(InputError, match=text):
            Hand.load(str(path))


def _hand_of_pad_file(tmp_path, monkeypatch, pad_record, name="hand_file_pad_2"):
    """A pinch gripper whose hand file names ``pads/lab.json`` (``pad_record``) as the
    preset of both pads; the registrations of ``name`` are undone after the test."""
    import shutil

    from tactile_grasp._pad_grids import PAD_FILES, PAD_GRIDS
    from tactile_grasp.hand.pads import robots_dir
    from tactile_grasp.sensor import PAD_PRESETS

    for table in (PAD_FILES, PAD_GRIDS, PAD_PRESETS):
        monkeypatch.setitem(table, name, None)
        del table[name]
    shutil.copy(robots_dir() / "pinch_gripper.urdf", tmp_path / "gripper.urdf")
    (tmp_path / "pads").mkdir(exist_ok=True)
    (tmp_path / "pads" / "lab.json").write_text(json.dumps({**pad_record, "name": name}))
    hand_file = json.loads((robots_dir() / "pinch_gripper.pads.json").read_text())
    hand_file["urdf"] = {"file": "gripper.urdf"}
    for entry in hand_file["pads"]:
        entry["preset"] = "pads/lab.json"
        entry.pop("size")
    path = tmp_path / "lab_gripper.pads.json"
    path.write_text(json.dumps(hand_file))
    return path


@pytest.mark.parametrize(
    "key, value, text",
    [
        ("rows", 8.5, "rows=8.5: expected an integer in"),  # was a hand of 8 rows
        ("rows", "12", "rows='12': expected an integer in"),  # was 12 rows
        ("cols", True, "cols=True: expected an integer in"),  # was 1 column
        ("rows", -3, "rows=-3: expected an integer in"),  # was a negative 'size'
        ("pitch_m", 0.0, "pitch_m=0"),
        ("pitch_m", "nan", "pitch_m='nan'"),
    ],
)
def test_a_pad_files_grid_is_checked_when_the_hand_file_is_read(
    my_pad, tmp_path, monkeypatch, key, value, text
):
    # the grid of a hand file's pad file was truncated or coerced (int(8.5), int("12"),
    # int(True)) into a hand of another grid, refused only at the sensor's first read
    from tactile_grasp._pad_grids import PAD_GRIDS
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.hand import Hand

    path = _hand_of_pad_file(tmp_path, monkeypatch, {**my_pad.to_dict(), key: value})
    with pytest.raises(InputError, match=text) as info:
        Hand.load(str(path))
    assert "lab.json" in str(info.value) and "pad 'left' preset" in str(info.value)
    assert "hand_file_pad_2" not in PAD_GRIDS  # nothing registered


def test_a_pad_file_whose_grid_changed_since_it_was_read_is_refused(my_pad, tmp_path, monkeypatch):
    # a hand file read again after its pad file's grid was edited made a hand of the new
    # grid, while the sensor's pad (and the hands loaded before) kept the old one
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.hand import Hand

    path = _hand_of_pad_file(tmp_path, monkeypatch, my_pad.to_dict())
    first = Hand.load(str(path))
    assert get_pad("hand_file_pad_2").rows == 12
    edited = {**my_pad.to_dict(), "name": "hand_file_pad_2", "rows": 10, "cols": 10}
    (tmp_path / "pads" / "lab.json").write_text(json.dumps(edited))
    with pytest.raises(InputError, match=r"grid='10x10 at 1.25 mm': expected the grid of pad"):
        Hand.load(str(path))
    assert get_pad("hand_file_pad_2").rows == 12 and first.pad("left").size == (0.015, 0.015)
    # the same file read again unchanged is the same pad
    (tmp_path / "pads" / "lab.json").write_text(json.dumps({**edited, "rows": 12, "cols": 12}))
    assert Hand.load(str(path)).pad("right").preset == "hand_file_pad_2"


def test_a_failed_hand_load_leaves_its_pad_file_unregistered(my_pad, tmp_path, monkeypatch):
    # a hand file whose pad file was read but whose pad link is no URDF link: the load
    # failed and kept the pad file registered, so the fixed hand file in another folder
    # was refused (its pad file "another pad file of the same name")
    import shutil

    from tactile_grasp._pad_grids import PAD_FILES, PAD_GRIDS
    from tactile_grasp.exceptions import TactileGraspError
    from tactile_grasp.hand import Hand

    path = _hand_of_pad_file(tmp_path, monkeypatch, my_pad.to_dict())
    good = json.loads(path.read_text())
    bad = json.loads(path.read_text())
    bad["pads"][0]["link"] = "no_such_link"
    path.write_text(json.dumps(bad))
    with pytest.raises(TactileGraspError, match="no_such_link"):
        Hand.load(str(path))
    assert "hand_file_pad_2" not in PAD_GRIDS and "hand_file_pad_2" not in PAD_FILES
    moved = tmp_path / "moved"
    shutil.copytree(tmp_path / "pads", moved / "pads")
    shutil.copy(tmp_path / "gripper.urdf", moved / "gripper.urdf")
    (moved / "lab_gripper.pads.json").write_text(json.dumps(good))
    hand = Hand.load(str(moved / "lab_gripper.pads.json"))
    assert hand.pad("left").preset == "hand_file_pad_2"
    assert PAD_FILES["hand_file_pad_2"] == str((moved / "pads" / "lab.json").resolve())
    monkeypatch.chdir(moved)  # a pad dict's pad file is relative to the working directory
    with pytest.raises(TactileGraspError, match="no_such_link"):  # from_urdf as well
        Hand.from_urdf(moved / "gripper.urdf", [{**bad["pads"][0], "name": "x"}])
    assert PAD_GRIDS["hand_file_pad_2"] == (12, 12, 1.25e-3)  # a load's own pad kept


def test_register_pad_refuses_another_pad_under_a_pad_files_name(my_pad, tmp_path, monkeypatch):
    # register_pad knew only PAD_PRESETS: another pad under the name of a hand file's pad
    # file took its place (PAD_GRIDS too) behind the hand, loaded with the file's grid
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.hand import Hand
    from tactile_grasp.sensor import register_pad

    path = _hand_of_pad_file(tmp_path, monkeypatch, my_pad.to_dict())
    hand = Hand.load(str(path))
    mine = replace(my_pad, name="hand_file_pad_2")
    with pytest.raises(InputError, match="pad.name='hand_file_pad_2': expected a name no other"):
        register_pad(replace(mine, rows=4, cols=4))
    assert register_pad(mine) == mine  # the file's own pad is that pad
    assert get_pad("hand_file_pad_2") == mine and hand.pad("left").size == (0.015, 0.015)


def test_a_mixed_cache_at_another_noise_needs_its_noise_named():
    # --faults mixed without --noise simulates each preset of the mix at its own noise:
    # a mixed cache simulated at --noise 0.05 was read back without --noise unasked
    from types import SimpleNamespace

    from tactile_grasp.commands.train_detector import _check_cache_noise
    from tactile_grasp.exceptions import InputError

    meta = {"source": "simulator", "faults": "mixed, noise=0.05", "noise_fs": 0.05}
    fs = SimpleNamespace(meta=meta)
    with pytest.raises(InputError, match=r"they are at 0.05\): --noise 0.05"):
        _check_cache_noise("c.npz", fs, "mixed", None)
    _check_cache_noise("c.npz", fs, "mixed", 0.05)  # named: that cache's
    with pytest.raises(InputError, match="--noise=0.03"):
        _check_cache_noise("c.npz", fs, "mixed", 0.03)
    plain = SimpleNamespace(meta={"source": "simulator", "faults": "mixed"})
    _check_cache_noise("c.npz", plain, "mixed", None)  # the mix's own noises
    with pytest.raises(InputError, match="the presets of the mix"):
        _check_cache_noise("c.npz", plain, "mixed", 0.02)


def test_weights_of_a_hand_files_pad_know_it_by_name(my_pad, tmp_path, monkeypatch):
    # trained_pad looked in PAD_PRESETS only: weights recording no pad properties, of a
    # pad a hand file named by its file, had no pad (so no gate) until a get_pad
    from tactile_grasp._pad_grids import PAD_FILES, PAD_GRIDS
    from tactile_grasp.hand.pads import _pad_file_preset
    from tactile_grasp.sensor import PAD_PRESETS
    from tactile_grasp.sensor.pad import known_pad

    name = "hand_file_pad_2"
    pad = replace(my_pad, name=name)
    for table in (PAD_FILES, PAD_GRIDS, PAD_PRESETS):  # undone after the test
        monkeypatch.setitem(table, name, None)
        del table[name]
    (tmp_path / "p.json").write_text(json.dumps(pad.to_dict()))
    assert known_pad(name) is None and known_pad(3) is None
    assert _pad_file_preset("preset", "p.json", tmp_path / "hand.pads.json") == name
    assert name not in PAD_PRESETS  # not read yet
    det = _untrained_detector(pad)
    det = Detector(det.model, det.class_names, {**det.pad, "name": name}, training={})
    assert det.trained_pad() == pad and det.contact_gate
    assert known_pad("fingertip_16x16") is get_pad("fingertip_16x16")


def test_pad_differences_name_each_property():
    default = get_pad("fingertip_16x16")
    assert default.differences(replace(default, name="renamed")) == []
    stiff = replace(default, name="stiff", E=1.0e6, thickness=2e-3, oversample=5)
    assert default.differences(stiff) == [
        "E_Pa 500000 -> 1e+06",
        "thickness_m 0.003 -> 0.002",
        "oversample 3 -> 5",
    ]
    assert default.differences(stiff, skip=("oversample",))[-1] == "thickness_m 0.003 -> 0.002"


def test_a_line_table_flag_replaces_the_verifier_the_weights_came_with(
    clean_tables, tmp_path, capsys
):
    # --line-table with the shipped weights (which carry the shipped table's verifier)
    # registered the table and then kept the weights' own verifier: the flag did nothing
    # (a 16 x 16 pad of twice the modulus, eval detector seed 1: confusion 19.2 % with
    # the shipped table, 9.9 % with the pad's own once the flag took effect)
    from tactile_grasp.commands._args import detector_with_table

    default = get_pad("fingertip_16x16")
    stiff = replace(default, name="stiff_16x16_b", E=1.0e6)
    table = build_line_table(stiff, thetas=np.radians([0.0, 3.0]), loads=(1.0, 3.0))
    det = Detector.pretrained()
    shipped = det.verifier.table
    mine = detector_with_table("--line-table", "t.npz", table, det)
    assert mine.verifier.table is table and mine.verifier.pad == stiff
    assert det.verifier.table is shipped  # the shipped detector is untouched
    np.testing.assert_array_equal(mine.verifier._av, det.verifier._av)  # the weights' noise
    direct = det.with_verifier(table)  # the Python call the flag makes
    assert direct.verifier.table is table and direct.verifier.pad == stiff
    assert det.with_verifier(None).verifier is None
    with pytest.raises(InputError, match="a LineVerifier, a LineTable or None"):
        det.with_verifier("t.npz")
    # on the command line: the report names the table used and how the pads differ
    path = table.save(tmp_path / "stiff.npz")
    pad_json = tmp_path / "stiff.json"
    pad_json.write_text(json.dumps(stiff.to_dict()))
    ev = ["eval", "detector", "--n", "4", "--multi-n", "0", "--no-progress", "--json"]
    assert main([*ev, "--pad", str(pad_json), "--line-table", str(path)]) == 0
    rep = _last_json(capsys)
    assert rep["verifier_table_pad"] == "stiff_16x16_b" and rep["pad_unlike_table"] == []
    assert rep["pad_unlike_trained"] == ["E_Pa 500000 -> 1e+06"]
    assert main([*ev, "--pad", str(pad_json)]) == 0  # no table of its own: the shipped
    rep = _last_json(capsys)
    assert rep["verifier_table_pad"] == "fingertip_16x16"
    assert rep["pad_unlike_table"] == ["E_Pa 500000 -> 1e+06"]
    assert main(ev[:-1] + ["--pad", str(pad_json)]) == 0  # and says so in words
    out = capsys.readouterr().out
    assert "note: pad stiff_16x16_b is not the pad the weights were trained on" in out
    assert "note: the verifier's line table is of pad fingertip_16x16" in out


def test_frames_of_another_elastomer_are_warned_of_once(recwarn):
    # the shipped weights on frames of a pad of their geometry but twice the modulus
    # read them as the pad trained on (mAP@0.5 0.89 against 0.97, eval detector seed 1)
    # and nothing said so
    from tactile_grasp.perception.detector import detector as det_mod
    from tactile_grasp.sensor import TactileFrame

    default = get_pad("fingertip_16x16")
    f = np.zeros((16, 16, 3))
    f[6:10, 7:9, 2] = 0.2
    det = Detector.pretrained()
    det.detect(TactileFrame(f, default, timestamp=0.0))
    assert not [w for w in recwarn if "has the geometry of the pad" in str(w.message)]
    stiff = replace(default, name="stiff_16x16_w", E=1.0e6)
    for _ in range(3):
        det.detect(TactileFrame(f, stiff, timestamp=0.0))
    det.detect_batch([TactileFrame(f, stiff, timestamp=0.0)])
    hits = [w for w in recwarn if "has the geometry of the pad" in str(w.message)]
    assert len(hits) == 1 and "E_Pa 500000 -> 1e+06" in str(hits[0].message)
    assert hits[0].filename == __file__  # it points at the caller's line
    oversampled = replace(default, name="fine_16x16", oversample=5)  # the simulator's only
    det.detect(TactileFrame(f, oversampled, timestamp=0.0))
    assert len([w for w in recwarn if "has the geometry of the pad" in str(w.message)]) == 1
    det_mod._PADS_WARNED.discard(("stiff_16x16_w", ("E_Pa 500000 -> 1e+06",)))
