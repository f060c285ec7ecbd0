"""Ctrl-C (SIGINT) and SIGTERM at the command line: one line on stderr, the shell's
exit status (130, 143), no traceback, no process left behind, no unfinished output
under the names a command promised."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

REPO = Path(__file__).resolve().parents[1]


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")])
    return env


def _as_from_a_terminal() -> None:
    """In the child before its exec: SIGINT and SIGTERM at their defaults and
    unblocked, as a shell starts a foreground job. A child inherits an ignored or
    blocked signal from the pytest worker, whatever another test or library left
    there (Python then ignores Ctrl-C for good: in 2 of 4 clean-clone runs the SIGINT
    case ran its 50 trials and exited 0)."""
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})


class _Command:
    """A command in a process group of its own (a terminal's foreground job), its
    stderr read as it comes."""

    def __init__(self, argv, cwd):
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "tactile_grasp", *argv],
            cwd=cwd,
            env=_env(),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            start_new_session=True,
            preexec_fn=_as_from_a_terminal,
        )
        self.err = b""
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        while chunk := os.read(self.proc.stderr.fileno(), 4096):
            self.err += chunk

    def wait_for(self, marker: bytes, timeout: float = 60.0) -> None:
        end = time.monotonic() + timeout
        while marker not in self.err:
            assert self.proc.poll() is None, self.err.decode()
            assert time.monotonic() < end, self.err.decode()
            time.sleep(0.02)

    def signal_masks(self) -> str:
        """The child's ignored, blocked and caught signal masks (Linux /proc), for a
        failure's message."""
        try:
            with open(f"/proc/{self.proc.pid}/status") as fh:
                return " ".join(
                    ln.strip() for ln in fh if ln.startswith(("SigBlk", "SigIgn", "SigCgt"))
                )
        except OSError:
            return "(no /proc)"

    def stop(self, signum) -> tuple[int, str, str]:
        self.masks = self.signal_masks()
        os.killpg(self.proc.pid, signum)  # the whole group, as the terminal sends Ctrl-C
        out = self.proc.stdout.read().decode()
        rc = self.proc.wait(timeout=60)
        self._reader.join(timeout=10)
        return rc, out, self.err.decode()

    def group_left(self) -> bool:
        try:
            os.killpg(self.proc.pid, 0)
        except ProcessLookupError:
            return False
        return True


@pytest.mark.parametrize(
    "signum, code, line",
    [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated (SIGTERM)")],
)
def test_a_stopped_command_says_so_in_one_line_and_exits_128_plus_the_signal(
    tmp_path, signum, code, line
):
    cmd = _Command(["run", "tool", "--trials", "50", "--json"], tmp_path)
    cmd.wait_for(b"tool/screwdriver")  # the progress bar: the trials have started
    rc, out, err = cmd.stop(signum)
    assert rc == code, f"{cmd.masks}\n{err[-2000:]}"
    assert "Traceback" not in err, err
    assert err.rstrip().splitlines()[-1].split("\r")[-1].strip() == f"tactile-grasp run: {line}"
    # --json: still exactly one JSON object on stdout, the error's
    assert json.loads(out) == {
        "error": "KeyboardInterrupt" if signum == signal.SIGINT else "Terminated",
        "message": line,
    }
    assert not cmd.group_left()


def test_an_interrupt_python_dropped_is_raised_again():
    """A KeyboardInterrupt raised in a ctypes callback (numba's compiler calls back into
    Python) is printed as "Exception ignored" and dropped: the command ran on, as if
    Ctrl-C had not been pressed. Within ``stoppable`` it is raised again."""
    script = """
import ctypes, time
from tactile_grasp.commands._interrupt import stoppable
callback = ctypes.CFUNCTYPE(None)(lambda: (_ for _ in ()).throw(KeyboardInterrupt()))
try:
    with stoppable():
        callback()
        time.sleep(5)  # woken: a Ctrl-C wakes a wait
        print("ran on")
except KeyboardInterrupt:
    print("stopped")
"""
    proc = subprocess.run(
        [sys.executable, "-c", script],
        env=_env(),
        capture_output=True,
        text=True,
        timeout=60,
        preexec_fn=_as_from_a_terminal,
    )
    assert proc.stdout.split() == ["stopped"], proc.stdout + proc.stderr
    assert "Exception ignored" not in proc.stderr, proc.stderr


def test_an_interrupt_that_left_a_string_exec_still_exits_130(tmp_path):
    """CPython records an interrupt that left ``exec(text)`` (dataclasses build their
    methods so; torch's import runs hundreds) as unhandled, caught or not: under
    ``python -m`` the process then killed itself with SIGINT after the command had
    returned 130 (intermittently, when Ctrl-C came during such an exec)."""
    (tmp_path / "stopped_in_exec.py").write_text(
        "import sys\n"
        "from tactile_grasp import cli\n"
        "from tactile_grasp.commands import validate\n"
        "validate.run = lambda args: exec('raise KeyboardInterrupt', {})\n"
        "sys.exit(cli.main(['validate']))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-m", "stopped_in_exec"],
        cwd=tmp_path,
        env=_env(),
        preexec_fn=_as_from_a_terminal,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr == "tactile-grasp validate: interrupted\n"


@pytest.mark.parametrize("trials_done", [0, 1])
def test_a_stopped_run_leaves_no_page_of_an_unfinished_trial(tmp_path, monkeypatch, trials_done):
    """``run --export-html`` wrote, when Ctrl-C stopped the first trial, the page of the
    part recorded so far under the promised name (the recorder's close writes an
    unwritten page). Now it writes none; a page and recordings of trials done stay, and
    the interrupt names them."""
    import argparse

    from tactile_grasp.commands import trial_flags
    from tactile_grasp.hand import Hand
    from tactile_grasp.objects import get_object
    from tactile_grasp.sensor import get_pad, simulate

    hand, obj = Hand.load("pinch_gripper"), get_object("screwdriver")
    frames = {m.name: simulate(get_pad(m.preset), obj, normal_force=1.0) for m in hand.pads}

    def trial(recorder, seed):
        recorder.start_trial("tool", obj.name, hand, obj)
        recorder.record(0.0, q=hand.home(), frames=frames)

    def run_trials(task, object_name, *, recorder, **kw):
        for seed in range(trials_done):
            trial(recorder, seed)
            recorder.end_trial(SimpleNamespace(seed=seed))
        trial(recorder, trials_done)
        raise KeyboardInterrupt  # Ctrl-C in the middle of a trial

    monkeypatch.setattr(trial_flags, "run_trials", run_trials)
    parser = argparse.ArgumentParser()
    trial_flags.add_trial_arguments(parser)
    html, folder = tmp_path / "run.html", tmp_path / "frames"
    args = parser.parse_args(
        ["tool", "--export-html", str(html), "--record-frames", str(folder), "--no-progress"]
    )
    with pytest.raises(KeyboardInterrupt) as info:
        trial_flags.run_from_args(args)
    kept = getattr(info.value, "_tactile_grasp_kept", [])
    left = sorted(p.name for p in tmp_path.rglob("*") if p.is_file())
    if trials_done == 0:
        assert left == [] and kept == []
    else:
        assert left == ["run.html", "tool_screwdriver_0.npz"]
        assert "MeshCat.Viewer" in html.read_text()
        assert kept == [
            f"kept {html} (the first trial's animation)",
            f"kept the recordings of the 1 trial done in {folder}",
        ]


def test_a_stopped_demo_names_the_files_it_kept_and_leaves_no_unfinished_page(
    tmp_path, monkeypatch
):
    from tactile_grasp.cli import build_parser
    from tactile_grasp.commands import demo
    from tactile_grasp.hand import Hand
    from tactile_grasp.objects import get_object
    from tactile_grasp.sim import trial

    hand = Hand.load("pinch_gripper")

    def run_trials(task, object_name, *, recorder, **kw):
        recorder.start_trial(task, object_name, hand, get_object(object_name))
        recorder.record(0.0, hand.home())
        raise KeyboardInterrupt  # Ctrl-C in the first tool's first trial

    out = tmp_path / "demo"
    # the parser first (it imports trial_flags, whose module-level run_trials would
    # otherwise bind the stand-in below for every later test of the process)
    args = build_parser().parse_args(["demo", "--out", str(out), "--no-progress"])
    monkeypatch.setattr(trial, "run_trials", run_trials)
    with pytest.raises(KeyboardInterrupt) as info:
        demo.run(args)
    assert sorted(p.name for p in out.iterdir()) == ["button_press.png", "screwdriver_pinch.png"]
    assert info.value._tactile_grasp_kept == [
        f"kept {out / 'button_press.png'}, {out / 'screwdriver_pinch.png'} (complete)"
    ]


def test_a_stopped_dataset_run_names_the_shards_it_kept(tmp_path, monkeypatch):
    import tactile_grasp.dataset as dataset
    from tactile_grasp.cli import build_parser
    from tactile_grasp.commands import dataset as command
    from tactile_grasp.dataset.store import read_manifest

    generate = dataset.generate_dataset

    def stopped(spec, out, **kw):  # Ctrl-C after two shards
        generate(spec, out, **{**kw, "max_shards": 2})
        raise KeyboardInterrupt

    out = tmp_path / "ds"
    argv = ["dataset", "--out", str(out), "--objects", "button_round", "--step-mm", "4"]
    args = build_parser().parse_args([*argv, "--shard-size", "4", "--no-progress"])
    monkeypatch.setattr(dataset, "generate_dataset", stopped)  # after the imports
    with pytest.raises(KeyboardInterrupt) as info:
        command.run(args)
    shards = read_manifest(out)["shards"]
    assert sum(e["sha256"] is not None for e in shards) == 2 < len(shards)
    assert info.value._tactile_grasp_kept == [
        f"kept 2 of {len(shards)} shards in {out} (each complete; the same command resumes)"
    ]
    assert not list(out.glob("*.tmp-*"))


_LIBRARY_SIGTERM = r"""
import argparse, os, signal, sys, time
from types import SimpleNamespace
from tactile_grasp.commands import trial_flags
from tactile_grasp.hand import Hand
from tactile_grasp.objects import get_object

hand, obj = Hand.load("pinch_gripper"), get_object("screwdriver")

def run_trials(task, object_name, *, recorder, **kw):
    recorder.start_trial("tool", obj.name, hand, obj)
    recorder.record(0.0, q=hand.home())
    os.kill(os.getpid(), signal.SIGTERM)  # a cancelled job, in the middle of a trial
    time.sleep(5.0)
    print("not stopped", flush=True)

trial_flags.run_trials = run_trials
parser = argparse.ArgumentParser()
trial_flags.add_trial_arguments(parser)
args = parser.parse_args(["tool", "--export-html", sys.argv[1], "--no-progress"])
try:
    trial_flags.run_from_args(args)
except KeyboardInterrupt as exc:
    print(type(exc).__name__, flush=True)
    sys.exit(3)
"""


def test_a_sigterm_in_run_from_args_as_a_library_unwinds_and_leaves_no_page(tmp_path):
    """``run_from_args`` called as a library (no CLI around it) turned a SIGTERM into a
    clean exit only with the live viewer (its own handler, a copy of the CLI's);
    with ``--export-html`` alone the process died at once. It now unwinds as Ctrl-C
    does: the unfinished trial's page is dropped and the interrupt reaches the caller."""
    html = tmp_path / "run.html"
    proc = subprocess.run(
        [sys.executable, "-c", _LIBRARY_SIGTERM, str(html)],
        cwd=tmp_path,
        env=_env(),
        capture_output=True,
        timeout=120,
        preexec_fn=_as_from_a_terminal,
    )
    assert proc.returncode == 3, proc.stderr.decode()[-2000:]
    assert proc.stdout.decode().split() == ["Terminated"]
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def _swallowed_interrupt() -> None:
    """A Ctrl-C that a library drops without a trace (as numba's compiler callback
    can): the handler runs, its interrupt is caught and forgotten."""
    try:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(2.0)  # the handler runs here, in the main thread
    except KeyboardInterrupt:
        pass


@pytest.fixture
def default_sigint():
    """SIGINT at Python's default handler for the test, as a command starts (the pytest
    worker may have it ignored: another test or library left it so), then put back."""
    before = signal.getsignal(signal.SIGINT)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, before)


def test_an_interrupt_a_library_swallowed_still_stops_the_command(default_sigint):
    from tactile_grasp.commands._interrupt import stoppable

    before = signal.getsignal(signal.SIGINT)
    assert before is signal.default_int_handler  # what a command starts with
    with pytest.raises(KeyboardInterrupt):
        with stoppable():
            _swallowed_interrupt()
    assert signal.getsignal(signal.SIGINT) is before  # put back
    with stoppable():  # nothing left recorded for the next command
        pass


def test_run_trials_stops_after_the_trial_in_which_an_interrupt_was_swallowed(default_sigint):
    from tactile_grasp.commands._interrupt import stoppable
    from tactile_grasp.sim.trial import TrialResult, run_trials

    calls = []

    def trial(object_name, seed, faults="none", recorder=None):
        calls.append(seed)
        if len(calls) == 1:
            _swallowed_interrupt()
        return TrialResult("tool", object_name, seed, faults, True)

    with pytest.raises(KeyboardInterrupt):
        with stoppable():
            run_trials("tool", "hex_key", trials=5, progress=False, trial_fn=trial)
    assert len(calls) == 1  # not on to the other four trials


def test_a_sigterm_recorded_with_sigint_ignored_is_not_raised_again_later():
    """With SIGINT ignored (a background job) stoppable still handles SIGTERM; the
    signal it recorded leaves with the command and does not stop a later run."""
    from tactile_grasp import _stop
    from tactile_grasp.commands._interrupt import Terminated, stoppable

    before = signal.getsignal(signal.SIGINT)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with pytest.raises(Terminated):
            with stoppable():
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(2.0)
    finally:
        signal.signal(signal.SIGINT, before)
    assert _stop._received == []
    _stop.raise_pending()  # a later run_trials outside stoppable: nothing raised
