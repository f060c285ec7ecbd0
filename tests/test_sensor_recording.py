"""Frames on disk (``tactile_grasp.sensor.recording``), pad files, and ``perceive FILE``."""

import json
import re
import zipfile

import numpy as np
import pytest

from tactile_grasp.cli import main
from tactile_grasp.exceptions import InputError, ShapeError
from tactile_grasp.perception import perceive
from tactile_grasp.sensor import TactilePad, get_pad, load_pad, simulate
from tactile_grasp.sensor.recording import load_frames, load_streams, save_frames


@pytest.fixture(scope="module")
def frames():
    pad = get_pad()
    a = simulate(pad, "hex_key", normal_force=3.0, sensor="default", seed=3)
    b = simulate(pad, "screwdriver", normal_force=2.0, sensor="default", seed=4)
    mask = np.zeros(pad.shape, bool)
    mask[3, 4] = True  # a clipped taxel, flagged by the sensor
    c = a.with_forces(a.forces, timestamp=0.7, temperature=310.0, saturated=mask)
    return [a, b.with_forces(b.forces, timestamp=0.5), c]


def _same(f, g):
    assert np.array_equal(f.forces, g.forces, equal_nan=True)
    assert np.array_equal(f.saturated, g.saturated)
    assert (f.timestamp, f.temperature, f.measured, f.pad) == (
        g.timestamp,
        g.temperature,
        g.measured,
        g.pad,
    )


def test_a_recording_gives_back_every_frame_bit_for_bit(frames, tmp_path):
    p = save_frames(tmp_path / "sub" / "rec.npz", frames)
    back = load_frames(p)
    assert len(back) == 3 and back[2].saturated[3, 4] and back[2].temperature == 310.0
    for f, g in zip(frames, back):
        _same(f, g)
        assert g.truth is None  # what a sensor gives, not the simulator's truth
    # the sensor's meta (faults preset, seed) survives as JSON
    assert back[0].meta["sensor_seed"] == 3 and back[0].meta["faults"] == frames[0].meta["faults"]
    # the dead taxels of the default preset stay NaN
    assert np.isnan(back[0].forces).any()
    # no pickles in the file: numpy reads it with allow_pickle=False, and it is a zip
    assert zipfile.is_zipfile(p)
    with np.load(p, allow_pickle=False) as z:
        head = json.loads(str(z["header"]))
    assert head["format"] == "tactile_grasp.recording" and head["units"]["forces"] == "N"


def test_streams_keep_their_names_and_pads(frames, tmp_path):
    uskin = simulate(get_pad("uskin_4x4"), "button_round", normal_force=2.0)
    p = save_frames(tmp_path / "two.npz", {"left": frames, "right": [uskin]})
    s = load_streams(p)
    assert list(s) == ["left", "right"] and s["right"][0].pad == get_pad("uskin_4x4")
    _same(s["right"][0], uskin.with_forces(uskin.forces, saturated=uskin.saturated))
    with pytest.raises(InputError, match="stream.*left, right"):
        load_frames(p)
    assert len(load_frames(p, stream="left")) == 3
    with pytest.raises(InputError, match="stream='middle'"):
        load_frames(p, stream="middle")
    with pytest.raises(InputError, match="pad=.*recording's own pad"):
        load_frames(p, stream="left", pad="uskin_4x4")


