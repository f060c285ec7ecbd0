"""Atomic figure writes (tactile_grasp._io)."""

from __future__ import annotations

import errno
import os

import pytest


def test_a_figure_the_disk_refuses_leaves_no_file_and_names_its_path(tmp_path):
    """matplotlib's savefig on a full disk left a 0-byte PNG behind and an OSError that
    named no file (H6: five call sites); save_figure leaves the old file as it was, no
    temporary, and names the target."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tactile_grasp._io import save_figure

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    out = tmp_path / "curve.png"
    assert save_figure(fig, out, dpi=50) == out
    good = out.read_bytes()
    assert good[:8] == b"\x89PNG\r\n\x1a\n"

    real = fig.savefig

    def full_disk(fname, **kw):
        with open(fname, "wb") as f:
            f.write(b"\x89PN")  # a part, then the disk is full
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    fig.savefig = full_disk
    with pytest.raises(OSError, match=r"No space left on device.*curve.png") as info:
        save_figure(fig, out, dpi=50)
    assert info.value.filename == str(out)
    assert out.read_bytes() == good  # the old figure is kept whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["curve.png"]  # no temporary
    fig.savefig = real
    svg = save_figure(fig, tmp_path / "curve.svg")
    assert svg.read_text().lstrip().startswith("<?xml")  # the suffix picks the format
    plt.close(fig)


def _full_disk_after(n_bytes, at=0):
    """A stand-in writer: ``n_bytes`` of the file (its ``at``-th argument, a path or a
    binary handle), then a full disk."""

    def write(*args, **kwargs):
        target = args[at]
        if hasattr(target, "write"):
            target.write(b"\0" * n_bytes)
        else:
            with open(target, "wb") as f:
                f.write(b"\0" * n_bytes)
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    return write


def test_checkpoints_tables_and_coco_files_are_written_whole_or_not_at_all(tmp_path, monkeypatch):
    """Detector.save (torch.save), LineTable.save (np.savez_compressed) and write_coco
    (gt.json, detections.json) wrote in place: a stopped or full-disk write left a
    truncated file under the name (H5), which the next load read as corrupt. They now
    keep the old file whole, leave no temporary and name the target."""
    import pathlib

    import numpy as np
    import torch

    from tactile_grasp.perception.detector import Detector, verify
    from tactile_grasp.perception.detector import detector as det_mod
    from tactile_grasp.perception.metrics import BoxSet, write_coco

    det = Detector.pretrained()
    ckpt = tmp_path / "w.pt"
    det.save(ckpt)
    good = ckpt.read_bytes()
    monkeypatch.setattr(det_mod.torch, "save", _full_disk_after(100, at=1))
    with pytest.raises(OSError, match=r"No space left on device.*w\.pt") as info:
        det.save(ckpt)
    assert info.value.filename == str(ckpt) and ckpt.read_bytes() == good
    monkeypatch.setattr(det_mod.torch, "save", torch.save)

    table = verify.default_table()
    out = tmp_path / "t.npz"
    table.save(out)
    good_t = out.read_bytes()
    monkeypatch.setattr(verify.np, "savez_compressed", _full_disk_after(64))
    with pytest.raises(OSError, match=r"t\.npz"):
        table.save(out)
    assert out.read_bytes() == good_t
    monkeypatch.setattr(verify.np, "savez_compressed", np.savez_compressed)

    coco = tmp_path / "coco"
    truth = BoxSet(np.array([[1.0, 1.0, 4.0, 4.0]]), np.array([0]))
    box = BoxSet(np.array([[1.0, 1.0, 4.0, 4.0]]), np.array([0]), np.array([0.9]))
    gt_path, det_path = write_coco(coco, [truth], [box], ["a"], (16, 16))
    gt_good = gt_path.read_text()
    real_write_text = pathlib.Path.write_text

    def half_then_full(self, text, *a, **k):
        real_write_text(self, text[: len(text) // 2])
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(pathlib.Path, "write_text", half_then_full)
    with pytest.raises(OSError, match=r"gt\.json"):
        write_coco(coco, [truth], [box], ["a"], (16, 16))
    monkeypatch.setattr(pathlib.Path, "write_text", real_write_text)
    assert gt_path.read_text() == gt_good
    assert sorted(p.name for p in tmp_path.iterdir()) == ["coco", "t.npz", "w.pt"]
    assert sorted(p.name for p in coco.iterdir()) == ["detections.json", "gt.json"]
