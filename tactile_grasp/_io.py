"""File writes that leave either the whole file or none (a full disk, a killed process).

:func:`write_atomically` has a writer fill a temporary file beside the target
(``<name>.tmp-<pid><suffix>``: the suffix kept for writers that infer the format from
it) and renames it over the target in one step. A write the disk refuses removes the
temporary and raises the ``OSError`` naming the target (:func:`naming_file`), not the
temporary or no file at all. The data-set shards and manifest, frame recordings and
figures are written through it.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["naming_file", "save_figure", "write_atomically"]


def naming_file(exc: OSError, path: Path, tmp: Path | None = None) -> OSError:
    """``exc`` naming ``path`` where the OS named no file (a write to an open file that
    failed: "No space left on device" without a path) or named the temporary ``tmp``."""
    if exc.filename is not None and (tmp is None or str(exc.filename) != str(tmp)):
        return exc
    return type(exc)(exc.errno, exc.strerror or str(exc), str(path))


def fsync_dir(directory: Path) -> None:
    """Flush a directory entry (a rename) to disk, where the platform allows it."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:  # e.g. a platform without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_atomically(path: Any, write: Callable[[Path], Any], *, sync_dir: bool = False) -> Path:
    """``write(tmp)`` then ``tmp`` renamed to ``path``; returns ``Path(path)``.

    ``sync_dir``: also flush the directory entry after the rename (``write`` flushes
    and fsyncs its own file when it must survive a power cut).
    """
    p = Path(path)
    tmp = p.with_name(f"{p.name}.tmp-{os.getpid()}{p.suffix}")
    try:
        write(tmp)
        os.replace(tmp, p)
        if sync_dir:
            fsync_dir(p.parent)
    except OSError as exc:
        raise naming_file(exc, p, tmp) from exc
    finally:
        if tmp.exists():
            tmp.unlink()
    return p


def save_npz(path: Any, **arrays: Any) -> Path:
    """``np.savez_compressed`` of ``arrays`` to ``path`` as named (numpy adds ``.npz``
    to any other name it is given as a path; a handle keeps it), atomically; returns
    ``Path(path)``."""
    import numpy as np

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **arrays)

    return write_atomically(path, write)


def save_figure(fig: Any, path: Any, **kwargs: Any) -> Path:
    """``fig.savefig(path, **kwargs)``, atomically; returns ``Path(path)``.

    The format is the path's suffix (``.png``, ``.svg``, ...), as ``savefig`` infers it.
    """
    p = Path(path)
    kwargs.setdefault("format", p.suffix[1:] or None)
    return write_atomically(p, lambda tmp: fig.savefig(tmp, **kwargs))