def test_bad_recordings_are_refused_with_what_is_wrong(frames, tmp_path):
    with pytest.raises(InputError, match=r"\.npz"):
        save_frames(tmp_path / "rec.h5", frames)
    with pytest.raises(InputError, match=r"frames\['frames'\]\[1\].timestamp"):
        save_frames(tmp_path / "r.npz", [frames[1], frames[0]])  # 0.5 s, then 0 s
    other = simulate(get_pad("uskin_4x4"), "button_round", normal_force=2.0)
    with pytest.raises(InputError, match=r"\[1\].pad"):
        save_frames(tmp_path / "r.npz", [frames[0], other])
    with pytest.raises(InputError, match="JSON"):
        save_frames(tmp_path / "r.npz", frames[0].with_forces(frames[0].forces, meta={"x": {1}}))
    with pytest.raises(InputError, match="existing"):
        load_frames(tmp_path / "missing.npz")
    (tmp_path / "junk.npz").write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(InputError, match="numpy can read"):
        load_frames(tmp_path / "junk.npz")
    with open(tmp_path / "array.npz", "wb") as fh:  # one array under a recording's name
        np.save(fh, np.zeros((16, 16, 3)))
    with pytest.raises(InputError, match="it is one array"):
        load_frames(tmp_path / "array.npz")
    np.savez(tmp_path / "plain.npz", forces=np.zeros((1, 16, 16, 3)))
    with pytest.raises(InputError, match="no 'header'"):
        load_frames(tmp_path / "plain.npz")
    # a frame in mN is no reading of the pad in N: the file, stream and frame are named
    p = save_frames(tmp_path / "ok.npz", frames)
    with np.load(p) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["frames.forces"] = arrays["frames.forces"] * 1000.0
    np.savez(tmp_path / "mN.npz", **arrays)
    with pytest.raises(InputError, match=r"mN.npz\['frames'\]\[0\].*a frame in mN"):
        load_frames(tmp_path / "mN.npz")
    bad = dict(arrays, **{"frames.timestamps": np.array(["a", "b", "c"])})
    np.savez(tmp_path / "tstr.npz", **bad)
    with pytest.raises(InputError, match="timestamps"):
        load_frames(tmp_path / "tstr.npz")
    raw = bytearray((tmp_path / "ok.npz").read_bytes())  # a damaged member: bad CRC
    i = raw.find(b"frames.forces.npy")
    raw[i + 200 : i + 260] = b"\0" * 60
    (tmp_path / "crc.npz").write_bytes(bytes(raw))
    with pytest.raises(InputError, match="crc.npz"):
        load_frames(tmp_path / "crc.npz")
    arrays["frames.forces"] = arrays["frames.forces"][:, :8]
    np.savez(tmp_path / "cut.npz", **arrays)
    with pytest.raises(ShapeError, match=r"\(N, 16, 16, 3\)"):
        load_frames(tmp_path / "cut.npz")


def test_a_bare_force_array_needs_its_pad_and_gets_its_period(frames, tmp_path):
    over = frames[0].forces.copy()
    over[5, 6, 2] = 0.6  # above the 0.5 N per-taxel range
    np.save(tmp_path / "a.npy", np.stack([over, frames[1].forces]))
    with pytest.raises(InputError, match="pad=None"):
        load_frames(tmp_path / "a.npy")
    got = load_frames(tmp_path / "a.npy", pad="fingertip_16x16", period=0.01)
    assert [g.timestamp for g in got] == [0.0, 0.01]
    assert np.array_equal(got[1].forces, frames[1].forces, equal_nan=True)
    # its saturated flags are the pad's range test (a bare array carries none)
    assert got[0].saturated[5, 6] and got[0].saturated.sum() == 1
    np.save(tmp_path / "one.npy", frames[0].forces)
    assert len(load_frames(tmp_path / "one.npy", pad=get_pad())) == 1
    with pytest.raises(ShapeError, match="pad uskin_4x4"):
        load_frames(tmp_path / "one.npy", pad="uskin_4x4")
    # a frame stored (3, rows, cols) is named with the shape the file holds
    np.save(tmp_path / "t.npy", np.moveaxis(frames[0].forces, -1, 0))
    with pytest.raises(
        ShapeError, match=r"of shape \(3, 16, 16\)>'?: expected shape \(16, 16, 3\)"
    ):
        load_frames(tmp_path / "t.npy", pad="fingertip_16x16")
    # a period that is no number of seconds is named (float() raised its own error)
    for bad in ("1ms", [0.01], 0.0, -0.01, float("nan"), True):
        with pytest.raises(InputError, match="period=.*a positive time between frames in s"):
            load_frames(tmp_path / "a.npy", pad="fingertip_16x16", period=bad)
    got = load_frames(tmp_path / "a.npy", pad="fingertip_16x16", period=np.float32(0.25))
    assert [g.timestamp for g in got] == [0.0, 0.25]


def test_a_pad_file_describes_a_pad_of_ones_own(tmp_path):
    pad = TactilePad(
        name="my_8x8",
        rows=8,
        cols=8,
        pitch=2e-3,
        E=0.4e6,
        nu=0.45,
        thickness=2e-3,
        normal_range=2.0,
        shear_range=1.0,
        edge_radius=1e-3,
    )
    f = tmp_path / "my.json"
    f.write_text(json.dumps(pad.to_dict()))
    assert load_pad(f) == pad
    d = pad.to_dict()
    del d["oversample"], d["edge_radius_m"]
    assert TactilePad.from_dict(d) == pad.with_(oversample=3, edge_radius=0.0)
    with pytest.raises(InputError, match=r"pad\['pitch'\].*only the keys"):
        TactilePad.from_dict({**d, "pitch": 0.002})
    with pytest.raises(InputError, match="without E_Pa"):
        TactilePad.from_dict({k: v for k, v in d.items() if k != "E_Pa"})
    with pytest.raises(InputError, match=r"pad\['nu'\]"):
        TactilePad.from_dict({**d, "nu": 0.7})
    f.write_text("{not json")
    with pytest.raises(InputError, match="JSON"):
        load_pad(f)


