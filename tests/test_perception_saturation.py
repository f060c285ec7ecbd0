"""The perception pipeline counts a measured frame's saturated (clipped) taxels."""

import numpy as np
import pytest

from tactile_grasp.perception import perceive
from tactile_grasp.sensor import FaultConfig, TactileSensor


@pytest.fixture(scope="module")
def lobe(lobe_pinch):
    """Pad 0's ideal hold frame of the lobe pinch: its 8 taxels beyond the range lie in
    the contact."""
    return lobe_pinch.frames[0]


def test_perceive_counts_the_clipped_taxels_of_a_measured_frame(lobe):
    read = TactileSensor(lobe.pad, FaultConfig(), seed=0).read(lobe)
    per = perceive(read)
    assert int(read.saturated.sum()) == 8
    assert per.n_saturated == 8
    on = read.saturated & (per.segmentation.labels >= 0)
    assert per.n_saturated_contact == int(on.sum()) == 8
    # a force array records no saturation; an ideal frame's taxels beyond the range
    # read the true force (not clipped); a sensor that does not clip: none
    assert perceive(read.forces, lobe.pad.pitch).n_saturated == 0
    assert int(lobe.saturated.sum()) == 8 and perceive(lobe).n_saturated == 0
    free = TactileSensor(lobe.pad, FaultConfig(saturation=False), seed=0).read(lobe)
    assert perceive(free).n_saturated == 0 and perceive(free).n_saturated_contact == 0
    # the count changes nothing else: the summaries are the array's
    arr = perceive(read.forces, lobe.pad.pitch)
    assert np.array_equal(per.contact.total_force, arr.contact.total_force)
    assert np.array_equal(per.segmentation.labels, arr.segmentation.labels)
