"""Sweep expansion, splits, seeds, gravity shear and argument checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tactile_grasp.dataset import (
    AnalyticSource,
    SweepSpec,
    expand_sweep,
    grid_offsets,
    offgrid_offsets,
    plan_shards,
)
from tactile_grasp.exceptions import InputError, NegativeValueError, UnknownNameError


@pytest.fixture(scope="module")
def source():
    return AnalyticSource(rows=6, cols=6)


def test_grid_is_2mm_from_range_start():
    g = grid_offsets((-5e-3, 3e-3 + 1e-9), 2e-3)
    np.testing.assert_allclose(g, np.array([-5, -3, -1, 1, 3]) * 1e-3, atol=1e-15)
    np.testing.assert_allclose(np.diff(g), 2e-3)
    # the catalogue's convention: np.arange(lo, hi, step), hi a hair above the last
    np.testing.assert_allclose(grid_offsets((1e-3, 7e-3), 2e-3), np.arange(1e-3, 7.5e-3, 2e-3))
    assert len(grid_offsets((0.0, 0.0), 2e-3)) == 1
    assert len(grid_offsets((0.0, 1.9e-3), 2e-3)) == 1


def test_test_offsets_lie_off_grid():
    rng = np.random.default_rng(3)
    rng_range = (-10e-3, 10e-3)
    grid = grid_offsets(rng_range, 2e-3)
    t = offgrid_offsets(rng_range, 2e-3, rng)
    assert len(t) == len(grid) - 1
    dist = np.min(np.abs(t[:, None] - grid[None, :]), axis=1)
    assert dist.min() >= 0.5e-3 - 1e-12
    assert np.all((t >= rng_range[0]) & (t <= rng_range[1]))
    # without jitter: exact 1 mm midpoints
    np.testing.assert_allclose(offgrid_offsets(rng_range, 2e-3, None), grid[:-1] + 1e-3)
    # a narrow range with one grid point still gets off-grid points inside it
    t1 = offgrid_offsets((0.0, 1.5e-3), 2e-3, np.random.default_rng(0))
    assert len(t1) == 1 and 0.375e-3 <= t1[0] <= 1.125e-3  # 0.75 mm +- 0.375 mm
    assert len(offgrid_offsets((1e-3, 1e-3), 2e-3, None)) == 0


def test_expansion_counts_and_order(source):
    spec = SweepSpec(loads=(1.0, 2.0), angles=(0.0, 0.5), n_seeds=2, val_seeds=1, test_seeds=1)
    samples = expand_sweep(spec, source)
    # sphere_small cap (-3, 3) mm: 4 grid points, 3 test; sphere_large cap (-2, 2): 3 / 2,
    # side (-4, 4): 5 / 4.
    per_point = 2 * 2  # loads x angles
    n_train = (4 + 3 + 5) * per_point * 2
    n_val = (4 + 3 + 5) * per_point
    n_test = (3 + 2 + 4) * per_point
    splits = [s.split for s in samples]
    assert splits.count("train") == n_train
    assert splits.count("val") == n_val
    assert splits.count("test") == n_test
    # storage order: train, val, test; index = position in split
    assert splits == sorted(splits, key=["train", "val", "test"].index)
    for split in ("train", "val", "test"):
        idx = [s.index for s in samples if s.split == split]
        assert idx == list(range(len(idx)))
    # deterministic
    assert expand_sweep(spec, source) == samples


def test_roll_offsets_only_where_roll_is_relevant(source):
    spec = SweepSpec(roll_offsets=(-0.1, 0.0, 0.2), splits=("train",))
    samples = expand_sweep(spec, source)
    side = sorted({s.roll for s in samples if s.surface == "side"})
    assert side == pytest.approx([-0.1, 0.0, 0.2])  # surface roll 0 + offsets
    assert {s.roll for s in samples if s.surface == "cap"} == {None}
    n_cap = sum(s.surface == "cap" for s in samples)
    assert n_cap == len(expand_sweep(SweepSpec(splits=("train",)), source)) - 5 * 2


def test_seeds_unique_and_disjoint(source):
    samples = expand_sweep(SweepSpec(n_seeds=3, val_seeds=2, test_seeds=2), source)
    seeds = [s.seed for s in samples]
    assert len(set(seeds)) == len(seeds)
    train = {s.seed for s in samples if s.split == "train"}
    assert not train & {s.seed for s in samples if s.split != "train"}
    other = expand_sweep(SweepSpec(seed=1), source)
    assert other[0].seed != samples[0].seed


def test_val_on_grid_test_off_grid(source):
    spec = SweepSpec(step=2e-3)
    samples = expand_sweep(spec, source)
    for s in samples:
        if s.split in ("train", "val"):
            assert s.grid_distance == pytest.approx(0.0, abs=1e-15)
        else:
            assert s.grid_distance >= spec.step / 4 - 1e-12
    train_pos = {
        (s.object_name, s.surface, round(s.offset, 9)) for s in samples if s.split == "train"
    }
    val_pos = {(s.object_name, s.surface, round(s.offset, 9)) for s in samples if s.split == "val"}
    test_pos = {
        (s.object_name, s.surface, round(s.offset, 9)) for s in samples if s.split == "test"
    }
    assert val_pos == train_pos
    assert not test_pos & train_pos


def test_gravity_shear_on_pinched_surface(source):
    spec = SweepSpec(angles=(0.0, math.pi / 2), n_pads=2)
    samples = expand_sweep(spec, source)
    weight = 0.03 * 9.80665  # standard gravity, as the sources
    side = [s for s in samples if s.surface == "side"]
    assert side
    for s in side:
        t = np.hypot(*s.tangential)
        assert t == pytest.approx(weight / 2, rel=1e-12)
        assert s.torsion == pytest.approx(weight * s.offset / 2, rel=1e-12, abs=1e-15)
        # perpendicular to the tool axis (cos a, sin a), in the pad plane
        axis = np.array([math.cos(s.angle), math.sin(s.angle)])
        assert abs(np.dot(axis, s.tangential)) < 1e-12
    press = [s for s in samples if s.surface == "cap"]
    assert all(s.tangential == (0.0, 0.0) and s.torsion == 0.0 for s in press)
    no_g = expand_sweep(SweepSpec(gravity=False), source)
    assert all(s.torsion == 0.0 for s in no_g)


def test_shards_are_fixed_slices(source):
    samples = expand_sweep(SweepSpec(loads=(1.0, 2.0, 3.0)), source)
    plans = plan_shards(samples, 10)
    for split in ("train", "val", "test"):
        mine = [p for p in plans if p.split == split]
        n = sum(1 for s in samples if s.split == split)
        assert sum(p.count for p in mine) == n
        assert [p.start for p in mine] == list(range(0, n, 10))
        assert all(p.count == 10 for p in mine[:-1])
        assert mine[0].name == f"{split}-00000"


@pytest.mark.parametrize(
    "kwargs, error, text",
    [
        ({"step": 0.0}, NegativeValueError, "step"),
        ({"step": -2e-3}, NegativeValueError, "step"),
        ({"step": 2.0}, InputError, "metres"),
        ({"loads": (1.0, -1.0)}, NegativeValueError, "loads[1]"),
        ({"loads": ()}, InputError, "loads"),
        ({"angles": (float("nan"),)}, InputError, "angles[0]"),
        ({"seed": -1}, InputError, "seed"),
        ({"seed": 1.5}, InputError, "seed"),
        ({"n_seeds": 0}, InputError, "n_seeds"),
        ({"shard_size": 0}, InputError, "shard_size"),
        ({"splits": ("train", "holdout")}, UnknownNameError, "holdout"),
        ({"objects": ()}, InputError, "objects"),
        ({"faults": ("default", "default")}, InputError, "distinct fault preset names"),
        ({"faults": None}, InputError, "faults=None: expected a sequence of fault preset"),
        ({"loads": (1.0, 3.0, 1.0)}, InputError, "loads=(1.0, 3.0, 1.0): expected distinct"),
        ({"angles": (0.0, 0)}, InputError, "angles"),
        ({"roll_offsets": (0.1, 0.1)}, InputError, "roll_offsets"),
    ],
)
def test_bad_spec(kwargs, error, text):
    with pytest.raises(error) as info:
        SweepSpec(**kwargs)
    assert text in str(info.value)


def test_unknown_object_lists_valid_ones(source):
    with pytest.raises(UnknownNameError) as info:
        expand_sweep(SweepSpec(objects=("sphere_small", "teapot")), source)
    msg = str(info.value)
    assert "teapot" in msg and "sphere_large" in msg and "sphere_small" in msg


def test_unknown_fault_lists_valid_ones(source):
    with pytest.raises(UnknownNameError) as info:
        expand_sweep(SweepSpec(faults=("broken",)), source)
    assert "harsh" in str(info.value)


def test_spec_round_trip():
    spec = SweepSpec(objects=("a", "b"), loads=(1.0, 2.0), roll_offsets=(0.0, 0.5), seed=4)
    assert SweepSpec.from_dict(spec.to_dict()) == spec


def test_a_load_error_says_its_unit():
    from tactile_grasp.dataset.spec import SweepSpec

    with pytest.raises(InputError, match=r"loads\[1\]=-2: expected a positive number in N"):
        SweepSpec(loads=(1.0, -2))