def _cli(capsys, *argv):
    rc = main(list(argv))
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def test_perceive_reads_back_what_simulate_wrote(capsys, tmp_path):
    out = tmp_path / "k.npz"
    args = ["--object", "hex_key", "--force", "3", "--faults", "default", "--seed", "2"]
    rc, _, _ = _cli(capsys, "inspect", *args, "--out", str(out), "--json")
    assert rc == 0
    rc, text, _ = _cli(capsys, "inspect", *args, "--json")
    inspected = json.loads(text)
    rc, text, _ = _cli(capsys, "perceive", str(out), "--json", "--png", str(tmp_path / "k.png"))
    assert rc == 0
    got = json.loads(text)
    fr = got["frames"][0]
    # the same perception as inspect's of the same frame (an independent path to it)
    assert fr["n_surfaces"] == inspected["n_surfaces"]
    np.testing.assert_allclose(
        [s["total_force_N"] for s in fr["surfaces"]],
        [s["total_force_N"] for s in inspected["surfaces"]],
    )
    frame = load_frames(out)[0]
    np.testing.assert_allclose(fr["total_force_N"], frame.total_force)
    assert fr["total_force_N"][2] == pytest.approx(3.0, rel=0.05)  # the load pressed
    assert got["detector"]["run"] and fr["detections"], "the shipped detector looked"
    assert all(d["score"] >= 0.5 for d in fr["detections"])
    assert (tmp_path / "k.png").stat().st_size > 10_000
    from tactile_grasp.perception.detector.detector import DEFAULT_WEIGHTS

    rc, text, _ = _cli(capsys, "perceive", str(out), "--weights", str(DEFAULT_WEIGHTS))
    assert rc == 0 and f"the weights {DEFAULT_WEIGHTS}" in text
    assert text.count("detected ") == len(fr["detections"])  # the same weights' boxes
    rc, text, _ = _cli(capsys, "perceive", str(out), "--weights", "robust")
    assert rc == 0 and "the shipped robust weights" in text and "detected hex_key" in text


def test_perceive_lists_a_series_and_says_why_the_detector_did_not_run(capsys, tmp_path):
    pad = get_pad("uskin_4x4")
    seq = [
        simulate(pad, "button_round", normal_force=f, sensor="default", seed=i)
        for i, f in enumerate((0.0, 2.0, 4.0))
    ]
    np.save(tmp_path / "u.npy", np.stack([s.forces for s in seq]))
    rc, text, _ = _cli(
        capsys, "perceive", str(tmp_path / "u.npy"), "--pad", "uskin_4x4", "--period-s", "0.01",
        "--no-progress", "--png", str(tmp_path / "u.png"),
    )  # fmt: skip
    assert rc == 0
    assert "not run: the shipped default weights are for pad fingertip_16x16" in text
    assert "frame 0 at 0.0000 s" in text and "frame 2 at 0.0200 s" in text
    # the unloaded frame reads noise and offsets only: the no-contact test says so
    first = next(line for line in text.splitlines() if "frame 0 at" in line)
    assert "no contact: normal force" in first
    assert "in contact: 2 of 3 frames" in text
    assert (tmp_path / "u.png").stat().st_size > 10_000
    rc, text, _ = _cli(
        capsys, "perceive", str(tmp_path / "u.npy"), "--pad", "uskin_4x4", "--frame", "-1",
        "--json",
    )  # fmt: skip
    got = json.loads(text)
    assert [f["index"] for f in got["frames"]] == [2]
    fr = got["frames"][0]
    np.testing.assert_allclose(fr["total_force_N"], seq[2].total_force)
    contact = perceive(seq[2]).contact  # the same perception as the API's of that frame
    assert sum(x["total_force_N"][2] for x in fr["surfaces"]) == pytest.approx(
        contact.total_force[2]
    )


def test_perceive_and_simulate_take_a_pad_file(capsys, tmp_path):
    pad = get_pad().with_(name="lab_pad", normal_range=1.0, shear_range=0.5)
    f = tmp_path / "lab_pad.json"
    f.write_text(json.dumps(pad.to_dict()))
    rec = tmp_path / "lab.npz"
    rc, text, _ = _cli(
        capsys, "simulate", "--object", "screwdriver", "--pad", str(f), "--out", str(rec), "--json"
    )
    assert rc == 0 and json.loads(text)["pad"]["normal_range_N"] == 1.0
    assert load_frames(rec)[0].pad == pad
    rc, text, _ = _cli(capsys, "perceive", str(rec), "--pad", str(f))
    assert rc == 0 and "pad lab_pad" in text


