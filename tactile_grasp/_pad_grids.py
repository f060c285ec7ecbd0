"""Taxel grids of the tactile pad presets (internal; below every floor).

``PAD_GRIDS[name] = (rows, cols, pitch [m])``. ``tactile_grasp.sensor.PAD_PRESETS``
builds its presets on these grids, and ``tactile_grasp.sensor.register_pad`` adds a pad
of one's own to both. The hand package, a floor below the sensor that never imports it
(CONTRIBUTING), checks a hand file's preset names and pad sizes against this table.
"""

from __future__ import annotations

__all__ = ["PAD_GRIDS", "PAD_FIELDS", "PAD_FILES", "grid_size"]

#: (rows, cols, pitch [m]) of each pad preset
PAD_GRIDS: dict[str, tuple[int, int, float]] = {
    "fingertip_16x16": (16, 16, 1.0e-3),
    "uskin_4x4": (4, 4, 4.7e-3),
    "fingertip_32x32": (32, 32, 0.5e-3),
}

#: pad files a hand file named as its pads' ``preset`` (``"my_pad.json"``): pad name ->
#: absolute path; the hand package registers their grids in ``PAD_GRIDS``, and
#: ``tactile_grasp.sensor.get_pad`` reads the whole pad from the file on first use
PAD_FILES: dict[str, str] = {}

#: the fields of ``tactile_grasp.sensor.TactilePad`` (a preset's own, not a hand file's)
PAD_FIELDS = (
    "name",
    "rows",
    "cols",
    "pitch",
    "E",
    "nu",
    "thickness",
    "normal_range",
    "shear_range",
    "oversample",
    "edge_radius",
)


def grid_size(name: str) -> tuple[float, float]:
    """Footprint (along x, along y) [m] of preset ``name``, as ``TactilePad.size``."""
    rows, cols, pitch = PAD_GRIDS[name]
    return (cols * pitch, rows * pitch)
