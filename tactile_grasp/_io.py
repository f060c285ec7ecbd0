"""File writes that leave either the whole file or none (a full disk, a killed process).

:func:`save_figure` writes a matplotlib figure to a temporary file beside the target and
renames it over the target in one step; a write the disk refuses removes the temporary
and raises the ``OSError`` naming the target (matplotlib's own left a 0-byte PNG and
named no file).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

__all__ = ["save_figure"]


def save_figure(fig: Any, path: Any, **kwargs: Any) -> Path:
    """``fig.savefig(path, **kwargs)``, atomically; returns ``Path(path)``.

    The format is the path's suffix (``.png``, ``.svg``, ...), as ``savefig`` infers it.
    """
    p = Path(path)
    tmp = p.with_name(f".{p.name}.tmp-{os.getpid()}{p.suffix}")
    kwargs.setdefault("format", p.suffix[1:] or None)
    try:
        fig.savefig(tmp, **kwargs)
        os.replace(tmp, p)
    except OSError as exc:
        if exc.filename is None or str(exc.filename) == str(tmp):
            raise type(exc)(exc.errno, exc.strerror or str(exc), str(p)) from exc
        raise
    finally:
        if tmp.exists():
            tmp.unlink()
    return p