@pytest.mark.parametrize(
    "argv, match",
    [
        (["perceive", "missing.npz"], "FILE='missing.npz'"),
        (["perceive", "{npy}"], "--pad=None"),
        (["perceive", "{npy}", "--pad", "nope"], "--pad='nope'.*or a pad file"),
        (["perceive", "{npy}", "--pad", "fingertip_16x16", "--frame", "3"], "--frame=3"),
        (["perceive", "{npz}", "--period-s", "0.1"], "--period-s"),
        (["perceive", "{npz}", "--score", "2"], "--score"),
        (["perceive", "{npz}", "--png", "x.jpg"], "--png"),
        (["perceive", "{npz}", "--weights", "none.pt"], "--weights='none.pt'"),
        (["simulate", "--object", "hex_key", "--out", "x.h5"], "--out='x.h5'.*npz"),
        (["simulate", "--object", "hex_key", "--pad", "missing.json"], "--pad='missing.json'"),
    ],
)
def test_bad_flags_are_named(capsys, tmp_path, frames, argv, match):
    np.save(tmp_path / "a.npy", frames[0].forces)
    save_frames(tmp_path / "a.npz", frames)
    argv = [a.format(npy=tmp_path / "a.npy", npz=tmp_path / "a.npz") for a in argv]
    rc, _, err = _cli(capsys, *argv)
    assert rc == 2
    assert re.search(match, err), err


def test_trials_record_their_measured_frames_with_the_joints(tmp_path):
    from tactile_grasp.sim import run_trials
    from tactile_grasp.sim.frame_recorder import FrameRecorder, TeeRecorder

    class Count:  # what every recorder is handed, to check the recording against
        def __init__(self):
            self.frames, self.q = {}, {}

        def start_trial(self, *a, **k):
            pass

        def record(self, t, *, q=None, frames=None, **_):
            for pad, f in (frames or {}).items():
                if all(g is not f for g in self.frames.get(pad, [])):
                    self.frames.setdefault(pad, []).append(f)
                    self.q[id(f)] = np.asarray(q, float)

        def end_trial(self, result=None):
            pass

        def close(self):
            pass

    rec, count = FrameRecorder(tmp_path / "frames"), Count()
    summary = run_trials(
        "tool", "hex_key", trials=1, seed=3, faults="default", recorder=TeeRecorder(count, rec)
    )
    (path,) = rec.paths
    assert path.name == f"tool_hex_key_{summary.trials[0].seed}.npz"
    streams = load_streams(path)
    assert sorted(streams) == sorted(count.frames) == ["left", "right"]
    for pad, frames in streams.items():
        seen = count.frames[pad]
        assert len(frames) == len(seen) > 10
        for f, g in zip(frames, seen):
            assert np.array_equal(f.forces, g.forces, equal_nan=True)
            assert f.timestamp == g.timestamp and f.measured  # default faults: read
            np.testing.assert_array_equal(f.meta["q"], count.q[id(g)])
        assert np.all(np.diff([f.timestamp for f in frames]) >= 0.0)


def test_a_knob_trial_records_its_tare_frames(tmp_path, monkeypatch):
    # the knob planner's 4 unloaded tare frames reached set_tare but not the recording
    from tactile_grasp.sim import run_trials
    from tactile_grasp.sim.frame_recorder import FrameRecorder
    from tactile_grasp.tasks.knob import KnobPlanner

    given = []
    real = KnobPlanner.set_tare
    monkeypatch.setattr(
        KnobPlanner, "set_tare", lambda self, fr: (given.extend(fr), real(self, fr))[1]
    )
    rec = FrameRecorder(tmp_path / "frames")
    run_trials("knob", trials=1, seed=3, faults="default", recorder=rec)
    streams = load_streams(rec.paths[0])
    assert len(given) == 4
    for pad, frames in streams.items():
        for f, g in zip(frames[:4], given):
            assert np.array_equal(f.forces, g[pad].forces, equal_nan=True)
        assert frames[4].timestamp > given[-1][pad].timestamp  # then the grasp's


