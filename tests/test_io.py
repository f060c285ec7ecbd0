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
