"""Saturated (clipped) taxels through the closed loop: the GraspPlanner hands a frame's
clip record on with its compensated forces, so its perceptions and the hand-frame
estimator see the clipped taxels as a direct ``perceive(frame)`` does."""

import copy
import warnings

import numpy as np
import pytest

from tactile_grasp.exceptions import InputError, ShapeError
from tactile_grasp.perception import perceive
from tactile_grasp.sensor.frame import clipped_taxels

GRIP = 12.0  # [N] a Torx-key lobe pinched this hard clips its crest and flanks
OFFSET = 0.02  # [m] grasp point - COG along the tool axis (PinchWorld.place)


@pytest.fixture(scope="module")
def lobe_loop():
    """A noise-free (faults ``none``: the sensor clips, nothing else) Torx-key pick-up
    held at 12 N: the world's frames and the planner's steps of 14 estimate cycles."""
    from tactile_grasp.planning import GraspPlanner
    from tactile_grasp.sim.tool_trial import _hand
    from tactile_grasp.sim.world import PinchWorld
    from tactile_grasp.tasks.tool import ToolTask

    hand = _hand()
    world = PinchWorld(hand, "star_key", faults="none", seed=3)
    world.place(OFFSET, 0.2)
    task = ToolTask("star_key", mass=world.catalogue_object.mass)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # no calibrations, no offsets
        planner = GraspPlanner(
            hand, task, perceive_edges=False, crosstalk=world.crosstalk, use_detector=False
        )
        for support in (1.0, 0.5, 0.0):
            ws = world.step(GRIP, support=support)
            planner.step(ws.frames, world.q, ws.t)
        planner.begin_estimate()
        cycles = []
        for _ in range(14):
            ws = world.step(GRIP, support=0.0)
            cycles.append((ws, world.q.copy(), planner.step(ws.frames, world.q, ws.t)))
    return world, hand, planner, cycles


def test_the_planner_hands_each_frames_clipped_taxels_to_its_perception(lobe_loop):
    _, _, _, cycles = lobe_loop
    for ws, _, st in cycles:
        for pad, fr in ws.frames.items():
            sat = clipped_taxels(fr)
            assert sat is not None and int(sat.sum()) >= 6  # the lobe clips (6 a pad)
            per = st.perceptions[pad]
            assert per.n_saturated == int(sat.sum())
            assert np.array_equal(per.saturated, sat)
            assert per.n_saturated_contact == int((sat & (per.segmentation.labels >= 0)).sum())


def test_the_estimator_sees_the_clip_as_in_a_direct_perception(lobe_loop):
    world, hand, planner, cycles = lobe_loop
    # the same estimator fed perceive(frame) of the same frames (the frame records its
    # clipped taxels itself): the planner's estimate is that one, clip record included
    direct = copy.deepcopy(planner.estimator)
    direct.reset()
    for ws, q, st in cycles:
        pers = {
            p: perceive(f, ridge=False, valley_ratio=0.0, crosstalk=planner.crosstalk)
            for p, f in ws.frames.items()
        }
        ref = direct.update(pers, hand.pad_poses(q), ws.t, stale=dict.fromkeys(pers, False))
        est = st.estimate
        assert est.n_frames == ref.n_frames
        assert est.n_saturated == ref.n_saturated
        assert est.saturated_load == ref.saturated_load
        assert est.cog_offset == ref.cog_offset and est.cog_offset_std == ref.cog_offset_std
    est = cycles[-1][2].estimate
    assert est.n_frames == len(cycles)
    # counted: every clipped taxel of the fused frames lies in a pad's summed patch
    n_clipped = sum(int(clipped_taxels(f).sum()) for ws, _, _ in cycles for f in ws.frames.values())
    assert est.n_saturated == n_clipped
    # the share of a pad's patch normal force they read, against the frames' own:
    # the clipped taxels' normal force over the contact's (noise-free: every loaded
    # taxel is in the patch)
    shares = []
    for pad in world.pads:
        per_frame = []
        for ws, _, _ in cycles:
            fn = ws.frames[pad].forces[..., 2]
            sat = clipped_taxels(ws.frames[pad])
            per_frame.append(fn[sat & (fn > 0)].sum() / fn[fn > 0].sum())
        shares.append(np.mean(per_frame))
    assert est.saturated_load == pytest.approx(max(shares), rel=0.01)
    assert 0.2 < est.saturated_load < 0.3
    # taken as read, not filled in (filled as dead taxels, this pinch read -10.2 mm): the
    # COG 20 mm from the grasp point to 0.1 mm, the truth within a standard error
    truth = world.cog_offset()
    assert truth == pytest.approx(-OFFSET, abs=1e-9)
    assert abs(abs(est.cog_offset) - abs(truth)) < 0.1e-3
    assert abs(abs(est.cog_offset) - abs(truth)) < est.cog_offset_std
    assert est.converged


def test_perceive_takes_an_arrays_clipped_taxels_beside_it(lobe_loop):
    _, _, _, cycles = lobe_loop
    fr = next(iter(cycles[0][0].frames.values()))
    sat = clipped_taxels(fr)
    by_frame = perceive(fr, ridge=False)
    by_array = perceive(fr.forces, fr.pad.pitch, ridge=False, saturated=sat)
    assert by_array.n_saturated == by_frame.n_saturated == int(sat.sum())
    assert by_array.n_saturated_contact == by_frame.n_saturated_contact
    assert np.array_equal(by_array.saturated, by_frame.saturated)
    assert not by_array.saturated.flags.writeable
    plain = perceive(fr.forces, fr.pad.pitch, ridge=False)
    assert plain.n_saturated == 0 and plain.saturated is None
    none = perceive(fr.forces, fr.pad.pitch, ridge=False, saturated=np.zeros_like(sat))
    assert none.n_saturated == 0 and none.saturated is None
    with pytest.raises(InputError, match="saturated.*None with a TactileFrame"):
        perceive(fr, saturated=sat)
    with pytest.raises(ShapeError, match="saturated"):
        perceive(fr.forces, fr.pad.pitch, saturated=sat[:-1])
    with pytest.raises(InputError, match="saturated.*bool mask"):
        perceive(fr.forces, fr.pad.pitch, saturated=sat.astype(int))
