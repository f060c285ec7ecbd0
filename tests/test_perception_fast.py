"""The fast paths of the perception pipeline give the results of the plain algorithms.

Each vectorised shortcut is checked against a straightforward reference: the lazy
``Perception.edges`` against an eager :func:`find_edges`, the compiled component
labelling against :func:`scipy.ndimage.label`, the majority fill of invalid taxels
against a per-taxel loop, the core reach against a dense touching matrix, and the
cached neighbour tables against explicit index arithmetic.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from tactile_grasp.perception import _segment_kernels as kern
from tactile_grasp.perception import find_edges, perceive, segment_surfaces
from tactile_grasp.perception._grid import grid
from tactile_grasp.perception.segment import _tables
from tactile_grasp.sensor import simulate

_CROSS = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray):
        return a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
    if isinstance(a, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


@pytest.mark.parametrize(
    ("obj", "pose"),
    [
        ("hex_key", {"surface": "long_arm_edge", "angle": math.radians(20.0)}),
        ("star_key", {"surface": "long_arm_valley", "angle": 0.4}),
        ("button_round", {"surface": "top"}),
    ],
)
def test_lazy_edges_equal_eager_find_edges(obj, pose):
    frame = simulate("fingertip_16x16", obj, normal_force=3.0, sensor="default", seed=3, **pose)
    per = perceive(frame)
    assert "edges" not in per.__dict__  # not computed yet
    # the same segmentation (perceive's, after its ridge test), edges found eagerly
    eager = find_edges(per.segmentation)
    # the line models split the hex edge (a ridge) and the Torx valley; elsewhere
    # perceive's segmentation is segment_surfaces'
    assert per.ridge == {"hex_key": "two faces", "star_key": "valley"}.get(obj, "")
    if not per.ridge:
        np.testing.assert_array_equal(
            per.segmentation.labels, segment_surfaces(frame.forces, frame.pad.pitch).labels
        )
    lazy = per.edges
    assert per.edges is lazy  # computed once, then kept
    assert len(lazy.lines) == len(eager.lines)
    for la, ea in zip(lazy.lines, eager.lines):
        for name in la.__dataclass_fields__:
            assert _same(getattr(la, name), getattr(ea, name)), name
    for name in lazy.boundary.__dataclass_fields__:
        assert _same(getattr(lazy.boundary, name), getattr(eager.boundary, name)), name


def test_explicit_edges_argument_is_kept():
    from tactile_grasp.perception import Perception

    seg = segment_surfaces(np.zeros((4, 4, 3)), 1e-3)
    per = Perception(segmentation=seg, edges=None, surfaces=(), contact=None)
    assert per.edges is None  # the planner's "no edges" perception stays as built


@pytest.mark.parametrize("seed", range(6))
def test_component_labels_match_scipy_label(seed):
    # The linked graph (taxels joined by their links only) against ndimage.label on a
    # doubled grid (taxels at even pixels, links at odd ones), and the 4-connected
    # regions against ndimage.label on the plain grid: same components, same numbers.
    rng = np.random.default_rng(seed)
    rows, cols = (16, 16) if seed < 3 else (7, 11)
    g = grid(rows, cols, 1e-3)
    tb = _tables(rows, cols)
    nodes = rng.random(rows * cols) < 0.6
    region = nodes | (rng.random(rows * cols) < 0.1)
    linked = (rng.random(g.pair_i.size) < 0.7) & nodes[g.pair_i] & nodes[g.pair_j]
    comp = np.zeros(rows * cols, dtype=np.intp)
    n_comp = kern._components(nodes, tb.pair_i, tb.pair_j, linked, comp)
    reg = np.zeros(rows * cols, dtype=np.intp)
    all_pairs = np.ones(g.pair_i.size, dtype=bool)
    n_reg = kern._components(region, tb.pair_i, tb.pair_j, all_pairs, reg)
    img = np.zeros((2 * rows - 1, 2 * cols - 1), dtype=bool)
    img.ravel()[g.node_pos] = nodes
    img.ravel()[g.link_pos] = linked
    ref_img, ref_n = ndimage.label(img, _CROSS)
    ref_reg, ref_nreg = ndimage.label(region.reshape(rows, cols), _CROSS)
    assert n_comp == ref_n and n_reg == ref_nreg
    np.testing.assert_array_equal(comp, ref_img.ravel()[g.node_pos])
    np.testing.assert_array_equal(reg, ref_reg.ravel())


def _fill_reference(labels: np.ndarray, invalid: np.ndarray) -> np.ndarray:
    """Per-taxel majority of the 4-neighbours (>= 2 votes, first met wins ties)."""
    rows, cols = labels.shape
    out = labels.copy()
    for r, c in zip(*np.nonzero(invalid)):
        votes: dict[int, int] = {}
        for rr, cc in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)):
            if 0 <= rr < rows and 0 <= cc < cols and labels[rr, cc] >= 0:
                votes[int(labels[rr, cc])] = votes.get(int(labels[rr, cc]), 0) + 1
        if votes:
            best = max(votes, key=votes.__getitem__)
            if votes[best] >= 2:
                out[r, c] = best
    return out


def _fill_invalid(labels, invalid):
    """The segmentation's fill of invalid taxels (kernel ``fill_invalid``, which
    ``segment._finish`` runs through ``finish_pass``)."""
    tb = _tables(*labels.shape)
    bad = invalid.ravel().nonzero()[0]
    return kern.fill_invalid(labels.ravel(), bad, tb.nbr4t).reshape(labels.shape)


@pytest.mark.parametrize("seed", range(8))
def test_fill_invalid_matches_per_taxel_majority(seed):
    rng = np.random.default_rng(100 + seed)
    rows, cols = (16, 16) if seed % 2 else (5, 9)
    labels = rng.integers(-1, 3, size=(rows, cols)).astype(np.intp)
    invalid = rng.random((rows, cols)) < 0.3
    labels[invalid] = -1
    out = _fill_invalid(labels, invalid)
    np.testing.assert_array_equal(out, _fill_reference(labels, invalid))


def test_fill_invalid_tie_goes_to_the_first_neighbour():
    # Up and down say 1, left and right say 2: a 2-2 tie, "up" is met first.
    labels = np.array([[-1, 1, -1], [2, -1, 2], [-1, 1, -1]], dtype=np.intp)
    invalid = np.zeros((3, 3), dtype=bool)
    invalid[1, 1] = True
    assert _fill_invalid(labels, invalid)[1, 1] == 1
    labels[0, 1] = labels[2, 1] = -1  # only left and right: label 2
    assert _fill_invalid(labels, invalid)[1, 1] == 2


def test_neighbour_table_matches_index_arithmetic():
    rows, cols = 4, 6
    g = grid(rows, cols, 2e-3)
    for k in range(rows * cols):
        r, c = divmod(k, cols)
        want = [
            k - cols if r > 0 else -1,
            k + cols if r < rows - 1 else -1,
            k - 1 if c > 0 else -1,
            k + 1 if c < cols - 1 else -1,
        ]
        assert g.nbr4[k].tolist() == want
        assert g.row[k] == r and g.col[k] == c
    np.testing.assert_array_equal(g.xy[0], g.x)
    np.testing.assert_array_equal(g.border_one[0], g.border.astype(float))


def _reach_reference(comp: np.ndarray, cores: list[int], rows: int, cols: int):
    """Dense touching matrix of the components, then one step through a non-core one."""
    n = int(comp.max()) + 1
    t = np.zeros((n, n), dtype=bool)
    c2 = comp.reshape(rows, cols)
    for a_, b_ in ((c2[:, :-1], c2[:, 1:]), (c2[:-1], c2[1:])):
        m = (a_ != b_) & (a_ > 0) & (b_ > 0)
        t[a_[m], b_[m]] = True
    t |= t.T
    noncore = [x for x in range(1, n) if x not in cores]
    out = []
    for a in cores:
        out.append([bool(t[a, b] or any(t[a, x] and t[x, b] for x in noncore)) for b in cores])
    return out


@pytest.mark.parametrize("seed", range(6))
def test_core_reach_matches_dense_reference(seed):
    rng = np.random.default_rng(200 + seed)
    rows, cols = (16, 16) if seed % 2 else (6, 9)
    # Sparse components (0: off-contact), so that some cores reach others and some not.
    density = 0.12 if seed % 2 else 0.35
    comp = rng.integers(1, 9, size=rows * cols) * (rng.random(rows * cols) < density)
    cores = sorted(rng.choice(np.arange(1, 9), size=4, replace=False).tolist())
    order = rng.permutation(cores).tolist()
    tb = _tables(rows, cols)
    touch = kern.touching(comp.astype(np.intp), 9, tb.pair_i, tb.pair_j)
    ok = np.zeros(9, dtype=bool)
    ok[cores] = True
    got = [[bool(kern.reaches(touch, ok, a, b)) for b in order] for a in order]
    want = _reach_reference(comp, order, rows, cols)
    assert 0 < sum(map(sum, want)) < 16  # a mix of reached and unreached pairs
    assert got == want


@pytest.mark.parametrize("seed", range(4))
def test_refined_normals_match_per_surface_loop(seed):
    """One product over both taxel sets gives the per-surface mean tilt of a plain loop.

    With ``shear_sigmas=0`` the normal of surface ``j`` is ``(-gx, -gy, 1)`` normalised,
    ``g = sum(fx, fy) / sum(fn)`` over its core taxels that touch no other surface, or
    over all its non-dissolved taxels when fewer than ``max(3, 30 %)`` are such.
    """
    from tactile_grasp.perception.segment import _refine_normals

    rng = np.random.default_rng(300 + seed)
    rows, cols, k = 8, 10, 3
    lab = rng.integers(-1, k, size=rows * cols)
    core = (lab >= 0) & (rng.random(rows * cols) < 0.8)
    mixed = (lab >= 0) & (rng.random(rows * cols) < 0.1) if seed % 2 else None
    if mixed is not None:
        core &= ~mixed
    ft = np.vstack((rng.normal(0, 0.1, (2, rows * cols)), rng.uniform(0.5, 2.0, rows * cols)))
    nf = np.tile([0.0, 0.0, 1.0], (k, 1))
    got = _refine_normals(lab, core, ft, nf, rows, cols, shear_sigmas=0.0, mixed=mixed)
    lab2 = lab.reshape(rows, cols)
    for j in range(k):
        keep = []
        for t in np.flatnonzero(core & (lab == j)):
            r, c = divmod(int(t), cols)
            nb = [(r + dr, c + dc) for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1))]
            nb = [lab2[a, b] for a, b in nb if 0 <= a < rows and 0 <= b < cols]
            if all(v < 0 or v == j for v in nb):
                keep.append(t)
        n_all = int(np.count_nonzero(lab == j))
        if len(keep) < max(3, 0.3 * n_all):
            keep = np.flatnonzero((lab == j) & (True if mixed is None else ~mixed))
        g = ft[:2, keep].sum(axis=1) / ft[2, keep].sum()
        want = np.array([g[0], g[1], 1.0]) / np.sqrt(g @ g + 1.0)
        np.testing.assert_allclose(got[j], want, rtol=0, atol=1e-12)


def test_strided_and_fortran_frames_give_the_contiguous_results():
    # A slice of a larger array, a Fortran-ordered copy and a frame of a (rows, cols,
    # 3, T) log are read like the contiguous frame (the compiled passes need C order).
    frame = simulate("fingertip_16x16", "hex_key", normal_force=3.0, sensor="default", seed=5,
                     surface="long_arm_edge", angle=0.4)  # fmt: skip
    f = np.nan_to_num(frame.forces)
    ref = perceive(f, 1e-3)
    big = np.zeros((32, 32, 3))
    big[::2, ::2] = f
    log = np.stack([f, 2 * f], axis=-1)
    for g in (big[::2, ::2], np.asfortranarray(f), log[..., 0]):
        assert not g.flags.c_contiguous
        per = perceive(g, 1e-3)
        np.testing.assert_array_equal(per.segmentation.labels, ref.segmentation.labels)
        np.testing.assert_array_equal(per.segmentation.normals, ref.segmentation.normals)
        assert per.contact.orientation == ref.contact.orientation
        assert len(per.edges.lines) == len(ref.edges.lines)
        for a, b in zip(per.edges.lines, ref.edges.lines):
            assert a.angle == b.angle


def test_empty_pads_and_hand_edited_labels_are_clear_errors():
    import dataclasses

    from tactile_grasp.exceptions import InputError, ShapeError
    from tactile_grasp.perception import summarize_all

    for shape in ((0, 5, 3), (5, 0, 3)):
        with pytest.raises(ShapeError, match="rows, cols >= 1"):
            segment_surfaces(np.zeros(shape), 1e-3)
    with pytest.raises(InputError, match="min_core"):
        segment_surfaces(np.zeros((4, 4, 3)), 1e-3, min_core=10**20)
    frame = simulate("fingertip_16x16", "hex_key", normal_force=3.0, surface="long_arm_edge",
                     angle=0.3)  # fmt: skip
    seg = segment_surfaces(frame.forces, frame.pad.pitch)
    assert seg.n_surfaces == 2
    lab = seg.labels.copy()
    lab[lab == 1] = 7  # a label with no surface
    with pytest.raises(InputError, match=r"labels.*\[-1, 1\]"):
        dataclasses.replace(seg, labels=lab)
    with pytest.raises(ShapeError, match="normals"):
        dataclasses.replace(seg, normals=seg.normals[:1])
    # An edited Segmentation whose arrays are strided views is put in C order, so
    # its summaries and edges are those of the original.
    big = np.zeros((32, 32, 3))
    big[::2, ::2] = seg.forces
    view = dataclasses.replace(seg, forces=big[::2, ::2])
    assert view.forces.flags.c_contiguous
    assert summarize_all(view)[1].orientation == summarize_all(seg)[1].orientation
    assert find_edges(view).lines[0].angle == find_edges(seg).lines[0].angle


def test_int_options_and_nan_free_frames_reuse_the_compiled_kernels():
    # An int where a float is expected, or a read-only all-False mask, is another numba
    # type: the kernels would compile again (seconds, in the middle of a control loop).
    frame = simulate("fingertip_16x16", "hex_key", normal_force=3.0, sensor="default", seed=2,
                     surface="long_arm_edge", angle=0.3)  # fmt: skip
    f = np.array(frame.forces)
    segment_surfaces(f, 1e-3)
    clean = np.nan_to_num(f)
    segment_surfaces(clean, 1e-3)
    kernels = (kern.front, kern.group_cores, kern.refine_normals, kern.merge_small)
    before = [len(k.signatures) for k in kernels]
    opts = dict(relative_threshold=0, noise_sigmas=3, shear_sigmas=0, min_core=3.0,
                small_surface_fraction=0, valley_ratio=0, edge_angle=np.float32(0.2),
                touching_only=np.bool_(True))  # fmt: skip
    segment_surfaces(f, 1e-3, **opts)
    segment_surfaces(clean, 1e-3, **opts)
    assert [len(k.signatures) for k in kernels] == before
    with pytest.raises(Exception, match="shear_sigmas"):
        segment_surfaces(f, 1e-3, shear_sigmas="three")
    with pytest.raises(Exception, match="noise_sigmas"):
        segment_surfaces(f, 1e-3, noise_sigmas=-1.0)


@pytest.mark.parametrize("seed", range(4))
def test_quickselect_median_matches_partition(seed):
    # The threshold's median and MAD: the element of rank n // 2, as np.partition.
    rng = np.random.default_rng(400 + seed)
    for n in (1, 2, 3, 7, 256, 257):
        x = rng.normal(size=n)
        if seed % 2:
            x = np.round(x, 1)  # many duplicates
        for rank in {0, n // 2, n - 1}:
            assert kern._select(x, rank) == np.partition(x, rank)[rank]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_contact_pass_is_the_front_pass_contact(seed):
    # The line splits take the contact pass alone: the front pass's contact mask,
    # threshold, peak, unit forces and magnitudes, on noisy frames with dead taxels,
    # the automatic threshold and a given one, and on a contact-free frame.
    from tactile_grasp.perception.segment import _NO_NAN
    from tactile_grasp.sensor import TactileSensor, get_faults, get_pad

    pad = get_pad("fingertip_16x16")
    sensor = TactileSensor(pad, get_faults("harsh"), seed=seed)
    frames = [
        simulate(pad, "hex_key", normal_force=3.0, surface="long_arm_edge", angle=0.3 + seed,
                 sensor=sensor).forces,
        simulate(pad, "star_key", normal_force=2.0, surface="long_arm_valley", angle=seed,
                 sensor=sensor).forces,
        np.zeros((16, 16, 3)),
    ]  # fmt: skip
    tb = _tables(16, 16)
    for f in frames:
        ft, _, nan, _ = kern.frame_rows(np.asarray(f, dtype=float))
        for given in (-1.0, 0.05):
            full = kern.front(
                ft, nan if nan.any() else _NO_NAN[256], tb.pair_i, tb.pair_j, tb.nbr4t, 0.05,
                3.0, given, math.radians(10.0), math.radians(10.0),
            )  # fmt: skip
            part = kern.contact_pass(ft, tb.nbr4t, 0.05, 3.0, given)
            for a, b in zip(full[:5], part[:5]):  # cf, thr, peak, ut, mag
                assert _same(a, b)
            assert _same(full[5], part[6])  # the tangential noise level
            cf, ut, inv_mag = part[0], part[3], part[5]
            if part[7]:  # inv_mag: 1/|F| on the contact, 0 off it
                mag = np.sqrt((ft**2).sum(axis=0))
                np.testing.assert_allclose(inv_mag[cf], 1.0 / mag[cf], rtol=1e-15)
                assert not inv_mag[~cf].any()
                np.testing.assert_allclose(ut[:, cf] * mag[cf], ft[:, cf], atol=1e-15)
            assert (full[7] == 0) == (part[7] == 0)  # no component <=> no contact taxel
