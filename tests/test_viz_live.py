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