def test_run_record_frames_flag(capsys, tmp_path):
    out = str(tmp_path / "r")
    argv = ["run", "tool", "--object", "screwdriver", "--trials", "1", "--faults", "default"]
    assert main([*argv, "--no-progress", "--record-frames", out]) == 0
    (path,) = (tmp_path / "r").glob("tool_screwdriver_*.npz")
    rc = main(["perceive", str(path), "--stream", "left", "--no-progress", "--json"])
    got = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert rc == 0 and got["n_frames"] > 10
    # the held tool's frames: the shipped detector names it on most of them
    assert got["detections_by_class"].get("screwdriver", 0) > 0.8 * got["n_frames"]
    (tmp_path / "file").write_text("x")
    assert main(["run", "button", "--trials", "1", "--record-frames", str(tmp_path / "file")]) == 2
    assert "--record-frames=" in capsys.readouterr().err


def test_the_frame_recorder_keeps_what_the_planner_read(frames, tmp_path):
    from tactile_grasp.sim.frame_recorder import FrameRecorder

    rec = FrameRecorder(tmp_path / "r")
    rec.start_trial("button", "button_rect")
    # a dropped read: the viewer shows the noise-free frame, the planner got nothing
    rec.record(0.0, q=[0.1], frames={"index": frames[0]}, readings={"index": None})
    rec.record(0.5, q=[0.2], frames={"index": frames[1]}, readings={"index": frames[1]})
    rec.record(0.5, q=[0.2], frames={"index": frames[1]})  # the same frame handed again
    rec.end_trial(type("R", (), {"seed": 7})())
    (path,) = rec.paths
    assert path.name == "button_button_rect_7.npz"
    (got,) = load_frames(path)
    _same(got, frames[1])
    assert got.meta["q"] == [0.2]
    rec.start_trial("button", "button_rect")
    rec.end_trial(None)  # no frame read: no file
    assert len(rec.paths) == 1


def test_the_command_line_prints_a_warning_as_one_line(tmp_path):
    # a package warning on the command line was Python's "<file>:<line>: UserWarning:"
    # and the package's source line; it is one line naming the command
    import subprocess
    import sys

    pad = get_pad().with_(name="lab_pad_w", normal_range=1.0, shear_range=0.5)
    f = tmp_path / "lab.json"
    f.write_text(json.dumps(pad.to_dict()))
    rec = tmp_path / "lab.npz"
    run = [sys.executable, "-m", "tactile_grasp"]
    sim = ["simulate", "--object", "screwdriver", "--pad", str(f), "--out", str(rec)]
    assert subprocess.run([*run, *sim], capture_output=True).returncode == 0
    out = subprocess.run(
        [*run, "perceive", str(rec), "--pad", str(f)], capture_output=True, text=True
    )
    assert out.returncode == 0
    lines = out.stderr.splitlines()
    assert lines[0].startswith("tactile-grasp perceive: warning: frame.pad: 'lab_pad_w' has the")
    assert "UserWarning" not in out.stderr and len(lines) == 1


_FULL_DISK_SCRIPT = """
import json, os, resource, signal
from tactile_grasp.sensor import simulate
from tactile_grasp.sensor.recording import save_frames

frames = [simulate("fingertip_16x16", "hex_key", sensor="default", seed=s) for s in range(8)]
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails: EFBIG
resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))
path = os.path.join({out!r}, "rec.npz")
try:
    save_frames(path, frames)
    err = None
except OSError as exc:
    err = [exc.errno, exc.filename]
print(json.dumps({{"error": err, "left": sorted(os.listdir({out!r}))}}))
"""


@pytest.mark.skipif(not hasattr(__import__("signal"), "SIGXFSZ"), reason="POSIX file limits")
def test_a_recording_the_disk_refuses_names_the_file_and_leaves_nothing(tmp_path):
    """A full disk left ``rec.npz.tmp.npz`` behind and named no file."""
    import errno
    import json
    import subprocess
    import sys

    script = _FULL_DISK_SCRIPT.format(out=str(tmp_path))
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["error"] == [errno.EFBIG, str(tmp_path / "rec.npz")]
    assert report["left"] == []


@pytest.mark.parametrize("name, pad", [("empty.npz", None), ("empty.npy", "fingertip_16x16")])
def test_an_empty_frame_file_is_refused_by_name_not_with_eoferror(tmp_path, capsys, name, pad):
    """An empty file (a write that was stopped, ``touch``) made numpy raise EOFError,
    which ``perceive`` printed as a traceback, exit 1."""
    path = tmp_path / name
    path.write_bytes(b"")
    with pytest.raises(InputError, match=r"numpy can read \(No data left in file\)") as info:
        load_frames(path, pad=pad)
    assert (info.value.argument, info.value.value) == ("path", str(path))
    argv = ["perceive", str(path), "--no-detect"] + (["--pad", pad] if pad else [])
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("tactile-grasp perceive: error: ") and "No data left in file" in err
