"""Benchmarks of the object catalogue: ``surface_below`` per pad frame.

One case per catalogue object and contact surface: a 64×64 grid over a 16 × 16 mm
pad, the object posed by ``pose_on_pad`` at the middle of its sweep (the simulator's
per-frame query). Target: <= 200 µs per call on one core. The baseline case is the
same call on a 32×32 grid.
"""

from __future__ import annotations

import numpy as np

from . import BenchCase

__all__ = ["cases"]


def _setup(name: str, surface: str, n: int):
    def setup():
        from ..objects import get_object

        obj = get_object(name)
        cs = obj.contact_surface(surface)
        kw = {"pad_size": (0.016, 0.016)} if cs.needs_pad_size else {}
        offs = cs.offsets()
        tf = obj.pose_on_pad(surface, offset=float(offs[len(offs) // 2]), angle=0.2, **kw)
        g = np.linspace(-8e-3, 8e-3, n)
        x, y = np.meshgrid(g, g)
        shape = obj.shape
        shape.surface_below(x, y, tf)  # fill the per-roll envelope cache

        def call():
            return shape.surface_below(x, y, tf)

        return call

    return setup


def cases() -> list[BenchCase]:
    from ..objects import catalogue

    out = []
    for name, obj in catalogue().items():
        for cs in obj.contact_surfaces:
            out.append(
                BenchCase(
                    name=f"objects.surface_below.{name}.{cs.name}",
                    setup=_setup(name, cs.name, 64),
                    unit="us",
                    note=f"{name} {cs.name}: 64x64 grid, one surface_below call",
                    warmup=10,
                    repeats=100,
                )
            )
    out.append(
        BenchCase(
            name="objects.surface_below.hex_key.32x32",
            setup=_setup("hex_key", "long_arm_flat", 32),
            unit="us",
            note="hex_key flat: 32x32 grid",
            warmup=10,
            repeats=100,
        )
    )
    return out
