"""The live meshcat viewer (``--meshcat``): it starts, takes the scene, prints nothing on
stdout (which belongs to ``--json``), and leaves no server process behind."""

import numpy as np
import pytest


@pytest.mark.xdist_group("kernels")  # binds TCP ports: keep it apart from other port users
def test_live_viewer_lifecycle(capsys):
    from tactile_grasp.hand import Hand
    from tactile_grasp.objects import get_object
    from tactile_grasp.viz.recorder import make_recorder

    rec = make_recorder(meshcat=True)
    proc = rec._live.window.server_proc
    assert proc is not None and proc.poll() is None
    hand = Hand.load("pinch_gripper")
    rec.start_trial("tool", "screwdriver", hand, get_object("screwdriver"))
    q = hand.home()
    rec.record(
        0.0,
        q,
        transform_object_to_hand=np.eye(4),
        contact_forces={n: [0.0, 0.0, 1.0] for n in hand.pad_names},
        cog_true_in_hand=[0.0, 0.0, 0.1],
    )
    rec.end_trial()
    rec.close()
    assert proc.poll() is not None  # the meshcat-server subprocess is gone
    assert capsys.readouterr().out == ""


def test_recorder_options_are_checked(tmp_path):
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.viz.recorder import Recorder

    for kw, name in (
        ({"max_frames": -1}, "max_frames"),
        ({"max_frames": 0}, "max_frames"),
        ({"fps": 2.7}, "fps"),
        ({"export_html": str(tmp_path)}, "export_html"),
    ):
        with pytest.raises(InputError, match=name):
            Recorder(**kw)


def test_recorder_checks_each_step_when_it_is_recorded(tmp_path):
    from tactile_grasp.exceptions import InputError
    from tactile_grasp.hand import Hand
    from tactile_grasp.objects import get_object
    from tactile_grasp.viz.recorder import Recorder

    hand = Hand.load("pinch_gripper")
    out = tmp_path / "run.html"
    rec = Recorder(export_html=str(out))
    with pytest.raises(InputError, match="start_trial"):
        rec.record(0.0, hand.home())
    rec.start_trial("tool", "screwdriver", hand, get_object("screwdriver"))
    q = hand.home()
    for kw, name in (
        ({"q": np.append(q, 0.0)}, "q"),
        ({"q": q, "transform_object_to_hand": np.eye(3)}, "transform_object_to_hand"),
        ({"q": q, "contact_forces": {"left": [0.0, 1.0]}}, r"contact_forces\['left'\]"),
        ({"q": q, "cog_true_in_hand": [0.0, np.nan, 0.1]}, "cog_true_in_hand"),
        ({"q": q, "cog_est_in_hand": [0.0, np.inf, 0.1]}, "cog_est_in_hand"),
    ):
        with pytest.raises(InputError, match=name):
            rec.record(0.0, **kw)
    with pytest.raises(InputError, match="'t'|t="):
        rec.record(float("nan"), q)
    # an estimate not made yet (NaN) is recorded without its marker
    rec.record(0.0, q, transform_object_to_hand=np.eye(4), cog_est_in_hand=[np.nan] * 3)
    rec.end_trial()
    rec.close()
    assert out.stat().st_size > 0


@pytest.mark.xdist_group("kernels")  # binds TCP ports: keep it apart from other port users
def test_a_terminated_run_stops_its_meshcat_server():
    # ``timeout`` or a cancelled job sends SIGTERM: the run closes its recorder, whose
    # meshcat-server child was left running, orphaned, before
    import os
    import signal
    import subprocess
    import sys
    import time

    argv = [sys.executable, "-m", "tactile_grasp", "run", "knob", "--trials", "50"]
    proc = subprocess.Popen(
        [*argv, "--meshcat", "--no-progress"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ),
    )
    server = None
    try:
        deadline = time.monotonic() + 120
        while server is None and time.monotonic() < deadline and proc.poll() is None:
            out = subprocess.run(
                ["ps", "-o", "pid=", "--ppid", str(proc.pid)], capture_output=True, text=True
            ).stdout.split()
            server = int(out[0]) if out else None
            time.sleep(0.2)
        assert server is not None, "no meshcat-server started"
        time.sleep(3.0)  # into the trials
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=60) == 128 + signal.SIGTERM
        for _ in range(50):  # the server is stopped (and reaped) by the recorder
            if not os.path.exists(f"/proc/{server}"):
                break
            time.sleep(0.1)
        assert not os.path.exists(f"/proc/{server}"), "meshcat-server left running"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        if server is not None and os.path.exists(f"/proc/{server}"):
            os.kill(server, signal.SIGKILL)  # not left behind by a failing run


def test_export_hides_force_arrows_and_cog_markers_without_data(tmp_path):
    # a pad without a contact force drew meshcat's unplaced unit cylinder, 1 m long
    # through the hand's origin (the Allegro's three idle pads in every button run),
    # and a released pad kept its last arrow; a COG marker not given sat at the origin
    import umsgpack
    from meshcat.servers.tree import find_node

    from tactile_grasp.hand import Hand
    from tactile_grasp.objects import get_object
    from tactile_grasp.viz.recorder import Recorder

    hand = Hand.load("pinch_gripper")
    rec = Recorder(export_html=str(tmp_path / "run.html"))
    rec.start_trial("tool", "screwdriver", hand, get_object("screwdriver"))
    q = hand.home()
    for i in range(4):  # the left pad pushes for two steps, then lets go
        rec.record(
            0.1 * i,
            q,
            transform_object_to_hand=np.eye(4),
            contact_forces={"left": [0.0, 2.0, 0.0]} if i < 2 else None,
            cog_true_in_hand=[0.0, 0.0, 0.1],
            cog_est_in_hand=[0.0, 0.0, 0.1] if i == 3 else None,
        )
    rec.end_trial()
    tree = rec._offline.window.tree

    def still_visible(*path):  # the last 'visible' the still scene (first state) set
        props = [umsgpack.unpackb(p) for p in find_node(tree, ["meshcat", *path]).properties]
        return [p["value"] for p in props if p["property"] == "visible"][-1]

    assert still_visible("tactile_grasp", "forces", "left") is True
    assert still_visible("tactile_grasp", "forces", "right") is False
    assert still_visible("tactile_grasp", "cog", "true") is True
    assert still_visible("tactile_grasp", "cog", "estimate") is False
    anim = umsgpack.unpackb(tree.animation)  # set_animation: the root's
    tracks = {}
    for a in anim["animations"]:
        for t in a["clip"]["tracks"]:
            if t["name"] == ".visible":
                key = "/".join(a["path"].split("/")[-2:])  # "/meshcat/tactile_grasp/..."
                tracks[key] = [k["value"] for k in t["keys"]]
    assert tracks["forces/left"] == [True, True, False, False]
    assert tracks["forces/right"] == [False] * 4
    assert tracks["cog/true"] == [True] * 4
    assert tracks["cog/estimate"] == [False, False, False, True]
