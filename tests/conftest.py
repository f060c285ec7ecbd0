import os

import numpy as np
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def lobe_pinch():
    """The Torx key pinched on a lobe at 12 N, 20 mm from its COG: 8 taxels of each
    pad's ideal hold frame exceed the 16 x 16 pad's range (0.5 N normal, 0.25 N
    shear: the crest's pressure and the flanks' conforming shear)."""
    from tactile_grasp.estimation.evaluate import build_scene
    from tactile_grasp.sensor import PadSimulator

    return build_scene(
        "star_key",
        surface="long_arm_lobe",
        offset=-0.02,
        tilt=-0.3,
        gravity_angle=-2.0,
        normal_force=12.0,
        simulator=PadSimulator("fingertip_16x16"),
    )
