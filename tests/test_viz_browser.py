"""Real-browser test: Debian's chromium loads an exported run headless and we check the
screenshot and the scene tree.

Skipped (with the reason) only where no chromium is installed; .ci/run installs it.
"""

import re

import numpy as np
import pytest

from tactile_grasp.sensor import get_pad
from tactile_grasp.viz.browser import canvas_stats, find_chromium

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    from tactile_grasp.hand import Hand
    from tactile_grasp.objects import get_object
    from tactile_grasp.sensor import simulate
    from tactile_grasp.viz.recorder import make_recorder

    hand = Hand.load("pinch_gripper")
    obj = get_object("screwdriver")
    path = tmp_path_factory.mktemp("html") / "run.html"
    rec = make_recorder(export_html=str(path), max_frames=10)
    rec.start_trial("tool", obj.name, hand, obj)
    q = hand.home().copy()
    q[6:8] = 0.016  # open to the 32 mm handle
    pads = hand.pad_poses(q)
    centre = 0.5 * (pads["left"].position + pads["right"].position)
    T = np.eye(4)
    T[:3, :3] = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])
    T[:3, 3] = centre - np.array([0.06, 0.0, 0.0])  # handle point 60 mm from the butt
    for i in range(5):
        frames = {
            n: simulate(get_pad(pad.preset), obj, normal_force=1.0 + i, seed=i)
            for n, pad in ((m.name, m) for m in hand.pads)
        }
        rec.record(
            0.1 * i,
            q,
            transform_object_to_hand=T,
            frames=frames,
            contact_forces={n: p.normal * (1.0 + i) for n, p in pads.items()},
            cog_true_in_hand=T[:3, 3] + obj.cog_in_object,
            cog_est_in_hand=T[:3, 3] + obj.cog_in_object + [0.001, 0, 0],
        )
    rec.end_trial()
    rec.close()
    return path


def test_export_is_self_contained(exported):
    html = exported.read_text()
    assert "MeshCat.Viewer" in html and "http://" not in html.split("<script>", 1)[0]
    assert html.count("_cmd(") > 100


def test_chromium_renders_hand_and_object(exported, tmp_path):
    if find_chromium() is None:
        pytest.skip("no chromium found (install Debian's 'chromium' package; .ci/run does)")
    from tactile_grasp.viz.browser import render_page

    r = render_page(str(exported), str(tmp_path / "shot.png"), width=800, height=600)
    stats = canvas_stats(r.screenshot)
    assert stats["distinct_colours"] > 200 and stats["std"] > 10, stats
    # the object's orange (0xE8731A under Lambert shading) is on screen
    px = r.screenshot.reshape(-1, 3).astype(int)
    orange = (px[:, 0] > 150) & (px[:, 1] > 60) & (px[:, 1] < 150) & (px[:, 2] < 80)
    assert orange.sum() > 200, orange.sum()
    titles = set(re.findall(r'class="title">([^<]*)<', r.dom))
    assert {"tactile_grasp", "hand", "object", "pads", "cog"} <= titles, sorted(titles)[:50]
